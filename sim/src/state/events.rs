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
//! above the water line: the still surface for the hemisphere (polar angle 90 degrees), the
//! foot of the cap for the floating shape (its polar angle about the cap's centre). A film
//! model with a rim ([`crate::models::film::FilmModel::in_hole`]: the rim film's thread) has its
//! hole's edge there: the hole reaches the water line when a rim particle is `1.5 l0` of arc
//! above it (the film that the rim has swept ahead of itself, within a particle spacing, is
//! not the edge that the video shows). The
//! holes wider than `2 l0` are counted at every step; the widest one's arc radius on the
//! sphere, `R acos(1 - A / (2 pi R^2))` for a round hole of area `A` about its centre, is
//! recorded from its opening to the water line, and its slope is the edge's arc speed.
//!
//! **The rise.** After the hole opens, the highest water (film left out) within `R` of the
//! axis: how high, when, and how far from the axis; and the surface on the axis itself
//! (half a spacing above the highest water particle within `1.5 l0` of it that is still
//! joined to the pool, drops left out): when it first rises `0.25 l0` above the still
//! level, and its peak above the level. The video's rise at 41 ms is the latter.

use std::collections::VecDeque;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::numerics::grid::Neighbours;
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
    /// Fewer than 1% of the initial film particles are film of the sheet (a rim's thread,
    /// [`crate::models::film::FilmModel::in_hole`], is not).
    pub film_gone: Option<f64>,
    /// Highest point (m) of the water (film left out) within `R` of the bubble's axis,
    /// after the hole opened, and when it was reached (s).
    pub highest_surface: Option<f64>,
    pub highest_surface_time: Option<f64>,
    /// Width (m) of the widest hole seen.
    pub widest_hole: f64,
    /// Distance (m) of the highest water from the bubble's axis.
    #[serde(default)]
    pub highest_surface_axis_distance: Option<f64>,
    /// The most holes wider than `2 l0` seen at one step while there was film.
    #[serde(default)]
    pub most_holes: usize,
    /// `(t, s)`: time (s) and arc radius (m) of the widest hole, from its opening to the
    /// water line.
    #[serde(default)]
    pub hole_growth: Vec<[f64; 2]>,
    /// Direction (unit vector from the dome's centre) of the first hole's centre.
    #[serde(default)]
    pub hole_centre: Option<[f64; 3]>,
    /// `(t, s)`: time (s) and the rim's mean arc distance (m) from the first hole's centre
    /// (each rim particle's angle from it times its distance from the dome's centre), from
    /// the opening to the water line; empty for a film model without a rim.
    #[serde(default)]
    pub rim_growth: Vec<[f64; 2]>,
    /// The surface on the bubble's axis after the hole opened (from the start for an open
    /// cavity): when it first rose a quarter spacing above the still level (s), and the
    /// highest it rose above the level (m) and when (s). The surface is [`axis_height`]
    /// within `1.5 l0` of the axis.
    #[serde(default)]
    pub axis_rise: Option<f64>,
    #[serde(default)]
    pub axis_peak: Option<f64>,
    #[serde(default)]
    pub axis_peak_time: Option<f64>,
}

/// The dome the events are measured on: its sphere's centre and radius (m), the polar
/// angle (rad) of the water line about that centre, and the height (m) of the still water's
/// surface far from the bubble. The bubble's axis is the vertical through the centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dome {
    pub centre: DVec3,
    pub radius: f64,
    pub water_line: f64,
    pub level: f64,
}

impl Events {
    pub fn new(initial_film_particles: usize) -> Self {
        Self { initial_film_particles, ..Default::default() }
    }

    /// The arc speed (m/s) of the hole's edge on the dome: the least-squares slope of the
    /// rim's arc distance from the hole's centre ([`Events::rim_growth`]) from its second
    /// sample on, or without a rim of the widest hole's arc radius while it grew from
    /// `3 l0`, to the water line; `None` with fewer than three samples.
    pub fn edge_arc_speed(&self, l0: f64) -> Option<f64> {
        let s: Vec<&[f64; 2]> = if self.rim_growth.len() >= 4 {
            self.rim_growth.iter().skip(1).collect()
        } else {
            self.hole_growth.iter().filter(|p| p[1] >= 3.0 * l0).collect()
        };
        if s.len() < 3 {
            return None;
        }
        let n = s.len() as f64;
        let (mt, ms) = (s.iter().map(|p| p[0]).sum::<f64>() / n, s.iter().map(|p| p[1]).sum::<f64>() / n);
        let sts: f64 = s.iter().map(|p| (p[0] - mt) * (p[1] - ms)).sum();
        let stt: f64 = s.iter().map(|p| (p[0] - mt) * (p[0] - mt)).sum();
        Some(sts / stt)
    }

