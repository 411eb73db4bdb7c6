//! TRUSTED. Per-shape-pair routines of the checker, named
//! `operation_shape1_shape2` (STYLE.md): each one decides a claim on one time
//! slab `[s0, s1]` from the restricted Bernstein coefficients of the tube
//! bounds ([`SlabView`]), or decides a *certain violation* at one instant from
//! interval point evaluations ([`PointView`]).
//!
//! Conventions, used by every routine (argued in `proofs/soundness.md`):
//!
//! - a body of radius `r` is the closed ball of radius `r` around a point of
//!   `R(t)`. Pairs, ball obstacles and box obstacles are **refuted** only when
//!   the round bodies really meet: an upper bound of the squared Euclidean
//!   distance between the boxes `R_a(t)`, `R_b(t)` (or between `R(t)` and the
//!   obstacle) is at most a lower bound of `(r_a + r_b + c)²` (`(r + c)²`,
//!   `(radius + r + c)²`), with no square root. They are **certified** on a
//!   slab either by box growth (`R ⊕ m` strictly separated along one axis —
//!   sufficient, because the Euclidean distance is at least the max-norm
//!   one) or by the Euclidean bound itself (lower bounds `ĝ_k` of the
//!   per-dimension gaps, `Σ ĝ_k² > m²`). Convex obstacles keep box growth
//!   `(R(t) ⊕ (r + c)) ∩ hull = ∅` for both (documented in
//!   `proofs/soundness.md`: a refutation there means the *box* grown by
//!   `r + c` meets the hull);
//! - separation is **strict** (touching is a collision); containment is in a
//!   closed set, so touching the boundary from inside is allowed;
//! - a slab routine returns `true` only when the claim holds for every `t` in
//!   the slab: every coefficient of a difference polynomial is bounded by its
//!   interval lower bound, and the polynomial is bounded below by its smallest
//!   coefficient (hull property);
//! - a point routine returns `true` only when the claim certainly fails at the
//!   instant, for every real value in the enclosures (including that the
//!   tube's box is non-empty there).

use crate::interval::{IBox, Interval};
use crate::poly::Bernstein;
use crate::tube::Segment;

/// `x + m`, exact when `m` is zero or when both are points whose sum is a
/// double.
///
/// `x + [0,0]` is exactly `x`; for points, Knuth's TwoSum gives the exact
/// rounding error of `a + b` in round-to-nearest (no overflow: `s` finite), so
/// an error of zero proves `a + b = s` exactly. Avoiding the one-ulp widening
/// in these cases keeps exact touching decidable (`1.0 + 0.5` vs `1.5`).
pub fn add_margin(x: Interval, m: Interval) -> Interval {
    if m == Interval::ZERO {
        return x;
    }
    if x.lo() == x.hi() && m.lo() == m.hi() {
        let (a, b) = (x.lo(), m.lo());
        let s = a + b;
        let bb = s - a;
        let err = (a - (s - bb)) + (b - bb);
        if s.is_finite() && bb.is_finite() && err == 0.0 {
            return Interval::point(s);
        }
    }
    x + m
}

/// Sum of non-negative margins (radii, clearance) as an enclosure; exactly
/// `[0, 0]` when all are zero.
///
/// # Panics
/// If a part is not finite (scenario validation guarantees finite radii).
pub fn margin(parts: &[f64]) -> Interval {
    let mut m = Interval::ZERO;
    for &p in parts {
        if p != 0.0 {
            // sum of intervals, each bound widened by one ulp: encloses the real sum
            m = add_margin(Interval::point(p), m);
        }
    }
    m
}

/// The parameter τ of time `t` on `seg`, exact at the segment ends.
///
/// `τ(t0) = 0` and `τ(t1) = 1` exactly; elsewhere the interval quotient
/// `(t − t0)/(t1 − t0)` of [`Segment::tau`].
pub fn tau_at(seg: &Segment, t: f64) -> Interval {
    if t == seg.t0() {
        Interval::ZERO
    } else if t == seg.t1() {
        Interval::ONE
    } else {
        seg.tau(t)
    }
}

