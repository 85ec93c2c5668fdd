//! The config's checks beyond serde's: every number finite (before anything reads the
//! file), then ranges and consistency, each error naming its key, its line and its unit.

use std::path::Path;

use anyhow::{bail, Result};

use sim::{FilmSpec, Geometry};

use super::Config;

impl Config {
    /// Range and consistency checks, each naming its key.
    pub fn validate(&self) -> Result<()> {
        let file = self.path.display();
        let mut errors = Vec::new();
        let mut need = |ok: bool, key: String, what: &str| {
            if !ok {
                let at = self.line_of(&key).map_or(" (default value)".to_string(), |l| format!(" (line {l})"));
                errors.push(format!("{key}{at}: {what}"));
            }
        };
        need(self.scenes.contains_key(&self.default_scene), "default_scene".into(), "must name a scene of [scenes]");
        let m = &self.mesh;
        need(m.grid_spacing > 0.0, "mesh.grid_spacing".into(), "must be > 0 (units of l0)");
        need(m.kernel_radius > m.grid_spacing, "mesh.kernel_radius".into(), "must exceed mesh.grid_spacing (units of l0)");
        need(m.iso > 0.0 && m.iso < 1.0, "mesh.iso".into(), "must lie in (0, 1)");
        let r = &self.render;
        need(r.width >= 1 && r.height >= 1, "render.width/height".into(), "must be >= 1 px");
        let side = render::denoise::MAX_SIDE;
        if r.denoise {
            need(r.width <= side, "render.width".into(), &format!("must be at most {side} px with render.denoise = true (Open Image Denoise takes no wider image); set render.denoise = false to render it without the denoiser"));
            need(r.height <= side, "render.height".into(), &format!("must be at most {side} px with render.denoise = true (Open Image Denoise takes no taller image); set render.denoise = false to render it without the denoiser"));
        }
        need(r.spp >= 1, "render.spp".into(), "must be >= 1");
        need(r.max_depth >= 1, "render.max_depth".into(), "must be >= 1");
        need(r.ior >= 1.0, "render.ior".into(), "must be >= 1");
        need(r.absorption.iter().all(|&a| a >= 0.0), "render.absorption".into(), "must be >= 0 (1/m)");
        need(r.exposure > 0.0, "render.exposure".into(), "must be > 0");
        let fps = self.movie.fps;
        need(fps.is_finite() && fps > 0.0 && fps <= 1000.0, "movie.fps".into(), "must be a playback rate in (0, 1000] frames per second of film (e.g. 30)");
        for (name, s) in &self.scenes {
            let k = |key: &str| format!("scenes.{name}.{key}");
            let n = &s.numerics;
            need(s.end_time >= 0.0, k("end_time"), "must be >= 0 (s)");
            need(s.frame_rate > 0.0, k("frame_rate"), "must be > 0 (1/s)");
            need(n.l0 > 0.0, k("numerics.l0"), "must be > 0 (m)");
            need(n.re_over_l0 > 1.0, k("numerics.re_over_l0"), "must be > 1 (re > l0)");
            need(n.dt > 0.0, k("numerics.dt"), "must be > 0 (s)");
            need(s.frame_rate * n.dt <= 1.0, k("frame_rate"), "must not exceed 1/numerics.dt: at most one frame per step");
            need(n.beta > 0.0 && n.beta < 1.0, k("numerics.beta"), "must lie in (0, 1)");
            need(n.collision_distance >= 0.0 && n.collision_distance < 1.0, k("numerics.collision_distance"), "must lie in [0, 1) (units of l0)");
            need(n.wall_collision_distance >= 0.0 && n.wall_collision_distance < 1.0, k("numerics.wall_collision_distance"), "must lie in [0, 1) (units of l0)");
            need((0.0..=1.0).contains(&n.restitution), k("numerics.restitution"), "must lie in [0, 1]");
            need(n.max_speed > 0.0, k("numerics.max_speed"), "must be > 0 (m/s)");
            need((-101_325.0..=0.0).contains(&n.pressure_floor), k("numerics.pressure_floor"), "must lie in [-101325, 0] (Pa, gauge: 0 holds the water at the atmosphere's pressure or above, as the paper's MPS; -101325 lets it fall to a vacuum's)");
            need(n.ppe.gamma > 0.0 && n.ppe.gamma <= 1.0, k("numerics.ppe.gamma"), "must lie in (0, 1]");
            need(n.ppe.tolerance > 0.0 && n.ppe.tolerance < 1.0, k("numerics.ppe.tolerance"), "must lie in (0, 1)");
            need(n.ppe.max_iterations >= 1, k("numerics.ppe.max_iterations"), "must be >= 1");
            if let sim::params::Preconditioner::TwoLevel { aggregate, .. } = n.ppe.preconditioner {
                need(aggregate >= 1.0, k("numerics.ppe.preconditioner.aggregate"), "must be >= 1 (units of l0)");
            }
            if let Some(a) = &n.adaptive {
                need(a.courant > 0.0 && a.courant <= 1.0, k("numerics.adaptive.courant"), "must lie in (0, 1]");
                need(a.dt_min > 0.0 && a.dt_min < n.dt, k("numerics.adaptive.dt_min"), "must lie in (0, numerics.dt) (s)");
            }
            need(n.ppe.compressibility >= 0.0, k("numerics.ppe.compressibility"), "must be >= 0 (1/Pa)");
            need(s.physics.density > 0.0, k("physics.density"), "must be > 0 (kg/m^3)");
            need(s.physics.viscosity >= 0.0, k("physics.viscosity"), "must be >= 0 (m^2/s)");
            need(s.stage.checker_size > 0.0, k("stage.checker_size"), "must be > 0 (m)");
            need(s.stage.backdrop_distance >= 0.0, k("stage.backdrop_distance"), "must be >= 0 (m)");
            need(!s.cameras.is_empty(), k("cameras"), "needs at least one camera, e.g. [scenes.NAME.cameras.side]");
            let lengths: Vec<(&str, f64)> = match &s.geometry {
                Geometry::DamBreak(d) => {
                    need(d.column_width <= d.tank_length, k("geometry.column_width"), "must not exceed geometry.tank_length");
                    vec![
                        ("column_width", d.column_width),
                        ("column_height", d.column_height),
                        ("tank_length", d.tank_length),
                        ("tank_depth", d.tank_depth),
                        ("tank_height", d.tank_height),
                    ]
                }
                Geometry::Drop(d) => vec![("radius", d.radius)],
                Geometry::FlatFilm(f) => {
                    need(f.layers >= 1, k("geometry.layers"), "must be >= 1");
                    need(2.0 * f.hole_radius < f.width, k("geometry.hole_radius"), "the hole must fit in the film (2 hole_radius < width)");
                    need(s.film.is_some(), k("film"), "a flat film needs its film table: add [scenes.NAME.film]");
                    vec![("width", f.width), ("spring_radius", f.spring_radius)]
                }
                Geometry::Bubble(b) => {
                    need(b.water_depth < b.tank_height, k("geometry.water_depth"), "must be below geometry.tank_height");
                    need(2.0 * (b.radius + b.film_thickness) < b.tank_width, k("geometry.radius"), "the bubble and its film must fit in the tank");
                    need(b.water_depth + b.radius + b.film_thickness < b.tank_height, k("geometry.radius"), "the dome must stay below the walls' top");
                    if b.shape == sim::scenes::BubbleShape::OpenCavity {
                        need(s.air.is_none(), k("air"), "an open cavity has no air (its cap is gone at t = 0): remove [scenes.NAME.air]");
                        need(s.film.is_none(), k("film"), "an open cavity has no film (its cap is gone at t = 0): remove [scenes.NAME.film]");
                    } else {
                        need(s.air.is_some(), k("air"), "a bubble needs its air: add [scenes.NAME.air]");
                    }
                    vec![("tank_width", b.tank_width), ("tank_height", b.tank_height), ("water_depth", b.water_depth), ("radius", b.radius), ("film_thickness", b.film_thickness)]
                }
            };
            for (key, v) in lengths {
                need(v >= n.l0, k(&format!("geometry.{key}")), "must be at least numerics.l0 (m)");
            }
            if let Some(st) = &s.surface_tension {
                need(st.sigma >= 0.0, k("surface_tension.sigma"), "must be >= 0 (N/m)");
                need(st.curvature_radius >= 1.0 && st.curvature_radius <= n.re_over_l0, k("surface_tension.curvature_radius"), "must lie in [1, numerics.re_over_l0] (units of l0)");
            }
            if let Some(a) = &s.air {
                need(a.density > 0.0, k("air.density"), "must be > 0 (kg/m^3)");
                need(a.speed_of_sound > 0.0, k("air.speed_of_sound"), "must be > 0 (m/s)");
                need(a.viscosity >= 0.0, k("air.viscosity"), "must be >= 0 (m^2/s)");
            }
            if let Err(why) = s.geometry.check() {
                need(false, k("geometry"), &why);
            }
            if let Some(t) = &s.trapped_air {
                if let Some((key, why)) = t.check() {
                    need(false, k(&format!("trapped_air.{key}")), &why);
                }
                need(n.pressure_solve == sim::params::PressureSolve::TwoStage, k("trapped_air"), "the trapped air's pressure is put on the water's PPE of the two-stage solve: remove numerics.pressure_solve = \"single\" or the trapped_air table");
            }
            if let Some(f) = &s.film {
                if let Err((key, why)) = f.check(n.l0) {
                    need(false, k(&format!("film.{key}")), &why);
                }
                if let FilmSpec::Paper(p) = f {
                    need(p.air_distance <= n.re_over_l0, k("film.air_distance"), "must lie in (0, numerics.re_over_l0] (units of l0)");
                }
                need(matches!(s.geometry, Geometry::Bubble(_) | Geometry::FlatFilm(_)), k("film"), "a film needs a bubble or flat_film geometry (R of eq. 4)");
            }
            if let Some(sp) = &s.spray {
                need(matches!(s.film, Some(FilmSpec::Rim(_))), k("spray"), "spray is shed by a real film's rim: it needs [scenes.NAME.film] with model = \"rim\" (or remove [scenes.NAME.spray])");
                if let Err((key, why)) = sp.check() {
                    need(false, k(&format!("spray.{key}")), &why);
                }
            }
            let (lo, hi) = s.geometry.tank();
            let size = (hi - lo).max_element();
            let near = |p: [f32; 3], grow: f64| {
                let p = glam::DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                p.cmpge(lo - glam::DVec3::splat(grow * size)).all() && p.cmple(hi + glam::DVec3::splat(grow * size)).all()
            };
            for (cam, c) in &s.cameras {
                need(c.fov_deg > 0.0 && c.fov_deg < 180.0, k(&format!("cameras.{cam}.fov_deg")), "must lie in (0, 180) degrees");
                need(c.position != c.target, k(&format!("cameras.{cam}.target")), "must differ from the position");
                need(near(c.target, 0.25), k(&format!("cameras.{cam}.target")), "must lie in the scene: within a quarter of the tank's size of the tank (m)");
                need(near(c.position, 10.0), k(&format!("cameras.{cam}.position")), "must lie within ten tank sizes of the tank (m)");
            }
        }
        self.check_ranges(&mut need);
        if !errors.is_empty() {
            bail!("{file}: invalid config:\n  {}", errors.join("\n  "));
        }
        Ok(())
    }
}

