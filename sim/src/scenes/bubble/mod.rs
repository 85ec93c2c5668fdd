//! The bubble scene: the paper's hemisphere on still water, the floating equilibrium of
//! [`crate::scenes::young_laplace`], or that equilibrium's cavity left open by a film gone
//! at t = 0.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::Lattice;
use crate::particles::{Kind, Particles};
use crate::scenes::young_laplace::{self, FloatingProfile};

/// A bubble on the water of a square tank: the paper's scene (Figs. 2-3; dimensions
/// inferred in MODEL.md section 6) in one of two shapes, the `shape` key:
///
/// - `"hemisphere"` (the default, the paper's): a sphere of air of radius `radius` centred
///   on the still surface; its lower half a cavity in the water, its upper half a dome
///   covered by a film `film_thickness` thick.
/// - `"floating"`: the static equilibrium of a bubble floating at the surface under
///   surface tension and gravity (module [`young_laplace`]): a shallow cavity below the
///   level, a spherical cap above it meeting the water at the foot, the meniscus raised
///   around the foot. `radius` is the equivalent sphere's radius `R` (the air's volume is
///   `4/3 pi R^3`), not the cap's: at R = 10 mm the cap's radius is 13.45 mm, the cavity
///   2.06 mm deep, the foot 12.43 mm from the axis and 2.76 mm above the level, the cap's
///   top 11.06 mm above it. The solver takes sigma, rho and g from the optional keys `sigma`,
///   `density` and `gravity` (defaults 0.0727 N/m, 1000 kg/m^3, 9.81 m/s^2: the paper's
///   Table 1 and standard gravity); they belong to the shape only, since a geometry does
///   not see the scene's physics, and should agree with it.
/// - `"open_cavity"`: the floating shape's cavity and meniscus with the cap and its film
///   gone at t = 0, the lip where they met rounded by a circle of `lip_radius` (default
///   0.15 R, 1.5 mm at R = 10 mm), as the axisymmetric reference of the cavity's collapse
///   starts (../shared/reference/basilisk_floating/; [`young_laplace::OpenSurface`]): water
///   only, no film and no air (`film_thickness` is not used).
///
/// Particles sit on the lattice: air inside the bubble (last in the arrays), water below
/// the water's surface and outside the air, film outside the bubble's sphere (the cap's,
/// for the floating shape, within its cone) within `film_thickness` of it and above the
/// water, then the tank's walls.
///
/// ```text
///   "hemisphere" (R = 10 mm)               "floating" (R = 10 mm, module young_laplace)
///          .-~~~~~-.   film                         .-~~~~~~~~~~~-.   film on the cap
///        /    air    \                          .-~       air       ~-.   (Rc = 13.5 mm)
///  ~~~~~|     -+-     |~~~~~ level     ~~~~~~--'(                     )'--~~~~~~ level
///        \  cavity   /                          `-._   cavity    _.-'   2.06 mm deep
///          `-.___.-'  10 mm deep                     `---------'
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bubble {
    /// Inside width of the square tank (m), in x and y. Inferred: 0.05.
    pub tank_width: f64,
    /// Wall height (m); the tank is open at the top. Inferred: 0.076 (57,744 wall
    /// particles at l0 = 1 mm against the paper's 57,952).
    pub tank_height: f64,
    /// Depth of the still water (m), the level far from the bubble. Inferred: 0.03.
    pub water_depth: f64,
    /// The bubble's size `R` (m): the radius of the sphere of air for the hemisphere shape
    /// (inferred: 0.01); the equivalent sphere's radius for the floating shape.
    pub radius: f64,
    /// Thickness of the film over the dome (m). Default: 1.8 l0 at l0 = 1 mm, 0.0018,
    /// which gives 1,324 film particles against the paper's 1,360.
    pub film_thickness: f64,
    /// `"hemisphere"` (default), `"floating"` or `"open_cavity"`.
    #[serde(default, skip_serializing_if = "BubbleShape::is_hemisphere")]
    pub shape: BubbleShape,
    /// Floating shape: surface tension sigma (N/m) of its equilibrium. Default 0.0727.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<f64>,
    /// Floating shape: water density rho (kg/m^3) of its equilibrium. Default 1000.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Floating shape: gravity g (m/s^2, a magnitude) of its equilibrium. Default 9.81.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// Open cavity: radius (m) of the circle that rounds the lip. Default `0.15 radius`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lip_radius: Option<f64>,
}

