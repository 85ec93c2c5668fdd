//! Physical and numerical parameters of a scene, SI units throughout.
//!
//! These types are deserialised straight from a scene's tables in `pipeline.toml`; unknown
//! keys are errors and every key has the default given in its doc comment.

use serde::{Deserialize, Serialize};

pub use crate::film::FilmSpec;
pub use crate::pressure::PressureSolve;
pub use crate::free_surface::FreeSurface;
pub use crate::shifting::Shifting;
pub use crate::viscosity::ViscositySolve;
pub use crate::wall_pressure::WallPressure;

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

/// Source term of the pressure Poisson equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PpeSource {
    /// Eq. (9): `-lap P = rho/dt^2 (n* - n0)/n0` (Koshizuka & Oka 1996). Keeps the number
    /// density, but its pressure is noisy.
    NumberDensity,
    /// Tanaka & Masunaga (2010), J. Comput. Phys. 229:4279, doi 10.1016/j.jcp.2010.02.011:
    /// `-lap P = -(1 - gamma) rho/dt div u* + gamma rho/dt^2 (n* - n0)/n0`. The velocity
    /// divergence gives a smooth pressure; the small density part stops volume drift.
    Mixed,
}

/// The pressure Poisson equation and its solver (preconditioned conjugate gradient).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ppe {
    /// Source term. Default `mixed`.
    pub source: PpeSource,
    /// Weight `gamma` of the number-density part of the `mixed` source (dimensionless,
    /// 0 < gamma <= 1). Default 0.01 (Tanaka & Masunaga suggest 0.01-0.05).
    pub gamma: f64,
    /// Relative residual `|b - Ax| / |b|` at which CG stops (dimensionless). Default 1e-8.
    pub tolerance: f64,
    /// Most CG iterations per solve. Default 1000.
    pub max_iterations: usize,
    /// Artificial compressibility (1/Pa) added to the diagonal as `rho c / dt^2`; it makes
    /// a pocket of water with no free surface solvable. Default 1e-9 (MPS practice,
    /// e.g. 0.45e-9 in MPS-Basic).
    pub compressibility: f64,
    /// The preconditioner of the water's PPE (the two-stage solve's stage 1). Default
    /// `two_level` with aggregates of 4 l0.
    pub preconditioner: Preconditioner,
}

/// The preconditioner of the water's conjugate-gradient solve, by name. Both reach the
/// same tolerance; they differ in iterations and time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Preconditioner {
    /// The diagonal ([`crate::ppe::Jacobi`]).
    Jacobi,
    /// The diagonal plus an exact solve on aggregates of particles, the balancing
    /// Neumann-Neumann preconditioner ([`crate::deflation`]).
    TwoLevel {
        /// Side of an aggregate's cube, in units of l0 (dimensionless, >= 1). Default 4.
        #[serde(default = "default_aggregate")]
        aggregate: f64,
        /// Systems of fewer rows are solved with Jacobi alone: there the coarse solve costs
        /// more than the iterations it saves (a static drop of 4,000 particles runs slower
        /// with it). Default 20,000.
        #[serde(default = "default_min_rows")]
        min_rows: usize,
    },
}

fn default_min_rows() -> usize {
    20_000
}

fn default_aggregate() -> f64 {
    4.0
}

impl Default for Preconditioner {
    fn default() -> Self {
        Preconditioner::TwoLevel { aggregate: default_aggregate(), min_rows: default_min_rows() }
    }
}

