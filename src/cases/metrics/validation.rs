//! The metrics of `pipeline validate`: each runs its scene and measures a relative error
//! against a formula or published data (../shared/reference/README.md).

use anyhow::{bail, Result};
use serde::Deserialize;
use sim::{Geometry, Kind, Simulation};

use super::{Figure, Input, Outcome};

/// n0 and lambda at re = 3.1 l0 on a 3D cubic lattice (../shared/reference/README.md).
const N0_REFERENCE: f64 = 11.659;
/// In units of l0^2.
const LAMBDA_REFERENCE: f64 = 2.935;

/// The lattice constants of the weight function of eq. (7) against the reference.
pub fn lattice_constants(_: &Input) -> Result<Option<Outcome>> {
    let (n0, lambda) = sim::numerics::kernel::lattice_constants(1.0, 3.1, 3);
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("n0_error", "relative error of n0 at re = 3.1 l0 (3D) against 11.659", (n0 / N0_REFERENCE - 1.0).abs()),
            Figure::error("lambda_error", "relative error of lambda at re = 3.1 l0 (3D) against 2.935 l0^2", (lambda / LAMBDA_REFERENCE - 1.0).abs()),
        ],
        detail: format!("n0 = {n0:.6}, lambda = {lambda:.6} l0^2"),
        timed: false,
        curve: None,
    }))
}

/// Still water (a `dam_break` geometry whose column fills the tank, H its height): the
/// pressure of the water particles averaged over the second half of `end_time`, against
/// `rho g (H - z)` (`error`, L2 relative) and against `rho g (H - l0/2 - z)`
/// (`half_shift_error`), the profile of a free surface at P = 0 on the outermost particles,
/// half a spacing below the water's top.
pub fn hydrostatic_pressure(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let duration = input.end_time()?;
    let Geometry::DamBreak(_) = &spec.geometry else { bail!("hydrostatic_pressure needs a dam_break geometry (its column is the still water)") };
    let (l0, dt) = (spec.numerics.l0, spec.numerics.dt);
    // Gravity (m/s^2) along -z.
    let g = -spec.physics.gravity[2];
    let mut s = Simulation::new(spec)?;
    // The water's depth H (m) as built: its top layer's centres lie l0/2 below the top of
    // the particles' volume, whose height is a whole number of spacings (0.039 m for the
    // 0.04 m column at l0 = 3 mm), not the column_height asked for.
    let depth = s.state.particles.position.iter().zip(&s.state.particles.kind).filter(|(_, k)| k.is_water()).map(|(r, _)| r.z).fold(f64::MIN, f64::max) + 0.5 * l0;
    let n = s.state.particles.len();
    let (mut sum, mut count, mut umax) = (vec![0.0; n], 0usize, 0.0f64);
    let steps = (duration / dt).ceil() as usize;
    for k in 0..steps {
        s.step()?;
        if k >= steps / 2 {
            for (a, p) in sum.iter_mut().zip(&s.state.particles.pressure) {
                *a += p;
            }
            count += 1;
            let p = &s.state.particles;
            umax = umax.max(p.velocity.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).map(|(u, _)| u.length()).fold(0.0, f64::max));
        }
    }
    let rho = s.spec.physics.density;
    let p = &s.state.particles;
    // L2 relative error and largest error (Pa) against rho g (top - z).
    let against = |top: f64| {
        let (mut e2, mut r2, mut emax) = (0.0, 0.0, 0.0f64);
        for i in (0..n).filter(|&i| p.kind[i] == Kind::Water) {
            let want = rho * g * (top - p.position[i].z);
            let got = sum[i] / count as f64;
            e2 += (got - want).powi(2);
            r2 += want * want;
            emax = emax.max((got - want).abs());
        }
        ((e2 / r2).sqrt(), emax)
    };
    let ((e, emax), (e_half, emax_half)) = (against(depth), against(depth - 0.5 * l0));
    let pmax = rho * g * depth;
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "L2 relative error of the mean pressure against rho g (H - z)", e),
            Figure::error("half_shift_error", "the same against rho g (H - l0/2 - z)", e_half),
            Figure::value("max_spurious_speed", "m/s", "largest water speed over the averaging", umax),
        ],
        detail: format!(
            "max error {emax:.1} Pa ({:.1}% of rho g H; {emax_half:.1} Pa against the shifted profile), largest spurious speed {umax:.3} m/s, {n} particles, dt = {dt:.2e} s",
            100.0 * emax / pmax
        ),
        timed: true,
        curve: None,
    }))
}

