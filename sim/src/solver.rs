//! The time step: semi-implicit MPS (Koshizuka & Oka 1996) for single-phase water.

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::grid::Neighbours;
use crate::kernel::{lattice_constants, weight};
use crate::operators::Operators;
use crate::params::{Numerics, Physics, PpeSource};
use crate::particles::{Kind, Particles};
use crate::ppe::{self, Csr, SolveStats};
use crate::scene::Geometry;
use crate::SimError;

/// Everything that defines a simulation: the scene's geometry and its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub geometry: Geometry,
    #[serde(default)]
    pub physics: Physics,
    pub numerics: Numerics,
}

/// Wall-clock seconds spent in each stage of the step, summed over steps.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    pub neighbours: f64,
    pub explicit: f64,
    pub collision: f64,
    pub ppe_assembly: f64,
    pub ppe_solve: f64,
    pub correction: f64,
}

impl Timings {
    pub fn total(&self) -> f64 {
        self.neighbours + self.explicit + self.collision + self.ppe_assembly + self.ppe_solve + self.correction
    }
}

/// A running simulation.
pub struct Simulation {
    pub particles: Particles,
    pub spec: SceneSpec,
    pub ops: Operators,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last pressure solve.
    pub last_solve: SolveStats,
    /// PPE iterations summed over all steps.
    pub total_iterations: u64,
    pub timings: Timings,
    /// Particles may not leave this box (m): the tank grown by its walls, and upwards.
    domain: (DVec3, DVec3),
}

/// Adds the seconds since `t0` to `slot` and returns a new start.
fn lap(slot: &mut f64, t0: Instant) -> Instant {
    let now = Instant::now();
    *slot += (now - t0).as_secs_f64();
    now
}

impl Simulation {
    /// Builds the scene's initial particles and the operator constants.
    pub fn new(spec: SceneSpec) -> Result<Self, SimError> {
        let nu = &spec.numerics;
        let re = nu.re();
        let particles = spec.geometry.build(nu.l0, re);
        if particles.is_empty() {
            return Err(SimError::Invalid("the scene has no particles".into()));
        }
        let (n0, lambda) = lattice_constants(nu.l0, re, 3);
        let (lo, hi) = spec.geometry.tank();
        let margin = DVec3::splat(re + 2.0 * nu.l0);
        let up = DVec3::new(0.0, 0.0, 4.0 * (hi.z - lo.z));
        Ok(Self {
            particles,
            ops: Operators { dim: 3, re, n0, lambda },
            time: 0.0,
            step: 0,
            last_solve: SolveStats::default(),
            total_iterations: 0,
            timings: Timings::default(),
            domain: (lo - margin, hi + margin + up),
            spec,
        })
    }

