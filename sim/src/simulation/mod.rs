//! # The simulation: the state and the models side by side
//!
//! A [`Simulation`] owns the scene's spec and operator constants, the [`State`] a step
//! changes and the [`Models`] the scene chose; the step ([`step`], the paper's Fig. 4 as
//! named stages) hands each stage the parts of the state it uses. Every optional piece of
//! physics is a model chosen by name in the scene and built once, here
//! ([`Models::build`]), with the parameters it owns: the film (`film.model`), surface
//! tension (`surface_tension.model`), the trapped air (`trapped_air.model`), the viscosity solve (`numerics.viscosity_solve`) and
//! the pressure solve (`numerics.pressure_solve`). A scene leaves out what it does not
//! need: no film table, no springs; no air table, no air solve; no surface-tension table,
//! none. Also here: the guards of the step ([`guards`]) and the settling of a scene's
//! start ([`settle`]).

pub mod guards;
#[cfg(test)]
mod pockets;
pub mod settle;
#[cfg(test)]
mod void_collapse;
pub mod step;

use glam::DVec3;

use crate::SimError;
use crate::models::air::AirScene;
use crate::models::collision::{Collision, Walls};
use crate::models::film::{self, Coupling, FilmModel, FilmNormal, FilmScene};
use crate::models::pressure::{self, HeldFilm, PressureScene, PressureSolver};
use crate::models::spray::{Spray, SprayScene};
use crate::models::surface_tension::{self, SurfaceTensionModel};
use crate::models::trapped_air::TrappedAirModel;
use crate::models::viscosity::{self, ViscositySolver};
use crate::numerics::kernel::lattice_constants_for;
use crate::numerics::limits::{self, Limits};
use crate::numerics::operators::Operators;
use crate::output::checkpoint::Saved;
use crate::output::frame::FilmMass;
use crate::params::SceneSpec;
use crate::particles::{Kind, Particles};
use crate::scenes::{BubbleShape, Geometry};
use crate::state::{State, Warning};

/// The models a scene runs, built once from its spec, each with the parameters it owns.
#[derive(Debug)]
pub struct Models {
    pub film: Option<Box<dyn FilmModel>>,
    pub surface_tension: Option<Box<dyn SurfaceTensionModel>>,
    pub viscosity: Box<dyn ViscositySolver>,
    pub pressure: Box<dyn PressureSolver>,
    /// The collision model's distances and restitution.
    pub collision: Collision,
    /// The tank's walls for the wall guard, if the scene has walls.
    pub walls: Option<Walls>,
    /// The drops the rim sheds, where the scene has spray.
    pub spray: Option<Spray>,
}

impl Models {
    /// The models `spec` names, at the operators' constants `ops`.
    pub fn build(spec: &SceneSpec, ops: &Operators) -> Self {
        let nu = &spec.numerics;
        let air_density = spec.air.as_ref().map(|a| a.density);
        let gravity = DVec3::from_array(spec.physics.gravity);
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
                ops: *ops,
                beta: nu.beta,
                air_density,
                gravity,
            };
            film::build(f, &scene)
        });
        let coupling = film.as_ref().map(|f| f.coupling());
        let membrane = matches!(coupling, Some(Coupling::Membrane { .. }));
        let rest_pressure = air_rest_pressure(&spec.geometry);
        // A floating bubble's film held at its equilibrium: the water beside it there too.
        let held_film = match (&spec.geometry, &film) {
            (Geometry::Bubble(b), Some(f)) if f.holds_foot() && b.shape == BubbleShape::Floating && spec.air.is_some() => Some(HeldFilm {
                level: b.water_depth,
                rho_g: spec.physics.density * gravity.length(),
                reach: ops.re,
                bubble_pressure: rest_pressure,
            }),
            _ => None,
        };
        let air = spec.air.as_ref().map(|a| AirScene::new(a, rest_pressure, spec.geometry.bubble(), nu.re_over_l0));
        let nu_film = spec.film.as_ref().and_then(|f| f.viscosity());
        let pressure_scene = PressureScene {
            ops: *ops,
            density: spec.physics.density,
            gravity,
            l0: nu.l0,
            beta: nu.beta,
            pressure_floor: nu.pressure_floor,
            free_surface: nu.free_surface,
            wall_pressure: nu.wall_pressure,
            tank: spec.geometry.tank(),
            ppe: nu.ppe.clone(),
            membrane,
            held_film,
            air,
            trapped_air: spec.trapped_air.as_ref().map(|t| TrappedAirModel {
                spec: t.clone(),
                density: spec.physics.density,
                l0: nu.l0,
                walls: spec.geometry.has_walls().then(|| spec.geometry.tank()),
                dt: nu.dt,
            }),
        };
        let spray = spec.spray.as_ref().map(|sp| {
            let scene = SprayScene {
                density: spec.physics.density,
                sigma: spec.surface_tension.as_ref().map_or(0.0727, |s| s.sigma),
                thickness: spec.film.as_ref().and_then(|f| f.thickness()).unwrap_or(0.0),
                l0: nu.l0,
                tank: spec.geometry.tank(),
                gravity,
            };
            Spray::new(sp, &scene)
        });
        Self {
            spray,
            film,
            surface_tension: spec.surface_tension.as_ref().map(|s| surface_tension::build(s, spec.physics.density, nu.l0, ops.re, spec.geometry.has_walls().then(|| spec.geometry.tank()))),
            viscosity: viscosity::build(nu.viscosity_solve, *ops, spec.physics.viscosity, nu_film, &nu.ppe),
            pressure: pressure::build(nu.pressure_solve, pressure_scene),
            collision: Collision {
                distance: nu.collision_distance * nu.l0,
                wall_distance: nu.wall_collision_distance * nu.l0,
                restitution: nu.restitution,
                gather: match coupling {
                    Some(Coupling::Membrane { gather }) => Some(gather),
                    _ => None,
                },
            },
            walls: spec.geometry.has_walls().then(|| {
                let (lo, hi) = spec.geometry.tank();
                Walls { lo, hi, restitution: nu.restitution }
            }),
        }
    }
}