/// The Koshizuka & Oka experiment's points (T, Z) with T <= 3.1, from the reference CSV
/// (compiled in, so the command runs from any folder).
fn ko_experiment() -> Vec<(f64, f64)> {
    include_str!("../../../tests/data/dam_break_front.csv")
        .lines()
        .filter(|l| l.starts_with("koshizuka_oka_experiment"))
        .filter_map(|l| {
            let mut f = l.split(',').skip(1).map(|v| v.trim().parse::<f64>());
            Some((f.next()?.ok()?, f.next()?.ok()?))
        })
        .collect()
}

/// Dimensionless time `T = t sqrt(2 g / a)` to which the dam break runs: past the last
/// experimental point (3.1), before the front meets the far wall.
const DAM_BREAK_T_END: f64 = 3.2;

/// The dam break (a `dam_break` geometry, `a` its column width): the surge front
/// `Z = (x_front + l0/2) / a` against Koshizuka & Oka (1996)'s experiment at the same
/// `T = t sqrt(2 g / a)`, RMS relative error, without (`error`) and with (`shifted_error`)
/// the shift of the simulated curve in [0, 0.5] of T that minimises it (the gate's release).
pub fn dam_break_front(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let Geometry::DamBreak(d) = &spec.geometry else { bail!("dam_break_front needs a dam_break geometry") };
    let (a, l0, dt) = (d.column_width, spec.numerics.l0, spec.numerics.dt);
    let t_scale = (2.0 * -spec.physics.gravity[2] / a).sqrt();
    let t_end = DAM_BREAK_T_END / t_scale;
    let mut s = Simulation::new(spec)?;
    let mut curve = vec![(0.0, 1.0)];
    while s.state.clock.time < t_end {
        s.step()?;
        let front = s.state.particles.position.iter().zip(&s.state.particles.kind).filter(|(_, k)| k.is_water()).map(|(p, _)| p.x).fold(0.0, f64::max);
        curve.push((s.state.clock.time * t_scale, (front + 0.5 * l0) / a));
    }
    let z_at = |t: f64| {
        let k = curve.partition_point(|c| c.0 < t).clamp(1, curve.len() - 1);
        let ((t0, z0), (t1, z1)) = (curve[k - 1], curve[k]);
        z0 + (z1 - z0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    };
    let data = ko_experiment();
    let rms = |shift: f64| (data.iter().map(|&(t, z)| ((z_at((t - shift).max(0.0)) - z) / z).powi(2)).sum::<f64>() / data.len() as f64).sqrt();
    let (best_shift, best) = (0..=50).map(|k| k as f64 * 0.01).map(|s| (s, rms(s))).fold((0.0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "RMS relative error of the front against Koshizuka & Oka, no time shift", rms(0.0)),
            Figure::error("shifted_error", "RMS relative error of the front against Koshizuka & Oka, best time shift", best),
        ],
        detail: format!("{} particles, dt = {dt:.2e} s; best shift {best_shift:.2} in T = t sqrt(2g/a)", s.state.particles.len()),
        timed: true,
        curve: None,
    }))
}

/// Surface tension `sigma` (N/m) of the scene.
fn sigma(spec: &sim::SceneSpec) -> Result<f64> {
    match &spec.surface_tension {
        Some(st) => Ok(st.sigma),
        None => bail!("this metric needs surface tension: add the scene's surface_tension table"),
    }
}

/// The drop radius (m) of a `drop` geometry.
fn drop_radius(spec: &sim::SceneSpec) -> Result<f64> {
    match &spec.geometry {
        Geometry::Drop(d) => Ok(d.radius),
        _ => bail!("this metric needs a drop geometry"),
    }
}

