//! The film: classification and conversion, springs (eq. 4-5) and the internal pressure on
//! it (eq. 6).
//!
//! **Classification (paper section 3).** A free-surface water particle (`n < beta n0`,
//! counting no air) with an air particle within `air_distance` and at or above the mean
//! height of the free-surface particles (film included) is film: it lies between the
//! atmosphere and the bubble's air. A film particle returns to water by the paper's two
//! rules: no air particle within `air_distance` (rule 1), or below that mean height (rule 2).
//! The return is final: a particle that was film does not become film again. Otherwise
//! particles at the edge of the rules flip back and forth, and each return to film bonds
//! them anew at their current distances, healing every tear the film makes.
//!
//! **Springs.** When a particle becomes film it bonds to every film or water particle within
//! `bond_radius * re`, at the distance they then have as rest length `L`. Eq. (4) as printed,
//! `d2r_i/dt2 = -(2 R sigma / n0) sum_j w_ij l_ij (r_i - r_j)/|r_j - r_i|`, is not an
//! acceleration in SI units (2 R sigma / n0 is a force, l_ij a length). We read `l_ij` as
//! the bond's strain `(|r_ij| - L)/L` and divide by the particle's mass `m = rho l0^3`:
//! `2 R sigma / n0` is then the spring force at unit strain, and a bond of the paper's scene
//! (R = 10 mm) stretched by 10% pulls with 1.2e-5 N, about the weight of its particle.
//! Both ends of a bond feel its force (momentum is conserved).
//!
//! **Breaking.** A bond breaks past `(1 + break_strain) L`. The paper gives no value; we
//! chose it by measurement on `bubble_coarse`: with no bond breaking, the strain of the
//! most stretched bond, near the dome's top, grows as the dome sags onto the compressed air
//! and reaches 0.14 by 32 ms; with 0.5 (one and a half rest lengths) no bond ever breaks and
//! the film never tears, so the paper's sequence (thinning at the top, a hole, rupture)
//! cannot happen. The default 0.15 lets the most stretched bonds yield and the hole open
//! at the top, where the paper sees it. It is a free parameter of the model
//! (`film.break_strain`).
//!
//! **Internal pressure (eq. 6).** `P_in = 1/2 rho_g |u_g|^2` from the mean velocity `u_g` of
//! the air particles, applied uniformly to the film's inside: a film particle with air
//! within `re` is pushed away from those air particles by `P_in l0^2 / m = P_in / (rho l0)`.

//!
//! **The effective thin film** (`film.thickness = h_film`). The paper's film is one or two
//! particles thick, 1-2 mm of water, where a real bubble's film is 1-10 um: its inertia is
//! a hundred times too large and its hole opens at Taylor-Culick's speed for millimetres,
//! ~0.3 m/s. The thin-film model keeps the particles at the simulation's resolution but
//! gives them the film's inertia and tension:
//! - each film particle stands for the area `a_p = l0^2 / layers` of a film `h_film`
//!   thick: mass `rho h_film a_p` (a pressure load `dP` on the film accelerates it by
//!   `dP / (rho h_film)`);
//! - every bond pulls with one constant force, calibrated by the virial theorem
//!   ([`thin_film_bond_force`]) so that the film's tension is `2 sigma`, whatever its
//!   stretch (the tension of a liquid film is its two surfaces', not an elastic one); the
//!   pull acts in the film's tangent plane (the bubble's sphere, or a flat film's plane),
//!   so that bonds across the film's layers do not squeeze them; a rim that sweeps up film
//!   of mass `rho h` per area under tension `2 sigma` moves at `sqrt(2 sigma / (rho h))`, Taylor-Culick's speed;
//! - the rim gathers the film it sweeps: film pairs collide perfectly inelastically, and
//!   closer (a quarter of the collision distance) than water, so that the rim stays narrow;
//! - the film is a membrane between the air and the atmosphere: the water's pressure
//!   gradient (scaled for water's mass) does not act on it; the air's mean gauge pressure
//!   and eq. (6)'s `P_in` push it outwards; against water its particles bounce alone;
//! - the paper's two rules become one of contact: a film particle that touches (closer than
//!   `l0`) a water or wall particle it is not bonded to has landed and merges. Rule 1 (no
//!   air within 3 l0) would take the lattice's outer film layer at the first step, and
//!   rule 2's mean height (film included) lies above the dome's foot;
//! - water does not become film (the paper's recruitment of free-surface water is off: a
//!   water particle is `l0^3` of bulk water, not a membrane);
//! - a film particle whose bonds have all broken, or a piece of fewer than 20 particles
//!   torn free of the water, is spray and leaves the film (thin film only);
//! - a film particle that leaves the film by the paper's rules is removed, its momentum at
//!   the film's mass passed to the nearest water particle (or gone with it as spray): it
//!   stood for 10 um of film, not for `l0^3` of water, and the scene's water particles,
//!   which never were film, are all kept (`Simulation::absorb_gathered`).
//!
//! The stretch rule still tears the film (`break_strain`). Measured on a flat film 100 mm
//! wide with a 5 mm hole (`sim::retraction`), the speed at which the intact film is swept
//! into the rim, fitted from 25 to 45 mm: 0.985 of Taylor-Culick's at h_film = 10 um
//! (0.991 at dt 5e-5 s), 0.989 at 5 um, 0.991 at 20 um, with the film's viscosity water's
//! (0.93 fitted from 9 to 20 mm: the rim gathers its first mass). The rim is a band of
//! gathered particles some 4 l0 wide, where a real rim is a thread of liquid; its inner
//! edge trails (0.91-0.95 of Taylor-Culick) because the band widens as it gathers. The
//! paper's springs on the same film pull only when stretched:
//! unstretched, the hole stays; 10% prestretched, it grows to 12.5 mm and stops.

