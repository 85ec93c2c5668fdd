//! The events of a bubble's rupture, to hold against the high-speed video (MODEL.md
//! section 8: hole at 2 ms, its edge at the water line at 6 ms, film gone by 10 ms, the
//! surface rising at 41 ms).
//!
//! **Holes.** The water and film above the still surface are projected from the bubble's
//! centre onto the unit hemisphere, and the hemisphere onto a disk by Lambert's azimuthal
//! equal-area map (so areas on the disk are areas on the sphere), rasterised in cells of
//! `l0 / (2 R)`. Each particle covers the cells within `0.6 l0` (on the sphere of radius
//! `R`) of its direction; a hole is a connected set of uncovered cells, and its width is the
//! diameter of the circle of the same area, `2 sqrt(A / pi)`. A hole opens when one is wider
//! than `2 l0`; it reaches the water line when it touches the map's rim, `1.5 l0` (of arc)
//! above the still surface.

use std::collections::VecDeque;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::particles::{Kind, Particles};

/// Event times (s) and the figures that go with them; `None` when it did not happen.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
pub struct Events {
    /// Film particles at t = 0.
    pub initial_film_particles: usize,
    pub first_bond_broken: Option<f64>,
    /// A hole in the film wider than 2 l0.
    pub hole_opened: Option<f64>,
    /// A hole wider than 2 l0 touches the water line.
    pub hole_at_water_line: Option<f64>,
    /// Fewer than 1% of the initial film particles are film.
    pub film_gone: Option<f64>,
    /// Highest point (m) of the water (film left out) within `R` of the bubble's axis,
    /// after the hole opened, and when it was reached (s).
    pub highest_surface: Option<f64>,
    pub highest_surface_time: Option<f64>,
    /// Width (m) of the widest hole seen.
    pub widest_hole: f64,
}

impl Events {
    pub fn new(initial_film_particles: usize) -> Self {
        Self { initial_film_particles, ..Default::default() }
    }

    pub fn bond_broken(&mut self, t: f64) {
        self.first_bond_broken.get_or_insert(t);
    }

    /// Updates the events from the state at time `t` (s); `bubble` is the initial centre and
    /// radius (m).
    pub fn observe(&mut self, p: &Particles, bubble: (DVec3, f64), l0: f64, t: f64) {
        let (c, radius) = bubble;
        let film = p.kind.iter().filter(|k| **k == Kind::Film).count();
        if self.initial_film_particles > 0 && self.film_gone.is_none() && (film as f64) < 0.01 * self.initial_film_particles as f64 {
            self.film_gone = Some(t);
        }
        if self.hole_at_water_line.is_none() && film > 0 {
            let (width, at_rim) = widest_hole(p, c, radius, l0);
            self.widest_hole = self.widest_hole.max(width);
            if width > 2.0 * l0 {
                self.hole_opened.get_or_insert(t);
                if at_rim {
                    self.hole_at_water_line = Some(t);
                }
            }
        }
        if self.hole_opened.is_some() {
            let top = p
                .position
                .iter()
                .zip(&p.kind)
                .filter(|(r, k)| matches!(k, Kind::Water | Kind::Surface) && (r.x - c.x).hypot(r.y - c.y) < radius)
                .map(|(r, _)| r.z)
                .fold(f64::NEG_INFINITY, f64::max);
            if top.is_finite() && self.highest_surface.is_none_or(|h| top > h) {
                self.highest_surface = Some(top);
                self.highest_surface_time = Some(t);
            }
        }
    }
}

