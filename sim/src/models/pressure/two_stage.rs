//! The paper's two-stage pressure step (section 2.3): stage 1 solves the water's pressure
//! Poisson equation with the air ignored, the interface water taking its air neighbours'
//! pressure as a Dirichlet value; stage 2 solves the air's compressible PPE (eq. 10) with
//! the water frozen as walls ([`crate::models::air`]). Computing one gradient for both fluids
//! would accelerate the air 800 times more than the water at the same gradient. Where the
//! scene has trapped air ([`crate::models::trapped_air`]), the pockets the water has closed
//! are found after eq. (3) and their gas's pressure is the outside pressure of the water
//! facing them.

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use super::{PressureScene, PressureSolver};
use crate::models::air;
use crate::models::free_surface::{water_sees, FreeSurface};
use crate::models::surface_tension::SurfaceTensionModel;
use crate::models::wall_pressure::{Mirror, WallPressure};
use crate::numerics::deflation::TwoLevel;
use crate::numerics::grid::Neighbours;
use crate::numerics::ppe::{DensityTerm, Preconditioner, PpeSource};
use crate::numerics::ppe::{self, Csr};
use crate::numerics::system::{Laplacian, Rows};
use crate::particles::Kind;
use crate::state::stage::Stage;
use crate::state::{Solve, State};

/// The two-stage solve.
#[derive(Debug, Clone)]
pub struct TwoStage {
    pub scene: PressureScene,
}

impl PressureSolver for TwoStage {
    fn name(&self) -> &'static str {
        "two_stage"
    }

    fn summary(&self, with_air: bool) -> &'static str {
        if with_air { "water PPE, then compressible air PPE (eq. 10): two-stage pressure solve" } else { "water PPE" }
    }

    fn solve(&self, state: &mut State, nb: &Neighbours, tension: Option<&dyn SurfaceTensionModel>) {
        water_stage(&self.scene, state, nb, tension);
        if let Some(air) = &self.scene.air {
            let t0 = Instant::now();
            air_stage(&self.scene, air, state, nb);
            state.timings.add(Stage::AirPressure, t0);
        }
    }
}

