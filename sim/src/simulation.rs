//! A running simulation: its state, the models the scene chose, and the clock. The step
//! itself is in [`crate::step`].
//!
//! Every optional piece of physics is a model chosen by name in the scene and built once,
//! here ([`Models::build`]): the film (`film.model`), surface tension
//! (`surface_tension.model`), the viscosity solve (`numerics.viscosity_solve`) and the
//! pressure solve (`numerics.pressure_solve`). A scene leaves out what it does not need: no
//! film table, no springs; no air table, no air solve; no surface-tension table, none.

use std::sync::{Arc, Mutex};

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::events::Events;
use crate::film::{self, Bonds, FilmModel, FilmNormal, FilmScene, FilmSpec};
use crate::grid::{Neighbours, SkinLists};
use crate::kernel::{lattice_constants_for, weight};
use crate::limits::{self, Limits};
use crate::operators::Operators;
use crate::params::{Air, Numerics, Physics, SurfaceTension};
use crate::particles::{Kind, Particles};
use crate::ppe::SolveStats;
use crate::pressure::{self, PressureSolver};
use crate::scene::Geometry;
use crate::stage::Timings;
use crate::surface_tension::{self, SurfaceTensionModel};
use crate::viscosity::{self, ViscositySolver};
use crate::SimError;

/// Everything that defines a simulation: the scene's geometry and its parameters. The
/// optional parts switch their physics on; a scene leaves out what it does not need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    pub geometry: Geometry,
    #[serde(default)]
    pub physics: Physics,
    pub numerics: Numerics,
    /// Surface tension on free-surface water (eq. 2, fourth term).
    #[serde(default)]
    pub surface_tension: Option<SurfaceTension>,
    /// Compressible air and its pressure solve (eq. 10, stage 2 of the pressure step).
    #[serde(default)]
    pub air: Option<Air>,
    /// The film model and its parameters (eq. 4-6).
    #[serde(default)]
    pub film: Option<FilmSpec>,
    /// The start settled by dynamic relaxation before t = 0 ([`crate::settle`]); left out,
    /// the run starts from the builder's lattice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<crate::settle::Settle>,
}

/// Counters of the film and the air over the run.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct Counters {
    /// Times a particle crossed a wall's plane and was put back (see `contain`).
    #[serde(default)]
    pub wall_penetrations: u64,
    pub bonds_broken: u64,
    pub became_film: u64,
    pub film_to_water: u64,
    pub air_deleted: u64,
    /// Thin-film particles gathered into a rim that returned to water on top of another
    /// particle and were absorbed by it (see [`film::thin::absorb_gathered`]).
    #[serde(default)]
    pub film_absorbed: u64,
    /// Thin-film particles that left the film with no water within `re`: unresolved spray,
    /// removed with their momentum.
    #[serde(default)]
    pub film_spray: u64,
    /// Holes opened by the rim film's nucleation (`film.rupture`).
    #[serde(default)]
    pub holes_nucleated: u64,
}

/// The models a scene runs, built once from its spec.
#[derive(Debug, Clone)]
pub struct Models {
    pub film: Option<Arc<dyn FilmModel>>,
    pub surface_tension: Option<Arc<dyn SurfaceTensionModel>>,
    pub viscosity: Arc<dyn ViscositySolver>,
    pub pressure: Arc<dyn PressureSolver>,
}

impl Models {
    /// The models `spec` names, at the operators' constants `ops`.
    pub fn build(spec: &SceneSpec, ops: &Operators) -> Self {
        let nu = &spec.numerics;
        let film = spec.film.as_ref().map(|f| {
            let normal = match (&spec.geometry, spec.geometry.bubble()) {
                (_, Some((c, _))) => FilmNormal::Radial(c),
                (Geometry::FlatFilm(_), None) => FilmNormal::Plane(DVec3::Z),
                _ => FilmNormal::None,
            };
            let scene = FilmScene {
                density: spec.physics.density,
                l0: nu.l0,
                sigma: spec.surface_tension.as_ref().map_or(0.0727, |s| s.sigma),
                radius: spec.geometry.film_radius().unwrap_or(0.0),
                n0: ops.n0,
                layers: spec.geometry.film_layers(nu.l0).unwrap_or(1),
                bond_distance: f.bond_radius() * ops.re,
                normal,
            };
            film::build(f, &scene)
        });
        Self {
            film,
            surface_tension: spec.surface_tension.as_ref().map(|s| surface_tension::build(s, spec.physics.density, nu.l0, ops.re)),
            viscosity: viscosity::build(nu.viscosity_solve),
            pressure: pressure::build(nu.pressure_solve, spec.air.is_some()),
        }
    }
}

