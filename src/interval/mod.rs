//! TRUSTED. Outward-rounded interval arithmetic on `f64`.
//!
//! Every safety claim tubecert makes is proved with this kernel, so it is kept
//! small enough to audit line by line. The rule is the one of docs/design.md §3.2: each
//! bound of `+ − × ÷` is the round-to-nearest IEEE result widened by one ulp with
//! [`f64::next_down`] / [`f64::next_up`]. A correctly rounded result lies within
//! half an ulp of the exact value, so the widened interval encloses the exact
//! result. Why this holds at every edge (overflow, underflow, subnormals, signed
//! zeros, infinite bounds) is argued in `proofs/interval.md`; the property tests
//! in `tests/interval_exact.rs` compare every operation against exact rational
//! arithmetic.
//!
//! Users: `poly` (Bernstein coefficients), `tube` (enclosures over time windows),
//! `check` (obligations) and `cert` verification. Producers (synthesis,
//! negotiation, falsification) may use plain `f64` and never need this module.
//!
//! There is deliberately no `From<f64>` and no arithmetic between `f64` and
//! [`Interval`]: every conversion is an explicit [`Interval::point`], so that
//! floating-point values cannot slip silently into a proof.

mod ibox;

/// Why every operation of this module encloses the exact result
/// (`proofs/interval.md`; its example runs as a doc test).
#[doc = include_str!("../../proofs/interval.md")]
pub mod proof {}

pub use ibox::IBox;

use std::fmt;

/// A closed interval `[lo, hi]` of the extended reals.
///
/// Invariant, enforced by every constructor: neither bound is NaN and
/// `lo ≤ hi`. Bounds may be infinite (an overflowed bound becomes ±∞, which is
/// still a sound enclosure); `[+∞, +∞]` and `[−∞, −∞]` are never produced.
#[derive(Clone, Copy, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

/// Why an [`Interval`] could not be built from two bounds.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IntervalError {
    /// A bound was NaN.
    #[error("interval bound is NaN")]
    NaN,
    /// `lo > hi`.
    #[error("interval lower bound {lo} is greater than upper bound {hi}")]
    Inverted {
        /// The offending lower bound.
        lo: f64,
        /// The offending upper bound.
        hi: f64,
    },
    /// A degenerate interval at an infinity (not a set of reals).
    #[error("interval [{0}, {0}] contains no real number")]
    NoReal(f64),
}

/// Widens a round-to-nearest lower bound by one ulp.
#[inline]
fn down(x: f64) -> f64 {
    // next_down(+inf) = MAX; a finite exact value rounded to +inf is ≥ MAX,
    // so MAX is still a valid lower bound.
    x.next_down()
}

/// Widens a round-to-nearest upper bound by one ulp.
#[inline]
fn up(x: f64) -> f64 {
    x.next_up()
}