/// Stage 1: the water. Number density n* without air (eq. 8), free surface n* < beta n0
/// (eq. 3); interface water and film take their air neighbours' pressure as Dirichlet
/// value. Then the pressure gradient (eq. 2, first term): `u' = -dt/rho grad P`,
/// `u = u* + u'`, `r = r* + dt u'`.
fn water_stage(scene: &PressureScene, state: &mut State, nb: &Neighbours, tension: Option<&dyn SurfaceTensionModel>) {
    let t0 = Instant::now();
    let ops = scene.ops;
    let beta_n0 = scene.beta * ops.n0;
    let n_star = ops.number_density(nb, &state.particles.kind, water_sees);
    let (surface, l0) = (scene.free_surface, scene.l0);
    let mirror = scene.mirror(state.clock.dt, &state.particles);
    let mirrored = mirror.is_some();
    let p = &mut state.particles;
    surface.classify(&mut p.kind, &n_star, beta_n0, &p.position, nb, &ops, l0);
    let t0 = state.timings.add(Stage::PpeAssembly, t0);
    let pockets = scene.trapped_air.as_ref().and_then(|t| t.find(state));
    let t0 = state.timings.add(Stage::TrappedAir, t0);
    let p = &state.particles;
    let solved_wall = |k: Kind, n: f64| !mirrored && k == Kind::Wall && n >= beta_n0;
    let unknown: Vec<bool> = p.kind.par_iter().zip(&n_star).map(|(k, &n)| matches!(k, Kind::Water) || solved_wall(*k, n)).collect();
    let rows = Rows::new(&unknown);
    let mut outside = dirichlet_pressures(scene, state, nb, &unknown);
    let jump = tension.and_then(|st| st.surface_pressure(&state.particles, nb));
    let t0 = state.timings.add(Stage::PpeAssembly, t0);
    if let Some(t) = &scene.trapped_air {
        t.pressurize(state, pockets.as_ref(), jump.as_deref(), &mut outside);
    }
    let t0 = state.timings.add(Stage::TrappedAir, t0);
    let p = &state.particles;
    let mut dirichlet = surface.dirichlet(outside, &p.kind, &p.position, &p.pressure, nb, &ops, l0, scene.gravity * scene.density);
    if let Some(jump) = &jump {
        dirichlet.par_iter_mut().zip(jump).for_each(|(d, j)| *d += j);
    }
    if let Some(held) = &scene.held_film {
        held.hold_foot(state, nb, &mut dirichlet);
    }
    let (matrix, rhs) = assemble_water_ppe(scene, state, nb, &n_star, &rows, &dirichlet, mirror.as_ref());
    let t0 = state.timings.add(Stage::PpeAssembly, t0);

    let mut x = rows.gather(&state.particles.pressure);
    let cfg = &scene.ppe;
    let solved = match cfg.preconditioner {
        Preconditioner::TwoLevel { aggregate, min_rows } if rows.len() >= min_rows => {
            let at: Vec<DVec3> = rows.of.iter().map(|&i| state.particles.position[i as usize]).collect();
            let m = TwoLevel::new(&matrix, &at, aggregate * l0);
            ppe::pcg_with(&matrix, &rhs, &mut x, cfg.tolerance, cfg.max_iterations, &m)
        }
        _ => ppe::pcg(&matrix, &rhs, &mut x, cfg.tolerance, cfg.max_iterations),
    };
    state.record_solve(Solve::Water, solved, cfg);
    let p = &mut state.particles;
    p.pressure.par_iter_mut().zip(&p.kind).zip(&dirichlet).for_each(|((v, k), d)| {
        if *k != Kind::Air {
            *v = *d;
        }
    });
    for (&i, &v) in rows.of.iter().zip(&x) {
        // Raised to the floor (`numerics.pressure_floor`; zero: MPS water carries no
        // tension).
        p.pressure[i as usize] = v.max(scene.pressure_floor);
    }
    let t0 = state.timings.add(Stage::PpeSolve, t0);

    // A membrane film is not moved by the water's pressure gradient, scaled for water's
    // mass (its load is the air's pressure, in the film stage).
    let membrane = scene.membrane;
    let moved = |k: Kind| k.is_water() && !(membrane && k == Kind::Film);
    let (dt, rho) = (state.clock.dt, scene.density);
    let p = &mut state.particles;
    let corrected_surface = surface != FreeSurface::NumberDensity;
    let (r, u, pr, kind) = (&p.position, &p.velocity, &p.pressure, &p.kind);
    let seen = |i: usize, j: usize| match (kind[j], &mirror) {
        (Kind::Air, _) | (Kind::Dummy, None) => None,
        // No more tension than the water's own floor: a wall pulls a particle that leaves
        // it no harder than water would.
        (k, Some(m)) if WallPressure::is_wall(k) => Some((pr[i] + m.increment(r, u, i, j)).max(scene.pressure_floor)),
        _ => Some(pr[j]),
    };
    let grad = ops.pressure_gradient_seen(nb, kind, r, pr, moved, seen, |i| corrected_surface && kind[i] == Kind::Surface);
    if let Some(m) = &mirror {
        mirror_onto_walls(p, nb, ops.kernel, ops.re, m);
    }
    p.velocity.par_iter_mut().zip(&mut p.position).zip(&p.kind).zip(&grad).for_each(|(((u, r), k), gp)| {
        if moved(*k) {
            let du = *gp * (-dt / rho);
            *u += du;
            *r += du * dt;
        }
    });
    state.timings.add(Stage::Correction, t0);
}

/// The Dirichlet pressures of stage 1 (see [`air::interface_pressures`]); all zero
/// without air. A membrane film carries the air's pressure itself: to the water beside
/// it, it is a free surface at the atmosphere's pressure. A held film's sealed bubble
/// ([`super::held_film`]) is at its one pressure.
fn dirichlet_pressures(scene: &PressureScene, state: &State, nb: &Neighbours, unknown: &[bool]) -> Vec<f64> {
    if scene.air.is_none() {
        return vec![0.0; state.particles.len()];
    }
    let sealed = scene.held_film.filter(|h| h.sealed(state)).map(|h| h.bubble_pressure);
    let mut d = air::interface_pressures(&state.particles, nb, unknown, scene.ops.re, 1.5 * scene.l0, sealed);
    if scene.membrane {
        d.par_iter_mut().zip(&state.particles.kind).for_each(|(v, k)| {
            if *k == Kind::Film {
                *v = 0.0;
            }
        });
    }
    d
}

