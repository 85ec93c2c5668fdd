//! The scene's spec: its geometry, physical and numerical parameters and the models it
//! chooses, SI units throughout.
//!
//! These types are deserialised straight from a scene's tables in `pipeline.toml`; unknown
//! keys are errors and every key has the default given in its doc comment. Each model's
//! own table is defined beside the model and re-exported here.

use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::scenes::Geometry;

pub use crate::models::air::Air;
pub use crate::models::film::FilmSpec;
pub use crate::models::free_surface::FreeSurface;
pub use crate::models::pressure::PressureSolve;
pub use crate::models::shifting::Shifting;
pub use crate::models::surface_tension::SurfaceTension;
pub use crate::models::trapped_air::TrappedAir;
pub use crate::models::viscosity::ViscositySolve;
pub use crate::models::wall_pressure::WallPressure;
pub use crate::numerics::ppe::{DensityTerm, Ppe, PpeSource, Preconditioner};

/// Fluid properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    /// Water density `rho0'` (kg/m^3). Default 1000 (Table 1).
    pub density: f64,
    /// Kinematic viscosity `nu` (m^2/s). Default 1.0e-6 (water at 20 C).
    pub viscosity: f64,
    /// External acceleration `alpha` of eq. (2) (m/s^2). Default `[0, 0, -9.81]` (z up).
    pub gravity: [f64; 3],
}

impl Default for Physics {
    fn default() -> Self {
        Self { density: 1000.0, viscosity: 1.0e-6, gravity: [0.0, 0.0, -9.81] }
    }
}


/// Numerical parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Numerics {
    /// Initial particle spacing `l0` (m). Required.
    pub l0: f64,
    /// Influence radius `re` in units of `l0` (dimensionless). Default 3.1 (Table 1:
    /// re = 3.1 mm at l0 = 1 mm).
    #[serde(default = "default_re_over_l0")]
    pub re_over_l0: f64,
    /// Time step `dt` (s). Required.
    pub dt: f64,
    /// Free-surface threshold `beta` of eq. (3) (dimensionless). Default 0.97.
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Pairs closer than this fraction of `l0` that approach each other collide
    /// (dimensionless). Default 0.5.
    #[serde(default = "default_collision_distance")]
    pub collision_distance: f64,
    /// The same against wall particles (dimensionless). Default 0.8: above 1/sqrt(2) = 0.707
    /// the wall lattice has no gap that a water particle can slip through between four
    /// wall particles when the free surface has switched the wall's pressure off (a
    /// one-particle sheet on a floor), yet below 1, the water-wall spacing at rest.
    #[serde(default = "default_wall_collision_distance")]
    pub wall_collision_distance: f64,
    /// Coefficient of restitution of the collision model (dimensionless). Default 0.2.
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    /// A water particle faster than this stops the run as a blow-up (m/s). Default 50. (Air
    /// is bounded by its speed of sound.)
    #[serde(default = "default_max_speed")]
    pub max_speed: f64,
    #[serde(default)]
    pub ppe: Ppe,
    /// Adaptive time stepping; left out (the default), every step takes `dt`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<Adaptive>,
    /// The water's weight function: `paper` (eq. 7, the default) or `classic` (`re/r - 1`),
    /// for stability studies.
    #[serde(default, skip_serializing_if = "is_paper_kernel")]
    pub kernel: crate::numerics::kernel::Kernel,
    /// The pressure step: `two_stage` (the paper's, the default) or `single` (one PPE over
    /// water and air, each with its own density), for stability studies.
    #[serde(default, skip_serializing_if = "is_two_stage")]
    pub pressure_solve: PressureSolve,
    /// How the viscous term of eq. (2) is integrated. Default `explicit` (the paper).
    #[serde(default, skip_serializing_if = "is_explicit")]
    pub viscosity_solve: ViscositySolve,
    /// How the walls carry pressure in the water's PPE ([`crate::models::wall_pressure`]):
    /// `solved` (the paper's, the default) or `mirrored`.
    #[serde(default, skip_serializing_if = "is_solved")]
    pub wall_pressure: WallPressure,
    /// Free-surface detection and its pressure ([`crate::models::free_surface`]): `{ model =
    /// "number_density" }` (eq. 3, the default) or `{ model = "centroid", offset = 0.25 }`.
    #[serde(default, skip_serializing_if = "is_number_density")]
    pub free_surface: FreeSurface,
    /// Particle shifting after each step ([`crate::models::shifting`]): `{ model = "none" }` (the
    /// default) or `{ model = "inverse_square", strength = 0.003 }`.
    #[serde(default, skip_serializing_if = "is_unshifted")]
    pub shifting: Shifting,
    /// The least pressure the water's PPE leaves a particle (Pa, gauge: relative to the
    /// atmosphere's). Default 0: the paper's MPS water carries no tension, and a negative
    /// solution is raised to zero. Under a concave free surface the Young-Laplace jump
    /// (`surface_tension.model = "pressure_jump"`) sets the surface particles below the
    /// atmosphere's pressure (`sigma kappa < 0`), and the water under them is below it too;
    /// raised to zero, that water pushes the concave surface outwards harder than the
    /// tension pulls it in. `-101325` is a vacuum's (water that cavitates). The gradient
    /// of eq. (2) takes the least neighbour pressure as its reference (Koshizuka & Oka
    /// 1996), so a negative pressure pulls no pair together.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub pressure_floor: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

