//! `"pressure_jump"`: surface tension as the free surface's dynamic boundary condition.
//! The Young-Laplace jump `P_s = P_out + sigma kappa` is the Dirichlet pressure of the
//! surface particles in the water's PPE (eq. 9), the jump condition of Kang, Fedkiw & Liu
//! (2000), "A boundary condition capturing method for multiphase incompressible flow",
//! J. Sci. Comput. 15:323, doi 10.1023/A:1011178417620, on a free surface. There is no body
//! force: the pressure carries the tension, so a drop at rest has a uniform pressure and
//! nothing stirs it, and a deformed one is driven by the pressure differences along its
//! surface (the capillary waves of Rayleigh and Lamb).
//!
//! The curvature at each surface particle: a quadric
//! `h = a x^2 + b xy + c y^2 + d x + e y + f` is fitted, weighted by `w(r)` (eq. 7), to the surface particles within `re` in the
//! frame of the particle's outward normal (that of the number density); its principal
//! curvatures, from the shape operator of the graph, are those of the particles' centres,
//! which lie a depth `delta` inside the surface, and are carried out to it, `k_s = k_c /
//! (1 + delta k_c)` (exact for a sphere or a cylinder). `kappa = k_1 + k_2` (positive
//! where the water is convex), then averaged once over the surface neighbours (weights
//! `w`; `surface_tension.curvature_average = false` leaves the average out). `delta` is `surface_tension.surface_depth` (default 0.8 l0): a lattice's top
//! layer lies half a spacing under its surface, but a surface that has settled packs its
//! outer layer deeper (a drop of 4,224 particles at rest: the outer layer at a mean radius
//! of 4.61 mm, the sphere of its volume 5.01 mm, at l0 = 0.5 mm).
//! Where fewer than eight surface particles lie within `re`, or they do not span a surface
//! (spray, a thread), the jump is zero.
//!
//! **The normals' fit** (`surface_tension.curvature_fit = "normals"`). A height function
//! cannot follow a surface that turns away from its tangent plane within `re`: the quadric
//! reads a lattice cylinder of 2 l0 at half its curvature and a ball of 2 l0 at three
//! quarters (`the_normals_fit_reads_thin_shapes`), so a jet a few spacings across feels
//! half its capillary pressure. This fit takes instead the tangential gradient `G` of the
//! surface particles' normals, `n_j - n_i = G (r_j - r_i)` by weighted least squares over
//! the surface neighbours, `kappa` the trace of its symmetric part carried out by `delta`
//! as above. On a sphere `n_j - n_i = (r_j - r_i) / R` holds for every pair, on a cylinder
//! across its axis, so the fit is exact on both at any reach. The normals are averages over
//! `re` themselves: without the curvature's average the fit reads a wave as the quadric
//! with it does (0.39, 0.59, 0.80 and 0.94 at 6, 8, 12 and 24 l0), with less than half the
//! quadric fit's noise on a disordered surface.
//!
//! **Resolution.** The fit over `re` and the average after it filter the surface: a wave
//! `A cos(k x)` reads 0.42, 0.61, 0.80 and 0.94 of its curvature at wavelengths of 6, 8,
//! 12 and 24 l0 (`a_short_wave_reads_low`). A capillary wave shorter than about 12 l0 is
//! driven by a tension that much weaker, and runs slower than Kelvin's dispersion
//! relation; the fit without the average reads 0.70 and 0.92 at 6 and 12 l0, with three
//! times the noise on a disordered flat surface.
//!
//! **At a wall.** Where the surface meets a tank's wall, the fit at a particle within `re`
//! of the wall also takes the mirror images of its surface neighbours across the wall's
//! plane (and across both planes at an edge): the surface continued as its reflection,
//! which meets the wall at 90 degrees, the contact angle of the walls' mirrored (free-slip)
//! condition; the normal there is the mirrored water's too (the wall's particles, standing
//! above the water, would tilt it). A fit over the water's side alone extrapolates its
//! quadric to the wall: on the standing wave of the test below it reads half the contact
//! line's curvature, and on a wave reaching the walls of the 40 mm open cavity at
//! l0 = 0.5 mm a suction `sigma kappa` of -114 Pa where the mirrored fit reads -21 Pa,
//! enough to draw a sheet of water millimetres up the walls.

use glam::DVec3;
use rayon::prelude::*;

