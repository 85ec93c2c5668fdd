//! The spray's drops as closed spheres of their own diameter: an icosahedron subdivided
//! twice (320 triangles, within 1.3% of the sphere's radius everywhere), so that a drop a
//! few pixels across renders as a round drop and a Blender or ParaView user gets it as one.

use glam::Vec3;

use crate::Mesh;

/// The unit icosphere: the icosahedron's faces split into four, `levels` times, the new
/// vertices pushed onto the sphere; wound outwards.
fn unit_sphere(levels: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        [-1.0, t, 0.0], [1.0, t, 0.0], [-1.0, -t, 0.0], [1.0, -t, 0.0],
        [0.0, -1.0, t], [0.0, 1.0, t], [0.0, -1.0, -t], [0.0, 1.0, -t],
        [t, 0.0, -1.0], [t, 0.0, 1.0], [-t, 0.0, -1.0], [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::from_array(*p).normalize())
    .collect();
    let mut f: Vec<[u32; 3]> = vec![
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ];
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut split = |a: u32, b: u32, v: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                v.push(((v[a as usize] + v[b as usize]) * 0.5).normalize());
                v.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(4 * f.len());
        for [a, b, c] in f {
            let (ab, bc, ca) = (split(a, b, &mut v), split(b, c, &mut v), split(c, a, &mut v));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = next;
    }
    (v, f)
}

/// Closed spheres of diameters `diameters` (m) about `centres` (m), with exact normals.
pub fn spheres(centres: &[Vec3], diameters: &[f32]) -> Mesh {
    let (v, f) = unit_sphere(2);
    let mut m = Mesh::default();
    for (&c, &d) in centres.iter().zip(diameters) {
        let base = m.positions.len() as u32;
        m.positions.extend(v.iter().map(|&n| c + n * (0.5 * d)));
        m.normals.extend(v.iter().copied());
        m.triangles.extend(f.iter().map(|t| t.map(|k| k + base)));
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each drop is a closed sphere of its diameter: every edge shared by two faces, the
    /// enclosed volume within 4% of `pi d^3 / 6` (the subdivided icosahedron's inscribed
    /// polyhedron), faces wound outwards.
    #[test]
    fn drops_are_closed_spheres_of_their_diameter() {
        let (c, d) = ([Vec3::new(0.01, 0.0, 0.02), Vec3::ZERO], [3e-4f32, 1e-4]);
        let m = spheres(&c, &d);
        assert_eq!(m.triangles.len(), 2 * 320);
        let mut edges = std::collections::HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                *edges.entry((t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))).or_insert(0) += 1;
            }
        }
        assert!(edges.values().all(|&n| n == 2), "every edge is shared by two faces");
        for (s, (&c, &d)) in c.iter().zip(&d).enumerate() {
            let vol: f32 = m.triangles[s * 320..(s + 1) * 320]
                .iter()
                .map(|t| {
                    let [a, b, e] = t.map(|k| m.positions[k as usize] - c);
                    a.dot(b.cross(e)) / 6.0
                })
                .sum();
            let want = std::f32::consts::PI * d * d * d / 6.0;
            assert!(vol > 0.0 && (vol / want - 1.0).abs() < 0.04, "{vol} vs {want}");
        }
    }
}
