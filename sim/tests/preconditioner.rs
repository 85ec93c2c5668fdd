//! The two-level preconditioner ([`sim::numerics::deflation`]) against Jacobi on a dam break in
//! motion: both solve the water's PPE to the same tolerance, so after many steps the
//! pressures and positions agree to within what that tolerance leaves, and the two-level
//! solve takes far fewer iterations.

use sim::params::{Numerics, Preconditioner};
use sim::scenes::{DamBreak, Geometry};
use sim::{SceneSpec, Simulation};

const L0: f64 = 0.004; // m

fn dam_break(preconditioner: Preconditioner) -> Simulation {
    let mut numerics = Numerics::with_defaults(L0, 5e-4);
    numerics.ppe.preconditioner = preconditioner;
    let spec = SceneSpec {
        geometry: Geometry::DamBreak(DamBreak { column_width: 0.06, column_height: 0.1, tank_length: 0.16, tank_depth: 0.06, tank_height: 0.12 }),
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

#[test]
fn two_level_gives_jacobis_flow_in_fewer_iterations() {
    let mut jacobi = dam_break(Preconditioner::Jacobi);
    let mut two_level = dam_break(Preconditioner::TwoLevel { aggregate: 4.0, min_rows: 0 });
    for _ in 0..40 {
        jacobi.step().unwrap();
        two_level.step().unwrap();
    }
    let (a, b) = (&jacobi.state.particles, &two_level.state.particles);
    assert_eq!(a.len(), b.len());
    let p_max = a.pressure.iter().cloned().fold(0.0, f64::max);
    let dp = a.pressure.iter().zip(&b.pressure).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let dr = a.position.iter().zip(&b.position).map(|(x, y)| x.distance(*y)).fold(0.0, f64::max);
    // The column has fallen: the flow is not the still start.
    let u_max = a.velocity.iter().map(|u| u.length()).fold(0.0, f64::max);
    assert!(u_max > 0.3, "largest speed {u_max} m/s");
    assert!(dp < 1e-5 * p_max, "pressures differ by {dp} Pa (largest {p_max} Pa)");
    assert!(dr < 1e-6 * L0, "positions differ by {dr} m");
    let (ij, it) = (jacobi.state.solves.iterations, two_level.state.solves.iterations);
    assert!(2 * it < ij, "two-level {it} iterations, Jacobi {ij}");
}
