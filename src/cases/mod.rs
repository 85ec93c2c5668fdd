//! The validation and stability cases as data: `validation.toml` (or the file given with
//! `--cases FILE`) read into [`Cases`], expanded into [`Run`]s, measured by the metrics of
//! [`metrics`] and written by [`runner`] as one CSV, one report and the plots per suite.
//!
//! One file holds both suites because they share their base scenes (the drop, the column,
//! bubble_coarse's cavity), their runner and the form of their bounds; `pipeline validate`
//! runs its `[[validation]]` cases and `pipeline stability` its `[[stability]]` ones.
//!
//! A case is a base scene, overrides merged over it, knobs swept over it and a metric: the
//! scene of one run is built in this order (each a TOML table merged over the last, tables
//! key by key, values replaced, as scene inheritance does):
//!
//! ```text
//! base scene (validation.toml's [scenes] or pipeline.toml's, `inherits` resolved)
//!   <- overrides <- quick_overrides (quick runs only) <- each knob's point, in order
//! ```
//!
//! The merged table's `params` goes to the metric; the rest is the scene, read as a
//! [`sim::SceneSpec`] (its `end_time` the run's length; a pipeline.toml scene's frame rate,
//! stage and cameras dropped). The runs of a case are every combination of its knobs' points,
//! the first knob outermost. A bound names a figure of a run, the runs it applies to (`when`,
//! by knob name and value) and the limit; it is checked in the report and asserted by
//! `tests/validation.rs` and `tests/stability.rs` on the quick runs it applies to.

pub mod metrics;
pub mod runner;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use serde::Deserialize;
use sim::SceneSpec;
use toml::{Table, Value};

use crate::config::Config;

/// The two suites of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Suite {
    Validation,
    Stability,
}

impl Suite {
    /// The suite's name: its array of tables in the file and its output folder.
    pub fn name(self) -> &'static str {
        match self {
            Suite::Validation => "validation",
            Suite::Stability => "stability",
        }
    }

    /// The stem of its results file and plot folder: `results` (`RESULTS/results.md`,
    /// `RESULTS/results/`) or `stability`.
    pub fn results_stem(self) -> &'static str {
        match self {
            Suite::Validation => "results",
            Suite::Stability => "stability",
        }
    }

    /// The `pipeline` command that runs it.
    pub fn command(self) -> &'static str {
        match self {
            Suite::Validation => "validate",
            Suite::Stability => "stability",
        }
    }
}

/// The cases file, as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    /// Base scenes written in the file: read with their spans by [`Cases::parse`].
    #[serde(default, rename = "scenes")]
    _scenes: serde::de::IgnoredAny,
    #[serde(default)]
    validation: Vec<Case>,
    #[serde(default)]
    stability: Vec<Case>,
}

/// One case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    pub name: String,
    /// What it measures, for the report.
    pub about: String,
    /// Its scene: one of the file's `[scenes]` or of pipeline.toml's; none for a metric that
    /// runs no simulation.
    #[serde(default)]
    pub base: Option<String>,
    /// The name of its metric in [`metrics::METRICS`].
    pub metric: String,
    /// The metric's own parameters.
    #[serde(default)]
    pub params: Table,
    #[serde(default)]
    pub overrides: Table,
    #[serde(default)]
    pub quick_overrides: Table,
    #[serde(default)]
    pub knobs: Vec<Knob>,
    #[serde(default)]
    pub bounds: Vec<Bound>,
}

/// A setting swept: either `key` and `values`, or `points`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Knob {
    /// Short name: in bounds' `when`, in the CSV's setting column.
    pub name: String,
    /// Unit of its values (empty for a dimensionless one or a name).
    #[serde(default)]
    pub unit: String,
    /// What it is, for axes and legends.
    pub label: String,
    /// The dotted key its values set (`params.KEY` for a metric parameter).
    #[serde(default)]
    pub key: Option<String>,
    #[serde(default)]
    pub values: Vec<Value>,
    /// Values that set several keys at once.
    #[serde(default)]
    pub points: Vec<Point>,
    /// The values of a quick run; every value if left out.
    #[serde(default)]
    pub quick: Option<Vec<Value>>,
    /// The value of the shipped scene, and the paper's (markers in the plots).
    #[serde(default)]
    pub default: Option<Value>,
    #[serde(default)]
    pub paper: Option<Value>,
    /// Which way a setting is harsher, for the stability verdicts: `larger` (the default) or
    /// `smaller` (a gap, a speed of sound).
    #[serde(default)]
    pub harsher: Harsher,
}

