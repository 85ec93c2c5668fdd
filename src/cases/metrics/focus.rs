//! A ring of small gravity-capillary waves converging on the axis of a still pool: the
//! linear part of a cavity's collapse (waves run in from the rim and focus on the axis),
//! with an exact answer to hold the free surface against. The pool is set moving at rest
//! level by an impulse on a ring, the surface's upward speed `w0(r) = (W b^2 / 2) lap G`,
//! `G = exp(-((r - r0) / b)^2)` (down at `W` on the ring, up beside it, no net volume); the linear initial-value problem of Cauchy and Poisson (Lamb 1932, Hydrodynamics,
//! art. 238-242, 255 in its axisymmetric form with tension, art. 267) then gives the surface
//! by Hankel transforms,
//!
//! `eta(r, t) = int_0^inf W^(k) sin(omega t) / omega  J0(k r) k dk`,
//! `W^(k) = int_0^inf w0(r) J0(k r) r dr`, `omega^2 = (g k + sigma k^3 / rho) tanh(k h)`,
//!
//! and the flow that starts it, `u_z = int W^ sinh(k s) / sinh(k h) J0(k r) k dk`,
//! `u_r = -int W^ cosh(k s) / sinh(k h) J1(k r) k dk` (`s` the height above the floor).
//! The tank's free-slip walls (mirrored) are images: the flow and the surface are those of
//! the ring and its reflections across the walls, summed, so the answer is the tank's own.
//! Each wave's viscous decay `exp(-2 nu k^2 t)` (Lamb, art. 348) is in the answer.
//!
//! The case reads the surface on the axis, the mean height of the top layer's particles
//! within `l0` of it less the whole layer's mean height, against the answer's mean over the
//! same particles: the focus's height and time, and the RMS difference over the run
//! relative to the focus's height.

use std::f64::consts::PI;

use anyhow::{bail, Result};
use glam::DVec3;
use rayon::prelude::*;
use serde::Deserialize;
use sim::Simulation;

use super::{Curve, Figure, Input, Outcome};

/// Parameters of `ring_focus`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FocusParams {
    /// The ring's radius `r0` (m) about the tank's vertical centre line.
    ring_radius: f64,
    /// The ring's half width `b` (m).
    ring_width: f64,
    /// The surface's downward speed `W` on the ring's centre line (m/s) at t = 0.
    surface_speed: f64,
}

/// Image rings across the walls, each way (5 x 5 rings): a third ring of images each way
/// moves neither the answer's focus nor the run's at 1 mm in its third digit.
const IMAGES: i32 = 2;
/// Points of the k and r quadratures.
const NK: usize = 800;
const NR: usize = 600;

/// The ring's transform `W^(k)` at the quadrature's wavenumbers: `w0 = (W b^2 / 2) lap G`
/// for the Gaussian ring `G = exp(-((r - r0) / b)^2)`, so `W^ = -(W b^2 k^2 / 2) G^(k)`
/// (`G^` by trapezoids over `r0 +- 6 b`). Being a Laplacian, the impulse moves no net
/// volume (`W^(0) = 0`), as a closed tank's water cannot: the surface goes down at `W` on
/// the ring's centre line and up on either side of it.
fn ring_transform(ks: &[f64], r0: f64, b: f64, speed: f64) -> Vec<f64> {
    let (lo, hi) = ((r0 - 6.0 * b).max(0.0), r0 + 6.0 * b);
    let dr = (hi - lo) / NR as f64;
    ks.iter()
        .map(|&k| {
            let g: f64 = (0..=NR)
                .map(|m| {
                    let r = lo + m as f64 * dr;
                    let wt = if m == 0 || m == NR { 0.5 } else { 1.0 };
                    wt * (-((r - r0) / b).powi(2)).exp() * libm::j0(k * r) * r * dr
                })
                .sum();
            -0.5 * speed * b * b * k * k * g
        })
        .collect()
}

/// The horizontal distances from `(x, y)` to the ring's centre and its images across the
/// walls of a tank `lx` by `ly` centred on `(xc, yc)`.
fn image_offsets(x: f64, y: f64, xc: f64, yc: f64, lx: f64, ly: f64) -> impl Iterator<Item = (f64, f64)> {
    (-IMAGES..=IMAGES).flat_map(move |m| (-IMAGES..=IMAGES).map(move |n| (x - (xc + m as f64 * lx), y - (yc + n as f64 * ly))))
}