/// The shape of a bubble's air and water at t = 0 (see [`Bubble`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BubbleShape {
    /// The paper's: a sphere of air centred on the still surface.
    #[default]
    Hemisphere,
    /// The static equilibrium under surface tension and gravity (Young-Laplace).
    Floating,
    /// The floating equilibrium's cavity with the cap gone, its lip rounded.
    OpenCavity,
}

impl BubbleShape {
    pub fn is_hemisphere(&self) -> bool {
        *self == BubbleShape::Hemisphere
    }
}

/// How far beyond the foot (in capillary lengths) the floating bubble's meniscus must have
/// room before the tank's wall: 4, where it is below 2% of its height at the foot.
pub const MENISCUS_ROOM: f64 = 4.0;

/// The same room for the open cavity, whose meniscus falls with its lip from t = 0: 2.5
/// capillary lengths. Validation case `open_cavity_tank` (docs/results/cases/): at l0 = 1 mm
/// a 40 mm tank (2.78 capillary lengths beyond the foot) keeps the surface on the axis
/// within 0.08 mm of the 50 mm tank's over 0-85 ms; a 36 mm one (2.05) moves it by 1 mm.
pub const OPEN_CAVITY_ROOM: f64 = 2.5;

impl Default for Bubble {
    /// The paper's scene at its inferred dimensions, hemisphere shape.
    fn default() -> Self {
        Bubble {
            tank_width: 0.05,
            tank_height: 0.076,
            water_depth: 0.03,
            radius: 0.01,
            film_thickness: 0.0018,
            shape: BubbleShape::Hemisphere,
            sigma: None,
            density: None,
            gravity: None,
            lip_radius: None,
        }
    }
}

/// The reference's lip: a circle of `0.15 R`.
pub const LIP_RADIUS_OVER_R: f64 = 0.15;

impl Bubble {
    /// The point of the bubble's axis on the still level (m): mid-tank.
    pub fn axis(&self) -> DVec3 {
        DVec3::new(0.5 * self.tank_width, 0.5 * self.tank_width, self.water_depth)
    }

    /// Centre of the bubble's sphere (m): the sphere of air, on the still surface, for the
    /// hemisphere; the cap's sphere, on the axis below the foot, for the floating shape.
    pub fn centre(&self) -> DVec3 {
        self.sphere().0
    }

    /// The bubble's sphere, centre and radius (m) (see [`Geometry::bubble`]).
    pub fn sphere(&self) -> (DVec3, f64) {
        match self.shape {
            BubbleShape::Hemisphere => (self.axis(), self.radius),
            BubbleShape::Floating | BubbleShape::OpenCavity => {
                let p = self.profile().unwrap_or_else(|e| panic!("{e} (Bubble::check reports this before a build)"));
                (self.axis() + DVec3::new(0.0, 0.0, p.cap_centre_height), p.cap_radius)
            }
        }
    }

    /// The open cavity's lip radius (m): `lip_radius`, or `0.15 R`.
    pub fn lip(&self) -> f64 {
        self.lip_radius.unwrap_or(LIP_RADIUS_OVER_R * self.radius)
    }

    /// The air's gauge pressure at rest (Pa), the pressure at which its number density is
    /// `n0`: 0 for the hemisphere (the paper starts its air at the atmosphere's pressure),
    /// the cap's Laplace pressure `4 sigma / Rc` for the floating shape, whose cavity and
    /// cap are in equilibrium with the air at that pressure.
    pub fn air_rest_pressure(&self) -> f64 {
        match self.shape {
            BubbleShape::Hemisphere | BubbleShape::OpenCavity => 0.0,
            BubbleShape::Floating => self.profile().map_or(0.0, |p| p.overpressure),
        }
    }

