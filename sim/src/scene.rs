//! Scene builders: the initial particles of each kind of scene.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::particles::{Kind, Particles};

/// The geometry of a scene, tagged by its `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Geometry {
    DamBreak(DamBreak),
}

impl Geometry {
    pub fn kind_name(&self) -> &'static str {
        match self {
            Geometry::DamBreak(_) => "dam_break",
        }
    }

    /// The tank's inside as (min, max) corners (m).
    pub fn tank(&self) -> (DVec3, DVec3) {
        match self {
            Geometry::DamBreak(d) => (
                DVec3::ZERO,
                DVec3::new(d.tank_length, d.tank_depth, d.tank_height),
            ),
        }
    }

    /// Places the particles on a cubic lattice of spacing `l0` (m), with walls thick
    /// enough (`ceil(re / l0)` layers) to complete the number density within `re` (m).
    pub fn build(&self, l0: f64, re: f64) -> Particles {
        match self {
            Geometry::DamBreak(d) => d.build(l0, re),
        }
    }
}

/// A water column released at one end of a box: Koshizuka & Oka (1996), Nucl. Sci. Eng.
/// 123:421 and Martin & Moyce (1952). x runs along the tank, y across, z up; the column
/// stands against the wall at x = 0 and spans the tank's whole depth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DamBreak {
    /// Column width `a` (m), along x. Koshizuka & Oka: 0.146.
    pub column_width: f64,
    /// Column height (m). Koshizuka & Oka: 2a = 0.292.
    pub column_height: f64,
    /// Tank length (m), along x. Koshizuka & Oka: 4a = 0.584.
    pub tank_length: f64,
    /// Tank depth (m), along y (the column's depth too).
    pub tank_depth: f64,
    /// Wall height (m); the tank is open at the top.
    pub tank_height: f64,
}

impl DamBreak {
    fn build(&self, l0: f64, re: f64) -> Particles {
        let count = |len: f64| (len / l0).round().max(1.0) as i64;
        let (nx, ny, nz) = (count(self.tank_length), count(self.tank_depth), count(self.tank_height));
        let (wx, wz) = (count(self.column_width), count(self.column_height));
        let layers = (re / l0).ceil() as i64;
        let mut p = Particles::default();
        let at = |i: i64, j: i64, k: i64| {
            DVec3::new((i as f64 + 0.5) * l0, (j as f64 + 0.5) * l0, (k as f64 + 0.5) * l0)
        };
        // Water first, so that water ids are 0..n_water.
        for k in 0..wz.min(nz) {
            for j in 0..ny {
                for i in 0..wx.min(nx) {
                    p.push(at(i, j, k), Kind::Water);
                }
            }
        }
        for k in -layers..nz {
            for j in -layers..ny + layers {
                for i in -layers..nx + layers {
                    // How many cells outside the inside the lattice site lies (0: inside).
                    let out = |v: i64, n: i64| if v < 0 { -v } else if v >= n { v - n + 1 } else { 0 };
                    let depth = out(i, nx).max(out(j, ny)).max(out(k, nz));
                    if depth == 0 {
                        continue;
                    }
                    let kind = if depth == 1 { Kind::Wall } else { Kind::Dummy };
                    p.push(at(i, j, k), kind);
                }
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dam_break_counts() {
        let g = DamBreak {
            column_width: 0.1,
            column_height: 0.2,
            tank_length: 0.4,
            tank_depth: 0.05,
            tank_height: 0.25,
        };
        let l0 = 0.01;
        let p = g.build(l0, 3.1 * l0);
        let c = p.count_by_frame_code();
        assert_eq!(c[0], 10 * 5 * 20);
        // Boundary: the box grown by 4 layers on each side and below, less the inside.
        assert_eq!(c[4], (40 + 8) * (5 + 8) * (25 + 4) - 40 * 5 * 25);
        // No two particles share a site.
        let mut keys: Vec<_> = p.position.iter()
            .map(|v| ((v.x / l0).floor() as i64, (v.y / l0).floor() as i64, (v.z / l0).floor() as i64))
            .collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), p.len());
    }
}
