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
    /// water): the wall must lie [`MENISCUS_ROOM`] capillary lengths beyond the foot, the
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
                let need = p.foot_radius + MENISCUS_ROOM * a;
                if half < need {
                    return Err(format!(
                        "geometry.tank_width: a floating bubble of radius {} m has its foot {:.2} mm from the axis and a meniscus that decays over the capillary length {:.2} mm; \
                         the wall must lie {MENISCUS_ROOM} capillary lengths beyond the foot: tank_width >= {:.4} m (got {} m)",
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
mod tests {
    use super::*;
    use crate::scenes::{wall_layers, Geometry};

    /// The paper's scene at l0 = 1 mm: counts within 5% of the paper's (water 72,820, air
    /// 4,224, film 1,360, wall 57,952), air last in the arrays.
    #[test]
    fn bubble_counts_match_the_paper() {
        let p = Geometry::Bubble(Bubble::default()).build(1e-3, 3.1e-3);
        let c = p.count_by_frame_code();
        for (got, paper, what) in [(c[0], 72_820, "water"), (c[3], 4_224, "air"), (c[2], 1_360, "film"), (c[4], 57_952, "wall")] {
            let err = (got as f64 / paper as f64 - 1.0).abs();
            assert!(err < 0.05, "{what}: {got} against the paper's {paper}");
        }
        let first_air = p.kind.iter().position(|k| *k == Kind::Air).unwrap();
        assert!(p.kind[first_air..].iter().all(|k| *k == Kind::Air));
    }

    /// The open cavity at l0 = 0.5 mm is water and walls only, and holds the flat tank's
    /// water to 0.3%: the floating cavity displaces none on balance (the meniscus raises what
    /// the cavity takes; module young_laplace), and the lip's rounding takes 59 mm^3 (0.08%,
    /// the reference's figure). The cavity alone is 1,872 mm^3 (2.5%): a cavity built the
    /// wrong way round, or the meniscus left out, is far outside.
    #[test]
    fn the_open_cavity_is_water_only_and_keeps_the_tanks_volume() {
        let b = Bubble { shape: BubbleShape::OpenCavity, water_depth: 0.02, tank_height: 0.03, ..Bubble::default() };
        b.check().unwrap();
        let l0 = 5e-4;
        let p = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
        let c = p.count_by_frame_code();
        assert_eq!((c[1], c[2], c[3]), (0, 0, 0), "surface, film, air: {c:?}");
        let volume = c[0] as f64 * l0.powi(3);
        let flat = b.tank_width * b.tank_width * b.water_depth;
        assert!((volume / flat - 1.0).abs() < 3e-3, "water {:.1} mm^3 against the flat tank's {:.1} mm^3", volume * 1e9, flat * 1e9);
    }

    /// The open cavity's lip radius is refused on another shape, and where the lip cannot
    /// hold it, naming the key.
    #[test]
    fn a_lip_radius_is_the_open_cavitys_and_must_fit() {
        let floating = Bubble { shape: BubbleShape::Floating, lip_radius: Some(1e-3), ..Bubble::default() };
        assert!(floating.check().unwrap_err().contains("geometry.lip_radius"));
        let huge = Bubble { shape: BubbleShape::OpenCavity, lip_radius: Some(0.05), ..Bubble::default() };
        assert!(huge.check().unwrap_err().contains("geometry.lip_radius"));
    }

    /// The paper's hemisphere written out on its own, with no shape dispatch, to pin the
    /// default shape's particles.
    fn hemisphere_before_floating(b: &Bubble, l0: f64, re: f64) -> Particles {
        let g = Lattice { l0, layers: wall_layers(l0, re) };
        let n = [g.count(b.tank_width), g.count(b.tank_width), g.count(b.tank_height)];
        let c = DVec3::new(0.5 * b.tank_width, 0.5 * b.tank_width, b.water_depth);
        let (r_air, r_film) = (b.radius, b.radius + b.film_thickness);
        let mut p = Particles::default();
        let mut air = Vec::new();
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let x = g.at(i, j, k);
                    let r = x.distance(c);
                    if r < r_air {
                        air.push(x);
                    } else if x.z < b.water_depth {
                        p.push(x, Kind::Water);
                    } else if r < r_film {
                        p.push(x, Kind::Film);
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

    fn floating() -> Bubble {
        Bubble { shape: BubbleShape::Floating, ..Bubble::default() }
    }

    /// The default shape is the hemisphere, its particles bit for bit those of the builder
    /// before the floating shape (1 mm and 2 mm, the paper's scene and its coarse sibling),
    /// and its serialised form (the cache's key) unchanged: no new key appears.
    #[test]
    fn hemisphere_is_unchanged() {
        for (b, l0) in [
            (Bubble::default(), 1e-3),
            (Bubble { film_thickness: 0.0036, ..Bubble::default() }, 2e-3),
        ] {
            let want = hemisphere_before_floating(&b, l0, 3.1 * l0);
            let got = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
            assert_eq!(got.kind, want.kind, "kinds at l0 = {l0}");
            assert!(got.position.iter().zip(&want.position).all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)), "positions at l0 = {l0}");
            assert_eq!(Geometry::Bubble(b.clone()).bubble(), Some((DVec3::new(0.025, 0.025, 0.03), 0.01)));
            assert_eq!(Geometry::Bubble(b.clone()).film_radius(), Some(0.01));
        }
        let json = serde_json::to_value(Geometry::Bubble(Bubble::default())).unwrap();
        let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
        assert_eq!(keys, ["film_thickness", "kind", "radius", "tank_height", "tank_width", "water_depth"]);
        let back: Geometry = serde_json::from_value(json).unwrap();
        assert_eq!(back, Geometry::Bubble(Bubble::default()));
    }

    /// The keys of the floating shape parse, and only the floating shape takes the
    /// equilibrium's constants.
    #[test]
    fn shape_keys() {
        let g: Geometry = serde_json::from_str(
            r#"{"kind": "bubble", "tank_width": 0.05, "tank_height": 0.076, "water_depth": 0.03, "radius": 0.01, "film_thickness": 0.0018, "shape": "floating", "sigma": 0.0727}"#,
        )
        .unwrap();
        let Geometry::Bubble(b) = &g else { panic!() };
        assert_eq!((b.shape, b.sigma, b.density, b.gravity), (BubbleShape::Floating, Some(0.0727), None, None));
        assert!(g.check().is_ok());
        let bad = Bubble { sigma: Some(0.07), ..Bubble::default() };
        assert!(bad.check().unwrap_err().contains("geometry.sigma"));
        assert!(serde_json::from_str::<Geometry>(r#"{"kind": "bubble", "tank_width": 0.05, "tank_height": 0.076, "water_depth": 0.03, "radius": 0.01, "film_thickness": 0.0018, "shape": "round"}"#).is_err());
    }

    /// A floating bubble that does not fit is refused, naming the key: a tank too narrow
    /// for the meniscus, walls too low for the cap, a floor too close to the cavity.
    #[test]
    fn floating_must_fit() {
        assert_eq!(floating().check(), Ok(()), "the paper's tank holds the 10 mm floating bubble");
        let narrow = Bubble { tank_width: 0.04, ..floating() };
        let e = narrow.check().unwrap_err();
        assert!(e.starts_with("geometry.tank_width") && e.contains("capillary length"), "{e}");
        let low = Bubble { tank_height: 0.04, ..floating() };
        assert!(low.check().unwrap_err().starts_with("geometry.tank_height"));
        let shallow = Bubble { water_depth: 0.004, ..floating() };
        assert!(shallow.check().unwrap_err().starts_with("geometry.water_depth"));
        let odd = Bubble { gravity: Some(0.0), ..floating() };
        assert!(odd.check().unwrap_err().contains("gravity"));
    }

    /// The floating shape at l0 = 1 mm and 2 mm: the air holds the profile's volume
    /// (`4/3 pi R^3`) within a few percent and comes last; the water is the flat tank's
    /// (the weightless bubble raises as much water in its meniscus as its cavity displaces:
    /// the force balance of `young_laplace`); the film covers the cap; the sphere is the
    /// cap's.
    #[test]
    fn floating_counts() {
        let b = floating();
        let prof = b.profile().unwrap();
        let (c, rc) = Geometry::Bubble(b.clone()).bubble().unwrap();
        assert_eq!(rc, prof.cap_radius);
        assert!((c - DVec3::new(0.025, 0.025, 0.03 + prof.cap_centre_height)).length() < 1e-15);
        assert_eq!(Geometry::Bubble(b.clone()).film_radius(), Some(prof.cap_radius));
        // The shell of the film over the cap: its sphere's shell within the cap's cone.
        let shell = |t: f64| 2.0 * std::f64::consts::PI / 3.0 * ((prof.cap_radius + t).powi(3) - prof.cap_radius.powi(3)) * (1.0 - prof.foot_angle.cos());
        for (l0, film_thickness, air_tol) in [(1e-3, 0.0018, 0.02), (2e-3, 0.0036, 0.05)] {
            let b = Bubble { film_thickness, ..floating() };
            let p = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
            let n = p.count_by_frame_code();
            let cell = l0.powi(3);
            let air = n[3] as f64 * cell;
            let water = n[0] as f64 * cell;
            let film = n[2] as f64 * cell;
            let flat = b.tank_width.powi(2) * b.water_depth;
            eprintln!(
                "l0 = {l0}: water {}, air {}, film {}, wall {}; air {:.4e} m^3 against {:.4e}; water {:.4e} against the flat tank's {:.4e}; film {:.4e} against the shell's {:.4e}",
                n[0], n[3], n[2], n[4], air, prof.volume(), water, flat, film, shell(film_thickness)
            );
            assert!((air / prof.volume() - 1.0).abs() < air_tol, "l0 = {l0}: air {air} m^3 against {}", prof.volume());
            assert!((water / flat - 1.0).abs() < 0.01, "l0 = {l0}: water {water} m^3 against {flat}");
            assert!((film / shell(film_thickness) - 1.0).abs() < 0.1, "l0 = {l0}: film {film} m^3 against {}", shell(film_thickness));
            let first_air = p.kind.iter().position(|k| *k == Kind::Air).unwrap();
            assert!(p.kind[first_air..].iter().all(|k| *k == Kind::Air));
            assert_eq!(n[4], hemisphere_before_floating(&Bubble { film_thickness, ..Bubble::default() }, l0, 3.1 * l0).count_by_frame_code()[4], "walls as the hemisphere's");
            // No air below the cavity's bottom or above the cap; all film outside the cap.
            for (x, k) in p.position.iter().zip(&p.kind) {
                let z = x.z - b.water_depth;
                match k {
                    Kind::Air => assert!(z > -prof.depth && z < prof.apex_height),
                    Kind::Film => assert!(x.distance(c) >= prof.cap_radius && z > 0.0),
                    _ => {}
                }
            }
        }
    }
}
