//! What each stage will need, worked out before it starts: the particles a scene builds and
//! their neighbour pairs, the mesher's grid, the renderer's pixels and paths, the steps and
//! frames of a run. A stage whose figures exceed the memory this machine has or a ceiling
//! of the config's `[limits]` is refused with those figures, before anything is allocated
//! or written.
//!
//! The figures are upper estimates from the config alone (a frame's particles are bounded
//! by the lattice that fills the scene's tank, the mesh by the tank's grid), so that `all`
//! can refuse a render it could never do before it spends an hour simulating.

use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};
use sim::Geometry;

use crate::config::{Config, SceneConfig};

/// Work and memory ceilings (`[limits]` in the config; every key optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Share of the memory the kernel reports available (`MemAvailable` in /proc/meminfo)
    /// that one stage may plan to use (dimensionless, (0, 1]). Default 0.8.
    pub memory_fraction: f64,
    /// Most time steps of one simulation run, end time / dt (dimensionless). Default 1e6
    /// (a day at 0.1 s/step).
    pub steps: f64,
    /// Most output frames of one run (dimensionless). Default 1e6: frame files are numbered
    /// with six digits.
    pub frames: f64,
    /// Most paths traced for one image: width x height x spp x 2^split_depth
    /// (dimensionless). Default 1e10, about 20 minutes an image on 2 cores.
    pub paths_per_image: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { memory_fraction: 0.8, steps: 1e6, frames: 1e6, paths_per_image: 1e10 }
    }
}

/// Bytes the simulation plans per particle (the state, the solver's per-step arrays, the
/// output buffers) and per neighbour pair (index and distance of the list, its copy while
/// it is gathered, the pressure matrix's entry). With the estimates of [`sim_size`] they
/// give about twice the peak that `pipeline bench sim` measures on the shipped scenes
/// (`bubble`: 440 MB for 136,180 particles; `dam_break`: 35 MB for 11,632).
const SIM_BYTES_PER_PARTICLE: f64 = 1024.0;
const SIM_BYTES_PER_PAIR: f64 = 32.0;
/// The renderer's bytes per pixel (the tile order, the per-pixel sums, the linear image,
/// the 8-bit image and its encoder's rows) and per triangle (the mesh, Embree's copy and
/// its bounding-volume hierarchy).
const RENDER_BYTES_PER_PIXEL: f64 = 64.0;
const RENDER_BYTES_PER_TRIANGLE: f64 = 160.0;
/// Neighbour lists index their entries with 32-bit integers.
const MAX_PAIRS: f64 = u32::MAX as f64;

/// Bytes in human units.
pub fn bytes(b: f64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b:.0} B")
    } else if v < 1e4 {
        format!("{v:.1} {}", UNITS[u])
    } else {
        format!("{v:.2e} {}", UNITS[u])
    }
}

