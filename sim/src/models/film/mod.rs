//! The film over the bubble's dome: its models, bonds and rules (paper sections 2.2-3,
//! eq. 4-6).
//!
//! A film model is chosen by name in the scene's `[film]` table (`model = "paper"`,
//! `"thin"` or `"rim"`) and owns its parameters (see [`FilmSpec`]). Every model runs the film stage
//! of the step (Fig. 4: film classification and conversion, then the film's forces):
//!
//! - [`paper`]: the paper's springs (eq. 4-5) on film particles of water's mass;
//! - [`thin`]: the effective thin film, particles of a real film's inertia pulling with its
//!   tension `2 sigma`, so that a hole's rim opens at Taylor-Culick's speed;
//! - [`rim`]: the rim-driven thin film: the intact film at rest in its equilibrium, the
//!   hole's rim pulled by `2 sigma` per unit length and gathering the film it sweeps
//!   (Culick's balance), nucleated at a chosen point and time.
//!
//! Shared by both: the bonds ([`Bonds`]), the classification rules ([`rules`]), the
//! internal pressure on the film (eq. 6, [`internal_pressure`]) and the spring
//! accelerations of eq. (4) ([`spring_accelerations`]).
//!
//! **Internal pressure (eq. 6).** `P_in = 1/2 rho_g |u_g|^2` from the mean velocity `u_g` of
//! the air particles, applied uniformly to the film's inside: a film particle with air
//! within `re` is pushed away from those air particles by `P_in / areal_density`.

pub mod paper;
pub mod rim;
pub mod rules;
pub mod thin;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use paper::PaperFilm;
pub use rim::{Foot, RimFilm, Rupture};
pub use rules::{classify, mean_surface_height, FilmRules};
pub use thin::{quasi_static_air_pressure, thin_film_bond_force, ThinFilm};

use crate::models::free_surface;
use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::weight;
use crate::numerics::operators::Operators;
use crate::particles::{Kind, Particles};
use crate::state::{Bonds, State};

/// The `[film]` table of a scene: the model, by name, with its own parameters. A scene
/// without this table has no film and no springs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum FilmSpec {
    /// The paper's springs (eq. 4-5) on film particles of water's mass.
    Paper(PaperFilm),
    /// The effective thin film of thickness `h_film` (see [`thin`]).
    Thin(ThinFilm),
    /// The rim-driven thin film (see [`rim`]).
    Rim(RimFilm),
}

impl FilmSpec {
    /// The model's name in the config.
    pub fn name(&self) -> &'static str {
        match self {
            FilmSpec::Paper(_) => "paper",
            FilmSpec::Thin(_) => "thin",
            FilmSpec::Rim(_) => "rim",
        }
    }

    /// The real film's thickness `h_film` (m) that the model's particles stand for, if it
    /// has one.
    pub fn thickness(&self) -> Option<f64> {
        match self {
            FilmSpec::Paper(_) => None,
            FilmSpec::Thin(t) => Some(t.thickness),
            FilmSpec::Rim(r) => Some(r.thickness),
        }
    }

    /// The film particles' kinematic viscosity (m^2/s), if the model sets its own.
    pub fn viscosity(&self) -> Option<f64> {
        match self {
            FilmSpec::Paper(p) => p.viscosity,
            FilmSpec::Thin(t) => t.viscosity,
            FilmSpec::Rim(r) => r.viscosity,
        }
    }

    /// The bond radius, as a fraction of `re`.
    pub fn bond_radius(&self) -> f64 {
        match self {
            FilmSpec::Paper(p) => p.bond_radius,
            FilmSpec::Thin(t) => t.bond_radius,
            FilmSpec::Rim(_) => 0.75,
        }
    }

    /// Checks the model's parameters at spacing `l0` (m): `Err((key, message))`, the key
    /// relative to the `[film]` table.
    pub fn check(&self, l0: f64) -> Result<(), (&'static str, String)> {
        match self {
            FilmSpec::Paper(p) => p.check(),
            FilmSpec::Thin(t) => t.check(l0),
            FilmSpec::Rim(r) => r.check(l0),
        }
    }
}

