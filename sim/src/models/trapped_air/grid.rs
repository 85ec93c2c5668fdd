//! The empty space of the scene on a grid of `l0 / 2` cells, and the pockets of it that the
//! water has closed off from the open air.
//!
//! A cell is empty where its centre lies farther than [`EMPTY`] `l0` from every particle
//! but the air's: inside a lattice of spacing `l0` no point is farther than `sqrt(3)/2 l0 =
//! 0.866 l0` from a particle, so the water's own lattice is never empty. The empty cells
//! joined to a face of the grid that is open (not a tank wall) are the atmosphere; every
//! other connected set of empty cells (6-neighbour) is a pocket, unless it holds an air
//! particle (the air model's own bubble), or is smaller than [`SMALLEST`] cells: the
//! gaps a disordered lattice leaves under its surface are one to three cells, a bubble a
//! spacing across holds about four. A pocket's volume is measured smoothly, so that it does
//! not jump by a cell's volume as the particles move: each of its cells counts `h^3`, and
//! each cell beside one of them (6-neighbour) `h^3 s(d)`, where `d` is the cell's
//! distance to the nearest particle and `s` rises linearly from 0 at [`RAMP`] `l0` to 1 at
//! [`EMPTY`] `l0` (a lattice's own cells lie within `0.87 l0` of a particle, most within
//! `0.75 l0`).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU32, Ordering};

use glam::{DVec3, IVec3};
use rayon::prelude::*;

use crate::particles::Kind;

/// A cell farther than this from every particle is empty, in units of `l0`.
pub const EMPTY: f64 = 0.9;
/// Where the share of a cell beside a pocket starts to rise, in units of `l0`.
pub const RAMP: f64 = 0.75;
/// The fewest empty cells a pocket holds: a sphere a spacing across.
pub const SMALLEST: usize = 5;
/// How far from `r` [`EmptySpace::pocket_at`] looks for a pocket's cell, in cells.
const BAND: i32 = 2;
/// The label of a cell that is not empty.
const FULL: i32 = -1;
/// The label of the atmosphere (and of the air model's bubbles).
pub const OPEN: i32 = 0;

/// A pocket of empty space the water has closed.
#[derive(Debug, Clone, PartialEq)]
pub struct Pocket {
    /// The smooth volume (m^3), see the module's doc.
    pub volume: f64,
    /// Its centre: the mean of its cells' centres weighted as its volume (m).
    pub centre: DVec3,
    /// The box of its empty cells' centres, lower and upper corners (m).
    pub bounds: (DVec3, DVec3),
}

/// The grid of one step: each cell's squared distance to the nearest particle (in cells^2,
/// capped) and its label: [`FULL`], [`OPEN`], or pocket `k + 1`.
pub struct EmptySpace {
    lo: DVec3,
    h: f64,
    l0: f64,
    dims: IVec3,
    d2: Vec<f32>,
    label: Vec<i32>,
    pub pockets: Vec<Pocket>,
}

impl EmptySpace {
    /// The empty space around the water of `position` (kinds `kind`, spacing `l0`, m)
    /// inside `bounds` (the tank's inside, m; `None` for a scene without walls): the grid
    /// spans the water grown by `2 l0` (clipped by the tank), and a face of it is open
    /// unless the tank clipped it.
    pub fn find(position: &[DVec3], kind: &[Kind], l0: f64, bounds: Option<(DVec3, DVec3)>) -> Self {
        let h = 0.5 * l0;
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for (r, k) in position.iter().zip(kind) {
            if k.is_water() {
                lo = lo.min(*r);
                hi = hi.max(*r);
            }
        }
        let margin = DVec3::splat(2.0 * l0);
        let (mut lo, mut hi) = (lo - margin, hi + margin);
        let mut open = [[true; 2]; 3];
        if let Some((tlo, thi)) = bounds {
            for a in 0..3 {
                if lo[a] <= tlo[a] {
                    lo[a] = tlo[a];
                    open[a][0] = false;
                }
                if hi[a] >= thi[a] {
                    hi[a] = thi[a];
                    open[a][1] = false;
                }
            }
        }
        if !(lo.cmplt(hi).all()) {
            return Self { lo, h, l0, dims: IVec3::ZERO, d2: Vec::new(), label: Vec::new(), pockets: Vec::new() };
        }
        let dims = ((hi - lo) / h).ceil().as_ivec3().max(IVec3::ONE);
        let mut grid = Self { lo, h, l0, dims, d2: Vec::new(), label: Vec::new(), pockets: Vec::new() };
        grid.d2 = grid.distances(position, kind);
        let air = grid.air_cells(position, kind);
        grid.label = grid.components(&open, &air);
        grid.pockets = grid.measure();
        grid
    }