use glam::DVec3;
use rayon::prelude::*;

use crate::grid::Neighbours;
use crate::particles::{Kind, Particles};

/// Bonds of each particle: `(partner, rest length in m)`, stored at both ends; and which
/// particles have been film and returned to water (they do not become film again).
#[derive(Debug, Clone, Default)]
pub struct Bonds {
    pub of: Vec<Vec<(u32, f64)>>,
    pub retired: Vec<bool>,
}

impl Bonds {
    pub fn new(n: usize) -> Self {
        Self { of: vec![Vec::new(); n], retired: vec![false; n] }
    }

    /// Keeps the first `n` particles' entries (after air at the end was deleted).
    pub fn truncate(&mut self, n: usize) {
        self.of.truncate(n);
        self.retired.truncate(n);
    }

    /// The thin film's spray: film particles whose bonds, followed from particle to
    /// particle, reach no water particle have torn free of the bubble; a torn-free piece of
    /// fewer than `SPRAY_PARTICLES` particles is a drop of 10 um film far below the
    /// resolution, and leaves the film (kind set to free-surface water, bonds dropped,
    /// retired) for the caller to remove. A larger piece is still film and retracts.
    /// Returns how many left.
    #[allow(clippy::needless_range_loop)] // union-find over several arrays by index
    pub fn detach_fragments(&mut self, kind: &mut [Kind]) -> usize {
        let n = self.of.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(parent: &mut [u32], mut i: u32) -> u32 {
            while parent[i as usize] != i {
                parent[i as usize] = parent[parent[i as usize] as usize];
                i = parent[i as usize];
            }
            i
        }
        for i in 0..n {
            for &(j, _) in &self.of[i] {
                let (a, b) = (find(&mut parent, i as u32), find(&mut parent, j));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
            }
        }
        let mut anchored = vec![false; n];
        for i in 0..n {
            if kind[i] != Kind::Film && !self.of[i].is_empty() {
                let r = find(&mut parent, i as u32) as usize;
                anchored[r] = true;
            }
        }
        let mut size = vec![0u32; n];
        for i in 0..n {
            if kind[i] == Kind::Film {
                let r = find(&mut parent, i as u32) as usize;
                size[r] += 1;
            }
        }
        let mut count = 0;
        for i in 0..n {
            let r = find(&mut parent, i as u32) as usize;
            if kind[i] == Kind::Film && !anchored[r] && size[r] < SPRAY_PARTICLES {
                kind[i] = Kind::Surface;
                self.unlink_all(i);
                self.retired[i] = true;
                count += 1;
            }
        }
        count
    }

    pub fn count(&self) -> usize {
        self.of.iter().map(Vec::len).sum::<usize>() / 2
    }