/// Checks shared by the models: `break_strain > 0`, `bond_radius` in (0, 1], a viscosity
/// that is not negative.
fn check_common(break_strain: f64, bond_radius: f64, viscosity: Option<f64>) -> Result<(), (&'static str, String)> {
    if !(break_strain > 0.0 && break_strain.is_finite()) {
        return Err(("break_strain", format!("must be a positive strain (dimensionless), got {break_strain}")));
    }
    if !(bond_radius > 0.0 && bond_radius <= 1.0) {
        return Err(("bond_radius", format!("must lie in (0, 1] (a fraction of re), got {bond_radius}")));
    }
    if let Some(nu) = viscosity.filter(|nu| !(*nu >= 0.0 && nu.is_finite())) {
        return Err(("viscosity", format!("must be a kinematic viscosity >= 0 (m^2/s), got {nu}")));
    }
    Ok(())
}

/// How a model's film particles meet the water's pressure step and collisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coupling {
    /// Film particles are water particles (the paper): the water's pressure gradient moves
    /// them and they collide as water.
    Water,
    /// A membrane far lighter than water: the water's pressure gradient (scaled for
    /// water's mass) does not act on it, to the water beside it it is a free surface at the
    /// atmosphere's pressure, against water its particles bounce alone, and film pairs meet
    /// perfectly inelastically at `gather` times the collision distance (the rim gathers
    /// the film it sweeps).
    Membrane { gather: f64 },
}

/// A film model: what the film stage of the step does, and how the film meets the rest.
pub trait FilmModel: Send + Sync + std::fmt::Debug {
    /// The model's name in the config (`film.model`).
    fn name(&self) -> &'static str;
    /// What the model runs, for the log.
    fn summary(&self) -> &'static str;
    /// The film's bonds and inertia.
    fn mechanics(&self) -> &Mechanics;
    /// What the model took of the scene when it was built.
    fn scene(&self) -> &FilmScene;
    fn coupling(&self) -> Coupling;
    /// A bond breaks past `(1 + break_strain)` times its rest length (dimensionless).
    fn break_strain(&self) -> f64;

    /// Whether film particle `i` belongs to a hole rather than to the film over the dome
    /// (the rim film's rim, which is the hole's edge): the events ([`crate::state::events`]) do
    /// not count it as cover. None by default.
    fn in_hole(&self, _state: &State, _i: usize) -> bool {
        false
    }
    /// Whether the film particles stand for a real film's mass (kg, in
    /// [`crate::state::Bonds::mass`]) rather than for water particles: the frames then carry
    /// it ([`crate::output::frame::FilmMass`]). False by default.
    fn real_film(&self) -> bool {
        false
    }
    /// Whether the intact film is held at its equilibrium where it meets the water, on a
    /// floating bubble ([`crate::models::pressure::held_film`]). False by default.
    fn holds_foot(&self) -> bool {
        false
    }
    /// The classification rules at spacing `l0` (m), influence radius `re` (m) and
    /// free-surface threshold `beta_n0`.
    fn rules(&self, l0: f64, re: f64, beta_n0: f64) -> FilmRules;

    /// After the rules: what the model does with the particles that left the film
    /// (`was_film` marks the film before the rules, `reverted` how many left). Returns new
    /// neighbour lists if particles were removed.
    fn after_rules(&self, _state: &mut State, _nb: &Neighbours, _was_film: &[bool], _reverted: usize) -> Option<Neighbours> {
        None
    }

    /// A pressure (Pa) on the film besides eq. (6)'s, from the bonds' accelerations
    /// `a_bonds` and the film's air normals.
    fn extra_air_load(&self, _a_bonds: &[DVec3], _normals: &[Option<DVec3>]) -> f64 {
        0.0
    }