    fn index(&self, c: IVec3) -> usize {
        (c.x + self.dims.x * (c.y + self.dims.y * c.z)) as usize
    }

    fn inside(&self, c: IVec3) -> bool {
        c.cmpge(IVec3::ZERO).all() && c.cmplt(self.dims).all()
    }

    /// The cells of the grid within `reach` cells of `c` along each axis.
    fn around(&self, c: IVec3, reach: i32) -> impl Iterator<Item = IVec3> + '_ {
        let side = 2 * reach + 1;
        (0..side * side * side)
            .map(move |k| c + IVec3::new(k % side, (k / side) % side, k / (side * side)) - reach)
            .filter(|q| self.inside(*q))
    }

    fn centre(&self, c: IVec3) -> DVec3 {
        self.lo + (c.as_dvec3() + 0.5) * self.h
    }

    /// The cell holding `r` (not necessarily inside the grid).
    pub fn cell(&self, r: DVec3) -> IVec3 {
        ((r - self.lo) / self.h).floor().as_ivec3()
    }

    fn coords(&self, k: usize) -> IVec3 {
        let k = k as i32;
        IVec3::new(k % self.dims.x, (k / self.dims.x) % self.dims.y, k / (self.dims.x * self.dims.y))
    }

    /// Each cell's squared distance to its nearest particle, in cells^2, capped just above
    /// the empty threshold: the minimum over particles, the same at any thread count.
    fn distances(&self, position: &[DVec3], kind: &[Kind]) -> Vec<f32> {
        let cap = (EMPTY * self.l0 / self.h) as f32;
        let cap2 = (cap * cap) * 1.0001;
        let d2: Vec<AtomicU32> = (0..self.dims.element_product()).map(|_| AtomicU32::new(cap2.to_bits())).collect();
        let reach = cap.ceil() as i32;
        position.par_iter().zip(kind).for_each(|(r, k)| {
            if *k == Kind::Air {
                return;
            }
            let x = (*r - self.lo) / self.h;
            let c = (x - 0.5).round().as_ivec3();
            for q in self.around(c, reach) {
                let e = (q.as_dvec3() + 0.5 - x).length_squared() as f32;
                if e < cap2 {
                    // Non-negative floats order as their bits.
                    d2[self.index(q)].fetch_min(e.to_bits(), Ordering::Relaxed);
                }
            }
        });
        d2.into_iter().map(|a| f32::from_bits(a.into_inner())).collect()
    }

    /// The cells that hold an air particle.
    fn air_cells(&self, position: &[DVec3], kind: &[Kind]) -> Vec<usize> {
        position.iter().zip(kind).filter(|(_, k)| **k == Kind::Air).map(|(r, _)| self.cell(*r)).filter(|c| self.inside(*c)).map(|c| self.index(c)).collect()
    }

    fn empty(&self, k: usize) -> bool {
        let cap = EMPTY * self.l0 / self.h;
        self.d2[k] as f64 > cap * cap
    }

    /// Labels: the atmosphere flooded from the open faces, then each other component of
    /// empty cells, in the order of their first cell; those holding air are the air's.
    fn components(&self, open: &[[bool; 2]; 3], air: &[usize]) -> Vec<i32> {
        let n = self.d2.len();
        let mut label: Vec<i32> = (0..n).map(|k| if self.empty(k) { i32::MIN } else { FULL }).collect();
        let mut queue = VecDeque::new();
        for k in 0..n {
            let c = self.coords(k);
            let on_open = (0..3).any(|a| (open[a][0] && c[a] == 0) || (open[a][1] && c[a] == self.dims[a] - 1));
            if on_open && label[k] == i32::MIN {
                label[k] = OPEN;
                queue.push_back(k);
            }
        }
        self.flood(&mut label, &mut queue, OPEN);
        let mut next = 1;
        for k in 0..n {
            if label[k] == i32::MIN {
                label[k] = next;
                queue.push_back(k);
                self.flood(&mut label, &mut queue, next);
                next += 1;
            }
        }
        // A pocket holding air is the air model's bubble; one smaller than SMALLEST cells is a
        // gap of the lattice.
        let mut airy = vec![false; next as usize];
        for &k in air {
            if label[k] > OPEN {
                airy[label[k] as usize] = true;
            }
        }
        let mut size = vec![0usize; next as usize];
        for &l in &label {
            if l > OPEN {
                size[l as usize] += 1;
            }
        }
        for (a, s) in airy.iter_mut().zip(&size).skip(1) {
            *a |= *s < SMALLEST;
        }
        // Renumber the pockets without air, in order.
        let mut renum = vec![OPEN; next as usize];
        let mut m = 1;
        for (l, a) in airy.iter().enumerate().skip(1) {
            if !a {
                renum[l] = m;
                m += 1;
            }
        }
        label.iter_mut().for_each(|l| {
            if *l > OPEN {
                *l = renum[*l as usize];
            }
        });
        label
    }

    fn flood(&self, label: &mut [i32], queue: &mut VecDeque<usize>, id: i32) {
        const STEPS: [IVec3; 6] = [IVec3::X, IVec3::NEG_X, IVec3::Y, IVec3::NEG_Y, IVec3::Z, IVec3::NEG_Z];
        while let Some(k) = queue.pop_front() {
            let c = self.coords(k);
            for s in STEPS {
                let q = c + s;
                if self.inside(q) {
                    let j = self.index(q);
                    if label[j] == i32::MIN {
                        label[j] = id;
                        queue.push_back(j);
                    }
                }
            }
        }
    }

    /// Each pocket's smooth volume, centre and box: its cells, and the cells beside them.
    fn measure(&self) -> Vec<Pocket> {
        const STEPS: [IVec3; 6] = [IVec3::X, IVec3::NEG_X, IVec3::Y, IVec3::NEG_Y, IVec3::Z, IVec3::NEG_Z];
        let count = self.label.iter().copied().max().unwrap_or(0).max(0) as usize;
        if count == 0 {
            return Vec::new();
        }
        let mut sums = vec![(0.0f64, DVec3::ZERO); count];
        let mut boxes = vec![(DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)); count];
        let mut seen: Vec<i32> = vec![0; self.label.len()];
        let cell3 = self.h * self.h * self.h;
        for k in 0..self.label.len() {
            let id = self.label[k];
            if id <= OPEN {
                continue;
            }
            let c = self.coords(k);
            let x = self.centre(c);
            let (b, e) = (&mut boxes[id as usize - 1], &mut sums[id as usize - 1]);
            (b.0, b.1) = (b.0.min(x), b.1.max(x));
            e.0 += cell3;
            e.1 += x * cell3;
            for s in STEPS {
                let q = c + s;
                if !self.inside(q) {
                    continue;
                }
                let j = self.index(q);
                // A cell beside the pocket counts once, and only if it is not empty itself.
                if seen[j] == id || self.label[j] != FULL {
                    continue;
                }
                seen[j] = id;
                let w = self.share(j) * cell3;
                e.0 += w;
                e.1 += self.centre(q) * w;
            }
        }
        sums.into_iter()
            .zip(boxes)
            .map(|((v, m), bounds)| Pocket { volume: v, centre: if v > 0.0 { m / v } else { DVec3::ZERO }, bounds })
            .collect()
    }

    /// `s(d)` of cell `k`: 0 at [`RAMP`] spacings from a particle, 1 at [`EMPTY`].
    fn share(&self, k: usize) -> f64 {
        let d = (self.d2[k] as f64).sqrt() * self.h / self.l0;
        ((d - RAMP) / (EMPTY - RAMP)).clamp(0.0, 1.0)
    }

    /// The pocket (index into [`Self::pockets`]) whose empty cells are nearest to `r` within
    /// `radius` (m), if the nearest empty cell there is a pocket's and not the
    /// atmosphere's; ties go to the first cell in index order.
    pub fn pocket_facing(&self, r: DVec3, radius: f64) -> Option<usize> {
        let reach = (radius / self.h).ceil() as i32;
        let l = self.nearest(r, reach, |l, e| l != FULL && e <= radius * radius)?;
        (l > OPEN).then(|| l as usize - 1)
    }

    /// The label of the cell nearest to `r` (its centre) within `reach` cells of `r`'s
    /// that passes `keep(label, squared distance)`; ties go to the first in index order.
    fn nearest(&self, r: DVec3, reach: i32, keep: impl Fn(i32, f64) -> bool) -> Option<i32> {
        let mut best: Option<(f64, i32)> = None;
        for q in self.around(self.cell(r), reach) {
            let (l, e) = (self.label[self.index(q)], (self.centre(q) - r).length_squared());
            if keep(l, e) && best.is_none_or(|(b, _)| e < b) {
                best = Some((e, l));
            }
        }
        best.map(|(_, l)| l)
    }

    /// The pocket whose cells or band hold `r`, if any.
    pub fn pocket_at(&self, r: DVec3) -> Option<usize> {
        if !self.inside(self.cell(r)) {
            return None;
        }
        self.nearest(r, BAND, |l, _| l > OPEN).map(|l| l as usize - 1)
    }
}