/// A warning of the guards, raised once per run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Warning {
    Cfl,
    Viscous,
    Capillary,
    WaterPpe,
    AirPpe,
}

/// A running simulation.
pub struct Simulation {
    pub particles: Particles,
    pub spec: SceneSpec,
    pub ops: Operators,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// The last water and air pressure solves.
    pub last_solve: SolveStats,
    pub last_air_solve: SolveStats,
    /// PPE iterations summed over all steps (water and air).
    pub total_iterations: u64,
    pub timings: Timings,
    pub bonds: Bonds,
    pub counters: Counters,
    pub events: Events,
    /// The film model, if the scene has a film.
    pub film: Option<Arc<dyn FilmModel>>,
    pub surface_tension: Option<Arc<dyn SurfaceTensionModel>>,
    pub viscosity: Arc<dyn ViscositySolver>,
    pub pressure: Arc<dyn PressureSolver>,
    /// The time step (s) of the step being taken: `numerics.dt`, or with adaptive time
    /// stepping the one chosen for it.
    pub dt: f64,
    /// Warnings raised by the guards (a limit crossed, a stalled PPE), each the first time;
    /// the caller takes them with [`Simulation::take_warnings`].
    pub warnings: Vec<String>,
    pub(crate) warned: Vec<Warning>,
    /// Particles may not leave this box (m): the tank grown by its walls, and upwards.
    pub(crate) domain: (DVec3, DVec3),
    /// The step's neighbour lists, kept with a skin between builds ([`SkinLists`]).
    pub(crate) skin: Mutex<SkinLists>,
}

/// The skin of the kept neighbour lists, in units of `l0`: 0.3 l0 lets a particle move
/// 0.15 l0 before the candidates are searched again (about 5 steps at the CFL limit of
/// 0.2 l0 / dt per step, many more in still water). The lists found do not depend on it.
const SKIN_L0: f64 = 0.3;

impl Simulation {
    /// Builds the scene's initial particles (settled, where the scene asks: [`crate::settle`]),
    /// the operator constants and the initial bonds.
    pub fn new(spec: SceneSpec) -> Result<Self, SimError> {
        let particles = spec.geometry.build(spec.numerics.l0, spec.numerics.re());
        let mut sim = Self::with_particles(spec, particles)?;
        if let Some(settle) = sim.spec.settle.clone() {
            sim.settle(&settle)?;
        }
        sim.bond_initial_film();
        if let Some(f) = &sim.film {
            let m = f.mechanics().film_mass;
            for (mass, k) in sim.bonds.mass.iter_mut().zip(&sim.particles.kind) {
                if *k == Kind::Film {
                    *mass = m;
                }
            }
        }
        Ok(sim)
    }

