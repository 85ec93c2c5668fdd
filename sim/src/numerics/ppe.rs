//! The pressure Poisson equation: assembly as a sparse symmetric matrix over the particles
//! that carry an unknown pressure, and its solution by conjugate gradients with a Jacobi
//! (diagonal) preconditioner, warm-started from the last step's pressure.
//!
//! Row `k` (particle `i`) reads, with `c = 2d/(lambda n0)` from the MPS Laplacian:
//!
//! ```text
//!   c sum_j w_ij (P_i - P_j)  +  (rho kappa / dt^2) P_i  =  b_i
//!   ^ -lap P_i                   ^ artificial compressibility kappa (1/Pa)
//! ```
//!
//! Neighbours on the free surface (Dirichlet, P = 0) drop out of the sum's `P_j` part but
//! keep their `w_ij P_i` part; dummy wall layers are not in the system at all. The matrix is
//! symmetric positive definite. Dot products are summed over fixed-size chunks in a fixed
//! order, so the solve gives the same bits at any thread count. The preconditioner is
//! Jacobi or, for the water's PPE, the two-level one of [`crate::numerics::deflation`].

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Rows per chunk of every reduction: fixed so that results do not depend on thread count.
const CHUNK: usize = 4096;

/// A square sparse matrix in compressed-row form, kept as the chunks of [`CHUNK`] rows it
/// is assembled in (joining them would copy the step's largest array once more). Values are
/// stored in single precision (the weights they come from are not known better than that)
/// and every product and sum is taken in double precision; this halves the memory traffic
/// of the solve.
#[derive(Debug, Default, Clone)]
pub struct Csr {
    rows: usize,
    chunks: Vec<CsrChunk>,
}

/// Rows `k * CHUNK ..` of a matrix: row `k * CHUNK + i` holds `col[start[i]..start[i + 1]]`
/// and the values beside them.
#[derive(Debug, Default, Clone)]
struct CsrChunk {
    start: Vec<u32>,
    col: Vec<u32>,
    val: Vec<f32>,
}

impl Csr {
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Row `r`: its columns and values.
    #[inline]
    pub fn row(&self, r: usize) -> (&[u32], &[f32]) {
        let c = &self.chunks[r / CHUNK];
        let k = r % CHUNK;
        let (a, b) = (c.start[k] as usize, c.start[k + 1] as usize);
        (&c.col[a..b], &c.val[a..b])
    }

    /// `y = A x`.
    pub fn mul(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(CHUNK).zip(&self.chunks).for_each(|(y, c)| c.mul_into(x, y));
    }

    /// `y = A x`, and `x . y` summed as [`dot`] sums it (by the same chunks, in one pass).
    pub fn mul_dot(&self, x: &[f64], y: &mut [f64]) -> f64 {
        let partial: Vec<f64> = y
            .par_chunks_mut(CHUNK)
            .zip(&self.chunks)
            .zip(x.par_chunks(CHUNK))
            .map(|((y, c), xc)| {
                c.mul_into(x, y);
                xc.iter().zip(y.iter()).map(|(p, q)| p * q).sum()
            })
            .collect();
        partial.iter().sum()
    }

    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.rows)
            .into_par_iter()
            .map(|r| {
                let (cols, vals) = self.row(r);
                // From the row's end: the assemblies put the diagonal last.
                cols.iter()
                    .rposition(|&c| c as usize == r)
                    .map_or(0.0, |k| vals[k] as f64)
            })
            .collect()
    }
}

impl CsrChunk {
    /// `y = A x` over the chunk's rows.
    fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        for (k, yr) in y.iter_mut().enumerate() {
            let (a, b) = (self.start[k] as usize, self.start[k + 1] as usize);
            *yr = self.col[a..b].iter().zip(&self.val[a..b]).map(|(&j, &v)| v as f64 * x[j as usize]).sum();
        }
    }
}

/// Assembles `rows` rows in parallel chunks: `row(r, cols, vals)` appends row `r`'s
/// entries and returns its right-hand side. Returns the matrix and the right-hand side.
pub fn assemble(rows: usize, row: impl Fn(usize, &mut Vec<u32>, &mut Vec<f32>) -> f64 + Sync) -> (Csr, Vec<f64>) {
    let starts: Vec<usize> = (0..rows).step_by(CHUNK).collect();
    let parts: Vec<(CsrChunk, Vec<f64>)> = starts
        .par_iter()
        .map(|&a| {
            let b = (a + CHUNK).min(rows);
            let mut c = CsrChunk {
                start: Vec::with_capacity(b - a + 1),
                col: Vec::new(),
                val: Vec::new(),
            };
            let mut rhs = Vec::with_capacity(b - a);
            c.start.push(0);
            for r in a..b {
                rhs.push(row(r, &mut c.col, &mut c.val));
                c.start.push(c.col.len() as u32);
            }
            (c, rhs)
        })
        .collect();
    let mut b = Vec::with_capacity(rows);
    let mut chunks = Vec::with_capacity(parts.len());
    for (c, rhs) in parts {
        b.extend_from_slice(&rhs);
        chunks.push(c);
    }
    (Csr { rows, chunks }, b)
}

