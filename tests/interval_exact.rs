//! Property tests of the TRUSTED interval kernel (`src/interval/`) against
//! exact rational arithmetic.
//!
//! Every finite `f64` is a dyadic rational, and `BigRational::from_float`
//! represents it exactly, so the real result of `+ − × ÷ x² |x| min max` on
//! sampled real points is computed without any rounding and compared with the
//! interval result. The points are the finite endpoints, an interior rational
//! that is not a double in general (`lo + (hi − lo)·k/(2³²−1)`), zero when it
//! is inside, and, for an infinite bound, a real far beyond the `f64` range
//! (`±2²²⁰⁰`): its exact image lies beyond `±MAX` even after multiplication by
//! the smallest subnormal, so it can only be enclosed by an infinite result
//! bound. That is how "the set is unbounded, so the bound must be ±∞" is
//! checked without ever comparing with an infinity numerically.
//!
//! The operand strategy mixes raw bit patterns (all exponents, subnormals,
//! infinities), a list of edge values (±0, the smallest and largest
//! subnormal, `MIN_POSITIVE`, `±MAX`, `1 ± ulp`, `0.1`, powers of two, values
//! near overflow and near the square root of `MAX`), edge values moved by a
//! few ulps, moderate values, half-infinite intervals and `[−∞, +∞]`.
//!
//! Each property runs 10,000 cases; where an operation rounds, point operands
//! with finite results are also checked for tightness (at most two ulp steps
//! from the lower to the upper bound).

use num_bigint::BigInt;
#[path = "support/exact.rs"]
mod exact;
use exact::{holds, q, Q};
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;
use tubecert::interval::{IBox, Interval};

const CASES: u32 = 10_000;

/// A real far beyond the `f64` range: `2^2200`.
fn huge() -> Q {
    Q::from_integer(BigInt::one() << 2200usize)
}

/// The kernel invariant: no NaN, `lo ≤ hi`, not a degenerate infinity.
fn assert_valid(r: Interval) {
    assert!(!r.lo().is_nan() && !r.hi().is_nan(), "NaN bound in {r:?}");
    assert!(r.lo() <= r.hi(), "inverted {r:?}");
    assert!(r.lo() != f64::INFINITY, "lower bound +inf in {r:?}");
    assert!(r.hi() != f64::NEG_INFINITY, "upper bound -inf in {r:?}");
}

#[track_caller]
fn assert_holds(r: Interval, v: &Q, what: &str) {
    assert!(
        holds(r, v),
        "{what}: exact value {} (≈ {:e}) not in {r:?}",
        v,
        approx(v)
    );
}

fn approx(v: &Q) -> f64 {
    use num_traits::ToPrimitive;
    v.numer().to_f64().unwrap_or(f64::NAN) / v.denom().to_f64().unwrap_or(f64::NAN)
}

/// Number of `next_up` steps from `lo` to `hi`, capped at `cap + 1`.
fn ulp_steps(lo: f64, hi: f64, cap: u32) -> u32 {
    let mut x = lo;
    let mut n = 0;
    while x < hi && n <= cap {
        x = x.next_up();
        n += 1;
    }
    n
}

// ---------------------------------------------------------------- strategies

fn edge_values() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        f64::from_bits(1),                     // smallest subnormal 2^-1074
        f64::from_bits(0x000F_FFFF_FFFF_FFFF), // largest subnormal
        f64::MIN_POSITIVE,
        f64::MIN_POSITIVE.next_up(),
        f64::MAX,
        f64::MAX.next_down(),
        f64::MAX / 2.0,
        f64::MAX.sqrt(),
        f64::MAX.sqrt().next_up(),
        1e308,
        2f64.powi(1023),
        2f64.powi(512),
        2f64.powi(-511),
        2f64.powi(-537), // its square is subnormal
        2f64.powi(-1022),
        1.0,
        1.0f64.next_up(),
        1.0f64.next_down(),
        0.1,
        0.2,
        0.3,
        1.0 / 3.0,
        2.0,
        0.5,
        3.0,
        10.0,
        1e-300,
        1e300,
    ];
    let neg: Vec<f64> = v.iter().map(|x| -x).collect();
    v.extend(neg);
    v
}