/// Coefficients of `p` written with degree `d ≥ p.degree()`.
///
/// A constant's Bernstein coefficients are all equal to it at every degree
/// (the basis sums to one), so degree 0 is broadcast exactly; other degrees
/// are elevated in interval arithmetic.
fn coeffs_at(p: &Bernstein, d: usize) -> Vec<Interval> {
    if p.degree() == d {
        p.coeffs().to_vec()
    } else if p.degree() == 0 {
        vec![p.first(); d + 1]
    } else {
        p.elevate(d).coeffs().to_vec()
    }
}

/// Encloses the coefficients of `hi − lo − m` (degrees brought to the larger).
///
/// Each coefficient is `(h_j − l_j) − m` by [`add_margin`], so differences of
/// equal points are exactly zero (touching stays decidable).
pub fn gap(hi: &Bernstein, lo: &Bernstein, m: Interval) -> Bernstein {
    let d = hi.degree().max(lo.degree());
    let (h, l) = (coeffs_at(hi, d), coeffs_at(lo, d));
    // hi − lo − m = Σ (h_j − l_j − m) B_j: the basis sums to one; negation is exact
    Bernstein::new(
        h.iter()
            .zip(&l)
            .map(|(&x, &y)| add_margin(add_margin(x, -y), -m))
            .collect(),
    )
}

/// Smallest lower bound of the coefficients: a lower bound of the polynomial
/// on the whole slab (hull property).
pub fn min_lo(p: &Bernstein) -> f64 {
    p.coeffs()
        .iter()
        .map(|c| c.lo())
        .fold(f64::INFINITY, f64::min)
}

/// Largest upper bound of the coefficients: an upper bound of the polynomial
/// on the whole slab (hull property).
pub fn max_hi(p: &Bernstein) -> f64 {
    p.coeffs()
        .iter()
        .map(|c| c.hi())
        .fold(f64::NEG_INFINITY, f64::max)
}

/// `x²` for `x ≥ 0`: the exact point when the product is exact
/// (TwoProduct: `fma(x, x, −p) = 0` proves `x·x = p`), else `[x·x]` rounded
/// outward.
fn square(x: f64) -> Interval {
    let p = x * x;
    if p.is_finite() && x.mul_add(x, -p) == 0.0 {
        return Interval::point(p);
    }
    Interval::point(x).sqr()
}

/// Encloses `m²` for an enclosure `m ⊆ [0, ∞)` of a sum of radii and
/// clearance (exact when `m` is a point whose square is exact).
fn square_of(m: Interval) -> Interval {
    if m.lo() == m.hi() {
        square(m.lo())
    } else {
        m.sqr()
    }
}

/// Encloses `Σ g_k²` for non-negative, finite `g_k` (exact when every
/// square and every partial sum is, by [`square`] and [`add_margin`]).
fn sum_of_squares(g: &[f64]) -> Interval {
    g.iter()
        .fold(Interval::ZERO, |acc, &x| add_margin(square(x), acc))
}

/// Lower bound over a slab of the gap between the closed intervals
/// `[la(t), ua(t)]` and `[lb(t), ub(t)]`: `max(0, lb − ua, la − ub)`, each
/// branch bounded below by its smallest coefficient (hull property).
fn interval_gap_lo(la: &Bernstein, ua: &Bernstein, lb: &Bernstein, ub: &Bernstein) -> f64 {
    let b_above = min_lo(&gap(lb, ua, Interval::ZERO));
    let a_above = min_lo(&gap(la, ub, Interval::ZERO));
    // NaN cannot occur (coefficients are finite or ±∞ bounds, never NaN);
    // max with 0 also maps −∞ to 0
    b_above.max(a_above).max(0.0)
}

