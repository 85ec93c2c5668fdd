//! `"particle_count"` (the default): surface tension as the force of eq. (2)'s fourth
//! term, `sigma kappa delta N / rho`, on free-surface water, the curvature from a particle
//! count after Nomura et al. (2001), "Numerical analysis of droplet breakup behavior using
//! particle method", J. Nucl. Sci. Technol. 38(12):1057, doi 10.1080/18811248.2001.9715136,
//! carried to 3D.
//!
//! A sphere of radius `r` centred on the surface of a liquid sphere of radius `R` holds the
//! fraction `f = 1/2 - (3/16) r/R` of its volume in the liquid (the lens volume of two
//! spheres), so `kappa = 2/R = (32/3) (f_flat - f) / r`, with `f` the share of lattice sites
//! within `r` that hold liquid and `f_flat` its value for a flat surface of the same lattice
//! (which is above 1/2, since the surface layer itself is counted). The normal `N` is that
//! of the number density, `-sum_j (r_j - r_i) w_ij` normalised (pointing out of the water);
//! `delta` is `1/l0` on free-surface particles. The acceleration is
//! `a_i = -sigma kappa N_i / (rho l0)`: towards the centre of a convex surface.
//!
//! The count gives a curvature only on the surface. A free-surface particle (`n < beta
//! n0`) whose liquid share exceeds that of a concave surface of radius `r` (`f > f_flat +
//! 3/16`, the lens relation at `R = r`) lies inside the liquid and takes no force. Without
//! this guard, particles below the surface that the number density marks as free surface
//! (their count is the bulk's, `f` near 1) read a strongly concave surface (`kappa` ~
//! -1.3 / l0) and are pushed outwards by ~100 m/s^2 at l0 = 1 mm (the force scales as
//! `1/l0^2`): measured on the 1 mm `bubble`, the water expanded from its surface down, its
//! mean height rising from 14.6 to 17.9 mm and its meshed volume by 17% over 60 ms; with
//! the guard (as with no surface tension at all) the mean height stays at 14.6 mm.

use glam::DVec3;
use rayon::prelude::*;

use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::weight;
use crate::particles::{Kind, Particles};

use super::SurfaceTensionModel;

/// Lattice site counts within radius `r` (in units of l0): the whole ball, the particle
/// included, and the half-space `z <= 0` (the flat surface).
pub fn lattice_fractions(r: f64) -> (f64, f64) {
    let m = r.ceil() as i64;
    let (mut full, mut half) = (0usize, 0usize);
    for k in -m..=m {
        for j in -m..=m {
            for i in -m..=m {
                if ((i * i + j * j + k * k) as f64) <= r * r {
                    full += 1;
                    if k <= 0 {
                        half += 1;
                    }
                }
            }
        }
    }
    (full as f64, half as f64 / full as f64)
}

/// Curvature model constants for one resolution.
#[derive(Debug, Clone, Copy)]
pub struct Curvature {
    /// Radius of the count (m).
    pub radius: f64,
    /// Lattice sites within it, the centre included.
    pub full: f64,
    /// The liquid share at a flat surface.
    pub f_flat: f64,
}

impl Curvature {
    pub fn new(radius_in_l0: f64, l0: f64) -> Self {
        let (full, f_flat) = lattice_fractions(radius_in_l0);
        Self { radius: radius_in_l0 * l0, full, f_flat }
    }

    /// Mean curvature `kappa = 2/R` (1/m) from the liquid share `f`.
    pub fn kappa(&self, f: f64) -> f64 {
        32.0 / 3.0 * (self.f_flat - f) / self.radius
    }
}

/// The particle-count model at one resolution.
#[derive(Debug, Clone, Copy)]
pub struct ParticleCount {
    pub curvature: Curvature,
    /// `sigma` (N/m), water density `rho` (kg/m^3), `re` and `l0` (m).
    pub sigma: f64,
    pub rho: f64,
    pub re: f64,
    pub l0: f64,
}

impl SurfaceTensionModel for ParticleCount {
    fn name(&self) -> &'static str {
        "particle_count"
    }

    fn sigma(&self) -> f64 {
        self.sigma
    }

    fn accelerations(&self, p: &Particles, nb: &Neighbours) -> Option<Vec<DVec3>> {
        Some(accelerations(p, nb, &self.curvature, self.re, self.sigma, self.rho, self.l0))
    }
}

