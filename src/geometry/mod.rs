//! Geometry: the shape types ([`shape`]: boxes, balls, convex hulls) and the
//! UNTRUSTED floating-point intersection tests between them ([`float`]).
//!
//! `geometry` imports only `interval` (for [`Aabb::to_ibox`]); `scenario`
//! builds on it. The float tests are advice for validation and the producers;
//! where the checker uses one (a separating normal, hull weights) it re-proves
//! the answer in interval arithmetic.

pub mod float;
pub mod shape;

pub use float::*;
pub use shape::{Aabb, Shape};
