//! UNTRUSTED. The input-gain bounds of a dynamics model, for the
//! controller's side conditions (`check::side`), the quality figures and
//! the loaders' rule that `B + Bᵀ` is positive definite: plain floating
//! point (eigenvalues, cosines), never read by a trusted decision
//! (proofs/soundness.md §6, §8).

use super::model::Dynamics;

impl Dynamics {
    /// The input-gain bounds `(g_min, g_max)` the side conditions use: the
    /// smallest and largest factor by which a unit input moves the state along
    /// its own axis (for `linear`, from the eigenvalues of `(B + Bᵀ)/2` and the
    /// norm of `B`).
    pub fn gain_bounds(&self) -> (f64, f64) {
        match self {
            Dynamics::SingleIntegrator { gain_min, gain_max } => (*gain_min, *gain_max),
            Dynamics::Omni { heading_band } => {
                let m = heading_band[0].abs().max(heading_band[1].abs());
                (m.cos(), std::f64::consts::SQRT_2)
            }
            Dynamics::Linear { b, .. } => {
                let n = b.len();
                let mut sym = vec![vec![0.0; n]; n];
                for i in 0..n {
                    for j in 0..n {
                        // Halves first: `b[i][j] + b[j][i]` may overflow.
                        sym[i][j] = 0.5 * b[i][j] + 0.5 * b[j][i];
                    }
                }
                let lmin = min_eigenvalue_sym(&sym);
                // Frobenius norm, scaled so that squaring cannot overflow.
                let scale = b.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
                let norm = if scale > 0.0 {
                    scale
                        * b.iter()
                            .flatten()
                            .map(|x| (x / scale) * (x / scale))
                            .sum::<f64>()
                            .sqrt()
                } else {
                    0.0
                };
                (lmin, norm)
            }
        }
    }
}

/// Smallest eigenvalue of a small symmetric matrix (untrusted, `f64`); NaN if
/// an entry is not finite or the iteration does not converge.
pub(super) fn min_eigenvalue_sym(m: &[Vec<f64>]) -> f64 {
    let n = m.len();
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    let mat = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]);
    match nalgebra::SymmetricEigen::try_new(mat, f64::EPSILON, 10_000) {
        // `fold` with `f64::min` would skip a NaN eigenvalue.
        Some(eig) => eig.eigenvalues.iter().copied().fold(f64::INFINITY, |m, x| {
            if x.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.min(x)
            }
        }),
        None => f64::NAN,
    }
}
