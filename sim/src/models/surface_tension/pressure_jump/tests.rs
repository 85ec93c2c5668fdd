use super::*;

/// The smoothed mean curvature `kappa` (1/m) at every `Surface` particle (zero elsewhere)
/// by the quadric fit, as the model computes it by default: the centres lying `depth` (in
/// units of `l0`) inside the surface, the surface mirrored across the `walls` of a box tank.
fn curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Vec<f64> {
    filtered(raw_curvatures(p, nb, CurvatureFit::Quadric, re, l0, depth, walls), nb, re, true)
}

/// [`curvatures`] without the average: each surface particle's own fit.
fn fitted_curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>) -> Vec<f64> {
    filtered(raw_curvatures(p, nb, CurvatureFit::Quadric, re, l0, depth, walls), nb, re, false)
}

/// The curvature by the normals' fit, averaged once over the surface neighbours if `average`.
fn normal_curvatures(p: &Particles, nb: &Neighbours, re: f64, l0: f64, depth: f64, walls: Option<(DVec3, DVec3)>, average: bool) -> Vec<f64> {
    filtered(raw_curvatures(p, nb, CurvatureFit::Normals, re, l0, depth, walls), nb, re, average)
}

/// The water of a cubic lattice of spacing `l0` (m) inside a ball of radius `r` l0 about
/// the origin, or inside a cylinder of that radius along z (17 layers), its free surface
/// marked by the centroid test; with its neighbour lists at `re` (m).
fn lattice_shape(r: f64, ball: bool, l0: f64, re: f64) -> (Particles, Neighbours) {
    let mut p = Particles::default();
    let m = r as i64 + 1;
    let zs = if ball { m } else { 8 };
    for k in -zs..=zs {
        for j in -m..=m {
            for i in -m..=m {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + if ball { 0.5 } else { 0.0 });
                let inside = if ball { x.length() < r } else { x.truncate().length() < r };
                if inside {
                    p.push(x * l0, Kind::Water);
                }
            }
        }
    }
    let nb = Neighbours::build(&p.position, re, |_| true);
    let n: Vec<f64> = (0..p.len()).map(|i| nb.of(i).1.iter().map(|&d| weight(d, re)).sum()).collect();
    let n0 = crate::numerics::kernel::lattice_constants(l0, re, 3).0;
    let surface = crate::models::free_surface::FreeSurface::Centroid { offset: 0.25, extrapolation: Default::default() };
    let ops = crate::numerics::operators::Operators { dim: 3, re, n0, lambda: 0.0, kernel: crate::numerics::kernel::Kernel::Paper };
    surface.classify(&mut p.kind, &n, 0.97 * n0, &p.position, &nb, &ops, l0);
    (p, nb)
}

/// A standing wave `h = A cos(k x)` of wavelength `lambda` l0, `A` a twentieth of it, its
/// surface particles on it over six layers of water (spacing `l0`, m): the particles, their
/// lists at `re` (m), the crest's index and `A k^2` (1/m), the crest's curvature.
fn standing_wave(lambda: f64, l0: f64, re: f64) -> (Particles, Neighbours, usize, f64) {
    let (amp, k) = (0.05 * lambda * l0, std::f64::consts::TAU / (lambda * l0));
    let mut p = Particles::default();
    let nx = (3.0 * lambda) as i64;
    for j in -8..=8 {
        for i in -nx..=nx {
            let x = i as f64 * l0;
            for m in 0..6 {
                p.push(DVec3::new(x, j as f64 * l0, amp * (k * x).cos() - m as f64 * l0), if m == 0 { Kind::Surface } else { Kind::Water });
            }
        }
    }
    let nb = Neighbours::build(&p.position, re, |_| true);
    let crest = (0..p.len()).find(|&i| p.kind[i] == Kind::Surface && p.position[i].x.abs() < 1e-9 && p.position[i].y.abs() < 1e-9).unwrap();
    (p, nb, crest, amp * k * k)
}

