//! The step's guards: warnings of a time-step limit crossed (each once per run; a stalled
//! pressure solve is warned of where it is booked, [`crate::state::State::record_solve`]),
//! and the blow-up check that stops a run with a diagnosis (step, particle, term) while
//! every frame before it is kept.

use rayon::prelude::*;

use super::Simulation;
use crate::SimError;
use crate::particles::Kind;
use crate::state::Warning;

impl Simulation {
    /// Warns, the first time each is crossed, of the limits the coming step breaks.
    pub(crate) fn guard_limits(&mut self) {
        let l = self.limits();
        let clock = self.state.clock;
        for (name, limit, why) in l.broken(clock.dt) {
            let w = match name {
                "CFL" => Warning::Cfl,
                "explicit viscosity" => Warning::Viscous,
                _ => Warning::Capillary,
            };
            self.state.warnings.raise(w, || {
                format!(
                    "step {} (t = {:.6} s): dt = {:.3e} s is above the {name} limit {limit:.3e} s ({why}); the run goes on, but may lose accuracy or blow up (numerics.adaptive keeps dt within the limits)",
                    clock.step, clock.time, clock.dt
                )
            });
        }
    }

    /// Stops the run with a diagnosis if any moving particle has a non-finite or excessive
    /// velocity or has left the domain; `term` names the stage just applied.
    pub(crate) fn check(&self, term: &'static str) -> Result<(), SimError> {
        let p = &self.state.particles;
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
        let clock = self.state.clock;
        Err(SimError::BlowUp { step: clock.step, time: clock.time, id: p.id[i], kind: Kind::FRAME_NAMES[p.kind[i].frame_code() as usize], term, what })
    }
}
