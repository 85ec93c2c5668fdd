//! The rim of a hole in a thin film, as a thread whose thickness follows the mass it
//! carries.
//!
//! A film of a few micrometres is far thinner than the particle spacing; the rim that
//! gathers it as the hole opens is a thread under a millimetre across (a 20 um film swept
//! over 15 mm gathers 0.3 mm^2 of water per unit length: a thread 0.6 mm across). Meshing its
//! particles into the water's density field would draw each as a lump of `l0^3` water. Here
//! each rim particle `i`, carrying the volume `V_i` (m^3, its mass over the water's
//! density), stands for a length `s_i` of thread: half of each link to its neighbours along
//! the rim. Its cross-section is `V_i / s_i`, so that the thread's volume is the rim's:
//! radius `a_i = sqrt(V_i / (pi s_i))`. A rim particle with no neighbour in reach is a drop:
//! a sphere of volume `V_i`.
//!
//! **Links.** The rim is a curve: each particle links to its nearest rim neighbour within
//! `link` and to the nearest one on its other side (the half-space away from the first),
//! so a thread that passes a particle links it both ways and its ends once.
//!
//! **Mesh.** Each link is a closed frustum (`SIDES` sides, radius `a_i` at one end and
//! `a_j` at the other, capped), each particle a sphere of radius `a_i` that rounds the
//! joint; every piece is closed and wound outwards, so the thread refracts as water does.

use glam::Vec3;

use crate::mesh::Mesh;

/// Sides of a link's frustum.
const SIDES: u32 = 8;

/// The thread through the rim particles at `points` (m), each carrying `volumes[i]`
/// (m^3), linked to neighbours within `link` (m).
pub fn thread(points: &[Vec3], volumes: &[f64], link: f32) -> Mesh {
    let n = points.len();
    let links = links(points, link);
    let mut length = vec![0.0f32; n];
    for &(i, j) in &links {
        let d = points[i].distance(points[j]);
        length[i] += 0.5 * d;
        length[j] += 0.5 * d;
    }
    let radius: Vec<f32> = (0..n)
        .map(|i| {
            let v = volumes[i].max(0.0) as f32;
            if length[i] > 0.0 {
                (v / (std::f32::consts::PI * length[i])).sqrt()
            } else {
                (3.0 * v / (4.0 * std::f32::consts::PI)).cbrt()
            }
        })
        .collect();
    let mut mesh = Mesh::default();
    for &(i, j) in &links {
        append(&mut mesh, frustum(points[i], radius[i], points[j], radius[j]));
    }
    for i in 0..n {
        if radius[i] > 0.0 {
            append(&mut mesh, sphere(points[i], radius[i]));
        }
    }
    mesh
}

