//! The bubble scene's tests: particle counts against the paper's, the floating and open
//! shapes, the checks' refusals.

use super::*;
use crate::scenes::{wall_layers, Geometry};

/// The paper's scene at l0 = 1 mm: counts within 5% of the paper's (water 72,820, air
/// 4,224, film 1,360, wall 57,952), air last in the arrays.
#[test]
fn bubble_counts_match_the_paper() {
    let p = Geometry::Bubble(Bubble::default()).build(1e-3, 3.1e-3);
    let c = p.count_by_frame_code();
    for (got, paper, what) in [(c[0], 72_820, "water"), (c[3], 4_224, "air"), (c[2], 1_360, "film"), (c[4], 57_952, "wall")] {
        let err = (got as f64 / paper as f64 - 1.0).abs();
        assert!(err < 0.05, "{what}: {got} against the paper's {paper}");
    }
    let first_air = p.kind.iter().position(|k| *k == Kind::Air).unwrap();
    assert!(p.kind[first_air..].iter().all(|k| *k == Kind::Air));
}

/// The open cavity at l0 = 0.5 mm is water and walls only, and holds the flat tank's
/// water to 0.3%: the floating cavity displaces none on balance (the meniscus raises what
/// the cavity takes; module young_laplace), and the lip's rounding takes 59 mm^3 (0.08%,
/// the reference's figure). The cavity alone is 1,872 mm^3 (2.5%): a cavity built the
/// wrong way round, or the meniscus left out, is far outside.
#[test]
fn the_open_cavity_is_water_only_and_keeps_the_tanks_volume() {
    let b = Bubble { shape: BubbleShape::OpenCavity, water_depth: 0.02, tank_height: 0.03, ..Bubble::default() };
    b.check().unwrap();
    let l0 = 5e-4;
    let p = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
    let c = p.count_by_frame_code();
    assert_eq!((c[1], c[2], c[3]), (0, 0, 0), "surface, film, air: {c:?}");
    let volume = c[0] as f64 * l0.powi(3);
    let flat = b.tank_width * b.tank_width * b.water_depth;
    assert!((volume / flat - 1.0).abs() < 3e-3, "water {:.1} mm^3 against the flat tank's {:.1} mm^3", volume * 1e9, flat * 1e9);
}

/// The open cavity's lip radius is refused on another shape, and where the lip cannot
/// hold it, naming the key.
#[test]
fn a_lip_radius_is_the_open_cavitys_and_must_fit() {
    let floating = Bubble { shape: BubbleShape::Floating, lip_radius: Some(1e-3), ..Bubble::default() };
    assert!(floating.check().unwrap_err().contains("geometry.lip_radius"));
    let huge = Bubble { shape: BubbleShape::OpenCavity, lip_radius: Some(0.05), ..Bubble::default() };
    assert!(huge.check().unwrap_err().contains("geometry.lip_radius"));
}

/// The paper's hemisphere written out on its own, with no shape dispatch, to pin the
/// default shape's particles.
fn hemisphere_before_floating(b: &Bubble, l0: f64, re: f64) -> Particles {
    let g = Lattice { l0, layers: wall_layers(l0, re) };
    let n = [g.count(b.tank_width), g.count(b.tank_width), g.count(b.tank_height)];
    let c = DVec3::new(0.5 * b.tank_width, 0.5 * b.tank_width, b.water_depth);
    let (r_air, r_film) = (b.radius, b.radius + b.film_thickness);
    let mut p = Particles::default();
    let mut air = Vec::new();
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let x = g.at(i, j, k);
                let r = x.distance(c);
                if r < r_air {
                    air.push(x);
                } else if x.z < b.water_depth {
                    p.push(x, Kind::Water);
                } else if r < r_film {
                    p.push(x, Kind::Film);
                }
            }
        }
    }
    g.walls(&mut p, n);
    for x in air {
        p.push(x, Kind::Air);
    }
    p
}

fn floating() -> Bubble {
    Bubble { shape: BubbleShape::Floating, ..Bubble::default() }
}

/// The default shape is the hemisphere, its particles bit for bit those of the builder
/// before the floating shape (1 mm and 2 mm, the paper's scene and its coarse sibling),
/// and its serialised form (the cache's key) unchanged: no new key appears.
#[test]
fn hemisphere_is_unchanged() {
    for (b, l0) in [
        (Bubble::default(), 1e-3),
        (Bubble { film_thickness: 0.0036, ..Bubble::default() }, 2e-3),
    ] {
        let want = hemisphere_before_floating(&b, l0, 3.1 * l0);
        let got = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
        assert_eq!(got.kind, want.kind, "kinds at l0 = {l0}");
        assert!(got.position.iter().zip(&want.position).all(|(a, b)| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits)), "positions at l0 = {l0}");
        assert_eq!(Geometry::Bubble(b.clone()).bubble(), Some((DVec3::new(0.025, 0.025, 0.03), 0.01)));
        assert_eq!(Geometry::Bubble(b.clone()).film_radius(), Some(0.01));
    }
    let json = serde_json::to_value(Geometry::Bubble(Bubble::default())).unwrap();
    let keys: Vec<&String> = json.as_object().unwrap().keys().collect();
    assert_eq!(keys, ["film_thickness", "kind", "radius", "tank_height", "tank_width", "water_depth"]);
    let back: Geometry = serde_json::from_value(json).unwrap();
    assert_eq!(back, Geometry::Bubble(Bubble::default()));
}

