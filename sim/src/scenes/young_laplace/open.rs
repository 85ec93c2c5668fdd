//! The open cavity: the floating bubble's cavity and meniscus with the cap's film gone, as
//! the axisymmetric reference starts its burst (../shared/reference/basilisk_floating/,
//! `floating_bubble_shape.py`). Where cavity and meniscus meet, the foot is a sharp lip of
//! water pointing up at 67.5 degrees; the reference rounds it with a circle of radius
//! `0.15 R` inside the liquid lip, tangent to the cavity before the foot and to the
//! meniscus after it (with the lip left sharp, its own grids disagree: a first bubble
//! trapped 8 ms apart). The same circle here: its centre is where the two curves, offset
//! by the circle's radius into the water, cross; the tangent points are the curves'
//! points under it.
//!
//! The whole open surface, cavity up to its tangent point, the circle's arc over the lip,
//! the meniscus from its tangent point and the level beyond, has its radius growing along
//! it (the cavity's wall turns only 57 degrees up before the circle takes over), so it is
//! a height `h(r)` above the level and the water is `z < h(r)`. For R = 10 mm and a 1.5 mm
//! circle: centre at r = 13.356 mm, 0.162 mm below the level; tangent points
//! (12.101, 0.660) and (14.059, 1.163) mm; the crest 1.338 mm above the level (the
//! reference's 1.34 mm at 13.36 mm).

use super::FloatingProfile;

/// The open cavity's surface, heights above the level (m) by distance from the axis (m).
#[derive(Debug, Clone, PartialEq)]
pub struct OpenSurface {
    /// `(r, z)` from the axis outward, `r` strictly growing; the level beyond the last.
    samples: Vec<[f64; 2]>,
    /// The lip's circle: centre `(r, z)` (m) and radius (m).
    pub lip_centre: [f64; 2],
    pub lip_radius: f64,
    /// Where the circle meets the cavity and the meniscus, `(r, z)` (m).
    pub cavity_tangent: [f64; 2],
    pub meniscus_tangent: [f64; 2],
}

/// Points of the arc drawn over the lip.
const ARC_POINTS: usize = 400;

/// Samples `(angle, r, z)` offset by `a` along their right normal `(sin, -cos)` of the
/// direction of travel `(cos, sin)`: into the water, for both the cavity (travelled from
/// the bottom up) and the meniscus (from the foot out).
fn offset(pts: &[[f64; 3]], a: f64) -> Vec<[f64; 2]> {
    pts.iter().map(|p| [p[1] + a * p[0].sin(), p[2] - a * p[0].cos()]).collect()
}

/// Where segments `p0 p1` and `q0 q1` cross: the parameters along each, if they do.
fn crossing(p0: [f64; 2], p1: [f64; 2], q0: [f64; 2], q1: [f64; 2]) -> Option<(f64, f64)> {
    let (d, e) = ([p1[0] - p0[0], p1[1] - p0[1]], [q1[0] - q0[0], q1[1] - q0[1]]);
    let den = d[0] * e[1] - d[1] * e[0];
    if den == 0.0 {
        return None;
    }
    let w = [q0[0] - p0[0], q0[1] - p0[1]];
    let s = (w[0] * e[1] - w[1] * e[0]) / den;
    let t = (w[0] * d[1] - w[1] * d[0]) / den;
    ((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t)).then_some((s, t))
}

fn lerp3(p: [f64; 3], q: [f64; 3], t: f64) -> [f64; 2] {
    [p[1] + t * (q[1] - p[1]), p[2] + t * (q[2] - p[2])]
}