/// Upper bound at an instant of the gap `max(0, lb − ua, la − ub)` between
/// the closed intervals `[la, ua]` and `[lb, ub]`; exactly 0 when they
/// certainly overlap (`lb ≤ ua` and `la ≤ ub` for all values), `None` if the
/// bound is not finite (it proves nothing).
fn interval_gap_hi(la: Interval, ua: Interval, lb: Interval, ub: Interval) -> Option<f64> {
    if lb.hi() <= ua.lo() && la.hi() <= ub.lo() {
        return Some(0.0);
    }
    // upper bounds of lb − ua and la − ub (exact for points by TwoSum)
    let g = add_margin(lb, -ua)
        .hi()
        .max(add_margin(la, -ub).hi())
        .max(0.0);
    g.is_finite().then_some(g)
}

/// Certification by the Euclidean bound: `Σ ĝ_k² > m²` for lower bounds
/// `ĝ_k ≥ 0` of the per-dimension gaps.
fn euclidean_clear(g_lo: &[f64], m: Interval) -> bool {
    // lower bounds are never +∞ (an interval's lo is at most f64::MAX); an
    // overflowing sum of squares is +∞, still a valid lower bound
    sum_of_squares(g_lo).lo() > square_of(m).hi()
}

/// Contact by the Euclidean bound: `Σ g_k² ≤ m²` for upper bounds `g_k` of
/// the per-dimension gaps.
pub(crate) fn euclidean_meet(g_hi: &[f64], m: Interval) -> bool {
    sum_of_squares(g_hi).hi() <= square_of(m).lo()
}

/// The tube bounds of one segment restricted to a slab `[s0, s1] ⊆ [t0, t1]`.
///
/// Invariant: `lower.len() == upper.len() == dim`; for every `t ∈ [s0, s1]`,
/// `γ^k(t)` lies in the hull of the corresponding coefficients.
#[derive(Clone, Debug)]
pub struct SlabView {
    /// Restricted `γ_L^k`, one per dimension.
    pub lower: Vec<Bernstein>,
    /// Restricted `γ_U^k`, one per dimension.
    pub upper: Vec<Bernstein>,
}

impl SlabView {
    /// Restricts `seg` to `[s0, s1]` (the caller guarantees
    /// `t0 ≤ s0 ≤ s1 ≤ t1`).
    pub fn new(seg: &Segment, s0: f64, s1: f64) -> SlabView {
        let whole = s0 == seg.t0() && s1 == seg.t1();
        let at_start = s0 == seg.t0() && s1 == seg.t0();
        let at_end = s0 == seg.t1() && s1 == seg.t1();
        let (a, b) = (tau_at(seg, s0), tau_at(seg, s1));
        let view = |p: Bernstein| {
            if whole {
                p
            } else if at_start {
                // γ(t0) = c_0 exactly (endpoint property)
                Bernstein::constant(p.first())
            } else if at_end {
                // γ(t1) = c_d exactly
                Bernstein::constant(p.last())
            } else {
                // blossoming with interval end parameters encloses the true
                // restricted coefficients (poly::Bernstein::restrict)
                let mut c = p.restrict(a, b).coeffs().to_vec();
                // the end coefficients of a restriction are the end values
                // p(τ(s0)), p(τ(s1)): exactly c_0 at t0 and c_d at t1
                let n = c.len() - 1;
                if s0 == seg.t0() {
                    c[0] = p.first();
                }
                if s1 == seg.t1() {
                    c[n] = p.last();
                }
                Bernstein::new(c)
            }
        };
        SlabView {
            lower: (0..seg.dim()).map(|k| view(seg.lower(k))).collect(),
            upper: (0..seg.dim()).map(|k| view(seg.upper(k))).collect(),
        }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }
}

/// Enclosures of the tube bounds at one instant.
#[derive(Clone, Debug)]
pub struct PointView {
    /// Encloses `γ_L^k(t)`.
    pub lower: Vec<Interval>,
    /// Encloses `γ_U^k(t)`.
    pub upper: Vec<Interval>,
}

