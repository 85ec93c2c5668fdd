//! The shooting method behind [`super::solve`]: the cavity's Young-Laplace equation
//! integrated by RK4 in arc length from the bottom, the foot where the cap meets it, and
//! the meniscus outward to the far level (the equations are in the parent module's doc).

use std::f64::consts::PI;

use super::FloatingProfile;

/// One classical Runge-Kutta step of `y' = f(y)`.
fn rk4<const N: usize>(y: [f64; N], h: f64, f: impl Fn(&[f64; N]) -> [f64; N]) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], k: f64| std::array::from_fn(|i| a[i] + k * b[i]);
    let k1 = f(&y);
    let k2 = f(&add(&y, &k1, 0.5 * h));
    let k3 = f(&add(&y, &k2, 0.5 * h));
    let k4 = f(&add(&y, &k3, h));
    std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// Where a trial meniscus goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Tail {
    /// Below the level (the foot too low or too steep).
    Below,
    /// Turned back up above the level (the foot too high or too flat).
    Above,
}

pub(super) struct Shooter {
    /// Capillary length squared and itself (m^2, m).
    pub(super) a2: f64,
    pub(super) a: f64,
    /// Arc-length step (m).
    pub(super) ds: f64,
}

/// A trial cavity for one `Rb`: samples `(psi, r, y, V)` at arc lengths `k ds`, with `y`
/// the height above the bottom and `V` the air below `y`.
struct Cavity {
    rb: f64,
    samples: Vec<[f64; 4]>,
}

/// A foot: the cavity's state there, the cap radius and the far level's height above the
/// bottom (the depth `d`).
struct Foot {
    state: [f64; 4],
    cap_radius: f64,
    depth: f64,
}

