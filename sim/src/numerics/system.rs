//! Laplacian-type linear systems over a set of particles, assembled in one place for every
//! implicit solve of the step: the water's pressure Poisson equation (eq. 9), the air's
//! Helmholtz equation (eq. 10), the single-stage PPE of a stability study and the
//! backward-Euler viscosity.
//!
//! Each is the MPS Laplacian `lap x_i = 2d/(lambda n0) sum_j (x_j - x_i) w_ij` with a
//! term of its own on the diagonal. Row `r`, particle `i`, reads
//!
//! ```text
//!   d_i x_i  +  sum_j c w_ij (x_i - x_j)  =  b_i  +  sum_{j known} c w_ij x_j
//!   ^ own term    ^ -lap x_i, over the pairs the system counts
//! ```
//!
//! A neighbour with a row of its own is an unknown (`-c w_ij` off the diagonal); one
//! without is known: with known values (the Dirichlet pressures of the water's PPE) it
//! moves to the right-hand side, otherwise its value is zero (a free surface). The matrix
//! is symmetric whenever the pair weights are, and positive definite with a positive own
//! term or a Dirichlet neighbour in every connected piece.

use crate::numerics::grid::Neighbours;
use crate::numerics::ppe::{self, Csr};

/// The rows of a system over the particles marked `unknown`: the particle of each row and
/// each particle's row (`u32::MAX` for none).
#[derive(Debug, Clone)]
pub struct Rows {
    pub of: Vec<u32>,
    pub index: Vec<u32>,
}

impl Rows {
    pub fn new(unknown: &[bool]) -> Self {
        let of: Vec<u32> = (0..unknown.len() as u32).filter(|&i| unknown[i as usize]).collect();
        let mut index = vec![u32::MAX; unknown.len()];
        for (r, &i) in of.iter().enumerate() {
            index[i as usize] = r as u32;
        }
        Self { of, index }
    }

    pub fn len(&self) -> usize {
        self.of.len()
    }

    pub fn is_empty(&self) -> bool {
        self.of.is_empty()
    }

    /// The values of `field` at the rows' particles (a warm start).
    pub fn gather(&self, field: &[f64]) -> Vec<f64> {
        self.of.iter().map(|&i| field[i as usize]).collect()
    }
}

/// One Laplacian-type system: how its pairs are weighted, its own diagonal term and its
/// right-hand side.
pub struct Laplacian<'a, W, D, B> {
    pub rows: &'a Rows,
    /// `c w_ij` of the pair (particle `i`, neighbour `j` at listed distance `d`, m), or
    /// `None` for a pair the system does not count.
    pub pair: W,
    /// The own term `d_i` of particle `i`.
    pub own: D,
    /// `b_i` of row `r`, particle `i`.
    pub rhs: B,
    /// Values of the known neighbours, moved to the right-hand side; `None`: zero.
    pub known: Option<&'a [f64]>,
}

impl<W, D, B> Laplacian<'_, W, D, B>
where
    W: Fn(usize, usize, f64) -> Option<f64> + Sync,
    D: Fn(usize) -> f64 + Sync,
    B: Fn(usize, usize) -> f64 + Sync,
{
    /// The matrix and right-hand side, rows in parallel (see [`ppe::assemble`]).
    pub fn assemble(&self, nb: &Neighbours) -> (Csr, Vec<f64>) {
        let index = &self.rows.index;
        ppe::assemble(self.rows.len(), |r, cols, vals| {
            let i = self.rows.of[r] as usize;
            let (idx, dist) = nb.of(i);
            let mut diag = (self.own)(i);
            let mut moved = 0.0;
            for (&j, &d) in idx.iter().zip(dist) {
                let j = j as usize;
                let Some(w) = (self.pair)(i, j, d) else { continue };
                diag += w;
                if index[j] != u32::MAX {
                    cols.push(index[j]);
                    vals.push(-w as f32);
                } else if let Some(known) = self.known {
                    moved += w * known[j];
                }
            }
            cols.push(r as u32);
            vals.push(diag as f32);
            match self.known {
                Some(_) => (self.rhs)(r, i) + moved,
                None => (self.rhs)(r, i),
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// Three particles in a row, the middle one unknown: its row is `(d + 2w) x = b + w x_0
    /// + w x_2` with the ends known, and with no known values the ends drop out of `b`.
    #[test]
    fn known_neighbours_move_to_the_right_hand_side() {
        let r = vec![DVec3::ZERO, DVec3::X, DVec3::X * 2.0];
        let nb = Neighbours::build(&r, 1.5, |_| true);
        let rows = Rows::new(&[false, true, false]);
        let known = [3.0, 0.0, 5.0];
        let sys = Laplacian { rows: &rows, pair: |_, _, _| Some(2.0), own: |_| 1.0, rhs: |_, _| 7.0, known: Some(&known[..]) };
        let (m, b) = sys.assemble(&nb);
        assert_eq!(m.rows(), 1);
        assert_eq!(m.row(0), (&[0u32][..], &[5.0f32][..]));
        assert_eq!(b, vec![7.0 + 2.0 * 3.0 + 2.0 * 5.0]);
        let sys = Laplacian { known: None, ..sys };
        assert_eq!(sys.assemble(&nb).1, vec![7.0]);
    }
}
