//! From particles to a welded triangle mesh: a smooth density field on a sparse grid, then
//! marching cubes on its iso-surface.
//!
//! **The field.** A sum of compact kernels `k(q) = (1 - q^2)^3` (q = |x - x_j| / h), each
//! scaled by its particle's weight, normalised by the mean value an infinite lattice of
//! spacing `l0` gives, so that `iso = 0.5` means half the interior density: on a flat layer
//! the surface then lies about half a spacing beyond the outermost particles, where the
//! water's volume ends.
//!
//! **Why a film weight.** The paper's film is one or two particles thick. With radius
//! `h = 2 l0`, one layer of water particles sums to about 0.61 of the interior value, just
//! above the iso level: the sheet survives on a perfect lattice but tears as soon as the film
//! stretches by 10%, and a plain iso-surface is full of holes from the first frame. Film
//! particles therefore carry the weight `film_weight` (default 1.6, per-kind weights in the
//! manner of per-kind radii): one layer then peaks near 1.0 and stays above the iso level
//! up to a spacing of about 1.35 l0, while an intact sheet is about 1.6 l0 thick in the
//! mesh. The film tears in the mesh where the simulation tore it, not where the field is
//! merely thin.
//!
//! **Smoothing.** The field of jittered particles carries their jitter: a pool of moving
//! particles is a surface of millimetre dimples. The weighted Laplacian smoothing of the
//! mesh (Loschner, Bottcher, Jeske & Bender 2023; [`MeshParams::laplacian_iterations`])
//! irons them out where many particles stand near a vertex (the flat water) and leaves a
//! vertex with few (a drop, a thread, the film's edge) where it is; the surface, which every
//! smoothing pulls inwards, is then offset along its normals to the particles' volume
//! ([`MeshParams::keep_volume`]). Where the water meets a wall ([`reconstruct_against`])
//! the surface is the wall's and is held. On `bubble_video`'s frames this wins over anisotropic
//! kernels (Yu & Turk 2013, ACM TOG 32(1)), which took three times the time for half the
//! gain (`pipeline bench mesh --roughness` gives the figures).
//!
//! **The sparse grid.** Grid nodes are grouped in blocks of `B^3` cells; only blocks
//! within `h` of a particle exist, so memory grows with the water's volume near the
//! particles, not with the tank's. Each block splats its nearby particles onto its own
//! `(B+1)^3` nodes (no shared writes: the same result at any thread count) and owns the
//! vertices on the grid edges that start inside it; triangles look vertices up in the
//! owning block, so the mesh is welded (one vertex per crossed grid edge) and closed.
//! `B = 16`: a block's halo of `h` is then a smaller share of the particles it visits
//! than at 8, so fewer particles are visited twice, and its field (17^3 nodes) still fits
//! in L1.
//! A particle is splatted row by row over a fixed run of nodes, without branches, so that
//! the loop vectorises (with AVX2 where the processor has it; [`crate::splat`]); a block whose nodes are all
//! on one side of the iso level makes no triangles and is skipped. Which nodes are inside
//! is kept as bits, a row of nodes to a word, so that the crossed edges and the cells with
//! triangles are found a row at a time.
//! Normals are minus the field's gradient, evaluated exactly at each vertex.

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::buckets::Buckets;
use crate::marching_cubes::{case_triangles, EDGE_CORNER};
use crate::mesh::Mesh;
use crate::smoothing::{keep_volume, laplacian, taubin};
use crate::splat::{floor_i, node_index, splat_block, B, NB1};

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
    /// Weight of a film particle in the field, against 1 for water (dimensionless).
    /// Default 1.6; see the module doc.
    pub film_weight: f64,
    /// Taubin smoothing passes (Taubin 1995, "A signal processing approach to fair surface
    /// design", SIGGRAPH '95), each a shrink step (lambda = 0.5) and an inflate step
    /// (mu = -0.53). Default 0: off.
    pub smoothing_iterations: u32,
    /// Weighted Laplacian smoothing passes (Loschner, Bottcher, Jeske & Bender 2023,
    /// "Weighted Laplacian smoothing for surface reconstruction of particle-based fluids",
    /// VMV 2023): each vertex moves to its neighbours' mean by the weight
    /// `min(1, n / laplacian_normalisation)`, `n` the particles within the kernel radius
    /// of it, so that the flat water smooths over a few spacings while a drop or a thread,
    /// with few particles about it, keeps its shape; pair with `keep_volume`. Default 0.
    pub laplacian_iterations: u32,
    /// Particles within the kernel radius of a vertex for the full smoothing weight.
    /// Default 13.
    pub laplacian_normalisation: f64,
    /// Offset the surface along its normals so that the mesh encloses the particles'
    /// volume, `l0^3` each (the water is incompressible; smoothing moves a surface inwards by
    /// a fraction of `l0`). Default false.
    pub keep_volume: bool,
    /// Draw a real thin film (a film model with a thickness `h_film`, whose frames carry
    /// its mass) as a sheet through its particles ([`crate::sheet`]) of that thickness,
    /// apart from the water's surface, instead of as water in the density field. Default
    /// false.
    pub film_sheet: bool,
    /// Reach of the sheet's local planes (its normals) and of each particle's share of the
    /// grid, in units of l0. Default 2.5.
    pub film_sheet_reach: f64,
    /// Reach of the sphere fitted about each film particle (its curvature and its offset),
    /// in units of l0: the scale below which the sheet is smooth. A film at rest on a
    /// bubble is a sphere, which the fit holds exactly at any reach; a wider reach averages
    /// out more of the lattice's band (bubble_video's cap, 13.45 l0 in radius: 45 um RMS off its
    /// sphere at 2.5 l0, 17 at 8, 7 at 12). Default 12.
    pub film_sheet_fit: f64,
    /// Also mesh the air particles (for debugging; the film's inside then closes over the
    /// air). Default false.
    pub include_air: bool,
    /// Also mesh the wall particles (for debugging). Default false.
    pub include_wall: bool,
}

