//! Still water in a closed tank, one step from the lattice at rest: the pressure the
//! projection gives against the hydrostatic `rho g (H - l0/2 - z)` (the atmosphere on the
//! top particles' centres, since the first step has no pressure to extrapolate to the
//! surface from), and the velocity it leaves against the `g dt` the step adds. With the
//! paper's walls the dummy layers are missing from the pressure gradient and the wall's
//! own PPE row is one-sided: the first step's pressure is well short of the weight; with
//! the mirrored walls (the Neumann condition pair by pair) and the centroid free surface
//! the still water stays still.

use sim::params::{FreeSurface, Numerics, WallPressure};
use sim::scenes::{DamBreak, Geometry};
use sim::{Kind, SceneSpec, Simulation};

const L0: f64 = 0.004; // m
const H: f64 = 0.04; // m
const DT: f64 = 9.0305e-4; // s
const G: f64 = 9.81; // m/s^2

fn tank(wall: WallPressure, surface: FreeSurface) -> Simulation {
    let mut numerics = Numerics::with_defaults(L0, DT);
    numerics.wall_pressure = wall;
    numerics.free_surface = surface;
    let spec = SceneSpec {
        geometry: Geometry::DamBreak(DamBreak { column_width: H, column_height: H, tank_length: H, tank_depth: H, tank_height: H + 2.0 * L0 }),
        physics: Default::default(),
        numerics,
        surface_tension: None,
        air: None,
        film: None,
        spray: None,
        trapped_air: None,
        settle: None,
    };
    Simulation::new(spec).unwrap()
}

/// After one step: the largest relative error of the interior water's pressure against
/// `rho g (H - l0/2 - z)` and the largest interior speed over `g dt`, below the top two
/// layers (the surface's own error is the surface model's).
fn first_step(wall: WallPressure, surface: FreeSurface) -> (f64, f64) {
    let mut s = tank(wall, surface);
    s.step().unwrap();
    let p = &s.state.particles;
    let (mut e, mut u) = (0.0f64, 0.0f64);
    for i in (0..p.len()).filter(|&i| p.kind[i].is_water() && p.position[i].z < H - 2.0 * L0) {
        let want = 1000.0 * G * (H - 0.5 * L0 - p.position[i].z);
        e = e.max((p.pressure[i] - want).abs() / want);
        u = u.max(p.velocity[i].length() / (G * DT));
    }
    (e, u)
}

#[test]
fn mirrored_walls_and_the_centroid_surface_hold_still_water() {
    let (e, u) = first_step(WallPressure::Mirrored, FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() });
    assert!(e < 0.03, "pressure off the hydrostatic by {e:.4} (relative)");
    assert!(u < 0.03, "interior speed {u:.4} g dt");
}

#[test]
fn the_papers_walls_leave_the_weight_unbalanced() {
    let (e, u) = first_step(WallPressure::Solved, FreeSurface::NumberDensity);
    assert!(e > 0.2 && u > 0.2, "pressure error {e:.3}, speed {u:.3} g dt: the one-sided walls should show");
}

/// On a flat lattice surface eq. (3) marks the top two layers; the centroid test only
/// the top one.
#[test]
fn the_centroid_test_marks_one_layer_of_a_flat_surface() {
    for (surface, layers) in [(FreeSurface::NumberDensity, 2.0), (FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() }, 1.0)] {
        let mut s = tank(WallPressure::Mirrored, surface);
        s.step().unwrap();
        let p = &s.state.particles;
        let marked = (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface).count() as f64;
        let per_layer = (H / L0).powi(2);
        assert!((marked / per_layer - layers).abs() < 0.1, "{surface:?}: {marked} surface particles, {per_layer} per layer");
    }
}
