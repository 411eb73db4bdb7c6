//! TRUSTED. Polynomials in Bernstein form on the parameter domain `τ ∈ [0, 1]`.
//!
//! A tube bound on a segment `[t0, t1]` is `γ(t) = Σ_j c_j · C(d,j) τ^j (1−τ)^(d−j)`
//! with `τ = (t − t0)/(t1 − t0)` (docs/design.md §3.1). Coefficients are [`Interval`]s, so
//! every operation here returns an *enclosure*: for every real polynomial whose
//! coefficients lie in the input intervals, the true result lies in the output.
//! The two facts the checker builds on, argued in `proofs/bernstein.md`:
//!
//! 1. **Hull property**: on `[0, 1]` the polynomial lies between the smallest
//!    and largest coefficient ([`Bernstein::range`]).
//! 2. **Restriction by blossoming**: the Bernstein coefficients of the same
//!    polynomial on a sub-interval `[a, b]` are blossom values
//!    `P(a,…,a, b,…,b)`, computed by de Casteljau steps — only `+ − ×` — so
//!    evaluating them with interval `a`, `b` encloses the true coefficients for
//!    every real `a`, `b` in those intervals ([`Bernstein::restrict`]).
//!
//! Time scaling (the `1/(t1 − t0)` factor of a derivative) is the caller's job:
//! this module only knows `τ`. Plain-`f64` evaluation for the controller is in
//! [`eval_f64`]; it is an untrusted fast path and proves nothing. The
//! monomial basis of other tools' tubes, converted by `import`, is in the
//! untrusted `monomial` file ([`monomial_affine`],
//! [`Bernstein::from_monomial`]): an imported plan is checked as the
//! Bernstein plan it became, so the conversion is the producer's.

use crate::interval::Interval;

mod monomial;
pub use monomial::monomial_affine;

/// Why every operation of this module encloses the exact result
/// (`proofs/bernstein.md`; its example runs as a doc test).
#[doc = include_str!("../../proofs/bernstein.md")]
pub mod proof {}

/// The largest degree tubecert accepts anywhere (plans, synthesis, checks).
/// Bounds the cost of a hostile plan: restriction is `O(d³)`.
pub const MAX_DEGREE: usize = 32;

/// A polynomial in Bernstein form on `[0, 1]` with interval coefficients.
///
/// Invariant: at least one coefficient; degree = number of coefficients − 1.
#[derive(Clone, PartialEq, Debug)]
pub struct Bernstein {
    coeffs: Vec<Interval>,
}

impl Bernstein {
    /// A polynomial from its coefficients.
    ///
    /// # Panics
    /// If `coeffs` is empty.
    pub fn new(coeffs: Vec<Interval>) -> Bernstein {
        assert!(
            !coeffs.is_empty(),
            "a Bernstein polynomial has a coefficient"
        );
        Bernstein { coeffs }
    }

    /// A polynomial from finite `f64` coefficients (each an exact point
    /// interval), or `None` if the slice is empty or holds a non-finite value.
    pub fn from_f64(coeffs: &[f64]) -> Option<Bernstein> {
        if coeffs.is_empty() {
            return None;
        }
        let coeffs = coeffs
            .iter()
            .map(|&c| Interval::try_point(c))
            .collect::<Option<Vec<_>>>()?;
        Some(Bernstein { coeffs })
    }

    /// The constant polynomial `c` (degree 0).
    pub fn constant(c: Interval) -> Bernstein {
        Bernstein { coeffs: vec![c] }
    }

