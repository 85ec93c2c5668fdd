//! The tools users already have, run for real: a video file that ffmpeg made beside the
//! film, ParaView's XDMF reader and VTK's PLY reader on our outputs, and a single-node
//! Slurm cluster (munged, slurmctld, slurmd started and stopped by the test) running the
//! shipped `scripts/slurm/` job chain.
//!
//! Each needs programs that `scripts/setup.sh` installs (ffmpeg, python3-venv, slurm-wlm,
//! munge); a missing one fails the test with the command that installs it. The Slurm test
//! alone is skipped, with a message, when not run as root (the daemons need root).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A dam break of 4 x 8 x 4 water particles, 7 frames at 40 1/s (t = 0 ... 0.15 s), drawn
/// 64 x 48 pixels by one camera: about a second for every stage.
const TINY: &str = r#"
default_scene = "tiny"
[mesh]
grid_spacing = 0.5
kernel_radius = 2.0
[render]
width = 64
height = 48
spp = 2
[scenes.tiny]
end_time = 0.15
frame_rate = 40.0
[scenes.tiny.geometry]
kind = "dam_break"
column_width = 0.04
column_height = 0.08
tank_length = 0.16
tank_depth = 0.04
tank_height = 0.1
[scenes.tiny.numerics]
l0 = 0.01
dt = 1.5e-3
[scenes.tiny.stage]
checker_size = 0.02
backdrop = "checker"
[scenes.tiny.cameras.side]
position = [0.08, -0.5, 0.05]
target = [0.08, 0.02, 0.05]
fov_deg = 30.0
"#;
const TINY_FRAMES: usize = 7;

fn pipeline(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pipeline")).current_dir(dir).args(args).arg("-q").output().unwrap()
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let o = pipeline(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "pipeline {args:?} failed:\n{err}");
    err + &String::from_utf8_lossy(&o.stdout)
}

fn failure(dir: &Path, args: &[&str]) -> String {
    let o = pipeline(dir, args);
    assert!(!o.status.success(), "pipeline {args:?} succeeded, but should have failed");
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Runs `program` with `args`, failing the test with `install` if the program is missing.
fn tool(program: &str, args: &[&str], install: &str) -> Output {
    match Command::new(program).args(args).stdin(Stdio::null()).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run `{program}` ({e}): {install}"),
    }
}

fn tool_ok(program: &str, args: &[&str], install: &str) -> String {
    let o = tool(program, args, install);
    assert!(o.status.success(), "{program} {args:?} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).to_string()
}

const FFMPEG: &str = "install ffmpeg: scripts/setup.sh (or apt-get install ffmpeg)";

/// A temporary folder with the tiny scene's config, simulated, meshed and rendered.
fn tiny_run() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("pipeline.toml"), TINY).unwrap();
    ok(dir.path(), &["all"]);
    dir
}

