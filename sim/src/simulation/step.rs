//! The time step: semi-implicit MPS (Koshizuka & Oka 1996) for water, with the paper's
//! additions where the scene has them (Fig. 4 of Mita, Chang & Mukai 2015):
//!
//! 1. neighbour lists at r^n;
//! 2. the film stage: classification and conversion, bonds, springs (eq. 4-5) and the
//!    pressure on the film (eq. 6) — the film model's ([`crate::models::film`]);
//! 3. explicit forces of eq. (2): viscosity, gravity, surface tension;
//! 4. the provisional velocity u* and position r*;
//! 5. neighbour lists at r*, the collision model and the wall guard;
//! 6. the pressure step — the pressure solver's ([`crate::models::pressure`]): the water's
//!    PPE (eq. 9) and its correction, then the air's (eq. 10);
//! 7. particle shifting, where the scene asks for it ([`crate::models::shifting`]);
//! 8. the spray, where the scene has it: drops shed by the rim, their flight and landing
//!    ([`crate::models::spray`]);
//! 9. the end of the step: wall guard, clock, blow-up check and the bubble's events.
//!
//! Each stage is handed the parts of the state it changes and is timed under its own name
//! ([`Stage`]).

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use super::Simulation;
use crate::SimError;
use crate::models::collision;
use crate::models::shifting::Shifting;
use crate::numerics::grid::Neighbours;
use crate::particles::{Kind, Particles};
use crate::state::Stage;

impl Simulation {
    /// One time step (the paper's Fig. 4).
    pub fn step(&mut self) -> Result<(), SimError> {
        self.begin_step();
        let nb = self.timed(Stage::Neighbours, |s| s.state.neighbours());
        let (nb, a_film) = self.timed(Stage::Film, |s| s.film_stage(nb));
        let acc = self.timed(Stage::ExplicitForces, |s| s.explicit_forces(&nb));
        self.timed(Stage::Predict, |s| s.predict(&nb, &acc, &a_film))?;
        // The lists at r^n are done with: gone before those at r* are made (the largest
        // arrays of the step, never held twice).
        drop(nb);
        let nb = self.timed(Stage::Neighbours, |s| s.state.neighbours());
        self.timed(Stage::Collisions, |s| s.collisions(&nb))?;
        self.models.pressure.solve(&mut self.state, &nb, self.models.surface_tension.as_deref());
        self.timed(Stage::Shifting, |s| s.shift(&nb))?;
        drop(nb);
        self.timed(Stage::Spray, |s| s.spray());
        self.timed(Stage::EndOfStep, |s| s.end_of_step())
    }

    /// Runs `stage` and books its wall time.
    fn timed<T>(&mut self, stage: Stage, f: impl FnOnce(&mut Self) -> T) -> T {
        let t0 = Instant::now();
        let out = f(self);
        self.state.timings.add(stage, t0);
        out
    }

    /// The step's `dt` (fixed, or chosen by `advance_to`), and the guards' warnings of the
    /// limits it breaks.
    fn begin_step(&mut self) {
        if self.spec.numerics.adaptive.is_none() {
            self.state.clock.dt = self.spec.numerics.dt;
        }
        self.guard_limits();
    }

    /// Stage 2: the film model's stage, or nothing without a film. Returns the neighbour
    /// lists (rebuilt if the film removed particles) and the film's accelerations (m/s^2).
    fn film_stage(&mut self, nb: Neighbours) -> (Neighbours, Vec<DVec3>) {
        match &self.models.film {
            Some(film) => film.stage(&mut self.state, nb),
            None => {
                let n = self.state.particles.len();
                (nb, vec![DVec3::ZERO; n])
            }
        }
    }

    /// Stage 3: the explicit accelerations of eq. (2) but gravity and the film's (m/s^2):
    /// the water's viscosity `nu lap u` (its solver's explicit part), the air's (it sees the
    /// water as moving walls), and surface tension on free-surface water.
    fn explicit_forces(&self, nb: &Neighbours) -> Vec<DVec3> {
        let p = &self.state.particles;
        let mut acc = self.models.viscosity.explicit(p, nb);
        if let Some(air) = &self.spec.air {
            let lap_air = self.ops.laplacian(nb, &p.kind, &p.velocity, |k| k == Kind::Air, |_, _| true);
            acc.par_iter_mut().zip(&lap_air).zip(&p.kind).for_each(|((a, l), k)| {
                if *k == Kind::Air {
                    *a = *l * air.viscosity;
                }
            });
        }
        if let Some(a_st) = self.models.surface_tension.as_ref().and_then(|st| st.accelerations(p, nb)) {
            acc.par_iter_mut().zip(&a_st).for_each(|(a, b)| *a += *b);
        }
        acc
    }