    fn link(&mut self, i: usize, j: usize, rest: f64) {
        if !self.of[i].iter().any(|&(k, _)| k as usize == j) {
            self.of[i].push((j as u32, rest));
            self.of[j].push((i as u32, rest));
        }
    }

    fn unlink_all(&mut self, i: usize) {
        for (j, _) in std::mem::take(&mut self.of[i]) {
            self.of[j as usize].retain(|&(k, _)| k as usize != i);
        }
    }

    /// Removes every bond longer than `(1 + break_strain)` times its rest length; returns
    /// how many broke.
    pub fn break_stretched(&mut self, r: &[DVec3], break_strain: f64) -> usize {
        let broken: Vec<(usize, usize)> = (0..self.of.len())
            .into_par_iter()
            .flat_map_iter(|i| {
                self.of[i]
                    .iter()
                    .filter(move |&&(j, rest)| (j as usize) > i && r[i].distance(r[j as usize]) > (1.0 + break_strain) * rest)
                    .map(move |&(j, _)| (i, j as usize))
                    .collect::<Vec<_>>()
            })
            .collect();
        for &(i, j) in &broken {
            self.of[i].retain(|&(k, _)| k as usize != j);
            self.of[j].retain(|&(k, _)| k as usize != i);
        }
        broken.len()
    }
}

/// A piece of thin film torn free of the water with fewer particles than this is spray
/// (see [`Bonds::detach_fragments`]): a few bond lengths across.
pub const SPRAY_PARTICLES: u32 = 20;

/// Lengths of the film rules (m) and the free-surface threshold.
pub struct FilmRules {
    pub air_distance: f64,
    pub bond_distance: f64,
    pub beta_n0: f64,
    /// The thin film's third rule: a film particle whose bonds have all broken is a drop
    /// of spray, no longer film, and returns to water (its momentum kept). Without it such
    /// a particle, 1/200 of a water particle's mass, is blown away by the air's pressure.
    pub bondless_to_water: bool,
    /// Whether free-surface water may become film (the paper's model). The thin film does
    /// not recruit: a water particle stands for `l0^3` of bulk water, not for a 10 um
    /// membrane, and the film's foot on the water is a meniscus, not new film.
    pub recruit: bool,
    /// Rule 1 (no air within `air_distance`: water). Off for the thin film: its particles
    /// are markers of a membrane, and the lattice's outer film layer lies more than 3 l0
    /// from the air from the first step on; the film leaves by rule 2 (its rim reaching
    /// the water), as spray, or by its rim's absorption.
    pub air_rule: bool,
    /// With rule 1 off (the thin film), rule 2 becomes contact: a film particle closer than
    /// this (m) to a water or wall particle it is not bonded to has come down onto the
    /// water (or a wall) and merges. The film's foot is bonded to the water it stands on
    /// from the start, so only film that lands counts.
    pub contact: f64,
}