impl Default for Ppe {
    fn default() -> Self {
        Self {
            source: PpeSource::Mixed,
            gamma: 0.01,
            tolerance: 1e-8,
            max_iterations: 1000,
            compressibility: 1e-9,
            preconditioner: Preconditioner::default(),
        }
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
    pub kernel: crate::kernel::Kernel,
    /// The pressure step: `two_stage` (the paper's, the default) or `single` (one PPE over
    /// water and air, each with its own density), for stability studies.
    #[serde(default, skip_serializing_if = "is_two_stage")]
    pub pressure_solve: PressureSolve,
    /// How the viscous term of eq. (2) is integrated. Default `explicit` (the paper).
    #[serde(default, skip_serializing_if = "is_explicit")]
    pub viscosity_solve: ViscositySolve,
    /// How the walls carry pressure in the water's PPE ([`crate::wall_pressure`]):
    /// `solved` (the paper's, the default) or `mirrored`.
    #[serde(default, skip_serializing_if = "is_solved")]
    pub wall_pressure: WallPressure,
    /// Free-surface detection and its pressure ([`crate::free_surface`]): `{ model =
    /// "number_density" }` (eq. 3, the default) or `{ model = "centroid", offset = 0.25 }`.
    #[serde(default, skip_serializing_if = "is_number_density")]
    pub free_surface: FreeSurface,
    /// Particle shifting after each step ([`crate::shifting`]): `{ model = "none" }` (the
    /// default) or `{ model = "inverse_square", strength = 0.003 }`.
    #[serde(default, skip_serializing_if = "is_unshifted")]
    pub shifting: Shifting,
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

fn is_paper_kernel(k: &crate::kernel::Kernel) -> bool {
    *k == crate::kernel::Kernel::Paper
}

fn is_two_stage(p: &PressureSolve) -> bool {
    *p == PressureSolve::TwoStage
}

fn is_explicit(v: &ViscositySolve) -> bool {
    *v == ViscositySolve::Explicit
}

/// Adaptive time stepping: each step takes the smallest of `numerics.dt` and the CFL,
/// viscous and capillary limits of [`crate::limits`], and never steps past the next output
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
        }
    }

    /// The influence radius `re` (m).
    pub fn re(&self) -> f64 {
        self.re_over_l0 * self.l0
    }
}

/// Surface tension on free-surface water (eq. 2, fourth term). A scene without this table
/// computes none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTension {
    /// The model (see [`crate::surface_tension`]). Default `particle_count`.
    #[serde(default)]
    pub model: crate::surface_tension::SurfaceTensionMethod,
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
}

fn default_surface_depth() -> f64 {
    0.8
}

fn default_curvature_radius() -> f64 {
    3.1
}

/// Weakly compressible air inside the bubble (eq. 10) and its pressure solve. A scene
/// without this table has no air and runs no air solve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    /// Air density `rho0` at `ambient_pressure` (kg/m^3). Table 1: 1.25.
    pub density: f64,
    /// Speed of sound `c` of eq. (10) (m/s). Table 1: 340.
    pub speed_of_sound: f64,
    /// Kinematic viscosity of the air (m^2/s). Table 1 prints one value, 0.0015, for both
    /// fluids.
    pub viscosity: f64,
    /// Ambient pressure `P0` of eq. (10) (Pa). Default 101325 (1 atm). Frames hold gauge
    /// pressure, `P - P0`.
    #[serde(default = "default_p0")]
    pub ambient_pressure: f64,
    /// Air whose number density (every neighbour counted) is below this fraction of `n0`
    /// is at a free surface, at the atmosphere's pressure (dimensionless). Default 0.9: the
    /// film (about 2 l0) is thinner than `re`, so air against it misses up to about 5% of
    /// `n0` and must not count as open; air at a hole misses far more.
    #[serde(default = "default_air_beta")]
    pub free_surface_beta: f64,
    /// Air with fewer air neighbours within `re` than this fraction of a full lattice's is a
    /// fragment too small to resolve and is deleted (dimensionless). Default 0.15.
    #[serde(default = "default_fragment_fraction")]
    pub fragment_fraction: f64,
}

fn default_fragment_fraction() -> f64 {
    0.15
}

fn default_air_beta() -> f64 {
    0.9
}

fn default_p0() -> f64 {
    101_325.0
}
