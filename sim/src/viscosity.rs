//! The viscous term `nu lap u` of eq. (2) on the water (film included), integrated by the
//! solver that `numerics.viscosity_solve` names:
//!
//! - `"explicit"` (the paper's, the default): `u* = u + dt nu lap u`, stable only for
//!   `dt <= lambda / (2 d nu)` (3.3e-4 s for the paper's nu = 0.0015 m^2/s at l0 = 1 mm);
//! - `"implicit"`: backward Euler, `(I - dt nu lap) u* = u + dt (other forces)`, one
//!   conjugate-gradient solve per component over the water: stable at any dt.
//!
//! The air's viscosity is always explicit (see the step's explicit forces).

use std::sync::Arc;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::free_surface::water_sees;
use crate::grid::Neighbours;
use crate::limits;
use crate::particles::Kind;
use crate::ppe;
use crate::simulation::Simulation;
use crate::system::{Laplacian, Rows};

/// Integration of the viscous term `nu lap u` of eq. (2), by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ViscositySolve {
    /// `u* = u + dt nu lap u` (the paper).
    #[default]
    Explicit,
    /// Backward Euler over the water.
    Implicit,
}

/// A viscosity solver.
pub trait ViscositySolver: Send + Sync + std::fmt::Debug {
    fn name(&self) -> &'static str;
    /// The explicit acceleration `nu lap u` (m/s^2) of each particle: the water's at its
    /// own viscosity (`nu_film` for film particles), zero elsewhere.
    fn explicit(&self, sim: &Simulation, nb: &Neighbours) -> Vec<DVec3>;
    /// After the explicit update of the velocities: the implicit part, if any.
    fn implicit(&self, _sim: &mut Simulation, _nb: &Neighbours) {}
    /// The largest stable time step (s) of this integration at viscosity `nu` (m^2/s).
    fn time_step_limit(&self, sim: &Simulation, nu: f64) -> f64;
}

/// The solver `choice` names.
pub fn build(choice: ViscositySolve) -> Arc<dyn ViscositySolver> {
    match choice {
        ViscositySolve::Explicit => Arc::new(Explicit),
        ViscositySolve::Implicit => Arc::new(Implicit),
    }
}

/// `u* = u + dt nu lap u`.
#[derive(Debug, Clone, Copy)]
pub struct Explicit;

impl ViscositySolver for Explicit {
    fn name(&self) -> &'static str {
        "explicit"
    }

    fn explicit(&self, sim: &Simulation, nb: &Neighbours) -> Vec<DVec3> {
        let p = &sim.particles;
        let nu_w = sim.spec.physics.viscosity;
        let nu_film = sim.spec.film.as_ref().and_then(|f| f.viscosity()).unwrap_or(nu_w);
        let mut acc = sim.ops.laplacian(nb, &p.kind, &p.velocity, Kind::is_water, water_sees);
        acc.par_iter_mut().zip(&p.kind).for_each(|(a, k)| *a *= if *k == Kind::Film { nu_film } else { nu_w });
        acc
    }

    fn time_step_limit(&self, sim: &Simulation, nu: f64) -> f64 {
        limits::viscous(sim.ops.lambda, sim.ops.dim, nu)
    }
}

/// Backward Euler: `(I - dt nu lap) u* = u`, the MPS Laplacian's matrix (symmetric, so the
/// same conjugate-gradient solver as the PPE serves), walls as known neighbours at rest,
/// one solve per component, at the water's viscosity.
#[derive(Debug, Clone, Copy)]
pub struct Implicit;

impl ViscositySolver for Implicit {
    fn name(&self) -> &'static str {
        "implicit"
    }

    fn explicit(&self, sim: &Simulation, _nb: &Neighbours) -> Vec<DVec3> {
        vec![DVec3::ZERO; sim.particles.len()]
    }

    fn implicit(&self, sim: &mut Simulation, nb: &Neighbours) {
        let nu = sim.spec.physics.viscosity;
        let p = &sim.particles;
        let ops = sim.ops;
        let c = sim.dt * nu * 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let water: Vec<bool> = p.kind.iter().map(|k| k.is_water()).collect();
        let rows = Rows::new(&water);
        let system = Laplacian {
            rows: &rows,
            pair: |i: usize, j: usize, d: f64| water_sees(p.kind[i], p.kind[j]).then(|| c * ops.kernel.w(d, ops.re)),
            own: |_| 1.0,
            rhs: |_, _| 0.0,
            known: None,
        };
        let (m, _) = system.assemble(nb);
        let (tol, max_it) = (sim.spec.numerics.ppe.tolerance, sim.spec.numerics.ppe.max_iterations);
        let mut solved = vec![DVec3::ZERO; rows.len()];
        for ax in 0..3 {
            let b: Vec<f64> = rows.of.iter().map(|&i| p.velocity[i as usize][ax]).collect();
            let mut x = b.clone();
            let st = ppe::pcg(&m, &b, &mut x, tol, max_it);
            sim.total_iterations += st.iterations as u64;
            for (v, xi) in solved.iter_mut().zip(&x) {
                v[ax] = *xi;
            }
        }
        let p = &mut sim.particles;
        for (&i, v) in rows.of.iter().zip(&solved) {
            p.velocity[i as usize] = *v;
        }
    }

    fn time_step_limit(&self, _sim: &Simulation, _nu: f64) -> f64 {
        f64::INFINITY
    }
}
