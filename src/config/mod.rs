//! `pipeline.toml`: the scenes and every stage's parameters, read and checked once.
//!
//! Two steps (as ripgrep's low-level and high-level arguments): serde reads the raw file,
//! rejecting unknown keys and wrong types with the line they are on; [`Config::validate`]
//! then checks ranges and consistency, naming the key. Between the two, a scene that says
//! `inherits = "NAME"` is merged over the scene it names ([`crate::inherit`]); the merged
//! keys keep the lines they were written on, so every message names a line of the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use mesher::MeshParams;
use render::{Camera, RenderParams, Stage};
use serde::{Deserialize, Serialize};
use sim::params::{Air, SurfaceTension};
use sim::FilmSpec;
use sim::{Geometry, Numerics, Physics, SceneSpec};

use crate::budget::Limits;

mod checks;
use checks::reject_non_finite;

/// The whole config file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The scene run when `--scene` is not given.
    pub default_scene: String,
    /// Surface reconstruction (the mesh stage).
    #[serde(default)]
    pub mesh: MeshParams,
    /// Image and material settings (the render stage).
    #[serde(default)]
    pub render: RenderParams,
    pub scenes: BTreeMap<String, SceneConfig>,
    /// Ceilings on each stage's work and memory.
    #[serde(default)]
    pub limits: Limits,
    /// The MP4 per camera that `pipeline all` ends with.
    #[serde(default)]
    pub movie: crate::movie::Movie,
    /// Where the file was read from (for messages).
    #[serde(skip)]
    pub path: PathBuf,
    /// The line of every key of the file, by dotted path, scenes as resolved (for the line
    /// numbers of messages).
    #[serde(skip)]
    lines: BTreeMap<String, usize>,
    /// The scenes' tables as resolved (inheritance merged), for the cases file's bases.
    #[serde(skip)]
    scene_tables: toml_edit::Table,
}

/// One scene: what to simulate, for how long, and how to film it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Simulated time at which the run ends (s).
    pub end_time: f64,
    /// Output frames per simulated second (1/s), independent of the time step.
    pub frame_rate: f64,
    pub geometry: Geometry,
    #[serde(default)]
    pub physics: Physics,
    pub numerics: Numerics,
    /// Surface tension on free-surface water; none without this table.
    #[serde(default)]
    pub surface_tension: Option<SurfaceTension>,
    /// Compressible air in the bubble; no air solve without this table.
    #[serde(default)]
    pub air: Option<Air>,
    /// Film springs and rules; no springs without this table.
    #[serde(default)]
    pub film: Option<FilmSpec>,
    /// Drops shed by a real film's rim (sim::models::spray); none without this table.
    #[serde(default)]
    pub spray: Option<sim::models::spray::SpraySpec>,
    /// The gas of the pockets the water closes over (sim::models::trapped_air); left out,
    /// a closed pocket is empty.
    #[serde(default)]
    pub trapped_air: Option<sim::params::TrappedAir>,
    /// The start settled before t = 0 (`time`, s; `viscosity`, m^2/s:
    /// sim::simulation::settle); none without this table.
    #[serde(default)]
    pub settle: Option<sim::params::Settle>,
    /// The set around the water in the render stage.
    #[serde(default)]
    pub stage: Stage,
    /// Named cameras; each renders its own PNG sequence.
    pub cameras: BTreeMap<String, Camera>,
}

impl SceneConfig {
    /// What the simulation needs.
    pub fn spec(&self) -> SceneSpec {
        SceneSpec {
            geometry: self.geometry.clone(),
            physics: self.physics.clone(),
            numerics: self.numerics.clone(),
            surface_tension: self.surface_tension.clone(),
            air: self.air.clone(),
            film: self.film.clone(),
            spray: self.spray.clone(),
            trapped_air: self.trapped_air.clone(),
            settle: self.settle.clone(),
        }
    }

    /// Number of frames from t = 0 to `until` (s) inclusive.
    pub fn frame_count(&self, until: f64) -> usize {
        (until.min(self.end_time) * self.frame_rate + 1e-9).floor() as usize + 1
    }

    /// Simulated time of frame `k` (s).
    pub fn frame_time(&self, k: usize) -> f64 {
        k as f64 / self.frame_rate
    }

    /// The stage placed around the scene's tank.
    pub fn stage_for_render(&self) -> Stage {
        let mut s = self.stage.clone();
        let (lo, hi) = self.geometry.tank();
        s.tank = (lo.as_vec3().to_array(), hi.as_vec3().to_array());
        s
    }
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant"), the
/// nearest allowed name, as "did you mean `a`?".
fn suggestion(msg: &str) -> String {
    let Some(rest) = msg.split("unknown field `").nth(1).or_else(|| msg.split("unknown variant `").nth(1)) else {
        return String::new();
    };
    let Some((bad, tail)) = rest.split_once('`') else { return String::new() };
    let allowed: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
    allowed
        .iter()
        .map(|a| (strsim::damerau_levenshtein(bad, a), *a))
        .min()
        .filter(|(d, a)| *d <= 3.max(a.len() / 3))
        .map(|(_, a)| format!("\n  did you mean `{a}`?"))
        .unwrap_or_default()
}

impl Config {
    /// Reads and checks `path`.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the config file {} (pass another with --config FILE)", path.display()))?;
        Self::parse(&text, path)
    }

