//! Broad phase for pairs (docs/design.md §3.3): space-time AABBs per segment (time
//! interval × coefficient hull, inflated by `r + c/2`), sweep-and-prune on
//! time buckets, then on the first space dimension.
//!
//! The sweep itself (bucketing, sorting) only selects which pairs go to the
//! narrow phase; it is not trusted. A pair is certified by the broad phase
//! only through [`verify_broad`] — a short, TRUSTED merge over the two
//! segment lists — which the witness checker runs again.

use crate::interval::Interval;
use crate::tube::{Segment, Tube};

use super::details::{add_margin, margin};

/// A segment's space-time box, inflated by `ρ` (outward rounded).
#[derive(Clone, Debug)]
pub struct SegmentBox {
    /// Time interval `[t0, t1]` (closed).
    pub t: [f64; 2],
    /// Lower corner of the inflated coefficient hull.
    pub lo: Vec<f64>,
    /// Upper corner of the inflated coefficient hull.
    pub hi: Vec<f64>,
}

/// TRUSTED. The inflated hull of a segment: `[min c(γ_L) − ρ, max c(γ_U) + ρ]`
/// per dimension, which contains `R(t) ⊕ ρ` for every `t ∈ [t0, t1]` (hull
/// property; the inflation is rounded outward).
pub fn segment_box(seg: &Segment, rho: Interval) -> SegmentBox {
    let d = seg.dim();
    let mut lo = Vec::with_capacity(d);
    let mut hi = Vec::with_capacity(d);
    for k in 0..d {
        let l = seg
            .lower_coeffs(k)
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let u = seg
            .upper_coeffs(k)
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        // interval subtraction/addition round outward: the bounds enclose l − ρ and u + ρ
        lo.push((Interval::point(l) - rho).lo().min(l));
        hi.push(add_margin(Interval::point(u), rho).hi());
    }
    SegmentBox {
        t: [seg.t0(), seg.t1()],
        lo,
        hi,
    }
}

/// The per-agent inflation `r + c/2`: two of them add up to `r_a + r_b + c`.
pub fn half_margin(radius: f64, clearance: f64) -> Interval {
    if clearance == 0.0 {
        margin(&[radius])
    } else {
        // c/2 enclosed by the interval product (halving is exact except for subnormals)
        let half = Interval::point(clearance) * Interval::point(0.5);
        add_margin(half, margin(&[radius]))
    }
}

/// Strictly separated in some dimension (`hi < lo'` or `hi' < lo`).
fn separated(a: &SegmentBox, b: &SegmentBox) -> bool {
    a.lo.iter()
        .zip(&a.hi)
        .zip(b.lo.iter().zip(&b.hi))
        .any(|((al, ah), (bl, bh))| ah < bl || bh < al)
}

/// The inflated boxes of every segment of a tube, in time order.
pub fn segment_boxes(tube: &Tube, rho: Interval) -> Vec<SegmentBox> {
    tube.segments()
        .iter()
        .map(|s| segment_box(s, rho))
        .collect()
}

/// TRUSTED. The pair is disjoint over `[0, H]` by the broad phase: for every
/// two segments of `a` and `b` that share a merged slab, the inflated boxes
/// (by `ρ_a = r_a + c/2` and `ρ_b = r_b + c/2`) are strictly separated in some
/// dimension. Linear in the number of segments.
pub fn verify_broad(a: &Tube, rho_a: Interval, b: &Tube, rho_b: Interval) -> bool {
    verify_broad_boxes(&segment_boxes(a, rho_a), &segment_boxes(b, rho_b))
}

/// TRUSTED. [`verify_broad`] on boxes computed by [`segment_boxes`].
pub fn verify_broad_boxes(sa: &[SegmentBox], sb: &[SegmentBox]) -> bool {
    let (mut i, mut j) = (0, 0);
    while i < sa.len() && j < sb.len() {
        if !separated(&sa[i], &sb[j]) {
            return false;
        }
        // advance whichever segment ends first (both at a common breakpoint)
        let (ea, eb) = (sa[i].t[1], sb[j].t[1]);
        if ea <= eb {
            i += 1;
        }
        if eb <= ea {
            j += 1;
        }
    }
    true
}