impl Default for MeshParams {
    fn default() -> Self {
        Self {
            grid_spacing: 0.5,
            kernel_radius: 2.0,
            iso: 0.5,
            film_weight: 1.6,
            smoothing_iterations: 0,
            laplacian_iterations: 0,
            laplacian_normalisation: 13.0,
            keep_volume: false,
            film_sheet: false,
            film_sheet_reach: 2.5,
            film_sheet_fit: 12.0,
            include_air: false,
            include_wall: false,
        }
    }
}

/// Mean of the field over space for a lattice of spacing 1 and kernel radius `h`:
/// `h^3 * 4 pi * int_0^1 (1 - q^2)^3 q^2 dq = h^3 * 4 pi * 16/315`.
fn lattice_mean(h: f64) -> f64 {
    h.powi(3) * 4.0 * std::f64::consts::PI * 16.0 / 315.0
}

/// The grid: node `(i, j, k)` sits at `origin + (i, j, k) dx`; blocks of `B` cells.
struct Grid {
    origin: Vec3,
    dx: f32,
    /// Blocks along each axis.
    nb: [i64; 3],
}

impl Grid {
    fn block_key(&self, b: [i64; 3]) -> u64 {
        (b[0] + self.nb[0] * (b[1] + self.nb[1] * b[2])) as u64
    }

    fn block_of_key(&self, key: u64) -> [i64; 3] {
        let k = key as i64;
        [k % self.nb[0], (k / self.nb[0]) % self.nb[1], k / (self.nb[0] * self.nb[1])]
    }

    fn node(&self, n: [i64; 3]) -> Vec3 {
        self.origin + Vec3::new(n[0] as f32, n[1] as f32, n[2] as f32) * self.dx
    }
}

/// One block's nodes and the vertices it owns.
struct Block {
    field: Vec<f32>,
    /// Which nodes are inside (at or above the iso level): bit `i` of row `j + (B + 1) k`
    /// for node `(i, j, k)`.
    inside: Vec<u32>,
    /// Local vertex index of each owned edge (`3 * cell + axis`), `u32::MAX` if uncrossed;
    /// empty for a uniform block.
    edge_vertex: Vec<u32>,
    vertices: Vec<Vec3>,
    /// Every node on the same side of the iso level (deep inside or outside the water).
    uniform: bool,
}

/// The bits of a row's first `B` nodes (or cells).
const CELLS: u32 = (1 << B) - 1;

/// The row of `inside` bits of nodes `(.., j, k)`.
#[inline]
fn row(inside: &[u32], j: i64, k: i64) -> u32 {
    inside[(j + NB1 * k) as usize]
}

/// What [`reconstruct`] would need, worked out before it runs: upper estimates of its grid
/// cells and of its memory (bytes), and whether its 32-bit grid and vertex indices suffice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub cells: f64,
    pub bytes: f64,
    pub fits_indices: bool,
}

