//! CI-size variants of the validation cases (`pipeline validate --quick`), each with an
//! error bound, so that a physics regression fails CI. The bounds are the errors measured
//! when the cases were added, with a margin; see `pipeline validate` for the figures.

use pipeline::validate;

#[test]
fn lattice_constants_match_the_reference() {
    for r in validate::lattice() {
        assert!(r.error < 1e-3, "{}: {}", r.setting, r.error);
    }
}

/// Measured 7.4% (5.8% against the half-spacing-shifted profile) at l0 = 4 mm; the
/// spurious motion of the free surface (0.3 m/s) is what remains to cut.
#[test]
fn hydrostatic_pressure_within_8_percent() {
    let r = validate::hydrostatic(0.004, 0.04, 0.3).unwrap();
    assert!(r[0].error < 0.08, "{} {}", r[0].error, r[0].detail);
    assert!(r[1].error < 0.07, "{} {}", r[1].error, r[1].detail);
}

/// Measured 6.1% RMS at a/l0 = 6; Koshizuka & Oka's own MPS ran 7-22% ahead of the data.
#[test]
fn dam_break_front_within_15_percent() {
    let r = validate::dam_break(6).unwrap();
    assert!(r[0].error < 0.15, "{}", r[0].error);
}


/// Case 5 at CI size (R = 5 l0): the mode-2 period within 35% of Rayleigh's (measured
/// 25% when the case was added: the free-surface tension model is coarse at 5 l0).
#[test]
fn oscillating_drop_period() {
    let r = validate::oscillating_drop(1e-3, 5e-3, 1e-5).unwrap();
    assert!(r.error < 0.35, "{} {}", r.error, r.detail);
}
