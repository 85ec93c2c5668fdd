//! The rim's motion (see the parent module's doc): the edge found from the film's
//! connectivity, the sweep of the intact film by Culick's momentum balance, the rim's own
//! gathering into a thread, its arrival at the water, and its accelerations on the dome.

use glam::DVec3;
use rayon::prelude::*;

use super::{is_rim, Rim};
use crate::numerics::grid::Neighbours;
use crate::particles::Kind;
use crate::state::State;

impl Rim {
    /// Film particles that lost a bond partner and have no rim particle within the join's
    /// reach (see [`Rim::film_reach`]) face an open hole: they join the rim.
    pub(super) fn join_edge(&self, state: &mut State, (sweep, reach, film_nb): &(f64, f64, Neighbours)) {
        let (sweep, reach) = (*sweep, *reach);
        let joining: Vec<usize> = (0..state.particles.len())
            .into_par_iter()
            .filter(|&i| {
                state.particles.kind[i] == Kind::Film && state.bonds.lost[i] && !state.bonds.of[i].is_empty() && {
                    let (idx, dist) = film_nb.of(i);
                    !idx.iter().zip(dist).any(|(&j, &d)| d < reach && is_rim(state, j as usize))
                }
            })
            .collect();
        for &i in &joining {
            state.bonds.unlink_all(i);
        }
        // The film that joins takes the tension's impulse for its own area, as swept film
        // does (see `sweep`): every bit of film gets it once.
        let dirs = self.pull_directions(state, film_nb, sweep);
        let v_tc = (2.0 * self.sigma / self.mechanics.areal_density).sqrt();
        for i in joining {
            let e = dirs[i];
            let u = &mut state.particles.velocity[i];
            let v = u.dot(e).max(v_tc);
            *u += e * (v_tc * v_tc / v);
        }
    }

    /// The sweep's reach (m): the bond distance and the sweep distance; the rim's pull is
    /// towards the intact film within it. And the join's reach (m): the sweep's and a
    /// bond's more (a film particle whose partner was swept lies that near a rim particle);
    /// the rim's wake reaches as far. With the film-only neighbour lists at the join's.
    pub(super) fn film_reach(&self, state: &State) -> (f64, f64, Neighbours) {
        let bond = 0.75 * self.scene.ops.re;
        let sweep = bond + (self.params.sweep_distance + 0.1) * self.l0;
        let join = sweep + bond + 0.1 * self.l0;
        let kind = &state.particles.kind;
        (sweep, join, Neighbours::build(&state.particles.position, join, |i| kind[i] == Kind::Film))
    }

    /// Intact film the rim has reached joins the nearest rim particle that reached it: the
    /// film within `sweep_distance` of a rim particle, and the film in a rim particle's
    /// wake (behind it both against its pull and against its motion, within the join's
    /// reach), so that no film slips between two rim particles as the edge lengthens and
    /// the thread's particles draw apart. The film is removed, its mass `m_j` and momentum
    /// added, and the tension's impulse for the area `a_j` it covered,
    /// `2 sigma a_j / v = m_j V^2 / v` along the pull (`v` the rim's speed along it, at
    /// least `V = sqrt(2 sigma / (rho h))`, so that a rim at rest starts and no rim runs
    /// faster than `V`).
    /// Culick's balance, sweep by sweep: a rim at `v` stays at `v` when
    /// `m_j v = m_j V^2 / v`, so it runs at `V` whatever the number and spacing of its
    /// particles. Returns how many.
    pub(super) fn sweep(&self, state: &mut State, (reach, wake, film_nb): &(f64, f64, Neighbours)) -> usize {
        let ds = self.params.sweep_distance * self.l0;
        let (reach, wake) = (*reach, *wake);
        let dirs = self.pull_directions(state, film_nb, reach);
        let n = state.particles.len();
        let p = &state.particles;
        let target: Vec<Option<usize>> = (0..n)
            .into_par_iter()
            .map(|j| {
                if p.kind[j] != Kind::Film || is_rim(state, j) {
                    return None;
                }
                let (idx, dist) = film_nb.of(j);
                // Within the sweep distance of the rim, or in its wake: just behind it (less
                // than the sweep distance) both against its pull and against its motion.
                let reached = |i: usize, d: f64| {
                    let back = p.position[j] - p.position[i];
                    let along = back.dot(dirs[i]);
                    d < ds || (d < wake && dirs[i] != DVec3::ZERO && along < 0.0 && along > -ds && back.dot(p.velocity[i]) < 0.0)
                };
                let (i, _) = idx.iter().zip(dist).filter(|(&i, &d)| is_rim(state, i as usize) && reached(i as usize, d)).min_by(|a, b| a.1.total_cmp(b.1))?;
                Some(*i as usize)
            })
            .collect();
        let v_tc2 = 2.0 * self.sigma / self.mechanics.areal_density;
        let mut remove = vec![false; n];
        for (j, t) in target.iter().enumerate() {
            let Some(i) = *t else { continue };
            let (mi, mj) = (state.bonds.mass[i], state.bonds.mass[j]);
            let e = dirs[i];
            let v = state.particles.velocity[i].dot(e).max(v_tc2.sqrt());
            let impulse = e * (mj * v_tc2 / v);
            let p = &mut state.particles;
            p.velocity[i] = (p.velocity[i] * mi + p.velocity[j] * mj + impulse) / (mi + mj);
            state.bonds.mass[i] = mi + mj;
            remove[j] = true;
        }
        state.remove_particles(&remove)
    }

