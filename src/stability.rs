//! `pipeline stability`: stiff and extreme cases, each run a bounded number of steps and
//! reported stable or not with the figures that tell (steps survived, largest speed, the
//! interior water's density drift, kinetic energy, NaN, wall corrections, PPE iterations
//! and residual). The report (`OUT/stability/report.md`, `stability.csv`, one plot per
//! case) says for each case where the limit lies. The cases:
//!
//! 1. `density_ratio`: the coarse bubble's air cavity under its water dome (no film
//!    springs), air density 1000/ratio for ratios 1, 10, 100, 800, 1000: the paper's
//!    two-stage pressure solve against one PPE over both fluids.
//! 2. `viscosity`: a 10 mm water column at l0 = 1 mm with the paper's nu = 0.0015 m^2/s at
//!    dt = 1, 2, 5, 10 x 1e-4 s, explicit against implicit viscosity (the explicit limit
//!    lambda / (2 d nu) is 3.3e-4 s).
//! 3. `capillary`: a 5 mm drop at l0 = 1 mm without gravity at 0.5, 1, 2 and 4 times the
//!    capillary limit.
//! 4. `near_contact`: a still tank with one particle moved to 0.1, 0.01 and 0.001 l0 from a
//!    neighbour: the finite weight of eq. (7) against the classic `re/r - 1`, one step.
//! 5. `compressed_air`: the coarse bubble at air speeds of sound 340, 100, 30 and 10 m/s
//!    (a pressure jump `rho c^2 dn/n0` a hundred times softer at the end).
//! 6. `cfl`: the dam break at dt = 1, 2, 4 and 8 x its 1e-3 s, fixed against adaptive time
//!    stepping (Courant number 0.2).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use glam::DVec3;
use sim::film::{FilmSpec, PaperFilm};
use sim::params::{Adaptive, Air, PressureSolve, SurfaceTension, ViscositySolve};
use sim::{Bubble, DamBreak, Geometry, Kind, Numerics, Physics, SceneSpec, Simulation};

use crate::cache::write_atomic;
use crate::progress::Reporter;

/// One run of one case.
#[derive(Debug, Clone)]
pub struct Run {
    pub case: &'static str,
    /// The method compared (e.g. "two-stage", "explicit").
    pub method: String,
    /// The swept parameter's name and value.
    pub parameter: &'static str,
    pub value: f64,
    pub stable: bool,
    pub steps: u64,
    pub planned_steps: u64,
    /// Largest water (and film) speed seen (m/s), and the air's.
    pub max_speed: f64,
    pub max_air_speed: f64,
    /// Mean `n / n0 - 1` of the interior water at the end.
    pub density_drift: f64,
    /// Kinetic energy of the water at the end (J).
    pub kinetic_energy: f64,
    pub nan: bool,
    pub wall_penetrations: u64,
    pub ppe_iterations: u64,
    pub residual: f64,
    pub wall_s: f64,
    /// Why it stopped or was judged unstable, if it was.
    pub note: String,
}

/// The coarse bubble (l0 = 2 mm) of pipeline.toml, built here so the case stands alone.
pub fn coarse_bubble(film: bool) -> SceneSpec {
    SceneSpec {
        geometry: Geometry::Bubble(Bubble { tank_width: 0.05, tank_height: 0.076, water_depth: 0.03, radius: 0.01, film_thickness: 0.0036, ..Default::default() }),
        physics: Physics { density: 1000.0, viscosity: 0.0015, gravity: [0.0, 0.0, -9.81] },
        numerics: Numerics::with_defaults(0.002, 1e-4),
        surface_tension: Some(SurfaceTension { model: Default::default(), sigma: 0.0727, curvature_radius: 3.1 }),
        air: Some(Air { density: 1.25, speed_of_sound: 340.0, viscosity: 0.0015, ambient_pressure: 101_325.0, free_surface_beta: 0.9, fragment_fraction: 0.15 }),
        film: film.then(|| FilmSpec::Paper(PaperFilm::default())),
    }
}