/// The links `(i, j)`, `i < j`, each once, in a fixed order.
fn links(points: &[Vec3], link: f32) -> Vec<(usize, usize)> {
    let n = points.len();
    let mut out = Vec::new();
    for i in 0..n {
        let near = |accept: &dyn Fn(Vec3) -> bool| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| (j, points[j] - points[i]))
                .filter(|(_, d)| d.length() < link && accept(*d))
                .min_by(|a, b| a.1.length().total_cmp(&b.1.length()).then(a.0.cmp(&b.0)))
        };
        let Some((first, d1)) = near(&|_| true) else { continue };
        out.push((i.min(first), i.max(first)));
        if let Some((second, _)) = near(&|d| d.dot(d1) < 0.0) {
            out.push((i.min(second), i.max(second)));
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// Adds `other` to `mesh`.
pub fn append(mesh: &mut Mesh, other: Mesh) {
    let base = mesh.positions.len() as u32;
    mesh.positions.extend(other.positions);
    mesh.normals.extend(other.normals);
    mesh.triangles.extend(other.triangles.iter().map(|t| t.map(|k| k + base)));
}

/// A closed frustum from `a` (radius `ra`) to `b` (radius `rb`), capped at both ends (the
/// caps share the side's rings: the mesh is closed by index; their normals are the side's,
/// which on a thread a few pixels wide no one sees).
fn frustum(a: Vec3, ra: f32, b: Vec3, rb: f32) -> Mesh {
    let axis = (b - a).normalize_or_zero();
    let mut m = Mesh::default();
    if axis == Vec3::ZERO {
        return m;
    }
    let (u, v) = axis.any_orthonormal_pair();
    let tilt = (ra - rb) / a.distance(b);
    for k in 0..SIDES {
        let t = std::f32::consts::TAU * k as f32 / SIDES as f32;
        let e = u * t.cos() + v * t.sin();
        let nrm = (e + axis * tilt).normalize();
        m.positions.extend([a + e * ra, b + e * rb]);
        m.normals.extend([nrm, nrm]);
    }
    let (ca, cb) = (2 * SIDES, 2 * SIDES + 1);
    m.positions.extend([a, b]);
    m.normals.extend([-axis, axis]);
    for k in 0..SIDES {
        let (p, q) = (2 * k, 2 * ((k + 1) % SIDES));
        m.triangles.extend([[p, q, p + 1], [q, q + 1, p + 1], [ca, q, p], [cb, p + 1, q + 1]]);
    }
    m
}

/// A closed sphere of radius `r` about `c`: an octahedron split once, its vertices pushed
/// onto the sphere (18 vertices, 32 triangles), wound outwards.
fn sphere(c: Vec3, r: f32) -> Mesh {
    let corners = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    let faces = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
    let mut dirs: Vec<Vec3> = corners.to_vec();
    let mut mid = std::collections::BTreeMap::new();
    let mut middle = |a: u32, b: u32, dirs: &mut Vec<Vec3>| {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            dirs.push((dirs[a as usize] + dirs[b as usize]).normalize());
            dirs.len() as u32 - 1
        })
    };
    let mut triangles = Vec::new();
    for [a, b, d] in faces {
        let (ab, bd, da) = (middle(a, b, &mut dirs), middle(b, d, &mut dirs), middle(d, a, &mut dirs));
        triangles.extend([[a, ab, da], [ab, b, bd], [da, bd, d], [ab, bd, da]]);
    }
    Mesh { positions: dirs.iter().map(|n| c + *n * r).collect(), normals: dirs, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_rim_is_a_tube_of_its_volume() {
        // 21 particles 1 mm apart, each 0.3 mm^3: a thread of 0.3 mm^2 cross-section,
        // radius sqrt(0.3 / pi) = 0.309 mm.
        let points: Vec<Vec3> = (0..21).map(|k| Vec3::new(k as f32 * 1e-3, 0.0, 0.0)).collect();
        let m = thread(&points, &[3e-10; 21], 2.5e-3);
        assert_eq!(m.open_edges(), 0);
        let (lo, hi) = m.bounds().unwrap();
        let a = (0.3f32 / std::f32::consts::PI).sqrt() * 1e-3;
        // The ends' particles stand for half a link: a thicker tip, sqrt(2) a.
        assert!((hi.y - 2f32.sqrt() * a).abs() < 0.02 * a, "thread's half-width {} m against {} m", hi.y, 2f32.sqrt() * a);
        let mid = m.positions.iter().filter(|p| (p.x - 10e-3).abs() < 0.2e-3).map(|p| p.y.abs()).fold(0.0f32, f32::max);
        assert!((mid - a).abs() < 0.02 * a, "radius {mid} m against {a} m");
        assert!(hi.x > 20e-3 && lo.x < 0.0);
    }

    #[test]
    fn a_rim_curve_links_each_particle_to_two_neighbours() {
        let points: Vec<Vec3> = (0..24).map(|k| {
            let t = std::f32::consts::TAU * k as f32 / 24.0;
            Vec3::new(t.cos(), t.sin(), 0.0) * 4e-3
        }).collect();
        let l = links(&points, 2e-3);
        assert_eq!(l.len(), 24, "a closed ring of 24 has 24 links: {l:?}");
        let mut degree = [0; 24];
        for (i, j) in l {
            degree[i] += 1;
            degree[j] += 1;
        }
        assert!(degree.iter().all(|&d| d == 2), "{degree:?}");
    }

    #[test]
    fn a_lone_rim_particle_is_a_drop_of_its_volume() {
        let v = 4.0 / 3.0 * std::f64::consts::PI * (0.5e-3f64).powi(3);
        let m = thread(&[Vec3::ZERO], &[v], 2e-3);
        let (lo, hi) = m.bounds().unwrap();
        assert!(((hi.z - lo.z) - 1e-3).abs() < 1e-6, "drop {} m across", hi.z - lo.z);
    }
}
