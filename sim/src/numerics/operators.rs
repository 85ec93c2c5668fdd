//! The MPS differential operators (Koshizuka & Oka 1996) as plain functions over slices.
//! Every function computes one value per particle from its neighbour list and is
//! parallel over particles, with no shared writes.

use glam::{DMat3, DVec3};
use rayon::prelude::*;

use crate::numerics::grid::Neighbours;
use crate::numerics::kernel::Kernel;
use crate::particles::Kind;

/// Constants of the operators for one resolution.
#[derive(Debug, Clone, Copy)]
pub struct Operators {
    /// Spatial dimension `d`.
    pub dim: usize,
    /// Influence radius `re` (m).
    pub re: f64,
    /// Number density of an interior lattice particle (eq. 8), dimensionless.
    pub n0: f64,
    /// `lambda` of the Laplacian model (m^2).
    pub lambda: f64,
    /// The weight function (eq. 7 unless a stability study asks for the classic one).
    pub kernel: Kernel,
}

impl Operators {
    /// Eq. (8): `n_i = sum_{j != i} w(|r_j - r_i|)`, over the neighbours `j` for which
    /// `counts(kind_i, kind_j)` holds.
    pub fn number_density(&self, nb: &Neighbours, kind: &[Kind], counts: impl Fn(Kind, Kind) -> bool + Sync) -> Vec<f64> {
        (0..nb.len())
            .into_par_iter()
            .map(|i| {
                let (idx, dist) = nb.of(i);
                idx.iter()
                    .zip(dist)
                    .filter(|(&j, _)| counts(kind[i], kind[j as usize]))
                    .map(|(_, &r)| self.kernel.w(r, self.re))
                    .sum()
            })
            .collect()
    }

    /// Laplacian `lap u_i = 2d/(lambda n0) sum_j (u_j - u_i) w_ij` of a vector field, at
    /// the particles where `active(kind)` holds (zero elsewhere), over the neighbours for
    /// which `counts(kind_i, kind_j)` holds.
    pub fn laplacian(
        &self,
        nb: &Neighbours,
        kind: &[Kind],
        u: &[DVec3],
        active: impl Fn(Kind) -> bool + Sync,
        counts: impl Fn(Kind, Kind) -> bool + Sync,
    ) -> Vec<DVec3> {
        let c = 2.0 * self.dim as f64 / (self.lambda * self.n0);
        (0..u.len())
            .into_par_iter()
            .map(|i| {
                if !active(kind[i]) {
                    return DVec3::ZERO;
                }
                let (idx, dist) = nb.of(i);
                let mut s = DVec3::ZERO;
                for (&j, &r) in idx.iter().zip(dist) {
                    if counts(kind[i], kind[j as usize]) {
                        s += (u[j as usize] - u[i]) * self.kernel.w(r, self.re);
                    }
                }
                s * c
            })
            .collect()
    }

    /// Divergence `div u_i = d/n0 sum_j (u_j - u_i).(r_j - r_i)/|r_ij|^2 w_ij` at every
    /// particle. Dummy wall layers and air are left out of the sum (this is the water's
    /// divergence).
    pub fn divergence(&self, nb: &Neighbours, kind: &[Kind], r: &[DVec3], u: &[DVec3]) -> Vec<f64> {
        self.divergence_over(nb, kind, r, u, |k| matches!(k, Kind::Dummy | Kind::Air))
    }

    /// [`Operators::divergence`] with the neighbours left out chosen by `skip` (the
    /// mirrored walls leave every wall layer out: [`crate::models::wall_pressure`]).
    pub fn divergence_over(&self, nb: &Neighbours, kind: &[Kind], r: &[DVec3], u: &[DVec3], skip: impl Fn(Kind) -> bool + Sync) -> Vec<f64> {
        (0..u.len()).into_par_iter().map(|i| self.divergence_of(nb, kind, r, u, i, &skip)).collect()
    }

    /// [`Operators::divergence_over`] at the particles `at` alone, in their order (the rows
    /// of a system: the walls' divergence is not wanted).
    pub fn divergence_at(&self, nb: &Neighbours, kind: &[Kind], r: &[DVec3], u: &[DVec3], at: &[u32], skip: impl Fn(Kind) -> bool + Sync) -> Vec<f64> {
        at.par_iter().map(|&i| self.divergence_of(nb, kind, r, u, i as usize, &skip)).collect()
    }

