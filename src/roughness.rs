//! `pipeline bench mesh --roughness`: how smooth the water's surface is where the water is
//! smooth, ours beside splashsurf's (with and without its smoothing), on one cached frame
//! of a bubble scene ([`mesher::roughness`] defines the figures).
//!
//! - the pool: the upward surface 16-22 mm from the bubble's axis within 2 mm of the still
//!   level (the scene's `water_depth`), its height RMS and its faces' tilt RMS, and the
//!   same of its dimples (against the surface's own mean within 2 l0: what is left when
//!   the meniscus and the waves are not counted);
//! - the cap: the surface more than 5 mm above the level within 9 mm of the axis (the film
//!   sheet where the mesher draws one, else the water mesh's outer side) against its
//!   least-squares sphere;
//! - the water's mesh volume against its particles' (their count times `l0^3`);
//! - the wall time of each reconstruction (the fastest of `--repeat`; ours with the film's
//!   sheet where the config draws one).
//!
//! Ours meshes what the mesh stage meshes (the film apart as a sheet where `[mesh]
//! film_sheet` draws it); splashsurf gets the water and film particles together, as a
//! surface reconstructor without a film model would.
//!
//! splashsurf runs through `scripts/splashsurf_peer.py` when Python finds its package
//! (`pip install pysplashsurf==0.14.*`); without it its rows say so.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use glam::Vec3;
use mesher::roughness::{self, Probe};
use mesher::Mesh;
use serde_json::{json, Value};
use sim::scenes::Geometry;

use crate::mesh_stage;
use crate::stages::Ctx;

/// The probe of a bubble scene: its axis at the tank's centre, its level the water depth.
pub fn probe(ctx: &Ctx) -> Result<Probe> {
    let Geometry::Bubble(b) = &ctx.scene.geometry else {
        bail!("`bench mesh --roughness` measures a bubble's pool and cap; scene `{}` is a {} scene (pick a bubble scene with --scene)", ctx.name, ctx.scene.geometry.kind_name());
    };
    Ok(Probe {
        axis: [0.5 * b.tank_width, 0.5 * b.tank_width],
        level: b.water_depth,
        pool_radii: [0.016, 0.022],
        pool_band: 0.002,
        dimple_radius: 2.0 * ctx.scene.numerics.l0,
        profile_ring: 0.1 * ctx.scene.numerics.l0,
        cap_above: 0.005,
        cap_radius: 0.009,
    })
}

/// One mesh's figures as JSON: pool, cap, volume against `particle_volume` (m^3), time.
fn figures(water: &Mesh, film: Option<&Mesh>, probe: &Probe, particle_volume: f64, seconds: f64) -> Value {
    let pool = roughness::pool(water, probe);
    let cap = match film {
        Some(f) if !f.triangles.is_empty() => roughness::cap(f, probe, true),
        _ => roughness::cap(water, probe, false),
    };
    json!({
        "triangles": water.triangles.len() + film.map_or(0, |f| f.triangles.len()),
        "pool_height_rms_um": pool.map(|p| p.height_rms * 1e6),
        "pool_tilt_rms_deg": pool.map(|p| p.tilt_rms_deg),
        "pool_dimple_height_rms_um": pool.map(|p| p.dimple_height_rms * 1e6),
        "pool_dimple_tilt_rms_deg": pool.map(|p| p.dimple_tilt_rms_deg),
        "pool_profile_height_rms_um": pool.map(|p| p.profile_height_rms * 1e6),
        "pool_profile_tilt_rms_deg": pool.map(|p| p.profile_tilt_rms_deg),
        "cap_rms_um": cap.map(|c| c.rms * 1e6),
        "cap_radius_mm": cap.map(|c| c.radius * 1e3),
        "volume_error_percent": 100.0 * roughness::volume_error(water, particle_volume),
        "s": seconds,
    })
}

