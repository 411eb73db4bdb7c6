//! TRUSTED interface, UNTRUSTED answers. What the checker asks a producer
//! while it decides a convex obstacle: a hyperplane normal that may
//! separate the hull from a box (to prove a slab), and convex weights of a
//! hull point that may lie in a box (to refute at an instant).
//!
//! The checker re-proves every answer in interval arithmetic
//! ([`details::clearance_tube_hull`](super::details::clearance_tube_hull),
//! [`details::collision_tube_hull_at`](super::details::collision_tube_hull_at)),
//! so **any** implementation is sound: a wrong or missing answer can only
//! leave a slab unproved or an instant unrefuted (`proofs/soundness.md` §2,
//! §3), never certify or refute a claim that does not hold. The trusted files
//! name only this trait; the floating-point implementation the commands use
//! ([`GeometryAdvice`](super::GeometryAdvice): parry's GJK, a Clarabel LP) is
//! passed in by its caller.

use crate::geometry::Points;

/// Proposals for convex obstacles (see the module documentation).
pub trait Advice: Sync {
    /// The normal `n` of a hyperplane with the hull of `points` on the side
    /// `n·x < h` and the box `[lo, hi]` on `n·x > h`, if one is found.
    fn separating_normal(&self, points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>>;

    /// Non-negative weights `λ` (one per point) with `Σλp/Σλ` in the box
    /// `[lo, hi]`, if such a combination is found.
    fn hull_weights(&self, points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>>;
}

/// No proposals: convex obstacles are then refuted only at a vertex and
/// never proved. For claims that take no advice (pairs, boxes, balls,
/// containment, widths).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoAdvice;

impl Advice for NoAdvice {
    fn separating_normal(&self, _: &Points, _: &[f64], _: &[f64]) -> Option<Vec<f64>> {
        None
    }

    fn hull_weights(&self, _: &Points, _: &[f64], _: &[f64]) -> Option<Vec<f64>> {
        None
    }
}
