//! The stages of the time step (the paper's Fig. 4) and the wall-clock time spent in each.

use std::time::Instant;

use serde::ser::{Serialize, SerializeMap, Serializer};

/// A stage of the step, in the order the step runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Neighbour lists (at r^n, and again at the predicted r*).
    Neighbours,
    /// Film classification and conversion, bonds, the film's forces (eq. 4-6).
    Film,
    /// Viscosity, gravity and surface tension (eq. 2, explicit terms).
    ExplicitForces,
    /// Provisional velocity u* and position r* (and an implicit viscosity solve).
    Predict,
    /// The collision model and the wall guard.
    Collisions,
    /// The pockets of trapped air and their gas ([`crate::models::trapped_air`]).
    TrappedAir,
    /// Assembly of the water's PPE (eq. 9).
    PpeAssembly,
    /// Its conjugate-gradient solve (or the single-stage solve).
    PpeSolve,
    /// The pressure gradient's correction of velocity and position (eq. 2, first term).
    Correction,
    /// The air's compressible PPE (eq. 10) and its correction; escaped air leaves.
    AirPressure,
    /// Particle shifting ([`crate::models::shifting`]).
    Shifting,
    /// The spray: drops shed by the rim, their flight and landing ([`crate::models::spray`]).
    Spray,
    /// Wall guard, clock, blow-up check and the bubble's events.
    EndOfStep,
}

impl Stage {
    pub const ALL: [Stage; 13] = [
        Stage::Neighbours,
        Stage::Film,
        Stage::ExplicitForces,
        Stage::Predict,
        Stage::Collisions,
        Stage::TrappedAir,
        Stage::PpeAssembly,
        Stage::PpeSolve,
        Stage::Correction,
        Stage::AirPressure,
        Stage::Shifting,
        Stage::Spray,
        Stage::EndOfStep,
    ];

    /// The stage's name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Neighbours => "neighbours",
            Stage::Film => "film",
            Stage::ExplicitForces => "explicit_forces",
            Stage::Predict => "predict",
            Stage::Collisions => "collisions",
            Stage::TrappedAir => "trapped_air",
            Stage::PpeAssembly => "ppe_assembly",
            Stage::PpeSolve => "ppe_solve",
            Stage::Correction => "correction",
            Stage::AirPressure => "air_pressure",
            Stage::Spray => "spray",
            Stage::Shifting => "shifting",
            Stage::EndOfStep => "end_of_step",
        }
    }
}

/// Wall-clock seconds spent in each stage, summed over steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    seconds: [f64; Stage::ALL.len()],
}

impl Timings {
    /// Seconds spent in `stage`.
    pub fn get(&self, stage: Stage) -> f64 {
        self.seconds[stage as usize]
    }

    /// Adds the time since `t0` to `stage` and returns a new start.
    pub fn add(&mut self, stage: Stage, t0: Instant) -> Instant {
        let now = Instant::now();
        self.seconds[stage as usize] += (now - t0).as_secs_f64();
        now
    }

    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// The seconds spent since `earlier` was taken of the same clock.
    pub fn since(&self, earlier: &Timings) -> Timings {
        Timings { seconds: std::array::from_fn(|k| self.seconds[k] - earlier.seconds[k]) }
    }

    /// Each stage with its seconds, in step order.
    pub fn iter(&self) -> impl Iterator<Item = (Stage, f64)> + '_ {
        Stage::ALL.iter().map(|&s| (s, self.get(s)))
    }
}

impl Serialize for Timings {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(Stage::ALL.len()))?;
        for (stage, secs) in self.iter() {
            m.serialize_entry(stage.name(), &secs)?;
        }
        m.end()
    }
}
