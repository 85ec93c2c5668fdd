//! Particle shifting, by name (`numerics.shifting`): a small displacement of the water
//! particles after each step's pressure correction that keeps their arrangement regular,
//! without which MPS particles at low viscosity drift into layers and clumps whose
//! pressure noise stirs the flow (a settled drop at rest at water's viscosity, R = 10 l0 at l0 = 0.5 mm, grows
//! spurious currents from 0.004 to 0.08 m/s within 60 ms; shifted, they stay below 0.007
//! m/s for 0.1 s).
//!
//! - `none` (the default, and the paper's): particles move with the flow alone.
//! - `inverse_square`: the shift of Xu, Stansby & Laurence (2009), "Accuracy and stability
//!   in incompressible SPH (ISPH) based on the projection method and a new approach",
//!   J. Comput. Phys. 228:6703, doi 10.1016/j.jcp.2009.05.032, eq. (25):
//!   `dr_i = s l0 sum_j (l0 / r_ij)^2 (r_i - r_j) / r_ij` over the neighbours within `re`
//!   (air left out), pushing each particle away from the nearest. Its size is tied to the
//!   spacing (`s l0`, `s` the `strength`) rather than to Xu's `U_max dt`, so that it also acts
//!   in still water. Near the free surface the truncated neighbourhood would push the
//!   particles out of the water: there, as in Lind, Xu, Stansby & Rogers (2012), "Incompressible
//!   smoothed particle hydrodynamics for free-surface flows", J. Comput. Phys. 231:1499,
//!   doi 10.1016/j.jcp.2011.10.027, only the shift's part along the surface is kept, for
//!   surface particles and every particle with a surface particle within `re` (the normal is
//!   that of the number density). A shift never exceeds a tenth of `l0`.
//!
//! - `inverse_square_speed`: the same shift at Xu et al.'s own size, `C U dt` in place of
//!   `s l0`, with `U` the particle's own speed `|u_i|` (Skillen, Lind, Stansby & Rogers
//!   (2013), "Incompressible smoothed particle hydrodynamics (SPH) with reduced temporal noise
//!   and generalised Fickian smoothing applied to body-water slam and efficient wave-body
//!   interaction", Comput. Methods Appl. Mech. Engrg. 265:163, doi 10.1016/j.cma.2013.05.017,
//!   size their Fickian shift by the particle's speed the same way): `dr_i = C |u_i| dt sum_j (l0 / r_ij)^2 (r_i - r_j) / r_ij`, the same rule
//!   at the free surface. Still water is not shifted: a shift of fixed size moves the
//!   particles of a pool at rest every step, and the pressure answers each rearrangement
//!   (the validation case `still_pool` measures what that stirs). What it gives up: a drop
//!   at rest, which the fixed shift keeps below 0.007 m/s, is stirred as its own spurious
//!   currents let it.
//!
//! **At the free surface** (`surface`, either shift): `along` (the default) is Lind et
//! al.'s rule above; `inside` leaves the surface particles themselves unshifted and shifts
//! the particles within `re` of them along the surface. A jet a few spacings across is
//! all surface, and each of its particles' truncated neighbourhood is one-sided along the
//! surface as well as across it: on the open cavity's jet at l0 = 0.5 mm, `along` moves
//! the four particles at its tip 0.015 l0 a step apart (a spacing in 3 ms). Restarted from
//! the same state at 31 ms, the jet's tip pinches off as a drop at 40 ms with either rule;
//! with `along` the column left behind goes on rising at 0.2-0.3 m/s, and the surface on
//! the axis peaks at 5.06 mm at 45 ms; with `inside` (as with no shift) the jet is slower
//! from 38 ms (0.48 against 0.68 m/s at 39 ms), three times the water leaves with the drop,
//! and the surface on the axis peaks at 3.80 mm at 43 ms (no shift: 3.75 mm at 43.5 ms;
//! the axisymmetric reference's mound: 3.85 mm at 44.0 ms); run with `inside` from t = 0,
//! at 4.07 mm at 44.5 ms (validation case `open_cavity_inside`). What `inside` gives up:
//! the surface layer is no longer kept regular, and a drop of R = 10 l0 at rest at water's
//! viscosity (settled) is stirred to 0.054 m/s over 0.1 s, against 0.006 m/s with `along`.
//!
//! Only water that the pressure moves (`Water`, `Surface`) is shifted; walls, air and film
//! particles are neighbours that push, and stay. Velocities are carried unchanged: the
//! shifts are a few thousandths of `l0` a step.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::weight;
use crate::particles::{Kind, Particles};