/// The widest hole in the film (its width in m) and whether a hole wider than 2 l0 touches
/// the water line.
pub fn widest_hole(p: &Particles, c: DVec3, radius: f64, l0: f64) -> (f64, bool) {
    let cell = 0.5 * l0 / radius;
    let disk = 2f64.sqrt();
    let rim_theta = std::f64::consts::FRAC_PI_2 - 1.5 * l0 / radius;
    let rim = 2.0 * (0.5 * rim_theta).sin();
    let n = (2.0 * disk / cell).ceil() as usize + 2;
    let origin = -disk - cell;
    let mut covered = vec![false; n * n];
    let reach = 0.6 * l0 / radius;
    let m = (reach / cell).ceil() as i64;
    for (r, k) in p.position.iter().zip(&p.kind) {
        if !k.is_water() {
            continue;
        }
        let d = *r - c;
        let len = d.length();
        if d.z <= 0.0 || len < 0.5 * radius || len > 2.0 * radius {
            continue;
        }
        let u = d / len;
        let s = (2.0 / (1.0 + u.z)).sqrt();
        let (x, y) = (u.x * s, u.y * s);
        let (ci, cj) = (((x - origin) / cell) as i64, ((y - origin) / cell) as i64);
        for dj in -m..=m {
            for di in -m..=m {
                let (i, j) = (ci + di, cj + dj);
                if i < 0 || j < 0 || i >= n as i64 || j >= n as i64 {
                    continue;
                }
                let (cx, cy) = (origin + (i as f64 + 0.5) * cell, origin + (j as f64 + 0.5) * cell);
                if (cx - x).hypot(cy - y) <= reach {
                    covered[i as usize + n * j as usize] = true;
                }
            }
        }
    }
    let centre = |i: usize, j: usize| (origin + (i as f64 + 0.5) * cell, origin + (j as f64 + 0.5) * cell);
    let inside = |i: usize, j: usize| {
        let (x, y) = centre(i, j);
        x.hypot(y) < rim
    };
    let mut seen = vec![false; n * n];
    let (mut widest, mut touches) = (0.0f64, false);
    for start in 0..n * n {
        let (si, sj) = (start % n, start / n);
        if seen[start] || covered[start] || !inside(si, sj) {
            continue;
        }
        let (mut cells, mut at_rim) = (0usize, false);
        let mut queue = VecDeque::from([start]);
        seen[start] = true;
        while let Some(q) = queue.pop_front() {
            cells += 1;
            let (i, j) = (q % n, q / n);
            for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let (a, b) = (i as i64 + di, j as i64 + dj);
                if a < 0 || b < 0 || a >= n as i64 || b >= n as i64 {
                    continue;
                }
                let (a, b) = (a as usize, b as usize);
                if !inside(a, b) {
                    at_rim = true;
                    continue;
                }
                let k = a + n * b;
                if !seen[k] && !covered[k] {
                    seen[k] = true;
                    queue.push_back(k);
                }
            }
        }
        let area = cells as f64 * (cell * radius) * (cell * radius);
        let width = 2.0 * (area / std::f64::consts::PI).sqrt();
        widest = widest.max(width);
        if width > 2.0 * l0 && at_rim {
            touches = true;
        }
    }
    (widest, touches)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lattice dome two layers thick, optionally with a round hole of `hole` (m) radius
    /// about the top, or a slot down to the water line.
    fn dome(l0: f64, radius: f64, hole: f64, slot: bool) -> Particles {
        let mut p = Particles::default();
        let m = ((radius + 3.0 * l0) / l0) as i64;
        for k in 0..=m {
            for j in -m..=m {
                for i in -m..=m {
                    let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * l0;
                    let r = x.length();
                    if r < radius || r >= radius + 1.8 * l0 {
                        continue;
                    }
                    if x.x.hypot(x.y) < hole && x.z > 0.0 {
                        continue;
                    }
                    if slot && x.y.abs() < 2.0 * l0 && x.x > 0.0 {
                        continue;
                    }
                    p.push(x, Kind::Film);
                }
            }
        }
        p
    }

    #[test]
    fn intact_dome_has_no_hole() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 0.0, false), DVec3::ZERO, r, l0);
        assert!(w < 2.0 * l0, "widest gap {w}");
        assert!(!rim);
    }

    #[test]
    fn round_hole_is_measured() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 3e-3, false), DVec3::ZERO, r, l0);
        // A cut of radius 3 mm through a shell about 10.9 mm across leaves a gap a little
        // wider than 6 mm less a particle's size.
        assert!(w > 4e-3 && w < 8e-3, "hole width {w}");
        assert!(!rim, "a hole at the top does not reach the water line");
    }

    #[test]
    fn slot_to_the_water_line_touches_the_rim() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 0.0, true), DVec3::ZERO, r, l0);
        assert!(w > 2.0 * l0 && rim, "width {w}, rim {rim}");
    }
}
