//! Water at rest under a free surface: a pool that should stay still. Nothing drives a
//! flow, so every motion is the method's own: the water's largest speed and its RMS speed
//! at the end (what a wave that grows from the method's noise has gathered), how far the top
//! layer of particles drifts from where it was built, and how close it comes to the layer
//! below it (a lattice's layers lie `l0` apart; an MPS free surface whose neighbourhood the
//! surface cuts can pack its top layer down, [`sim::numerics::ppe::DensityTerm`]).

use anyhow::{bail, Result};
use sim::{Geometry, Simulation};

use super::{Figure, Input, Outcome};

/// The top layers are read over the pool's middle: farther than this (in units of `re`)
/// from the tank's side walls, where the contact line bends the surface.
const WALL_CLEARANCE_RE: f64 = 1.0;

/// A still pool (a `dam_break` geometry whose column fills the tank) stepped for
/// `end_time`: the largest water speed and the RMS water speed at the end (m/s, against
/// 0), the largest drift of the top
/// layer's mean height from its height as built and the least gap between the mean
/// heights of the top two layers (both in units of `l0`, against 0 and 1), the layers
/// being the particles built in them over the pool's middle.
pub fn still_surface(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let duration = input.end_time()?;
    let Geometry::DamBreak(d) = &spec.geometry else { bail!("still_surface needs a dam_break geometry whose column fills the tank (the still pool)") };
    if d.column_width < d.tank_length {
        bail!("still_surface: geometry.column_width ({} m) must fill tank_length ({} m): the pool is still only if nothing breaks", d.column_width, d.tank_length);
    }
    let (l0, dt, re) = (spec.numerics.l0, spec.numerics.dt, spec.numerics.l0 * spec.numerics.re_over_l0);
    let (length, depth) = (d.tank_length, d.tank_depth);
    let mut s = Simulation::new(spec)?;
    // The particles of the top two layers as built, over the pool's middle, by id.
    let p = &s.state.particles;
    let top = p.position.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).map(|(r, _)| r.z).fold(f64::MIN, f64::max);
    let middle = |x: f64, y: f64| {
        let clear = WALL_CLEARANCE_RE * re;
        x.min(length - x) > clear && y.min(depth - y) > clear
    };
    // Sorted, for the binary search of `mean_z`.
    let layer = |m: f64| -> Vec<u32> {
        let mut ids: Vec<u32> = (0..p.len()).filter(|&i| p.kind[i].is_water() && middle(p.position[i].x, p.position[i].y) && (p.position[i].z - (top - m * l0)).abs() < 0.25 * l0).map(|i| p.id[i]).collect();
        ids.sort_unstable();
        ids
    };
    let (first, second) = (layer(0.0), layer(1.0));
    if first.len() < 4 || second.len() < 4 {
        bail!("still_surface: the pool's middle holds {} and {} particles in its top two layers; make the tank wider than 2 re + 4 l0", first.len(), second.len());
    }
    let mean_z = |p: &sim::Particles, ids: &[u32]| {
        let (mut sum, mut n) = (0.0, 0usize);
        for (r, id) in p.position.iter().zip(&p.id) {
            if ids.binary_search(id).is_ok() {
                sum += r.z;
                n += 1;
            }
        }
        sum / n.max(1) as f64
    };
    let z0 = mean_z(&s.state.particles, &first);
    let (mut umax, mut drift, mut gap) = (0.0f64, 0.0f64, f64::INFINITY);
    let (mut t_umax, mut t_gap) = (0.0, 0.0);
    let steps = (duration / dt).ceil() as usize;
    for _ in 0..steps {
        s.step()?;
        let p = &s.state.particles;
        let t = s.state.clock.time;
        let u = p.velocity.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).map(|(u, _)| u.length()).fold(0.0, f64::max);
        if u > umax {
            (umax, t_umax) = (u, t);
        }
        let (a, b) = (mean_z(p, &first), mean_z(p, &second));
        drift = drift.max((a - z0).abs() / l0);
        if (a - b) / l0 < gap {
            (gap, t_gap) = ((a - b) / l0, t);
        }
    }
    let n = s.state.particles.len();
    let p = &s.state.particles;
    let (sum, water) = p.velocity.iter().zip(&p.kind).filter(|(_, k)| k.is_water()).fold((0.0, 0usize), |(s, n), (u, _)| (s + u.length_squared(), n + 1));
    let rms = (sum / water.max(1) as f64).sqrt();
    Ok(Some(Outcome {
        figures: vec![
            Figure::value("max_speed", "m/s", "the water's largest speed (at rest: 0)", umax),
            Figure::value("rms_speed", "m/s", "the water's RMS speed at the end (at rest: 0)", rms),
            Figure::value("max_drift_l0", "l0", "the largest drift of the top layer's mean height from its height as built", drift),
            Figure::value("min_top_gap_l0", "l0", "the least gap between the mean heights of the top two layers (l0 as built)", gap),
        ],
        detail: format!(
            "largest speed {umax:.4} m/s at {:.1} ms, RMS {rms:.5} m/s at the end; least top gap {gap:.3} l0 at {:.1} ms; {} and {} particles in the top two layers' middle; {n} particles, dt = {dt:.2e} s",
            t_umax * 1e3,
            t_gap * 1e3,
            first.len(),
            second.len()
        ),
        timed: true,
        curve: None,
    }))
}
