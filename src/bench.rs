//! `pipeline bench sim|mesh|render|all`: times one stage on a scene (or all three, as the
//! seconds each video frame costs) and prints a table, or one JSON object on stdout with
//! `--json`, so that scripts can track the figures. `bench render --error` adds the
//! renderer's image error against its run time ([`crate::render_error`]).

use std::time::Instant;

use anyhow::Result;
use clap::{Args, ValueEnum};
use glam::Vec3;
use mesher::Mesh;
use serde_json::json;
use sim::output::frame::{Frame, FrameMeta};
use sim::Simulation;

use crate::cache::SimManifest;
use crate::{mesh_stage, render_error};
use crate::stages::Ctx;

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// The stage to time.
    pub stage: BenchStage,
    /// Simulation steps to time (sim), at least 1, after a first step timed apart.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Repetitions, at least 1; the fastest is reported (mesh, render).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// With --json, also time render at 4, 16 and 64 samples per pixel (the table always
    /// does).
    #[arg(long)]
    pub all_spp: bool,
    /// render: also measure the image error against a reference at 4 to 64 spp, with and
    /// without the denoiser, and write the table and plot to OUT/<scene>/bench/.
    #[arg(long)]
    pub error: bool,
    /// Samples per pixel of the reference image of --error, at least 64.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(64..))]
    pub reference_spp: u32,
    /// mesh: also measure how smooth the surface is (the pool's height and tilt RMS, the
    /// cap's RMS off its sphere, the volume against the particles'), ours beside splashsurf
    /// with and without its smoothing, on cached frame --frame, each timed as the fastest
    /// of --repeat runs ([`crate::roughness`]).
    #[arg(long)]
    pub roughness: bool,
    /// The cached frame --roughness measures.
    #[arg(long, default_value_t = 0)]
    pub frame: usize,
    /// With --error, also write render_error.md and its plot into this folder (e.g. docs).
    #[arg(long)]
    pub results: Option<std::path::PathBuf>,
}

#[derive(ValueEnum, Clone, Copy, Debug)]
pub enum BenchStage {
    Sim,
    Mesh,
    Render,
    /// Sim steps, a mesh and a render per camera: seconds per video frame per camera.
    All,
}

/// Peak resident memory of this process (MB), from /proc (Linux).
fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn machine() -> String {
    format!("{} threads", rayon::current_num_threads())
}

pub fn run(ctx: &Ctx, args: &BenchArgs) -> Result<()> {
    let out = match args.stage {
        BenchStage::Sim => bench_sim(ctx, args)?,
        BenchStage::Mesh => bench_mesh(ctx, args)?,
        BenchStage::Render => bench_render(ctx, args)?,
        BenchStage::All => bench_all(ctx, args)?,
    };
    if args.json {
        println!("{out}");
    } else {
        println!("bench {} on scene `{}` ({})", out["stage"].as_str().unwrap_or(""), ctx.name, machine());
        if let Some(map) = out.as_object() {
            for (k, v) in map {
                println!("  {k:<22} {v}");
            }
        }
    }
    Ok(())
}

fn bench_sim(ctx: &Ctx, args: &BenchArgs) -> Result<serde_json::Value> {
    let mut sim = Simulation::new(ctx.scene.spec())?;
    // The first step finds the neighbour candidates and touches every array for the first
    // time: timed apart, so that `s_per_step` is the steady step a long run repeats.
    let t0 = Instant::now();
    sim.step()?;
    let first_step = t0.elapsed().as_secs_f64();
    let (warm, warm_iterations) = (sim.state.timings, sim.state.solves.iterations);
    let t0 = Instant::now();
    for _ in 0..args.steps {
        sim.step()?;
    }
    let wall = t0.elapsed().as_secs_f64();
    let timings = sim.state.timings.since(&warm);
    let steps = args.steps.max(1) as f64;
    // Neighbours within re of each particle at the end (the pairs every operator sums
    // over), counted apart from the timed steps.
    let re = ctx.scene.numerics.re();
    let pairs = sim::numerics::grid::Neighbours::build(&sim.state.particles.position, re, |_| true).pairs();
    // Fluid (water, film, air) against boundary particles (walls and their dummy layers):
    // the first grow as l0^-3, the second as l0^-2.
    let fluid = sim.state.particles.kind.iter().filter(|k| !matches!(k, sim::Kind::Wall | sim::Kind::Dummy)).count();
    let mut out = json!({
        "stage": "sim",
        "scene": ctx.name,
        "particles": sim.state.particles.len(),
        "fluid_particles": fluid,
        "l0_m": ctx.scene.numerics.l0,
        "re_m": re,
        "neighbours_per_particle": pairs as f64 / sim.state.particles.len().max(1) as f64,
        "steps": args.steps,
        "s_per_step": wall / steps,
        "first_step_s": first_step,
        "ppe_iterations_per_step": (sim.state.solves.iterations - warm_iterations) as f64 / steps,
        "neighbour_searches": sim.state.neighbour_searches(),
        "ppe_last_residual": sim.state.solves.water.residual,
        "peak_rss_mb": peak_rss_mb(),
        "threads": rayon::current_num_threads(),
    });
    // One key per stage of the step (sim::Stage), `<stage>_s_per_step`.
    if let Some(map) = out.as_object_mut() {
        for (stage, secs) in timings.iter() {
            map.insert(format!("{}_s_per_step", stage.name()), json!(secs / steps));
        }
    }
    // As the sim stage does, for the mesh and render that `bench all` times next.
    crate::memory::drop_handing_back(sim);
    Ok(out)
}

