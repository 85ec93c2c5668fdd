//! The tools users already have, run for real: a video file that ffmpeg made beside the
//! film, and ParaView's XDMF reader and VTK's PLY reader on our outputs (the Slurm job
//! chain is `tests/slurm.rs`).
//!
//! Each needs programs that `scripts/setup.sh` installs (ffmpeg, python3-venv); a missing
//! one fails the test with the command that installs it.

use std::path::{Path, PathBuf};
use std::process::Command;

mod common;
use common::{failure, ok, tool_ok};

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
        let h5 = sim::output::frame::read(&out.join(format!("frames/frame_{k:06}.h5"))).unwrap();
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
