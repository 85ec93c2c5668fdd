//! Trapped air (`trapped_air.model`): the gas in the pockets the water closes over.
//!
//! A scene without air particles has no gas: its free surface is held at the atmosphere's
//! pressure. Where waves close over a hollow of the surface (the converging capillary waves
//! of a burst bubble's cavity, Duchemin et al. 2002, J. Fluid Mech. 451:169, doi
//! 10.1017/S0022112001006474) the air in it is trapped, and its pressure resists the
//! closure; without it the hollow collapses freely. This model finds those pockets each step
//! ([`grid`]), follows each from the step it closed, and puts its gas pressure on the water
//! around it:
//!
//! - the water within [`FACING`] `l0` of a pocket's empty cells is free surface (eq. 3 misses
//!   a pocket narrower than the influence radius: it lowers the number density by a few
//!   percent), a Dirichlet particle of the water's PPE whose outside pressure is the gas's;
//! - the gas is adiabatic from the step it closed, at the volume `V0` it had then:
//!   `P = P_c + (K / gamma) ((V0 / V)^gamma - 1)` (gauge: below the atmosphere's where the
//!   pocket has grown, down to a vacuum's `-P_atm`), with `P_c` the Laplace pressure that
//!   holds its surface at closure (the mean of `-sigma kappa` over the water facing it;
//!   stiff air reaches it after a compression of `P_c / (gamma P_atm)`, under 1%);
//! - `K` is air's bulk modulus `gamma P_atm`, softened where the scene's time step
//!   `numerics.dt` cannot follow it: a pocket of radius `R` rings at the Minnaert frequency,
//!   `omega^2 = 3 K / (rho R^2)`, and the pressure it puts on the PPE is explicit in its
//!   volume, so `K` is at most the modulus whose period spans `period_steps` steps. At `l0 = 0.5 mm` and `dt = 50 us` a
//!   pocket of `R = 0.5 mm` gets about 13 kPa, 30 times the dynamic pressure of the
//!   closing waves (`rho u^2 = 200-400 Pa`): it keeps its volume within a few percent,
//!   where stiff air would keep it within 0.3%.
//!
//! The model needs the pocket resolved: its volume is measured on the grid, and a pocket
//! two or three spacings across reads a volume that moves by tens of percent from step to
//! step as its water's particles move, which the gas turns into pressure.
//!
//! Pockets are followed from step to step by their centres. A pocket whose volume jumps by
//! more than [`JUMP`] in a step (a split, a merger) keeps its gas's pressure, its closing
//! volume rebased to it; pockets that merge add their closing volumes; a pocket not found is
//! kept [`KEEP`] steps (a neck that flickers open in the lattice), then it is gone.

pub mod grid;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::particles::Kind;
use crate::state::{Pocket as Tracked, State};
use grid::EmptySpace;

/// Water within this many spacings of a pocket's empty cells faces it (its empty cells are
/// at least [`grid::EMPTY`] spacings from any particle).
pub const FACING: f64 = 1.5;
/// A pocket whose volume changes by more than this fraction in one step has split or merged
/// (the water moves a small part of a spacing per step).
pub const JUMP: f64 = 0.2;
/// Steps a pocket not found is kept, to be found again.
pub const KEEP: u32 = 5;

/// The trapped-air model, by name. A scene without this table leaves its pockets empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum TrappedAir {
    /// Adiabatic gas in each pocket from the step it closes (see the module's doc).
    Adiabatic {
        /// The atmosphere's pressure `P_atm` (Pa). Default 101325.
        #[serde(default = "default_ambient")]
        ambient_pressure: f64,
        /// The gas's heat-capacity ratio `gamma` (dimensionless). Default 1.4 (air).
        #[serde(default = "default_gamma")]
        gamma: f64,
        /// The fewest time steps in a pocket's Minnaert period (dimensionless): the gas is
        /// softened to it where air's own modulus would ring faster. Default 10.
        #[serde(default = "default_period_steps")]
        period_steps: f64,
    },
}

fn default_ambient() -> f64 {
    101_325.0
}
fn default_gamma() -> f64 {
    1.4
}
fn default_period_steps() -> f64 {
    10.0
}

impl TrappedAir {
    /// The key that cannot be run and why, if any.
    pub fn check(&self) -> Option<(&'static str, String)> {
        let TrappedAir::Adiabatic { ambient_pressure, gamma, period_steps } = *self;
        if !(ambient_pressure > 0.0 && ambient_pressure.is_finite()) {
            return Some(("ambient_pressure", format!("= {ambient_pressure}: give the atmosphere's pressure (Pa), e.g. 101325")));
        }
        if !(gamma >= 1.0 && gamma.is_finite()) {
            return Some(("gamma", format!("= {gamma}: give a heat-capacity ratio >= 1, e.g. 1.4 for air")));
        }
        if !(period_steps >= 4.0 && period_steps.is_finite()) {
            return Some(("period_steps", format!("= {period_steps}: give at least 4 steps per period (the explicit gas rings unstably below pi), e.g. 10")));
        }
        None
    }
}

/// The model as a scene runs it.
#[derive(Debug, Clone)]
pub struct TrappedAirModel {
    pub spec: TrappedAir,
    /// Water density `rho` (kg/m^3).
    pub density: f64,
    /// Particle spacing `l0` (m).
    pub l0: f64,
    /// The tank's inside (m), where the scene has walls.
    pub walls: Option<(DVec3, DVec3)>,
    /// The scene's time step `numerics.dt` (s): the gas is softened to it (a shorter step
    /// taken to land on a frame is stable at the same modulus).
    pub dt: f64,
}

