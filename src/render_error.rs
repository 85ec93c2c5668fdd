//! `pipeline bench render --error`: the renderer's image error against its run time.
//!
//! The scene's first frame is rendered from its first camera at 4, 8, 16, 32 and 64 samples
//! per pixel and at the config's own `spp`, each with and without the denoiser, and compared with a reference of the same
//! renderer at `--reference-spp` (1,024 by default) drawn with another seed, so that no
//! setting shares its samples with it. Per setting: the relative RMSE
//! `sqrt(sum |x - r|^2 / sum |r|^2)` over all pixels and channels of the linear radiance,
//! the largest per-pixel error `|x - r|` (RGB length), the count of "fireflies" (pixels whose
//! error is above 10 times the mean), and the wall time of the render (denoiser included).
//! The reference is kept in `OUT/<scene>/bench/reference_<hash>.f32` (the hash of the
//! mesh, the camera and the settings), so that a second study of the same frame skips it.
//! Writes `OUT/<scene>/bench/render_error.{md,csv,png}` (the table and a log-log plot of
//! error against time) and, with `--results DIR`, `DIR/render_error.md` and
//! `DIR/render_error.png`, so that a user picks the setting for their budget.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use glam::Vec3;
use render::RenderParams;
use serde_json::json;

use crate::cache::write_atomic;
use crate::plot;
use crate::stages::Ctx;

/// The settings compared with the reference: samples per pixel (and the config's).
pub const SPPS: [u32; 5] = [4, 8, 16, 32, 64];

/// One setting's figures.
#[derive(Debug, Clone)]
pub struct Row {
    pub spp: u32,
    pub denoise: bool,
    pub seconds: f64,
    pub rel_rmse: f64,
    pub max_pixel_error: f64,
    pub fireflies: usize,
}

/// The error figures of `img` against `reference` (same size, linear radiance).
pub fn error(img: &[Vec3], reference: &[Vec3]) -> (f64, f64, usize) {
    let e: Vec<f64> = img.iter().zip(reference).map(|(a, b)| (*a - *b).length() as f64).collect();
    let num: f64 = e.iter().map(|x| x * x).sum();
    let den: f64 = reference.iter().map(|r| r.length_squared() as f64).sum();
    let mean = e.iter().sum::<f64>() / e.len().max(1) as f64;
    let max = e.iter().cloned().fold(0.0, f64::max);
    let fireflies = e.iter().filter(|&&x| x > 10.0 * mean).count();
    ((num / den.max(f64::MIN_POSITIVE)).sqrt(), max, fireflies)
}

/// Runs the study and writes its files; returns the rows and the files written.
pub fn run(ctx: &Ctx, mesh: &mesher::Mesh, reference_spp: u32, results: Option<&Path>) -> Result<(Vec<Row>, Vec<PathBuf>)> {
    let (cam_name, camera) = ctx.scene.cameras.iter().next().ok_or_else(|| anyhow::anyhow!("scene `{}` has no camera", ctx.name))?;
    let stage = ctx.scene.stage_for_render();
    let base = &ctx.cfg.render;
    let env = base.environment()?;
    let render = |q: &RenderParams| -> Result<(Vec<Vec3>, f64)> {
        let t0 = Instant::now();
        let img = render::render_frame(mesh, camera, &stage, q, &env)?;
        Ok((img.pixels, t0.elapsed().as_secs_f64()))
    };
    let reference_params = RenderParams { spp: reference_spp, denoise: false, seed: base.seed ^ 0x9e37_79b9_7f4a_7c15, ..base.clone() };
    let dir = ctx.layout.root.join("bench");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let cached = dir.join(format!("reference_{}.f32", reference_key(mesh, camera, &reference_params)));
    let (reference, ref_s) = match read_reference(&cached, (base.width * base.height) as usize) {
        Some(r) => {
            ctx.rep.line(None, &format!("bench render --error: the reference is {}", cached.display()));
            (r, f64::NAN)
        }
        None => {
            ctx.rep.line(None, &format!("bench render --error: the reference at {reference_spp} spp ({cam_name} camera), kept in {}", cached.display()));
            let (r, s) = render(&reference_params)?;
            write_atomic(&cached, &r.iter().flat_map(|p| p.to_array()).flat_map(f32::to_le_bytes).collect::<Vec<u8>>())?;
            (r, s)
        }
    };
    let mut spps = SPPS.to_vec();
    if !spps.contains(&base.spp) {
        spps.push(base.spp);
        spps.sort_unstable();
    }
    let mut rows = Vec::new();
    for denoise in [false, true] {
        for &spp in &spps {
            let (img, seconds) = render(&RenderParams {
                spp,
                denoise,
                ..base.clone()
            })?;
            let (rel_rmse, max_pixel_error, fireflies) = error(&img, &reference);
            ctx.rep.detail(None, &format!("  {spp:>3} spp, denoise {denoise}: {seconds:.3} s, relative RMSE {rel_rmse:.4}"));
            rows.push(Row { spp, denoise, seconds, rel_rmse, max_pixel_error, fireflies });
        }
    }
    let ref_time = if ref_s.is_nan() { "kept from an earlier study".to_string() } else { format!("in {ref_s:.1} s") };
    let header = format!(
        "Scene `{}`, frame 0, camera `{cam_name}`, {} x {} px, {} triangles, {} threads; reference {reference_spp} spp ({ref_time}). The shipped setting is {} spp{}.",
        ctx.name,
        base.width,
        base.height,
        mesh.triangles.len(),
        rayon::current_num_threads(),
        base.spp,
        if base.denoise { " with the denoiser" } else { " without the denoiser" }
    );
    let md = markdown(&rows, &header, base);
    let png = plot::png_bytes(&chart_image(&rows, base)?, "render error against time")?;
    let mut written = vec![dir.join("render_error.md"), dir.join("render_error.csv"), dir.join("render_error.png")];
    write_atomic(&written[0], md.as_bytes())?;
    write_atomic(&written[1], csv(&rows).as_bytes())?;
    write_atomic(&written[2], &png)?;
    if let Some(r) = results {
        std::fs::create_dir_all(r).with_context(|| format!("cannot create {}", r.display()))?;
        write_atomic(&r.join("render_error.md"), md.as_bytes())?;
        write_atomic(&r.join("render_error.png"), &png)?;
        written.extend([r.join("render_error.md"), r.join("render_error.png")]);
    }
    Ok((rows, written))
}

