//! From particles to a welded triangle mesh: a smooth density field on a grid, then
//! marching cubes on its iso-surface.
//!
//! The field is a sum of compact kernels `k(q) = (1 - q^2)^3` (q = |x - x_j| / h), scaled
//! by the mean value that an infinite lattice of spacing `l0` gives, so that `iso = 0.5`
//! means half the interior density: on a flat layer the surface then lies about half a
//! spacing beyond the outermost particles, where the water's volume ends.

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::marching_cubes::{case_triangles, EDGE_CORNER};
use crate::mesh::Mesh;

/// Cells (or node rows) per parallel chunk: fixed, so results never depend on thread count.
const CHUNK: usize = 1024;

/// Surface reconstruction parameters; lengths in units of the particle spacing `l0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MeshParams {
    /// Marching-cubes cell size, in units of `l0`. Default 0.5.
    pub grid_spacing: f64,
    /// Kernel radius `h`, in units of `l0`. Default 2.0.
    pub kernel_radius: f64,
    /// Iso level as a fraction of the interior field value (dimensionless, 0..1).
    /// Default 0.5.
    pub iso: f64,
}

impl Default for MeshParams {
    fn default() -> Self {
        Self { grid_spacing: 0.5, kernel_radius: 2.0, iso: 0.5 }
    }
}

#[inline]
fn kernel(q2: f32) -> f32 {
    if q2 >= 1.0 {
        0.0
    } else {
        let s = 1.0 - q2;
        s * s * s
    }
}

/// Mean of the field over space for a lattice of spacing 1 and kernel radius `h`:
/// `h^3 * 4 pi * int_0^1 (1 - q^2)^3 q^2 dq = h^3 * 4 pi * 16/315`.
fn lattice_mean(h: f64) -> f64 {
    h.powi(3) * 4.0 * std::f64::consts::PI * 16.0 / 315.0
}

/// Particles bucketed by cells of size `h`.
struct Buckets {
    origin: Vec3,
    inv: f32,
    dims: [i32; 3],
    start: Vec<u32>,
    sorted: Vec<Vec3>,
}

