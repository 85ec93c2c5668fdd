//! Bad input as a new user would type it: each class gets a clear refusal that names what
//! is wrong (the key and its line, the figures, the cause before the fix), the program
//! never hangs, aborts or exits 0 having done the wrong thing, and nothing already written
//! is lost. One test per class; each failed on 0.2.0 (3069fa2), where these inputs ran,
//! hung, aborted or lost the earlier run. Each runs the real binary in a temporary folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A dam break of 4 x 8 x 4 particles that simulates in about a second.
const DAM: &str = r#"
default_scene = "d"
[mesh]
grid_spacing = 0.5
[render]
width = 32
height = 24
spp = 1
[scenes.d]
end_time = 0.15
frame_rate = 40.0
[scenes.d.geometry]
kind = "dam_break"
column_width = 0.04
column_height = 0.08
tank_length = 0.16
tank_depth = 0.04
tank_height = 0.1
[scenes.d.numerics]
l0 = 0.01
dt = 1.5e-3
[scenes.d.cameras.side]
position = [0.08, -0.5, 0.05]
target = [0.08, 0.02, 0.05]
"#;

/// `DAM` with `from` replaced by `to` (which must occur).
fn dam(from: &str, to: &str) -> String {
    assert!(DAM.contains(from), "{from}");
    DAM.replacen(from, to, 1)
}

fn dir_with(config: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("pipeline.toml"), config).unwrap();
    d
}

/// Runs the binary with `args`; `None` if it ran past `limit` (it is then killed).
fn run_for(dir: &Path, args: &[&str], limit: Duration) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pipeline"))
        .current_dir(dir)
        .args(args)
        .arg("-q")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Drained while it runs, so that a full pipe never stalls it.
    let drain = |mut r: Box<dyn std::io::Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let (out, err) = (drain(Box::new(child.stdout.take().unwrap())), drain(Box::new(child.stderr.take().unwrap())));
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Some(Output { status, stdout: out.join().unwrap(), stderr: err.join().unwrap() })
}