    /// The floating shape's equilibrium (memoised; the open cavity's too), at this
    /// bubble's `radius`, `sigma`, `density` and `gravity`; an error for the hemisphere
    /// shape or when it has none.
    pub fn profile(&self) -> Result<std::sync::Arc<FloatingProfile>, String> {
        if self.shape == BubbleShape::Hemisphere {
            return Err("the hemisphere shape has no floating profile".into());
        }
        young_laplace::cached(
            self.radius,
            self.sigma.unwrap_or(young_laplace::SIGMA),
            self.density.unwrap_or(young_laplace::DENSITY),
            self.gravity.unwrap_or(young_laplace::GRAVITY),
        )
    }

    /// Whether the bubble fits its tank, with a message naming the key to change if not.
    /// The floating shape's meniscus decays over the capillary length `a` (2.7 mm for
    /// water): the wall must lie [`MENISCUS_ROOM`] capillary lengths beyond the foot
    /// ([`OPEN_CAVITY_ROOM`] for the open cavity), the
    /// cap's top and its film below the walls' top, and the floor one capillary length
    /// below the cavity's bottom. The hemisphere's sphere and film must fit the tank. The
    /// open cavity's lip circle must fit its lip, and its crest lie below the walls' top.
    pub fn check(&self) -> Result<(), String> {
        let half = 0.5 * self.tank_width;
        if self.lip_radius.is_some() && self.shape != BubbleShape::OpenCavity {
            return Err("geometry.lip_radius: only the open_cavity shape uses it (set shape = \"open_cavity\" or remove it)".into());
        }
        match self.shape {
            BubbleShape::Hemisphere => {
                if let Some(key) = [("sigma", self.sigma), ("density", self.density), ("gravity", self.gravity)].iter().find(|(_, v)| v.is_some()).map(|(k, _)| k) {
                    return Err(format!("geometry.{key}: only the floating shape uses it (set shape = \"floating\" or remove it)"));
                }
                if self.radius + self.film_thickness >= half {
                    return Err(format!("geometry.radius: the bubble and its film ({} m) must fit in half the tank's width ({half} m)", self.radius + self.film_thickness));
                }
                if self.water_depth + self.radius + self.film_thickness >= self.tank_height {
                    return Err("geometry.radius: the dome must stay below the walls' top (geometry.tank_height)".into());
                }
                if self.radius >= self.water_depth {
                    return Err("geometry.radius: the cavity must stay above the tank's floor (geometry.water_depth)".into());
                }
                Ok(())
            }
            BubbleShape::Floating | BubbleShape::OpenCavity => {
                let p = self.profile().map_err(|e| format!("geometry: {e}"))?;
                let a = p.capillary_length;
                let room = if self.shape == BubbleShape::OpenCavity { OPEN_CAVITY_ROOM } else { MENISCUS_ROOM };
                let need = p.foot_radius + room * a;
                if half < need {
                    return Err(format!(
                        "geometry.tank_width: a floating bubble of radius {} m has its foot {:.2} mm from the axis and a meniscus that decays over the capillary length {:.2} mm; \
                         the wall must lie {room} capillary lengths beyond the foot: tank_width >= {:.4} m (got {} m)",
                        self.radius,
                        p.foot_radius * 1e3,
                        a * 1e3,
                        2.0 * need,
                        self.tank_width
                    ));
                }
                if self.shape == BubbleShape::OpenCavity {
                    let open = p.open_surface(self.lip()).map_err(|e| format!("geometry.lip_radius: {e}"))?;
                    let top = self.water_depth + open.crest()[1];
                    if top >= self.tank_height {
                        return Err(format!("geometry.tank_height: the open cavity's lip reaches {top:.4} m, above the walls' top {} m", self.tank_height));
                    }
                }
                let top = self.water_depth + p.apex_height + self.film_thickness;
                if self.shape == BubbleShape::Floating && top >= self.tank_height {
                    return Err(format!(
                        "geometry.tank_height: the floating bubble's cap and film reach {top:.4} m ({:.2} mm above the level), above the walls' top {} m",
                        (p.apex_height + self.film_thickness) * 1e3,
                        self.tank_height
                    ));
                }
                if self.water_depth < p.depth + a {
                    return Err(format!(
                        "geometry.water_depth: the floating bubble's cavity is {:.2} mm deep; the floor must lie at least a capillary length ({:.2} mm) below it: water_depth >= {:.4} m",
                        p.depth * 1e3,
                        a * 1e3,
                        p.depth + a
                    ));
                }
                Ok(())
            }
        }
    }

