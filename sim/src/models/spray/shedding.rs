//! How a rim sheds drops, chosen by name (`spray.shedding.model`).
//!
//! **`rim_rayleigh_taylor`** (Lhuissier & Villermaux 2012, J. Fluid Mech. 696:5-44,
//! "Bursting bubble aerosols"). The rim of a hole opening on a cap of radius `R` runs at
//! Culick's speed `V = sqrt(2 sigma / (rho h))` along a curved path: it is accelerated
//! towards the cap's centre by `gamma = V^2 / R`. A liquid rim under an acceleration is
//! Rayleigh-Taylor unstable once its radius `b` reaches the capillary length of that
//! acceleration, `rho gamma b^2 / sigma ~ 1`; from then on the rim stays at that
//! radius, `b ~ sqrt(sigma / (rho gamma)) = sqrt(h R / 2)`, and what it gathers more leaves
//! through ligaments that break into drops. Their mean size scales as
//! `<d> ~ R^{3/8} h^{5/8}` and their number as `(R / a)^2 (R / h)^{7/8}` (`a` the
//! capillary length), which L&V's measurements follow over three decades of `h`.
//!
//! The model applies this locally, piece by piece of the rim (a rim particle of mass `m`
//! standing for a length `l` of rim, moving at `v` on a path of radius `r`, so that
//! `gamma = |v|^2 / r`):
//! - the piece holds at most the mass `pi rho b_c^2 l` of a rim at the critical Bond
//!   number `rim_bond`, `rho gamma b_c^2 / sigma = rim_bond`. L&V's criterion is an order of
//!   magnitude; its constant is the model's parameter. The default, 0.5, is the rim whose own
//!   capillary corrugation (Rayleigh-Plateau's fastest wavelength, `9.02 b`) first exceeds
//!   the Rayleigh-Taylor cut-off `2 pi sqrt(sigma / (rho gamma))`, so that the acceleration
//!   amplifies it: `b > 0.697 sqrt(sigma / (rho gamma))`, `rho gamma b^2 / sigma > 0.486` (an
//!   estimate made for this model, not L&V's);
//! - the mass above that leaves as drops whose diameters follow a gamma distribution of
//!   order `size_order` (the distributions of ligament-mediated fragmentation: Villermaux,
//!   Marmottant & Duplat 2004, Phys. Rev. Lett. 92:074501) and mean `<d> = size_prefactor (2 sigma / (rho gamma))^{3/8} h^{1/4}`: on a
//!   cap of radius `R` with the rim at Culick's speed `2 sigma / (rho gamma) = h R`, so that
//!   `<d> = size_prefactor R^{3/8} h^{5/8}`, L&V's scaling; truncated below `min_diameter`;
//! - a piece sheds a drop once its excess holds the drop's whole mass; the sizes are drawn
//!   in turn for each rim particle (the k-th drop of particle `id` from a generator seeded
//!   by `seed`, `id` and `k`), so that they depend on neither the thread count nor the step.
//!
//! A rim that is not centrifuged (`gamma = 0`: a flat film's) sheds nothing.

use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Gamma};
use serde::{Deserialize, Serialize};

use crate::state::drops::drop_mass;

/// The `[spray.shedding]` table: the shedding model, by name, with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum SheddingSpec {
    /// Lhuissier & Villermaux's centrifuged rim (see the module doc).
    RimRayleighTaylor(RimRayleighTaylor),
}

impl SheddingSpec {
    /// The model's name in the config.
    pub fn name(&self) -> &'static str {
        match self {
            SheddingSpec::RimRayleighTaylor(_) => "rim_rayleigh_taylor",
        }
    }

    /// Range checks: `Err((key, message))`, the key relative to `[spray.shedding]`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        match self {
            SheddingSpec::RimRayleighTaylor(m) => m.check(),
        }
    }
}