impl PointView {
    /// Evaluates `seg` at `t ∈ [t0, t1]` (exact coefficients at the ends).
    pub fn new(seg: &Segment, t: f64) -> PointView {
        let tau = tau_at(seg, t);
        let ev = |p: Bernstein| {
            if t == seg.t0() {
                p.first()
            } else if t == seg.t1() {
                p.last()
            } else {
                // de Casteljau in interval arithmetic encloses p(τ) for all τ ∈ tau
                p.eval(tau)
            }
        };
        PointView {
            lower: (0..seg.dim()).map(|k| ev(seg.lower(k))).collect(),
            upper: (0..seg.dim()).map(|k| ev(seg.upper(k))).collect(),
        }
    }

    /// The box `R(t)` is certainly non-empty: `γ_L ≤ γ_U` for every value in
    /// the enclosures.
    pub fn certainly_nonempty(&self) -> bool {
        self.lower
            .iter()
            .zip(&self.upper)
            .all(|(l, u)| l.hi() <= u.lo())
    }

    /// Outer bounds `(lo, hi)` of `R(t)` (for counterexamples).
    pub fn outer_box(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.lower.iter().map(|i| i.lo()).collect(),
            self.upper.iter().map(|i| i.hi()).collect(),
        )
    }
}

/// Which side of the other set a tube lies on, along one dimension.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// The (first) tube is below: `other.lo − tube.hi > margin`.
    Below,
    /// The (first) tube is above: `tube.lo − other.hi > margin`.
    Above,
}

/// Pair claim on a slab: `R_a ⊕ m` and `R_b` are strictly separated along
/// dimension `k`, with `a` on `side` of `b`. `m = r_a + r_b + c`.
pub fn separation_tube_tube(a: &SlabView, b: &SlabView, m: Interval, k: usize, side: Side) -> bool {
    let g = match side {
        // γ_L^{b,k} − γ_U^{a,k} − m > 0 on the slab
        Side::Below => gap(&b.lower[k], &a.upper[k], m),
        // γ_L^{a,k} − γ_U^{b,k} − m > 0 on the slab
        Side::Above => gap(&a.lower[k], &b.upper[k], m),
    };
    min_lo(&g) > 0.0
}

/// Pair claim on a slab, by the Euclidean bound: the squared Euclidean
/// distance between the boxes `R_a(t)` and `R_b(t)` exceeds `m²` for every
/// `t` in the slab (`Σ ĝ_k² > m²`, `ĝ_k` lower bounds of the per-dimension
/// gaps; the witness separation `euclidean`). Certifies slabs near a
/// diagonal corner that no single axis separates.
pub fn separation_tube_tube_euclidean(a: &SlabView, b: &SlabView, m: Interval) -> bool {
    let g: Vec<f64> = (0..a.dim())
        .map(|k| interval_gap_lo(&a.lower[k], &a.upper[k], &b.lower[k], &b.upper[k]))
        .collect();
    euclidean_clear(&g, m)
}

/// Pair at an instant: the round bodies certainly meet: both boxes are
/// non-empty and the squared Euclidean distance between `R_a(t)` and
/// `R_b(t)` is certainly at most `m²` (`m = r_a + r_b + c`; touching is
/// contact). Then there are states `x ∈ R_a(t)`, `y ∈ R_b(t)` with
/// `|x − y| ≤ r_a + r_b + c`.
pub fn collision_tube_tube_at(a: &PointView, b: &PointView, m: Interval) -> bool {
    if !(a.certainly_nonempty() && b.certainly_nonempty()) {
        return false;
    }
    let mut g = Vec::with_capacity(a.lower.len());
    for k in 0..a.lower.len() {
        match interval_gap_hi(a.lower[k], a.upper[k], b.lower[k], b.upper[k]) {
            Some(x) => g.push(x),
            None => return false,
        }
    }
    euclidean_meet(&g, m)
}

/// Box obstacle on a slab: `R ⊕ ρ` is strictly separated from the box `o`
/// along dimension `k` (`side` of the tube relative to the box).
pub fn clearance_tube_box(v: &SlabView, o: &IBox, rho: Interval, k: usize, side: Side) -> bool {
    let g = match side {
        // o.lo − γ_U − ρ > 0
        Side::Below => gap(&Bernstein::constant(o.get(k).lo_point()), &v.upper[k], rho),
        // γ_L − o.hi − ρ > 0
        Side::Above => gap(&v.lower[k], &Bernstein::constant(o.get(k).hi_point()), rho),
    };
    min_lo(&g) > 0.0
}

