//! `pipeline validate`: error against run time on cases with known answers.
//!
//! Each case runs the solver at several settings (resolution, here), measures its error
//! against a formula or published data (../shared/reference) and its wall time, and the
//! runs go to `OUT/validation/validation.csv` and `report.md`. Cases so far:
//!
//! 1. `lattice`: `n0` and `lambda` of the weight function at re = 3.1 l0 in 3D against the
//!    reference's 11.659 and 2.935 l0^2.
//! 2. `hydrostatic`: a closed tank of still water; the time-averaged pressure of the
//!    interior particles against `rho g (H - z)` (L2 relative error; max error and the
//!    largest spurious speed in the report).
//! 3. `dam_break`: the Koshizuka & Oka (1996) column (a = 0.146 m); the surge front against
//!    their experiment (dam_break_front.csv, T <= 3.1, before the front meets the far wall),
//!    RMS relative error of Z, without and with the usual time shift (the shift of the
//!    simulated curve, in [0, 0.5] of T, that minimises the error: it stands for the gate's
//!    release time in the experiment).
//! 4. `static_drop`: a drop of R = 5 mm without gravity; the inner mean pressure against the
//!    Laplace pressure 2 sigma / R = 29.1 Pa, and the largest spurious speed.
//! 5. `oscillating_drop`: a drop of R = 5 mm set oscillating in mode 2 (nu = 1e-5 m^2/s,
//!    far from overdamped); the period against Rayleigh's, the decay against Lamb's.
//! 6. `film_retraction`: a flat two-layer film 100 mm wide with a 5 mm hole, held at its
//!    edge ([`sim::retraction`]); the thin-film model's rim speed (the speed at which the
//!    intact film is swept into the rim; the rim band's inner edge in the detail), fitted
//!    from 25 to 45 mm, against Taylor-Culick's `sqrt(2 sigma / (rho h_film))` at several `h_film` and time
//!    steps; and the paper's springs on the same film, 10% prestretched (unstretched they
//!    do not pull), against Taylor-Culick for the film's particle thickness 2 l0.
//! 7. `bubble_events`: the hole, water-line and film-gone times against the video's 2, 6
//!    and 10 ms: at l0 = 2 mm run here (the paper's film and the thin film; `--quick`
//!    the thin film only), at 1 mm read from the runs of `bubble` and `bubble_real_film`
//!    under OUT.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use sim::{DamBreak, Geometry, Kind, Numerics, Physics, Ppe, SceneSpec, Simulation};

use crate::cache::write_atomic;
use crate::progress::Reporter;

/// One run of one case.
#[derive(Debug, Clone)]
pub struct Record {
    pub case: &'static str,
    pub setting: String,
    /// What `error` measures.
    pub metric: &'static str,
    /// Relative error (dimensionless).
    pub error: f64,
    pub wall_s: f64,
    /// Further figures for the report.
    pub detail: String,
}

const G: f64 = 9.81;

fn spec(geometry: Geometry, l0: f64, dt: f64) -> SceneSpec {
    SceneSpec { geometry, physics: Physics::default(), numerics: Numerics::with_defaults(l0, dt), surface_tension: None, air: None, film: None }
}

/// Case 1: the lattice constants.
pub fn lattice() -> Vec<Record> {
    let t0 = Instant::now();
    let (n0, lambda) = sim::kernel::lattice_constants(1.0, 3.1, 3);
    let wall = t0.elapsed().as_secs_f64();
    vec![
        Record { case: "lattice", setting: "n0, re = 3.1 l0, 3D".into(), metric: "relative error of n0 against 11.659", error: (n0 / 11.659 - 1.0).abs(), wall_s: wall, detail: format!("n0 = {n0:.6}") },
        Record { case: "lattice", setting: "lambda, re = 3.1 l0, 3D".into(), metric: "relative error of lambda against 2.935 l0^2", error: (lambda / 2.935 - 1.0).abs(), wall_s: wall, detail: format!("lambda = {lambda:.6} l0^2") },
    ]
}