/// How a solve went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SolveStats {
    pub iterations: usize,
    /// Final relative residual `|b - Ax| / |b|` (0 when `b = 0`).
    pub residual: f64,
    pub converged: bool,
}

/// Deterministic parallel dot product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let partial: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    partial.iter().sum()
}

/// A preconditioner `z = M^-1 r` of conjugate gradients (symmetric positive definite).
pub trait Precondition: Sync {
    fn apply(&self, r: &[f64], z: &mut [f64]);
}

/// The Jacobi (diagonal) preconditioner.
pub struct Jacobi {
    inv_diag: Vec<f64>,
}

impl Jacobi {
    pub fn new(a: &Csr) -> Self {
        Self { inv_diag: a.diagonal().into_par_iter().map(|d| if d > 0.0 { 1.0 / d } else { 1.0 }).collect() }
    }

    /// `1 / A_ii` of each row (1 where the diagonal is not positive).
    pub fn inverse_diagonal(&self) -> &[f64] {
        &self.inv_diag
    }
}

impl Precondition for Jacobi {
    fn apply(&self, r: &[f64], z: &mut [f64]) {
        z.par_iter_mut().zip(r).zip(&self.inv_diag).for_each(|((zi, ri), d)| *zi = ri * d);
    }
}

/// Solves `A x = b` by Jacobi-preconditioned conjugate gradients, starting from `x`.
pub fn pcg(a: &Csr, b: &[f64], x: &mut [f64], tolerance: f64, max_iterations: usize) -> SolveStats {
    pcg_with(a, b, x, tolerance, max_iterations, &Jacobi::new(a))
}

/// Solves `A x = b` by conjugate gradients preconditioned with `m`, starting from `x`.
pub fn pcg_with(a: &Csr, b: &[f64], x: &mut [f64], tolerance: f64, max_iterations: usize, m: &impl Precondition) -> SolveStats {
    let n = b.len();
    let b_norm = dot(b, b).sqrt();
    if b_norm == 0.0 {
        x.fill(0.0);
        return SolveStats { iterations: 0, residual: 0.0, converged: true };
    }
    let mut r = vec![0.0; n];
    a.mul(x, &mut r);
    r.par_iter_mut().zip(b).for_each(|(ri, bi)| *ri = bi - *ri);
    let mut z = vec![0.0; n];
    m.apply(&r, &mut z);
    let mut p = z.clone();
    let mut q = vec![0.0; n];
    let mut rz = dot(&r, &z);
    let mut res = dot(&r, &r).sqrt() / b_norm;
    let mut it = 0;
    while res > tolerance && it < max_iterations {
        let alpha = rz / a.mul_dot(&p, &mut q);
        let rr = step_along(alpha, x, &mut r, &p, &q);
        m.apply(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut().zip(&z).for_each(|(pi, zi)| *pi = zi + beta * *pi);
        res = rr.sqrt() / b_norm;
        it += 1;
    }
    SolveStats { iterations: it, residual: res, converged: res <= tolerance }
}

/// `x += alpha p` and `r -= alpha q` in one pass; returns `r . r` summed as [`dot`] sums
/// it.
fn step_along(alpha: f64, x: &mut [f64], r: &mut [f64], p: &[f64], q: &[f64]) -> f64 {
    let partial: Vec<f64> = x
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks_mut(CHUNK))
        .zip(p.par_chunks(CHUNK).zip(q.par_chunks(CHUNK)))
        .map(|((x, r), (p, q))| {
            x.iter_mut().zip(p).for_each(|(xi, pi)| *xi += alpha * pi);
            r.iter_mut().zip(q).for_each(|(ri, qi)| *ri -= alpha * qi);
            r.iter().map(|v| v * v).sum()
        })
        .collect();
    partial.iter().sum()
}

/// Source term of the pressure Poisson equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PpeSource {
    /// Eq. (9): `-lap P = rho/dt^2 (n* - n0)/n0` (Koshizuka & Oka 1996). Keeps the number
    /// density, but its pressure is noisy.
    NumberDensity,
    /// Tanaka & Masunaga (2010), J. Comput. Phys. 229:4279, doi 10.1016/j.jcp.2010.02.011:
    /// `-lap P = -(1 - gamma) rho/dt div u* + gamma rho/dt^2 (n* - n0)/n0`. The velocity
    /// divergence gives a smooth pressure; the small density part stops volume drift.
    Mixed,
}

