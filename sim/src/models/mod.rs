//! # Models: the physics a scene chooses
//!
//! Each optional piece of physics is a model chosen by name in the scene's config, which
//! owns its parameters and acts on the state it is handed ([`crate::state`]), never on the
//! simulation: the film ([`film`]: the paper's springs, eq. 4-6, the effective thin film,
//! the rim-driven film), surface tension ([`surface_tension`], eq. 2), the viscosity solve
//! ([`viscosity`]), the pressure step ([`pressure`]: the two-stage solve of section 2.3,
//! with the compressible air of eq. 10 in [`air`]), the free surface ([`free_surface`],
//! eq. 3), the walls in the pressure step ([`wall_pressure`]), particle shifting
//! ([`shifting`]), the gas of the pockets the water closes ([`trapped_air`]), the collision model with the wall guard ([`collision`]) and the spray the
//! rim sheds ([`spray`]).

pub mod air;
pub mod collision;
pub mod film;
pub mod free_surface;
pub mod pressure;
pub mod shifting;
pub mod spray;
pub mod surface_tension;
pub mod trapped_air;
pub mod viscosity;
pub mod wall_pressure;
