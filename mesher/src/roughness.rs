//! How smooth a mesh is where the water is smooth: figures to hold a surface against the
//! still pool and the spherical cap of a floating bubble.
//!
//! - **Pool**: the upward faces (normal within 60 degrees of +z) of an annulus about the
//!   bubble's vertical axis, within a band of the still level. A pool at rest is flat: its
//!   heights' RMS about their mean and its faces' RMS tilt from the vertical measure the
//!   dimples of the particle lattice, and also the slope of a meniscus or a wave. The
//!   *dimples* apart from those: each face against the faces within [`Probe::dimple_radius`]
//!   of it (their area-weighted mean normal and centroid), its tilt from that mean normal
//!   and its height above that local plane; a surface smooth at that scale scores zero
//!   whatever its slope. The *relief about the profile*: a floating bubble's pool at rest
//!   is its meniscus, axisymmetric (Young-Laplace) but not flat; each face's height against
//!   the mean height of its ring about the axis ([`Probe::profile_ring`] wide), and its tilt
//!   from the ring's mean normal (its mean radial slope), measure what is not that profile.
//!   Each face counts by its area, so a fine or a coarse triangulation of the same surface
//!   gives the same figures.
//! - **Cap**: the vertices above a height within a radius of the axis, against their
//!   least-squares sphere (the algebraic fit `|x|^2 = 2 c.x + d`, Pratt 1987): a film at
//!   rest under a uniform pressure difference is a sphere (Young-Laplace), so the RMS
//!   distance from it measures what the mesher adds.
//! - **Volume**: the mesh's enclosed volume ([`Mesh::volume`]) against the particles'.
//!
//! All lengths in metres, angles in degrees.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

use crate::mesh::Mesh;

/// Where to look: the bubble's axis, the still level and the two regions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The vertical axis's x and y (m).
    pub axis: [f64; 2],
    /// The still water level (m).
    pub level: f64,
    /// The pool's annulus, inner and outer radius from the axis (m).
    pub pool_radii: [f64; 2],
    /// The pool's band about the level, each way (m).
    pub pool_band: f64,
    /// The scale below which the pool's relief counts as dimples (m): about two particle
    /// spacings, the lattice's longest wavelength.
    pub dimple_radius: f64,
    /// Width of the rings about the axis over which the pool's profile is averaged (m).
    pub profile_ring: f64,
    /// The cap: vertices higher than this above the level (m) ...
    pub cap_above: f64,
    /// ... and within this radius of the axis (m).
    pub cap_radius: f64,
}

/// A flat pool's figures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pool {
    /// Area-weighted RMS of the faces' heights about their mean (m).
    pub height_rms: f64,
    /// Area-weighted RMS of the faces' tilt from +z (degrees).
    pub tilt_rms_deg: f64,
    /// Area-weighted RMS of the faces' tilt from the mean normal of the faces within
    /// `dimple_radius` (degrees).
    pub dimple_tilt_rms_deg: f64,
    /// Area-weighted RMS of the faces' heights above the plane of those faces (m).
    pub dimple_height_rms: f64,
    /// Area-weighted RMS of the faces' heights about their ring's mean height (m).
    pub profile_height_rms: f64,
    /// Area-weighted RMS of the faces' tilt from their ring's mean normal (degrees).
    pub profile_tilt_rms_deg: f64,
    /// Area of the faces counted (m^2).
    pub area: f64,
    pub faces: usize,
}

/// A cap's figures against its least-squares sphere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cap {
    /// RMS distance of the vertices from the sphere (m).
    pub rms: f64,
    /// The sphere's radius (m).
    pub radius: f64,
    pub vertices: usize,
}