/// A count in plain or scientific notation.
pub fn count(n: f64) -> String {
    if n < 1e7 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

/// The memory available to this process (bytes): `MemAvailable` of /proc/meminfo, `None`
/// where it cannot be read.
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// The memory a stage may plan to use under `limits` (bytes), with how it was found.
pub fn memory_budget(limits: &Limits) -> Option<(f64, String)> {
    let avail = available_memory()?;
    let budget = avail * limits.memory_fraction;
    Some((budget, format!("this machine has {} available (MemAvailable in /proc/meminfo), of which limits.memory_fraction = {} allows {}", bytes(avail), limits.memory_fraction, bytes(budget))))
}

/// Refuses `what` when `need` bytes exceed the memory budget.
pub fn check_memory(limits: &Limits, what: &str, need: f64, fix: &str) -> Result<()> {
    if let Some((budget, has)) = memory_budget(limits) {
        if need > budget {
            bail!("{what} would need about {} of memory; {has}: {fix}", bytes(need));
        }
    }
    Ok(())
}

/// The simulation's size, estimated from the scene's geometry before any particle exists.
#[derive(Debug, Clone, Copy)]
pub struct SimSize {
    /// Particles of every kind, wall and dummy layers included (an upper estimate).
    pub particles: f64,
    /// Neighbour pairs within `re` (an upper estimate: every particle's full lattice
    /// neighbourhood).
    pub pairs: f64,
    /// Bytes the solver needs for them.
    pub bytes: f64,
}

/// Lattice cells along a length (m) at spacing `l0` (m), as `sim::scenes` counts them.
fn cells(len: f64, l0: f64) -> f64 {
    (len / l0).round().max(1.0)
}

/// The size of `scene`'s simulation.
pub fn sim_size(scene: &SceneConfig) -> SimSize {
    let n = &scene.numerics;
    let (l0, re) = (n.l0, n.re());
    // The walls' layers, as sim::scenes::wall_layers counts them.
    let layers = (re / l0 - 1.0).ceil().max(1.0);
    // A tank's walls and dummy layers, and the fluid in the lower `filled` cells of its
    // inside.
    let tank = |inside: [f64; 3], filled: f64| {
        let walls = (inside[0] + 2.0 * layers) * (inside[1] + 2.0 * layers) * (inside[2] + layers) - inside[0] * inside[1] * inside[2];
        walls + inside[0] * inside[1] * filled.min(inside[2])
    };
    let particles = match &scene.geometry {
        Geometry::DamBreak(d) => {
            let inside = [cells(d.tank_length, l0), cells(d.tank_depth, l0), cells(d.tank_height, l0)];
            tank(inside, 0.0) + cells(d.column_width, l0).min(inside[0]) * inside[1] * cells(d.column_height, l0).min(inside[2])
        }
        // Water, air and film below the dome's top.
        Geometry::Bubble(b) => {
            let w = cells(b.tank_width, l0);
            tank([w, w, cells(b.tank_height, l0)], ((b.water_depth + b.radius + b.film_thickness) / l0).ceil())
        }
        Geometry::Drop(d) => 4.0 / 3.0 * std::f64::consts::PI * ((d.radius / l0).ceil() + 1.0).powi(3),
        Geometry::FlatFilm(f) => {
            let side = 2.0 * (cells(f.width, l0) / 2.0).floor().max(1.0);
            side * side * f.layers.max(1) as f64
        }
    };
    let per = 4.0 / 3.0 * std::f64::consts::PI * n.re_over_l0.powi(3);
    let pairs = particles * per;
    SimSize { particles, pairs, bytes: particles * SIM_BYTES_PER_PARTICLE + pairs * SIM_BYTES_PER_PAIR }
}

/// Checks a simulation of `scene` to `until` (s) against the machine and the limits.
pub fn check_sim(cfg: &Config, name: &str, scene: &SceneConfig, until: f64) -> Result<()> {
    let lim = &cfg.limits;
    let n = &scene.numerics;
    let frames = until * scene.frame_rate + 1.0;
    if frames > lim.frames {
        bail!(
            "scene `{name}` would write {} frames ({until} s at frame_rate = {} 1/s), over limits.frames = {}: \
             lower end_time or frame_rate, or raise limits.frames",
            count(frames),
            scene.frame_rate,
            count(lim.frames)
        );
    }
    let steps = until / n.dt;
    if steps > lim.steps {
        bail!(
            "scene `{name}` would take {} time steps ({until} s at numerics.dt = {} s), over limits.steps = {}: \
             raise numerics.dt, lower end_time (or --until), or raise limits.steps",
            count(steps),
            n.dt,
            count(lim.steps)
        );
    }
    let s = sim_size(scene);
    let what = format!(
        "the simulation of scene `{name}` ({} particles at numerics.l0 = {} m, {} neighbour pairs within re = {} l0)",
        count(s.particles),
        n.l0,
        count(s.pairs),
        n.re_over_l0
    );
    let fix = "raise numerics.l0, lower numerics.re_over_l0 or shrink the geometry";
    check_memory(lim, &what, s.bytes, fix)?;
    if s.pairs > MAX_PAIRS || s.particles > MAX_PAIRS {
        bail!("{what} is beyond the solver's 32-bit indices ({} entries at most): {fix}", count(MAX_PAIRS));
    }
    Ok(())
}

/// The mesher's grid for a frame of `scene`: particles spread over the whole tank.
pub fn check_mesh(cfg: &Config, name: &str, scene: &SceneConfig) -> Result<()> {
    let s = sim_size(scene);
    let (lo, hi) = scene.geometry.tank();
    let e = mesher::reconstruct::estimate(s.particles, lo.to_array(), hi.to_array(), scene.numerics.l0, &cfg.mesh);
    let what = format!(
        "meshing a frame of scene `{name}` ({} grid cells at mesh.grid_spacing = {} l0, kernel radius {} l0, up to {} particles)",
        count(e.cells),
        cfg.mesh.grid_spacing,
        cfg.mesh.kernel_radius,
        count(s.particles)
    );
    check_mesh_estimate(&cfg.limits, &what, &e)
}

/// Refuses a mesh whose estimate `e` exceeds the mesher's indices or the memory budget.
pub fn check_mesh_estimate(limits: &Limits, what: &str, e: &mesher::reconstruct::Estimate) -> Result<()> {
    let fix = "raise mesh.grid_spacing or lower mesh.kernel_radius";
    check_memory(limits, what, e.bytes, fix)?;
    if !e.fits_indices {
        bail!("{what} is beyond the mesher's 32-bit grid indices: {fix}");
    }
    Ok(())
}

/// The paths and memory of one image with `triangles` in the mesh.
pub fn check_render(cfg: &Config, triangles: f64) -> Result<()> {
    let r = &cfg.render;
    let pixels = r.width as f64 * r.height as f64;
    let what = format!("rendering an image of {} x {} px ({} triangles)", r.width, r.height, count(triangles));
    check_memory(&cfg.limits, &what, pixels * RENDER_BYTES_PER_PIXEL + triangles * RENDER_BYTES_PER_TRIANGLE, "lower render.width and render.height")?;
    let paths = pixels * r.spp as f64 * 2f64.powi(r.split_depth.min(64) as i32);
    if paths > cfg.limits.paths_per_image {
        bail!(
            "an image of {} x {} px at {} samples per pixel (render.spp) with render.split_depth = {} traces {} paths, \
             over limits.paths_per_image = {}: lower render.spp, the image size or render.split_depth, or raise the limit",
            r.width,
            r.height,
            r.spp,
            r.split_depth,
            count(paths),
            count(cfg.limits.paths_per_image)
        );
    }
    if pixels > u32::MAX as f64 {
        bail!("an image of {} x {} px has more pixels than the renderer indexes ({}): lower render.width or render.height", r.width, r.height, count(u32::MAX as f64));
    }
    Ok(())
}

/// The triangles of a mesh of `scene`'s tank (an upper estimate for a check before the
/// meshes exist): two per grid cell on the tank's walls' area.
pub fn tank_triangles(cfg: &Config, scene: &SceneConfig) -> f64 {
    let (lo, hi) = scene.geometry.tank();
    let d = (hi - lo) / (cfg.mesh.grid_spacing * scene.numerics.l0);
    4.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn shipped() -> Config {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).unwrap();
        Config::parse(&text, Path::new("pipeline.toml")).unwrap()
    }

    #[test]
    fn particle_estimates_bound_the_shipped_scenes() {
        let cfg = shipped();
        // Counts from the README: the estimate is an upper bound, within a quarter.
        for (name, actual) in [("dam_break", 1_600.0 + 10_032.0), ("bubble", 136_180.0), ("bubble_coarse", 25_665.0)] {
            let s = sim_size(&cfg.scenes[name]);
            assert!(s.particles >= actual && s.particles < 1.25 * actual, "{name}: {} against {actual}", s.particles);
        }
    }

    #[test]
    fn human_units() {
        assert_eq!(bytes(512.0), "512 B");
        assert_eq!(bytes(3.0 * 1024.0 * 1024.0 * 1024.0), "3.0 GiB");
        assert_eq!(count(1234.0), "1234");
        assert_eq!(count(1.5e12), "1.50e12");
    }
}