/// Mean height (m) of the free-surface and film particles, or `None` if there are none.
pub fn mean_surface_height(p: &Particles) -> Option<f64> {
    let (s, n) = p
        .position
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| matches!(k, Kind::Surface | Kind::Film))
        .fold((0.0, 0usize), |(s, n), (r, _)| (s + r.z, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Applies the classification rules at the current positions: returns how many particles
/// became film and how many returned to water.
pub fn classify(p: &mut Particles, bonds: &mut Bonds, nb: &Neighbours, n_water: &[f64], rules: &FilmRules) -> (usize, usize) {
    let Some(h_mean) = mean_surface_height(p) else { return (0, 0) };
    let (kind, pos) = (&p.kind, &p.position);
    let bonds_ref = &*bonds;
    let new_kind: Vec<Kind> = (0..p.len())
        .into_par_iter()
        .map(|i| {
            let k = kind[i];
            if !matches!(k, Kind::Water | Kind::Surface | Kind::Film) {
                return k;
            }
            let (idx, dist) = nb.of(i);
            let air_near = idx.iter().zip(dist).any(|(&j, &d)| kind[j as usize] == Kind::Air && d < rules.air_distance);
            let film_ok = if rules.air_rule {
                air_near && pos[i].z >= h_mean
            } else {
                // The thin film: no contact with water or wall it is not bonded to.
                !idx.iter().zip(dist).any(|(&j, &d)| {
                    d < rules.contact
                        && matches!(kind[j as usize], Kind::Water | Kind::Surface | Kind::Wall)
                        && !bonds_ref.of[i].iter().any(|&(b, _)| b == j)
                })
            };
            let free = n_water[i] < rules.beta_n0;
            match (k, film_ok) {
                (Kind::Film, true) if !(rules.bondless_to_water && bonds_ref.of[i].is_empty()) => Kind::Film,
                (Kind::Film, false) => {
                    if free {
                        Kind::Surface
                    } else {
                        Kind::Water
                    }
                }
                (_, true) if free && rules.recruit && !bonds_ref.retired[i] => Kind::Film,
                _ => k,
            }
        })
        .collect();
    let (mut became, mut reverted) = (0, 0);
    for (i, &new) in new_kind.iter().enumerate() {
        let old = p.kind[i];
        if old == Kind::Film && new != Kind::Film {
            bonds.unlink_all(i);
            bonds.retired[i] = true;
            p.kind[i] = new;
            reverted += 1;
        } else if old != Kind::Film && new == Kind::Film {
            p.kind[i] = Kind::Film;
            let (idx, dist) = nb.of(i);
            for (&j, &d) in idx.iter().zip(dist) {
                if d < rules.bond_distance && p.kind[j as usize].is_water() {
                    bonds.link(i, j as usize, d);
                }
            }
            became += 1;
        }
    }
    (became, reverted)
}

/// How the film's bonds pull: the paper's springs, or the effective thin film's tension.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Springs {
    /// Eq. (4) as read in the module doc: a bond at strain `s` pulls with
    /// `s * force_at_unit_strain` (N), `force_at_unit_strain = 2 R sigma / n0`.
    Paper { force_at_unit_strain: f64 },
    /// The thin film: every bond pulls with the same `force` (N), from
    /// [`thin_film_bond_force`], whatever its stretch.
    Tension { force: f64 },
}

/// The film's normal, which the thin film's pull is kept perpendicular to: the scene's
/// film surface (a plane, or the bubble's sphere), so that it is smooth and the same for
/// both ends of a bond to within the bond's length over the radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FilmNormal {
    /// A flat film: this unit normal everywhere.
    Plane(DVec3),
    /// A bubble's film: radial from this centre (m).
    Radial(DVec3),
    /// No tangent plane (the paper's springs pull along the bond).
    None,
}

impl FilmNormal {
    /// The unit normal at `r` (m), if any.
    pub fn at(self, r: DVec3) -> Option<DVec3> {
        match self {
            FilmNormal::Plane(n) => Some(n),
            FilmNormal::Radial(c) => {
                let n = (r - c).normalize_or_zero();
                (n != DVec3::ZERO).then_some(n)
            }
            FilmNormal::None => None,
        }
    }
}

/// The film's mechanics: its bonds and the inertia of its particles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmModel {
    pub springs: Springs,
    /// The tangent plane of the thin film's pull.
    pub normal: FilmNormal,
    /// Mass of a film particle (kg): `rho l0^3` in the paper's model, `rho h_film l0^2 /
    /// layers` in the thin film's.
    pub film_mass: f64,
    /// Mass of a water particle (kg), `rho l0^3`.
    pub water_mass: f64,
    /// Mass per unit area of the film (kg/m^2), which a pressure load on the film
    /// accelerates: `rho l0` in the paper's model (eq. 6 on a particle's face), `rho h_film`
    /// in the thin film's.
    pub areal_density: f64,
    /// Whether this is the thin film (film particles then skip the water's pressure
    /// gradient and take the air's pressure as a load on a membrane).
    pub thin: bool,
}