/// Moves `x` by `k` ulp steps (staying finite).
fn nudge(x: f64, k: i32) -> f64 {
    let mut y = x;
    for _ in 0..k.unsigned_abs() {
        let z = if k > 0 { y.next_up() } else { y.next_down() };
        if !z.is_finite() {
            break;
        }
        y = z;
    }
    y
}

/// Doubles of every kind, including ±∞ (from raw bit patterns), never NaN.
fn any_f64() -> impl Strategy<Value = f64> {
    let edges = edge_values();
    prop_oneof![
        3 => any::<u64>().prop_map(|b| {
            let x = f64::from_bits(b);
            if x.is_nan() { 0.0 } else { x }
        }),
        3 => proptest::sample::select(edges.clone()),
        2 => (proptest::sample::select(edges), -3i32..=3).prop_map(|(e, k)| nudge(e, k)),
        2 => -1e3f64..1e3,
        1 => (-1074i32..=1023, any::<bool>()).prop_map(|(e, neg)| {
            let p = 2f64.powi(e);
            if neg { -p } else { p }
        }),
    ]
}

fn finite_f64() -> impl Strategy<Value = f64> {
    any_f64().prop_map(|x| {
        if x.is_finite() {
            x
        } else {
            x.signum() * f64::MAX
        }
    })
}

/// `[lo, hi]` from two bounds in any order; `[±∞, ±∞]` becomes the
/// half-infinite interval beyond `±MAX`.
fn mk(a: f64, b: f64) -> Interval {
    let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
    if lo == hi && lo == f64::INFINITY {
        return Interval::new(f64::MAX, f64::INFINITY).expect("valid");
    }
    if lo == hi && lo == f64::NEG_INFINITY {
        return Interval::new(f64::NEG_INFINITY, -f64::MAX).expect("valid");
    }
    Interval::new(lo, hi).expect("sorted, not NaN")
}

fn interval() -> impl Strategy<Value = Interval> {
    prop_oneof![
        4 => (any_f64(), any_f64()).prop_map(|(a, b)| mk(a, b)),
        2 => finite_f64().prop_map(Interval::point),
        2 => (finite_f64(), 0i32..=4).prop_map(|(x, k)| mk(x, nudge(x, k))),
        1 => (finite_f64(), any::<bool>()).prop_map(|(x, up)| if up {
            mk(x, f64::INFINITY)
        } else {
            mk(f64::NEG_INFINITY, x)
        }),
        1 => Just(Interval::ENTIRE),
    ]
}

/// Intervals that do not contain zero (valid divisors).
fn nonzero_interval() -> impl Strategy<Value = Interval> {
    (interval(), any::<bool>()).prop_map(|(x, neg)| {
        let a = x.abs();
        let lo = if a.lo() > 0.0 {
            a.lo()
        } else {
            f64::from_bits(1)
        };
        let hi = a.hi().max(lo);
        let p = mk(lo, hi);
        if neg {
            -p
        } else {
            p
        }
    })
}

/// An interval with the seeds for its interior sample points.
#[derive(Debug, Clone)]
struct Sample {
    iv: Interval,
    t: u32,
    s: f64,
}

fn sample_of(iv: impl Strategy<Value = Interval>) -> impl Strategy<Value = Sample> {
    (iv, any::<u32>(), finite_f64()).prop_map(|(iv, t, s)| Sample { iv, t, s })
}

fn sample() -> impl Strategy<Value = Sample> {
    sample_of(interval())
}