    /// Stage 4: `u* = u + dt (acc + a_film + g)` for water and air, the viscosity solver's
    /// implicit part, then `r* = r + dt u*`.
    fn predict(&mut self, nb: &Neighbours, acc: &[DVec3], a_film: &[DVec3]) -> Result<(), SimError> {
        let (dt, g) = (self.state.clock.dt, DVec3::from_array(self.spec.physics.gravity));
        let p = &mut self.state.particles;
        p.velocity.par_iter_mut().zip(&p.kind).zip(acc).zip(a_film).for_each(|(((u, k), a), af)| {
            if k.is_water() || *k == Kind::Air {
                *u += (*a + *af + g) * dt;
            }
        });
        self.models.viscosity.implicit(p, nb, dt, &mut self.state.solves);
        move_fluid(&mut self.state.particles, dt);
        self.check("viscosity, gravity, surface tension and film forces (explicit part of eq. 2)")
    }

    /// Stage 5: the collision model and the wall guard at r*.
    fn collisions(&mut self, nb: &Neighbours) -> Result<(), SimError> {
        collision::collide(&mut self.state.particles, nb, &self.models.collision, self.state.clock.dt);
        self.contain();
        self.check("collision model")
    }

    /// Stage 7: the shifting model's displacements, over the lists made at r* (the
    /// correction moved the particles by `dt^2 |grad P| / rho`, a small part of `l0`), the
    /// free surface as the pressure step marked it. Air the air's stage took out has left
    /// the end of the arrays; the lists' entries past it are ignored.
    fn shift(&mut self, nb: &Neighbours) -> Result<(), SimError> {
        let (shifting, re, l0, dt) = (self.spec.numerics.shifting, self.ops.re, self.spec.numerics.l0, self.state.clock.dt);
        if shifting == Shifting::None {
            return Ok(());
        }
        shifting.apply(&mut self.state.particles, nb, re, l0, dt);
        self.check("particle shifting")
    }

    /// Stage 8: the spray, where the scene has it: the rim sheds its drops, they fly and
    /// land ([`crate::models::spray`]).
    fn spray(&mut self) {
        let dt = self.state.clock.dt;
        if let (Some(spray), Some(film)) = (&self.models.spray, &self.models.film) {
            spray.stage(&mut self.state, film.as_ref(), dt);
        }
    }

    /// Stage 9: the wall guard after the pressure's correction, the clock, the blow-up
    /// check and the bubble's events.
    fn end_of_step(&mut self) -> Result<(), SimError> {
        self.contain();
        let clock = &mut self.state.clock;
        clock.time += clock.dt;
        clock.step += 1;
        self.check("pressure gradient (eq. 2, first term)")?;
        if let Some(dome) = self.spec.geometry.dome() {
            let s = &self.state;
            let open: Vec<bool> = match &self.models.film {
                Some(f) => (0..s.particles.len()).map(|i| s.particles.kind[i] == Kind::Film && f.in_hole(s, i)).collect(),
                None => Vec::new(),
            };
            let time = s.clock.time;
            let s = &mut self.state;
            s.events.observe(&s.particles, &open, dome, self.spec.numerics.l0, time);
        }
        Ok(())
    }

    /// The wall guard ([`collision::contain`]), each correction counted.
    fn contain(&mut self) {
        if let Some(walls) = &self.models.walls {
            self.state.counters.wall_penetrations += collision::contain(&mut self.state.particles, walls);
        }
    }
}

/// `r += dt u` for water and air.
fn move_fluid(p: &mut Particles, dt: f64) {
    p.position.par_iter_mut().zip(&p.velocity).zip(&p.kind).for_each(|((r, u), k)| {
        if k.is_water() || *k == Kind::Air {
            *r += *u * dt;
        }
    });
}
