//! The collapse of the open cavity against the axisymmetric reference: the floating
//! bubble's cavity, its cap gone at t = 0, computed by Basilisk at R/64 and R/128
//! (../shared/reference/basilisk_floating/: the curve of the surface on the axis, 0 to
//! 90 ms every 0.5 ms, and the key figures of its `postprocess.py`), with the same case at
//! R/8, R/16 and R/32 drawn beside it (`tests/data/open_cavity_axis_height_coarse.md`):
//! what a grid solver gives at the particle spacings the cases can afford.

use anyhow::{bail, Result};
use serde::Deserialize;
use sim::scenes::BubbleShape;
use sim::numerics::operators::outer;
use sim::state::events::{axis_top, joined_to_pool, LINK};
use sim::output::frame;
use sim::{Geometry, Kind, Simulation};

use super::{Curve, Figure, Input, Outcome};

/// The reference's curve: `t_ms, h_axis_mm_R64, h_axis_mm_R128` (the surface on the axis
/// above the still level, mm), compiled in so the command runs from any folder.
const REFERENCE_CSV: &str = include_str!("../../../tests/data/open_cavity_axis_height.csv");

/// The same case on coarser grids: `t_ms, h_axis_mm_R8, h_axis_mm_R16, h_axis_mm_R32`
/// (how they were made: `tests/data/open_cavity_axis_height_coarse.md`).
const COARSE_CSV: &str = include_str!("../../../tests/data/open_cavity_axis_height_coarse.csv");

/// The reference's free surface h(r) at R/128 (profiles_R128.csv): `r_mm` every 0.25 mm
/// from 0 to 30 mm, then a column `h_mm_t<T>ms` per time T = 0, 5, ..., 50, 60, 70, 80, 90.
const PROFILES_CSV: &str = include_str!("../../../tests/data/open_cavity_profiles_R128.csv");

/// The profiles are compared in two parts: the core, within [`CORE_MM`] of the axis (the
/// narrow cavity the converging waves dig, 1.3 mm wide at 31 ms in the reference, and the
/// mound, 6 mm wide at half its height), and the rest out to [`OUTER_MM`] (short of the
/// 40 mm tank's walls at 20 mm).
const CORE_MM: f64 = 4.0;
const OUTER_MM: f64 = 18.0;

/// The reference's key figures at R/128 (key_figures.json, "rounded_rim_0.15R (main)"):
/// the surface on the axis rises above the level at 31.496 ms, peaks (its 1 ms running
/// median) at 3.853 mm at 44.0 ms and is back below the level at 78.944 ms.
const RISE_MS: f64 = 31.496;
const PEAK_MM: f64 = 3.853;
const PEAK_MS: f64 = 44.0;
const BELOW_MS: f64 = 78.944;
/// The reference's smooth mound at R/128 (key_figures.json, `mound_fit_peak_mm` and `_ms`,
/// [`mound_fit`]): 3.859 mm at 44.0 ms.
const MOUND_MM: f64 = 3.859;
const MOUND_MS: f64 = 44.0;
/// The smooth mound's fit spans r = 0.5-3 mm, and its peak is sought over 30-70 ms, as the
/// reference's postprocess.py does.
const MOUND_FROM_MM: f64 = 0.5;
const MOUND_TO_MM: f64 = 3.0;
const MOUND_WINDOW_MS: (f64, f64) = (30.0, 70.0);
/// The RMS difference is taken over 0 to 85 ms.
const RMS_TO_MS: f64 = 85.0;
/// The curve is sampled every 0.5 ms, as the reference's.
const SAMPLE_MS: f64 = 0.5;

/// The curves of a CSV `t_ms, h_1, ..., h_n` (a header line first): `(t ms, h mm)` per
/// column after the time, rows of another width left out.
fn curves(csv: &str, n: usize) -> Vec<Vec<(f64, f64)>> {
    let mut curves = vec![Vec::new(); n];
    for line in csv.lines().skip(1) {
        let v: Vec<f64> = line.split(',').filter_map(|x| x.trim().parse().ok()).collect();
        if v.len() == n + 1 {
            for (curve, h) in curves.iter_mut().zip(&v[1..]) {
                curve.push((v[0], *h));
            }
        }
    }
    curves
}