    /// Degree `d` (coefficients − 1).
    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }

    /// The coefficients `c_0 … c_d`.
    pub fn coeffs(&self) -> &[Interval] {
        &self.coeffs
    }

    /// Hull of the coefficients: encloses the polynomial on all of `[0, 1]`.
    pub fn range(&self) -> Interval {
        let mut r = self.coeffs[0];
        for &c in &self.coeffs[1..] {
            // The hull of the coefficients is exact (min/max, no rounding).
            r = r.hull(c);
        }
        r
    }

    /// Value at the start `τ = 0`: exactly `c_0`.
    pub fn first(&self) -> Interval {
        self.coeffs[0]
    }

    /// Value at the end `τ = 1`: exactly `c_d`.
    pub fn last(&self) -> Interval {
        self.coeffs[self.coeffs.len() - 1]
    }

    /// Encloses `p(τ)` for every real `τ` in the interval `tau`, by de Casteljau
    /// in interval arithmetic (valid for `tau` outside `[0, 1]` too).
    pub fn eval(&self, tau: Interval) -> Interval {
        let mut b = self.coeffs.clone();
        de_casteljau_levels(&mut b, tau, self.degree());
        b[0]
    }

    /// Coefficients of the same polynomial on `[a, b]` re-parameterised to
    /// `[0, 1]`, enclosing the exact ones for every real `a ∈ a`, `b ∈ b`.
    ///
    /// Coefficient `k` is the blossom `P(a^(d−k), b^k)`: `k` de Casteljau
    /// levels at `b`, then `d − k` at `a` (the blossom is symmetric, so the
    /// order of the levels does not matter).
    pub fn restrict(&self, a: Interval, b: Interval) -> Bernstein {
        let d = self.degree();
        // `at_b` after `k` levels at `b`: level `k` is one level on its
        // first `d + 2 − k` entries, the operations `k` levels from the
        // coefficients do last, so coefficient `k` gets exactly the
        // operations above (the same bits), the levels at `b` shared
        let (mut at_b, mut w) = (self.coeffs.clone(), self.coeffs.clone());
        let mut out = Vec::with_capacity(d + 1);
        for k in 0..=d {
            if k > 0 {
                de_casteljau_levels(&mut at_b[..d + 2 - k], b, 1);
            }
            let rest = d - k;
            w[..=rest].copy_from_slice(&at_b[..=rest]);
            de_casteljau_levels(&mut w[..=rest], a, rest);
            out.push(w[0]);
        }
        Bernstein { coeffs: out }
    }

    /// The same polynomial written with degree `to ≥ degree()`.
    ///
    /// # Panics
    /// If `to < degree()`.
    pub fn elevate(&self, to: usize) -> Bernstein {
        assert!(to >= self.degree(), "cannot elevate to a lower degree");
        let mut p = self.clone();
        while p.degree() < to {
            p = p.elevate_once();
        }
        p
    }

    fn elevate_once(&self) -> Bernstein {
        let d = self.degree();
        let n = Interval::point((d + 1) as f64);
        let mut out = Vec::with_capacity(d + 2);
        out.push(self.coeffs[0]);
        for j in 1..=d {
            // c'_j = (j·c_{j−1} + (d+1−j)·c_j) / (d+1): small integers are exact
            // point intervals; the interval ops round outward.
            let wj = Interval::point(j as f64);
            let wk = Interval::point((d + 1 - j) as f64);
            let num = wj * self.coeffs[j - 1] + wk * self.coeffs[j];
            out.push(num.checked_div(n).expect("d + 1 > 0"));
        }
        out.push(self.coeffs[d]);
        Bernstein { coeffs: out }
    }

    /// Derivative with respect to `τ`: degree `d − 1` with coefficients
    /// `d·(c_{j+1} − c_j)` (the zero polynomial for `d = 0`). Divide by the
    /// segment length to get the time derivative.
    pub fn derivative(&self) -> Bernstein {
        let d = self.degree();
        if d == 0 {
            return Bernstein::constant(Interval::ZERO);
        }
        let dd = Interval::point(d as f64);
        let coeffs = self.coeffs.windows(2).map(|w| dd * (w[1] - w[0])).collect();
        Bernstein { coeffs }
    }

    /// `self + other`, after elevating both to the larger degree.
    pub fn add(&self, other: &Bernstein) -> Bernstein {
        self.zip_with(other, |a, b| a + b)
    }

    /// `self − other`, after elevating both to the larger degree.
    pub fn sub(&self, other: &Bernstein) -> Bernstein {
        self.zip_with(other, |a, b| a - b)
    }

    /// `self + c`: the Bernstein basis sums to one, so `c` is added to every
    /// coefficient.
    pub fn add_const(&self, c: Interval) -> Bernstein {
        Bernstein {
            coeffs: self.coeffs.iter().map(|&x| x + c).collect(),
        }
    }

    /// `s · self`: every coefficient scaled.
    pub fn scale(&self, s: Interval) -> Bernstein {
        Bernstein {
            coeffs: self.coeffs.iter().map(|&x| s * x).collect(),
        }
    }

    fn zip_with(&self, other: &Bernstein, f: impl Fn(Interval, Interval) -> Interval) -> Bernstein {
        let d = self.degree().max(other.degree());
        let a = self.elevate(d);
        let b = other.elevate(d);
        Bernstein {
            coeffs: a
                .coeffs
                .iter()
                .zip(&b.coeffs)
                .map(|(&x, &y)| f(x, y))
                .collect(),
        }
    }
}

