//! The collision model and the wall penetration guard: the short-range repair of particle
//! positions that MPS adds to the pressure step (Koshizuka & Oka 1996 use one to keep
//! particles from clustering).

use glam::DVec3;
use rayon::prelude::*;

use crate::numerics::grid::Neighbours;
use crate::particles::{Kind, Particles};

/// The collision model's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Collision {
    /// Water pairs closer than this collide (m): `collision_distance * l0`.
    pub distance: f64,
    /// A particle closer than this to a wall particle bounces off it (m):
    /// `wall_collision_distance * l0`.
    pub wall_distance: f64,
    /// Restitution coefficient `e` (dimensionless).
    pub restitution: f64,
    /// A membrane film's gathering distance, in units of [`Collision::distance`]
    /// ([`crate::models::film::Coupling::Membrane`]); `None` for a film of water or none.
    pub gather: Option<f64>,
}

/// The tank's walls, for the wall guard.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walls {
    /// The tank's inside, lower and upper corners (m); the top is open.
    pub lo: DVec3,
    pub hi: DVec3,
    /// Restitution coefficient of a particle put back (dimensionless).
    pub restitution: f64,
}

/// Collision model: water particles closer than `collision_distance * l0` that approach
/// each other exchange the approaching part of their relative velocity with restitution
/// `e` (equal masses); a water particle closer than `wall_collision_distance * l0` to a
/// wall particle bounces off it alone. Air collides with air alike, and bounces off
/// water and walls alone, at the wall distance (its mass is negligible, and to the air
/// the water is a wall). All impulses use the velocities from
/// before the model, so the order of pairs is moot.
pub fn collide(particles: &mut Particles, nb: &Neighbours, c: &Collision, dt: f64) {
    let (dist, wall_dist) = (c.distance, c.wall_distance);
    let e = c.restitution;
    // A membrane film's particles are light: against water they bounce alone, and the
    // water does not feel them; film pairs gather into the rim.
    let thin = c.gather.is_some();
    let gather = c.gather.unwrap_or(1.0);
    let p = &*particles;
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
                let film_vs_water = thin && (ki == Kind::Film) != (kj == Kind::Film) && kj.is_water() && ki.is_water();
                if film_vs_water && ki != Kind::Film {
                    continue;
                }
                let (limit, share) = match (ki == Kind::Air, kj) {
                    (false, Kind::Air) => continue,
                    (false, _) if film_vs_water => (dist, 1.0),
                    (false, Kind::Film) if thin && ki == Kind::Film => (gather * dist, 0.5),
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
                    // A membrane's rim gathers the film it sweeps up: film pairs meet
                    // perfectly inelastically (Taylor-Culick's rim).
                    let e = if thin && ki == Kind::Film && kj == Kind::Film { 0.0 } else { e };
                    dv -= n * ((1.0 + e) * share * approach);
                }
            }
            dv
        })
        .collect();
    let p = particles;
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
/// particles into its corners. Returns how many were put back.
pub fn contain(p: &mut Particles, walls: &Walls) -> u64 {
    let (lo, hi, e) = (walls.lo, walls.hi, walls.restitution);
    p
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
        .sum()
}