/// The reference's curves: `(t ms, h mm)` at R/64 and at R/128.
fn reference() -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let mut c = curves(REFERENCE_CSV, 2).into_iter();
    (c.next().unwrap_or_default(), c.next().unwrap_or_default())
}

/// The coarse grids' curves, `(label, (t ms, h mm))`, finest last.
fn coarse_references() -> Vec<(String, Vec<(f64, f64)>)> {
    ["R/8", "R/16", "R/32"].iter().map(|g| format!("Basilisk {g}")).zip(curves(COARSE_CSV, 3)).collect()
}

/// The reference's profiles: the radii (mm) and, per listed time up to [`RMS_TO_MS`],
/// `(t ms, h mm at each radius)`; t = 0 (the shape as built) left out.
fn reference_profiles() -> (Vec<f64>, Vec<(f64, Vec<f64>)>) {
    let mut lines = PROFILES_CSV.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let times: Vec<f64> = header[1..].iter().map(|c| c.trim_start_matches("h_mm_t").trim_end_matches("ms").parse().unwrap_or(f64::NAN)).collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').filter_map(|x| x.trim().parse().ok()).collect()).filter(|v: &Vec<f64>| v.len() == header.len()).collect();
    let r = rows.iter().map(|v| v[0]).collect();
    let profiles = times.iter().enumerate().filter(|(_, t)| **t > 0.0 && **t <= RMS_TO_MS).map(|(j, &t)| (t, rows.iter().map(|v| v[j + 1]).collect())).collect();
    (r, profiles)
}

/// The surface's profile (mm above the level) in rings `width` (m) wide about the axis, out
/// to `upto` (m): half a spacing above the highest water particle of each ring, at the
/// ring's middle radius (mm); a ring without water is left out.
fn surface_profile(water: &[glam::DVec3], axis: glam::DVec3, width: f64, upto: f64, l0: f64, level: f64) -> Vec<(f64, f64)> {
    let rings = (upto / width).ceil() as usize;
    let mut top = vec![f64::NEG_INFINITY; rings];
    for r in water {
        let k = ((r.x - axis.x).hypot(r.y - axis.y) / width) as usize;
        if k < rings {
            top[k] = top[k].max(r.z);
        }
    }
    top.iter().enumerate().filter(|(_, z)| z.is_finite()).map(|(k, z)| ((k as f64 + 0.5) * width * 1e3, (z + 0.5 * l0 - level) * 1e3)).collect()
}

/// The water that is still joined to the pool ([`joined_to_pool`]): the drops thrown off
/// the surface are left out of the axis height and the profiles, as the reference leaves
/// out its own.
fn joined(water: Vec<glam::DVec3>, l0: f64) -> Vec<glam::DVec3> {
    let keep = joined_to_pool(&water, LINK * l0);
    water.into_iter().zip(keep).filter(|(_, k)| *k).map(|(r, _)| r).collect()
}

/// The smooth mound (mm above the level), as the reference's postprocess.py `mound_fit`
/// finds it: the value on the axis of the even quartic `a + b r^2 + c r^4` fitted by least
/// squares to the surface's profile on r = 0.5-3 mm, blind to what stands narrower than
/// 0.5 mm on the axis (a needle of a few particles, a bubble popping at the crest). The
/// profile is taken in rings half a spacing wide; `None` with fewer than four of them.
fn mound_fit(water: &[glam::DVec3], axis: glam::DVec3, l0: f64, level: f64) -> Option<f64> {
    let rings: Vec<(f64, f64)> = surface_profile(water, axis, 0.5 * l0, MOUND_TO_MM * 1e-3, l0, level).into_iter().filter(|(r, _)| *r >= MOUND_FROM_MM).collect();
    if rings.len() < 4 {
        return None;
    }
    // Normal equations of the fit, r in mm.
    let (mut m, mut v) = (glam::DMat3::ZERO, glam::DVec3::ZERO);
    for &(r, h) in &rings {
        let row = glam::DVec3::new(1.0, r * r, r.powi(4));
        m += outer(row, 1.0);
        v += row * h;
    }
    (m.determinant().abs() > 1e-12).then(|| (m.inverse() * v).x)
}

