//! # Spray: the film's water becomes drops
//!
//! The rim of a bursting cap does not keep the film's water: centrifuged on the curved cap,
//! it destabilises and sheds drops (Lhuissier & Villermaux 2012, J. Fluid Mech. 696).
//! The scene's `[spray]` table switches this on for a real film (`film.model = "rim"`):
//! - the shedding model, chosen by name in `[spray.shedding]` ([`shedding`]), says which
//!   drops each piece of rim sheds; they leave it at its velocity (the ligaments' tips
//!   leave the curved path along its tangent), just outside it, their mass taken from it;
//! - the drops are Lagrangian particles of their own diameter, far below `l0`
//!   ([`crate::state::drops`]), moving with gravity and the drag of still air
//!   ([`drag`], the law chosen by name in `spray.drag`);
//! - a drop that comes within `l0 / 2 + d / 2` of a water particle has reached the water:
//!   its momentum goes to that particle and its mass to the water's account
//!   (`Counters::drop_mass_to_water`; an MPS particle's mass is fixed, so the drop's volume
//!   is not added to the water's particles); a drop that leaves the tank (sideways or
//!   through its floor) is counted out with its mass (`Counters::drop_mass_left`).
//!
//! So the film's mass is kept from film to rim to drops to water: at every step
//! `intact film + rim + drops in flight + drops in the water + drops gone + rim in the
//! water = the film's mass at t = 0` (`sim/tests/spray.rs`).

pub mod drag;
pub mod shedding;

use glam::DVec3;
use serde::{Deserialize, Serialize};

pub use drag::{DragLaw, StillAir};
pub use shedding::{CentrifugedRim, RimPiece, RimRayleighTaylor, SheddingModel, SheddingSpec};

use crate::models::film::{FilmModel, FilmNormal};
use crate::numerics::grid::CellGrid;
use crate::particles::Kind;
use crate::state::drops::drop_mass;
use crate::state::State;

/// The `[spray]` table of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpraySpec {
    /// How the rim sheds drops.
    pub shedding: SheddingSpec,
    /// The drops' drag law. Default `schiller_naumann`.
    #[serde(default = "default_drag")]
    pub drag: DragLaw,
    /// The outside air's density (kg/m^3). Default 1.2.
    #[serde(default = "default_air_density")]
    pub air_density: f64,
    /// The outside air's dynamic viscosity (Pa s). Default 1.81e-5 (20 C).
    #[serde(default = "default_air_viscosity")]
    pub air_viscosity: f64,
}

fn default_drag() -> DragLaw {
    DragLaw::SchillerNaumann
}
fn default_air_density() -> f64 {
    1.2
}
fn default_air_viscosity() -> f64 {
    1.81e-5
}

impl SpraySpec {
    /// Spray shed by `shedding`, every other key at its default.
    pub fn new(shedding: SheddingSpec) -> Self {
        Self { shedding, drag: default_drag(), air_density: default_air_density(), air_viscosity: default_air_viscosity() }
    }

    /// Range checks: `Err((key, message))`, the key relative to `[spray]`.
    pub fn check(&self) -> Result<(), (String, String)> {
        if !(self.air_density > 0.0 && self.air_density < 100.0) {
            return Err(("air_density".into(), format!("must lie in (0, 100) kg/m^3, got {}", self.air_density)));
        }
        if !(self.air_viscosity > 0.0 && self.air_viscosity < 1.0) {
            return Err(("air_viscosity".into(), format!("must be a dynamic viscosity in (0, 1) Pa s, got {}", self.air_viscosity)));
        }
        self.shedding.check().map_err(|(k, m)| (format!("shedding.{k}"), m))
    }
}

/// The spray at one resolution.
#[derive(Debug)]
pub struct Spray {
    shedding: Box<dyn SheddingModel>,
    drag: DragLaw,
    air: StillAir,
    /// Water density (kg/m^3).
    rho: f64,
    /// Particle spacing (m).
    l0: f64,
    /// The tank (m): a drop outside it in x or y, or below it, has left.
    tank: (DVec3, DVec3),
    gravity: DVec3,
}