/// Real points of the interval: finite endpoints (or ±2²²⁰⁰ for an infinite
/// one), an interior rational, and zero when it is inside.
fn points(x: &Sample) -> Vec<Q> {
    let (lo, hi) = (x.iv.lo(), x.iv.hi());
    let frac = Q::new(BigInt::from(x.t), BigInt::from(u32::MAX));
    let mag = q(x.s).abs();
    let mut v = Vec::with_capacity(4);
    let lo_q = if lo.is_finite() { q(lo) } else { -huge() };
    let hi_q = if hi.is_finite() { q(hi) } else { huge() };
    let interior = match (lo.is_finite(), hi.is_finite()) {
        (true, true) => &lo_q + (&hi_q - &lo_q) * &frac,
        (true, false) => &lo_q + &mag,
        (false, true) => &hi_q - &mag,
        (false, false) => q(x.s),
    };
    v.push(lo_q);
    v.push(hi_q);
    v.push(interior);
    if x.iv.contains(0.0) {
        v.push(Q::zero());
    }
    for p in &v {
        assert!(holds(x.iv, p), "sample point outside its interval");
    }
    v
}

fn is_point(x: Interval) -> bool {
    x.lo() == x.hi()
}

/// Checks a binary operation on every pair of sample points; if both operands
/// are finite points and the result is finite, also checks tightness.
fn check_binary(
    x: &Sample,
    y: &Sample,
    r: Interval,
    what: &str,
    exact: impl Fn(&Q, &Q) -> Q,
    tight: bool,
) {
    assert_valid(r);
    for a in points(x) {
        for b in points(y) {
            assert_holds(r, &exact(&a, &b), what);
        }
    }
    if tight && is_point(x.iv) && is_point(y.iv) && r.is_finite() {
        let steps = ulp_steps(r.lo(), r.hi(), 2);
        assert!(
            steps <= 2,
            "{what}: point result {r:?} is {steps} ulps wide"
        );
    }
}

fn check_unary(x: &Sample, r: Interval, what: &str, exact: impl Fn(&Q) -> Q) {
    assert_valid(r);
    for a in points(x) {
        assert_holds(r, &exact(&a), what);
    }
}

