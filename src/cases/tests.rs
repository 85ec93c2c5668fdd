//! The cases file's reading and expansion, on small files against the shipped config.

use std::path::Path;

use super::*;

fn config() -> Config {
    Config::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("pipeline.toml")).unwrap()
}

fn parse(text: &str) -> Result<Cases> {
    Cases::parse(text, Path::new("cases.toml"), &config())
}

const SMALL: &str = r#"
[scenes.tank]
inherits = "dam_break"
end_time = 0.1
numerics.dt = 5.0e-4

[[stability]]
name = "two_knobs"
about = "a"
base = "tank"
metric = "stability"
params = { speed_bound = 1.0 }
overrides = { numerics.l0 = 0.02, params.speed_bound = 2.0 }
quick_overrides = { end_time = 0.05 }
[[stability.knobs]]
name = "dt"
label = "time step"
key = "numerics.dt"
values = [1.0e-3, 2.0e-3]
quick = [2.0e-3]
default = 1.0e-3
[[stability.knobs]]
name = "kernel"
label = "weight"
points = [{ value = "paper" }, { value = "classic", set = { numerics.kernel = "classic", params.speed_bound = 3.0 } }]
default = "paper"
[[stability.bounds]]
figure = "stable"
is = true
when = { kernel = "paper" }
why = "w"
"#;

#[test]
fn runs_are_every_combination_first_knob_outermost() {
    let c = parse(SMALL).unwrap();
    let case = &c.of(Suite::Stability)[0];
    let runs = c.runs(case, false).unwrap();
    let settings: Vec<String> = runs.iter().map(|r| r.describe(case)).collect();
    assert_eq!(settings, ["dt = 0.001, kernel = paper", "dt = 0.001, kernel = classic", "dt = 0.002, kernel = paper", "dt = 0.002, kernel = classic"]);
    assert_eq!(runs.iter().map(|r| r.is_default).collect::<Vec<_>>(), [true, false, false, false]);
    assert_eq!(c.runs(case, true).unwrap().len(), 2, "the quick run: dt = 2e-3 only");
}

#[test]
fn base_overrides_quick_and_points_merge_in_order() {
    let c = parse(SMALL).unwrap();
    let case = &c.of(Suite::Stability)[0];
    let full = c.runs(case, false).unwrap();
    let s = full[1].scene.as_ref().unwrap();
    // From pipeline.toml's dam_break, the file's tank, the overrides, the knobs.
    assert!(matches!(s.geometry, sim::Geometry::DamBreak(ref d) if d.column_width == 0.146));
    assert_eq!((s.numerics.l0, s.numerics.dt, s.numerics.kernel), (0.02, 1e-3, sim::numerics::kernel::Kernel::Classic));
    assert_eq!(full[1].end_time, Some(0.1));
    assert_eq!(full[0].params.get("speed_bound").and_then(Value::as_float), Some(2.0));
    assert_eq!(full[1].params.get("speed_bound").and_then(Value::as_float), Some(3.0));
    assert_eq!(c.runs(case, true).unwrap()[0].end_time, Some(0.05));
}

#[test]
fn bounds_apply_where_their_knobs_say() {
    let c = parse(SMALL).unwrap();
    let case = &c.of(Suite::Stability)[0];
    let applies: Vec<bool> = c.runs(case, false).unwrap().iter().map(|r| case.bounds[0].applies(&r.setting)).collect();
    assert_eq!(applies, [true, false, true, false]);
    let b = &case.bounds[0];
    assert!(b.holds(1.0) && !b.holds(0.0));
    let below = Bound { figure: "e".into(), below: Some(0.1), above: None, is: None, when: Table::new(), why: String::new() };
    assert!(below.holds(0.05) && !below.holds(0.1));
}

#[test]
fn mistakes_are_refused_naming_the_case() {
    let e = |text: String| format!("{:#}", parse(&text).unwrap_err());
    let m = e(SMALL.replace("metric = \"stability\"", "metric = \"stabilty\""));
    assert!(m.contains("case `two_knobs`: no metric `stabilty`"), "{m}");
    let m = e(SMALL.replace("quick = [2.0e-3]", "quick = [3.0e-3]"));
    assert!(m.contains("knob `dt`: 0.003 is not one of its values"), "{m}");
    let m = e(SMALL.replace("when = { kernel", "when = { kernal"));
    assert!(m.contains("`kernal`, which is not one of its knobs"), "{m}");
    let m = e(SMALL.replace("numerics.l0 = 0.02", "numerics.l00 = 0.02"));
    assert!(m.contains("two_knobs") && m.contains("unknown field `l00`"), "{m}");
    let m = e(SMALL.replace("base = \"tank\"", "base = \"tnak\""));
    assert!(m.contains("base `tnak` is not a scene"), "{m}");
    let m = e(SMALL.replace("[scenes.tank]", "[scenes.dam_break]").replace("base = \"tank\"", "base = \"dam_break\""));
    assert!(m.contains("scenes.dam_break is a scene of"), "{m}");
    let m = e(SMALL.replace("about = \"a\"", "about = \"a\"\nabuot = 1"));
    assert!(m.contains("unknown field `abuot`") && m.contains("line"), "{m}");
}

#[test]
fn the_shipped_file_reads_and_keeps_both_suites() {
    let c = shipped().unwrap();
    for suite in [Suite::Validation, Suite::Stability] {
        assert!(!c.of(suite).is_empty());
        let quick: usize = c.of(suite).iter().map(|k| c.runs(k, true).unwrap().len()).sum();
        let full: usize = c.of(suite).iter().map(|k| c.runs(k, false).unwrap().len()).sum();
        assert!(0 < quick && quick < full, "{} runs quick, {} full", quick, full);
    }
}
