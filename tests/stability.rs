//! The CI size of `pipeline stability`: every quick run of validation.toml's `[[stability]]`
//! cases that a bound applies to, each bound asserted: a change that moved a method's
//! stability limit fails CI. The bounds live in the data file.

use pipeline::cases::{self, runner, Suite};

#[test]
fn every_bound_of_the_quick_stability_runs_holds() {
    let cases = cases::shipped().unwrap();
    let out = tempfile::tempdir().unwrap();
    let (checked, failed) = runner::check_quick_bounds(&cases, Suite::Stability, out.path()).unwrap();
    assert!(checked >= 6, "only {checked} bounds checked");
    assert!(failed.is_empty(), "bounds outside:\n{}", failed.join("\n"));
}
