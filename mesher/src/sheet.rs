//! A thin film as a sheet: the mid-surface through its particles, an open surface to be
//! drawn as a film of its real thickness (the renderer's thin slab), not as water a kernel
//! wide.
//!
//! A film of tens of micrometres stands in the simulation as one layer of particles (or a
//! band a lattice spacing wide, where the lattice cuts a curved cap). Its mid-surface is the
//! zero set of a smooth signed distance to spheres fitted about the particles (an implicit
//! surface after Hoppe, DeRose, Duchamp, McDonald & Stuetzle 1992, "Surface reconstruction
//! from unorganized points", SIGGRAPH '92, with the algebraic spheres of Guennebaud & Gross
//! 2007, "Algebraic point set surfaces", SIGGRAPH '07, in place of their planes):
//!
//! 1. each particle's plane: the centroid and the least-variance axis (PCA) of the film
//!    particles within `reach` of it, weighted `(1 - (d / reach)^2)^3`;
//! 2. the normals made to agree, each turned the way of the neighbour it is most parallel
//!    to (Hoppe et al.'s spanning tree, from the highest particle, whose normal points up),
//!    then averaged over their neighbours; a sheet has no inside, so which way they agree
//!    does not matter;
//! 3. each particle's sphere, fitted to the particles and normals within `fit` of it
//!    ([`SphereFit`]): its curvature from how the normals turn, its offset from the points;
//!    a sphere is held exactly at any `fit`, so a wide one takes the lattice's steps out of
//!    a bubble's cap without flattening it;
//! 4. on a grid of spacing `dx`, `phi(x) = sum_j w_j d_j(x) / sum_j w_j`, `d_j` the signed
//!    distance from `x` to particle j's sphere, over the particles within `reach` of `x`
//!    (weights as above), defined where the weights sum to at least [`MIN_WEIGHT`] of a
//!    particle's own (near the film, not beyond its edge);
//! 5. marching cubes on `phi = 0` in the cells whose eight corners are defined: an open,
//!    welded sheet that ends at the film's edge and at the water line.
//!
//! Normals are the field's gradient direction, taken from the faces.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use glam::{DVec3, I64Vec3, Mat3, Vec3};
use rayon::prelude::*;

use crate::marching_cubes::{case_triangles, EDGE_CORNER};
use crate::mesh::Mesh;

/// Weight sum, against a particle's own weight (1 at its centre), below which the field is
/// undefined: beyond the film's edge by more than about half the reach.
const MIN_WEIGHT: f32 = 0.5;

/// Passes of the normals' averaging over their neighbours: on bubble_video's cap, 3 take the
/// sheet from 69 to 46 um RMS off its sphere and its folds (faces more than 25 degrees off
/// it) from 9% of its area to 1%; more tilt the normals near the sheet's edge.
const NORMAL_PASSES: usize = 3;

/// An algebraic sphere `s(x) = u0 + u_l . x + u4 |x|^2` fitted to weighted points and their
/// unit normals, after Guennebaud & Gross 2007 ("Algebraic point set surfaces", SIGGRAPH
/// '07, section 4.2): its gradient matched to the normals in least squares, which gives
/// `u4` and `u_l`, then `u0` so that it vanishes at the points on average. A sphere is
/// fitted exactly, so a curved film is not pulled inside its chord as by planes. The
/// points are relative to the particle the fit is about; sums in f64.
#[derive(Default)]
struct SphereFit {
    points: Vec<(DVec3, DVec3, f64)>,
}

impl SphereFit {
    fn add(&mut self, p: Vec3, n: Vec3, w: f32) {
        self.points.push((p.as_dvec3(), n.as_dvec3(), w as f64));
    }

