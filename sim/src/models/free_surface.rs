//! Free-surface detection and the free surface's pressure, by name
//! (`numerics.free_surface`):
//!
//! - `number_density` (eq. 3, the paper's and the default): water whose number density is
//!   below `beta n0` is on the free surface, a Dirichlet condition of the pressure Poisson
//!   equation. With the weight of eq. (7) at `re = 3.1 l0` a flat lattice surface marks
//!   two layers: the top one (`n = 0.68 n0`) and the one below it, which misses only the
//!   neighbours two and three layers up (`n = 0.944 n0 < 0.97 n0`). Its pressure is held
//!   at the atmosphere's, a layer and a half below the real surface.
//! - `centroid`: eq. (3) and a test of the neighbourhood's asymmetry, after the auxiliary
//!   conditions of Khayyer, Gotoh & Shao (2009), "Enhanced predictions of wave impact
//!   pressure by improved incompressible SPH methods", Appl. Ocean Res. 31:111,
//!   doi 10.1016/j.apor.2009.06.003: water with `n < beta n0` is free surface only where
//!   the weighted centroid of its neighbours, `|sum_j w_ij (r_j - r_i)| / sum_j w_ij`,
//!   lies more than `offset l0` from it (0.555 l0 for the top layer of a lattice, 0.119 l0
//!   for the second; default offset 0.25). Interior particles that the number density
//!   alone would mark (a fluctuation, the second layer) keep their unknown pressure.
//!   The Dirichlet value is the pressure extrapolated from the particle's centre to the
//!   surface half a spacing out along its normal `N` (the outward normal of the number
//!   density): the atmosphere's pressure sits on the surface, not on the outermost
//!   particles' centres. What is extrapolated is the model's `extrapolation`:
//!   - `pressure_gradient` (default): the whole of the last step's pressure gradient,
//!     `P_s = P_out + (l0/2) (-N . grad P)`, `grad P` the corrected gradient over the water
//!     neighbours. It also carries a wave's own pressure out, a step late: a standing wave
//!     at l0 = 0.667 mm (validation case `standing_wave`) runs 9% slower than Lamb's period
//!     at 20 l0 and 37% at 10 l0; in return it damps a drop's spurious currents (a drop of
//!     R = 10 l0 at rest: 0.006 m/s);
//!   - `body_force`: the hydrostatic gradient alone, `P_s = P_out + (l0/2) (-rho g . N)`
//!     (nothing without gravity): the same waves run 0.4% and 20% slow, the drop at rest
//!     is stirred to 0.025 m/s.
//!
//!   A plane fitted to the interior neighbours alone, leaving the surface's own values
//!   out, is extrapolated from one side and amplifies their noise: it set a drop at rest
//!   oscillating.

use glam::{DMat3, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::Kernel;
use crate::numerics::operators::{corrected, outer, Operators};
use crate::particles::Kind;

/// The free-surface model, by name.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum FreeSurface {
    /// Eq. (3): `n < beta n0`, pressure zero (or the air's) on the surface particles.
    #[default]
    NumberDensity,
    /// Eq. (3) and the neighbour-centroid test; the pressure extrapolated to the surface.
    Centroid {
        /// The centroid's least distance from the particle, in units of `l0`
        /// (dimensionless). Default 0.25.
        #[serde(default = "default_offset")]
        offset: f64,
        /// What is carried from the particle's centre out to the surface (the module doc).
        #[serde(default, skip_serializing_if = "Extrapolation::is_default")]
        extrapolation: Extrapolation,
    },
}

/// What the centroid model extrapolates from a surface particle's centre to the surface
/// half a spacing out, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Extrapolation {
    /// The last step's pressure gradient.
    #[default]
    PressureGradient,
    /// The hydrostatic gradient `rho g`.
    BodyForce,
}

impl Extrapolation {
    fn is_default(&self) -> bool {
        *self == Extrapolation::default()
    }
}

fn default_offset() -> f64 {
    0.25
}

/// Neighbours a water particle interacts with: everything but air (the paper's stage 1
/// of the pressure step ignores the air).
pub fn water_sees(_: Kind, j: Kind) -> bool {
    j != Kind::Air
}

/// Eq. (3) at number densities `n` (counted as the caller chooses): water below
/// `beta_n0` is free surface, the rest interior; other kinds are left as they are.
pub fn classify(kind: &mut [Kind], n: &[f64], beta_n0: f64) {
    kind.par_iter_mut().zip(n).for_each(|(k, &n)| {
        if matches!(*k, Kind::Water | Kind::Surface) {
            *k = if n < beta_n0 { Kind::Surface } else { Kind::Water };
        }
    });
}

/// The weighted centroid of `i`'s neighbours but air, relative to `i` (m), and the weight
/// sum; `None` without neighbours.
fn centroid(i: usize, kind: &[Kind], r: &[DVec3], nb: &Neighbours, kernel: Kernel, re: f64) -> Option<DVec3> {
    let (idx, dist) = nb.of(i);
    let (mut s, mut ws) = (DVec3::ZERO, 0.0);
    for (&j, &d) in idx.iter().zip(dist) {
        let j = j as usize;
        if kind[j] != Kind::Air {
            let w = kernel.w(d, re);
            s += (r[j] - r[i]) * w;
            ws += w;
        }
    }
    (ws > 0.0).then(|| s / ws)
}

