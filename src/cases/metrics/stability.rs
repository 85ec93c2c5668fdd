//! The metrics of `pipeline stability`: a run is watched for the figures that tell a
//! blow-up (steps survived, largest speeds, the interior water's density drift, kinetic
//! energy, non-finite values, wall corrections, PPE iterations and residual) and judged
//! stable unless it stops or its water runs faster than the case's `speed_bound`.
//!
//! Figures: `stable` (yes/no), `steps` and `planned_steps`, `max_speed` and `max_air_speed`
//! (m/s), `density_drift` (mean `n/n0 - 1` of the interior water at the end),
//! `kinetic_energy` (J, the water's), `nan` (yes/no), `wall_penetrations`,
//! `ppe_iterations`, `residual` (the last solve's relative residual).

use anyhow::{anyhow, Result};
use glam::DVec3;
use serde::Deserialize;
use sim::{Kind, Simulation};

use super::{Figure, Input, Outcome};

/// What a watched run saw.
#[derive(Debug, Clone, Default)]
struct Watch {
    stable: bool,
    steps: u64,
    planned_steps: u64,
    max_speed: f64,
    max_air_speed: f64,
    nan: bool,
    note: String,
}

impl Watch {
    /// Largest speeds and non-finite values of the particles now.
    fn observe(&mut self, sim: &Simulation) {
        let p = &sim.state.particles;
        for i in 0..p.len() {
            let u = p.velocity[i];
            if !u.is_finite() || !p.position[i].is_finite() {
                self.nan = true;
            }
            let s = u.length();
            match p.kind[i] {
                Kind::Air => self.max_air_speed = self.max_air_speed.max(s),
                k if k.is_water() => self.max_speed = self.max_speed.max(s),
                _ => {}
            }
        }
    }

    /// The figures, with the simulation's counters and end state.
    fn outcome(mut self, sim: &Simulation) -> Outcome {
        self.steps = sim.state.clock.step;
        let (drift, ke) = density_and_energy(sim);
        let figures = vec![
            Figure::flag("stable", "ran to its end without a blow-up, below the case's speed bound", self.stable),
            Figure::value("steps", "", "steps run", self.steps as f64),
            Figure::value("planned_steps", "", "steps planned", self.planned_steps as f64),
            Figure::value("max_speed", "m/s", "largest water (and film) speed", self.max_speed),
            Figure::value("max_air_speed", "m/s", "largest air speed", self.max_air_speed),
            Figure::value("density_drift", "", "mean n/n0 - 1 of the interior water at the end", drift),
            Figure::value("kinetic_energy", "J", "kinetic energy of the water at the end", ke),
            Figure::flag("nan", "a non-finite position or velocity", self.nan),
            Figure::value("wall_penetrations", "", "wall corrections", sim.state.counters.wall_penetrations as f64),
            Figure::value("ppe_iterations", "", "CG iterations in all", sim.state.solves.iterations as f64),
            Figure::value("residual", "", "relative residual of the last solve", sim.state.solves.water.residual),
        ];
        Outcome { figures, detail: self.note, timed: true, curve: None }
    }
}

/// Mean `n/n0 - 1` over the interior water (air not counted) and the water's kinetic
/// energy (J).
fn density_and_energy(sim: &Simulation) -> (f64, f64) {
    let p = &sim.state.particles;
    let re = sim.ops.re;
    let nb = sim::numerics::grid::Neighbours::build(&p.position, re, |i| p.kind[i] == Kind::Water);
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

/// Parameters of `stability`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StabilityParams {
    /// A water speed above this (m/s) marks the run unstable even if it went on.
    speed_bound: f64,
}

/// Outputs of an adaptive run land on frames this many fixed steps long.
const ADAPTIVE_FRAME_STEPS: f64 = 10.0;

/// The scene run to `end_time` (fixed steps of `numerics.dt`, or with adaptive stepping
/// frames of ten such steps), watched.
pub fn stability(input: &Input) -> Result<Option<Outcome>> {
    let p: StabilityParams = input.params()?;
    let spec = input.scene()?;
    let duration = input.end_time()?;
    let mut w = Watch { stable: true, planned_steps: (duration / spec.numerics.dt).round() as u64, ..Default::default() };
    let mut sim = match Simulation::new(spec) {
        Ok(s) => s,
        Err(e) => return Err(anyhow!("the scene does not build: {e}")),
    };
    let adaptive = sim.spec.numerics.adaptive.is_some();
    let mut k = 0u64;
    while sim.state.clock.time < duration - 1e-12 {
        let res = if adaptive {
            let next = ((k + 1) as f64 * ADAPTIVE_FRAME_STEPS * sim.spec.numerics.dt).min(duration);
            k += 1;
            sim.advance_to(next)
        } else {
            sim.step()
        };
        w.observe(&sim);
        if let Err(e) = res {
            w.stable = false;
            w.note = e.to_string();
            break;
        }
        if w.nan {
            w.stable = false;
            w.note = "non-finite state".into();
            break;
        }
    }
    if w.stable && w.max_speed > p.speed_bound {
        w.stable = false;
        w.note = format!("water speed {:.3} m/s above the case's bound {} m/s", w.max_speed, p.speed_bound);
    }
    Ok(Some(w.outcome(&sim)))
}

/// Parameters of `near_contact`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ContactParams {
    /// Distance (in units of l0) to which the particle is moved towards its neighbour.
    gap: f64,
    /// A water speed above this (m/s) after the step is a blow-up.
    speed_bound: f64,
}

/// One step of still water with the water particle nearest the water's centre moved to
/// `gap` l0 of its nearest water neighbour; the largest pressure goes in the detail.
pub fn near_contact(input: &Input) -> Result<Option<Outcome>> {
    let p: ContactParams = input.params()?;
    let spec = input.scene()?;
    let l0 = spec.numerics.l0;
    let mut sim = Simulation::new(spec)?;
    let parts = &mut sim.state.particles;
    let water: Vec<usize> = (0..parts.len()).filter(|&i| parts.kind[i] == Kind::Water).collect();
    // The centre of the water's bounding box.
    let (lo, hi) = water.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &i| (lo.min(parts.position[i]), hi.max(parts.position[i])));
    let c = 0.5 * (lo + hi);
    let nearest = |to: DVec3, skip: Option<usize>| {
        water.iter().copied().filter(|&j| Some(j) != skip).min_by(|&a, &b| parts.position[a].distance(to).total_cmp(&parts.position[b].distance(to)))
    };
    let i = nearest(c, None).ok_or_else(|| anyhow!("near_contact needs water"))?;
    let j = nearest(parts.position[i], Some(i)).ok_or_else(|| anyhow!("near_contact needs two water particles"))?;
    let dir = (parts.position[j] - parts.position[i]).normalize();
    parts.position[j] = parts.position[i] + dir * p.gap * l0;
    let res = sim.step();
    let mut w = Watch { stable: res.is_ok(), planned_steps: 1, note: res.err().map(|e| e.to_string()).unwrap_or_default(), ..Default::default() };
    w.observe(&sim);
    if w.max_speed > p.speed_bound {
        w.stable = false;
    }
    let pmax = sim.state.particles.pressure.iter().cloned().fold(0.0, f64::max);
    w.note = format!("{}{}largest pressure {pmax:.3e} Pa", w.note, if w.note.is_empty() { "" } else { "; " });
    Ok(Some(w.outcome(&sim)))
}