/// Runs `spec` to `duration` (s) (or `steps` steps with a fixed dt), watching the figures;
/// `speed_bound` (m/s): a water speed above it marks the run unstable even if it went on.
fn run(case: &'static str, method: String, parameter: &'static str, value: f64, spec: SceneSpec, duration: f64, speed_bound: f64) -> Run {
    let t0 = Instant::now();
    let planned = (duration / spec.numerics.dt).round() as u64;
    let mut r = Run {
        case,
        method,
        parameter,
        value,
        stable: true,
        steps: 0,
        planned_steps: planned,
        max_speed: 0.0,
        max_air_speed: 0.0,
        density_drift: 0.0,
        kinetic_energy: 0.0,
        nan: false,
        wall_penetrations: 0,
        ppe_iterations: 0,
        residual: 0.0,
        wall_s: 0.0,
        note: String::new(),
    };
    let mut sim = match Simulation::new(spec) {
        Ok(s) => s,
        Err(e) => {
            r.stable = false;
            r.note = e.to_string();
            return r;
        }
    };
    let adaptive = sim.spec.numerics.adaptive.is_some();
    let mut k = 0u64;
    while sim.time < duration - 1e-12 {
        let res = if adaptive {
            // Frames of 10 fixed steps' length: the adaptive run lands on them.
            let next = ((k + 1) as f64 * 10.0 * sim.spec.numerics.dt).min(duration);
            k += 1;
            sim.advance_to(next)
        } else {
            sim.step()
        };
        observe(&sim, &mut r);
        if let Err(e) = res {
            r.stable = false;
            r.note = e.to_string();
            break;
        }
        if r.nan {
            r.stable = false;
            r.note = "non-finite state".into();
            break;
        }
    }
    r.steps = sim.step;
    r.wall_penetrations = sim.counters.wall_penetrations;
    r.ppe_iterations = sim.total_iterations;
    r.residual = sim.last_solve.residual;
    if r.stable && r.max_speed > speed_bound {
        r.stable = false;
        r.note = format!("water speed {:.3} m/s above the case's bound {speed_bound} m/s", r.max_speed);
    }
    let (drift, ke) = density_and_energy(&sim);
    r.density_drift = drift;
    r.kinetic_energy = ke;
    r.wall_s = t0.elapsed().as_secs_f64();
    r
}

fn observe(sim: &Simulation, r: &mut Run) {
    let p = &sim.particles;
    for i in 0..p.len() {
        let u = p.velocity[i];
        if !u.is_finite() || !p.position[i].is_finite() {
            r.nan = true;
        }
        let s = u.length();
        match p.kind[i] {
            Kind::Air => r.max_air_speed = r.max_air_speed.max(s),
            k if k.is_water() => r.max_speed = r.max_speed.max(s),
            _ => {}
        }
    }
}

/// Mean `n/n0 - 1` over the interior water (air not counted) and the water's kinetic energy.
fn density_and_energy(sim: &Simulation) -> (f64, f64) {
    let p = &sim.particles;
    let re = sim.ops.re;
    let nb = sim::grid::Neighbours::build(&p.position, re, |i| p.kind[i] == Kind::Water);
    let (mut s, mut n) = (0.0, 0usize);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Water) {
        let (idx, dist) = nb.of(i);
        s += idx.iter().zip(dist).filter(|(&j, _)| p.kind[j as usize] != Kind::Air).map(|(_, &d)| sim.ops.kernel.w(d, re)).sum::<f64>();
        n += 1;
    }
    let m = sim.spec.physics.density * sim.spec.numerics.l0.powi(3);
    let ke: f64 = p.velocity.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).map(|(u, _)| 0.5 * m * u.length_squared()).sum();
    (if n > 0 { s / n as f64 / sim.ops.n0 - 1.0 } else { 0.0 }, ke)
}

/// Case 1.
pub fn density_ratio(ratios: &[f64], steps: u64) -> Vec<Run> {
    let mut out = Vec::new();
    for &ratio in ratios {
        for (name, solve) in [("two-stage", PressureSolve::TwoStage), ("single PPE", PressureSolve::Single)] {
            let mut spec = coarse_bubble(false);
            spec.numerics.pressure_solve = solve;
            if let Some(a) = &mut spec.air {
                a.density = 1000.0 / ratio;
            }
            out.push(run("density_ratio", name.into(), "density ratio water/air", ratio, spec, steps as f64 * 1e-4, 2.0));
        }
    }
    out
}