impl Interval {
    /// `[0, 0]`.
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };
    /// `[1, 1]`.
    pub const ONE: Interval = Interval { lo: 1.0, hi: 1.0 };
    /// `[0, 1]`, the Bernstein parameter domain.
    pub const UNIT: Interval = Interval { lo: 0.0, hi: 1.0 };
    /// `[−∞, +∞]`: nothing is known.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// The interval `[lo, hi]`, checking the invariant.
    pub fn new(lo: f64, hi: f64) -> Result<Interval, IntervalError> {
        if lo.is_nan() || hi.is_nan() {
            return Err(IntervalError::NaN);
        }
        if lo > hi {
            return Err(IntervalError::Inverted { lo, hi });
        }
        if lo == hi && lo.is_infinite() {
            return Err(IntervalError::NoReal(lo));
        }
        Ok(Interval { lo, hi })
    }

    /// The degenerate interval `[x, x]` of a finite number.
    ///
    /// # Panics
    /// If `x` is not finite: a non-finite value in trusted code is a defect of
    /// the caller, which must validate its input first (see [`Interval::try_point`]).
    pub fn point(x: f64) -> Interval {
        Self::try_point(x).expect("Interval::point needs a finite value; validate input first")
    }

    /// The degenerate interval `[x, x]`, or `None` if `x` is not finite.
    pub fn try_point(x: f64) -> Option<Interval> {
        x.is_finite().then_some(Interval { lo: x, hi: x })
    }

    /// Lower bound.
    #[inline]
    pub fn lo(self) -> f64 {
        self.lo
    }

    /// Upper bound.
    #[inline]
    pub fn hi(self) -> f64 {
        self.hi
    }

    /// Both bounds finite.
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// `hi − lo`, rounded up (an upper bound on the true width).
    pub fn width_up(self) -> f64 {
        up(self.hi - self.lo)
    }

    /// A point inside the interval near its middle (not an enclosure of anything;
    /// used to choose where to bisect or evaluate).
    pub fn mid(self) -> f64 {
        if self.lo == f64::NEG_INFINITY || self.hi == f64::INFINITY {
            if self.lo.is_finite() {
                return self.lo;
            }
            if self.hi.is_finite() {
                return self.hi;
            }
            return 0.0;
        }
        // lo/2 + hi/2 cannot overflow; the result lies in [lo, hi] because
        // halving is exact except for subnormals, where we clamp.
        (self.lo * 0.5 + self.hi * 0.5).clamp(self.lo, self.hi)
    }

    /// `x ∈ self`.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// `other ⊆ self`.
    pub fn encloses(self, other: Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// Every element of `self` is strictly less than every element of `other`.
    pub fn certainly_lt(self, other: Interval) -> bool {
        self.hi < other.lo
    }

    /// Every element is strictly positive.
    pub fn certainly_pos(self) -> bool {
        self.lo > 0.0
    }

    /// Every element is `≤ 0` (so "`> 0`" certainly fails).
    pub fn certainly_nonpos(self) -> bool {
        self.hi <= 0.0
    }

    /// The smallest interval containing both.
    pub fn hull(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// `self ∩ other`, or `None` if they are disjoint.
    pub fn intersect(self, other: Interval) -> Option<Interval> {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// Elementwise minimum `{min(x, y)}`: exact, no rounding involved.
    pub fn min(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    /// Elementwise maximum `{max(x, y)}`: exact, no rounding involved.
    pub fn max(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// `{x²}`, with a non-negative lower bound (tighter than `self * self`).
    pub fn sqr(self) -> Interval {
        let a = self.lo.abs();
        let b = self.hi.abs();
        let (small, large) = if a <= b { (a, b) } else { (b, a) };
        if self.lo <= 0.0 && 0.0 <= self.hi {
            // 0 is attained; the largest square is at the bound farther from 0.
            Interval {
                lo: 0.0,
                hi: up(large * large),
            }
        } else {
            // x ↦ x² is monotone on each side of 0; squares are ≥ 0 so the
            // widened lower bound is clamped at 0.
            Interval {
                lo: down(small * small).max(0.0),
                hi: up(large * large),
            }
        }
    }

    /// `{|x|}`: exact.
    pub fn abs(self) -> Interval {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval {
                lo: 0.0,
                hi: (-self.lo).max(self.hi),
            }
        }
    }

    /// `{x / y}`, or `None` if `other` contains 0 (the quotient is unbounded).
    pub fn checked_div(self, other: Interval) -> Option<Interval> {
        if other.lo <= 0.0 && 0.0 <= other.hi {
            return None;
        }
        // y has one sign, so x/y is monotone in each argument on the box and
        // its extremes are among the four corner quotients; each corner is
        // rounded to nearest and widened by one ulp.
        let q = [
            self.lo / other.lo,
            self.lo / other.hi,
            self.hi / other.lo,
            self.hi / other.hi,
        ];
        Some(corners(q))
    }
}

/// Hull of four corner results, each widened by one ulp. A NaN corner (only
/// `∞/∞` can make one; products treat `0·∞` as 0) gives up: `[−∞, +∞]`.
fn corners(q: [f64; 4]) -> Interval {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in q {
        if v.is_nan() {
            return Interval::ENTIRE;
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    Interval {
        lo: down(lo),
        hi: up(hi),
    }
}

/// Product of two bounds where `0 · ±∞` means 0: an infinite bound stands for
/// "arbitrarily large", and zero times any real is zero.
#[inline]
fn mul_bound(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        a * b
    }
}

impl std::ops::Neg for Interval {
    type Output = Interval;
    /// `−[a,b] = [−b, −a]`: exact.
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl std::ops::Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        // [a,b] + [c,d] = [a+c, b+d]; each bound widened by one ulp.
        // ∞ + (−∞) cannot occur: no interval has lo = +∞ or hi = −∞.
        Interval {
            lo: down(self.lo + o.lo),
            hi: up(self.hi + o.hi),
        }
    }
}

impl std::ops::Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        // [a,b] − [c,d] = [a−d, b−c]; each bound widened by one ulp.
        Interval {
            lo: down(self.lo - o.hi),
            hi: up(self.hi - o.lo),
        }
    }
}

impl std::ops::Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        // x·y is bilinear, so its extremes over the box are at the four
        // corners; each corner rounded to nearest, the hull widened by one ulp.
        // Corners that are 0 stay exact zeros below, so widening 0 by one ulp is
        // only over-cautious, never unsound.
        let q = [
            mul_bound(self.lo, o.lo),
            mul_bound(self.lo, o.hi),
            mul_bound(self.hi, o.lo),
            mul_bound(self.hi, o.hi),
        ];
        corners(q)
    }
}

