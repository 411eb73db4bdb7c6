//! Property tests of the TRUSTED Bernstein module (`src/poly/`) against exact
//! rational arithmetic.
//!
//! The reference is independent of the code under test: polynomials are
//! converted exactly (in `BigRational`) from Bernstein to power form,
//! evaluated by Horner's rule, composed with affine maps, differentiated and
//! converted back to Bernstein form of any degree. De Casteljau appears in the
//! reference only to cross-check the conversions. Coefficients may be
//! non-degenerate intervals; then a real polynomial is drawn from inside them
//! (endpoints or interior rationals) and its exact results must lie in the
//! interval results. Parameters `τ`, `a`, `b` are rationals that are in
//! general not doubles (`k/(2³²−1)`), or drawn from inside interval parameters.
//!
//! Degrees 0..=8; coefficients moderate (`|c| ≤ 100`), large and small
//! (`10^±300`), and narrow or wide intervals.

use num_bigint::BigInt;
#[path = "support/exact.rs"]
mod exact;
use exact::{holds, q, Q};
use num_traits::{One, Zero};
use proptest::prelude::*;
use tubecert::interval::Interval;
use tubecert::poly::Bernstein;

fn int(n: usize) -> Q {
    Q::from_integer(BigInt::from(n))
}

/// The rational `k / (2³² − 1)` in `[0, 1]`.
fn frac(k: u32) -> Q {
    Q::new(BigInt::from(k), BigInt::from(u32::MAX))
}

#[track_caller]
fn assert_holds(r: Interval, v: &Q, what: &str) {
    assert!(
        !r.lo().is_nan() && !r.hi().is_nan() && r.lo() <= r.hi(),
        "{what}: invalid {r:?}"
    );
    assert!(holds(r, v), "{what}: exact value {v} not in {r:?}");
}

/// A real inside the (finite) interval `x` chosen by `k`: the lower endpoint,
/// the upper endpoint or an interior rational.
fn real_in(x: Interval, k: u32) -> Q {
    match k % 4 {
        0 => q(x.lo()),
        1 => q(x.hi()),
        _ => q(x.lo()) + (q(x.hi()) - q(x.lo())) * frac(k),
    }
}

// ------------------------------------------------------------ exact reference

fn binom(n: usize, k: usize) -> Q {
    let mut r: u64 = 1;
    for i in 0..k as u64 {
        r = r * (n as u64 - i) / (i + 1);
    }
    Q::from_integer(BigInt::from(r))
}

/// Power coefficients `a_i` of `Σ_j c_j C(d,j) τ^j (1−τ)^(d−j)`:
/// `a_i = C(d,i) Σ_{j≤i} (−1)^(i−j) C(i,j) c_j`.
fn bern_to_power(c: &[Q]) -> Vec<Q> {
    let d = c.len() - 1;
    (0..=d)
        .map(|i| {
            let mut s = Q::zero();
            for (j, cj) in c.iter().enumerate().take(i + 1) {
                let t = binom(i, j) * cj;
                if (i - j) % 2 == 0 {
                    s += t;
                } else {
                    s -= t;
                }
            }
            binom(d, i) * s
        })
        .collect()
}

/// Bernstein coefficients of degree `d ≥ deg a` of the power polynomial `a`:
/// `c_j = Σ_{i≤j} C(j,i)/C(d,i) a_i`.
fn power_to_bern(a: &[Q], d: usize) -> Vec<Q> {
    assert!(a.len() <= d + 1);
    (0..=d)
        .map(|j| {
            let mut s = Q::zero();
            for (i, ai) in a.iter().enumerate().take(j + 1) {
                s += binom(j, i) / binom(d, i) * ai;
            }
            s
        })
        .collect()
}

fn horner(a: &[Q], t: &Q) -> Q {
    let mut r = Q::zero();
    for ai in a.iter().rev() {
        r = r * t + ai;
    }
    r
}

/// `p(u + v s)` as a power polynomial in `s`.
fn compose_affine(a: &[Q], u: &Q, v: &Q) -> Vec<Q> {
    let mut r: Vec<Q> = vec![Q::zero()];
    for ai in a.iter().rev() {
        // r ← r·(u + v s) + a_i
        let mut next = vec![Q::zero(); r.len() + 1];
        for (k, rk) in r.iter().enumerate() {
            next[k] += rk * u;
            next[k + 1] += rk * v;
        }
        next[0] += ai;
        r = next;
    }
    // The leading coefficient came from the initial zero.
    r.truncate(a.len());
    r
}

