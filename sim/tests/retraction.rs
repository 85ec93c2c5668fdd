//! The thin film's hole opens at Taylor-Culick's speed, `sqrt(2 sigma / (rho h_film))`
//! (Taylor 1959; Culick 1960; ../shared/reference/README.md), at two thicknesses, at the
//! bubble scene's time step: a 100 mm film with a 5 mm hole, the rim speed (the speed at
//! which the intact film is swept into the rim, `sim::cases::retraction`) fitted while the hole
//! grows from 25 to 45 mm, within 5%. Measured when the test was written: 0.985 (10 um)
//! and 0.991 (20 um) of Taylor-Culick; the rim band's inner edge 0.930 and 0.952.

use sim::cases::retraction;

fn check(h: f64, dt: f64) {
    let spec = retraction::spec(1e-3, 0.1, 2, 0.005, Some(h), 1e-6, dt, 0.0727);
    let r = retraction::run(spec, 0.0, 0.025, 0.045, 2000).unwrap();
    let ratio = r.speed / r.taylor_culick;
    assert!(r.by_sweep);
    assert!((ratio - 1.0).abs() < 0.05, "h_film {h} m: rim {} m/s against Taylor-Culick {} m/s", r.speed, r.taylor_culick);
    // The band's inner edge trails the swept radius (the band widens as it gathers) but
    // not by more than the band's compaction allows.
    assert!(r.inner_speed < r.speed && r.inner_speed > 0.85 * r.speed, "inner edge {} m/s", r.inner_speed);
}

#[test]
fn rim_speed_at_10_um() {
    check(1e-5, 1e-4);
}

#[test]
fn rim_speed_at_20_um() {
    check(2e-5, 1e-4);
}

/// The paper's springs pull only when stretched: an unstretched flat film with a hole stays
/// as it is (this is why its bubble needs the dome's sag to tear).
#[test]
fn paper_springs_do_not_retract_an_unstretched_film() {
    let spec = retraction::spec(1e-3, 0.03, 2, 0.005, None, 1e-6, 1e-4, 0.0727);
    let r = retraction::run(spec, 0.0, 0.006, 0.010, 100).unwrap();
    let last = *r.inner.last().unwrap();
    assert!((last - 0.005).abs() <= 1e-3, "the hole moved to {last} m");
}