/// The unit of a config key, by its last part, for messages about its value.
fn unit_of(key: &str) -> &'static str {
    let last = key.rsplit('.').next().unwrap_or(key);
    let last = last.split('[').next().unwrap_or(last);
    match last {
        "end_time" | "dt" | "dt_min" => " (s)",
        "frame_rate" => " (1/s)",
        "density" | "air_density" => " (kg/m^3)",
        "air_viscosity" => " (Pa s)",
        "min_diameter" => " (m)",
        "viscosity" => " (m^2/s)",
        "gravity" => " (m/s^2)",
        "l0" | "thickness" | "column_width" | "column_height" | "tank_length" | "tank_depth" | "tank_height" | "tank_width"
        | "water_depth" | "radius" | "film_thickness" | "width" if !key.starts_with("render.") => " (m)",
        "hole_radius" | "spring_radius" | "position" | "target" | "checker_size" | "backdrop_distance" => " (m)",
        "max_speed" | "speed_of_sound" => " (m/s)",
        "sigma" => " (N/m)",
        "ambient_pressure" => " (Pa)",
        "compressibility" => " (1/Pa)",
        "absorption" => " (1/m)",
        "fov_deg" => " (degrees)",
        "width" | "height" => " (px)",
        _ => "",
    }
}

/// Refuses every number of the file that is not finite (TOML allows `inf`, `-inf` and
/// `nan`) or beyond single precision (the renderer's keys are `f32`, where 1e39 would
/// become infinite), naming its key, its line and its unit, before anything reads it.
pub(super) fn reject_non_finite(text: &str, path: &Path) -> Result<()> {
    // A syntax error is reported by the typed parse that follows, with its line.
    let Ok(doc) = toml_edit::ImDocument::parse(text) else { return Ok(()) };
    let line = |span: Option<std::ops::Range<usize>>| span.map(|r| text[..r.start.min(text.len())].matches('\n').count() + 1);
    let mut bad = Vec::new();
    fn value(v: &toml_edit::Value, key: String, line: &dyn Fn(Option<std::ops::Range<usize>>) -> Option<usize>, bad: &mut Vec<String>) {
        match v {
            toml_edit::Value::Float(f) => {
                let x = *f.value();
                if !x.is_finite() || x.abs() > f32::MAX as f64 {
                    let at = line(v.span()).map_or(String::new(), |l| format!(" (line {l})"));
                    let unit = unit_of(&key);
                    bad.push(format!("{key}{at}: must be a finite number{unit} of at most 3.4e38 in size, not {x}"));
                }
            }
            toml_edit::Value::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    value(e, format!("{key}[{i}]"), line, bad);
                }
            }
            toml_edit::Value::InlineTable(t) => {
                for (k, e) in t.iter() {
                    value(e, join(&key, k), line, bad);
                }
            }
            _ => {}
        }
    }
    fn join(key: &str, k: &str) -> String {
        if key.is_empty() { k.to_string() } else { format!("{key}.{k}") }
    }
    fn item(it: &toml_edit::Item, key: String, line: &dyn Fn(Option<std::ops::Range<usize>>) -> Option<usize>, bad: &mut Vec<String>) {
        match it {
            toml_edit::Item::Value(v) => value(v, key, line, bad),
            toml_edit::Item::Table(t) => {
                for (k, e) in t.iter() {
                    item(e, join(&key, k), line, bad);
                }
            }
            toml_edit::Item::ArrayOfTables(a) => {
                for (i, t) in a.iter().enumerate() {
                    for (k, e) in t.iter() {
                        item(e, join(&format!("{key}[{i}]"), k), line, bad);
                    }
                }
            }
            toml_edit::Item::None => {}
        }
    }
    item(doc.as_item(), String::new(), &line, &mut bad);
    if !bad.is_empty() {
        bail!("{}: invalid config:\n  {}", path.display(), bad.join("\n  "));
    }
    Ok(())
}

