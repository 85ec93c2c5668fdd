//! The film's state per particle: its bonds (eq. 5: `omega_ij = 1` for a bonded pair), each
//! particle's partners with the rest length the pair had when the bond was made, stored at
//! both ends; which particles have been film and returned to water (they do not become
//! film again); the mass a film particle carries where a model gives it one of its own
//! (the rim film's gathered rim); and which particles lost a partner to a hole.

use glam::DVec3;
use rayon::prelude::*;

use crate::particles::{retain, Kind};

/// Bonds of each particle: `(partner, rest length in m)`, stored at both ends; and which
/// particles have been film and returned to water (they do not become film again).
#[derive(Debug, Clone, Default)]
pub struct Bonds {
    pub of: Vec<Vec<(u32, f64)>>,
    pub retired: Vec<bool>,
    /// Mass (kg) a film particle carries, for models that track it (the rim film); 0
    /// elsewhere.
    pub mass: Vec<f64>,
    /// The particle lost a bond partner that left the film or joined a rim.
    pub lost: Vec<bool>,
}

/// A piece of film torn free of the water with fewer particles than this is spray (see
/// [`Bonds::detach_fragments`]): a few bond lengths across.
pub const SPRAY_PARTICLES: u32 = 20;

impl Bonds {
    pub fn new(n: usize) -> Self {
        Self { of: vec![Vec::new(); n], retired: vec![false; n], mass: vec![0.0; n], lost: vec![false; n] }
    }

    /// The number of bonds.
    pub fn count(&self) -> usize {
        self.of.iter().map(Vec::len).sum::<usize>() / 2
    }

    /// Bonds `i` and `j` at rest length `rest` (m), unless they are bonded already.
    pub(crate) fn link(&mut self, i: usize, j: usize, rest: f64) {
        if !self.of[i].iter().any(|&(k, _)| k as usize == j) {
            self.of[i].push((j as u32, rest));
            self.of[j].push((i as u32, rest));
        }
    }

    /// Drops every bond of `i`.
    pub(crate) fn unlink_all(&mut self, i: usize) {
        for (j, _) in std::mem::take(&mut self.of[i]) {
            self.of[j as usize].retain(|&(k, _)| k as usize != i);
            self.lost[j as usize] = true;
        }
    }

    /// Keeps the entries of the particles marked `keep`, in order, and renumbers the
    /// partners (`new_index[old]`, `u32::MAX` for a removed particle, whose bonds go with it).
    pub(crate) fn compact(&mut self, keep: &[bool], new_index: &[u32]) {
        for (i, b) in self.of.iter().enumerate() {
            if b.iter().any(|(j, _)| new_index[*j as usize] == u32::MAX) {
                self.lost[i] = true;
            }
        }
        let of = std::mem::take(&mut self.of);
        self.of = of
            .into_iter()
            .zip(keep)
            .filter(|(_, &k)| k)
            .map(|(b, _)| b.into_iter().filter(|(j, _)| new_index[*j as usize] != u32::MAX).map(|(j, r)| (new_index[j as usize], r)).collect())
            .collect();
        retain(&mut self.retired, keep);
        retain(&mut self.mass, keep);
        retain(&mut self.lost, keep);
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

    /// The thin film's spray: film particles whose bonds, followed from particle to
    /// particle, reach no water particle have torn free of the bubble; a torn-free piece of
    /// fewer than [`SPRAY_PARTICLES`] particles is a drop of film far below the resolution,
    /// and leaves the film (kind set to free-surface water, bonds dropped, retired) for the
    /// caller to remove. A larger piece is still film and retracts. Returns how many left.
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
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Removing a particle renumbers the partners of the others and drops its bonds.
    #[test]
    fn compaction_renumbers_partners() {
        let mut b = Bonds::new(4);
        b.link(0, 1, 1.0);
        b.link(1, 3, 2.0);
        b.link(2, 3, 3.0);
        b.retired[3] = true;
        let keep = [true, false, true, true];
        b.compact(&keep, &[0, u32::MAX, 1, 2]);
        assert_eq!(b.of, vec![vec![], vec![(2, 3.0)], vec![(1, 3.0)]]);
        assert_eq!(b.retired, vec![false, false, true]);
        assert_eq!(b.lost, vec![true, false, true], "0 and 3 lost their partner 1");
    }
}