fn grey(img: &image::RgbImage, x: u32, y: u32) -> f64 {
    let p = img.get_pixel(x, y).0;
    (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0
}

/// The synthetic video: 64 x 48 pixels, 15 frames at 100 1/s, in H.264. Frame n is grey
/// 12 n, with a white 8 x 8 square whose left edge is at x = 4 n, y from 20 to 27.
fn synthetic_video(path: &Path) {
    let src = "nullsrc=s=64x48:r=100:d=0.15,format=gray,\
               geq=lum='if(between(X\\,4*N\\,4*N+7)*between(Y\\,20\\,27)\\,255\\,12*N)'";
    tool_ok("ffmpeg", &["-nostdin", "-v", "error", "-y", "-f", "lavfi", "-i", src, "-c:v", "libx264", "-qp", "0", "-pix_fmt", "yuv420p", path.to_str().unwrap()], FFMPEG);
}

/// The video frame that a 64 x 48 video image shows: from its grey (12 n) and from its
/// square's left edge (4 n), which must agree.
fn video_frame_shown(img: &image::RgbImage, x0: u32, y0: u32) -> usize {
    let n = (grey(img, x0 + 60, y0 + 44) / 12.0).round() as usize;
    let edge = (0..64).find(|&x| grey(img, x0 + x, y0 + 23) > 200.0).expect("the square is in the frame");
    assert_eq!(edge as usize, 4 * n, "the square's edge at x = {edge} is not frame {n}'s");
    n
}

#[test]
fn compare_puts_the_right_frame_of_a_video_file_beside_each_simulated_one() {
    let run = tiny_run();
    let dir = run.path();
    let clip = dir.join("clip.mp4");
    synthetic_video(&clip);
    let c = clip.to_str().unwrap();

    // Video time 0.013 s at the simulation's t = 0, the rate from the file: simulated
    // frame k (t = k / 40 s) is beside video frame round(100 (k / 40 + 0.013)) =
    // 1, 4, 6, 9, 11, 14; frame 6 would need video frame 16, past the clip's last (14).
    let log = ok(dir, &["compare", "--video", c, "--video-offset", "0.013", "--times-ms", "0,25,50", "--mp4"]);
    assert!(log.contains("100 fps (from the file)"), "{log}");
    let cmp = dir.join("out/tiny/compare");
    let expected = [1, 4, 6, 9, 11, 14];
    let mut seq: Vec<PathBuf> = std::fs::read_dir(cmp.join("side")).unwrap().map(|e| e.unwrap().path()).collect();
    seq.sort();
    assert_eq!(seq.len(), expected.len(), "{seq:?}");
    for (k, (path, &n)) in seq.iter().zip(&expected).enumerate() {
        let pair = image::open(path).unwrap().to_rgb8();
        // Video (labelled) on the left, simulated frame k (labelled) on the right.
        assert_eq!((pair.width(), pair.height()), (2 * 64, 48 + 24));
        assert_eq!(video_frame_shown(&pair, 0, 24), n, "{}", path.display());
        let sim = image::open(dir.join(format!("out/tiny/png/side/frame_{k:06}.png"))).unwrap().to_rgb8();
        assert_eq!(image::imageops::crop_imm(&pair, 64, 24, 64, 48).to_image(), sim, "{}: simulated frame {k}", path.display());
        let text = render::read_png_text(path).unwrap();
        assert!(text.contains(&("video_frame".to_string(), n.to_string())), "{text:?}");
    }
    // The contact sheet: the simulated frame at 0, 25 and 50 ms with the video's under
    // each, in one row.
    let sheet = image::open(cmp.join("contact_side.png")).unwrap().to_rgb8();
    assert_eq!((sheet.width(), sheet.height()), (3 * 64, 2 * 72));
    assert_eq!([video_frame_shown(&sheet, 0, 72 + 24), video_frame_shown(&sheet, 64, 72 + 24), video_frame_shown(&sheet, 128, 72 + 24)], [1, 4, 6]);
    // The MP4 holds the six side-by-side frames.
    let mp4 = cmp.join("side.mp4");
    let frames = tool_ok("ffprobe", &["-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", mp4.to_str().unwrap()], FFMPEG);
    assert_eq!(frames.trim(), "6", "frames in {}", mp4.display());

    // --video-fps overrides the file's rate (a camera file written at a playback rate):
    // at 50 1/s, frame k is beside video frame round(50 (k / 40 + 0.013)) = 1, 2, 3, 4, 6, 7, 8.
    ok(dir, &["compare", "--video", c, "--video-fps", "50", "--video-offset", "0.013", "--times-ms", "0"]);
    let mut seq: Vec<PathBuf> = std::fs::read_dir(cmp.join("side")).unwrap().map(|e| e.unwrap().path()).collect();
    seq.sort();
    let shown: Vec<usize> = seq.iter().map(|p| video_frame_shown(&image::open(p).unwrap().to_rgb8(), 0, 24)).collect();
    assert_eq!(shown, [1, 2, 3, 4, 6, 7, 8]);
}

#[test]
fn compare_names_the_video_and_the_fix_when_it_cannot_read_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("pipeline.toml"), TINY).unwrap();
    ok(d, &["sim", "--until", "0"]);
    ok(d, &["mesh"]);
    ok(d, &["render"]);
    // No such file.
    let err = failure(d, &["compare", "--video", "nope.mp4"]);
    assert!(err.contains("nope.mp4") && err.contains("does not exist"), "{err}");
    // A file that is no video.
    std::fs::write(d.join("notes.avi"), "not a video\n").unwrap();
    let err = failure(d, &["compare", "--video", "notes.avi"]);
    assert!(err.contains("notes.avi") && err.contains("ffprobe") && err.contains("folder"), "{err}");
    // No ffmpeg on the PATH.
    let o = Command::new(env!("CARGO_BIN_EXE_pipeline"))
        .current_dir(d)
        .env("PATH", d.join("no-programs-here"))
        .args(["compare", "--video", "notes.avi", "-q"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("notes.avi") && err.contains("apt-get install ffmpeg"), "{err}");
    // A folder of frames records no rate.
    std::fs::create_dir(d.join("frames")).unwrap();
    std::fs::copy(d.join("out/tiny/png/side/frame_000000.png"), d.join("frames/a.png")).unwrap();
    let err = failure(d, &["compare", "--video", "frames"]);
    assert!(err.contains("--video-fps"), "{err}");
}

