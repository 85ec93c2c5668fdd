//! End-to-end tests: the real `pipeline` binary on a tiny dam break in a temporary folder.
//!
//! They guard the foundation's promises: `all` writes frames, meshes and PNGs that show the
//! column collapsing; a second `all` does no work; a render setting reruns only render;
//! `render` alone re-renders from the cache; a missing mesh names `pipeline mesh`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::SystemTime;

/// A dam break small enough to run in about a second: a 4 x 8 x 4 particle column in a tank
/// 4 particles deep (no thinner than re = 3.1 l0).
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
[scenes.tiny.cameras.oblique]
position = [0.19, -0.11, 0.11]
target = [0.06, 0.02, 0.02]
"#;

const FRAMES: usize = 7; // t = 0, 0.025, ..., 0.15 s
const WATER: usize = 4 * 8 * 4;
const WALL: usize = (16 + 6) * (4 + 6) * (10 + 3) - 16 * 4 * 10;

struct Run {
    dir: tempfile::TempDir,
}

impl Run {
    fn new(config: &str) -> Self {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("pipeline.toml"), config).unwrap();
        Self { dir }
    }

    fn out(&self) -> PathBuf {
        self.dir.path().join("out").join("tiny")
    }

    fn pipeline(&self, args: &[&str]) -> Output {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_pipeline"));
        cmd.current_dir(self.dir.path()).args(args).arg("-q");
        cmd.output().unwrap()
    }

    fn ok(&self, args: &[&str]) -> String {
        let o = self.pipeline(args);
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert!(o.status.success(), "pipeline {args:?} failed:\n{err}");
        err
    }

    /// Modification times of every file under the scene's folder, by path.
    fn mtimes(&self, sub: &str) -> Vec<(PathBuf, SystemTime)> {
        let mut v = Vec::new();
        walk(&self.out().join(sub), &mut v);
        v.sort();
        v
    }
}

fn walk(dir: &Path, v: &mut Vec<(PathBuf, SystemTime)>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            walk(&p, v);
        } else {
            v.push((p.clone(), std::fs::metadata(&p).unwrap().modified().unwrap()));
        }
    }
}

fn grey(path: &Path) -> Vec<f64> {
    let img = image::open(path).unwrap().to_luma8();
    img.pixels().map(|p| p.0[0] as f64).collect()
}

#[test]
fn all_writes_frames_meshes_and_a_film_of_the_collapse() {
    let run = Run::new(TINY);
    run.ok(&["all"]);
    let out = run.out();

    // Frames: every output time, the expected kinds and counts, water kept in the tank.
    for k in 0..FRAMES {
        let f = sim::output::frame::read(&out.join(format!("frames/frame_{k:06}.h5"))).unwrap();
        let water = f.kind.iter().filter(|&&c| c <= 2).count();
        let wall = f.kind.iter().filter(|&&c| c == 4).count();
        assert_eq!((water, wall), (WATER, WALL), "frame {k}");
        assert!((f.meta.time - k as f64 / 40.0).abs() < 1.5e-3, "frame {k} at t = {}", f.meta.time);
        for (p, &c) in f.position.iter().zip(&f.kind) {
            if c <= 2 {
                assert!(p[0] > -0.005 && p[0] < 0.165 && p[2] > -0.005 && p[1] > -0.005 && p[1] < 0.045, "water at {p:?}");
            }
        }
    }
    let first = sim::output::frame::read(&out.join("frames/frame_000000.h5")).unwrap();
    let last = sim::output::frame::read(&out.join(format!("frames/frame_{:06}.h5", FRAMES - 1))).unwrap();
    let front = |f: &sim::output::frame::Frame| f.position.iter().zip(&f.kind).filter(|(_, &c)| c <= 2).map(|(p, _)| p[0]).fold(0.0, f64::max);
    assert!(front(&last) > front(&first) + 0.04, "the column did not collapse: front {} -> {}", front(&first), front(&last));
    let xdmf = std::fs::read_to_string(out.join("frames/frames.xdmf")).unwrap();
    assert!(xdmf.contains(&format!("frame_{:06}.h5:/position", FRAMES - 1)));

    // Meshes: closed, and no farther from the tank than the kernel radius.
    for k in 0..FRAMES {
        let m = mesher::ply::read(&out.join(format!("meshes/frame_{k:06}.ply"))).unwrap().mesh;
        assert!(m.triangles.len() > 50, "frame {k}: {} triangles", m.triangles.len());
        assert_eq!(m.open_edges(), 0, "frame {k}: mesh not closed");
        let (lo, hi) = m.bounds().unwrap();
        assert!(lo.x > -0.025 && lo.z > -0.025 && hi.x < 0.185 && hi.y < 0.065, "frame {k}: bounds {lo} {hi}");
        assert!(m.volume() > 0.0);
    }

    // PNGs: one per frame and camera, not uniform, and the film changes.
    for cam in ["side", "oblique"] {
        let px0 = grey(&out.join(format!("png/{cam}/frame_000000.png")));
        let mean = px0.iter().sum::<f64>() / px0.len() as f64;
        let var = px0.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / px0.len() as f64;
        assert!(var.sqrt() > 10.0, "{cam}: frame 0 is nearly uniform");
        let pxn = grey(&out.join(format!("png/{cam}/frame_{:06}.png", FRAMES - 1)));
        let diff = px0.iter().zip(&pxn).map(|(a, b)| (a - b).abs()).sum::<f64>() / px0.len() as f64;
        assert!(diff > 2.0, "{cam}: first and last frames look the same (mean diff {diff})");
        for k in 0..FRAMES {
            assert!(out.join(format!("png/{cam}/frame_{k:06}.png")).exists());
        }
        // The film of the camera: every frame, at the config's playback rate (30 fps).
        let mp4 = out.join(format!("film_{cam}.mp4"));
        let probe = std::process::Command::new("ffprobe")
            .args(["-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries", "stream=nb_read_frames,r_frame_rate,codec_name", "-of", "csv=p=0"])
            .arg(&mp4)
            .output()
            .expect("ffprobe (scripts/setup.sh installs ffmpeg)");
        let said = String::from_utf8_lossy(&probe.stdout).trim().to_string();
        assert_eq!(said, format!("h264,30/1,{FRAMES}"), "{}: {said}", mp4.display());
    }
}