impl Config {
    /// The range and consistency checks beyond [`Config::validate`]'s own: keys whose
    /// extreme values would make a stage loop for ever (smoothing passes, split depth, a
    /// solver tolerance below double precision) or
    /// that no physical scene has (negative radiance, a water column taller than its tank,
    /// a tank thinner than the influence radius), and the `[limits]`.
    fn check_ranges(&self, need: &mut dyn FnMut(bool, String, &str)) {
        let m = &self.mesh;
        need(m.film_weight >= 0.0, "mesh.film_weight".into(), "must be >= 0 (a weight against 1 for water)");
        need(m.smoothing_iterations <= 1000, "mesh.smoothing_iterations".into(), "must be at most 1000 passes");
        need(m.laplacian_iterations <= 1000, "mesh.laplacian_iterations".into(), "must be at most 1000 passes");
        need(m.laplacian_normalisation.is_finite() && m.laplacian_normalisation >= 1.0, "mesh.laplacian_normalisation".into(), "must be at least 1 particle (13 for a vertex on a flat surface)");
        need(m.film_sheet_reach.is_finite() && m.film_sheet_reach >= 1.0 && m.film_sheet_reach <= 8.0, "mesh.film_sheet_reach".into(), "must lie in [1, 8] (units of l0; 2.5 by default)");
        need(m.film_sheet_fit.is_finite() && m.film_sheet_fit >= 1.0 && m.film_sheet_fit <= 16.0, "mesh.film_sheet_fit".into(), "must lie in [1, 16] (units of l0; 12 by default)");
        let r = &self.render;
        need(r.max_depth <= 1024, "render.max_depth".into(), "must be at most 1024 bounces");
        need(r.split_depth <= 16 && r.split_depth <= r.max_depth, "render.split_depth".into(), "must be at most 16 and at most render.max_depth (each split level doubles the rays)");
        need(r.environment_scale >= 0.0, "render.environment_scale".into(), "must be >= 0");
        for (key, rgb) in [("sky_zenith", r.sky_zenith), ("sky_horizon", r.sky_horizon), ("sky_ground", r.sky_ground), ("floor_light", r.floor_light)] {
            need(rgb.iter().all(|&c| c >= 0.0), format!("render.{key}"), "must be >= 0 (linear RGB radiance)");
        }
        let l = &self.limits;
        need(l.memory_fraction > 0.0 && l.memory_fraction <= 1.0, "limits.memory_fraction".into(), "must lie in (0, 1] (a share of the available memory)");
        need(l.steps >= 1.0, "limits.steps".into(), "must be >= 1 (time steps)");
        need(l.frames >= 1.0, "limits.frames".into(), "must be >= 1 (frames)");
        need(l.paths_per_image >= 1.0, "limits.paths_per_image".into(), "must be >= 1 (paths)");
        for (name, s) in &self.scenes {
            let k = |key: &str| format!("scenes.{name}.{key}");
            // To the nanometre, for the messages (3.1 x 0.01 is 0.031000000000000003).
            let re = (s.numerics.re() * 1e9).round() / 1e9;
            let ppe = &s.numerics.ppe;
            need(ppe.tolerance >= 1e-14, k("numerics.ppe.tolerance"), "must be at least 1e-14: double precision cannot reach a smaller relative residual, and every solve would run to numerics.ppe.max_iterations");
            need(ppe.max_iterations <= 1_000_000, k("numerics.ppe.max_iterations"), "must be at most 1e6 iterations per solve");
            let sides = match &s.geometry {
                Geometry::DamBreak(d) => vec![("tank_length", d.tank_length), ("tank_depth", d.tank_depth), ("tank_height", d.tank_height)],
                Geometry::Bubble(b) => vec![("tank_width", b.tank_width), ("tank_height", b.tank_height)],
                Geometry::Drop(_) | Geometry::FlatFilm(_) => vec![],
            };
            for (key, v) in sides {
                need(v >= re, k(&format!("geometry.{key}")), &format!("must be at least the influence radius re = numerics.re_over_l0 x numerics.l0 = {re} m: the tank is thinner than a particle's neighbourhood"));
            }
            match &s.geometry {
                Geometry::DamBreak(d) => {
                    need(d.column_height <= d.tank_height, k("geometry.column_height"), "must not exceed geometry.tank_height (m): the water column must fit in its tank");
                }
                Geometry::Bubble(b) => {
                    need(b.radius < b.water_depth, k("geometry.radius"), "must be below geometry.water_depth (m): the sphere's lower half is a cavity in the water");
                }
                Geometry::Drop(_) | Geometry::FlatFilm(_) => {}
            }
            if let Some(settle) = &s.settle {
                need(settle.time > 0.0, k("settle.time"), "must be > 0 (s): how long the start settles");
                need(settle.viscosity >= 0.0, k("settle.viscosity"), "must be >= 0 (m^2/s)");
                need(s.film.is_none(), k("settle"), "cannot go with a [film] table: the film's bonds are made at t = 0 between the particles where the builder put them; remove the settle table");
            }
            match s.numerics.shifting {
                sim::params::Shifting::InverseSquare { strength, rate, .. } => {
                    need(strength > 0.0 && strength <= 0.1, k("numerics.shifting.strength"), "must lie in (0, 0.1] (the shift per step in units of l0; 0.003 is the default)");
                    if let Some(r) = rate {
                        need(r > 0.0 && r * s.numerics.dt <= 0.1, k("numerics.shifting.rate"), "must lie in (0, 0.1 / numerics.dt] (1/s: the shift per second in units of l0, at most 0.1 l0 a step; 30 is 0.003 a step at dt = 1e-4 s)");
                    }
                }
                sim::params::Shifting::InverseSquareSpeed { coefficient, .. } => need(
                    coefficient > 0.0 && coefficient <= 10.0,
                    k("numerics.shifting.coefficient"),
                    "must lie in (0, 10] (the shift in units of the distance the particle travels in a step; 0.1 is the default)",
                ),
                sim::params::Shifting::None => {}
            }
            if let Some(a) = &s.air {
                need(a.ambient_pressure > 0.0, k("air.ambient_pressure"), "must be > 0 (Pa)");
                need(a.free_surface_beta > 0.0 && a.free_surface_beta <= 1.0, k("air.free_surface_beta"), "must lie in (0, 1] (fraction of n0)");
                need((0.0..1.0).contains(&a.fragment_fraction), k("air.fragment_fraction"), "must lie in [0, 1) (fraction of a full lattice's neighbours)");
            }
            let st = &s.stage;
            let albedo = |c: &[f32; 3]| c.iter().all(|v| (0.0..=1.0).contains(v));
            need(st.checker_albedo.iter().all(albedo), k("stage.checker_albedo"), "must lie in [0, 1] (linear RGB albedo)");
            need(albedo(&st.floor_albedo), k("stage.floor_albedo"), "must lie in [0, 1] (linear RGB albedo)");
            need(st.backlight_radiance.iter().all(|&c| c >= 0.0), k("stage.backlight_radiance"), "must be >= 0 (linear RGB radiance)");
            need((0.0..=1.0).contains(&st.grid_line_width), k("stage.grid_line_width"), "must lie in [0, 1] (fraction of stage.checker_size)");
        }
    }
}