    /// The divergence at particle `i`, the neighbours of kinds `skip` left out.
    fn divergence_of(&self, nb: &Neighbours, kind: &[Kind], r: &[DVec3], u: &[DVec3], i: usize, skip: &impl Fn(Kind) -> bool) -> f64 {
        let (idx, dist) = nb.of(i);
        let mut s = 0.0;
        for (&j, &d) in idx.iter().zip(dist) {
            let j = j as usize;
            if skip(kind[j]) || d == 0.0 {
                continue;
            }
            s += (u[j] - u[i]).dot(r[j] - r[i]) / (d * d) * self.kernel.w(d, self.re);
        }
        s * (self.dim as f64 / self.n0)
    }

    /// Pressure gradient `grad P_i = d/n0 sum_j (P_j - P^_i)(r_j - r_i)/|r_ij|^2 w_ij` with
    /// `P^_i` the least pressure among `i` and its neighbours (the usual subtraction that
    /// keeps the force between particles repulsive), at the particles where `active(kind)`
    /// holds. Dummy wall layers carry no pressure and are left out, and so is air: this is
    /// the water's gradient (the air's is in [`crate::models::air`]).
    pub fn pressure_gradient(
        &self,
        nb: &Neighbours,
        kind: &[Kind],
        r: &[DVec3],
        p: &[f64],
        active: impl Fn(Kind) -> bool + Sync,
    ) -> Vec<DVec3> {
        self.pressure_gradient_over(nb, kind, r, p, active, |k| matches!(k, Kind::Dummy | Kind::Air))
    }

    /// [`Operators::pressure_gradient`] with the neighbours left out chosen by `skip`
    /// (the single-stage solve of a stability study counts the air too).
    pub fn pressure_gradient_over(
        &self,
        nb: &Neighbours,
        kind: &[Kind],
        r: &[DVec3],
        p: &[f64],
        active: impl Fn(Kind) -> bool + Sync,
        skip: impl Fn(Kind) -> bool + Sync,
    ) -> Vec<DVec3> {
        self.pressure_gradient_seen(nb, kind, r, p, active, |_, j| (!skip(kind[j])).then(|| p[j]), |_| false)
    }

    /// The pressure gradient with the neighbours' pressures given pair by pair: `seen(i, j)`
    /// is `P_j` as particle `i` sees its neighbour `j`, or `None` for a neighbour left out
    /// (the mirrored walls give each pair its own wall pressure: [`crate::models::wall_pressure`]).
    /// Where `correct_at(i)` holds, the gradient is the corrected one ([`corrected`]) on
    /// `P_i` itself.
    #[allow(clippy::too_many_arguments)]
    pub fn pressure_gradient_seen(
        &self,
        nb: &Neighbours,
        kind: &[Kind],
        r: &[DVec3],
        p: &[f64],
        active: impl Fn(Kind) -> bool + Sync,
        seen: impl Fn(usize, usize) -> Option<f64> + Sync,
        correct_at: impl Fn(usize) -> bool + Sync,
    ) -> Vec<DVec3> {
        let c = self.dim as f64 / self.n0;
        (0..r.len())
            .into_par_iter()
            .map_init(Vec::new, |pressures: &mut Vec<Option<f64>>, i| {
                if !active(kind[i]) {
                    return DVec3::ZERO;
                }
                let (idx, dist) = nb.of(i);
                let correct = correct_at(i);
                // Each neighbour's pressure as `i` sees it, found once for both passes.
                pressures.clear();
                pressures.extend(idx.iter().map(|&j| seen(i, j as usize)));
                // The corrected gradient takes the particle's own pressure as its reference:
                // a one-sided neighbourhood pushes nothing out.
                let reference = if correct { p[i] } else { pressures.iter().flatten().fold(p[i], |a, &b| a.min(b)) };
                let mut g = DVec3::ZERO;
                let mut m = DMat3::ZERO;
                for ((&j, &d), pj) in idx.iter().zip(dist).zip(pressures.iter()) {
                    let j = j as usize;
                    if d == 0.0 {
                        continue;
                    }
                    if let Some(pj) = *pj {
                        let rij = r[j] - r[i];
                        let w = self.kernel.w(d, self.re) / (d * d);
                        g += rij * ((pj - reference) * w);
                        if correct {
                            m += outer(rij, w);
                        }
                    }
                }
                match correct.then(|| corrected(m, g)).flatten() {
                    Some(gc) => gc,
                    None => g * c,
                }
            })
            .collect()
    }
}

/// `w r r^T`, a term of the corrective matrix.
pub fn outer(r: DVec3, w: f64) -> DMat3 {
    DMat3::from_cols(r * (r.x * w), r * (r.y * w), r * (r.z * w))
}

