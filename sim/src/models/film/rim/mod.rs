//! The rim-driven thin film (`film.model = "rim"`): a real film `h_film` thick whose
//! intact part is at rest and whose hole's edge is a rim pulled by the film's tension.
//!
//! **The model.** A soap or water film of thickness `h` (1-20 um on a bubble cap) is far
//! below the particle spacing; what the particles can carry is its mass and its tension:
//! - each film particle stands for the area `a_p = l0^2 / layers` of the film: mass
//!   `m_f = rho h a_p`;
//! - inside the intact film the in-plane tension `2 sigma` of its two surfaces cancels: the
//!   intact film is at rest and takes only its normal load, the air's overpressure against
//!   its own Laplace pressure `4 sigma / R` (and its weight, `rho h g` = 0.2 Pa at 20 um, a
//!   hundredth of it). A floating cap is in that equilibrium (its shape is the one that
//!   balances them), so the model holds the intact film there: it moves only when the rim
//!   reaches it;
//! - the edge of a hole is found from the film's own connectivity: a film particle that has
//!   lost a bond partner to the hole, with no rim particle within reach, joins the rim
//!   (a rim particle is film with no bonds left);
//! - the rim is pulled into the film with `2 sigma` per unit length of edge. Its pull is
//!   given sweep by sweep: film of area `a_j` that joins the rim (swept, or at the edge of
//!   the hole) brings the impulse `2 sigma a_j / v` (the pull times the time the rim takes
//!   to cover that area), along the film's tangent plane towards the intact film, `v` the
//!   rim's speed that way. So the pull needs no estimate of the edge's length, and the
//!   rim's total impulse is `2 sigma` times the area it has swept over its speed;
//! - the film it sweeps joins it with momentum conserved: an intact particle that the rim
//!   has reached (within `sweep_distance` of a rim particle, or in its wake: behind it, so
//!   that no film slips between the thread's particles as the edge lengthens) is removed
//!   and its mass and momentum go to the nearest rim particle; rim particles that come
//!   within `sweep_distance` merge, so that the rim stays a thread of particles about a
//!   spacing apart. This is Culick's balance (Culick 1960, J. Appl. Phys. 31:1128; Taylor
//!   1959, Proc. R. Soc. A 253:313), `d(M V)/dt = 2 sigma` per unit length with
//!   `dM/dt = rho h V`: a rim at speed `v` that takes in mass `m_j` at rest with the
//!   impulse `m_j V^2 / v` keeps its speed only at `v = V = sqrt(2 sigma / (rho h))`
//!   (`sim/tests/rim.rs` holds a flat film's hole to it within 5%);
//! - on a bubble the rim slides on the dome's sphere (the film it has not reached holds
//!   its shape): its velocity is kept in the tangent plane and it takes the centripetal
//!   acceleration `|v|^2 / r` of its path;
//! - a rim particle that comes within `sweep_distance` of the water has reached it: it is
//!   removed and its momentum is shared by the water within that distance. The mass it carried,
//!   `rho h` times the area it swept (12 mm^3 for a whole 20 um cap of R = 10 mm), is not
//!   added to the water's particles, so the water's volume is kept; it is booked as
//!   `Counters::film_mass_to_water`. Where the scene has spray ([`crate::models::spray`]),
//!   the rim sheds part of its mass as drops on the way.
//! - on a floating bubble the water where the intact film stands on it, and the sealed
//!   bubble's air, are held at the same equilibrium as the film until the rim comes
//!   (`film.foot = "held"`, [`crate::models::pressure::held_film`]): the film's pull on
//!   its foot is not resolved by the water's free surface.
//!
//! Area-gradient membrane models (e.g. a surface-tension force from the gradient of each
//! particle's film area) pull everywhere in the film and need the film's area to be smooth
//! on the particles' scale; on a lattice dome they have no rest state (the effective thin
//! film of [`super::thin`] measured that). The rim model puts the force where the physics
//! puts it, at the edge, and leaves the rest of the film at its equilibrium.
//!
//! **Nucleation** (`film.rupture`): the model does not resolve why a cap ruptures where it
//! does (drainage and contamination thin it there; Champougny et al. 2016, Lhuissier &
//! Villermaux 2012). The hole is an initial condition of the scene: at `time` the film
//! particles within `radius` (in l0, of arc on the dome's sphere, all its layers) of the point
//! at `polar_deg` from the dome's apex and
//! `azimuth_deg` about its axis (from +x towards +y) are removed, their mass shared by the
//! film that loses a bond to them (the hole's first rim); on a flat film the
//! point is the film's centre. The film that lost its bonds to the cut (a band a bond's reach
//! wide) gathers into the rim's thread in the first step: at l0 = 1 mm the rim of a 3 mm
//! hole is first seen `s0` = 4.6 mm from the hole's centre.
//!
//! **The video's initial conditions.** The floating cap of the video scene (R = 10 mm) is a
//! sphere of radius `Rc` = 13.5 mm whose foot is at `theta_f` = 67.5 degrees (an arc
//! `Rc theta_f` = 15.9 mm from apex to water line). A hole at `theta_c` off the apex sends
//! the near side of its rim `Rc (theta_f - theta_c) - s0` to the water line (the event is
//! taken `1.5 l0` above it, [`crate::state::events`]) and the far side `Rc (theta_f + theta_c) - s0`
//! to the last of the film, both at one speed `V`. The video's hole at 2 ms, its edge at
//! the water line at 6 ms and the film gone at 10 ms then give
//! `V = (2 Rc theta_f - 1.5 l0 - 2 s0) / 12 ms` = 1.76 m/s, a film of
//! `h = 2 sigma / (rho V^2)` ~ 45 um, and `theta_c = (4 ms V - 1.5 l0) / (2 Rc)` ~ 12
//! degrees: the scene's values. Taking the hole as a point (s0 = 0, no offset) gives the
//! reference's 2.6 m/s, 21 um and 30 degrees (../shared/reference/README.md, "The burst of a
//! bubble cap"): the hole's own size is a third of the near side's run. 45 um lies above the
//! 1-20 um measured on caps at burst (Lhuissier & Villermaux 2012): it is the thickness that
//! gives the video's speed, which the video does not measure otherwise.

