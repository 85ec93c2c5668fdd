//! A standing gravity-capillary wave in a box of still water: the free surface's own
//! oscillation, the one thing between a pool at rest and the collapse of a cavity (whose
//! waves run in from the rim to the axis). Its period against the linear dispersion
//! relation of a wave on water of finite depth,
//! `omega^2 = (g k + sigma k^3 / rho) tanh(k h)` (Lamb 1932, Hydrodynamics, art. 228 and
//! 267), reads gravity and surface tension on the free surface together; at short
//! wavelengths the capillary term dominates and the period reads how much of the surface's
//! curvature the surface-tension model sees.

use std::f64::consts::PI;

use anyhow::{bail, Result};
use glam::DVec3;
use serde::Deserialize;
use sim::{Geometry, Simulation};

use super::{Curve, Figure, Input, Outcome};

/// Parameters of `standing_wave`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WaveParams {
    /// The mode along the tank's length: `k = mode pi / L` (a positive integer).
    mode: u32,
    /// The surface's amplitude (in units of `l0`): the initial flow lifts it this far at a
    /// quarter period.
    amplitude_l0: f64,
    /// How long to run, in periods of the dispersion relation (default 1): the measure
    /// needs the first half period, and a wave up to twice as slow.
    #[serde(default = "default_periods")]
    periods: f64,
}

fn default_periods() -> f64 {
    1.0
}

/// A still pool (a `dam_break` geometry whose column fills the tank) set moving by the
/// linear standing wave's flow at its flat phase, `phi = (a omega / k) cosh(k (z - z_b)) /
/// sinh(k h) cos(k (x - x_0))`, `u = grad phi` (no flow through the walls at `x_0` and
/// `x_0 + L` or the floor at `z_b`): the surface rises as `a sin(omega t) cos(k x)`. The
/// amplitude is read each step as the top layer's heights (the particles built in it, away
/// from the side walls by `re`) projected on `cos(k x)`; the period is twice the time of
/// its first zero crossing, a downward one at half a period (`error`: against the
/// dispersion relation; 1 if it never came). The first half period is the wave's own: later
/// the still pool's own motion (`still_surface`) grows into it. The amplitude at a quarter
/// period goes in the detail (energy kept: `a` times the theory's over the measured
/// frequency), with the free surface's viscous decay `exp(-2 nu k^2 t)` over half a period
/// (Lamb, art. 348; the walls' boundary layers add to it).
/// Refuses a scene that is not a still pool: a dam_break geometry whose column fills the
/// tank (`case` names the case in the error).
pub fn require_still_pool(spec: &sim::SceneSpec, case: &str) -> Result<()> {
    let Geometry::DamBreak(d) = &spec.geometry else { bail!("{case} needs a dam_break geometry whose column fills the tank (a still pool)") };
    if d.column_width < d.tank_length {
        bail!("{case}: geometry.column_width ({} m) must fill tank_length ({} m)", d.column_width, d.tank_length);
    }
    Ok(())
}

/// The water particles, and the least and greatest x, y and z (m) of their centres.
pub fn water_extent(s: &Simulation) -> (Vec<usize>, [(f64, f64); 3]) {
    let p = &s.state.particles;
    let water: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i].is_water()).collect();
    let extent = |f: fn(&DVec3) -> f64| water.iter().map(|&i| f(&p.position[i])).fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    let bounds = [extent(|r| r.x), extent(|r| r.y), extent(|r| r.z)];
    (water, bounds)
}