impl Shooter {
    fn cavity_rhs(&self, rb: f64) -> impl Fn(&[f64; 4]) -> [f64; 4] + '_ {
        move |y: &[f64; 4]| {
            let (psi, r, z) = (y[0], y[1], y[2]);
            [2.0 / rb + z / self.a2 - psi.sin() / r, psi.cos(), psi.sin(), PI * r * r * psi.sin()]
        }
    }

    fn meniscus_rhs(&self) -> impl Fn(&[f64; 3]) -> [f64; 3] + '_ {
        move |y: &[f64; 3]| {
            let (al, r, z) = (y[0], y[1], y[2]);
            [z / self.a2 - al.sin() / r, al.cos(), al.sin()]
        }
    }

    /// The cavity from its bottom until it turns horizontal again (psi -> pi) or closes.
    fn cavity(&self, rb: f64) -> Result<Cavity, String> {
        let ds = self.ds;
        let f = self.cavity_rhs(rb);
        // Series about the bottom: psi = s / Rb, r = s - s^3 / (6 Rb^2), y = s^2 / (2 Rb).
        let s = ds;
        let mut y = [s / rb, s - s.powi(3) / (6.0 * rb * rb), s * s / (2.0 * rb), PI * s.powi(4) / (4.0 * rb)];
        let mut samples = vec![[0.0, 0.0, 0.0, 0.0], y];
        let max = (400.0 * (rb + self.a) / ds) as usize;
        while y[0] < PI - 1e-6 && y[1] > 0.0 && samples.len() < max {
            y = rk4(y, ds, &f);
            samples.push(y);
        }
        if samples.iter().all(|p| p[0] <= 0.5 * PI) {
            return Err(format!("floating bubble: the cavity for Rb = {rb:.4e} m never turns past the vertical"));
        }
        Ok(Cavity { rb, samples })
    }

    /// The foot at arc length `s` along the cavity.
    fn foot(&self, c: &Cavity, s: f64) -> Foot {
        let k = ((s / self.ds) as usize).min(c.samples.len() - 1);
        let h = s - k as f64 * self.ds;
        let state = if h > 0.0 && k > 0 { rk4(c.samples[k], h, self.cavity_rhs(c.rb)) } else { c.samples[k] };
        let cap_radius = state[1] / state[0].sin();
        let depth = self.a2 * (4.0 / cap_radius - 2.0 / c.rb);
        Foot { state, cap_radius, depth }
    }

    /// Integrates the meniscus from `foot` outward; calls `keep` with each sample while it
    /// stays above the level and descending, and returns where it went.
    fn meniscus(&self, foot: &Foot, mut keep: impl FnMut([f64; 3])) -> Tail {
        let f = self.meniscus_rhs();
        let [psi, r0, y0, _] = foot.state;
        let mut m = [psi - PI, r0, y0 - foot.depth];
        let rmax = r0 + 8.0 * self.a;
        keep(m);
        loop {
            // The step grows from the cavity's away from the foot, up to a / 200.
            let h = (self.ds + 0.02 * (m[1] - r0)).min(self.a / 200.0);
            m = rk4(m, h, &f);
            if m[2] < 0.0 || m[0] < -0.5 * PI {
                return Tail::Below;
            }
            if m[0] > 0.0 {
                return Tail::Above;
            }
            keep(m);
            if m[1] > rmax {
                return Tail::Above;
            }
        }
    }

    /// Shoots the foot along the cavity so that the meniscus decays to the level; returns
    /// its arc length.
    fn foot_arc(&self, c: &Cavity) -> Result<f64, String> {
        let ds = self.ds;
        let first = c.samples.iter().position(|p| p[0] > 0.5 * PI + 1e-6).ok_or("floating bubble: cavity never turns")?;
        let (mut lo, mut hi) = (first as f64 * ds, (c.samples.len() - 1) as f64 * ds);
        let class = |s: f64| self.meniscus(&self.foot(c, s), |_| {});
        let (c_lo, c_hi) = (class(lo), class(hi));
        if c_lo == c_hi {
            return Err(format!("floating bubble: no foot on the cavity for Rb = {:.4e} m lets the meniscus reach the level", c.rb));
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi || hi - lo < 1e-15 * hi {
                break;
            }
            if class(mid) == c_lo {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(0.5 * (lo + hi))
    }

    /// The air's volume (m^3) of the equilibrium with bottom radius `rb`.
    pub(super) fn volume(&self, rb: f64) -> Result<f64, String> {
        let c = self.cavity(rb)?;
        let foot = self.foot(&c, self.foot_arc(&c)?);
        Ok(foot.state[3] + cap_volume(foot.cap_radius, PI - foot.state[0]))
    }

    pub(super) fn profile(&self, rb: f64, radius: f64, sigma: f64, density: f64, gravity: f64) -> Result<FloatingProfile, String> {
        let c = self.cavity(rb)?;
        let s_f = self.foot_arc(&c)?;
        let foot = self.foot(&c, s_f);
        let d = foot.depth;
        let k = ((s_f / self.ds) as usize).min(c.samples.len() - 1);
        let mut cavity: Vec<[f64; 3]> = c.samples[..=k].iter().map(|p| [p[0], p[1], p[2] - d]).collect();
        cavity.push([foot.state[0], foot.state[1], foot.state[2] - d]);
        let z_f = foot.state[2] - d;
        let mut meniscus = Vec::new();
        self.meniscus(&foot, |m| meniscus.push(m));
        // The level beyond the last sample: append it where the meniscus reaches it.
        if let Some(&last) = meniscus.last() {
            meniscus.push([last[0], last[1] + self.a / 200.0, 0.0]);
        }
        if meniscus.len() < 3 {
            return Err("floating bubble: the meniscus did not resolve".into());
        }
        let theta = PI - foot.state[0];
        let rc = foot.cap_radius;
        let centre = z_f - rc * theta.cos();
        Ok(FloatingProfile {
            radius,
            sigma,
            density,
            gravity,
            capillary_length: self.a,
            bottom_radius: rb,
            depth: d,
            overpressure: 4.0 * sigma / rc,
            cap_radius: rc,
            cap_centre_height: centre,
            apex_height: centre + rc,
            foot_radius: foot.state[1],
            foot_height: z_f,
            foot_angle: theta,
            cavity_volume: foot.state[3],
            cap_volume: cap_volume(rc, theta),
            cavity,
            meniscus,
        })
    }
}

/// Volume of the cap of a sphere of radius `rc` within polar angle `theta` of its top.
fn cap_volume(rc: f64, theta: f64) -> f64 {
    let h = rc * (1.0 - theta.cos());
    PI * h * h * (3.0 * rc - h) / 3.0
}
