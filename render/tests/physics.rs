//! The renderer against analytic expectations: a glass ball inverts what is behind it, and a
//! lossless dielectric in a uniform world neither loses nor makes light.

use glam::Vec3;
use mesher::Mesh;
use render::scattering::refract;
use render::{render_frame, Backdrop, Camera, Environment, EnvironmentKind, RenderParams, Stage};

/// Where a ray from `o` along `d` through a ball (centre `c`, radius `r`, index `eta`)
/// leaves it, refracted twice; `None` if it misses.
fn through_ball(o: Vec3, d: Vec3, c: Vec3, r: f32, eta: f32) -> Option<(Vec3, Vec3)> {
    let hit = |o: Vec3, d: Vec3, far: bool| {
        let oc = o - c;
        let b = oc.dot(d);
        let disc = b * b - (oc.length_squared() - r * r);
        if disc < 0.0 {
            return None;
        }
        let t = if far { -b + disc.sqrt() } else { -b - disc.sqrt() };
        (t > 0.0).then_some(o + d * t)
    };
    let p1 = hit(o, d, false)?;
    let n1 = (p1 - c).normalize();
    let d1 = refract(-d, n1, eta)?;
    let p2 = hit(p1 + d1 * 1e-6, d1, true)?;
    let n2 = (c - p2).normalize();
    let d2 = refract(-d1, n2, 1.0 / eta)?;
    Some((p2, d2))
}

/// A glass ball (n = 1.5) before a checker wall: the image through it is inverted, and
/// each pixel near the centre shows the square the analytic two-refraction trace predicts.
#[test]
fn glass_sphere_inverts_the_checkerboard() {
    let (c, r, eta) = (Vec3::new(0.0, 0.0, 0.05), 0.01f32, 1.5f32);
    let mesh = Mesh::uv_sphere(c, r, 256, 128);
    let stage = Stage {
        tank: ([-0.05, -0.02, -1.0], [0.05, 0.02, 0.1]),
        checker_size: 0.004,
        backdrop_distance: 0.03,
        backdrop: Backdrop::Checker,
        checker_albedo: [[1.0; 3], [0.0; 3]],
        ..Default::default()
    };
    let back_y = stage.tank.1[1] + stage.backdrop_distance;
    let cam = Camera { position: [0.0, -0.3, 0.05], target: [0.0, 0.0, 0.05], fov_deg: 6.0 };
    // The path tracer's own image, split at the first two hits (no denoiser: this checks
    // the transport, pixel by pixel).
    let params = RenderParams { width: 96, height: 96, spp: 16, split_depth: 2, denoise: false, absorption: [0.0; 3], ior: eta, ..Default::default() };
    let img = render_frame(&mesh, &cam, &stage, &params, &params.environment().unwrap()).unwrap();
    let proj = render::Projection::new(&cam, params.width, params.height);
    let parity = |x: f32, z: f32| {
        let s = stage.checker_size;
        let (u, v) = (x - stage.tank.0[0], z - stage.tank.0[2]);
        (((u / s).floor() as i64 + (v / s).floor() as i64).rem_euclid(2), (u / s).fract().min(1.0 - (u / s).fract()).min((v / s).fract().min(1.0 - (v / s).fract())))
    };
    let (mut checked, mut inverted) = (0, 0);
    for py in 30..66 {
        for px in 30..66 {
            let d = proj.direction(px as f32 + 0.5, py as f32 + 0.5);
            let Some((p2, d2)) = through_ball(proj.origin, d, c, r, eta) else { continue };
            if d2.y <= 0.0 {
                continue;
            }
            let t = (back_y - p2.y) / d2.y;
            let q = p2 + d2 * t;
            // Straight through (no ball) the ray would have met the wall at x0.
            let x0 = proj.origin.x + d.x * (back_y - proj.origin.y) / d.y;
            if (x0 - c.x).abs() > 1e-4 && (q.x - c.x).signum() != (x0 - c.x).signum() {
                inverted += 1;
            }
            let (want, edge) = parity(q.x, q.z);
            if edge < 0.15 {
                continue;
            }
            let l = img.pixels[(px + params.width * py) as usize].x;
            let got = if l > 0.5 { 0 } else { 1 };
            assert_eq!(got, want, "pixel ({px}, {py}): radiance {l}, expected square {want}");
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} pixels checked");
    assert!(inverted > checked / 2, "the trace itself is not inverted: {inverted} of {checked}");
}

/// A water slab (no absorption) in a world of uniform radiance 1: the mean over the slab's
/// pixels stays within 2% of 1.
#[test]
fn lossless_slab_conserves_energy() {
    let (lo, hi) = (Vec3::new(-0.02, -0.005, 0.02), Vec3::new(0.02, 0.005, 0.06));
    let mesh = Mesh::cuboid(lo, hi);
    assert!(mesh.volume() > 0.0, "the slab is wound outwards");
    let stage = Stage {
        tank: ([-1.0, -1.0, -10.0], [1.0, 1.0, 1.0]),
        backdrop: Backdrop::None,
        checker_albedo: [[1.0; 3], [1.0; 3]],
        floor_albedo: [1.0; 3],
        ..Default::default()
    };
    let params = RenderParams {
        width: 64,
        height: 48,
        spp: 64,
        absorption: [0.0; 3],
        environment: EnvironmentKind::Uniform,
        sky_zenith: [1.0; 3],
        floor_light: [1.0; 3],
        ..Default::default()
    };
    let env = params.environment().unwrap();
    assert!(matches!(env, Environment::Uniform(_)));
    let cam = Camera { position: [0.03, -0.15, 0.07], target: [0.0, 0.0, 0.04], fov_deg: 12.0 };
    let img = render_frame(&mesh, &cam, &stage, &params, &env).unwrap();
    let proj = render::Projection::new(&cam, params.width, params.height);
    // Pixels whose centre ray meets the slab.
    let (mut sum, mut n) = (0.0f64, 0usize);
    for py in 0..params.height {
        for px in 0..params.width {
            let d = proj.direction(px as f32 + 0.5, py as f32 + 0.5);
            if !mesh.ray_hits(proj.origin, d).is_empty() {
                sum += img.pixels[(px + params.width * py) as usize].x as f64;
                n += 1;
            }
        }
    }
    assert!(n > 300, "the slab covers {n} pixels");
    let mean = sum / n as f64;
    assert!((mean - 1.0).abs() < 0.02, "mean radiance through the slab {mean}");
}
