//! The MPS weight function and the lattice constants `n0` and `lambda`.
//!
//! ```text
//!  w(r)
//!  1 |*                       eq. (7): w(r) = (r/re - 1)^2  for r <= re
//!    |  *                              w(r) = 0             for r >  re
//!    |     *
//!    |         *              finite at r = 0 (w(0) = 1): close particles keep a
//!    |              *  .      finite pressure (the reason the paper chose it)
//!  0 +-------------------*--- r
//!    0                   re
//! ```

/// Weight function of eq. (7), `w(r) = (r/re - 1)^2` inside `re`, zero outside.
/// `r` and `re` in metres; dimensionless result.
#[inline]
pub fn weight(r: f64, re: f64) -> f64 {
    if r >= re {
        0.0
    } else {
        let q = r / re - 1.0;
        q * q
    }
}

/// Which weight function the water's operators use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kernel {
    /// Eq. (7), `(r/re - 1)^2`: finite at r = 0 (the paper's choice).
    #[default]
    Paper,
    /// The classic MPS weight `re/r - 1` (Koshizuka & Oka 1996): infinite at r = 0.
    Classic,
}

impl Kernel {
    /// `w(r)` (dimensionless) for `r`, `re` in metres.
    #[inline]
    pub fn w(self, r: f64, re: f64) -> f64 {
        match self {
            Kernel::Paper => weight(r, re),
            Kernel::Classic => weight_classic(r, re),
        }
    }
}

/// The classic MPS weight `re/r - 1` inside `re` (infinite at r = 0), zero outside.
#[inline]
pub fn weight_classic(r: f64, re: f64) -> f64 {
    if r >= re { 0.0 } else { re / r - 1.0 }
}

/// [`lattice_constants`] for either weight function.
pub fn lattice_constants_for(kernel: Kernel, l0: f64, re: f64, dim: usize) -> (f64, f64) {
    let reach = (re / l0).ceil() as i64 + 1;
    let (mut n0, mut r2w) = (0.0, 0.0);
    let zr = if dim == 3 { reach } else { 0 };
    for ix in -reach..=reach {
        for iy in -reach..=reach {
            for iz in -zr..=zr {
                if ix == 0 && iy == 0 && iz == 0 {
                    continue;
                }
                let r2 = ((ix * ix + iy * iy + iz * iz) as f64) * l0 * l0;
                let w = kernel.w(r2.sqrt(), re);
                n0 += w;
                r2w += r2 * w;
            }
        }
    }
    (n0, r2w / n0)
}

/// `n0` (eq. 8 at an interior particle) and `lambda` (m^2) of the Laplacian model, summed
/// over a perfect cubic (3D) or square (2D) lattice of spacing `l0` (m) around a particle at
/// the origin, the particle itself excluded.
///
/// `lambda = sum r^2 w(r) / sum w(r)` (Koshizuka & Oka 1996).
pub fn lattice_constants(l0: f64, re: f64, dim: usize) -> (f64, f64) {
    lattice_constants_for(Kernel::Paper, l0, re, dim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_is_one_at_zero_and_vanishes_at_re() {
        assert_eq!(weight(0.0, 2.0), 1.0);
        assert_eq!(weight(2.0, 2.0), 0.0);
        assert_eq!(weight(3.0, 2.0), 0.0);
        assert!((weight(1.0, 2.0) - 0.25).abs() < 1e-15);
    }

    /// Hand count at re = 3.1 l0 in 3D: shells of squared distance 1..9 l0^2 lie inside
    /// (sqrt(9) = 3 < 3.1, sqrt(10) > 3.1). Shell multiplicities on Z^3:
    /// |r|^2 = 1:6, 2:12, 3:8, 4:6, 5:24, 6:24, 8:12, 9:30 (7 is not a sum of three squares).
    #[test]
    fn n0_and_lambda_match_hand_sum_in_3d() {
        let re = 3.1;
        let shells = [(1.0, 6.0), (2.0, 12.0), (3.0, 8.0), (4.0, 6.0), (5.0, 24.0),
                      (6.0, 24.0), (8.0, 12.0), (9.0, 30.0)];
        let (mut n0, mut r2w) = (0.0f64, 0.0f64);
        for (r2, m) in shells {
            let w = (f64::sqrt(r2) / re - 1.0).powi(2);
            n0 += m * w;
            r2w += m * r2 * w;
        }
        let (n, lambda) = lattice_constants(1.0, re, 3);
        assert!((n - n0).abs() < 1e-12, "n0 {n} vs hand {n0}");
        assert!((lambda - r2w / n0).abs() < 1e-12);
        // The values quoted in ../shared/reference (n0 = 11.659, lambda = 2.935 l0^2).
        assert!((n - 11.659).abs() < 5e-3, "n0 = {n}");
        assert!((lambda - 2.935).abs() < 5e-3, "lambda = {lambda}");
    }

    #[test]
    fn lattice_constants_scale_with_l0() {
        let (n_a, l_a) = lattice_constants(1.0, 3.1, 3);
        let (n_b, l_b) = lattice_constants(1e-3, 3.1e-3, 3);
        assert!((n_a - n_b).abs() < 1e-9);
        assert!((l_a * 1e-6 - l_b).abs() < 1e-15);
    }
}
