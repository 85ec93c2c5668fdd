//! Neighbour lists kept between steps with a skin.
//!
//! [`SkinLists`] keeps the candidates within `re + skin` of each particle (Verlet 1967's
//! neighbour list with a skin), sorted by index; while no particle has moved more than
//! `skin / 2` since they were found, the lists at `re` are filtered out of them without a
//! grid search, and while only a few have, those few are searched for on a grid of their
//! own (the air inside a bubble moves much faster than the water around it). The filtered
//! lists hold exactly the particles within `re`, in index order, so they do not depend on
//! when the candidates were found. A removal of particles renumbers the candidates in place.

use glam::DVec3;
use rayon::prelude::*;

use super::{CellGrid, ListChunk, Neighbours, CHUNK};

/// At most one particle in this many may have crossed the skin for the candidates to be
/// kept; those that have are searched for on their own.
const MOVERS_PER: usize = 10;

/// Candidate lists within `re + skin` (m) of each wanted particle, kept while the
/// particles stay within `skin / 2` of where they were when the lists were made; the few
/// that have moved farther (at most one in [`MOVERS_PER`]) are searched for on a grid of
/// their own.
#[derive(Debug, Default, Clone)]
pub struct SkinLists {
    re: f64,
    /// The skin (m) asked for, and the one in use: doubled (up to four times the first)
    /// when the lists last only one call, halved back when they last eight.
    base_skin: f64,
    skin: f64,
    /// Calls served since the candidates were found.
    calls: u32,
    /// Positions (m) and the wanted mask when the candidates were found.
    at: Vec<DVec3>,
    wanted: Vec<bool>,
    start: Vec<u32>,
    index: Vec<u32>,
    /// Candidate searches made (for the benchmarks).
    pub rebuilds: u64,
}

impl SkinLists {
    /// Lists with cut-off `re` (m) and skin `skin` (m); the first call of
    /// [`SkinLists::neighbours`] finds the candidates.
    pub fn new(re: f64, skin: f64) -> Self {
        Self { re, base_skin: skin, skin, ..Default::default() }
    }

    /// The particles that moved `skin / 2` or more since the candidates were found, in
    /// index order: their candidates no longer hold.
    fn movers(&self, positions: &[DVec3]) -> Vec<usize> {
        let half2 = 0.25 * self.skin * self.skin;
        positions.par_iter().zip(&self.at).enumerate().filter(|(_, (p, q))| p.distance_squared(**q) >= half2).map(|(i, _)| i).collect()
    }