    /// Parses and checks `text`, read from `path` (named in messages): scenes resolved
    /// over the scenes they inherit, then read and validated.
    pub fn parse(text: &str, path: &Path) -> Result<Self> {
        reject_non_finite(text, path)?;
        let doc = toml_edit::ImDocument::parse(text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim_end()))?;
        let mut root = doc.as_table().clone();
        if let Some(scenes) = root.get("scenes").and_then(crate::inherit::table_of) {
            let resolved = crate::inherit::resolve_all(&scenes).map_err(|e| {
                let known: Vec<String> = scenes.iter().map(|(k, _)| k.to_string()).collect();
                let at = e.span().map(|s| format!(" (line {})", crate::inherit::line_at(text, s.start))).unwrap_or_default();
                anyhow::anyhow!("{}: {}{at}", path.display(), e.message(&known))
            })?;
            let key = root.key("scenes").expect("the scenes key").clone();
            root.insert_formatted(&key, toml_edit::Item::Table(resolved));
        }
        let scene_tables = root.get("scenes").and_then(toml_edit::Item::as_table).cloned().unwrap_or_default();
        let mut lines = BTreeMap::new();
        crate::inherit::key_lines(&root, "", text, &mut lines);
        let mut cfg: Config = toml_edit::de::from_document(toml_edit::DocumentMut::from(root)).map_err(|e| {
            let msg = e.message().to_string();
            let at = e.span().map(|s| format!("TOML parse error at {}\n", crate::inherit::snippet(text, &s))).unwrap_or_default();
            anyhow::anyhow!("{}: {at}{}{}", path.display(), msg.trim_end(), suggestion(&msg))
        })?;
        cfg.path = path.to_path_buf();
        cfg.lines = lines;
        cfg.scene_tables = scene_tables;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The line (1-based) of dotted `key` in the config's file, where the user wrote it (for
    /// an inherited key, in the scene it came from); `None` for a key left at its default.
    fn line_of(&self, key: &str) -> Option<usize> {
        self.lines.get(key).copied()
    }

    /// Every scene's table, inheritance resolved, by name.
    pub fn scene_tables(&self) -> &toml_edit::Table {
        &self.scene_tables
    }

    /// The scene called `name`, or the default one.
    pub fn scene(&self, name: Option<&str>) -> Result<(&str, &SceneConfig)> {
        let name = name.unwrap_or(&self.default_scene);
        match self.scenes.get_key_value(name) {
            Some((k, s)) => Ok((k.as_str(), s)),
            None => bail!(
                "{}: no scene `{name}`; the scenes are: {}",
                self.path.display(),
                self.scenes.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped() -> String {
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).unwrap()
    }

    #[test]
    fn shipped_config_is_valid() {
        let cfg = Config::parse(&shipped(), Path::new("pipeline.toml")).unwrap();
        let (name, _) = cfg.scene(None).unwrap();
        assert_eq!(name, cfg.default_scene);
    }

    #[test]
    fn unknown_key_is_rejected_with_its_name_and_line() {
        let text = shipped().replace("frame_rate = 50.0", "frame_rate = 50.0\nframe_rat = 3");
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("frame_rat") && e.contains("p.toml") && e.contains("line"), "{e}");
    }

    #[test]
    fn misspelt_keys_and_values_get_the_nearest_suggested() {
        let text = shipped().replacen("frame_rate = 50.0", "frame_rat = 50.0", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("did you mean `frame_rate`?"), "{e}");
        let text = shipped().replacen("source = \"mixed\"", "source = \"mixd\"", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("did you mean `mixed`?") && e.contains("line"), "{e}");
    }

    #[test]
    fn wrong_types_and_missing_keys_name_the_key_and_line() {
        let text = shipped().replacen("dt = 1.0e-3", "dt = \"fast\"", 1);
        let line = text[..text.find("dt = \"fast\"").unwrap()].lines().count() + 1;
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("dt") && e.contains(&format!("line {line}")) && e.contains("expected f64"), "{e}");
        let text = shipped().replacen("l0 = 0.0146", "", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("missing field `l0`"), "{e}");
    }

