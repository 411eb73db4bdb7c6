//! Exact-rational property test of the monomial → Bernstein conversion used
//! by `tubecert import` (`poly::monomial_affine` + `Bernstein::from_monomial`):
//! for random monomial coefficients, origins `t0` and lengths `h`, the exact
//! Bernstein coefficients of `τ ↦ p(t0 + h·τ)` lie in the computed intervals.
//!
//! The reference is independent of the code under test: it expands
//! `p(t0 + hτ)` into powers of τ by repeated exact multiplication of
//! polynomials (no binomial formula), converts with the textbook identity
//! `τ^k = Σ_{i ≥ k} C(i,k)/C(n,k) B_{i,n}` computed in rationals, and checks
//! the identity itself by evaluating both forms at rational τ.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Zero};
use proptest::prelude::*;
use tubecert::interval::Interval;
use tubecert::poly::{monomial_affine, Bernstein};

type Q = BigRational;

fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

fn binom(n: usize, k: usize) -> Q {
    let mut r = Q::one();
    for j in 0..k {
        r = r * Q::from_integer(BigInt::from(n - j)) / Q::from_integer(BigInt::from(j + 1));
    }
    r
}

/// Coefficients in powers of τ of `Σ c_j (t0 + hτ)^j`, by exact products.
fn affine_exact(c: &[Q], t0: &Q, h: &Q) -> Vec<Q> {
    let n = c.len();
    let mut out = vec![Q::zero(); n];
    let mut power = vec![Q::one()]; // (t0 + hτ)^0
    for cj in c {
        for (k, pk) in power.iter().enumerate() {
            out[k] += cj * pk;
        }
        // power *= (t0 + hτ)
        let mut next = vec![Q::zero(); power.len() + 1];
        for (k, pk) in power.iter().enumerate() {
            next[k] += pk * t0;
            next[k + 1] += pk * h;
        }
        power = next;
    }
    out
}

fn to_bernstein_exact(a: &[Q]) -> Vec<Q> {
    let n = a.len() - 1;
    (0..=n)
        .map(|i| (0..=i).fold(Q::zero(), |s, k| s + binom(i, k) / binom(n, k) * &a[k]))
        .collect()
}

fn eval_power(a: &[Q], tau: &Q) -> Q {
    a.iter().rev().fold(Q::zero(), |s, x| s * tau + x)
}

fn eval_bernstein(b: &[Q], tau: &Q) -> Q {
    let n = b.len() - 1;
    let one_minus = Q::one() - tau;
    let mut s = Q::zero();
    for (i, bi) in b.iter().enumerate() {
        let mut term = binom(n, i) * bi;
        for _ in 0..i {
            term *= tau;
        }
        for _ in 0..n - i {
            term *= &one_minus;
        }
        s += term;
    }
    s
}

fn holds(r: Interval, v: &Q) -> bool {
    r.lo().is_finite() && r.hi().is_finite() && q(r.lo()) <= *v && *v <= q(r.hi())
}

fn coeff() -> impl Strategy<Value = f64> {
    prop_oneof![
        -100.0f64..100.0,
        (-1e6f64..1e6),
        (-1e-6f64..1e-6),
        Just(0.0),
        (-5i32..5).prop_map(f64::from),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn conversion_encloses_the_exact_bernstein_coefficients(
        c in prop::collection::vec(coeff(), 1..8),
        t0 in prop_oneof![-50.0f64..50.0, Just(0.0), (0u32..20).prop_map(f64::from)],
        len in prop_oneof![1e-3f64..20.0, Just(1.0), Just(0.1)],
        k in 0u32..u32::MAX,
    ) {
        let t1 = t0 + len;
        prop_assume!(t1 > t0);
        let ci: Vec<Interval> = c.iter().map(|&x| Interval::point(x)).collect();
        let h = Interval::point(t1) - Interval::point(t0);
        let got = Bernstein::from_monomial(&monomial_affine(&ci, Interval::point(t0), h)).unwrap();
        let cq: Vec<Q> = c.iter().map(|&x| q(x)).collect();
        let hq = q(t1) - q(t0);
        let a = affine_exact(&cq, &q(t0), &hq);
        let b = to_bernstein_exact(&a);
        prop_assert_eq!(got.coeffs().len(), b.len());
        for (i, (g, e)) in got.coeffs().iter().zip(&b).enumerate() {
            prop_assert!(holds(*g, e), "coefficient {} = {} not in {:?}", i, e, g);
        }
        // the reference identity itself: both forms agree at a rational τ,
        // and equal p(t0 + hτ) evaluated directly
        let tau = Q::new(BigInt::from(k), BigInt::from(u32::MAX));
        let direct = eval_power(&cq, &(q(t0) + &hq * &tau));
        prop_assert_eq!(eval_power(&a, &tau), direct.clone());
        prop_assert_eq!(eval_bernstein(&b, &tau), direct);
    }

    #[test]
    fn local_time_is_the_affine_map_from_zero(
        c in prop::collection::vec(coeff(), 1..8),
        len in 1e-3f64..20.0,
    ) {
        let ci: Vec<Interval> = c.iter().map(|&x| Interval::point(x)).collect();
        let got = Bernstein::from_monomial(&monomial_affine(&ci, Interval::ZERO, Interval::point(len))).unwrap();
        let cq: Vec<Q> = c.iter().map(|&x| q(x)).collect();
        let b = to_bernstein_exact(&affine_exact(&cq, &Q::zero(), &q(len)));
        for (g, e) in got.coeffs().iter().zip(&b) {
            prop_assert!(holds(*g, e));
        }
    }
}

#[test]
fn degree_limits() {
    assert!(Bernstein::from_monomial(&[]).is_none());
    assert!(Bernstein::from_monomial(&vec![Interval::ONE; 34]).is_none());
    let b = Bernstein::from_monomial(&vec![Interval::ONE; 33]).unwrap();
    assert_eq!(b.degree(), 32);
    // Σ τ^k at τ = 1 is 33: the last Bernstein coefficient
    assert!(b.coeffs()[32].contains(33.0));
}