/// The pool's figures of `mesh` under `probe`; `None` when no face lies in the annulus.
pub fn pool(mesh: &Mesh, probe: &Probe) -> Option<Pool> {
    let axis = DVec3::new(probe.axis[0], probe.axis[1], 0.0);
    // (centroid, unit normal, area) of each face of the pool.
    let faces: Vec<(DVec3, DVec3, f64)> = mesh
        .triangles
        .iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
            let cross = (b - a).cross(c - a);
            let area = 0.5 * cross.length();
            let n = cross / (2.0 * area);
            let centre = (a + b + c) / 3.0;
            let r = (centre - axis).truncate().length();
            let keep = area > 0.0 && n.z >= 0.5 && r >= probe.pool_radii[0] && r <= probe.pool_radii[1] && (centre.z - probe.level).abs() <= probe.pool_band;
            keep.then_some((centre, n, area))
        })
        .collect();
    let w: f64 = faces.iter().map(|f| f.2).sum();
    if faces.is_empty() || w <= 0.0 {
        return None;
    }
    let mean = faces.iter().map(|f| f.2 * f.0.z).sum::<f64>() / w;
    let height_ms = faces.iter().map(|f| f.2 * (f.0.z - mean).powi(2)).sum::<f64>() / w;
    let tilt_ms = faces.iter().map(|f| f.2 * f.1.z.clamp(-1.0, 1.0).acos().to_degrees().powi(2)).sum::<f64>() / w;
    // Faces bucketed in x and y by cells of the dimple radius.
    let rho = probe.dimple_radius.max(1e-9);
    let cell = |p: DVec3| ((p.x / rho).floor() as i64, (p.y / rho).floor() as i64);
    let mut buckets: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, f) in faces.iter().enumerate() {
        buckets.entry(cell(f.0)).or_default().push(i);
    }
    let (mut dt2, mut dh2) = (0.0, 0.0);
    for (c, n, area) in &faces {
        let (cx, cy) = cell(*c);
        let (mut sn, mut sc, mut sw) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for bx in cx - 1..=cx + 1 {
            for by in cy - 1..=cy + 1 {
                for &j in buckets.get(&(bx, by)).map_or(&[][..], Vec::as_slice) {
                    let (cj, nj, aj) = faces[j];
                    if cj.distance_squared(*c) <= rho * rho {
                        sn += aj * nj;
                        sc += aj * cj;
                        sw += aj;
                    }
                }
            }
        }
        let local = sn.normalize_or_zero();
        dt2 += area * n.dot(local).clamp(-1.0, 1.0).acos().to_degrees().powi(2);
        dh2 += area * (*c - sc / sw).dot(local).powi(2);
    }
    let (profile_height, profile_tilt) = about_profile(&faces, axis, probe.profile_ring, w);
    Some(Pool {
        height_rms: height_ms.max(0.0).sqrt(),
        tilt_rms_deg: tilt_ms.sqrt(),
        dimple_tilt_rms_deg: (dt2 / w).sqrt(),
        dimple_height_rms: (dh2 / w).sqrt(),
        profile_height_rms: profile_height,
        profile_tilt_rms_deg: profile_tilt,
        area: w,
        faces: faces.len(),
    })
}

/// The RMS height (m) and tilt (degrees) of the pool's `faces` (centroid, unit normal,
/// area; `w` their total area) about their rings' profile: in each ring `ring` wide about
/// `axis`, the area-weighted mean height and mean radial component `s` of the normal, whose
/// mean normal is `s e_r + sqrt(1 - s^2) e_z` (no swirl about the axis).
fn about_profile(faces: &[(DVec3, DVec3, f64)], axis: DVec3, ring: f64, w: f64) -> (f64, f64) {
    let ring = ring.max(1e-12);
    let radial = |c: DVec3| (c - axis).truncate().normalize_or_zero();
    let of = |c: DVec3| ((c - axis).truncate().length() / ring).floor() as i64;
    // Per ring: area, area times height, area times the normal's radial component.
    let mut rings: HashMap<i64, (f64, f64, f64)> = HashMap::new();
    for (c, n, a) in faces {
        let e = rings.entry(of(*c)).or_default();
        e.0 += a;
        e.1 += a * c.z;
        e.2 += a * n.truncate().dot(radial(*c));
    }
    let (mut h2, mut t2) = (0.0, 0.0);
    for (c, n, a) in faces {
        let (ra, rz, rs) = rings[&of(*c)];
        let s = (rs / ra).clamp(-1.0, 1.0);
        let mean = (radial(*c) * s).extend((1.0 - s * s).sqrt());
        h2 += a * (c.z - rz / ra).powi(2);
        t2 += a * n.dot(mean).clamp(-1.0, 1.0).acos().to_degrees().powi(2);
    }
    ((h2 / w).sqrt(), (t2 / w).sqrt())
}

