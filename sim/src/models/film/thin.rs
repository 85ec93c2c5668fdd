//! The effective thin film (`film.model = "thin"`).
//!
//! The paper's film is one or two particles thick, 1-2 mm of water, where a real bubble's
//! film is 1-10 um: its inertia is a hundred times too large and its hole opens at
//! Taylor-Culick's speed for millimetres, ~0.3 m/s. The thin-film model keeps the particles
//! at the simulation's resolution but gives them the film's inertia and tension:
//! - each film particle stands for the area `a_p = l0^2 / layers` of a film `h_film`
//!   thick: mass `rho h_film a_p` (a pressure load `dP` on the film accelerates it by
//!   `dP / (rho h_film)`);
//! - every bond pulls with one constant force, calibrated by the virial theorem
//!   ([`thin_film_bond_force`]) so that the film's tension is `2 sigma`, whatever its
//!   stretch (the tension of a liquid film is its two surfaces', not an elastic one); the
//!   pull acts in the film's tangent plane (the bubble's sphere, or a flat film's plane),
//!   so that bonds across the film's layers do not squeeze them; a rim that sweeps up film
//!   of mass `rho h` per area under tension `2 sigma` moves at `sqrt(2 sigma / (rho h))`,
//!   Taylor-Culick's speed;
//! - the rim gathers the film it sweeps: film pairs collide perfectly inelastically, and
//!   closer (a quarter of the collision distance) than water, so that the rim stays narrow;
//! - the film is a membrane between the air and the atmosphere ([`Coupling::Membrane`]):
//!   the water's pressure gradient (scaled for water's mass) does not act on it; the air's
//!   mean gauge pressure ([`quasi_static_air_pressure`]) and eq. (6)'s `P_in` push it
//!   outwards; against water its particles bounce alone;
//! - the paper's two rules become one of contact: a film particle that touches (closer than
//!   `l0`) a water or wall particle it is not bonded to has landed and merges. Rule 1 (no
//!   air within 3 l0) would take the lattice's outer film layer at the first step, and
//!   rule 2's mean height (film included) lies above the dome's foot;
//! - water does not become film (the paper's recruitment of free-surface water is off: a
//!   water particle is `l0^3` of bulk water, not a membrane);
//! - a film particle whose bonds have all broken, or a piece of fewer than 20 particles
//!   torn free of the water, is spray and leaves the film;
//! - a film particle that leaves the film is removed, its momentum at the film's mass
//!   passed to the nearest water particle (or gone with it as spray): it stood for 10 um of
//!   film, not for `l0^3` of water, and the scene's water particles, which never were
//!   film, are all kept ([`absorb_gathered`]).
//!
//! The stretch rule still tears the film (`break_strain`). Measured on a flat film 100 mm
//! wide with a 5 mm hole (`sim::retraction`), the speed at which the intact film is swept
//! into the rim, fitted from 25 to 45 mm: 0.985 of Taylor-Culick's at h_film = 10 um
//! (0.991 at dt 5e-5 s), 0.989 at 5 um, 0.991 at 20 um, with the film's viscosity water's.
//! The rim is a band of gathered particles some 4 l0 wide, where a real rim is a thread of
//! liquid; its inner edge trails (0.91-0.95 of Taylor-Culick) because the band widens as it
//! gathers.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::paper::{default_bond_radius, default_break_strain};
use super::{check_common, Coupling, FilmModel, FilmRules, FilmScene, Mechanics, Springs};
use crate::numerics::grid::Neighbours;
use crate::particles::Kind;
use crate::state::State;