    /// The solver's constants and models for `spec` around the given particles, with no
    /// bonds yet.
    fn with_particles(spec: SceneSpec, particles: Particles) -> Result<Self, SimError> {
        let nu = &spec.numerics;
        let re = nu.re();
        if particles.is_empty() {
            return Err(SimError::Invalid("the scene has no particles".into()));
        }
        if spec.film.is_some() && spec.geometry.film_radius().is_none() {
            return Err(SimError::Invalid("a film needs a bubble radius R (eq. 4): use a bubble or flat_film geometry".into()));
        }
        let single = nu.pressure_solve == crate::pressure::PressureSolve::Single && spec.air.is_some();
        let jump = spec.surface_tension.as_ref().is_some_and(|s| s.model == surface_tension::SurfaceTensionMethod::PressureJump);
        let mirrored = nu.wall_pressure == crate::wall_pressure::WallPressure::Mirrored;
        if single && (jump || mirrored) {
            return Err(SimError::Invalid(
                "numerics.pressure_solve = \"single\" has no free-surface Dirichlet pressure and no mirrored walls: use surface_tension.model = \"particle_count\" and numerics.wall_pressure = \"solved\" with it, or the two_stage solve".into(),
            ));
        }
        let (n0, lambda) = lattice_constants_for(nu.kernel, nu.l0, re, 3);
        let ops = Operators { dim: 3, re, n0, lambda, kernel: nu.kernel };
        let models = Models::build(&spec, &ops);
        let (lo, hi) = spec.geometry.tank();
        let margin = DVec3::splat(re + 2.0 * nu.l0);
        let up = DVec3::new(0.0, 0.0, 4.0 * (hi.z - lo.z));
        let n = particles.len();
        let film0 = particles.kind.iter().filter(|k| **k == Kind::Film).count();
        Ok(Self {
            particles,
            ops,
            time: 0.0,
            step: 0,
            last_solve: SolveStats::default(),
            last_air_solve: SolveStats::default(),
            total_iterations: 0,
            timings: Timings::default(),
            bonds: Bonds::new(n),
            counters: Counters::default(),
            events: Events::new(film0),
            film: models.film,
            surface_tension: models.surface_tension,
            viscosity: models.viscosity,
            pressure: models.pressure,
            dt: spec.numerics.dt,
            warnings: Vec::new(),
            warned: Vec::new(),
            domain: (lo - margin, hi + margin + up),
            skin: Mutex::new(SkinLists::new(re, SKIN_L0 * nu.l0)),
            spec,
        })
    }

    /// A simulation continued from saved state (see [`crate::checkpoint`]); the scene is not
    /// built again.
    pub fn from_state(spec: SceneSpec, state: crate::checkpoint::State) -> Result<Self, SimError> {
        if state.particles.len() != state.bonds.of.len() || state.particles.len() != state.bonds.retired.len() {
            return Err(SimError::Invalid("the checkpoint's bonds do not match its particles".into()));
        }
        let mut sim = Self::with_particles(spec, state.particles)?;
        sim.bonds = state.bonds;
        sim.time = state.time;
        sim.step = state.step;
        sim.events = state.events;
        sim.counters = state.counters;
        sim.total_iterations = state.total_iterations;
        Ok(sim)
    }

