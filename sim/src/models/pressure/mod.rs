//! The pressure step of Fig. 4: a pressure solve, chosen by name
//! (`numerics.pressure_solve`), and the correction of velocities and positions by the
//! pressure gradient (eq. 2, first term).
//!
//! - [`two_stage`] (`"two_stage"`, the paper's and the default): the water's PPE with the
//!   air's pressure as Dirichlet values, then, where the scene has air, the air's
//!   compressible PPE (eq. 10) with the water frozen as walls;
//! - [`single_stage`] (`"single"`, a scene with air only): one PPE over water and air,
//!   each with its own density: what the paper's split avoids, for stability studies.
//!
//! Where a floating bubble's film is held at its equilibrium (the rim film's intact cap),
//! the two-stage solve puts the water beside it and the sealed bubble's air at that
//! equilibrium ([`held_film`]).

pub mod held_film;
pub mod single_stage;
pub mod two_stage;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::models::air::AirScene;
pub use held_film::HeldFilm;
use crate::models::free_surface::FreeSurface;
use crate::models::surface_tension::SurfaceTensionModel;
use crate::models::trapped_air::TrappedAirModel;
use crate::models::wall_pressure::{Mirror, WallPressure};
use crate::numerics::grid::Neighbours;
use crate::numerics::operators::Operators;
use crate::numerics::ppe::Ppe;
use crate::particles::Particles;
use crate::state::State;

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
    /// corrects velocities and positions, with the surface-tension model's pressure jump
    /// at the free surface where the scene has one; books its solves in `state.solves` and
    /// times its own stages in `state.timings`.
    fn solve(&self, state: &mut State, nb: &Neighbours, tension: Option<&dyn SurfaceTensionModel>);
}

/// What the pressure step needs of the scene, taken from its spec once.
#[derive(Debug, Clone)]
pub struct PressureScene {
    pub ops: Operators,
    /// Water density `rho` (kg/m^3).
    pub density: f64,
    /// Gravity (m/s^2), for the mirrored walls' hydrostatic increment.
    pub gravity: DVec3,
    /// Particle spacing `l0` (m).
    pub l0: f64,
    /// The free-surface threshold `beta` of eq. (3) (dimensionless).
    pub beta: f64,
    /// The least pressure (Pa, gauge) the water's PPE leaves a particle
    /// (`numerics.pressure_floor`).
    pub pressure_floor: f64,
    pub free_surface: FreeSurface,
    pub wall_pressure: WallPressure,
    /// The tank's inside, lower and upper corners (m).
    pub tank: (DVec3, DVec3),
    /// The PPE's source, solver and preconditioner.
    pub ppe: Ppe,
    /// Whether the film is a membrane ([`crate::models::film::Coupling::Membrane`]): not
    /// moved by the water's pressure gradient, and a free surface to the water beside it.
    pub membrane: bool,
    /// The air and its solve, where the scene has air.
    pub air: Option<AirScene>,
    /// The gas of the pockets the water closes, where the scene asks for it.
    pub trapped_air: Option<TrappedAirModel>,
    /// The equilibrium where a held film meets the water ([`held_film`]), where the scene
    /// has one: a floating bubble's rim film with `film.foot = "held"`. The two-stage
    /// solve's; the single-stage one has no Dirichlet air pressure to set.
    pub held_film: Option<HeldFilm>,
}

impl PressureScene {
    /// The step's mirrored-wall condition at step `dt` (s) for the particles `p`, where
    /// the scene asks for it.
    pub fn mirror(&self, dt: f64, p: &Particles) -> Option<Mirror> {
        (self.wall_pressure == WallPressure::Mirrored).then(|| Mirror::new(self.density, dt, self.gravity, self.tank, &p.position, &p.kind))
    }
}

/// The solver `choice` names for `scene`: the single-stage solve needs air (without it,
/// both are the water's PPE).
pub fn build(choice: PressureSolve, scene: PressureScene) -> Box<dyn PressureSolver> {
    match (choice, scene.air.is_some()) {
        (PressureSolve::Single, true) => Box::new(single_stage::SingleStage { scene }),
        _ => Box::new(two_stage::TwoStage { scene }),
    }
}
