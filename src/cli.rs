//! The command line: `pipeline all | sim | mesh | render | bench`.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

use crate::config::Config;
use crate::lock::Lock;
use crate::progress::Reporter;
use crate::stages::{Ctx, FrameRange, Selection, Shard};
use crate::cases::runner::{self, Dest};
use crate::cases::{Cases, Suite};
use crate::{bench, budget, compare, mesh_stage, render_stage, sim_stage};

/// Bursting-bubble film: MPS particle simulation -> marching-cubes surface -> Embree
/// ray-traced PNG sequence. Each stage reads only what the previous one cached under
/// OUT/<scene>/.
#[derive(Parser, Debug)]
#[command(name = "pipeline", version, about)]
pub struct Cli {
    #[command(flatten)]
    pub common: Common,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Args, Debug, Clone)]
pub struct Common {
    /// The config file.
    #[arg(long, global = true, default_value = "pipeline.toml")]
    pub config: PathBuf,
    /// The scene to run (default: the config's `default_scene`).
    #[arg(long, global = true)]
    pub scene: Option<String>,
    /// The output folder; a scene's outputs go to OUT/<scene>/.
    #[arg(long, global = true, default_value = "out")]
    pub out: PathBuf,
    /// No progress bars.
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// More log lines.
    #[arg(short, long, global = true)]
    pub verbose: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Every stage in turn, skipping those whose outputs are up to date.
    All,
    /// Simulate and write particle frames (OUT/<scene>/frames/frame_NNNNNN.h5).
    Sim {
        /// Stop at this simulated time (s) instead of the scene's end; 0 writes only the
        /// initial frame.
        #[arg(long, value_parser = non_negative, allow_negative_numbers = true)]
        until: Option<f64>,
        /// Continue an interrupted run from its last complete frame.
        #[arg(long)]
        resume: bool,
    },
    /// Reconstruct the water surface of cached frames (OUT/<scene>/meshes/frame_NNNNNN.ply).
    Mesh {
        /// Frames to do: A..B (B excluded), A..=B, A.. or A. Default: all written frames.
        #[arg(long, conflicts_with = "shard")]
        frames: Option<FrameRange>,
        /// Part I of N equal parts of the written frames, I/N with 0 <= I < N (a cluster's
        /// array task: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT).
        #[arg(long)]
        shard: Option<Shard>,
    },
    /// Ray-trace cached meshes for every camera (OUT/<scene>/png/<camera>/frame_NNNNNN.png),
    /// or, with --mesh, any PLY file to one PNG.
    Render {
        /// Frames to do: A..B (B excluded), A..=B, A.. or A. Default: all written frames.
        #[arg(long, conflicts_with = "shard")]
        frames: Option<FrameRange>,
        /// Part I of N equal parts of the written frames, I/N with 0 <= I < N (a cluster's
        /// array task: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT).
        #[arg(long, conflicts_with = "mesh")]
        shard: Option<Shard>,
        #[command(flatten)]
        single: render_stage::SingleMesh,
    },
    /// A contact sheet of the rendered frames at given times, next to high-speed video.
    Compare(compare::CompareArgs),
    /// Time one stage on a scene and print a table (or JSON).
    Bench(bench::BenchArgs),
    /// Error against run time on cases with known answers (OUT/validation/; the results and
    /// their plot also to RESULTS/results.md).
    Validate(SuiteArgs),
    /// Stiff and extreme cases: where each method's stability limit lies
    /// (OUT/stability/report.md, stability.csv and a plot per case; also RESULTS/stability.md).
    Stability(SuiteArgs),
}

/// The options of `validate` and `stability`.
#[derive(Args, Debug, Clone)]
pub struct SuiteArgs {
    /// CI size: the quick settings of each case, in minutes.
    #[arg(long)]
    pub quick: bool,
    /// The cases file (its base scenes may name the config's).
    #[arg(long, default_value = "validation.toml")]
    pub cases: PathBuf,
    /// Where the results file and its plots go (committed: docs/).
    #[arg(long, default_value = "docs")]
    pub results: PathBuf,
    /// Only the named cases (repeatable); the results file is then left as it is, and each
    /// case's own goes to RESULTS/results/cases/NAME.md (with its plots beside it).
    #[arg(long)]
    pub only: Vec<String>,
}

/// A time or other quantity on the command line that must be finite and >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        Ok(_) => Err(format!("`{s}` is not a finite number >= 0")),
        Err(_) => Err(format!("`{s}` is not a number")),
    }
}

/// Parses the command line, runs it, prints any error with its whole cause chain, and
/// returns the process exit code.
pub fn run() -> i32 {
    let cli = Cli::parse();
    match execute(&cli) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e:#}");
            1
        }
    }
}

