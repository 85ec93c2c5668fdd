//! The render stage: each cached mesh, seen by each of the scene's cameras, to PNG.

use std::time::Instant;

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use glam::Vec3;
use mesher::ply;

use crate::budget;
use crate::cache::lookup;
use crate::stages::{summary, Ctx, Selection};

/// Whether the PNG of frame `k` for `camera` is written under the current config.
pub fn up_to_date(ctx: &Ctx, camera: &str, k: usize) -> bool {
    let (path, cam) = (ctx.layout.png(camera, k), &ctx.scene.cameras[camera]);
    path.exists()
        && render::read_png_text(&path).ok().and_then(|t| lookup(&t, "input_hash").map(|h| h == ctx.hashes.render(k, cam))).unwrap_or(false)
}

/// Renders the frames of `sel` (all written frames by default) for every camera.
pub fn run(ctx: &Ctx, sel: &Selection, skip_current: bool) -> Result<String> {
    let frames = ctx.select(sel, ctx.frames_available()?)?;
    for cam in ctx.scene.cameras.keys() {
        let dir = ctx.layout.png_dir(cam);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    }
    let stage = ctx.scene.stage_for_render();
    let params = &ctx.cfg.render;
    let env = params.environment()?;
    let bar = ctx.rep.bar("render", (frames.len() * ctx.scene.cameras.len()) as u64, "images");
    let t0 = Instant::now();
    let (mut done, mut skipped, mut rays) = (0usize, 0usize, 0u64);
    for k in frames {
        let todo: Vec<&String> = ctx.scene.cameras.keys().filter(|c| !(skip_current && up_to_date(ctx, c, k))).collect();
        skipped += ctx.scene.cameras.len() - todo.len();
        bar.inc((ctx.scene.cameras.len() - todo.len()) as u64);
        if todo.is_empty() {
            continue;
        }
        let mesh_path = ctx.layout.mesh(k);
        let file = read_mesh(ctx, &mesh_path).map_err(|e| {
            anyhow::anyhow!("{e:#}\n  to make mesh {k} again: `{} --frames {k}`", ctx.command("mesh"))
        })?;
        if lookup(&file.comments, "input_hash") != Some(ctx.hashes.mesh(k).as_str()) {
            bail!("{} is stale (made from other frames or mesh settings): run `{}`", mesh_path.display(), ctx.command("mesh"));
        }
        let time = lookup(&file.comments, "time").unwrap_or("").to_string();
        let film = read_film(ctx, k)?;
        // One acceleration structure for every camera of the frame.
        let sheet = film.as_ref().map(|(m, h)| render::FilmSheet { mesh: m, thickness: *h });
        let scene =
            render::RenderScene::with_film(&file.mesh, sheet, &stage, params, &env).with_context(|| {
                format!("building the ray-tracing scene of {}", mesh_path.display())
            })?;
        for cam in todo {
            let camera = &ctx.scene.cameras[cam];
            let img = render::render_scene(&scene, camera, params).with_context(|| {
                format!(
                    "rendering frame {k} with camera `{cam}`; reproduce with `{} --frames {k}`",
                    ctx.command("render")
                )
            })?;
            rays += img.rays;
            render::write_png(
                &ctx.layout.png(cam, k),
                &img.to_rgb8(params.exposure),
                &[
                    ("input_hash", ctx.hashes.render(k, camera)),
                    ("frame", k.to_string()),
                    ("time", time.clone()),
                    ("scene", ctx.name.to_string()),
                    ("camera", cam.clone()),
                ],
            )?;
            done += 1;
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    let mrays = if wall > 0.0 { rays as f64 / wall / 1e6 } else { 0.0 };
    Ok(summary("render", done, "images",
        skipped,
        wall,
        &format!("; {}x{} at {} spp, {mrays:.2} Mrays/s", params.width, params.height, params.spp),
    ))
}

/// The film's sheet of frame `k` and its thickness (m), where the mesh stage wrote one
/// (`meshes/film_NNNNNN.ply`, its `film_thickness` comment); an error where it is stale
/// or names no thickness.
fn read_film(ctx: &Ctx, k: usize) -> Result<Option<(mesher::Mesh, f32)>> {
    let path = ctx.layout.film_mesh(k);
    if !path.exists() {
        return Ok(None);
    }
    let file = read_mesh(ctx, &path)?;
    if lookup(&file.comments, "input_hash") != Some(ctx.hashes.mesh(k).as_str()) {
        bail!("{} is stale (made from other frames or mesh settings): run `{} --frames {k}`", path.display(), ctx.command("mesh"));
    }
    let h: f32 = lookup(&file.comments, "film_thickness")
        .and_then(|v| v.parse().ok())
        .filter(|h: &f32| h.is_finite() && *h > 0.0)
        .ok_or_else(|| anyhow::anyhow!("{} names no positive `film_thickness` (m) in its header: run `{} --frames {k}`", path.display(), ctx.command("mesh")))?;
    Ok(Some((file.mesh, h)))
}

/// Reads a PLY mesh once the memory its header asks for is checked against the machine's.
fn read_mesh(ctx: &Ctx, path: &std::path::Path) -> Result<ply::PlyFile> {
    let info = ply::inspect(path)?;
    let need = info.bytes as f64 + info.vertices as f64 * 24.0 + info.faces as f64 * 12.0;
    let what = format!("reading {} ({} vertices, {} faces)", path.display(), budget::count(info.vertices as f64), budget::count(info.faces as f64));
    budget::check_memory(&ctx.cfg.limits, &what, need, "the file is too large for this machine, or its header is wrong")?;
    budget::check_render(ctx.cfg, info.faces as f64)?;
    Ok(ply::read(path)?)
}

/// Length unit of a PLY from another tool.
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum Units {
    M,
    Mm,
}

/// The up axis of a PLY from another tool (ours is z up).
#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum Up {
    Z,
    Y,
}

/// `pipeline render --mesh FILE.ply --camera NAME --png OUT.png`: any mesh, the scene's look.
#[derive(Args, Debug, Default)]
pub struct SingleMesh {
    /// A PLY mesh to render on its own, outside the scene's cache.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// The scene camera to use (default: the scene's first).
    #[arg(long, requires = "mesh")]
    pub camera: Option<String>,
    /// Where to write the image (default: the mesh's name with .png).
    #[arg(long, requires = "mesh")]
    pub png: Option<PathBuf>,
    /// Length unit of the mesh's coordinates.
    #[arg(long, value_enum, default_value = "m", requires = "mesh")]
    pub units: Option<Units>,
    /// The mesh's up axis; y-up meshes are turned to z up.
    #[arg(long, value_enum, default_value = "z", requires = "mesh")]
    pub up: Option<Up>,
}

/// Renders one PLY file with the scene's camera, stage and render settings.
pub fn render_single(ctx: &Ctx, s: &SingleMesh) -> Result<String> {
    let Some(path) = &s.mesh else { bail!("--mesh FILE.ply is required") };
    let mut mesh = read_mesh(ctx, path)?.mesh;
    let scale = match s.units.unwrap_or(Units::M) {
        Units::M => 1.0,
        Units::Mm => 1e-3,
    };
    let turn = |v: Vec3| match s.up.unwrap_or(Up::Z) {
        Up::Z => v,
        Up::Y => Vec3::new(v.x, -v.z, v.y),
    };
    mesh.positions.iter_mut().for_each(|p| *p = turn(*p) * scale);
    mesh.normals.iter_mut().for_each(|n| *n = turn(*n));
    let cams = &ctx.scene.cameras;
    let (name, camera) = match &s.camera {
        Some(c) => (c.clone(), cams.get(c).ok_or_else(|| anyhow::anyhow!("scene `{}` has no camera `{c}`; its cameras: {}", ctx.name, cams.keys().cloned().collect::<Vec<_>>().join(", ")))?),
        None => cams.iter().next().map(|(k, v)| (k.clone(), v)).ok_or_else(|| anyhow::anyhow!("scene `{}` has no camera", ctx.name))?,
    };
    let params = &ctx.cfg.render;
    let t0 = Instant::now();
    let img = render::render_frame(&mesh, camera, &ctx.scene.stage_for_render(), params, &params.environment()?)?;
    let out = s.png.clone().unwrap_or_else(|| path.with_extension("png"));
    render::write_png(&out, &img.to_rgb8(params.exposure), &[("source", path.display().to_string()), ("camera", name.clone())])?;
    Ok(format!(" render: {} with camera `{name}` to {} in {:.2} s ({} triangles)", path.display(), out.display(), t0.elapsed().as_secs_f64(), mesh.triangles.len()))
}