/// The linear answer: the quadrature's wavenumbers, spacing and the ring's transform.
struct Answer {
    ks: Vec<f64>,
    dk: f64,
    hat: Vec<f64>,
    omega: Vec<f64>,
    nu: f64,
    h: f64,
}

impl Answer {
    /// The surface's height (m) at horizontal distance `r` from one ring at time `t` (s).
    fn eta(&self, r: f64, t: f64) -> f64 {
        self.ks.iter().zip(&self.hat).zip(&self.omega).map(|((&k, &w), &om)| w * (om * t).sin() / om * (-2.0 * self.nu * k * k * t).exp() * libm::j0(k * r) * k * self.dk).sum()
    }

    /// The flow `(u_r, u_z)` (m/s) at horizontal distance `r` from one ring and height `s`
    /// above the floor at t = 0.
    fn flow(&self, r: f64, s: f64) -> (f64, f64) {
        let h = self.h;
        let (mut ur, mut uz) = (0.0, 0.0);
        for (&k, &w) in self.ks.iter().zip(&self.hat) {
            // sinh(k s) / sinh(k h) and cosh(k s) / sinh(k h) without overflow.
            let den = 1.0 - (-2.0 * k * h).exp();
            let (a, c) = ((k * (s - h)).exp(), (-k * (s + h)).exp());
            uz += w * (a - c) / den * libm::j0(k * r) * k * self.dk;
            ur -= w * (a + c) / den * libm::j1(k * r) * k * self.dk;
        }
        (ur, uz)
    }
}