    fn sphere(&self) -> Sphere {
        let sw: f64 = self.points.iter().map(|q| q.2).sum();
        let pm = self.points.iter().map(|q| q.2 * q.0).sum::<DVec3>() / sw;
        let nm = self.points.iter().map(|q| q.2 * q.1).sum::<DVec3>() / sw;
        // The curvature from how the normals turn along the surface: each point's offset
        // from the centroid in its own tangent plane, against its normal's offset from
        // the mean normal. On a sphere of radius R this is 1/R whatever the points'
        // scatter across it, which the full offsets (Guennebaud & Gross' own fit) would
        // read as flatness.
        let (mut num, mut den) = (0.0, 0.0);
        for &(p, n, w) in &self.points {
            let d = p - pm;
            let t = d - d.dot(n) * n;
            num += w * t.dot(n - nm);
            den += w * t.length_squared();
        }
        let u4 = if den > 0.0 { 0.5 * num / den } else { 0.0 };
        let ul = nm - 2.0 * u4 * pm;
        let spp = self.points.iter().map(|q| q.2 * q.0.length_squared()).sum::<f64>() / sw;
        let u0 = -(ul.dot(pm) + u4 * spp);
        Sphere { u0, ul, u4 }
    }
}

/// An algebraic sphere `s(x) = u0 + u_l . x + u4 |x|^2` about a point (m, relative to it).
#[derive(Clone, Copy)]
struct Sphere {
    u0: f64,
    ul: DVec3,
    u4: f64,
}

impl Sphere {
    /// The signed distance from `p` to the sphere (or plane), positive on the side its
    /// normals point to: with the sphere written about `p`, `s(p) / (|g|/2 + sqrt(|g|^2/4 -
    /// s(p) u4))` for `g` its gradient at `p`, which is `|p - C| - r` for the sphere of
    /// centre `C` and radius `r` and tends to the plane's distance as `u4 -> 0`, without
    /// cancellation.
    fn distance(&self, p: DVec3) -> f64 {
        let s = self.u0 + self.ul.dot(p) + self.u4 * p.length_squared();
        let half = 0.5 * (self.ul + 2.0 * self.u4 * p).length();
        let disc = half * half - s * self.u4;
        if disc > 0.0 { s / (half + disc.sqrt()) } else { s / (2.0 * half).max(1e-30) }
    }
}

/// Particles bucketed by cells of side `reach`.
struct Near {
    origin: Vec3,
    inv: f32,
    cells: HashMap<(i32, i32, i32), Vec<u32>>,
}

impl Near {
    fn new(points: &[Vec3], reach: f32) -> Self {
        let origin = points.iter().fold(Vec3::splat(f32::MAX), |a, p| a.min(*p));
        let mut cells: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
        let inv = 1.0 / reach;
        for (i, p) in points.iter().enumerate() {
            let c = ((*p - origin) * inv).floor();
            cells.entry((c.x as i32, c.y as i32, c.z as i32)).or_default().push(i as u32);
        }
        Self { origin, inv, cells }
    }

    /// Every point index within the cells around `x` (a superset of those within reach),
    /// in a fixed order.
    fn around(&self, x: Vec3, mut f: impl FnMut(usize)) {
        let c = ((x - self.origin) * self.inv).floor();
        let (cx, cy, cz) = (c.x as i32, c.y as i32, c.z as i32);
        for z in cz - 1..=cz + 1 {
            for y in cy - 1..=cy + 1 {
                for xx in cx - 1..=cx + 1 {
                    if let Some(v) = self.cells.get(&(xx, y, z)) {
                        v.iter().for_each(|&i| f(i as usize));
                    }
                }
            }
        }
    }
}

#[inline]
fn weight(d2: f32, reach2: f32) -> f32 {
    let s = (1.0 - d2 / reach2).max(0.0);
    s * s * s
}

/// The least-variance axis of the symmetric `c` (its smallest eigenvector), by inverse
/// power iteration on `c + eps I`.
fn least_axis(c: Mat3) -> Vec3 {
    let scale = c.x_axis.x + c.y_axis.y + c.z_axis.z;
    let shifted = c + Mat3::from_diagonal(Vec3::splat(1e-6 * scale.max(1e-30)));
    if shifted.determinant().abs() < 1e-30 {
        return Vec3::Z;
    }
    let inv = shifted.inverse();
    let mut v = Vec3::new(0.577, 0.577, 0.577);
    for _ in 0..24 {
        v = (inv * v).normalize_or(Vec3::Z);
    }
    v
}