/// Parameters of the thin film.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThinFilm {
    /// The thickness `h_film` (m) of the real film that the film particles stand for.
    /// Required. Real films on water: about 1e-6 to 2e-5 m.
    pub thickness: f64,
    /// A bond breaks when stretched past `(1 + break_strain)` times its rest length
    /// (dimensionless). Default 0.15.
    #[serde(default = "default_break_strain")]
    pub break_strain: f64,
    /// Film particles bond to film and water particles within this fraction of `re`
    /// (dimensionless). Default 0.75 (the paper).
    #[serde(default = "default_bond_radius")]
    pub bond_radius: f64,
    /// Kinematic viscosity of the film particles (m^2/s). Default: the water's,
    /// `physics.viscosity`. A real film is water (1.0e-6); at the paper's 0.0015 the
    /// explicit viscosity spreads the rim's momentum into the film ahead: on a flat film
    /// the film ahead of the rim is dragged into motion (swept radius 1.13, the rim's inner
    /// edge 0.82 of Taylor-Culick's speed, against 0.985 and 0.93 at water's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
}

impl ThinFilm {
    /// A film `thickness` (m) thick with every other key at its default.
    pub fn with_thickness(thickness: f64) -> Self {
        Self { thickness, break_strain: default_break_strain(), bond_radius: default_bond_radius(), viscosity: None }
    }

    /// Range checks at spacing `l0` (m): `Err((key, message))`.
    pub fn check(&self, l0: f64) -> Result<(), (&'static str, String)> {
        check_common(self.break_strain, self.bond_radius, self.viscosity)?;
        if !(self.thickness > 0.0 && self.thickness < l0) {
            return Err(("thickness", format!("must lie in (0, numerics.l0 = {l0}) (m): the real film is thinner than a particle, got {}", self.thickness)));
        }
        Ok(())
    }
}

/// In the thin film, film pairs collide at this fraction of the collision distance: the rim
/// that gathers the film packs it closer than water, so that the rim stays narrow (a real
/// rim is a thread of liquid far thinner than a particle).
const FILM_GATHER: f64 = 0.25;

/// The thin-film model.
#[derive(Debug, Clone)]
pub struct Thin {
    params: ThinFilm,
    mechanics: Mechanics,
    scene: FilmScene,
}

impl Thin {
    pub fn new(params: &ThinFilm, scene: &FilmScene) -> Self {
        let l0 = scene.l0;
        let mechanics = Mechanics {
            springs: Springs::Tension { force: thin_film_bond_force(scene.sigma, l0, scene.bond_distance, scene.layers) },
            normal: scene.normal,
            film_mass: scene.density * params.thickness * l0 * l0 / scene.layers as f64,
            water_mass: scene.density * l0.powi(3),
            areal_density: scene.density * params.thickness,
        };
        Self { params: params.clone(), mechanics, scene: *scene }
    }
}

impl FilmModel for Thin {
    fn name(&self) -> &'static str {
        "thin"
    }

    fn summary(&self) -> &'static str {
        "thin film (tension 2 sigma, film inertia; sim::film::thin), internal pressure (eq. 6) + quasi-static air pressure, film rules"
    }

    fn mechanics(&self) -> &Mechanics {
        &self.mechanics
    }

    fn scene(&self) -> &FilmScene {
        &self.scene
    }

    fn coupling(&self) -> Coupling {
        Coupling::Membrane { gather: FILM_GATHER }
    }

    fn break_strain(&self) -> f64 {
        self.params.break_strain
    }

    fn rules(&self, l0: f64, re: f64, beta_n0: f64) -> FilmRules {
        FilmRules {
            // Rule 1 is off (`air_rule`): no distance to the air is asked.
            air_distance: 0.0,
            bond_distance: self.params.bond_radius * re,
            beta_n0,
            bondless_to_water: true,
            recruit: false,
            air_rule: false,
            contact: l0,
        }
    }

    /// Torn-free fragments leave as spray; whatever left the film keeps its momentum (its
    /// velocity scales by the film's mass over the water's) and is removed
    /// ([`absorb_gathered`]).
    fn after_rules(&self, state: &mut State, nb: &Neighbours, was_film: &[bool], reverted: usize) -> Option<Neighbours> {
        let fragments = state.bonds.detach_fragments(&mut state.particles.kind);
        state.counters.film_to_water += fragments as u64;
        if reverted + fragments == 0 {
            return None;
        }
        let ratio = self.mechanics.film_mass / self.mechanics.water_mass;
        let p = &mut state.particles;
        p.velocity.par_iter_mut().zip(&p.kind).zip(was_film).for_each(|((u, k), &was)| {
            if was && *k != Kind::Film {
                *u *= ratio;
            }
        });
        (absorb_gathered(state, nb, was_film) > 0).then(|| state.neighbours())
    }

    fn extra_air_load(&self, a_bonds: &[DVec3], normals: &[Option<DVec3>]) -> f64 {
        quasi_static_air_pressure(a_bonds, normals, self.mechanics.areal_density)
    }
}

