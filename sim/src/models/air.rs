//! Stage 2 of the paper's two-stage pressure solve: the weakly compressible air inside the
//! bubble, with the water frozen as walls.
//!
//! Eq. (10) sets the number density the air is driven to from its (gauge) pressure,
//! `n = n0 + n0 / (rho0 c^2) P`. Put as the target of the PPE, it gives a Helmholtz equation:
//!
//! ```text
//!   c_lap sum_j w_ij (P_i - P_j)  +  (P_i - P_rest) / (c^2 dt^2)  =  rho0 / dt^2 (n*_i - n0) / n0
//! ```
//!
//! `P_rest` is the gauge pressure of the air as built (0 in the paper; a floating bubble's
//! air is at the cap's Laplace pressure).
//!
//! over the air particles, `n*` counting every neighbour (water and walls complete the air's
//! number density at the interface). Water, film and wall neighbours are walls with zero
//! pressure gradient: in the Laplacian they mirror `P_i` and drop out, in the gradient they
//! carry `P_i` (so they push the air away when it is compressed). Air whose number density
//! is below `beta n0` is at a free surface, where the atmosphere's gauge pressure is 0.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::weight;
use crate::numerics::operators::Operators;
use crate::numerics::ppe::{self, Ppe, SolveStats};
use crate::particles::{Kind, Particles};
use crate::state::State;

/// The air's parameters for one solve.
pub struct AirSolve {
    /// Density `rho0` (kg/m^3).
    pub density: f64,
    /// Speed of sound (m/s).
    pub speed_of_sound: f64,
    pub dt: f64,
    pub beta: f64,
    pub tolerance: f64,
    pub max_iterations: usize,
    /// Gauge pressure (Pa) at which the air's number density is `n0` (see
    /// [`crate::scenes::Bubble::air_rest_pressure`]): eq. (10) about that state,
    /// `n = n0 + n0 / (rho0 c^2) (P - P_rest)`.
    pub rest_pressure: f64,
}

/// Distance and weight between `i` and `j` at the current positions (the water has moved
/// since the neighbour lists were built).
#[inline]
fn link(r: &[DVec3], i: usize, j: usize, re: f64) -> (DVec3, f64, f64) {
    let d = r[j] - r[i];
    let len = d.length();
    (d, len, weight(len, re))
}

/// Solves the air's pressure and applies its gradient to the air's velocity and position.
/// Returns the solve's statistics; without air it does nothing.
pub fn solve(p: &mut Particles, nb: &Neighbours, ops: &Operators, s: &AirSolve) -> SolveStats {
    let n = p.len();
    let (kind, r_pos) = (&p.kind, &p.position);
    let air: Vec<u32> = (0..n as u32).filter(|&i| kind[i as usize] == Kind::Air).collect();
    if air.is_empty() {
        return SolveStats::default();
    }
    // Number density counting every neighbour, at the current positions.
    let n_star: Vec<f64> = air
        .par_iter()
        .map(|&i| nb.of(i as usize).0.iter().map(|&j| link(r_pos, i as usize, j as usize, ops.re).2).sum())
        .collect();
    let beta_n0 = s.beta * ops.n0;
    let mut row_index = vec![u32::MAX; n];
    let mut rows = Vec::new();
    for (a, &i) in air.iter().enumerate() {
        if n_star[a] >= beta_n0 {
            row_index[i as usize] = rows.len() as u32;
            rows.push(a);
        }
    }
    let c_lap = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
    let helmholtz = 1.0 / (s.speed_of_sound * s.speed_of_sound * s.dt * s.dt);
    let (m, b) = ppe::assemble(rows.len(), |r, cols, vals| {
        let a = rows[r];
        let i = air[a] as usize;
        let mut diag = helmholtz;
        for &j in nb.of(i).0 {
            let j = j as usize;
            if kind[j] != Kind::Air {
                continue;
            }
            let w = c_lap * link(r_pos, i, j, ops.re).2;
            diag += w;
            if row_index[j] != u32::MAX {
                cols.push(row_index[j]);
                vals.push(-w as f32);
            }
        }
        cols.push(r as u32);
        vals.push(diag as f32);
        s.density / (s.dt * s.dt) * (n_star[a] - ops.n0) / ops.n0 + helmholtz * s.rest_pressure
    });
    let mut x: Vec<f64> = rows.iter().map(|&a| p.pressure[air[a] as usize]).collect();
    let stats = ppe::pcg(&m, &b, &mut x, s.tolerance, s.max_iterations);
    for &i in &air {
        p.pressure[i as usize] = 0.0;
    }
    for (&a, &v) in rows.iter().zip(&x) {
        p.pressure[air[a] as usize] = v;
    }
    // The gradient, with non-air neighbours mirroring P_i (zero normal gradient).
    let (kind, r, pr) = (&p.kind, &p.position, &p.pressure);
    let c_grad = ops.dim as f64 / ops.n0;
    let du: Vec<DVec3> = air
        .par_iter()
        .map(|&i| {
            let i = i as usize;
            let idx = nb.of(i).0;
            let p_min = idx.iter().filter(|&&j| kind[j as usize] == Kind::Air).fold(pr[i], |m, &j| m.min(pr[j as usize]));
            let mut g = DVec3::ZERO;
            for &j in idx {
                let j = j as usize;
                if kind[j] == Kind::Dummy {
                    continue;
                }
                let (d, len, w) = link(r, i, j, ops.re);
                if len == 0.0 || w == 0.0 {
                    continue;
                }
                let pj = if kind[j] == Kind::Air { pr[j] } else { pr[i] };
                g += d * ((pj - p_min) / (len * len) * w);
            }
            g * (-c_grad * s.dt / s.density)
        })
        .collect();
    for (&i, d) in air.iter().zip(&du) {
        let i = i as usize;
        p.velocity[i] += *d;
        p.position[i] += *d * s.dt;
    }
    stats
}