/// Runs `levels` de Casteljau steps at `tau` in place: after it, `w[0..len−levels]`
/// hold the next level's values `(1−τ)·w_j + τ·w_{j+1}`.
fn de_casteljau_levels(w: &mut [Interval], tau: Interval, levels: usize) {
    // 1 − τ in interval arithmetic encloses 1 − τ' for every τ' ∈ τ; treating
    // (1 − τ) and τ as independent only widens the result.
    let one_minus = Interval::ONE - tau;
    let n = w.len();
    for r in 1..=levels {
        for j in 0..n - r {
            w[j] = one_minus * w[j] + tau * w[j + 1];
        }
    }
}

/// Evaluates Bernstein coefficients at `τ` in plain `f64` (de Casteljau).
/// Untrusted: for the controller and the producers, never for a proof.
/// Returns 0 for an empty slice.
pub fn eval_f64(coeffs: &[f64], tau: f64) -> f64 {
    match coeffs.len() {
        0 => 0.0,
        1 => coeffs[0],
        2 => coeffs[0] + (coeffs[1] - coeffs[0]) * tau,
        n if n <= 16 => {
            let mut w = [0.0f64; 16];
            w[..n].copy_from_slice(coeffs);
            de_casteljau_f64(&mut w[..n], tau)
        }
        _ => {
            let mut w = coeffs.to_vec();
            de_casteljau_f64(&mut w, tau)
        }
    }
}

fn de_casteljau_f64(w: &mut [f64], tau: f64) -> f64 {
    let n = w.len();
    let s = 1.0 - tau;
    for r in 1..n {
        for j in 0..n - r {
            w[j] = s * w[j] + tau * w[j + 1];
        }
    }
    w[0]
}