/// The peak of the smooth mound over the reference's window ([`MOUND_WINDOW_MS`]): the
/// largest value of its 1 ms running median, and when; `None` without a mound there.
fn mound_peak(mound: &[(f64, Option<f64>)]) -> Option<(f64, f64)> {
    let window: Vec<(f64, f64)> = mound.iter().filter(|(t, _)| *t >= MOUND_WINDOW_MS.0 && *t <= MOUND_WINDOW_MS.1).filter_map(|&(t, h)| h.map(|h| (t, h))).collect();
    (!window.is_empty()).then(|| figures(&window, SAMPLE_MS).peak)
}

/// RMS differences (mm) of measured profiles (`(t ms, profile)`, at the reference's listed
/// times) from the reference's, in the core and beyond it: `(core, outer)`. The reference
/// is interpolated linearly to each ring's radius.
fn profile_rms(measured: &[(f64, Vec<(f64, f64)>)]) -> (f64, f64) {
    let (radii, reference) = reference_profiles();
    let at = |h: &[f64], r: f64| {
        let k = radii.partition_point(|&x| x <= r).clamp(1, radii.len() - 1);
        let w = (r - radii[k - 1]) / (radii[k] - radii[k - 1]);
        h[k - 1] + w * (h[k] - h[k - 1])
    };
    let (mut core, mut outer) = ((0.0, 0usize), (0.0, 0usize));
    for (t, profile) in measured {
        let Some((_, h)) = reference.iter().find(|(tr, _)| (tr - t).abs() < 1e-6) else { continue };
        for &(r, z) in profile {
            let d2 = (z - at(h, r)).powi(2);
            let acc = if r < CORE_MM { &mut core } else { &mut outer };
            acc.0 += d2;
            acc.1 += 1;
        }
    }
    let rms = |(s, n): (f64, usize)| if n > 0 { (s / n as f64).sqrt() } else { f64::NAN };
    (rms(core), rms(outer))
}

/// The still level as built (m): half a spacing over the highest water in the tank's
/// corners, beyond 1.2 half widths from the axis, where the meniscus has fallen below
/// 0.04 mm in a 40 mm tank (0.005 mm in a 50 mm one). Nearer the walls' middles it stands a
/// spacing's fraction higher (0.5 mm at 16 mm from the axis), which a 0.5 mm lattice draws
/// as a layer of its own. `NEG_INFINITY` without water there.
fn level_as_built(water: impl Iterator<Item = [f64; 3]>, axis: glam::DVec3, half: f64, l0: f64) -> f64 {
    water.filter(|r| (r[0] - axis.x).hypot(r[1] - axis.y) > 1.2 * half).map(|r| r[2]).fold(f64::NEG_INFINITY, f64::max) + 0.5 * l0
}

/// Whether `t_ms` is one of the reference's profile times (to [`RMS_TO_MS`]).
fn profile_time(t_ms: f64) -> bool {
    t_ms > 0.0 && t_ms <= RMS_TO_MS && ((t_ms <= 50.0 && (t_ms / 5.0 - (t_ms / 5.0).round()).abs() < 1e-9) || (t_ms / 10.0 - (t_ms / 10.0).round()).abs() < 1e-9)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    /// The surface on the axis is read from the water within this distance of it, in units
    /// of l0 (dimensionless). Default 1: the lattice's columns nearest the axis at every
    /// spacing (0.71 l0 from it at 1 mm).
    #[serde(default = "default_within")]
    within: f64,
}

fn default_within() -> f64 {
    1.0
}

/// The curve's figures as the reference's `postprocess.py` computes them: the first upward
/// crossing of the level (linear between samples), the largest value of the 1 ms running
/// median and its time, the first downward crossing after that peak. A crossing that never
/// comes is `None`.
#[derive(Debug)]
pub struct Figures {
    pub rise: Option<f64>,
    pub peak: (f64, f64),
    pub below: Option<f64>,
}