/// Stage 1's boundary condition at the air (Pa): free-surface water and film particles at
/// the interface (an air particle closer than `touch`, m: the layer facing the air) take
/// the `w`-weighted mean pressure of the air within `re`, clamped at 0 since water cannot
/// carry tension, or the air's one pressure `uniform` where the caller knows it (a sealed
/// bubble, [`crate::models::pressure::held_film`]); every other particle without an
/// unknown is at the atmosphere's gauge pressure, 0. So the film's outer layer is at 0 and
/// its inner layer at the air's pressure, and the compressed air pushes the film outwards.
pub fn interface_pressures(p: &Particles, nb: &Neighbours, unknown: &[bool], re: f64, touch: f64, uniform: Option<f64>) -> Vec<f64> {
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            if unknown[i] || !matches!(p.kind[i], Kind::Surface | Kind::Film) {
                return 0.0;
            }
            let (idx, dist) = nb.of(i);
            let is_air = |j: u32| p.kind[j as usize] == Kind::Air;
            if !idx.iter().zip(dist).any(|(&j, &d)| is_air(j) && d < touch) {
                return 0.0;
            }
            if let Some(u) = uniform {
                return u;
            }
            let (mut s, mut ws) = (0.0, 0.0);
            for (&j, &d) in idx.iter().zip(dist) {
                if is_air(j) {
                    let w = weight(d, re);
                    s += w * p.pressure[j as usize];
                    ws += w;
                }
            }
            if ws > 0.0 { (s / ws).max(0.0) } else { 0.0 }
        })
        .collect()
}

/// Weakly compressible air inside the bubble (eq. 10) and its pressure solve. A scene
/// without this table has no air and runs no air solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    /// Air density `rho0` at `ambient_pressure` (kg/m^3). Table 1: 1.25.
    pub density: f64,
    /// Speed of sound `c` of eq. (10) (m/s). Table 1: 340.
    pub speed_of_sound: f64,
    /// Kinematic viscosity of the air (m^2/s). Table 1 prints one value, 0.0015, for both
    /// fluids.
    pub viscosity: f64,
    /// Ambient pressure `P0` of eq. (10) (Pa). Default 101325 (1 atm). Frames hold gauge
    /// pressure, `P - P0`.
    #[serde(default = "default_p0")]
    pub ambient_pressure: f64,
    /// Air whose number density (every neighbour counted) is below this fraction of `n0`
    /// is at a free surface, at the atmosphere's pressure (dimensionless). Default 0.9: the
    /// film (about 2 l0) is thinner than `re`, so air against it misses up to about 5% of
    /// `n0` and must not count as open; air at a hole misses far more.
    #[serde(default = "default_air_beta")]
    pub free_surface_beta: f64,
    /// Air with fewer air neighbours within `re` than this fraction of a full lattice's is a
    /// fragment too small to resolve and is deleted (dimensionless). Default 0.15.
    #[serde(default = "default_fragment_fraction")]
    pub fragment_fraction: f64,
}

