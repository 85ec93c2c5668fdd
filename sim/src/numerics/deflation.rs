//! A two-level preconditioner for the PPE: Jacobi on the particles plus an exact solve on
//! aggregates of them, combined as the balancing Neumann-Neumann preconditioner (BNN) of
//! Tang, Nabben, Vuik & Erlangga (2009), "Comparison of two-level preconditioners derived
//! from deflation, domain decomposition and multigrid methods", J. Sci. Comput. 39,
//! 340-370, eq. (2.9); Tang & Vuik (2007) apply the same coarse space to the pressure of 3D
//! bubbly flows at density ratios up to 1:1000.
//!
//! Jacobi-preconditioned CG needs many iterations because the smooth modes of the
//! Laplacian (those with the smallest eigenvalues) are hardly damped. Here the rows are
//! grouped into aggregates: the unknown particles in each cube of side `h` (a regular
//! grid of cubes), and `Z` is the rows-by-aggregates matrix with `Z[i, I] = 1` when row
//! `i` lies in aggregate `I`. With `E = Z^T A Z` (the coarse matrix, small and banded:
//! aggregates are numbered along the grid's axes, so each couples only to those within
//! one cube) and
//! `Q = Z E^-1 Z^T`, `P = I - A Q`:
//!
//! ```text
//!   M^-1 = P^T D^-1 P + Q,    z = M^-1 r:
//!   s = r - (A Z) E^-1 Z^T r,   t = D^-1 s,   z = t + Z E^-1 (Z^T r - (A Z)^T t)
//! ```
//!
//! `M^-1` is symmetric positive definite, so plain preconditioned CG applies; the smooth
//! modes that the aggregates carry are solved exactly at every iteration. `A Z` (a few
//! aggregates per row) is kept, so one application costs two thin products with it, two
//! banded triangular solve pairs and the Jacobi scaling, a fraction of one product with `A`.
//! `E` is factored once per solve by banded Cholesky. Every sum runs in a fixed order, so
//! the result does not depend on the thread count.

use glam::DVec3;
use rayon::prelude::*;

use crate::numerics::ppe::{Csr, Jacobi, Precondition};

/// The two-level preconditioner of one matrix.
pub struct TwoLevel {
    jacobi: Jacobi,
    /// The aggregate of each row.
    aggregate: Vec<u32>,
    /// `A Z` in compressed rows: row `i`'s entries `(aggregate, value)`.
    az_start: Vec<u32>,
    az_col: Vec<u32>,
    az_val: Vec<f64>,
    /// Banded Cholesky factor of `E`: `factor[I * (band + 1) + (I - J)] = L[I, J]` for
    /// `I - band <= J <= I`.
    factor: Vec<f64>,
    band: usize,
}

