//! The simulation stage: steps the scene and writes a frame at every output time.

use std::time::Instant;

use anyhow::{bail, Context, Result};
use sim::output::checkpoint;
use sim::output::frame::{self, FrameMeta};
use sim::Simulation;

use crate::cache::{write_atomic, FrameRecord, SimManifest, VERSION};
use crate::stages::{summary, Ctx};
use crate::xdmf;

/// Whether frames 0..=end are written under the current config.
pub fn up_to_date(ctx: &Ctx) -> Result<bool> {
    let Some(m) = SimManifest::read(&ctx.layout.sim_manifest())? else { return Ok(false) };
    let want = ctx.scene.frame_count(ctx.scene.end_time);
    Ok(m.sim_hash == ctx.hashes.sim && m.complete && m.frames.len() == want && (0..want).all(|k| ctx.layout.frame(k).exists()))
}

/// The datasets every frame of this solver holds; a real film's frames hold
/// [`FILM_DATASETS`] too.
const DATASETS: [&str; 5] = ["position", "velocity", "pressure", "kind", "id"];
const FILM_DATASETS: [&str; 2] = ["film_mass", "rim"];
/// And those of a scene with spray: its drops in flight.
const DROP_DATASETS: [&str; 4] = ["drop_position", "drop_velocity", "drop_diameter", "drop_id"];

/// The frames an earlier run under the same settings wrote after frame `n - 1`, up to
/// the scene's end, each still on disk. The solver is deterministic (the same frames bit
/// for bit, at any thread count and after a resume), so a run that stops at frame `n - 1`
/// writes the same frames as that run did, and its later frames stay valid.
fn later_frames(ctx: &Ctx, n: usize) -> Vec<FrameRecord> {
    let Ok(Some(old)) = SimManifest::read(&ctx.layout.sim_manifest()) else { return Vec::new() };
    if old.sim_hash != ctx.hashes.sim || old.version != VERSION {
        return Vec::new();
    }
    let end = ctx.scene.frame_count(ctx.scene.end_time);
    old.frames.into_iter().enumerate().skip(n).take_while(|(k, _)| *k < end && ctx.layout.frame(*k).exists()).map(|(_, f)| f).collect()
}

