//! Quality of the reconstructed surface on particle sets with known shapes.

use glam::{DVec3, Vec3};
use mesher::{reconstruct, Mesh, MeshParams};

const L0: f64 = 1e-3;

/// Lattice sites (cell centres of spacing l0) where `inside` holds, in units of l0.
fn lattice(m: i64, inside: impl Fn(DVec3) -> bool) -> Vec<Vec3> {
    let mut v = Vec::new();
    for k in -m..=m {
        for j in -m..=m {
            for i in -m..=m {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                if inside(x) {
                    v.push((x * L0).as_vec3());
                }
            }
        }
    }
    v
}

fn mesh(points: &[Vec3], weights: &[f32], params: &MeshParams) -> Mesh {
    reconstruct(points, weights, L0, params)
}

fn ones(n: usize) -> Vec<f32> {
    vec![1.0; n]
}

/// A ball of radius R = 10 l0 at grid spacing l0/2: closed, and its volume and area within
/// 2% of the ball's (4/3 pi R^3, 4 pi R^2).
#[test]
fn ball_volume_and_area_within_2_percent() {
    let r = 10.0;
    let pts = lattice(12, |x| x.length() <= r);
    let m = mesh(&pts, &ones(pts.len()), &MeshParams::default());
    assert_eq!(m.open_edges(), 0);
    let (rm, pi) = (r * L0, std::f64::consts::PI);
    let (v, a) = (m.volume(), m.area());
    let (v_ball, a_ball) = (4.0 / 3.0 * pi * rm.powi(3), 4.0 * pi * rm * rm);
    assert!((v / v_ball - 1.0).abs() < 0.02, "volume {v:.4e} against {v_ball:.4e}");
    assert!((a / a_ball - 1.0).abs() < 0.02, "area {a:.4e} against {a_ball:.4e}");
}

/// A flat layer of water 6 l0 deep: the top is flat and its normals within 2 degrees of
/// vertical away from the layer's sides.
#[test]
fn flat_layer_has_a_flat_top() {
    let pts = lattice(14, |x| x.x.abs() < 14.0 && x.y.abs() < 14.0 && x.z > 0.0 && x.z < 6.0);
    let m = mesh(&pts, &ones(pts.len()), &MeshParams::default());
    let top: Vec<(Vec3, Vec3)> = m
        .positions
        .iter()
        .zip(&m.normals)
        .filter(|(p, _)| p.z > 5.0e-3 && p.x.abs() < 8e-3 && p.y.abs() < 8e-3)
        .map(|(p, n)| (*p, *n))
        .collect();
    assert!(top.len() > 100);
    let z: Vec<f32> = top.iter().map(|(p, _)| p.z).collect();
    let (zmin, zmax) = z.iter().fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert!(zmax - zmin < 0.05e-3, "top spans {} l0", (zmax - zmin) / 1e-3);
    for (_, n) in &top {
        let deg = n.z.clamp(-1.0, 1.0).acos().to_degrees();
        assert!(deg < 2.0, "normal {n} is {deg} degrees off vertical");
    }
}

/// A dome film one or two particles thick over a water surface (the air inside left out):
/// the mesh is closed, every ray from the dome's centre up through it crosses the dome, and
/// the dome's thickness in the mesh is within 1.5 l0 of the film's.
#[test]
fn thin_dome_stays_closed_and_thin() {
    let params = MeshParams::default();
    let r = 8.0;
    for layers in [1.0, 2.0] {
        let water: Vec<Vec3> = lattice(16, |x| x.x.abs() < 14.0 && x.y.abs() < 14.0 && x.z < 0.0 && x.z > -6.0 && x.length() >= r);
        let film: Vec<Vec3> = lattice(16, |x| x.z > 0.0 && x.length() >= r && x.length() < r + layers);
        let weights: Vec<f32> = water.iter().map(|_| 1.0).chain(film.iter().map(|_| params.film_weight as f32)).collect();
        let pts: Vec<Vec3> = water.iter().chain(&film).copied().collect();
        let m = mesh(&pts, &weights, &params);
        assert_eq!(m.open_edges(), 0, "{layers} layer(s): open edges");
        let (thin, thick) = m.dome_sealed(Vec3::new(0.0, 0.0, 0.5e-3), 75.0).unwrap_or_else(|| panic!("{layers} layer(s): a ray got through the dome"));
        let worst = ((thin as f64 - layers * L0).abs()).max((thick as f64 - layers * L0).abs());
        assert!(worst < 1.5 * L0, "{layers} layer(s): thickness off by {} l0", worst / L0);
    }
}

