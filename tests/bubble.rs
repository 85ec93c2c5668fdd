//! The paper's model on `bubble_coarse` (l0 = 2 mm, the shipped config), run by the real
//! binary: the film opens and goes, nothing blows up, the water is all accounted for, and
//! the interior water keeps its number density.

use std::process::Command;

use glam::DVec3;
use sim::grid::Neighbours;
use sim::kernel::{lattice_constants, weight};

/// Runs the real binary's `sim` stage on `scene` of the shipped config in a fresh folder;
/// returns the folder (kept alive), the scene's output folder and its events.json.
fn run_sim(scene: &str) -> (tempfile::TempDir, std::path::PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_pipeline"))
        .current_dir(dir.path())
        .args(["sim", "--scene", scene, "-q", "--config", config])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "the simulation of {scene} failed:\n{log}");
    let root = dir.path().join("out").join(scene);
    let events: serde_json::Value = serde_json::from_slice(&std::fs::read(root.join("events.json")).unwrap()).unwrap();
    (dir, root, events)
}

#[test]
fn bubble_coarse_ruptures_and_keeps_its_water() {
    let (_dir, root, events) = run_sim("bubble_coarse");
    let e = &events["events_s"];
    for key in ["first_bond_broken", "hole_opened", "film_gone"] {
        assert!(e[key].as_f64().is_some(), "event `{key}` did not happen: {e}");
    }
    assert!(e["hole_opened"].as_f64() < e["film_gone"].as_f64());

    let frames: Vec<_> = (0..=300).step_by(50).map(|k| sim::frame::read(&root.join(format!("frames/frame_{k:06}.h5"))).unwrap()).collect();
    let water = |f: &sim::frame::Frame| f.kind.iter().filter(|&&k| k <= 2).count();
    let first = &frames[0];
    assert!(first.kind.contains(&2) && first.kind.contains(&3), "the scene starts with film and air");
    for f in &frames {
        assert_eq!(water(f), water(first), "water particles at t = {} s", f.meta.time);
        assert!(f.position.iter().flatten().all(|v| v.is_finite()));
        assert!(f.pressure.as_ref().unwrap().iter().all(|v| v.is_finite()));
    }
    let last = frames.last().unwrap();
    let film = last.kind.iter().filter(|&&k| k == 2).count();
    let film0 = first.kind.iter().filter(|&&k| k == 2).count();
    assert!((film as f64) < 0.01 * film0 as f64, "film left: {film} of {film0}");

    // Interior water keeps n0: the mean number density (air not counted) of the water
    // particles classified interior is within 1% of the lattice's n0.
    let l0 = last.meta.l0;
    let re = 3.1 * l0;
    let (n0, _) = lattice_constants(l0, re, 3);
    let pos: Vec<DVec3> = last.position.iter().map(|p| DVec3::from_array(*p)).collect();
    let nb = Neighbours::build(&pos, re, |i| last.kind[i] == 0);
    let (mut sum, mut count) = (0.0, 0usize);
    for i in (0..pos.len()).filter(|&i| last.kind[i] == 0) {
        let (idx, dist) = nb.of(i);
        sum += idx.iter().zip(dist).filter(|(&j, _)| last.kind[j as usize] != 3).map(|(_, &d)| weight(d, re)).sum::<f64>();
        count += 1;
    }
    let mean = sum / count as f64;
    assert!((mean / n0 - 1.0).abs() < 0.01, "interior n = {mean}, n0 = {n0}");
}

/// The thin film on `bubble_real_film_coarse`: the film particles are 1/200 of a
/// water particle's mass and the pressure solve stays stable; the hole opens and the film
/// goes far sooner than the paper's model on the same scene (32.8 and 52.1 ms); every water
/// particle is kept, and every film particle is still film or was removed (absorbed into
/// the water it landed on, or spray).
#[test]
fn bubble_real_film_coarse_opens_fast_and_keeps_its_water() {
    let (_dir, root, events) = run_sim("bubble_real_film_coarse");
    let e = &events["events_s"];
    let t = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("event `{k}` did not happen: {e}"));
    assert!(t("hole_opened") < 0.005, "{e}");
    assert!(t("hole_at_water_line") < 0.03, "{e}");
    assert!(t("film_gone") < 0.03, "{e}");
    let absorbed = (events["counters"]["film_absorbed"].as_u64().unwrap() + events["counters"]["film_spray"].as_u64().unwrap()) as usize;
    let first = sim::frame::read(&root.join("frames/frame_000000.h5")).unwrap();
    let last = sim::frame::read(&root.join("frames/frame_000300.h5")).unwrap();
    let count = |f: &sim::frame::Frame, codes: &[u8]| f.kind.iter().filter(|k| codes.contains(k)).count();
    assert_eq!(count(&last, &[2]) + absorbed, count(&first, &[2]), "film particles unaccounted for");
    assert_eq!(count(&last, &[0, 1]), count(&first, &[0, 1]), "water particles were lost or made");
    assert!(last.position.iter().flatten().all(|v| v.is_finite()));
    assert!(last.pressure.as_ref().unwrap().iter().all(|v| v.is_finite()));
}
