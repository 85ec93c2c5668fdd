//! The film-retraction case: a flat film with a round hole, whose rim's speed is held
//! against Taylor-Culick's `V = sqrt(2 sigma / (rho h))` (Taylor 1959, Proc. R. Soc. A
//! 253:313; Culick 1960, J. Appl. Phys. 31:1128; ../shared/reference/README.md). It is the
//! direct test of the film's bonds (eq. 4) and of the thin-film model's calibration.
//!
//! The film is held at its outer edge by a frame (the particles within 3 l0 of it are
//! kept still), so that only the hole's rim moves.
//!
//! Two radii of the hole are measured, each the median over 16 angular sectors about the
//! hole's centre (robust to a stray particle in one sector):
//! - the *swept radius* ([`swept_radius`]): the radius out to which the film has been
//!   gathered into the rim, i.e. where the intact film begins. Taylor-Culick's speed is the
//!   rate at which the intact film is consumed: the momentum balance
//!   `d(M v)/dt = 2 sigma 2 pi r` with `M = rho h pi (r^2 - r0^2)` holds for any shape of
//!   rim, and it is solved by a rim that sweeps the film at `dr/dt = V`;
//! - the *inner edge* ([`hole_radius`]): where the film particles begin. At a resolution of
//!   l0 the rim is not a thin cylinder but a band of gathered particles some 4 l0 wide
//!   (film pairs gather to 0.25 l0, a compaction of ~8 in area), and it widens as it
//!   gathers: with a band compacted `k` times, `r_in^2 = (1 - 1/k) r_out^2 + r0^2 / k`, so
//!   the inner edge runs at `sqrt(1 - 1/k)` of the swept radius's speed (0.94 at k = 8).
//!   It is reported beside the swept radius, not held against Taylor-Culick, except for
//!   the paper's springs: a prestretched elastic film moves everywhere as it relaxes, so no
//!   particle stays in place and only the inner edge can be followed.
//!
//! The rim speed is the least-squares slope of the radius against time, taken once the rim
//! has travelled a few spacings (the start-up, while the rim gathers its first mass, is
//! left out).

use glam::{DVec2, DVec3};

use crate::models::film::{FilmSpec, PaperFilm, ThinFilm};
use crate::params::{Numerics, Physics, SceneSpec};
use crate::scenes::{FlatFilm, Geometry};
use crate::simulation::Simulation;
use crate::{Kind, SimError};

/// Taylor-Culick rim speed (m/s) of a film of thickness `h` (m), surface tension `sigma`
/// (N/m) and density `rho` (kg/m^3): `sqrt(2 sigma / (rho h))`.
pub fn taylor_culick(sigma: f64, rho: f64, h: f64) -> f64 {
    (2.0 * sigma / (rho * h)).sqrt()
}

/// The angular sector, of `sectors` equal ones, of the offset `d` from the hole's centre.
fn sector(d: DVec2, sectors: usize) -> usize {
    let a = d.y.atan2(d.x) + std::f64::consts::PI;
    ((a / std::f64::consts::TAU * sectors as f64) as usize).min(sectors - 1)
}

/// The median of the per-sector radii (at least one).
fn median(edge: &mut [f64]) -> f64 {
    edge.sort_by(f64::total_cmp);
    let n = edge.len();
    0.5 * (edge[(n - 1) / 2] + edge[n / 2])
}

/// Radius (m) of the hole about `centre` (x, y in m) in a film of `layers` layers at
/// spacing `l0` (m): in each of `sectors` angular sectors, the inner edge of the first
/// radial bin (one spacing wide) that holds at least half the undisturbed film's particles,
/// `layers r dtheta l0 / l0^2`; the median over the sectors. Particles strewn in the hole
/// are too sparse to count as film. `None` if a sector has no such bin.
pub fn hole_radius(position: &[DVec3], kind: &[Kind], centre: DVec2, sectors: usize, l0: f64, layers: u32) -> Option<f64> {
    let bins = 4096;
    let mut count = vec![0u32; sectors * bins];
    for (r, k) in position.iter().zip(kind) {
        if *k != Kind::Film {
            continue;
        }
        let d = r.truncate() - centre;
        let s = sector(d, sectors);
        let b = (d.length() / l0) as usize;
        if b < bins {
            count[s * bins + b] += 1;
        }
    }
    let dtheta = std::f64::consts::TAU / sectors as f64;
    let mut edge = Vec::with_capacity(sectors);
    for s in 0..sectors {
        let first = (0..bins).find(|&b| {
            let mid = (b as f64 + 0.5) * l0;
            count[s * bins + b] as f64 >= 0.5 * layers as f64 * mid * dtheta / l0
        })?;
        edge.push(first as f64 * l0);
    }
    Some(median(&mut edge))
}