impl Buckets {
    fn new(points: &[Vec3], lo: Vec3, hi: Vec3, h: f32) -> Self {
        let origin = lo - Vec3::splat(h);
        let inv = 1.0 / h;
        let ext = ((hi - origin) * inv).floor() + Vec3::splat(2.0);
        let dims = [ext.x as i32, ext.y as i32, ext.z as i32];
        let cell = |p: Vec3| {
            let c = ((p - origin) * inv).floor();
            (c.x as i32 + dims[0] * (c.y as i32 + dims[1] * c.z as i32)) as usize
        };
        let n = (dims[0] * dims[1] * dims[2]) as usize;
        let mut start = vec![0u32; n + 1];
        for p in points {
            start[cell(*p) + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![Vec3::ZERO; points.len()];
        for p in points {
            let c = cell(*p);
            sorted[fill[c] as usize] = *p;
            fill[c] += 1;
        }
        Self { origin, inv, dims, start, sorted }
    }

    /// Calls `f` with every particle in the 27 cells around `x`.
    #[inline]
    fn around(&self, x: Vec3, mut f: impl FnMut(Vec3)) {
        let c = ((x - self.origin) * self.inv).floor();
        let (cx, cy, cz) = (c.x as i32, c.y as i32, c.z as i32);
        for z in (cz - 1).max(0)..=(cz + 1).min(self.dims[2] - 1) {
            for y in (cy - 1).max(0)..=(cy + 1).min(self.dims[1] - 1) {
                let row = self.dims[0] * (y + self.dims[1] * z);
                let x0 = (row + (cx - 1).max(0)) as usize;
                let x1 = (row + (cx + 1).min(self.dims[0] - 1)) as usize;
                for p in &self.sorted[self.start[x0] as usize..self.start[x1 + 1] as usize] {
                    f(*p);
                }
            }
        }
    }
}

/// Reconstructs the surface of the particles at `points` (m), spaced `l0` (m) apart.
/// Returns an empty mesh for no particles.
pub fn reconstruct(points: &[Vec3], l0: f64, params: &MeshParams) -> Mesh {
    if points.is_empty() {
        return Mesh::default();
    }
    let h = (params.kernel_radius * l0) as f32;
    let dx = (params.grid_spacing * l0) as f32;
    let scale = 1.0 / (lattice_mean(params.kernel_radius) as f32);
    let iso = params.iso as f32;
    let (lo, hi) = points.iter().fold((points[0], points[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let buckets = Buckets::new(points, lo, hi, h);
    // Grid nodes cover the particles' bounds grown by h plus one cell, so the field is
    // below iso on the grid's border and the surface is closed.
    let origin = lo - Vec3::splat(h + dx);
    let ext = ((hi + Vec3::splat(h + dx) - origin) / dx).ceil();
    let (nx, ny, nz) = (ext.x as usize + 1, ext.y as usize + 1, ext.z as usize + 1);
    let node = |i: usize, j: usize, k: usize| origin + Vec3::new(i as f32, j as f32, k as f32) * dx;
    let inv_h2 = 1.0 / (h * h);

    // 1. The field at every node, gathered (no shared writes).
    let field: Vec<f32> = (0..nx * ny * nz)
        .into_par_iter()
        .with_min_len(CHUNK)
        .map(|n| {
            let x = node(n % nx, (n / nx) % ny, n / (nx * ny));
            let mut s = 0.0f32;
            buckets.around(x, |p| s += kernel(p.distance_squared(x) * inv_h2));
            s * scale
        })
        .collect();
    let at = |i: usize, j: usize, k: usize| field[i + nx * (j + ny * k)];

    // 2. One vertex per grid edge that the surface crosses, numbered in node order.
    let mut edge_vertex = vec![u32::MAX; 3 * nx * ny * nz];
    let mut seeds: Vec<(usize, u8)> = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let a = at(i, j, k) >= iso;
                let n = i + nx * (j + ny * k);
                for (axis, ok, (di, dj, dk)) in
                    [(0u8, i + 1 < nx, (1, 0, 0)), (1, j + 1 < ny, (0, 1, 0)), (2, k + 1 < nz, (0, 0, 1))]
                {
                    if ok && a != (at(i + di, j + dj, k + dk) >= iso) {
                        edge_vertex[3 * n + axis as usize] = seeds.len() as u32;
                        seeds.push((n, axis));
                    }
                }
            }
        }
    }
    let positions: Vec<Vec3> = seeds
        .par_iter()
        .map(|&(n, axis)| {
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            let d = [(1, 0, 0), (0, 1, 0), (0, 0, 1)][axis as usize];
            let (fa, fb) = (at(i, j, k), at(i + d.0, j + d.1, k + d.2));
            let t = ((iso - fa) / (fb - fa)).clamp(0.0, 1.0);
            node(i, j, k).lerp(node(i + d.0, j + d.1, k + d.2), t)
        })
        .collect();

    // 3. Triangles cell by cell, from the generated case table.
    let cells = (nx - 1) * (ny - 1) * (nz - 1);
    let chunks: Vec<Vec<[u32; 3]>> = (0..cells)
        .collect::<Vec<_>>()
        .par_chunks(CHUNK)
        .map(|chunk| {
            let mut out = Vec::new();
            for &c in chunk {
                let (i, j, k) = (c % (nx - 1), (c / (nx - 1)) % (ny - 1), c / ((nx - 1) * (ny - 1)));
                let mut case = 0u8;
                for corner in 0..8u8 {
                    let (a, b, d) = ((corner & 1) as usize, (corner >> 1 & 1) as usize, (corner >> 2 & 1) as usize);
                    if at(i + a, j + b, k + d) >= iso {
                        case |= 1 << corner;
                    }
                }
                for tri in case_triangles(case) {
                    out.push(tri.map(|e| {
                        let corner = EDGE_CORNER[e as usize];
                        let (a, b, d) = ((corner & 1) as usize, (corner >> 1 & 1) as usize, (corner >> 2 & 1) as usize);
                        let n = (i + a) + nx * ((j + b) + ny * (k + d));
                        edge_vertex[3 * n + (e / 4) as usize]
                    }));
                }
            }
            out
        })
        .collect();
    let triangles: Vec<[u32; 3]> = chunks.into_iter().flatten().collect();

    // 4. Normals: minus the field's gradient, evaluated exactly at each vertex.
    let normals: Vec<Vec3> = positions
        .par_iter()
        .map(|&x| {
            let mut g = Vec3::ZERO;
            buckets.around(x, |p| {
                let d = x - p;
                let q2 = d.length_squared() * inv_h2;
                if q2 < 1.0 {
                    let s = 1.0 - q2;
                    g += d * (-6.0 * s * s * inv_h2);
                }
            });
            (-g).normalize_or_zero()
        })
        .collect();
    Mesh { positions, normals, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(radius_in_l0: f64, l0: f64) -> Vec<Vec3> {
        let m = radius_in_l0.ceil() as i64 + 1;
        let mut v = Vec::new();
        for k in -m..=m {
            for j in -m..=m {
                for i in -m..=m {
                    let p = glam::DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * l0;
                    if p.length() <= radius_in_l0 * l0 {
                        v.push(p.as_vec3());
                    }
                }
            }
        }
        v
    }

    /// A lattice ball: closed, wound outwards, and its volume near the particles' volume
    /// (count x l0^3), with normals pointing away from the centre.
    #[test]
    fn ball_is_closed_outward_and_of_the_right_volume() {
        let l0 = 1e-3;
        let pts = ball(6.0, l0);
        let mesh = reconstruct(&pts, l0, &MeshParams::default());
        assert!(!mesh.triangles.is_empty());
        assert_eq!(mesh.open_edges(), 0, "mesh is not closed");
        let v_particles = pts.len() as f64 * l0.powi(3);
        let v = mesh.volume();
        assert!((v / v_particles - 1.0).abs() < 0.1, "volume {v} vs {v_particles}");
        for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
            assert!(p.normalize().dot(*n) > 0.5, "normal {n} at {p}");
        }
    }

    #[test]
    fn same_mesh_at_any_thread_count() {
        let l0 = 1e-3;
        let pts = ball(5.0, l0);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
        let a = one.install(|| reconstruct(&pts, l0, &MeshParams::default()));
        let b = three.install(|| reconstruct(&pts, l0, &MeshParams::default()));
        assert_eq!(a, b);
    }
}
