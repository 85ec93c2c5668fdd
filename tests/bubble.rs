//! The paper's model on `bubble_coarse` (l0 = 2 mm, the shipped config), run by the real
//! binary: the film opens and goes, nothing blows up, the water is all accounted for, and
//! the interior water keeps its number density.

use std::process::Command;

use glam::DVec3;
use sim::numerics::grid::Neighbours;
use sim::numerics::kernel::{lattice_constants, weight};

/// Runs the real binary's `sim` stage on `scene` of the shipped config in a fresh folder;
/// returns the folder (kept alive), the scene's output folder and its events.json.
fn run_sim(scene: &str) -> (tempfile::TempDir, std::path::PathBuf, serde_json::Value) {
    run_sim_until(scene, None)
}

/// [`run_sim`] to `until` (s) instead of the scene's end.
fn run_sim_until(scene: &str, until: Option<f64>) -> (tempfile::TempDir, std::path::PathBuf, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml");
    let until = until.map(|t| t.to_string());
    let out = Command::new(env!("CARGO_BIN_EXE_pipeline"))
        .current_dir(dir.path())
        .args(["sim", "--scene", scene, "-q", "--config", config])
        .args(until.iter().flat_map(|t| ["--until", t.as_str()]))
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

    let frames: Vec<_> = (0..=300).step_by(50).map(|k| sim::output::frame::read(&root.join(format!("frames/frame_{k:06}.h5"))).unwrap()).collect();
    let water = |f: &sim::output::frame::Frame| f.kind.iter().filter(|&&k| k <= 2).count();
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
    let first = sim::output::frame::read(&root.join("frames/frame_000000.h5")).unwrap();
    let last = sim::output::frame::read(&root.join("frames/frame_000300.h5")).unwrap();
    let count = |f: &sim::output::frame::Frame, codes: &[u8]| f.kind.iter().filter(|k| codes.contains(k)).count();
    assert_eq!(count(&last, &[2]) + absorbed, count(&first, &[2]), "film particles unaccounted for");
    assert_eq!(count(&last, &[0, 1]), count(&first, &[0, 1]), "water particles were lost or made");
    assert!(last.position.iter().flatten().all(|v| v.is_finite()));
    assert!(last.pressure.as_ref().unwrap().iter().all(|v| v.is_finite()));
}

/// The video's scene at l0 = 2 mm (`bubble_video_coarse`, the rim film on the floating
/// cap, run by the real binary to 14 ms): one hole from its nucleation until the film is
/// gone; its rim at the water line and the film gone when the rim, at Taylor-Culick's
/// `V = sqrt(2 sigma / (rho h))` from where it was first seen, covers the arcs to the water
/// line on the near side and to the foot on the far side (within one spacing's run and 10%);
/// the film the rim has not reached at rest; the film's mass kept by the sweep (in the film
/// or in the drops its rim shed) until the rim reaches the water; every water particle kept.
#[test]
fn bubble_video_coarse_bursts_once_at_taylor_culick() {
    let config = pipeline::config::Config::load(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml").as_ref()).unwrap();
    let spec = config.scene(Some("bubble_video_coarse")).unwrap().1.spec();
    let Some(sim::models::film::FilmSpec::Rim(rim)) = &spec.film else { panic!("the video scene has the rim film") };
    let rupture = rim.rupture.clone().expect("the video scene's hole");
    let dome = spec.geometry.dome().unwrap();
    let l0 = spec.numerics.l0;
    let v_tc = (2.0 * spec.surface_tension.as_ref().unwrap().sigma / (spec.physics.density * rim.thickness)).sqrt();
    let (_dir, root, events) = run_sim_until("bubble_video_coarse", Some(0.014));
    let e = &events["events_s"];
    let t = |k: &str| e[k].as_f64().unwrap_or_else(|| panic!("event `{k}` did not happen: {e}"));
    assert_eq!(e["most_holes"].as_u64(), Some(1), "{e}");
    assert!(t("hole_opened") >= rupture.time && t("hole_opened") < rupture.time + 3.0 * spec.numerics.dt, "{e}");
    let [t0, s0] = [e["rim_growth"][0][0].as_f64().unwrap(), e["rim_growth"][0][1].as_f64().unwrap()];
    let theta_c = rupture.polar_deg.to_radians();
    let near = t0 + (dome.radius * (dome.water_line - theta_c) - 1.5 * l0 - s0) / v_tc;
    let far = t0 + (dome.radius * (dome.water_line + theta_c) - s0) / v_tc;
    let slack = |expected: f64| l0 / v_tc + 0.1 * (expected - t0);
    eprintln!("bubble_video_coarse: rim from {s0} m at {t0} s; at the water line {} s (expected {near}), film gone {} s (expected {far})", t("hole_at_water_line"), t("film_gone"));
    assert!((t("hole_at_water_line") - near).abs() < slack(near), "edge at the water line at {} s, expected {near} s", t("hole_at_water_line"));
    assert!((t("film_gone") - far).abs() < slack(far), "film gone at {} s, expected {far} s", t("film_gone"));

    let frames: Vec<_> = (0..=70).map(|k| sim::output::frame::read(&root.join(format!("frames/frame_{k:06}.h5"))).unwrap()).collect();
    let water = |f: &sim::output::frame::Frame| f.kind.iter().filter(|&&k| k <= 1).count();
    let mut swept_mass = None;
    for f in &frames {
        assert_eq!(water(f), water(&frames[0]), "water particles at t = {} s", f.meta.time);
        let film = f.film.as_ref().expect("the rim film's frames carry its mass");
        let intact = (0..f.kind.len()).filter(|&i| f.kind[i] == 2 && !film.rim[i]);
        let fastest = intact.map(|i| f.velocity.as_ref().unwrap()[i].iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
        assert!(fastest < 0.05, "intact film at {fastest} m/s at t = {} s", f.meta.time);
        // The film's mass, with what its rim shed as drops (sim::models::spray).
        let shed = f.drops.as_ref().map_or(0.0, |d| {
            d.diameter.iter().map(|&x| sim::state::drops::drop_mass(x, spec.physics.density)).sum::<f64>() + d.drop_mass_to_water + d.drop_mass_left
        });
        let mass: f64 = film.mass.iter().sum::<f64>() + shed;
        if f.meta.time > t0 && f.meta.time < t("hole_at_water_line") - 2.0 * spec.numerics.dt {
            let m0 = *swept_mass.get_or_insert(mass);
            assert!((mass / m0 - 1.0).abs() < 1e-9, "film mass {mass} kg against {m0} kg at t = {} s", f.meta.time);
        }
    }
    assert!(swept_mass.is_some(), "no frame between the hole and the water line");
}
