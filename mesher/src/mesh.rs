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

    /// Mean of the vertices (m), for tests and camera framing.
    pub fn centroid(&self) -> DVec3 {
        let s: DVec3 = self.positions.iter().map(|p| p.as_dvec3()).sum();
        s / self.positions.len().max(1) as f64
    }
}
