//! A block's density field: each particle's kernel `w (1 - q^2)^3` added to the nodes of a
//! block of the sparse grid of [`crate::reconstruct`] (see its module doc for the grid,
//! the kernel and why blocks of `B` cells).
//!
//! The hot loop of the mesher. A particle is splatted row by row over a run of nodes of a
//! length known at compile time, without branches, so that the loop vectorises; it is
//! compiled for the baseline target and with AVX2, chosen at run time, with the same
//! arithmetic in the same order in both (the same field bit for bit).

use glam::Vec3;

use crate::buckets::Buckets;

/// Cells per block edge (see [`crate::reconstruct`]'s module doc).
pub(crate) const B: i64 = 16;

/// Nodes per block edge.
pub(crate) const NB1: i64 = B + 1;

/// `floor(x)` as an integer, without the library call that `f32::floor` is on a baseline
/// x86-64 target (exact for |x| < 2^23, far beyond any grid here).
#[inline]
pub(crate) fn floor_i(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) > x { t - 1 } else { t }
}

/// `ceil(x)` as an integer (see [`floor_i`]).
#[inline]
pub(crate) fn ceil_i(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) < x { t + 1 } else { t }
}

/// Node `(i, j, k)`'s index in a block's field.
#[inline]
pub(crate) fn node_index(i: i64, j: i64, k: i64) -> usize {
    (i + NB1 * (j + NB1 * k)) as usize
}

/// Nodes of a row splatted at once where the nodes within the kernel's reach fit in them:
/// at the default `h = 2 l0`, `dx = l0 / 2` a particle reaches 8 nodes of a row (one
/// vector of AVX2), or 9 where it sits on a node; [`WIDE`] nodes then.
const WINDOW: usize = 8;
/// Nodes of a row splatted at once where [`WINDOW`] is too short for the reach.
const WIDE: usize = 16;

/// Adds a particle's kernel `w (1 - q^2)^3` to the `N` nodes of `row`, the first at node
/// `start` of its block's row; `qx` is the particle's x in cells from the row's first node,
/// `r2` its squared distance (m^2) from the row's line.
#[inline(always)]
fn splat_row<const N: usize>(row: &mut [f32], start: usize, qx: f32, dx: f32, r2: f32, inv_h2: f32, w: f32) {
    let row: &mut [f32; N] = row.try_into().expect("a row of N nodes");
    for (n, v) in row.iter_mut().enumerate() {
        let ddx = ((start + n) as f32 - qx) * dx;
        let s = (1.0 - (r2 + ddx * ddx) * inv_h2).max(0.0);
        *v += w * (s * s * s);
    }
}

/// Adds the kernels of the particles within `h` of a block, whose first node sits at `p0`,
/// to its `field` of `(B + 1)^3` nodes. The same code is compiled twice: for the baseline
/// target and with AVX2 (wider vectors for the rows of [`splat_row`]), the latter chosen at
/// run time where the processor has it; both do the same arithmetic in the same order, so
/// the field is the same bit for bit.
pub(crate) fn splat_block(buckets: &Buckets, p0: Vec3, dx: f32, h: f32, field: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2, checked just above.
        return unsafe { splat_block_avx2(buckets, p0, dx, h, field) };
    }
    splat_block_body(buckets, p0, dx, h, field)
}

/// [`splat_block`] with AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn splat_block_avx2(buckets: &Buckets, p0: Vec3, dx: f32, h: f32, field: &mut [f32]) {
    splat_block_body(buckets, p0, dx, h, field)
}

/// The body of [`splat_block`], inlined into each of its two compilations.
#[inline(always)]
fn splat_block_body(buckets: &Buckets, p0: Vec3, dx: f32, h: f32, field: &mut [f32]) {
    let (reach, inv_h2) = (h / dx, 1.0 / (h * h));
    let ext = Vec3::splat(B as f32 * dx);
    for &(p, w, _) in buckets.runs(p0 - Vec3::splat(h), p0 + ext + Vec3::splat(h)).flatten() {
        let q = (p - p0) / dx;
        let lo = (q - Vec3::splat(reach)).to_array().map(|v| ceil_i(v).max(0));
        let hi = (q + Vec3::splat(reach)).to_array().map(|v| floor_i(v).min(B));
        if lo[0] > hi[0] {
            continue;
        }
        // A run of nodes of a length known at compile time, without branches, so
        // that the compiler vectorises it (faster than the exact nodes within reach
        // with their bounds): WINDOW or WIDE nodes from the first within reach where
        // the reach fits in them, else the block's whole row. Nodes outside the
        // support add zero.
        let span = hi[0] - lo[0];
        let window = (span < WIDE as i64).then(|| (span < WINDOW as i64, lo[0] as usize));
        for k in lo[2]..=hi[2] {
            let dz = (k as f32 - q.z) * dx;
            for j in lo[1]..=hi[1] {
                let dy = (j as f32 - q.y) * dx;
                let r2 = dz * dz + dy * dy;
                if r2 >= h * h {
                    continue;
                }
                let base = node_index(0, j, k);
                match window {
                    Some((true, lo)) => {
                        let start = lo.min(NB1 as usize - WINDOW);
                        splat_row::<WINDOW>(&mut field[base + start..base + start + WINDOW], start, q.x, dx, r2, inv_h2, w)
                    }
                    Some((false, lo)) => {
                        let start = lo.min(NB1 as usize - WIDE);
                        splat_row::<WIDE>(&mut field[base + start..base + start + WIDE], start, q.x, dx, r2, inv_h2, w)
                    }
                    None => splat_row::<{ NB1 as usize }>(&mut field[base..base + NB1 as usize], 0, q.x, dx, r2, inv_h2, w),
                }
            }
        }
    }
}