    /// The film stage (Fig. 4): classification and conversion (with air: without it
    /// nothing tells film from water, and the film stays film), the bonds past their limit
    /// break, then the accelerations (m/s^2) of the springs (eq. 4) and of the pressure on
    /// the film (eq. 6, and the model's own load). Returns the neighbour lists (rebuilt if
    /// particles were removed) and the film accelerations.
    fn stage(&self, state: &mut State, nb: Neighbours) -> (Neighbours, Vec<DVec3>) {
        let mut nb = nb;
        let scene = *self.scene();
        if scene.air_density.is_some() {
            let ops = scene.ops;
            let beta_n0 = scene.beta * ops.n0;
            let n_water = ops.number_density(&nb, &state.particles.kind, free_surface::water_sees);
            // The free surface at r^n (eq. 3), so that rule 2's mean surface height counts
            // it from the first step on (the scene is built as interior water).
            free_surface::classify(&mut state.particles.kind, &n_water, beta_n0);
            let rules = self.rules(scene.l0, ops.re, beta_n0);
            let was_film: Vec<bool> = state.particles.kind.iter().map(|k| *k == Kind::Film).collect();
            let (became, reverted) = rules::classify(&mut state.particles, &mut state.bonds, &nb, &n_water, &rules);
            state.counters.became_film += became as u64;
            state.counters.film_to_water += reverted as u64;
            if let Some(rebuilt) = self.after_rules(state, &nb, &was_film, reverted) {
                nb = rebuilt;
            }
        }
        let broken = state.bonds.break_stretched(&state.particles.position, self.break_strain());
        state.counters.bonds_broken += broken as u64;
        if broken > 0 {
            state.events.bond_broken(state.clock.time);
        }
        let mut a_film = spring_accelerations(&state.particles.position, &state.particles.kind, &state.bonds, self.mechanics());
        if let Some(air_density) = scene.air_density {
            let n_mean = mean_air_density_ratio(&state.particles, &nb, &scene.ops);
            let normals = air_normals(&state.particles, &nb);
            let load = internal_pressure(&state.particles, air_density * n_mean) + self.extra_air_load(&a_film, &normals);
            let push = pressure_load_accelerations(&normals, load, self.mechanics().areal_density);
            a_film.par_iter_mut().zip(&push).for_each(|(a, b)| *a += *b);
        }
        (nb, a_film)
    }
}

/// What a model needs of the scene to build its mechanics.
#[derive(Debug, Clone, Copy)]
pub struct FilmScene {
    /// Water density `rho` (kg/m^3).
    pub density: f64,
    /// Particle spacing `l0` (m).
    pub l0: f64,
    /// Surface tension `sigma` (N/m).
    pub sigma: f64,
    /// The film's radius `R` of eq. (4) (m).
    pub radius: f64,
    /// Lattice number density `n0`.
    pub n0: f64,
    /// Film layers in the scene.
    pub layers: u32,
    /// Bond distance (m).
    pub bond_distance: f64,
    /// The scene's film surface.
    pub normal: FilmNormal,
    /// The operators' constants.
    pub ops: Operators,
    /// The free-surface threshold `beta` of eq. (3) (dimensionless).
    pub beta: f64,
    /// The air's density (kg/m^3), where the scene has air: eq. (6)'s load on the film and
    /// the classification of film and water (without air nothing tells them apart).
    pub air_density: Option<f64>,
    /// Gravity (m/s^2).
    pub gravity: DVec3,
}

/// Builds the model that `spec` names.
pub fn build(spec: &FilmSpec, scene: &FilmScene) -> Box<dyn FilmModel> {
    match spec {
        FilmSpec::Paper(p) => Box::new(paper::Paper::new(p, scene)),
        FilmSpec::Thin(t) => Box::new(thin::Thin::new(t, scene)),
        FilmSpec::Rim(r) => Box::new(rim::Rim::new(r, scene)),
    }
}