    pub fn bond_broken(&mut self, t: f64) {
        self.first_bond_broken.get_or_insert(t);
    }

    /// Updates the events from the state at time `t` (s) on the initial `dome`; particles
    /// with `in_hole[i]` (the rim film's rim; the list may be empty) cover no film.
    pub fn observe(&mut self, p: &Particles, in_hole: &[bool], dome: Dome, l0: f64, t: f64) {
        let (c, radius) = (dome.centre, dome.radius);
        // The film is the sheet: a rim's thread (the film it has gathered) is not.
        let film = (0..p.len()).filter(|&i| p.kind[i] == Kind::Film && !in_hole.get(i).copied().unwrap_or(false)).count();
        if self.initial_film_particles > 0 && self.film_gone.is_none() && (film as f64) < 0.01 * self.initial_film_particles as f64 {
            self.film_gone = Some(t);
        }
        if self.film_gone.is_none() && film > 0 {
            let holes = holes(p, in_hole, dome, l0);
            let open: Vec<&Hole> = holes.iter().filter(|h| h.width > 2.0 * l0).collect();
            self.most_holes = self.most_holes.max(open.len());
            let widest = holes.iter().map(|h| h.width).fold(0.0, f64::max);
            self.widest_hole = self.widest_hole.max(widest);
            if self.hole_at_water_line.is_none() && !open.is_empty() {
                self.hole_opened.get_or_insert(t);
                let widest = open.iter().max_by(|a, b| a.area.total_cmp(&b.area)).unwrap();
                let cos = (1.0 - widest.area / (2.0 * std::f64::consts::PI * radius * radius)).clamp(-1.0, 1.0);
                self.hole_growth.push([t, radius * cos.acos()]);
                let centre = DVec3::from_array(*self.hole_centre.get_or_insert(widest.centre.to_array()));
                let rim: Vec<DVec3> = p.position.iter().zip(in_hole).filter(|(_, h)| **h).map(|(r, _)| *r - c).collect();
                if !rim.is_empty() {
                    let arc = rim.iter().map(|d| d.angle_between(centre) * d.length()).sum::<f64>() / rim.len() as f64;
                    self.rim_growth.push([t, arc]);
                }
                // With a rim, the hole's edge is the rim: it is at the water line when a rim
                // particle is `1.5 l0` of arc above it (the film it has swept ahead of it is
                // not the edge that is seen); without, when the hole touches the map's rim.
                let edge_down = |d: &DVec3| d.angle_between(DVec3::Z) * radius >= radius * dome.water_line - 1.5 * l0;
                let at_water_line = if rim.is_empty() { open.iter().any(|h| h.at_water_line) } else { rim.iter().any(edge_down) };
                if at_water_line {
                    self.hole_at_water_line = Some(t);
                }
            }
        }
        // An open cavity (a bubble with no film) is open from the start.
        if self.hole_opened.is_some() || self.initial_film_particles == 0 {
            if let Some(axis) = axis_height(p, c, 1.5 * l0, l0, dome.level) {
                if self.axis_rise.is_none() && axis > 0.25 * l0 {
                    self.axis_rise = Some(t);
                }
                if self.axis_peak.is_none_or(|h| axis > h) {
                    self.axis_peak = Some(axis);
                    self.axis_peak_time = Some(t);
                }
            }
            let top = p
                .position
                .iter()
                .zip(&p.kind)
                .filter(|(r, k)| matches!(k, Kind::Water | Kind::Surface) && (r.x - c.x).hypot(r.y - c.y) < radius)
                .map(|r| (r.0.z, (r.0.x - c.x).hypot(r.0.y - c.y)))
                .fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a });
            if top.0.is_finite() && self.highest_surface.is_none_or(|h| top.0 > h) {
                self.highest_surface = Some(top.0);
                self.highest_surface_time = Some(t);
                self.highest_surface_axis_distance = Some(top.1);
            }
        }
    }
}