/// A drop at rest (a `drop` geometry, no gravity): the mean pressure of the water within
/// R/2 of its centre over the second half of `end_time`, against the Laplace pressure
/// `2 sigma / R` (`error`), and the largest spurious speed.
pub fn laplace_pressure(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let duration = input.end_time()?;
    let (radius, sigma, l0, dt) = (drop_radius(&spec)?, sigma(&spec)?, spec.numerics.l0, spec.numerics.dt);
    let mut s = Simulation::new(spec)?;
    let steps = (duration / dt).ceil() as usize;
    let (mut p_sum, mut p_n, mut umax) = (0.0, 0usize, 0.0f64);
    for k in 0..steps {
        s.step()?;
        if k >= steps / 2 {
            let p = &s.state.particles;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Water && p.position[i].length() < 0.5 * radius {
                    p_sum += p.pressure[i];
                    p_n += 1;
                }
            }
            umax = umax.max(p.velocity.iter().map(|u| u.length()).fold(0.0, f64::max));
        }
    }
    let laplace = 2.0 * sigma / radius;
    let mean = p_sum / p_n.max(1) as f64;
    // Intact: every particle within R + 3 l0 of the water's centre of mass at the end.
    let p = &s.state.particles;
    let centre = p.position.iter().fold(glam::DVec3::ZERO, |a, r| a + *r) / p.len() as f64;
    let farthest = p.position.iter().map(|r| (*r - centre).length()).fold(0.0, f64::max);
    let intact = farthest < radius + 3.0 * l0;
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "relative error of the inner mean pressure against 2 sigma / R", (mean / laplace - 1.0).abs()),
            Figure::value("max_spurious_speed", "m/s", "largest speed over the averaging", umax),
            Figure::flag("intact", "every particle within R + 3 l0 of the centre of mass at the end", intact),
        ],
        detail: format!(
            "R = {:.0} l0; mean {mean:.2} Pa against {laplace:.2} Pa, largest spurious speed {umax:.4} m/s, farthest particle {:.2} R from the centre at {:.3} s, {} particles, dt = {dt:.1e} s",
            radius / l0,
            farthest / radius,
            s.state.clock.time,
            p.len()
        ),
        timed: true,
        curve: None,
    }))
}

/// Stretch rate of the initial flow, as a fraction of the mode's angular frequency.
const OSCILLATION_AMPLITUDE: f64 = 0.05;

