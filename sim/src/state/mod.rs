//! # The solver's state
//!
//! What a step changes, apart from the models that change it ([`crate::simulation`] holds
//! the two side by side, the way rapier's pipeline is handed its body and collider sets):
//! the particles ([`crate::particles`]) with the film's bonds ([`bonds`]) and the kept
//! neighbour lists, the spray's drops ([`drops`]), the pockets of trapped air ([`pockets`]), the clock, and the run's records: the
//! film's and the air's counters, the bubble's events ([`events`]), the pressure solves,
//! the stages' wall time ([`stage`]) and the guards' warnings. A model is handed the state (or the parts of it
//! it changes), never the simulation.

pub mod bonds;
pub mod drops;
pub mod events;
pub mod pockets;
pub mod stage;

use serde::{Deserialize, Serialize};

pub use bonds::{Bonds, SPRAY_PARTICLES};
pub use drops::Drops;
pub use events::Events;
pub use pockets::Pocket;
pub use stage::{Stage, Timings};

use crate::numerics::grid::{Neighbours, SkinLists};
use crate::numerics::ppe::{Ppe, SolveStats};
use crate::particles::{Kind, Particles};

/// The simulated time, the steps taken and the step being taken.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Clock {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The time step (s) of the step being taken: `numerics.dt`, or with adaptive time
    /// stepping the one chosen for it.
    pub dt: f64,
}

/// Counters of the film and the air over the run.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct Counters {
    /// Times a particle crossed a wall's plane and was put back (see
    /// [`crate::models::collision::contain`]).
    #[serde(default)]
    pub wall_penetrations: u64,
    pub bonds_broken: u64,
    pub became_film: u64,
    pub film_to_water: u64,
    pub air_deleted: u64,
    /// Thin-film particles gathered into a rim that returned to water on top of another
    /// particle and were absorbed by it (see [`crate::models::film::thin::absorb_gathered`]).
    #[serde(default)]
    pub film_absorbed: u64,
    /// Thin-film particles that left the film with no water within `re`: unresolved spray,
    /// removed with their momentum. In the rim film: the particles of the nucleated hole,
    /// removed, their mass given to the hole's first rim.
    #[serde(default)]
    pub film_spray: u64,
    /// Holes opened by the rim film's nucleation (`film.rupture`).
    #[serde(default)]
    pub holes_nucleated: u64,
    /// The real film's mass at t = 0 (kg; the rim film's).
    #[serde(default)]
    pub film_mass_start: f64,
    /// The mass (kg) of rim that reached the water (the rim film's).
    #[serde(default)]
    pub film_mass_to_water: f64,
    /// Drops shed by the rim ([`crate::models::spray`]).
    #[serde(default)]
    pub drops_shed: u64,
    /// Drops that reached the water.
    #[serde(default)]
    pub drops_landed: u64,
    /// Drops that left the tank.
    #[serde(default)]
    pub drops_left: u64,
    /// The mass (kg) of the drops that reached the water.
    #[serde(default)]
    pub drop_mass_to_water: f64,
    /// The mass (kg) of the drops that left the tank.
    #[serde(default)]
    pub drop_mass_left: f64,
    /// Pockets of air the water closed over ([`crate::models::trapped_air`]).
    #[serde(default)]
    pub pockets_closed: u64,
}

/// Which pressure solve a [`SolveStats`] is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solve {
    /// The water's PPE (eq. 9).
    Water,
    /// The air's compressible PPE (eq. 10).
    Air,
    /// One PPE over water and air (the single-stage solve).
    SingleStage,
}

impl Solve {
    fn name(self) -> &'static str {
        match self {
            Solve::Water => "water",
            Solve::Air => "air",
            Solve::SingleStage => "single-stage",
        }
    }
}

/// The pressure solves: the last of the water and of the air, and the iterations of every
/// conjugate-gradient solve so far (water, air and an implicit viscosity's).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Solves {
    /// The last water (or single-stage) solve.
    pub water: SolveStats,
    /// The last air solve.
    pub air: SolveStats,
    /// Iterations summed over all steps.
    pub iterations: u64,
}

/// A warning of the guards, raised once per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Warning {
    Cfl,
    Viscous,
    Capillary,
    WaterPpe,
    AirPpe,
    /// A lattice column on a bubble's axis ([`crate::scenes::Geometry::axis_column`]).
    AxisColumn,
}

/// The guards' warnings: each kind raised once per run, its message kept until the caller
/// takes it ([`Warnings::take`]).
#[derive(Debug, Clone, Default)]
pub struct Warnings {
    messages: Vec<String>,
    raised: Vec<Warning>,
}

