//! Geometry: the shape types ([`shape`]: boxes, balls, convex hulls) and the
//! UNTRUSTED floating-point queries between them: parry-backed hulls,
//! intersection, distance and separating normals ([`collide`]), and the
//! convex weights parry does not offer ([`float`]).
//!
//! `geometry` imports only `interval` (for [`Aabb::to_ibox`]); `scenario`
//! builds on it. The float queries are advice for validation and the
//! producers; where the checker uses one (a separating normal, hull weights)
//! it re-proves the answer in interval arithmetic.

pub mod collide;
pub mod float;
pub mod shape;

pub use collide::{box_meets_shape, separating_normal, Collider, Hull};
pub use float::hull_weights_in_box;
pub use shape::{Aabb, Points, Shape};
