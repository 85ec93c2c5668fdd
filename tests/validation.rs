//! The CI size of `pipeline validate`: every quick run of validation.toml's `[[validation]]`
//! cases that a bound applies to, each bound asserted, so that a physics regression fails
//! CI. The bounds, and the figures measured when they were set, live in the data file.

mod common;

use pipeline::cases::{self, runner, Suite};

#[test]
fn every_bound_of_the_quick_validation_runs_holds() {
    let cases = cases::shipped().unwrap();
    let out = tempfile::tempdir().unwrap();
    let (checked, failed) = runner::check_quick_bounds(&cases, Suite::Validation, out.path()).unwrap();
    assert!(checked >= 6, "only {checked} bounds checked");
    assert!(failed.is_empty(), "bounds outside:\n{}", failed.join("\n"));
}

/// `open_cavity_axis_recorded` reads from a run's frames the curve and figures that
/// `open_cavity_axis` measures running the same scene itself: a 2 mm open cavity to 5 ms,
/// once through `pipeline sim` (a frame every 0.5 ms) and once inside `pipeline validate`.
/// Frames of another rate are refused, naming the frame and the key.
#[test]
fn the_recorded_open_cavity_reads_what_the_run_measures() {
    let d = tempfile::tempdir().unwrap();
    let shipped = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml")).unwrap();
    let scenes = "\n[scenes.oc]\ninherits = \"open_cavity\"\nend_time = 0.005\nnumerics.l0 = 0.002\nnumerics.dt = 2.0e-4\ngeometry.film_thickness = 0.0036\n\
                  \n[scenes.oc_slow]\ninherits = \"oc\"\nframe_rate = 1000.0\n";
    std::fs::write(d.path().join("pipeline.toml"), shipped + scenes).unwrap();
    let case = |name: &str, base: &str, metric: &str, params: &str| {
        format!("[[validation]]\nname = \"{name}\"\nabout = \"a\"\nbase = \"{base}\"\nmetric = \"{metric}\"\n{params}\n")
    };
    let cases = case("live", "oc", "open_cavity_axis", "") + &case("read", "oc", "open_cavity_axis_recorded", "params = { scene = \"oc\" }")
        + &case("slow", "oc_slow", "open_cavity_axis_recorded", "params = { scene = \"oc_slow\" }");
    std::fs::write(d.path().join("cases.toml"), cases).unwrap();
    common::ok(d.path(), &["sim", "--scene", "oc"]);
    common::ok(d.path(), &["validate", "--cases", "cases.toml", "--only", "live", "--only", "read", "--results", "res"]);
    // The points (t ms, h mm) after each file's line naming its case.
    let curve = |name: &str| std::fs::read_to_string(d.path().join(format!("out/validation/curves/{name}_1.csv"))).unwrap().lines().skip(1).collect::<Vec<_>>().join("\n");
    let (live, read) = (curve("live"), curve("read"));
    assert_eq!(live.lines().count(), 12, "{live}");
    assert_eq!(live, read, "the two curves differ");
    // The twelve figures of each report's row (the wall time and the detail differ).
    let figures = |name: &str| {
        let text = std::fs::read_to_string(d.path().join(format!("res/results/cases/{name}.md"))).unwrap();
        let row = text.lines().filter(|l| l.starts_with("| ")).nth(1).unwrap_or_default().to_string();
        row.split('|').skip(2).take(12).map(|c| c.trim().to_string()).collect::<Vec<_>>()
    };
    assert_eq!(figures("live").len(), 12);
    assert_eq!(figures("live"), figures("read"));
    common::ok(d.path(), &["sim", "--scene", "oc_slow"]);
    let e = common::failure(d.path(), &["validate", "--cases", "cases.toml", "--only", "slow", "--results", "res"]);
    assert!(e.contains("frame_000001.h5") && e.contains("frame_rate = 2000"), "{e}");
}