/// A ball of radius 10 l0, its free surface marked by the centroid test and its centres
/// on the sphere half a spacing inside the surface: the fitted curvature is 2 / R within
/// 5%, and varies by less than a fifth of it.
#[test]
fn a_lattice_ball_reads_two_over_its_radius() {
    let l0 = 1e-3;
    let big_r = 10.0;
    let re = 3.1 * l0;
    let (mut p, _) = lattice_shape(big_r, true, l0, re);
    let surface: Vec<bool> = p.kind.iter().map(|k| *k == Kind::Surface).collect();
    // The lattice's terraces are flat over the fit's reach (the pole's spans 3.1 l0):
    // the fit is checked on the sphere they approximate, the shell's centres moved onto
    // the radius R - l0/2.
    for i in (0..p.len()).filter(|&i| surface[i]) {
        p.position[i] = p.position[i].normalize() * (big_r - 0.5) * l0;
    }
    let nb = Neighbours::build(&p.position, re, |_| true);
    let kappa = curvatures(&p, &nb, re, l0, 0.5, None);
    let on: Vec<f64> = (0..p.len()).filter(|&i| surface[i]).map(|i| kappa[i]).collect();
    let mean = on.iter().sum::<f64>() / on.len() as f64;
    let want = 2.0 / (big_r * l0);
    eprintln!("mean kappa {mean:.2} 1/m against {want:.2}");
    assert!((mean / want - 1.0).abs() < 0.05, "mean kappa {mean:.2} 1/m against {want:.2}");
    let spread = on.iter().map(|k| (k - mean).powi(2)).sum::<f64>().sqrt() / (on.len() as f64).sqrt();
    assert!(spread < 0.2 * want, "kappa spread {spread:.2} 1/m");
}

/// A standing wave `h = A cos(k x)` meeting a wall at `x = 0` at right angles (its
/// crest at the wall), 2.5 l0 high and 12 l0 long, the surface particles on it and the
/// wall's particles beside the water: at the contact line the fit with the wall's
/// mirror images reads the wave's curvature `A k^2 / (1 + (A k sin kx)^2)^1.5` within
/// 10%, as a fit in the open does one wavelength away; the normals' fit, its normals
/// mirrored too, reads the contact line as it reads the open (within 10% of the ratio).
#[test]
fn the_contact_line_reads_the_waves_curvature() {
    let l0 = 1e-3;
    let (amp, k) = (1.25 * l0, std::f64::consts::TAU / (12.0 * l0));
    let h = |x: f64| amp * (k * x).cos();
    let exact = |x: f64| amp * k * k * (k * x).cos() / (1.0 + (amp * k * (k * x).sin()).powi(2)).powf(1.5);
    let mut p = Particles::default();
    for j in -6..=6 {
        let y = j as f64 * l0;
        for i in 0..24 {
            let x = (i as f64 + 0.5) * l0;
            for m in 0..6 {
                p.push(DVec3::new(x, y, h(x) - m as f64 * l0), if m == 0 { Kind::Surface } else { Kind::Water });
            }
        }
        for i in 0..4 {
            for m in -8..=4 {
                p.push(DVec3::new(-(i as f64 + 0.5) * l0, y, m as f64 * l0), Kind::Wall);
            }
        }
    }
    let re = 3.1 * l0;
    let nb = Neighbours::build(&p.position, re, |_| true);
    let walls = Some((DVec3::new(0.0, -1.0, -1.0), DVec3::ONE));
    let at = |x: f64| (0..p.len()).find(|&i| p.kind[i] == Kind::Surface && (p.position[i].x - x).abs() < 1e-9 && p.position[i].y.abs() < 1e-9).unwrap();
    let (edge, open) = (at(0.5 * l0), at(12.5 * l0));
    let fit = |i: usize, walls| fitted_curvature(&p, &nb, i, re, l0, 0.0, walls).unwrap();
    let (mirrored, one_sided, far) = (fit(edge, walls), fit(edge, None), fit(open, walls));
    let (want_edge, want_far) = (exact(0.5 * l0), exact(12.5 * l0));
    eprintln!("contact line: mirrored {mirrored:.1}, one-sided {one_sided:.1}, exact {want_edge:.1} 1/m; in the open {far:.1} against {want_far:.1}");
    assert!((far / want_far - 1.0).abs() < 0.1, "in the open: {far:.1} 1/m against {want_far:.1}");
    assert!((mirrored / want_edge - 1.0).abs() < 0.1, "at the contact line: {mirrored:.1} 1/m against {want_edge:.1}");
    // The normals' fit mirrors the normals with the positions.
    let normals = surface_normals(&p, &nb, re, walls);
    let by_normals = |i: usize| normal_fit_curvature(&p, &nb, &normals, i, re, l0, 0.0, walls).unwrap();
    let (edge_n, far_n) = (by_normals(edge), by_normals(open));
    eprintln!("normals' fit: contact line {edge_n:.1}, in the open {far_n:.1} 1/m");
    assert!((edge_n / far_n - want_edge / want_far).abs() < 0.1 * want_edge / want_far, "normals' fit: contact line {edge_n:.1}, in the open {far_n:.1} 1/m");
}