/// The surface's height (m) above the still `level` (m) on the vertical through `axis`
/// (m; its x and y): half a spacing `l0` (m) above the highest water particle within
/// `within` (m) of it (a particle's centre lies half a spacing inside the surface it
/// makes) that is joined to the pool below ([`joined_to_pool`]): a drop thrown off the
/// surface is not the surface, as the axisymmetric reference leaves its drops out of the
/// axis height. `None` where no water is that near.
pub fn axis_height(p: &Particles, axis: DVec3, within: f64, l0: f64, level: f64) -> Option<f64> {
    let water = p.position.iter().zip(&p.kind).filter(|(_, k)| matches!(k, Kind::Water | Kind::Surface)).map(|(r, _)| *r);
    axis_height_of(water, axis, within, l0, level)
}

/// [`axis_height`] over the positions (m) of the water particles alone (a frame's rows).
pub fn axis_height_of(water: impl Iterator<Item = DVec3>, axis: DVec3, within: f64, l0: f64, level: f64) -> Option<f64> {
    let column: Vec<DVec3> = water.filter(|r| (r.x - axis.x).hypot(r.y - axis.y) < within.max(POOL_REACH * l0)).collect();
    let joined = joined_to_pool(&column, LINK * l0);
    axis_top(column.iter().zip(&joined).filter(|(_, j)| **j).map(|(r, _)| *r), axis, within, l0, level)
}

/// The surface's height (m) above `level` on the axis from water already known to be joined
/// to the pool: half a spacing above the highest of it within `within` (m) of the axis.
pub fn axis_top(joined: impl Iterator<Item = DVec3>, axis: DVec3, within: f64, l0: f64, level: f64) -> Option<f64> {
    let h = joined.filter(|r| (r.x - axis.x).hypot(r.y - axis.y) < within).map(|r| r.z + 0.5 * l0 - level).fold(f64::NEG_INFINITY, f64::max);
    h.is_finite().then_some(h)
}

/// Water particles closer than this many spacings are joined ([`joined_to_pool`]): a
/// compressed lattice's neighbours (about one spacing apart) are, a drop half a spacing
/// clear of the surface is not.
pub const LINK: f64 = 1.5;

/// The radius, in spacings, of the column about the axis in which [`axis_height`] follows
/// the water down to the pool: wide enough to hold the mound that a jet stands on.
const POOL_REACH: f64 = 10.0;

/// Which of the particles at `r` (m) are joined to the lowest of them by a chain of
/// particles each closer than `link` (m) to the next: the pool, and what has not broken
/// off it.
pub fn joined_to_pool(r: &[DVec3], link: f64) -> Vec<bool> {
    let Some(lowest) = (0..r.len()).min_by(|&a, &b| r[a].z.total_cmp(&r[b].z)) else { return Vec::new() };
    let nb = Neighbours::build(r, link, |_| true);
    let mut joined = vec![false; r.len()];
    let mut queue = VecDeque::from([lowest]);
    joined[lowest] = true;
    while let Some(i) = queue.pop_front() {
        for &j in nb.of(i).0 {
            if !std::mem::replace(&mut joined[j as usize], true) {
                queue.push_back(j as usize);
            }
        }
    }
    joined
}

/// A hole in the film: its centre, its area on the sphere (m^2), the width of the circle of
/// that area (m), and whether it touches the water line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hole {
    /// Direction of its centre: the mean direction of its cells (a unit vector from the
    /// dome's centre).
    pub centre: DVec3,
    pub area: f64,
    pub width: f64,
    pub at_water_line: bool,
}

/// The widest hole in the film (its width in m) and whether a hole wider than 2 l0 touches
/// the water line.
pub fn widest_hole(p: &Particles, dome: Dome, l0: f64) -> (f64, bool) {
    let holes = holes(p, &[], dome, l0);
    let widest = holes.iter().map(|h| h.width).fold(0.0, f64::max);
    (widest, holes.iter().any(|h| h.width > 2.0 * l0 && h.at_water_line))
}