/// The corrected gradient `M^-1 g` of Khayyer & Gotoh (2011), J. Comput. Phys. 230:3093,
/// doi 10.1016/j.jcp.2011.01.009, from `M = sum_j w_ij r_ij r_ij^T / |r_ij|^2` and `g = sum_j
/// w_ij (P_j - P_i) r_ij / |r_ij|^2`: exact for a linear field in a one-sided
/// neighbourhood; `None` where `M` is near singular (neighbours on a plane or a line).
pub fn corrected(m: DMat3, g: DVec3) -> Option<DVec3> {
    let trace = m.x_axis.x + m.y_axis.y + m.z_axis.z;
    (trace > 0.0 && m.determinant() > 1e-3 * trace.powi(3)).then(|| m.inverse() * g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numerics::kernel::lattice_constants;

    /// A cubic lattice of `m^3` particles of spacing `l0` around the origin.
    fn lattice(m: i64, l0: f64) -> Vec<DVec3> {
        let h = m / 2;
        let mut v = Vec::new();
        for k in -h..=h {
            for j in -h..=h {
                for i in -h..=h {
                    v.push(DVec3::new(i as f64, j as f64, k as f64) * l0);
                }
            }
        }
        v
    }

    fn ops(l0: f64) -> Operators {
        let re = 3.1 * l0;
        let (n0, lambda) = lattice_constants(l0, re, 3);
        Operators { dim: 3, re, n0, lambda, kernel: Kernel::Paper }
    }

    fn centre(pts: &[DVec3]) -> usize {
        pts.iter().position(|p| p.length() < 1e-12).unwrap()
    }

    #[test]
    fn number_density_of_interior_lattice_particle_is_n0() {
        let l0 = 0.01;
        let pts = lattice(9, l0);
        let nb = Neighbours::build(&pts, 3.1 * l0, |_| true);
        let op = ops(l0);
        let kind = vec![Kind::Water; pts.len()];
        let n = op.number_density(&nb, &kind, |_, _| true);
        assert!((n[centre(&pts)] - op.n0).abs() < 1e-12);
    }

    /// The MPS Laplacian is exact for quadratics on a lattice: lap(|r|^2) = 2d = 6 in 3D,
    /// because 2d/(lambda n0) sum r^2 w = 2d by lambda's definition.
    #[test]
    fn laplacian_of_quadratic_is_exact() {
        let l0 = 0.01;
        let pts = lattice(9, l0);
        let nb = Neighbours::build(&pts, 3.1 * l0, |_| true);
        let op = ops(l0);
        let kind = vec![Kind::Water; pts.len()];
        let u: Vec<DVec3> = pts.iter().map(|p| DVec3::new(p.length_squared(), 3.0 * p.x * p.x, 0.0)).collect();
        let lap = op.laplacian(&nb, &kind, &u, |_| true, |_, _| true);
        let c = lap[centre(&pts)];
        assert!((c.x - 6.0).abs() < 1e-9, "lap |r|^2 = {}", c.x);
        // lap(3 x^2) = 6; the MPS model spreads it isotropically: 2d/(lambda n0) sum 3 x^2 w
        // = 6 * (sum x^2 w)/(sum r^2 w) * d = 6 on a cubic lattice.
        assert!((c.y - 6.0).abs() < 1e-9, "lap 3x^2 = {}", c.y);
    }

    /// The gradient and divergence of linear fields on a lattice are exact. The minimum
    /// subtraction P^_i is a constant shift, and a constant drops out because
    /// sum r_ij/|r_ij|^2 w_ij = 0 on a symmetric lattice.
    #[test]
    fn gradient_of_linear_field_is_exact() {
        let l0 = 0.01;
        let pts = lattice(9, l0);
        let nb = Neighbours::build(&pts, 3.1 * l0, |_| true);
        let op = ops(l0);
        let kind = vec![Kind::Water; pts.len()];
        let a = DVec3::new(3.0, -2.0, 0.5);
        let p: Vec<f64> = pts.iter().map(|r| 100.0 + a.dot(*r)).collect();
        let i = centre(&pts);
        let g = op.pressure_gradient(&nb, &kind, &pts, &p, |_| true)[i];
        // d/n0 * sum (r r^T / |r|^2) w = d/n0 * (n0/d) I = I on a cubic lattice.
        assert!((g - a).length() < 1e-9 * a.length(), "grad = {g}");
        let u: Vec<DVec3> = pts.iter().map(|r| *r * 2.0).collect();
        let div = op.divergence(&nb, &kind, &pts, &u)[i];
        assert!((div - 6.0).abs() < 1e-9, "div 2r = {div}");
    }
}