fn column(l0: f64, dt: f64, nu: f64) -> SceneSpec {
    let a = 0.01;
    SceneSpec {
        geometry: Geometry::DamBreak(DamBreak { column_width: a, column_height: 2.0 * a, tank_length: 4.0 * a, tank_depth: 4.0 * l0, tank_height: 2.5 * a }),
        physics: Physics { density: 1000.0, viscosity: nu, gravity: [0.0, 0.0, -9.81] },
        numerics: Numerics::with_defaults(l0, dt),
        surface_tension: None,
        air: None,
        film: None,
    }
}

/// Case 2.
pub fn viscosity(factors: &[f64], duration: f64) -> Vec<Run> {
    let mut out = Vec::new();
    for &f in factors {
        for (name, solve) in [("explicit", ViscositySolve::Explicit), ("implicit", ViscositySolve::Implicit)] {
            let mut spec = column(1e-3, f * 1e-4, 0.0015);
            spec.numerics.viscosity_solve = solve;
            // Free fall of the column's height: sqrt(2 g 2a) = 0.63 m/s; ten times that.
            out.push(run("viscosity", name.into(), "dt (s)", f * 1e-4, spec, duration, 6.3));
        }
    }
    out
}

/// Case 3.
pub fn capillary(factors: &[f64], duration: f64) -> Vec<Run> {
    let (l0, radius, sigma) = (1e-3, 5e-3, 0.0727);
    let limit = sim::limits::capillary(500.0, l0, sigma);
    factors
        .iter()
        .map(|&f| {
            let spec = SceneSpec {
                geometry: Geometry::Drop(sim::Drop { radius }),
                physics: Physics { density: 1000.0, viscosity: 1e-6, gravity: [0.0; 3] },
                numerics: Numerics::with_defaults(l0, f * limit),
                surface_tension: Some(SurfaceTension { model: Default::default(), sigma, curvature_radius: 3.1 }),
                air: None,
                film: None,
            };
            // Capillary speed scale sqrt(sigma / (rho R)) = 0.12 m/s: ten times that is a
            // drop coming apart (the spurious speed of the stable runs is in the table).
            run("capillary", "explicit surface tension".into(), "dt / capillary limit", f, spec, duration, 1.2)
        })
        .collect()
}

/// Case 4: one step of a still tank with particle 0's neighbour moved to `gap` l0 of it.
pub fn near_contact(gaps: &[f64]) -> Vec<Run> {
    let mut out = Vec::new();
    for &gap in gaps {
        for (name, kernel) in [("w = (r/re - 1)^2, eq. 7", sim::kernel::Kernel::Paper), ("w = re/r - 1, classic", sim::kernel::Kernel::Classic)] {
            let l0 = 1e-3;
            let mut spec = column(l0, 1e-4, 1e-6);
            spec.geometry = Geometry::DamBreak(DamBreak { column_width: 0.01, column_height: 0.01, tank_length: 0.01, tank_depth: 0.01, tank_height: 0.012 });
            spec.numerics.kernel = kernel;
            let t0 = Instant::now();
            let mut sim = Simulation::new(spec.clone()).unwrap();
            // Move the particle next to the tank's centre onto its neighbour.
            let c = DVec3::new(5e-3, 5e-3, 5e-3);
            let p = &mut sim.particles;
            let i = (0..p.len()).filter(|&i| p.kind[i] == Kind::Water).min_by(|&a, &b| p.position[a].distance(c).total_cmp(&p.position[b].distance(c))).unwrap();
            let j = (0..p.len()).filter(|&j| j != i && p.kind[j] == Kind::Water).min_by(|&a, &b| p.position[a].distance(p.position[i]).total_cmp(&p.position[b].distance(p.position[i]))).unwrap();
            let dir = (p.position[j] - p.position[i]).normalize();
            p.position[j] = p.position[i] + dir * gap * l0;
            let res = sim.step();
            let mut r = Run {
                case: "near_contact",
                method: name.into(),
                parameter: "gap / l0",
                value: gap,
                stable: res.is_ok(),
                steps: sim.step,
                planned_steps: 1,
                max_speed: 0.0,
                max_air_speed: 0.0,
                density_drift: 0.0,
                kinetic_energy: 0.0,
                nan: false,
                wall_penetrations: sim.counters.wall_penetrations,
                ppe_iterations: sim.total_iterations,
                residual: sim.last_solve.residual,
                wall_s: 0.0,
                note: res.err().map(|e| e.to_string()).unwrap_or_default(),
            };
            observe(&sim, &mut r);
            let pmax = sim.particles.pressure.iter().cloned().fold(0.0, f64::max);
            // Hydrostatic pressure at the bottom: 98 Pa; a kick the collision model cannot
            // take back in a step (0.5 l0 / dt = 5 m/s) is a blow-up.
            if r.max_speed > 5.0 {
                r.stable = false;
            }
            let _ = write!(r.note, "{}largest pressure {pmax:.3e} Pa (hydrostatic 98 Pa)", if r.note.is_empty() { "" } else { "; " });
            let (drift, ke) = density_and_energy(&sim);
            r.density_drift = drift;
            r.kinetic_energy = ke;
            r.wall_s = t0.elapsed().as_secs_f64();
            out.push(r);
        }
    }
    out
}

