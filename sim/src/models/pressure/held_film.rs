//! The water's boundary where a film held at its equilibrium meets it: the rim film's
//! intact cap on a floating bubble ([`crate::models::film::rim`], `film.foot = "held"`).
//!
//! A floating cap is in equilibrium (Toba 1959, J. Oceanogr. Soc. Japan 15:121; the shape of
//! [`crate::scenes::young_laplace`]): its air is at the cap's Laplace pressure
//! `P_b = 4 sigma / Rc`, and at the foot, where film, cavity and meniscus meet, the film's
//! tension `2 sigma` holds up the two water surfaces that end there, each tangent to it.
//! The water is at rest, so its pressure is the hydrostatic `rho g (h - z)` (gauge, `h`
//! the still level far away) everywhere, its surfaces included. The rim model holds the
//! intact film at rest until the rim reaches it; two things in the water's PPE (eq. 9) do
//! not hold the water beside it, and this module puts the equilibrium there instead:
//!
//! - **The foot.** The water's edge at the foot is a wedge a few particles wide, whose
//!   top the curvature fit ([`crate::models::surface_tension::pressure_jump`]) reads as a
//!   sharp convex edge (+12 to +29 Pa of `sigma kappa` at l0 = 1 and 0.5 mm) where the
//!   film's pull, not resolved, balances it; and the film's particles, a membrane, are at
//!   the atmosphere's pressure to the water beside them, where the equilibrium has
//!   `rho g (h - z) < 0` above the level. So surface water within `reach` of intact film
//!   (a film particle with bonds left) and the intact film itself take `rho g (h - z)`.
//! - **The sealed bubble's air.** The air's compressible PPE (eq. 10) is set by its number
//!   density at `c` = 340 m/s: a deficit of 1e-4 n0 is -14 Pa, so the air's pressure at the
//!   cavity reads its own lattice's noise (about -19 Pa on the floating cap at l0 = 1 mm)
//!   rather than `P_b` = +21.5 Pa. At the step's scale the air of a closed bubble is at one
//!   pressure (sound crosses it in 30 us, a third of a step), and with the film held, at
//!   its equilibrium volume: until the hole opens, the water facing the air takes `P_b`.
//!   Once it opens, the air's solve gives the pressure as before.
//!
//! On bubble_video's floating cap at l0 = 1 mm with the hole never opened, the surface
//! water within 1 mm of the foot's radius (12.4 mm) sinks at 11 mm/s after 4 ms with this
//! boundary, at 56 mm/s without (`tests/dome.rs`): without it the cavity starts to collapse
//! at t = 0, as if the film were gone.

use rayon::prelude::*;

use crate::numerics::grid::Neighbours;
use crate::particles::Kind;
use crate::state::State;

/// The held film's boundary for one scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldFilm {
    /// The still level `h` far from the bubble (m).
    pub level: f64,
    /// `rho g` (Pa/m): the water's density times gravity's magnitude.
    pub rho_g: f64,
    /// Surface water within this distance (m) of intact film takes the equilibrium's
    /// pressure: the influence radius `re`, the reach of the curvature fit.
    pub reach: f64,
    /// The sealed bubble's air pressure, gauge (Pa): the cap's Laplace pressure.
    pub bubble_pressure: f64,
}

impl HeldFilm {
    /// Whether the bubble is still closed: no hole has opened in its film.
    pub fn sealed(&self, state: &State) -> bool {
        state.counters.holes_nucleated == 0
    }

    /// The equilibrium's pressure at height `z` (m): `rho g (h - z)` (Pa, gauge).
    pub fn hydrostatic(&self, z: f64) -> f64 {
        self.rho_g * (self.level - z)
    }

    /// Sets the Dirichlet pressures (Pa) of the water's PPE at the foot: intact film and
    /// the surface water within `reach` of it take [`Self::hydrostatic`].
    pub fn hold_foot(&self, state: &State, nb: &Neighbours, dirichlet: &mut [f64]) {
        let p = &state.particles;
        let intact = |j: usize| p.kind[j] == Kind::Film && !state.bonds.of[j].is_empty();
        dirichlet.par_iter_mut().enumerate().for_each(|(i, d)| {
            let held = match p.kind[i] {
                Kind::Film => intact(i),
                Kind::Surface => {
                    let (idx, dist) = nb.of(i);
                    idx.iter().zip(dist).any(|(&j, &r)| r < self.reach && intact(j as usize))
                }
                _ => false,
            };
            if held {
                *d = self.hydrostatic(p.position[i].z);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::particles::Particles;

    /// A row of surface water under a film particle with a bond, one under a film particle
    /// without (a rim's), and water out of reach: only what lies within `reach` of intact
    /// film, and that film, take `rho g (h - z)`; the rest keeps its value.
    #[test]
    fn only_the_intact_films_foot_is_held() {
        let (l0, level, rho_g) = (1e-3, 0.02, 9810.0);
        let mut p = Particles::default();
        p.push(DVec3::new(0.0, 0.0, 0.021), Kind::Film); // 0: intact (bonded to 1)
        p.push(DVec3::new(0.0, 0.0, 0.022), Kind::Film); // 1: intact
        p.push(DVec3::new(0.0, 0.0, 0.0205 - l0), Kind::Surface); // 2: beside intact film
        p.push(DVec3::new(0.0, 0.0, 0.0205 - 2.0 * l0), Kind::Water); // 3: interior water
        p.push(DVec3::new(0.02, 0.0, 0.021), Kind::Film); // 4: a rim's, no bonds
        p.push(DVec3::new(0.02, 0.0, 0.0205 - l0), Kind::Surface); // 5: beside the rim alone
        p.push(DVec3::new(0.01, 0.0, 0.02), Kind::Surface); // 6: far from any film
        let mut state = State::new(p, 3.1 * l0, 0.5 * l0, 1e-4);
        state.bonds.link(0, 1, l0);
        let nb = state.neighbours();
        let held = HeldFilm { level, rho_g, reach: 3.1 * l0, bubble_pressure: 21.5 };
        let mut d = vec![7.0; 7];
        held.hold_foot(&state, &nb, &mut d);
        let z = |i: usize| state.particles.position[i].z;
        for i in [0, 1, 2] {
            assert!((d[i] - rho_g * (level - z(i))).abs() < 1e-9, "particle {i}: {} Pa", d[i]);
        }
        for i in [3, 4, 5, 6] {
            assert_eq!(d[i], 7.0, "particle {i} is not at an intact film's foot");
        }
        assert!(d[0] < 0.0, "film above the level is at suction: {} Pa", d[0]);
        assert!(held.sealed(&state));
        state.counters.holes_nucleated = 1;
        assert!(!held.sealed(&state));
    }
}