/// The key of a reference image: a 64-bit FNV-1a hash of the mesh, the camera and the
/// settings but those that change the noise, not the image it converges to (`split_depth`,
/// the denoiser's quality).
fn reference_key(mesh: &mesher::Mesh, camera: &render::Camera, params: &RenderParams) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for b in bytes {
            h ^= *b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for p in &mesh.positions {
        eat(&p.x.to_le_bytes());
        eat(&p.y.to_le_bytes());
        eat(&p.z.to_le_bytes());
    }
    for t in &mesh.triangles {
        t.iter().for_each(|i| eat(&i.to_le_bytes()));
    }
    eat(serde_json::to_string(camera).unwrap_or_default().as_bytes());
    let d = RenderParams::default();
    let converged = RenderParams { split_depth: 0, denoise_quality: d.denoise_quality, ..params.clone() };
    eat(serde_json::to_string(&converged).unwrap_or_default().as_bytes());
    eat(env!("CARGO_PKG_VERSION").as_bytes());
    format!("{h:016x}")
}

/// A kept reference of `pixels` pixels, if the file is there and whole.
fn read_reference(path: &Path, pixels: usize) -> Option<Vec<Vec3>> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() != pixels * 12 {
        return None;
    }
    let f: Vec<f32> = bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    Some(f.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect())
}

fn markdown(rows: &[Row], header: &str, base: &RenderParams) -> String {
    let mut s = String::from("# Render error against run time\n\n");
    s += header;
    s += "\n\nRelative RMSE of the linear radiance against the reference; the largest per-pixel error (RGB length, radiance units); fireflies: pixels whose error is above 10 times the mean. Generated by `pipeline bench render --error`.\n\n";
    s += "| spp | denoiser | time (s) | relative RMSE | largest pixel error | fireflies |\n|---:|:---|---:|---:|---:|---:|\n";
    for r in rows {
        let shipped = if r.spp == base.spp && r.denoise == base.denoise { " (shipped)" } else { "" };
        s += &format!(
            "| {}{shipped} | {} | {:.3} | {:.4} | {:.3} | {} |\n",
            r.spp,
            if r.denoise { "on" } else { "off" },
            r.seconds,
            r.rel_rmse,
            r.max_pixel_error,
            r.fireflies
        );
    }
    s += "\n![relative RMSE against time](render_error.png)\n";
    s
}

fn csv(rows: &[Row]) -> String {
    let mut s = String::from("spp,denoise,seconds,rel_rmse,max_pixel_error,fireflies\n");
    for r in rows {
        s += &format!("{},{},{},{},{},{}\n", r.spp, r.denoise, r.seconds, r.rel_rmse, r.max_pixel_error, r.fireflies);
    }
    s
}

fn chart_image(rows: &[Row], base: &RenderParams) -> Result<image::RgbImage> {
    let series = [false, true]
        .into_iter()
        .map(|d| plot::Series {
            label: if d { "path tracer + denoiser (4 to 64 spp)".into() } else { "path tracer (4 to 64 spp)".into() },
            points: rows
                .iter()
                .filter(|r| r.denoise == d)
                .map(|r| plot::Point { x: r.seconds, y: r.rel_rmse, default: r.spp == base.spp && r.denoise == base.denoise, paper: false, failed: false })
                .collect(),
            secondary: false,
            dense: false,
        })
        .collect();
    let chart = plot::Chart {
        title: "Render: relative RMSE against time per frame".into(),
        x_label: "time per frame (s)".into(),
        y_label: "relative RMSE".into(),
        log_x: true,
        log_y: true,
        series,
        failed_label: String::new(),
    };
    plot::draw(&chart, 760, 440)
}

/// The figures as JSON, for `--json`.
pub fn to_json(rows: &[Row]) -> serde_json::Value {
    json!(rows
        .iter()
        .map(|r| json!({"spp": r.spp, "denoise": r.denoise, "s_per_frame": r.seconds, "rel_rmse": r.rel_rmse, "max_pixel_error": r.max_pixel_error, "fireflies": r.fireflies}))
        .collect::<Vec<_>>())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_figures_of_a_known_difference() {
        let reference = vec![Vec3::ONE; 100];
        let mut img = reference.clone();
        // One pixel off by (3, 4, 0): |e| = 5; the relative RMSE is 5 / sqrt(3 * 100).
        img[7] += Vec3::new(3.0, 4.0, 0.0);
        let (rel, max, ff) = error(&img, &reference);
        assert!((rel - 5.0 / 300f64.sqrt()).abs() < 1e-9, "{rel}");
        assert!((max - 5.0).abs() < 1e-6);
        // The mean error is 0.05; the one pixel is 100 times it.
        assert_eq!(ff, 1);
    }
}
