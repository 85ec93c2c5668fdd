//! The viscous term `nu lap u` of eq. (2) on the water (film included), integrated by the
//! solver that `numerics.viscosity_solve` names:
//!
//! - `"explicit"` (the paper's, the default): `u* = u + dt nu lap u`, stable only for
//!   `dt <= lambda / (2 d nu)` (3.3e-4 s for the paper's nu = 0.0015 m^2/s at l0 = 1 mm);
//! - `"implicit"`: backward Euler, `(I - dt nu lap) u* = u + dt (other forces)`, one
//!   conjugate-gradient solve per component over the water: stable at any dt.
//!
//! The air's viscosity is always explicit (see the step's explicit forces).


use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::models::free_surface::water_sees;
use crate::numerics::grid::Neighbours;
use crate::numerics::limits;
use crate::numerics::operators::Operators;
use crate::numerics::ppe::{self, Ppe};
use crate::numerics::system::{Laplacian, Rows};
use crate::particles::Kind;
use crate::particles::Particles;
use crate::state::Solves;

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
    fn explicit(&self, p: &Particles, nb: &Neighbours) -> Vec<DVec3>;
    /// After the explicit update of the velocities, a step of `dt` (s): the implicit part,
    /// if any, its solves' iterations booked in `solves`.
    fn implicit(&self, _p: &mut Particles, _nb: &Neighbours, _dt: f64, _solves: &mut Solves) {}
    /// The largest stable time step (s) of this integration at viscosity `nu` (m^2/s).
    fn time_step_limit(&self, nu: f64) -> f64;
}

/// The solver `choice` names, with the operators' constants `ops`, the water's kinematic
/// viscosity `nu` (m^2/s), the film's own where its model sets one, and the linear solver's
/// tolerance and iteration limit of `ppe` (for the implicit solve).
pub fn build(choice: ViscositySolve, ops: Operators, nu: f64, nu_film: Option<f64>, ppe: &Ppe) -> Box<dyn ViscositySolver> {
    match choice {
        ViscositySolve::Explicit => Box::new(Explicit { ops, nu, nu_film: nu_film.unwrap_or(nu) }),
        ViscositySolve::Implicit => Box::new(Implicit { ops, nu, tolerance: ppe.tolerance, max_iterations: ppe.max_iterations }),
    }
}

/// `u* = u + dt nu lap u`.
#[derive(Debug, Clone, Copy)]
pub struct Explicit {
    ops: Operators,
    /// The water's kinematic viscosity (m^2/s).
    nu: f64,
    /// The film particles' (m^2/s).
    nu_film: f64,
}

impl ViscositySolver for Explicit {
    fn name(&self) -> &'static str {
        "explicit"
    }

    fn explicit(&self, p: &Particles, nb: &Neighbours) -> Vec<DVec3> {
        let (nu_w, nu_film) = (self.nu, self.nu_film);
        let mut acc = self.ops.laplacian(nb, &p.kind, &p.velocity, Kind::is_water, water_sees);
        acc.par_iter_mut().zip(&p.kind).for_each(|(a, k)| *a *= if *k == Kind::Film { nu_film } else { nu_w });
        acc
    }

    fn time_step_limit(&self, nu: f64) -> f64 {
        limits::viscous(self.ops.lambda, self.ops.dim, nu)
    }
}

/// Backward Euler: `(I - dt nu lap) u* = u`, the MPS Laplacian's matrix (symmetric, so the
/// same conjugate-gradient solver as the PPE serves), walls as known neighbours at rest,
/// one solve per component, at the water's viscosity.
#[derive(Debug, Clone, Copy)]
pub struct Implicit {
    ops: Operators,
    /// The water's kinematic viscosity (m^2/s).
    nu: f64,
    /// The conjugate-gradient solves' relative residual (dimensionless) and iteration limit.
    tolerance: f64,
    max_iterations: usize,
}

impl ViscositySolver for Implicit {
    fn name(&self) -> &'static str {
        "implicit"
    }

    fn explicit(&self, p: &Particles, _nb: &Neighbours) -> Vec<DVec3> {
        vec![DVec3::ZERO; p.len()]
    }

    fn implicit(&self, particles: &mut Particles, nb: &Neighbours, dt: f64, solves: &mut Solves) {
        let nu = self.nu;
        let p = &*particles;
        let ops = self.ops;
        let c = dt * nu * 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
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
        let (tol, max_it) = (self.tolerance, self.max_iterations);
        let mut solved = vec![DVec3::ZERO; rows.len()];
        for ax in 0..3 {
            let b: Vec<f64> = rows.of.iter().map(|&i| p.velocity[i as usize][ax]).collect();
            let mut x = b.clone();
            let st = ppe::pcg(&m, &b, &mut x, tol, max_it);
            solves.iterations += st.iterations as u64;
            for (v, xi) in solved.iter_mut().zip(&x) {
                v[ax] = *xi;
            }
        }
        let p = particles;
        for (&i, v) in rows.of.iter().zip(&solved) {
            p.velocity[i as usize] = *v;
        }
    }

    fn time_step_limit(&self, _nu: f64) -> f64 {
        f64::INFINITY
    }
}
