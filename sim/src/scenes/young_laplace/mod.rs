//! The static shape of a bubble floating at a water surface: the Young-Laplace equation
//! with gravity (Toba 1959, J. Oceanogr. Soc. Japan 15:121; Princen 1963, J. Colloid Sci.
//! 18:178), solved as in the Bond-number shapes of the Basilisk bursting-bubble cases
//! (Deike, Ghabache, Liger-Belair, Das, Zaleski, Popinet & Séon 2018, Phys. Rev. Fluids 3,
//! 013603; Lhuissier & Villermaux 2012, J. Fluid Mech. 696:5, their opening angle).
//!
//! SI units throughout. `r` is the distance from the bubble's axis, `z` the height above the
//! flat water level far away (negative below it). Air density and the film's weight are
//! neglected (air: 1.25 kg/m^3 against 1000; a 1-20 um film weighs 0.01-0.2 Pa against the
//! cap's 21.6 Pa at R = 10 mm), so the air's pressure `P0 + dP` is uniform and the film carries no load
//! but that pressure.
//!
//! ```text
//!                       .-~~~~~~~~~~~~~~~-.        cap: a sphere of radius Rc about C,
//!                   .-~         air         ~-.    a film of two surfaces,
//!                 /                             \      dP = 4 sigma / Rc
//!   meniscus    _/ foot (r_f, z_f)               \_
//!  ~~~~~~~~~~--'(                                 )'--~~~~~~~~~~  z = 0: the level far away
//!     water      `-._          cavity         _.-'       water    (the meniscus decays over
//!                     `---------------------'                      the capillary length a)
//!                         z = -d: the cavity's bottom, radius of curvature Rb
//!                                    C
//! ```
//!
//! At the foot the film, the cavity and the meniscus share one tangent; just below it the
//! cavity bulges out past `r_f` and turns in to its bottom. (Heights are not to scale: at
//! R = 10 mm the air is 25 mm wide and 13 mm high.)
//!
//! **Cavity** (air inside, water outside), in arc length `s` from the bottom, with `psi`
//! the tangent's angle above the horizontal (0 at the bottom, past pi/2 where the cavity
//! turns back under the foot):
//!
//! ```text
//!   dpsi/ds = (dP + rho g z) / sigma - sin(psi) / r,   dr/ds = cos psi,   dz/ds = sin psi
//! ```
//!
//! the air's overpressure over the water's hydrostatic pressure `P0 - rho g z`, held by the
//! interface's two principal curvatures. At the bottom both curvatures are `1 / Rb`, so
//! `dP = rho g d + 2 sigma / Rb`: the pressure at the cavity's bottom is `P_air - sigma
//! kappa` with `kappa = 2 / Rb`. From the bottom the profile depends on `Rb` alone.
//!
//! **Cap**: two surfaces of tension `sigma`, gravity on the film neglected, so a sphere
//! with `dP = 4 sigma / Rc`. The film, the cavity and the meniscus meet at the foot; the
//! film pulls with `2 sigma`, each interface with `sigma`, which balance only if all three
//! share one tangent there (the water between cavity and meniscus is a wedge of zero
//! angle). So the cap is the sphere centred on the axis tangent to the cavity at the foot:
//! `Rc = r_f / sin(psi_f)`, its polar angle at the foot `theta_f = pi - psi_f`.
//!
//! **Meniscus** (water below, atmosphere above), from the foot outward, tangent angle
//! `alpha = psi_f - pi` at the foot:
//!
//! ```text
//!   dalpha/ds = rho g z / sigma - sin(alpha) / r,   dr/ds = cos alpha,   dz/ds = sin alpha
//! ```
//!
//! and `z -> 0` far away (a decaying `K0(r / a)`, `a = sqrt(sigma / (rho g))`, 2.72 mm for
//! water).
//!
//! **Unknowns and conditions.** For a trial `Rb` the foot is shot along the cavity until the
//! meniscus leaving it decays to the level (bisection: a foot too low sends it below the
//! level, too high turns it back up); then `dP = 4 sigma / Rc` and `d = (dP - 2 sigma / Rb)
//! / (rho g)` follow. `Rb` is shot (regula falsi in `ln Rb`) until the air's volume, the cavity
//! below the foot's plane plus the spherical cap above it, is `4/3 pi R^3`: `R` is the
//! equivalent sphere's radius, the convention of the Basilisk cases and the reference.
//! The ODEs are integrated by fourth-order Runge-Kutta, the cavity at a fixed step of
//! `min(R, a) / 500`, the meniscus from that step near the foot up to `a / 200` far away,
//! to 8 capillary lengths beyond the foot (the level beyond: the meniscus is below
//! `1e-3 z_f` there).
//!
//! **Checks** (tests): the pressure at the bottom closes (`P0 + rho g d = P_air - 2 sigma /
//! Rb`), and the bubble's vertical force balance closes: the water's pressure on the cavity
//! lifts it by `rho g (V_cav - pi r_f^2 z_f)` (`V_cav` the cavity below the foot's plane),
//! the meniscus pulls it down at the foot by `2 pi r_f sigma sin(psi_f)`, the atmosphere's
//! `P0` cancels; that pull is the weight of the water the meniscus raises above the level.
//! So the weightless bubble displaces no water on balance: a tank filled to the level holds
//! the flat tank's water.
//!
//! For R = 10 mm (Bond number 13.5): the cavity 2.06 mm deep (bottom radius of curvature
//! Rb = 102 mm, nearly flat), the foot at r = 12.43 mm and 2.76 mm above the level with the
//! cap at 67.5 degrees from its top, Rc = 13.45 mm centred 2.39 mm below the level, the
//! apex 11.06 mm above it, dP = 21.6 Pa; 1,872 mm^3 of the air below the foot's plane,
//! 2,317 mm^3 above (see the tests; unchanged to four digits at a quarter of the step).
//!
//! The reference's "rim crest, 1.34 mm above the level at r = 13.36 mm" is not the foot: it
//! is the crest of the open cavity (the film removed) with its lip rounded by a circle of
//! 0.15 R, as the reference starts its burst ([`OpenSurface`], module [`open`]). The static
//! meniscus itself passes r = 13.4 mm about 1.5 mm above the level; the water's highest
//! point is the foot.