/// The needs of [`reconstruct`] for `n` particles inside the box `lo..hi` (m) at spacing
/// `l0` (m): the blocks within reach of a particle (at most every block of the box, at
/// most those `n` particles each touch), the list of their keys before it is deduplicated,
/// each block's nodes, edges and surface, and the buckets of size `h` over the box.
pub fn estimate(n: f64, lo: [f64; 3], hi: [f64; 3], l0: f64, params: &MeshParams) -> Estimate {
    let (h, dx) = (params.kernel_radius * l0, params.grid_spacing * l0);
    let b = B as f64;
    let pad = h + 2.0 * dx;
    let box_blocks: f64 = (0..3).map(|a| ((hi[a] - lo[a] + 2.0 * pad) / (b * dx)).ceil() + 1.0).product();
    let per_particle = ((2.0 * h / dx / b).floor() + 2.0).powi(3);
    let blocks = box_blocks.min(n * per_particle);
    // Field nodes (f32), owned edges (u32) and, near the surface, about B^2 crossed
    // edges a block: a vertex, its normal and two triangles each.
    let block_bytes = (b + 1.0).powi(3) * 4.0 + 3.0 * b.powi(3) * 4.0 + b * b * (24.0 + 24.0);
    let bucket_cells: f64 = (0..3).map(|a| ((hi[a] - lo[a]) / h).floor() + 3.0).product();
    let bytes = n * per_particle * 8.0 + blocks * block_bytes + bucket_cells * 4.0 + n * 16.0;
    let fits_indices = bucket_cells < i32::MAX as f64 && box_blocks < i64::MAX as f64 && blocks * b * b < u32::MAX as f64;
    Estimate { cells: blocks * b.powi(3), bytes, fits_indices }
}

/// Reconstructs the surface of the particles at `points` (m) with weights `weights`
/// (1 for water; see [`MeshParams::film_weight`]), spaced `l0` (m) apart. Returns an empty
/// mesh for no particles.
pub fn reconstruct(points: &[Vec3], weights: &[f32], l0: f64, params: &MeshParams) -> Mesh {
    reconstruct_against(points, weights, &[], l0, params)
}

