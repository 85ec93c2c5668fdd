//! The render stage: each cached mesh, seen by each of the scene's cameras, to PNG.

use std::time::Instant;

use anyhow::{bail, Context, Result};
use mesher::ply;

use crate::cache::lookup;
use crate::stages::{summary, Ctx, FrameRange};

/// Whether the PNG of frame `k` for `camera` is written under the current config.
pub fn up_to_date(ctx: &Ctx, camera: &str, k: usize) -> bool {
    let (path, cam) = (ctx.layout.png(camera, k), &ctx.scene.cameras[camera]);
    path.exists()
        && render::read_png_text(&path).ok().and_then(|t| lookup(&t, "input_hash").map(|h| h == ctx.hashes.render(k, cam))).unwrap_or(false)
}

/// Renders the frames in `range` (all written frames by default) for every camera.
pub fn run(ctx: &Ctx, range: Option<&FrameRange>, skip_current: bool) -> Result<String> {
    let frames = ctx.select(range, ctx.frames_available()?)?;
    for cam in ctx.scene.cameras.keys() {
        let dir = ctx.layout.png_dir(cam);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    }
    let stage = ctx.scene.stage_for_render();
    let params = &ctx.cfg.render;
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
        let file = ply::read(&mesh_path).with_context(|| format!("run `{}` to make the meshes", ctx.command("mesh")))?;
        if lookup(&file.comments, "input_hash") != Some(ctx.hashes.mesh(k).as_str()) {
            bail!("{} is stale (made from other frames or mesh settings): run `{}`", mesh_path.display(), ctx.command("mesh"));
        }
        let time = lookup(&file.comments, "time").unwrap_or("").to_string();
        for cam in todo {
            let camera = &ctx.scene.cameras[cam];
            let img = render::render_frame(&file.mesh, camera, &stage, params)
                .with_context(|| format!("rendering frame {k} with camera `{cam}`; reproduce with `{} --frames {k}`", ctx.command("render")))?;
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
