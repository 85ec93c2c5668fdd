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

/// Lengths of the film rules (m) and the free-surface threshold.
pub struct FilmRules {
    pub air_distance: f64,
    pub bond_distance: f64,
    pub beta_n0: f64,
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
            let film_ok = air_near && pos[i].z >= h_mean;
            let free = n_water[i] < rules.beta_n0;
            match (k, film_ok) {
                (Kind::Film, true) => Kind::Film,
                (Kind::Film, false) => {
                    if free {
                        Kind::Surface
                    } else {
                        Kind::Water
                    }
                }
                (_, true) if free && !bonds_ref.retired[i] => Kind::Film,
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

/// Spring accelerations (m/s^2) of eq. (4) read as described in the module doc:
/// `a_i = -(2 R sigma / n0) / m * sum_j strain_ij (r_i - r_j)/|r_ij|`.
pub fn spring_accelerations(r: &[DVec3], bonds: &Bonds, force_at_unit_strain: f64, mass: f64) -> Vec<DVec3> {
    let c = force_at_unit_strain / mass;
    (0..r.len())
        .into_par_iter()
        .map(|i| {
            let mut a = DVec3::ZERO;
            for &(j, rest) in &bonds.of[i] {
                let d = r[i] - r[j as usize];
                let s = d.length();
                if s > 0.0 {
                    a -= d / s * ((s - rest) / rest * c);
                }
            }
            a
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

/// Accelerations (m/s^2) of film particles pushed by `p_in` (Pa) away from the air within
/// their neighbour lists: `P_in / (rho l0)` along the unit vector from the mean position of
/// those air particles.
pub fn internal_pressure_accelerations(p: &Particles, nb: &Neighbours, p_in: f64, rho: f64, l0: f64) -> Vec<DVec3> {
    let a = p_in / (rho * l0);
    (0..p.len())
        .into_par_iter()
        .map(|i| {
            if p.kind[i] != Kind::Film || a == 0.0 {
                return DVec3::ZERO;
            }
            let (s, n) = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).fold((DVec3::ZERO, 0usize), |(s, n), &j| {
                (s + p.position[j as usize], n + 1)
            });
            if n == 0 {
                return DVec3::ZERO;
            }
            (p.position[i] - s / n as f64).normalize_or_zero() * a
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let a = spring_accelerations(&r, &b, f1, rho * l0.powi(3));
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
        let rules = FilmRules { air_distance: 3.0 * l0, bond_distance: 0.75 * 3.1 * l0, beta_n0: 11.0 };
        let (became, reverted) = classify(&mut p, &mut bonds, &nb, &n_water, &rules);
        assert_eq!(p.kind[0], Kind::Film);
        assert_eq!(p.kind[1], Kind::Surface, "rule 1: no air within 3 l0");
        assert_eq!(p.kind[2], Kind::Surface, "rule 2: below the mean surface height");
        assert_eq!((became, reverted), (0, 2));
    }
}
