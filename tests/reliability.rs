//! Nothing lost on a crash, a clear error for every bad input. Each test runs the real
//! binary in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

/// A small bubble (film, air, bonds: every piece of state a checkpoint must carry).
const BUBBLE: &str = r#"
default_scene = "b"
[render]
width = 48
height = 36
spp = 1
[scenes.b]
end_time = 0.03
frame_rate = 5000.0
[scenes.b.geometry]
kind = "bubble"
tank_width = 0.024
tank_height = 0.04
water_depth = 0.012
radius = 0.005
film_thickness = 0.0027
[scenes.b.physics]
viscosity = 0.0015
[scenes.b.numerics]
l0 = 0.0015
dt = 1.0e-4
[scenes.b.surface_tension]
sigma = 0.0727
[scenes.b.air]
density = 1.25
speed_of_sound = 340.0
viscosity = 0.0015
[scenes.b.film]
model = "paper"
[scenes.b.cameras.side]
position = [0.012, -0.08, 0.014]
target = [0.012, 0.012, 0.014]
"#;

fn dir_with(config: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("pipeline.toml"), config).unwrap();
    d
}

fn pipeline(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pipeline")).current_dir(dir).args(args).arg("-q").output().unwrap()
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let o = pipeline(dir, args);
    assert!(o.status.success(), "pipeline {args:?} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn frames_listed(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("out/b/frames/sim.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["frames"].as_array().map(|a| a.len()))
        .unwrap_or(0)
}

/// Starts `args` and kills it with SIGKILL once `ready()` holds (or after `limit`).
fn kill_when(dir: &Path, args: &[&str], limit: Duration, ready: impl Fn() -> bool) -> bool {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pipeline")).current_dir(dir).args(args).arg("-q").spawn().unwrap();
    let t0 = Instant::now();
    while !ready() && t0.elapsed() < limit {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    true
}

fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir).map(|r| r.filter_map(|e| e.ok().map(|e| e.path())).collect()).unwrap_or_default();
    v.retain(|p| p.extension().is_some_and(|x| x == ext));
    v.sort();
    v
}

#[test]
fn killed_simulation_resumes_bit_for_bit() {
    let whole = dir_with(BUBBLE);
    ok(whole.path(), &["sim"]);
    let n = frames_listed(whole.path());
    assert_eq!(n, 151);

    let cut = dir_with(BUBBLE);
    let killed = kill_when(cut.path(), &["sim"], Duration::from_secs(60), || frames_listed(cut.path()) >= 40);
    assert!(killed, "the run ended before it could be killed");
    let kept = frames_listed(cut.path());
    assert!(kept < n, "the run was not cut short ({kept} frames)");
    // Every frame on disk under its final name is complete and sealed.
    for f in files(&cut.path().join("out/b/frames"), "h5") {
        if !f.file_name().unwrap().to_string_lossy().starts_with("checkpoint") {
            sim::output::frame::read(&f).unwrap_or_else(|e| panic!("{e}"));
        }
    }
    assert!(files(&cut.path().join("out/b/frames"), "h5").len() >= kept);
    let log = ok(cut.path(), &["sim", "--resume"]);
    assert!(log.contains("resuming after frame"), "{log}");
    assert_eq!(frames_listed(cut.path()), n);
    // The summary counts what the resumed call ran: the frames after the checkpoint, the
    // earlier ones kept.
    let after: usize = log.split("resuming after frame ").nth(1).and_then(|r| r.split_whitespace().next()).and_then(|k| k.parse().ok()).unwrap_or_else(|| panic!("{log}"));
    let ran = format!("sim: {} frames in", n - after - 1);
    assert!(log.contains(&ran) && log.contains(&format!("({} up to date, skipped)", after + 1)), "wanted `{ran}` and {} kept in:\n{log}", after + 1);
    for k in 0..n {
        let name = format!("out/b/frames/frame_{k:06}.h5");
        let (a, b) = (sim::output::frame::read(&whole.path().join(&name)).unwrap(), sim::output::frame::read(&cut.path().join(&name)).unwrap());
        assert_eq!(a, b, "frame {k} differs after the resume");
    }
    let ev = |d: &Path| std::fs::read_to_string(d.join("out/b/events.json")).unwrap();
    assert_eq!(ev(whole.path()), ev(cut.path()));
}

