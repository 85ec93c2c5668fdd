//! Neighbour search on a uniform cell grid of cell size `re`, and neighbour lists in
//! compressed-row form.
//!
//! Particles are bucketed by a counting sort over cells of size `re / 2` (no hashing, no
//! atomics); each particle's list is then gathered from the rows of cells within `re` of
//! it: 5 x 5 rows of 5 cells, less the corner rows that lie wholly beyond `re`. Against
//! cells of size `re` (27 cells) this checks about 40% fewer candidates. Lists are built in
//! fixed-size chunks of particles in parallel and kept as those chunks (a step's lists are
//! the largest arrays of the simulation; joining them would copy them once more and hold
//! them twice), so the result is the same at any thread count.
//!
//! [`SkinLists`] ([`skin`]) keeps the candidates between steps.

use glam::DVec3;
use rayon::prelude::*;

pub mod skin;

pub use skin::SkinLists;

/// Particles per parallel chunk: fixed, so the work split never depends on thread count.
const CHUNK: usize = 2048;

/// Neighbours within `re` of every particle (the particle itself excluded), with the
/// distance to each, in compressed-row form by chunks of [`CHUNK`] particles: particle
/// `i`'s neighbours are those of [`Neighbours::of`].
#[derive(Debug, Default, Clone)]
pub struct Neighbours {
    particles: usize,
    chunks: Vec<ListChunk>,
}

/// The lists of one chunk of particles: the `k`-th particle's neighbours are
/// `index[start[k]..start[k + 1]]`.
#[derive(Debug, Default, Clone)]
struct ListChunk {
    start: Vec<u32>,
    index: Vec<u32>,
    /// Distance `|r_j - r_i|` (m) for each entry of `index`.
    dist: Vec<f64>,
}

impl ListChunk {
    fn with_capacity(particles: usize, pairs: usize) -> Self {
        let mut start = Vec::with_capacity(particles + 1);
        start.push(0);
        Self {
            start,
            index: Vec::with_capacity(pairs),
            dist: Vec::with_capacity(pairs),
        }
    }

    /// Closes the list of the chunk's next particle.
    fn close(&mut self) {
        self.start.push(self.index.len() as u32);
    }

    /// Appends to the open list (particle `i` at `pi`) the `candidates` closer than
    /// `sqrt(re2)` (m), in their order, with their distances.
    #[inline]
    fn filter(&mut self, positions: &[DVec3], pi: DVec3, i: usize, re2: f64, candidates: impl Iterator<Item = u32>) {
        for j in candidates {
            let d2 = positions[j as usize].distance_squared(pi);
            if d2 < re2 && j as usize != i {
                self.index.push(j);
                self.dist.push(d2.sqrt());
            }
        }
    }

    /// Merges `extra` (pairs of index and distance, emptied) into the open list's entries
    /// from `from` on, the whole in index order.
    fn merge(&mut self, from: usize, extra: &mut Vec<(u32, f64)>) {
        extra.extend(self.index[from..].iter().copied().zip(self.dist[from..].iter().copied()));
        self.index.truncate(from);
        self.dist.truncate(from);
        extra.sort_unstable_by_key(|p| p.0);
        self.index.extend(extra.iter().map(|p| p.0));
        self.dist.extend(extra.iter().map(|p| p.1));
        extra.clear();
    }
}

impl Neighbours {
    /// The neighbours of particle `i` and their distances.
    #[inline]
    pub fn of(&self, i: usize) -> (&[u32], &[f64]) {
        let c = &self.chunks[i / CHUNK];
        let k = i % CHUNK;
        let (a, b) = (c.start[k] as usize, c.start[k + 1] as usize);
        (&c.index[a..b], &c.dist[a..b])
    }

    /// Particles (those without a list included).
    pub fn len(&self) -> usize {
        self.particles
    }

    pub fn is_empty(&self) -> bool {
        self.particles == 0
    }

    /// Entries of all lists (each pair counted from both sides).
    pub fn pairs(&self) -> usize {
        self.chunks.iter().map(|c| c.index.len()).sum()
    }

