//! The step's guards: warnings of a time-step limit crossed or a pressure solve stalled
//! (each once per run), and the blow-up check that stops a run with a diagnosis (step,
//! particle, term) while every frame before it is kept.

use rayon::prelude::*;

use crate::particles::Kind;
use crate::ppe::SolveStats;
use crate::simulation::{Simulation, Warning};
use crate::SimError;

impl Simulation {
    /// The guards' warnings since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Whether `w` is raised for the first time (and marks it raised).
    fn first(&mut self, w: Warning) -> bool {
        let first = !self.warned.contains(&w);
        if first {
            self.warned.push(w);
        }
        first
    }

    /// Warns, the first time each is crossed, of the limits the coming step breaks.
    pub(crate) fn guard_limits(&mut self) {
        let l = self.limits();
        for (name, limit, why) in l.broken(self.dt) {
            let w = match name {
                "CFL" => Warning::Cfl,
                "explicit viscosity" => Warning::Viscous,
                _ => Warning::Capillary,
            };
            if self.first(w) {
                self.warnings.push(format!(
                    "step {} (t = {:.6} s): dt = {:.3e} s is above the {name} limit {limit:.3e} s ({why}); the run goes on, but may lose accuracy or blow up (numerics.adaptive keeps dt within the limits)",
                    self.step, self.time, self.dt
                ));
            }
        }
    }

    /// Warns, the first time, of a pressure solve (`which`: "water", "air" or
    /// "single-stage") that stopped short of its tolerance.
    pub(crate) fn guard_solve(&mut self, which: &str, st: SolveStats) {
        let w = if which == "air" { Warning::AirPpe } else { Warning::WaterPpe };
        let tol = self.spec.numerics.ppe.tolerance;
        if !st.converged && st.residual > tol && self.first(w) {
            self.warnings.push(format!(
                "step {} (t = {:.6} s): the {which} PPE stalled at residual {:.2e} after {} iterations (numerics.ppe.tolerance = {tol:.0e}, max_iterations = {}); later stalls are not reported",
                self.step, self.time, st.residual, st.iterations, self.spec.numerics.ppe.max_iterations
            ));
        }
    }

    /// Stops the run with a diagnosis if any moving particle has a non-finite or excessive
    /// velocity or has left the domain; `term` names the stage just applied.
    pub(crate) fn check(&self, term: &'static str) -> Result<(), SimError> {
        let p = &self.particles;
        let water_max = self.spec.numerics.max_speed;
        let air_max = self.spec.air.as_ref().map_or(f64::INFINITY, |a| a.speed_of_sound);
        let max_speed = |k: Kind| if k == Kind::Air { air_max } else { water_max };
        let (lo, hi) = self.domain;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            let (r, u, k) = (p.position[i], p.velocity[i], p.kind[i]);
            (k.is_water() || k == Kind::Air)
                && (!r.is_finite() || !u.is_finite() || u.length() > max_speed(k) || r.cmplt(lo).any() || r.cmpgt(hi).any())
        });
        let Some(i) = bad else { return Ok(()) };
        let (r, u) = (p.position[i], p.velocity[i]);
        let what = if !u.is_finite() || !r.is_finite() {
            format!("non-finite state (position {r}, velocity {u})")
        } else if p.kind[i] == Kind::Air && u.length() > air_max {
            format!("speed {:.3} m/s above the speed of sound air.speed_of_sound = {air_max} m/s", u.length())
        } else if u.length() > water_max {
            format!("speed {:.3} m/s above numerics.max_speed = {water_max} m/s", u.length())
        } else {
            format!("left the domain at {r} m (allowed {lo} .. {hi} m)")
        };
        Err(SimError::BlowUp { step: self.step, time: self.time, id: p.id[i], kind: Kind::FRAME_NAMES[p.kind[i].frame_code() as usize], term, what })
    }
}