// ---------------------------------------------------------------- properties

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn addition_encloses_exact_sums(x in sample(), y in sample()) {
        check_binary(&x, &y, x.iv + y.iv, "add", |a, b| a + b, true);
        // `+=` is the same operation.
        let mut z = x.iv;
        z += y.iv;
        prop_assert_eq!(z, x.iv + y.iv);
    }

    #[test]
    fn subtraction_encloses_exact_differences(x in sample(), y in sample()) {
        check_binary(&x, &y, x.iv - y.iv, "sub", |a, b| a - b, true);
    }

    #[test]
    fn multiplication_encloses_exact_products(x in sample(), y in sample()) {
        check_binary(&x, &y, x.iv * y.iv, "mul", |a, b| a * b, true);
    }

    #[test]
    fn division_encloses_exact_quotients(x in sample(), y in sample_of(nonzero_interval())) {
        let r = x.iv.checked_div(y.iv);
        prop_assert!(r.is_some(), "divisor {:?} excludes 0 but division refused", y.iv);
        let r = r.expect("checked above");
        check_binary(&x, &y, r, "div", |a, b| a / b, true);
    }

    #[test]
    fn division_by_interval_containing_zero_is_refused(x in interval(), y in interval()) {
        let r = x.checked_div(y);
        if y.contains(0.0) {
            prop_assert!(r.is_none(), "{:?} / {:?} gave {:?}", x, y, r);
        } else {
            prop_assert!(r.is_some());
            assert_valid(r.expect("checked above"));
        }
    }

    #[test]
    fn square_encloses_exact_squares(x in sample()) {
        let r = x.iv.sqr();
        check_unary(&x, r, "sqr", |a| a * a);
        prop_assert!(r.lo() >= 0.0, "square {:?} admits negatives", r);
        // Never wider than the general product.
        prop_assert!((x.iv * x.iv).encloses(r));
        if is_point(x.iv) && r.is_finite() {
            prop_assert!(ulp_steps(r.lo(), r.hi(), 2) <= 2, "point square {:?} too wide", r);
        }
    }

    #[test]
    fn absolute_value_is_exact(x in sample()) {
        let r = x.iv.abs();
        check_unary(&x, r, "abs", |a| a.abs());
        // Exact: the bounds are attained.
        let (lo, hi) = (x.iv.lo(), x.iv.hi());
        let want_lo = if lo >= 0.0 { lo } else if hi <= 0.0 { -hi } else { 0.0 };
        let want_hi = (-lo).max(hi);
        prop_assert!(r.lo() == want_lo && r.hi() == want_hi, "abs {:?} = {:?}", x.iv, r);
    }

    #[test]
    fn negation_is_exact(x in sample()) {
        let r = -x.iv;
        check_unary(&x, r, "neg", |a| -a);
        prop_assert!(r.lo() == -x.iv.hi() && r.hi() == -x.iv.lo());
        prop_assert_eq!(-r, x.iv);
    }

    #[test]
    fn min_is_exact(x in sample(), y in sample()) {
        let r = x.iv.min(y.iv);
        check_binary(&x, &y, r, "min", |a, b| if a <= b { a.clone() } else { b.clone() }, false);
        prop_assert!(r.lo() == x.iv.lo().min(y.iv.lo()) && r.hi() == x.iv.hi().min(y.iv.hi()));
    }

    #[test]
    fn max_is_exact(x in sample(), y in sample()) {
        let r = x.iv.max(y.iv);
        check_binary(&x, &y, r, "max", |a, b| if a >= b { a.clone() } else { b.clone() }, false);
        prop_assert!(r.lo() == x.iv.lo().max(y.iv.lo()) && r.hi() == x.iv.hi().max(y.iv.hi()));
    }

    #[test]
    fn hull_encloses_both_and_is_smallest(x in sample(), y in sample()) {
        let r = x.iv.hull(y.iv);
        assert_valid(r);
        prop_assert!(r.encloses(x.iv) && r.encloses(y.iv));
        for p in points(&x).iter().chain(points(&y).iter()) {
            assert_holds(r, p, "hull");
        }
        // Smallest: each bound is a bound of an operand.
        prop_assert!(r.lo() == x.iv.lo() || r.lo() == y.iv.lo());
        prop_assert!(r.hi() == x.iv.hi() || r.hi() == y.iv.hi());
    }

    #[test]
    fn intersection_is_exact(x in sample(), y in sample()) {
        let disjoint = x.iv.hi() < y.iv.lo() || y.iv.hi() < x.iv.lo();
        match x.iv.intersect(y.iv) {
            None => prop_assert!(disjoint, "{:?} ∩ {:?} refused", x.iv, y.iv),
            Some(r) => {
                prop_assert!(!disjoint);
                assert_valid(r);
                prop_assert!(x.iv.encloses(r) && y.iv.encloses(r));
                prop_assert!(r.lo() == x.iv.lo().max(y.iv.lo()));
                prop_assert!(r.hi() == x.iv.hi().min(y.iv.hi()));
                // Every sample point of one operand inside the other is kept.
                for p in points(&x).iter().chain(points(&y).iter()) {
                    if holds(x.iv, p) && holds(y.iv, p) {
                        assert_holds(r, p, "intersect");
                    }
                }
            }
        }
    }

    #[test]
    fn width_up_bounds_the_exact_width(x in sample()) {
        let w = x.iv.width_up();
        prop_assert!(!w.is_nan() && w >= 0.0, "width {}", w);
        if x.iv.is_finite() {
            let exact = q(x.iv.hi()) - q(x.iv.lo());
            prop_assert!(w == f64::INFINITY || exact <= q(w), "width {} < exact", w);
            if w.is_finite() {
                // At most two steps above the exact width.
                prop_assert!(q(w.next_down().next_down()) < exact, "width {} not tight", w);
            }
        } else {
            prop_assert_eq!(w, f64::INFINITY);
        }
    }

    #[test]
    fn mid_is_a_finite_point_inside(x in sample()) {
        let m = x.iv.mid();
        prop_assert!(m.is_finite(), "mid {} of {:?}", m, x.iv);
        prop_assert!(x.iv.contains(m), "mid {} outside {:?}", m, x.iv);
        if x.iv.is_finite() {
            // Near the middle: lo/2 + hi/2 with one rounding of the sum
            // (relative 2^-53) and of each halving of a subnormal (2^-1075).
            let exact_mid = (q(x.iv.lo()) + q(x.iv.hi())) / Q::from_integer(2.into());
            let slack = exact_mid.abs() * q(f64::EPSILON) + q(f64::from_bits(2));
            prop_assert!((q(m) - exact_mid).abs() <= slack);
        }
    }

    #[test]
    fn predicates_agree_with_exact_order(x in sample(), y in sample(), v in finite_f64()) {
        prop_assert_eq!(x.iv.contains(v), holds(x.iv, &q(v)));
        prop_assert_eq!(
            x.iv.encloses(y.iv),
            x.iv.lo() <= y.iv.lo() && y.iv.hi() <= x.iv.hi()
        );
        // certainly_lt: every sample of x below every sample of y.
        if x.iv.certainly_lt(y.iv) {
            for a in points(&x) {
                for b in points(&y) {
                    prop_assert!(a < b);
                }
            }
        }
        if x.iv.certainly_pos() {
            for a in points(&x) {
                prop_assert!(a.is_positive());
            }
        }
        if x.iv.certainly_nonpos() {
            for a in points(&x) {
                prop_assert!(!a.is_positive());
            }
        }
    }

    #[test]
    fn inflate_encloses_every_grown_point(
        dims in proptest::collection::vec(sample(), 1..=3),
        r in sample_of((any_f64(), any_f64()).prop_map(|(a, b)| mk(a.abs(), b.abs()))),
    ) {
        let bx = IBox::new(dims.iter().map(|s| s.iv).collect());
        let grown = bx.inflate(r.iv);
        prop_assert_eq!(grown.dim(), bx.dim());
        prop_assert!(grown.encloses(&bx));
        let radii = points(&r);
        for (k, s) in dims.iter().enumerate() {
            let g = grown.get(k);
            assert_valid(g);
            for p in points(s) {
                for rr in &radii {
                    assert_holds(g, &(&p - rr), "inflate lower");
                    assert_holds(g, &(&p + rr), "inflate upper");
                }
            }
        }
    }

    #[test]
    fn inflate_by_any_radius_never_panics_and_keeps_the_box(
        dims in proptest::collection::vec(interval(), 1..=3),
        r in interval(),
    ) {
        let bx = IBox::new(dims);
        let grown = bx.inflate(r);
        prop_assert!(grown.encloses(&bx));
        for g in grown.dims() {
            assert_valid(*g);
        }
    }

    #[test]
    fn box_predicates_and_hull_agree_with_their_dimensions(
        a in proptest::collection::vec(interval(), 1..=3),
        b in proptest::collection::vec(interval(), 1..=3),
    ) {
        let (x, y) = (IBox::new(a.clone()), IBox::new(b.clone()));
        let same = a.len() == b.len();
        prop_assert_eq!(
            x.encloses(&y),
            same && a.iter().zip(&b).all(|(p, q)| p.encloses(*q))
        );
        prop_assert_eq!(
            x.intersects(&y),
            same && a.iter().zip(&b).all(|(p, q)| p.intersect(*q).is_some())
        );
        if same {
            let h = x.hull(&y);
            prop_assert!(h.encloses(&x) && h.encloses(&y));
            prop_assert_eq!(h.lo(), a.iter().zip(&b).map(|(p, q)| p.lo().min(q.lo())).collect::<Vec<_>>());
        }
    }

    #[test]
    fn point_operations_are_tight(a in finite_f64(), b in finite_f64()) {
        // For finite points and finite results: the exact value is enclosed
        // and the enclosure spans at most two ulp steps.
        let (x, y) = (Interval::point(a), Interval::point(b));
        let (qa, qb) = (q(a), q(b));
        let mut cases = vec![
            (x + y, &qa + &qb, "add"),
            (x - y, &qa - &qb, "sub"),
            (x * y, &qa * &qb, "mul"),
            (x.sqr(), &qa * &qa, "sqr"),
        ];
        if b != 0.0 {
            let d = x.checked_div(y).expect("nonzero divisor");
            cases.push((d, &qa / &qb, "div"));
        }
        for (r, v, what) in cases {
            assert_valid(r);
            assert_holds(r, &v, what);
            if r.is_finite() {
                prop_assert!(ulp_steps(r.lo(), r.hi(), 2) <= 2, "{}: {:?} too wide", what, r);
            }
        }
    }
}

