//! The time step: semi-implicit MPS (Koshizuka & Oka 1996) for water, with the paper's
//! additions where the scene has them: surface tension, film springs and the internal
//! pressure on the film, and the two-stage pressure solve with compressible air (Fig. 4).

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::air::{self, AirSolve};
use crate::events::Events;
use crate::film::{self, Bonds, FilmModel, FilmRules};
use crate::grid::Neighbours;
use crate::kernel::{lattice_constants_for, weight};
use crate::operators::Operators;
use crate::limits::{self, Limits};
use crate::params::{Air, Film, Numerics, Physics, PpeSource, PressureSolve, SurfaceTension, ViscositySolve};
use crate::particles::{Kind, Particles};
use crate::ppe::{self, Csr, SolveStats};
use crate::scene::Geometry;
use crate::surface_tension::{self, Curvature};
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
    /// Film springs, internal pressure and the film rules (eq. 4-6).
    #[serde(default)]
    pub film: Option<Film>,
}

/// Wall-clock seconds spent in each stage of the step, summed over steps.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    pub neighbours: f64,
    pub explicit: f64,
    pub film: f64,
    pub collision: f64,
    pub ppe_assembly: f64,
    pub ppe_solve: f64,
    pub correction: f64,
    pub air: f64,
}

impl Timings {
    pub fn total(&self) -> f64 {
        self.neighbours + self.explicit + self.film + self.collision + self.ppe_assembly + self.ppe_solve + self.correction + self.air
    }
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
    /// particle and were absorbed by it (see [`Simulation::absorb_gathered`]).
    #[serde(default)]
    pub film_absorbed: u64,
    /// Thin-film particles that left the film with no water within `re`: unresolved spray,
    /// removed with their momentum.
    #[serde(default)]
    pub film_spray: u64,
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
    curvature: Option<Curvature>,
    /// The film's bonds and inertia, for a scene with a film.
    pub film_model: Option<FilmModel>,
    /// The time step (s) of the step being taken: `numerics.dt`, or with adaptive time
    /// stepping the one chosen for it.
    pub dt: f64,
    /// Warnings raised by the guards (a limit crossed, a stalled PPE), each the first time;
    /// the caller takes them with [`Simulation::take_warnings`].
    pub warnings: Vec<String>,
    warned: [bool; 5],
    /// Particles may not leave this box (m): the tank grown by its walls, and upwards.
    domain: (DVec3, DVec3),
}

/// Adds the seconds since `t0` to `slot` and returns a new start.
fn lap(slot: &mut f64, t0: Instant) -> Instant {
    let now = Instant::now();
    *slot += (now - t0).as_secs_f64();
    now
}

/// Neighbours a water particle interacts with: everything but air.
fn water_sees(_: Kind, j: Kind) -> bool {
    j != Kind::Air
}

impl Simulation {
    /// Builds the scene's initial particles, the operator constants and the initial bonds.
    pub fn new(spec: SceneSpec) -> Result<Self, SimError> {
        let particles = spec.geometry.build(spec.numerics.l0, spec.numerics.re());
        let mut sim = Self::with_particles(spec, particles)?;
        sim.bond_initial_film();
        Ok(sim)
    }

