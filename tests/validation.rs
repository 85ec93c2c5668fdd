//! The CI size of `pipeline validate`: every quick run of validation.toml's `[[validation]]`
//! cases that a bound applies to, each bound asserted, so that a physics regression fails
//! CI. The bounds, and the figures measured when they were set, live in the data file.

use pipeline::cases::{self, runner, Suite};

#[test]
fn every_bound_of_the_quick_validation_runs_holds() {
    let cases = cases::shipped().unwrap();
    let out = tempfile::tempdir().unwrap();
    let (checked, failed) = runner::check_quick_bounds(&cases, Suite::Validation, out.path()).unwrap();
    assert!(checked >= 6, "only {checked} bounds checked");
    assert!(failed.is_empty(), "bounds outside:\n{}", failed.join("\n"));
}