// ------------------------------------------------------- named edge cases

#[test]
fn overflowed_sum_keeps_max_as_lower_bound() {
    // MAX + MAX = 2^1025 − 2^972 exactly, rounded to +inf; next_down(+inf) =
    // MAX is still below the exact sum.
    let m = Interval::point(f64::MAX);
    let s = m + m;
    assert_eq!((s.lo(), s.hi()), (f64::MAX, f64::INFINITY));
    assert_holds(s, &(q(f64::MAX) * Q::from_integer(2.into())), "MAX + MAX");
    let n = Interval::point(-f64::MAX) - m;
    assert_eq!((n.lo(), n.hi()), (f64::NEG_INFINITY, -f64::MAX));
}

#[test]
fn product_underflowing_to_zero_is_still_enclosed() {
    // 2^-1074 · 2^-1 = 2^-1075 rounds (ties to even) to 0; the widened
    // interval [−2^-1074, 2^-1074] encloses it.
    let tiny = Interval::point(f64::from_bits(1));
    let half = Interval::point(0.5);
    let p = tiny * half;
    assert_holds(
        p,
        &(q(f64::from_bits(1)) / Q::from_integer(2.into())),
        "tiny/2",
    );
    assert!(p.lo() < 0.0 && p.hi() > 0.0);
    let d = tiny.checked_div(Interval::point(3.0)).expect("nonzero");
    assert_holds(
        d,
        &(q(f64::from_bits(1)) / Q::from_integer(3.into())),
        "tiny/3",
    );
}

