//! Scene builders: the initial particles of each kind of scene.
//!
//! Particles sit at the centres of the cells of a cubic lattice of spacing `l0`. Tanks are
//! walled by `ceil(re / l0 - 1)` layers of boundary particles (3 at re = 3.1 l0): the
//! innermost layer takes part in the pressure solve, the others (dummy layers) only
//! complete the number density of the particles near the wall. Air particles come last in
//! the arrays, so deleting escaped air never moves another particle.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::particles::{Kind, Particles};

mod bubble;
pub mod young_laplace;
pub use bubble::{Bubble, BubbleShape};

/// The geometry of a scene, tagged by its `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    DamBreak(DamBreak),
    Bubble(Bubble),
    Drop(Drop),
    FlatFilm(FlatFilm),
}

impl Geometry {
    pub fn kind_name(&self) -> &'static str {
        match self {
            Geometry::DamBreak(_) => "dam_break",
            Geometry::Bubble(_) => "bubble",
            Geometry::Drop(_) => "drop",
            Geometry::FlatFilm(_) => "flat_film",
        }
    }

    /// Whether the scene has a tank of wall particles (a drop floats free).
    pub fn has_walls(&self) -> bool {
        !matches!(self, Geometry::Drop(_) | Geometry::FlatFilm(_))
    }

    /// The tank's inside as (min, max) corners (m).
    pub fn tank(&self) -> (DVec3, DVec3) {
        match self {
            Geometry::DamBreak(d) => (DVec3::ZERO, DVec3::new(d.tank_length, d.tank_depth, d.tank_height)),
            Geometry::Bubble(b) => (DVec3::ZERO, DVec3::new(b.tank_width, b.tank_width, b.tank_height)),
            Geometry::Drop(d) => (DVec3::splat(-2.0 * d.radius), DVec3::splat(2.0 * d.radius)),
            Geometry::FlatFilm(f) => (DVec3::splat(-f.width), DVec3::splat(f.width)),
        }
    }

    /// The bubble's sphere, centre and radius (m), for a scene that has one: the sphere of
    /// air of the hemisphere shape (centred on the still surface, radius `R`), the cap's
    /// sphere of the floating shape (centred on the axis below the foot, radius `Rc`).
    /// The film's normal is radial from this centre.
    pub fn bubble(&self) -> Option<(DVec3, f64)> {
        match self {
            Geometry::Bubble(b) => Some(b.sphere()),
            Geometry::DamBreak(_) | Geometry::Drop(_) | Geometry::FlatFilm(_) => None,
        }
    }

    /// The dome on which a bubble's events are measured ([`crate::state::events`]): its sphere and
    /// the polar angle of the water line about the sphere's centre (90 degrees for the
    /// hemisphere, the cap's foot for the floating shape).
    pub fn dome(&self) -> Option<crate::state::events::Dome> {
        let Geometry::Bubble(b) = self else { return None };
        let (centre, radius) = b.sphere();
        let water_line = match b.shape {
            BubbleShape::Hemisphere => std::f64::consts::FRAC_PI_2,
            BubbleShape::Floating | BubbleShape::OpenCavity => b.profile().map_or(std::f64::consts::FRAC_PI_2, |p| p.foot_angle),
        };
        Some(crate::state::events::Dome { centre, radius, water_line, level: b.water_depth })
    }

    /// The radius `R` (m) of the film's spring coefficient `2 R sigma / n0` (eq. 4): the
    /// bubble's sphere's (the cap's `Rc` for the floating shape, whose film holds
    /// `4 sigma / Rc`), or the one a flat film names; `None` for a scene without a film.
    pub fn film_radius(&self) -> Option<f64> {
        match self {
            Geometry::Bubble(b) => Some(b.sphere().1),
            Geometry::FlatFilm(f) => Some(f.spring_radius),
            Geometry::DamBreak(_) | Geometry::Drop(_) => None,
        }
    }

    /// How many lattice layers (dimensionless, at least 1) the film is built with at
    /// spacing `l0` (m): the bubble's film thickness over `l0`, rounded; a flat film's
    /// layers. Each film particle then stands for `l0^2 / layers` of film area.
    pub fn film_layers(&self, l0: f64) -> Option<u32> {
        match self {
            Geometry::Bubble(b) => Some(((b.film_thickness / l0).round() as u32).max(1)),
            Geometry::FlatFilm(f) => Some(f.layers.max(1)),
            Geometry::DamBreak(_) | Geometry::Drop(_) => None,
        }
    }

    /// Whether the geometry can be built: for a bubble, [`Bubble::check`]; the other kinds
    /// are checked by the config's own range checks.
    pub fn check(&self) -> Result<(), String> {
        match self {
            Geometry::Bubble(b) => b.check(),
            Geometry::DamBreak(_) | Geometry::Drop(_) | Geometry::FlatFilm(_) => Ok(()),
        }
    }

    /// Why the lattice at spacing `l0` (m) puts a column of particles on a bubble's axis,
    /// or `None` where the axis runs between four columns (or there is no bubble). The
    /// tank's `tank_width / l0` cells put the axis, its centre line, on a cell's centre when
    /// they are odd. The flow that converges on the axis (the capillary waves that close
    /// the open cavity, the jet) is then focused on that one column by the lattice's own
    /// symmetry, which the scheme keeps: the open cavity at 0.7 mm in 57 cells raises a
    /// needle there that 58 cells do not (README, the open cavity's cases).
    pub fn axis_column(&self, l0: f64) -> Option<String> {
        let Geometry::Bubble(b) = self else { return None };
        let lattice = Lattice { l0, layers: 1 };
        let n = lattice.count(b.tank_width);
        (n % 2 == 1).then(|| {
            format!(
                "geometry.tank_width: {} m is {n} cells of l0 = {l0} m, an odd number, so a column of particles stands on the bubble's axis and the flow that converges there is focused on it (a needle); a width of an even number of cells ({:.4} or {:.4} m) puts the axis between columns",
                b.tank_width,
                (n - 1) as f64 * l0,
                (n + 1) as f64 * l0
            )
        })
    }

    /// Places the particles for spacing `l0` (m) and influence radius `re` (m).
    pub fn build(&self, l0: f64, re: f64) -> Particles {
        let lattice = Lattice { l0, layers: wall_layers(l0, re) };
        match self {
            Geometry::DamBreak(d) => d.build(&lattice),
            Geometry::Bubble(b) => b.build(&lattice),
            Geometry::FlatFilm(f) => f.build(&lattice),
            Geometry::Drop(d) => {
                let mut p = Particles::default();
                let m = (d.radius / l0).ceil() as i64 + 1;
                for k in -m..m {
                    for j in -m..m {
                        for i in -m..m {
                            let x = lattice.at(i, j, k);
                            if x.length() <= d.radius {
                                p.push(x, Kind::Water);
                            }
                        }
                    }
                }
                p
            }
        }
    }
}