/// A Python with the `vtk` wheel from PyPI, in a virtual environment under the target
/// folder that later runs reuse.
fn vtk_python() -> PathBuf {
    let venv = Path::new(env!("CARGO_TARGET_TMPDIR")).join("vtk-venv");
    let python = venv.join("bin/python");
    let probe = |py: &Path| Command::new(py).args(["-c", "import vtkmodules.vtkIOXdmf2, vtkmodules.vtkIOPLY"]).output().is_ok_and(|o| o.status.success());
    if probe(&python) {
        return python;
    }
    let setup = "install python3 and python3-venv: scripts/setup.sh (or apt-get install python3-venv)";
    let _ = std::fs::remove_dir_all(&venv);
    tool_ok("python3", &["-m", "venv", venv.to_str().unwrap()], setup);
    tool_ok(python.to_str().unwrap(), &["-m", "pip", "install", "--quiet", "--disable-pip-version-check", "vtk==9.7.2"], "pip could not install the vtk wheel from PyPI; check the network");
    assert!(probe(&python), "the vtk wheel is installed in {} but its XDMF and PLY readers do not import", venv.display());
    python
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn paraview_reads_the_frame_series_and_vtk_the_meshes() {
    let python = vtk_python();
    let run = tiny_run();
    let out = run.path().join("out/tiny");
    let meshes: Vec<PathBuf> = (0..TINY_FRAMES).map(|k| out.join(format!("meshes/frame_{k:06}.ply"))).collect();
    let o = Command::new(&python)
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/vtk_read.py"))
        .arg(out.join("frames/frames.xdmf"))
        .args(&meshes)
        .output()
        .unwrap();
    assert!(o.status.success(), "VTK could not read the outputs:\n{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let nums = |x: &serde_json::Value| x.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<f64>>();

    // The XDMF series: one time step per frame, at the frame's time, with every particle
    // and every array as the HDF5 frame holds it.
    let xdmf = &v["vtk_xdmf"];
    let times = nums(&xdmf["times"]);
    assert_eq!(times.len(), TINY_FRAMES, "time steps {times:?}");
    for (k, f) in xdmf["frames"].as_array().unwrap().iter().enumerate() {
        let h5 = sim::frame::read(&out.join(format!("frames/frame_{k:06}.h5"))).unwrap();
        let n = h5.position.len();
        assert!(close(times[k], h5.meta.time), "frame {k}: VTK's time {} against {}", times[k], h5.meta.time);
        assert_eq!(f["points"].as_u64(), Some(n as u64), "frame {k}: points");
        assert_eq!(f["cells"].as_u64(), Some(n as u64), "frame {k}: one vertex cell per particle");
        let pos = nums(&f["position"]);
        assert_eq!(pos.len(), 3 * n);
        assert!(pos.iter().zip(h5.position.iter().flatten()).all(|(a, b)| close(*a, *b)), "frame {k}: positions");
        let arrays = &f["arrays"];
        let names: Vec<&String> = arrays.as_object().unwrap().keys().collect();
        assert_eq!(names, ["id", "kind", "pressure", "velocity"], "frame {k}: arrays");
        let check = |name: &str, ty: &str, comps: u64, want: Vec<f64>| {
            let a = &arrays[name];
            assert_eq!((a["type"].as_str(), a["components"].as_u64()), (Some(ty), Some(comps)), "frame {k}: {name}");
            let got = nums(&a["values"]);
            assert_eq!(got.len(), want.len(), "frame {k}: {name}");
            assert!(got.iter().zip(&want).all(|(a, b)| close(*a, *b)), "frame {k}: {name} values");
        };
        check("velocity", "double", 3, h5.velocity.as_ref().unwrap().iter().flatten().copied().collect());
        check("pressure", "double", 1, h5.pressure.clone().unwrap());
        check("kind", "unsigned char", 1, h5.kind.iter().map(|&c| c as f64).collect());
        check("id", "unsigned int", 1, h5.id.iter().map(|&c| c as f64).collect());
        // Water and walls: the kinds are not all one default.
        assert!(h5.kind.contains(&4) && h5.kind.iter().any(|&c| c <= 2), "frame {k}: kinds");
    }
    assert!(nums(&xdmf["frames"][TINY_FRAMES - 1]["arrays"]["pressure"]["values"]).iter().any(|&p| p > 0.0));

    // The PLY meshes: vtkPLYReader finds our vertices, normals and triangles (single
    // precision in the file; compared as such, the JSON's decimals being rounded doubles).
    for (path, m) in meshes.iter().zip(v["vtk_ply"].as_array().unwrap()) {
        let ours = mesher::ply::read(path).unwrap().mesh;
        assert_eq!(m["points"].as_u64(), Some(ours.positions.len() as u64), "{}", path.display());
        let pos = nums(&m["position"]);
        assert!(pos.iter().zip(ours.positions.iter().flat_map(|p| p.to_array())).all(|(a, b)| *a as f32 == b), "{}: vertices", path.display());
        let normals = nums(&m["normals"]);
        assert!(normals.iter().zip(ours.normals.iter().flat_map(|p| p.to_array())).all(|(a, b)| *a as f32 == b), "{}: normals", path.display());
        let tris: Vec<[u32; 3]> = m["triangles"].as_array().unwrap().iter().map(|t| {
            let t = nums(t);
            assert_eq!(t.len(), 3, "{}: a face of {} vertices", path.display(), t.len());
            [t[0] as u32, t[1] as u32, t[2] as u32]
        }).collect();
        assert!(!tris.is_empty());
        assert_eq!(tris, ours.triangles, "{}: triangles", path.display());
    }
}

/// Whether this process runs as root (the effective uid in /proc/self/status).
fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("Uid:")).and_then(|l| l.split_whitespace().nth(2).map(|u| u == "0")))
        .unwrap_or(false)
}