#[test]
fn zero_times_infinite_bound_is_zero() {
    let half_line = Interval::new(0.0, f64::INFINITY).expect("valid");
    let p = Interval::ZERO * half_line;
    assert_valid(p);
    assert!(p.contains(0.0) && p.is_finite());
    // [0, ∞]·[−1, 2] is [−∞, ∞] (x·y for x large has either sign).
    let r = half_line * Interval::new(-1.0, 2.0).expect("valid");
    assert_eq!((r.lo(), r.hi()), (f64::NEG_INFINITY, f64::INFINITY));
    // [−0, 0]·ENTIRE: −0 is zero too.
    let z = Interval::new(-0.0, 0.0).expect("valid") * Interval::ENTIRE;
    assert!(z.is_finite() && z.contains(0.0));
}

#[test]
fn infinite_over_infinite_corner_gives_entire() {
    let x = Interval::new(1.0, f64::INFINITY).expect("valid");
    let r = x.checked_div(x).expect("divisor excludes 0");
    assert_eq!(r, Interval::ENTIRE);
}

#[test]
fn division_refuses_signed_zero_divisors() {
    let one = Interval::ONE;
    assert!(one.checked_div(Interval::point(-0.0)).is_none());
    assert!(one
        .checked_div(Interval::new(-0.0, 1.0).expect("valid"))
        .is_none());
    assert!(one
        .checked_div(Interval::new(-1.0, -0.0).expect("valid"))
        .is_none());
}

#[test]
fn square_of_huge_values_overflows_soundly() {
    let r = Interval::new(f64::MAX.sqrt().next_up(), 1e200)
        .expect("valid")
        .sqr();
    assert_eq!(r.hi(), f64::INFINITY);
    assert!(r.lo().is_finite() && r.lo() > 0.0);
    let s = Interval::point(f64::MAX).sqr();
    assert_eq!((s.lo(), s.hi()), (f64::MAX, f64::INFINITY));
}

#[test]
#[should_panic(expected = "different dimension")]
fn hull_of_boxes_of_different_dimension_is_refused_not_truncated() {
    // Regression: `IBox::hull` zipped the dimensions, so the hull of a 2-D
    // and a 3-D box was a 2-D box that did not contain the 3-D one.
    let two = IBox::new(vec![Interval::UNIT; 2]);
    let three = IBox::new(vec![Interval::UNIT; 3]);
    let _ = two.hull(&three);
}