/// The mid-surface of the film particles at `points` (m): normals from the neighbours
/// within `reach` (m), spheres fitted over `fit` (m), marching cubes at cells of `dx` (m).
/// Empty for fewer than 3 points.
pub fn sheet(points: &[Vec3], reach: f32, fit: f32, dx: f32) -> Mesh {
    if points.len() < 3 {
        return Mesh::default();
    }
    let near = Near::new(points, reach);
    let r2 = reach * reach;
    // 1. Each particle's plane normal: the least-variance axis of its neighbourhood about
    // the neighbourhood's centroid.
    let mut normal: Vec<Vec3> = points
        .par_iter()
        .map(|&x| {
            let (mut sw, mut sx) = (0.0f32, Vec3::ZERO);
            let mut nb: Vec<(Vec3, f32)> = Vec::with_capacity(32);
            near.around(x, |j| {
                let w = weight(points[j].distance_squared(x), r2);
                if w > 0.0 {
                    sw += w;
                    sx += w * points[j];
                    nb.push((points[j], w));
                }
            });
            let c = sx / sw;
            let mut cov = Mat3::ZERO;
            for (p, w) in nb {
                let d = p - c;
                cov += Mat3::from_cols(d * d.x, d * d.y, d * d.z) * w;
            }
            least_axis(cov)
        })
        .collect();
    // 2. Normals made to agree along the most parallel pairs first (Prim's tree on the
    // cost 1 - |n_i . n_j|, Hoppe et al. 1992, section 3.3), each connected part from its
    // highest particle, turned up; then each normal averaged with its neighbours' (weights
    // as the planes'), which takes the lattice's noise out of the planes' tilt.
    let mut seen = vec![false; points.len()];
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[b].z.total_cmp(&points[a].z).then(a.cmp(&b)));
    let mut heap: BinaryHeap<(u32, Reverse<usize>, usize)> = BinaryHeap::new();
    let push = |heap: &mut BinaryHeap<(u32, Reverse<usize>, usize)>, normal: &[Vec3], seen: &[bool], i: usize| {
        let (xi, ni) = (points[i], normal[i]);
        near.around(xi, |j| {
            if !seen[j] && points[j].distance_squared(xi) < r2 {
                // |cos| in fixed point, so that the order is total and the same everywhere.
                heap.push(((ni.dot(normal[j]).abs() * 1e6) as u32, Reverse(j), i));
            }
        });
    };
    for &start in &order {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        if normal[start].z < 0.0 {
            normal[start] = -normal[start];
        }
        push(&mut heap, &normal, &seen, start);
        while let Some((_, Reverse(j), from)) = heap.pop() {
            if seen[j] {
                continue;
            }
            seen[j] = true;
            if normal[j].dot(normal[from]) < 0.0 {
                normal[j] = -normal[j];
            }
            push(&mut heap, &normal, &seen, j);
        }
    }
    for _ in 0..NORMAL_PASSES {
        normal = points
            .par_iter()
            .enumerate()
            .map(|(i, &x)| {
                let mut sum = Vec3::ZERO;
                near.around(x, |j| sum += weight(points[j].distance_squared(x), r2) * normal[j]);
                sum.normalize_or(normal[i])
            })
            .collect();
    }
    // 3. The signed distance on the grid's nodes near the film: at each node `y`, the
    // algebraic sphere fitted to the particles within reach of it (weights centred on `y`),
    // its signed distance at `y`.
    let (lo, hi) = points.iter().fold((points[0], points[0]), |(a, b), p| (a.min(*p), b.max(*p)));
    let origin = ((lo - Vec3::splat(reach)) / dx).floor() * dx;
    let n = (((hi + Vec3::splat(reach)) - origin) / dx).ceil().as_ivec3() + 1;
    let (nx, ny, nz) = (n.x as usize, n.y as usize, n.z as usize);
    let node = |i: usize, j: usize, k: usize| origin + Vec3::new(i as f32, j as f32, k as f32) * dx;
    // Each particle's sphere, fitted over `fit` about it.
    let wide = Near::new(points, fit);
    let f2 = fit * fit;
    let spheres: Vec<Sphere> = points
        .par_iter()
        .map(|&x| {
            let mut sf = SphereFit::default();
            wide.around(x, |j| {
                let d = points[j] - x;
                let w = weight(d.length_squared(), f2);
                if w > 0.0 {
                    sf.add(d, normal[j], w);
                }
            });
            sf.sphere()
        })
        .collect();
    // Splatted: each particle adds its weight and its weighted distance to its sphere to
    // the nodes within reach of it. A plane of nodes at a time in parallel, each taking the
    // particles in their order, so that every node sums in the same order at any thread
    // count.
    let mut sums = vec![(0.0f32, 0.0f64); nx * ny * nz];
    let span = (reach / dx).ceil() as i64;
    let cell: Vec<I64Vec3> = points.iter().map(|x| ((*x - origin) / dx).round().as_i64vec3()).collect();
    sums.par_chunks_mut(nx * ny).enumerate().for_each(|(k, plane)| {
        let k = k as i64;
        for ((x, sphere), q) in points.iter().zip(&spheres).zip(&cell) {
            if (q.z - k).abs() > span {
                continue;
            }
            for j in (q.y - span).max(0)..=(q.y + span).min(ny as i64 - 1) {
                for i in (q.x - span).max(0)..=(q.x + span).min(nx as i64 - 1) {
                    let y = node(i as usize, j as usize, k as usize);
                    let w = weight(x.distance_squared(y), r2);
                    if w > 0.0 {
                        let s = &mut plane[i as usize + nx * j as usize];
                        s.0 += w;
                        s.1 += w as f64 * sphere.distance((y - *x).as_dvec3());
                    }
                }
            }
        }
    });
    let phi: Vec<Option<f32>> = sums.into_iter().map(|(sw, sd)| (sw >= MIN_WEIGHT).then(|| (sd / sw as f64) as f32)).collect();
    // 4. Marching cubes on phi = 0 where a cell's corners are all defined; one vertex per
    // crossed edge, keyed by (its first node, its axis).
    let at = |i: usize, j: usize, k: usize| phi[i + nx * (j + ny * k)];
    let mut mesh = Mesh::default();
    let mut vertex: HashMap<(usize, u8), u32> = HashMap::new();
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let mut v = [0.0f32; 8];
                let mut ok = true;
                for (c, slot) in v.iter_mut().enumerate() {
                    match at(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)) {
                        Some(f) => *slot = f,
                        None => ok = false,
                    }
                }
                if !ok {
                    continue;
                }
                let case = (0..8).fold(0u8, |m, c| if v[c] >= 0.0 { m | 1 << c } else { m });
                for tri in case_triangles(case) {
                    let mut ids = [0u32; 3];
                    for (slot, &e) in ids.iter_mut().zip(tri) {
                        let c0 = EDGE_CORNER[e as usize] as usize;
                        let axis = e / 4;
                        let c1 = c0 | 1 << axis;
                        let (a, b) = ((i + (c0 & 1), j + (c0 >> 1 & 1), k + (c0 >> 2 & 1)), (i + (c1 & 1), j + (c1 >> 1 & 1), k + (c1 >> 2 & 1)));
                        let key = (a.0 + nx * (a.1 + ny * a.2), axis);
                        *slot = *vertex.entry(key).or_insert_with(|| {
                            let (fa, fb) = (v[c0], v[c1]);
                            let t = (fa / (fa - fb)).clamp(0.0, 1.0);
                            mesh.positions.push(node(a.0, a.1, a.2).lerp(node(b.0, b.1, b.2), t));
                            (mesh.positions.len() - 1) as u32
                        });
                    }
                    mesh.triangles.push(ids);
                }
            }
        }
    }
    mesh.normals = Mesh::face_normals(&mesh.positions, &mesh.triangles);
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::roughness;

    /// The film of a cap as the simulation lays it out: the sites of a cubic lattice of
    /// spacing `l0` within half a spacing of a sphere of radius `r` about `c`, above `z0`.
    fn lattice_cap(l0: f32, c: Vec3, r: f32, z0: f32) -> Vec<Vec3> {
        let n = (r / l0).ceil() as i32 + 2;
        let mut v = Vec::new();
        for k in -n..=n {
            for j in -n..=n {
                for i in -n..=n {
                    let x = Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * l0;
                    if (x.distance(c) - r).abs() <= 0.5 * l0 && x.z > z0 {
                        v.push(x);
                    }
                }
            }
        }
        v
    }

    /// A lattice band 1 l0 wide about a sphere of 14 l0 (the film of bubble_video's cap,
    /// which lies 0.53 l0 RMS off its sphere): the sheet is one open surface at the band's
    /// middle, without folds, off the sphere by 6% of the band's own scatter at most with
    /// spheres fitted over 12 l0, and by under a quarter of what spheres fitted over the
    /// normals' 2.5 l0 leave (the lattice's steps are wider than that); the same sites moved
    /// onto the sphere give a sheet within 10 um of it.
    #[test]
    fn a_lattice_band_gives_a_smooth_spherical_sheet() {
        let l0 = 1e-3f32;
        let c = Vec3::new(0.0, 0.0, -2e-3);
        let pts = lattice_cap(l0, c, 14e-3, 3e-3);
        let off: f32 = (pts.iter().map(|p| (p.distance(c) - 14e-3).powi(2)).sum::<f32>() / pts.len() as f32).sqrt();
        assert!(off > 0.25 * l0, "the band is {off} m RMS off its sphere");
        let m = sheet(&pts, 2.5 * l0, 12.0 * l0, 0.5 * l0);
        assert!(m.triangles.len() > 1000);
        assert!(m.open_edges() > 0, "a sheet is open");
        let probe = roughness::Probe { axis: [0.0, 0.0], level: 0.0, pool_radii: [0.0, 0.0], pool_band: 0.0, dimple_radius: 1.0, profile_ring: 1.0, cap_above: 5e-3, cap_radius: 9e-3 };
        let cap = roughness::cap(&m, &probe, true).expect("a cap");
        let narrow = roughness::cap(&sheet(&pts, 2.5 * l0, 2.5 * l0, 0.5 * l0), &probe, true).expect("a cap");
        assert!(
            cap.rms < 0.06 * off as f64 && cap.rms < 0.25 * narrow.rms,
            "the sheet is {:.1} um RMS off its sphere (fitted over 2.5 l0: {:.1}), the band {:.1}",
            cap.rms * 1e6,
            narrow.rms * 1e6,
            off * 1e6
        );
        let above: Vec<f32> = m.positions.iter().filter(|p| p.z > 5e-3).map(|p| p.distance(c)).collect();
        let mean = above.iter().sum::<f32>() / above.len() as f32;
        assert!((mean - 14e-3).abs() < 0.1 * l0, "the sheet's mean radius {mean} m, the band's middle 0.014 m");
        // No fold: every face within 25 degrees of the sphere's radial direction.
        let folded = m.triangles.iter().filter(|t| {
            let [a, b, d] = t.map(|i| m.positions[i as usize]);
            let n = (b - a).cross(d - a).normalize_or_zero();
            n.dot(((a + b + d) / 3.0 - c).normalize()).abs() < 0.9
        });
        assert_eq!(folded.count(), 0, "faces folded off the sphere");
        let on: Vec<Vec3> = pts.iter().map(|p| c + (*p - c).normalize() * 14e-3).collect();
        let cap_on = roughness::cap(&sheet(&on, 2.5 * l0, 2.5 * l0, 0.5 * l0), &probe, true).expect("a cap");
        assert!(cap_on.rms < 10e-6 && (cap_on.radius - 14e-3).abs() < 10e-6, "{cap_on:?}");
        // One sheet: no vertex above another on the same vertical within 3 l0 of the axis.
        let inner: Vec<&Vec3> = m.positions.iter().filter(|p| p.truncate().length() < 3e-3).collect();
        let zs: Vec<f32> = inner.iter().map(|p| p.z).collect();
        let spread = zs.iter().cloned().fold(f32::MIN, f32::max) - zs.iter().cloned().fold(f32::MAX, f32::min);
        assert!(spread < 0.5 * l0, "vertices near the apex span {spread} m in height");
    }
}