use std::f64::consts::PI;
use std::sync::{Arc, Mutex, OnceLock};

pub mod open;
mod shooting;
pub use open::OpenSurface;
use shooting::Shooter;

/// Standard surface tension of water against air (N/m), the paper's Table 1.
pub const SIGMA: f64 = 0.0727;
/// Density of water (kg/m^3).
pub const DENSITY: f64 = 1000.0;
/// Gravitational acceleration (m/s^2).
pub const GRAVITY: f64 = 9.81;

/// The equilibrium of a floating bubble (all lengths in m, heights above the far level).
#[derive(Debug, Clone, PartialEq)]
pub struct FloatingProfile {
    /// Equivalent sphere's radius `R`: the air's volume is `4/3 pi R^3`.
    pub radius: f64,
    pub sigma: f64,
    pub density: f64,
    pub gravity: f64,
    /// Capillary length `a = sqrt(sigma / (rho g))`.
    pub capillary_length: f64,
    /// Radius of curvature `Rb` of the cavity at its bottom.
    pub bottom_radius: f64,
    /// Depth `d` of the cavity's bottom below the far level.
    pub depth: f64,
    /// The air's pressure over the atmosphere's, `dP = 4 sigma / Rc` (Pa).
    pub overpressure: f64,
    /// Radius `Rc` of the cap's sphere.
    pub cap_radius: f64,
    /// Height of the cap sphere's centre (below the level for a flattened bubble).
    pub cap_centre_height: f64,
    /// The cap's top, `z_c + Rc`.
    pub apex_height: f64,
    /// The foot, where film, cavity and meniscus meet: its radius `r_f` and height `z_f`.
    pub foot_radius: f64,
    pub foot_height: f64,
    /// The cap's polar angle at the foot, `theta_f = pi - psi_f` (rad).
    pub foot_angle: f64,
    /// Air below the foot's plane (the cavity) and above it (the cap), m^3.
    pub cavity_volume: f64,
    pub cap_volume: f64,
    /// Cavity samples `(psi, r, z)` from the bottom to the foot (the last is the foot).
    cavity: Vec<[f64; 3]>,
    /// Meniscus samples `(alpha, r, z)` from the foot outward, to 8 capillary lengths
    /// beyond the foot (where `z < 1e-3 z_f`); the level beyond.
    meniscus: Vec<[f64; 3]>,
}