/// The shifting model, by name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shifting {
    /// No shift (the paper's).
    #[default]
    None,
    /// Xu et al.'s (2009) inverse-square shift with Lind et al.'s (2012) free-surface rule.
    InverseSquare {
        /// The shift per step in units of `l0` per unit of the inverse-square sum
        /// (dimensionless, > 0). Default 0.003: 0.006 left a drop at rest twice as stirred.
        #[serde(default = "default_strength")]
        strength: f64,
        /// The shift per unit time in units of `l0` per unit of the inverse-square sum
        /// (1/s, > 0), in `strength`'s place where set: each step shifts by `rate dt l0`.
        /// A shift of fixed size per step moves the water faster the shorter the step (an
        /// adaptive one while the flow is fast, or a smaller `numerics.dt`), and the
        /// pressure answers each rearrangement; at a rate the shift is the same per unit
        /// time at any step. `strength` = 0.003 at dt = 1e-4 s is a rate of 30 /s. Default
        /// unset.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        rate: Option<f64>,
        /// Which particles at the free surface are shifted ([`SurfaceRule`]). Default `along`.
        #[serde(default, skip_serializing_if = "SurfaceRule::is_along")]
        surface: SurfaceRule,
    },
    /// The same shift sized by the particle's speed, `C |u_i| dt` (Xu et al.'s `U dt`).
    InverseSquareSpeed {
        /// `C`, the shift in units of the distance the particle travels in the step per unit
        /// of the inverse-square sum (dimensionless, > 0). Default 0.1: at 0.3 m/s, l0 =
        /// 0.667 mm and dt = 66.7 us, the fixed shift's 0.003 l0.
        #[serde(default = "default_coefficient")]
        coefficient: f64,
        /// Which particles at the free surface are shifted ([`SurfaceRule`]). Default `along`.
        #[serde(default, skip_serializing_if = "SurfaceRule::is_along")]
        surface: SurfaceRule,
    },
}

/// How the shift treats the free surface (`numerics.shifting.surface`), by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SurfaceRule {
    /// Lind et al. (2012): the surface particles, and every particle with one within `re`,
    /// are shifted along the surface only.
    #[default]
    Along,
    /// The surface particles are not shifted; the particles within `re` of them are, along
    /// the surface. On a surface that turns within `re` (a jet a few spacings across) a
    /// surface particle's truncated neighbourhood is one-sided along the surface too, and
    /// the shift moves it there every step: at the tip of the open cavity's jet at
    /// l0 = 0.5 mm, 0.015 l0 a step away from the axis (see the module doc).
    Inside,
}

impl SurfaceRule {
    fn is_along(&self) -> bool {
        *self == SurfaceRule::Along
    }

    /// The run summary's words for the rule (nothing for the default).
    pub fn summary(&self) -> &'static str {
        match self {
            SurfaceRule::Along => "",
            SurfaceRule::Inside => ", the surface particles not shifted",
        }
    }
}

fn default_coefficient() -> f64 {
    0.1
}

fn default_strength() -> f64 {
    0.003
}

/// The size of a shift per unit of the inverse-square sum: fixed (m), or the particle's
/// speed times this (s).
#[derive(Clone, Copy)]
enum Size {
    Fixed(f64),
    Speed(f64),
}

impl Size {
    fn at(self, p: &Particles, i: usize) -> f64 {
        match self {
            Size::Fixed(m) => m,
            Size::Speed(s) => s * p.velocity[i].length(),
        }
    }
}

/// A shift is at most this fraction of `l0`.
const MAX_SHIFT: f64 = 0.1;