pub fn standing_wave(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let w: WaveParams = input.params()?;
    if w.mode == 0 || !(w.amplitude_l0 > 0.0) || !(w.periods > 0.5) {
        bail!("standing_wave: params.mode must be a positive integer, params.amplitude_l0 > 0 (l0) and params.periods > 0.5");
    }
    require_still_pool(&spec, "standing_wave")?;
    let (l0, dt, re) = (spec.numerics.l0, spec.numerics.dt, spec.numerics.l0 * spec.numerics.re_over_l0);
    let (rho, nu, g) = (spec.physics.density, spec.physics.viscosity, -spec.physics.gravity[2]);
    let sigma = spec.surface_tension.as_ref().map_or(0.0, |s| s.sigma);
    let mut s = Simulation::new(spec)?;
    let (water, [(x_lo, x_hi), (y_lo, y_hi), (z_lo, top)]) = water_extent(&s);
    // The water's faces lie half a spacing beyond the outermost particles' centres.
    let (x0, length, z_b, h) = (x_lo - 0.5 * l0, x_hi - x_lo + l0, z_lo - 0.5 * l0, top - z_lo + l0);
    let k = w.mode as f64 * PI / length;
    let tanh = (k * h).tanh();
    let omega = ((g * k + sigma * k.powi(3) / rho) * tanh).sqrt();
    let (period, gravity_only) = (2.0 * PI / omega, 2.0 * PI / (g * k * tanh).sqrt());
    let a = w.amplitude_l0 * l0;
    for &i in &water {
        let r = s.state.particles.position[i];
        let (kx, kz) = (k * (r.x - x0), k * (r.z - z_b));
        let c = a * omega / (k * h).sinh();
        s.state.particles.velocity[i] = DVec3::new(-c * kz.cosh() * kx.sin(), 0.0, c * kz.sinh() * kx.cos());
    }
    // The top layer as built, away from the side walls (the contact line), by index: the
    // step keeps the particles' order while none leaves.
    let p = &s.state.particles;
    let clear = |y: f64| (y - y_lo).min(y_hi - y) + 0.5 * l0 > re;
    let layer: Vec<usize> = water.iter().copied().filter(|&i| (p.position[i].z - top).abs() < 0.25 * l0 && clear(p.position[i].y)).collect();
    if layer.len() < 8 {
        bail!("standing_wave: {} particles in the top layer away from the side walls; make the tank deeper than 2 re + 8 l0", layer.len());
    }
    let ids: Vec<u32> = layer.iter().map(|&i| p.id[i]).collect();
    let amplitude = |s: &Simulation| -> Option<f64> {
        let p = &s.state.particles;
        let (mut num, mut den) = (0.0, 0.0);
        for (&i, &id) in layer.iter().zip(&ids) {
            if p.id.get(i) != Some(&id) {
                return None;
            }
            let c = (k * (p.position[i].x - x0)).cos();
            num += (p.position[i].z - top) * c;
            den += c * c;
        }
        Some(num / den)
    };
    let steps = (w.periods * period / dt).ceil() as usize;
    let (trace, stopped) = trace_top_layer(&mut s, steps, amplitude);
    // Zero crossings, linearly interpolated: down at half a period, up at a full one.
    let crossings: Vec<(f64, bool)> = trace
        .windows(2)
        .filter(|w| w[0].0 > 0.0 && (w[0].1 > 0.0) != (w[1].1 > 0.0))
        .map(|w| (w[0].0 + (w[1].0 - w[0].0) * w[0].1 / (w[0].1 - w[1].1), w[1].1 > 0.0))
        .collect();
    let measured = crossings.iter().find(|c| !c.1).map(|c| 2.0 * c.0);
    let error = match (&stopped, measured) {
        (None, Some(t)) => (t / period - 1.0).abs(),
        _ => 1.0,
    };
    let first_max = trace.iter().filter(|(t, _)| measured.is_none_or(|m| *t <= 0.5 * m)).map(|x| x.1).fold(0.0, f64::max);
    let n = s.state.particles.len();
    // The linear wave from the same start, damped at the free surface's viscous rate.
    let samples = 400;
    let theory: Vec<(f64, f64)> = (0..=samples)
        .map(|m| {
            let t = w.periods * period * m as f64 / samples as f64;
            (t * 1e3, w.amplitude_l0 * (omega * t).sin() * (-2.0 * nu * k * k * t).exp())
        })
        .collect();
    let every = (trace.len() / samples).max(1);
    let points: Vec<(f64, f64)> = trace.iter().step_by(every).map(|(t, eta)| (t * 1e3, eta / l0)).collect();
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "relative error of the period against the dispersion relation (g k + sigma k^3 / rho) tanh(k h)", error),
            Figure::value("period_ms", "ms", "the measured period (twice the first zero crossing)", measured.unwrap_or(f64::NAN) * 1e3),
        ],
        detail: format!(
            "mode {} (wavelength {:.1} l0, k h = {:.2}); period {} against {:.2} ms ({:.2} ms from gravity alone); amplitude {:.3} l0 at a quarter period ({:.3} with the energy kept), the viscous decay over half a period {:.3}; {} top-layer particles; {n} particles, dt = {dt:.2e} s{}",
            w.mode,
            2.0 * length / (w.mode as f64 * l0),
            k * h,
            measured.map_or("never came".into(), |t| format!("{:.2} ms", t * 1e3)),
            period * 1e3,
            gravity_only * 1e3,
            first_max / l0,
            w.amplitude_l0 * measured.map_or(f64::NAN, |m| m / period),
            (-nu * k * k * period).exp(),
            layer.len(),
            stopped.map(|e| format!("; stopped: {e}")).unwrap_or_default()
        ),
        timed: true,
        curve: Some(Curve {
            x_label: "t (ms)".into(),
            y_label: "amplitude of cos(k x) on the top layer (l0)".into(),
            points,
            references: vec![(format!("linear theory, mode {}", w.mode), theory)],
        }),
    }))
}

/// Runs `steps` steps of `s`, reading the top layer with `read` after each: the trace of
/// `(t, value)` from `(0, 0)`, and why it stopped early (a step's error, or `read` finding
/// a particle of the layer gone from its place in the arrays).
pub(super) fn trace_top_layer(s: &mut Simulation, steps: usize, read: impl Fn(&Simulation) -> Option<f64>) -> (Vec<(f64, f64)>, Option<String>) {
    let mut trace = vec![(0.0, 0.0)];
    for _ in 0..steps {
        if let Err(e) = s.step() {
            return (trace, Some(e.to_string()));
        }
        match read(s) {
            Some(v) => trace.push((s.state.clock.time, v)),
            None => return (trace, Some("a particle of the top layer left the arrays".into())),
        }
    }
    (trace, None)
}