use glam::DVec3;
use serde::{Deserialize, Serialize};

mod edge;

use super::{Coupling, FilmModel, FilmNormal, FilmRules, FilmScene, Mechanics, Springs};
use crate::numerics::grid::Neighbours;
use crate::particles::Kind;
use crate::state::State;

/// Parameters of the rim film.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RimFilm {
    /// The thickness `h_film` (m) of the real film. Required. Bubble caps at burst: about
    /// 1e-6 to 2e-5 m.
    pub thickness: f64,
    /// Where and when the hole opens; without it the film stays intact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rupture: Option<Rupture>,
    /// An intact film particle joins the rim when it lies within this distance of a rim
    /// particle, in units of l0 (dimensionless). Default 1.1: just over the lattice's
    /// spacing, so that a rim next to intact film reaches it. The rim also reaches the water
    /// at this distance.
    #[serde(default = "default_sweep_distance")]
    pub sweep_distance: f64,
    /// Kinematic viscosity of the film particles (m^2/s). Default: the water's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<f64>,
    /// Where the intact film meets the water on a floating bubble: `"held"` (default), the
    /// water beside it and the sealed bubble's air at the equilibrium that holds the film
    /// ([`crate::models::pressure::held_film`]); `"free"`, the water's surface there at its
    /// fitted curvature's jump and the air at its own solve's pressure.
    #[serde(default)]
    pub foot: Foot,
}

/// How the intact film's foot meets the water (`film.foot`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Foot {
    /// At the floating cap's equilibrium until the rim reaches it.
    #[default]
    Held,
    /// As any free surface.
    Free,
}

/// The nucleation of the hole (see the module doc).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rupture {
    /// When the hole opens (s).
    pub time: f64,
    /// Angle of the hole's centre from the dome's apex (degrees). Default 0.
    #[serde(default)]
    pub polar_deg: f64,
    /// Angle about the dome's axis, from +x towards +y (degrees). Default 0.
    #[serde(default)]
    pub azimuth_deg: f64,
    /// Radius of the hole (in units of l0, dimensionless). Default 3.
    #[serde(default = "default_hole_radius")]
    pub radius: f64,
}