/// Box obstacle on a slab, by the Euclidean bound: the squared Euclidean
/// distance between `R(t)` and the box `o` exceeds `ρ²` (`ρ = r + c`) for
/// every `t` in the slab (witness separation `euclidean`).
pub fn clearance_tube_box_euclidean(v: &SlabView, o: &IBox, rho: Interval) -> bool {
    let g: Vec<f64> = (0..v.dim())
        .map(|k| {
            let (lo, hi) = (o.get(k).lo_point(), o.get(k).hi_point());
            interval_gap_lo(
                &v.lower[k],
                &v.upper[k],
                &Bernstein::constant(lo),
                &Bernstein::constant(hi),
            )
        })
        .collect();
    euclidean_clear(&g, rho)
}

/// Box obstacle at an instant: the body certainly meets the closed box `o`:
/// `R(t)` is non-empty and its squared Euclidean distance to `o` is
/// certainly at most `ρ²`.
pub fn collision_tube_box_at(v: &PointView, o: &IBox, rho: Interval) -> bool {
    if !v.certainly_nonempty() {
        return false;
    }
    let mut g = Vec::with_capacity(v.lower.len());
    for k in 0..v.lower.len() {
        let (lo, hi) = (o.get(k).lo_point(), o.get(k).hi_point());
        match interval_gap_hi(v.lower[k], v.upper[k], lo, hi) {
            Some(x) => g.push(x),
            None => return false,
        }
    }
    euclidean_meet(&g, rho)
}

/// Ball obstacle on a slab: the squared Euclidean distance from the centre
/// `p` to the box `R(t)` exceeds `(radius + ρ)²` for every `t` in the slab
/// (`ρ = r + c`: the body ball and the obstacle ball keep clearance `c`).
///
/// Per dimension the distance is `g_k = max(0, γ_L − p_k, p_k − γ_U)`;
/// each branch is bounded below by the smallest coefficient of its
/// polynomial, so `Σ g_k² ≥ Σ ĝ_k²` with `ĝ_k = max(0, lower bounds)`. No
/// square root is needed.
pub fn clearance_tube_ball(v: &SlabView, p: &[Interval], radius: Interval, rho: Interval) -> bool {
    let g: Vec<f64> = p
        .iter()
        .enumerate()
        .map(|(k, &pk)| {
            let c = Bernstein::constant(pk);
            interval_gap_lo(&v.lower[k], &v.upper[k], &c, &c)
        })
        .collect();
    euclidean_clear(&g, add_margin(radius, rho))
}

/// Ball obstacle at an instant: `R(t)` is non-empty and the squared
/// distance from `p` to it is certainly `≤ (radius + ρ)²`: the box point
/// nearest to the centre is a state whose body meets the closed ball
/// (clearance included).
pub fn collision_tube_ball_at(
    v: &PointView,
    p: &[Interval],
    radius: Interval,
    rho: Interval,
) -> bool {
    if !v.certainly_nonempty() {
        return false;
    }
    let mut g = Vec::with_capacity(p.len());
    for (k, &pk) in p.iter().enumerate() {
        // an overflowed (infinite) upper bound proves nothing
        match interval_gap_hi(v.lower[k], v.upper[k], pk, pk) {
            Some(x) => g.push(x),
            None => return false,
        }
    }
    euclidean_meet(&g, add_margin(radius, rho))
}