/// Every vertex lies within the kernel radius of a particle that was meshed.
#[test]
fn no_vertex_beyond_the_kernel_radius() {
    let params = MeshParams::default();
    let pts = lattice(10, |x| x.length() < 6.0 || (x.z > 5.0 && x.z < 7.0 && x.x.abs() < 9.0));
    let m = mesh(&pts, &ones(pts.len()), &params);
    let h = (params.kernel_radius * L0) as f32;
    for v in &m.positions {
        let d = pts.iter().map(|p| p.distance(*v)).fold(f32::MAX, f32::min);
        assert!(d <= h, "vertex {v} is {} l0 from the nearest particle", d / 1e-3);
    }
}

#[test]
fn same_mesh_at_any_thread_count() {
    let pts = lattice(8, |x| x.length() < 6.0 || (x.z > 4.0 && x.x > 0.0));
    let w = ones(pts.len());
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let three = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let a = one.install(|| mesh(&pts, &w, &MeshParams::default()));
    let b = three.install(|| mesh(&pts, &w, &MeshParams::default()));
    assert_eq!(a, b);
    assert_eq!(a.open_edges(), 0);
}

/// Taubin smoothing keeps a ball's volume (it is the point of the mu step) within 1%.
#[test]
fn taubin_smoothing_keeps_volume() {
    let pts = lattice(8, |x| x.length() <= 6.0);
    let plain = mesh(&pts, &ones(pts.len()), &MeshParams::default());
    let smooth = mesh(&pts, &ones(pts.len()), &MeshParams { smoothing_iterations: 5, ..Default::default() });
    assert_eq!(smooth.triangles, plain.triangles);
    assert!((smooth.volume() / plain.volume() - 1.0).abs() < 0.01);
}

/// Distance from `p` to the triangle `a b c`.
fn point_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> f32 {
    let n = (b - a).cross(c - a);
    let len = n.length();
    if len > 0.0 {
        let n = n / len;
        let q = p - n * (p - a).dot(n);
        let inside = [(a, b), (b, c), (c, a)].iter().all(|(u, v)| (*v - *u).cross(q - *u).dot(n) >= 0.0);
        if inside {
            return (p - q).length();
        }
    }
    let seg = |u: Vec3, v: Vec3| {
        let t = ((p - u).dot(v - u) / (v - u).length_squared().max(1e-30)).clamp(0.0, 1.0);
        (p - (u + (v - u) * t)).length()
    };
    seg(a, b).min(seg(b, c)).min(seg(c, a))
}

/// Temporal coherence: still water whose particles wander by up to 0.01 l0 from frame to
/// frame (a hydrostatic tank's jitter) keeps its free surface within 0.05 l0 of where it
/// was: the mesher adds no flicker of its own. Measured as each vertex's distance to the
/// previous frame's surface (vertices may slide along it, which does not show).
#[test]
fn still_surface_barely_changes_between_frames() {
    let base = lattice(12, |x| x.x.abs() < 12.0 && x.y.abs() < 12.0 && x.z > 0.0 && x.z < 8.0);
    let mut seed = 7u64;
    let mut rnd = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) as f32
    };
    let frame = |pts: &[Vec3]| mesh(pts, &ones(pts.len()), &MeshParams::default());
    let top = |p: &Vec3| p.z > 7.0e-3 && p.x.abs() < 8e-3 && p.y.abs() < 8e-3;
    let mut prev = frame(&base);
    let mut worst = 0.0f32;
    for _ in 0..4 {
        let moved: Vec<Vec3> = base.iter().map(|p| *p + Vec3::new(rnd(), rnd(), rnd()) * (0.02e-3)).collect();
        let now = frame(&moved);
        let tris: Vec<[Vec3; 3]> = prev
            .triangles
            .iter()
            .map(|t| t.map(|i| prev.positions[i as usize]))
            .filter(|t| t.iter().any(|p| p.z > 6.5e-3))
            .collect();
        let vs: Vec<&Vec3> = now.positions.iter().filter(|p| top(p)).collect();
        assert!(vs.len() > 100);
        for v in vs {
            worst = worst.max(tris.iter().map(|t| point_triangle(*v, t[0], t[1], t[2])).fold(f32::MAX, f32::min));
        }
        prev = now;
    }
    assert!(worst < 0.05e-3, "the surface moves by {} l0 between frames", worst / 1e-3);
}