/// The air of a scene, taken from its spec once: its table, the gauge pressure at which
/// its number density is `n0`, and the region it may stay in.
#[derive(Debug, Clone)]
pub struct AirScene {
    pub air: Air,
    /// Gauge pressure (Pa) of the air at `n0` ([`AirSolve::rest_pressure`]).
    pub rest_pressure: f64,
    /// The bubble's initial centre and radius (m): air beyond `2 R` of it has escaped.
    /// `None` outside a bubble scene: no air is deleted.
    pub region: Option<(DVec3, f64)>,
    /// Air with fewer air neighbours than this within `re` is a fragment.
    pub min_neighbours: f64,
}

impl AirScene {
    /// The air of `air`, at rest at `rest_pressure` (Pa), kept within `region` (a bubble's
    /// centre and radius, m), at influence radius `re_over_l0` (in units of l0).
    pub fn new(air: &Air, rest_pressure: f64, region: Option<(DVec3, f64)>, re_over_l0: f64) -> Self {
        let full = crate::models::surface_tension::lattice_fractions(re_over_l0).0 - 1.0;
        Self { air: air.clone(), rest_pressure, region, min_neighbours: air.fragment_fraction * full }
    }

    /// The parameters of one solve at step `dt` (s), with the linear solver's of `ppe`.
    pub fn solve(&self, dt: f64, ppe: &Ppe) -> AirSolve {
        AirSolve {
            density: self.air.density,
            speed_of_sound: self.air.speed_of_sound,
            dt,
            beta: self.air.free_surface_beta,
            tolerance: ppe.tolerance,
            max_iterations: ppe.max_iterations,
            rest_pressure: self.rest_pressure,
        }
    }

    /// Air is deleted when it has left the bubble's region, the sphere of radius `2 R`
    /// about its initial centre (the model holds no atmosphere for it, MODEL.md section 2),
    /// or when it is a fragment: fewer air neighbours within `re` than `fragment_fraction`
    /// of a full lattice's, a pocket too small for the air's PPE to resolve (its number
    /// density comes from the water around it). Air never enters the water's PPE, so
    /// deleting it takes nothing from the water. Air sits at the end of the arrays, so no
    /// other particle moves.
    pub fn delete_escaped(&self, state: &mut State, nb: &Neighbours) {
        let Some((c, radius)) = self.region else { return };
        let min_air = self.min_neighbours;
        let p = &state.particles;
        let Some(first) = p.kind.iter().position(|k| *k == Kind::Air) else { return };
        let keep: Vec<bool> = (first..p.len())
            .map(|i| {
                let air_nbrs = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).count() as f64;
                p.position[i].distance(c) <= 2.0 * radius && air_nbrs >= min_air
            })
            .collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        let remove: Vec<bool> = (0..p.len()).map(|i| i >= first && !keep[i - first]).collect();
        state.counters.air_deleted += state.remove_particles(&remove) as u64;
    }
}

fn default_fragment_fraction() -> f64 {
    0.15
}

fn default_air_beta() -> f64 {
    0.9
}