impl Warnings {
    /// Raises `w` with the message `text` makes, unless it was raised before.
    pub fn raise(&mut self, w: Warning, text: impl FnOnce() -> String) {
        if !self.raised.contains(&w) {
            self.raised.push(w);
            self.messages.push(text());
        }
    }

    /// The warnings raised since the last call.
    pub fn take(&mut self) -> Vec<String> {
        std::mem::take(&mut self.messages)
    }
}

/// Everything a step changes.
pub struct State {
    pub particles: Particles,
    /// The film's bonds, per particle (empty without a film).
    pub bonds: Bonds,
    /// The spray's drops (empty without spray).
    pub drops: Drops,
    /// The pockets of trapped air (empty without the trapped-air model).
    pub pockets: Vec<Pocket>,
    pub clock: Clock,
    pub counters: Counters,
    pub events: Events,
    pub solves: Solves,
    pub timings: Timings,
    pub warnings: Warnings,
    /// The step's neighbour lists, kept with a skin between builds ([`SkinLists`]).
    lists: SkinLists,
}

impl State {
    /// The state at t = 0 of `particles`, with no bonds, neighbour lists of radius `re`
    /// (m) kept with a skin of `skin` (m), a first step of `dt` (s), and events that count
    /// the film particles there are now.
    pub fn new(particles: Particles, re: f64, skin: f64, dt: f64) -> Self {
        let n = particles.len();
        let film0 = particles.kind.iter().filter(|k| **k == Kind::Film).count();
        Self {
            particles,
            bonds: Bonds::new(n),
            drops: Drops::default(),
            pockets: Vec::new(),
            clock: Clock { time: 0.0, step: 0, dt },
            counters: Counters::default(),
            events: Events::new(film0),
            solves: Solves::default(),
            timings: Timings::default(),
            warnings: Warnings::default(),
            lists: SkinLists::new(re, skin),
        }
    }

    /// Neighbour lists of every particle but the dummy wall layers, which need none: the
    /// one way the step builds them. Each list is in index order; the candidates are kept
    /// between calls with a skin ([`SkinLists`]).
    pub fn neighbours(&mut self) -> Neighbours {
        use rayon::prelude::*;
        let wanted: Vec<bool> = self.particles.kind.par_iter().map(|k| *k != Kind::Dummy).collect();
        self.lists.neighbours(&self.particles.position, &wanted)
    }

    /// Candidate searches of the kept neighbour lists so far (for the benchmarks).
    pub fn neighbour_searches(&self) -> u64 {
        self.lists.rebuilds
    }

    /// Removes the particles marked in `remove`, keeping the others in order, and
    /// renumbers the bonds and the kept neighbour candidates (those of a removed particle
    /// go with it): the one compaction of the particle arrays, used by every rule that
    /// takes particles out of the scene (escaped air, absorbed film). Returns how many were
    /// removed.
    pub fn remove_particles(&mut self, remove: &[bool]) -> usize {
        let keep: Vec<bool> = remove.iter().map(|r| !r).collect();
        let mut new_index = vec![u32::MAX; remove.len()];
        let mut w = 0u32;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                new_index[i] = w;
                w += 1;
            }
        }
        let removed = remove.len() - w as usize;
        if removed == 0 {
            return 0;
        }
        self.particles.retain(&keep);
        self.bonds.compact(&keep, &new_index);
        self.lists.compact(&keep, &new_index);
        removed
    }

    /// Books pressure solve `which` (the last of its kind, its iterations) and warns, the
    /// first time, of one that stopped short of the tolerance of `ppe`.
    pub fn record_solve(&mut self, which: Solve, st: SolveStats, ppe: &Ppe) {
        match which {
            Solve::Air => self.solves.air = st,
            Solve::Water | Solve::SingleStage => self.solves.water = st,
        }
        self.solves.iterations += st.iterations as u64;
        let w = if which == Solve::Air { Warning::AirPpe } else { Warning::WaterPpe };
        let (tol, clock) = (ppe.tolerance, self.clock);
        if !st.converged && st.residual > tol {
            self.warnings.raise(w, || {
                format!(
                    "step {} (t = {:.6} s): the {} PPE stalled at residual {:.2e} after {} iterations (numerics.ppe.tolerance = {tol:.0e}, max_iterations = {}); later stalls are not reported",
                    clock.step,
                    clock.time,
                    which.name(),
                    st.residual,
                    st.iterations,
                    ppe.max_iterations
                )
            });
        }
    }
}
