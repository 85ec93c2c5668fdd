//! Particle state: one struct of arrays.

use glam::DVec3;

/// Particle kinds, with the numeric codes written to frames (the paper's colour classes,
/// Fig. 2-3). `Dummy` is the outer wall layers: they complete the number density near
/// walls but carry no pressure; frames write them as `Wall`.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Kind {
    /// Interior water, `n_i >= beta n0` (eq. 3).
    Water = 0,
    /// Free-surface water, `n_i < beta n0` (eq. 3): Dirichlet `P = 0` in the PPE.
    Surface = 1,
    /// Film water between the atmosphere and the bubble's air.
    Film = 2,
    /// Air inside the bubble.
    Air = 3,
    /// Wall particles that take part in the pressure solve.
    Wall = 4,
    /// Outer wall layers: number density only.
    Dummy = 5,
}

impl Kind {
    /// Names of the frame codes 0..=4, in code order (the `kind_names` attribute).
    pub const FRAME_NAMES: [&'static str; 5] = ["water", "free_surface", "film", "air", "wall"];

    /// The kind of internal code `c` (`Kind as u8`), as saved in checkpoints.
    pub fn from_code(c: u8) -> Option<Kind> {
        Some(match c {
            0 => Kind::Water,
            1 => Kind::Surface,
            2 => Kind::Film,
            3 => Kind::Air,
            4 => Kind::Wall,
            5 => Kind::Dummy,
            _ => return None,
        })
    }

    /// The code written to frames (dummy wall layers are written as wall).
    pub fn frame_code(self) -> u8 {
        match self {
            Kind::Dummy => Kind::Wall as u8,
            k => k as u8,
        }
    }

    /// Water that moves: interior, free surface or film.
    #[inline]
    pub fn is_water(self) -> bool {
        matches!(self, Kind::Water | Kind::Surface | Kind::Film)
    }

    /// Fixed boundary particles.
    #[inline]
    pub fn is_boundary(self) -> bool {
        matches!(self, Kind::Wall | Kind::Dummy)
    }
}

/// The state of every particle. Index `i` is the particle's slot; `id[i]` is its stable
/// identity across frames.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Position (m).
    pub position: Vec<DVec3>,
    /// Velocity (m/s).
    pub velocity: Vec<DVec3>,
    /// Pressure (Pa, gauge: 0 at the free surface).
    pub pressure: Vec<f64>,
    pub kind: Vec<Kind>,
    pub id: Vec<u32>,
}

/// Keeps the entries of `v` marked in `keep`, in order (entries past `keep`'s end are kept):
/// the one compaction of every per-particle (and per-drop) array.
pub(crate) fn retain<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut k = keep.iter();
    v.retain(|_| *k.next().unwrap_or(&true));
}

impl Particles {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Appends a particle at rest with zero pressure; its id is its slot.
    pub fn push(&mut self, position: DVec3, kind: Kind) {
        self.id.push(self.position.len() as u32);
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.pressure.push(0.0);
        self.kind.push(kind);
    }

    /// Keeps the particles marked `keep`, in order.
    pub fn retain(&mut self, keep: &[bool]) {
        retain(&mut self.position, keep);
        retain(&mut self.velocity, keep);
        retain(&mut self.pressure, keep);
        retain(&mut self.kind, keep);
        retain(&mut self.id, keep);
    }

    /// Number of particles of each frame code 0..=4.
    pub fn count_by_frame_code(&self) -> [usize; 5] {
        let mut c = [0; 5];
        for k in &self.kind {
            c[k.frame_code() as usize] += 1;
        }
        c
    }
}