fn default_p0() -> f64 {
    101_325.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::kernel::lattice_constants;

    /// A free-surface water particle next to air takes the air's weighted mean pressure; one
    /// a layer farther (nothing within 1.5 l0) and an interior one take none.
    #[test]
    fn interface_water_gets_the_air_pressure() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let mut p = Particles::default();
        p.push(DVec3::ZERO, Kind::Surface);
        p.push(DVec3::new(0.0, 0.0, -l0), Kind::Surface);
        p.push(DVec3::new(0.0, 0.0, -2.0 * l0), Kind::Water);
        p.push(DVec3::new(0.0, 0.0, l0), Kind::Air);
        p.push(DVec3::new(0.0, 0.0, 2.0 * l0), Kind::Air);
        p.pressure[3] = 100.0;
        p.pressure[4] = 300.0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let unknown = vec![false, false, true, false, false];
        let d = interface_pressures(&p, &nb, &unknown, re, 1.5 * l0, None);
        let (w1, w2) = (weight(l0, re), weight(2.0 * l0, re));
        assert!((d[0] - (100.0 * w1 + 300.0 * w2) / (w1 + w2)).abs() < 1e-9, "{}", d[0]);
        assert_eq!(d[1], 0.0, "the second layer is not at the interface");
        assert_eq!(d[2], 0.0, "interior water has an unknown");
        p.pressure[3] = -50.0;
        p.pressure[4] = -50.0;
        assert_eq!(interface_pressures(&p, &nb, &unknown, re, 1.5 * l0, None)[0], 0.0, "no tension");
        let sealed = interface_pressures(&p, &nb, &unknown, re, 1.5 * l0, Some(21.5));
        assert_eq!((sealed[0], sealed[1], sealed[2]), (21.5, 0.0, 0.0), "a sealed bubble's one pressure, at the interface alone");
    }

    /// A closed box of air compressed uniformly, walls and all: every air particle has the
    /// same number density n, and the solve must give the pressure of eq. (10),
    /// P = rho c^2 (n - n0)/n0, everywhere (the uniform field solves the Helmholtz equation
    /// with its zero-gradient walls).
    #[test]
    fn compressed_air_reaches_eq_10_pressure() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let (n0, lambda) = lattice_constants(l0, re, 3);
        let ops = Operators { dim: 3, re, n0, lambda, kernel: crate::numerics::kernel::Kernel::Paper };
        // Air squeezed by 0.1% in every direction inside 3 layers of walls.
        let squeeze = 0.999;
        let mut p = Particles::default();
        let (m, layers) = (8i64, 3i64);
        let c = (m as f64 - 1.0) / 2.0;
        for k in -layers..m + layers {
            for j in -layers..m + layers {
                for i in -layers..m + layers {
                    let inside = (0..m).contains(&i) && (0..m).contains(&j) && (0..m).contains(&k);
                    let x = DVec3::new(i as f64 - c, j as f64 - c, k as f64 - c) * l0;
                    p.push(x * squeeze, if inside { Kind::Air } else { Kind::Wall });
                }
            }
        }
        let nb = Neighbours::build(&p.position, re, |_| true);
        let s = AirSolve { density: 1.25, speed_of_sound: 340.0, dt: 1e-4, beta: 0.97, tolerance: 1e-12, max_iterations: 2000, rest_pressure: 0.0 };
        let stats = solve(&mut p, &nb, &ops, &s);
        assert!(stats.converged, "{stats:?}");
        // The centre particle: its number density and the pressure eq. (10) gives for it.
        let centre = (0..p.len()).filter(|&i| p.kind[i] == Kind::Air)
            .min_by(|&a, &b| p.position[a].length().total_cmp(&p.position[b].length())).unwrap();
        // Positions moved by the correction; recompute n at the positions the solve saw.
        let r0: Vec<DVec3> = p.position.iter().zip(&p.velocity).map(|(x, u)| *x - *u * s.dt).collect();
        let n_c: f64 = nb.of(centre).0.iter().map(|&j| weight(r0[centre].distance(r0[j as usize]), re)).sum();
        let p_eq10 = s.density * s.speed_of_sound.powi(2) * (n_c - n0) / n0;
        let got = p.pressure[centre];
        assert!(p_eq10 > 100.0, "the box is compressed: {p_eq10} Pa");
        assert!((got / p_eq10 - 1.0).abs() < 1e-3, "P = {got} Pa, eq. (10) gives {p_eq10} Pa");
        // And the uniform pressure leaves the air at rest (to the single precision of the
        // matrix values).
        let umax = (0..p.len()).filter(|&i| p.kind[i] == Kind::Air).map(|i| p.velocity[i].length()).fold(0.0, f64::max);
        assert!(umax < 1e-5, "max air speed {umax} m/s");
    }
}