/// The case: the flow of the ring and its images set on the water at rest, then the
/// surface on the axis read every step against the answer.
pub fn ring_focus(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let f: FocusParams = input.params()?;
    let end = input.end_time()?;
    if !(f.ring_radius > 0.0 && f.ring_width > 0.0 && f.surface_speed > 0.0) {
        bail!("ring_focus: params.ring_radius (m), params.ring_width (m) and params.surface_speed (m/s) must be positive");
    }
    super::waves::require_still_pool(&spec, "ring_focus")?;
    let (l0, dt) = (spec.numerics.l0, spec.numerics.dt);
    let (rho, nu, g) = (spec.physics.density, spec.physics.viscosity, -spec.physics.gravity[2]);
    let sigma = spec.surface_tension.as_ref().map_or(0.0, |s| s.sigma);
    let mut s = Simulation::new(spec)?;
    let p = &s.state.particles;
    let (water, [(x_lo, x_hi), (y_lo, y_hi), (z_lo, top)]) = super::waves::water_extent(&s);
    // The water's faces lie half a spacing beyond the outermost particles' centres.
    let (lx, ly, z_b, h) = (x_hi - x_lo + l0, y_hi - y_lo + l0, z_lo - 0.5 * l0, top - z_lo + l0);
    let (xc, yc) = (0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi));
    if f.ring_radius + 3.0 * f.ring_width > 0.5 * lx.min(ly) {
        bail!("ring_focus: the ring (radius {} m, half width {} m) must lie within the tank's half width {} m", f.ring_radius, f.ring_width, 0.5 * lx.min(ly));
    }
    let k_max = 12.0 / f.ring_width;
    let dk = k_max / NK as f64;
    let ks: Vec<f64> = (0..NK).map(|j| (j as f64 + 0.5) * dk).collect();
    let omega = ks.iter().map(|&k| ((g * k + sigma * k.powi(3) / rho) * (k * h).tanh()).sqrt()).collect();
    let answer = Answer { hat: ring_transform(&ks, f.ring_radius, f.ring_width, f.surface_speed), ks, dk, omega, nu, h };
    // The flow on a table of distances (l0/8 apart) at each height the particles hold.
    let reach = (((IMAGES as f64 + 0.5) * lx).powi(2) + ((IMAGES as f64 + 0.5) * ly).powi(2)).sqrt();
    let dr = 0.125 * l0;
    let rows = (reach / dr).ceil() as usize + 2;
    let mut levels: Vec<f64> = water.iter().map(|&i| p.position[i].z).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup_by(|a, b| (*a - *b).abs() < 1e-3 * l0);
    let table: Vec<Vec<(f64, f64)>> = levels.par_iter().map(|&z| (0..rows).map(|m| answer.flow(m as f64 * dr, z - z_b)).collect()).collect();
    let lookup = |z: f64, r: f64| -> (f64, f64) {
        let row = &table[levels.partition_point(|&v| v < z - 1e-3 * l0).min(levels.len() - 1)];
        let x = (r / dr).min((rows - 2) as f64);
        let m = x as usize;
        let t = x - m as f64;
        (row[m].0 * (1.0 - t) + row[m + 1].0 * t, row[m].1 * (1.0 - t) + row[m + 1].1 * t)
    };
    for &i in &water {
        let r = s.state.particles.position[i];
        let mut u = DVec3::ZERO;
        for (dx, dy) in image_offsets(r.x, r.y, xc, yc, lx, ly) {
            let rr = dx.hypot(dy);
            let (ur, uz) = lookup(r.z, rr);
            if rr > 1e-12 {
                u.x += ur * dx / rr;
                u.y += ur * dy / rr;
            }
            u.z += uz;
        }
        s.state.particles.velocity[i] = u;
    }
    // The top layer as built, by index (the step keeps the particles' order while none
    // leaves), and those of it within l0 of the axis. The surface on the axis is read from
    // the layer's own mean height, which the impulse leaves where it is: a pool that
    // settles as a whole (`still_surface`) does not read as a wave.
    let p = &s.state.particles;
    let layer: Vec<usize> = water.iter().copied().filter(|&i| (p.position[i].z - top).abs() < 0.25 * l0).collect();
    let on_axis = |i: usize| (p.position[i].x - xc).hypot(p.position[i].y - yc) < l0 + 1e-9;
    let axis: Vec<bool> = layer.iter().map(|&i| on_axis(i)).collect();
    let n_axis = axis.iter().filter(|&&a| a).count();
    if n_axis == 0 {
        bail!("ring_focus: no top-layer particle within l0 of the tank's centre line");
    }
    let ids: Vec<u32> = layer.iter().map(|&i| p.id[i]).collect();
    // The answer over the same disc: the mean of eta at the particles' distances as built.
    let spots: Vec<(f64, f64)> = layer.iter().zip(&axis).filter(|(_, &a)| a).map(|(&i, _)| (p.position[i].x, p.position[i].y)).collect();
    let theory_at = |t: f64| -> f64 { spots.iter().map(|&(x, y)| image_offsets(x, y, xc, yc, lx, ly).map(|(dx, dy)| answer.eta(dx.hypot(dy), t)).sum::<f64>()).sum::<f64>() / spots.len() as f64 };
    let height = |s: &Simulation| -> Option<f64> {
        let p = &s.state.particles;
        let (mut on, mut all) = (0.0, 0.0);
        for ((&i, &id), &a) in layer.iter().zip(&ids).zip(&axis) {
            if p.id.get(i) != Some(&id) {
                return None;
            }
            all += p.position[i].z;
            if a {
                on += p.position[i].z;
            }
        }
        Some(on / n_axis as f64 - all / layer.len() as f64)
    };
    let steps = (end / dt).ceil() as usize;
    let (trace, stopped) = super::waves::trace_top_layer(&mut s, steps, height);
    let theory: Vec<(f64, f64)> = trace.par_iter().map(|&(t, _)| (t, theory_at(t))).collect();
    // The focus: the answer's largest excursion on the axis, and the run's of the same sign.
    let (t_th, h_th) = theory.iter().copied().fold((0.0f64, 0.0f64), |a, b| if b.1.abs() > a.1.abs() { b } else { a });
    let (t_sim, h_sim) = trace.iter().copied().fold((0.0f64, 0.0f64), |a, b| if b.1 * h_th.signum() > a.1 * h_th.signum() { b } else { a });
    let rms = (trace.iter().zip(&theory).map(|(a, b)| (a.1 - b.1).powi(2)).sum::<f64>() / trace.len() as f64).sqrt();
    let error = if stopped.is_some() { 1.0 } else { rms / h_th.abs() };
    let n = s.state.particles.len();
    let every = (trace.len() / 400).max(1);
    let mm = |c: &[(f64, f64)]| c.iter().step_by(every).map(|(t, e)| (t * 1e3, e * 1e3)).collect::<Vec<_>>();
    let (lambda, c_front) = (2.0 * PI * f.ring_width, f.ring_radius / t_th.max(1e-12));
    Ok(Some(Outcome {
        figures: vec![
            Figure::error("error", "RMS difference of the surface on the axis from the linear answer over the run, over the answer's focus height", error),
            Figure::error("peak_error", "relative difference of the focus's height from the answer's", (h_sim / h_th - 1.0).abs()),
            Figure::value("peak_ratio", "", "the focus's height over the answer's", h_sim / h_th),
            Figure::value("peak_time_diff_ms", "ms", "the focus's time less the answer's", (t_sim - t_th) * 1e3),
        ],
        detail: format!(
            "ring r0 = {:.1} l0, b = {:.1} l0 (2 pi b = {:.1} l0), W = {} m/s, h = {:.1} l0; focus {:.3} mm at {:.2} ms against {:.3} mm at {:.2} ms (the answer's front {:.3} m/s); RMS {:.3} mm; {} axis particles; {n} particles, dt = {dt:.2e} s{}",
            f.ring_radius / l0,
            f.ring_width / l0,
            lambda / l0,
            f.surface_speed,
            h / l0,
            h_sim * 1e3,
            t_sim * 1e3,
            h_th * 1e3,
            t_th * 1e3,
            c_front,
            rms * 1e3,
            n_axis,
            stopped.map(|e| format!("; stopped: {e}")).unwrap_or_default()
        ),
        timed: true,
        curve: Some(Curve { x_label: "t (ms)".into(), y_label: "surface on the axis (mm)".into(), points: mm(&trace), references: vec![("linear answer".into(), mm(&theory))] }),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ring's initial surface speed `w0(r)` (m/s), `(W b^2 / 2) lap G`.
    fn ring_speed(r: f64, r0: f64, b: f64, speed: f64) -> f64 {
        let x = (r - r0) / b;
        let g = (-x * x).exp();
        // lap G = G'' + G' / r, G' = -2 x / b G, G'' = (4 x^2 - 2) / b^2 G.
        0.5 * speed * b * b * ((4.0 * x * x - 2.0) / (b * b) - 2.0 * x / (b * r.max(1e-12))) * g
    }

    /// The Hankel pair closes: the transform of the ring read back at t -> 0 through
    /// `d eta / dt = int W^ J0(k r) k dk` gives the ring's speed, and the flow's vertical
    /// part at the surface is that speed too.
    #[test]
    fn the_transforms_give_back_the_ring() {
        let (r0, b, w, h) = (6e-3, 1.5e-3, 0.02, 10e-3);
        let k_max = 12.0 / b;
        let dk = k_max / NK as f64;
        let ks: Vec<f64> = (0..NK).map(|j| (j as f64 + 0.5) * dk).collect();
        let omega = ks.iter().map(|&k| ((9.81 * k + 0.0727 * k.powi(3) / 1000.0) * (k * h).tanh()).sqrt()).collect();
        let a = Answer { hat: ring_transform(&ks, r0, b, w), ks, dk, omega, nu: 0.0, h };
        for r in [1e-4, 3e-3, 5e-3, 6e-3, 7.5e-3, 10e-3] {
            let want = ring_speed(r, r0, b, w);
            let tiny = 1e-7;
            assert!((a.eta(r, tiny) / tiny - want).abs() < 1e-3 * w, "d eta/dt at r = {r}: {} against {want}", a.eta(r, tiny) / tiny);
            assert!((a.flow(r, h).1 - want).abs() < 1e-3 * w, "u_z at the surface, r = {r}: {} against {want}", a.flow(r, h).1);
        }
        // The flow is irrotational and divergence-free: du_r/dr + u_r / r + du_z/dz = 0.
        let (r, s, e) = (4e-3, 7e-3, 1e-5);
        let div = (a.flow(r + e, s).0 - a.flow(r - e, s).0) / (2.0 * e) + a.flow(r, s).0 / r + (a.flow(r, s + e).1 - a.flow(r, s - e).1) / (2.0 * e);
        assert!(div.abs() < 1e-3 * w / b, "divergence {div}");
    }
}