/// Swept radius (m) of the hole about `centre` (x, y in m): the film particles that have
/// moved more than one spacing `l0` (m) from where they started, or left the film, have
/// been gathered into the rim; in each of `sectors` angular sectors (by starting position)
/// the swept radius is the starting radius within which as many particles started, the
/// radius where the intact film begins. The median over the sectors. `initial[id]` is the
/// starting position of the film particle of that id (`None` for other kinds).
pub fn swept_radius(initial: &[Option<DVec3>], particles: &crate::Particles, centre: DVec2, sectors: usize, l0: f64) -> Option<f64> {
    let sector = |r: DVec3| sector(r.truncate() - centre, sectors);
    let mut start = vec![Vec::new(); sectors];
    for r in initial.iter().flatten() {
        start[sector(*r)].push((r.truncate() - centre).length());
    }
    // Gathered: every starting particle less those still in place.
    let mut gathered: Vec<usize> = start.iter().map(Vec::len).collect();
    for ((r, k), id) in particles.position.iter().zip(&particles.kind).zip(&particles.id) {
        if let (Kind::Film, Some(Some(r0))) = (k, initial.get(*id as usize)) {
            if (*r - *r0).length() <= l0 {
                gathered[sector(*r0)] -= 1;
            }
        }
    }
    let mut edge = Vec::with_capacity(sectors);
    for (radii, n) in start.iter_mut().zip(gathered) {
        radii.sort_by(f64::total_cmp);
        edge.push(*radii.get(n)?);
    }
    Some(median(&mut edge))
}

/// Least-squares slope of `y` against `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// One retraction run: the case, and what it measured.
#[derive(Debug, Clone)]
pub struct Retraction {
    /// Times (s), swept radii and inner-edge radii (m) after every step.
    pub times: Vec<f64>,
    pub swept: Vec<f64>,
    pub inner: Vec<f64>,
    /// Rim speed (m/s), the figure held against Taylor-Culick: the slope of the swept radius
    /// (thin film) or of the inner edge (paper's springs) while it grows from `fit_from` to
    /// `fit_to` (m).
    pub speed: f64,
    /// The slope of the swept radius and of the inner edge over the same times (m/s).
    pub swept_speed: f64,
    pub inner_speed: f64,
    /// Whether `speed` is the swept radius's (else the inner edge's).
    pub by_sweep: bool,
    pub fit_from: f64,
    pub fit_to: f64,
    /// Thickness (m) whose Taylor-Culick speed the rim is held against: the thin film's
    /// `h_film`, or for the paper's model the film's particle thickness `layers l0`.
    pub thickness: f64,
    /// Taylor-Culick's speed (m/s) for that thickness.
    pub taylor_culick: f64,
    pub steps: u64,
}

/// The case: a film `width` wide (m) of `layers` layers at spacing `l0` (m) with a hole of
/// radius `hole` (m), the thin-film model at `h_film` (m) or, with `None`, the paper's
/// springs; viscosity `nu` (m^2/s), time step `dt` (s).
#[allow(clippy::too_many_arguments)]
pub fn spec(l0: f64, width: f64, layers: u32, hole: f64, h_film: Option<f64>, nu: f64, dt: f64, sigma: f64) -> SceneSpec {
    SceneSpec {
        geometry: Geometry::FlatFilm(FlatFilm { width, layers, hole_radius: hole, spring_radius: 0.01 }),
        physics: Physics { density: 1000.0, viscosity: nu, gravity: [0.0; 3] },
        numerics: Numerics { max_speed: 200.0, ..Numerics::with_defaults(l0, dt) },
        surface_tension: Some(crate::params::SurfaceTension { model: Default::default(), sigma, curvature_radius: 3.1, surface_depth: 0.8, curvature_average: true, curvature_fit: Default::default(), curvature_sharpen: false }),
        air: None,
        film: Some(match h_film {
            Some(h) => FilmSpec::Thin(ThinFilm::with_thickness(h)),
            None => FilmSpec::Paper(PaperFilm::default()),
        }),
        spray: None,
        trapped_air: None,
        settle: None,
    }
}