/// The holes of the film on `dome` (see the module doc), in no particular order; the
/// particles with `in_hole[i]` (the list may be empty) cover nothing.
pub fn holes(p: &Particles, in_hole: &[bool], dome: Dome, l0: f64) -> Vec<Hole> {
    let (c, radius) = (dome.centre, dome.radius);
    let cell = 0.5 * l0 / radius;
    let disk = 2f64.sqrt();
    let rim_theta = dome.water_line - 1.5 * l0 / radius;
    let rim = 2.0 * (0.5 * rim_theta).sin();
    let n = (2.0 * disk / cell).ceil() as usize + 2;
    let origin = -disk - cell;
    let mut covered = vec![false; n * n];
    let reach = 0.6 * l0 / radius;
    let m = (reach / cell).ceil() as i64;
    for (i, (r, k)) in p.position.iter().zip(&p.kind).enumerate() {
        if !k.is_water() || in_hole.get(i).copied().unwrap_or(false) {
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
    let mut found = Vec::new();
    for start in 0..n * n {
        let (si, sj) = (start % n, start / n);
        if seen[start] || covered[start] || !inside(si, sj) {
            continue;
        }
        let (mut cells, mut at_rim, mut dir) = (0usize, false, DVec3::ZERO);
        let mut queue = VecDeque::from([start]);
        seen[start] = true;
        while let Some(q) = queue.pop_front() {
            cells += 1;
            let (i, j) = (q % n, q / n);
            // The cell's direction: the inverse of Lambert's map.
            let (x, y) = centre(i, j);
            let rho2 = x * x + y * y;
            let k = (1.0 - 0.25 * rho2).max(0.0).sqrt();
            dir += DVec3::new(x * k, y * k, 1.0 - 0.5 * rho2);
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
        found.push(Hole { centre: dir.normalize_or_zero(), area, width, at_water_line: at_rim });
    }
    found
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

    fn hemisphere(radius: f64) -> Dome {
        Dome { centre: DVec3::ZERO, radius, water_line: std::f64::consts::FRAC_PI_2, level: 0.0 }
    }

    #[test]
    fn intact_dome_has_no_hole() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 0.0, false), hemisphere(r), l0);
        assert!(w < 2.0 * l0, "widest gap {w}");
        assert!(!rim);
    }

    #[test]
    fn round_hole_is_measured() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 3e-3, false), hemisphere(r), l0);
        // A cut of radius 3 mm through a shell about 10.9 mm across leaves a gap a little
        // wider than 6 mm less a particle's size.
        assert!(w > 4e-3 && w < 8e-3, "hole width {w}");
        assert!(!rim, "a hole at the top does not reach the water line");
        let h = holes(&dome(l0, r, 3e-3, false), &[], hemisphere(r), l0).into_iter().max_by(|a, b| a.area.total_cmp(&b.area)).unwrap();
        assert!(h.centre.angle_between(DVec3::Z) < 0.05, "the hole's centre is the apex: {:?}", h.centre);
    }

    #[test]
    fn slot_to_the_water_line_touches_the_rim() {
        let (l0, r) = (1e-3, 1e-2);
        let (w, rim) = widest_hole(&dome(l0, r, 0.0, true), hemisphere(r), l0);
        assert!(w > 2.0 * l0 && rim, "width {w}, rim {rim}");
    }

    #[test]
    fn two_holes_are_counted_apart() {
        let (l0, r) = (1e-3, 1e-2);
        // Two round cuts of 2.5 mm radius, 5 mm either side of the apex.
        let p = dome(l0, r, 0.0, false);
        let mut q = Particles::default();
        for (x, k) in p.position.iter().zip(&p.kind) {
            if (x.x - 5e-3).hypot(x.y) < 2.5e-3 || (x.x + 5e-3).hypot(x.y) < 2.5e-3 {
                continue;
            }
            q.push(*x, *k);
        }
        let open = holes(&q, &[], hemisphere(r), l0).into_iter().filter(|h| h.width > 2.0 * l0).count();
        assert_eq!(open, 2);
    }

    #[test]
    fn arc_speed_of_a_growing_hole() {
        // A round hole about the apex whose arc radius grows at 2.5 m/s: the slope is read
        // back from the areas the events record.
        let (l0, r) = (1e-3, 1e-2);
        let dome_at = hemisphere(r);
        let mut e = Events::new(1);
        for k in 0..6 {
            let t = 1e-3 + 2e-4 * k as f64;
            let s = 2e-3 + 2.5 * (t - 1e-3);
            let alpha = s / r;
            let p = dome(l0, r, 0.0, false);
            let mut q = Particles::default();
            for (x, kd) in p.position.iter().zip(&p.kind) {
                if x.z > 0.0 && (x.z / x.length()).acos() < alpha {
                    continue;
                }
                q.push(*x, *kd);
            }
            e.observe(&q, &[], dome_at, l0, t);
        }
        let v = e.edge_arc_speed(l0).unwrap();
        assert!((v - 2.5).abs() < 0.25, "arc speed {v} m/s against 2.5");
        assert_eq!(e.most_holes, 1);
    }

    /// Still water four layers deep, its top layer half a spacing below the level (0); on
    /// the axis its column stands up to `top` (a column of particles a spacing apart) or,
    /// below the top layer, is cut down to it (a cavity); and `drop`, particles put there.
    fn pool(l0: f64, top: f64, drop: &[DVec3]) -> Particles {
        let mut p = Particles::default();
        for j in -10..=10 {
            for i in -10..=10 {
                let (x, y) = (i as f64 * l0, j as f64 * l0);
                let on_axis = i == 0 && j == 0;
                let highest = if on_axis { top.max(-3.5 * l0) } else { -0.5 * l0 };
                let mut z = -3.5 * l0;
                while z <= highest + 1e-9 * l0 {
                    p.push(DVec3::new(x, y, z), Kind::Surface);
                    z += l0;
                }
            }
        }
        for &r in drop {
            p.push(r, Kind::Surface);
        }
        p
    }

    #[test]
    fn the_surface_on_the_axis_rises_when_its_water_passes_the_level() {
        let l0 = 1e-3;
        let dome = Dome { centre: DVec3::ZERO, radius: 0.01, water_line: std::f64::consts::FRAC_PI_2, level: 0.0 };
        let mut e = Events { hole_opened: Some(0.0), ..Events::new(0) };
        // A cavity on the axis, then the level, then a column 2 mm above it, then back.
        for (t, top) in [(0.01, -2.5e-3), (0.02, -0.5e-3), (0.03, 1.5e-3), (0.04, -0.5e-3)] {
            e.observe(&pool(l0, top, &[]), &[], dome, l0, t);
        }
        assert_eq!(e.axis_rise, Some(0.03), "{e:?}");
        assert!((e.axis_peak.unwrap() - 2e-3).abs() < 1e-12, "{e:?}");
        assert_eq!(e.axis_peak_time, Some(0.03));
    }

    /// A drop over the column on the axis is not the surface: a cube of eight particles two
    /// spacings clear of the column's top leaves the axis height at the column's; the same
    /// cube a spacing above the top (touching it) is part of the column.
    #[test]
    fn a_drop_over_the_axis_is_not_its_surface() {
        let l0 = 1e-3;
        let cube = |z0: f64| -> Vec<DVec3> { (0..8).map(|c| DVec3::new((c & 1) as f64, ((c >> 1) & 1) as f64, (c >> 2) as f64) * l0 * 0.9 + DVec3::new(-0.45 * l0, -0.45 * l0, z0)).collect() };
        let top = 1.5e-3;
        let column = axis_height(&pool(l0, top, &[]), DVec3::ZERO, 1.5 * l0, l0, 0.0).unwrap();
        let clear = axis_height(&pool(l0, top, &cube(top + 3.0 * l0)), DVec3::ZERO, 1.5 * l0, l0, 0.0).unwrap();
        let touching = axis_height(&pool(l0, top, &cube(top + 0.9 * l0)), DVec3::ZERO, 1.5 * l0, l0, 0.0).unwrap();
        assert!((column - 2e-3).abs() < 1e-12, "column {column}");
        assert!((clear - column).abs() < 1e-12, "a drop 2 spacings clear read as the surface: {clear} against {column}");
        assert!((touching - (top + 0.9 * l0 + 0.9 * l0 + 0.5 * l0)).abs() < 1e-12, "a drop touching the column: {touching}");
    }
}