    #[test]
    fn a_camera_that_looks_away_from_the_scene_is_refused() {
        let text = shipped().replacen("target = [0.292, 0.058, 0.15]", "target = [5.0, 0.058, 0.15]", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("scenes.dam_break.cameras.side.target"), "{e}");
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        let text = shipped().replacen("beta = 0.97", "beta = 1.5", 1).replacen("dt = 1.0e-3", "dt = -1.0", 1).replacen("pressure_floor = -101325.0", "pressure_floor = 50.0", 1);
        let line = |pat: &str| text[..text.find(pat).unwrap()].lines().count() + 1;
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains(&format!("scenes.dam_break.numerics.beta (line {}): must lie in (0, 1)", line("beta = 1.5"))), "{e}");
        assert!(e.contains(&format!("scenes.dam_break.numerics.dt (line {})", line("dt = -1.0"))), "{e}");
        assert!(e.contains("scenes.open_cavity_fine_sharpened.numerics.pressure_floor"), "{e}");
        assert!(e.contains("must lie in [-101325, 0] (Pa, gauge"), "{e}");
    }

    /// pipeline.toml as it was before its bubble variants inherited `bubble`, every scene
    /// written out: the resolved scenes must be these, key for key.
    #[test]
    fn inherited_scenes_equal_the_explicit_tables_they_replace() {
        let explicit = include_str!("../../tests/data/pipeline_explicit.toml");
        let old = Config::parse(explicit, Path::new("pipeline_explicit.toml")).unwrap();
        let new = Config::parse(&shipped(), Path::new("pipeline.toml")).unwrap();
        assert_eq!(json(&old.mesh), json(&new.mesh));
        assert_eq!(json(&old.render), json(&new.render));
        // Every scene written out there resolves to the same tables; the video's scenes
        // are written over `bubble` only.
        assert!(old.scenes.keys().all(|k| new.scenes.contains_key(k)), "{:?} against {:?}", old.scenes.keys(), new.scenes.keys());
        for (name, scene) in &old.scenes {
            assert_eq!(json(scene), json(&new.scenes[name]), "scene {name}");
        }
        assert!(shipped().contains("inherits = \"bubble\""), "the variants are written over bubble");
    }

    fn json<T: Serialize>(v: &T) -> serde_json::Value {
        serde_json::to_value(v).unwrap()
    }

    fn line(text: &str, pat: &str) -> usize {
        text[..text.find(pat).unwrap()].lines().count() + 1
    }

    #[test]
    fn errors_in_inherited_scenes_name_the_line_written() {
        // An unknown key in a child scene: the child's line.
        let text = shipped().replacen("numerics.l0 = 0.002 ", "numerics.l00 = 0.002 ", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("l00") && e.contains(&format!("line {}", line(&text, "numerics.l00"))), "{e}");
        // A bad value in the parent: the parent's line, for the parent and its heirs.
        let text = shipped().replacen("re_over_l0 = 3.1     # re = 3.1 mm", "re_over_l0 = 0.5     # re", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        let at = line(&text, "re_over_l0 = 0.5");
        for scene in ["bubble", "bubble_coarse", "bubble_real_film_coarse"] {
            assert!(e.contains(&format!("scenes.{scene}.numerics.re_over_l0 (line {at})")), "{e}");
        }
        // A wrong type in the parent, read through a child.
        let text = shipped().replacen("sigma = 0.0727 ", "sigma = \"strong\" ", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains(&format!("line {}", line(&text, "sigma = \"strong\""))), "{e}");
    }

    #[test]
    fn unknown_parents_and_cycles_are_refused_naming_the_scene() {
        let text = shipped().replacen("inherits = \"bubble_real_film\"", "inherits = \"bubble_real\"", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        let at = line(&text, "inherits = \"bubble_real\"");
        assert!(e.contains("scenes.bubble_real_film_coarse: inherits `bubble_real`, which is not a scene") && e.contains(&format!("line {at}")), "{e}");
        let text = shipped().replacen("[scenes.bubble]\n", "[scenes.bubble]\ninherits = \"bubble_real_film\"\n", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("cycle") && e.contains("bubble -> bubble_real_film -> bubble"), "{e}");
    }

    #[test]
    fn settings_that_would_run_for_ever_are_refused() {
        let text = shipped()
            .replacen("split_depth = 0 ", "split_depth = 40 ", 1)
            .replacen("smoothing_iterations = 0 ", "smoothing_iterations = 4000000000 ", 1)
            .replacen("laplacian_iterations = 50 ", "laplacian_iterations = 4000000000 ", 1)
            .replacen("tolerance = 1.0e-8 ", "tolerance = 1.0e-300 ", 1);
        let e = Config::parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        for key in ["render.split_depth (line", "mesh.smoothing_iterations (line", "mesh.laplacian_iterations (line", "scenes.dam_break.numerics.ppe.tolerance (line"] {
            assert!(e.contains(key), "{key}: {e}");
        }
    }

    #[test]
    fn unknown_scene_lists_the_scenes() {
        let cfg = Config::parse(&shipped(), Path::new("pipeline.toml")).unwrap();
        let e = cfg.scene(Some("nope")).unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("dam_break"), "{e}");
    }

    #[test]
    fn frame_clock_is_independent_of_dt() {
        let cfg = Config::parse(&shipped(), Path::new("pipeline.toml")).unwrap();
        let s = &cfg.scenes["dam_break"];
        assert_eq!(s.frame_count(0.0), 1);
        assert_eq!(s.frame_count(s.end_time), (s.end_time * s.frame_rate).floor() as usize + 1);
        assert!((s.frame_time(5) - 5.0 / s.frame_rate).abs() < 1e-15);
    }
}