/// Runs the simulation from t = 0 (or, with `resume`, from the last checkpoint) to `until`
/// (s; default the scene's end time). Nothing is written until the first frame after the
/// start is simulated: a run that fails in its first steps leaves `sim.json` and the
/// frames of the run before as they were. On a later blow-up the run stops with the
/// diagnosis and every frame written before is kept. Each frame is listed in `sim.json`
/// once written, and the state after it then goes to a checkpoint: a killed run leaves
/// only complete, listed frames and resumes from the newest intact checkpoint bit for bit.
/// A run that stops before the end of an earlier run under the same settings keeps that
/// run's later frames listed (see [`later_frames`]).
pub fn run(ctx: &Ctx, until: Option<f64>, resume: bool) -> Result<String> {
    let scene = ctx.scene;
    let until = until.unwrap_or(scene.end_time).min(scene.end_time);
    let n_frames = scene.frame_count(until);
    let dir = ctx.layout.frames_dir();
    let t0 = Instant::now();
    let (mut sim, mut manifest, first) = if resume {
        resume_state(ctx)?
    } else {
        let m = SimManifest { sim_hash: ctx.hashes.sim.clone(), version: VERSION.into(), frames: vec![], complete: false };
        (Simulation::new(scene.spec())?, m, 0)
    };
    let kept = if resume { Vec::new() } else { later_frames(ctx, n_frames) };
    // What this call runs (a resumed run's summary counts its own steps and frames).
    let (step0, iterations0) = (sim.state.clock.step, sim.state.solves.iterations);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let counts = sim.state.particles.count_by_frame_code();
    let ppe = &scene.numerics.ppe;
    ctx.rep.line(
        None,
        &format!(
            "    sim: scene `{}` ({}), {} particles: water {}, film {}, air {}, wall {} (with dummy layers), {} bonds; \
             l0 = {} m, dt = {} s, {} frames to t = {} s\n    sim: active: {} ({:?} PPE source, PCG to {:.0e})",
            ctx.name,
            scene.geometry.kind_name(),
            sim.state.particles.len(),
            counts[0] + counts[1],
            counts[2],
            counts[3],
            counts[4],
            sim.state.bonds.count(),
            scene.numerics.l0,
            scene.numerics.dt,
            n_frames,
            until,
            sim.active_parts().join(", "),
            ppe.source,
            ppe.tolerance,
        ),
    );
    let bar = ctx.rep.bar("sim", n_frames as u64, "frames");
    bar.inc(first.min(n_frames) as u64);
    let complete_at = scene.frame_count(scene.end_time);
    // Frame 0 of a fresh run, held until frame 1 is simulated.
    let mut held: Option<(sim::Particles, Option<frame::FilmMass>, Option<frame::FrameDrops>, FrameMeta)> = None;
    let mut written = 0usize;
    for k in first..n_frames {
        let advanced = sim.advance_to(scene.frame_time(k));
        for w in sim.take_warnings() {
            ctx.rep.line(Some(&bar), &format!("    sim: warning: {w}"));
        }
        if let Err(e) = advanced {
            bar.abandon();
            if written == 0 {
                return Err(e).with_context(|| {
                    format!(
                        "the simulation stopped before its first new frame (after t = {} s); nothing was written: {} is as it was",
                        scene.frame_time(first.saturating_sub(1)),
                        dir.display()
                    )
                });
            }
            write_events(ctx, &sim)?;
            return Err(e).with_context(|| {
                format!("the simulation stopped; frames 0..{k} are kept in {} and are valid", dir.display())
            });
        }
        let meta = FrameMeta {
            time: sim.state.clock.time,
            step: sim.state.clock.step,
            l0: scene.numerics.l0,
            scene: ctx.name.to_string(),
            config_hash: ctx.hashes.sim.clone(),
            version: VERSION.into(),
        };
        if k == 0 && n_frames > 1 {
            held = Some((sim.state.particles.clone(), sim.film_mass(), drops_of(&sim), meta));
            bar.inc(1);
            continue;
        }
        if let Some((particles, film, drops, meta)) = held.take() {
            frame::write(&ctx.layout.frame(0), &particles, film.as_ref(), drops.as_ref(), &meta)?;
            manifest.frames.push(record(&meta, particles.len(), film.is_some(), drops.as_ref()));
        }
        let (film, drops) = (sim.film_mass(), drops_of(&sim));
        frame::write(&ctx.layout.frame(k), &sim.state.particles, film.as_ref(), drops.as_ref(), &meta)?;
        written += 1;
        manifest.frames.push(record(&meta, sim.state.particles.len(), film.is_some(), drops.as_ref()));
        if k + 1 == n_frames {
            manifest.frames.extend(kept.iter().cloned());
        }
        manifest.complete = manifest.frames.len() == complete_at;
        manifest.write(&ctx.layout.sim_manifest())?;
        write_atomic(&ctx.layout.xdmf(), xdmf::series(&manifest.frames).as_bytes())?;
        checkpoint::write(&ctx.layout.checkpoint(k), &sim.state, k, &ctx.hashes.sim)?;
        let wall = t0.elapsed().as_secs_f64();
        bar.set_message(format!(
            "t = {:.4} s, {:.1} steps/s, PPE {} it",
            sim.state.clock.time,
            sim.state.clock.step as f64 / wall.max(1e-9),
            sim.state.solves.water.iterations
        ));
        bar.inc(1);
        ctx.rep.detail(
            Some(&bar),
            &format!(
                "    sim: frame {k} t = {:.5} s step {} PPE {} it residual {:.1e}",
                sim.state.clock.time, sim.state.clock.step, sim.state.solves.water.iterations, sim.state.solves.water.residual
            ),
        );
    }
    bar.finish_and_clear();
    if !kept.is_empty() {
        let last = n_frames + kept.len() - 1;
        ctx.rep.line(None, &format!("    sim: frames {n_frames}..={last} of the earlier run under the same settings are kept, and its events.json"));
    } else if let Some(text) = write_events(ctx, &sim)? {
        ctx.rep.line(None, &text);
    }
    let wall = t0.elapsed().as_secs_f64();
    let tm = sim.state.timings;
    let steps = sim.state.clock.step - step0;
    let text = summary("sim", n_frames.saturating_sub(first), "frames",
        first,
        wall,
        &format!(
            "; {steps} steps, {:.4} s/step (neighbours {:.0}%, PPE assembly {:.0}%, PPE solve {:.0}%, mean {:.1} PCG it), {} particles",
            tm.total() / steps.max(1) as f64,
            100.0 * tm.get(sim::Stage::Neighbours) / tm.total().max(1e-12),
            100.0 * tm.get(sim::Stage::PpeAssembly) / tm.total().max(1e-12),
            100.0 * tm.get(sim::Stage::PpeSolve) / tm.total().max(1e-12),
            (sim.state.solves.iterations - iterations0) as f64 / steps.max(1) as f64,
            sim.state.particles.len()
        ),
    );
    // The mesh and render stages that may follow in this process need none of its pages.
    crate::memory::drop_handing_back(sim);
    Ok(text)
}

