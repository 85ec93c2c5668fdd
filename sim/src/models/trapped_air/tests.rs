//! The pockets the grid finds. (What their gas does to a bubble in a drop is a test of the
//! step's: `crate::simulation::pockets`.)

use glam::DVec3;

use super::grid::EmptySpace;
use crate::particles::{Kind, Particles};

const L0: f64 = 1e-3; // m

/// A lattice ball of water of radius `radius` (m) about the origin, less the particles
/// within `hole` (m) of `at`.
pub(crate) fn ball_with_hole(radius: f64, hole: f64, at: DVec3) -> Particles {
    let mut p = Particles::default();
    let m = (radius / L0).ceil() as i64 + 1;
    for k in -m..=m {
        for j in -m..=m {
            for i in -m..=m {
                let x = DVec3::new(i as f64, j as f64, k as f64) * L0;
                if x.length() <= radius && x.distance(at) > hole {
                    p.push(x, Kind::Water);
                }
            }
        }
    }
    p
}

/// A hole inside the water is one pocket; the same hole opened to the outside is none, and
/// the lattice itself (no point farther than 0.87 l0 from a particle) holds none.
#[test]
fn a_closed_hole_is_a_pocket_and_an_open_one_is_not() {
    let closed = ball_with_hole(6.0 * L0, 2.2 * L0, DVec3::ZERO);
    let space = EmptySpace::find(&closed.position, &closed.kind, L0, None);
    assert_eq!(space.pockets.len(), 1, "{:?}", space.pockets);
    let q = &space.pockets[0];
    assert!(q.centre.length() < 0.05 * L0, "centre {:?}", q.centre);
    // The particles' surface lies half a spacing in from the hole's last removed site; the
    // pocket's cells lie at least 0.9 l0 from every centre: its volume lies between the
    // sphere of those cells and the hole's.
    let sphere = |r: f64| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (v, lo, hi) = (q.volume, sphere(2.2 * L0 - 1.5 * L0), sphere(2.2 * L0));
    assert!(v > lo && v < hi, "volume {v:.3e} m^3 outside ({lo:.3e}, {hi:.3e})");

    let open = ball_with_hole(6.0 * L0, 2.2 * L0, DVec3::new(0.0, 0.0, 4.5 * L0));
    let space = EmptySpace::find(&open.position, &open.kind, L0, None);
    assert!(space.pockets.is_empty(), "{:?}", space.pockets);
    let full = ball_with_hole(6.0 * L0, 0.0, DVec3::splat(1e3));
    assert!(EmptySpace::find(&full.position, &full.kind, L0, None).pockets.is_empty());
}