/// The cap's figures of `mesh` under `probe`: the vertices above `level + cap_above` within
/// `cap_radius` of the axis whose normal (from its faces) points away from the axis's point at the level
/// (the outer side of a closed shell; both sides of a sheet, whose normals point either
/// way, are taken when `both_sides`); `None` for fewer than 10 vertices.
pub fn cap(mesh: &Mesh, probe: &Probe, both_sides: bool) -> Option<Cap> {
    let base = DVec3::new(probe.axis[0], probe.axis[1], probe.level);
    let normals = Mesh::face_normals(&mesh.positions, &mesh.triangles);
    let points: Vec<DVec3> = mesh
        .positions
        .iter()
        .zip(&normals)
        .map(|(x, n)| (x.as_dvec3(), n.as_dvec3()))
        .filter(|(x, n)| {
            let d = *x - base;
            d.z > probe.cap_above && d.truncate().length() < probe.cap_radius && (both_sides || n.dot(d) > 0.0)
        })
        .map(|(x, _)| x)
        .collect();
    let (centre, radius) = fit_sphere(&points)?;
    let ms = points.iter().map(|p| (p.distance(centre) - radius).powi(2)).sum::<f64>() / points.len() as f64;
    Some(Cap { rms: ms.sqrt(), radius, vertices: points.len() })
}

/// The least-squares sphere through `points`, `(centre, radius)`: the linear fit of
/// `|x|^2 = 2 c.x + d` (d = R^2 - |c|^2) about the points' centroid, solved by its normal
/// equations; `None` for fewer than 10 points or a degenerate set (all on a plane).
pub fn fit_sphere(points: &[DVec3]) -> Option<(DVec3, f64)> {
    if points.len() < 10 {
        return None;
    }
    let weighted: Vec<(DVec3, f64)> = points.iter().map(|p| (*p, 1.0)).collect();
    fit_sphere_weighted(&weighted)
}

/// The weighted least-squares sphere through `(point, weight)` pairs (see [`fit_sphere`]);
/// `None` for a degenerate set.
pub fn fit_sphere_weighted(points: &[(DVec3, f64)]) -> Option<(DVec3, f64)> {
    let sw: f64 = points.iter().map(|p| p.1).sum();
    if points.len() < 4 || sw <= 0.0 {
        return None;
    }
    let o = points.iter().map(|(p, w)| *p * *w).sum::<DVec3>() / sw;
    // Unknowns (cx, cy, cz, d) relative to o; rows [2x, 2y, 2z, 1] -> |x|^2.
    let mut ata = [[0.0f64; 4]; 4];
    let mut atb = [0.0f64; 4];
    for (p, w) in points {
        let q = *p - o;
        let row = [2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0];
        let rhs = q.length_squared();
        for i in 0..4 {
            for j in 0..4 {
                ata[i][j] += w * row[i] * row[j];
            }
            atb[i] += w * row[i] * rhs;
        }
    }
    let s = solve4(ata, atb)?;
    let c = DVec3::new(s[0], s[1], s[2]);
    let r2 = s[3] + c.length_squared();
    (r2 > 0.0).then(|| (o + c, r2.sqrt()))
}