    /// The solver's constants for `spec` around the given particles, with no bonds yet.
    fn with_particles(spec: SceneSpec, particles: Particles) -> Result<Self, SimError> {
        let nu = &spec.numerics;
        let re = nu.re();
        if particles.is_empty() {
            return Err(SimError::Invalid("the scene has no particles".into()));
        }
        if spec.film.is_some() && spec.geometry.film_radius().is_none() {
            return Err(SimError::Invalid("a film needs a bubble radius R (eq. 4): use a bubble or flat_film geometry".into()));
        }
        let (n0, lambda) = lattice_constants_for(nu.kernel, nu.l0, re, 3);
        let film_model = spec.film.as_ref().map(|f| {
            let sigma = spec.surface_tension.as_ref().map_or(0.0727, |s| s.sigma);
            let radius = spec.geometry.film_radius().unwrap_or(0.0);
            let layers = spec.geometry.film_layers(nu.l0).unwrap_or(1);
            let normal = match (&spec.geometry, spec.geometry.bubble()) {
                (_, Some((c, _))) => film::FilmNormal::Radial(c),
                (Geometry::FlatFilm(_), None) => film::FilmNormal::Plane(DVec3::Z),
                _ => film::FilmNormal::None,
            };
            FilmModel::new(f, spec.physics.density, nu.l0, sigma, radius, n0, layers, f.bond_radius * re, normal)
        });
        let (lo, hi) = spec.geometry.tank();
        let margin = DVec3::splat(re + 2.0 * nu.l0);
        let up = DVec3::new(0.0, 0.0, 4.0 * (hi.z - lo.z));
        let curvature = spec.surface_tension.as_ref().map(|s| Curvature::new(s.curvature_radius, nu.l0));
        let n = particles.len();
        let film0 = particles.kind.iter().filter(|k| **k == Kind::Film).count();
        Ok(Self {
            particles,
            ops: Operators { dim: 3, re, n0, lambda, kernel: nu.kernel },
            time: 0.0,
            step: 0,
            last_solve: SolveStats::default(),
            last_air_solve: SolveStats::default(),
            total_iterations: 0,
            timings: Timings::default(),
            bonds: Bonds::new(n),
            counters: Counters::default(),
            events: Events::new(film0),
            curvature,
            film_model,
            dt: spec.numerics.dt,
            warnings: Vec::new(),
            warned: [false; 5],
            domain: (lo - margin, hi + margin + up),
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
        let d = f.bond_radius * self.ops.re;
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
    pub fn active_parts(&self) -> Vec<&'static str> {
        let s = &self.spec;
        let mut v = vec!["viscosity + gravity (explicit)", "collisions", "water PPE"];
        if s.surface_tension.is_some() {
            v.push("surface tension (eq. 2)");
        }
        if let Some(f) = &s.film {
            match f.thickness {
                None => v.push("film springs (eq. 4-5), internal pressure (eq. 6), film rules"),
                Some(_) => v.push("thin film (tension 2 sigma, film inertia; sim::film), internal pressure (eq. 6) + quasi-static air pressure, film rules"),
            }
        }
        if s.air.is_some() {
            v.push("compressible air PPE (eq. 10), two-stage pressure solve");
        }
        v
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
        let viscous = match num.viscosity_solve {
            ViscositySolve::Explicit => {
                let nu = self.spec.physics.viscosity.max(self.spec.film.as_ref().and_then(|f| f.viscosity).unwrap_or(0.0));
                limits::viscous(self.ops.lambda, self.ops.dim, nu)
            }
            ViscositySolve::Implicit => f64::INFINITY,
        };
        let sigma = self.spec.surface_tension.as_ref().map_or(0.0, |s| s.sigma);
        let rho_other = self.spec.air.as_ref().map_or(0.0, |a| a.density);
        let capillary = limits::capillary(0.5 * (self.spec.physics.density + rho_other), num.l0, sigma);
        Limits { cfl, viscous, capillary, u_max, fastest }
    }

    /// The guards' warnings since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Warns, the first time each is crossed, of the limits the coming step breaks.
    fn guard_limits(&mut self) {
        let l = self.limits();
        for (name, limit, why) in l.broken(self.dt) {
            let slot = match name {
                "CFL" => 0,
                "explicit viscosity" => 1,
                _ => 2,
            };
            if !self.warned[slot] {
                self.warned[slot] = true;
                self.warnings.push(format!(
                    "step {} (t = {:.6} s): dt = {:.3e} s is above the {name} limit {limit:.3e} s ({why}); the run goes on, but may lose accuracy or blow up (numerics.adaptive keeps dt within the limits)",
                    self.step, self.time, self.dt
                ));
            }
        }
    }

    /// Warns, the first time, of a pressure solve that stopped short of its tolerance.
    fn guard_solve(&mut self, which: &str, slot: usize, st: SolveStats) {
        if !st.converged && st.residual > self.spec.numerics.ppe.tolerance && !self.warned[slot] {
            self.warned[slot] = true;
            let tol = self.spec.numerics.ppe.tolerance;
            self.warnings.push(format!(
                "step {} (t = {:.6} s): the {which} PPE stalled at residual {:.2e} after {} iterations (numerics.ppe.tolerance = {tol:.0e}, max_iterations = {}); later stalls are not reported",
                self.step, self.time, st.residual, st.iterations, self.spec.numerics.ppe.max_iterations
            ));
        }
    }

    /// One time step (the paper's Fig. 4).
    pub fn step(&mut self) -> Result<(), SimError> {
        if self.spec.numerics.adaptive.is_none() {
            self.dt = self.spec.numerics.dt;
        }
        self.guard_limits();
        let dt = self.dt;
        let l0 = self.spec.numerics.l0;
        let rho = self.spec.physics.density;
        let g = DVec3::from_array(self.spec.physics.gravity);
        let ops = self.ops;
        let beta_n0 = self.spec.numerics.beta * ops.n0;
        let mut t0 = Instant::now();

        // 1. Neighbours at r^n.
        let mut nb = self.neighbours();
        t0 = lap(&mut self.timings.neighbours, t0);

        // 2. Film classification and conversion, then the bonds past their limit break.
        let mut a_film = vec![DVec3::ZERO; self.particles.len()];
        if let (Some(f), Some(model)) = (self.spec.film.clone(), self.film_model) {
            // Without air nothing tells film from water (both rules ask for air): the film
            // stays film.
            if self.spec.air.is_some() {
                let n_water = ops.number_density(&nb, &self.particles.kind, water_sees);
                // The free surface at r^n (eq. 3), so that rule 2's mean surface height
                // counts it from the first step on (the scene is built as interior water).
                classify_free_surface(&mut self.particles.kind, &n_water, beta_n0);
                let rules = FilmRules { air_distance: f.air_distance * l0, bond_distance: f.bond_radius * ops.re, beta_n0, bondless_to_water: model.thin, recruit: !model.thin, air_rule: !model.thin, contact: l0 };
                let was_film: Vec<bool> = self.particles.kind.iter().map(|k| *k == Kind::Film).collect();
                let (became, mut reverted) = film::classify(&mut self.particles, &mut self.bonds, &nb, &n_water, &rules);
                if model.thin {
                    reverted += self.bonds.detach_fragments(&mut self.particles.kind);
                }
                self.counters.became_film += became as u64;
                self.counters.film_to_water += reverted as u64;
                if model.thin && reverted > 0 {
                    // A thin-film particle that returns to water keeps its momentum: its
                    // velocity scales by the film's mass over the water's.
                    let ratio = model.film_mass / model.water_mass;
                    let p = &mut self.particles;
                    p.velocity.par_iter_mut().zip(&p.kind).zip(&was_film).for_each(|((u, k), &was)| {
                        if was && *k != Kind::Film {
                            *u *= ratio;
                        }
                    });
                    if self.absorb_gathered(&nb, &was_film) > 0 {
                        nb = self.neighbours();
                    }
                }
            }
            let broken = self.bonds.break_stretched(&self.particles.position, f.break_strain);
            self.counters.bonds_broken += broken as u64;
            if broken > 0 {
                self.events.bond_broken(self.time);
            }
            // Springs (eq. 4), and the pressure on the film: eq. (6)'s internal pressure,
            // plus in the thin-film model the air's mean pressure, which the water's
            // pressure gradient no longer brings to the film.
            a_film = film::spring_accelerations(&self.particles.position, &self.particles.kind, &self.bonds, &model);
            if let Some(a) = &self.spec.air {
                let n_mean = self.mean_air_density_ratio(&nb);
                let normals = film::air_normals(&self.particles, &nb);
                let mut load = film::internal_pressure(&self.particles, a.density * n_mean);
                if model.thin {
                    load += film::quasi_static_air_pressure(&a_film, &normals, model.areal_density);
                }
                let push = film::pressure_load_accelerations(&normals, load, model.areal_density);
                a_film.par_iter_mut().zip(&push).for_each(|(a, b)| *a += *b);
            }
        }
        t0 = lap(&mut self.timings.film, t0);

        // 3. Explicit terms of eq. (2): viscosity nu lap u, gravity alpha and surface tension
        //    on free-surface water; provisional velocity u* and position r* = r + dt u*.
        let p = &self.particles;
        let nu_w = self.spec.physics.viscosity;
        let nu_film = self.spec.film.as_ref().and_then(|f| f.viscosity).unwrap_or(nu_w);
        let mut acc = ops.laplacian(&nb, &p.kind, &p.velocity, Kind::is_water, water_sees);
        let implicit = self.spec.numerics.viscosity_solve == ViscositySolve::Implicit;
        acc.par_iter_mut().zip(&p.kind).for_each(|(a, k)| *a *= if implicit { 0.0 } else if *k == Kind::Film { nu_film } else { nu_w });
        if let Some(air) = &self.spec.air {
            // The air's viscosity sees the water as moving walls.
            let lap_air = ops.laplacian(&nb, &p.kind, &p.velocity, |k| k == Kind::Air, |_, _| true);
            acc.par_iter_mut().zip(&lap_air).zip(&p.kind).for_each(|((a, l), k)| {
                if *k == Kind::Air {
                    *a = *l * air.viscosity;
                }
            });
        }
        if let (Some(st), Some(curv)) = (&self.spec.surface_tension, &self.curvature) {
            let a_st = surface_tension::accelerations(p, &nb, curv, ops.re, st.sigma, rho, l0);
            acc.par_iter_mut().zip(&a_st).for_each(|(a, b)| *a += *b);
        }
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&p.kind).zip(&acc).zip(&a_film).for_each(|(((u, k), a), af)| {
            if k.is_water() || *k == Kind::Air {
                *u += (*a + *af + g) * dt;
            }
        });
        if implicit {
            self.implicit_viscosity(&nb, nu_w);
        }
        move_fluid(&mut self.particles, dt);
        self.check("viscosity, gravity, surface tension and film forces (explicit part of eq. 2)")?;
        t0 = lap(&mut self.timings.explicit, t0);

        // 4. Neighbours at r*, and the collision model for pairs closer than a fraction of l0.
        let nb = self.neighbours();
        t0 = lap(&mut self.timings.neighbours, t0);
        self.collide(&nb);
        self.contain();
        self.check("collision model")?;
        t0 = lap(&mut self.timings.collision, t0);

        if self.spec.air.is_some() && self.spec.numerics.pressure_solve == PressureSolve::Single {
            self.single_stage_pressure(&nb);
            t0 = lap(&mut self.timings.ppe_solve, t0);
            if let Some(a) = &self.spec.air {
                let fragment_fraction = a.fragment_fraction;
                self.delete_escaped_air(&nb, fragment_fraction);
            }
        } else {
            // 5. Stage 1 of the pressure step: the water. Number density n* without air (eq. 8),
            //    free surface n* < beta n0 (eq. 3); interface water and film take their air
            //    neighbours' pressure as Dirichlet value.
            let n_star = ops.number_density(&nb, &self.particles.kind, water_sees);
            let p = &mut self.particles;
            classify_free_surface(&mut p.kind, &n_star, beta_n0);
            let unknown: Vec<bool> = p
                .kind
                .par_iter()
                .zip(&n_star)
                .map(|(k, &n)| matches!(k, Kind::Water) || (*k == Kind::Wall && n >= beta_n0))
                .collect();
            let dirichlet = self.dirichlet_pressures(&nb, &unknown);
            let (matrix, rhs, row_of) = self.assemble_ppe(&nb, &n_star, &unknown, &dirichlet);
            t0 = lap(&mut self.timings.ppe_assembly, t0);
            let p = &mut self.particles;
            let mut x: Vec<f64> = row_of.iter().map(|&i| p.pressure[i as usize]).collect();
            let ppe_cfg = &self.spec.numerics.ppe;
            self.last_solve = ppe::pcg(&matrix, &rhs, &mut x, ppe_cfg.tolerance, ppe_cfg.max_iterations);
            self.total_iterations += self.last_solve.iterations as u64;
            self.guard_solve("water", 3, self.last_solve);
            let p = &mut self.particles;
            p.pressure.par_iter_mut().zip(&p.kind).zip(&dirichlet).for_each(|((v, k), d)| {
                if *k != Kind::Air {
                    *v = *d;
                }
            });
            for (&i, &v) in row_of.iter().zip(&x) {
                // Negative pressures are clamped: MPS water cannot carry tension.
                p.pressure[i as usize] = v.max(0.0);
            }
            t0 = lap(&mut self.timings.ppe_solve, t0);

            // Pressure gradient (eq. 2, first term): u' = -dt/rho grad P; u = u* + u', r = r* + dt u'.
            // A thin film is a membrane: the water's pressure gradient, scaled for water's mass,
            // does not act on it (its load is the air's pressure, above).
            let thin = self.film_model.is_some_and(|m| m.thin);
            let moved = |k: Kind| k.is_water() && !(thin && k == Kind::Film);
            let grad = ops.pressure_gradient(&nb, &p.kind, &p.position, &p.pressure, moved);
            p.velocity.par_iter_mut().zip(&mut p.position).zip(&p.kind).zip(&grad).for_each(|(((u, r), k), gp)| {
                if moved(*k) {
                    let du = *gp * (-dt / rho);
                    *u += du;
                    *r += du * dt;
                }
            });
            t0 = lap(&mut self.timings.correction, t0);

            // 6. Stage 2: the air, with the water frozen as walls (eq. 10); escaped air leaves.
            if let Some(a) = &self.spec.air {
                let num = &self.spec.numerics;
                let s = AirSolve {
                    density: a.density,
                    speed_of_sound: a.speed_of_sound,
                    dt,
                    beta: a.free_surface_beta,
                    tolerance: num.ppe.tolerance,
                    max_iterations: num.ppe.max_iterations,
                };
                self.last_air_solve = air::solve(&mut self.particles, &nb, &ops, &s);
                self.total_iterations += self.last_air_solve.iterations as u64;
                let fragment_fraction = a.fragment_fraction;
                self.guard_solve("air", 4, self.last_air_solve);
                self.delete_escaped_air(&nb, fragment_fraction);
            }
        }
        self.contain();
        self.time += dt;
        self.step += 1;
        self.check("pressure gradient (eq. 2, first term)")?;
        if let Some(bubble) = self.spec.geometry.bubble() {
            self.events.observe(&self.particles, bubble, l0, self.time);
        }
        lap(&mut self.timings.air, t0);
        Ok(())
    }

    /// The thin film's particles stand for a film `h_film` thick: 1/200 of a particle's
    /// volume at 10 um, and none of the scene's water (the film sat above the still water).
    /// A particle that leaves the film by the paper's rules (or as spray, bonds all broken)
    /// is therefore not turned into a water particle of volume `l0^3`, which would rain a
    /// phantom dome of water onto the surface, nor left in a rim knot a fraction of `l0`
    /// from others, which would blow the water's PPE apart. It is removed: its momentum at
    /// the film's mass passes to the nearest water particle within `re` (`film_absorbed`),
    /// or, with no water that near, leaves with it as unresolved spray (`film_spray`). The
    /// water particles are all kept. Returns how many were removed.
    fn absorb_gathered(&mut self, nb: &Neighbours, was_film: &[bool]) -> usize {
        let p = &self.particles;
        let mut remove = vec![false; p.len()];
        let mut gifts = Vec::new();
        let mut spray = 0u64;
        for i in 0..p.len() {
            if !(was_film[i] && p.kind[i] != Kind::Film) {
                continue;
            }
            remove[i] = true;
            let (idx, dist) = nb.of(i);
            let nearest = idx.iter().zip(dist).filter(|(&j, _)| matches!(p.kind[j as usize], Kind::Water | Kind::Surface) && !was_film[j as usize]).min_by(|a, b| a.1.total_cmp(b.1));
            match nearest {
                Some((&j, _)) => gifts.push((j as usize, p.velocity[i])),
                None => spray += 1,
            }
        }
        if !remove.iter().any(|&r| r) {
            return 0;
        }
        let absorbed = gifts.len() as u64;
        for (j, u) in gifts {
            // u is already the film velocity times m_film / m_water.
            self.particles.velocity[j] += u;
        }
        let n = remove.iter().filter(|&&r| r).count();
        self.remove_particles(&remove);
        self.counters.film_absorbed += absorbed;
        self.counters.film_spray += spray;
        n
    }

    /// Removes the particles marked in `remove`, keeping the others in order, and renumbers
    /// the bonds (those to a removed particle go with it).
    fn remove_particles(&mut self, remove: &[bool]) {
        let mut new_index = vec![u32::MAX; remove.len()];
        let mut w = 0u32;
        for (i, &r) in remove.iter().enumerate() {
            if !r {
                new_index[i] = w;
                w += 1;
            }
        }
        let p = &mut self.particles;
        let keep = |i: &usize| !remove[*i];
        macro_rules! compact {
            ($v:expr) => {
                *$v = std::mem::take($v).into_iter().enumerate().filter(|(i, _)| keep(i)).map(|(_, x)| x).collect();
            };
        }
        compact!(&mut p.position);
        compact!(&mut p.velocity);
        compact!(&mut p.pressure);
        compact!(&mut p.kind);
        compact!(&mut p.id);
        compact!(&mut self.bonds.retired);
        let of = std::mem::take(&mut self.bonds.of);
        self.bonds.of = of
            .into_iter()
            .enumerate()
            .filter(|(i, _)| keep(i))
            .map(|(_, b)| b.into_iter().filter(|(j, _)| new_index[*j as usize] != u32::MAX).map(|(j, r)| (new_index[j as usize], r)).collect())
            .collect();
    }

    /// Backward-Euler viscosity over the water (film included): `(I - dt nu lap) u* = u`,
    /// the MPS Laplacian's matrix (symmetric, so the same conjugate-gradient solver as the
    /// PPE serves), walls as known neighbours at rest, one solve per component.
    fn implicit_viscosity(&mut self, nb: &Neighbours, nu: f64) {
        let p = &self.particles;
        let ops = self.ops;
        let c = self.dt * nu * 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let water: Vec<bool> = p.kind.iter().map(|k| k.is_water()).collect();
        let (row_of, row_index) = rows(&water);
        let (m, _) = ppe::assemble(row_of.len(), |r, cols, vals| {
            let i = row_of[r] as usize;
            let (idx, dist) = nb.of(i);
            let mut diag = 1.0;
            for (&j, &d) in idx.iter().zip(dist) {
                if !water_sees(p.kind[i], p.kind[j as usize]) {
                    continue;
                }
                let w = c * ops.kernel.w(d, ops.re);
                diag += w;
                let rj = row_index[j as usize];
                if rj != u32::MAX {
                    cols.push(rj);
                    vals.push(-w as f32);
                }
            }
            cols.push(r as u32);
            vals.push(diag as f32);
            0.0
        });
        let tol = self.spec.numerics.ppe.tolerance;
        let max_it = self.spec.numerics.ppe.max_iterations;
        let mut solved = vec![DVec3::ZERO; row_of.len()];
        for ax in 0..3 {
            let b: Vec<f64> = row_of.iter().map(|&i| p.velocity[i as usize][ax]).collect();
            let mut x = b.clone();
            let st = ppe::pcg(&m, &b, &mut x, tol, max_it);
            self.total_iterations += st.iterations as u64;
            for (v, xi) in solved.iter_mut().zip(&x) {
                v[ax] = *xi;
            }
        }
        let p = &mut self.particles;
        for (&i, v) in row_of.iter().zip(&solved) {
            p.velocity[i as usize] = *v;
        }
    }

    /// The single-stage pressure step of a stability study (`numerics.pressure_solve =
    /// "single"`): one PPE over water and air, each with its own density,
    /// `lap P = rho_i / dt^2 (n*_i - n0) / n0` (eq. 9) with every neighbour but the dummy
    /// layers counted, then `u' = -dt / rho_i grad P` for both fluids. This is what the
    /// paper's split avoids: at a density ratio of 1:800 the same gradient accelerates the
    /// air 800 times more than the water.
    fn single_stage_pressure(&mut self, nb: &Neighbours) {
        let ops = self.ops;
        let dt = self.dt;
        let rho_w = self.spec.physics.density;
        let rho_a = self.spec.air.as_ref().map_or(rho_w, |a| a.density);
        let beta_n0 = self.spec.numerics.beta * ops.n0;
        let n_star = ops.number_density(nb, &self.particles.kind, |_, _| true);
        let p = &mut self.particles;
        classify_free_surface(&mut p.kind, &n_star, beta_n0);
        let rho = |k: Kind| if k == Kind::Air { rho_a } else { rho_w };
        let unknown: Vec<bool> =
            p.kind.iter().zip(&n_star).map(|(k, &n)| matches!(k, Kind::Water) || (matches!(k, Kind::Air | Kind::Wall) && n >= beta_n0)).collect();
        let (row_of, row_index) = rows(&unknown);
        let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let num = &self.spec.numerics;
        let (m, rhs) = ppe::assemble(row_of.len(), |r, cols, vals| {
            let i = row_of[r] as usize;
            let (idx, dist) = nb.of(i);
            let mut diag = rho(p.kind[i]) * num.ppe.compressibility / (dt * dt);
            for (&j, &d) in idx.iter().zip(dist) {
                if p.kind[j as usize] == Kind::Dummy {
                    continue;
                }
                let w = c * ops.kernel.w(d, ops.re);
                diag += w;
                let rj = row_index[j as usize];
                if rj != u32::MAX {
                    cols.push(rj);
                    vals.push(-w as f32);
                }
            }
            cols.push(r as u32);
            vals.push(diag as f32);
            rho(p.kind[i]) / (dt * dt) * (n_star[i] - ops.n0) / ops.n0
        });
        let mut x: Vec<f64> = row_of.iter().map(|&i| p.pressure[i as usize]).collect();
        self.last_solve = ppe::pcg(&m, &rhs, &mut x, num.ppe.tolerance, num.ppe.max_iterations);
        self.total_iterations += self.last_solve.iterations as u64;
        p.pressure.iter_mut().for_each(|v| *v = 0.0);
        for (&i, &v) in row_of.iter().zip(&x) {
            p.pressure[i as usize] = v.max(0.0);
        }
        let fluid = |k: Kind| k.is_water() || k == Kind::Air;
        let grad = ops.pressure_gradient_over(nb, &p.kind, &p.position, &p.pressure, fluid, |k| k == Kind::Dummy);
        p.velocity.par_iter_mut().zip(&mut p.position).zip(&p.kind).zip(&grad).for_each(|(((u, r), k), gp)| {
            if fluid(*k) {
                let du = *gp * (-dt / rho(*k));
                *u += du;
                *r += du * dt;
            }
        });
        let st = self.last_solve;
        self.guard_solve("single-stage", 3, st);
    }

    /// Neighbour lists of every particle but the dummy wall layers, which need none.
    fn neighbours(&self) -> Neighbours {
        let kind = &self.particles.kind;
        Neighbours::build(&self.particles.position, self.ops.re, |i| kind[i] != Kind::Dummy)
    }

    /// `n / n0` averaged over the air particles (the air's density over `rho0`).
    fn mean_air_density_ratio(&self, nb: &Neighbours) -> f64 {
        let p = &self.particles;
        let (s, n) = (0..p.len())
            .filter(|&i| p.kind[i] == Kind::Air)
            .map(|i| nb.of(i).1.iter().map(|&d| weight(d, self.ops.re)).sum::<f64>())
            .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
        if n == 0 { 1.0 } else { s / n as f64 / self.ops.n0 }
    }

    /// The Dirichlet pressures of stage 1 (see [`air::interface_pressures`]); all zero
    /// without air.
    fn dirichlet_pressures(&self, nb: &Neighbours, unknown: &[bool]) -> Vec<f64> {
        if self.spec.air.is_none() {
            return vec![0.0; self.particles.len()];
        }
        let mut d = air::interface_pressures(&self.particles, nb, unknown, self.ops.re, 1.5 * self.spec.numerics.l0);
        if self.film_model.is_some_and(|m| m.thin) {
            // A thin film is a membrane carrying the air's pressure itself (see step 2):
            // to the water beside it, it is a free surface at the atmosphere's pressure.
            d.par_iter_mut().zip(&self.particles.kind).for_each(|(v, k)| {
                if *k == Kind::Film {
                    *v = 0.0;
                }
            });
        }
        d
    }

    /// Assembles the water PPE (see [`crate::ppe`]) over the particles marked `unknown`;
    /// known neighbours with a non-zero `dirichlet` pressure move to the right-hand side.
    /// Returns the matrix, the right-hand side and the particle of each row.
    fn assemble_ppe(&self, nb: &Neighbours, n_star: &[f64], unknown: &[bool], dirichlet: &[f64]) -> (Csr, Vec<f64>, Vec<u32>) {
        let p = &self.particles;
        let ops = self.ops;
        let num = &self.spec.numerics;
        let rho = self.spec.physics.density;
        let dt = self.dt;
        let (row_of, row_index) = rows(unknown);
        let div = match num.ppe.source {
            PpeSource::Mixed => Some(ops.divergence(nb, &p.kind, &p.position, &p.velocity)),
            PpeSource::NumberDensity => None,
        };
        let c = 2.0 * ops.dim as f64 / (ops.lambda * ops.n0);
        let diag_extra = rho * num.ppe.compressibility / (dt * dt);
        let (m, rhs) = ppe::assemble(row_of.len(), |r, cols, vals| {
            let i = row_of[r] as usize;
            let (idx, dist) = nb.of(i);
            let mut diag = diag_extra;
            let mut known = 0.0;
            for (&j, &d) in idx.iter().zip(dist) {
                let j = j as usize;
                if matches!(p.kind[j], Kind::Dummy | Kind::Air) {
                    continue;
                }
                let w = c * ops.kernel.w(d, ops.re);
                diag += w;
                let rj = row_index[j];
                if rj != u32::MAX {
                    cols.push(rj);
                    vals.push(-w as f32);
                } else {
                    known += w * dirichlet[j];
                }
            }
            cols.push(r as u32);
            vals.push(diag as f32);
            let density = rho / (dt * dt) * (n_star[i] - ops.n0) / ops.n0;
            let b = match &div {
                Some(div) => {
                    let g = num.ppe.gamma;
                    -(1.0 - g) * rho / dt * div[i] + g * density
                }
                None => density,
            };
            b + known
        });
        (m, rhs, row_of)
    }

    /// Collision model: water particles closer than `collision_distance * l0` that approach
    /// each other exchange the approaching part of their relative velocity with restitution
    /// `e` (equal masses); a water particle closer than `wall_collision_distance * l0` to a
    /// wall particle bounces off it alone. Air collides with air alike, and bounces off
    /// water and walls alone, at the wall distance (its mass is negligible, and to the air
    /// the water is a wall). All impulses use the velocities from
    /// before the model, so the order of pairs is moot.
    fn collide(&mut self, nb: &Neighbours) {
        let num = &self.spec.numerics;
        let (dist, wall_dist) = (num.collision_distance * num.l0, num.wall_collision_distance * num.l0);
        let (e, dt) = (num.restitution, self.dt);
        let thin = self.film_model.is_some_and(|m| m.thin);
        let p = &self.particles;
        let dv: Vec<DVec3> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let ki = p.kind[i];
                if !(ki.is_water() || ki == Kind::Air) {
                    return DVec3::ZERO;
                }
                let (idx, d) = nb.of(i);
                let mut dv = DVec3::ZERO;
                for (&j, &r) in idx.iter().zip(d) {
                    let j = j as usize;
                    let kj = p.kind[j];
                    // A thin film's particles are light: against water they bounce alone,
                    // and the water does not feel them.
                    let film_vs_water = thin && (ki == Kind::Film) != (kj == Kind::Film) && kj.is_water() && ki.is_water();
                    if film_vs_water && ki != Kind::Film {
                        continue;
                    }
                    let (limit, share) = match (ki == Kind::Air, kj) {
                        (false, Kind::Air) => continue,
                        (false, _) if film_vs_water => (dist, 1.0),
                        (false, Kind::Film) if thin && ki == Kind::Film => (FILM_GATHER * dist, 0.5),
                        (_, Kind::Wall | Kind::Dummy) => (wall_dist, 1.0),
                        (false, _) => (dist, 0.5),
                        (true, Kind::Air) => (dist, 0.5),
                        (true, _) => (wall_dist, 1.0),
                    };
                    if r >= limit || r == 0.0 {
                        continue;
                    }
                    let n = (p.position[j] - p.position[i]) / r;
                    let approach = (p.velocity[i] - p.velocity[j]).dot(n);
                    if approach > 0.0 {
                        // A thin film's rim gathers the film it sweeps up: film pairs meet
                        // perfectly inelastically (Taylor-Culick's rim).
                        let e = if thin && ki == Kind::Film && kj == Kind::Film { 0.0 } else { e };
                        dv -= n * ((1.0 + e) * share * approach);
                    }
                }
                dv
            })
            .collect();
        let p = &mut self.particles;
        p.velocity.par_iter_mut().zip(&mut p.position).zip(&dv).for_each(|((u, r), d)| {
            *u += *d;
            *r += *d * dt;
        });
    }

    /// Wall penetration guard: a water or air particle that has crossed the plane of a tank
    /// wall (the tank's inside is a box; the top is open) is mirrored back inside and its
    /// velocity across the wall reversed with the restitution coefficient. At the tank's
    /// vertical edges and floor corners the wall particles leave room for a particle to slip
    /// between the pressure and the collision model; without this guard a still tank loses
    /// particles into its corners. Each correction is counted.
    fn contain(&mut self) {
        if !self.spec.geometry.has_walls() {
            return;
        }
        let (lo, hi) = self.spec.geometry.tank();
        let e = self.spec.numerics.restitution;
        let p = &mut self.particles;
        let fixed: u64 = p
            .position
            .par_iter_mut()
            .zip(p.velocity.par_iter_mut())
            .zip(&p.kind)
            .map(|((r, u), k)| {
                if !(k.is_water() || *k == Kind::Air) {
                    return 0;
                }
                let mut n = 0;
                for ax in 0..3 {
                    if r[ax] < lo[ax] {
                        r[ax] = 2.0 * lo[ax] - r[ax];
                        u[ax] = u[ax].abs() * e;
                        n = 1;
                    } else if ax < 2 && r[ax] > hi[ax] {
                        r[ax] = 2.0 * hi[ax] - r[ax];
                        u[ax] = -u[ax].abs() * e;
                        n = 1;
                    }
                }
                n
            })
            .sum();
        self.counters.wall_penetrations += fixed;
    }

    /// Air is deleted when it has left the bubble's region, the sphere of radius `2 R` about
    /// its initial centre (the model holds no atmosphere for it, MODEL.md section 2), or when
    /// it is a fragment: fewer air neighbours within `re` than `fragment_fraction` of a full
    /// lattice's, a pocket too small for the air's PPE to resolve (its number density comes
    /// from the water around it). Air never enters the water's PPE, so deleting it takes
    /// nothing from the water. Air sits at the end of the arrays, so no other particle moves.
    fn delete_escaped_air(&mut self, nb: &Neighbours, fragment_fraction: f64) {
        let Some((c, radius)) = self.spec.geometry.bubble() else { return };
        let full = crate::surface_tension::lattice_fractions(self.spec.numerics.re_over_l0).0 - 1.0;
        let min_air = fragment_fraction * full;
        let p = &mut self.particles;
        let Some(first) = p.kind.iter().position(|k| *k == Kind::Air) else { return };
        let keep: Vec<bool> = (first..p.len())
            .map(|i| {
                let air_nbrs = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).count() as f64;
                p.position[i].distance(c) <= 2.0 * radius && air_nbrs >= min_air
            })
            .collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        let mut w = first;
        for (r, &k) in keep.iter().enumerate() {
            let i = first + r;
            if k {
                p.position.swap(w, i);
                p.velocity.swap(w, i);
                p.pressure.swap(w, i);
                p.kind.swap(w, i);
                p.id.swap(w, i);
                w += 1;
            }
        }
        self.counters.air_deleted += (p.len() - w) as u64;
        p.position.truncate(w);
        p.velocity.truncate(w);
        p.pressure.truncate(w);
        p.kind.truncate(w);
        p.id.truncate(w);
        self.bonds.truncate(w);
    }

    /// Stops the run with a diagnosis if any moving particle has a non-finite or excessive
    /// velocity or has left the domain; `term` names the stage just applied.
    fn check(&self, term: &'static str) -> Result<(), SimError> {
        let p = &self.particles;
        let water_max = self.spec.numerics.max_speed;
        let air_max = self.spec.air.as_ref().map_or(f64::INFINITY, |a| a.speed_of_sound);
        let max_speed = |k: Kind| if k == Kind::Air { air_max } else { water_max };
        let (lo, hi) = self.domain;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            let (r, u, k) = (p.position[i], p.velocity[i], p.kind[i]);
            (k.is_water() || k == Kind::Air)
                && (!r.is_finite() || !u.is_finite() || u.length() > max_speed(k) || r.cmplt(lo).any() || r.cmpgt(hi).any())
        });
        match bad {
            None => Ok(()),
            Some(i) => {
                let (r, u) = (p.position[i], p.velocity[i]);
                let what = if !u.is_finite() || !r.is_finite() {
                    format!("non-finite state (position {r}, velocity {u})")
                } else if p.kind[i] == Kind::Air && u.length() > air_max {
                    format!("speed {:.3} m/s above the speed of sound air.speed_of_sound = {air_max} m/s", u.length())
                } else if u.length() > water_max {
                    format!("speed {:.3} m/s above numerics.max_speed = {water_max} m/s", u.length())
                } else {
                    format!("left the domain at {r} m (allowed {lo} .. {hi} m)")
                };
                Err(SimError::BlowUp {
                    step: self.step,
                    time: self.time,
                    id: p.id[i],
                    kind: Kind::FRAME_NAMES[p.kind[i].frame_code() as usize],
                    term,
                    what,
                })
            }
        }
    }
}

