//! The metrics a case can name: each a function that runs the case's scene and measures it
//! against a formula, published data or a stability criterion, returning named figures.
//!
//! | metric | figures | against |
//! |---|---|---|
//! | `lattice_constants` | `n0_error`, `lambda_error` | the reference's n0 = 11.659, lambda = 2.935 l0^2 |
//! | `hydrostatic_pressure` | `error`, `half_shift_error` | `rho g (H - z)`, `rho g (H - l0/2 - z)` |
//! | `still_surface` | `max_speed`, `rms_speed`, `max_drift_l0`, `min_top_gap_l0` | rest: no speed, no drift, layers `l0` apart |
//! | `standing_wave` | `error`, `period_ms`, `decay` | the dispersion relation `(g k + sigma k^3 / rho) tanh(k h)` |
//! | `ring_focus` | `error`, `peak_error`, `peak_ratio`, `peak_time_diff_ms` | the linear Cauchy-Poisson answer for a ring of waves focusing on the axis |
//! | `dam_break_front` | `error`, `shifted_error` | Koshizuka & Oka (1996)'s experiment |
//! | `laplace_pressure` | `error` | `2 sigma / R` (Laplace) |
//! | `rayleigh_period` | `error` | Rayleigh's mode-2 period |
//! | `taylor_culick_rim` | `error` | `sqrt(2 sigma / (rho h))` (Taylor 1959; Culick 1960) |
//! | `bubble_events`, `bubble_events_recorded` | `error` | the video's 2, 6 and 10 ms |
//! | `film_drops` | `error`, `factor`, `drops`, `mass_account` | Lhuissier & Villermaux's `<d> ~ R^{3/8} h^{5/8}` |
//! | `open_cavity_axis`, `open_cavity_axis_recorded` | `rise_ms`, `peak_mm`, `peak_ms`, `below_ms`, `rms_mm`, ... | Basilisk's axisymmetric collapse (R/128) |
//! | `stability`, `near_contact` | `stable`, `max_speed`, ... | a blow-up or a speed bound |
//!
//! Every `*error` figure is a relative error (dimensionless, 1 = 100%).

pub mod collapse;
pub mod focus;
pub mod rest;
pub mod stability;
pub mod validation;
pub mod waves;

use std::path::Path;

use anyhow::{anyhow, Result};
use serde::de::DeserializeOwned;
use sim::SceneSpec;

use super::Run;

/// A named figure of a run.
#[derive(Debug, Clone)]
pub struct Figure {
    pub name: &'static str,
    pub value: f64,
    /// Its unit ("" for a dimensionless one).
    pub unit: &'static str,
    /// What it is, for the report.
    pub about: &'static str,
    /// A relative error (plotted against run time in the validation suite).
    pub is_error: bool,
    /// A yes/no figure (1 or 0).
    pub is_flag: bool,
}

impl Figure {
    /// A relative error (dimensionless).
    pub fn error(name: &'static str, about: &'static str, value: f64) -> Self {
        Figure { name, value, unit: "", about, is_error: true, is_flag: false }
    }

    /// A quantity in `unit`.
    pub fn value(name: &'static str, unit: &'static str, about: &'static str, value: f64) -> Self {
        Figure { name, value, unit, about, is_error: false, is_flag: false }
    }

    /// A yes/no answer.
    pub fn flag(name: &'static str, about: &'static str, yes: bool) -> Self {
        Figure { name, value: if yes { 1.0 } else { 0.0 }, unit: "", about, is_error: false, is_flag: true }
    }

    /// The value as the report writes it.
    pub fn show(&self) -> String {
        if self.is_flag {
            (if self.value != 0.0 { "yes" } else { "no" }).into()
        } else {
            format!("{:.3e}", self.value)
        }
    }
}

/// What a metric measured in one run.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    pub figures: Vec<Figure>,
    /// Further figures and notes, for the report.
    pub detail: String,
    /// Whether the run's wall time means anything (false for a lattice sum or figures read
    /// from files): untimed runs are left out of the error-against-time plot.
    pub timed: bool,
    /// A measured curve to plot beside its references (the case's own plot), if any.
    pub curve: Option<Curve>,
}

/// A run's measured curve and the reference curves it is held against.
#[derive(Debug, Clone, Default)]
pub struct Curve {
    /// Axis titles, with their units.
    pub x_label: String,
    pub y_label: String,
    /// The run's points `(x, y)`.
    pub points: Vec<(f64, f64)>,
    /// The references' points, by label.
    pub references: Vec<(String, Vec<(f64, f64)>)>,
}

impl Outcome {
    pub fn figure(&self, name: &str) -> Option<&Figure> {
        self.figures.iter().find(|f| f.name == name)
    }
}

/// What a metric is handed: the run and the output folder (for the metrics that read runs
/// made there).
pub struct Input<'a> {
    pub run: &'a Run,
    pub out: &'a Path,
}

impl Input<'_> {
    /// The run's scene, for the metrics that need one.
    pub fn scene(&self) -> Result<SceneSpec> {
        self.run.scene.clone().ok_or_else(|| anyhow!("this metric needs a scene: give the case a `base`"))
    }

    /// The run's length (s), the scene's `end_time`.
    pub fn end_time(&self) -> Result<f64> {
        self.run.end_time.ok_or_else(|| anyhow!("this metric runs for the scene's end_time (s): set it in the base or the overrides"))
    }

    /// The metric's parameters read as `T` (unknown keys refused).
    pub fn params<T: DeserializeOwned>(&self) -> Result<T> {
        toml::Value::Table(self.run.params.clone()).try_into().map_err(|e: toml::de::Error| anyhow!("params: {}", e.message()))
    }
}

/// A metric: its name in the cases file and its function; `Ok(None)` when there was
/// nothing to measure (a run not made, for `bubble_events_recorded`).
pub struct Metric {
    pub name: &'static str,
    pub measure: fn(&Input) -> Result<Option<Outcome>>,
}

/// Every metric, by name.
pub const METRICS: &[Metric] = &[
    Metric { name: "lattice_constants", measure: validation::lattice_constants },
    Metric { name: "hydrostatic_pressure", measure: validation::hydrostatic_pressure },
    Metric { name: "still_surface", measure: rest::still_surface },
    Metric { name: "standing_wave", measure: waves::standing_wave },
    Metric { name: "ring_focus", measure: focus::ring_focus },
    Metric { name: "dam_break_front", measure: validation::dam_break_front },
    Metric { name: "laplace_pressure", measure: validation::laplace_pressure },
    Metric { name: "rayleigh_period", measure: validation::rayleigh_period },
    Metric { name: "taylor_culick_rim", measure: validation::taylor_culick_rim },
    Metric { name: "bubble_events", measure: validation::bubble_events },
    Metric { name: "bubble_events_recorded", measure: validation::bubble_events_recorded },
    Metric { name: "film_drops", measure: validation::film_drops },
    Metric { name: "open_cavity_axis", measure: collapse::open_cavity_axis },
    Metric { name: "open_cavity_axis_recorded", measure: collapse::open_cavity_axis_recorded },
    Metric { name: "stability", measure: stability::stability },
    Metric { name: "near_contact", measure: stability::near_contact },
];

pub fn find(name: &str) -> Option<&'static Metric> {
    METRICS.iter().find(|m| m.name == name)
}