/// Solves the floating bubble of equivalent radius `radius` (m) under surface tension
/// `sigma` (N/m), water density `density` (kg/m^3) and gravity `gravity` (m/s^2).
pub fn solve(radius: f64, sigma: f64, density: f64, gravity: f64) -> Result<FloatingProfile, String> {
    for (v, what) in [(radius, "radius"), (sigma, "sigma"), (density, "density"), (gravity, "gravity")] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("floating bubble: {what} must be finite and > 0 (got {v})"));
        }
    }
    let a2 = sigma / (density * gravity);
    let a = a2.sqrt();
    let bond = radius * radius / a2;
    if !(1e-4..=1e3).contains(&bond) {
        return Err(format!("floating bubble: Bond number rho g R^2 / sigma = {bond:.3e} outside the solver's range [1e-4, 1e3]"));
    }
    let ds = radius.min(a) / 500.0;
    let target = 4.0 / 3.0 * PI * radius.powi(3);
    let shoot = Shooter { a2, a, ds };
    // Bracket Rb: the volume grows with Rb (the bottom flattens and the bubble widens).
    let (mut lo, mut hi) = (0.5 * radius, 2.0 * radius);
    let mut v_lo = shoot.volume(lo)?;
    while v_lo > target {
        hi = lo;
        lo *= 0.5;
        v_lo = shoot.volume(lo)?;
        if lo < 1e-3 * radius {
            return Err("floating bubble: no bottom curvature gives the volume".into());
        }
    }
    while shoot.volume(hi)? < target {
        lo = hi;
        hi *= 2.0;
        if hi > 1e6 * radius {
            return Err("floating bubble: no bottom curvature gives the volume".into());
        }
    }
    // Illinois regula falsi in ln Rb (the volume is smooth and monotonic there).
    let (mut x0, mut x1) = (lo.ln(), hi.ln());
    let (mut f0, mut f1) = (v_lo / target - 1.0, shoot.volume(hi)? / target - 1.0);
    let mut side = 0;
    let mut rb = hi;
    for _ in 0..100 {
        let x = (x0 * f1 - x1 * f0) / (f1 - f0);
        rb = x.exp();
        let f = shoot.volume(rb)? / target - 1.0;
        if f.abs() < 1e-12 || (x1 - x0).abs() < 1e-13 {
            break;
        }
        if (f < 0.0) == (f0 < 0.0) {
            (x0, f0) = (x, f);
            if side == -1 {
                f1 *= 0.5;
            }
            side = -1;
        } else {
            (x1, f1) = (x, f);
            if side == 1 {
                f0 *= 0.5;
            }
            side = 1;
        }
    }
    shoot.profile(rb, radius, sigma, density, gravity)
}

/// [`solve`], memoised by its arguments: scenes ask for the profile at every step.
pub fn cached(radius: f64, sigma: f64, density: f64, gravity: f64) -> Result<Arc<FloatingProfile>, String> {
    type Memo = Mutex<Vec<([u64; 4], Arc<FloatingProfile>)>>;
    static MEMO: OnceLock<Memo> = OnceLock::new();
    let key = [radius.to_bits(), sigma.to_bits(), density.to_bits(), gravity.to_bits()];
    let memo = MEMO.get_or_init(|| Mutex::new(Vec::new()));
    if let Some((_, p)) = memo.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return Ok(p.clone());
    }
    let p = Arc::new(solve(radius, sigma, density, gravity)?);
    memo.lock().unwrap().push((key, p.clone()));
    Ok(p)
}

impl FloatingProfile {
    /// Bond number `rho g R^2 / sigma` (dimensionless).
    pub fn bond(&self) -> f64 {
        (self.radius / self.capillary_length).powi(2)
    }

    /// The air's volume (m^3), `4/3 pi R^3` to the solver's tolerance.
    pub fn volume(&self) -> f64 {
        self.cavity_volume + self.cap_volume
    }

    /// The cap's height above the foot's plane, `Rc (1 - cos theta_f)`.
    pub fn cap_height(&self) -> f64 {
        self.apex_height - self.foot_height
    }

    /// Radius of the cavity at height `z`, for `-d <= z <= z_f`; `None` outside.
    pub fn cavity_radius(&self, z: f64) -> Option<f64> {
        let c = &self.cavity;
        if z < c[0][2] || z > c[c.len() - 1][2] {
            return None;
        }
        let i = c.partition_point(|p| p[2] <= z).clamp(1, c.len() - 1);
        let (p, q) = (c[i - 1], c[i]);
        let t = if q[2] > p[2] { (z - p[2]) / (q[2] - p[2]) } else { 0.0 };
        Some(p[1] + t * (q[1] - p[1]))
    }