/// A drop (a `drop` geometry, no gravity) set oscillating in mode 2 by the potential flow
/// `u = A (-x, -y, 2z)`, `A = 0.05 omega`: the period, twice the time from the first maximum
/// of the drop's vertical over horizontal extent to the following minimum, against
/// Rayleigh's `omega^2 = l (l - 1)(l + 2) sigma / (rho R^3)` at l = 2 (`error`; 1 if the run
/// stopped). Lamb's decay time `tau = R^2 / ((l - 1)(2l + 1) nu)` goes in the detail.
pub fn rayleigh_period(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let (radius, sigma, l0, dt) = (drop_radius(&spec)?, sigma(&spec)?, spec.numerics.l0, spec.numerics.dt);
    let (rho, nu) = (spec.physics.density, spec.physics.viscosity);
    let omega = (8.0 * sigma / (rho * radius.powi(3))).sqrt();
    let period = std::f64::consts::TAU / omega;
    let tau = radius * radius / (5.0 * nu);
    let mut s = Simulation::new(spec)?;
    let a = OSCILLATION_AMPLITUDE * omega;
    for (u, r) in s.state.particles.velocity.iter_mut().zip(&s.state.particles.position) {
        *u = glam::DVec3::new(-r.x, -r.y, 2.0 * r.z) * a;
    }
    let aspect = |s: &Simulation| {
        let (mut zx, mut xy) = (0.0f64, 0.0f64);
        for r in &s.state.particles.position {
            zx = zx.max(r.z.abs());
            xy = xy.max(r.x.abs().max(r.y.abs()));
        }
        zx / xy
    };
    // The drop stretches first (z grows): the first maximum of the aspect is a quarter
    // period, the following minimum three quarters.
    let mut trace = vec![(0.0, aspect(&s))];
    let steps = (1.2 * period / dt).ceil() as usize;
    let mut broke = None;
    for _ in 0..steps {
        if let Err(e) = s.step() {
            broke = Some(e.to_string());
            break;
        }
        trace.push((s.state.clock.time, aspect(&s)));
    }
    let (t_max, a_max) = trace.iter().cloned().fold((0.0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
    let (t_min, a_min) = trace.iter().filter(|(t, _)| *t > t_max).cloned().fold((t_max, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    let half = t_min - t_max;
    let measured = 2.0 * half;
    let error = if broke.is_some() || half <= 0.0 { 1.0 } else { (measured / period - 1.0).abs() };
    Ok(Some(Outcome {
        figures: vec![Figure::error("error", "relative error of the mode-2 period against Rayleigh's", error)],
        detail: format!(
            "R = {:.0} l0; period {:.2} ms against {:.2} ms; aspect max {a_max:.3} at {:.1} ms, min {a_min:.3} at {:.1} ms (Lamb's decay time {tau:.2} s: amplitude x {:.3} per half period){}",
            radius / l0,
            measured * 1e3,
            period * 1e3,
            t_max * 1e3,
            t_min * 1e3,
            (-0.5 * period / tau).exp(),
            broke.map(|b| format!("; stopped: {b}")).unwrap_or_default()
        ),
        timed: true,
        curve: None,
    }))
}

/// Parameters of `taylor_culick_rim`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RimParams {
    /// In-plane stretch of the film after its bonds are made (dimensionless; default 0): the
    /// paper's springs pull only when stretched.
    #[serde(default)]
    prestrain: f64,
    /// Hole radii (m) between which the rim speed is fitted.
    fit_from: f64,
    fit_to: f64,
    /// Most steps before the hole reaches `fit_to`.
    max_steps: u64,
}

/// A flat film with a hole (a `flat_film` geometry, [`sim::cases::retraction`]): the rim speed
/// fitted while the hole grows from `fit_from` to `fit_to` (the swept radius for the thin
/// film, the inner edge for the paper's springs) against Taylor-Culick's
/// `sqrt(2 sigma / (rho h))` (Taylor 1959; Culick 1960), `h` the thin film's `h_film` or the
/// paper film's particle thickness `layers l0` (`error`).
pub fn taylor_culick_rim(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let p: RimParams = input.params()?;
    let r = sim::cases::retraction::run(spec, p.prestrain, p.fit_from, p.fit_to, p.max_steps)?;
    let reached = if r.by_sweep { r.swept.last() } else { r.inner.last() }.copied().unwrap_or(0.0);
    let speed = if r.speed.is_finite() { r.speed } else { 0.0 };
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "relative error of the rim speed against Taylor-Culick sqrt(2 sigma / (rho h))", (speed / r.taylor_culick - 1.0).abs()),
            Figure::value("rim_speed", "m/s", "the fitted rim speed", speed),
        ],
        detail: format!(
            "rim {speed:.3} m/s ({}) against {:.3} m/s (h = {:.1e} m); {}hole {:.1} mm after {} steps",
            if r.by_sweep { "swept radius" } else { "inner edge" },
            r.taylor_culick,
            r.thickness,
            if r.by_sweep { format!("the rim band's inner edge {:.3} m/s; ", r.inner_speed) } else { String::new() },
            reached * 1e3,
            r.steps
        ),
        timed: true,
        curve: None,
    }))
}

/// The high-speed video's events (s): the hole opens, its edge reaches the water line, the
/// film is gone (the paper's high-speed video; ../shared/reference/README.md).
const VIDEO_EVENTS: [(&str, f64); 3] = [("hole_opened", 0.002), ("hole_at_water_line", 0.006), ("film_gone", 0.010)];

/// The three events against the video's: the mean relative difference (an event that never
/// came counts 1) and a description.
fn events_error(e: &sim::state::events::Events) -> (f64, String) {
    let times = [e.hole_opened, e.hole_at_water_line, e.film_gone];
    let mut err = 0.0;
    let mut detail = Vec::new();
    for ((key, video), t) in VIDEO_EVENTS.iter().zip(times) {
        match t {
            Some(t) => {
                err += ((t - video) / video).abs();
                detail.push(format!("{key} {:.1} ms (video {:.0})", t * 1e3, video * 1e3));
            }
            None => {
                err += 1.0;
                detail.push(format!("{key} never (video {:.0} ms)", video * 1e3));
            }
        }
    }
    (err / 3.0, detail.join(", "))
}

const EVENTS_ABOUT: &str = "mean relative difference of the hole, water-line and film-gone times from the video's";