/// In the thin film, film pairs collide at this fraction of the collision distance: the rim
/// that gathers the film packs it closer than water, so that the rim stays narrow (a real
/// rim is a thread of liquid far thinner than a particle).
const FILM_GATHER: f64 = 0.25;

/// Eq. (3) at number densities `n` (counted as the caller chooses): water below
/// `beta_n0` is free surface, the rest interior; other kinds are left as they are.
fn classify_free_surface(kind: &mut [Kind], n: &[f64], beta_n0: f64) {
    kind.par_iter_mut().zip(n).for_each(|(k, &n)| {
        if matches!(*k, Kind::Water | Kind::Surface) {
            *k = if n < beta_n0 { Kind::Surface } else { Kind::Water };
        }
    });
}

/// The rows of a linear system over the particles marked `unknown`: the particle of each
/// row, and each particle's row (`u32::MAX` for none).
fn rows(unknown: &[bool]) -> (Vec<u32>, Vec<u32>) {
    let row_of: Vec<u32> = (0..unknown.len() as u32).filter(|&i| unknown[i as usize]).collect();
    let mut row_index = vec![u32::MAX; unknown.len()];
    for (r, &i) in row_of.iter().enumerate() {
        row_index[i as usize] = r as u32;
    }
    (row_of, row_index)
}

/// `r += dt u` for water and air.
fn move_fluid(p: &mut Particles, dt: f64) {
    p.position.par_iter_mut().zip(&p.velocity).zip(&p.kind).for_each(|((r, u), k)| {
        if k.is_water() || *k == Kind::Air {
            *r += *u * dt;
        }
    });
}