    /// Rim particles closer than `sweep_distance` are one piece of the rim: each, in index
    /// order, takes in the rim particles after it within that distance, mass and momentum
    /// added, so that the rim stays a thread of particles about a spacing apart (its pull is
    /// per length of edge, whatever the particles' number). Returns how many merged.
    pub(super) fn gather(&self, state: &mut State, nb: &Neighbours) -> usize {
        let ds = self.params.sweep_distance * self.l0;
        let n = state.particles.len();
        let mut remove = vec![false; n];
        for i in 0..n {
            if remove[i] || !is_rim(state, i) {
                continue;
            }
            let (idx, dist) = nb.of(i);
            for (&j, &d) in idx.iter().zip(dist) {
                let j = j as usize;
                if j > i && d < ds && !remove[j] && is_rim(state, j) {
                    let (mi, mj) = (state.bonds.mass[i], state.bonds.mass[j]);
                    let p = &mut state.particles;
                    p.position[i] = (p.position[i] * mi + p.position[j] * mj) / (mi + mj);
                    p.velocity[i] = (p.velocity[i] * mi + p.velocity[j] * mj) / (mi + mj);
                    state.bonds.mass[i] = mi + mj;
                    remove[j] = true;
                }
            }
        }
        state.remove_particles(&remove)
    }

    /// Rim particles within `sweep_distance` of water have reached it: removed, their
    /// momentum shared equally by the water particles within that distance (the rim lands
    /// along a line of the surface, not on one particle). Returns how many.
    pub(super) fn reach_water(&self, state: &mut State, nb: &Neighbours) -> usize {
        let ds = self.params.sweep_distance * self.l0;
        let p = &state.particles;
        let landed: Vec<Vec<usize>> = (0..p.len())
            .into_par_iter()
            .map(|i| {
                if !is_rim(state, i) {
                    return Vec::new();
                }
                let (idx, dist) = nb.of(i);
                idx.iter().zip(dist).filter(|(&j, &d)| d < ds && matches!(p.kind[j as usize], Kind::Water | Kind::Surface)).map(|(&j, _)| j as usize).collect()
            })
            .collect();
        let water_mass = self.mechanics.water_mass;
        let mut remove = vec![false; p.len()];
        for (i, water) in landed.iter().enumerate() {
            if water.is_empty() {
                continue;
            }
            let gift = state.particles.velocity[i] * (state.bonds.mass[i] / (water_mass * water.len() as f64));
            for &j in water {
                state.particles.velocity[j] += gift;
            }
            remove[i] = true;
            state.counters.film_absorbed += 1;
            state.counters.film_mass_to_water += state.bonds.mass[i];
        }
        state.remove_particles(&remove)
    }

    /// Unit vectors in the film's tangent plane from each rim particle (and each film
    /// particle about to join the rim) towards the centroid of the intact film within the
    /// film reach of `film_nb`: the direction of the rim's pull, the normal of the hole's
    /// edge. Zero for a particle with no intact film in reach (it coasts).
    fn pull_directions(&self, state: &State, film_nb: &Neighbours, reach: f64) -> Vec<DVec3> {
        let p = &state.particles;
        (0..p.len())
            .into_par_iter()
            .map(|i| {
                if p.kind[i] != Kind::Film {
                    return DVec3::ZERO;
                }
                let (idx, dist) = film_nb.of(i);
                let (s, k) = idx.iter().zip(dist).filter(|(&j, &d)| d < reach && !is_rim(state, j as usize)).map(|(j, _)| j).fold((DVec3::ZERO, 0usize), |(s, k), &j| (s + p.position[j as usize], k + 1));
                if k == 0 {
                    return DVec3::ZERO;
                }
                let n = self.normal(p.position[i]);
                let d = s / k as f64 - p.position[i];
                (d - n * d.dot(n)).normalize_or_zero()
            })
            .collect()
    }

    /// The film's accelerations (m/s^2): a rim particle's path kept on the dome (normal
    /// velocity removed, centripetal `|v|^2 / r` and the normal part of gravity taken by
    /// the film; its pull comes as the impulses of [`Rim::sweep`]), and for the intact film
    /// `-g`: the equilibrium of a floating cap's film holds its weight.
    pub(super) fn accelerations(&self, state: &mut State) -> Vec<DVec3> {
        let g = self.scene.gravity;
        let centre = self.bubble.map(|(c, _)| c);
        let rim: Vec<bool> = (0..state.particles.len()).map(|i| is_rim(state, i)).collect();
        let p = &mut state.particles;
        let kind = &p.kind;
        p.velocity
            .par_iter_mut()
            .zip(&p.position)
            .enumerate()
            .map(|(i, (u, r))| {
                if kind[i] != Kind::Film {
                    return DVec3::ZERO;
                }
                if !rim[i] {
                    return -g;
                }
                let n = self.normal(*r);
                *u -= n * u.dot(n);
                let curve = centre.map_or(DVec3::ZERO, |c| -n * (u.length_squared() / r.distance(c)));
                curve - n * g.dot(n)
            })
            .collect()
    }
}