fn is_unshifted(s: &Shifting) -> bool {
    *s == Shifting::None
}

fn is_solved(w: &WallPressure) -> bool {
    *w == WallPressure::Solved
}

fn is_number_density(f: &FreeSurface) -> bool {
    *f == FreeSurface::NumberDensity
}

fn is_paper_kernel(k: &crate::numerics::kernel::Kernel) -> bool {
    *k == crate::numerics::kernel::Kernel::Paper
}

fn is_two_stage(p: &PressureSolve) -> bool {
    *p == PressureSolve::TwoStage
}

fn is_explicit(v: &ViscositySolve) -> bool {
    *v == ViscositySolve::Explicit
}

/// Adaptive time stepping: each step takes the smallest of `numerics.dt` and the CFL,
/// viscous and capillary limits of [`crate::numerics::limits`], and never steps past the next output
/// frame (frames stay on their own clock).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Adaptive {
    /// Courant number `C` of the CFL limit `C l0 / u_max` (dimensionless). Default 0.2.
    pub courant: f64,
    /// The step never drops below this (s); a run that would need less stops as a blow-up.
    /// Default 1e-7.
    pub dt_min: f64,
}

impl Default for Adaptive {
    fn default() -> Self {
        Self { courant: 0.2, dt_min: 1e-7 }
    }
}

fn default_re_over_l0() -> f64 {
    3.1
}
fn default_beta() -> f64 {
    0.97
}
fn default_collision_distance() -> f64 {
    0.5
}
fn default_wall_collision_distance() -> f64 {
    0.8
}
fn default_restitution() -> f64 {
    0.2
}
fn default_max_speed() -> f64 {
    50.0
}

impl Numerics {
    /// Spacing `l0` (m) and time step `dt` (s) with every other key at its default, as a
    /// scene table naming only those two would give.
    pub fn with_defaults(l0: f64, dt: f64) -> Self {
        Self {
            l0,
            re_over_l0: default_re_over_l0(),
            dt,
            beta: default_beta(),
            collision_distance: default_collision_distance(),
            wall_collision_distance: default_wall_collision_distance(),
            restitution: default_restitution(),
            max_speed: default_max_speed(),
            ppe: Ppe::default(),
            adaptive: None,
            kernel: Default::default(),
            pressure_solve: PressureSolve::TwoStage,
            viscosity_solve: ViscositySolve::Explicit,
            wall_pressure: WallPressure::Solved,
            free_surface: FreeSurface::NumberDensity,
            shifting: Shifting::None,
            pressure_floor: 0.0,
        }
    }

    /// The influence radius `re` (m).
    pub fn re(&self) -> f64 {
        self.re_over_l0 * self.l0
    }
}

/// Everything that defines a simulation: the scene's geometry and its parameters. The
/// optional parts switch their physics on; a scene leaves out what it does not need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub geometry: Geometry,
    #[serde(default)]
    pub physics: Physics,
    pub numerics: Numerics,
    /// Surface tension on free-surface water (eq. 2, fourth term).
    #[serde(default)]
    pub surface_tension: Option<SurfaceTension>,
    /// Compressible air and its pressure solve (eq. 10, stage 2 of the pressure step).
    #[serde(default)]
    pub air: Option<Air>,
    /// The film model and its parameters (eq. 4-6).
    #[serde(default)]
    pub film: Option<FilmSpec>,
    /// Drops shed by the film's rim ([`crate::models::spray`]); none without this table.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spray: Option<crate::models::spray::SpraySpec>,
    /// The gas of the pockets the water closes over ([`crate::models::trapped_air`]); left
    /// out, a closed pocket is empty and collapses freely.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trapped_air: Option<TrappedAir>,
    /// The start settled by dynamic relaxation before t = 0
    /// ([`crate::simulation::settle`]); left out, the run starts from the builder's lattice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<Settle>,
}

/// The settling of a scene's start ([`crate::simulation::settle`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settle {
    /// How long the start is stepped (s, > 0).
    pub time: f64,
    /// The water's kinematic viscosity while it settles (m^2/s, >= 0).
    pub viscosity: f64,
}

impl Settle {
    /// The reason `self` cannot settle a scene, if any.
    pub fn check(&self) -> Result<(), SimError> {
        if !(self.time > 0.0 && self.time.is_finite()) {
            return Err(SimError::Invalid(format!("settle.time = {} s: give a positive settling time, e.g. 0.2", self.time)));
        }
        if !(self.viscosity >= 0.0 && self.viscosity.is_finite()) {
            return Err(SimError::Invalid(format!("settle.viscosity = {} m^2/s: give a viscosity >= 0, e.g. 1e-4", self.viscosity)));
        }
        Ok(())
    }
}
