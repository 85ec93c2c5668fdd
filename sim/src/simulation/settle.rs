//! Settling a scene's start by dynamic relaxation (`settle` in a scene): the particles of a
//! scene builder sit on a cubic lattice, so a curved free surface starts as terraces whose
//! excess surface energy sets the water ringing. A settled start steps the scene for
//! `settle.time` with the water's viscosity raised to `settle.viscosity`, which damps the
//! capillary waves the terraces start (Lamb's decay time `R^2 / ((l - 1)(2l + 1) nu)` of
//! mode l), then sets every velocity to zero and the clock back to 0: the run begins from
//! the particles' own equilibrium arrangement, as the particle packing of Colagrossi,
//! Bouscasse, Antuono & Marrone (2012), "Particle packing algorithm for SPH schemes",
//! Comput. Phys. Commun. 183:1641, doi 10.1016/j.cpc.2012.02.032, prepares an SPH start
//! (there by a fictitious damped dynamics; here by the scene's own). A drop of R = 10 l0
//! at l0 = 0.5 mm at water's viscosity, settled for 0.2 s at 1e-4 m^2/s and shifted
//! ([`crate::models::shifting`]), moves at most at 0.006 m/s over the next 0.1 s; from the lattice
//! it moves at 0.05 m/s within 5 ms.
//!
//! The pressure field is kept (the solver's first guess); counters, events, timings and
//! PPE iteration totals start from zero. A scene with a film is not settled: its bonds are
//! made at t = 0 between the particles where the builder put them.

use super::{Models, Simulation};
use crate::SimError;
use crate::params::Settle;
use crate::state::{Counters, Events, Solves, Timings};

impl Simulation {
    /// Steps the start for `settle.time` at `settle.viscosity`, then starts the run from
    /// rest at t = 0 (the module doc). An error of a step names the settling.
    pub(crate) fn settle(&mut self, settle: &Settle) -> Result<(), SimError> {
        settle.check()?;
        if self.models.film.is_some() {
            return Err(SimError::Invalid("settle: a scene with a film cannot be settled (its bonds are made at t = 0); remove the settle table".into()));
        }
        // The models own their parameters: built again at the settling viscosity, and
        // again at the scene's after.
        let nu = self.spec.physics.viscosity;
        self.spec.physics.viscosity = settle.viscosity;
        self.models = Models::build(&self.spec, &self.ops);
        let mut outcome = Ok(());
        while outcome.is_ok() && self.state.clock.time < settle.time - 1e-9 * settle.time {
            outcome = self.step();
        }
        self.spec.physics.viscosity = nu;
        self.models = Models::build(&self.spec, &self.ops);
        outcome.map_err(|e| SimError::Invalid(format!("while the start settled (settle.time = {} s): {e}", settle.time)))?;
        let s = &mut self.state;
        s.particles.velocity.iter_mut().for_each(|u| *u = glam::DVec3::ZERO);
        s.clock.time = 0.0;
        s.clock.step = 0;
        s.solves = Solves { iterations: 0, ..s.solves };
        s.timings = Timings::default();
        s.counters = Counters::default();
        s.events = Events::new(0);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::surface_tension::SurfaceTensionMethod;
    use crate::params::{Numerics, Physics, SceneSpec, SurfaceTension};
    use crate::scenes::{Drop, Geometry};

    const L0: f64 = 1e-3;

    /// A drop of R = 4 l0 without gravity, the pressure-jump tension on the centroid surface,
    /// shifted.
    fn drop(settle: Option<Settle>) -> SceneSpec {
        SceneSpec {
            geometry: Geometry::Drop(Drop { radius: 4.0 * L0 }),
            physics: Physics { density: 1000.0, viscosity: 1e-6, gravity: [0.0; 3] },
            numerics: Numerics {
                free_surface: crate::models::free_surface::FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() },
                shifting: crate::models::shifting::Shifting::InverseSquare { strength: 0.003, rate: None, surface: Default::default() },
                ..Numerics::with_defaults(L0, 1e-4)
            },
            surface_tension: Some(SurfaceTension { model: SurfaceTensionMethod::PressureJump, sigma: 0.0727, curvature_radius: 3.1, surface_depth: 0.8, curvature_average: true, curvature_fit: Default::default(), curvature_sharpen: false }),
            air: None,
            film: None,
            spray: None,
            trapped_air: None,
            settle,
        }
    }

    /// Settled for 20 ms, the drop starts at rest at t = 0 with its own viscosity and clean
    /// counters, its particles moved off the lattice. (That a settled start stays near rest
    /// is the static drop's bound in validation.toml: 0.006 m/s at R = 10 l0, 0.18 m/s from
    /// the lattice.)
    #[test]
    fn a_settled_drop_starts_at_rest_at_t_0() {
        let lattice = Simulation::new(drop(None)).unwrap();
        let settled = Simulation::new(drop(Some(Settle { time: 0.02, viscosity: 1e-4 }))).unwrap();
        assert_eq!((settled.state.clock.time, settled.state.clock.step, settled.state.solves.iterations), (0.0, 0, 0));
        assert_eq!(settled.state.timings.total(), 0.0);
        assert!(settled.state.particles.velocity.iter().all(|u| *u == glam::DVec3::ZERO));
        assert_eq!(settled.spec.physics.viscosity, 1e-6, "the scene's viscosity is put back");
        let moved = lattice.state.particles.position.iter().zip(&settled.state.particles.position).map(|(a, b)| a.distance(*b)).fold(0.0, f64::max);
        assert!(moved > 0.05 * L0, "the particles moved at most {moved:.2e} m while settling");
    }

    #[test]
    fn a_bad_settle_is_refused_with_its_key() {
        for (settle, key) in [(Settle { time: -1.0, viscosity: 1e-4 }, "settle.time"), (Settle { time: 0.01, viscosity: f64::NAN }, "settle.viscosity")] {
            let err = Simulation::new(drop(Some(settle))).err().expect("refused").to_string();
            assert!(err.contains(key), "{err}");
        }
    }
}