impl Shifting {
    /// The model's displacements (m) of every particle in a step of `dt` (s), at neighbour
    /// lists `nb` (zero where a particle is not shifted); `None` for `none`.
    pub fn displacements(&self, p: &Particles, nb: &Neighbours, re: f64, l0: f64, dt: f64) -> Option<Vec<DVec3>> {
        // The shift's size (m) per unit of the inverse-square sum, particle by particle.
        let (size, surface) = match *self {
            Shifting::None => return None,
            Shifting::InverseSquare { strength, rate, surface } => (Size::Fixed(rate.map_or(strength, |r| r * dt) * l0), surface),
            Shifting::InverseSquareSpeed { coefficient, surface } => (Size::Speed(coefficient * dt), surface),
        };
        Some((0..p.len()).into_par_iter().map(|i| if surface == SurfaceRule::Inside && p.kind[i] == Kind::Surface { DVec3::ZERO } else { inverse_square(p, nb, i, re, l0, size.at(p, i)) }).collect())
    }

    /// Moves the water by [`Shifting::displacements`].
    pub fn apply(&self, p: &mut Particles, nb: &Neighbours, re: f64, l0: f64, dt: f64) {
        if let Some(d) = self.displacements(p, nb, re, l0, dt) {
            p.position.par_iter_mut().zip(&d).for_each(|(r, dr)| *r += *dr);
        }
    }
}

