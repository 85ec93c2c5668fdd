//! The pockets of air the water has closed over ([`crate::models::trapped_air`]), as the
//! last step left them: what the next step follows them by and what a checkpoint keeps.

use glam::DVec3;

/// A pocket of trapped air.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pocket {
    /// Its centre (m).
    pub centre: DVec3,
    /// Its volume when it closed (m^3).
    pub closed_volume: f64,
    /// The gas's pressure when it closed, the Laplace pressure of its surface (Pa, gauge).
    pub closing_pressure: f64,
    /// Its volume now (m^3).
    pub volume: f64,
    /// Its gas's pressure now (Pa, gauge).
    pub pressure: f64,
    /// Steps since it was last found.
    pub missed: u32,
}