fn power_derivative(a: &[Q]) -> Vec<Q> {
    if a.len() <= 1 {
        return vec![Q::zero()];
    }
    a.iter()
        .enumerate()
        .skip(1)
        .map(|(i, ai)| int(i) * ai)
        .collect()
}

fn de_casteljau_exact(c: &[Q], t: &Q) -> Q {
    let mut w = c.to_vec();
    let s = Q::one() - t;
    for r in 1..w.len() {
        for j in 0..w.len() - r {
            w[j] = &s * &w[j] + t * &w[j + 1];
        }
    }
    w[0].clone()
}

// ---------------------------------------------------------------- strategies

/// A coefficient of magnitude about `scale`: moderate, large or small, as a
/// point or an interval.
fn coeff_scaled(scale: f64) -> impl Strategy<Value = Interval> {
    let moderate = (-100.0f64..100.0).prop_map(move |m| m * scale);
    let magnitude = (-1.0f64..1.0, -300i32..=300).prop_map(|(m, e)| m * 10f64.powi(e));
    let value = prop_oneof![12 => moderate, 1 => magnitude, 1 => Just(0.0), 1 => Just(0.1)];
    (value, 0u8..4, 0.0f64..1.0).prop_map(|(c, kind, w)| match kind {
        // Point coefficients (as from a plan).
        0 | 1 => Interval::point(c),
        // Narrow interval: a few ulps.
        2 => Interval::new(c, c.next_up().next_up()).expect("sorted"),
        // Wide interval relative to the value.
        _ => Interval::new(c, c + w * (c.abs() + 1.0)).expect("sorted"),
    })
}

fn coeff() -> impl Strategy<Value = Interval> {
    coeff_scaled(1.0)
}

/// A common magnitude for a polynomial's coefficients: mostly 1, sometimes
/// very large or very small.
fn scale() -> impl Strategy<Value = f64> {
    prop_oneof![8 => Just(1.0), 1 => (-300i32..=300).prop_map(|e| 10f64.powi(e))]
}

/// A polynomial of degree 0..=8 and seeds choosing a real polynomial inside.
#[derive(Debug, Clone)]
struct Poly {
    p: Bernstein,
    seeds: Vec<u32>,
}

impl Poly {
    /// A real polynomial with `c'_j ∈ c_j`, chosen by `shift`.
    fn real(&self, shift: u32) -> Vec<Q> {
        self.p
            .coeffs()
            .iter()
            .zip(&self.seeds)
            .map(|(&c, &s)| real_in(c, s.wrapping_add(shift)))
            .collect()
    }
}

fn poly() -> impl Strategy<Value = Poly> {
    (0usize..=8, scale())
        .prop_flat_map(|(d, scale)| {
            (
                proptest::collection::vec(coeff_scaled(scale), d + 1),
                proptest::collection::vec(any::<u32>(), d + 1),
            )
        })
        .prop_map(|(c, seeds)| Poly {
            p: Bernstein::new(c),
            seeds,
        })
}

/// A parameter interval with bounds in `[lo, hi]`: a point or not.
fn param(lo: f64, hi: f64) -> impl Strategy<Value = Interval> {
    (lo..=hi, 0.0f64..0.2, any::<bool>()).prop_map(move |(a, w, point)| {
        if point {
            Interval::point(a)
        } else {
            Interval::new(a, (a + w).max(a.next_up())).expect("sorted")
        }
    })
}

/// Rational sample parameters in `[0, 1]`: both endpoints and interior ones.
fn unit_points(seeds: &[u32]) -> Vec<Q> {
    let mut v = vec![Q::zero(), Q::one()];
    v.extend(seeds.iter().map(|&k| frac(k)));
    v
}

