//! UNTRUSTED. The monomial basis of other tools' polynomial tubes, as
//! `import` converts it into Bernstein form, enclosed in interval
//! arithmetic: the import's claim (the plan encloses the tool's tubes),
//! not the certificate's. An imported plan is checked as the Bernstein plan
//! it became, so no trusted file names this one.

use super::{Bernstein, MAX_DEGREE};
use crate::interval::Interval;

/// The binomial coefficient `C(n, k)` as an exact double (`n ≤ MAX_DEGREE`,
/// so every value is below `2^53` and the Pascal sums are exact).
fn binomial(n: usize, k: usize) -> f64 {
    if k > n {
        return 0.0;
    }
    let k = k.min(n - k);
    let mut row = vec![0u64; k + 1];
    row[0] = 1;
    for i in 1..=n {
        for j in (1..=k.min(i)).rev() {
            row[j] += row[j - 1];
        }
    }
    row[k] as f64
}

/// The coefficients `a_k` of `p(t0 + h·τ) = Σ_k a_k τ^k`, where `p(t) = Σ_j
/// c_j t^j` (monomial basis), enclosed in interval arithmetic:
/// `a_k = h^k · Σ_{j ≥ k} C(j, k) · c_j · t0^{j−k}` (binomial expansion of
/// `(t0 + hτ)^j`). For every real `c'_j ∈ c_j`, `t0' ∈ t0`, `h' ∈ h`, the
/// exact coefficients lie in the results. `h = 1, t0 = 0` returns `c`.
pub fn monomial_affine(c: &[Interval], t0: Interval, h: Interval) -> Vec<Interval> {
    let n = c.len();
    // powers t0^0..t0^(n-1) and h^0..h^(n-1), each an enclosure
    let mut t0_pow = Vec::with_capacity(n);
    let mut h_pow = Vec::with_capacity(n);
    let (mut tp, mut hp) = (Interval::ONE, Interval::ONE);
    for _ in 0..n {
        t0_pow.push(tp);
        h_pow.push(hp);
        tp = tp * t0;
        hp = hp * h;
    }
    (0..n)
        .map(|k| {
            let mut sum = Interval::ZERO;
            for j in k..n {
                sum += Interval::point(binomial(j, k)) * c[j] * t0_pow[j - k];
            }
            h_pow[k] * sum
        })
        .collect()
}

impl Bernstein {
    /// The Bernstein form (degree `n = a.len() − 1`) of the monomial-basis
    /// polynomial `Σ_k a_k τ^k` on `[0, 1]`, enclosed: `b_i = Σ_{k ≤ i}
    /// C(i, k)/C(n, k) · a_k`, from `τ^k = Σ_{i ≥ k} C(i, k)/C(n, k) ·
    /// B_{i,n}(τ)`. The ratios are exact quotients of exact doubles, enclosed
    /// by outward-rounded division. `None` for an empty slice or a degree
    /// above [`MAX_DEGREE`].
    pub fn from_monomial(a: &[Interval]) -> Option<Bernstein> {
        if a.is_empty() || a.len() > MAX_DEGREE + 1 {
            return None;
        }
        let n = a.len() - 1;
        let coeffs = (0..=n)
            .map(|i| {
                let mut b = Interval::ZERO;
                for (k, &ak) in a.iter().enumerate().take(i + 1) {
                    let ratio = Interval::point(binomial(i, k))
                        .checked_div(Interval::point(binomial(n, k)))
                        .expect("C(n, k) > 0");
                    b += ratio * ak;
                }
                b
            })
            .collect();
        Some(Bernstein::new(coeffs))
    }
}
