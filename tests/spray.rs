//! The spray of `bubble_video_coarse` (the shipped config, l0 = 2 mm), run by the real binary
//! to the end of its burst: the rim sheds drops, and the film's mass is kept from film to rim
//! to drops to water in every frame.

use std::process::Command;

/// The film's mass account of a frame (kg): what is left of film and rim, the drops in
/// flight, and what reached the water or left the tank.
fn account(f: &sim::output::frame::Frame, rho: f64) -> (f64, f64) {
    let film = f.film.as_ref().expect("a rim film's frame carries its mass");
    let d = f.drops.as_ref().expect("a frame of a scene with spray carries its drops");
    let left: f64 = film.mass.iter().sum();
    let flying: f64 = d.diameter.iter().map(|&x| sim::state::drops::drop_mass(x, rho)).sum();
    (left + flying + d.film_mass_to_water + d.drop_mass_to_water + d.drop_mass_left, d.film_mass_start)
}

#[test]
fn the_films_mass_goes_to_rim_drops_and_water_and_none_is_lost() {
    let dir = tempfile::tempdir().unwrap();
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_pipeline"))
        .current_dir(dir.path())
        .args(["sim", "--scene", "bubble_video_coarse", "-q", "--config", config, "--until", "0.012"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let root = dir.path().join("out/bubble_video_coarse");
    let mut flying_max = 0;
    let mut k = 0;
    while let Ok(f) = sim::output::frame::read(&root.join(format!("frames/frame_{k:06}.h5"))) {
        let (sum, start) = account(&f, 1000.0);
        assert!(start > 0.0);
        assert!((sum / start - 1.0).abs() < 1e-9, "frame {k} (t = {} s): film + rim + drops + water = {sum} kg against {start} kg at t = 0", f.meta.time);
        let d = f.drops.as_ref().unwrap();
        assert!(d.diameter.iter().all(|&x| x > 0.0 && x < 2e-3));
        flying_max = flying_max.max(d.diameter.len());
        k += 1;
    }
    assert_eq!(k, 61, "frames 0..=60 at 5000 per second");
    assert!(flying_max > 20, "the rim sheds drops: at most {flying_max} in flight at once");
    let events: serde_json::Value = serde_json::from_slice(&std::fs::read(root.join("events.json")).unwrap()).unwrap();
    let s = &events["spray"];
    let shed = s["drops_shed"].as_u64().unwrap();
    assert!(shed > 50, "{s}");
    // The drops' mean diameter against Lhuissier & Villermaux's R^{3/8} h^{5/8}: within a
    // factor of 2 (the bound); the sizes are drawn around the local form of it.
    let ratio = s["lhuissier_villermaux"]["ours_over_scaling"].as_f64().unwrap();
    assert!((0.5..2.0).contains(&ratio), "mean over the scaling: {ratio}");
    assert!(s["film_mass_kg"]["account_error"].as_f64().unwrap().abs() < 1e-9);
}
