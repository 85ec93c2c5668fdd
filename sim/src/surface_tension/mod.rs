//! Surface tension on the water's free surface, by the model `surface_tension.model` names
//! (one file each):
//!
//! - [`particle_count`] (`"particle_count"`, the default): the force of eq. (2)'s fourth
//!   term, `sigma kappa delta N / rho`, on free-surface particles, the curvature from a
//!   particle count (Nomura et al. 2001);
//! - [`pressure_jump`] (`"pressure_jump"`): the Young-Laplace jump `sigma kappa` as the
//!   free surface's Dirichlet pressure in the water's PPE (no body force), the curvature
//!   from a quadric fitted to the surface particles.
//!
//! A model acts either as a force (its [`SurfaceTensionModel::accelerations`]) or through
//! the pressure (its [`SurfaceTensionModel::surface_pressure`]).

pub mod particle_count;
pub mod pressure_jump;

use std::sync::Arc;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::grid::Neighbours;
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

/// The model `spec` names, for water of density `rho` (kg/m^3) at spacing `l0` and
/// influence radius `re` (m).
pub fn build(spec: &crate::params::SurfaceTension, rho: f64, l0: f64, re: f64) -> Arc<dyn SurfaceTensionModel> {
    match spec.model {
        SurfaceTensionMethod::ParticleCount => {
            Arc::new(ParticleCount { curvature: Curvature::new(spec.curvature_radius, l0), sigma: spec.sigma, rho, re, l0 })
        }
        SurfaceTensionMethod::PressureJump => Arc::new(PressureJump { sigma: spec.sigma, re, l0, depth: spec.surface_depth }),
    }
}