impl FloatingProfile {
    /// The open cavity with its lip rounded by a circle of radius `lip_radius` (m) (the
    /// module doc). Errors if no such circle fits the lip: none touches both curves, or it
    /// meets the cavity below the level (it would round off more than the lip, the water
    /// above the level), or the surface would fold over.
    pub fn open_surface(&self, lip_radius: f64) -> Result<OpenSurface, String> {
        let a = lip_radius;
        if !(a.is_finite() && a > 0.0) {
            return Err(format!("open cavity: the lip radius must be > 0 (got {a} m)"));
        }
        let (cav, men) = (self.cavity(), self.meniscus());
        let (oc, om) = (offset(cav, a), offset(men, a));
        // The crossing nearest the foot along the cavity (the cavity's offset walked back
        // from the foot), then along the meniscus.
        let mut found = None;
        'cavity: for i in (1..oc.len()).rev() {
            for j in 1..om.len() {
                if let Some((s, t)) = crossing(oc[i - 1], oc[i], om[j - 1], om[j]) {
                    found = Some((i, s, j, t));
                    break 'cavity;
                }
            }
        }
        let Some((i, s, j, t)) = found else {
            return Err(format!("open cavity: no circle of radius {a} m fits the lip between the cavity and the meniscus; give a smaller lip_radius"));
        };
        let centre = [oc[i - 1][0] + s * (oc[i][0] - oc[i - 1][0]), oc[i - 1][1] + s * (oc[i][1] - oc[i - 1][1])];
        let pb = lerp3(cav[i - 1], cav[i], s);
        let pm = lerp3(men[j - 1], men[j], t);
        if pb[1] <= 0.0 {
            return Err(format!(
                "open cavity: a lip radius of {a} m rounds off more than the lip (its circle meets the cavity {:.2} mm below the level, the lip is the water above it); give a smaller lip_radius",
                -pb[1] * 1e3
            ));
        }
        let mut samples: Vec<[f64; 2]> = cav[..i].iter().map(|p| [p[1], p[2]]).collect();
        samples.push(pb);
        // The arc over the top, from the cavity's tangent point to the meniscus's.
        let (tb, tm) = ((pb[1] - centre[1]).atan2(pb[0] - centre[0]), (pm[1] - centre[1]).atan2(pm[0] - centre[0]));
        for k in 1..ARC_POINTS {
            let th = tb + (tm - tb) * k as f64 / ARC_POINTS as f64;
            samples.push([centre[0] + a * th.cos(), centre[1] + a * th.sin()]);
        }
        samples.push(pm);
        samples.extend(men[j..].iter().map(|p| [p[1], p[2]]));
        if let Some(w) = samples.windows(2).find(|w| w[1][0] <= w[0][0]) {
            return Err(format!("open cavity: the surface folds over at r = {:.4e} m (lip radius {a} m); give another lip_radius", w[0][0]));
        }
        Ok(OpenSurface { samples, lip_centre: centre, lip_radius: a, cavity_tangent: pb, meniscus_tangent: pm })
    }
}

impl OpenSurface {
    /// The surface's height above the level (m) at distance `r` (m) from the axis: the level
    /// (0) beyond the meniscus's samples.
    pub fn height(&self, r: f64) -> f64 {
        let s = &self.samples;
        if r >= s[s.len() - 1][0] {
            return 0.0;
        }
        let i = s.partition_point(|p| p[0] <= r).clamp(1, s.len() - 1);
        let (p, q) = (s[i - 1], s[i]);
        p[1] + (r - p[0]) / (q[0] - p[0]) * (q[1] - p[1])
    }

    /// The crest of the lip `(r, z)` (m): the arc's top.
    pub fn crest(&self) -> [f64; 2] {
        [self.lip_centre[0], self.lip_centre[1] + self.lip_radius]
    }
}

#[cfg(test)]
mod tests {
    use super::super::{cached, DENSITY, GRAVITY, SIGMA};

    /// R = 10 mm, the reference's 0.15 R circle: its centre, tangent points and crest as
    /// read from the reference's own shape (Bo13.4940.dat), to 20 um; the arc is a circle
    /// (the height over it at its centre is the crest), and the surface joins the cavity's
    /// bottom and the level.
    #[test]
    fn the_lip_is_the_references_circle() {
        let p = cached(0.01, SIGMA, DENSITY, GRAVITY).unwrap();
        let o = p.open_surface(0.15 * 0.01).unwrap();
        let mm = |v: [f64; 2]| [v[0] * 1e3, v[1] * 1e3];
        for (got, want, what) in [
            (mm(o.lip_centre), [13.356, -0.162], "centre"),
            (mm(o.cavity_tangent), [12.101, 0.660], "cavity tangent point"),
            (mm(o.meniscus_tangent), [14.059, 1.163], "meniscus tangent point"),
            (mm(o.crest()), [13.356, 1.338], "crest"),
        ] {
            eprintln!("{what}: {got:?} mm (reference {want:?} mm)");
            assert!((got[0] - want[0]).abs() < 0.02 && (got[1] - want[1]).abs() < 0.02, "{what}: {got:?} mm against {want:?} mm");
        }
        assert!((o.height(o.lip_centre[0]) - o.crest()[1]).abs() < 1e-6, "crest height {}", o.height(o.lip_centre[0]));
        assert!((o.height(0.0) + p.depth).abs() < 1e-9, "bottom {} m", o.height(0.0));
        assert_eq!(o.height(0.05), 0.0);
        // Both tangent points lie a lip radius from the centre.
        for t in [o.cavity_tangent, o.meniscus_tangent] {
            let d = (t[0] - o.lip_centre[0]).hypot(t[1] - o.lip_centre[1]);
            assert!((d - o.lip_radius).abs() < 1e-7, "{d} m from the centre");
        }
    }

    /// A circle larger than the lip can hold is refused with the key's advice.
    #[test]
    fn a_lip_radius_too_large_is_refused() {
        let p = cached(0.01, SIGMA, DENSITY, GRAVITY).unwrap();
        let err = p.open_surface(0.05).map(|o| o.cavity_tangent).unwrap_err();
        assert!(err.contains("lip_radius"), "{err}");
        assert!(p.open_surface(-1.0).is_err());
    }
}