fn ok(dir: &Path, args: &[&str]) -> String {
    let o = run_for(dir, args, Duration::from_secs(120)).expect("ran too long");
    assert!(o.status.success(), "pipeline {args:?} failed:\n{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Runs `args`, which must be refused quickly with exit code 1 or 2 (an error, not a
/// signal, not success); returns the message.
fn refused(dir: &Path, args: &[&str]) -> String {
    let o = run_for(dir, args, Duration::from_secs(30)).unwrap_or_else(|| panic!("pipeline {args:?} ran for 30 s"));
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(matches!(o.status.code(), Some(1 | 2)), "pipeline {args:?} ended with {:?}:\n{e}", o.status);
    e
}

/// Every file under `dir`, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd {
            let p = e.unwrap().path();
            if p.is_dir() {
                v.extend(snapshot(&p));
            } else {
                v.push((p.clone(), std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    v.sort();
    v
}

fn frames_listed(dir: &Path) -> usize {
    let text = std::fs::read_to_string(dir.join("out/d/frames/sim.json")).unwrap();
    serde_json::from_str::<serde_json::Value>(&text).unwrap()["frames"].as_array().unwrap().len()
}

/// The line (1-based) of `pat` in `text`.
fn line_of(text: &str, pat: &str) -> usize {
    text[..text.find(pat).unwrap()].lines().count() + 1
}

/// `pipeline sim` on `DAM` with `from` replaced by `to`, which must be refused before
/// anything is written; the config's text and the message.
fn sim_refused(from: &str, to: &str) -> (String, String) {
    let text = dam(from, to);
    let d = dir_with(&text);
    let e = refused(d.path(), &["sim", "--until", "0.05"]);
    assert!(!d.path().join("out").exists(), "{to}: something was written");
    (text, e)
}

#[test]
fn non_finite_numbers_are_refused_naming_key_line_and_unit() {
    for (from, to, key, unit) in [
        ("[scenes.d.numerics]", "[scenes.d.physics]\ndensity = inf\n[scenes.d.numerics]", "scenes.d.physics.density", "kg/m^3"),
        ("[scenes.d.numerics]", "[scenes.d.physics]\nviscosity = inf\n[scenes.d.numerics]", "scenes.d.physics.viscosity", "m^2/s"),
        ("[scenes.d.numerics]", "[scenes.d.physics]\ngravity = [0.0, nan, -9.81]\n[scenes.d.numerics]", "scenes.d.physics.gravity[1]", "m/s^2"),
        ("end_time = 0.15", "end_time = inf", "scenes.d.end_time", "(s)"),
        ("spp = 1", "spp = 1\nexposure = inf", "render.exposure", "finite"),
        ("spp = 1", "spp = 1\nexposure = 1e39", "render.exposure", "3.4e38"),
        ("l0 = 0.01", "l0 = inf", "scenes.d.numerics.l0", "(m)"),
        ("dt = 1.5e-3", "dt = -inf", "scenes.d.numerics.dt", "(s)"),
    ] {
        let value = to.lines().find(|l| l.contains(key.rsplit('.').next().unwrap().split('[').next().unwrap())).unwrap();
        let (text, e) = sim_refused(from, to);
        let at = format!("{key} (line {}): must be a finite number", line_of(&text, value));
        assert!(e.contains(&at) && e.contains(unit), "{to}: {e}");
        // Only that key: an infinite l0 or dt is not reported as another key's error.
        assert_eq!(e.matches("scenes.d.").count() + e.matches("render.").count(), 1, "{to}: {e}");
    }
}

#[test]
fn work_or_memory_beyond_the_machine_is_refused_with_the_figures() {
    // Memory: the figure needed, and the machine's.
    for (config, what) in [
        (dam("width = 32\nheight = 24", "width = 200000\nheight = 200000\ndenoise = false"), "rendering an image of 200000 x 200000 px"),
        (dam("l0 = 0.01", "l0 = 1.0e-6"), "particles at numerics.l0 = 0.000001 m"),
        (
            dam("tank_length = 0.16\ntank_depth = 0.04\ntank_height = 0.1", "tank_length = 10.0\ntank_depth = 10.0\ntank_height = 10.0")
                .replacen("dt = 1.5e-3", "dt = 1.5e-3\nre_over_l0 = 1000.0", 1),
            "neighbour pairs within re = 1000 l0",
        ),
        (dam("grid_spacing = 0.5", "grid_spacing = 1.0e-4\nkernel_radius = 2.0"), "grid cells at mesh.grid_spacing = 0.0001 l0"),
    ] {
        let d = dir_with(&config);
        let e = refused(d.path(), &["all"]);
        assert!(e.contains(what) && e.contains("would need about") && e.contains("available (MemAvailable"), "{what}: {e}");
        assert!(!d.path().join("out/d/frames").exists(), "{what}: the simulation started");
    }
    // Work: 1e9 samples per pixel would run for days.
    let d = dir_with(&dam("spp = 1", "spp = 1000000000"));
    let e = refused(d.path(), &["all"]);
    assert!(e.contains("limits.paths_per_image") && e.contains("render.spp"), "{e}");
    assert!(!d.path().join("out/d/frames").exists());
    // The limit is the config's to raise.
    let d = dir_with(&dam("spp = 1", "spp = 4").replacen("[mesh]", "[limits]\npaths_per_image = 100.0\n[mesh]", 1));
    let e = refused(d.path(), &["render"]);
    assert!(e.contains("over limits.paths_per_image = 100"), "{e}");
    // A PLY header that declares 2^64 - 1 vertices.
    let d = dir_with(DAM);
    let ply = d.path().join("huge.ply");
    let header = format!(
        "ply\nformat binary_little_endian 1.0\nelement nothing {max}\nelement vertex {max}\nproperty float x\nproperty float y\nproperty float z\nend_header\n",
        max = u64::MAX
    );
    std::fs::write(&ply, header).unwrap();
    let e = refused(d.path(), &["render", "--mesh", "huge.ply"]);
    assert!(e.contains("huge.ply") && e.contains("1.84e19 vertices") && e.contains("would need about"), "{e}");
    assert!(!d.path().join("huge.png").exists());
}

#[test]
fn meshes_that_are_not_what_they_say_are_refused() {
    let d = dir_with(DAM);
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    for (body, want) in [
        ("0.07 0.02 0.02\nnan 0.02 0.02\n0.08 0.02 0.03\n3 0 1 2\n", "vertex 1 is at"),
        ("0.07 0.02 0.02\n0.09 0.02 0.02\n0.08 0.02 0.03\n3 0 -1 2\n", "vertex index -1"),
    ] {
        std::fs::write(d.path().join("bad.ply"), format!("{head}{body}")).unwrap();
        let e = refused(d.path(), &["render", "--mesh", "bad.ply"]);
        assert!(e.contains("bad.ply") && e.contains(want), "{want}: {e}");
        assert!(!d.path().join("bad.png").exists(), "{want}: an image was written");
    }
    // A header that declares no vertex and 2^64 - 1 elements of an unknown kind, with
    // nothing after it: refused, naming what it declares against what the file holds.
    std::fs::write(d.path().join("lie.ply"), "ply\nformat binary_little_endian 1.0\nelement junk 18446744073709551615\nend_header\n").unwrap();
    let e = refused(d.path(), &["render", "--mesh", "lie.ply"]);
    assert!(e.contains("lie.ply") && e.contains("18446744073709551615 `junk`") && e.contains("0 bytes"), "{e}");
    assert!(!d.path().join("lie.png").exists(), "an image was written");
    // The same mesh, valid, renders.
    std::fs::write(d.path().join("good.ply"), format!("{head}0.07 0.02 0.02\n0.09 0.02 0.02\n0.08 0.02 0.03\n3 0 1 2\n")).unwrap();
    ok(d.path(), &["render", "--mesh", "good.ply"]);
    assert!(d.path().join("good.png").exists());
}

/// An image wider than the denoiser takes (100,000 x 1) is refused before any work,
/// naming `render.width`, its line and the denoiser's limit; without the denoiser it renders.
#[test]
fn an_image_too_wide_for_the_denoiser_is_refused_before_it_renders() {
    let text = dam("width = 32\nheight = 24", "width = 100000\nheight = 1\ndenoise = true");
    let d = dir_with(&text);
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                element face 1\nproperty list uchar int vertex_indices\nend_header\n0.07 0.02 0.02\n0.09 0.02 0.02\n0.08 0.02 0.03\n3 0 1 2\n";
    std::fs::write(d.path().join("m.ply"), head).unwrap();
    let t0 = Instant::now();
    let e = refused(d.path(), &["render", "--mesh", "m.ply"]);
    assert!(e.contains(&format!("render.width (line {})", line_of(&text, "width = 100000"))) && e.contains("65536") && e.contains("render.denoise = false"), "{e}");
    assert!(t0.elapsed() < Duration::from_secs(10) && !d.path().join("m.png").exists(), "it rendered first");
    let d = dir_with(&dam("width = 32\nheight = 24", "width = 100000\nheight = 1\ndenoise = false"));
    std::fs::write(d.path().join("m.ply"), head).unwrap();
    ok(d.path(), &["render", "--mesh", "m.ply"]);
    assert!(d.path().join("m.png").exists());
}

#[test]
fn command_line_values_are_checked() {
    let d = dir_with(DAM);
    ok(d.path(), &["sim"]);
    let before = snapshot(&d.path().join("out/d/frames"));
    assert_eq!(frames_listed(d.path()), 7);
    for (args, want) in [
        (&["sim", "--until=-1"][..], "`-1` is not a finite number >= 0"),
        (&["sim", "--until", "nan"][..], "`nan` is not a finite number >= 0"),
        (&["bench", "sim", "--steps", "0"][..], "0 is not in 1.."),
        (&["bench", "mesh", "--repeat", "0"][..], "0 is not in 1.."),
        (&["mesh", "--frames", "0..=18446744073709551615"][..], "past the last frame number"),
        (&["compare", "--times-ms", "0,inf"][..], "`inf` is not a finite number >= 0"),
        (&["compare", "--video-fps", "0"][..], "not a frame rate"),
    ] {
        let e = refused(d.path(), args);
        assert!(e.contains(want), "{args:?}: {e}");
    }
    assert!(snapshot(&d.path().join("out/d/frames")) == before, "a refused command changed the frames");
}

/// Scene values that no run can do (a column taller than its tank, a tank thinner than a
/// neighbourhood, a negative settling time, a shift of half a spacing a step) are refused
/// before anything runs, naming the key and its line.
#[test]
fn scene_values_that_no_run_can_do_are_refused() {
    for (from, to, key, at) in [
        ("column_height = 0.08", "column_height = 0.2", "scenes.d.geometry.column_height", "column_height = 0.2"),
        ("tank_depth = 0.04", "tank_depth = 0.02", "scenes.d.geometry.tank_depth", "tank_depth = 0.02"),
        ("[scenes.d.numerics]", "[scenes.d.settle]\ntime = -0.1\nviscosity = 1e-4\n[scenes.d.numerics]", "scenes.d.settle.time", "time = -0.1"),
        ("dt = 1.5e-3", "dt = 1.5e-3\nshifting = { model = \"inverse_square\", strength = 0.5 }", "scenes.d.numerics.shifting.strength", "shifting = {"),
        ("dt = 1.5e-3", "dt = 1.5e-3\nshifting = { model = \"inverse_square_speed\", coefficient = 0.0 }", "scenes.d.numerics.shifting.coefficient", "shifting = {"),
        ("[scenes.d.numerics]", "[scenes.d.trapped_air]\nmodel = \"adiabatic\"\nperiod_steps = 2.0\n[scenes.d.numerics]", "scenes.d.trapped_air.period_steps", "period_steps = 2.0"),
    ] {
        let (text, e) = sim_refused(from, to);
        assert!(e.contains(&format!("{key} (line {})", line_of(&text, at))), "{to}: {e}");
    }
}

#[test]
fn nothing_already_written_is_lost() {
    let d = dir_with(DAM);
    ok(d.path(), &["sim"]);
    let frames = d.path().join("out/d/frames");
    let before = snapshot(&frames);
    // A config under which the first step blows up: the earlier run stays as it was.
    std::fs::write(d.path().join("pipeline.toml"), dam("dt = 1.5e-3", "dt = 1.5e-3\nmax_speed = 1.0e-6")).unwrap();
    let e = refused(d.path(), &["sim"]);
    assert!(e.contains("nothing was written") && e.contains("blow-up"), "{e}");
    assert!(snapshot(&frames) == before, "the failed run changed {}", frames.display());
    // A shorter run under the same settings rewrites its frames bit for bit and keeps the
    // later ones listed (its checkpoints are its own).
    std::fs::write(d.path().join("pipeline.toml"), DAM).unwrap();
    ok(d.path(), &["sim", "--until", "0.05"]);
    assert_eq!(frames_listed(d.path()), 7);
    let outputs = |v: Vec<(PathBuf, Vec<u8>)>| v.into_iter().filter(|(p, _)| !p.to_string_lossy().contains("checkpoint")).collect::<Vec<_>>();
    assert!(outputs(snapshot(&frames)) == outputs(before), "the frames changed");
    let log = ok(d.path(), &["all"]);
    assert!(log.contains("sim: up to date"), "{log}");
}

#[test]
fn messages_lead_with_the_cause_and_the_cheapest_fix() {
    let d = dir_with(DAM);
    ok(d.path(), &["sim"]);
    let frames = d.path().join("out/d/frames");
    // One damaged frame: what is wrong, then how to remake that frame alone.
    std::fs::write(frames.join("frame_000002.h5"), b"\x89HDF\r\n\x1a\n but not really").unwrap();
    let e = refused(d.path(), &["mesh"]);
    let first = e.lines().next().unwrap();
    assert!(first.contains("frame_000002.h5") && first.contains("do not match its seal"), "{e}");
    assert!(e.contains("pipeline sim --scene d --until 0.05") && e.contains("later frames are kept"), "{e}");
    // A full disk: said once, in one line, and no temporary file left.
    std::fs::remove_dir_all(&frames).unwrap();
    std::fs::create_dir_all(&frames).unwrap();
    std::os::unix::fs::symlink("/dev/full", frames.join("frame_000000.h5.tmp")).unwrap();
    let e = refused(d.path(), &["sim", "--until", "0"]);
    assert_eq!(e.matches("No space left on device").count(), 1, "{e}");
    assert_eq!(e.lines().filter(|l| l.starts_with("error")).count(), 1, "{e}");
    // (Listed, not read: reading the link would read /dev/full's endless zeros.)
    let left: Vec<_> = std::fs::read_dir(&frames).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    // A lock naming a live process that is no pipeline run (the PID was reused) is stale.
    let mut other = Command::new("sleep").arg("60").spawn().unwrap();
    let lock = d.path().join("out/d/.lock");
    for text in [format!("{}\n", other.id()), format!("pid {}\nstarted 1\nprogram /x/pipeline\ncommand pipeline sim\n", other.id())] {
        std::fs::write(&lock, text).unwrap();
        let log = ok(d.path(), &["sim", "--until", "0"]);
        assert!(log.contains("stale lock") && log.contains(&other.id().to_string()) && log.contains("sleep"), "{log}");
        assert!(!log.contains("another pipeline process"), "{log}");
    }
    other.kill().unwrap();
    other.wait().unwrap();
}

/// An open cavity is water only: an air or a film table with it is refused before anything
/// runs, naming the table and its line.
#[test]
fn an_open_cavity_with_air_or_film_is_refused() {
    let scene = |extra: &str| {
        format!(
            "default_scene = \"o\"\n[scenes.o]\nend_time = 0.01\nframe_rate = 1000.0\n[scenes.o.geometry]\nkind = \"bubble\"\nshape = \"open_cavity\"\ntank_width = 0.05\ntank_height = 0.045\nwater_depth = 0.02\nradius = 0.01\nfilm_thickness = 0.004\n[scenes.o.numerics]\nl0 = 0.004\ndt = 2.0e-4\n{extra}[scenes.o.cameras.side]\nposition = [0.025, -0.06, 0.033]\ntarget = [0.025, 0.025, 0.033]\n"
        )
    };
    for (extra, key, table) in [
        ("[scenes.o.air]\ndensity = 1.25\nspeed_of_sound = 340.0\nviscosity = 1.5e-5\n", "scenes.o.air", "[scenes.o.air]"),
        ("[scenes.o.film]\nmodel = \"paper\"\n", "scenes.o.film", "[scenes.o.film]"),
    ] {
        let text = scene(extra);
        let d = dir_with(&text);
        let e = refused(d.path(), &["sim", "--until", "0"]);
        assert!(!d.path().join("out").exists(), "{key}: something was written");
        assert!(e.contains("open cavity") && e.contains(&format!("{key} (line {})", line_of(&text, table))), "{key}: {e}");
    }
    // Without them it runs.
    let d = dir_with(&scene(""));
    ok(d.path(), &["sim", "--until", "0"]);
}

/// The spray's keys: a drag law of no known name is refused with its line and the nearest
/// name; a negative drop diameter, and spray on a scene without a rim film, with their keys
/// and lines.
#[test]
fn spray_keys_that_cannot_be_are_refused() {
    let spray = "[scenes.d.spray]\ndrag = \"stoke\"\n[scenes.d.spray.shedding]\nmodel = \"rim_rayleigh_taylor\"\n[scenes.d.numerics]";
    let (text, e) = sim_refused("[scenes.d.numerics]", spray);
    assert!(e.contains("stoke") && e.contains(&format!("line {}", line_of(&text, "drag = "))) && e.contains("did you mean `stokes`?"), "{e}");
    let spray = "[scenes.d.spray.shedding]\nmodel = \"rim_rayleigh_taylor\"\nmin_diameter = -1e-5\n[scenes.d.numerics]";
    let (text, e) = sim_refused("[scenes.d.numerics]", spray);
    let key = format!("scenes.d.spray.shedding.min_diameter (line {})", line_of(&text, "min_diameter"));
    assert!(e.contains(&key) && e.contains("(0, 1e-3) m"), "{e}");
    assert!(e.contains(&format!("scenes.d.spray (line {})", line_of(&text, "[scenes.d.spray.shedding]"))) && e.contains("model = \"rim\""), "{e}");
}