/// A standing wave `h = A cos(k x)` (A a twentieth of its wavelength), its surface
/// particles on it: the fitted and averaged curvature at its crest against `A k^2`
/// rises with the wavelength, is within 10% of it at 24 l0 and within 25% at 12 l0
/// (the module doc's resolution); the fit alone (`curvature_average = false`) reads more
/// of it at every wavelength, within 10% at 12 l0.
#[test]
fn a_short_wave_reads_low() {
    let l0 = 1e-3;
    let read = |lambda: f64, average: bool| {
        let re = 3.1 * l0;
        let (p, nb, crest, exact) = standing_wave(lambda, l0, re);
        let kappa = if average { curvatures(&p, &nb, re, l0, 0.0, None) } else { fitted_curvatures(&p, &nb, re, l0, 0.0, None) };
        kappa[crest] / exact
    };
    let lambdas = [6.0, 8.0, 12.0, 24.0];
    let reads: Vec<(f64, f64)> = lambdas.iter().map(|&l| (l, read(l, true))).collect();
    let fits: Vec<(f64, f64)> = lambdas.iter().map(|&l| (l, read(l, false))).collect();
    eprintln!("wavelength (l0), read / exact: averaged {reads:.2?}, fit alone {fits:.2?}");
    assert!(reads.windows(2).all(|w| w[1].1 > w[0].1), "{reads:?}");
    assert!((reads[3].1 - 1.0).abs() < 0.1 && (reads[2].1 - 1.0).abs() < 0.25, "{reads:?}");
    assert!(fits.iter().zip(&reads).all(|(f, r)| f.1 > r.1 && f.1 < 1.05), "{fits:?} against {reads:?}");
    assert!((fits[2].1 - 1.0).abs() < 0.1, "{fits:?}");
}

/// Lattice shapes as built (a ball of radius `r` l0, or a cylinder along z), their
/// surface marked by the centroid test: the mean curvature of their surface particles
/// (the cylinder's within 2 l0 of its middle) by the quadric fit and by the normals'
/// fit, neither averaged, centres at depth 0.5 l0.
fn thin_shape_reads(r: f64, ball: bool) -> (f64, f64) {
    let l0 = 1e-3;
    let re = 3.1 * l0;
    let (p, nb) = lattice_shape(r, ball, l0, re);
    let normals = surface_normals(&p, &nb, re, None);
    let (mut q, mut f, mut c) = (0.0, 0.0, 0.0);
    for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface && (ball || p.position[i].z.abs() < 2.0 * l0)) {
        q += fitted_curvature(&p, &nb, i, re, l0, 0.5, None).unwrap_or(0.0);
        f += normal_fit_curvature(&p, &nb, &normals, i, re, l0, 0.5, None).unwrap_or(0.0);
        c += 1.0;
    }
    let want = if ball { 2.0 } else { 1.0 } / (r * l0);
    (q / c / want, f / c / want)
}

