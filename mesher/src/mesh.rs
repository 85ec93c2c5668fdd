//! An indexed triangle mesh and the checks the tests and the stage summary use.

use std::collections::HashMap;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// An indexed triangle mesh. Triangles wind counter-clockwise seen from outside the water,
/// so that face normals point out of it; `normals` are per-vertex unit normals.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (m).
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// A UV sphere of radius `r` (m) about `c` with `nu` x `nv` quads and exact normals,
    /// wound outwards (for tests and examples).
    pub fn uv_sphere(c: Vec3, r: f32, nu: u32, nv: u32) -> Self {
        let mut m = Mesh::default();
        for j in 0..=nv {
            for i in 0..nu {
                let (th, ph) = (std::f32::consts::PI * j as f32 / nv as f32, std::f32::consts::TAU * i as f32 / nu as f32);
                let n = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
                m.positions.push(c + n * r);
                m.normals.push(n);
            }
        }
        for j in 0..nv {
            for i in 0..nu {
                let (a, b) = (j * nu + i, j * nu + (i + 1) % nu);
                m.triangles.push([a, a + nu, b]);
                m.triangles.push([b, a + nu, b + nu]);
            }
        }
        m
    }

    /// The closed box from `lo` to `hi` (m), flat-shaded, wound outwards.
    pub fn cuboid(lo: Vec3, hi: Vec3) -> Self {
        let c: Vec<Vec3> = (0..8)
            .map(|k| Vec3::new(if k & 1 == 0 { lo.x } else { hi.x }, if k & 2 == 0 { lo.y } else { hi.y }, if k & 4 == 0 { lo.z } else { hi.z }))
            .collect();
        let mut m = Mesh::default();
        for f in [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]] {
            let base = m.positions.len() as u32;
            let n = (c[f[1]] - c[f[0]]).cross(c[f[2]] - c[f[0]]).normalize();
            for &k in &f {
                m.positions.push(c[k]);
                m.normals.push(n);
            }
            m.triangles.push([base, base + 1, base + 2]);
            m.triangles.push([base, base + 2, base + 3]);
        }
        m
    }

    /// Area-weighted vertex normals of the triangles `triangles` over `positions`, wound
    /// outwards (the geometry's own normals, whatever normals a mesh carries).
    pub fn face_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
        // The faces' vectors in parallel, then summed at the corners in the triangles'
        // order (the same sums at any thread count).
        let faces: Vec<Vec3> = triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                (b - a).cross(c - a)
            })
            .collect();
        let mut n = vec![Vec3::ZERO; positions.len()];
        for (t, f) in triangles.iter().zip(&faces) {
            for &i in t {
                n[i as usize] += *f;
            }
        }
        n.into_par_iter().map(|v| v.normalize_or_zero()).collect()
    }

    /// Total area (m^2).
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Enclosed volume (m^3) by the divergence theorem; positive when the mesh is closed
    /// and wound outwards.
    pub fn volume(&self) -> f64 {
        // Each triangle's term in parallel, summed in order (the same sum at any thread count).
        let terms: Vec<f64> = self
            .triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .collect();
        terms.iter().sum()
    }

    /// Undirected edges used by other than exactly two triangles (0 for a closed
    /// manifold mesh).
    pub fn open_edges(&self) -> usize {
        let mut count: HashMap<(u32, u32), u32> = HashMap::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        count.values().filter(|&&c| c != 2).count()
    }

    /// Axis-aligned bounds (m), or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(self.positions.iter().fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))))
    }

    /// Distances (m) at which the ray from `o` along `dir` crosses the mesh, nearest first
    /// (Moller & Trumbore 1997, by brute force: for checks, not for rendering).
    pub fn ray_hits(&self, o: Vec3, dir: Vec3) -> Vec<f32> {
        let mut t_all = Vec::new();
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let (e1, e2) = (b - a, c - a);
            let p = dir.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-14 {
                continue;
            }
            let s = o - a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = dir.dot(q) / det;
            let t = e2.dot(q) / det;
            if (0.0..=1.0).contains(&u) && v >= 0.0 && u + v <= 1.0 && t > 0.0 {
                t_all.push(t);
            }
        }
        t_all.sort_by(f32::total_cmp);
        t_all
    }

    /// Whether a dome over `centre` is sealed: every ray from `centre` up through the upper
    /// hemisphere to `max_theta_deg` from the vertical crosses the mesh at least twice (its
    /// inside and outside). Rays avoid the lattice's symmetry planes. Returns the thinnest
    /// crossing (m) too, `None` if some ray got through.
    pub fn dome_sealed(&self, centre: Vec3, max_theta_deg: f32) -> Option<(f32, f32)> {
        let (mut thin, mut thick) = (f32::MAX, 0.0f32);
        for it in 0..8 {
            for ip in 0..16 {
                let theta = (5.3 + (max_theta_deg - 5.3) * it as f32 / 7.0).to_radians();
                let phi = std::f32::consts::TAU * (ip as f32 + 0.37) / 16.0;
                let d = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let t = self.ray_hits(centre, d);
                if t.len() < 2 {
                    return None;
                }
                thin = thin.min(t[1] - t[0]);
                thick = thick.max(t[1] - t[0]);
            }
        }
        Some((thin, thick))
    }

    /// Mean of the vertices (m), for tests and camera framing.
    pub fn centroid(&self) -> DVec3 {
        let s: DVec3 = self.positions.iter().map(|p| p.as_dvec3()).sum();
        s / self.positions.len().max(1) as f64
    }
}