fn default_sweep_distance() -> f64 {
    1.1
}
fn default_hole_radius() -> f64 {
    3.0
}

impl RimFilm {
    /// A film `thickness` (m) thick that ruptures as `rupture` says, every other key at its
    /// default.
    pub fn new(thickness: f64, rupture: Option<Rupture>) -> Self {
        Self { thickness, rupture, sweep_distance: default_sweep_distance(), viscosity: None, foot: Foot::default() }
    }

    /// Range checks at spacing `l0` (m): `Err((key, message))`.
    pub fn check(&self, l0: f64) -> Result<(), (&'static str, String)> {
        if !(self.thickness > 0.0 && self.thickness < l0) {
            return Err(("thickness", format!("must lie in (0, numerics.l0 = {l0}) (m): the real film is thinner than a particle, got {}", self.thickness)));
        }
        if !(self.sweep_distance >= 1.0 && self.sweep_distance <= 2.0) {
            return Err(("sweep_distance", format!("must lie in [1, 2] (units of l0), got {}", self.sweep_distance)));
        }
        if let Some(nu) = self.viscosity.filter(|nu| !(*nu >= 0.0 && nu.is_finite())) {
            return Err(("viscosity", format!("must be a kinematic viscosity >= 0 (m^2/s), got {nu}")));
        }
        if let Some(r) = &self.rupture {
            if !(r.time >= 0.0 && r.time.is_finite()) {
                return Err(("rupture.time", format!("must be a time >= 0 (s), got {}", r.time)));
            }
            if !(0.0..=90.0).contains(&r.polar_deg) {
                return Err(("rupture.polar_deg", format!("must lie in [0, 90] degrees from the apex, got {}", r.polar_deg)));
            }
            if !r.azimuth_deg.is_finite() {
                return Err(("rupture.azimuth_deg", format!("must be a finite angle (degrees), got {}", r.azimuth_deg)));
            }
            if !(r.radius >= 1.0 && r.radius <= 20.0) {
                return Err(("rupture.radius", format!("must lie in [1, 20] (units of l0), got {}", r.radius)));
            }
        }
        Ok(())
    }
}

/// The rim-film model at one resolution.
#[derive(Debug, Clone)]
pub struct Rim {
    params: RimFilm,
    mechanics: Mechanics,
    sigma: f64,
    l0: f64,
    /// The bubble's centre and radius (m), for a bubble's film.
    bubble: Option<(DVec3, f64)>,
    scene: FilmScene,
}

impl Rim {
    pub fn new(params: &RimFilm, scene: &FilmScene) -> Self {
        let bubble = match scene.normal {
            FilmNormal::Radial(c) => Some((c, scene.radius)),
            _ => None,
        };
        let l0 = scene.l0;
        let mechanics = Mechanics {
            springs: Springs::Tension { force: 0.0 },
            normal: scene.normal,
            film_mass: scene.density * params.thickness * l0 * l0 / scene.layers as f64,
            water_mass: scene.density * l0.powi(3),
            areal_density: scene.density * params.thickness,
        };
        Self { params: params.clone(), mechanics, sigma: scene.sigma, l0, bubble, scene: *scene }
    }