/// The keys of the floating shape parse, and only the floating shape takes the
/// equilibrium's constants.
#[test]
fn shape_keys() {
    let g: Geometry = serde_json::from_str(
        r#"{"kind": "bubble", "tank_width": 0.05, "tank_height": 0.076, "water_depth": 0.03, "radius": 0.01, "film_thickness": 0.0018, "shape": "floating", "sigma": 0.0727}"#,
    )
    .unwrap();
    let Geometry::Bubble(b) = &g else { panic!() };
    assert_eq!((b.shape, b.sigma, b.density, b.gravity), (BubbleShape::Floating, Some(0.0727), None, None));
    assert!(g.check().is_ok());
    let bad = Bubble { sigma: Some(0.07), ..Bubble::default() };
    assert!(bad.check().unwrap_err().contains("geometry.sigma"));
    assert!(serde_json::from_str::<Geometry>(r#"{"kind": "bubble", "tank_width": 0.05, "tank_height": 0.076, "water_depth": 0.03, "radius": 0.01, "film_thickness": 0.0018, "shape": "round"}"#).is_err());
}

/// A floating bubble that does not fit is refused, naming the key: a tank too narrow
/// for the meniscus, walls too low for the cap, a floor too close to the cavity.
#[test]
fn floating_must_fit() {
    assert_eq!(floating().check(), Ok(()), "the paper's tank holds the 10 mm floating bubble");
    let narrow = Bubble { tank_width: 0.04, ..floating() };
    let e = narrow.check().unwrap_err();
    assert!(e.starts_with("geometry.tank_width") && e.contains("capillary length"), "{e}");
    // The open cavity's meniscus falls with its lip: 2.5 capillary lengths of room, which the
    // 40 mm tank has (2.78) and a 36 mm one has not (2.05).
    let open = |w| Bubble { tank_width: w, water_depth: 0.02, tank_height: 0.036, shape: BubbleShape::OpenCavity, ..floating() };
    assert_eq!(open(0.04).check(), Ok(()));
    assert!(open(0.036).check().unwrap_err().contains("2.5 capillary lengths"));
    let low = Bubble { tank_height: 0.04, ..floating() };
    assert!(low.check().unwrap_err().starts_with("geometry.tank_height"));
    let shallow = Bubble { water_depth: 0.004, ..floating() };
    assert!(shallow.check().unwrap_err().starts_with("geometry.water_depth"));
    let odd = Bubble { gravity: Some(0.0), ..floating() };
    assert!(odd.check().unwrap_err().contains("gravity"));
}

/// The floating shape at l0 = 1 mm and 2 mm: the air holds the profile's volume
/// (`4/3 pi R^3`) within a few percent and comes last; the water is the flat tank's
/// (the weightless bubble raises as much water in its meniscus as its cavity displaces:
/// the force balance of `young_laplace`); the film covers the cap; the sphere is the
/// cap's.
#[test]
fn floating_counts() {
    let b = floating();
    let prof = b.profile().unwrap();
    let (c, rc) = Geometry::Bubble(b.clone()).bubble().unwrap();
    assert_eq!(rc, prof.cap_radius);
    assert!((c - DVec3::new(0.025, 0.025, 0.03 + prof.cap_centre_height)).length() < 1e-15);
    assert_eq!(Geometry::Bubble(b.clone()).film_radius(), Some(prof.cap_radius));
    // The shell of the film over the cap: its sphere's shell within the cap's cone.
    let shell = |t: f64| 2.0 * std::f64::consts::PI / 3.0 * ((prof.cap_radius + t).powi(3) - prof.cap_radius.powi(3)) * (1.0 - prof.foot_angle.cos());
    for (l0, film_thickness, air_tol) in [(1e-3, 0.0018, 0.02), (2e-3, 0.0036, 0.05)] {
        let b = Bubble { film_thickness, ..floating() };
        let p = Geometry::Bubble(b.clone()).build(l0, 3.1 * l0);
        let n = p.count_by_frame_code();
        let cell = l0.powi(3);
        let air = n[3] as f64 * cell;
        let water = n[0] as f64 * cell;
        let film = n[2] as f64 * cell;
        let flat = b.tank_width.powi(2) * b.water_depth;
        eprintln!(
            "l0 = {l0}: water {}, air {}, film {}, wall {}; air {:.4e} m^3 against {:.4e}; water {:.4e} against the flat tank's {:.4e}; film {:.4e} against the shell's {:.4e}",
            n[0], n[3], n[2], n[4], air, prof.volume(), water, flat, film, shell(film_thickness)
        );
        assert!((air / prof.volume() - 1.0).abs() < air_tol, "l0 = {l0}: air {air} m^3 against {}", prof.volume());
        assert!((water / flat - 1.0).abs() < 0.01, "l0 = {l0}: water {water} m^3 against {flat}");
        assert!((film / shell(film_thickness) - 1.0).abs() < 0.1, "l0 = {l0}: film {film} m^3 against {}", shell(film_thickness));
        let first_air = p.kind.iter().position(|k| *k == Kind::Air).unwrap();
        assert!(p.kind[first_air..].iter().all(|k| *k == Kind::Air));
        assert_eq!(n[4], hemisphere_before_floating(&Bubble { film_thickness, ..Bubble::default() }, l0, 3.1 * l0).count_by_frame_code()[4], "walls as the hemisphere's");
        // No air below the cavity's bottom or above the cap; all film outside the cap.
        for (x, k) in p.position.iter().zip(&p.kind) {
            let z = x.z - b.water_depth;
            match k {
                Kind::Air => assert!(z > -prof.depth && z < prof.apex_height),
                Kind::Film => assert!(x.distance(c) >= prof.cap_radius && z > 0.0),
                _ => {}
            }
        }
    }
}