/// `n / n0` averaged over the air particles (the air's density over `rho0`), the number
/// density counted over every neighbour (eq. 8).
pub fn mean_air_density_ratio(p: &Particles, nb: &Neighbours, ops: &Operators) -> f64 {
    let (s, n) = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Air)
        .map(|i| nb.of(i).1.iter().map(|&d| weight(d, ops.re)).sum::<f64>())
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 1.0 } else { s / n as f64 / ops.n0 }
}

/// How the film's bonds pull: the paper's springs, or the effective thin film's tension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Springs {
    /// Eq. (4) as read in the module doc: a bond at strain `s` pulls with
    /// `s * force_at_unit_strain` (N), `force_at_unit_strain = 2 R sigma / n0`.
    Paper { force_at_unit_strain: f64 },
    /// The thin film: every bond pulls with the same `force` (N), from
    /// [`thin_film_bond_force`], whatever its stretch.
    Tension { force: f64 },
}

/// The film's normal, which the thin film's pull is kept perpendicular to: the scene's
/// film surface (a plane, or the bubble's sphere), so that it is smooth and the same for
/// both ends of a bond to within the bond's length over the radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilmNormal {
    /// A flat film: this unit normal everywhere.
    Plane(DVec3),
    /// A bubble's film: radial from this centre (m).
    Radial(DVec3),
    /// No tangent plane (the paper's springs pull along the bond).
    None,
}

impl FilmNormal {
    /// The unit normal at `r` (m), if any.
    pub fn at(self, r: DVec3) -> Option<DVec3> {
        match self {
            FilmNormal::Plane(n) => Some(n),
            FilmNormal::Radial(c) => {
                let n = (r - c).normalize_or_zero();
                (n != DVec3::ZERO).then_some(n)
            }
            FilmNormal::None => None,
        }
    }
}

/// The film's mechanics: how its bonds pull and the inertia of its particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mechanics {
    pub springs: Springs,
    /// The tangent plane of the thin film's pull.
    pub normal: FilmNormal,
    /// Mass of a film particle (kg): `rho l0^3` in the paper's model, `rho h_film l0^2 /
    /// layers` in the thin film's.
    pub film_mass: f64,
    /// Mass of a water particle (kg), `rho l0^3`.
    pub water_mass: f64,
    /// Mass per unit area of the film (kg/m^2), which a pressure load on the film
    /// accelerates: `rho l0` in the paper's model (eq. 6 on a particle's face), `rho h_film`
    /// in the thin film's.
    pub areal_density: f64,
}

impl Mechanics {
    /// Mass (kg) of a particle of kind `k`.
    pub fn mass(&self, k: Kind) -> f64 {
        if k == Kind::Film { self.film_mass } else { self.water_mass }
    }
}

/// Spring accelerations (m/s^2) of eq. (4): `a_i = -(1/m_i) sum_j f_ij (r_i - r_j)/|r_ij|`,
/// `f_ij` the bond force of `model.springs` (strain times `2 R sigma / n0` in the paper's
/// model, see the module doc) and `m_i` the particle's mass.
///
/// In the thin film the pull acts in the film's tangent plane (the scene's [`FilmNormal`],
/// averaged over the bond's two ends, so that the bond's forces stay equal and opposite):
/// the tension is the surface's, and a bond between the film's layers must not squeeze
/// them together.
pub fn spring_accelerations(r: &[DVec3], kind: &[Kind], bonds: &Bonds, model: &Mechanics) -> Vec<DVec3> {
    let normals: Vec<Option<DVec3>> = (0..r.len()).into_par_iter().map(|i| if kind[i] == Kind::Film { model.normal.at(r[i]) } else { None }).collect();
    (0..r.len())
        .into_par_iter()
        .map(|i| {
            let mut f = DVec3::ZERO;
            for &(j, rest) in &bonds.of[i] {
                let j = j as usize;
                let d = r[i] - r[j];
                let s = d.length();
                if s == 0.0 {
                    continue;
                }
                let e = d / s;
                let pull = match model.springs {
                    Springs::Paper { force_at_unit_strain } => e * ((s - rest) / rest * force_at_unit_strain),
                    Springs::Tension { force } => {
                        // In the plane of the pair's mean normal (the same for both ends, so
                        // that the bond's two forces stay equal and opposite).
                        let n = match (normals[i], normals[j]) {
                            (Some(a), Some(b)) => (a + if a.dot(b) < 0.0 { -b } else { b }).normalize_or_zero(),
                            (Some(a), None) | (None, Some(a)) => a,
                            (None, None) => DVec3::ZERO,
                        };
                        (e - n * e.dot(n)) * force
                    }
                };
                f -= pull;
            }
            f / model.mass(kind[i])
        })
        .collect()
}