const SLURM: &str = "install Slurm and munge: scripts/setup.sh (or apt-get install slurm-wlm munge)";

/// A one-node Slurm cluster in a temporary folder: munged, slurmctld and slurmd with their
/// own key, sockets, ports, state and logs, stopped (by process id) when dropped.
struct Cluster {
    dir: tempfile::TempDir,
}

impl Cluster {
    fn start() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let d = &dir.path().to_path_buf();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir(d.join(sub)).unwrap();
        }
        let mut key = vec![0u8; 1024];
        std::io::Read::read_exact(&mut std::fs::File::open("/dev/urandom").unwrap(), &mut key).unwrap();
        let key_path = d.join("munge.key");
        std::fs::write(&key_path, key).unwrap();
        std::fs::set_permissions(&key_path, std::os::unix::fs::PermissionsExt::from_mode(0o600)).unwrap();
        let cluster = Cluster { dir };
        let p = |name: &str| d.join(name).to_str().unwrap().to_string();
        let sock = p("munge.sock");
        tool_ok(
            "munged",
            &["--force", &format!("--socket={sock}"), &format!("--key-file={}", p("munge.key")), &format!("--pid-file={}", p("munged.pid")), &format!("--log-file={}", p("log/munged.log")), &format!("--seed-file={}", p("munge.seed"))],
            SLURM,
        );
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname").unwrap().trim().split('.').next().unwrap().to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        // Ports of our own, away from a system Slurm's 6817 and 6818.
        let port = 20000 + (std::process::id() % 20000) as u16;
        let conf = format!(
            "ClusterName=pipelinetest\nSlurmctldHost={host}(127.0.0.1)\nSlurmctldPort={port}\nSlurmdPort={}\n\
             SlurmUser=root\nSlurmdUser=root\nAuthType=auth/munge\nAuthInfo=socket={sock}\nCredType=cred/munge\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\nSlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core\nMpiDefault=none\n\
             ReturnToService=2\nSchedulerType=sched/backfill\nMinJobAge=600\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            port + 1,
            p("state"),
            p("spool"),
            p("slurmctld.pid"),
            p("slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(d.join("slurm.conf"), conf).unwrap();
        cluster.run_ok("slurmctld", &["-c", "-i"]);
        cluster.run_ok("slurmd", &["-c"]);
        // Wait for the node to come up idle.
        let t0 = Instant::now();
        loop {
            let state = cluster.run_ok("sinfo", &["-h", "-o", "%T"]);
            if state.trim() == "idle" {
                break;
            }
            assert!(t0.elapsed() < Duration::from_secs(60), "the Slurm node is `{}` after 60 s, not idle; logs:\n{}", state.trim(), cluster.logs());
            std::thread::sleep(Duration::from_millis(500));
        }
        cluster
    }

    fn conf(&self) -> PathBuf {
        self.dir.path().join("slurm.conf")
    }

    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.conf()).stdin(Stdio::null());
        c
    }

    fn run_ok(&self, program: &str, args: &[&str]) -> String {
        let o = self.command(program).args(args).output().unwrap_or_else(|e| panic!("cannot run `{program}` ({e}): {SLURM}"));
        assert!(o.status.success(), "{program} {args:?} failed:\n{}\n{}", String::from_utf8_lossy(&o.stderr), self.logs());
        String::from_utf8_lossy(&o.stdout).to_string()
    }

    fn logs(&self) -> String {
        let mut s = String::new();
        for name in ["munged", "slurmctld", "slurmd"] {
            let text = std::fs::read_to_string(self.dir.path().join(format!("log/{name}.log"))).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            s += &format!("--- {name}.log (last lines)\n{}\n", tail.into_iter().rev().collect::<Vec<_>>().join("\n"));
        }
        s
    }

    /// The state of job `id` (every task of an array): e.g. ["COMPLETED", "COMPLETED"].
    fn states(&self, id: &str) -> Vec<String> {
        let o = self.command("scontrol").args(["show", "job", "-o", id]).output().unwrap();
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().find_map(|w| w.strip_prefix("JobState=")).map(str::to_string))
            .collect()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for name in ["slurmd", "slurmctld", "munged"] {
            let Ok(pid) = std::fs::read_to_string(self.dir.path().join(format!("{name}.pid"))) else { continue };
            let pid = pid.trim().to_string();
            let _ = Command::new("kill").arg(&pid).status();
            let t0 = Instant::now();
            while Path::new(&format!("/proc/{pid}")).exists() && t0.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
    }
}