/// A drop of water floating free about the origin (no walls): the static drop of the
/// Laplace-pressure test, with gravity set to zero in its physics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drop {
    /// Radius of the drop (m).
    pub radius: f64,
}

/// A flat film in the plane z = 0 with a round hole at the origin: the film-retraction case
/// (Taylor 1959; Culick 1960), no air, no walls, gravity set to zero in its physics. The
/// film is `layers` lattice layers thick and `width` wide in x and y; its outer edge is
/// free and retracts too, far from the hole's rim.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatFilm {
    /// Side of the square film (m).
    pub width: f64,
    /// Lattice layers across the film's thickness (dimensionless). Default 2 (the paper's
    /// film is about two particles thick).
    #[serde(default = "default_film_layers")]
    pub layers: u32,
    /// Radius of the hole at t = 0 (m).
    pub hole_radius: f64,
    /// `R` of eq. (4)'s spring coefficient `2 R sigma / n0` (m), used by the paper's film
    /// model (the thin-film model does not need it). Default 0.01, the paper's bubble.
    #[serde(default = "default_spring_radius")]
    pub spring_radius: f64,
}

fn default_film_layers() -> u32 {
    2
}
fn default_spring_radius() -> f64 {
    0.01
}

impl FlatFilm {
    fn build(&self, g: &Lattice) -> Particles {
        let mut p = Particles::default();
        let half = (g.count(self.width) / 2).max(1);
        for k in 0..self.layers.max(1) as i64 {
            for j in -half..half {
                for i in -half..half {
                    let x = g.at(i, j, k) - DVec3::new(0.0, 0.0, 0.5 * g.l0);
                    if x.truncate().length() >= self.hole_radius {
                        p.push(x, Kind::Film);
                    }
                }
            }
        }
        p
    }
}

/// Wall layers that complete the number density within `re` of a particle half a spacing
/// from the wall: the farthest layer centre lies `layers` spacings from it.
pub fn wall_layers(l0: f64, re: f64) -> i64 {
    ((re / l0 - 1.0).ceil() as i64).max(1)
}