    /// The scene's film particles become film at t = 0: each bonds to its neighbours.
    fn bond_initial_film(&mut self) {
        let Some(f) = &self.spec.film else { return };
        let nb = self.neighbours();
        let d = f.bond_radius() * self.ops.re;
        let p = &self.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Film {
                let (idx, dist) = nb.of(i);
                for (&j, &r) in idx.iter().zip(dist) {
                    if r < d && p.kind[j as usize].is_water() && (j as usize > i || p.kind[j as usize] != Kind::Film) {
                        self.bonds.of[i].push((j, r));
                        self.bonds.of[j as usize].push((i as u32, r));
                    }
                }
            }
        }
    }

    /// Which parts of the model this scene runs, for the log.
    pub fn active_parts(&self) -> Vec<String> {
        let mut v = vec![format!("viscosity ({}) + gravity", self.viscosity.name()), "collisions".into()];
        v.push(self.pressure.summary(self.spec.air.is_some()).into());
        if let Some(st) = &self.surface_tension {
            v.push(format!("surface tension (eq. 2, {})", st.name()));
        }
        if let Some(f) = &self.film {
            v.push(format!("film `{}`: {}", f.name(), f.summary()));
        }
        if let crate::shifting::Shifting::InverseSquare { strength } = self.spec.numerics.shifting {
            v.push(format!("particle shifting (inverse_square, strength {strength})"));
        }
        if let Some(s) = &self.spec.settle {
            v.push(format!("start settled for {} s at {} m^2/s", s.time, s.viscosity));
        }
        v
    }

    /// The real film's per-particle data for the frames (see [`crate::frame`]), where the
    /// film model's particles carry a real film's mass; `None` otherwise.
    pub fn film_mass(&self) -> Option<crate::frame::FilmMass> {
        let model = self.film.as_ref().filter(|f| f.real_film())?;
        let film = |i: usize| self.particles.kind[i] == Kind::Film;
        Some(crate::frame::FilmMass {
            mass: (0..self.particles.len()).map(|i| if film(i) { self.bonds.mass[i] } else { 0.0 }).collect(),
            rim: (0..self.particles.len()).map(|i| film(i) && model.in_hole(self, i)).collect(),
        })
    }

    /// Steps until the simulated time reaches `t` (s): with a fixed step, to within half a
    /// step; with adaptive time stepping, exactly (the last step is shortened to land on
    /// `t`, so that frames keep their own clock).
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        let Some(a) = self.spec.numerics.adaptive.clone() else {
            while self.time + 0.5 * self.spec.numerics.dt < t {
                self.step()?;
            }
            return Ok(());
        };
        while t - self.time > 1e-3 * a.dt_min {
            let limit = self.limits().min().min(self.spec.numerics.dt);
            if limit < a.dt_min {
                return Err(SimError::BlowUp {
                    step: self.step,
                    time: self.time,
                    id: self.particles.id.get(self.limits().fastest).copied().unwrap_or(0),
                    kind: "water",
                    term: "adaptive time step",
                    what: format!("a time-step limit of {limit:.3e} s, below numerics.adaptive.dt_min = {:.1e} s", a.dt_min),
                });
            }
            // Never a sliver of a step before the frame: split the rest evenly.
            let rest = t - self.time;
            let steps = (rest / limit).ceil().max(1.0);
            self.dt = rest / steps;
            self.step()?;
        }
        self.time = t;
        Ok(())
    }

    /// The time-step limits (s) at the current state (see [`crate::limits`]).
    pub fn limits(&self) -> Limits {
        let num = &self.spec.numerics;
        let courant = num.adaptive.as_ref().map_or(0.2, |a| a.courant);
        let (cfl, u_max, fastest) = limits::cfl(&self.particles.velocity, &self.particles.kind, num.l0, courant);
        let nu = self.spec.physics.viscosity.max(self.spec.film.as_ref().and_then(|f| f.viscosity()).unwrap_or(0.0));
        let viscous = self.viscosity.time_step_limit(self, nu);
        let sigma = self.surface_tension.as_ref().map_or(0.0, |s| s.sigma());
        let rho_other = self.spec.air.as_ref().map_or(0.0, |a| a.density);
        let capillary = limits::capillary(0.5 * (self.spec.physics.density + rho_other), num.l0, sigma);
        Limits { cfl, viscous, capillary, u_max, fastest }
    }

    /// Neighbour lists of every particle but the dummy wall layers, which need none: the
    /// one way the step builds them. Each list is in index order; the candidates are kept
    /// between calls with a skin of 0.3 l0 ([`SkinLists`]).
    pub fn neighbours(&self) -> Neighbours {
        let wanted: Vec<bool> = self.particles.kind.par_iter().map(|k| *k != Kind::Dummy).collect();
        let mut skin = self.skin.lock().unwrap_or_else(|e| e.into_inner());
        skin.neighbours(&self.particles.position, &wanted)
    }

    /// Candidate searches of the kept neighbour lists so far (for the benchmarks).
    pub fn neighbour_searches(&self) -> u64 {
        self.skin.lock().map_or(0, |s| s.rebuilds)
    }

    /// `n / n0` averaged over the air particles (the air's density over `rho0`).
    pub(crate) fn mean_air_density_ratio(&self, nb: &Neighbours) -> f64 {
        let p = &self.particles;
        let (s, n) = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Air)
            .map(|i| nb.of(i).1.iter().map(|&d| weight(d, self.ops.re)).sum::<f64>())
            .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
        if n == 0 { 1.0 } else { s / n as f64 / self.ops.n0 }
    }
}