impl FilmModel {
    /// The model of `film` in a scene of water density `rho` (kg/m^3), spacing `l0` (m),
    /// surface tension `sigma` (N/m), film radius `radius` (m, R of eq. 4), lattice
    /// constant `n0`, `layers` film layers and bond distance `bond_distance` (m); the thin
    /// film pulls in the tangent plane of `normal`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(film: &crate::params::Film, rho: f64, l0: f64, sigma: f64, radius: f64, n0: f64, layers: u32, bond_distance: f64, normal: FilmNormal) -> Self {
        let water_mass = rho * l0.powi(3);
        match film.thickness {
            None => Self {
                springs: Springs::Paper { force_at_unit_strain: 2.0 * radius * sigma / n0 },
                normal: FilmNormal::None,
                film_mass: water_mass,
                water_mass,
                areal_density: rho * l0,
                thin: false,
            },
            Some(h) => Self {
                springs: Springs::Tension { force: thin_film_bond_force(sigma, l0, bond_distance, layers) },
                normal,
                film_mass: rho * h * l0 * l0 / layers as f64,
                water_mass,
                areal_density: rho * h,
                thin: true,
            },
        }
    }

    /// Mass (kg) of a particle of kind `k`.
    pub fn mass(&self, k: Kind) -> f64 {
        if k == Kind::Film { self.film_mass } else { self.water_mass }
    }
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

/// Spring accelerations (m/s^2) of eq. (4): `a_i = -(1/m_i) sum_j f_ij (r_i - r_j)/|r_ij|`,
/// `f_ij` the bond force of `model.springs` (strain times `2 R sigma / n0` in the paper's
/// model, see the module doc) and `m_i` the particle's mass.
///
/// In the thin film the pull acts in the film's tangent plane (the scene's [`FilmNormal`],
/// averaged over the bond's two ends, so that the bond's forces stay equal and opposite):
/// the tension is the surface's, and a bond between the film's layers must not squeeze
/// them together.
pub fn spring_accelerations(r: &[DVec3], kind: &[Kind], bonds: &Bonds, model: &FilmModel) -> Vec<DVec3> {
    let normals: Vec<Option<DVec3>> = (0..r.len()).into_par_iter().map(|i| if kind[i] == Kind::Film { model.normal.at(r[i]) } else { None }).collect();
    (0..r.len())
        .into_par_iter()
        .map(|i| {
            let mut f = DVec3::ZERO;
            for &(j, rest) in &bonds.of[i] {
                let j = j as usize;
                let d = r[i] - r[j];
                let s = d.length();
                if s == 0.0 {
                    continue;
                }
                let e = d / s;
                let pull = match model.springs {
                    Springs::Paper { force_at_unit_strain } => e * ((s - rest) / rest * force_at_unit_strain),
                    Springs::Tension { force } => {
                        // In the plane of the pair's mean normal (the same for both ends, so
                        // that the bond's two forces stay equal and opposite).
                        let n = match (normals[i], normals[j]) {
                            (Some(a), Some(b)) => (a + if a.dot(b) < 0.0 { -b } else { b }).normalize_or_zero(),
                            (Some(a), None) | (None, Some(a)) => a,
                            (None, None) => DVec3::ZERO,
                        };
                        (e - n * e.dot(n)) * force
                    }
                };
                f -= pull;
            }
            f / model.mass(kind[i])
        })
        .collect()
}

/// Eq. (6): `P_in = 1/2 rho_g |u_g|^2` (Pa) from the mean velocity of the air particles.
pub fn internal_pressure(p: &Particles, air_density: f64) -> f64 {
    let (s, n) = p
        .velocity
        .iter()
        .zip(&p.kind)
        .filter(|(_, k)| **k == Kind::Air)
        .fold((DVec3::ZERO, 0usize), |(s, n), (u, _)| (s + *u, n + 1));
    if n == 0 {
        return 0.0;
    }
    let u = s / n as f64;
    0.5 * air_density * u.length_squared()
}

/// Unit vectors from the mean position of the air within each film particle's neighbour
/// list to the particle (the outward normal of the film's inside); `None` for a particle
/// that is not film or sees no air.
pub fn air_normals(p: &Particles, nb: &Neighbours) -> Vec<Option<DVec3>> {
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            if p.kind[i] != Kind::Film {
                return None;
            }
            let (s, n) = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).fold((DVec3::ZERO, 0usize), |(s, n), &j| {
                (s + p.position[j as usize], n + 1)
            });
            if n == 0 {
                return None;
            }
            let v = (p.position[i] - s / n as f64).normalize_or_zero();
            (v != DVec3::ZERO).then_some(v)
        })
        .collect()
}

