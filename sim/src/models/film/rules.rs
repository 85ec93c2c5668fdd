//! The film's classification and conversion rules (paper section 3).
//!
//! A free-surface water particle (`n < beta n0`, counting no air) with an air particle
//! within `air_distance` and at or above the mean height of the free-surface particles
//! (film included) is film: it lies between the atmosphere and the bubble's air. A film
//! particle returns to water by the paper's two rules: no air particle within
//! `air_distance` (rule 1), or below that mean height (rule 2). The return is final: a
//! particle that was film does not become film again. Otherwise particles at the edge of
//! the rules flip back and forth, and each return to film bonds them anew at their current
//! distances, healing every tear the film makes.
//!
//! When a particle becomes film it bonds to every film or water particle within
//! `bond_radius * re`, at the distance they then have as rest length. A film model chooses
//! which rules apply (see [`FilmRules`]).

use rayon::prelude::*;

use crate::numerics::grid::Neighbours;
use crate::particles::{Kind, Particles};
use crate::state::Bonds;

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

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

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