/// A running simulation.
pub struct Simulation {
    pub spec: SceneSpec,
    pub ops: Operators,
    /// What the step changes.
    pub state: State,
    /// The models the scene chose.
    pub models: Models,
    /// Particles may not leave this box (m): the tank grown by its walls, and upwards.
    pub(crate) domain: (DVec3, DVec3),
}

/// The skin of the kept neighbour lists, in units of `l0`: 0.3 l0 lets a particle move
/// 0.15 l0 before the candidates are searched again (about 5 steps at the CFL limit of
/// 0.2 l0 / dt per step, many more in still water). The lists found do not depend on it.
const SKIN_L0: f64 = 0.3;

impl Simulation {
    /// Builds the scene's initial particles (settled, where the scene asks: [`settle`]),
    /// the operator constants and the initial bonds.
    pub fn new(spec: SceneSpec) -> Result<Self, SimError> {
        let particles = spec.geometry.build(spec.numerics.l0, spec.numerics.re());
        let mut sim = Self::with_particles(spec, particles)?;
        if let Some(why) = sim.spec.geometry.axis_column(sim.spec.numerics.l0) {
            sim.state.warnings.raise(Warning::AxisColumn, || why);
        }
        if let Some(settle) = sim.spec.settle.clone() {
            sim.settle(&settle)?;
        }
        sim.bond_initial_film();
        if let Some(f) = &sim.models.film {
            let m = f.mechanics().film_mass;
            let s = &mut sim.state;
            for (mass, k) in s.bonds.mass.iter_mut().zip(&s.particles.kind) {
                if *k == Kind::Film {
                    *mass = m;
                }
            }
            if f.real_film() {
                s.counters.film_mass_start = s.bonds.mass.iter().zip(&s.particles.kind).filter(|(_, k)| **k == Kind::Film).map(|(m, _)| m).sum();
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
        let single = nu.pressure_solve == crate::models::pressure::PressureSolve::Single && spec.air.is_some();
        let jump = spec.surface_tension.as_ref().is_some_and(|s| s.model == surface_tension::SurfaceTensionMethod::PressureJump);
        let mirrored = nu.wall_pressure == crate::models::wall_pressure::WallPressure::Mirrored;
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
        Ok(Self {
            state: State::new(particles, re, SKIN_L0 * nu.l0, nu.dt),
            ops,
            models,
            domain: (lo - margin, hi + margin + up),
            spec,
        })
    }

    /// A simulation continued from saved state (see [`crate::output::checkpoint`]); the
    /// scene is not built again.
    pub fn from_state(spec: SceneSpec, saved: Saved) -> Result<Self, SimError> {
        if saved.particles.len() != saved.bonds.of.len() || saved.particles.len() != saved.bonds.retired.len() {
            return Err(SimError::Invalid("the checkpoint's bonds do not match its particles".into()));
        }
        let mut sim = Self::with_particles(spec, saved.particles)?;
        let s = &mut sim.state;
        s.bonds = saved.bonds;
        s.clock.time = saved.time;
        s.clock.step = saved.step;
        s.events = saved.events;
        s.counters = saved.counters;
        s.drops = saved.drops;
        s.pockets = saved.pockets;
        s.solves.iterations = saved.total_iterations;
        Ok(sim)
    }

    /// The scene's film particles become film at t = 0: each bonds to its neighbours.
    fn bond_initial_film(&mut self) {
        let Some(f) = &self.spec.film else { return };
        let d = f.bond_radius() * self.ops.re;
        let s = &mut self.state;
        let nb = s.neighbours();
        let p = &s.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Film {
                let (idx, dist) = nb.of(i);
                for (&j, &r) in idx.iter().zip(dist) {
                    if r < d && p.kind[j as usize].is_water() && (j as usize > i || p.kind[j as usize] != Kind::Film) {
                        s.bonds.of[i].push((j, r));
                        s.bonds.of[j as usize].push((i as u32, r));
                    }
                }
            }
        }
    }

    /// Which parts of the model this scene runs, for the log.
    pub fn active_parts(&self) -> Vec<String> {
        let m = &self.models;
        let mut v = vec![format!("viscosity ({}) + gravity", m.viscosity.name()), "collisions".into()];
        v.push(m.pressure.summary(self.spec.air.is_some()).into());
        if let Some(st) = &m.surface_tension {
            v.push(format!("surface tension (eq. 2, {})", st.describe()));
        }
        if let Some(f) = &m.film {
            v.push(format!("film `{}`: {}", f.name(), f.summary()));
        }
        if let Some(sp) = &m.spray {
            v.push(sp.summary());
        }
        match self.spec.numerics.shifting {
            crate::models::shifting::Shifting::InverseSquare { strength, rate, surface } => {
                let size = rate.map_or(format!("strength {strength}"), |r| format!("rate {r} l0/s"));
                v.push(format!("particle shifting (inverse_square, {size}{})", surface.summary()))
            }
            crate::models::shifting::Shifting::InverseSquareSpeed { coefficient, surface } => v.push(format!("particle shifting (inverse_square_speed, coefficient {coefficient}{})", surface.summary())),
            crate::models::shifting::Shifting::None => {}
        }
        if let Some(s) = &self.spec.settle {
            v.push(format!("start settled for {} s at {} m^2/s", s.time, s.viscosity));
        }
        v
    }

    /// The real film's per-particle data for the frames (see [`crate::output::frame`]),
    /// where the film model's particles carry a real film's mass; `None` otherwise.
    pub fn film_mass(&self) -> Option<FilmMass> {
        let model = self.models.film.as_ref().filter(|f| f.real_film())?;
        let s = &self.state;
        let film = |i: usize| s.particles.kind[i] == Kind::Film;
        Some(FilmMass {
            mass: (0..s.particles.len()).map(|i| if film(i) { s.bonds.mass[i] } else { 0.0 }).collect(),
            rim: (0..s.particles.len()).map(|i| film(i) && model.in_hole(s, i)).collect(),
        })
    }

    /// Steps until the simulated time reaches `t` (s): with a fixed step, to within half a
    /// step; with adaptive time stepping, exactly (the last step is shortened to land on
    /// `t`, so that frames keep their own clock).
    pub fn advance_to(&mut self, t: f64) -> Result<(), SimError> {
        let Some(a) = self.spec.numerics.adaptive.clone() else {
            while self.state.clock.time + 0.5 * self.spec.numerics.dt < t {
                self.step()?;
            }
            return Ok(());
        };
        while t - self.state.clock.time > 1e-3 * a.dt_min {
            let limit = self.limits().min().min(self.spec.numerics.dt);
            if limit < a.dt_min {
                return Err(SimError::BlowUp {
                    step: self.state.clock.step,
                    time: self.state.clock.time,
                    id: self.state.particles.id.get(self.limits().fastest).copied().unwrap_or(0),
                    kind: "water",
                    term: "adaptive time step",
                    what: format!("a time-step limit of {limit:.3e} s, below numerics.adaptive.dt_min = {:.1e} s", a.dt_min),
                });
            }
            // Never a sliver of a step before the frame: split the rest evenly.
            let rest = t - self.state.clock.time;
            let steps = (rest / limit).ceil().max(1.0);
            self.state.clock.dt = rest / steps;
            self.step()?;
        }
        self.state.clock.time = t;
        Ok(())
    }

    /// The time-step limits (s) at the current state (see [`crate::numerics::limits`]).
    pub fn limits(&self) -> Limits {
        let num = &self.spec.numerics;
        let p = &self.state.particles;
        let courant = num.adaptive.as_ref().map_or(0.2, |a| a.courant);
        let (cfl, u_max, fastest) = limits::cfl(&p.velocity, &p.kind, num.l0, courant);
        let nu = self.spec.physics.viscosity.max(self.spec.film.as_ref().and_then(|f| f.viscosity()).unwrap_or(0.0));
        let viscous = self.models.viscosity.time_step_limit(nu);
        let sigma = self.models.surface_tension.as_ref().map_or(0.0, |s| s.sigma());
        let rho_other = self.spec.air.as_ref().map_or(0.0, |a| a.density);
        let capillary = limits::capillary(0.5 * (self.spec.physics.density + rho_other), num.l0, sigma);
        Limits { cfl, viscous, capillary, u_max, fastest }
    }

    /// The guards' warnings since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        self.state.warnings.take()
    }
}

/// The gauge pressure (Pa) at which a scene's air has its rest number density: a bubble's
/// ([`crate::scenes::Bubble::air_rest_pressure`]), zero elsewhere.
fn air_rest_pressure(geometry: &Geometry) -> f64 {
    match geometry {
        Geometry::Bubble(b) => b.air_rest_pressure(),
        _ => 0.0,
    }
}