/// Gaussian elimination with partial pivoting on a 4x4 system; `None` when singular.
fn solve4(mut a: [[f64; 4]; 4], mut b: [f64; 4]) -> Option<[f64; 4]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..4 {
        let piv = (col..4).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..4 {
            let f = a[row][col] / a[col][col];
            for k in col..4 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 4];
    for row in (0..4).rev() {
        let s: f64 = (row + 1..4).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// The mesh's volume against `particles` (m^3): `mesh / particles - 1`.
pub fn volume_error(mesh: &Mesh, particles: f64) -> f64 {
    mesh.volume() / particles - 1.0
}

/// Vertices of `mesh` as f64 (for fits over meshes of f32 vertices).
pub fn vertices(mesh: &Mesh) -> Vec<DVec3> {
    mesh.positions.iter().map(Vec3::as_dvec3).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn probe() -> Probe {
        Probe { axis: [0.0, 0.0], level: 0.0, pool_radii: [0.016, 0.022], pool_band: 0.002, dimple_radius: 0.002, profile_ring: 1e-4, cap_above: 0.005, cap_radius: 0.009 }
    }

    #[test]
    fn sphere_fit_recovers_a_sphere_and_its_noise() {
        let m = Mesh::uv_sphere(Vec3::new(0.001, -0.002, -0.004), 0.012, 64, 32);
        let c = cap(&m, &probe(), false).expect("cap vertices");
        assert!((c.radius - 0.012).abs() < 1e-7, "radius {}", c.radius);
        assert!(c.rms < 1e-7, "rms {}", c.rms);
        // A bump of 100 um on every other ring shows as about 50 um RMS.
        let mut bumpy = m.clone();
        for (k, p) in bumpy.positions.iter_mut().enumerate() {
            if (k / 64) % 2 == 0 {
                let c0 = Vec3::new(0.001, -0.002, -0.004);
                *p = c0 + (*p - c0) * (1.0 + 1e-4 / 0.012);
            }
        }
        let c = cap(&bumpy, &probe(), false).expect("cap vertices");
        assert!((c.rms - 5e-5).abs() < 1e-5, "rms {}", c.rms);
    }

    /// A square sheet 60 mm across of `n` x `n` quads at the heights `z(x, y)`, wound up.
    fn sheet(n: u32, z: impl Fn(f32, f32) -> f32) -> Mesh {
        let mut m = Mesh::default();
        for j in 0..=n {
            for i in 0..=n {
                let (x, y) = (-0.03 + 0.06 * i as f32 / n as f32, -0.03 + 0.06 * j as f32 / n as f32);
                m.positions.push(Vec3::new(x, y, z(x, y)));
                m.normals.push(Vec3::Z);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                m.triangles.push([a, a + 1, a + n + 2]);
                m.triangles.push([a, a + n + 2, a + n + 1]);
            }
        }
        m
    }

    #[test]
    fn flat_pool_has_no_tilt_and_a_tilted_one_its_angle() {
        let p = pool(&sheet(120, |_, _| 0.0), &probe()).expect("pool faces");
        assert!(p.tilt_rms_deg < 1e-3 && p.height_rms < 1e-9, "{p:?}");
        let slope = 5f32.to_radians().tan();
        let p = pool(&sheet(120, |x, _| 0.0001 + slope * x * 0.01), &probe()).expect("pool faces");
        assert!(p.tilt_rms_deg < 0.1, "{p:?}");
        let p = pool(&sheet(120, |x, _| slope * (x - 0.019)), &probe()).expect("pool faces");
        assert!((p.tilt_rms_deg - 5.0).abs() < 1e-2, "tilt {}", p.tilt_rms_deg);
        // A plane however tilted has no dimples.
        assert!(p.dimple_tilt_rms_deg < 1e-2 && p.dimple_height_rms < 1e-7, "{p:?}");
        // A cone (a meniscus' slope, the same all round the axis) is its own profile.
        let p = pool(&sheet(600, |x, y| slope * (x.hypot(y) - 0.019)), &probe()).expect("pool faces");
        assert!((p.tilt_rms_deg - 5.0).abs() < 0.05, "tilt {}", p.tilt_rms_deg);
        assert!(p.profile_tilt_rms_deg < 0.05 && p.profile_height_rms < 3e-6, "{p:?}");
        // Ripples of amplitude 50 um: height RMS 50 / sqrt(2) um.
        let p = pool(&sheet(600, |x, _| 5e-5 * (x * std::f32::consts::TAU / 0.002).sin()), &probe()).expect("pool faces");
        assert!((p.height_rms - 5e-5 / 2f64.sqrt()).abs() < 3e-6, "{p:?}");
        // Ripples of 2 mm wavelength are dimples at the scale of 2 mm: most of their height
        // and tilt shows (their slope's RMS, atan(2 pi 50 um / 2 mm) / sqrt 2 = 6.3 degrees).
        assert!(p.dimple_height_rms > 0.6 * p.height_rms && p.dimple_tilt_rms_deg > 4.0, "{p:?}");
        // Ripples along x are not axisymmetric: about the rings' profile, nearly all of
        // their height and tilt remains.
        assert!(p.profile_height_rms > 0.9 * p.height_rms && p.profile_tilt_rms_deg > 0.9 * p.tilt_rms_deg, "{p:?}");
    }
}