impl TwoLevel {
    /// The preconditioner of `a`, whose row `i` is the particle at `positions[i]` (m),
    /// over aggregates of side `h` (m).
    pub fn new(a: &Csr, positions: &[DVec3], h: f64) -> Self {
        let n = a.rows();
        assert_eq!(positions.len(), n, "one position per row");
        let jacobi = Jacobi::new(a);
        let aggregate = aggregates(positions, h);
        let na = aggregate.iter().map(|&g| g as usize + 1).max().unwrap_or(0);
        // A Z: each row's entries summed per aggregate (in the row's order), sorted by
        // aggregate; built in fixed chunks of rows.
        const CHUNK: usize = 2048;
        let parts: Vec<(Vec<u32>, Vec<u32>, Vec<f64>)> = (0..n)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&first| {
                let (mut len, mut col, mut val) = (Vec::new(), Vec::new(), Vec::new());
                // The row's sum per aggregate (each taken in the row's order), the
                // aggregates it touched, and the last row that touched each.
                let mut sum = vec![0.0f64; na];
                let mut last_row = vec![u32::MAX; na];
                let mut touched: Vec<u32> = Vec::with_capacity(32);
                for r in first..(first + CHUNK).min(n) {
                    let (cols, vals) = a.row(r);
                    for (&c, &v) in cols.iter().zip(vals) {
                        let g = aggregate[c as usize];
                        if last_row[g as usize] != r as u32 {
                            last_row[g as usize] = r as u32;
                            touched.push(g);
                            sum[g as usize] = v as f64;
                        } else {
                            sum[g as usize] += v as f64;
                        }
                    }
                    touched.sort_unstable();
                    len.push(touched.len() as u32);
                    col.extend_from_slice(&touched);
                    val.extend(touched.iter().map(|&g| sum[g as usize]));
                    touched.clear();
                }
                (len, col, val)
            })
            .collect();
        let mut az_start = Vec::with_capacity(n + 1);
        az_start.push(0u32);
        let entries = parts.iter().map(|p| p.1.len()).sum();
        let (mut az_col, mut az_val) = (Vec::with_capacity(entries), Vec::with_capacity(entries));
        for (len, col, val) in &parts {
            for l in len {
                az_start.push(az_start[az_start.len() - 1] + l);
            }
            az_col.extend_from_slice(col);
            az_val.extend_from_slice(val);
        }
        let mut band = 0usize;
        for r in 0..n {
            for &g in &az_col[az_start[r] as usize..az_start[r + 1] as usize] {
                band = band.max((g as i64 - aggregate[r] as i64).unsigned_abs() as usize);
            }
        }
        // E = Z^T (A Z), in band storage (lower half), summed in row order.
        let w = band + 1;
        let mut e = vec![0.0; na * w];
        for r in 0..n {
            let i = aggregate[r] as usize;
            let (s, t) = (az_start[r] as usize, az_start[r + 1] as usize);
            for (&j, &v) in az_col[s..t].iter().zip(&az_val[s..t]) {
                let j = j as usize;
                if j <= i {
                    e[i * w + (i - j)] += v;
                }
            }
        }
        let factor = cholesky_band(e, na, band);
        Self { jacobi, aggregate, az_start, az_col, az_val, factor, band }
    }

    /// Aggregates (the coarse problem's size).
    pub fn aggregates(&self) -> usize {
        self.factor.len() / (self.band + 1)
    }

    /// `Z^T v`: the sums of `v` over each aggregate.
    fn restrict(&self, v: &[f64]) -> Vec<f64> {
        self.sum_by_aggregate(v.len(), |r, out| out[self.aggregate[r] as usize] += v[r])
    }

    /// `(A Z)^T v`.
    fn restrict_az(&self, v: &[f64]) -> Vec<f64> {
        self.sum_by_aggregate(v.len(), |r, out| {
            let (s, e) = (self.az_start[r] as usize, self.az_start[r + 1] as usize);
            for (&g, &a) in self.az_col[s..e].iter().zip(&self.az_val[s..e]) {
                out[g as usize] += a * v[r];
            }
        })
    }

    /// Per-aggregate sums of what `add(row, sums)` adds for each of `n` rows: partial sums
    /// over fixed chunks of rows in parallel, then added in chunk order.
    fn sum_by_aggregate(&self, n: usize, add: impl Fn(usize, &mut [f64]) + Sync) -> Vec<f64> {
        const CHUNK: usize = 8192;
        let na = self.aggregates();
        let parts: Vec<Vec<f64>> = (0..n)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .par_iter()
            .map(|&first| {
                let mut out = vec![0.0; na];
                for r in first..(first + CHUNK).min(n) {
                    add(r, &mut out);
                }
                out
            })
            .collect();
        let mut out = vec![0.0; na];
        for part in parts {
            out.iter_mut().zip(part).for_each(|(o, p)| *o += p);
        }
        out
    }

    /// `E^-1 y` in place.
    fn coarse_solve(&self, y: &mut [f64]) {
        band_solve(&self.factor, self.band, y);
    }
}