/// The drops of a scene with spray, for its frames; `None` without spray.
fn drops_of(sim: &Simulation) -> Option<frame::FrameDrops> {
    sim.models.spray.as_ref().map(|_| frame::FrameDrops::of(&sim.state))
}

/// The listing of a frame written with `meta` (with the real film's datasets or not, and
/// the spray's).
fn record(meta: &FrameMeta, particles: usize, film: bool, drops: Option<&frame::FrameDrops>) -> FrameRecord {
    let film = if film { &FILM_DATASETS[..] } else { &[] };
    let spray = if drops.is_some() { &DROP_DATASETS[..] } else { &[] };
    FrameRecord {
        time: meta.time,
        step: meta.step,
        particles,
        drops: drops.map_or(0, |d| d.diameter.len()),
        datasets: DATASETS.iter().chain(film).chain(spray).map(|s| s.to_string()).collect(),
    }
}

/// The simulation, its manifest and the first frame to write, from the checkpoint of an
/// interrupted run.
fn resume_state(ctx: &Ctx) -> Result<(Simulation, SimManifest, usize)> {
    let again = format!("run `{}` to start afresh", ctx.command("sim"));
    let Some(mut m) = SimManifest::read(&ctx.layout.sim_manifest())? else {
        bail!("nothing to resume in {}: {again}", ctx.layout.frames_dir().display());
    };
    if m.sim_hash != ctx.hashes.sim {
        bail!("the frames in {} were simulated with other settings than the config's; they cannot be resumed: {again}", ctx.layout.frames_dir().display());
    }
    // The newer of the two slots that is intact and belongs to the listed frames.
    let mut best: Option<checkpoint::Saved> = None;
    let mut why = Vec::new();
    for slot in 0..2 {
        let path = ctx.layout.checkpoint(slot);
        match checkpoint::read(&path) {
            Ok(s) if s.config_hash == ctx.hashes.sim && s.frame < m.frames.len() => {
                if best.as_ref().is_none_or(|b| s.frame > b.frame) {
                    best = Some(s);
                }
            }
            Ok(_) => why.push(format!("{} does not belong to the listed frames", path.display())),
            Err(e) => why.push(e.to_string()),
        }
    }
    let Some(state) = best else {
        bail!("no usable checkpoint ({}): {again}", why.join("; "));
    };
    let first = state.frame + 1;
    m.frames.truncate(first);
    m.complete = false;
    let sim = Simulation::from_state(ctx.scene.spec(), state)?;
    ctx.rep.line(None, &format!("    sim: resuming after frame {} (t = {:.5} s, step {})", first - 1, sim.state.clock.time, sim.state.clock.step));
    Ok((sim, m, first))
}

/// The video's event times (s), MODEL.md section 8.
const VIDEO: [(&str, f64); 4] = [("hole_opened", 0.002), ("hole_at_water_line", 0.006), ("film_gone", 0.010), ("surface_rise", 0.041)];

/// Writes `OUT/<scene>/events.json` for a scene with a bubble; returns a printable table.
fn write_events(ctx: &Ctx, sim: &Simulation) -> Result<Option<String>> {
    if ctx.scene.geometry.bubble().is_none() {
        return Ok(None);
    }
    let e = &sim.state.events;
    let ours = [e.hole_opened, e.hole_at_water_line, e.film_gone, e.axis_rise];
    let json = serde_json::json!({
        "scene": ctx.name,
        "simulated_until_s": sim.state.clock.time,
        "events_s": e,
        "counters": sim.state.counters,
        "video_s": VIDEO.iter().map(|(k, v)| (k.to_string(), *v)).collect::<std::collections::BTreeMap<_, _>>(),
    });
    let mut json = json;
    let spray = spray_report(ctx, sim);
    if let Some((report, _)) = &spray {
        json["spray"] = report.clone();
    }
    let path = ctx.layout.root.join("events.json");
    write_atomic(&path, serde_json::to_string_pretty(&json)?.as_bytes())?;
    let ms = |v: Option<f64>| v.map_or("-".to_string(), |t| format!("{:.1} ms", t * 1e3));
    let mut text = format!("    sim: events ({}), simulation against video:", path.display());
    text += &format!("\n         first bond broken     {:>9}", ms(e.first_bond_broken));
    for ((name, video), t) in VIDEO.iter().zip(ours) {
        text += &format!("\n         {name:<21} {:>9}   video {:.1} ms", ms(t), video * 1e3);
    }
    if let (Some(h), Some(t)) = (e.axis_peak, e.axis_peak_time) {
        text += &format!("\n         surface on the axis: highest {:.2} mm above the still level, at {:.1} ms", h * 1e3, t * 1e3);
    }
    if let Some(h) = e.highest_surface {
        text += &format!("\n         highest water surface {:.2} mm", h * 1e3);
    }
    if let Some((_, line)) = spray {
        text += &line;
    }
    Ok(Some(text))
}

