//! # sim: the MPS solver
//!
//! The particle simulation stage of the pipeline: the Moving Particle Semi-implicit method
//! (Koshizuka & Oka 1996, Nucl. Sci. Eng. 123:421, doi 10.13182/NSE96-A24205) as used by
//! Mita, Chang & Mukai (2015), "3D Simulation of Bubble Rupture by Considering High Density
//! Ratio" (../shared/paper, digest in MODEL.md), paper section 2.2. The crate's folders are
//! its parts, each building only on those listed before it:
//!
//! - [`particles`]: the particle arrays and their kinds, the data every part shares;
//! - [`numerics`]: the weight function of eq. (7) and the number density of eq. (8), the
//!   neighbour lists, the MPS gradient, divergence and Laplacian, the one assembly of
//!   Laplacian-type systems and the preconditioned conjugate-gradient solver (Jacobi, or
//!   the two-level preconditioner), the time-step limits;
//! - [`state`]: what a step changes: the particles with the film's bonds and the kept
//!   neighbour lists, the spray's drops, the clock, the counters, the bubble's events, the
//!   solves, the stages' timings and the guards' warnings;
//! - [`models`]: the physics a scene chooses by name, each owning its parameters and acting
//!   on the state it is handed: the film (the paper's springs, eq. 4-6, the effective thin
//!   film, the rim-driven film), surface tension (eq. 2, or the Young-Laplace jump as the
//!   surface's pressure), the viscosity solve, the two-stage pressure solve with
//!   compressible air (section 2.3, eq. 9-10), the free surface (eq. 3), the walls in the
//!   pressure step, particle shifting, the collision model, and the spray a real film's rim
//!   sheds (Lhuissier & Villermaux 2012: drops of their own diameter under gravity and
//!   drag);
//! - [`scenes`]: the scene builders (dam break, drop, flat film, the bubble on water with
//!   its Young-Laplace equilibrium shape);
//! - [`params`]: the scene's spec as the config gives it ([`SceneSpec`]);
//! - [`output`]: the HDF5 frames and the checkpoints;
//! - [`simulation`]: the state and the models side by side, and the semi-implicit step
//!   ([`simulation::step`], the paper's Fig. 4 as named stages) with its guards and the
//!   settling of a scene's start;
//! - [`cases`]: validation runs the solver measures itself on (a film's retraction).
//!
//! PPE source term: the default is the mixed source of Tanaka & Masunaga (2010) (velocity
//! divergence plus a small number-density part, `gamma = 0.01`); the classic number-density
//! source of eq. (9) is the option `ppe.source = "number_density"`. See [`PpeSource`].
//!
//! Every parallel loop writes one output per particle and every reduction is summed in
//! fixed chunks, so results are the same, bit for bit, at any thread count.

pub mod cases;
pub mod models;
pub mod numerics;
pub mod output;
pub mod params;
pub mod particles;
pub mod scenes;
pub mod simulation;
pub mod state;

pub use models::film::FilmSpec;
pub use params::{Numerics, Physics, Ppe, PpeSource, SceneSpec};
pub use particles::{Kind, Particles};
pub use scenes::{Bubble, DamBreak, Drop, FlatFilm, Geometry};
pub use simulation::Simulation;
pub use state::{Counters, Stage, State, Timings};

/// Errors of the simulation stage.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("invalid scene: {0}")]
    Invalid(String),
    /// A numerical blow-up: the run stops here; frames written before are kept.
    #[error("blow-up at step {step} (t = {time:.6} s): particle id {id} ({kind}) has {what}, after {term}")]
    BlowUp {
        step: u64,
        time: f64,
        id: u32,
        kind: &'static str,
        term: &'static str,
        what: String,
    },
    #[error(transparent)]
    Frame(#[from] output::frame::FrameError),
}