/// Which way along a knob a setting is harsher.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Harsher {
    #[default]
    Larger,
    Smaller,
}

/// One point of a knob: its value and the keys it sets.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    pub value: Value,
    #[serde(default)]
    pub set: Table,
}

/// What CI asserts of a case.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// The figure of the run it bounds (see each metric's doc).
    pub figure: String,
    #[serde(default)]
    pub below: Option<f64>,
    #[serde(default)]
    pub above: Option<f64>,
    /// For a yes/no figure (`stable`): the answer wanted.
    #[serde(default)]
    pub is: Option<bool>,
    /// The runs it applies to: knob name = value; every run if left out.
    #[serde(default)]
    pub when: Table,
    /// Where the bound comes from (the figure measured when it was set, the margin).
    pub why: String,
}

impl Bound {
    /// Whether it applies to a run at `setting` (knob name, value).
    pub fn applies(&self, setting: &[(String, Value)]) -> bool {
        self.when.iter().all(|(k, want)| setting.iter().any(|(n, v)| n == k && same(v, want)))
    }

    /// Whether `value` meets it.
    pub fn holds(&self, value: f64) -> bool {
        self.below.is_none_or(|b| value < b) && self.above.is_none_or(|a| value > a) && self.is.is_none_or(|want| (value != 0.0) == want)
    }

    /// The limit in words: "< 0.08", "= yes".
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(b) = self.below {
            parts.push(format!("< {b}"));
        }
        if let Some(a) = self.above {
            parts.push(format!("> {a}"));
        }
        if let Some(want) = self.is {
            parts.push(format!("= {}", if want { "yes" } else { "no" }));
        }
        parts.join(", ")
    }
}