#[test]
fn caching_skips_current_stages_and_names_the_missing_one() {
    let run = Run::new(TINY);
    run.ok(&["all"]);
    let (frames, meshes, pngs) = (run.mtimes("frames"), run.mtimes("meshes"), run.mtimes("png"));

    // A second `all` does no stage work.
    let log = run.ok(&["all"]);
    assert!(log.contains("up to date"), "{log}");
    assert_eq!(run.mtimes("frames"), frames);
    assert_eq!(run.mtimes("meshes"), meshes);
    assert_eq!(run.mtimes("png"), pngs);

    // A render setting reruns render alone.
    let cfg = TINY.replace("spp = 2", "spp = 3");
    std::fs::write(run.dir.path().join("pipeline.toml"), &cfg).unwrap();
    run.ok(&["all"]);
    assert_eq!(run.mtimes("frames"), frames);
    assert_eq!(run.mtimes("meshes"), meshes);
    let pngs2 = run.mtimes("png");
    assert_eq!(pngs2.len(), pngs.len());
    assert!(pngs2.iter().zip(&pngs).all(|(a, b)| a.1 != b.1), "every PNG is re-rendered");

    // `render` alone re-renders from the cached meshes, simulating and meshing nothing.
    run.ok(&["render"]);
    assert_eq!(run.mtimes("frames"), frames);
    assert_eq!(run.mtimes("meshes"), meshes);
    assert!(run.mtimes("png").iter().zip(&pngs2).all(|(a, b)| a.1 != b.1));

    // A missing mesh: `render` fails and names the command that makes it.
    std::fs::remove_file(run.out().join("meshes/frame_000003.ply")).unwrap();
    let o = run.pipeline(&["render"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("frame_000003.ply") && err.contains("pipeline mesh"), "{err}");

    // A mesh setting makes the meshes stale for `render`, which says so.
    run.ok(&["mesh", "--frames", "3"]);
    std::fs::write(run.dir.path().join("pipeline.toml"), cfg.replace("kernel_radius = 2.0", "kernel_radius = 2.5")).unwrap();
    let o = run.pipeline(&["render", "--frames", "0..2"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("pipeline mesh"));
}

#[test]
fn until_zero_writes_just_the_initial_frame_and_mesh_needs_frames() {
    let run = Run::new(TINY);
    let o = run.pipeline(&["mesh"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("pipeline sim"));
    run.ok(&["sim", "--until", "0"]);
    let n = std::fs::read_dir(run.out().join("frames")).unwrap().filter(|e| {
        let p = e.as_ref().unwrap().path();
        p.extension().is_some_and(|x| x == "h5") && p.file_name().unwrap().to_string_lossy().starts_with("frame_")
    }).count();
    assert_eq!(n, 1);
    // Frames beyond those written are refused, naming the command.
    let o = run.pipeline(&["mesh", "--frames", "0..3"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("pipeline sim"));
    run.ok(&["mesh", "--frames", "0"]);
    assert!(run.out().join("meshes/frame_000000.ply").exists());
}

#[test]
fn bench_json_reports_the_stage_figures() {
    let run = Run::new(TINY);
    for (stage, keys) in [
        ("sim", &["particles", "s_per_step", "ppe_solve_s_per_step"][..]),
        ("mesh", &["particles", "triangles", "s_per_frame"][..]),
        ("render", &["triangles", "width", "height", "spp", "s_per_frame", "mrays_per_s"][..]),
        ("all", &["sim_s_per_step", "mesh_s_per_frame", "s_per_video_frame_per_camera", "pipeline_all_estimate_s"][..]),
    ] {
        let o = run.pipeline(&["bench", stage, "--json", "--steps", "3", "--repeat", "1"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["stage"], stage);
        assert_eq!(v["scene"], "tiny");
        for k in keys {
            assert!(v[k].as_f64().is_some_and(|x| x > 0.0), "{stage}: {k} = {}", v[k]);
        }
    }
}

/// `bench all`: each camera's seconds per video frame are the frame's sim steps, the mesh
/// and that camera's render.
#[test]
fn bench_all_adds_up_the_stages_per_camera() {
    let run = Run::new(TINY);
    let o = run.pipeline(&["bench", "all", "--json", "--steps", "2", "--repeat", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // 40 frames per second at dt = 1.5 ms: 17 steps a frame.
    assert_eq!(v["steps_per_video_frame"], 17.0);
    let (step, mesh) = (v["sim_s_per_step"].as_f64().unwrap(), v["mesh_s_per_frame"].as_f64().unwrap());
    let cams = v["cameras"].as_object().unwrap();
    assert_eq!(cams.len(), 2);
    let mut worst: f64 = 0.0;
    for (name, c) in cams {
        let total = 17.0 * step + mesh + c["render_s_per_frame"].as_f64().unwrap();
        assert!((c["s_per_video_frame"].as_f64().unwrap() - total).abs() < 1e-9 * total, "{name}: {c}");
        worst = worst.max(total);
    }
    assert!((v["s_per_video_frame_per_camera"].as_f64().unwrap() - worst).abs() < 1e-9 * worst);
    assert!(v["steps_per_video_frame_from"].as_str().unwrap().contains("numerics.dt"), "{}", v["steps_per_video_frame_from"]);
    // With a complete run cached, its own steps per frame: the last frame's step over the
    // frames, as an adaptive step takes more where the flow's limits bind.
    run.ok(&["sim"]);
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(run.out().join("frames/sim.json")).unwrap()).unwrap();
    let frames = manifest["frames"].as_array().unwrap();
    let per_frame = frames.last().unwrap()["step"].as_f64().unwrap() / (frames.len() - 1) as f64;
    let o = run.pipeline(&["bench", "all", "--json", "--steps", "2", "--repeat", "1"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps_per_video_frame"].as_f64().unwrap(), per_frame);
    assert!(v["steps_per_video_frame_from"].as_str().unwrap().contains("cached run"), "{}", v["steps_per_video_frame_from"]);
}

/// `bench render --error`: the path tracer's error against the reference falls with the
/// samples between Monte Carlo's rates (the reference's own noise added in quadrature),
/// the files are written, and a second study keeps the reference.
#[test]
fn render_error_study_falls_with_samples_and_keeps_its_reference() {
    let run = Run::new(TINY);
    let args = ["bench", "render", "--json", "--repeat", "1", "--error", "--reference-spp", "256"];
    let o = run.pipeline(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["error"].as_array().unwrap();
    // 4, 8, 16, 32, 64 spp and the config's own 2, each with and without the denoiser.
    assert_eq!(rows.len(), 12);
    assert!(rows.iter().any(|r| r["spp"] == 2));
    let rmse = |spp: u64, dn: bool| {
        rows.iter()
            .find(|r| r["spp"] == spp && r["denoise"] == dn)
            .unwrap()["rel_rmse"]
            .as_f64()
            .unwrap()
    };
    // From 4 to 64 stratified samples the RMSE falls by sqrt(16) = 4 for path noise
    // (variance ~ 1/N), by 16^(3/4) = 8 at edges in a pixel (~ N^(-3/2)) and at most 16 for
    // a smooth pixel (~ N^(-2)); the 256 spp reference's own noise lowers the ratio toward
    // sqrt((1/4 + 1/256) / (1/64 + 1/256)) = 3.6 for path noise.
    let ratio = rmse(4, false) / rmse(64, false);
    assert!(ratio > 2.5 && ratio < 16.0, "rmse 4 spp / 64 spp = {ratio}");
    assert!(rmse(4, false) > rmse(16, false) && rmse(16, false) > rmse(64, false));
    for f in ["render_error.md", "render_error.csv", "render_error.png"] {
        assert!(run.out().join("bench").join(f).exists(), "{f}");
    }
    let md = std::fs::read_to_string(run.out().join("bench/render_error.md")).unwrap();
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| ") && !l.starts_with("| spp"))
            .count(),
        12,
        "{md}"
    );
    let o = run.pipeline(&args);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("the reference is"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn compare_writes_a_contact_sheet_and_a_side_by_side_film() {
    let run = Run::new(TINY);
    run.ok(&["all"]);
    run.ok(&["compare", "--camera", "oblique", "--times-ms", "0,25,50,75"]);
    let sheet = image::open(run.out().join("compare/contact_oblique.png")).unwrap();
    // Four 64 x 48 tiles with 24-pixel label bars, three to a row.
    assert_eq!((sheet.width(), sheet.height()), (3 * 64, 2 * (48 + 24)));
    // A stand-in "video": the side camera's frames, at the simulation's frame rate.
    let video = run.dir.path().join("video");
    std::fs::create_dir(&video).unwrap();
    for k in 0..FRAMES {
        std::fs::copy(run.out().join(format!("png/side/frame_{k:06}.png")), video.join(format!("v{k:03}.png"))).unwrap();
    }
    let v = video.to_str().unwrap();
    run.ok(&["compare", "--video", v, "--video-fps", "40", "--video-offset", "0"]);
    let pairs = std::fs::read_dir(run.out().join("compare/side")).unwrap().count();
    assert_eq!(pairs, FRAMES);
    let pair = image::open(run.out().join("compare/side/frame_000003.png")).unwrap().to_rgb8();
    assert_eq!(pair.width(), 2 * 64);
    // Left and right halves show the same frame here: video and simulation match.
    let (l, r) = (image::imageops::crop_imm(&pair, 0, 24, 64, 48).to_image(), image::imageops::crop_imm(&pair, 64, 24, 64, 48).to_image());
    assert_eq!(l, r);
    let have_ffmpeg = Command::new("ffmpeg").arg("-version").output().is_ok();
    let o = run.pipeline(&["compare", "--video", v, "--video-fps", "40", "--mp4"]);
    if have_ffmpeg {
        assert!(o.status.success());
    } else {
        assert!(!o.status.success());
        assert!(String::from_utf8_lossy(&o.stderr).contains("ffmpeg"));
    }
}

#[test]
fn any_ply_renders_on_its_own() {
    let run = Run::new(TINY);
    let ply = run.dir.path().join("ball.ply");
    // A ball meshed by our mesher in millimetres, y up, as another tool might write it.
    let pts: Vec<glam::Vec3> = (0..400).map(|k| glam::Vec3::new((k % 8) as f32, (k / 64) as f32, (k / 8 % 8) as f32) * 10.0 + glam::Vec3::new(40.0, 30.0, -20.0)).collect();
    let mesh = mesher::reconstruct(&pts, &vec![1.0; pts.len()], 10.0, &mesher::MeshParams::default());
    mesher::ply::write(&ply, &mesh, &[]).unwrap();
    let png = run.dir.path().join("ball.png");
    let (p, pngs) = (ply.to_str().unwrap(), png.to_str().unwrap());
    run.ok(&["render", "--mesh", p, "--camera", "oblique", "--png", pngs, "--units", "mm", "--up", "y"]);
    let px = grey(&png);
    let mean = px.iter().sum::<f64>() / px.len() as f64;
    assert!(px.iter().map(|v| (v - mean).abs()).sum::<f64>() / (px.len() as f64) > 3.0, "the image is nearly uniform");
    let o = run.pipeline(&["render", "--mesh", p, "--camera", "nope"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no camera `nope`"));
}