use super::{CurvatureFit, SurfaceTensionModel};
use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::weight;
use crate::particles::{Kind, Particles};

/// The pressure-jump model at one resolution.
#[derive(Debug, Clone, Copy)]
pub struct PressureJump {
    /// `sigma` (N/m); `re` and `l0` (m).
    pub sigma: f64,
    pub re: f64,
    pub l0: f64,
    /// The depth of the outer particles' centres below the surface, in units of `l0`
    /// (`surface_tension.surface_depth`).
    pub depth: f64,
    /// The tank's walls, across which the fit mirrors the surface (the module doc): its
    /// inside's lower and upper corners (m), the top open; `None` without a tank.
    pub walls: Option<(DVec3, DVec3)>,
    /// Whether the fitted curvatures are averaged once over the surface neighbours
    /// (`surface_tension.curvature_average`).
    pub average: bool,
    /// The curvature's fit (`surface_tension.curvature_fit`).
    pub fit: CurvatureFit,
}

impl SurfaceTensionModel for PressureJump {
    fn name(&self) -> &'static str {
        "pressure_jump"
    }

    fn sigma(&self) -> f64 {
        self.sigma
    }

    fn accelerations(&self, _p: &Particles, _nb: &Neighbours) -> Option<Vec<DVec3>> {
        None
    }

    fn surface_pressure(&self, p: &Particles, nb: &Neighbours) -> Option<Vec<f64>> {
        let kappa = match (self.fit, self.average) {
            (CurvatureFit::Quadric, true) => curvatures(p, nb, self.re, self.l0, self.depth, self.walls),
            (CurvatureFit::Quadric, false) => fitted_curvatures(p, nb, self.re, self.l0, self.depth, self.walls),
            (CurvatureFit::Normals, average) => normal_curvatures(p, nb, self.re, self.l0, self.depth, self.walls, average),
        };
        Some(kappa.into_iter().map(|k| self.sigma * k).collect())
    }
}

/// The smoothed mean curvature `kappa` (1/m) at every `Surface` particle (zero elsewhere),
/// the centres lying `depth` (in units of `l0`) inside the surface, the surface mirrored
/// across the `walls` of a box tank (lower and upper corners, m; the top open) where it
/// meets them.
pub fn curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Vec<f64> {
    let raw: Vec<Option<f64>> = (0..p.len()).into_par_iter().map(|i| fitted_curvature(p, nb, i, re, l0, depth, walls)).collect();
    smooth(&raw, nb, re)
}

/// [`curvatures`] without the average: each surface particle's own fit (zero where there
/// is no surface to fit).
pub fn fitted_curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Vec<f64> {
    (0..p.len()).into_par_iter().map(|i| fitted_curvature(p, nb, i, re, l0, depth, walls).unwrap_or(0.0)).collect()
}

/// The curvature (1/m) at every `Surface` particle by the normals' fit
/// ([`normal_fit_curvature`]), averaged once over the surface neighbours if `average`.
pub fn normal_curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>, average: bool) -> Vec<f64> {
    let normals = surface_normals(p, nb, re, walls);
    let raw: Vec<Option<f64>> = (0..p.len()).into_par_iter().map(|i| normal_fit_curvature(p, nb, &normals, i, re, l0, depth, walls)).collect();
    if average {
        smooth(&raw, nb, re)
    } else {
        raw.into_iter().map(|k| k.unwrap_or(0.0)).collect()
    }
}

/// One weighted average of the curvatures over the surface neighbours. One pass: more
/// quiet a drop at rest but slow its oscillation (two passes lengthened the mode-2 period
/// at R = 10 l0 by a fifth).
fn smooth(raw: &[Option<f64>], nb: &Neighbours, re: f64) -> Vec<f64> {
    (0..raw.len())
        .into_par_iter()
        .map(|i| {
            if raw[i].is_none() {
                return 0.0;
            }
            let (idx, dist) = nb.of(i);
            let (mut s, mut ws) = (raw[i].unwrap_or(0.0), 1.0);
            for (&j, &d) in idx.iter().zip(dist) {
                if let Some(k) = raw[j as usize] {
                    let w = weight(d, re);
                    s += w * k;
                    ws += w;
                }
            }
            s / ws
        })
        .collect()
}