/// Case 5.
pub fn compressed_air(speeds: &[f64], steps: u64) -> Vec<Run> {
    speeds
        .iter()
        .map(|&c| {
            let mut spec = coarse_bubble(true);
            if let Some(a) = &mut spec.air {
                a.speed_of_sound = c;
            }
            run("compressed_air", "two-stage, eq. 10".into(), "air speed of sound c (m/s)", c, spec, steps as f64 * 1e-4, 2.0)
        })
        .collect()
}

/// Case 6.
pub fn cfl(factors: &[f64], duration: f64) -> Vec<Run> {
    let a = 0.146;
    let l0 = a / 10.0;
    let mut out = Vec::new();
    for &f in factors {
        for adaptive in [false, true] {
            let mut spec = column(l0, f * 1e-3, 1e-6);
            spec.geometry = Geometry::DamBreak(DamBreak { column_width: a, column_height: 2.0 * a, tank_length: 4.0 * a, tank_depth: 0.1168, tank_height: 2.5 * a });
            if adaptive {
                spec.numerics.adaptive = Some(Adaptive::default());
            }
            let name = if adaptive { "adaptive (C = 0.2)" } else { "fixed" };
            // The surge runs at about 2 sqrt(g 2a) = 3.4 m/s; twice that is a blow-up.
            out.push(run("cfl", name.into(), "dt (s)", f * 1e-3, spec, duration, 6.8));
        }
    }
    out
}

