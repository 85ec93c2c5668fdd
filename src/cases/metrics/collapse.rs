//! The collapse of the open cavity against the axisymmetric reference: the floating
//! bubble's cavity, its cap gone at t = 0, computed by Basilisk at R/64 and R/128
//! (../shared/reference/basilisk_floating/: the curve of the surface on the axis, 0 to
//! 90 ms every 0.5 ms, and the key figures of its `postprocess.py`).

use anyhow::{bail, Result};
use serde::Deserialize;
use sim::scenes::BubbleShape;
use sim::state::events::axis_height;
use sim::{Geometry, Kind, Simulation};

use super::{Curve, Figure, Input, Outcome};

/// The reference's curve: `t_ms, h_axis_mm_R64, h_axis_mm_R128` (the surface on the axis
/// above the still level, mm), compiled in so the command runs from any folder.
const REFERENCE_CSV: &str = include_str!("../../../tests/data/open_cavity_axis_height.csv");

/// The reference's key figures at R/128 (key_figures.json, "rounded_rim_0.15R (main)"):
/// the surface on the axis rises above the level at 31.496 ms, peaks (its 1 ms running
/// median) at 3.853 mm at 44.0 ms and is back below the level at 78.944 ms.
const RISE_MS: f64 = 31.496;
const PEAK_MM: f64 = 3.853;
const PEAK_MS: f64 = 44.0;
const BELOW_MS: f64 = 78.944;
/// The RMS difference is taken over 0 to 85 ms.
const RMS_TO_MS: f64 = 85.0;
/// The curve is sampled every 0.5 ms, as the reference's.
const SAMPLE_MS: f64 = 0.5;

/// The reference's curves: `(t ms, h mm)` at R/64 and at R/128.
fn reference() -> (Vec<(f64, f64)>, Vec<(f64, f64)>) {
    let (mut r64, mut r128) = (Vec::new(), Vec::new());
    for line in REFERENCE_CSV.lines().skip(1) {
        let v: Vec<f64> = line.split(',').filter_map(|x| x.trim().parse().ok()).collect();
        if let [t, a, b] = v[..] {
            r64.push((t, a));
            r128.push((t, b));
        }
    }
    (r64, r128)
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

/// The open cavity (a bubble geometry of shape `open_cavity`): the surface on its axis,
/// [`axis_height`] within `params.within` l0 of it, above the level as built (the top of the
/// water far from the axis at t = 0), every 0.5 ms to the scene's `end_time`, against the
/// reference's R/128 curve: when it rises above the level, its peak's height and time, when
/// it falls back below, and the RMS difference over 0 to 85 ms.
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
    // The level as built: half a spacing over the highest water beyond 0.8 of the half width
    // (the meniscus is below 0.02 mm there).
    let p = &s.state.particles;
    let far = p.position.iter().zip(&p.kind).filter(|(r, k)| **k == Kind::Water && (r.x - axis.x).hypot(r.y - axis.y) > 0.8 * half);
    let level = far.map(|(r, _)| r.z).fold(f64::NEG_INFINITY, f64::max) + 0.5 * l0;
    if !level.is_finite() {
        bail!("open_cavity_axis: no water far from the axis to measure the level on");
    }
    let within = params.within * l0;
    let samples = (end * 1e3 / SAMPLE_MS).round() as usize;
    let mut curve = Vec::with_capacity(samples + 1);
    for k in 0..=samples {
        let t = k as f64 * SAMPLE_MS * 1e-3;
        s.advance_to(t)?;
        let h = axis_height(&s.state.particles, axis, within, l0, level).unwrap_or(f64::NEG_INFINITY);
        curve.push((k as f64 * SAMPLE_MS, h * 1e3));
    }
    let (r64, r128) = reference();
    let f = figures(&curve, SAMPLE_MS);
    let end_ms = end * 1e3;
    let pairs: Vec<(f64, f64)> = curve.iter().zip(&r128).filter(|(c, _)| c.0 <= RMS_TO_MS + 1e-9).map(|(c, r)| (c.1, r.1)).collect();
    let rms = (pairs.iter().map(|(a, b)| (a - b).powi(2)).sum::<f64>() / pairs.len().max(1) as f64).sqrt();
    let never = |v: Option<f64>| v.unwrap_or(end_ms);
    let (rise, below) = (never(f.rise), never(f.below));
    let show = |v: Option<f64>| v.map_or("never".to_string(), |v| format!("{v:.1} ms"));
    let detail = format!(
        "{} particles, {} steps; level as built {:+.3} mm from water_depth; t = 0 {:.2} mm; rises {}, peak {:.2} mm at {:.1} ms, back below {}",
        s.state.particles.len(),
        s.state.clock.step,
        (level - axis.z) * 1e3,
        curve[0].1,
        show(f.rise),
        f.peak.1,
        f.peak.0,
        show(f.below),
    );
    Ok(Some(Outcome {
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
        ],
        detail,
        timed: true,
        curve: Some(Curve {
            x_label: "t (ms)".into(),
            y_label: "surface on the axis above the level (mm)".into(),
            points: curve,
            references: vec![("Basilisk R/64".into(), r64), ("Basilisk R/128".into(), r128)],
        }),
    }))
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

    /// A curve that never rises has no rise and no fall.
    #[test]
    fn a_curve_below_the_level_never_rises() {
        let c: Vec<(f64, f64)> = (0..20).map(|k| (k as f64, -1.0 - 0.1 * k as f64)).collect();
        let f = figures(&c, 1.0);
        assert!(f.rise.is_none() && f.below.is_none());
    }
}
