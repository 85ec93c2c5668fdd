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
//! **Sharpened** (`surface_tension.curvature_sharpen = true`). The fit's curvatures less
//! their average's loss, `2 kappa - <kappa>` ([`sharpen`], an unsharp mask, in the
//! average's place): the fit reads a wave at `F` of its curvature and the average
//! multiplies that by `A`, so the sharpened curvature reads `F (2 - A)`, and for this fit
//! and this average `2 - A` is close to `1 / F`. By the quadric it reads 0.97, 1.03, 1.03
//! and 1.02 of a wave's curvature at 6, 8, 12 and 24 l0, by the normals' fit 0.54, 0.74,
//! 0.90 and 0.98 (`the_sharpened_curvature_reads_short_waves`); its noise on a disordered
//! flat surface is 1.75 times the fit alone's, 5.5 times the averaged fit's. A capillary
//! wave of 10 l0 then runs within 3% of its period with the centroid surface's hydrostatic
//! extrapolation, 16% with the pressure gradient's (validation case `standing_wave`).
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
    /// Whether the fitted curvatures are sharpened by their average, `2 kappa - <kappa>`
    /// (`surface_tension.curvature_sharpen`; in the average's place).
    pub sharpen: bool,
}

impl SurfaceTensionModel for PressureJump {
    fn name(&self) -> &'static str {
        "pressure_jump"
    }

    fn describe(&self) -> String {
        let fit = match self.fit {
            CurvatureFit::Quadric => "quadric",
            CurvatureFit::Normals => "normals'",
        };
        let filter = match (self.sharpen, self.average) {
            (true, _) => "sharpened",
            (false, true) => "averaged",
            (false, false) => "not averaged",
        };
        format!("pressure_jump, the {fit} fit's curvature {filter}")
    }

    fn sigma(&self) -> f64 {
        self.sigma
    }

    fn accelerations(&self, _p: &Particles, _nb: &Neighbours) -> Option<Vec<DVec3>> {
        None
    }

    fn surface_pressure(&self, p: &Particles, nb: &Neighbours) -> Option<Vec<f64>> {
        let raw = raw_curvatures(p, nb, self.fit, self.re, self.l0, self.depth, self.walls);
        let kappa = if self.sharpen { sharpen(&raw, nb, self.re) } else { filtered(raw, nb, self.re, self.average) };
        Some(kappa.into_iter().map(|k| self.sigma * k).collect())
    }
}

/// The fitted curvatures averaged once over the surface neighbours ([`smooth`]) if
/// `average`, else as fitted; zero where there is no surface to fit.
fn filtered(raw: Vec<Option<f64>>, nb: &Neighbours, re: f64, average: bool) -> Vec<f64> {
    if average {
        smooth(&raw, nb, re)
    } else {
        raw.into_iter().map(|k| k.unwrap_or(0.0)).collect()
    }
}

/// Each surface particle's own fitted curvature (1/m) by `fit`, `None` where there is no
/// surface to fit (and off the surface).
pub fn raw_curvatures(p: &Particles, nb: &Neighbours, fit: CurvatureFit, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Vec<Option<f64>> {
    match fit {
        CurvatureFit::Quadric => (0..p.len()).into_par_iter().map(|i| fitted_curvature(p, nb, i, re, l0, depth, walls)).collect(),
        CurvatureFit::Normals => {
            let normals = surface_normals(p, nb, re, walls);
            (0..p.len()).into_par_iter().map(|i| normal_fit_curvature(p, nb, &normals, i, re, l0, depth, walls)).collect()
        }
    }
}

/// The fitted curvatures sharpened by their average ([`smooth`]): `2 kappa - <kappa>`, an
/// unsharp mask. The fit over `re` reads a wave of wavelength `lambda` at a fraction
/// `F(lambda)` of its curvature and the average multiplies that by `A(lambda)`, so the
/// sharpened curvature reads `F (2 - A)`: to first order in the average's loss, the fit's
/// own loss undone too where `F` and `A` fall together (the module doc's resolution).
/// Zero off the surface and where there is no surface to fit.
pub fn sharpen(raw: &[Option<f64>], nb: &Neighbours, re: f64) -> Vec<f64> {
    let mean = smooth(raw, nb, re);
    raw.par_iter().zip(&mean).map(|(k, m)| k.map_or(0.0, |k| 2.0 * k - m)).collect()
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
    // The particle itself adds nothing; its mirror images do.
    let (idx, dist) = nb.of(i);
    let points = std::iter::once((i, 0.0)).chain(idx.iter().zip(dist).map(|(&j, &d)| (j as usize, d)));
    for (j, d) in points {
        let Some(nj) = normals[j] else { continue };
        let rj = p.position[j];
        if j != i {
            add(rj - ri, nj - ni, weight(d, re));
            count += 1;
        }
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
mod tests;