/// Where the number-density part of the `mixed` source acts (`numerics.ppe.density_term`),
/// by name.
///
/// `(n* - n0)/n0` measures compression only where a particle's neighbourhood is full.
/// Within `re` of the free surface the surface cuts the neighbourhood, so `n* < n0` there
/// at rest, and the term reads that shortfall as expansion: the pressure it sets under
/// the surface is too low and pulls the top layer down into the one below (the validation
/// case `still_pool`; docs/results/cases/still_pool.md). With `full_support` those rows
/// take the velocity divergence alone, which leaves their volume to drift slowly instead.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DensityTerm {
    /// Every row, as Tanaka & Masunaga (2010) write it.
    #[default]
    Everywhere,
    /// Only rows with no free-surface particle within `re`, where the neighbourhood is
    /// full; rows near the surface take the velocity divergence alone.
    FullSupport,
}

impl DensityTerm {
    fn is_everywhere(&self) -> bool {
        *self == DensityTerm::Everywhere
    }
}

/// The pressure Poisson equation and its solver (preconditioned conjugate gradient).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ppe {
    /// Source term. Default `mixed`.
    pub source: PpeSource,
    /// Weight `gamma` of the number-density part of the `mixed` source (dimensionless,
    /// 0 < gamma <= 1). Default 0.01 (Tanaka & Masunaga suggest 0.01-0.05).
    pub gamma: f64,
    /// Where the `mixed` source keeps its number-density part. Default `everywhere` (left
    /// out of the serialized spec then, so that the scenes' hashes, and their cached frames,
    /// stay as they were).
    #[serde(skip_serializing_if = "DensityTerm::is_everywhere")]
    pub density_term: DensityTerm,
    /// Relative residual `|b - Ax| / |b|` at which CG stops (dimensionless). Default 1e-8.
    pub tolerance: f64,
    /// Most CG iterations per solve. Default 1000.
    pub max_iterations: usize,
    /// Artificial compressibility (1/Pa) added to the diagonal as `rho c / dt^2`; it makes
    /// a pocket of water with no free surface solvable. Default 1e-9 (MPS practice,
    /// e.g. 0.45e-9 in MPS-Basic).
    pub compressibility: f64,
    /// The preconditioner of the water's PPE (the two-stage solve's stage 1). Default
    /// `two_level` with aggregates of 4 l0.
    pub preconditioner: Preconditioner,
}

/// The preconditioner of the water's conjugate-gradient solve, by name. Both reach the
/// same tolerance; they differ in iterations and time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum Preconditioner {
    /// The diagonal ([`crate::numerics::ppe::Jacobi`]).
    Jacobi,
    /// The diagonal plus an exact solve on aggregates of particles, the balancing
    /// Neumann-Neumann preconditioner ([`crate::numerics::deflation`]).
    TwoLevel {
        /// Side of an aggregate's cube, in units of l0 (dimensionless, >= 1). Default 4.
        #[serde(default = "default_aggregate")]
        aggregate: f64,
        /// Systems of fewer rows are solved with Jacobi alone: there the coarse solve costs
        /// more than the iterations it saves (a static drop of 4,000 particles runs slower
        /// with it). Default 20,000.
        #[serde(default = "default_min_rows")]
        min_rows: usize,
    },
}

fn default_min_rows() -> usize {
    20_000
}

fn default_aggregate() -> f64 {
    4.0
}

impl Default for Preconditioner {
    fn default() -> Self {
        Preconditioner::TwoLevel { aggregate: default_aggregate(), min_rows: default_min_rows() }
    }
}

impl Default for Ppe {
    fn default() -> Self {
        Self {
            source: PpeSource::Mixed,
            gamma: 0.01,
            density_term: DensityTerm::Everywhere,
            tolerance: 1e-8,
            max_iterations: 1000,
            compressibility: 1e-9,
            preconditioner: Preconditioner::default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1D Poisson matrix tridiag(-1, 2, -1): CG must reproduce a known solution.
    #[test]
    fn pcg_solves_poisson_1d() {
        let n: usize = 200;
        let (m, _) = assemble(n, |r, cols, vals| {
            for c in [r.wrapping_sub(1), r, r + 1] {
                if c < n {
                    cols.push(c as u32);
                    vals.push(if c == r { 2.0 } else { -1.0 });
                }
            }
            0.0
        });
        let exact: Vec<f64> = (0..n).map(|i| (i as f64 * 0.1).sin()).collect();
        let mut b = vec![0.0; n];
        m.mul(&exact, &mut b);
        let mut x = vec![0.0; n];
        let s = pcg(&m, &b, &mut x, 1e-12, 1000);
        assert!(s.converged, "{s:?}");
        let err = x.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-8, "max error {err}");
    }
}
