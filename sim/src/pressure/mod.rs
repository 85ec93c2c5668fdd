//! The pressure step of Fig. 4: a pressure solve, chosen by name
//! (`numerics.pressure_solve`), and the correction of velocities and positions by the
//! pressure gradient (eq. 2, first term).
//!
//! - [`two_stage`] (`"two_stage"`, the paper's and the default): the water's PPE with the
//!   air's pressure as Dirichlet values, then, where the scene has air, the air's
//!   compressible PPE (eq. 10) with the water frozen as walls;
//! - [`single_stage`] (`"single"`, a scene with air only): one PPE over water and air,
//!   each with its own density: what the paper's split avoids, for stability studies.

pub mod single_stage;
pub mod two_stage;

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::grid::Neighbours;
use crate::simulation::Simulation;

/// The pressure step with air, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureSolve {
    /// The paper's: the water's PPE with the air's pressure as Dirichlet values, then the
    /// air's compressible PPE with the water frozen.
    #[default]
    TwoStage,
    /// One PPE over water and air together, `lap P = rho_i / dt^2 (n* - n0) / n0` with each
    /// particle's own density and `u' = -dt / rho_i grad P`: what the paper's split avoids.
    Single,
}

/// A pressure solver: the pressure stages of the step.
pub trait PressureSolver: Send + Sync + std::fmt::Debug {
    /// The solver's name in the config.
    fn name(&self) -> &'static str;
    /// What it runs, for the log.
    fn summary(&self, with_air: bool) -> &'static str;
    /// Solves for the pressure at the predicted positions (neighbour lists `nb`) and
    /// corrects velocities and positions; times its own stages in `sim.timings`.
    fn solve(&self, sim: &mut Simulation, nb: &Neighbours);
}

/// The solver `choice` names for a scene with or without air: the single-stage solve
/// needs air (without it, both are the water's PPE).
pub fn build(choice: PressureSolve, with_air: bool) -> Arc<dyn PressureSolver> {
    match (choice, with_air) {
        (PressureSolve::Single, true) => Arc::new(single_stage::SingleStage),
        _ => Arc::new(two_stage::TwoStage),
    }
}