struct Lattice {
    l0: f64,
    layers: i64,
}

impl Lattice {
    fn count(&self, len: f64) -> i64 {
        (len / self.l0).round().max(1.0) as i64
    }

    fn at(&self, i: i64, j: i64, k: i64) -> DVec3 {
        DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * self.l0
    }

    /// Walls and floor of an open-topped box of `n` cells inside.
    fn walls(&self, p: &mut Particles, n: [i64; 3]) {
        let out = |v: i64, n: i64| if v < 0 { -v } else if v >= n { v - n + 1 } else { 0 };
        let l = self.layers;
        for k in -l..n[2] {
            for j in -l..n[1] + l {
                for i in -l..n[0] + l {
                    let depth = out(i, n[0]).max(out(j, n[1])).max(out(k, n[2]));
                    if depth > 0 {
                        p.push(self.at(i, j, k), if depth == 1 { Kind::Wall } else { Kind::Dummy });
                    }
                }
            }
        }
    }
}

/// A water column released at one end of a box: Koshizuka & Oka (1996), Nucl. Sci. Eng.
/// 123:421 and Martin & Moyce (1952). x runs along the tank, y across, z up; the column
/// stands against the wall at x = 0 and spans the tank's whole depth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreak {
    /// Column width `a` (m), along x. Koshizuka & Oka: 0.146.
    pub column_width: f64,
    /// Column height (m). Koshizuka & Oka: 2a = 0.292.
    pub column_height: f64,
    /// Tank length (m), along x. Koshizuka & Oka: 4a = 0.584.
    pub tank_length: f64,
    /// Tank depth (m), along y (the column's depth too).
    pub tank_depth: f64,
    /// Wall height (m); the tank is open at the top.
    pub tank_height: f64,
}

impl DamBreak {
    fn build(&self, g: &Lattice) -> Particles {
        let n = [g.count(self.tank_length), g.count(self.tank_depth), g.count(self.tank_height)];
        let (wx, wz) = (g.count(self.column_width), g.count(self.column_height));
        let mut p = Particles::default();
        for k in 0..wz.min(n[2]) {
            for j in 0..n[1] {
                for i in 0..wx.min(n[0]) {
                    p.push(g.at(i, j, k), Kind::Water);
                }
            }
        }
        g.walls(&mut p, n);
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dam_break_counts() {
        let g = DamBreak { column_width: 0.1, column_height: 0.2, tank_length: 0.4, tank_depth: 0.05, tank_height: 0.25 };
        let l0 = 0.01;
        let p = Geometry::DamBreak(g).build(l0, 3.1 * l0);
        let c = p.count_by_frame_code();
        assert_eq!(c[0], 10 * 5 * 20);
        // Boundary: the box grown by 3 layers on each side and below, less the inside.
        assert_eq!(c[4], (40 + 6) * (5 + 6) * (25 + 3) - 40 * 5 * 25);
        let mut keys: Vec<_> = p
            .position
            .iter()
            .map(|v| ((v.x / l0).floor() as i64, (v.y / l0).floor() as i64, (v.z / l0).floor() as i64))
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), p.len(), "two particles share a site");
    }

    /// The tank's cells across decide where the bubble's axis meets the lattice: with an
    /// odd number a water column stands on the axis and `axis_column` says so; with an
    /// even one the nearest water lies half a diagonal, `l0 / sqrt 2`, from it and it is
    /// silent.
    #[test]
    fn an_odd_tank_puts_a_column_on_the_bubble_axis() {
        let l0 = 0.002;
        for (width, column) in [(0.05, true), (0.048, false)] {
            let b = Bubble { tank_width: width, ..Bubble::default() };
            let axis = b.axis();
            let g = Geometry::Bubble(b);
            let p = g.build(l0, 3.1 * l0);
            let nearest = p
                .position
                .iter()
                .zip(&p.kind)
                .filter(|(_, k)| k.is_water())
                .map(|(x, _)| (x.x - axis.x).hypot(x.y - axis.y))
                .fold(f64::INFINITY, f64::min);
            let want = if column { 0.0 } else { l0 / 2f64.sqrt() };
            assert!((nearest - want).abs() < 1e-9 * l0, "tank {width} m: nearest water {nearest} m from the axis, want {want} m");
            let warned = g.axis_column(l0);
            assert_eq!(warned.is_some(), column, "tank {width} m: {warned:?}");
            if let Some(why) = warned {
                assert!(why.starts_with("geometry.tank_width") && why.contains("25 cells"), "{why}");
            }
        }
    }
}
