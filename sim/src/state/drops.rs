//! The spray's drops: Lagrangian particles of their own diameter, far below the spacing
//! `l0`, shed by the film's rim and moving with gravity and the air's drag
//! ([`crate::models::spray`]). Empty in a scene without spray.

use std::collections::BTreeMap;

use glam::DVec3;

use crate::particles::retain;

/// The drops in flight, and the record of every drop shed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drops {
    /// Centres (m).
    pub position: Vec<DVec3>,
    /// Velocities (m/s).
    pub velocity: Vec<DVec3>,
    /// Diameters (m).
    pub diameter: Vec<f64>,
    /// Ids, stable while the drop flies, in the order drops were shed.
    pub id: Vec<u32>,
    /// The id of the next drop.
    pub next_id: u32,
    /// Drops shed so far by each rim particle, by the particle's id: which draw of the
    /// size distribution the particle's next drop takes, so that the sizes depend on
    /// neither the thread count nor the step at which a drop's mass is complete.
    pub shed_by: BTreeMap<u32, u32>,
    /// Every drop shed: the time (s) and its diameter (m).
    pub log: Vec<[f64; 2]>,
}

impl Drops {
    /// Drops in flight.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Adds a drop at `r` (m) moving at `u` (m/s), `d` (m) across, shed at `time` (s).
    pub fn push(&mut self, r: DVec3, u: DVec3, d: f64, time: f64) {
        self.position.push(r);
        self.velocity.push(u);
        self.diameter.push(d);
        self.id.push(self.next_id);
        self.next_id += 1;
        self.log.push([time, d]);
    }

    /// Keeps the drops marked in `keep`, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        retain(&mut self.position, keep);
        retain(&mut self.velocity, keep);
        retain(&mut self.diameter, keep);
        retain(&mut self.id, keep);
    }

    /// The sizes of every drop shed so far.
    pub fn sizes(&self) -> Sizes {
        let mut d: Vec<f64> = self.log.iter().map(|e| e[1]).collect();
        d.sort_by(f64::total_cmp);
        let n = d.len();
        let q = |f: f64| if n == 0 { f64::NAN } else { d[((f * (n - 1) as f64).round() as usize).min(n - 1)] };
        Sizes {
            count: n,
            mean: if n == 0 { f64::NAN } else { d.iter().sum::<f64>() / n as f64 },
            d10: q(0.1),
            d50: q(0.5),
            d90: q(0.9),
            min: d.first().copied().unwrap_or(f64::NAN),
            max: d.last().copied().unwrap_or(f64::NAN),
            sorted: d,
        }
    }

    /// The mass (kg) of the drops in flight at water density `rho` (kg/m^3).
    pub fn mass(&self, rho: f64) -> f64 {
        self.diameter.iter().map(|&d| drop_mass(d, rho)).sum()
    }
}

/// The diameters (m) of the drops shed: their number, mean, deciles and range (NaN
/// where there are none), and all of them in increasing order.
#[derive(Debug, Clone, PartialEq)]
pub struct Sizes {
    pub count: usize,
    pub mean: f64,
    pub d10: f64,
    pub d50: f64,
    pub d90: f64,
    pub min: f64,
    pub max: f64,
    pub sorted: Vec<f64>,
}

/// The mass (kg) of a drop `d` (m) across at density `rho` (kg/m^3): `rho pi d^3 / 6`.
pub fn drop_mass(d: f64, rho: f64) -> f64 {
    rho * std::f64::consts::PI * d * d * d / 6.0
}