impl std::ops::AddAssign for Interval {
    fn add_assign(&mut self, o: Interval) {
        *self = *self + o;
    }
}

impl fmt::Debug for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:?}, {:?}]", self.lo, self.hi)
    }
}

impl fmt::Display for Interval {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}]", self.lo, self.hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructor_rejects_nan_and_inverted_bounds() {
        assert_eq!(Interval::new(f64::NAN, 1.0), Err(IntervalError::NaN));
        assert!(matches!(
            Interval::new(2.0, 1.0),
            Err(IntervalError::Inverted { .. })
        ));
        assert!(Interval::new(f64::INFINITY, f64::INFINITY).is_err());
        assert!(Interval::try_point(f64::NAN).is_none());
        assert!(Interval::try_point(f64::INFINITY).is_none());
    }

    #[test]
    fn addition_of_one_tenth_encloses_three_tenths() {
        let a = Interval::point(0.1) + Interval::point(0.2);
        // 0.1 + 0.2 rounds to 0.30000000000000004; the exact sum of the two
        // doubles is slightly above 0.3 but the enclosure must hold it.
        assert!(a.lo() < 0.30000000000000004 && a.hi() > 0.30000000000000004);
        assert!(a.width_up() < 1e-15);
    }

    #[test]
    fn zero_times_unbounded_is_zero_not_nan() {
        let z = Interval::ZERO * Interval::ENTIRE;
        assert!(z.lo() <= 0.0 && z.hi() >= 0.0);
        assert!(z.is_finite());
    }

    #[test]
    fn division_by_interval_containing_zero_is_refused() {
        assert!(Interval::ONE
            .checked_div(Interval::new(-1.0, 1.0).unwrap())
            .is_none());
        assert!(Interval::ONE.checked_div(Interval::ZERO).is_none());
        let q = Interval::ONE.checked_div(Interval::point(3.0)).unwrap();
        assert!(q.contains(1.0 / 3.0));
    }

    #[test]
    fn overflow_gives_infinite_but_sound_bounds() {
        let m = Interval::point(f64::MAX);
        let s = m + m;
        assert_eq!(s.hi(), f64::INFINITY);
        assert_eq!(s.lo(), f64::MAX);
        let p = m * m;
        assert_eq!(p.hi(), f64::INFINITY);
    }

    #[test]
    fn square_is_non_negative_and_tight_across_zero() {
        let s = Interval::new(-2.0, 1.0).unwrap().sqr();
        assert_eq!(s.lo(), 0.0);
        assert!(s.hi() >= 4.0 && s.hi() < 4.0 + 1e-14);
        let t = Interval::new(-3.0, -2.0).unwrap().sqr();
        assert!(t.lo() <= 4.0 && t.lo() > 4.0 - 1e-14);
    }
}