/// The water's PPE (see [`crate::numerics::ppe`]) over `rows`: `-lap P = b` with the source of
/// `numerics.ppe.source` (eq. 9, or the mixed source of Tanaka & Masunaga 2010) and the
/// artificial compressibility on the diagonal; known neighbours with a non-zero
/// `dirichlet` pressure move to the right-hand side.
fn assemble_water_ppe(scene: &PressureScene, state: &State, nb: &Neighbours, n_star: &[f64], rows: &Rows, dirichlet: &[f64], mirror: Option<&Mirror>) -> (Csr, Vec<f64>) {
    let p = &state.particles;
    let ops = scene.ops;
    let cfg = &scene.ppe;
    let (rho, dt) = (scene.density, state.clock.dt);
    let mirrored = mirror.is_some();
    let div = match (cfg.source, mirrored) {
        // At the rows alone, row by row.
        (PpeSource::Mixed, false) => Some(ops.divergence_at(nb, &p.kind, &p.position, &p.velocity, &rows.of, |k| matches!(k, Kind::Dummy | Kind::Air))),
        (PpeSource::Mixed, true) => Some(ops.divergence_at(nb, &p.kind, &p.position, &p.velocity, &rows.of, |k| k == Kind::Air || WallPressure::is_wall(k))),
        (PpeSource::NumberDensity, _) => None,
    };
    // The rows whose neighbourhood the free surface cuts: a surface particle within `re`
    // (see `DensityTerm`); empty where the term acts everywhere.
    let cut: Vec<bool> = match cfg.density_term {
        DensityTerm::Everywhere => Vec::new(),
        DensityTerm::FullSupport => rows.of.par_iter().map(|&i| near_surface(nb, &p.kind, i as usize, ops.re)).collect(),
    };
    let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
    let diag_extra = rho * cfg.compressibility / (dt * dt);
    let counted = |k: Kind| !(k == Kind::Air || k == Kind::Dummy || (mirrored && k == Kind::Wall));
    // The mirrored walls' pairs, `c w_ij (P_j - P_i)`, known from the Neumann condition.
    let walls = |i: usize| -> f64 {
        let Some(m) = &mirror else { return 0.0 };
        let (idx, dist) = nb.of(i);
        idx.iter()
            .zip(dist)
            .filter(|(&j, _)| WallPressure::is_wall(p.kind[j as usize]))
            .map(|(&j, &d)| c * ops.kernel.w(d, ops.re) * m.increment(&p.position, &p.velocity, i, j as usize))
            .sum()
    };
    let system = Laplacian {
        rows,
        pair: |_, j: usize, d: f64| counted(p.kind[j]).then(|| c * ops.kernel.w(d, ops.re)),
        own: |_| diag_extra,
        rhs: |row: usize, i: usize| {
            // eq. (9)
            let density = rho / (dt * dt) * (n_star[i] - ops.n0) / ops.n0;
            let source = match &div {
                Some(div) if cut.get(row).copied().unwrap_or(false) => -rho / dt * div[row], // DensityTerm::FullSupport
                Some(div) => -(1.0 - cfg.gamma) * rho / dt * div[row] + cfg.gamma * density,
                None => density,
            };
            source + walls(i)
        },
        known: Some(dirichlet),
    };
    system.assemble(nb)
}

/// Whether a free-surface particle lies within `re` of particle `i`.
fn near_surface(nb: &Neighbours, kind: &[Kind], i: usize, re: f64) -> bool {
    let (idx, dist) = nb.of(i);
    idx.iter().zip(dist).any(|(&j, &d)| d < re && kind[j as usize] == Kind::Surface)
}

/// The pressure (Pa) a mirrored wall particle shows in the frames: the weighted mean of
/// what its water neighbours see in it (the walls take no part in the step's pressure).
fn mirror_onto_walls(p: &mut crate::particles::Particles, nb: &Neighbours, kernel: crate::numerics::kernel::Kernel, re: f64, m: &Mirror) {
    let (r, u, kind, pr) = (&p.position, &p.velocity, &p.kind, &p.pressure);
    let wall: Vec<f64> = (0..kind.len())
        .into_par_iter()
        .map(|j| {
            if kind[j] != Kind::Wall {
                return pr[j];
            }
            let (idx, dist) = nb.of(j);
            let (mut s, mut ws) = (0.0, 0.0);
            for (&i, &d) in idx.iter().zip(dist) {
                let i = i as usize;
                if kind[i].is_water() {
                    let w = kernel.w(d, re);
                    s += w * (pr[i] + m.increment(r, u, i, j));
                    ws += w;
                }
            }
            if ws > 0.0 { (s / ws).max(0.0) } else { 0.0 }
        })
        .collect();
    p.pressure = wall;
}

/// Stage 2: the air, with the water frozen as walls (eq. 10); escaped air leaves.
fn air_stage(scene: &PressureScene, air: &air::AirScene, state: &mut State, nb: &Neighbours) {
    let st = air::solve(&mut state.particles, nb, &scene.ops, &air.solve(state.clock.dt, &scene.ppe));
    state.record_solve(Solve::Air, st, &scene.ppe);
    air.delete_escaped(state, nb);
}