/// Runs `spec` (a flat film) until the hole's radius (swept for the thin film, inner edge for
/// the paper's springs) reaches `fit_to` (m) or `max_steps`, and fits the rim speed from
/// `fit_from` (m) on. `prestrain` (dimensionless) stretches the
/// film in its plane after its bonds are made: the paper's springs (eq. 4) pull only when
/// stretched, so its film without prestrain does not retract at all.
pub fn run(spec: SceneSpec, prestrain: f64, fit_from: f64, fit_to: f64, max_steps: u64) -> Result<Retraction, SimError> {
    let Geometry::FlatFilm(f) = &spec.geometry else {
        return Err(SimError::Invalid("the retraction case needs a flat_film geometry".into()));
    };
    let l0 = spec.numerics.l0;
    let rho = spec.physics.density;
    let sigma = spec.surface_tension.as_ref().map_or(0.0727, |s| s.sigma);
    let thickness = spec.film.as_ref().and_then(|f| f.thickness()).unwrap_or(f.layers as f64 * l0);
    let mut s = Simulation::new(spec.clone())?;
    for r in &mut s.state.particles.position {
        r.x *= 1.0 + prestrain;
        r.y *= 1.0 + prestrain;
    }
    // The frame: film within 3 l0 of the outer edge is held still, as a film on a wire
    // frame, so that only the hole's rim retracts.
    let edge = 0.5 * f.width - 3.0 * l0;
    // Held by id: a model that removes particles (the rim film) compacts the arrays, in order.
    let frame: Vec<(u32, DVec3)> =
        s.state.particles.position.iter().zip(&s.state.particles.id).filter(|(r, _)| r.x.abs().max(r.y.abs()) > edge).map(|(r, id)| (*id, *r)).collect();
    let p = &s.state.particles;
    let mut initial = vec![None; p.id.iter().max().map_or(0, |m| *m as usize + 1)];
    for ((r, k), id) in p.position.iter().zip(&p.kind).zip(&p.id) {
        if *k == Kind::Film {
            initial[*id as usize] = Some(*r);
        }
    }
    let by_sweep = spec.film.as_ref().is_some_and(|f| f.thickness().is_some());
    let (mut times, mut swept, mut inner) = (Vec::new(), Vec::new(), Vec::new());
    while s.state.clock.step < max_steps {
        s.step()?;
        for &(id, r) in &frame {
            if let Ok(i) = s.state.particles.id.binary_search(&id) {
                s.state.particles.position[i] = r;
                s.state.particles.velocity[i] = DVec3::ZERO;
            }
        }
        let p = &s.state.particles;
        let Some(r) = swept_radius(&initial, p, DVec2::ZERO, 16, l0) else { break };
        let Some(r_in) = hole_radius(&p.position, &p.kind, DVec2::ZERO, 16, l0, f.layers) else { break };
        times.push(s.state.clock.time);
        swept.push(r);
        inner.push(r_in);
        if (if by_sweep { r } else { r_in }) >= fit_to {
            break;
        }
    }
    let followed = if by_sweep { &swept } else { &inner };
    let window: Vec<usize> = (0..times.len()).filter(|&i| followed[i] >= fit_from && followed[i] <= fit_to).collect();
    let pick = |v: &[f64]| window.iter().map(|&i| v[i]).collect::<Vec<f64>>();
    let fit = |v: &[f64]| if window.len() >= 3 { slope(&pick(&times), &pick(v)) } else { f64::NAN };
    let (swept_speed, inner_speed) = (fit(&swept), fit(&inner));
    let speed = if by_sweep { swept_speed } else { inner_speed };
    let taylor_culick = taylor_culick(sigma, rho, thickness);
    Ok(Retraction { times, swept, inner, speed, swept_speed, inner_speed, by_sweep, fit_from, fit_to, thickness, taylor_culick, steps: s.state.clock.step })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taylor_culick_of_a_10_um_film() {
        // sqrt(2 * 0.0727 / (1000 * 1e-5)) = 3.813 m/s.
        assert!((taylor_culick(0.0727, 1000.0, 1e-5) - 3.8131).abs() < 1e-3);
    }

    /// A lattice film with a hole of radius 10 l0 whose film out to 16 l0 has been gathered
    /// into a band at 16.5-17.5 l0: swept to 16 l0, its inner edge at 16.5 l0.
    #[test]
    fn swept_radius_of_a_gathered_rim() {
        let l0 = 1.0;
        let mut p = crate::Particles::default();
        for j in -40..40 {
            for i in -40..40 {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, 0.0);
                if x.length() >= 10.0 {
                    p.push(x, Kind::Film);
                }
            }
        }
        let initial: Vec<Option<DVec3>> = p.position.iter().map(|r| Some(*r)).collect();
        let still = swept_radius(&initial, &p, DVec2::ZERO, 16, l0).unwrap();
        assert!((still - 10.0).abs() <= 0.5, "still {still}");
        // Gather radii 10..16 into 16.5..17.5, keeping the direction.
        for x in &mut p.position {
            let r = x.length();
            if r < 16.0 {
                *x *= (16.5 + (r - 10.0) / 6.0) / r;
            }
        }
        let swept = swept_radius(&initial, &p, DVec2::ZERO, 16, l0).unwrap();
        assert!((swept - 16.0).abs() <= 0.75, "swept {swept}");
        let inner = hole_radius(&p.position, &p.kind, DVec2::ZERO, 16, l0, 1).unwrap();
        assert!((inner - 16.5).abs() <= 1.0, "inner {inner}");
    }

    /// A one-layer lattice film with a hole of radius 10 l0 and a few strays in the hole.
    #[test]
    fn hole_radius_of_a_lattice_film() {
        let l0 = 1.0;
        let mut pos = Vec::new();
        for j in -30..30 {
            for i in -30..30 {
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, 0.0);
                if x.length() >= 10.0 {
                    pos.push(x);
                }
            }
        }
        pos.push(DVec3::new(3.0, 1.0, 0.0));
        pos.push(DVec3::new(-5.0, 2.0, 0.0));
        let kind = vec![Kind::Film; pos.len()];
        let r = hole_radius(&pos, &kind, DVec2::ZERO, 16, l0, 1).unwrap();
        assert!((r - 10.0).abs() <= 1.0, "{r}");
    }
}