/// What the spray takes of the scene.
#[derive(Debug, Clone, Copy)]
pub struct SprayScene {
    pub density: f64,
    pub sigma: f64,
    /// The film's thickness `h` (m).
    pub thickness: f64,
    pub l0: f64,
    pub tank: (DVec3, DVec3),
    pub gravity: DVec3,
}

impl Spray {
    pub fn new(spec: &SpraySpec, scene: &SprayScene) -> Self {
        let shedding: Box<dyn SheddingModel> = match &spec.shedding {
            SheddingSpec::RimRayleighTaylor(m) => Box::new(CentrifugedRim::new(m, scene.density, scene.sigma, scene.thickness)),
        };
        Self {
            shedding,
            drag: spec.drag,
            air: StillAir { density: spec.air_density, viscosity: spec.air_viscosity },
            rho: scene.density,
            l0: scene.l0,
            tank: scene.tank,
            gravity: scene.gravity,
        }
    }

    pub fn shedding(&self) -> &dyn SheddingModel {
        self.shedding.as_ref()
    }

    pub fn summary(&self) -> String {
        format!("spray: drops shed by the rim ({}), {} drag in still air", self.shedding.name(), self.drag.name())
    }

    /// The spray's stage, at the end of a step of `dt` (s): the rim sheds, the drops fly,
    /// and those that reached the water or left the tank go.
    pub fn stage(&self, state: &mut State, film: &dyn FilmModel, dt: f64) {
        self.shed(state, film);
        self.fly(state, dt);
        self.land(state);
    }

    /// Each rim particle, in index order, sheds the drops the model gives it.
    fn shed(&self, state: &mut State, film: &dyn FilmModel) {
        let FilmNormal::Radial(centre) = film.mechanics().normal else { return };
        let rim: Vec<usize> = (0..state.particles.len()).filter(|&i| state.particles.kind[i] == Kind::Film && film.in_hole(state, i)).collect();
        if rim.is_empty() {
            return;
        }
        let lengths = rim_lengths(&rim.iter().map(|&i| state.particles.position[i]).collect::<Vec<_>>(), self.l0);
        for (&i, &length) in rim.iter().zip(&lengths) {
            let (r, u, id) = (state.particles.position[i], state.particles.velocity[i], state.particles.id[i]);
            let n = (r - centre).normalize_or_zero();
            let piece = RimPiece { id, mass: state.bonds.mass[i], length, velocity: u - n * u.dot(n), path_radius: r.distance(centre) };
            let done = state.drops.shed_by.get(&id).copied().unwrap_or(0);
            let sizes = self.shedding.shed(&piece, done);
            if sizes.is_empty() {
                continue;
            }
            // Just outside the rim: its radius and the drop's own.
            let b = (state.bonds.mass[i] / (std::f64::consts::PI * self.rho * length)).sqrt();
            for &d in &sizes {
                let m = drop_mass(d, self.rho);
                state.bonds.mass[i] -= m;
                state.drops.push(r + n * (b + 0.5 * d), u, d, state.clock.time);
                state.counters.drops_shed += 1;
            }
            state.drops.shed_by.insert(id, done + sizes.len() as u32);
        }
    }

    /// Gravity and drag (implicit, [`drag::advance`]), then the move.
    fn fly(&self, state: &mut State, dt: f64) {
        let d = &mut state.drops;
        for ((u, r), &dia) in d.velocity.iter_mut().zip(d.position.iter_mut()).zip(&d.diameter) {
            *u = drag::advance(*u, dia, self.rho, self.gravity, dt, self.drag, self.air);
            *r += *u * dt;
        }
    }

