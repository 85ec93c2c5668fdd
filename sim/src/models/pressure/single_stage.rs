//! The single-stage pressure step of a stability study (`numerics.pressure_solve =
//! "single"`): one PPE over water and air, each with its own density,
//! `lap P = rho_i / dt^2 (n*_i - n0) / n0` (eq. 9) with every neighbour but the dummy
//! layers counted, then `u' = -dt / rho_i grad P` for both fluids. This is what the
//! paper's split avoids: at a density ratio of 1:800 the same gradient accelerates the air
//! 800 times more than the water.

use std::time::Instant;

use rayon::prelude::*;

use super::{PressureScene, PressureSolver};
use crate::models::free_surface;
use crate::models::surface_tension::SurfaceTensionModel;
use crate::numerics::grid::Neighbours;
use crate::numerics::ppe;
use crate::numerics::system::{Laplacian, Rows};
use crate::particles::Kind;
use crate::state::stage::Stage;
use crate::state::{Solve, State};

/// The single-stage solve.
#[derive(Debug, Clone)]
pub struct SingleStage {
    pub scene: PressureScene,
}

impl PressureSolver for SingleStage {
    fn name(&self) -> &'static str {
        "single"
    }

    fn summary(&self, _with_air: bool) -> &'static str {
        "one PPE over water and air (single-stage, a stability study's)"
    }

    fn solve(&self, state: &mut State, nb: &Neighbours, _tension: Option<&dyn SurfaceTensionModel>) {
        let t0 = Instant::now();
        let scene = &self.scene;
        let ops = scene.ops;
        let dt = state.clock.dt;
        let rho_w = scene.density;
        let rho_a = scene.air.as_ref().map_or(rho_w, |a| a.air.density);
        let beta_n0 = scene.beta * ops.n0;
        let n_star = ops.number_density(nb, &state.particles.kind, |_, _| true);
        let p = &mut state.particles;
        free_surface::classify(&mut p.kind, &n_star, beta_n0);
        let rho = |k: Kind| if k == Kind::Air { rho_a } else { rho_w };
        let unknown: Vec<bool> =
            p.kind.iter().zip(&n_star).map(|(k, &n)| matches!(k, Kind::Water) || (matches!(k, Kind::Air | Kind::Wall) && n >= beta_n0)).collect();
        let rows = Rows::new(&unknown);
        let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let cfg = &scene.ppe;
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
        let solved = ppe::pcg(&m, &rhs, &mut x, cfg.tolerance, cfg.max_iterations);
        state.record_solve(Solve::SingleStage, solved, cfg);
        let p = &mut state.particles;
        p.pressure.iter_mut().for_each(|v| *v = 0.0);
        for (&i, &v) in rows.of.iter().zip(&x) {
            p.pressure[i as usize] = v.max(scene.pressure_floor);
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
        if let Some(a) = &scene.air {
            a.delete_escaped(state, nb);
        }
        state.timings.add(Stage::PpeSolve, t0);
    }
}
