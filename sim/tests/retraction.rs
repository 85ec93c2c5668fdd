//! The thin film's hole opens at Taylor-Culick's speed, `sqrt(2 sigma / (rho h_film))`
//! (Taylor 1959; Culick 1960; ../shared/reference/README.md), at two thicknesses, at the
//! bubble scene's time step: a 100 mm film with a 5 mm hole, the rim speed fitted while
//! the hole grows from 25 to 45 mm. Measured when the test was written: 0.93 (10 um) and
//! 0.95 (20 um) of Taylor-Culick, still rising (0.89 from 9 mm on): the bound is 10%.

use sim::retraction;

fn check(h: f64, dt: f64) {
    let spec = retraction::spec(1e-3, 0.1, 2, 0.005, Some(h), 1e-6, dt, 0.0727);
    let r = retraction::run(spec, 0.0, 0.025, 0.045, 2000).unwrap();
    let ratio = r.speed / r.taylor_culick;
    assert!((ratio - 1.0).abs() < 0.10, "h_film {h} m: rim {} m/s against Taylor-Culick {} m/s", r.speed, r.taylor_culick);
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
    let last = *r.radii.last().unwrap();
    assert!((last - 0.005).abs() <= 1e-3, "the hole moved to {last} m");
}