/// The outward unit normal of the number density at `i` (neighbours but air). Within `re`
/// of a wall (`planes`, [`mirror_planes`]) the wall's particles are left out and the
/// fluid's mirror images counted instead: the normal of the surface continued across the
/// wall, not tilted by the wall standing above the water.
fn normal(p: &Particles, nb: &Neighbours, i: usize, re: f64, planes: &[(usize, f64)]) -> Option<DVec3> {
    let (idx, dist) = nb.of(i);
    let ri = p.position[i];
    let mut g = DVec3::ZERO;
    for_images(ri, planes, |image| g += (image - ri) * weight((image - ri).length(), re));
    for (&j, &d) in idx.iter().zip(dist) {
        let k = p.kind[j as usize];
        if k == Kind::Air || (!planes.is_empty() && matches!(k, Kind::Wall | Kind::Dummy)) {
            continue;
        }
        let rj = p.position[j as usize];
        g += (rj - ri) * weight(d, re);
        for_images(rj, planes, |image| {
            let d = (image - ri).length();
            if d < re {
                g += (image - ri) * weight(d, re);
            }
        });
    }
    let n = -g.normalize_or_zero();
    (n != DVec3::ZERO).then_some(n)
}

/// Calls `f` with each mirror image of `r` across the wall planes (`(axis, plane)`): across
/// each one, and across each pair of them (an edge).
fn for_images(r: DVec3, planes: &[(usize, f64)], mut f: impl FnMut(DVec3)) {
    for (m, &(a, plane)) in planes.iter().enumerate() {
        let mut once = r;
        once[a] = 2.0 * plane - once[a];
        f(once);
        for &(b, other) in &planes[m + 1..] {
            let mut twice = once;
            twice[b] = 2.0 * other - twice[b];
            f(twice);
        }
    }
}

/// The reflections that carry a point near particle `ri` across the walls within `re` of
/// it: `(axis, plane)` for each wall plane `x[axis] = plane` within reach (the floor, the
/// four sides; the top is open), at most one per axis.
fn mirror_planes(ri: DVec3, re: f64, walls: Option<(DVec3, DVec3)>) -> Vec<(usize, f64)> {
    let Some((lo, hi)) = walls else { return Vec::new() };
    let mut planes = Vec::new();
    for axis in 0..3 {
        if ri[axis] - lo[axis] < re {
            planes.push((axis, lo[axis]));
        } else if axis < 2 && hi[axis] - ri[axis] < re {
            planes.push((axis, hi[axis]));
        }
    }
    planes
}

/// The curvature (1/m) of the quadric fitted at surface particle `i`, carried out to the
/// surface; `None` where there is no surface to fit. Near a wall the fit takes the
/// surface's mirror images too (the module doc).
fn fitted_curvature(p: &Particles, nb: &Neighbours, i: usize, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Option<f64> {
    if p.kind[i] != Kind::Surface {
        return None;
    }
    let ri = p.position[i];
    let planes = mirror_planes(ri, re, walls);
    let n = normal(p, nb, i, re, &planes)?;
    let t1 = n.any_orthonormal_vector();
    let t2 = n.cross(t1);
    // Weighted normal equations of the fit, the particle itself included (w(0) = 1).
    let mut ata = [[0.0f64; 6]; 6];
    let mut atb = [0.0f64; 6];
    let mut count = 0;
    let mut add = |r: DVec3, w: f64| {
        let (x, y, h) = (r.dot(t1) / l0, r.dot(t2) / l0, r.dot(n) / l0);
        let row = [x * x, x * y, y * y, x, y, 1.0];
        for a in 0..6 {
            atb[a] += w * row[a] * h;
            for b in 0..6 {
                ata[a][b] += w * row[a] * row[b];
            }
        }
    };
    let (idx, dist) = nb.of(i);
    let points = std::iter::once((i, 0.0)).chain(idx.iter().zip(dist).map(|(&j, &d)| (j as usize, d)));
    for (j, d) in points {
        if p.kind[j] != Kind::Surface {
            continue;
        }
        add(p.position[j] - ri, weight(d, re));
        count += 1;
        for_images(p.position[j], &planes, |image| {
            let d = (image - ri).length();
            if d < re {
                add(image - ri, weight(d, re));
            }
        });
    }
    if count < 8 {
        return None;
    }
    let [a, b, c, hx, hy, _] = solve6(ata, atb)?;
    // Shape operator of the graph h(x, y) at the origin (units of 1/l0): -G^-1 H / sqrt(1 +
    // |grad h|^2), G = I + grad h grad h^T; its eigenvalues are the principal curvatures.
    let (hxx, hxy, hyy) = (2.0 * a, b, 2.0 * c);
    let q = 1.0 + hx * hx + hy * hy; // det G
    let gi = [[(1.0 + hy * hy) / q, -hx * hy / q], [-hx * hy / q, (1.0 + hx * hx) / q]];
    let s = |r: usize, c: usize| -> f64 {
        let hess = [[hxx, hxy], [hxy, hyy]];
        -(gi[r][0] * hess[0][c] + gi[r][1] * hess[1][c]) / q.sqrt()
    };
    let (tr, det) = (s(0, 0) + s(1, 1), s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0));
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (k1, k2) = (0.5 * tr + disc, 0.5 * tr - disc);
    // Out by `depth`, to the surface; a curvature tighter than that is not resolved.
    let out = |k: f64| k / (1.0 + depth * k).max(0.5);
    Some((out(k1) + out(k2)) / l0)
}

