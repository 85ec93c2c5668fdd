//! The rim-driven thin film (`sim::models::film::rim`): on a flat film its hole opens at
//! Taylor-Culick's speed `sqrt(2 sigma / (rho h_film))` (Taylor 1959; Culick 1960;
//! ../shared/reference/README.md) by Culick's momentum balance, with no fitted constant.
//! A 100 mm film, a 5 mm hole nucleated at its centre at t = 0, the speed at which the
//! intact film is swept into the rim fitted while the hole grows from 25 to 45 mm, within
//! 5% of Taylor-Culick's speed.

use sim::models::film::{FilmSpec, RimFilm, Rupture};
use sim::cases::retraction;

fn rim_speed(h: f64, dt: f64) -> retraction::Retraction {
    let mut spec = retraction::spec(1e-3, 0.1, 2, 0.0, Some(h), 1e-6, dt, 0.0727);
    let hole = Rupture { time: 0.0, polar_deg: 0.0, azimuth_deg: 0.0, radius: 5.0 };
    spec.film = Some(FilmSpec::Rim(RimFilm::new(h, Some(hole))));
    retraction::run(spec, 0.0, 0.025, 0.045, 2000).unwrap()
}

fn check(h: f64) {
    let r = rim_speed(h, 1e-4);
    let ratio = r.speed / r.taylor_culick;
    assert!(r.by_sweep);
    assert!((ratio - 1.0).abs() < 0.05, "h_film {h} m: rim {} m/s against Taylor-Culick {} m/s ({} steps)", r.speed, r.taylor_culick, r.steps);
}

#[test]
fn rim_film_opens_at_taylor_culick_10_um() {
    check(1e-5);
}

#[test]
fn rim_film_opens_at_taylor_culick_20_um() {
    check(2e-5);
}
