//! The time step: semi-implicit MPS (Koshizuka & Oka 1996) for water, with the paper's
//! additions where the scene has them (Fig. 4 of Mita, Chang & Mukai 2015):
//!
//! 1. neighbour lists at r^n;
//! 2. the film stage: classification and conversion, bonds, springs (eq. 4-5) and the
//!    pressure on the film (eq. 6) — the film model's ([`crate::film`]);
//! 3. explicit forces of eq. (2): viscosity, gravity, surface tension;
//! 4. the provisional velocity u* and position r*;
//! 5. neighbour lists at r*, the collision model and the wall guard;
//! 6. the pressure step — the pressure solver's ([`crate::pressure`]): the water's PPE
//!    (eq. 9) and its correction, then the air's (eq. 10);
//! 7. particle shifting, where the scene asks for it ([`crate::shifting`]);
//! 8. the end of the step: wall guard, clock, blow-up check and the bubble's events.
//!
//! Each stage is timed under its own name ([`Stage`]).

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;

use crate::grid::Neighbours;
use crate::particles::{Kind, Particles};
use crate::simulation::Simulation;
use crate::stage::Stage;
use crate::SimError;

impl Simulation {
    /// One time step (the paper's Fig. 4).
    pub fn step(&mut self) -> Result<(), SimError> {
        self.begin_step();
        let nb = self.timed(Stage::Neighbours, |s| s.neighbours());
        let (nb, a_film) = self.timed(Stage::Film, |s| s.film_stage(nb));
        let acc = self.timed(Stage::ExplicitForces, |s| s.explicit_forces(&nb));
        self.timed(Stage::Predict, |s| s.predict(&nb, &acc, &a_film))?;
        // The lists at r^n are done with: gone before those at r* are made (the largest
        // arrays of the step, never held twice).
        drop(nb);
        let nb = self.timed(Stage::Neighbours, |s| s.neighbours());
        self.timed(Stage::Collisions, |s| s.collisions(&nb))?;
        let pressure = self.pressure.clone();
        pressure.solve(self, &nb);
        self.timed(Stage::Shifting, |s| s.shift(&nb))?;
        self.timed(Stage::EndOfStep, |s| s.end_of_step())
    }

    /// Runs `stage` and books its wall time.
    fn timed<T>(&mut self, stage: Stage, f: impl FnOnce(&mut Self) -> T) -> T {
        let t0 = Instant::now();
        let out = f(self);
        self.timings.add(stage, t0);
        out
    }

    /// The step's `dt` (fixed, or chosen by `advance_to`), and the guards' warnings of the
    /// limits it breaks.
    fn begin_step(&mut self) {
        if self.spec.numerics.adaptive.is_none() {
            self.dt = self.spec.numerics.dt;
        }
        self.guard_limits();
    }

    /// Stage 2: the film model's stage, or nothing without a film. Returns the neighbour
    /// lists (rebuilt if the film removed particles) and the film's accelerations (m/s^2).
    fn film_stage(&mut self, nb: Neighbours) -> (Neighbours, Vec<DVec3>) {
        match self.film.clone() {
            Some(film) => film.stage(self, nb),
            None => {
                let n = self.particles.len();
                (nb, vec![DVec3::ZERO; n])
            }
        }
    }

    /// Stage 3: the explicit accelerations of eq. (2) but gravity and the film's (m/s^2):
    /// the water's viscosity `nu lap u` (its solver's explicit part), the air's (it sees the
    /// water as moving walls), and surface tension on free-surface water.
    fn explicit_forces(&self, nb: &Neighbours) -> Vec<DVec3> {
        let p = &self.particles;
        let mut acc = self.viscosity.explicit(self, nb);
        if let Some(air) = &self.spec.air {
            let lap_air = self.ops.laplacian(nb, &p.kind, &p.velocity, |k| k == Kind::Air, |_, _| true);
            acc.par_iter_mut().zip(&lap_air).zip(&p.kind).for_each(|((a, l), k)| {
                if *k == Kind::Air {
                    *a = *l * air.viscosity;
                }
            });
        }
        if let Some(a_st) = self.surface_tension.as_ref().and_then(|st| st.accelerations(p, nb)) {
            acc.par_iter_mut().zip(&a_st).for_each(|(a, b)| *a += *b);
        }
        acc
    }

    /// Stage 4: `u* = u + dt (acc + a_film + g)` for water and air, the viscosity solver's
    /// implicit part, then `r* = r + dt u*`.
    fn predict(&mut self, nb: &Neighbours, acc: &[DVec3], a_film: &[DVec3]) -> Result<(), SimError> {
        let (dt, g) = (self.dt, DVec3::from_array(self.spec.physics.gravity));
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&p.kind).zip(acc).zip(a_film).for_each(|(((u, k), a), af)| {
            if k.is_water() || *k == Kind::Air {
                *u += (*a + *af + g) * dt;
            }
        });
        let viscosity = self.viscosity.clone();
        viscosity.implicit(self, nb);
        move_fluid(&mut self.particles, dt);
        self.check("viscosity, gravity, surface tension and film forces (explicit part of eq. 2)")
    }

    /// Stage 5: the collision model and the wall guard at r*.
    fn collisions(&mut self, nb: &Neighbours) -> Result<(), SimError> {
        self.collide(nb);
        self.contain();
        self.check("collision model")
    }

    /// Stage 7: the shifting model's displacements, over the lists made at r* (the
    /// correction moved the particles by `dt^2 |grad P| / rho`, a small part of `l0`), the
    /// free surface as the pressure step marked it. Air the air's stage took out has left
    /// the end of the arrays; the lists' entries past it are ignored.
    fn shift(&mut self, nb: &Neighbours) -> Result<(), SimError> {
        let (shifting, re, l0) = (self.spec.numerics.shifting, self.ops.re, self.spec.numerics.l0);
        if shifting == crate::shifting::Shifting::None {
            return Ok(());
        }
        shifting.apply(&mut self.particles, nb, re, l0);
        self.check("particle shifting")
    }

    /// Stage 8: the wall guard after the pressure's correction, the clock, the blow-up
    /// check and the bubble's events.
    fn end_of_step(&mut self) -> Result<(), SimError> {
        self.contain();
        self.time += self.dt;
        self.step += 1;
        self.check("pressure gradient (eq. 2, first term)")?;
        if let Some(dome) = self.spec.geometry.dome() {
            let open: Vec<bool> = match &self.film {
                Some(f) => (0..self.particles.len()).map(|i| self.particles.kind[i] == Kind::Film && f.in_hole(self, i)).collect(),
                None => Vec::new(),
            };
            self.events.observe(&self.particles, &open, dome, self.spec.numerics.l0, self.time);
        }
        Ok(())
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