/// A bubble scene run here to `end_time`: its events (sim::state::events) against the video's.
pub fn bubble_events(input: &Input) -> Result<Option<Outcome>> {
    let mut s = Simulation::new(input.scene()?)?;
    s.advance_to(input.end_time()?)?;
    let (error, detail) = events_error(&s.state.events);
    Ok(Some(Outcome { figures: vec![Figure::error("error", EVENTS_ABOUT, error)], detail, timed: true, curve: None }))
}

/// Parameters of `bubble_events_recorded`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordedParams {
    /// The scene whose `OUT/<scene>/events.json` is read.
    scene: String,
}

/// The events of a run made with `pipeline sim` under the output folder, read from its
/// `events.json`, against the video's; nothing if the scene has not been run.
pub fn bubble_events_recorded(input: &Input) -> Result<Option<Outcome>> {
    let p: RecordedParams = input.params()?;
    let path = input.out.join(&p.scene).join("events.json");
    let Ok(bytes) = std::fs::read(&path) else { return Ok(None) };
    let j: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let e = &j["events_s"];
    let events = sim::state::events::Events {
        hole_opened: e["hole_opened"].as_f64(),
        hole_at_water_line: e["hole_at_water_line"].as_f64(),
        film_gone: e["film_gone"].as_f64(),
        ..Default::default()
    };
    let (error, detail) = events_error(&events);
    Ok(Some(Outcome {
        figures: vec![Figure::error("error", EVENTS_ABOUT, error)],
        detail: format!("{} (simulated to {:.3} s): {detail}", path.display(), j["simulated_until_s"].as_f64().unwrap_or(0.0)),
        timed: false,
        curve: None,
    }))
}

/// A bubble scene with spray run here to `end_time`: the drops its rim sheds
/// (`sim::models::spray`), their mean diameter against Lhuissier & Villermaux's scaling
/// `R^{3/8} h^{5/8}` (J. Fluid Mech. 696, 2012) at the cap's radius of curvature and the film's
/// thickness, their count, and the film's mass account.
pub fn film_drops(input: &Input) -> Result<Option<Outcome>> {
    use sim::models::spray::{lhuissier_villermaux_mean, FilmAccount};
    let spec = input.scene()?;
    let (Some((_, radius)), Some(h)) = (spec.geometry.bubble(), spec.film.as_ref().and_then(|f| f.thickness())) else {
        bail!("film_drops needs a bubble scene with a real film (film.model = \"rim\") and [spray]");
    };
    if spec.spray.is_none() {
        bail!("film_drops needs a scene with spray: add its [spray] table");
    }
    let rho = spec.physics.density;
    let mut s = Simulation::new(spec)?;
    s.advance_to(input.end_time()?)?;
    let sizes = s.state.drops.sizes();
    let scaling = lhuissier_villermaux_mean(radius, h);
    let ratio = sizes.mean / scaling;
    let account = FilmAccount::of(&s.state, rho);
    let figures = vec![
        Figure::error("error", "the drops' mean diameter against Lhuissier & Villermaux's R^3/8 h^5/8, relative", (ratio - 1.0).abs()),
        Figure::value("factor", "", "how many times off the scaling the mean diameter is, max(mean / scaling, scaling / mean)", ratio.max(1.0 / ratio)),
        Figure::value("drops", "", "drops shed by the rim", sizes.count as f64),
        Figure::value("mass_account", "", "film + rim + drops + water against the film's mass at t = 0, relative", account.error().abs()),
    ];
    let detail = format!(
        "{} drops by {:.1} ms, the first at {:.1} ms: mean {:.0} um (d10 {:.0}, d50 {:.0}, d90 {:.0} um) against R^3/8 h^5/8 = {:.0} um (R = {:.1} mm, h = {:.0} um); of the film's {:.3e} kg, {:.1}% went into drops, {:.1}% reached the water with the rim",
        sizes.count,
        s.state.clock.time * 1e3,
        s.state.drops.log.first().map_or(f64::NAN, |e| e[0] * 1e3),
        sizes.mean * 1e6,
        sizes.d10 * 1e6,
        sizes.d50 * 1e6,
        sizes.d90 * 1e6,
        scaling * 1e6,
        radius * 1e3,
        h * 1e6,
        account.start,
        100.0 * (account.drops_in_flight + account.drops_to_water + account.drops_left) / account.start,
        100.0 * account.rim_to_water / account.start
    );
    Ok(Some(Outcome { figures, detail, timed: true, curve: None }))
}