/// The mesher's particles and weights of frame 0: from the cache when it is current,
/// else the scene's initial state.
fn first_frame_points(ctx: &Ctx) -> Result<(Vec<Vec3>, Vec<f32>, f64)> {
    let f = first_frame(ctx)?;
    let (pts, w) = mesh_stage::surface_particles(&f, &ctx.cfg.mesh);
    Ok((pts, w, f.meta.l0))
}

/// Frame 0: the cached one, or the initial state as the sim stage would write it.
fn first_frame(ctx: &Ctx) -> Result<Frame> {
    if ctx.frames_available().map(|n| n > 0).unwrap_or(false) {
        if let Ok(f) = sim::output::frame::read(&ctx.layout.frame(0)) {
            return Ok(f);
        }
    }
    let sim = Simulation::new(ctx.scene.spec())?;
    let p = &sim.state.particles;
    Ok(Frame {
        meta: FrameMeta { time: 0.0, step: 0, l0: ctx.scene.numerics.l0, scene: ctx.name.to_string(), config_hash: ctx.hashes.sim.clone(), version: String::new() },
        position: p.position.iter().map(|r| r.to_array()).collect(),
        velocity: None,
        pressure: None,
        kind: p.kind.iter().map(|k| k.frame_code()).collect(),
        id: (0..p.len() as u32).collect(),
        film: sim.film_mass(),
        drops: None,
    })
}

fn best_of<T>(repeat: u32, mut f: impl FnMut() -> Result<T>) -> Result<(T, f64)> {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..repeat.max(1) {
        let t0 = Instant::now();
        let v = f()?;
        best = best.min(t0.elapsed().as_secs_f64());
        out = Some(v);
    }
    Ok((out.ok_or_else(|| anyhow::anyhow!("no repetition ran"))?, best))
}

fn bench_mesh(ctx: &Ctx, args: &BenchArgs) -> Result<serde_json::Value> {
    let (pts, w, l0) = first_frame_points(ctx)?;
    let (mesh, s) = best_of(args.repeat, || Ok(mesher::reconstruct(&pts, &w, l0, &ctx.cfg.mesh)))?;
    let roughness = if args.roughness { Some(crate::roughness::run(ctx, args.frame, args.repeat)?) } else { None };
    Ok(json!({
        "stage": "mesh",
        "scene": ctx.name,
        "particles": pts.len(),
        "triangles": mesh.triangles.len(),
        "grid_spacing_l0": ctx.cfg.mesh.grid_spacing,
        "s_per_frame": s,
        "roughness": roughness,
        "threads": rayon::current_num_threads(),
    }))
}

fn bench_render(ctx: &Ctx, args: &BenchArgs) -> Result<serde_json::Value> {
    // Frame 0's water as the mesh stage makes it (against the tank's walls; the film's sheet
    // left out), so that the error study and a peer renderer given the stage's cached mesh
    // see the same surface.
    let frame = first_frame(ctx)?;
    let (pts, w) = mesh_stage::surface_particles(&frame, &ctx.cfg.mesh);
    let mesh: Mesh = mesh_stage::water_and_film(&frame, &pts, &w, &ctx.cfg.mesh, None).0;
    let error = if args.error {
        let (rows, written) = render_error::run(ctx, &mesh, args.reference_spp, args.results.as_deref())?;
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        ctx.rep.line(None, &format!("bench render --error: wrote {}", names.join(", ")));
        Some(render_error::to_json(&rows))
    } else {
        None
    };
    let (cam_name, camera) = ctx.scene.cameras.iter().next().ok_or_else(|| anyhow::anyhow!("the scene has no camera"))?;
    let stage = ctx.scene.stage_for_render();
    let p = &ctx.cfg.render;
    let env = p.environment()?;
    let (img, s) = best_of(args.repeat, || Ok(render::render_frame(&mesh, camera, &stage, p, &env)?))?;
    // The same mesh at 4, 16 and 64 samples per pixel, once each.
    let mut by_spp = serde_json::Map::new();
    if !args.json || args.all_spp {
        for spp in [4u32, 16, 64] {
            let q = render::RenderParams { spp, ..p.clone() };
            let (im, t) = best_of(1, || Ok(render::render_frame(&mesh, camera, &stage, &q, &env)?))?;
            by_spp.insert(format!("spp_{spp}"), json!({"s_per_frame": t, "mrays_per_s": im.rays as f64 / t / 1e6}));
        }
    }
    Ok(json!({
        "stage": "render",
        "scene": ctx.name,
        "camera": cam_name,
        "triangles": mesh.triangles.len(),
        "width": p.width,
        "height": p.height,
        "spp": p.spp,
        "s_per_frame": s,
        "mrays_per_s": img.rays as f64 / s / 1e6,
        "build_s": img.timings.build_s,
        "trace_s": img.timings.trace_s,
        "denoise_s": img.timings.denoise_s,
        "trace_mrays_per_s": img.rays as f64 / img.timings.trace_s / 1e6,
        "denoise": p.denoise,
        "by_spp": by_spp,
        "error": error,
        "threads": rayon::current_num_threads(),
    }))
}

