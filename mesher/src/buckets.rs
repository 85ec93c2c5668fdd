//! Weighted particles bucketed in cubic cells, for the mesher's searches within a radius.

use glam::Vec3;

/// Weighted particles bucketed by cells of size `h`, in a fixed order.
pub(crate) struct Buckets {
    origin: Vec3,
    inv: f32,
    dims: [i32; 3],
    start: Vec<u32>,
    /// Position, weight and index of each particle, cell by cell.
    sorted: Vec<(Vec3, f32, u32)>,
}

impl Buckets {
    pub(crate) fn new(points: &[Vec3], weights: &[f32], lo: Vec3, hi: Vec3, h: f32) -> Self {
        let origin = lo - Vec3::splat(h);
        let inv = 1.0 / h;
        let ext = ((hi - origin) * inv).floor() + Vec3::splat(2.0);
        let dims = [ext.x as i32, ext.y as i32, ext.z as i32];
        let cell = |p: Vec3| {
            let c = ((p - origin) * inv).floor();
            (c.x as i32 + dims[0] * (c.y as i32 + dims[1] * c.z as i32)) as usize
        };
        let n = (dims[0] * dims[1] * dims[2]) as usize;
        let mut start = vec![0u32; n + 1];
        for p in points {
            start[cell(*p) + 1] += 1;
        }
        for c in 0..n {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut sorted = vec![(Vec3::ZERO, 0.0, 0); points.len()];
        for (i, (p, w)) in points.iter().zip(weights).enumerate() {
            let c = cell(*p);
            sorted[fill[c] as usize] = (*p, *w, i as u32);
            fill[c] += 1;
        }
        Self { origin, inv, dims, start, sorted }
    }

    /// The box around the particles of each cell that holds any (min, max), in the cells'
    /// order.
    pub(crate) fn cell_boxes(&self) -> Vec<(Vec3, Vec3)> {
        self.start
            .windows(2)
            .filter(|w| w[1] > w[0])
            .map(|w| {
                let run = &self.sorted[w[0] as usize..w[1] as usize];
                run.iter().fold((run[0].0, run[0].0), |(lo, hi), (p, _, _)| (lo.min(*p), hi.max(*p)))
            })
            .collect()
    }

    /// The particles in the cells overlapping the box `lo..hi`, as runs of the bucket
    /// order (position, weight, index): a row of cells along x at a time. Always inlined,
    /// so that the caller's loop over them is compiled with the caller's target features
    /// (the AVX2 splat of [`crate::reconstruct`]).
    #[inline(always)]
    pub(crate) fn runs(&self, lo: Vec3, hi: Vec3) -> impl Iterator<Item = &[(Vec3, f32, u32)]> {
        let a = ((lo - self.origin) * self.inv).floor();
        let b = ((hi - self.origin) * self.inv).floor();
        let clamp = |v: f32, d: i32| (v as i32).clamp(0, d - 1);
        let (x0, x1) = (clamp(a.x, self.dims[0]), clamp(b.x, self.dims[0]));
        let (y0, y1) = (clamp(a.y, self.dims[1]), clamp(b.y, self.dims[1]));
        let (z0, z1) = (clamp(a.z, self.dims[2]), clamp(b.z, self.dims[2]));
        (z0..=z1).flat_map(move |z| {
            (y0..=y1).map(move |y| {
                let row = self.dims[0] * (y + self.dims[1] * z);
                &self.sorted[self.start[(row + x0) as usize] as usize..self.start[(row + x1 + 1) as usize] as usize]
            })
        })
    }

    /// Calls `f(position, weight, index)` with every particle in the cells overlapping the
    /// box `lo..hi`.
    #[inline(always)]
    pub(crate) fn in_box(&self, lo: Vec3, hi: Vec3, mut f: impl FnMut(Vec3, f32, u32)) {
        for run in self.runs(lo, hi) {
            for &(p, w, i) in run {
                f(p, w, i);
            }
        }
    }
}