#[test]
fn killed_mesh_and_render_leave_only_complete_files() {
    let d = dir_with(&BUBBLE.replace("end_time = 0.03", "end_time = 0.004").replace("width = 48\nheight = 36\nspp = 1", "width = 256\nheight = 192\nspp = 4"));
    ok(d.path(), &["sim"]);
    let out = d.path().join("out/b");
    for (stage, sub, ext) in [("mesh", "meshes", "ply"), ("render", "png/side", "png")] {
        if stage == "render" {
            ok(d.path(), &["mesh"]);
        }
        for wait in [1, 3, 6, 10] {
            let dir = out.join(sub);
            let before = files(&dir, ext).len();
            kill_when(d.path(), &[stage], Duration::from_secs(30), || files(&dir, ext).len() >= before.min(20) + wait);
            for f in files(&dir, ext) {
                match ext {
                    "ply" => {
                        mesher::ply::read(&f).unwrap_or_else(|e| panic!("{e}"));
                    }
                    _ => {
                        image::open(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
                    }
                }
            }
        }
        // A later run finishes the job over whatever the killed ones left.
        ok(d.path(), &[stage]);
        assert_eq!(files(&out.join(sub), ext).len(), 21);
    }
}

#[test]
fn a_second_writer_is_refused_and_a_stale_lock_taken_over() {
    let d = dir_with(BUBBLE);
    let lock = d.path().join("out/b/.lock");
    // A live pipeline run holds the lock.
    let mut first = Command::new(env!("CARGO_BIN_EXE_pipeline")).current_dir(d.path()).args(["sim", "-q"]).spawn().unwrap();
    let t0 = Instant::now();
    while !lock.exists() && t0.elapsed() < Duration::from_secs(30) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = pipeline(d.path(), &["sim", "--until", "0"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("another pipeline process") && e.contains(&first.id().to_string()) && e.contains("pipeline sim"), "{e}");
    // Killed, it leaves its lock behind, which the next run takes over.
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(lock.exists());
    let log = ok(d.path(), &["sim", "--until", "0"]);
    assert!(log.contains("stale lock") && log.contains("which is gone"), "{log}");
    assert!(!lock.exists(), "the lock is released at the end");
}

#[test]
fn an_unwritable_output_is_a_clear_error_and_keeps_earlier_outputs() {
    let d = dir_with(BUBBLE);
    // An output folder that cannot be a folder.
    std::fs::write(d.path().join("blocked"), "a file").unwrap();
    let o = pipeline(d.path(), &["sim", "--until", "0", "--out", "blocked"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot create the output folder"));
    // Frames written, then the meshes' folder is unusable: mesh fails, frames stay intact.
    ok(d.path(), &["sim", "--until", "0.001"]);
    let frame = d.path().join("out/b/frames/frame_000003.h5");
    let before = std::fs::read(&frame).unwrap();
    std::fs::write(d.path().join("out/b/meshes"), "not a folder").unwrap();
    let o = pipeline(d.path(), &["mesh"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("meshes"), "{e}");
    assert_eq!(std::fs::read(&frame).unwrap(), before);
}

#[test]
fn a_blow_up_is_diagnosed_and_earlier_frames_kept() {
    // A time step 50 times too large for this resolution: the second step blows up, after
    // frame 1 (a run that fails before its first frame after t = 0 writes nothing).
    let d = dir_with(&BUBBLE.replace("dt = 1.0e-4", "dt = 5.0e-3").replace("frame_rate = 5000.0", "frame_rate = 200.0"));
    let o = pipeline(d.path(), &["sim"]);
    assert!(!o.status.success(), "the run should blow up");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("blow-up at step") && e.contains("particle id") && e.contains("after "), "{e}");
    assert!(e.contains("are kept"), "{e}");
    let f = sim::output::frame::read(&d.path().join("out/b/frames/frame_000000.h5")).unwrap();
    assert!(!f.position.is_empty());
}

#[test]
fn missing_and_foreign_inputs_name_the_file_and_the_fix() {
    let d = dir_with(BUBBLE);
    ok(d.path(), &["sim", "--until", "0.0004"]);
    let frame = d.path().join("out/b/frames/frame_000001.h5");
    std::fs::write(&frame, b"\x89HDF\r\n\x1a\n but not really").unwrap();
    let o = pipeline(d.path(), &["mesh"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("frame_000001.h5") && e.contains("pipeline sim"), "{e}");
    ok(d.path(), &["sim", "--until", "0.0004"]);
    ok(d.path(), &["mesh"]);
    let mesh = d.path().join("out/b/meshes/frame_000002.ply");
    let bytes = std::fs::read(&mesh).unwrap();
    std::fs::write(&mesh, &bytes[..bytes.len() / 2]).unwrap();
    let o = pipeline(d.path(), &["render"]);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("frame_000002.ply") && e.contains("pipeline mesh"), "{e}");
}