fn execute(cli: &Cli) -> Result<()> {
    let c = &cli.common;
    let rep = Reporter { quiet: c.quiet, verbose: c.verbose };
    if let Command::Validate(a) | Command::Stability(a) = &cli.command {
        let suite = if matches!(cli.command, Command::Validate(_)) { Suite::Validation } else { Suite::Stability };
        // The cases are the cases file's; the config only lends them its scenes.
        let cfg = Config::load(&c.config)?;
        let cases = Cases::load(&a.cases, &cfg)?.only(suite, &a.only)?;
        let dest = Dest { out: &c.out, results: Some(a.results.as_path()), partial: !a.only.is_empty() };
        println!("{}", runner::run_suite(&cases, suite, a.quick, &dest, rep)?);
        return Ok(());
    }
    let cfg = Config::load(&c.config)?;
    let ctx = Ctx::new(&cfg, c.scene.as_deref(), &c.out, rep)?;
    plan(&ctx, &cli.command)?;
    let selection = |frames: &Option<FrameRange>, shard: &Option<Shard>| Selection { frames: frames.clone(), shard: *shard };
    let taken = match &cli.command {
        // These write nothing into the scene's folder.
        Command::Bench(_) | Command::Validate(_) | Command::Stability(_) => None,
        Command::Render { single, .. } if single.mesh.is_some() => None,
        // A range of frames locks only those frames of its stage.
        Command::Mesh { frames, shard } | Command::Render { frames, shard, .. } if frames.is_some() || shard.is_some() => {
            let stage = if matches!(cli.command, Command::Mesh { .. }) { "mesh" } else { "render" };
            let range = ctx.select(&selection(frames, shard), ctx.frames_available()?)?;
            (!range.is_empty()).then(|| Lock::acquire_frames(&ctx.layout.root, stage, range)).transpose()?
        }
        _ => Some(Lock::acquire(&ctx.layout.root)?),
    };
    let _lock = taken.map(|(lock, stale)| {
        if let Some(owner) = stale {
            rep.line(None, &format!("note: took over the stale lock of {owner}"));
        }
        lock
    });
    match &cli.command {
        Command::All => {
            if sim_stage::up_to_date(&ctx)? {
                rep.line(None, &format!("    sim: up to date ({}), skipped", ctx.layout.frames_dir().display()));
            } else {
                rep.line(None, &sim_stage::run(&ctx, None, false)?);
            }
            rep.line(None, &mesh_stage::run(&ctx, &Selection::default(), true)?);
            rep.line(None, &render_stage::run(&ctx, &Selection::default(), true)?);
            rep.line(None, &crate::movie::run(&ctx)?);
        }
        Command::Sim { until, resume } => rep.line(None, &sim_stage::run(&ctx, *until, *resume)?),
        Command::Mesh { frames, shard } => rep.line(None, &mesh_stage::run(&ctx, &selection(frames, shard), false)?),
        Command::Render { frames, shard, single } => match &single.mesh {
            Some(_) => rep.line(None, &render_stage::render_single(&ctx, single)?),
            None => rep.line(None, &render_stage::run(&ctx, &selection(frames, shard), false)?),
        },
        Command::Compare(args) => rep.line(None, &compare::run(&ctx, args)?),
        Command::Bench(args) => bench::run(&ctx, args)?,
        Command::Validate(_) | Command::Stability(_) => {}
    }
    Ok(())
}

/// Checks each stage the command runs against the machine's memory and the config's
/// `[limits]` (see [`budget`]), before anything is written.
fn plan(ctx: &Ctx, command: &Command) -> Result<()> {
    let (cfg, name, scene) = (ctx.cfg, ctx.name, ctx.scene);
    let sim = |until: f64| budget::check_sim(cfg, name, scene, until);
    let mesh = || budget::check_mesh(cfg, name, scene);
    let render = || budget::check_render(cfg, budget::tank_triangles(cfg, scene));
    match command {
        Command::All => {
            sim(scene.end_time)?;
            mesh()?;
            render()
        }
        Command::Sim { until, .. } => sim(until.unwrap_or(scene.end_time).min(scene.end_time)),
        Command::Mesh { .. } => mesh(),
        // A single mesh's triangles are checked when its header is read.
        Command::Render { single, .. } if single.mesh.is_some() => budget::check_render(cfg, 0.0),
        Command::Render { .. } => render(),
        Command::Bench(b) => match b.stage {
            bench::BenchStage::Sim => sim(b.steps as f64 * scene.numerics.dt),
            bench::BenchStage::Mesh => sim(0.0).and_then(|_| mesh()),
            bench::BenchStage::Render => sim(0.0).and_then(|_| mesh()).and_then(|_| render()),
            bench::BenchStage::All => sim(b.steps as f64 * scene.numerics.dt).and_then(|_| mesh()).and_then(|_| render()),
        },
        Command::Compare(_) | Command::Validate { .. } | Command::Stability { .. } => Ok(()),
    }
}