/// Lattice balls of R = 2-10 l0 and cylinders of R = 2-5 l0, as built: the normals'
/// fit reads 2 / R and 1 / R within 12% on every one (measured 0.96-1.10), where the
/// quadric reads a cylinder of 2 l0 at half its curvature (its surface turns away from
/// the tangent plane within `re`: a jet on the axis of the open cavity).
#[test]
fn the_normals_fit_reads_thin_shapes() {
    let mut reads = Vec::new();
    for (r, ball) in [(2.0, true), (3.0, true), (4.0, true), (6.0, true), (10.0, true), (2.0, false), (3.0, false), (5.0, false)] {
        let (quadric, normals) = thin_shape_reads(r, ball);
        reads.push((r, ball, quadric, normals));
        assert!((normals - 1.0).abs() < 0.12, "{} of R = {r} l0: the normals' fit reads {normals:.3} of its curvature", if ball { "ball" } else { "cylinder" });
    }
    eprintln!("(R / l0, ball, quadric, normals): {reads:.3?}");
    let (quadric, _) = thin_shape_reads(2.0, false);
    assert!(quadric < 0.6, "the quadric reads {quadric:.3} of a cylinder of 2 l0");
}

/// The normals' fit without the average against the shipped quadric with it, on the
/// standing waves of `a_short_wave_reads_low` and on a flat surface whose particles are
/// jittered by up to 0.15 l0: it reads the waves within 12% of what the quadric and its
/// average read (the normals are themselves averages over `re`), and its noise is under
/// half the quadric fit's alone.
#[test]
fn the_normals_fit_reads_waves_as_the_averaged_quadric() {
    let l0 = 1e-3;
    let re = 3.1 * l0;
    let mut ratios = Vec::new();
    for lambda in [6.0f64, 8.0, 12.0, 24.0] {
        let (p, nb, crest, _) = standing_wave(lambda, l0, re);
        let normals = normal_curvatures(&p, &nb, re, l0, 0.0, None, false)[crest];
        let quadric = curvatures(&p, &nb, re, l0, 0.0, None)[crest];
        ratios.push((lambda, normals / quadric));
    }
    eprintln!("wavelength (l0), normals' fit / averaged quadric: {ratios:.3?}");
    assert!(ratios.iter().all(|(_, r)| (r - 1.0).abs() < 0.12), "{ratios:?}");
    let (p, nb, inner) = jittered_flat(l0, re);
    let normals = normal_curvatures(&p, &nb, re, l0, 0.0, None, false);
    let quadric = fitted_curvatures(&p, &nb, re, l0, 0.0, None);
    let rms = |v: &[f64]| (inner.iter().map(|&i| v[i].powi(2)).sum::<f64>() / inner.len() as f64).sqrt() * l0;
    let (n, q) = (rms(&normals), rms(&quadric));
    eprintln!("noise (1/l0): normals' fit {n:.4}, quadric fit {q:.4}");
    assert!(n < 0.5 * q, "noise: normals' fit {n:.4} against the quadric's {q:.4} / l0");
}

#[test]
fn a_flat_surface_reads_zero() {
    let l0 = 1e-3;
    let mut p = Particles::default();
    for k in -4..=0 {
        for j in -6..=6 {
            for i in -6..=6 {
                p.push(DVec3::new(i as f64, j as f64, k as f64) * l0, if k == 0 { Kind::Surface } else { Kind::Water });
            }
        }
    }
    let re = 3.1 * l0;
    let nb = Neighbours::build(&p.position, re, |_| true);
    let centre = p.position.iter().position(|r| r.length() < 1e-12).unwrap();
    let k = curvatures(&p, &nb, re, l0, 0.5, None)[centre];
    assert!(k.abs() < 1e-6, "kappa {k}");
}