/// The thin film's particles stand for a film `h_film` thick: 1/200 of a particle's
/// volume at 10 um, and none of the scene's water (the film sat above the still water).
/// A particle that leaves the film by the rules (or as spray, bonds all broken) is
/// therefore not turned into a water particle of volume `l0^3`, which would rain a phantom
/// dome of water onto the surface, nor left in a rim knot a fraction of `l0` from others,
/// which would blow the water's PPE apart. It is removed: its momentum at the film's mass
/// passes to the nearest water particle within `re` (`film_absorbed`), or, with no water
/// that near, leaves with it as unresolved spray (`film_spray`). The water particles are
/// all kept. Returns how many were removed.
pub fn absorb_gathered(state: &mut State, nb: &Neighbours, was_film: &[bool]) -> usize {
    let p = &state.particles;
    let mut remove = vec![false; p.len()];
    let mut gifts = Vec::new();
    let mut spray = 0u64;
    for i in 0..p.len() {
        if !(was_film[i] && p.kind[i] != Kind::Film) {
            continue;
        }
        remove[i] = true;
        let (idx, dist) = nb.of(i);
        let nearest = idx.iter().zip(dist).filter(|(&j, _)| matches!(p.kind[j as usize], Kind::Water | Kind::Surface) && !was_film[j as usize]).min_by(|a, b| a.1.total_cmp(b.1));
        match nearest {
            Some((&j, _)) => gifts.push((j as usize, p.velocity[i])),
            None => spray += 1,
        }
    }
    if !remove.iter().any(|&r| r) {
        return 0;
    }
    let absorbed = gifts.len() as u64;
    for (j, u) in gifts {
        // u is already the film velocity times m_film / m_water.
        state.particles.velocity[j] += u;
    }
    let n = remove.iter().filter(|&&r| r).count();
    state.remove_particles(&remove);
    state.counters.film_absorbed += absorbed;
    state.counters.film_spray += spray;
    n
}

/// The constant bond force (N) that gives a flat film of `layers` cubic-lattice layers at
/// spacing `l0` (m), bonded within `bond_distance` (m), the tension `2 sigma` (N/m) of a
/// liquid film's two surfaces.
///
/// By the virial theorem the in-plane stress of a bonded network is
/// `S = (1/A) sum_bonds f_b |r_b| e_b (x) e_b`, so its tension (half the in-plane trace) is
/// `T = (1/(2A)) sum_bonds f_b |r_b| (1 - (e_b . n)^2)`. Each bond has two ends, and each
/// particle stands for the area `a_p = l0^2 / layers`, so with one force `f` for all bonds,
/// `T = f S / (4 a_p)`, `S` the mean over the film's particles of
/// `sum_j |r_ij| (1 - (e_ij . n)^2)` over their bonds. Setting `T = 2 sigma` gives
/// `f = 8 sigma a_p / S`. `S` is summed here over the lattice: a particle in layer `k`
/// bonds to the sites within `bond_distance` that lie in the film's layers.
///
/// A rim of a film under tension `T` and mass `rho h` per area that sweeps up the film as
/// it goes moves at `V = sqrt(T / (rho h))` (Taylor 1959, Proc. R. Soc. A 253:313; Culick
/// 1960, J. Appl. Phys. 31:1128): with `T = 2 sigma`, Taylor-Culick's speed.
pub fn thin_film_bond_force(sigma: f64, l0: f64, bond_distance: f64, layers: u32) -> f64 {
    let layers = layers.max(1) as i64;
    let m = (bond_distance / l0).ceil() as i64;
    let mut sum = 0.0;
    for k in 0..layers {
        for c in -m..=m {
            if !(0..layers).contains(&(k + c)) {
                continue;
            }
            for b in -m..=m {
                for a in -m..=m {
                    let r2 = (a * a + b * b + c * c) as f64;
                    let r = r2.sqrt() * l0;
                    if r2 > 0.0 && r < bond_distance {
                        sum += r * (a * a + b * b) as f64 / r2;
                    }
                }
            }
        }
    }
    let s = sum / layers as f64;
    let area = l0 * l0 / layers as f64;
    8.0 * sigma * area / s
}

