//! The paper's film (`film.model = "paper"`): springs between film particles of water's
//! mass (eq. 4-5).
//!
//! **Springs.** When a particle becomes film it bonds to every film or water particle within
//! `bond_radius * re`, at the distance they then have as rest length `L`. Eq. (4) as printed,
//! `d2r_i/dt2 = -(2 R sigma / n0) sum_j w_ij l_ij (r_i - r_j)/|r_j - r_i|`, is not an
//! acceleration in SI units (2 R sigma / n0 is a force, l_ij a length). We read `l_ij` as
//! the bond's strain `(|r_ij| - L)/L` and divide by the particle's mass `m = rho l0^3`:
//! `2 R sigma / n0` is then the spring force at unit strain, and a bond of the paper's scene
//! (R = 10 mm) stretched by 10% pulls with 1.2e-5 N, about the weight of its particle.
//! Both ends of a bond feel its force (momentum is conserved).
//!
//! **Breaking.** A bond breaks past `(1 + break_strain) L`. The paper gives no value; we
//! chose it by measurement on `bubble_coarse`: with no bond breaking, the strain of the
//! most stretched bond, near the dome's top, grows as the dome sags onto the compressed air
//! and reaches 0.14 by 32 ms; with 0.5 (one and a half rest lengths) no bond ever breaks and
//! the film never tears, so the paper's sequence (thinning at the top, a hole, rupture)
//! cannot happen. The default 0.15 lets the most stretched bonds yield and the hole open
//! at the top, where the paper sees it. It is a free parameter of the model
//! (`film.break_strain`).
//!
//! **Rules.** The paper's: free-surface water near the air and above the mean surface
//! height becomes film; film returns to water by rule 1 (no air within `air_distance`) or
//! rule 2 (below the mean surface height); see [`super::rules`].
//!
//! The springs pull only when stretched: a flat film with a hole does not retract at all,
//! and 10% prestretched its hole grows to 12.5 mm and stops (`sim::retraction`).

use serde::{Deserialize, Serialize};

use super::{check_common, Coupling, FilmModel, FilmNormal, FilmRules, FilmScene, Mechanics, Springs};

/// Parameters of the paper's film.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperFilm {
    /// A bond breaks when stretched past `(1 + break_strain)` times its rest length
    /// (dimensionless). Default 0.15 (the paper gives no value; see the module doc).
    #[serde(default = "default_break_strain")]
    pub break_strain: f64,
    /// A new film particle bonds to film and water particles within this fraction of `re`
    /// (dimensionless). Default 0.75 (the paper).
    #[serde(default = "default_bond_radius")]
    pub bond_radius: f64,
    /// Rule 1 of film-to-water conversion: no air particle within this many `l0`
    /// (dimensionless). Default 3 (the paper).
    #[serde(default = "default_air_distance")]
    pub air_distance: f64,
    /// Kinematic viscosity of the film particles (m^2/s). Default: the water's,
    /// `physics.viscosity`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
}

impl Default for PaperFilm {
    fn default() -> Self {
        Self { break_strain: default_break_strain(), bond_radius: default_bond_radius(), air_distance: default_air_distance(), viscosity: None }
    }
}

pub(crate) fn default_break_strain() -> f64 {
    0.15
}
pub(crate) fn default_bond_radius() -> f64 {
    0.75
}
fn default_air_distance() -> f64 {
    3.0
}

impl PaperFilm {
    /// Range checks: `Err((key, message))`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        check_common(self.break_strain, self.bond_radius, self.viscosity)?;
        if !(self.air_distance > 0.0 && self.air_distance.is_finite()) {
            return Err(("air_distance", format!("must be a positive distance in units of l0, got {}", self.air_distance)));
        }
        Ok(())
    }
}

/// The paper's film model.
#[derive(Debug, Clone)]
pub struct Paper {
    params: PaperFilm,
    mechanics: Mechanics,
    scene: FilmScene,
}

impl Paper {
    pub fn new(params: &PaperFilm, scene: &FilmScene) -> Self {
        let water_mass = scene.density * scene.l0.powi(3);
        let mechanics = Mechanics {
            springs: Springs::Paper { force_at_unit_strain: 2.0 * scene.radius * scene.sigma / scene.n0 },
            normal: FilmNormal::None,
            film_mass: water_mass,
            water_mass,
            areal_density: scene.density * scene.l0,
        };
        Self { params: params.clone(), mechanics, scene: *scene }
    }
}

impl FilmModel for Paper {
    fn name(&self) -> &'static str {
        "paper"
    }

    fn summary(&self) -> &'static str {
        "film springs (eq. 4-5), internal pressure (eq. 6), film rules"
    }

    fn mechanics(&self) -> &Mechanics {
        &self.mechanics
    }

    fn scene(&self) -> &FilmScene {
        &self.scene
    }

    fn coupling(&self) -> Coupling {
        Coupling::Water
    }

    fn break_strain(&self) -> f64 {
        self.params.break_strain
    }

    fn rules(&self, l0: f64, re: f64, beta_n0: f64) -> FilmRules {
        FilmRules {
            air_distance: self.params.air_distance * l0,
            bond_distance: self.params.bond_radius * re,
            beta_n0,
            bondless_to_water: false,
            recruit: true,
            air_rule: true,
            contact: l0,
        }
    }
}