/// A pool of jittered particles (a block 40 x 40 x 8 l0, each moved by up to 0.3 l0 in each
/// direction, as moving water's particles are): the weighted Laplacian smoothing takes most
/// of the dimples out of its top (against the plain field's), `keep_volume` holds the mesh
/// to the particles' volume (N l0^3) to 0.2%, and a lone drop of 7 particles, with few
/// particles about its vertices, keeps its size (the weights leave it alone).
#[test]
fn weighted_laplacian_smooths_a_jittered_pool_and_keeps_volume_and_drops() {
    let mut rng = 12345u64;
    let mut next = || {
        rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((rng >> 33) as f64 / (1u64 << 31) as f64) - 0.5
    };
    let mut pts = Vec::new();
    for k in 0..8 {
        for j in -20..20 {
            for i in -20..20 {
                let x = DVec3::new(i as f64 + 0.5 + 0.6 * next(), j as f64 + 0.5 + 0.6 * next(), k as f64 + 0.5 + 0.6 * next());
                pts.push((x * L0).as_vec3());
            }
        }
    }
    let drop_centre = DVec3::new(0.0, 0.0, 14.0);
    for d in [DVec3::ZERO, DVec3::X, -DVec3::X, DVec3::Y, -DVec3::Y, DVec3::Z, -DVec3::Z] {
        pts.push(((drop_centre + d) * L0).as_vec3());
    }
    let probe = mesher::roughness::Probe {
        axis: [0.0, 0.0],
        level: 8.0 * L0,
        pool_radii: [0.0, 15.0 * L0],
        pool_band: 2.0 * L0,
        dimple_radius: 2.0 * L0,
        profile_ring: 0.1 * L0,
        cap_above: 1.0,
        cap_radius: 0.0,
    };
    let plain = mesh(&pts, &ones(pts.len()), &MeshParams::default());
    let params = MeshParams { laplacian_iterations: 50, keep_volume: true, ..Default::default() };
    let smooth = mesh(&pts, &ones(pts.len()), &params);
    let (p, s) = (mesher::roughness::pool(&plain, &probe).unwrap(), mesher::roughness::pool(&smooth, &probe).unwrap());
    assert!(s.dimple_tilt_rms_deg < 0.4 * p.dimple_tilt_rms_deg, "dimples' tilt {:.2} deg smoothed against {:.2} plain", s.dimple_tilt_rms_deg, p.dimple_tilt_rms_deg);
    assert!(s.dimple_height_rms < 0.4 * p.dimple_height_rms, "dimples' height {:.2e} m smoothed against {:.2e} plain", s.dimple_height_rms, p.dimple_height_rms);
    let target = pts.len() as f64 * L0.powi(3);
    assert!((smooth.volume() / target - 1.0).abs() < 2e-3, "volume {:.5e} against {target:.5e}", smooth.volume());
    assert_eq!(smooth.open_edges(), 0);
    // The drop: the vertices above the pool's reach, their mean distance from its centre
    // within 15% of the plain mesh's.
    let radius = |m: &Mesh| {
        let c = (drop_centre * L0).as_vec3();
        let v: Vec<f32> = m.positions.iter().filter(|x| x.z > 11.0 * L0 as f32).map(|x| x.distance(c)).collect();
        v.iter().sum::<f32>() / v.len().max(1) as f32
    };
    let (rp, rs) = (radius(&plain), radius(&smooth));
    assert!(rp > 0.0 && (rs / rp - 1.0).abs() < 0.15, "drop radius {rs:.3e} smoothed against {rp:.3e}");
}

/// A block of water against a wall (the tank's side at x = 0 and its floor, their particles
/// beyond them): smoothed alone, its vertices along the wall move (the edge is rounded off as
/// a free edge would be); smoothed against the wall ([`mesher::reconstruct_against`]), every
/// vertex within the kernel radius of a wall particle stays where the field put it, and the
/// free top is still smoothed.
#[test]
fn the_smoothing_holds_the_surface_along_a_wall() {
    let mut pts = Vec::new();
    let mut walls = Vec::new();
    for k in -3..8 {
        for j in -10..10 {
            for i in -3..20 {
                let x = (DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * L0).as_vec3();
                if i < 0 || k < 0 {
                    walls.push(x);
                } else {
                    pts.push(x);
                }
            }
        }
    }
    let raw = reconstruct(&pts, &ones(pts.len()), L0, &MeshParams::default());
    let params = MeshParams { laplacian_iterations: 50, keep_volume: true, ..Default::default() };
    let free = reconstruct(&pts, &ones(pts.len()), L0, &params);
    let held = mesher::reconstruct_against(&pts, &ones(pts.len()), &walls, L0, &params);
    assert_eq!((free.triangles.len(), held.triangles.len()), (raw.triangles.len(), raw.triangles.len()));
    let h = (2.0 * L0) as f32;
    let near_wall: Vec<usize> = (0..raw.positions.len()).filter(|&i| walls.iter().any(|w| w.distance(raw.positions[i]) < h)).collect();
    let moved = |m: &Mesh| near_wall.iter().map(|&i| m.positions[i].distance(raw.positions[i])).fold(0.0f32, f32::max);
    assert!(moved(&free) > 0.2 * L0 as f32, "free: the wall's vertices moved at most {} m", moved(&free));
    assert_eq!(moved(&held), 0.0, "held: the wall's vertices moved");
    // The top's middle, far from the wall, smoothed and offset in both.
    let mid = raw.positions.iter().position(|x| (x.x - 10e-3).abs() < 0.3e-3 && x.y.abs() < 0.3e-3 && x.z > 7e-3).expect("a vertex on the top");
    assert!((held.positions[mid].z - free.positions[mid].z).abs() < 0.2 * L0 as f32);
}