/// Every file under `dir`, by path relative to it, with its bytes.
fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, v: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, v);
            } else {
                v.push((p.strip_prefix(root).unwrap().to_path_buf(), std::fs::read(&p).unwrap()));
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

#[test]
fn slurm_job_chain_shards_mesh_and_render_into_the_single_run_s_bytes() {
    if !is_root() {
        eprintln!("skipped: the Slurm test starts munged, slurmctld and slurmd, which needs root; run it as root (CI does)");
        return;
    }
    // The shipped dam_break scene to 0.1 s (6 frames at 50 1/s), drawn small.
    let shipped = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).unwrap();
    let mut config = shipped.clone();
    for (from, to) in [("width = 512 ", "width = 96 "), ("height = 384 ", "height = 72 "), ("spp = 8 ", "spp = 2 ")] {
        assert!(config.contains(from), "pipeline.toml has no `{from}` line in [render] any more: update this test");
        config = config.replacen(from, to, 1);
    }
    config += "\n[scenes.dam_break_ci]\ninherits = \"dam_break\"\nend_time = 0.1\n";
    let cluster = Cluster::start();
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    std::fs::write(w.join("ci.toml"), &config).unwrap();
    let common = ["--config", "ci.toml", "--scene", "dam_break_ci"];

    // sim -> mesh (4 tasks) -> render (3 tasks: shards of 2 frames, to one image a task
    // beyond the mesh's), one CPU each so that two tasks run at once.
    let submit = concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/slurm/submit.sh");
    let o = cluster
        .command(submit)
        .current_dir(w)
        .env("PIPELINE", env!("CARGO_BIN_EXE_pipeline"))
        .args(["--mesh-tasks", "4", "--render-tasks", "3", "--sbatch", "--cpus-per-task=1", "--out", "sharded"])
        .args(common)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "submit.sh failed:\n{said}\n{}\n{}", String::from_utf8_lossy(&o.stderr), cluster.logs());
    let jobs: Vec<(String, String)> = said.lines().filter_map(|l| l.split_once(' ').map(|(a, b)| (a.to_string(), b.trim().to_string()))).collect();
    assert_eq!(jobs.iter().map(|j| j.0.as_str()).collect::<Vec<_>>(), ["sim", "mesh", "render"], "{said}");
    let (sim, mesh, render) = (&jobs[0].1, &jobs[1].1, &jobs[2].1);
    // The chain: mesh waits for sim, render for mesh.
    let deps = cluster.run_ok("scontrol", &["show", "job", "-o", render]);
    assert!(deps.contains(&format!("Dependency=afterok:{mesh}")) || cluster.states(mesh).iter().all(|s| s == "COMPLETED"), "{deps}");

    let t0 = Instant::now();
    let logs = || {
        let mut s = String::new();
        if let Ok(rd) = std::fs::read_dir(w.join("sharded/slurm-logs")) {
            for e in rd {
                let p = e.unwrap().path();
                s += &format!("--- {}\n{}\n", p.display(), std::fs::read_to_string(&p).unwrap_or_default());
            }
        }
        s + &cluster.logs()
    };
    loop {
        let states: Vec<String> = [sim, mesh, render].iter().flat_map(|j| cluster.states(j)).collect();
        if states.iter().all(|s| s == "COMPLETED") && states.len() == 1 + 4 + 3 {
            break;
        }
        assert!(!states.iter().any(|s| ["FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY"].contains(&s.as_str())), "a job failed: {states:?}\n{}", logs());
        assert!(!states.iter().any(|s| s == "PENDING") || t0.elapsed() < Duration::from_secs(240), "jobs still pending after 240 s: {states:?}\n{}", logs());
        assert!(t0.elapsed() < Duration::from_secs(300), "the jobs did not finish in 300 s: {states:?}\n{}", logs());
        std::thread::sleep(Duration::from_millis(500));
    }
    // Each array task did its own share.
    let log = logs();
    for (stage, count) in [("mesh", 4), ("render", 3)] {
        for i in 0..count {
            assert!(log.contains(&format!("--shard {i}/{count}")), "{stage} task {i}: {log}");
        }
    }

    // The same frames meshed and rendered by one process, in one go.
    let single = w.join("single/dam_break_ci");
    std::fs::create_dir_all(&single).unwrap();
    let sharded = w.join("sharded/dam_break_ci");
    tool_ok("cp", &["-r", sharded.join("frames").to_str().unwrap(), single.to_str().unwrap()], "cp is in coreutils");
    ok(w, &["mesh", "--out", "single", "--config", "ci.toml", "--scene", "dam_break_ci"]);
    ok(w, &["render", "--out", "single", "--config", "ci.toml", "--scene", "dam_break_ci"]);
    for sub in ["meshes", "png"] {
        let (a, b) = (files(&sharded.join(sub)), files(&single.join(sub)));
        let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b), "{sub}: the sharded run wrote other files than the single one");
        assert_eq!(a.len(), if sub == "meshes" { 6 } else { 6 * 2 }, "{sub}: {:?}", names(&a));
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert!(x == y, "{sub}/{}: the sharded file differs from the single run's", name.display());
        }
    }
    // No lock is left behind.
    let left: Vec<_> = std::fs::read_dir(&sharded).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).filter(|n| n.starts_with(".lock")).collect();
    assert!(left.is_empty(), "locks left: {left:?}");
}