/// The pockets of one step and the water facing each.
pub struct Facing {
    pub space: EmptySpace,
    /// For each particle, the pocket it faces.
    pub of: Vec<Option<u32>>,
}

impl TrappedAirModel {
    /// Finds the pockets at the predicted positions and marks the water facing them as free
    /// surface; `None` where the water has closed none.
    pub fn find(&self, state: &mut State) -> Option<Facing> {
        let p = &mut state.particles;
        let space = EmptySpace::find(&p.position, &p.kind, self.l0, self.walls);
        if space.pockets.is_empty() {
            return None;
        }
        let radius = FACING * self.l0;
        let boxes: Vec<(DVec3, DVec3)> = space.pockets.iter().map(|q| (q.bounds.0 - radius, q.bounds.1 + radius)).collect();
        let of: Vec<Option<u32>> = p
            .position
            .par_iter()
            .zip(&p.kind)
            .map(|(r, k)| {
                let near = matches!(k, Kind::Water | Kind::Surface) && boxes.iter().any(|(lo, hi)| r.cmpge(*lo).all() && r.cmple(*hi).all());
                if near { space.pocket_facing(*r, radius).map(|k| k as u32) } else { None }
            })
            .collect();
        p.kind.par_iter_mut().zip(&of).for_each(|(k, f)| {
            if f.is_some() {
                *k = Kind::Surface;
            }
        });
        Some(Facing { space, of })
    }

    /// Each pocket's gas pressure from its volume now and when it closed (the pockets of the
    /// last step, in `state.pockets`, followed by their centres; with none found, they are
    /// kept [`KEEP`] steps all the same); adds it to the outside pressure `outside` (Pa) of
    /// the water facing it. `jump` is the surface-tension model's `sigma kappa` (Pa) at each
    /// particle, if the scene has one.
    pub fn pressurize(&self, state: &mut State, facing: Option<&Facing>, jump: Option<&[f64]>, outside: &mut [f64]) {
        let found: &[grid::Pocket] = facing.map_or(&[], |f| &f.space.pockets);
        let of: &[Option<u32>] = facing.map_or(&[], |f| &f.of);
        let mut parents: Vec<Vec<usize>> = vec![Vec::new(); found.len()];
        if let Some(f) = facing {
            for (j, t) in state.pockets.iter().enumerate() {
                if let Some(k) = f.space.pocket_at(t.centre) {
                    parents[k].push(j);
                }
            }
        }
        // The mean `-sigma kappa` over the water facing each pocket.
        let mut laplace = vec![(0.0, 0usize); found.len()];
        if let Some(jump) = jump {
            for (o, j) in of.iter().zip(jump) {
                if let Some(k) = o {
                    laplace[*k as usize].0 -= j;
                    laplace[*k as usize].1 += 1;
                }
            }
        }
        let TrappedAir::Adiabatic { ambient_pressure, gamma, period_steps } = self.spec;
        let omega_dt = 2.0 * std::f64::consts::PI / period_steps;
        // Minnaert: omega^2 = 3 K / (rho R^2), at most omega_dt / dt.
        let modulus = |v0: f64| {
            let r = (3.0 * v0 / (4.0 * std::f64::consts::PI)).cbrt();
            (gamma * ambient_pressure).min(self.density * r * r * omega_dt * omega_dt / (3.0 * self.dt * self.dt))
        };
        let old = std::mem::take(&mut state.pockets);
        let mut inherited = vec![false; old.len()];
        let mut next = Vec::with_capacity(found.len());
        for (k, q) in found.iter().enumerate() {
            let ps = &parents[k];
            let v = q.volume;
            let (v0, pc, pressure) = if ps.is_empty() {
                state.counters.pockets_closed += 1;
                let (s, n) = laplace[k];
                let pc = if n > 0 { (s / n as f64).max(0.0) } else { 0.0 };
                (v, pc, pc)
            } else {
                ps.iter().for_each(|&j| inherited[j] = true);
                let sum = |f: &dyn Fn(&Tracked) -> f64| ps.iter().map(|&j| f(&old[j])).sum::<f64>();
                let v0 = sum(&|t| t.closed_volume);
                let pc = sum(&|t| t.closed_volume * t.closing_pressure) / v0;
                let (v_last, p_last) = (sum(&|t| t.volume), sum(&|t| t.volume * t.pressure) / sum(&|t| t.volume));
                let kv = modulus(v0);
                if ps.len() == 1 && (v / v_last - 1.0).abs() <= JUMP {
                    (v0, pc, pc + kv / gamma * ((v0 / v).powf(gamma) - 1.0))
                } else {
                    // A split, a merger or a pocket found again: its gas keeps its pressure,
                    // and the volume it would have at the closing pressure follows.
                    let v0 = v * ((p_last - pc) * gamma / kv + 1.0).max(1e-3).powf(1.0 / gamma);
                    (v0, pc, p_last)
                }
            };
            // Gauge pressure: an expanded pocket pulls on its water, down to a vacuum; the
            // push of a squeezed one is bounded by its modulus.
            let pressure = pressure.clamp(-ambient_pressure, pc + modulus(v0));
            next.push(Tracked { centre: q.centre, closed_volume: v0, closing_pressure: pc, volume: v, pressure, missed: 0 });
        }
        // A pocket not found this step is kept a few steps: its neck may only have flickered
        // open in the lattice.
        for (t, _) in old.iter().zip(&inherited).filter(|(t, i)| !**i && t.missed < KEEP) {
            next.push(Tracked { missed: t.missed + 1, ..*t });
        }
        for (o, out) in of.iter().zip(outside.iter_mut()) {
            if let Some(k) = o {
                *out += next[*k as usize].pressure;
            }
        }
        state.pockets = next;
    }
}

#[cfg(test)]
pub(crate) mod tests;
