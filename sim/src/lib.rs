//! # sim: the MPS solver
//!
//! The particle simulation stage of the pipeline: the Moving Particle Semi-implicit method
//! (Koshizuka & Oka 1996, Nucl. Sci. Eng. 123:421, doi 10.13182/NSE96-A24205) as used by
//! Mita, Chang & Mukai (2015), "3D Simulation of Bubble Rupture by Considering High Density
//! Ratio" (../shared/paper, digest in MODEL.md). Implemented here (paper section 2.2):
//!
//! - the weight function of eq. (7), finite at r = 0, and the number density of eq. (8)
//!   ([`kernel`]);
//! - the MPS gradient, divergence and Laplacian ([`operators`]);
//! - free-surface detection `n_i < beta n0` (eq. 3), or with the neighbours' centroid and
//!   the pressure extrapolated to the surface ([`free_surface`]);
//! - the walls in the pressure step: the paper's solved wall layer, or mirrored pressures
//!   that carry the Neumann condition to every wall and dummy particle ([`wall_pressure`]);
//! - the semi-implicit step ([`step`], the paper's Fig. 4 as named stages): explicit
//!   viscosity and gravity (eq. 2), a collision model ([`collision`]), the pressure Poisson
//!   equation for incompressibility (eq. 9) assembled by [`system`] and solved by
//!   preconditioned conjugate gradients ([`ppe`]; Jacobi, or the two-level preconditioner
//!   of [`deflation`]), and the pressure gradient correction;
//! - the paper's additions as models chosen by name in the scene ([`simulation::Models`]):
//!   the film ([`film`]: the paper's springs, eq. 4-6, or the effective thin film), surface
//!   tension ([`surface_tension`]: the force of eq. 2, or the Young-Laplace jump as the
//!   surface's pressure), the viscosity solve ([`viscosity`]) and the two-stage
//!   pressure solve with compressible air ([`pressure`], [`air`], eq. 10);
//! - particle shifting after the step, which keeps the water's arrangement regular
//!   ([`shifting`], off by default), and the settling of a scene's start by dynamic
//!   relaxation ([`settle`]);
//! - scene builders ([`scene`]) and HDF5 frames ([`frame`]).
//!
//! PPE source term: the default is the mixed source of Tanaka & Masunaga (2010) (velocity
//! divergence plus a small number-density part, `gamma = 0.01`); the classic number-density
//! source of eq. (9) is the option `ppe.source = "number_density"`. See [`params::PpeSource`].
//!
//! Every parallel loop writes one output per particle and every reduction is summed in
//! fixed chunks, so results are the same, bit for bit, at any thread count.

pub mod air;
pub mod checkpoint;
mod collision;
mod compaction;
pub mod deflation;
pub mod events;
pub mod film;
pub mod frame;
pub mod free_surface;
pub mod grid;
mod guards;
pub mod kernel;
pub mod limits;
pub mod operators;
pub mod params;
pub mod particles;
pub mod ppe;
pub mod pressure;
pub mod retraction;
pub mod scene;
pub mod settle;
pub mod shifting;
pub mod simulation;
pub mod stage;
pub mod step;
pub mod surface_tension;
pub mod system;
pub mod viscosity;
pub mod wall_pressure;
pub mod young_laplace;

pub use film::FilmSpec;
pub use params::{Numerics, Physics, Ppe, PpeSource};
pub use particles::{Kind, Particles};
pub use scene::{Bubble, DamBreak, Drop, FlatFilm, Geometry};
pub use simulation::{Counters, SceneSpec, Simulation};
pub use stage::{Stage, Timings};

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
    Frame(#[from] frame::FrameError),
}
