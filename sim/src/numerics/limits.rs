//! Time-step limits, checked every step (../shared/reference/README.md gives them for the
//! paper's scene):
//!
//! - CFL: `dt <= C l0 / u_max`, `u_max` the fastest water or film particle (the air moves
//!   with its own implicit pressure solve and is bounded by its speed of sound instead);
//!   `C` 0.2 unless the adaptive table names another;
//! - explicit viscosity: `dt <= lambda / (2 d nu)` (the MPS Laplacian's diffusion number;
//!   3.3e-4 s for nu = 0.0015 m^2/s at l0 = 1 mm); no limit with the implicit solve;
//! - capillary (Brackbill et al. 1992, J. Comput. Phys. 100:335):
//!   `dt <= sqrt(<rho> l0^3 / (2 pi sigma))`, `<rho>` the mean of the two sides' densities
//!   (water and air, or water and the void of a free surface: `rho / 2`); 1.05e-3 s for
//!   water at l0 = 1 mm.

use glam::DVec3;
use rayon::prelude::*;

use crate::particles::Kind;

/// The limits (s) at one state; `f64::INFINITY` where a term is absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    pub cfl: f64,
    pub viscous: f64,
    pub capillary: f64,
    /// The fastest water or film particle's speed (m/s) and index.
    pub u_max: f64,
    pub fastest: usize,
}

impl Limits {
    /// The smallest limit (s).
    pub fn min(&self) -> f64 {
        self.cfl.min(self.viscous).min(self.capillary)
    }

    /// The limits `dt` (s) breaks, as (name, limit in s, what sets it).
    pub fn broken(&self, dt: f64) -> Vec<(&'static str, f64, String)> {
        let mut v = Vec::new();
        if dt > self.cfl {
            v.push(("CFL", self.cfl, format!("u_max = {:.3} m/s", self.u_max)));
        }
        if dt > self.viscous {
            v.push(("explicit viscosity", self.viscous, "lambda / (2 d nu)".to_string()));
        }
        if dt > self.capillary {
            v.push(("capillary", self.capillary, "sqrt(rho l0^3 / (2 pi sigma))".to_string()));
        }
        v
    }
}

/// The CFL limit `courant l0 / u_max` (s) over the water and film.
pub fn cfl(velocity: &[DVec3], kind: &[Kind], l0: f64, courant: f64) -> (f64, f64, usize) {
    let (u, i) = velocity
        .par_iter()
        .zip(kind)
        .enumerate()
        .filter(|(_, (_, k))| k.is_water())
        .map(|(i, (u, _))| (u.length(), i))
        .reduce(|| (0.0, usize::MAX), |a, b| if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) { b } else { a });
    let limit = if u > 0.0 { courant * l0 / u } else { f64::INFINITY };
    (limit, u, i)
}

/// The explicit viscous limit `lambda / (2 d nu)` (s), `lambda` in m^2; infinite at nu = 0.
pub fn viscous(lambda: f64, dim: usize, nu: f64) -> f64 {
    if nu > 0.0 { lambda / (2.0 * dim as f64 * nu) } else { f64::INFINITY }
}

/// The capillary limit `sqrt(rho_mean l0^3 / (2 pi sigma))` (s), `rho_mean` the mean of
/// the two sides' densities (kg/m^3); infinite at sigma = 0.
pub fn capillary(rho: f64, l0: f64, sigma: f64) -> f64 {
    if sigma > 0.0 { (rho * l0.powi(3) / (2.0 * std::f64::consts::PI * sigma)).sqrt() } else { f64::INFINITY }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference's figures at the paper's scene: 3.3e-4 s and 1.05e-3 s.
    #[test]
    fn limits_of_the_paper_scene() {
        let lambda = 2.935e-6;
        assert!((viscous(lambda, 3, 1.5e-3) - 3.26e-4).abs() < 0.01e-4);
        assert!((capillary(0.5 * (1000.0 + 1.25), 1e-3, 0.0727) - 1.047e-3).abs() < 0.01e-3);
        let u = vec![DVec3::new(2.0, 0.0, 0.0), DVec3::new(0.0, 5.0, 0.0), DVec3::new(9.0, 0.0, 0.0)];
        let k = vec![Kind::Water, Kind::Film, Kind::Air];
        let (c, umax, i) = cfl(&u, &k, 1e-3, 0.2);
        assert_eq!((umax, i), (5.0, 1), "air is not counted");
        assert!((c - 4e-5).abs() < 1e-12);
    }
}