/// Runs every case and writes the report under `out/stability/`.
pub fn run_all(out: &Path, quick: bool, rep: Reporter) -> Result<String> {
    let dir = out.join("stability");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let mut runs = Vec::new();
    rep.detail(None, "stability: density ratio");
    runs.extend(density_ratio(if quick { &[1.0, 800.0] } else { &[1.0, 10.0, 100.0, 800.0, 1000.0] }, if quick { 20 } else { 100 }));
    rep.detail(None, "stability: viscosity");
    runs.extend(viscosity(if quick { &[1.0, 5.0] } else { &[1.0, 2.0, 5.0, 10.0] }, if quick { 0.02 } else { 0.06 }));
    rep.detail(None, "stability: capillary");
    runs.extend(capillary(if quick { &[1.0, 4.0] } else { &[0.5, 1.0, 2.0, 4.0] }, if quick { 0.02 } else { 0.05 }));
    rep.detail(None, "stability: near contact");
    runs.extend(near_contact(&[0.1, 0.01, 0.001]));
    rep.detail(None, "stability: compressed air");
    runs.extend(compressed_air(if quick { &[340.0, 10.0] } else { &[340.0, 100.0, 30.0, 10.0] }, if quick { 20 } else { 100 }));
    rep.detail(None, "stability: CFL");
    runs.extend(cfl(if quick { &[1.0, 8.0] } else { &[1.0, 2.0, 4.0, 8.0] }, if quick { 0.2 } else { 0.4 }));

    let mut csv = String::from("case,method,parameter,value,stable,steps,planned_steps,max_speed,max_air_speed,density_drift,kinetic_energy,nan,wall_penetrations,ppe_iterations,residual,wall_s,note\n");
    for r in &runs {
        let _ = writeln!(
            csv,
            "{},\"{}\",\"{}\",{},{},{},{},{:.4e},{:.4e},{:.4e},{:.4e},{},{},{},{:.3e},{:.3},\"{}\"",
            r.case, r.method, r.parameter, r.value, r.stable, r.steps, r.planned_steps, r.max_speed, r.max_air_speed, r.density_drift, r.kinetic_energy, r.nan, r.wall_penetrations, r.ppe_iterations, r.residual, r.wall_s, r.note.replace('"', "'")
        );
    }
    write_atomic(&dir.join("stability.csv"), csv.as_bytes())?;
    let mut md = format!("# Stability: stiff and extreme cases\n\n{} run, {} threads.\n", if quick { "Quick (`--quick`)" } else { "Full" }, rayon::current_num_threads());
    let mut cases: Vec<&str> = Vec::new();
    for r in &runs {
        if !cases.contains(&r.case) {
            cases.push(r.case);
        }
    }
    for case in cases {
        let rs: Vec<&Run> = runs.iter().filter(|r| r.case == case).collect();
        let _ = writeln!(md, "\n## {case}\n\n| method | {} | stable | steps | max water speed (m/s) | max air speed (m/s) | density drift | KE (J) | wall fixes | PPE it | residual | wall (s) | note |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|", rs[0].parameter);
        for r in &rs {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {}/{} | {:.3} | {:.3} | {:.2e} | {:.2e} | {} | {} | {:.1e} | {:.1} | {} |",
                r.method,
                r.value,
                if r.stable { "yes" } else { "**no**" },
                r.steps,
                r.planned_steps,
                r.max_speed,
                r.max_air_speed,
                r.density_drift,
                r.kinetic_energy,
                r.wall_penetrations,
                r.ppe_iterations,
                r.residual,
                r.wall_s,
                r.note
            );
        }
        let mut methods: Vec<&str> = Vec::new();
        for r in &rs {
            if !methods.contains(&r.method.as_str()) {
                methods.push(&r.method);
            }
        }
        let _ = writeln!(md);
        for m in &methods {
            // In order of harshness: a larger value is harsher, except for a gap or a
            // speed of sound, where a smaller one is.
            let mut of: Vec<&&Run> = rs.iter().filter(|r| r.method == *m).collect();
            let smaller_is_harsher = matches!(case, "near_contact" | "compressed_air");
            of.sort_by(|a, b| if smaller_is_harsher { b.value.total_cmp(&a.value) } else { a.value.total_cmp(&b.value) });
            let first_bad = of.iter().position(|r| !r.stable);
            let verdict = match first_bad {
                None => format!("stable at every setting tried ({} to {})", of[0].value, of[of.len() - 1].value),
                Some(0) => format!("unstable from the mildest setting tried, {}", of[0].value),
                Some(k) => {
                    let again: Vec<String> = of[k + 1..].iter().filter(|r| r.stable).map(|r| r.value.to_string()).collect();
                    format!(
                        "the limit lies between {} (stable) and {} (unstable){}",
                        of[k - 1].value,
                        of[k].value,
                        if again.is_empty() { String::new() } else { format!("; stable again at {} (not to be trusted: the runs are short)", again.join(", ")) }
                    )
                }
            };
            let _ = writeln!(md, "- **{m}**: {verdict}.");
        }
        // Largest water speed against the parameter, one line per method.
        let series: Vec<crate::plot::Series> = methods
            .iter()
            .enumerate()
            .map(|(k, m)| crate::plot::Series {
                name: m.to_string(),
                points: rs.iter().filter(|r| r.method == *m).map(|r| (r.value, r.max_speed.max(1e-6))).collect(),
                color: crate::plot::PALETTE[k % crate::plot::PALETTE.len()],
            })
            .collect();
        let png = format!("{case}.png");
        render::write_png(&dir.join(&png), &crate::plot::loglog(&series, 560, 360), &[("x", rs[0].parameter.into()), ("y", "largest water speed (m/s)".into())])?;
        let _ = writeln!(md, "\n![{case}]({png})\n\nLog-log: x {}, y the largest water speed (m/s). Lines: {}.", rs[0].parameter, methods.iter().enumerate().map(|(k, m)| format!("{}. {m}", k + 1)).collect::<Vec<_>>().join(", "));
    }
    write_atomic(&dir.join("report.md"), md.as_bytes())?;
    Ok(format!("stability: {} runs, {} and {}\n{md}", runs.len(), dir.join("stability.csv").display(), dir.join("report.md").display()))
}
