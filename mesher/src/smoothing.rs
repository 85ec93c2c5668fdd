//! Smoothing a mesh made by marching cubes, and holding it to a volume.
//!
//! - [`laplacian`]: Laplacian smoothing with per-vertex weights (Loschner, Bottcher, Jeske &
//!   Bender 2023, "Weighted Laplacian smoothing for surface reconstruction of particle-based
//!   fluids"), the weights chosen by [`crate::reconstruct`] from the particles about each
//!   vertex;
//! - [`taubin`]: Taubin's lambda|mu smoothing (Taubin 1995, SIGGRAPH '95), which keeps the
//!   volume but passes the long wavelengths;
//! - [`keep_volume`]: the offset along the normals that restores a volume, each vertex in
//!   proportion to its weight.
//!
//! All use umbrella (uniform) weights over the mesh's edges ([`vertex_neighbours`]) and run
//! in parallel with the same result at any thread count (each pass reads one buffer and
//! writes the other).

use glam::{Vec3, Vec3A};
use rayon::prelude::*;

use crate::mesh::Mesh;

/// Moves each vertex `i` along its normal by `weights[i] d`, with the one distance `d`
/// that makes the mesh enclose `target` (m^3): `(target - V) / sum_i weights[i] A_i` for
/// the mesh's volume `V` and the vertices' areas `A_i` (a third of their triangles'), twice
/// (the area changes with the offset). What the smoothing left alone (weight 0) stays.
pub(crate) fn keep_volume(mesh: &mut Mesh, weights: &[f32], target: f64) {
    for _ in 0..2 {
        // Each triangle's third of its area and its term of the volume (as
        // [`Mesh::volume`]) in parallel, then added up in the triangles' order.
        let terms: Vec<(f64, f64)> = mesh
            .triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
                ((b - a).cross(c - a).length() / 6.0, a.dot(b.cross(c)) / 6.0)
            })
            .collect();
        let mut area = vec![0.0f64; mesh.positions.len()];
        let mut v = 0.0f64;
        for (t, (third, volume)) in mesh.triangles.iter().zip(&terms) {
            t.iter().for_each(|&i| area[i as usize] += third);
            v += volume;
        }
        let weighted: f64 = area.iter().zip(weights).map(|(a, w)| a * *w as f64).sum();
        if weighted <= 0.0 || !v.is_finite() {
            return;
        }
        let d = ((target - v) / weighted) as f32;
        mesh.positions.par_iter_mut().zip(&mesh.normals).zip(weights).for_each(|((x, n), w)| *x += *n * (d * w));
        mesh.normals = Mesh::face_normals(&mesh.positions, &mesh.triangles);
    }
}

/// Each vertex's neighbours along the mesh's edges, in compressed rows: vertex `i`'s are
/// `adjacency[start[i]..start[i + 1]]`, in increasing order.
fn vertex_neighbours(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    // Each triangle gives each corner its two others: a neighbour once per shared
    // triangle, then each short row sorted and its repeats dropped.
    let mut count = vec![0u32; n + 1];
    for t in triangles {
        for &v in t {
            count[v as usize + 1] += 2;
        }
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let mut fill = count.clone();
    let mut all = vec![0u32; count[n] as usize];
    for t in triangles {
        for k in 0..3 {
            let v = t[k] as usize;
            all[fill[v] as usize] = t[(k + 1) % 3];
            all[fill[v] as usize + 1] = t[(k + 2) % 3];
            fill[v] += 2;
        }
    }
    let mut start = vec![0u32; n + 1];
    let mut adj = Vec::with_capacity(all.len() / 2 + n);
    for i in 0..n {
        let row = &mut all[count[i] as usize..count[i + 1] as usize];
        row.sort_unstable();
        let mut last = u32::MAX;
        for &v in row.iter() {
            if v != last {
                adj.push(v);
                last = v;
            }
        }
        start[i + 1] = adj.len() as u32;
    }
    (start, adj)
}

/// Laplacian smoothing with uniform (umbrella) neighbours, vertex `i` moved by `weights[i]`
/// (0..1) of the way to its neighbours' mean each pass.
///
/// The passes work on 16-byte vectors ([`Vec3A`], one SIMD register a vertex); each lane
/// does the same arithmetic in the same order as [`Vec3`] would.
pub(crate) fn laplacian(positions: &mut [Vec3], triangles: &[[u32; 3]], weights: &[f32], iterations: u32) {
    let (start, adj) = vertex_neighbours(positions.len(), triangles);
    let mut x: Vec<Vec3A> = positions.iter().map(|&p| p.into()).collect();
    let mut next = x.clone();
    for _ in 0..iterations {
        next.par_iter_mut().enumerate().for_each(|(i, out)| {
            let (a, b) = (start[i] as usize, start[i + 1] as usize);
            if a < b && weights[i] > 0.0 {
                let mean = adj[a..b].iter().map(|&j| x[j as usize]).sum::<Vec3A>() / (b - a) as f32;
                *out = x[i].lerp(mean, weights[i]);
            }
        });
        std::mem::swap(&mut x, &mut next);
    }
    positions.iter_mut().zip(&x).for_each(|(p, v)| *p = (*v).into());
}

/// Taubin's lambda|mu smoothing with uniform (umbrella) weights over the mesh's edges.
pub(crate) fn taubin(positions: &mut [Vec3], triangles: &[[u32; 3]], iterations: u32) {
    let (start, adj) = vertex_neighbours(positions.len(), triangles);
    let mut next = positions.to_vec();
    for _ in 0..iterations {
        for factor in [0.5f32, -0.53] {
            next.par_iter_mut().enumerate().for_each(|(i, out)| {
                let (a, b) = (start[i] as usize, start[i + 1] as usize);
                *out = if a == b {
                    positions[i]
                } else {
                    let mean = adj[a..b].iter().map(|&j| positions[j as usize]).sum::<Vec3>() / (b - a) as f32;
                    positions[i] + (mean - positions[i]) * factor
                };
            });
            positions.copy_from_slice(&next);
        }
    }
}