/// Eq. (6): `P_in = 1/2 rho_g |u_g|^2` (Pa) from the mean velocity of the air particles.
pub fn internal_pressure(p: &Particles, air_density: f64) -> f64 {
    let (s, n) = p
        .velocity
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| **k == Kind::Air)
        .fold((DVec3::ZERO, 0usize), |(s, n), (u, _)| (s + *u, n + 1));
    if n == 0 {
        return 0.0;
    }
    let u = s / n as f64;
    0.5 * air_density * u.length_squared()
}

/// Unit vectors from the mean position of the air within each film particle's neighbour
/// list to the particle (the outward normal of the film's inside); `None` for a particle
/// that is not film or sees no air.
pub fn air_normals(p: &Particles, nb: &Neighbours) -> Vec<Option<DVec3>> {
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            if p.kind[i] != Kind::Film {
                return None;
            }
            let (s, n) = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).fold((DVec3::ZERO, 0usize), |(s, n), &j| {
                (s + p.position[j as usize], n + 1)
            });
            if n == 0 {
                return None;
            }
            let v = (p.position[i] - s / n as f64).normalize_or_zero();
            (v != DVec3::ZERO).then_some(v)
        })
        .collect()
}

/// Accelerations (m/s^2) of film particles pushed by the pressure `load` (Pa) along their
/// air normals ([`air_normals`]): `load / areal_density` (kg/m^2). In the paper's model the
/// load is eq. (6)'s `P_in` on a particle's face, `areal_density = rho l0`.
pub fn pressure_load_accelerations(normals: &[Option<DVec3>], load: f64, areal_density: f64) -> Vec<DVec3> {
    let a = load / areal_density;
    normals.par_iter().map(|n| n.map_or(DVec3::ZERO, |n| n * a)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two bonded particles at a known elongation get eq. (4)'s acceleration, equal and
    /// opposite.
    #[test]
    fn spring_force_matches_eq_4() {
        let (rest, l0, rho): (f64, f64, f64) = (1e-3, 1e-3, 1000.0);
        let r = vec![DVec3::ZERO, DVec3::new(1.2e-3, 0.0, 0.0)];
        let mut b = Bonds::new(2);
        b.link(0, 1, rest);
        let (radius, sigma, n0) = (0.01, 0.0727, 11.659);
        let f1 = 2.0 * radius * sigma / n0;
        let m = rho * l0.powi(3);
        let model = Mechanics { springs: Springs::Paper { force_at_unit_strain: f1 }, normal: FilmNormal::None, film_mass: m, water_mass: m, areal_density: rho * l0 };
        let a = spring_accelerations(&r, &[Kind::Film; 2], &b, &model);
        // Strain 0.2: force 0.2 f1 towards the partner, over m = 1e-6 kg.
        let want = 0.2 * f1 / 1e-6;
        assert!((a[0].x - want).abs() < 1e-9 * want, "{} vs {want}", a[0].x);
        assert!((a[1].x + want).abs() < 1e-9 * want);
        assert_eq!(a[0].y, 0.0);
    }
}
