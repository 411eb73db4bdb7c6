//! Exact rational arithmetic for the property tests of the trusted kernel:
//! the rational value of a double, and whether an interval holds a real.

#![allow(dead_code)]

use num_rational::BigRational;
use tubecert::interval::Interval;

/// An exact rational.
pub type Q = BigRational;

/// The exact rational value of a finite double.
pub fn q(x: f64) -> Q {
    Q::from_float(x).expect("only finite doubles are converted")
}

/// The real `v` lies in `r` (an infinite bound admits every real on its side).
pub fn holds(r: Interval, v: &Q) -> bool {
    let lo_ok = r.lo() == f64::NEG_INFINITY || (r.lo().is_finite() && q(r.lo()) <= *v);
    let hi_ok = r.hi() == f64::INFINITY || (r.hi().is_finite() && *v <= q(r.hi()));
    lo_ok && hi_ok
}