impl Precondition for TwoLevel {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        // s = r - (A Z) E^-1 Z^T r;  t = D^-1 s
        let mut y = self.restrict(r);
        let zr = y.clone();
        self.coarse_solve(&mut y);
        let inv_diag = self.jacobi.inverse_diagonal();
        z.par_iter_mut().enumerate().for_each(|(i, zi)| {
            let (s, e) = (self.az_start[i] as usize, self.az_start[i + 1] as usize);
            let az_y: f64 = self.az_col[s..e].iter().zip(&self.az_val[s..e]).map(|(&g, &a)| a * y[g as usize]).sum();
            *zi = (r[i] - az_y) * inv_diag[i];
        });
        // z = t + Z E^-1 (Z^T r - (A Z)^T t)
        let mut c = self.restrict_az(z);
        c.iter_mut().zip(&zr).for_each(|(ci, ri)| *ci = ri - *ci);
        self.coarse_solve(&mut c);
        z.par_iter_mut().zip(&self.aggregate).for_each(|(zi, &g)| *zi += c[g as usize]);
    }
}

/// Each point's aggregate: the cube of side `h` (m) it lies in, cubes numbered along the
/// grid's shortest axis fastest and its longest slowest, counting only the cubes that
/// hold a point.
fn aggregates(positions: &[DVec3], h: f64) -> Vec<u32> {
    if positions.is_empty() {
        return Vec::new();
    }
    let empty = || (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let (lo, hi) = positions
        .par_iter()
        .fold(empty, |(lo, hi), p| (lo.min(*p), hi.max(*p)))
        .reduce(empty, |(a, b), (c, d)| (a.min(c), b.max(d)));
    let dims = ((hi - lo) / h).floor().as_uvec3() + 1;
    // The axes from the shortest (fastest) to the longest (slowest): the band of the
    // coarse matrix is about the product of the two shorter extents.
    let mut axes = [0usize, 1, 2];
    axes.sort_by_key(|&a| dims[a]);
    let d = axes.map(|a| dims[a] as usize);
    let cell = |p: &DVec3| {
        let c = ((*p - lo) / h).floor().as_uvec3().min(dims - 1);
        let c = axes.map(|a| c[a] as usize);
        c[0] + d[0] * (c[1] + d[1] * c[2])
    };
    let cells: Vec<usize> = positions.par_iter().map(cell).collect();
    let mut number = vec![u32::MAX; d[0] * d[1] * d[2]];
    for &c in &cells {
        number[c] = 0;
    }
    let mut next = 0u32;
    for v in number.iter_mut().filter(|v| **v == 0) {
        *v = next;
        next += 1;
    }
    cells.par_iter().map(|&c| number[c]).collect()
}

/// Solves `L L^T x = y` in place for the banded Cholesky factor `l` of half-width `band`
/// (lower band storage, as [`cholesky_band`] returns it).
fn band_solve(l: &[f64], band: usize, y: &mut [f64]) {
    let w = band + 1;
    for i in 0..y.len() {
        let mut s = y[i];
        for j in i.saturating_sub(band)..i {
            s -= l[i * w + (i - j)] * y[j];
        }
        y[i] = s / l[i * w];
    }
    for i in (0..y.len()).rev() {
        let mut s = y[i];
        for j in i + 1..(i + w).min(y.len()) {
            s -= l[j * w + (j - i)] * y[j];
        }
        y[i] = s / l[i * w];
    }
}

/// Cholesky factor of a symmetric positive definite band matrix of `n` rows and half-width
/// `band`, given and returned in lower band storage (`m[i * (band + 1) + (i - j)]`).
fn cholesky_band(mut m: Vec<f64>, n: usize, band: usize) -> Vec<f64> {
    let w = band + 1;
    for i in 0..n {
        for j in i.saturating_sub(band)..=i {
            let mut s = m[i * w + (i - j)];
            for k in i.saturating_sub(band).max(j.saturating_sub(band))..j {
                s -= m[i * w + (i - k)] * m[j * w + (j - k)];
            }
            m[i * w + (i - j)] = if i == j { s.max(f64::MIN_POSITIVE).sqrt() } else { s / m[j * w] };
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::ppe::{assemble, pcg, pcg_with, Jacobi};

    /// The 7-point Laplacian on an n^3 lattice of spacing 1 with P = 0 beyond its faces,
    /// and the lattice's points.
    fn poisson(n: usize) -> (Csr, Vec<DVec3>) {
        let id = |x: usize, y: usize, z: usize| x + n * (y + n * z);
        let (m, _) = assemble(n * n * n, |r, cols, vals| {
            let (x, y, z) = (r % n, r / n % n, r / (n * n));
            let mut near = Vec::new();
            if x > 0 { near.push(id(x - 1, y, z)); }
            if x + 1 < n { near.push(id(x + 1, y, z)); }
            if y > 0 { near.push(id(x, y - 1, z)); }
            if y + 1 < n { near.push(id(x, y + 1, z)); }
            if z > 0 { near.push(id(x, y, z - 1)); }
            if z + 1 < n { near.push(id(x, y, z + 1)); }
            cols.push(r as u32);
            vals.push(6.0);
            for c in near {
                cols.push(c as u32);
                vals.push(-1.0);
            }
            0.0
        });
        let pts = (0..n * n * n).map(|r| DVec3::new((r % n) as f64, (r / n % n) as f64, (r / (n * n)) as f64)).collect();
        (m, pts)
    }

    #[test]
    fn band_cholesky_solves_a_small_system() {
        // A tridiagonal SPD matrix: tridiag(-1, 4, -1), n = 6, band 1.
        let n = 6;
        let mut m = vec![0.0; n * 2];
        for i in 0..n {
            m[i * 2] = 4.0;
            if i > 0 {
                m[i * 2 + 1] = -1.0;
            }
        }
        let l = cholesky_band(m, n, 1);
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 2.0).collect();
        let mut y: Vec<f64> = (0..n).map(|i| 4.0 * x[i] - if i > 0 { x[i - 1] } else { 0.0 } - if i + 1 < n { x[i + 1] } else { 0.0 }).collect();
        band_solve(&l, 1, &mut y);
        for i in 0..n {
            assert!((y[i] - x[i]).abs() < 1e-12, "{i}: {} against {}", y[i], x[i]);
        }
    }

    /// On a 24^3 Poisson problem the two-level preconditioner reaches the same solution
    /// as Jacobi in well under half the iterations.
    #[test]
    fn two_level_cuts_the_iterations_of_a_poisson_solve() {
        let (m, pts) = poisson(24);
        let exact: Vec<f64> = pts.iter().map(|p| (0.2 * p.x).sin() * (0.15 * p.y).cos() + 0.01 * p.z).collect();
        let mut b = vec![0.0; exact.len()];
        m.mul(&exact, &mut b);
        let mut xj = vec![0.0; b.len()];
        let sj = pcg(&m, &b, &mut xj, 1e-10, 2000);
        let tl = TwoLevel::new(&m, &pts, 4.0);
        assert_eq!(tl.aggregates(), 6 * 6 * 6);
        let mut xt = vec![0.0; b.len()];
        let st = pcg_with(&m, &b, &mut xt, 1e-10, 2000, &tl);
        assert!(sj.converged && st.converged, "{sj:?} {st:?}");
        let err = xt.iter().zip(&exact).map(|(a, e)| (a - e).abs()).fold(0.0, f64::max);
        assert!(err < 1e-6, "largest error {err}");
        assert!(2 * st.iterations < sj.iterations, "two-level {} iterations, Jacobi {}", st.iterations, sj.iterations);
        // Jacobi through the same entry point gives Jacobi's iterations.
        let mut x2 = vec![0.0; b.len()];
        assert_eq!(pcg_with(&m, &b, &mut x2, 1e-10, 2000, &Jacobi::new(&m)).iterations, sj.iterations);
    }
}