/// Steps per output frame, and where the figure comes from: the cached run's own (the
/// last frame's step over the frames) where a complete run of the scene's settings is
/// cached, since an adaptive step (`numerics.adaptive`) is shorter than `numerics.dt`
/// wherever the flow's limits bind; else the frame interval over `numerics.dt`.
fn steps_per_frame(ctx: &Ctx) -> (f64, String) {
    if let Ok(Some(m)) = SimManifest::read(&ctx.layout.sim_manifest()) {
        if m.complete && m.sim_hash == ctx.hashes.sim && m.frames.len() > 1 {
            let (steps, frames) = (m.frames[m.frames.len() - 1].step, m.frames.len() - 1);
            return (steps as f64 / frames as f64, format!("the cached run: {steps} steps over {frames} frames"));
        }
    }
    let nominal = (1.0 / ctx.scene.frame_rate / ctx.scene.numerics.dt).round().max(1.0);
    (nominal, "the frame interval over numerics.dt (no complete cached run)".into())
}

/// Seconds per video frame per camera: the sim steps of one output frame (the scene's
/// `frame_rate`; 5,000 fps for the bubble scenes, as the video), one mesh and one render.
/// The sim's steps, then frame 0 as the mesh and render stages make it: its surfaces (the
/// water at the walls, the rim's thread, the drops, the film's sheet) and, per camera, its
/// image from one ray-tracing scene of the frame (its build shared among the cameras).
fn bench_all(ctx: &Ctx, args: &BenchArgs) -> Result<serde_json::Value> {
    let sim = bench_sim(ctx, args)?;
    let frame = first_frame(ctx)?;
    let (surfaces, s_mesh) = best_of(args.repeat, || mesh_stage::surfaces(ctx, &frame, "frame 0"))?;
    let stage = ctx.scene.stage_for_render();
    let p = &ctx.cfg.render;
    let env = p.environment()?;
    let sheet = || surfaces.film.as_ref().map(|(m, h)| render::FilmSheet { mesh: m, thickness: *h as f32 });
    let (scene, s_build) = best_of(args.repeat, || Ok(render::RenderScene::with_film(&surfaces.water, sheet(), &stage, p, &env)?))?;
    let s_build_share = s_build / ctx.scene.cameras.len().max(1) as f64;
    let (steps_per_frame, steps_from) = steps_per_frame(ctx);
    let s_step = sim["s_per_step"].as_f64().unwrap_or(f64::NAN);
    let mut cameras = serde_json::Map::new();
    let mut worst: f64 = 0.0;
    for (name, camera) in &ctx.scene.cameras {
        let (_, s_trace) = best_of(args.repeat, || Ok(render::render_scene(&scene, camera, p)?))?;
        let s_render = s_build_share + s_trace;
        let total = steps_per_frame * s_step + s_mesh + s_render;
        worst = worst.max(total);
        cameras.insert(name.clone(), json!({"render_s_per_frame": s_render, "s_per_video_frame": total}));
    }
    let mesh = json!({
        "s_per_frame": s_mesh,
        "triangles": surfaces.water.triangles.len(),
        "film_sheet_triangles": surfaces.film.as_ref().map_or(0, |(m, _)| m.triangles.len()),
        "scene_build_s": s_build,
    });
    let frames = (ctx.scene.end_time * ctx.scene.frame_rate).round() + 1.0;
    let steps = steps_per_frame * (frames - 1.0);
    let renders: f64 = cameras.values().filter_map(|c| c["render_s_per_frame"].as_f64()).sum();
    Ok(json!({
        "stage": "all",
        "scene": ctx.name,
        "steps_per_video_frame": steps_per_frame,
        "steps_per_video_frame_from": steps_from,
        "sim_s_per_step": s_step,
        "mesh_s_per_frame": s_mesh,
        "mesh": mesh,
        "cameras": cameras,
        "s_per_video_frame_per_camera": worst,
        "pipeline_all_estimate_s": steps * s_step + frames * (s_mesh + renders),
        // The process's peak over the three stages (the sim's own is in `sim`).
        "peak_rss_mb": peak_rss_mb(),
        "sim": sim,
        "threads": rayon::current_num_threads(),
    }))
}