/// Accelerations (m/s^2) of film particles pushed by the pressure `load` (Pa) along their
/// air normals ([`air_normals`]): `load / areal_density` (kg/m^2). In the paper's model the
/// load is eq. (6)'s `P_in` on a particle's face, `areal_density = rho l0`.
pub fn pressure_load_accelerations(normals: &[Option<DVec3>], load: f64, areal_density: f64) -> Vec<DVec3> {
    let a = load / areal_density;
    normals.par_iter().map(|n| n.map_or(DVec3::ZERO, |n| n * a)).collect()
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

    /// Two bonded particles at a known elongation get eq. (4)'s acceleration, equal and
    /// opposite.
    #[test]
    fn spring_force_matches_eq_4() {
        let (rest, l0, rho): (f64, f64, f64) = (1e-3, 1e-3, 1000.0);
        let r = vec![DVec3::ZERO, DVec3::new(1.2e-3, 0.0, 0.0)];
        let mut b = Bonds::new(2);
        b.link(0, 1, rest);
        let (radius, sigma, n0) = (0.01, 0.0727, 11.659);
        let f1 = 2.0 * radius * sigma / n0;
        let m = rho * l0.powi(3);
        let model = FilmModel { springs: Springs::Paper { force_at_unit_strain: f1 }, normal: FilmNormal::None, film_mass: m, water_mass: m, areal_density: rho * l0, thin: false };
        let a = spring_accelerations(&r, &[Kind::Film; 2], &b, &model);
        // Strain 0.2: force 0.2 f1 towards the partner, over m = 1e-6 kg.
        let want = 0.2 * f1 / 1e-6;
        assert!((a[0].x - want).abs() < 1e-9 * want, "{} vs {want}", a[0].x);
        assert!((a[1].x + want).abs() < 1e-9 * want);
        assert_eq!(a[0].y, 0.0);
    }

    #[test]
    fn bond_breaks_past_threshold_only() {
        let mut b = Bonds::new(3);
        b.link(0, 1, 1.0);
        b.link(0, 2, 1.0);
        let r = vec![DVec3::ZERO, DVec3::new(1.49, 0.0, 0.0), DVec3::new(0.0, 1.51, 0.0)];
        assert_eq!(b.break_stretched(&r, 0.5), 1);
        assert_eq!(b.of[0], vec![(1, 1.0)]);
        assert!(b.of[2].is_empty());
        assert_eq!(b.count(), 1);
    }

    /// Builds a column: water below z = 0, air above, and checks both conversion rules.
    #[test]
    fn conversion_rules() {
        let l0 = 1.0;
        let mut p = Particles::default();
        // 0: film with air near, high -> stays film. 1: film far from air -> rule 1.
        // 2: film below the mean surface height -> rule 2. 3, 4: free-surface water, low.
        p.push(DVec3::new(0.0, 0.0, 5.0), Kind::Film);
        p.push(DVec3::new(20.0, 0.0, 5.0), Kind::Film);
        p.push(DVec3::new(0.0, 0.0, -3.0), Kind::Film);
        p.push(DVec3::new(10.0, 0.0, 0.0), Kind::Surface);
        p.push(DVec3::new(12.0, 0.0, 0.0), Kind::Surface);
        p.push(DVec3::new(0.0, 0.0, 3.5), Kind::Air);
        p.push(DVec3::new(0.0, 0.0, -1.5), Kind::Air);
        // Mean surface height over film + surface: (5 + 5 - 3 + 0 + 0) / 5 = 1.4.
        assert!((mean_surface_height(&p).unwrap() - 1.4).abs() < 1e-12);
        let nb = Neighbours::build(&p.position, 3.1 * l0, |_| true);
        let n_water = vec![0.0; p.len()];
        let mut bonds = Bonds::new(p.len());
        let rules = FilmRules { air_distance: 3.0 * l0, bond_distance: 0.75 * 3.1 * l0, beta_n0: 11.0, bondless_to_water: false, recruit: true, air_rule: true, contact: 0.0 };
        let (became, reverted) = classify(&mut p, &mut bonds, &nb, &n_water, &rules);
        assert_eq!(p.kind[0], Kind::Film);
        assert_eq!(p.kind[1], Kind::Surface, "rule 1: no air within 3 l0");
        assert_eq!(p.kind[2], Kind::Surface, "rule 2: below the mean surface height");
        assert_eq!((became, reverted), (0, 2));
    }
}