/// Convex obstacle on a slab: the hyperplane with normal `n` separates: for
/// every hull point `n·p < min over R(t) ⊕ ρ of n·x` for every `t` in the slab.
///
/// The minimum of `n·x` over a box is `Σ_k n_k · (n_k ≥ 0 ? γ_L^k − ρ : γ_U^k + ρ)`,
/// a polynomial in `t` whose Bernstein coefficients are formed in interval
/// arithmetic; its smallest coefficient bounds it below on the slab.
pub fn clearance_tube_hull(
    v: &SlabView,
    points: &crate::geometry::Points,
    rho: Interval,
    n: &[f64],
) -> bool {
    if n.len() != v.dim()
        || points.iter().any(|p| p.len() != n.len())
        || n.iter().any(|x| !x.is_finite())
    {
        return false;
    }
    let mut support = f64::NEG_INFINITY;
    for p in points {
        let mut s = Interval::ZERO;
        for (k, &pk) in p.iter().enumerate() {
            s += Interval::point(n[k]) * Interval::point(pk);
        }
        support = support.max(s.hi());
    }
    let mut q = Bernstein::constant(Interval::ZERO);
    for (k, &nk) in n.iter().enumerate() {
        if nk == 0.0 {
            continue;
        }
        let ni = Interval::point(nk);
        let side = if nk > 0.0 {
            v.lower[k].add_const(-rho)
        } else {
            v.upper[k].add_const(rho)
        };
        q = q.add(&side.scale(ni));
    }
    min_lo(&q) > support
}

/// Convex obstacle at an instant: `R(t) ⊕ ρ` certainly contains a point of
/// the hull: one of the given points, or the point `Σ λ_j p_j / Σ λ_j` for the
/// (untrusted) non-negative weights `lambda`, enclosed in interval arithmetic.
pub fn collision_tube_hull_at(
    v: &PointView,
    points: &crate::geometry::Points,
    rho: Interval,
    lambda: Option<&[f64]>,
) -> bool {
    if !v.certainly_nonempty() {
        return false;
    }
    let inside = |x: &[Interval]| {
        x.iter().enumerate().all(|(k, &xk)| {
            // γ_L − ρ ≤ x ≤ γ_U + ρ for all values
            (v.lower[k] - rho).hi() <= xk.lo() && xk.hi() <= add_margin(v.upper[k], rho).lo()
        })
    };
    for p in points {
        let x: Vec<Interval> = p.iter().map(|&c| Interval::point(c)).collect();
        if x.len() == v.lower.len() && inside(&x) {
            return true;
        }
    }
    if let Some(l) = lambda {
        if l.len() != points.len() || l.iter().any(|w| !(w.is_finite() && *w >= 0.0)) {
            return false;
        }
        let mut sum = Interval::ZERO;
        for &w in l {
            sum += Interval::point(w);
        }
        let d = v.lower.len();
        let mut x = Vec::with_capacity(d);
        for k in 0..d {
            let mut s = Interval::ZERO;
            for (p, &w) in points.iter().zip(l) {
                s += Interval::point(w) * Interval::point(p[k]);
            }
            // a convex combination of hull points lies in the hull; the quotient
            // encloses it for the exact weights
            match s.checked_div(sum) {
                Some(q) => x.push(q),
                None => return false,
            }
        }
        return inside(&x);
    }
    false
}

/// Containment on a slab: `R(t) ⊕ ρ ⊆ x` (closed) for every `t` in the slab.
pub fn containment_tube_box(v: &SlabView, x: &IBox, rho: Interval) -> bool {
    (0..v.dim()).all(|k| {
        // γ_L − x.lo − ρ ≥ 0 and x.hi − γ_U − ρ ≥ 0
        min_lo(&gap(
            &v.lower[k],
            &Bernstein::constant(x.get(k).lo_point()),
            rho,
        )) >= 0.0
            && min_lo(&gap(
                &Bernstein::constant(x.get(k).hi_point()),
                &v.upper[k],
                rho,
            )) >= 0.0
    })
}

/// Containment at an instant: `R(t) ⊕ ρ ⊄ x` certainly (the box is
/// non-empty and pokes out of `x` in some dimension).
pub fn escape_tube_box_at(v: &PointView, x: &IBox, rho: Interval) -> bool {
    v.certainly_nonempty()
        && (0..v.lower.len()).any(|k| {
            // γ_L − ρ < x.lo, i.e. γ_L < x.lo + ρ; or γ_U + ρ > x.hi
            v.lower[k].hi() < add_margin(x.get(k).lo_point(), rho).lo()
                || add_margin(v.upper[k], rho).lo() > x.get(k).hi()
        })
}