/// Parameters of the `rim_rayleigh_taylor` shedding model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RimRayleighTaylor {
    /// The rim's critical Bond number `rho gamma b^2 / sigma` (dimensionless), above which
    /// it sheds. Default 0.5 (see the module doc).
    #[serde(default = "half")]
    pub rim_bond: f64,
    /// The prefactor `c` of the mean diameter `<d> = c R^{3/8} h^{5/8}` (dimensionless).
    /// Default 1.
    #[serde(default = "one")]
    pub size_prefactor: f64,
    /// The order `n` of the gamma distribution of diameters (dimensionless, >= 1; the
    /// larger, the narrower: its standard deviation is `<d> / sqrt(n)`). Default 4.
    #[serde(default = "four")]
    pub size_order: f64,
    /// Drops are at least this large (m): the distribution is truncated below it. Default
    /// 1e-6.
    #[serde(default = "micron")]
    pub min_diameter: f64,
    /// The seed of the size draws. Default 1.
    #[serde(default = "seed_one")]
    pub seed: u64,
}

fn one() -> f64 {
    1.0
}
fn half() -> f64 {
    0.5
}
fn four() -> f64 {
    4.0
}
fn micron() -> f64 {
    1e-6
}
fn seed_one() -> u64 {
    1
}

impl Default for RimRayleighTaylor {
    fn default() -> Self {
        Self { rim_bond: half(), size_prefactor: one(), size_order: four(), min_diameter: micron(), seed: seed_one() }
    }
}

impl RimRayleighTaylor {
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.rim_bond > 0.0 && self.rim_bond <= 100.0) {
            return Err(("rim_bond", format!("must lie in (0, 100] (dimensionless), got {}", self.rim_bond)));
        }
        if !(self.size_prefactor > 0.0 && self.size_prefactor <= 100.0) {
            return Err(("size_prefactor", format!("must lie in (0, 100] (dimensionless), got {}", self.size_prefactor)));
        }
        if !(self.size_order >= 1.0 && self.size_order <= 1000.0) {
            return Err(("size_order", format!("must lie in [1, 1000] (the gamma distribution's order, dimensionless), got {}", self.size_order)));
        }
        if !(self.min_diameter > 0.0 && self.min_diameter < 1e-3) {
            return Err(("min_diameter", format!("must be a diameter in (0, 1e-3) m, got {}", self.min_diameter)));
        }
        Ok(())
    }
}

/// A piece of rim, as the shedding model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RimPiece {
    /// The rim particle's id.
    pub id: u32,
    /// Its mass (kg).
    pub mass: f64,
    /// The length of rim it stands for (m).
    pub length: f64,
    /// Its velocity (m/s), tangent to the film.
    pub velocity: DVec3,
    /// The radius (m) of its path's curvature; infinite on a flat film.
    pub path_radius: f64,
}

/// A shedding model: the drops a piece of rim sheds now.
pub trait SheddingModel: Send + Sync + std::fmt::Debug {
    fn name(&self) -> &'static str;
    /// The diameters (m) of the drops that `piece` sheds now, its `k`-th drop first
    /// (`k = shed`, the drops it has shed so far); their mass leaves the piece.
    fn shed(&self, piece: &RimPiece, shed: u32) -> Vec<f64>;
    /// The mean diameter (m) of the drops of a rim at `gamma` (m/s^2).
    fn mean_diameter(&self, gamma: f64) -> f64;
}

/// The `rim_rayleigh_taylor` model at the scene's water and film.
#[derive(Debug, Clone)]
pub struct CentrifugedRim {
    params: RimRayleighTaylor,
    /// Water density (kg/m^3).
    rho: f64,
    /// Surface tension (N/m).
    sigma: f64,
    /// The film's thickness `h` (m).
    h: f64,
}

impl CentrifugedRim {
    pub fn new(params: &RimRayleighTaylor, rho: f64, sigma: f64, h: f64) -> Self {
        Self { params: params.clone(), rho, sigma, h }
    }

