//! The shape types of scenarios: axis-aligned boxes, balls and convex hulls
//! of points, with their plain-`f64` helpers (centre, size, bounding box).
//!
//! These are data, not proofs: [`Aabb::to_ibox`] hands a box to the trusted
//! interval kernel exactly; every other helper is for producers.

use serde::{Deserialize, Serialize};

use crate::interval::IBox;

/// A closed axis-aligned box `[lo, hi]`.
///
/// Invariant (after validation): finite, same length, `lo ≤ hi` per dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
        points: Points,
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
                let d = points.dim();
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

/// The points of a convex obstacle, all of one dimension: one flat list of
/// coordinates, row after row (16 bytes a planar point, where a list per
/// point cost 56: issue 12's bounded reading). Serialised as an array of
/// arrays, as in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Points {
    /// Coordinates of a point (at least 1).
    dim: usize,
    /// `len × dim` coordinates.
    coords: Vec<f64>,
}

impl Points {
    /// The points whose coordinates, `dim` a point, are `coords` (`None`
    /// if `dim` is 0 or does not divide their number).
    pub fn from_flat(dim: usize, coords: Vec<f64>) -> Option<Points> {
        (dim > 0 && coords.len().is_multiple_of(dim)).then_some(Points { dim, coords })
    }

    /// The points `rows` (`None` if they differ in length, or are empty
    /// lists; no rows gives no points of dimension 1).
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Option<Points> {
        let dim = rows.first().map_or(1, |r| r.as_ref().len());
        if rows.iter().any(|r| r.as_ref().len() != dim) {
            return None;
        }
        Points::from_flat(
            dim,
            rows.iter()
                .flat_map(|r| r.as_ref().iter().copied())
                .collect(),
        )
    }

    /// Coordinates of each point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.coords.len() / self.dim
    }

    /// No points.
    pub fn is_empty(&self) -> bool {
        self.coords.is_empty()
    }

    /// The points in order, each as its coordinates.
    pub fn iter(&self) -> std::slice::ChunksExact<'_, f64> {
        self.coords.chunks_exact(self.dim)
    }

    /// The first point.
    pub fn first(&self) -> Option<&[f64]> {
        self.iter().next()
    }

    /// Point `i`.
    pub fn get(&self, i: usize) -> Option<&[f64]> {
        self.coords.get(i * self.dim..(i + 1) * self.dim)
    }

    /// One list per point.
    pub fn to_rows(&self) -> Vec<Vec<f64>> {
        self.iter().map(<[f64]>::to_vec).collect()
    }
}

impl<'a> IntoIterator for &'a Points {
    type Item = &'a [f64];
    type IntoIter = std::slice::ChunksExact<'a, f64>;

    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl std::ops::Index<usize> for Points {
    type Output = [f64];

    fn index(&self, i: usize) -> &[f64] {
        &self.coords[i * self.dim..(i + 1) * self.dim]
    }
}

impl Serialize for Points {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter())
    }
}

/// Read as written: a list of points of one length (the normal form of a
/// scenario, `scenario::read_normal`).
impl<'de> Deserialize<'de> for Points {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Points, D::Error> {
        let rows = Vec::<Vec<f64>>::deserialize(d)?;
        Points::from_rows(&rows)
            .ok_or_else(|| serde::de::Error::custom("points of different lengths"))
    }
}