/// The spray's record for events.json (the drops' count and sizes against Lhuissier &
/// Villermaux's scaling `R^{3/8} h^{5/8}`, R the cap's radius of curvature, along which the
/// rim runs, and h the film's thickness, and the film's mass account), with its lines for
/// the log; `None` without spray.
fn spray_report(ctx: &Ctx, sim: &Simulation) -> Option<(serde_json::Value, String)> {
    use sim::models::spray::{lhuissier_villermaux_mean, FilmAccount};
    let spray = sim.models.spray.as_ref()?;
    let (s, c) = (&sim.state, &sim.state.counters);
    let sizes = s.drops.sizes();
    let some = |v: f64| v.is_finite().then_some(v);
    let radius = ctx.scene.geometry.bubble().map(|(_, r)| r).unwrap_or(0.0);
    let h = ctx.scene.film.as_ref().and_then(|f| f.thickness()).unwrap_or(0.0);
    let scaling = lhuissier_villermaux_mean(radius, h);
    // Sizes in bins of a tenth of the scaling's diameter, to three times it.
    let edges: Vec<f64> = (0..=30).map(|k| 0.1 * k as f64 * scaling).collect();
    let mut counts = vec![0usize; edges.len()];
    for &x in &sizes.sorted {
        counts[((x / (0.1 * scaling)).floor() as usize).min(edges.len() - 1)] += 1;
    }
    let account = FilmAccount::of(s, ctx.scene.physics.density);
    let first = s.drops.log.first().map(|e| e[0]);
    let (mean, q) = (some(sizes.mean), some);
    let report = serde_json::json!({
        "model": spray.shedding().name(),
        "drops_shed": c.drops_shed,
        "drops_landed": c.drops_landed,
        "drops_left_tank": c.drops_left,
        "drops_in_flight": s.drops.len(),
        "first_drop_s": first,
        "diameter_m": { "mean": mean, "d10": q(sizes.d10), "d50": q(sizes.d50), "d90": q(sizes.d90), "min": q(sizes.min), "max": q(sizes.max) },
        "histogram": { "bin_edges_m": edges, "counts": counts, "note": "the last bin holds everything above its edge" },
        "lhuissier_villermaux": {
            "scaling": "<d> ~ R^(3/8) h^(5/8) (Lhuissier & Villermaux 2012, J. Fluid Mech. 696)",
            "cap_radius_m": radius,
            "note": "R is the cap's radius of curvature, the radius of the rim's path (a floating cap's sphere, larger than the bubble's equivalent radius)",
            "film_thickness_m": h,
            "mean_m": scaling,
            "ours_over_scaling": mean.map(|m| m / scaling),
        },
        "film_mass_kg": {
            "at_start": account.start,
            "film_and_rim_now": account.film_and_rim,
            "drops_in_flight": account.drops_in_flight,
            "rim_to_water": account.rim_to_water,
            "drops_to_water": account.drops_to_water,
            "drops_left_tank": account.drops_left,
            "account_error": account.error(),
        },
    });
    let mm = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{:.0} um", x * 1e6));
    let line = format!(
        "\n         spray: {} drops shed ({} in the water, {} out of the tank), mean {} (d10 {}, d90 {}); Lhuissier & Villermaux R^3/8 h^5/8 = {:.0} um",
        c.drops_shed,
        c.drops_landed,
        c.drops_left,
        mm(mean),
        mm(q(sizes.d10)),
        mm(q(sizes.d90)),
        scaling * 1e6
    );
    Some((report, line))
}
