//! The shape types of scenarios: axis-aligned boxes, balls and convex hulls
//! of points, with their plain-`f64` helpers (centre, size, bounding box).
//!
//! These are data, not proofs: [`Aabb::to_ibox`] hands a box to the trusted
//! interval kernel exactly; every other helper is for producers.

use serde::Serialize;

use crate::interval::IBox;

/// A closed axis-aligned box `[lo, hi]`.
///
/// Invariant (after validation): finite, same length, `lo ≤ hi` per dimension.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Aabb {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl Aabb {
    /// The same box as exact intervals (for the trusted checker).
    pub fn to_ibox(&self) -> IBox {
        IBox::from_corners(&self.lo, &self.hi).expect("validated box: finite, lo <= hi")
    }

    /// Centre (plain `f64`; for producers).
    pub fn center(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(a, b)| 0.5 * (a + b))
            .collect()
    }

    /// Extent per dimension (plain `f64`; for producers).
    pub fn size(&self) -> Vec<f64> {
        self.lo.iter().zip(&self.hi).map(|(a, b)| b - a).collect()
    }

    /// The closed boxes share a point (touching counts).
    pub fn intersects(&self, other: &Aabb) -> bool {
        (0..self.lo.len()).all(|k| self.lo[k] <= other.hi[k] && other.lo[k] <= self.hi[k])
    }

    /// `other ⊆ self`.
    pub fn contains_box(&self, other: &Aabb) -> bool {
        (0..self.lo.len()).all(|k| self.lo[k] <= other.lo[k] && other.hi[k] <= self.hi[k])
    }
}

/// Obstacle shapes. Serialised as `box = {...}`, `ball = {...}` or
/// `convex = {...}`, as in the file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Shape {
    /// An axis-aligned box.
    #[serde(rename = "box")]
    Box(Aabb),
    /// A closed ball.
    #[serde(rename = "ball")]
    Ball {
        /// Centre.
        center: Vec<f64>,
        /// Radius `≥ 0`.
        radius: f64,
    },
    /// The convex hull of points.
    #[serde(rename = "convex")]
    Convex {
        /// The points (at least one).
        points: Vec<Vec<f64>>,
    },
}

impl Shape {
    /// An axis-aligned box enclosing the shape (plain `f64` bounds of a closed
    /// set; exact for boxes and hulls, and for balls up to rounding of
    /// `c ± r`, which the caller must widen if it needs rigour).
    pub fn bounding_box(&self) -> Aabb {
        match self {
            Shape::Box(b) => b.clone(),
            Shape::Ball { center, radius } => Aabb {
                lo: center.iter().map(|c| (c - radius).next_down()).collect(),
                hi: center.iter().map(|c| (c + radius).next_up()).collect(),
            },
            Shape::Convex { points } => {
                let d = points[0].len();
                let mut lo = vec![f64::INFINITY; d];
                let mut hi = vec![f64::NEG_INFINITY; d];
                for p in points {
                    for k in 0..d {
                        lo[k] = lo[k].min(p[k]);
                        hi[k] = hi[k].max(p[k]);
                    }
                }
                Aabb { lo, hi }
            }
        }
    }
}