/// Cases for properties with cheap exact references.
const CASES: u32 = 10_000;
/// Cases for properties whose exact reference composes or converts degree-8
/// polynomials with large rationals (about a millisecond each).
const HEAVY_CASES: u32 = 2_500;
proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn hull_property_range_encloses_exact_values_on_unit_interval(
        x in poly(), taus in proptest::collection::vec(any::<u32>(), 3), shift in any::<u32>()
    ) {
        let range = x.p.range();
        let a = bern_to_power(&x.real(shift));
        for t in unit_points(&taus) {
            assert_holds(range, &horner(&a, &t), "range");
        }
    }

    #[test]
    fn endpoints_interpolate_first_and_last_coefficient(x in poly(), shift in any::<u32>()) {
        let c = x.real(shift);
        let a = bern_to_power(&c);
        prop_assert_eq!(horner(&a, &Q::zero()), c[0].clone());
        prop_assert_eq!(horner(&a, &Q::one()), c[c.len() - 1].clone());
        assert_holds(x.p.first(), &c[0], "first");
        assert_holds(x.p.last(), &c[c.len() - 1], "last");
    }

    #[test]
    fn eval_encloses_exact_values_for_every_tau_inside(
        x in poly(), tau in param(-0.5, 1.5), ks in proptest::collection::vec(any::<u32>(), 3),
        shift in any::<u32>()
    ) {
        let v = x.p.eval(tau);
        let a = bern_to_power(&x.real(shift));
        for k in ks {
            let t = real_in(tau, k);
            assert_holds(v, &horner(&a, &t), "eval");
        }
    }

    #[test]
    fn derivative_encloses_exact_derivative_coefficients(x in poly(), shift in any::<u32>()) {
        let dp = x.p.derivative();
        let d = x.p.degree();
        prop_assert_eq!(dp.degree(), d.saturating_sub(1));
        let pw = bern_to_power(&x.real(shift));
        let want = power_to_bern(&power_derivative(&pw), d.saturating_sub(1));
        for (got, w) in dp.coeffs().iter().zip(&want) {
            assert_holds(*got, w, "derivative coefficient");
        }
    }

    #[test]
    fn constant_shift_and_scale_enclose_exact_results(
        x in poly(), c in coeff(), kc in any::<u32>(), t in any::<u32>(), shift in any::<u32>()
    ) {
        let real = x.real(shift);
        let cq = real_in(c, kc);
        let plus = x.p.add_const(c);
        let times = x.p.scale(c);
        for (j, cj) in real.iter().enumerate() {
            assert_holds(plus.coeffs()[j], &(cj + &cq), "add_const coefficient");
            assert_holds(times.coeffs()[j], &(cj * &cq), "scale coefficient");
        }
        // add_const adds c to the polynomial's value (partition of unity).
        let pw = bern_to_power(&real);
        let tq = frac(t);
        assert_holds(plus.range(), &(horner(&pw, &tq) + &cq), "add_const value");
        assert_holds(times.range(), &(horner(&pw, &tq) * &cq), "scale value");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(HEAVY_CASES))]

    #[test]
    fn reference_conversions_agree_with_exact_de_casteljau(x in poly(), t in any::<u32>()) {
        // Checks the test's own reference: power form and back is the identity,
        // and Horner on the power form equals exact de Casteljau.
        let c = x.real(0);
        let a = bern_to_power(&c);
        prop_assert_eq!(power_to_bern(&a, c.len() - 1), c.clone());
        let t = frac(t);
        prop_assert_eq!(horner(&a, &t), de_casteljau_exact(&c, &t));
    }

    #[test]
    fn restricted_range_encloses_exact_values_on_the_subinterval(
        x in poly(), ab in (0.0f64..=1.0, 0.0f64..=1.0), ks in proptest::collection::vec(any::<u32>(), 3),
        shift in any::<u32>()
    ) {
        let (a, b) = if ab.0 <= ab.1 { ab } else { (ab.1, ab.0) };
        let range = x.p.restrict(Interval::point(a), Interval::point(b)).range();
        let pw = bern_to_power(&x.real(shift));
        let (qa, qb) = (q(a), q(b));
        for s in unit_points(&ks) {
            let t = &qa + (&qb - &qa) * s;
            assert_holds(range, &horner(&pw, &t), "restricted range");
        }
        // Restricted coefficients are convex combinations of the original
        // ones, so the sub-range lies in the whole range up to rounding.
        let whole = x.p.range();
        let slack = 1e-9 * (1.0 + whole.lo().abs().max(whole.hi().abs()));
        prop_assert!(range.lo() >= whole.lo() - slack && range.hi() <= whole.hi() + slack);
    }

    #[test]
    fn restriction_then_evaluation_equals_evaluation(
        x in poly(), a in param(-0.25, 1.25), b in param(-0.25, 1.25),
        ka in any::<u32>(), kb in any::<u32>(), s in 0.0f64..=1.0, shift in any::<u32>()
    ) {
        // For every real a' ∈ a, b' ∈ b: the exact restricted coefficients lie
        // in restrict(a, b), and p(a' + s(b' − a')) lies in restricted.eval(s).
        let r = x.p.restrict(a, b);
        prop_assert_eq!(r.degree(), x.p.degree());
        let (qa, qb) = (real_in(a, ka), real_in(b, kb));
        let pw = bern_to_power(&x.real(shift));
        let sub = compose_affine(&pw, &qa, &(&qb - &qa));
        let want = power_to_bern(&sub, x.p.degree());
        for (k, (got, w)) in r.coeffs().iter().zip(&want).enumerate() {
            assert_holds(*got, w, &format!("restricted coefficient {k}"));
        }
        let qs = q(s);
        let value = horner(&pw, &(&qa + (&qb - &qa) * &qs));
        assert_holds(r.eval(Interval::point(s)), &value, "restricted eval");
        // Hull property on the restricted polynomial: p between a' and b'.
        assert_holds(r.range(), &value, "restricted range");
    }

    #[test]
    fn elevation_keeps_exact_coefficients_and_values(
        x in poly(), extra in 0usize..=4, t in any::<u32>(), shift in any::<u32>()
    ) {
        let to = x.p.degree() + extra;
        let e = x.p.elevate(to);
        prop_assert_eq!(e.degree(), to);
        let pw = bern_to_power(&x.real(shift));
        let want = power_to_bern(&pw, to);
        for (got, w) in e.coeffs().iter().zip(&want) {
            assert_holds(*got, w, "elevated coefficient");
        }
        // Values: the exact p(τ) lies in the elevated polynomial's enclosure.
        let tq = frac(t);
        let tau = Interval::point(t as f64 / u32::MAX as f64);
        let tf = q(tau.lo());
        assert_holds(e.eval(tau), &horner(&pw, &tf), "elevated eval");
        assert_holds(e.range(), &horner(&pw, &tq), "elevated range");
    }

    #[test]
    fn derivative_encloses_exact_difference_quotients(
        x in poly(), t1 in 0.0f64..=1.0, t2 in 0.0f64..=1.0, shift in any::<u32>()
    ) {
        // Mean value theorem: (p(t2) − p(t1))/(t2 − t1) = p'(ξ) for some ξ
        // between t1 and t2, so it lies in derivative().eval([t1, t2]).
        prop_assume!(t1 != t2);
        let (lo, hi) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        let pw = bern_to_power(&x.real(shift));
        let (ql, qh) = (q(lo), q(hi));
        let quotient = (horner(&pw, &qh) - horner(&pw, &ql)) / (&qh - &ql);
        let enc = x.p.derivative().eval(Interval::new(lo, hi).expect("sorted"));
        assert_holds(enc, &quotient, "difference quotient");
        // And on a tiny step the quotient approaches the exact derivative:
        // for h = 2^-20 it is within C·h of p'(lo), C = max |p''| on [0, 1].
        let h = Q::new(BigInt::one(), BigInt::from(1u64 << 20));
        let t = ql.clone();
        let fd = (horner(&pw, &(&t + &h)) - horner(&pw, &t)) / &h;
        let exact = horner(&power_derivative(&pw), &t);
        let second = power_derivative(&power_derivative(&pw));
        let bound: Q = second.iter().map(|c| if c < &Q::zero() { -c } else { c.clone() })
            .fold(Q::zero(), |s, c| s + c);
        let err = &fd - &exact;
        let err = if err < Q::zero() { -err } else { err };
        prop_assert!(err <= bound * &h, "forward difference far from the exact derivative");
    }

    #[test]
    fn sum_and_difference_enclose_exact_results(
        x in poly(), y in poly(), sx in any::<u32>(), sy in any::<u32>()
    ) {
        let d = x.p.degree().max(y.p.degree());
        let (px, py) = (bern_to_power(&x.real(sx)), bern_to_power(&y.real(sy)));
        let sum = x.p.add(&y.p);
        let diff = x.p.sub(&y.p);
        prop_assert_eq!(sum.degree(), d);
        prop_assert_eq!(diff.degree(), d);
        let bx = power_to_bern(&px, d);
        let by = power_to_bern(&py, d);
        for j in 0..=d {
            assert_holds(sum.coeffs()[j], &(&bx[j] + &by[j]), "sum coefficient");
            assert_holds(diff.coeffs()[j], &(&bx[j] - &by[j]), "difference coefficient");
        }
    }
}

#[test]
fn from_f64_refuses_empty_and_non_finite_input() {
    assert!(Bernstein::from_f64(&[]).is_none());
    assert!(Bernstein::from_f64(&[1.0, f64::NAN]).is_none());
    assert!(Bernstein::from_f64(&[f64::INFINITY]).is_none());
    let p = Bernstein::from_f64(&[1.0, 2.0]).expect("finite");
    assert_eq!(p.coeffs(), &[Interval::point(1.0), Interval::point(2.0)]);
}

#[test]
fn derivative_of_constant_is_zero() {
    let p = Bernstein::constant(Interval::point(7.0));
    assert_eq!(p.derivative().coeffs(), &[Interval::ZERO]);
}