/// The figures of `curve` (`(t, h)`, evenly sampled every `step` in t).
pub fn figures(curve: &[(f64, f64)], step: f64) -> Figures {
    let cross = |k: usize| {
        let ((t0, h0), (_, h1)) = (curve[k], curve[k + 1]);
        t0 + step * h0 / (h0 - h1)
    };
    let rise = (0..curve.len().saturating_sub(1)).find(|&k| curve[k].1 < 0.0 && curve[k + 1].1 >= 0.0).map(cross);
    // The running median over 1 time unit's worth of samples either side of half of it.
    let half = ((0.5 / step).round() as usize).max(1);
    let median = |k: usize| {
        let mut w: Vec<f64> = curve[k.saturating_sub(half)..(k + half + 1).min(curve.len())].iter().map(|c| c.1).collect();
        w.sort_by(f64::total_cmp);
        w[w.len() / 2]
    };
    let (k_peak, peak) = (0..curve.len()).map(|k| (k, median(k))).fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    let below = (k_peak..curve.len().saturating_sub(1)).find(|&k| curve[k].1 >= 0.0 && curve[k + 1].1 < 0.0).map(cross);
    Figures { rise, peak: (curve[k_peak].0, peak), below }
}

/// The open cavity (a bubble geometry of shape `open_cavity`): the surface on its axis
/// ([`axis_top`] within `params.within` l0 of it, over the water joined to the pool)
/// above the level as built (the top of the water far from the axis at t = 0), every 0.5 ms
/// to the scene's `end_time`, against the reference's R/128 curve: when it rises above the
/// level, its peak's height and time, when it falls back below, and the RMS difference over
/// 0 to 85 ms; the smooth mound's peak ([`mound_fit`]); and the profiles' RMS differences.
pub fn open_cavity_axis(input: &Input) -> Result<Option<Outcome>> {
    let spec = input.scene()?;
    let end = input.end_time()?;
    let params: Params = input.params()?;
    let Geometry::Bubble(b) = &spec.geometry else { bail!("open_cavity_axis needs a bubble geometry of shape \"open_cavity\"") };
    if b.shape != BubbleShape::OpenCavity {
        bail!("open_cavity_axis needs geometry.shape = \"open_cavity\" (the cavity open at t = 0)");
    }
    let (axis, l0, half) = (b.axis(), spec.numerics.l0, 0.5 * b.tank_width);
    let mut s = Simulation::new(spec.clone())?;
    let p = &s.state.particles;
    let level = level_as_built(p.position.iter().zip(&p.kind).filter(|(_, k)| matches!(k, Kind::Water | Kind::Surface)).map(|(r, _)| r.to_array()), axis, half, l0);
    if !level.is_finite() {
        bail!("open_cavity_axis: no water far from the axis to measure the level on");
    }
    let within = params.within * l0;
    let samples = (end * 1e3 / SAMPLE_MS).round() as usize;
    let mut curves = Curves::default();
    for k in 0..=samples {
        let t = k as f64 * SAMPLE_MS * 1e-3;
        s.advance_to(t)?;
        let p = &s.state.particles;
        let water = joined(p.position.iter().zip(&p.kind).filter(|(_, k)| matches!(k, Kind::Water | Kind::Surface)).map(|(r, _)| *r).collect(), l0);
        sample(&mut curves, k as f64 * SAMPLE_MS, &water, axis, within, l0, level);
    }
    let detail = format!("{} particles, {} steps; level as built {:+.3} mm from water_depth", s.state.particles.len(), s.state.clock.step, (level - axis.z) * 1e3);
    Ok(Some(outcome(curves, end * 1e3, detail, true)))
}

/// What is read at each sample: the surface on the axis `(t ms, h mm)`, the smooth mound,
/// and at the reference's profile times the profile.
#[derive(Default)]
struct Curves {
    axis: Vec<(f64, f64)>,
    mound: Vec<(f64, Option<f64>)>,
    profiles: Vec<(f64, Vec<(f64, f64)>)>,
}

