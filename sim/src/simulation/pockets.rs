//! The trapped air through whole steps: a bubble in a drop of water, with and without it.

use glam::DVec3;

use super::Simulation;
use crate::models::free_surface::FreeSurface;
use crate::models::surface_tension::SurfaceTensionMethod;
use crate::models::trapped_air::grid::EmptySpace;
use crate::models::trapped_air::tests::ball_with_hole;
use crate::models::trapped_air::TrappedAir;
use crate::params::{Numerics, Physics, SceneSpec, SurfaceTension};
use crate::scenes::{Drop, Geometry};

const L0: f64 = 1e-3; // m

/// A bubble of radius 2.2 l0 in a drop of radius 7 l0, no gravity, with the pressure-jump
/// tension; its pocket's volume and the pockets closed after `steps` steps.
fn bubble(trapped: bool, steps: usize) -> (Option<f64>, Option<f64>, u64) {
    let spec = SceneSpec {
        geometry: Geometry::Drop(Drop { radius: 7.0 * L0 }),
        physics: Physics { density: 1000.0, viscosity: 1e-6, gravity: [0.0; 3] },
        numerics: Numerics { free_surface: FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() }, ..Numerics::with_defaults(L0, 1e-4) },
        surface_tension: Some(SurfaceTension { model: SurfaceTensionMethod::PressureJump, sigma: 0.0727, curvature_radius: 3.1, surface_depth: 0.8, curvature_average: true, curvature_fit: Default::default(), curvature_sharpen: false }),
        air: None,
        film: None,
        spray: None,
        trapped_air: trapped.then_some(TrappedAir::Adiabatic { ambient_pressure: 101_325.0, gamma: 1.4, period_steps: 20.0 }),
        settle: None,
    };
    let mut s = Simulation::with_particles(spec, ball_with_hole(7.0 * L0, 2.2 * L0, DVec3::ZERO)).unwrap();
    let volume = |s: &Simulation| {
        let p = &s.state.particles;
        EmptySpace::find(&p.position, &p.kind, L0, None).pockets.first().map(|q| q.volume)
    };
    let v0 = volume(&s);
    for _ in 0..steps {
        s.step().unwrap();
    }
    (v0, volume(&s), s.state.counters.pockets_closed)
}

/// Without gas the bubble's water closes in on it (the density deficit around the hole
/// and its Laplace pressure, `2 sigma / R` = 66 Pa, pull it shut); with the trapped air
/// the bubble keeps its volume: its gas closes at the Laplace pressure that holds it.
#[test]
fn trapped_air_holds_a_bubble_open() {
    let steps = 150; // 15 ms, 1.6 capillary times sqrt(rho R^3 / sigma)
    let (v0, empty, closed) = bubble(false, steps);
    let v0 = v0.expect("the bubble is a pocket at the start");
    assert_eq!(closed, 0, "no gas without the model");
    let empty = empty.unwrap_or(0.0);
    eprintln!("without gas: {:.3} of the volume", empty / v0);
    assert!(empty < 0.5 * v0, "without gas the bubble kept {:.2} of its volume", empty / v0);
    let (_, held, closed) = bubble(true, steps);
    assert_eq!(closed, 1, "one pocket closed");
    let held = held.expect("the bubble is still there");
    eprintln!("with gas: {:.3} of the volume", held / v0);
    assert!((held / v0 - 1.0).abs() < 0.25, "with gas the bubble kept {:.2} of its volume", held / v0);
}