    /// Height of the meniscus at `r >= r_f`; 0 (the level) beyond its samples; `None`
    /// inside the foot.
    pub fn meniscus_height(&self, r: f64) -> Option<f64> {
        let m = &self.meniscus;
        if r < m[0][1] {
            return None;
        }
        if r >= m[m.len() - 1][1] {
            return Some(0.0);
        }
        let i = m.partition_point(|p| p[1] <= r).clamp(1, m.len() - 1);
        let (p, q) = (m[i - 1], m[i]);
        let t = if q[1] > p[1] { (r - p[1]) / (q[1] - p[1]) } else { 0.0 };
        Some(p[2] + t * (q[2] - p[2]))
    }

    /// Whether the point at distance `r` from the axis and height `z` is the bubble's air:
    /// inside the cavity below the foot's plane, inside the cap's sphere above it.
    pub fn is_air(&self, r: f64, z: f64) -> bool {
        if z <= self.foot_height {
            self.cavity_radius(z).is_some_and(|rc| r < rc)
        } else {
            r * r + (z - self.cap_centre_height).powi(2) < self.cap_radius * self.cap_radius
        }
    }

    /// Whether the point is water: not air, and below the cavity's foot inside `r_f`, below
    /// the meniscus outside it.
    pub fn is_water(&self, r: f64, z: f64) -> bool {
        if self.is_air(r, z) {
            return false;
        }
        match self.meniscus_height(r) {
            Some(h) => z < h,
            None => z < self.foot_height,
        }
    }

    /// The cavity's samples `(psi, r, z)`, bottom to foot.
    pub fn cavity(&self) -> &[[f64; 3]] {
        &self.cavity
    }