    /// Finds the candidates within `re + skin` of every wanted particle, each particle's in
    /// index order, in one contiguous list (a removal of particles renumbers it in place).
    fn rebuild(&mut self, positions: &[DVec3], wanted: &[bool]) {
        let n = positions.len();
        let reach = self.re + self.skin;
        let grid = CellGrid::new(positions, 0.5 * reach);
        let reach2 = reach * reach;
        let parts: Vec<(Vec<u32>, Vec<u32>)> = (0..n)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&a| {
                let (mut counts, mut index) = (Vec::with_capacity(CHUNK), Vec::new());
                for i in a..(a + CHUNK).min(n) {
                    let before = index.len();
                    if wanted[i] {
                        let pi = positions[i];
                        grid.for_each_candidate(pi, reach, |j| {
                            if j != i && positions[j].distance_squared(pi) < reach2 {
                                index.push(j as u32);
                            }
                        });
                        index[before..].sort_unstable();
                    }
                    counts.push((index.len() - before) as u32);
                }
                (counts, index)
            })
            .collect();
        let total = parts.iter().map(|p| p.1.len()).sum();
        let (mut start, mut index) = (Vec::with_capacity(n + 1), Vec::with_capacity(total));
        start.push(0u32);
        for (counts, idx) in parts {
            for c in counts {
                start.push(start[start.len() - 1] + c);
            }
            index.extend_from_slice(&idx);
        }
        self.at = positions.to_vec();
        self.wanted = wanted.to_vec();
        self.start = start;
        self.index = index;
        self.rebuilds += 1;
    }

    /// Follows a compaction of the particles (the kept ones in order, `new_index[i]` the new
    /// index of kept particle `i`): the candidates of the removed particles go, and so do
    /// the removed ones from every list; the others are renumbered and stay in index order.
    /// A film or escaped air that takes particles out then costs one pass over the
    /// candidates instead of a new search.
    pub fn compact(&mut self, keep: &[bool], new_index: &[u32]) {
        let retain = |v: &[bool]| {
            v.iter()
                .zip(keep)
                .filter(|(_, &k)| k)
                .map(|(&w, _)| w)
                .collect::<Vec<bool>>()
        };
        if self.at.len() != keep.len() {
            // No candidates to keep (none found yet, or for another set of particles).
            self.at.clear();
            if self.wanted.len() == keep.len() {
                self.wanted = retain(&self.wanted);
            }
            return;
        }
        // In place, in index order: a list never moves forward, so nothing is overwritten
        // before it is read, and no second copy of the candidates is made.
        let (mut w, mut kept) = (0usize, 0usize);
        for i in 0..keep.len() {
            let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
            if !keep[i] {
                continue;
            }
            self.start[kept] = w as u32;
            for k in a..b {
                let j = self.index[k] as usize;
                if keep[j] {
                    self.index[w] = new_index[j];
                    w += 1;
                }
            }
            kept += 1;
        }
        self.start[kept] = w as u32;
        self.start.truncate(kept + 1);
        self.index.truncate(w);
        self.at = self
            .at
            .iter()
            .zip(keep)
            .filter(|(_, &k)| k)
            .map(|(&p, _)| p)
            .collect();
        self.wanted = retain(&self.wanted);
    }

    /// Neighbours within `re` of every wanted particle at `positions`, as
    /// [`Neighbours::build`] finds them but in index order; the candidates are found again
    /// first if a particle moved more than `skin / 2`, or the particles or the wanted set
    /// changed.
    pub fn neighbours(&mut self, positions: &[DVec3], wanted: &[bool]) -> Neighbours {
        if self.wanted != wanted {
            // The particles changed (a film removed some, say): one search at `re`, sorted;
            // the candidates are found at the next call.
            self.wanted = wanted.to_vec();
            self.at.clear();
            return sorted(Neighbours::build(positions, self.re, |i| wanted[i]));
        }
        // Without candidates (the first call, or after the particles changed) the search
        // says nothing of the skin.
        let fresh = self.at.is_empty();
        let movers = if fresh {
            None
        } else {
            Some(self.movers(positions))
        };
        let movers = match movers {
            // A few fast particles (the air in a bubble, say) are searched for on their own.
            Some(m) if m.len() * MOVERS_PER <= positions.len() => {
                self.calls += 1;
                m
            }
            _ => {
                // A skin that most particles cross at every call buys nothing: widen it.
                // The lists found do not depend on it.
                if fresh {
                } else if self.calls <= 1 {
                    self.skin = (2.0 * self.skin).min(4.0 * self.base_skin);
                } else if self.calls >= 8 {
                    self.skin = (0.5 * self.skin).max(self.base_skin);
                }
                self.rebuild(positions, wanted);
                self.calls = 1;
                Vec::new()
            }
        };
        let n = positions.len();
        let re = self.re;
        let re2 = re * re;
        let (start, index) = (&self.start, &self.index);
        let mut is_mover = vec![false; n];
        movers.iter().for_each(|&m| is_mover[m] = true);
        // The movers on a grid of their own (what the others may have come near), and every
        // particle on one for the movers' own lists: only when there are movers.
        let grids = (!movers.is_empty()).then(|| {
            let at: Vec<DVec3> = movers.iter().map(|&m| positions[m]).collect();
            (CellGrid::new(&at, 0.5 * re), CellGrid::new(positions, 0.5 * re))
        });
        let chunks = (0..n)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&a| {
                let b = (a + CHUNK).min(n);
                let mut out = ListChunk::with_capacity(b - a, (start[b] - start[a]) as usize);
                // The few pairs found on the movers' grids, before they join a list.
                let mut list: Vec<(u32, f64)> = Vec::new();
                for i in a..b {
                    let pi = positions[i];
                    let near = |j: usize, list: &mut Vec<(u32, f64)>| {
                        let d2 = positions[j].distance_squared(pi);
                        if j != i && d2 < re2 {
                            list.push((j as u32, d2.sqrt()));
                        }
                    };
                    let kept = &index[start[i] as usize..start[i + 1] as usize];
                    if !wanted[i] {
                    } else if let Some((fast, all)) = &grids {
                        let from = out.index.len();
                        if is_mover[i] {
                            // A mover's own list: a search over every particle.
                            all.for_each_candidate(pi, re, |j| near(j, &mut list));
                        } else {
                            // The kept candidates but the movers, straight into the list; then
                            // the movers that came near.
                            out.filter(positions, pi, i, re2, kept.iter().copied().filter(|&j| !is_mover[j as usize]));
                            fast.for_each_candidate(pi, re, |k| near(movers[k], &mut list));
                        }
                        if !list.is_empty() {
                            out.merge(from, &mut list);
                        }
                    } else {
                        // No movers: the kept candidates, filtered straight into the lists.
                        out.filter(positions, pi, i, re2, kept.iter().copied());
                    }
                    out.close();
                }
                out
            })
            .collect();
        Neighbours {
            particles: n,
            chunks,
        }
    }
}