    /// The k-th diameter (m) of particle `id`'s drops at mean `mean` (m).
    fn draw(&self, id: u32, k: u32, mean: f64) -> f64 {
        let key = self.params.seed ^ (u64::from(id) << 32 | u64::from(k)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = ChaCha8Rng::seed_from_u64(key);
        let n = self.params.size_order;
        let Ok(gamma) = Gamma::new(n, mean / n) else { return mean };
        // Truncated below `min_diameter`: drawn again (the mass below it is a tiny part of
        // the distribution at any order >= 1 with <d> >> min_diameter).
        (0..64).map(|_| gamma.sample(&mut rng)).find(|&d| d >= self.params.min_diameter).unwrap_or(self.params.min_diameter)
    }
}

impl SheddingModel for CentrifugedRim {
    fn name(&self) -> &'static str {
        "rim_rayleigh_taylor"
    }

    fn mean_diameter(&self, gamma: f64) -> f64 {
        self.params.size_prefactor * (2.0 * self.sigma / (self.rho * gamma)).powf(0.375) * self.h.powf(0.25)
    }

    fn shed(&self, piece: &RimPiece, shed: u32) -> Vec<f64> {
        let gamma = piece.velocity.length_squared() / piece.path_radius;
        if !(gamma > 0.0 && gamma.is_finite() && piece.length > 0.0) {
            return Vec::new();
        }
        // The most a rim at the critical Bond number holds: pi rho b_c^2 l.
        let b2 = self.params.rim_bond * self.sigma / (self.rho * gamma);
        let mut excess = piece.mass - std::f64::consts::PI * self.rho * b2 * piece.length;
        let mean = self.mean_diameter(gamma);
        let mut out = Vec::new();
        loop {
            let d = self.draw(piece.id, shed + out.len() as u32, mean);
            let m = drop_mass(d, self.rho);
            if m > excess {
                return out;
            }
            excess -= m;
            out.push(d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(rim_bond: f64) -> CentrifugedRim {
        CentrifugedRim::new(&RimRayleighTaylor { rim_bond, ..Default::default() }, 1000.0, 0.0727, 45e-6)
    }

    /// On a cap of radius R with the rim at Culick's speed the mean is L&V's R^{3/8} h^{5/8}.
    #[test]
    fn the_mean_diameter_is_lhuissier_and_villermaux_scaling_on_a_cap() {
        let m = model(1.0);
        let (r, h): (f64, f64) = (13.5e-3, 45e-6);
        let v2 = 2.0 * 0.0727 / (1000.0 * h);
        let want = r.powf(0.375) * h.powf(0.625);
        assert!((m.mean_diameter(v2 / r) / want - 1.0).abs() < 1e-12);
        // The drawn sizes average to it (4,000 draws of order 4: standard error 0.8%).
        let mean = (0..4000).map(|k| m.draw(7, k, want)).sum::<f64>() / 4000.0;
        assert!((mean / want - 1.0).abs() < 0.03, "{mean} vs {want}");
    }

    /// A piece sheds nothing below the critical Bond number, and above it sheds whole drops
    /// that leave it holding between the critical mass and one drop more.
    #[test]
    fn a_piece_sheds_only_its_excess_over_the_critical_rim() {
        let m = model(1.0);
        let (r, h, l): (f64, f64, f64) = (13.5e-3, 45e-6, 1.1e-3);
        let v = (2.0 * 0.0727 / (1000.0 * h)).sqrt();
        let gamma = v * v / r;
        let critical = std::f64::consts::PI * 1000.0 * (0.0727 / (1000.0 * gamma)) * l;
        let piece = |mass: f64| RimPiece { id: 3, mass, length: l, velocity: DVec3::new(v, 0.0, 0.0), path_radius: r };
        assert!(m.shed(&piece(0.99 * critical), 0).is_empty());
        let flat = RimPiece { path_radius: f64::INFINITY, ..piece(10.0 * critical) };
        assert!(m.shed(&flat, 0).is_empty(), "a flat film's rim is not centrifuged");
        let drops = m.shed(&piece(3.0 * critical), 0);
        let shed: f64 = drops.iter().map(|&d| drop_mass(d, 1000.0)).sum();
        assert!(!drops.is_empty() && shed <= 2.0 * critical);
        let next = drop_mass(m.draw(3, drops.len() as u32, m.mean_diameter(gamma)), 1000.0);
        assert!(3.0 * critical - shed - critical < next, "it holds back less than its next drop");
    }
}