/// The outward normals ([`normal`]) of the `Surface` particles, `None` elsewhere.
fn surface_normals(p: &Particles, nb: &Neighbours, re: f64, walls: Option<(DVec3, DVec3)>) -> Vec<Option<DVec3>> {
    (0..p.len())
        .into_par_iter()
        .map(|i| (p.kind[i] == Kind::Surface).then(|| normal(p, nb, i, re, &mirror_planes(p.position[i], re, walls))).flatten())
        .collect()
}

/// The curvature (1/m) at surface particle `i` from how the surface's normals turn: the
/// tangential gradient `G` of the normal, `n_j - n_i = G (r_j - r_i)` fitted by weighted
/// least squares over the surface neighbours within `re` in the tangent plane of `n_i`,
/// its symmetric part's eigenvalues the principal curvatures of the centres, carried out
/// by `depth` as [`fitted_curvature`]'s. On a sphere `n_j - n_i = (r_j - r_i) / R` for
/// every pair, on a cylinder the same across its axis: the fit is exact on either at any
/// reach, where a height function fails once the surface turns away from the tangent plane
/// within `re` (a jet of a few spacings).
fn normal_fit_curvature(p: &Particles, nb: &Neighbours, normals: &[Option<DVec3>], i: usize, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Option<f64> {
    let ni = normals[i]?;
    let ri = p.position[i];
    let planes = mirror_planes(ri, re, walls);
    let t1 = ni.any_orthonormal_vector();
    let t2 = ni.cross(t1);
    // M = sum w x x^T, A = sum w dn x^T in the tangent frame (x in units of l0).
    let (mut m, mut a) = ([0.0f64; 3], [[0.0f64; 2]; 2]);
    let mut count = 0;
    let mut add = |dr: DVec3, dn: DVec3, w: f64| {
        let (x, y) = (dr.dot(t1) / l0, dr.dot(t2) / l0);
        let (u, v) = (dn.dot(t1), dn.dot(t2));
        m[0] += w * x * x;
        m[1] += w * x * y;
        m[2] += w * y * y;
        a[0][0] += w * u * x;
        a[0][1] += w * u * y;
        a[1][0] += w * v * x;
        a[1][1] += w * v * y;
    };
    let (idx, dist) = nb.of(i);
    for_images(ri, &planes, |image| {
        let d = (image - ri).length();
        if d < re {
            let mut nm = ni;
            mirror_vector(&mut nm, ri, image);
            add(image - ri, nm - ni, weight(d, re));
        }
    });
    for (&j, &d) in idx.iter().zip(dist) {
        let j = j as usize;
        let Some(nj) = normals[j] else { continue };
        let rj = p.position[j];
        add(rj - ri, nj - ni, weight(d, re));
        count += 1;
        for_images(rj, &planes, |image| {
            let d = (image - ri).length();
            if d < re {
                let mut nm = nj;
                mirror_vector(&mut nm, rj, image);
                add(image - ri, nm - ni, weight(d, re));
            }
        });
    }
    if count < 7 {
        return None;
    }
    let det = m[0] * m[2] - m[1] * m[1];
    if det <= 1e-9 * (m[0] + m[2]).powi(2) {
        return None;
    }
    // G = A M^-1 (units of 1/l0), then its symmetric part's eigenvalues.
    let inv = [[m[2] / det, -m[1] / det], [-m[1] / det, m[0] / det]];
    let g = |r: usize, c: usize| a[r][0] * inv[0][c] + a[r][1] * inv[1][c];
    let (gxx, gyy, gxy) = (g(0, 0), g(1, 1), 0.5 * (g(0, 1) + g(1, 0)));
    let (tr, det) = (gxx + gyy, gxx * gyy - gxy * gxy);
    let disc = (0.25 * tr * tr - det).max(0.0).sqrt();
    let (k1, k2) = (0.5 * tr + disc, 0.5 * tr - disc);
    let out = |k: f64| k / (1.0 + depth * k).max(0.5);
    Some((out(k1) + out(k2)) / l0)
}

/// Reflects `v` as the mirror that carries `from` to `to` does: the components along the
/// axes on which they differ change sign.
fn mirror_vector(v: &mut DVec3, from: DVec3, to: DVec3) {
    for a in 0..3 {
        if (from[a] - to[a]).abs() > 0.0 {
            v[a] = -v[a];
        }
    }
}

/// Solves the symmetric 6 x 6 system `m x = v` by Gaussian elimination with partial
/// pivoting; `None` when it is singular (the points do not span a surface).
fn solve6(mut m: [[f64; 6]; 6], mut v: [f64; 6]) -> Option<[f64; 6]> {
    let scale = (0..6).map(|k| m[k][k].abs()).fold(0.0, f64::max);
    for col in 0..6 {
        let piv = (col..6).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[piv][col].abs() <= 1e-10 * scale {
            return None;
        }
        m.swap(col, piv);
        v.swap(col, piv);
        for r in col + 1..6 {
            let f = m[r][col] / m[col][col];
            for c in col..6 {
                m[r][c] -= f * m[col][c];
            }
            v[r] -= f * v[col];
        }
    }
    let mut x = [0.0; 6];
    for r in (0..6).rev() {
        let s: f64 = (r + 1..6).map(|c| m[r][c] * x[c]).sum();
        x[r] = (v[r] - s) / m[r][r];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball of radius 10 l0, its free surface marked by the centroid test and its centres
    /// on the sphere half a spacing inside the surface: the fitted curvature is 2 / R within
    /// 5%, and varies by less than a fifth of it.
    #[test]
    fn a_lattice_ball_reads_two_over_its_radius() {
        let l0 = 1e-3;
        let big_r = 10.0;
        let mut p = Particles::default();
        let m = big_r as i64 + 1;
        for k in -m..=m {
            for j in -m..=m {
                for i in -m..=m {
                    let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                    if x.length() < big_r {
                        p.push(x * l0, Kind::Water);
                    }
                }
            }
        }
        let re = 3.1 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let n: Vec<f64> = (0..p.len()).map(|i| nb.of(i).1.iter().map(|&d| weight(d, re)).sum()).collect();
        let n0 = crate::numerics::kernel::lattice_constants(l0, re, 3).0;
        let surface = crate::models::free_surface::FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() };
        let ops = crate::numerics::operators::Operators { dim: 3, re, n0, lambda: 0.0, kernel: crate::numerics::kernel::Kernel::Paper };
        surface.classify(&mut p.kind, &n, 0.97 * n0, &p.position, &nb, &ops, l0);
        let surface: Vec<bool> = p.kind.iter().map(|k| *k == Kind::Surface).collect();
        // The lattice's terraces are flat over the fit's reach (the pole's spans 3.1 l0):
        // the fit is checked on the sphere they approximate, the shell's centres moved onto
        // the radius R - l0/2.
        for i in (0..p.len()).filter(|&i| surface[i]) {
            p.position[i] = p.position[i].normalize() * (big_r - 0.5) * l0;
        }
        let nb = Neighbours::build(&p.position, re, |_| true);
        let kappa = curvatures(&p, &nb, re, l0, 0.5, None);
        let on: Vec<f64> = (0..p.len()).filter(|&i| surface[i]).map(|i| kappa[i]).collect();
        let mean = on.iter().sum::<f64>() / on.len() as f64;
        let want = 2.0 / (big_r * l0);
        eprintln!("mean kappa {mean:.2} 1/m against {want:.2}");
        assert!((mean / want - 1.0).abs() < 0.05, "mean kappa {mean:.2} 1/m against {want:.2}");
        let spread = on.iter().map(|k| (k - mean).powi(2)).sum::<f64>().sqrt() / (on.len() as f64).sqrt();
        assert!(spread < 0.2 * want, "kappa spread {spread:.2} 1/m");
    }

    /// A standing wave `h = A cos(k x)` meeting a wall at `x = 0` at right angles (its
    /// crest at the wall), 2.5 l0 high and 12 l0 long, the surface particles on it and the
    /// wall's particles beside the water: at the contact line the fit with the wall's
    /// mirror images reads the wave's curvature `A k^2 / (1 + (A k sin kx)^2)^1.5` within
    /// 10%, as a fit in the open does one wavelength away; the normals' fit, its normals
    /// mirrored too, reads the contact line as it reads the open (within 10% of the ratio).
    #[test]
    fn the_contact_line_reads_the_waves_curvature() {
        let l0 = 1e-3;
        let (amp, k) = (1.25 * l0, std::f64::consts::TAU / (12.0 * l0));
        let h = |x: f64| amp * (k * x).cos();
        let exact = |x: f64| amp * k * k * (k * x).cos() / (1.0 + (amp * k * (k * x).sin()).powi(2)).powf(1.5);
        let mut p = Particles::default();
        for j in -6..=6 {
            let y = j as f64 * l0;
            for i in 0..24 {
                let x = (i as f64 + 0.5) * l0;
                for m in 0..6 {
                    p.push(DVec3::new(x, y, h(x) - m as f64 * l0), if m == 0 { Kind::Surface } else { Kind::Water });
                }
            }
            for i in 0..4 {
                for m in -8..=4 {
                    p.push(DVec3::new(-(i as f64 + 0.5) * l0, y, m as f64 * l0), Kind::Wall);
                }
            }
        }
        let re = 3.1 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let walls = Some((DVec3::new(0.0, -1.0, -1.0), DVec3::ONE));
        let at = |x: f64| (0..p.len()).find(|&i| p.kind[i] == Kind::Surface && (p.position[i].x - x).abs() < 1e-9 && p.position[i].y.abs() < 1e-9).unwrap();
        let (edge, open) = (at(0.5 * l0), at(12.5 * l0));
        let fit = |i: usize, walls| fitted_curvature(&p, &nb, i, re, l0, 0.0, walls).unwrap();
        let (mirrored, one_sided, far) = (fit(edge, walls), fit(edge, None), fit(open, walls));
        let (want_edge, want_far) = (exact(0.5 * l0), exact(12.5 * l0));
        eprintln!("contact line: mirrored {mirrored:.1}, one-sided {one_sided:.1}, exact {want_edge:.1} 1/m; in the open {far:.1} against {want_far:.1}");
        assert!((far / want_far - 1.0).abs() < 0.1, "in the open: {far:.1} 1/m against {want_far:.1}");
        assert!((mirrored / want_edge - 1.0).abs() < 0.1, "at the contact line: {mirrored:.1} 1/m against {want_edge:.1}");
        // The normals' fit mirrors the normals with the positions.
        let normals = surface_normals(&p, &nb, re, walls);
        let by_normals = |i: usize| normal_fit_curvature(&p, &nb, &normals, i, re, l0, 0.0, walls).unwrap();
        let (edge_n, far_n) = (by_normals(edge), by_normals(open));
        eprintln!("normals' fit: contact line {edge_n:.1}, in the open {far_n:.1} 1/m");
        assert!((edge_n / far_n - want_edge / want_far).abs() < 0.1 * want_edge / want_far, "normals' fit: contact line {edge_n:.1}, in the open {far_n:.1} 1/m");
    }

    /// A standing wave `h = A cos(k x)` (A a twentieth of its wavelength), its surface
    /// particles on it: the fitted and averaged curvature at its crest against `A k^2`
    /// rises with the wavelength, is within 10% of it at 24 l0 and within 25% at 12 l0
    /// (the module doc's resolution); the fit alone (`curvature_average = false`) reads more
    /// of it at every wavelength, within 10% at 12 l0.
    #[test]
    fn a_short_wave_reads_low() {
        let l0 = 1e-3;
        let read = |lambda: f64, average: bool| {
            let (amp, k) = (0.05 * lambda * l0, std::f64::consts::TAU / (lambda * l0));
            let mut p = Particles::default();
            let nx = (3.0 * lambda) as i64;
            for j in -8..=8 {
                for i in -nx..=nx {
                    let x = i as f64 * l0;
                    for m in 0..6 {
                        p.push(DVec3::new(x, j as f64 * l0, amp * (k * x).cos() - m as f64 * l0), if m == 0 { Kind::Surface } else { Kind::Water });
                    }
                }
            }
            let re = 3.1 * l0;
            let nb = Neighbours::build(&p.position, re, |_| true);
            let crest = (0..p.len()).find(|&i| p.kind[i] == Kind::Surface && p.position[i].x.abs() < 1e-9 && p.position[i].y.abs() < 1e-9).unwrap();
            let kappa = if average { curvatures(&p, &nb, re, l0, 0.0, None) } else { fitted_curvatures(&p, &nb, re, l0, 0.0, None) };
            kappa[crest] / (amp * k * k)
        };
        let lambdas = [6.0, 8.0, 12.0, 24.0];
        let reads: Vec<(f64, f64)> = lambdas.iter().map(|&l| (l, read(l, true))).collect();
        let fits: Vec<(f64, f64)> = lambdas.iter().map(|&l| (l, read(l, false))).collect();
        eprintln!("wavelength (l0), read / exact: averaged {reads:.2?}, fit alone {fits:.2?}");
        assert!(reads.windows(2).all(|w| w[1].1 > w[0].1), "{reads:?}");
        assert!((reads[3].1 - 1.0).abs() < 0.1 && (reads[2].1 - 1.0).abs() < 0.25, "{reads:?}");
        assert!(fits.iter().zip(&reads).all(|(f, r)| f.1 > r.1 && f.1 < 1.05), "{fits:?} against {reads:?}");
        assert!((fits[2].1 - 1.0).abs() < 0.1, "{fits:?}");
    }

    /// Lattice shapes as built (a ball of radius `r` l0, or a cylinder along z), their
    /// surface marked by the centroid test: the mean curvature of their surface particles
    /// (the cylinder's within 2 l0 of its middle) by the quadric fit and by the normals'
    /// fit, neither averaged, centres at depth 0.5 l0.
    fn thin_shape_reads(r: f64, ball: bool) -> (f64, f64) {
        let l0 = 1e-3;
        let mut p = Particles::default();
        let m = r as i64 + 1;
        let zs = if ball { m } else { 8 };
        for k in -zs..=zs {
            for j in -m..=m {
                for i in -m..=m {
                    let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + if ball { 0.5 } else { 0.0 });
                    let inside = if ball { x.length() < r } else { x.truncate().length() < r };
                    if inside {
                        p.push(x * l0, Kind::Water);
                    }
                }
            }
        }
        let re = 3.1 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let n: Vec<f64> = (0..p.len()).map(|i| nb.of(i).1.iter().map(|&d| weight(d, re)).sum()).collect();
        let n0 = crate::numerics::kernel::lattice_constants(l0, re, 3).0;
        let surface = crate::models::free_surface::FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() };
        let ops = crate::numerics::operators::Operators { dim: 3, re, n0, lambda: 0.0, kernel: crate::numerics::kernel::Kernel::Paper };
        surface.classify(&mut p.kind, &n, 0.97 * n0, &p.position, &nb, &ops, l0);
        let normals = surface_normals(&p, &nb, re, None);
        let (mut q, mut f, mut c) = (0.0, 0.0, 0.0);
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface && (ball || p.position[i].z.abs() < 2.0 * l0)) {
            q += fitted_curvature(&p, &nb, i, re, l0, 0.5, None).unwrap_or(0.0);
            f += normal_fit_curvature(&p, &nb, &normals, i, re, l0, 0.5, None).unwrap_or(0.0);
            c += 1.0;
        }
        let want = if ball { 2.0 } else { 1.0 } / (r * l0);
        (q / c / want, f / c / want)
    }

    /// Lattice balls of R = 2-10 l0 and cylinders of R = 2-5 l0, as built: the normals'
    /// fit reads 2 / R and 1 / R within 12% on every one (measured 0.96-1.10), where the
    /// quadric reads a cylinder of 2 l0 at half its curvature (its surface turns away from
    /// the tangent plane within `re`: a jet on the axis of the open cavity).
    #[test]
    fn the_normals_fit_reads_thin_shapes() {
        let mut reads = Vec::new();
        for (r, ball) in [(2.0, true), (3.0, true), (4.0, true), (6.0, true), (10.0, true), (2.0, false), (3.0, false), (5.0, false)] {
            let (quadric, normals) = thin_shape_reads(r, ball);
            reads.push((r, ball, quadric, normals));
            assert!((normals - 1.0).abs() < 0.12, "{} of R = {r} l0: the normals' fit reads {normals:.3} of its curvature", if ball { "ball" } else { "cylinder" });
        }
        eprintln!("(R / l0, ball, quadric, normals): {reads:.3?}");
        let (quadric, _) = thin_shape_reads(2.0, false);
        assert!(quadric < 0.6, "the quadric reads {quadric:.3} of a cylinder of 2 l0");
    }

    /// The normals' fit without the average against the shipped quadric with it, on the
    /// standing waves of `a_short_wave_reads_low` and on a flat surface whose particles are
    /// jittered by up to 0.15 l0: it reads the waves within 12% of what the quadric and its
    /// average read (the normals are themselves averages over `re`), and its noise is under
    /// half the quadric fit's alone.
    #[test]
    fn the_normals_fit_reads_waves_as_the_averaged_quadric() {
        let l0 = 1e-3;
        let re = 3.1 * l0;
        let mut ratios = Vec::new();
        for lambda in [6.0f64, 8.0, 12.0, 24.0] {
            let (amp, k) = (0.05 * lambda * l0, std::f64::consts::TAU / (lambda * l0));
            let mut p = Particles::default();
            let nx = (3.0 * lambda) as i64;
            for j in -8..=8 {
                for i in -nx..=nx {
                    let x = i as f64 * l0;
                    for m in 0..6 {
                        p.push(DVec3::new(x, j as f64 * l0, amp * (k * x).cos() - m as f64 * l0), if m == 0 { Kind::Surface } else { Kind::Water });
                    }
                }
            }
            let nb = Neighbours::build(&p.position, re, |_| true);
            let crest = (0..p.len()).find(|&i| p.kind[i] == Kind::Surface && p.position[i].x.abs() < 1e-9 && p.position[i].y.abs() < 1e-9).unwrap();
            let normals = normal_curvatures(&p, &nb, re, l0, 0.0, None, false)[crest];
            let quadric = curvatures(&p, &nb, re, l0, 0.0, None)[crest];
            ratios.push((lambda, normals / quadric));
        }
        eprintln!("wavelength (l0), normals' fit / averaged quadric: {ratios:.3?}");
        assert!(ratios.iter().all(|(_, r)| (r - 1.0).abs() < 0.12), "{ratios:?}");
        let mut s = 987654321u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut p = Particles::default();
        for k in -5..=0 {
            for j in -10..=10 {
                for i in -10..=10 {
                    let r = DVec3::new(i as f64 + 0.3 * rnd(), j as f64 + 0.3 * rnd(), k as f64 + 0.3 * rnd());
                    p.push(r * l0, if k == 0 { Kind::Surface } else { Kind::Water });
                }
            }
        }
        let nb = Neighbours::build(&p.position, re, |_| true);
        let normals = normal_curvatures(&p, &nb, re, l0, 0.0, None, false);
        let quadric = fitted_curvatures(&p, &nb, re, l0, 0.0, None);
        let inner: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface && p.position[i].x.abs() < 6.0 * l0 && p.position[i].y.abs() < 6.0 * l0).collect();
        let rms = |v: &[f64]| (inner.iter().map(|&i| v[i].powi(2)).sum::<f64>() / inner.len() as f64).sqrt() * l0;
        let (n, q) = (rms(&normals), rms(&quadric));
        eprintln!("noise (1/l0): normals' fit {n:.4}, quadric fit {q:.4}");
        assert!(n < 0.5 * q, "noise: normals' fit {n:.4} against the quadric's {q:.4} / l0");
    }

    #[test]
    fn a_flat_surface_reads_zero() {
        let l0 = 1e-3;
        let mut p = Particles::default();
        for k in -4..=0 {
            for j in -6..=6 {
                for i in -6..=6 {
                    p.push(DVec3::new(i as f64, j as f64, k as f64) * l0, if k == 0 { Kind::Surface } else { Kind::Water });
                }
            }
        }
        let re = 3.1 * l0;
        let nb = Neighbours::build(&p.position, re, |_| true);
        let centre = p.position.iter().position(|r| r.length() < 1e-12).unwrap();
        let k = curvatures(&p, &nb, re, l0, 0.5, None)[centre];
        assert!(k.abs() < 1e-6, "kappa {k}");
    }
}