impl FreeSurface {
    /// Marks the water's free surface at number densities `n` (neighbours but air).
    #[allow(clippy::too_many_arguments)]
    pub fn classify(&self, kind: &mut [Kind], n: &[f64], beta_n0: f64, r: &[DVec3], nb: &Neighbours, ops: &Operators, l0: f64) {
        match *self {
            FreeSurface::NumberDensity => classify(kind, n, beta_n0),
            FreeSurface::Centroid { offset, .. } => {
                let before = kind.to_vec();
                kind.par_iter_mut().enumerate().for_each(|(i, k)| {
                    if matches!(*k, Kind::Water | Kind::Surface) {
                        let open = n[i] < beta_n0 && centroid(i, &before, r, nb, ops.kernel, ops.re).is_none_or(|c| c.length() > offset * l0);
                        *k = if open { Kind::Surface } else { Kind::Water };
                    }
                });
            }
        }
    }

    /// The Dirichlet pressures (Pa) of the free surface: `outside` (the atmosphere's or
    /// the air's at each particle) for `number_density`; for `centroid`, on the surface
    /// particles, `outside` plus the hydrostatic gradient `rho_g` (Pa/m, the water's density
    /// times gravity) or the last step's pressure `p`'s gradient, extrapolated half a
    /// spacing out (the module doc).
    #[allow(clippy::too_many_arguments)]
    pub fn dirichlet(&self, outside: Vec<f64>, kind: &[Kind], r: &[DVec3], p: &[f64], nb: &Neighbours, ops: &Operators, l0: f64, rho_g: DVec3) -> Vec<f64> {
        let (kernel, re) = (ops.kernel, ops.re);
        let FreeSurface::Centroid { extrapolation, .. } = *self else { return outside };
        outside
            .into_par_iter()
            .enumerate()
            .map(|(i, d)| {
                if kind[i] != Kind::Surface {
                    return d;
                }
                let Some(c) = centroid(i, kind, r, nb, kernel, re) else { return d };
                let normal = -c.normalize_or_zero();
                let g = match extrapolation {
                    Extrapolation::BodyForce => rho_g,
                    Extrapolation::PressureGradient => match least_squares_gradient(i, kind, r, p, nb, kernel, re) {
                        Some(g) => g,
                        None => return d,
                    },
                };
                let rise = -normal.dot(g) * 0.5 * l0;
                let cap = nb.of(i).0.iter().filter(|&&j| kind[j as usize].is_water()).map(|&j| p[j as usize]).fold(0.0, f64::max);
                d + rise.clamp(-cap, cap)
            })
            .collect()
    }
}

/// The corrected gradient ([`crate::numerics::operators::corrected`]) of `p` at water particle `i`
/// over its water neighbours; `None` where they do not span a volume.
pub fn least_squares_gradient(i: usize, kind: &[Kind], r: &[DVec3], p: &[f64], nb: &Neighbours, kernel: Kernel, re: f64) -> Option<DVec3> {
    let (idx, dist) = nb.of(i);
    let (mut g, mut m) = (DVec3::ZERO, DMat3::ZERO);
    for (&j, &d) in idx.iter().zip(dist) {
        let j = j as usize;
        if !kind[j].is_water() || d == 0.0 {
            continue;
        }
        let rij = r[j] - r[i];
        let w = kernel.w(d, re) / (d * d);
        g += rij * ((p[j] - p[i]) * w);
        m += outer(rij, w);
    }
    corrected(m, g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::kernel::lattice_constants;

    /// A flat pool of lattice water, its top layer `Surface`, under a hydrostatic pressure
    /// `rho g (H - z)` with `H` half a spacing above the top layer: the top layer's Dirichlet
    /// pressure is `rho g l0 / 2` by either extrapolation (the gradient's read from that
    /// field, the body force's from gravity), and at rest without gravity `body_force`
    /// carries nothing out while the gradient still reads the field it is given.
    #[test]
    fn both_extrapolations_put_the_atmosphere_on_a_flat_surface() {
        let (l0, rho, g) = (1e-3, 1000.0, 9.81);
        let re = 3.1 * l0;
        let (n0, lambda) = lattice_constants(l0, re, 3);
        let ops = Operators { dim: 3, re, n0, lambda, kernel: Kernel::Paper };
        let (mut r, mut kind) = (Vec::new(), Vec::new());
        for k in -6..=0 {
            for j in -6..=6 {
                for i in -6..=6 {
                    r.push(DVec3::new(i as f64, j as f64, k as f64) * l0);
                    kind.push(if k == 0 { Kind::Surface } else { Kind::Water });
                }
            }
        }
        let top = 0.5 * l0;
        let p: Vec<f64> = r.iter().map(|x| rho * g * (top - x.z)).collect();
        let nb = Neighbours::build(&r, re, |_| true);
        let centre = r.iter().position(|x| x.length() < 1e-12).unwrap();
        let want = rho * g * 0.5 * l0;
        for extrapolation in [Extrapolation::PressureGradient, Extrapolation::BodyForce] {
            let model = FreeSurface::Centroid { offset: 0.25, extrapolation };
            let d = model.dirichlet(vec![0.0; r.len()], &kind, &r, &p, &nb, &ops, l0, DVec3::new(0.0, 0.0, -rho * g));
            assert!((d[centre] - want).abs() < 1e-6 * want, "{extrapolation:?}: {} Pa against {want} Pa", d[centre]);
        }
        let without_gravity = |extrapolation| FreeSurface::Centroid { offset: 0.25, extrapolation }.dirichlet(vec![0.0; r.len()], &kind, &r, &p, &nb, &ops, l0, DVec3::ZERO)[centre];
        assert_eq!(without_gravity(Extrapolation::BodyForce), 0.0);
        assert!((without_gravity(Extrapolation::PressureGradient) - want).abs() < 1e-6 * want);
    }
}