/// Two knob values are the same: numbers by value (6 = 6.0), the rest as written.
pub fn same(a: &Value, b: &Value) -> bool {
    match (number(a), number(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

/// A value as a number, if it is one.
pub fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(f) => Some(*f),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A knob value as written in the report: strings bare, numbers as TOML writes them.
pub fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Merges `over` into `base`: tables key by key, anything else replaced.
pub fn merge(base: &mut Table, over: &Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The table `{ a = { b = value } }` of dotted `key` `a.b`.
fn at_key(key: &str, value: Value) -> Table {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or(key);
    let mut t = Table::new();
    t.insert(last.to_string(), value);
    for p in parts.into_iter().rev() {
        let mut up = Table::new();
        up.insert(p.to_string(), Value::Table(t));
        t = up;
    }
    t
}

impl Knob {
    /// Its points: `points` as written, or one per value of `key`.
    pub fn all_points(&self) -> Vec<Point> {
        match &self.key {
            Some(key) => self.values.iter().map(|v| Point { value: v.clone(), set: at_key(key, v.clone()) }).collect(),
            None => self.points.clone(),
        }
    }

    pub fn harsher_smaller(&self) -> bool {
        self.harsher == Harsher::Smaller
    }

    /// The points of a full or a quick run.
    pub fn points_for(&self, quick: bool) -> Vec<Point> {
        let all = self.all_points();
        match (&self.quick, quick) {
            (Some(q), true) => all.into_iter().filter(|p| q.iter().any(|v| same(v, &p.value))).collect(),
            _ => all,
        }
    }

    fn check(&self, case: &str) -> Result<()> {
        let all = self.all_points();
        let forms = usize::from(self.key.is_some()) + usize::from(!self.points.is_empty());
        if forms != 1 || all.is_empty() {
            bail!("case `{case}`, knob `{}`: give either `key` and `values` or `points`", self.name);
        }
        for v in self.quick.iter().flatten().chain(&self.default).chain(&self.paper) {
            if !all.iter().any(|p| same(&p.value, v)) {
                bail!("case `{case}`, knob `{}`: {} is not one of its values", self.name, show(v));
            }
        }
        Ok(())
    }
}

/// One run of a case: its setting, scene and the metric's parameters.
#[derive(Debug, Clone)]
pub struct Run {
    /// Knob name and value, in the case's order.
    pub setting: Vec<(String, Value)>,
    /// Whether every knob that names a default (the paper's) value is at it.
    pub is_default: bool,
    pub is_paper: bool,
    /// The scene; none for a case without a base.
    pub scene: Option<SceneSpec>,
    /// The run's length (s): the scene's `end_time`.
    pub end_time: Option<f64>,
    /// The metric's parameters.
    pub params: Table,
}

impl Run {
    /// The setting as "l0 = 0.004 m, kernel = paper".
    pub fn describe(&self, case: &Case) -> String {
        let unit = |n: &str| case.knobs.iter().find(|k| k.name == n).map(|k| k.unit.clone()).unwrap_or_default();
        let s: Vec<String> =
            self.setting.iter().map(|(n, v)| format!("{n} = {}{}", show(v), if unit(n).is_empty() { String::new() } else { format!(" {}", unit(n)) })).collect();
        if s.is_empty() {
            "(one run)".into()
        } else {
            s.join(", ")
        }
    }
}

/// The cases file read and checked, with the base scenes it can draw on.
#[derive(Debug, Clone)]
pub struct Cases {
    pub path: PathBuf,
    validation: Vec<Case>,
    stability: Vec<Case>,
    /// The file's scenes and pipeline.toml's, resolved, by name.
    bases: std::collections::BTreeMap<String, Table>,
}

/// The keys of a pipeline.toml scene that are not the simulation's.
const NOT_SIMULATION: [&str; 3] = ["frame_rate", "stage", "cameras"];

impl Cases {
    /// Reads `path`; base scenes are its own `[scenes]` and `cfg`'s.
    pub fn load(path: &Path, cfg: &Config) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read the cases file {} (pass another with --cases FILE)", path.display()))?;
        Self::parse(&text, path, cfg)
    }

    pub fn parse(text: &str, path: &Path, cfg: &Config) -> Result<Self> {
        let file: File = toml::from_str(text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim_end()))?;
        let doc = toml_edit::ImDocument::parse(text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let own = doc.as_table().get("scenes").and_then(crate::inherit::table_of).unwrap_or_default();
        let theirs = cfg.scene_tables();
        let mut bases = std::collections::BTreeMap::new();
        for (name, _) in own.iter() {
            if theirs.contains_key(name) {
                bail!("{}: scenes.{name} is a scene of {} too; give it another name", path.display(), cfg.path.display());
            }
        }
        let get = |n: &str| own.get(n).or_else(|| theirs.get(n));
        let names: Vec<String> = own.iter().chain(theirs.iter()).map(|(k, _)| k.to_string()).collect();
        for name in &names {
            let t = crate::inherit::resolve(name, &get).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.message(&names)))?;
            let t: Table = toml_edit::de::from_document(toml_edit::DocumentMut::from(t)).map_err(|e| anyhow::anyhow!("{}: scenes.{name}: {}", path.display(), e.message()))?;
            bases.insert(name.clone(), t);
        }
        let cases = Cases { path: path.to_path_buf(), validation: file.validation, stability: file.stability, bases };
        cases.check()?;
        Ok(cases)
    }

    /// The cases with only those of `suite` named in `names` kept (all if it is empty).
    pub fn only(mut self, suite: Suite, names: &[String]) -> Result<Self> {
        if names.is_empty() {
            return Ok(self);
        }
        let list = match suite {
            Suite::Validation => &mut self.validation,
            Suite::Stability => &mut self.stability,
        };
        if let Some(n) = names.iter().find(|n| !list.iter().any(|c| c.name == **n)) {
            let known: Vec<&str> = list.iter().map(|c| c.name.as_str()).collect();
            bail!("{}: no {} case `{n}`; the cases are: {}", self.path.display(), suite.name(), known.join(", "));
        }
        list.retain(|c| names.contains(&c.name));
        Ok(self)
    }

    /// The cases of `suite`, in the file's order.
    pub fn of(&self, suite: Suite) -> &[Case] {
        match suite {
            Suite::Validation => &self.validation,
            Suite::Stability => &self.stability,
        }
    }

    /// Names, knobs, bases and metrics known; every run's scene readable.
    fn check(&self) -> Result<()> {
        let file = self.path.display();
        for suite in [Suite::Validation, Suite::Stability] {
            let mut seen = Vec::new();
            for case in self.of(suite) {
                if seen.contains(&&case.name) {
                    bail!("{file}: two {} cases are called `{}`", suite.name(), case.name);
                }
                seen.push(&case.name);
                if metrics::find(&case.metric).is_none() {
                    let known: Vec<&str> = metrics::METRICS.iter().map(|m| m.name).collect();
                    bail!("{file}: case `{}`: no metric `{}`; the metrics are: {}", case.name, case.metric, known.join(", "));
                }
                for k in &case.knobs {
                    k.check(&case.name)?;
                }
                for b in &case.bounds {
                    for n in b.when.keys() {
                        if !case.knobs.iter().any(|k| k.name == *n) {
                            bail!("{file}: case `{}`: a bound's `when` names `{n}`, which is not one of its knobs", case.name);
                        }
                    }
                }
                for quick in [false, true] {
                    self.runs(case, quick).with_context(|| format!("{file}: case `{}`", case.name))?;
                }
            }
        }
        Ok(())
    }

    /// The runs of `case`, full or quick.
    pub fn runs(&self, case: &Case, quick: bool) -> Result<Vec<Run>> {
        let mut combos: Vec<Vec<(usize, Point)>> = vec![Vec::new()];
        for (i, knob) in case.knobs.iter().enumerate() {
            let points = knob.points_for(quick);
            combos = combos.into_iter().flat_map(|c| points.iter().map(move |p| [c.clone(), vec![(i, p.clone())]].concat())).collect();
        }
        combos.into_iter().map(|combo| self.run(case, quick, &combo)).collect()
    }

    fn run(&self, case: &Case, quick: bool, combo: &[(usize, Point)]) -> Result<Run> {
        let mut doc = match &case.base {
            Some(b) => self.bases.get(b).cloned().ok_or_else(|| anyhow::anyhow!("base `{b}` is not a scene of {} or pipeline.toml", self.path.display()))?,
            None => Table::new(),
        };
        let mut params = Table::new();
        params.insert("params".into(), Value::Table(case.params.clone()));
        merge(&mut doc, &params);
        merge(&mut doc, &case.overrides);
        if quick {
            merge(&mut doc, &case.quick_overrides);
        }
        for (_, p) in combo {
            merge(&mut doc, &p.set);
        }
        let params = match doc.remove("params") {
            Some(Value::Table(t)) => t,
            _ => Table::new(),
        };
        let end_time = match doc.remove("end_time") {
            Some(v) => Some(number(&v).ok_or_else(|| anyhow::anyhow!("end_time must be a number (s)"))?),
            None => None,
        };
        for k in NOT_SIMULATION {
            doc.remove(k);
        }
        let scene = match &case.base {
            Some(_) => Some(Value::Table(doc).try_into::<SceneSpec>().map_err(|e| anyhow::anyhow!("the scene: {}", e.message()))?),
            None if doc.is_empty() => None,
            None => bail!("sets scene keys ({}) but has no base scene", doc.keys().cloned().collect::<Vec<_>>().join(", ")),
        };
        let at = |pick: fn(&Knob) -> &Option<Value>| {
            let marked: Vec<bool> = combo.iter().filter_map(|(i, p)| pick(&case.knobs[*i]).as_ref().map(|v| same(v, &p.value))).collect();
            !marked.is_empty() && marked.iter().all(|m| *m)
        };
        Ok(Run {
            setting: combo.iter().map(|(i, p)| (case.knobs[*i].name.clone(), p.value.clone())).collect(),
            is_default: at(|k| &k.default),
            is_paper: at(|k| &k.paper),
            scene,
            end_time,
            params,
        })
    }
}

/// The shipped cases file, `validation.toml` at the repository root, read against the
/// shipped `pipeline.toml` (for the tests).
pub fn shipped() -> Result<Cases> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = Config::load(&root.join("pipeline.toml"))?;
    Cases::load(&root.join("validation.toml"), &cfg)
}