/// The figures of frame `k` of the scene: `{ours, splashsurf_plain, splashsurf_smoothed}`.
pub fn run(ctx: &Ctx, k: usize, repeat: u32) -> Result<Value> {
    let probe = probe(ctx)?;
    let path = ctx.layout.frame(k);
    if !path.exists() {
        bail!("{} is not written: run `{} --until {}` first", path.display(), ctx.command("sim"), ctx.scene.frame_time(k));
    }
    let f = sim::output::frame::read(&path)?;
    let (points, weights) = mesh_stage::surface_particles(&f, &ctx.cfg.mesh);
    // splashsurf meshes the film's particles with the water's, as it would be handed them.
    let peer_points: Vec<Vec3> = f
        .position
        .iter()
        .zip(&f.kind)
        .enumerate()
        .filter(|(i, (_, &k))| k <= sim::Kind::Film as u8 && !f.film.as_ref().is_some_and(|m| m.rim[*i]))
        .map(|(_, (x, _))| Vec3::from_array(x.map(|v| v as f32)))
        .collect();
    let l0 = f.meta.l0;
    let particle_volume = points.len() as f64 * l0.powi(3);
    let mut best = f64::INFINITY;
    let (mut mesh, mut film) = (Mesh::default(), None);
    let thickness = ctx.scene.film.as_ref().and_then(|s| s.thickness());
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let (water, sheet) = mesh_stage::water_and_film(&f, &points, &weights, &ctx.cfg.mesh, thickness);
        (mesh, film) = (water, sheet.map(|(m, _)| m));
        best = best.min(t0.elapsed().as_secs_f64());
    }
    let dir = ctx.layout.root.join("bench");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    mesher::ply::write(&dir.join("ours.ply"), &mesh, &[("frame", k.to_string()), ("units", "m".into())])?;
    if let Some(sheet) = &film {
        mesher::ply::write(&dir.join("ours_film.ply"), sheet, &[("frame", k.to_string()), ("units", "m".into())])?;
    }
    let ours = figures(&mesh, film.as_ref(), &probe, particle_volume, best);
    let peer_volume = peer_points.len() as f64 * l0.powi(3);
    let (plain, smoothed) = match splashsurf(&peer_points, l0, &dir, repeat)? {
        Some((p, s, tp, ts)) => (figures(&p, None, &probe, peer_volume, tp), figures(&s, None, &probe, peer_volume, ts)),
        None => {
            let why = json!("not run: Python's pysplashsurf is not installed (pip install pysplashsurf==0.14.*)");
            (why.clone(), why)
        }
    };
    Ok(json!({
        "frame": k,
        "time_s": f.meta.time,
        "particles": points.len(),
        "ours": ours,
        "splashsurf_plain": plain,
        "splashsurf_smoothed": smoothed,
    }))
}

/// splashsurf's plain and smoothed meshes of `points` and their times, each the fastest of
/// `repeat` runs as ours is, through `scripts/splashsurf_peer.py` (its files, and ours.ply,
/// under OUT/<scene>/bench/); `None` when its package is missing.
fn splashsurf(points: &[Vec3], l0: f64, dir: &Path, repeat: u32) -> Result<Option<(Mesh, Mesh, f64, f64)>> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/splashsurf_peer.py");
    let has = Command::new("python3").args(["-c", "import pysplashsurf"]).output().map(|o| o.status.success()).unwrap_or(false);
    if !has || !script.exists() {
        return Ok(None);
    }
    let input = dir.join("splashsurf_points.f32");
    let bytes: Vec<u8> = points.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect();
    std::fs::write(&input, bytes).with_context(|| format!("cannot write {}", input.display()))?;
    let out = Command::new("python3").arg(&script).arg(&input).arg(l0.to_string()).arg(dir).arg(repeat.max(1).to_string()).output().context("cannot run python3")?;
    if !out.status.success() {
        bail!("{} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr));
    }
    let read = |name: &str| -> Result<Mesh> { Ok(mesher::ply::read(&dir.join(name))?.mesh) };
    let times: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("times.json"))?)?;
    Ok(Some((read("plain.ply")?, read("smoothed.ply")?, times["plain"].as_f64().unwrap_or(f64::NAN), times["smoothed"].as_f64().unwrap_or(f64::NAN))))
}