    /// The centre of the hole to nucleate (m).
    fn nucleation_point(&self, r: &Rupture, film_centroid: DVec3) -> DVec3 {
        match (self.mechanics.normal, self.bubble) {
            (FilmNormal::Radial(c), Some((_, radius))) => {
                let (t, p) = (r.polar_deg.to_radians(), r.azimuth_deg.to_radians());
                c + DVec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos()) * radius
            }
            _ => film_centroid,
        }
    }

    /// Opens the hole once its time has come: removes the film within its radius.
    fn nucleate(&self, state: &mut State) -> bool {
        let Some(r) = &self.params.rupture else { return false };
        if state.counters.holes_nucleated > 0 || state.clock.time + 0.5 * state.clock.dt < r.time {
            return false;
        }
        state.counters.holes_nucleated += 1;
        let p = &state.particles;
        let film: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Film).collect();
        let centroid = film.iter().map(|&i| p.position[i]).sum::<DVec3>() / film.len().max(1) as f64;
        let at = self.nucleation_point(r, centroid);
        // On a bubble, the film within the cone of half-angle `radius / R` about the point
        // (every layer of it); on a flat film, within the cylinder of that radius.
        let reach = r.radius * self.l0;
        let n = self.mechanics.normal.at(at).unwrap_or(DVec3::Z);
        let inside = |x: DVec3| match self.bubble {
            Some((c, radius)) => (x - c).angle_between(at - c) < reach / radius,
            None => {
                let d = x - at;
                (d - n * d.dot(n)).length() < reach
            }
        };
        let remove: Vec<bool> = (0..p.len()).map(|i| p.kind[i] == Kind::Film && inside(p.position[i])).collect();
        // The cut's film gathers into the hole's first rim: its mass goes to the film that
        // loses a bond to it, which joins the rim in this step.
        let cut: f64 = (0..p.len()).filter(|&i| remove[i]).map(|i| state.bonds.mass[i]).sum();
        let edge: Vec<bool> = (0..p.len()).filter(|&i| !remove[i]).map(|i| p.kind[i] == Kind::Film && state.bonds.of[i].iter().any(|&(j, _)| remove[j as usize])).collect();
        let removed = state.remove_particles(&remove);
        let share = cut / edge.iter().filter(|&&e| e).count().max(1) as f64;
        for (mass, _) in state.bonds.mass.iter_mut().zip(&edge).filter(|(_, &e)| e) {
            *mass += share;
        }
        state.counters.film_spray += removed as u64;
        removed > 0
    }

    /// The unit normal of the film at `r`.
    fn normal(&self, r: DVec3) -> DVec3 {
        self.mechanics.normal.at(r).unwrap_or(DVec3::Z)
    }
}

/// The neighbour lists after particles were removed: the old ones go first, so that the
/// step never holds two sets.
fn renewed(nb: Neighbours, state: &mut State) -> Neighbours {
    drop(nb);
    state.neighbours()
}

/// A film particle's role in the rim model.
fn is_rim(state: &State, i: usize) -> bool {
    state.particles.kind[i] == Kind::Film && state.bonds.of[i].is_empty()
}

impl FilmModel for Rim {
    fn name(&self) -> &'static str {
        "rim"
    }

    fn summary(&self) -> &'static str {
        "rim-driven thin film (intact film at rest, rim pulled by 2 sigma per length, Culick's momentum balance; sim::film::rim)"
    }

    fn mechanics(&self) -> &Mechanics {
        &self.mechanics
    }

    fn scene(&self) -> &FilmScene {
        &self.scene
    }

    fn coupling(&self) -> Coupling {
        Coupling::Membrane { gather: 0.25 }
    }

    fn break_strain(&self) -> f64 {
        f64::INFINITY
    }

    fn in_hole(&self, state: &State, i: usize) -> bool {
        is_rim(state, i)
    }

    fn real_film(&self) -> bool {
        true
    }

    fn holds_foot(&self) -> bool {
        self.params.foot == Foot::Held
    }

    fn rules(&self, l0: f64, re: f64, beta_n0: f64) -> FilmRules {
        FilmRules { air_distance: 0.0, bond_distance: 0.75 * re, beta_n0, bondless_to_water: false, recruit: false, air_rule: false, contact: l0 }
    }

    /// The rim model's film stage: nucleation, the edge from the film's connectivity, the
    /// sweep (Culick's balance), the rim's arrival at the water, then the accelerations:
    /// the rim's pull `2 sigma L_i` along the film, and for the intact film the
    /// equilibrium that cancels its weight.
    fn stage(&self, state: &mut State, nb: Neighbours) -> (Neighbours, Vec<DVec3>) {
        let mut nb = nb;
        if self.nucleate(state) {
            nb = renewed(nb, state);
        }
        // The film's own neighbour lists serve the join and the sweep: joining moves no
        // particle and changes no kind.
        let film_nb = self.film_reach(state);
        self.join_edge(state, &film_nb);
        if self.sweep(state, &film_nb) > 0 {
            nb = renewed(nb, state);
        }
        if self.gather(state, &nb) > 0 {
            nb = renewed(nb, state);
        }
        if self.reach_water(state, &nb) > 0 {
            nb = renewed(nb, state);
        }
        let a = self.accelerations(state);
        (nb, a)
    }
}