/// Derivative with respect to `τ` of Bernstein coefficients, in plain `f64`
/// (untrusted): coefficients `d·(c_{j+1} − c_j)`.
pub fn derivative_f64(coeffs: &[f64]) -> Vec<f64> {
    let d = coeffs.len().saturating_sub(1);
    if d == 0 {
        return vec![0.0];
    }
    coeffs
        .windows(2)
        .map(|w| d as f64 * (w[1] - w[0]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(c: &[f64]) -> Bernstein {
        Bernstein::from_f64(c).unwrap()
    }

    #[test]
    fn restriction_is_its_definition_bit_for_bit() {
        // coefficient k is k de Casteljau levels at b, then d − k at a, each
        // from the coefficients themselves: the shared levels change no bit
        let bits = |x: Interval| (x.lo().to_bits(), x.hi().to_bits());
        let i = |lo: f64, hi: f64| Interval::new(lo, hi).unwrap();
        for c in [
            &[0.3, -1.2, 2.5, 0.8, 1.1, -0.4][..],
            &[7.0][..],
            &[1e-310, -3.0, 1e300, 0.1][..],
        ] {
            let poly = p(c);
            let d = poly.degree();
            for (a, b) in [
                (i(0.0, 0.0), i(0.5, 0.5)),
                (i(0.25, 0.25), i(0.75, 0.75)),
                (i(0.1, 0.2), i(0.9, 1.0)),
                (i(-0.5, -0.5), i(1.5, 1.5)),
            ] {
                let r = poly.restrict(a, b);
                for k in 0..=d {
                    let mut w = poly.coeffs().to_vec();
                    de_casteljau_levels(&mut w, b, k);
                    de_casteljau_levels(&mut w[..=d - k], a, d - k);
                    assert_eq!(bits(r.coeffs()[k]), bits(w[0]), "{c:?} k = {k}");
                }
            }
        }
    }

    #[test]
    fn endpoints_are_first_and_last_coefficient() {
        let b = p(&[1.0, 5.0, -2.0, 3.0]);
        assert!(b.eval(Interval::ZERO).contains(1.0));
        assert!(b.eval(Interval::ONE).contains(3.0));
        assert_eq!(b.first(), Interval::point(1.0));
        assert_eq!(b.last(), Interval::point(3.0));
    }

    #[test]
    fn linear_polynomial_evaluates_to_interpolation() {
        let b = p(&[2.0, 4.0]);
        let v = b.eval(Interval::point(0.25));
        assert!(v.contains(2.5) && v.width_up() < 1e-14);
    }

    #[test]
    fn restriction_to_whole_domain_is_identity_up_to_rounding() {
        let b = p(&[0.0, 1.0, 3.0, -1.0]);
        let r = b.restrict(Interval::ZERO, Interval::ONE);
        for (x, y) in r.coeffs().iter().zip(b.coeffs()) {
            assert!(x.encloses(*y));
        }
    }

    #[test]
    fn restriction_of_quadratic_matches_hand_computation() {
        // τ² on [0,1] has coefficients [0, 0, 1]; on [0.5, 1] it is
        // (0.5 + 0.5s)² = 0.25 + 0.5 s + 0.25 s²: coefficients [0.25, 0.5, 1].
        let r = p(&[0.0, 0.0, 1.0]).restrict(Interval::point(0.5), Interval::ONE);
        let want = [0.25, 0.5, 1.0];
        for (c, w) in r.coeffs().iter().zip(want) {
            assert!(c.contains(w), "{c:?} should contain {w}");
        }
    }

    #[test]
    fn elevation_keeps_values() {
        let b = p(&[1.0, -2.0, 4.0]);
        let e = b.elevate(5);
        assert_eq!(e.degree(), 5);
        for &t in &[0.0, 0.3, 0.7, 1.0] {
            let x = b.eval(Interval::point(t));
            let y = e.eval(Interval::point(t));
            assert!(x.intersect(y).is_some());
            assert!((x.mid() - y.mid()).abs() < 1e-12);
        }
    }

    #[test]
    fn derivative_of_cubic_hermite_endpoints() {
        // d/dτ at τ=0 is d·(c1 − c0).
        let d = p(&[0.0, 1.0, 1.0, 3.0]).derivative();
        assert!(d.first().contains(3.0));
        assert!(d.last().contains(6.0));
        assert_eq!(p(&[7.0]).derivative().coeffs(), &[Interval::ZERO]);
    }

    #[test]
    fn f64_evaluation_matches_interval_evaluation() {
        let c = [0.3, -1.2, 2.5, 0.8, 1.1, -0.4];
        let b = p(&c);
        for i in 0..=20 {
            let t = i as f64 / 20.0;
            assert!(b.eval(Interval::point(t)).contains(eval_f64(&c, t)));
        }
    }
}
