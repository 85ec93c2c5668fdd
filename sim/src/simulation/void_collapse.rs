//! A void closing under surface tension: the water below the atmosphere's pressure
//! (`numerics.pressure_floor`) against the incompressible collapse of a spherical shell.

use glam::DVec3;

use super::Simulation;
use crate::models::free_surface::FreeSurface;
use crate::models::surface_tension::SurfaceTensionMethod;
use crate::models::trapped_air::tests::ball_with_hole;
use crate::params::{Numerics, Physics, SceneSpec, SurfaceTension};
use crate::scenes::{Drop, Geometry};

const L0: f64 = 1e-3; // m
const SIGMA: f64 = 0.0727; // N/m
const RHO: f64 = 1000.0; // kg/m^3

/// The inner radius (m) at time `t` (s) of a spherical shell of water, inner radius `r1`
/// and outer `r2` (m) at rest at t = 0, no gravity, the void empty, both surfaces held by
/// the tension `SIGMA`: potential flow `phi = -A / r` (A = R1^2 dR1/dt), unsteady Bernoulli
/// between the surfaces, whose pressures are `-2 sigma / R1` and `2 sigma / R2`
/// (Young-Laplace), and the shell's volume kept (Rayleigh 1917's collapse in a drop).
fn shell_inner_radius(r1: f64, r2: f64, t: f64) -> f64 {
    let c = r2.powi(3) - r1.powi(3);
    let (mut r, mut a) = (r1, 0.0f64);
    let n = 20_000;
    let h = t / n as f64;
    let rate = |r: f64, a: f64| {
        let r2 = (r.powi(3) + c).cbrt();
        let da = (0.5 * (a * a / r2.powi(4) - a * a / r.powi(4)) + 2.0 * SIGMA * (1.0 / r + 1.0 / r2) / RHO) / (1.0 / r2 - 1.0 / r);
        (a / (r * r), da)
    };
    for _ in 0..n {
        // Midpoint rule.
        let (dr, da) = rate(r, a);
        let (dr, da) = rate(r + 0.5 * h * dr, a + 0.5 * h * da);
        r += h * dr;
        a += h * da;
    }
    r
}

/// A void of radius 4 l0 in a drop of 10 l0 (no gravity, the pressure-jump tension, the
/// shipped quadric fit and its average), run `steps` steps of 0.1 ms: how far (m) the
/// particles that started on the void's surface have moved in towards its centre, on
/// their mean.
fn void_closes_by(floor: f64, steps: usize) -> f64 {
    let spec = SceneSpec {
        geometry: Geometry::Drop(Drop { radius: 10.0 * L0 }),
        physics: Physics { density: RHO, viscosity: 1e-6, gravity: [0.0; 3] },
        numerics: Numerics { free_surface: FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() }, pressure_floor: floor, ..Numerics::with_defaults(L0, 1e-4) },
        surface_tension: Some(SurfaceTension { model: SurfaceTensionMethod::PressureJump, sigma: SIGMA, curvature_radius: 3.1, surface_depth: 0.8, curvature_average: true, curvature_fit: Default::default(), curvature_sharpen: false }),
        air: None,
        film: None,
        spray: None,
        trapped_air: None,
        settle: None,
    };
    let mut s = Simulation::with_particles(spec, ball_with_hole(10.0 * L0, 4.0 * L0, DVec3::ZERO)).unwrap();
    let inner: Vec<usize> = (0..s.state.particles.len()).filter(|&i| s.state.particles.position[i].length() < 5.0 * L0).collect();
    let mean_r = |s: &Simulation| inner.iter().map(|&i| s.state.particles.position[i].length()).sum::<f64>() / inner.len() as f64;
    let r0 = mean_r(&s);
    for _ in 0..steps {
        s.step().unwrap();
    }
    r0 - mean_r(&s)
}

/// With the water free to go below the atmosphere's pressure (the floor a vacuum's), the
/// void's surface moves in over 8 ms as the shell's potential flow says, within 25%
/// (measured 0.66 mm against 0.77); held at the atmosphere's (the paper's floor of zero),
/// the water beside the void cannot take the suction `2 sigma / R` = 36 Pa that the tension
/// puts on its surface, all of that suction falls across its first layer, and the void
/// closes more than 30% faster (measured 1.14 mm).
#[test]
fn a_void_closes_as_the_shell_collapse_says() {
    let steps = 80;
    let t = steps as f64 * 1e-4;
    let want = 4.0 * L0 - shell_inner_radius(4.0 * L0, 10.0 * L0, t);
    let vacuum = void_closes_by(-101_325.0, steps);
    let zero = void_closes_by(0.0, steps);
    eprintln!("void's surface in by {:.3} mm with the floor at a vacuum, {:.3} mm at zero; the shell's flow {:.3} mm", vacuum * 1e3, zero * 1e3, want * 1e3);
    assert!((vacuum / want - 1.0).abs() < 0.25, "floor at a vacuum: in by {:.3} mm, the shell's flow {:.3} mm", vacuum * 1e3, want * 1e3);
    assert!(zero > 1.3 * want, "floor at zero: in by {:.3} mm, the shell's flow {:.3} mm", zero * 1e3, want * 1e3);
}