    pub(super) fn build(&self, g: &Lattice) -> Particles {
        match self.shape {
            BubbleShape::Hemisphere => self.build_hemisphere(g),
            BubbleShape::Floating => self.build_floating(g),
            BubbleShape::OpenCavity => self.build_open(g),
        }
    }

    /// The particles of the tank's lattice sites as `kind_at` classifies them (`None`: no
    /// particle), then the tank's walls, then the air (last in the arrays, so that deleting
    /// escaped air moves no other particle).
    fn build_sites(&self, g: &Lattice, kind_at: impl Fn(DVec3) -> Option<Kind>) -> Particles {
        let n = [g.count(self.tank_width), g.count(self.tank_width), g.count(self.tank_height)];
        let mut p = Particles::default();
        let mut air = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let x = g.at(i, j, k);
                    match kind_at(x) {
                        Some(Kind::Air) => air.push(x),
                        Some(kind) => p.push(x, kind),
                        None => {}
                    }
                }
            }
        }
        g.walls(&mut p, n);
        for x in air {
            p.push(x, Kind::Air);
        }
        p
    }

    /// The open cavity: water below the open surface's height `h(r)`.
    fn build_open(&self, g: &Lattice) -> Particles {
        let prof = self.profile().unwrap_or_else(|e| panic!("{e} (Bubble::check reports this before a build)"));
        let open = prof.open_surface(self.lip()).unwrap_or_else(|e| panic!("{e} (Bubble::check reports this before a build)"));
        let axis = self.axis();
        self.build_sites(g, |x| (x.z - axis.z < open.height((x.x - axis.x).hypot(x.y - axis.y))).then_some(Kind::Water))
    }

    fn build_hemisphere(&self, g: &Lattice) -> Particles {
        let c = self.axis();
        let (r_air, r_film) = (self.radius, self.radius + self.film_thickness);
        self.build_sites(g, |x| {
            let r = x.distance(c);
            if r < r_air {
                Some(Kind::Air)
            } else if x.z < self.water_depth {
                Some(Kind::Water)
            } else {
                (r < r_film).then_some(Kind::Film)
            }
        })
    }

    /// The floating shape: each lattice site is classified by its distance from the axis
    /// and its height above the level against the profile. The film is the shell
    /// `Rc <= |x - C| < Rc + film_thickness` within the cap's cone (polar angle from `C` at
    /// most `theta_f`), where it is not water: beyond the foot lies the meniscus.
    fn build_floating(&self, g: &Lattice) -> Particles {
        let prof = self.profile().unwrap_or_else(|e| panic!("{e} (Bubble::check reports this before a build)"));
        let axis = self.axis();
        let (rc, r_film) = (prof.cap_radius, prof.cap_radius + self.film_thickness);
        let centre = axis + DVec3::new(0.0, 0.0, prof.cap_centre_height);
        let cos_foot = prof.foot_angle.cos();
        self.build_sites(g, |x| {
            let (r, z) = ((x.x - axis.x).hypot(x.y - axis.y), x.z - axis.z);
            if prof.is_air(r, z) {
                Some(Kind::Air)
            } else if prof.is_water(r, z) {
                Some(Kind::Water)
            } else {
                let d = x.distance(centre);
                (d >= rc && d < r_film && x.z - centre.z >= d * cos_foot).then_some(Kind::Film)
            }
        })
    }
}

#[cfg(test)]
mod tests;