/// The thin film's air pressure (Pa): the uniform pressure that holds the film's mean pull
/// normal to itself, `rho h_film` times the mean over the film particles with air of
/// `-a_i . n_i` (`a_i` the bonds' acceleration, `n_i` the air normal), at least 0. The air's
/// acoustic time `R / c` (0.03 ms for the paper's bubble) is shorter than a step, so the
/// bubble's air is at one pressure that keeps its volume: this pressure is that constraint's
/// multiplier (for a sphere it is Laplace's `4 sigma / R`). The weakly compressible air
/// solve cannot give it: its pressure at dt = 1e-4 s swings by kilopascals from step to
/// step (an unresolved acoustic mode), a hundred times the Laplace pressure and enough to
/// blow a 10 um film away in one step. The pressure holds whatever film is left, also
/// once a hole has opened: in the video the film retreats over a dome that keeps its shape
/// (its air vents through the hole slower than the rim runs), and the remaining film,
/// without it, would fall onto the cavity in ~2 ms.
pub fn quasi_static_air_pressure(a_bonds: &[DVec3], normals: &[Option<DVec3>], areal_density: f64) -> f64 {
    let (s, n) = a_bonds.iter().zip(normals).filter_map(|(a, n)| n.map(|n| -a.dot(n))).fold((0.0, 0usize), |(s, k), v| (s + v, k + 1));
    if n == 0 { 0.0 } else { (s / n as f64).max(0.0) * areal_density }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One layer, nearest-neighbour bonds only: a line crosses one bond per spacing, so
    /// the tension is `f / l0`, which must be `2 sigma`.
    #[test]
    fn thin_film_force_nearest_neighbours() {
        let (sigma, l0) = (0.0727, 1e-3);
        let f = thin_film_bond_force(sigma, l0, 1.1 * l0, 1);
        assert!((f / l0 - 2.0 * sigma).abs() < 1e-12, "{}", f / l0);
    }

    /// Two layers bonded within 0.75 re: the force across the plane x = 0 summed over the
    /// bonds that cross it, per unit length of the line, is the film's tension 2 sigma.
    #[test]
    fn thin_film_tension_across_a_line() {
        let (sigma, l0) = (0.0727, 1e-3);
        let d = 0.75 * 3.1 * l0;
        let f = thin_film_bond_force(sigma, l0, d, 2);
        let (n, m) = (40i64, 3i64);
        let mut fx = 0.0;
        // Particles at x = (i + 1/2) l0; a bond from i < 0 to j >= 0 crosses x = 0.
        for (i, k) in (-m..0).flat_map(|i| (0..2).map(move |k| (i, k))) {
            for (a, b, c) in (0..=m).flat_map(|a| (-m..=m).flat_map(move |b| (-1..=1).map(move |c| (a, b, c)))) {
                let (j, kk) = (i + a, k + c);
                if j < 0 || !(0..2).contains(&kk) {
                    continue;
                }
                let v = DVec3::new(a as f64, b as f64, c as f64) * l0;
                if v.length() < d {
                    // The in-plane part of the pull.
                    fx += f * v.x / v.length();
                }
            }
        }
        // The rows above sum over one row of the line (length l0): over n rows, n l0.
        let t = fx * n as f64 / (n as f64 * l0);
        assert!((t / (2.0 * sigma) - 1.0).abs() < 1e-9, "{t}");
    }
}
