//! The single-stage pressure step of a stability study (`numerics.pressure_solve =
//! "single"`): one PPE over water and air, each with its own density,
//! `lap P = rho_i / dt^2 (n*_i - n0) / n0` (eq. 9) with every neighbour but the dummy
//! layers counted, then `u' = -dt / rho_i grad P` for both fluids. This is what the
//! paper's split avoids: at a density ratio of 1:800 the same gradient accelerates the air
//! 800 times more than the water.

use std::time::Instant;

use rayon::prelude::*;

use super::PressureSolver;
use crate::free_surface;
use crate::grid::Neighbours;
use crate::particles::Kind;
use crate::ppe;
use crate::simulation::Simulation;
use crate::stage::Stage;
use crate::system::{Laplacian, Rows};

/// The single-stage solve.
#[derive(Debug, Clone, Copy)]
pub struct SingleStage;

impl PressureSolver for SingleStage {
    fn name(&self) -> &'static str {
        "single"
    }

    fn summary(&self, _with_air: bool) -> &'static str {
        "one PPE over water and air (single-stage, a stability study's)"
    }

    fn solve(&self, sim: &mut Simulation, nb: &Neighbours) {
        let t0 = Instant::now();
        let ops = sim.ops;
        let dt = sim.dt;
        let rho_w = sim.spec.physics.density;
        let rho_a = sim.spec.air.as_ref().map_or(rho_w, |a| a.density);
        let beta_n0 = sim.spec.numerics.beta * ops.n0;
        let n_star = ops.number_density(nb, &sim.particles.kind, |_, _| true);
        let p = &mut sim.particles;
        free_surface::classify(&mut p.kind, &n_star, beta_n0);
        let rho = |k: Kind| if k == Kind::Air { rho_a } else { rho_w };
        let unknown: Vec<bool> =
            p.kind.iter().zip(&n_star).map(|(k, &n)| matches!(k, Kind::Water) || (matches!(k, Kind::Air | Kind::Wall) && n >= beta_n0)).collect();
        let rows = Rows::new(&unknown);
        let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let cfg = &sim.spec.numerics.ppe;
        let kind = &p.kind;
        let system = Laplacian {
            rows: &rows,
            pair: |_, j: usize, d: f64| (kind[j] != Kind::Dummy).then(|| c * ops.kernel.w(d, ops.re)),
            own: |i: usize| rho(kind[i]) * cfg.compressibility / (dt * dt),
            // eq. (9), each fluid at its own density
            rhs: |_, i: usize| rho(kind[i]) / (dt * dt) * (n_star[i] - ops.n0) / ops.n0,
            known: None,
        };
        let (m, rhs) = system.assemble(nb);
        let mut x = rows.gather(&p.pressure);
        sim.last_solve = ppe::pcg(&m, &rhs, &mut x, cfg.tolerance, cfg.max_iterations);
        sim.total_iterations += sim.last_solve.iterations as u64;
        let p = &mut sim.particles;
        p.pressure.iter_mut().for_each(|v| *v = 0.0);
        for (&i, &v) in rows.of.iter().zip(&x) {
            p.pressure[i as usize] = v.max(0.0);
        }
        let fluid = |k: Kind| k.is_water() || k == Kind::Air;
        let grad = ops.pressure_gradient_over(nb, &p.kind, &p.position, &p.pressure, fluid, |k| k == Kind::Dummy);
        p.velocity.par_iter_mut().zip(&mut p.position).zip(&p.kind).zip(&grad).for_each(|(((u, r), k), gp)| {
            if fluid(*k) {
                let du = *gp * (-dt / rho(*k));
                *u += du;
                *r += du * dt;
            }
        });
        sim.guard_solve("single-stage", sim.last_solve);
        if let Some(a) = &sim.spec.air {
            let fragment_fraction = a.fragment_fraction;
            sim.delete_escaped_air(nb, fragment_fraction);
        }
        sim.timings.add(Stage::PpeSolve, t0);
    }
}
