//! The rim-driven film (`sim::models::film::rim`) on the floating bubble of the shipped video
//! scenes: held intact (`bubble_video_coarse`, l0 = 2 mm), the cap and the water around it stay at
//! rest (the Young-Laplace equilibrium with the air at the cap's Laplace pressure), and at
//! l0 = 1 mm (`bubble_video`) the water at its foot stays put; with a
//! hole at the apex (`bubble_video`, l0 = 1 mm), one hole grows concentrically to the
//! water line and its rim runs down the dome at Taylor-Culick's
//! `V = sqrt(2 sigma / (rho h_film))` (Taylor 1959; Culick 1960;
//! ../shared/reference/README.md): its arc speed within 5%, its arrival at the water line
//! within 10% of the time the rim needs at `V` from where it was first seen.

use pipeline::config::Config;
use sim::models::film::{FilmSpec, Rupture};
use sim::{Kind, SceneSpec, Simulation};

fn video(scene: &str, rupture: Option<Rupture>) -> SceneSpec {
    let config = Config::load(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml").as_ref()).unwrap();
    let (_, scene) = config.scene(Some(scene)).unwrap();
    let mut spec = scene.spec();
    let Some(FilmSpec::Rim(rim)) = &mut spec.film else { panic!("the video's scenes have the rim film") };
    rim.rupture = rupture;
    spec
}

fn rms_speed(s: &Simulation, kind: impl Fn(Kind) -> bool) -> f64 {
    let p = &s.state.particles;
    let (sum, n) = p.velocity.iter().zip(&p.kind).filter(|(_, k)| kind(**k)).fold((0.0, 0usize), |(s, n), (u, _)| (s + u.length_squared(), n + 1));
    (sum / n.max(1) as f64).sqrt()
}

#[test]
fn intact_floating_cap_stays_at_rest_for_5_ms() {
    let mut s = Simulation::new(video("bubble_video_coarse", None)).unwrap();
    let (film0, bonds0) = (s.state.particles.kind.iter().filter(|k| **k == Kind::Film).count(), s.state.bonds.count());
    let (mut water_rms, mut film_rms) = (0.0f64, 0.0f64);
    while s.state.clock.time < 5e-3 - 1e-9 {
        s.step().unwrap();
        water_rms = water_rms.max(rms_speed(&s, |k| k.is_water() && k != Kind::Film));
        film_rms = film_rms.max(rms_speed(&s, |k| k == Kind::Film));
    }
    assert!(water_rms < 0.02, "the water's rms speed reached {water_rms} m/s");
    assert!(film_rms < 0.02, "the film's rms speed reached {film_rms} m/s");
    assert_eq!(s.state.particles.kind.iter().filter(|k| **k == Kind::Film).count(), film0, "film particles changed");
    assert_eq!(s.state.bonds.count(), bonds0, "bonds changed");
    assert!(s.state.events.hole_opened.is_none(), "a hole opened: {:?}", s.state.events);
}

/// bubble_video's intact cap at its own l0 = 1 mm holds the water at its foot
/// (sim::models::pressure::held_film): after 4 ms the free-surface water within 1 mm of the
/// foot's radius sinks at 11 mm/s on average (the pool's surface away from the bubble at 5,
/// settling from its lattice); with `film.foot = "free"` it falls at 56 mm/s, the cavity
/// collapsing from t = 0 as if the film were gone.
#[test]
fn intact_floating_cap_holds_its_foot_at_1_mm() {
    let spec = video("bubble_video", None);
    let sim::Geometry::Bubble(b) = &spec.geometry else { panic!("a bubble scene") };
    let (axis, foot) = (b.axis(), b.profile().unwrap().foot_radius);
    let mut s = Simulation::new(spec).unwrap();
    while s.state.clock.time < 4e-3 - 1e-9 {
        s.step().unwrap();
    }
    let p = &s.state.particles;
    let band: Vec<f64> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Surface && ((p.position[i].x - axis.x).hypot(p.position[i].y - axis.y) - foot).abs() < 1e-3)
        .map(|i| p.velocity[i].z)
        .collect();
    assert!(band.len() > 100, "{} surface particles at the foot", band.len());
    let w = band.iter().sum::<f64>() / band.len() as f64;
    assert!(w.abs() < 0.02, "the water at the foot ({:.1} mm from the axis) moves at {:.1} mm/s after 4 ms", foot * 1e3, w * 1e3);
}

#[test]
fn apex_hole_runs_down_the_dome_at_taylor_culick() {
    // At the video scene's l0 = 1 mm (the coarse dome is seven particles from apex to
    // foot), over 15 mm of water instead of 30: the cavity is 2 mm deep.
    let mut spec = video("bubble_video", Some(Rupture { time: 0.0, polar_deg: 0.0, azimuth_deg: 0.0, radius: 3.0 }));
    let sim::Geometry::Bubble(b) = &mut spec.geometry else { panic!("a bubble scene") };
    b.water_depth = 0.015;
    b.tank_height = 0.045;
    let dome = spec.geometry.dome().unwrap();
    let (h, l0) = (spec.film.as_ref().unwrap().thickness().unwrap(), spec.numerics.l0);
    let v_tc = (2.0 * spec.surface_tension.as_ref().unwrap().sigma / (spec.physics.density * h)).sqrt();
    let frame = 2e-4; // s: a frame at the video's 5,000 fps, as the sim stage lands on them
    let mut s = Simulation::new(spec).unwrap();
    let water0 = s.state.particles.kind.iter().filter(|k| matches!(k, Kind::Water | Kind::Surface)).count();
    // Frame by frame, as the sim stage runs it: the adaptive step keeps the rim within its
    // CFL limit (its largest step, 0.2 ms, would carry the rim 0.36 l0 a step).
    while s.state.events.hole_at_water_line.is_none() && s.state.clock.time < 0.02 {
        s.advance_to(s.state.clock.time + frame).unwrap();
        assert!(s.state.events.most_holes <= 1, "{} holes at t = {} s", s.state.events.most_holes, s.state.clock.time);
    }
    let e = &s.state.events;
    let arrival = e.hole_at_water_line.unwrap_or_else(|| panic!("the hole did not reach the water line by {} s", s.state.clock.time));
    // The edge is at the water line when the rim is 1.5 l0 of arc above the foot
    // (sim::state::events): from where the rim was first seen, at Taylor-Culick's speed.
    let [t0, s0] = e.rim_growth[0];
    let expected = t0 + (dome.radius * dome.water_line - 1.5 * l0 - s0) / v_tc;
    assert!((arrival / expected - 1.0).abs() < 0.10, "the edge at the water line at {arrival} s, at Taylor-Culick's speed {expected} s");
    let speed = e.edge_arc_speed(l0).unwrap();
    eprintln!("apex hole: rim from {s0} m at {t0} s, at the water line {arrival} s (Taylor-Culick {expected} s), arc speed {speed} m/s (V = {v_tc} m/s)");
    assert!((speed / v_tc - 1.0).abs() < 0.05, "the rim's arc speed {speed} m/s against Taylor-Culick {v_tc} m/s");
    let water = s.state.particles.kind.iter().filter(|k| matches!(k, Kind::Water | Kind::Surface)).count();
    assert_eq!(water, water0, "the water's particles are kept");
}
