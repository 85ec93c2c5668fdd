//! How the tank's walls carry pressure in the water's pressure step, by name
//! (`numerics.wall_pressure`):
//!
//! - `solved` (the paper's and the default; Koshizuka & Oka 1996): the wall layer next to
//!   the water has an unknown pressure in the PPE (eq. 9) like the water; the dummy layers
//!   behind it carry none and are left out of the pressure gradient (eq. 2, first term), so
//!   a water particle by a wall sees a one-sided neighbourhood.
//! - `mirrored`: every wall and dummy particle `j` that water particle `i` sees carries the
//!   pressure that continues `i`'s own,
//!
//!   ```text
//!     P_j = P_i + rho g . (r_j - r_i) + (rho / dt) ((u*_i - g dt - u_j) . n_j) (n_j . (r_j - r_i))
//!   ```
//!
//!   with `n_j` the wall's normal (from the wall particle into the tank). The first part is
//!   the hydrostatic increment of the generalized wall condition of Adami, Hu & Adams
//!   (2012), exact for water at rest whatever the direction of the pair (edges and corners
//!   too); the second is the projection's pressure-Neumann condition `dP/dn = (rho / dt)
//!   (u* - u_wall) . n` for the rest of the provisional velocity, its component towards the
//!   wall only: water sliding along a wall feels no pressure from it, water running into
//!   it is stopped. Adami, Hu & Adams (2012),
//!   "A generalized wall boundary condition for smoothed particle hydrodynamics",
//!   J. Comput. Phys. 231:7057, doi 10.1016/j.jcp.2012.05.005. In the PPE the wall pairs
//!   move to the right-hand side (the matrix keeps the water's rows only and stays
//!   symmetric) and the velocity divergence of the mixed source leaves the walls out (the
//!   condition carries them); the pressure gradient counts every wall and dummy layer, so
//!   a water particle by a wall sees a full neighbourhood and still water by a wall is in
//!   balance with its weight.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::particles::Kind;

/// The wall treatment, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallPressure {
    /// The wall layer's pressure solved in the PPE, the dummy layers without (the paper's).
    #[default]
    Solved,
    /// Walls and dummies carry the pressure of the Neumann condition, pair by pair.
    Mirrored,
}

impl WallPressure {
    /// Whether a particle of kind `k` is wall (a wall or dummy layer).
    pub fn is_wall(k: Kind) -> bool {
        matches!(k, Kind::Wall | Kind::Dummy)
    }
}

/// The mirrored condition of one step: water's density `rho` (kg/m^3), the step `dt` (s),
/// gravity `g` (m/s^2) and the box tank (m) whose walls give the normals.
#[derive(Debug, Clone)]
pub struct Mirror {
    pub rho: f64,
    pub dt: f64,
    pub g: DVec3,
    pub tank: (DVec3, DVec3),
    /// Each particle's wall normal ([`wall_normal`]; zero for water and air), found once
    /// for the step's many pairs.
    normals: Vec<DVec3>,
}

impl Mirror {
    /// The condition for particles at `positions` of kinds `kind`.
    pub fn new(rho: f64, dt: f64, g: DVec3, tank: (DVec3, DVec3), positions: &[DVec3], kind: &[Kind]) -> Self {
        let normals = positions
            .par_iter()
            .zip(kind)
            .map(|(&r, &k)| if WallPressure::is_wall(k) { wall_normal(r, tank) } else { DVec3::ZERO })
            .collect();
        Self { rho, dt, g, tank, normals }
    }

    /// `P_j - P_i` (Pa) for wall particle `j` as water particle `i` sees it, at positions
    /// `r` and (provisional) velocities `u` (the positions the condition was made for).
    #[inline]
    pub fn increment(&self, r: &[DVec3], u: &[DVec3], i: usize, j: usize) -> f64 {
        self.increment_along(self.normals[j], r[i], u[i], r[j], u[j])
    }

    /// The increment for water at `ri` with provisional velocity `ui` and a wall particle
    /// at `rj` moving at `uj` (the module doc's formula).
    pub fn increment_at(&self, ri: DVec3, ui: DVec3, rj: DVec3, uj: DVec3) -> f64 {
        self.increment_along(wall_normal(rj, self.tank), ri, ui, rj, uj)
    }

    /// The increment with the wall's normal `n` given.
    #[inline]
    fn increment_along(&self, n: DVec3, ri: DVec3, ui: DVec3, rj: DVec3, uj: DVec3) -> f64 {
        let rij = rj - ri;
        self.rho * (self.g.dot(rij) + (ui - self.g * self.dt - uj).dot(n) * n.dot(rij) / self.dt)
    }
}

/// The normal (unit, into the tank) of the wall that the wall particle at `r` belongs to,
/// for a box tank `lo .. hi` (m): from `r` towards the nearest point of the box; diagonal
/// at edges and corners; zero inside the box.
pub fn wall_normal(r: DVec3, (lo, hi): (DVec3, DVec3)) -> DVec3 {
    (r.clamp(lo, hi) - r).normalize_or_zero()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At rest under gravity (u* = g dt) the increment is the hydrostatic rho g dz: a wall
    /// particle 2 mm below carries 19.62 Pa more, on the floor and at its edge.
    #[test]
    fn resting_water_sees_the_hydrostatic_increment() {
        let (dt, g) = (1e-4, DVec3::new(0.0, 0.0, -9.81));
        let tank = (DVec3::new(-1.0, -1.0, 0.0), DVec3::ONE);
        let m = Mirror::new(1000.0, dt, g, tank, &[], &[]);
        let wall = DVec3::new(0.001, 0.0, -0.001);
        assert_eq!(wall_normal(wall, tank), DVec3::Z);
        let ri = DVec3::new(0.0, 0.0, 0.001);
        let dp = m.increment_at(ri, g * dt, wall, DVec3::ZERO);
        assert!((dp - 19.62).abs() < 1e-9, "{dp}");
        // Sliding along the floor at 1 m/s adds nothing; falling onto it at 1 m/s adds
        // rho u dz / dt.
        let dp = m.increment_at(ri, g * dt + DVec3::X, wall, DVec3::ZERO);
        assert!((dp - 19.62).abs() < 1e-9, "{dp}");
        let dp = m.increment_at(ri, g * dt - DVec3::Z, wall, DVec3::ZERO);
        assert!((dp - 19.62 - 1000.0 * 0.002 / dt).abs() < 1e-6, "{dp}");
        // An edge dummy (floor and side wall) at rest: still the hydrostatic rho g dz.
        let edge = DVec3::new(-0.001, 0.0, -0.001);
        let dp = m.increment_at(ri, g * dt, edge, DVec3::ZERO);
        assert!((dp - 19.62).abs() < 1e-9, "{dp}");
    }
}
