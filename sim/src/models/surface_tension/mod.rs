//! Surface tension on the water's free surface, by the model `surface_tension.model` names
//! (one file each):
//!
//! - [`particle_count`] (`"particle_count"`, the default): the force of eq. (2)'s fourth
//!   term, `sigma kappa delta N / rho`, on free-surface particles, the curvature from a
//!   particle count (Nomura et al. 2001);
//! - [`pressure_jump`] (`"pressure_jump"`): the Young-Laplace jump `sigma kappa` as the
//!   free surface's Dirichlet pressure in the water's PPE (no body force), the curvature
//!   from a quadric fitted to the surface particles (or from the turn of their normals,
//!   `curvature_fit = "normals"`).
//!
//! A model acts either as a force (its [`SurfaceTensionModel::accelerations`]) or through
//! the pressure (its [`SurfaceTensionModel::surface_pressure`]).

pub mod particle_count;
pub mod pressure_jump;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::numerics::grid::Neighbours;
use crate::particles::Particles;

pub use particle_count::{accelerations, lattice_fractions, Curvature, ParticleCount};
pub use pressure_jump::PressureJump;

/// A surface-tension model, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceTensionMethod {
    /// The force of eq. (2) with the curvature from the liquid share of a particle count
    /// (Nomura et al. 2001).
    #[default]
    ParticleCount,
    /// The Young-Laplace jump as the free surface's pressure, curvature by a quadric fit.
    PressureJump,
}

/// A surface-tension model: a force on the surface, or a jump of its pressure.
pub trait SurfaceTensionModel: Send + Sync + std::fmt::Debug {
    fn name(&self) -> &'static str;
    /// The model and the options it runs with, for the run's summary.
    fn describe(&self) -> String {
        self.name().to_string()
    }
    /// The surface-tension coefficient `sigma` (N/m).
    fn sigma(&self) -> f64;
    /// Accelerations (m/s^2) of every particle, for a model that acts as a force of
    /// eq. (2); `None` for one that acts through the pressure.
    fn accelerations(&self, p: &Particles, nb: &Neighbours) -> Option<Vec<DVec3>>;
    /// The pressure jump `P_s - P_out` (Pa) across the surface at every free-surface
    /// particle (zero elsewhere), added to the Dirichlet pressure of the water's PPE; `None`
    /// for a model that acts as a force.
    fn surface_pressure(&self, _p: &Particles, _nb: &Neighbours) -> Option<Vec<f64>> {
        None
    }
}

/// Surface tension on free-surface water (eq. 2, fourth term). A scene without this table
/// computes none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTension {
    /// The model (see [`crate::models::surface_tension`]). Default `particle_count`.
    #[serde(default)]
    pub model: SurfaceTensionMethod,
    /// Surface tension coefficient `sigma` (N/m). Table 1: 0.0727.
    pub sigma: f64,
    /// The `particle_count` model's radius of the count that gives the curvature, in units
    /// of `l0` (dimensionless). Default 3.1 (= re).
    #[serde(default = "default_curvature_radius")]
    pub curvature_radius: f64,
    /// The `pressure_jump` model's depth of the outer particles' centres below the
    /// surface, in units of `l0` (dimensionless): the fitted curvature is carried out by
    /// it. Default 0.8 (a settled surface; a lattice's top layer is at 0.5).
    #[serde(default = "default_surface_depth")]
    pub surface_depth: f64,
    /// The `pressure_jump` model's one weighted average of the fitted curvatures over the
    /// surface neighbours after the fit (default true). The average quiets the curvature's
    /// noise on a disordered surface (0.016 against 0.051 / l0) and halves again the
    /// tension a short wave feels (a capillary wave of 10 l0 runs as at 0.47 sigma with it,
    /// 0.58 without; validation case `standing_wave`).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub curvature_average: bool,
    /// The `pressure_jump` model's fit of the curvature (default `quadric`): a height
    /// function over the surface particles, or the normals' tangential gradient (exact on a
    /// sphere or a cylinder of any radius; see [`pressure_jump`]).
    #[serde(default, skip_serializing_if = "CurvatureFit::is_quadric")]
    pub curvature_fit: CurvatureFit,
    /// The `pressure_jump` model's fitted curvatures sharpened by their average,
    /// `2 kappa - <kappa>` (an unsharp mask), in the average's place (default false): the
    /// fit's and the average's loss on a short wave undone to first order (see
    /// [`pressure_jump::sharpen`]), at the price of the unaveraged fit's noise, doubled.
    #[serde(default, skip_serializing_if = "is_false")]
    pub curvature_sharpen: bool,
}

/// How the `pressure_jump` model fits the surface's curvature.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CurvatureFit {
    /// A quadric height function `h(x, y)` fitted to the surface particles' positions.
    #[default]
    Quadric,
    /// The tangential gradient of the surface particles' normals, `n_j - n_i = G (r_j - r_i)`.
    Normals,
}

impl CurvatureFit {
    fn is_quadric(&self) -> bool {
        *self == CurvatureFit::Quadric
    }
}

fn yes() -> bool {
    true
}

fn is_true(v: &bool) -> bool {
    *v
}

fn is_false(v: &bool) -> bool {
    !*v
}

fn default_surface_depth() -> f64 {
    0.8
}

fn default_curvature_radius() -> f64 {
    3.1
}

/// The model `spec` names, for water of density `rho` (kg/m^3) at spacing `l0` and
/// influence radius `re` (m), in a tank whose inside is the box `walls` (lower and upper
/// corners, m; `None` without one).
pub fn build(spec: &SurfaceTension, rho: f64, l0: f64, re: f64, walls: Option<(DVec3, DVec3)>) -> Box<dyn SurfaceTensionModel> {
    match spec.model {
        SurfaceTensionMethod::ParticleCount => {
            Box::new(ParticleCount { curvature: Curvature::new(spec.curvature_radius, l0), sigma: spec.sigma, rho, re, l0 })
        }
        SurfaceTensionMethod::PressureJump => {
            Box::new(PressureJump { sigma: spec.sigma, re, l0, depth: spec.surface_depth, walls, average: spec.curvature_average, fit: spec.curvature_fit, sharpen: spec.curvature_sharpen })
        }
    }
}