/// Reads the sample at `t_ms` from the `water` joined to the pool.
fn sample(c: &mut Curves, t_ms: f64, water: &[glam::DVec3], axis: glam::DVec3, within: f64, l0: f64, level: f64) {
    let h = axis_top(water.iter().copied(), axis, within, l0, level).unwrap_or(f64::NEG_INFINITY);
    c.axis.push((t_ms, h * 1e3));
    c.mound.push((t_ms, mound_fit(water, axis, l0, level)));
    if profile_time(t_ms) {
        c.profiles.push((t_ms, surface_profile(water, axis, l0, OUTER_MM * 1e-3, l0, level)));
    }
}

/// The figures of a measured axis curve (`(t ms, h mm)` every 0.5 ms from t = 0, to
/// `end_ms`) against the reference's R/128 curve, with `detail` about the run.
fn outcome(curves: Curves, end_ms: f64, detail: String, timed: bool) -> Outcome {
    let (r64, r128) = reference();
    let (core_rms, outer_rms) = profile_rms(&curves.profiles);
    let (mound_ms, mound_mm) = mound_peak(&curves.mound).unwrap_or((f64::NAN, f64::NAN));
    let curve = curves.axis;
    let f = figures(&curve, SAMPLE_MS);
    let pairs: Vec<(f64, f64)> = curve.iter().zip(&r128).filter(|(c, _)| c.0 <= RMS_TO_MS + 1e-9).map(|(c, r)| (c.1, r.1)).collect();
    let rms = (pairs.iter().map(|(a, b)| (a - b).powi(2)).sum::<f64>() / pairs.len().max(1) as f64).sqrt();
    let never = |v: Option<f64>| v.unwrap_or(end_ms);
    let (rise, below) = (never(f.rise), never(f.below));
    let show = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{v:.1} ms"));
    let detail = format!("{detail}; t = 0 {:.2} mm; rises {}, peak {:.2} mm at {:.1} ms, back below {}; smooth mound's peak {mound_mm:.2} mm at {mound_ms:.1} ms", curve[0].1, show(f.rise), f.peak.1, f.peak.0, show(f.below));
    Outcome {
        figures: vec![
            Figure::value("rise_ms", "ms", "when the surface on the axis rises above the level (the scene's end if never)", rise),
            Figure::value("rise_diff_ms", "ms", "|rise - 31.5 ms|, against the reference's R/128", (rise - RISE_MS).abs()),
            Figure::value("peak_mm", "mm", "the peak's height above the level (1 ms running median)", f.peak.1),
            Figure::error("peak_error", "relative difference of the peak's height from the reference's 3.853 mm", (f.peak.1 / PEAK_MM - 1.0).abs()),
            Figure::value("peak_ms", "ms", "when it peaks", f.peak.0),
            Figure::value("peak_time_diff_ms", "ms", "|peak time - 44.0 ms|", (f.peak.0 - PEAK_MS).abs()),
            Figure::value("below_ms", "ms", "when the surface falls back below the level after its peak (the scene's end if never)", below),
            Figure::value("below_diff_ms", "ms", "|below - 78.9 ms|", (below - BELOW_MS).abs()),
            Figure::value("rms_mm", "mm", "RMS difference from the reference's R/128 curve over 0-85 ms", rms),
            Figure::error("rms_error", "the RMS difference over the reference's peak height", rms / PEAK_MM),
            Figure::value("mound_peak_mm", "mm", "the smooth mound's peak over 30-70 ms: the quartic fitted to the surface on r = 0.5-3 mm, at the axis (the reference's mound_fit, blind to a needle on the axis)", mound_mm),
            Figure::error("mound_peak_error", "relative difference of the smooth mound's peak from the reference's 3.859 mm", (mound_mm / MOUND_MM - 1.0).abs()),
            Figure::value("mound_peak_ms", "ms", "when the smooth mound peaks", mound_ms),
            Figure::value("mound_peak_time_diff_ms", "ms", "|mound peak time - 44.0 ms|", (mound_ms - MOUND_MS).abs()),
            Figure::value("core_rms_mm", "mm", "RMS difference of the surface h(r) from the reference's within 4 mm of the axis, at its profiles' times 5-80 ms", core_rms),
            Figure::value("outer_rms_mm", "mm", "the same 4-18 mm from the axis", outer_rms),
        ],
        detail,
        timed,
        curve: Some(Curve {
            x_label: "t (ms)".into(),
            y_label: "surface on the axis above the level (mm)".into(),
            points: curve,
            references: coarse_references().into_iter().chain([("Basilisk R/64".into(), r64), ("Basilisk R/128".into(), r128)]).collect(),
        }),
    }
}

