//! An indexed triangle mesh and the checks the tests and the stage summary use.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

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
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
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