/// [`reconstruct`] in a container whose wall particles are at `walls` (m): the surface
/// within the kernel radius of a wall is the water's contact with it, not a free surface,
/// and the smoothing leaves it where the field puts it (weight 0), so that the water's
/// edge along a wall is not rounded off.
pub fn reconstruct_against(points: &[Vec3], weights: &[f32], walls: &[Vec3], l0: f64, params: &MeshParams) -> Mesh {
    if points.is_empty() {
        return Mesh::default();
    }
    let h = (params.kernel_radius * l0) as f32;
    let dx = (params.grid_spacing * l0) as f32;
    let scale = 1.0 / (lattice_mean(params.kernel_radius) as f32);
    let iso = params.iso as f32;
    let inv_h2 = 1.0 / (h * h);
    let (lo, hi) = bounds(points);
    let buckets = Buckets::new(points, weights, lo, hi, h);
    // The grid is anchored to world multiples of a block, not to the particles' bounds, so
    // that from frame to frame the same points of space are grid nodes and still water
    // keeps its vertices where they were (no flicker from a shifting grid).
    let block = B as f32 * dx;
    let origin = ((lo - Vec3::splat(h + 2.0 * dx)) / block).floor() * block;
    let nodes = ((hi + Vec3::splat(h + 2.0 * dx) - origin) / dx).ceil();
    let nb = [nodes.x as i64 / B + 1, nodes.y as i64 / B + 1, nodes.z as i64 / B + 1];
    let grid = Grid { origin, dx, nb };

    // 1. Blocks within h of the box of a bucket's particles (those within h of a particle,
    // and a few more whose field is then zero: they make no vertex and no triangle).
    let reach = h / dx;
    let mut keys: Vec<u64> = buckets
        .cell_boxes()
        .into_par_iter()
        .flat_map_iter(|(lo, hi)| {
            let a = (((lo - origin) / dx - Vec3::splat(reach)) / B as f32).to_array().map(floor_i);
            let b = (((hi - origin) / dx + Vec3::splat(reach)) / B as f32).to_array().map(floor_i);
            let grid = &grid;
            (a[2]..=b[2]).flat_map(move |z| (a[1]..=b[1]).flat_map(move |y| (a[0]..=b[0]).map(move |x| grid.block_key([x, y, z]))))
        })
        .collect();
    keys.par_sort_unstable();
    keys.dedup();

    // 2. Each block: its field by splatting, then the vertices on the edges it owns.
    let blocks: Vec<Block> = keys
        .par_iter()
        .map(|&key| {
            let b = grid.block_of_key(key);
            let n0 = [b[0] * B, b[1] * B, b[2] * B];
            let p0 = grid.node(n0);
            let mut field = vec![0.0f32; (NB1 * NB1 * NB1) as usize];
            splat_block(&buckets, p0, dx, h, &mut field);
            field.iter_mut().for_each(|v| *v *= scale);
            let inside: Vec<u32> = (0..NB1 * NB1)
                .map(|r| (0..NB1).fold(0u32, |m, i| if field[(i + NB1 * r) as usize] >= iso { m | 1 << i } else { m }))
                .collect();
            // All nodes on one side of the iso level: no cell of the block is crossed.
            let full = (1u32 << NB1) - 1;
            let uniform = inside.iter().all(|&r| r == full) || inside.iter().all(|&r| r == 0);
            let mut vertices = Vec::new();
            if uniform {
                return Block { field, inside, edge_vertex: Vec::new(), vertices, uniform };
            }
            let mut edge_vertex = vec![u32::MAX; (3 * B * B * B) as usize];
            for k in 0..B {
                for j in 0..B {
                    // The owned edges crossed along x, y and z, by their first node's bit.
                    let r = row(&inside, j, k);
                    let crossed = [(r ^ r >> 1) & CELLS, (r ^ row(&inside, j + 1, k)) & CELLS, (r ^ row(&inside, j, k + 1)) & CELLS];
                    let mut any = crossed[0] | crossed[1] | crossed[2];
                    while any != 0 {
                        let i = any.trailing_zeros() as i64;
                        any &= any - 1;
                        let fa = field[node_index(i, j, k)];
                        for (axis, (di, dj, dk)) in [(0usize, (1, 0, 0)), (1, (0, 1, 0)), (2, (0, 0, 1))] {
                            if crossed[axis] >> i & 1 == 1 {
                                let fb = field[node_index(i + di, j + dj, k + dk)];
                                let t = ((iso - fa) / (fb - fa)).clamp(0.0, 1.0);
                                let a = grid.node([n0[0] + i, n0[1] + j, n0[2] + k]);
                                let bb = grid.node([n0[0] + i + di, n0[1] + j + dj, n0[2] + k + dk]);
                                edge_vertex[(3 * (i + B * (j + B * k))) as usize + axis] = vertices.len() as u32;
                                vertices.push(a.lerp(bb, t));
                            }
                        }
                    }
                }
            }
            Block { field, inside, edge_vertex, vertices, uniform }
        })
        .collect();
    let mut offset = Vec::with_capacity(blocks.len() + 1);
    offset.push(0u32);
    for b in &blocks {
        let last = *offset.last().unwrap_or(&0);
        offset.push(last + b.vertices.len() as u32);
    }

    // 3. Triangles, block by block, from the generated case table.
    let find = |key: u64| keys.binary_search(&key).ok();
    let tri_chunks: Vec<Vec<[u32; 3]>> = blocks
        .par_iter()
        .enumerate()
        .map(|(bi, blk)| {
            let b = grid.block_of_key(keys[bi]);
            let mut out = Vec::new();
            if blk.uniform {
                return out;
            }
            for k in 0..B {
                for j in 0..B {
                    // The cells of this row with corners on both sides of the iso level.
                    let rows = [row(&blk.inside, j, k), row(&blk.inside, j + 1, k), row(&blk.inside, j, k + 1), row(&blk.inside, j + 1, k + 1)];
                    let (or, and) = rows.iter().fold((0u32, u32::MAX), |(o, a), &r| (o | r, a & r));
                    let mut mixed = (or | or >> 1) & !(and & and >> 1) & CELLS;
                    while mixed != 0 {
                        let i = mixed.trailing_zeros() as i64;
                        mixed &= mixed - 1;
                        let mut case = 0u8;
                        for corner in 0..8u8 {
                            let (a, bb, d) = ((corner & 1) as i64, (corner >> 1 & 1) as i64, (corner >> 2 & 1) as i64);
                            if blk.field[node_index(i + a, j + bb, k + d)] >= iso {
                                case |= 1 << corner;
                            }
                        }
                        for tri in case_triangles(case) {
                            let mut ids = [0u32; 3];
                            for (slot, &e) in ids.iter_mut().zip(tri) {
                                let corner = EDGE_CORNER[e as usize];
                                let mut n = [i + (corner & 1) as i64, j + (corner >> 1 & 1) as i64, k + (corner >> 2 & 1) as i64];
                                // An edge starting on the block's far face belongs to the next block.
                                let mut owner = b;
                                for ax in 0..3 {
                                    if n[ax] == B {
                                        n[ax] = 0;
                                        owner[ax] += 1;
                                    }
                                }
                                let inside = (0..3).all(|ax| owner[ax] < grid.nb[ax]);
                                let oi = if owner == b { Some(bi) } else if inside { find(grid.block_key(owner)) } else { None };
                                *slot = match oi {
                                    // The owner made no vertex on this edge (its field did not
                                    // cross there): the triangle is left out rather than joined
                                    // to a vertex that does not exist.
                                    Some(oi) => match blocks[oi].edge_vertex.get((3 * (n[0] + B * (n[1] + B * n[2]))) as usize + (e / 4) as usize) {
                                        None | Some(&u32::MAX) => u32::MAX,
                                        Some(&local) => offset[oi] + local,
                                    },
                                    None => u32::MAX,
                                };
                            }
                            if ids.iter().all(|&v| v != u32::MAX) {
                                out.push(ids);
                            }
                        }
                    }
                }
            }
            out
        })
        .collect();
    let triangles: Vec<[u32; 3]> = tri_chunks.into_iter().flatten().collect();
    let mut positions: Vec<Vec3> = blocks.into_iter().flat_map(|b| b.vertices).collect();
    if params.smoothing_iterations > 0 || params.laplacian_iterations > 0 || params.keep_volume {
        // Smoothed geometry gets the normals of its own faces, or the smoothing would not
        // show in the shading.
        // Each vertex's smoothing weight; without the weighted smoothing, all 1.
        let mut weights = vec![1.0f32; positions.len()];
        if params.laplacian_iterations > 0 {
            let norm = params.laplacian_normalisation.max(1.0) as f32;
            let wall = (!walls.is_empty()).then(|| {
                let (lo, hi) = bounds(walls);
                Buckets::new(walls, &vec![0.0; walls.len()], lo, hi, h)
            });
            weights = positions
                .par_iter()
                .map(|&x| {
                    let (lo, hi) = (x - Vec3::splat(h), x + Vec3::splat(h));
                    // Near a wall: held (the search stops at the first wall particle).
                    if wall.as_ref().is_some_and(|w| w.runs(lo, hi).flatten().any(|(p, _, _)| p.distance_squared(x) < h * h)) {
                        return 0.0;
                    }
                    // 0 up to half the normalisation, 1 from it on, smooth between: the
                    // count stops where the weight is full.
                    let full = norm.ceil() as usize;
                    let n = buckets.runs(lo, hi).flatten().filter(|(p, _, _)| p.distance_squared(x) < h * h).take(full).count();
                    let t = (2.0 * n as f32 / norm - 1.0).clamp(0.0, 1.0);
                    t * t * (3.0 - 2.0 * t)
                })
                .collect();
            laplacian(&mut positions, &triangles, &weights, params.laplacian_iterations);
        }
        if params.smoothing_iterations > 0 {
            taubin(&mut positions, &triangles, params.smoothing_iterations);
        }
        let mut mesh = Mesh { normals: Mesh::face_normals(&positions, &triangles), positions, triangles };
        if params.keep_volume {
            keep_volume(&mut mesh, &weights, points.len() as f64 * l0.powi(3));
        }
        return mesh;
    }

    // 4. Normals: minus the field's gradient at each vertex.
    let normals: Vec<Vec3> = positions
        .par_iter()
        .map(|&x| {
            let mut g = Vec3::ZERO;
            buckets.in_box(x - Vec3::splat(h), x + Vec3::splat(h), |p, w, _| {
                let d = x - p;
                let q2 = d.length_squared() * inv_h2;
                if q2 < 1.0 {
                    let s = 1.0 - q2;
                    g += d * (-6.0 * w * s * s * inv_h2);
                }
            });
            (-g).normalize_or_zero()
        })
        .collect();
    Mesh { positions, normals, triangles }
}

/// The box around `points` (not empty), (min, max).
fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold((points[0], points[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)))
}
