//! Free-surface detection (eq. 3): water whose number density is below `beta n0` is on
//! the free surface, where the pressure is the atmosphere's (a Dirichlet condition of the
//! pressure Poisson equation).

use rayon::prelude::*;

use crate::particles::Kind;

/// Neighbours a water particle interacts with: everything but air (the paper's stage 1
/// of the pressure step ignores the air).
pub fn water_sees(_: Kind, j: Kind) -> bool {
    j != Kind::Air
}

/// Eq. (3) at number densities `n` (counted as the caller chooses): water below
/// `beta_n0` is free surface, the rest interior; other kinds are left as they are.
pub fn classify(kind: &mut [Kind], n: &[f64], beta_n0: f64) {
    kind.par_iter_mut().zip(n).for_each(|(k, &n)| {
        if matches!(*k, Kind::Water | Kind::Surface) {
            *k = if n < beta_n0 { Kind::Surface } else { Kind::Water };
        }
    });
}