/// Width on a slab: `γ_U^k − γ_L^k ≥ w_min` in every dimension.
pub fn width_tube(v: &SlabView, wmin: Interval) -> bool {
    (0..v.dim()).all(|k| min_lo(&gap(&v.upper[k], &v.lower[k], wmin)) >= 0.0)
}

/// Width at an instant: `γ_U^k − γ_L^k < w_min` certainly in some dimension.
pub fn narrow_tube_at(v: &PointView, wmin: Interval) -> bool {
    (0..v.lower.len()).any(|k| v.upper[k].hi() < add_margin(v.lower[k], wmin).lo())
}

/// Width cap on a slab: `γ_U^k − γ_L^k ≤ w_max` for every `t` and every
/// dimension `k`, from the coefficients of `γ_L^k + w_max − γ_U^k` (all
/// lower bounds `≥ 0`; touching the cap is allowed).
pub fn max_width_tube(v: &SlabView, wmax: Interval) -> bool {
    (0..v.dim()).all(|k| min_lo(&gap(&v.lower[k], &v.upper[k], -wmax)) >= 0.0)
}

/// Width cap at an instant: `γ_U^k − γ_L^k > w_max` certainly in some
/// dimension.
pub fn wide_tube_at(v: &PointView, wmax: Interval) -> bool {
    (0..v.lower.len()).any(|k| v.upper[k].lo() > add_margin(v.lower[k], wmax).hi())
}

/// Point intervals of the bounds of one dimension of a box.
trait Bounds {
    fn lo_point(self) -> Interval;
    fn hi_point(self) -> Interval;
}

