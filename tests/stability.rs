//! CI-size variants of `pipeline stability`'s cases that assert where the methods stand:
//! each would fail if a change moved a limit.

use pipeline::stability;

/// Eq. (7)'s finite weight keeps a particle 0.001 l0 from its neighbour within the
/// collision model's reach; the classic `re/r - 1` weight blows it away.
#[test]
fn finite_weight_survives_near_contact() {
    let runs = stability::near_contact(&[0.001]);
    let paper = runs.iter().find(|r| r.method.contains("eq. 7")).unwrap();
    let classic = runs.iter().find(|r| r.method.contains("classic")).unwrap();
    assert!(paper.stable && paper.max_speed < 5.0, "eq. 7: {paper:?}");
    assert!(!classic.stable, "classic: {classic:?}");
}

/// At 8 times the dam break's time step a fixed step blows up; the adaptive step (CFL 0.2)
/// runs through, landing on the same output times.
#[test]
fn adaptive_step_survives_8x_dt() {
    let runs = stability::cfl(&[8.0], 0.2);
    let fixed = runs.iter().find(|r| r.method == "fixed").unwrap();
    let adaptive = runs.iter().find(|r| r.method.starts_with("adaptive")).unwrap();
    assert!(!fixed.stable, "fixed: {fixed:?}");
    assert!(adaptive.stable && adaptive.max_speed < 3.4, "adaptive: {adaptive:?}");
}

/// The paper's viscosity at 10 x 1e-4 s, three times the explicit limit: the explicit
/// term blows up, the implicit solve does not.
#[test]
fn implicit_viscosity_survives_10x_dt() {
    let runs = stability::viscosity(&[10.0], 0.03);
    let explicit = runs.iter().find(|r| r.method == "explicit").unwrap();
    let implicit = runs.iter().find(|r| r.method == "implicit").unwrap();
    assert!(!explicit.stable, "explicit: {explicit:?}");
    assert!(implicit.stable, "implicit: {implicit:?}");
}