/// Particle `i`'s inverse-square shift (m), along the surface near it, over the neighbours
/// of the lists `nb` that are still there and lie within `re` where the particles are now.
fn inverse_square(p: &Particles, nb: &Neighbours, i: usize, re: f64, l0: f64, size: f64) -> DVec3 {
    if !matches!(p.kind[i], Kind::Water | Kind::Surface) || size == 0.0 {
        return DVec3::ZERO;
    }
    let (mut push, mut towards, mut near_surface) = (DVec3::ZERO, DVec3::ZERO, p.kind[i] == Kind::Surface);
    for &j in nb.of(i).0 {
        let j = j as usize;
        if j >= p.len() {
            continue; // air taken out since the lists were made (air sits at the arrays' end)
        }
        let away = p.position[i] - p.position[j];
        let d = away.length();
        if p.kind[j] == Kind::Air || d == 0.0 || d >= re {
            continue;
        }
        near_surface |= p.kind[j] == Kind::Surface;
        push += away * (l0 * l0 / (d * d * d)); // eq. (25) of Xu et al. (2009)
        towards -= away * weight(d, re);
    }
    let mut dr = push * size;
    if near_surface {
        // The outward normal: away from the neighbours' weighted centre.
        let n = -towards.normalize_or_zero();
        dr -= n * n.dot(dr);
    }
    let cap = MAX_SHIFT * l0;
    if dr.length() > cap {
        dr = dr.normalize() * cap;
    }
    dr
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube of `m^3` lattice water particles at spacing `l0`, the outer layer `Surface`.
    fn block(m: i64, l0: f64) -> Particles {
        let mut p = Particles::default();
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let outer = [i, j, k].iter().any(|&c| c == 0 || c == m - 1);
                    p.push(DVec3::new(i as f64, j as f64, k as f64) * l0, if outer { Kind::Surface } else { Kind::Water });
                }
            }
        }
        p
    }

    /// A step (s).
    const DT: f64 = 1e-4;

    fn model() -> Shifting {
        Shifting::InverseSquare { strength: default_strength(), rate: None, surface: SurfaceRule::Along }
    }

    /// On a regular lattice every interior particle's neighbours balance: nothing moves.
    #[test]
    fn a_lattice_interior_stays() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let p = block(11, l0);
        let nb = Neighbours::build(&p.position, re, |_| true);
        let d = model().displacements(&p, &nb, re, l0, DT).unwrap();
        let centre = p.position.iter().position(|r| (*r - DVec3::splat(5.0 * l0)).length() < 1e-12).unwrap();
        assert!(d[centre].length() < 1e-12 * l0, "the centre moved {:e} m", d[centre].length());
    }

    /// An 11^3 block at spacing `l0` whose centre particle is pushed 0.2 l0 along x off its
    /// site: the particles, their lists within `re` and the centre's index.
    fn displaced_centre(l0: f64, re: f64) -> (Particles, Neighbours, usize) {
        let mut p = block(11, l0);
        let centre = p.position.iter().position(|r| (*r - DVec3::splat(5.0 * l0)).length() < 1e-12).unwrap();
        p.position[centre].x += 0.2 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        (p, nb, centre)
    }

    /// A particle pushed off its lattice site is shifted back towards it, away from the
    /// neighbour it came close to, by `strength l0` times the imbalance.
    #[test]
    fn a_displaced_particle_is_pushed_back() {
        let (l0, re) = (1e-3, 3.1e-3);
        let (p, nb, centre) = displaced_centre(l0, re);
        let d = model().displacements(&p, &nb, re, l0, DT).unwrap()[centre];
        assert!(d.x < 0.0, "shift {d:?} does not point back to the site");
        assert!(d.y.abs() < 1e-9 * l0 && d.z.abs() < 1e-9 * l0, "shift {d:?} leaves the axis");
        // The nearest neighbour, 0.8 l0 away, alone pushes by strength l0 / 0.8^2.
        assert!(d.x.abs() > 0.5 * default_strength() * l0 && d.length() < MAX_SHIFT * l0, "shift {d:?}");
    }

    /// At a `rate` the shift is the same per unit time: twice the step, twice the shift,
    /// and `rate dt` is the `strength` of that step; `strength` alone shifts by the same
    /// amount whatever the step.
    #[test]
    fn a_rate_shifts_in_proportion_to_the_step() {
        let (l0, re) = (1e-3, 3.1e-3);
        let (p, nb, centre) = displaced_centre(l0, re);
        let at_rate = Shifting::InverseSquare { strength: default_strength(), rate: Some(30.0), surface: SurfaceRule::Along };
        let shift = |m: Shifting, dt: f64| m.displacements(&p, &nb, re, l0, dt).unwrap()[centre];
        let (one, two) = (shift(at_rate, DT), shift(at_rate, 2.0 * DT));
        assert!(one.length() > 0.0 && (two - 2.0 * one).length() < 1e-12 * l0, "{one:?} then {two:?}");
        assert!((one - shift(model(), DT)).length() < 1e-12 * l0, "30 /s at 1e-4 s is 0.003 a step: {one:?}");
        assert_eq!(shift(model(), DT), shift(model(), 2.0 * DT));
    }

    /// On the free surface (and within `re` of it) the shift keeps only its part along the
    /// surface: a flat top face and the layer under it, which their truncated neighbourhood
    /// would push out of the water, stay where they are; a top-face particle nudged along
    /// the face is pushed back along it.
    #[test]
    fn the_surface_is_shifted_only_along_itself() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let mut p = block(11, l0);
        let at = |p: &Particles, x: DVec3| p.position.iter().position(|r| (*r - x * l0).length() < 1e-12).unwrap();
        let (top, below) = (at(&p, DVec3::new(5.0, 5.0, 10.0)), at(&p, DVec3::new(5.0, 5.0, 9.0)));
        let nb = Neighbours::build(&p.position, re, |_| true);
        let d = model().displacements(&p, &nb, re, l0, DT).unwrap();
        for i in [top, below] {
            assert!(d[i].length() < 1e-9 * l0, "particle {i} shifted out of a flat surface: {:?}", d[i]);
        }
        // Without the rule, the push out of the top face.
        let mut interior = p.clone();
        interior.kind.iter_mut().for_each(|k| *k = Kind::Water);
        let out = model().displacements(&interior, &nb, re, l0, DT).unwrap()[top];
        assert!(out.z > 0.5 * default_strength() * l0, "the truncated face pushes {out:?}");
        p.position[top].x += 0.05 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let d = model().displacements(&p, &nb, re, l0, DT).unwrap()[top];
        assert!(d.x < 0.0 && d.z.abs() < 0.2 * d.x.abs(), "the nudged particle's shift {d:?}");
    }

    /// `surface = "inside"`: a top-face particle nudged along the face stays where it is,
    /// where `along` pushes it back; a particle of the layer under the face, nudged the same
    /// way, is shifted along the face, as `along` shifts it.
    #[test]
    fn inside_leaves_the_surface_particles_and_shifts_the_layer_below() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let inside = Shifting::InverseSquare { strength: default_strength(), rate: None, surface: SurfaceRule::Inside };
        let mut p = block(11, l0);
        let at = |p: &Particles, x: DVec3| p.position.iter().position(|r| (*r - x * l0).length() < 1e-12).unwrap();
        let (top, below) = (at(&p, DVec3::new(5.0, 5.0, 10.0)), at(&p, DVec3::new(2.0, 2.0, 9.0)));
        p.position[top].x += 0.05 * l0;
        p.position[below].y += 0.05 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let (a, b) = (model().displacements(&p, &nb, re, l0, DT).unwrap(), inside.displacements(&p, &nb, re, l0, DT).unwrap());
        assert!(a[top].x < -0.01 * default_strength() * l0, "along: the nudged top particle's shift {:?}", a[top]);
        assert_eq!(b[top], DVec3::ZERO, "inside: the top particle was shifted");
        assert!(b[below].y.abs() > 0.01 * default_strength() * l0 && b[below].z.abs() < 0.2 * b[below].y.abs(), "inside: the layer below's shift {:?}", b[below]);
        assert_eq!(a[below], b[below], "the layer below is shifted alike by both rules");
    }

    /// Air taken off the arrays' end after the lists were made (the air stage's escaped air)
    /// is skipped, as air is: the water's shifts are those with the air still there.
    #[test]
    fn air_taken_out_after_the_lists_is_skipped() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let mut p = block(8, l0);
        let water = p.len();
        p.position[10].x += 0.2 * l0;
        for k in 0..20 {
            p.push(DVec3::new(k as f64 * 0.4, 3.0, 8.0) * l0, Kind::Air);
        }
        let nb = Neighbours::build(&p.position, re, |_| true);
        let with_air = model().displacements(&p, &nb, re, l0, DT).unwrap();
        p.retain(&(0..p.len()).map(|i| i < water).collect::<Vec<_>>());
        let without = model().displacements(&p, &nb, re, l0, DT).unwrap();
        assert_eq!(&with_air[..water], &without[..], "the shifts changed when the air left");
    }

    #[test]
    fn none_moves_nothing() {
        let l0 = 1e-3;
        let p = block(4, l0);
        let nb = Neighbours::build(&p.position, 3.1 * l0, |_| true);
        assert!(Shifting::None.displacements(&p, &nb, 3.1 * l0, l0, DT).is_none());
    }

    /// The speed-sized shift is the fixed one scaled by the particle's speed: nothing at
    /// rest, and at `|u| = s l0 / (C dt)` the fixed shift's `s l0`.
    #[test]
    fn the_speed_sized_shift_follows_the_speed() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let mut p = block(11, l0);
        let centre = p.position.iter().position(|r| (*r - DVec3::splat(5.0 * l0)).length() < 1e-12).unwrap();
        p.position[centre] += DVec3::new(0.2, 0.0, 0.0) * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let speed = Shifting::InverseSquareSpeed { coefficient: default_coefficient(), surface: SurfaceRule::Along };
        assert_eq!(speed.displacements(&p, &nb, re, l0, DT).unwrap()[centre], DVec3::ZERO, "a particle at rest was shifted");
        let u = default_strength() * l0 / (default_coefficient() * DT);
        p.velocity[centre] = DVec3::new(0.0, u, 0.0);
        let fixed = model().displacements(&p, &nb, re, l0, DT).unwrap()[centre];
        let sized = speed.displacements(&p, &nb, re, l0, DT).unwrap()[centre];
        assert!((sized - fixed).length() < 1e-9 * fixed.length(), "{sized:?} against {fixed:?}");
        p.velocity[centre] *= 0.5;
        let half = speed.displacements(&p, &nb, re, l0, DT).unwrap()[centre];
        assert!((half * 2.0 - fixed).length() < 1e-9 * fixed.length(), "half the speed: {half:?}");
    }
}