/// The jittered flat surface of `the_normals_fit_reads_waves_as_the_averaged_quadric`
/// (particles moved by up to 0.15 l0 each way, spacing `l0`, m), its lists at `re` (m), and
/// the surface particles 6 l0 or less from its middle.
fn jittered_flat(l0: f64, re: f64) -> (Particles, Neighbours, Vec<usize>) {
    let mut s = 987654321u64;
    let mut rnd = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let mut p = Particles::default();
    for k in -5..=0 {
        for j in -10..=10 {
            for i in -10..=10 {
                let r = DVec3::new(i as f64 + 0.3 * rnd(), j as f64 + 0.3 * rnd(), k as f64 + 0.3 * rnd());
                p.push(r * l0, if k == 0 { Kind::Surface } else { Kind::Water });
            }
        }
    }
    let nb = Neighbours::build(&p.position, re, |_| true);
    let inner = (0..p.len()).filter(|&i| p.kind[i] == Kind::Surface && p.position[i].x.abs() < 6.0 * l0 && p.position[i].y.abs() < 6.0 * l0).collect();
    (p, nb, inner)
}

/// The sharpened curvature (`curvature_sharpen`, `2 kappa - <kappa>`) on the standing waves
/// of `a_short_wave_reads_low`: by either fit it reads more of a short wave's curvature than
/// the fit alone, within 10% of `A k^2` at 8-24 l0 by the quadric, where the averaged
/// quadric reads 0.61 at 8 l0; its noise on the jittered flat surface is at most 2.2 times
/// the fit alone's (the unsharp mask's gain at the shortest wavelengths, two).
#[test]
fn the_sharpened_curvature_reads_short_waves() {
    let l0 = 1e-3;
    let re = 3.1 * l0;
    let mut rows = Vec::new();
    for lambda in [6.0f64, 8.0, 12.0, 24.0] {
        let (p, nb, crest, exact) = standing_wave(lambda, l0, re);
        let read = |fit: CurvatureFit| raw_curvatures(&p, &nb, fit, re, l0, 0.0, None)[crest].unwrap() / exact;
        let sharp = |fit: CurvatureFit| sharpen(&raw_curvatures(&p, &nb, fit, re, l0, 0.0, None), &nb, re)[crest] / exact;
        rows.push((lambda, read(CurvatureFit::Quadric), sharp(CurvatureFit::Quadric), read(CurvatureFit::Normals), sharp(CurvatureFit::Normals)));
    }
    eprintln!("wavelength (l0), read / exact: quadric fit, sharpened; normals' fit, sharpened: {rows:.3?}");
    for &(lambda, q, qs, n, ns) in &rows {
        assert!(qs > q && ns > n, "at {lambda} l0 the sharpened curvature reads less than the fit: {rows:.3?}");
        if lambda >= 8.0 {
            assert!((qs - 1.0).abs() < 0.1, "at {lambda} l0 the sharpened quadric reads {qs:.3}");
        }
    }
    let (p, nb, inner) = jittered_flat(l0, re);
    let rms = |v: &[f64]| (inner.iter().map(|&i| v[i].powi(2)).sum::<f64>() / inner.len() as f64).sqrt() * l0;
    let raw = raw_curvatures(&p, &nb, CurvatureFit::Quadric, re, l0, 0.0, None);
    let fit: Vec<f64> = raw.iter().map(|k| k.unwrap_or(0.0)).collect();
    let (f, s) = (rms(&fit), rms(&sharpen(&raw, &nb, re)));
    eprintln!("noise (1/l0): quadric fit {f:.4}, sharpened {s:.4}");
    assert!(s < 2.2 * f, "noise: sharpened {s:.4} against the fit's {f:.4} / l0");
}