/// Parameters of `open_cavity_axis_recorded`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordedParams {
    /// The scene whose frames `OUT/<scene>/frames/` are read: the case's `base`, run with
    /// `pipeline sim --scene <scene>` at a frame every 0.5 ms.
    scene: String,
    #[serde(default = "default_within")]
    within: f64,
}

/// [`open_cavity_axis`] read from the frames of a run made with `pipeline sim` under the
/// output folder (a run too long for the suite, and resumable), which must be written every
/// 0.5 ms (`frame_rate = 2000`); nothing if the scene has not been run. A run not yet at
/// its `end_time` is measured to its last frame, and says so.
pub fn open_cavity_axis_recorded(input: &Input) -> Result<Option<Outcome>> {
    let p: RecordedParams = input.params()?;
    let spec = input.scene()?;
    let Geometry::Bubble(b) = &spec.geometry else { bail!("open_cavity_axis_recorded needs a bubble geometry of shape \"open_cavity\"") };
    if b.shape != BubbleShape::OpenCavity {
        bail!("open_cavity_axis_recorded needs geometry.shape = \"open_cavity\" (the cavity open at t = 0)");
    }
    let dir = input.out.join(&p.scene).join("frames");
    let path = |k: usize| dir.join(format!("frame_{k:06}.h5"));
    if !path(0).exists() {
        return Ok(None);
    }
    let (axis, l0, half) = (b.axis(), spec.numerics.l0, 0.5 * b.tank_width);
    let water = |c: u8| c == Kind::Water.frame_code() || c == Kind::Surface.frame_code();
    let mut curves = Curves::default();
    let (mut level, mut particles) = (f64::NAN, 0);
    let mut k = 0;
    while path(k).exists() {
        let f = frame::read(&path(k))?;
        let t_ms = k as f64 * SAMPLE_MS;
        if (f.meta.time * 1e3 - t_ms).abs() > 1e-6 {
            bail!("{}: at t = {} s, not {t_ms} ms: open_cavity_axis_recorded reads frames every 0.5 ms; set the scene's frame_rate = 2000 and run it again", path(k).display(), f.meta.time);
        }
        if (f.meta.l0 - l0).abs() > 1e-12 * l0 {
            bail!("{}: l0 = {} m, the scene's is {l0} m: the frames are of another run; run `pipeline sim --scene {}` again", path(k).display(), f.meta.l0, p.scene);
        }
        let rows = f.position.iter().zip(&f.kind).filter(|(_, c)| water(**c));
        if k == 0 {
            particles = f.position.len();
            level = level_as_built(rows.clone().map(|(r, _)| *r), axis, half, l0);
            if !level.is_finite() {
                bail!("{}: no water in the tank's corners to measure the level on", path(k).display());
            }
        }
        let water = joined(rows.map(|(r, _)| glam::DVec3::from_array(*r)).collect(), l0);
        sample(&mut curves, t_ms, &water, axis, p.within * l0, l0, level);
        k += 1;
    }
    let end_ms = input.end_time()? * 1e3;
    let last = curves.axis.last().map_or(0.0, |c| c.0);
    let upto = if last + 1e-9 < end_ms { format!(" (run to {last:.1} of {end_ms:.0} ms: `pipeline sim --resume --scene {}` goes on)", p.scene) } else { String::new() };
    let detail = format!("{particles} particles, {} frames of {}{upto}; level as built {:+.3} mm from water_depth", curves.axis.len(), dir.display(), (level - axis.z) * 1e3);
    Ok(Some(outcome(curves, last, detail, false)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference's own curve gives its key figures back (rise and fall within a
    /// sample, the peak's median within 0.1 mm and 1 ms): the figures are computed as its
    /// postprocess.py computes them.
    #[test]
    fn the_references_curve_gives_its_key_figures() {
        let (_, r128) = reference();
        assert_eq!(r128.len(), 181);
        let f = figures(&r128, SAMPLE_MS);
        assert!((f.rise.unwrap() - RISE_MS).abs() < SAMPLE_MS, "rise {:?}", f.rise);
        assert!((f.below.unwrap() - BELOW_MS).abs() < SAMPLE_MS, "below {:?}", f.below);
        assert!((f.peak.1 - PEAK_MM).abs() < 0.1 && (f.peak.0 - PEAK_MS).abs() <= 1.0, "peak {:?}", f.peak);
    }

    /// The coarse grids' curves give the rise and fall their data file lists (within a
    /// sample: 33.1, 33.0, 32.7 ms up; 77.8, 78.8, 78.1 ms down), and at R/16 and R/32 a peak
    /// within 10% of the reference's R/128 (3.52 and 3.48 mm).
    #[test]
    fn the_coarse_grids_give_their_figures() {
        let curves = coarse_references();
        assert_eq!(curves.iter().map(|c| c.1.len()).collect::<Vec<_>>(), [181; 3]);
        for ((label, c), (rise, below)) in curves.iter().zip([(33.1, 77.8), (33.0, 78.8), (32.7, 78.1)]) {
            let f = figures(c, SAMPLE_MS);
            assert!((f.rise.unwrap() - rise).abs() < SAMPLE_MS && (f.below.unwrap() - below).abs() < SAMPLE_MS, "{label}: {f:?}");
        }
        for (label, c) in &curves[1..] {
            let f = figures(c, SAMPLE_MS);
            assert!((f.peak.1 / PEAK_MM - 1.0).abs() < 0.1, "{label}: peak {:?}", f.peak);
        }
    }

    /// A curve that never rises has no rise and no fall.
    #[test]
    fn a_curve_below_the_level_never_rises() {
        let c: Vec<(f64, f64)> = (0..20).map(|k| (k as f64, -1.0 - 0.1 * k as f64)).collect();
        let f = figures(&c, 1.0);
        assert!(f.rise.is_none() && f.below.is_none());
    }

    /// A mound `h = 3 mm - r^2 / 4 mm` (to r = 4 mm, level beyond) of particles at
    /// l0 = 0.5 mm, with a needle a spacing
    /// wide standing 2 mm over its top on the axis: the smooth mound reads the mound's 3 mm
    /// within a tenth of a millimetre (half a spacing of lattice terraces), blind to the
    /// needle that the axis height reads.
    #[test]
    fn the_smooth_mound_is_blind_to_a_needle() {
        let l0 = 0.5e-3;
        let surface = |r: f64| (3e-3 - r * r / 4e-3).max(-1e-3);
        let mut water = Vec::new();
        for j in -16..=16 {
            for i in -16..=16 {
                let (x, y) = (i as f64 * l0, j as f64 * l0);
                let top = surface(x.hypot(y)) - 0.5 * l0;
                let mut z = -2e-3;
                while z <= top {
                    water.push(glam::DVec3::new(x, y, z));
                    z += l0;
                }
                water.push(glam::DVec3::new(x, y, top));
                if i == 0 && j == 0 {
                    for k in 1..=4 {
                        water.push(glam::DVec3::new(0.0, 0.0, top + k as f64 * l0));
                    }
                }
            }
        }
        let water = joined(water, l0);
        let mound = mound_fit(&water, glam::DVec3::ZERO, l0, 0.0).unwrap();
        let axis = axis_top(water.iter().copied(), glam::DVec3::ZERO, l0, l0, 0.0).unwrap();
        assert!((axis - 5e-3).abs() < 1e-9, "the needle's top {axis}");
        assert!((mound * 1e-3 - 3e-3).abs() < 0.1e-3, "smooth mound {mound} mm against 3 mm");
    }
}