/// Accelerations (m/s^2) of surface tension on the `Surface` particles; the liquid counted
/// is every particle but air (walls count as liquid: no tension along a wall).
pub fn accelerations(p: &Particles, nb: &Neighbours, curv: &Curvature, re: f64, sigma: f64, rho: f64, l0: f64) -> Vec<DVec3> {
    let c = sigma / (rho * l0);
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            if p.kind[i] != Kind::Surface {
                return DVec3::ZERO;
            }
            let (idx, dist) = nb.of(i);
            let mut count = 1.0;
            let mut grad = DVec3::ZERO;
            for (&j, &d) in idx.iter().zip(dist) {
                let j = j as usize;
                if p.kind[j] == Kind::Air {
                    continue;
                }
                if d <= curv.radius {
                    count += 1.0;
                }
                grad += (p.position[j] - p.position[i]) * weight(d, re);
            }
            let n_out = (-grad).normalize_or_zero();
            // The count gives a curvature only on the surface: a particle whose share of
            // liquid exceeds that of a concave surface of radius r (f_flat + 3/16, the lens
            // relation at R = r) is inside the liquid, whatever its number density says.
            let f = count / curv.full;
            if f > curv.f_flat + 3.0 / 16.0 || n_out == DVec3::ZERO {
                return DVec3::ZERO;
            }
            -n_out * (c * curv.kappa(f))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lens-volume relation behind the model: the liquid share of a sphere of radius r
    /// centred on a liquid sphere of radius R is 1/2 - 3r/(16R), checked by counting a fine
    /// lattice.
    #[test]
    fn lens_fraction_formula() {
        let (r, big_r, h) = (1.0, 4.0, 0.02);
        let m = (r / h) as i64 + 1;
        let (mut inside, mut total) = (0usize, 0usize);
        for k in -m..=m {
            for j in -m..=m {
                for i in -m..=m {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * h;
                    if x.length() <= r {
                        total += 1;
                        // The big sphere's centre at (0, 0, -R): its surface passes the origin.
                        if (x + DVec3::new(0.0, 0.0, big_r)).length() <= big_r {
                            inside += 1;
                        }
                    }
                }
            }
        }
        let f = inside as f64 / total as f64;
        assert!((f - (0.5 - 3.0 * r / (16.0 * big_r))).abs() < 2e-3, "f = {f}");
    }

    /// A lattice slab: a particle of its top layer reads a flat surface (no force); one
    /// deep inside, even if marked free surface, takes none (the guard); a lone corner of
    /// a cube is convex and is pulled inwards.
    #[test]
    fn force_only_on_the_surface() {
        let l0 = 1e-3;
        let mut p = Particles::default();
        for k in -8..=0 {
            for j in -8..=8 {
                for i in -8..=8 {
                    p.push(DVec3::new(i as f64, j as f64, k as f64) * l0, Kind::Water);
                }
            }
        }
        let at = |p: &Particles, x: DVec3| p.position.iter().position(|r| (*r - x * l0).length() < 1e-9).unwrap();
        let (top, deep, corner) = (at(&p, DVec3::ZERO), at(&p, DVec3::new(0.0, 0.0, -2.0)), at(&p, DVec3::new(8.0, 8.0, 0.0)));
        for i in [top, deep, corner] {
            p.kind[i] = Kind::Surface;
        }
        let re = 3.1 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let curv = Curvature::new(3.1, l0);
        let a = accelerations(&p, &nb, &curv, re, 0.0727, 1000.0, l0);
        assert!(a[top].length() < 1e-9, "flat top {:?}", a[top]);
        assert_eq!(a[deep], DVec3::ZERO);
        // The corner is pulled back into the cube (towards -x, -y, -z).
        assert!(a[corner].x < 0.0 && a[corner].y < 0.0 && a[corner].z < 0.0, "corner {:?}", a[corner]);
    }

    #[test]
    fn flat_share_and_counts_at_re() {
        // |r|^2 <= 9.61 on Z^3: 123 sites; the half-space z <= 0 holds 47 + 29 of them.
        let (full, f_flat) = lattice_fractions(3.1);
        assert_eq!(full, 123.0);
        assert!((f_flat - 76.0 / 123.0).abs() < 1e-12);
        let c = Curvature::new(3.1, 1e-3);
        assert!(c.kappa(f_flat).abs() < 1e-12);
    }
}
