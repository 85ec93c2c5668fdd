//! The drops' motion: gravity and the drag of still air, chosen by name (`spray.drag`).
//!
//! A drop of diameter `d` moving at `u` through air of density `rho_a` and dynamic viscosity
//! `mu_a` feels the drag `F = C_D (pi d^2 / 4) rho_a |u| u / 2`, so that
//! `du/dt = g - u / tau`, with
//! `1 / tau = (3/4) C_D (rho_a / rho) |u| / d = (18 mu_a / (rho d^2)) (C_D Re / 24)` and
//! `Re = rho_a |u| d / mu_a`. The step is implicit in the drag,
//! `u' = (u + g dt) / (1 + dt / tau)`: stable at any `dt`, and a drop whose `tau` is far
//! below `dt` (a few um across) moves at its terminal speed, as it does.

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// The drag law of a drop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragLaw {
    /// Schiller & Naumann (1933, Z. Ver. Dtsch. Ing. 77:318; Clift, Grace & Weber 1978,
    /// "Bubbles, drops and particles", table 5.2): `C_D = 24 / Re (1 + 0.15 Re^0.687)` for
    /// `Re <= 1000`, 0.44 above.
    SchillerNaumann,
    /// Stokes: `C_D = 24 / Re`, for drops at `Re << 1`.
    Stokes,
}

impl DragLaw {
    /// The law's name in the config.
    pub fn name(self) -> &'static str {
        match self {
            DragLaw::SchillerNaumann => "schiller_naumann",
            DragLaw::Stokes => "stokes",
        }
    }

    /// `C_D Re / 24` at Reynolds number `re`: the drag over Stokes's (1 at `Re = 0`).
    pub fn over_stokes(self, re: f64) -> f64 {
        match self {
            DragLaw::Stokes => 1.0,
            DragLaw::SchillerNaumann if re <= 1000.0 => 1.0 + 0.15 * re.powf(0.687),
            DragLaw::SchillerNaumann => 0.44 * re / 24.0,
        }
    }

    /// The drag coefficient `C_D` at `re` (> 0).
    pub fn coefficient(self, re: f64) -> f64 {
        24.0 / re * self.over_stokes(re)
    }
}

/// The air the drops fly through, at rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StillAir {
    /// Density (kg/m^3).
    pub density: f64,
    /// Dynamic viscosity (Pa s).
    pub viscosity: f64,
}

/// The velocity (m/s) after `dt` (s) of a drop `d` (m) across of density `rho` (kg/m^3)
/// moving at `u` (m/s) under gravity `g` (m/s^2): implicit in the drag of `law` (see the
/// module doc), its Reynolds number taken at `u`.
pub fn advance(u: DVec3, d: f64, rho: f64, g: DVec3, dt: f64, law: DragLaw, air: StillAir) -> DVec3 {
    let re = air.density * u.length() * d / air.viscosity;
    let inv_tau = 18.0 * air.viscosity / (rho * d * d) * law.over_stokes(re);
    (u + g * dt) / (1.0 + dt * inv_tau)
}

#[cfg(test)]
mod tests {
    use super::*;

    const AIR: StillAir = StillAir { density: 1.2, viscosity: 1.81e-5 };
    const G: DVec3 = DVec3::new(0.0, 0.0, -9.81);

    /// A 20 um drop falls at Stokes's terminal speed `rho g d^2 / (18 mu)`, reached from
    /// rest in steps 100 times its relaxation time (the implicit step is stable there).
    #[test]
    fn a_small_drop_falls_at_stokes_terminal_speed() {
        let (d, rho) = (20e-6, 1000.0);
        let tau = rho * d * d / (18.0 * AIR.viscosity);
        let want = rho * 9.81 * d * d / (18.0 * AIR.viscosity);
        let mut u = DVec3::ZERO;
        for _ in 0..50 {
            u = advance(u, d, rho, G, 100.0 * tau, DragLaw::Stokes, AIR);
        }
        assert!((-u.z - want).abs() < 1e-9 * want, "{} vs {want}", -u.z);
        // Schiller-Naumann at Re = 0.02 is Stokes within 1%.
        let mut v = DVec3::ZERO;
        for _ in 0..50 {
            v = advance(v, d, rho, G, 100.0 * tau, DragLaw::SchillerNaumann, AIR);
        }
        assert!((-v.z / want - 1.0).abs() < 0.01, "{}", -v.z / want);
    }

    /// A 1 mm drop's terminal speed balances its weight and Schiller-Naumann's drag:
    /// `(pi d^3 / 6) rho g = C_D (pi d^2 / 4) rho_a v^2 / 2`, i.e.
    /// `rho g d / 6 = C_D rho_a v^2 / 8`, v solved by bisection.
    #[test]
    fn a_millimetric_drop_reaches_the_drag_balance() {
        let (d, rho) = (1e-3, 1000.0);
        let residual = |v: f64| {
            let re = AIR.density * v * d / AIR.viscosity;
            rho * 9.81 * d / 6.0 - DragLaw::SchillerNaumann.coefficient(re) * AIR.density * v * v / 8.0
        };
        let (mut lo, mut hi) = (1e-3, 20.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        let mut u = DVec3::ZERO;
        for _ in 0..20_000 {
            u = advance(u, d, rho, G, 1e-3, DragLaw::SchillerNaumann, AIR);
        }
        assert!((-u.z / lo - 1.0).abs() < 1e-6, "{} vs {lo}", -u.z);
        assert!(lo > 3.0 && lo < 5.0, "a 1 mm drop falls at a few m/s, got {lo}");
    }
}