/// `nb` with each particle's list in index order.
fn sorted(mut nb: Neighbours) -> Neighbours {
    nb.chunks.par_iter_mut().for_each(|c| {
        let mut pairs: Vec<(u32, f64)> = Vec::new();
        for k in 0..c.start.len() - 1 {
            let (a, b) = (c.start[k] as usize, c.start[k + 1] as usize);
            pairs.clear();
            pairs.extend(c.index[a..b].iter().copied().zip(c.dist[a..b].iter().copied()));
            pairs.sort_unstable_by_key(|p| p.0);
            for (m, &(j, r)) in pairs.iter().enumerate() {
                c.index[a + m] = j;
                c.dist[a + m] = r;
            }
        }
    });
    nb
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `got` holds, for each particle, exactly a fresh search's neighbours, in index order.
    fn assert_exact(got: &Neighbours, pts: &[DVec3], re: f64, wanted: &[bool], what: &str) {
        let fresh = Neighbours::build(pts, re, |i| wanted[i]);
        let pairs = |nb: &Neighbours, i: usize| -> Vec<(u32, f64)> { nb.of(i).0.iter().copied().zip(nb.of(i).1.iter().copied()).collect() };
        for i in 0..pts.len() {
            let mut want = pairs(&fresh, i);
            want.sort_by_key(|p| p.0);
            assert_eq!(pairs(got, i), want, "{what}, particle {i}");
        }
    }

    /// Removing particles renumbers the kept candidates: the lists stay exact, and no new
    /// search is made nor the skin widened.
    #[test]
    fn skin_lists_follow_a_compaction_without_a_search() {
        let mut s = 7u64;
        let mut r = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pts: Vec<DVec3> = (0..3000)
            .map(|_| DVec3::new(r(), r() * 0.5, r() * 0.3))
            .collect();
        let (re, skin) = (0.06, 0.01);
        let mut wanted: Vec<bool> = (0..pts.len()).map(|i| i % 7 != 0).collect();
        let mut lists = SkinLists::new(re, skin);
        lists.neighbours(&pts, &wanted);
        for round in 0..3 {
            // Remove every 5th particle (shifted each round), the last one included once.
            let keep: Vec<bool> = (0..pts.len())
                .map(|i| (i + round) % 5 != 0 && i + 1 != pts.len())
                .collect();
            let mut new_index = vec![u32::MAX; keep.len()];
            let mut w = 0;
            for (i, &k) in keep.iter().enumerate() {
                if k {
                    new_index[i] = w;
                    w += 1;
                }
            }
            lists.compact(&keep, &new_index);
            let retain = |v: &[DVec3]| {
                v.iter()
                    .zip(&keep)
                    .filter(|(_, &k)| k)
                    .map(|(&p, _)| p)
                    .collect::<Vec<_>>()
            };
            pts = retain(&pts);
            wanted = wanted
                .iter()
                .zip(&keep)
                .filter(|(_, &k)| k)
                .map(|(&w, _)| w)
                .collect();
            assert_exact(
                &lists.neighbours(&pts, &wanted),
                &pts,
                re,
                &wanted,
                &format!("round {round}"),
            );
        }
        assert_eq!((lists.rebuilds, lists.skin), (1, skin));
    }

    /// Skin lists give the grid's neighbours (in index order) while particles drift
    /// within the skin, and after a drift past it (a new search).
    #[test]
    fn skin_lists_match_a_fresh_search() {
        let mut s = 99u64;
        let mut r = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pts: Vec<DVec3> = (0..3000).map(|_| DVec3::new(r(), r() * 0.5, r() * 0.3)).collect();
        let (re, skin) = (0.06, 0.01);
        let wanted: Vec<bool> = (0..pts.len()).map(|i| i % 7 != 0).collect();
        let mut lists = SkinLists::new(re, skin);
        for step in 0..6 {
            assert_exact(&lists.neighbours(&pts, &wanted), &pts, re, &wanted, &format!("step {step}"));
            // Drift by 0.3 skin per step: a new search every second step.
            for p in pts.iter_mut() {
                *p += DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize() * 0.3 * skin;
            }
        }
        assert!(lists.rebuilds >= 2 && lists.rebuilds <= 4, "{} searches", lists.rebuilds);
        // Drift past the skin at every call: the skin widens until the lists last.
        let before = lists.rebuilds;
        for _ in 0..12 {
            for p in pts.iter_mut() {
                *p += DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize() * 0.6 * skin;
            }
            let got = lists.neighbours(&pts, &wanted);
            let fresh = Neighbours::build(&pts, re, |i| wanted[i]);
            assert_eq!(got.pairs(), fresh.pairs());
        }
        assert!(lists.skin > skin && lists.rebuilds - before < 10, "skin {} m, {} searches in 12 calls", lists.skin, lists.rebuilds - before);
        // A few fast particles (one in 25, two skins a call; then those in one corner, so
        // that most particles lie off their grid) are searched for on their own: the lists
        // stay exact and the candidates are kept.
        let mut lists = SkinLists::new(re, skin);
        lists.neighbours(&pts, &wanted);
        for step in 0..6 {
            let corner = step >= 3;
            for p in pts.iter_mut().step_by(if corner { 1 } else { 25 }).filter(|p| !corner || (p.x < 0.2 && p.y < 0.1)) {
                *p += DVec3::new(r() - 0.5, r() - 0.5, r() - 0.5).normalize() * 2.0 * skin;
            }
            assert_exact(&lists.neighbours(&pts, &wanted), &pts, re, &wanted, &format!("fast particles, step {step}"));
        }
        assert_eq!(lists.rebuilds, 1, "the candidates were searched again");
    }
}