/// Case 2: a still tank `depth` deep and wide, at spacing `l0`, for `duration` s. Two
/// records: against `rho g (H - z)`, and against `rho g (H - l0/2 - z)`, the profile of a
/// free surface at `P = 0` on the outermost particles, half a spacing below the water's top
/// (../shared/reference/README.md).
pub fn hydrostatic(l0: f64, depth: f64, duration: f64) -> Result<Vec<Record>> {
    let dt = (0.2 * l0 / (2.0 * G * depth).sqrt()).min(1e-3);
    let g = Geometry::DamBreak(DamBreak { column_width: depth, column_height: depth, tank_length: depth, tank_depth: depth, tank_height: depth + 2.0 * l0 });
    let t0 = Instant::now();
    let mut s = Simulation::new(spec(g, l0, dt))?;
    let n = s.particles.len();
    let (mut sum, mut count, mut umax) = (vec![0.0; n], 0usize, 0.0f64);
    let steps = (duration / dt).ceil() as usize;
    for k in 0..steps {
        s.step()?;
        if k >= steps / 2 {
            for (a, p) in sum.iter_mut().zip(&s.particles.pressure) {
                *a += p;
            }
            count += 1;
            let p = &s.particles;
            umax = umax.max(p.velocity.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).map(|(u, _)| u.length()).fold(0.0, f64::max));
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let rho = s.spec.physics.density;
    let p = &s.particles;
    let pmax = rho * G * depth;
    let record = |top: f64, case: &'static str, metric: &'static str| {
        let (mut e2, mut r2, mut emax) = (0.0, 0.0, 0.0f64);
        for i in (0..n).filter(|&i| p.kind[i] == Kind::Water) {
            let want = rho * G * (top - p.position[i].z);
            let got = sum[i] / count as f64;
            e2 += (got - want).powi(2);
            r2 += want * want;
            emax = emax.max((got - want).abs());
        }
        Record {
            case,
            setting: format!("l0 = {:.1} mm", l0 * 1e3),
            metric,
            error: (e2 / r2).sqrt(),
            wall_s: wall,
            detail: format!("max error {:.1} Pa ({:.1}% of rho g H), largest spurious speed {:.3} m/s, {} particles, dt = {:.2e} s", emax, 100.0 * emax / pmax, umax, n, dt),
        }
    };
    Ok(vec![
        record(depth, "hydrostatic", "L2 relative error of the mean pressure against rho g (H - z)"),
        record(depth - 0.5 * l0, "hydrostatic_half_shift", "the same against rho g (H - l0/2 - z)"),
    ])
}

/// The Koshizuka & Oka experiment's points (T, Z) with T <= 3.1, from the reference CSV
/// (compiled in, so the command runs from any folder).
fn ko_experiment() -> Vec<(f64, f64)> {
    include_str!("../tests/data/dam_break_front.csv")
        .lines()
        .filter(|l| l.starts_with("koshizuka_oka_experiment"))
        .filter_map(|l| {
            let mut f = l.split(',').skip(1).map(|v| v.trim().parse::<f64>());
            Some((f.next()?.ok()?, f.next()?.ok()?))
        })
        .collect()
}

/// Case 3: the dam break at `n_across` particles across the column.
pub fn dam_break(n_across: usize) -> Result<Vec<Record>> {
    dam_break_with(n_across, 1.0, Ppe::default().tolerance)
}

/// Case 3 at `n_across` particles across, the time step times `dt_factor` (the default
/// dt = 1e-3 s at a/l0 = 10, scaled with l0) and the PPE tolerance `tolerance`.
pub fn dam_break_with(n_across: usize, dt_factor: f64, tolerance: f64) -> Result<Vec<Record>> {
    let a = 0.146;
    let l0 = a / n_across as f64;
    let dt = dt_factor * 1e-3 * l0 / 0.0146;
    let g = Geometry::DamBreak(DamBreak { column_width: a, column_height: 2.0 * a, tank_length: 4.0 * a, tank_depth: 4.0 * l0, tank_height: 2.5 * a });
    let t_scale = (2.0 * G / a).sqrt();
    let t_end = 3.2 / t_scale;
    let t0 = Instant::now();
    let mut sp = spec(g, l0, dt);
    sp.numerics.ppe.tolerance = tolerance;
    let mut s = Simulation::new(sp)?;
    let mut curve = vec![(0.0, 1.0)];
    while s.time < t_end {
        s.step()?;
        let front = s.particles.position.iter().zip(&s.particles.kind).filter(|(_, k)| k.is_water()).map(|(p, _)| p.x).fold(0.0, f64::max);
        curve.push((s.time * t_scale, (front + 0.5 * l0) / a));
    }
    let wall = t0.elapsed().as_secs_f64();
    let z_at = |t: f64| {
        let k = curve.partition_point(|c| c.0 < t).clamp(1, curve.len() - 1);
        let ((t0, z0), (t1, z1)) = (curve[k - 1], curve[k]);
        z0 + (z1 - z0) * ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
    };
    let data = ko_experiment();
    let rms = |shift: f64| (data.iter().map(|&(t, z)| ((z_at((t - shift).max(0.0)) - z) / z).powi(2)).sum::<f64>() / data.len() as f64).sqrt();
    let (best_shift, best) = (0..=50).map(|k| k as f64 * 0.01).map(|s| (s, rms(s))).fold((0.0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    let n = s.particles.len();
    let mut setting = format!("a/l0 = {n_across} ({:.1} mm){}", l0 * 1e3, if n_across == 10 { " [the shipped dam_break]" } else { "" });
    if dt_factor != 1.0 || tolerance != Ppe::default().tolerance {
        setting = format!("a/l0 = {n_across}, dt = {dt:.2e} s, PPE tolerance {tolerance:.0e}");
    }
    let case = if dt_factor != 1.0 {
        ["dam_break (dt)", "dam_break_shifted (dt)"]
    } else if tolerance != Ppe::default().tolerance {
        ["dam_break (PPE tolerance)", "dam_break_shifted (PPE tolerance)"]
    } else {
        ["dam_break", "dam_break_shifted"]
    };
    Ok(vec![
        Record { case: case[0], setting: setting.clone(), metric: "RMS relative error of the front against Koshizuka & Oka, no time shift", error: rms(0.0), wall_s: wall, detail: format!("{n} particles, dt = {dt:.2e} s") },
        Record { case: case[1], setting, metric: "RMS relative error of the front against Koshizuka & Oka, best time shift", error: best, wall_s: wall, detail: format!("shift {best_shift:.2} in T = t sqrt(2g/a)") },
    ])
}

/// Case 4: a static drop of radius `radius` (m) at spacing `l0`, no gravity, surface
/// tension 0.0727 N/m, for `duration` s. The mean pressure of the inner half against the
/// Laplace pressure `2 sigma / R`, and the largest spurious speed.
pub fn static_drop(l0: f64, radius: f64, duration: f64) -> Result<Record> {
    let sigma = 0.0727;
    let dt = 1e-4f64.min(0.2 * (1000.0 * l0.powi(3) / (2.0 * std::f64::consts::PI * sigma)).sqrt());
    let mut spec = spec(Geometry::Drop(sim::Drop { radius }), l0, dt);
    spec.physics.gravity = [0.0; 3];
    spec.surface_tension = Some(sim::params::SurfaceTension { model: Default::default(), sigma, curvature_radius: 3.1 });
    let t0 = Instant::now();
    let mut s = Simulation::new(spec)?;
    let steps = (duration / dt).ceil() as usize;
    let (mut p_sum, mut p_n, mut umax) = (0.0, 0usize, 0.0f64);
    for k in 0..steps {
        s.step()?;
        if k >= steps / 2 {
            let p = &s.particles;
            for i in 0..p.len() {
                if p.kind[i] == Kind::Water && p.position[i].length() < 0.5 * radius {
                    p_sum += p.pressure[i];
                    p_n += 1;
                }
            }
            umax = umax.max(p.velocity.iter().map(|u| u.length()).fold(0.0, f64::max));
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let laplace = 2.0 * sigma / radius;
    let mean = p_sum / p_n.max(1) as f64;
    Ok(Record {
        case: "static_drop",
        setting: format!("R = {:.0} l0 (l0 = {:.2} mm)", radius / l0, l0 * 1e3),
        metric: "relative error of the inner mean pressure against 2 sigma / R",
        error: (mean / laplace - 1.0).abs(),
        wall_s: wall,
        detail: format!("mean {mean:.2} Pa against {laplace:.2} Pa, largest spurious speed {umax:.4} m/s, {} particles, dt = {dt:.1e} s", s.particles.len()),
    })
}

/// Case 6: a flat film with a hole, the thin-film model at `h_film` (m) or the paper's
/// springs (`None`, prestretched by 10%), at time step `dt` (s).
pub fn film_retraction(h_film: Option<f64>, dt: f64) -> Result<Record> {
    let spec = sim::retraction::spec(1e-3, 0.1, 2, 0.005, h_film, 1e-6, dt, 0.0727);
    let prestrain = if h_film.is_some() { 0.0 } else { 0.1 };
    let t0 = Instant::now();
    let r = sim::retraction::run(spec, prestrain, 0.025, 0.045, if h_film.is_some() { 4000 } else { 600 })?;
    let wall = t0.elapsed().as_secs_f64();
    let reached = if r.by_sweep { r.swept.last() } else { r.inner.last() }.copied().unwrap_or(0.0);
    let speed = if r.speed.is_finite() { r.speed } else { 0.0 };
    Ok(Record {
        case: "film_retraction",
        setting: match h_film {
            Some(h) => format!("thin film h_film = {:.0} um, dt = {dt:.1e} s{}", h * 1e6, if h == 1e-5 && dt == 1e-4 { " [bubble_real_film's]" } else { "" }),
            None => format!("paper springs, 10% prestretch, dt = {dt:.1e} s [the paper's model]"),
        },
        metric: "relative error of the rim speed against Taylor-Culick sqrt(2 sigma / (rho h))",
        error: (speed / r.taylor_culick - 1.0).abs(),
        wall_s: wall,
        detail: format!(
            "rim {speed:.3} m/s ({}) against {:.3} m/s (h = {:.1e} m); {}hole {:.1} mm after {} steps",
            if r.by_sweep { "swept radius" } else { "inner edge" },
            r.taylor_culick,
            r.thickness,
            if r.by_sweep { format!("the rim band's inner edge {:.3} m/s; ", r.inner_speed) } else { String::new() },
            reached * 1e3,
            r.steps
        ),
    })
}

/// Case 5: a drop of radius `radius` (m) at spacing `l0` set oscillating in mode 2 by the
/// potential flow `u = A (-x, -y, 2z)` (A = 0.05 sqrt(8 sigma / (rho R^3)), a 5% stretch
/// rate), viscosity `nu` (m^2/s), no gravity. The half-period is the time of the first
/// minimum of the drop's vertical extent over its horizontal one; against Rayleigh's
/// `omega^2 = l (l - 1)(l + 2) sigma / (rho R^3)` at l = 2. The decay of the amplitude over
/// that half-period against Lamb's `tau = R^2 / ((l - 1)(2l + 1) nu)` goes in the detail.
pub fn oscillating_drop(l0: f64, radius: f64, nu: f64) -> Result<Record> {
    let (sigma, rho) = (0.0727, 1000.0);
    let omega = (8.0 * sigma / (rho * radius.powi(3))).sqrt();
    let period = std::f64::consts::TAU / omega;
    let tau = radius * radius / (5.0 * nu);
    let dt = 1e-4f64.min(0.5 * sim::limits::capillary(0.5 * rho, l0, sigma));
    let mut spec = spec(Geometry::Drop(sim::Drop { radius }), l0, dt);
    spec.physics.gravity = [0.0; 3];
    spec.physics.viscosity = nu;
    spec.surface_tension = Some(sim::params::SurfaceTension { model: Default::default(), sigma, curvature_radius: 3.1 });
    let t0 = Instant::now();
    let mut s = Simulation::new(spec)?;
    let a = 0.05 * omega;
    for (u, r) in s.particles.velocity.iter_mut().zip(&s.particles.position) {
        *u = glam::DVec3::new(-r.x, -r.y, 2.0 * r.z) * a;
    }
    let aspect = |s: &Simulation| {
        let (mut zx, mut xy) = (0.0f64, 0.0f64);
        for r in &s.particles.position {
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
        trace.push((s.time, aspect(&s)));
    }
    let wall = t0.elapsed().as_secs_f64();
    let (t_max, a_max) = trace.iter().cloned().fold((0.0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
    let (t_min, a_min) = trace.iter().filter(|(t, _)| *t > t_max).cloned().fold((t_max, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
    let half = t_min - t_max;
    let measured = 2.0 * half;
    let error = if broke.is_some() || half <= 0.0 { 1.0 } else { (measured / period - 1.0).abs() };
    Ok(Record {
        case: "oscillating_drop",
        setting: format!("R = {:.0} l0 (l0 = {:.2} mm), nu = {nu:.0e} m^2/s", radius / l0, l0 * 1e3),
        metric: "relative error of the mode-2 period against Rayleigh's",
        error,
        wall_s: wall,
        detail: format!(
            "period {:.2} ms against {:.2} ms; aspect max {a_max:.3} at {:.1} ms, min {a_min:.3} at {:.1} ms (Lamb's decay time {:.2} s: amplitude x {:.3} per half period){}",
            measured * 1e3,
            period * 1e3,
            t_max * 1e3,
            t_min * 1e3,
            tau,
            (-0.5 * period / tau).exp(),
            broke.map(|b| format!("; stopped: {b}")).unwrap_or_default()
        ),
    })
}

/// The three events against the video's: the mean relative difference (an event that
/// never came counts 1) and a description.
fn events_error(e: &sim::events::Events) -> (f64, String) {
    let pairs = [("hole_opened", e.hole_opened, 0.002), ("hole_at_water_line", e.hole_at_water_line, 0.006), ("film_gone", e.film_gone, 0.010)];
    let mut err = 0.0;
    let mut detail = Vec::new();
    for (key, t, video) in pairs {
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

/// Case 7 at l0 = 2 mm, run here: the coarse bubble with the paper's film or the thin film
/// (h_film = 10 um, the film's viscosity water's), 0.06 s.
pub fn bubble_coarse_events(thin: bool) -> Result<Record> {
    let mut spec = crate::stability::coarse_bubble(true);
    if thin {
        spec.film = Some(sim::FilmSpec::Thin(sim::film::ThinFilm { viscosity: Some(1e-6), ..sim::film::ThinFilm::with_thickness(1e-5) }));
    }
    let t0 = Instant::now();
    let mut s = Simulation::new(spec)?;
    s.advance_to(0.06)?;
    let (error, detail) = events_error(&s.events);
    Ok(Record {
        case: "bubble_events",
        setting: format!("l0 = 2 mm, {} (run here, 0.06 s)", if thin { "thin film 10 um" } else { "the paper's film" }),
        metric: "mean relative difference of the hole, water-line and film-gone times from the video's",
        error,
        wall_s: t0.elapsed().as_secs_f64(),
        detail,
    })
}

/// Case 7 at l0 = 1 mm: the bubble's events (sim::events) against the video's (hole 2 ms,
/// water line 6 ms, film gone 10 ms), read from the events.json of the runs made under
/// `out` (`pipeline sim --scene bubble`, `--scene bubble_real_film`; ten minutes each): one
/// record per scene found, the error the mean relative difference over the three events
/// (an event that never came counts 1).
pub fn bubble_events(out: &Path) -> Vec<Record> {
    let mut v = Vec::new();
    for scene in ["bubble", "bubble_real_film"] {
        let path = out.join(scene).join("events.json");
        let Ok(bytes) = std::fs::read(&path) else { continue };
        let Ok(j) = serde_json::from_slice::<serde_json::Value>(&bytes) else { continue };
        let e = &j["events_s"];
        let events = sim::events::Events {
            hole_opened: e["hole_opened"].as_f64(),
            hole_at_water_line: e["hole_at_water_line"].as_f64(),
            film_gone: e["film_gone"].as_f64(),
            ..Default::default()
        };
        let (error, detail) = events_error(&events);
        v.push(Record {
            case: "bubble_events",
            setting: format!("{scene} (its events.json, simulated to {:.3} s)", j["simulated_until_s"].as_f64().unwrap_or(0.0)),
            metric: "mean relative difference of the hole, water-line and film-gone times from the video's",
            error,
            wall_s: 0.0,
            detail,
        });
    }
    v
}

/// Runs every case and writes the CSV and the report under `out/validation/`.
pub fn run(out: &Path, quick: bool, rep: Reporter) -> Result<String> {
    let dir = out.join("validation");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut records = lattice();
    let hydro: &[f64] = if quick { &[0.004] } else { &[0.004, 0.003, 0.002] };
    for &l0 in hydro {
        rep.detail(None, &format!("validate: hydrostatic at l0 = {l0} m"));
        records.extend(hydrostatic(l0, 0.04, if quick { 0.3 } else { 0.5 })?);
    }
    let dams: &[usize] = if quick { &[6] } else { &[6, 8, 10] };
    for &n in dams {
        rep.detail(None, &format!("validate: dam break at a/l0 = {n}"));
        records.extend(dam_break(n)?);
    }
    if !quick {
        // The other knobs at a/l0 = 6: the time step and the PPE tolerance.
        for &(f, tol) in &[(0.5, 1e-8), (2.0, 1e-8), (1.0, 1e-4), (1.0, 1e-6)] {
            rep.detail(None, &format!("validate: dam break at a/l0 = 6, dt x {f}, tolerance {tol:e}"));
            records.extend(dam_break_with(6, f, tol)?);
        }
    }
    let drops: &[f64] = if quick { &[1e-3] } else { &[1e-3, 0.5e-3, 0.33e-3] };
    for &l0 in drops {
        rep.detail(None, &format!("validate: static drop at l0 = {l0} m"));
        records.push(static_drop(l0, 5e-3, if quick { 0.03 } else { 0.05 })?);
    }
    let drops: &[(f64, f64)] = if quick { &[(1e-3, 5e-3)] } else { &[(1e-3, 5e-3), (0.5e-3, 5e-3)] };
    for &(l0, r) in drops {
        rep.detail(None, &format!("validate: oscillating drop at l0 = {l0} m"));
        records.push(oscillating_drop(l0, r, 1e-5)?);
    }
    {
        // Quick: the thin film only (a minute); full: both models.
        let models: &[bool] = if quick { &[true] } else { &[false, true] };
        for &thin in models {
            rep.detail(None, &format!("validate: coarse bubble, thin film {thin}"));
            records.push(bubble_coarse_events(thin)?);
        }
    }
    let found = bubble_events(out);
    if found.is_empty() {
        rep.line(None, "validate: no 1 mm bubble runs under the output folder; `pipeline sim --scene bubble` (and `--scene bubble_real_film`) add them to case 7");
    }
    records.extend(found);
    let films: &[(Option<f64>, f64)] =
        if quick { &[(Some(1e-5), 1e-4), (Some(2e-5), 1e-4)] } else { &[(Some(1e-5), 1e-4), (Some(1e-5), 5e-5), (Some(2e-5), 1e-4), (Some(5e-6), 5e-5), (None, 1e-4)] };
    for &(h, dt) in films {
        rep.detail(None, &format!("validate: film retraction at h_film = {h:?} m, dt = {dt} s"));
        records.push(film_retraction(h, dt)?);
    }
    let mut csv = String::from("case,setting,metric,error,wall_s\n");
    for r in &records {
        let _ = writeln!(csv, "{},\"{}\",\"{}\",{:.6e},{:.4}", r.case, r.setting, r.metric, r.error, r.wall_s);
    }
    write_atomic(&dir.join("validation.csv"), csv.as_bytes())?;
    let mut md = format!(
        "# Validation: error against run time\n\n{} run, {} threads. Errors are relative (1 = 100%).\n\n| case | setting | error | wall (s) | metric | detail |\n|---|---|---|---|---|---|\n",
        if quick { "Quick (`--quick`)" } else { "Full" },
        rayon::current_num_threads()
    );
    for r in &records {
        let _ = writeln!(md, "| {} | {} | {:.3e} | {:.2} | {} | {} |", r.case, r.setting, r.error, r.wall_s, r.metric, r.detail);
    }
    // Error against wall time, one line per case (the lattice case takes no time).
    let mut cases: Vec<&str> = Vec::new();
    for r in records.iter().filter(|r| r.wall_s > 0.0) {
        if !cases.contains(&r.case) {
            cases.push(r.case);
        }
    }
    let series: Vec<crate::plot::Series> = cases
        .iter()
        .enumerate()
        .map(|(k, c)| crate::plot::Series {
            name: c.to_string(),
            points: records.iter().filter(|r| r.case == *c).map(|r| (r.wall_s, r.error)).collect(),
            color: crate::plot::PALETTE[k % crate::plot::PALETTE.len()],
        })
        .collect();
    let png = dir.join("error_vs_time.png");
    render::write_png(&png, &crate::plot::loglog(&series, 640, 420), &[("x", "wall time (s)".into()), ("y", "relative error".into())])?;
    let _ = writeln!(md, "\n![error against wall time](error_vs_time.png)\n\nLog-log: x wall time (s), y relative error. Lines:");
    for (k, s) in series.iter().enumerate() {
        let _ = writeln!(md, "{}. {}", k + 1, s.name);
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(format!("validate: {} runs, {} and {}\n{md}", records.len(), dir.join("validation.csv").display(), dir.join("report.md").display()))
}