    /// Drops within `l0 / 2 + d / 2` of a water particle join the water (momentum to the
    /// nearest, mass to the water's account); drops outside the tank leave.
    fn land(&self, state: &mut State) {
        if state.drops.is_empty() {
            return;
        }
        let p = &state.particles;
        let reach = 0.5 * self.l0 + 0.5 * state.drops.diameter.iter().copied().fold(0.0, f64::max);
        let grid = CellGrid::new(&p.position, reach);
        let water_mass = self.rho * self.l0.powi(3);
        let (lo, hi) = self.tank;
        // Where each drop goes: out of the tank, into the water (the nearest particle), or on.
        let fate: Vec<Fate> = (0..state.drops.len())
            .map(|k| {
                let (r, d) = (state.drops.position[k], state.drops.diameter[k]);
                if r.x < lo.x || r.x > hi.x || r.y < lo.y || r.y > hi.y || r.z < lo.z {
                    return Fate::Left;
                }
                let within = 0.5 * (self.l0 + d);
                let mut nearest: Option<(usize, f64)> = None;
                grid.for_each_candidate(r, within, |j| {
                    if matches!(p.kind[j], Kind::Water | Kind::Surface) {
                        let s = p.position[j].distance(r);
                        if s < within && nearest.is_none_or(|(_, b)| s < b) {
                            nearest = Some((j, s));
                        }
                    }
                });
                nearest.map_or(Fate::Flies, |(j, _)| Fate::Lands(j))
            })
            .collect();
        let mut keep = vec![true; state.drops.len()];
        for (k, f) in fate.into_iter().enumerate() {
            let m = drop_mass(state.drops.diameter[k], self.rho);
            match f {
                Fate::Flies => continue,
                Fate::Left => {
                    state.counters.drops_left += 1;
                    state.counters.drop_mass_left += m;
                }
                Fate::Lands(j) => {
                    state.particles.velocity[j] += state.drops.velocity[k] * (m / water_mass);
                    state.counters.drops_landed += 1;
                    state.counters.drop_mass_to_water += m;
                }
            }
            keep[k] = false;
        }
        state.drops.retain(&keep);
    }
}

/// Where the real film's mass is (kg; see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilmAccount {
    /// At t = 0.
    pub start: f64,
    /// In the film's particles now: the intact film and the rim.
    pub film_and_rim: f64,
    pub drops_in_flight: f64,
    pub rim_to_water: f64,
    pub drops_to_water: f64,
    pub drops_left: f64,
}

impl FilmAccount {
    /// The film's mass in `state` at water density `rho` (kg/m^3).
    pub fn of(state: &State, rho: f64) -> Self {
        let p = &state.particles;
        let c = &state.counters;
        Self {
            start: c.film_mass_start,
            film_and_rim: (0..p.len()).filter(|&i| p.kind[i] == Kind::Film).map(|i| state.bonds.mass[i]).sum(),
            drops_in_flight: state.drops.mass(rho),
            rim_to_water: c.film_mass_to_water,
            drops_to_water: c.drop_mass_to_water,
            drops_left: c.drop_mass_left,
        }
    }

    /// (everything accounted for - the start) / the start.
    pub fn error(&self) -> f64 {
        (self.film_and_rim + self.drops_in_flight + self.rim_to_water + self.drops_to_water + self.drops_left - self.start) / self.start.max(f64::MIN_POSITIVE)
    }
}

/// Lhuissier & Villermaux's mean film-drop diameter (m), `R^{3/8} h^{5/8}`, on a cap of
/// radius of curvature `r` (m) of a film `h` (m) thick.
pub fn lhuissier_villermaux_mean(r: f64, h: f64) -> f64 {
    r.powf(0.375) * h.powf(0.625)
}

/// What becomes of a drop in a step.
enum Fate {
    Flies,
    Left,
    /// It reached the water particle of this index.
    Lands(usize),
}

/// The length of rim (m) each of `rim` (positions, m) stands for: half the distance to its
/// two nearest rim neighbours within `4 l0` (the thread's particles lie about a spacing
/// apart), the one distance where it has one neighbour, `l0` where it has none.
fn rim_lengths(rim: &[DVec3], l0: f64) -> Vec<f64> {
    let reach = 4.0 * l0;
    let grid = CellGrid::new(rim, reach);
    rim.iter()
        .enumerate()
        .map(|(i, &r)| {
            let (mut a, mut b) = (f64::INFINITY, f64::INFINITY);
            grid.for_each_candidate(r, reach, |j| {
                let s = rim[j].distance(r);
                if j != i && s < reach {
                    if s < a {
                        b = a;
                        a = s;
                    } else if s < b {
                        b = s;
                    }
                }
            });
            match (a.is_finite(), b.is_finite()) {
                (true, true) => 0.5 * (a + b),
                (true, false) => a,
                _ => l0,
            }
        })
        .collect()
}