    /// Finds, for every particle with `wanted[i]`, the particles closer than `re` (m); the
    /// others get empty lists (but are found as neighbours). `positions` may lie anywhere:
    /// the grid covers their bounding box.
    pub fn build(positions: &[DVec3], re: f64, wanted: impl Fn(usize) -> bool + Sync) -> Self {
        let n = positions.len();
        if n == 0 {
            return Self::default();
        }
        let grid = CellGrid::new(positions, 0.5 * re);
        let re2 = re * re;
        let chunks = (0..n)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&a| {
                let mut out = ListChunk::with_capacity(CHUNK.min(n - a), 0);
                for i in a..(a + CHUNK).min(n) {
                    if wanted(i) {
                        let pi = positions[i];
                        grid.for_each_candidate(pi, re, |j| {
                            if j != i {
                                let d2 = positions[j].distance_squared(pi);
                                if d2 < re2 {
                                    out.index.push(j as u32);
                                    out.dist.push(d2.sqrt());
                                }
                            }
                        });
                    }
                    out.close();
                }
                out
            })
            .collect();
        Self {
            particles: n,
            chunks,
        }
    }
}

/// Particles bucketed by cell; cells ordered x fastest, then y, then z.
pub struct CellGrid {
    origin: DVec3,
    cell: f64,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` indexes `sorted` for cell `c`.
    cell_start: Vec<u32>,
    sorted: Vec<u32>,
}

impl CellGrid {
    pub fn new(positions: &[DVec3], cell: f64) -> Self {
        let (lo, hi) = positions.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let origin = lo - DVec3::splat(cell);
        let ext = ((hi - origin) / cell).floor() + DVec3::splat(2.0);
        let dims = [ext.x as usize, ext.y as usize, ext.z as usize];
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_of: Vec<u32> = positions
            .par_iter()
            .map(|p| {
                let c = ((*p - origin) / cell).floor();
                (c.x as usize + dims[0] * (c.y as usize + dims[1] * c.z as usize)) as u32
            })
            .collect();
        let mut cell_start = vec![0u32; ncell + 1];
        for &c in &cell_of {
            cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            cell_start[c + 1] += cell_start[c];
        }
        let mut fill = cell_start.clone();
        let mut sorted = vec![0u32; positions.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            sorted[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        Self { origin, cell, dims, cell_start, sorted }
    }

    /// Calls `f(j)` for every particle in the cells that may hold a particle within
    /// `reach` (m) of `p` (anywhere, on the grid or off it), in a fixed order. Rows of cells along x whose nearest point is
    /// farther than `reach` are skipped.
    #[inline]
    pub fn for_each_candidate(&self, p: DVec3, reach: f64, mut f: impl FnMut(usize)) {
        let q = (p - self.origin) / self.cell;
        let c = q.floor();
        let (cx, cy, cz) = (c.x as isize, c.y as isize, c.z as isize);
        let [nx, ny, nz] = self.dims.map(|d| d as isize);
        let k = (reach / self.cell).ceil() as isize;
        let reach2 = (reach / self.cell) * (reach / self.cell);
        // Squared distance (in cells) from coordinate `v` to cell `i` along one axis.
        let gap = |v: f64, i: isize| {
            let d = if v < i as f64 { i as f64 - v } else if v > (i + 1) as f64 { v - (i + 1) as f64 } else { 0.0 };
            d * d
        };
        // `p` may lie off the grid (a grid of a few particles): no cells in reach along x.
        if cx + k < 0 || cx - k > nx - 1 {
            return;
        }
        for z in (cz - k).max(0)..=(cz + k).min(nz - 1) {
            let gz = gap(q.z, z);
            for y in (cy - k).max(0)..=(cy + k).min(ny - 1) {
                if gz + gap(q.y, y) > reach2 {
                    continue;
                }
                let row = (nx * (y + ny * z)) as usize;
                let x0 = (cx - k).max(0) as usize;
                let x1 = (cx + k).min(nx - 1) as usize;
                let a = self.cell_start[row + x0] as usize;
                let b = self.cell_start[row + x1 + 1] as usize;
                for &j in &self.sorted[a..b] {
                    f(j as usize);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_match_brute_force() {
        let mut pts = Vec::new();
        let mut s = 12345u64;
        for _ in 0..500 {
            let mut r = || {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            pts.push(DVec3::new(r(), r() * 0.5, r() * 0.3));
        }
        let re = 0.08;
        let nb = Neighbours::build(&pts, re, |_| true);
        for i in 0..pts.len() {
            let mut brute: Vec<u32> = (0..pts.len())
                .filter(|&j| j != i && pts[i].distance(pts[j]) < re)
                .map(|j| j as u32)
                .collect();
            let mut got = nb.of(i).0.to_vec();
            brute.sort();
            got.sort();
            assert_eq!(got, brute, "particle {i}");
        }
    }

}