    /// The meniscus's samples `(alpha, r, z)`, foot outward.
    pub fn meniscus(&self) -> &[[f64; 3]] {
        &self.meniscus
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ten_mm() -> Arc<FloatingProfile> {
        cached(0.01, SIGMA, DENSITY, GRAVITY).unwrap()
    }

    /// The reference's floating cavity at R = 10 mm (Bo = 13.5): 2.06 mm deep; the open
    /// cavity's crest 1.34 mm above the level at r = 13.36 mm (within 5%).
    #[test]
    fn ten_mm_matches_the_reference() {
        let p = ten_mm();
        let [r, z] = p.open_surface(0.15 * p.radius).unwrap().crest();
        eprintln!(
            "R = 10 mm, Bo = {:.3}: depth {:.4} mm, Rb {:.3} mm; foot r {:.4} mm, z {:.4} mm, theta_f {:.3} deg; cap Rc {:.4} mm, centre {:.4} mm, apex {:.4} mm, height {:.4} mm; dP {:.3} Pa; open crest r {:.3} mm, z {:.4} mm; V cavity {:.1} mm^3, cap {:.1} mm^3",
            p.bond(), p.depth * 1e3, p.bottom_radius * 1e3, p.foot_radius * 1e3, p.foot_height * 1e3, p.foot_angle.to_degrees(),
            p.cap_radius * 1e3, p.cap_centre_height * 1e3, p.apex_height * 1e3, p.cap_height() * 1e3, p.overpressure, r * 1e3, z * 1e3,
            p.cavity_volume * 1e9, p.cap_volume * 1e9
        );
        assert!((p.bond() - 13.5).abs() < 0.1, "Bo = {}", p.bond());
        assert!((p.depth / 2.06e-3 - 1.0).abs() < 0.05, "depth {} m", p.depth);
        assert!((z / 1.34e-3 - 1.0).abs() < 0.05, "open crest {z} m high");
        assert!((r / 13.4e-3 - 1.0).abs() < 0.05, "open crest at r = {r} m");
        let z_static = p.meniscus_height(13.4e-3).unwrap();
        assert!((1.4e-3..1.6e-3).contains(&z_static), "static meniscus at r = 13.4 mm: {z_static} m");
        // The static shape itself (documented in the module).
        for (got, want, what) in [
            (p.foot_radius, 12.430e-3, "foot radius"),
            (p.foot_height, 2.756e-3, "foot height"),
            (p.cap_radius, 13.452e-3, "cap radius"),
            (p.apex_height, 11.064e-3, "apex height"),
            (p.overpressure, 21.62, "overpressure"),
            (p.foot_angle.to_degrees(), 67.52, "foot angle"),
        ] {
            assert!((got / want - 1.0).abs() < 1e-3, "{what}: {got} against {want}");
        }
        assert!((p.volume() / (4.0 / 3.0 * PI * 1e-6) - 1.0).abs() < 1e-9, "volume {}", p.volume());
    }

    /// Pressure at the bottom: the water's hydrostatic pressure there is the air's less the
    /// bottom's Laplace pressure, `rho g d = 4 sigma / Rc - 2 sigma / Rb`; and the meniscus
    /// has reached the level far away, where the depth is measured from.
    #[test]
    fn bottom_pressure_closes() {
        let p = ten_mm();
        let water = p.density * p.gravity * p.depth;
        let air = p.overpressure - 2.0 * p.sigma / p.bottom_radius;
        assert!((water - air).abs() < 1e-9 * air, "{water} Pa against {air} Pa");
        assert!((p.overpressure - 4.0 * p.sigma / p.cap_radius).abs() < 1e-12);
        let m = p.meniscus();
        let far = m[m.len() - 2];
        assert!(far[1] > p.foot_radius + 7.9 * p.capillary_length, "meniscus resolved to r = {}", far[1]);
        assert!(far[2] < 1e-3 * p.foot_height && far[0].abs() < 1e-3, "meniscus ends at {far:?}");
        assert!(m.windows(2).all(|w| w[1][2] <= w[0][2] && w[1][1] > w[0][1]), "meniscus not monotonic");
        // Four capillary lengths beyond the foot (scene::MENISCUS_ROOM) it is below 2% of
        // its height at the foot.
        let z4 = p.meniscus_height(p.foot_radius + 4.0 * p.capillary_length).unwrap();
        assert!(z4 < 0.02 * p.foot_height, "{z4} m at 4 a");
        // The cavity's bottom is the lowest point of the air.
        assert!(p.cavity().iter().all(|q| q[2] >= -p.depth - 1e-12));
    }

    /// The bubble's vertical force balance: the water's pressure on the cavity lifts it by
    /// `rho g (V_cav - pi r_f^2 z_f)`; the meniscus pulls the foot down by
    /// `2 pi r_f sigma sin(psi_f)`; the atmosphere's pressure on the cap cancels the
    /// uniform part of the water's; and that pull is the weight of the water the meniscus
    /// raises above the level outside the foot. Checked at several Bond numbers.
    #[test]
    fn force_balance_closes() {
        for radius in [1e-3, 3e-3, 0.01, 0.02] {
            let p = solve(radius, SIGMA, DENSITY, GRAVITY).unwrap();
            // The lift from the cavity's own samples, independent of the ODE's volume.
            let c = p.cavity();
            let lift: f64 = c
                .windows(2)
                .map(|w| {
                    let (zm, rm) = (0.5 * (w[0][2] + w[1][2]), 0.5 * (w[0][1] + w[1][1]));
                    -p.density * p.gravity * zm * 2.0 * PI * rm * (w[1][1] - w[0][1])
                })
                .sum();
            let pull = 2.0 * PI * p.foot_radius * p.sigma * p.foot_angle.sin();
            let buoyancy = p.density * p.gravity * (p.cavity_volume - PI * p.foot_radius.powi(2) * p.foot_height);
            assert!((lift - pull).abs() < 1e-4 * pull, "R = {radius}: lift {lift} N, pull {pull} N");
            assert!((buoyancy - pull).abs() < 1e-4 * pull, "R = {radius}: buoyancy {buoyancy} N, pull {pull} N");
            assert!((p.volume() / (4.0 / 3.0 * PI * radius.powi(3)) - 1.0).abs() < 1e-9);
            // The meniscus carries that pull to the water it raises above the level (to
            // 0.5%: its samples stop 8 capillary lengths out).
            let m = p.meniscus();
            let raised: f64 = m.windows(2).map(|w| p.density * p.gravity * 0.5 * (w[0][2] + w[1][2]) * PI * (w[1][1].powi(2) - w[0][1].powi(2))).sum();
            assert!((raised - pull).abs() < 5e-3 * pull, "R = {radius}: raised water weighs {raised} N, pull {pull} N");
        }
    }

    /// Small bubbles are nearly spheres: at R = 0.3 mm (Bo = 0.012) the bottom radius is R
    /// within 2% and the cap is nearly closed (Lhuissier & Villermaux's small opening angle
    /// `alpha_c ~ Rc / (2 sqrt 3 a)` within 10%).
    #[test]
    fn small_bubble_is_nearly_a_sphere() {
        let p = solve(3e-4, SIGMA, DENSITY, GRAVITY).unwrap();
        assert!((p.bottom_radius / p.radius - 1.0).abs() < 0.02, "Rb / R = {}", p.bottom_radius / p.radius);
        let alpha = p.cap_radius / (2.0 * 3f64.sqrt() * p.capillary_length);
        assert!((p.foot_angle / alpha - 1.0).abs() < 0.1, "opening {} rad against {alpha}", p.foot_angle);
    }
}
