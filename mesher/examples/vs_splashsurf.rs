//! Our mesher against splashsurf_lib on the same particles at the same grid spacing: a frame
//! of the paper's size (a 50 x 50 x 30 mm block of water at l0 = 1 mm with a cavity of
//! radius 10 mm and a one-layer dome over it, about 73,500 particles), meshed by both in
//! one process. Prints both times, both triangle counts, the ratio, and whether each kept
//! the dome sealed; `--json` prints one JSON object instead.
//!
//! `cargo run --release -p mesher --example vs_splashsurf -- [--json] [--scale N]`
//! (`--scale 2` doubles the block in x and y and its depth: 8x the particles).

use std::time::Instant;

use glam::{DVec3, Vec3};
use mesher::{reconstruct, Mesh, MeshParams};
use splashsurf_lib::nalgebra::Vector3;

fn frame(l0: f64, scale: i64) -> (Vec<Vec3>, Vec<f32>, Vec3) {
    let (nx, nz) = (50 * scale, 30 * scale);
    let c = DVec3::new(25.0, 25.0, 30.0 * scale as f64);
    let (r, film) = (10.0, 1.0);
    let params = MeshParams::default();
    let (mut pts, mut w) = (Vec::new(), Vec::new());
    for k in 0..nz + 12 {
        for j in 0..nx {
            for i in 0..nx {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                let d = (x - c).length();
                if k < nz && d >= r {
                    pts.push((x * l0).as_vec3());
                    w.push(1.0);
                } else if k >= nz && d >= r && d < r + film {
                    pts.push((x * l0).as_vec3());
                    w.push(params.film_weight as f32);
                }
            }
        }
    }
    (pts, w, ((c + DVec3::new(0.0, 0.0, 0.5)) * l0).as_vec3())
}

fn best<T>(mut f: impl FnMut() -> T) -> (T, f64) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let t0 = Instant::now();
        out = Some(f());
        best = best.min(t0.elapsed().as_secs_f64());
    }
    (out.expect("three runs"), best)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let json = args.iter().any(|a| a == "--json");
    let scale = args.iter().position(|a| a == "--scale").and_then(|i| args.get(i + 1)).and_then(|s| s.parse().ok()).unwrap_or(1);
    let l0 = 1e-3;
    let (pts, w, centre) = frame(l0, scale);
    let params = MeshParams::default();
    let (ours, t_ours) = best(|| reconstruct(&pts, &w, l0, &params));

    let support = (params.kernel_radius * l0) as f32;
    let cube = (params.grid_spacing * l0) as f32;
    // splashsurf's particle radius gives the particle volume 4/3 pi r^3 = l0^3.
    let radius = (3.0 / (4.0 * std::f32::consts::PI)).cbrt() * l0 as f32;
    let sp = splashsurf_lib::Parameters::new(radius, support, cube);
    let positions: Vec<Vector3<f32>> = pts.iter().map(|p| Vector3::new(p.x, p.y, p.z)).collect();
    let (theirs, t_theirs) = best(|| splashsurf_lib::reconstruct_surface::<i64, f32>(&positions, &sp).expect("splashsurf failed"));
    let theirs = Mesh {
        positions: theirs.mesh.vertices.iter().map(|v| Vec3::new(v.x, v.y, v.z)).collect(),
        normals: Vec::new(),
        triangles: theirs.mesh.triangles.iter().map(|t| [t[0] as u32, t[1] as u32, t[2] as u32]).collect(),
    };
    let sealed = |m: &Mesh| m.dome_sealed(centre, 75.0).is_some();
    if json {
        println!(
            "{}",
            serde_json::json!({
                "particles": pts.len(),
                "grid_spacing_l0": params.grid_spacing,
                "kernel_radius_l0": params.kernel_radius,
                "triangles": ours.triangles.len(),
                "s_per_frame": t_ours,
                "film_kept": sealed(&ours),
                "splashsurf_triangles": theirs.triangles.len(),
                "splashsurf_s_per_frame": t_theirs,
                "splashsurf_film_kept": sealed(&theirs),
                "ratio": t_ours / t_theirs,
                "threads": rayon::current_num_threads(),
            })
        );
    } else {
        println!("{} particles, grid spacing {} l0, kernel radius {} l0, {} threads", pts.len(), params.grid_spacing, params.kernel_radius, rayon::current_num_threads());
        println!("  ours        {:>8.3} s  {:>8} triangles  dome sealed: {}", t_ours, ours.triangles.len(), sealed(&ours));
        println!("  splashsurf  {:>8.3} s  {:>8} triangles  dome sealed: {}", t_theirs, theirs.triangles.len(), sealed(&theirs));
        println!("  ours / splashsurf = {:.2}", t_ours / t_theirs);
    }
}