impl Bounds for Interval {
    fn lo_point(self) -> Interval {
        Interval::point(self.lo())
    }
    fn hi_point(self) -> Interval {
        Interval::point(self.hi())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(v: &[Vec<f64>]) -> crate::geometry::Points {
        crate::geometry::Points::from_rows(v).expect("rows of one length")
    }

    fn seg(lo: &[f64], hi: &[f64]) -> Segment {
        Segment::new(0.0, 1.0, vec![lo.to_vec()], vec![hi.to_vec()]).unwrap()
    }

    /// The still square `[lo, hi]²` over `[0, 1]` s (2-D).
    fn square_box(lo: f64, hi: f64) -> Segment {
        Segment::new(0.0, 1.0, vec![vec![lo], vec![lo]], vec![vec![hi], vec![hi]]).unwrap()
    }

    #[test]
    fn gap_of_exactly_touching_constants_is_not_positive() {
        let a = SlabView::new(&seg(&[0.0], &[1.0]), 0.0, 1.0);
        let b = SlabView::new(&seg(&[1.0], &[2.0]), 0.0, 1.0);
        assert!(!separation_tube_tube(
            &a,
            &b,
            Interval::ZERO,
            0,
            Side::Below
        ));
        let pa = PointView::new(&seg(&[0.0], &[1.0]), 0.5);
        let pb = PointView::new(&seg(&[1.0], &[2.0]), 0.5);
        assert!(collision_tube_tube_at(&pa, &pb, Interval::ZERO));
    }

    #[test]
    fn tiny_gap_is_separated_and_not_a_collision() {
        let a = SlabView::new(&seg(&[0.0, 0.0], &[1.0, 1.0]), 0.0, 1.0);
        let b = SlabView::new(&seg(&[1.0 + 1e-9], &[2.0]), 0.0, 1.0);
        assert!(separation_tube_tube(&a, &b, Interval::ZERO, 0, Side::Below));
        assert!(!separation_tube_tube(
            &a,
            &b,
            Interval::ZERO,
            0,
            Side::Above
        ));
        assert!(!separation_tube_tube(
            &a,
            &b,
            Interval::point(1e-8),
            0,
            Side::Below
        ));
    }

    #[test]
    fn ball_distance_without_square_roots() {
        // box [0,1]^2, ball at (2, 2), radius sqrt(2) - 0.01 misses; sqrt(2) + 0.01 hits
        let s = square_box(0.0, 1.0);
        let v = SlabView::new(&s, 0.0, 1.0);
        let p = [Interval::point(2.0), Interval::point(2.0)];
        let r2 = std::f64::consts::SQRT_2;
        assert!(clearance_tube_ball(
            &v,
            &p,
            Interval::point(r2 - 0.01),
            Interval::ZERO
        ));
        assert!(!clearance_tube_ball(
            &v,
            &p,
            Interval::point(r2 + 0.01),
            Interval::ZERO
        ));
        let pv = PointView::new(&s, 0.5);
        assert!(collision_tube_ball_at(
            &pv,
            &p,
            Interval::point(r2 + 0.01),
            Interval::ZERO
        ));
        assert!(!collision_tube_ball_at(
            &pv,
            &p,
            Interval::point(r2 - 0.01),
            Interval::ZERO
        ));
    }

    #[test]
    fn diagonal_boxes_are_separated_by_the_euclidean_bound_only() {
        // [0,1]² and [1.5,2]²: gap 0.5 per axis, Euclidean 0.5·√2 ≈ 0.707
        let a = square_box(0.0, 1.0);
        let b = square_box(1.5, 2.0);
        let (va, vb) = (SlabView::new(&a, 0.0, 1.0), SlabView::new(&b, 0.0, 1.0));
        let (pa, pb) = (PointView::new(&a, 0.5), PointView::new(&b, 0.5));
        let m = Interval::point(0.6);
        for k in 0..2 {
            for side in [Side::Below, Side::Above] {
                assert!(!separation_tube_tube(&va, &vb, m, k, side));
            }
        }
        assert!(separation_tube_tube_euclidean(&va, &vb, m));
        assert!(!collision_tube_tube_at(&pa, &pb, m));
        // m = 0.75 > 0.707: the bodies meet
        let m = Interval::point(0.75);
        assert!(!separation_tube_tube_euclidean(&va, &vb, m));
        assert!(collision_tube_tube_at(&pa, &pb, m));
        // m = 0.5 exactly: 0.5 along each axis is touching in the max norm
        // (refuted by the old rule), 0.707 in the Euclidean one: certified
        let m = Interval::point(0.5);
        assert!(separation_tube_tube_euclidean(&va, &vb, m));
        assert!(!collision_tube_tube_at(&pa, &pb, m));
    }

    #[test]
    fn exact_squares_keep_touching_decidable() {
        assert_eq!(square(0.5), Interval::point(0.25));
        assert_eq!(sum_of_squares(&[0.5, 0.5]), Interval::point(0.5));
        // 0.1² is not a double: an outward enclosure
        let s = square(0.1);
        assert!(s.lo() < s.hi() && s.lo() <= 0.01 && 0.01 <= s.hi());
        // gaps of boxes [0,1] and [1.5,2] (points): exactly 0.5
        let g = interval_gap_hi(
            Interval::point(0.0),
            Interval::point(1.0),
            Interval::point(1.5),
            Interval::point(2.0),
        );
        assert_eq!(g, Some(0.5));
        // overlapping intervals: exactly 0
        let g = interval_gap_hi(
            Interval::point(0.0),
            Interval::point(1.0),
            Interval::point(1.0),
            Interval::point(2.0),
        );
        assert_eq!(g, Some(0.0));
    }

    #[test]
    fn hull_separated_by_diagonal_plane_only() {
        let s = square_box(1.2, 1.5);
        let v = SlabView::new(&s, 0.0, 1.0);
        let tri = vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![0.0, 2.0]];
        assert!(clearance_tube_hull(
            &v,
            &rows(&tri),
            Interval::ZERO,
            &[1.0, 1.0]
        ));
        assert!(!clearance_tube_hull(
            &v,
            &rows(&tri),
            Interval::ZERO,
            &[1.0, 0.0]
        ));
        assert!(!clearance_tube_hull(
            &v,
            &rows(&tri),
            Interval::point(0.3),
            &[1.0, 1.0]
        ));
    }
}