    /// Steps until the simulated time reaches `t` (s) to within half a step.
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        while self.time + 0.5 * self.spec.numerics.dt < t {
            self.step()?;
        }
        Ok(())
    }

    /// One time step of the semi-implicit MPS algorithm.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.spec.numerics.dt;
        let nu = self.spec.physics.viscosity;
        let rho = self.spec.physics.density;
        let g = DVec3::from_array(self.spec.physics.gravity);
        let ops = self.ops;
        let mut t0 = Instant::now();

        // 1. Neighbours at r^n.
        let nb = self.neighbours();
        t0 = lap(&mut self.timings.neighbours, t0);

        // 2. Explicit terms of eq. (2): viscosity nu lap u and gravity alpha; provisional
        //    velocity u* and position r* = r + dt u*.
        let p = &mut self.particles;
        let lap_u = ops.laplacian(&nb, &p.kind, &p.velocity, Kind::is_water);
        p.velocity.par_iter_mut().zip(&p.position).zip(&p.kind).zip(&lap_u).for_each(
            |(((u, _), k), l)| {
                if k.is_water() {
                    *u += (*l * nu + g) * dt;
                }
            },
        );
        move_water(p, dt);
        self.check("viscosity and gravity (eq. 2, explicit part)")?;
        t0 = lap(&mut self.timings.explicit, t0);

        // 3. Neighbours at r*, and the collision model for pairs closer than a fraction of l0.
        let nb = self.neighbours();
        t0 = lap(&mut self.timings.neighbours, t0);
        self.collide(&nb);
        self.check("collision model")?;
        t0 = lap(&mut self.timings.collision, t0);

        // 4. Number density n* (eq. 8) and free-surface detection n* < beta n0 (eq. 3).
        let n_star = ops.number_density(&nb);
        let beta_n0 = self.spec.numerics.beta * ops.n0;
        let p = &mut self.particles;
        p.kind.par_iter_mut().zip(&n_star).for_each(|(k, &n)| {
            if matches!(*k, Kind::Water | Kind::Surface) {
                *k = if n < beta_n0 { Kind::Surface } else { Kind::Water };
            }
        });
        // Particles with an unknown pressure: interior water and walls not on a surface.
        let unknown: Vec<bool> = p
            .kind
            .par_iter()
            .zip(&n_star)
            .map(|(k, &n)| matches!(k, Kind::Water) || (*k == Kind::Wall && n >= beta_n0))
            .collect();

        // 5. Pressure Poisson equation (eq. 9), solved implicitly.
        let (matrix, rhs, row_of) = self.assemble_ppe(&nb, &n_star, &unknown);
        t0 = lap(&mut self.timings.ppe_assembly, t0);
        let p = &mut self.particles;
        let mut x: Vec<f64> = row_of.iter().map(|&i| p.pressure[i as usize]).collect();
        let ppe_cfg = &self.spec.numerics.ppe;
        self.last_solve = ppe::pcg(&matrix, &rhs, &mut x, ppe_cfg.tolerance, ppe_cfg.max_iterations);
        self.total_iterations += self.last_solve.iterations as u64;
        p.pressure.iter_mut().for_each(|v| *v = 0.0);
        for (&i, &v) in row_of.iter().zip(&x) {
            // Negative pressures are clamped: MPS water cannot carry tension.
            p.pressure[i as usize] = v.max(0.0);
        }
        t0 = lap(&mut self.timings.ppe_solve, t0);

        // 6. Pressure gradient (eq. 2, first term): u' = -dt/rho grad P; u = u* + u',
        //    r = r* + dt u'.
        let grad = ops.pressure_gradient(&nb, &p.kind, &p.position, &p.pressure, Kind::is_water);
        p.velocity.par_iter_mut().zip(&mut p.position).zip(&p.kind).zip(&grad).for_each(
            |(((u, r), k), gp)| {
                if k.is_water() {
                    let du = *gp * (-dt / rho);
                    *u += du;
                    *r += du * dt;
                }
            },
        );
        self.time += dt;
        self.step += 1;
        self.check("pressure gradient (eq. 2, first term)")?;
        lap(&mut self.timings.correction, t0);
        Ok(())
    }

    /// Neighbour lists of every particle but the dummy wall layers, which need none.
    fn neighbours(&self) -> Neighbours {
        let kind = &self.particles.kind;
        Neighbours::build(&self.particles.position, self.ops.re, |i| kind[i] != Kind::Dummy)
    }

    /// Assembles the PPE (see [`crate::ppe`]) over the particles marked `unknown`.
    /// Returns the matrix, the right-hand side and the particle of each row.
    fn assemble_ppe(&self, nb: &Neighbours, n_star: &[f64], unknown: &[bool]) -> (Csr, Vec<f64>, Vec<u32>) {
        let p = &self.particles;
        let ops = self.ops;
        let num = &self.spec.numerics;
        let rho = self.spec.physics.density;
        let dt = num.dt;
        let row_of: Vec<u32> = (0..p.len() as u32).filter(|&i| unknown[i as usize]).collect();
        let mut row_index = vec![u32::MAX; p.len()];
        for (r, &i) in row_of.iter().enumerate() {
            row_index[i as usize] = r as u32;
        }
        let div = match num.ppe.source {
            PpeSource::Mixed => Some(ops.divergence(nb, &p.kind, &p.position, &p.velocity)),
            PpeSource::NumberDensity => None,
        };
        let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let diag_extra = rho * num.ppe.compressibility / (dt * dt);
        let rows: Vec<(Vec<u32>, Vec<f64>, f64)> = row_of
            .par_iter()
            .map(|&i| {
                let i = i as usize;
                let (idx, dist) = nb.of(i);
                let (mut cols, mut vals) = (Vec::with_capacity(idx.len() + 1), Vec::with_capacity(idx.len() + 1));
                let mut diag = diag_extra;
                for (&j, &d) in idx.iter().zip(dist) {
                    if p.kind[j as usize] == Kind::Dummy {
                        continue;
                    }
                    let w = c * weight(d, ops.re);
                    diag += w;
                    let rj = row_index[j as usize];
                    if rj != u32::MAX {
                        cols.push(rj);
                        vals.push(-w);
                    }
                }
                cols.push(row_index[i]);
                vals.push(diag);
                let density = rho / (dt * dt) * (n_star[i] - ops.n0) / ops.n0;
                let b = match (&div, num.ppe.source) {
                    (Some(div), PpeSource::Mixed) => {
                        let g = num.ppe.gamma;
                        -(1.0 - g) * rho / dt * div[i] + g * density
                    }
                    _ => density,
                };
                (cols, vals, b)
            })
            .collect();
        let mut m = Csr { row_start: Vec::with_capacity(rows.len() + 1), ..Default::default() };
        m.row_start.push(0);
        let mut rhs = Vec::with_capacity(rows.len());
        for (cols, vals, b) in rows {
            m.col.extend_from_slice(&cols);
            m.val.extend_from_slice(&vals);
            m.row_start.push(m.col.len() as u32);
            rhs.push(b);
        }
        (m, rhs, row_of)
    }

    /// Collision model: water particles closer than `collision_distance * l0` that approach
    /// each other exchange the approaching part of their relative velocity with restitution
    /// `e` (equal masses); a water particle closer than `wall_collision_distance * l0` to a
    /// wall particle bounces off it alone. All
    /// impulses use the velocities from before the model, so the order of pairs is moot.
    fn collide(&mut self, nb: &Neighbours) {
        let num = &self.spec.numerics;
        let (dist, wall_dist) = (num.collision_distance * num.l0, num.wall_collision_distance * num.l0);
        let (e, dt) = (num.restitution, num.dt);
        let p = &self.particles;
        let dv: Vec<DVec3> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                if !p.kind[i].is_water() {
                    return DVec3::ZERO;
                }
                let (idx, d) = nb.of(i);
                let mut dv = DVec3::ZERO;
                for (&j, &r) in idx.iter().zip(d) {
                    let j = j as usize;
                    let water = p.kind[j].is_water();
                    if r >= if water { dist } else { wall_dist } || r == 0.0 {
                        continue;
                    }
                    let n = (p.position[j] - p.position[i]) / r;
                    let approach = (p.velocity[i] - p.velocity[j]).dot(n);
                    if approach > 0.0 {
                        let share = if water { 0.5 } else { 1.0 };
                        dv -= n * ((1.0 + e) * share * approach);
                    }
                }
                dv
            })
            .collect();
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&mut p.position).zip(&dv).for_each(|((u, r), d)| {
            *u += *d;
            *r += *d * dt;
        });
    }

    /// Stops the run with a diagnosis if any water particle has a non-finite or excessive
    /// velocity or has left the domain; `term` names the stage just applied.
    fn check(&self, term: &'static str) -> Result<(), SimError> {
        let p = &self.particles;
        let max_speed = self.spec.numerics.max_speed;
        let (lo, hi) = self.domain;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            let (r, u) = (p.position[i], p.velocity[i]);
            p.kind[i].is_water()
                && (!r.is_finite() || !u.is_finite() || u.length() > max_speed || r.cmplt(lo).any() || r.cmpgt(hi).any())
        });
        match bad {
            None => Ok(()),
            Some(i) => {
                let (r, u) = (p.position[i], p.velocity[i]);
                let what = if !u.is_finite() || !r.is_finite() {
                    format!("non-finite state (position {r}, velocity {u})")
                } else if u.length() > max_speed {
                    format!("speed {:.3} m/s above numerics.max_speed = {max_speed} m/s", u.length())
                } else {
                    format!("left the domain at {r} m (allowed {lo} .. {hi} m)")
                };
                Err(SimError::BlowUp {
                    step: self.step,
                    time: self.time,
                    id: p.id[i],
                    kind: Kind::FRAME_NAMES[p.kind[i].frame_code() as usize],
                    term,
                    what,
                })
            }
        }
    }
}

/// `r += dt u` for water particles.
fn move_water(p: &mut Particles, dt: f64) {
    p.position.par_iter_mut().zip(&p.velocity).zip(&p.kind).for_each(|((r, u), k)| {
        if k.is_water() {
            *r += *u * dt;
        }
    });
}
