//! Axis-aligned boxes of intervals.

use super::Interval;

/// An axis-aligned box `Π_k [lo_k, hi_k]`: one [`Interval`] per dimension.
///
/// Invariant: at least one dimension (inherited per dimension from
/// [`Interval`]: `lo ≤ hi`, no NaN).
#[derive(Clone, PartialEq, Debug)]
pub struct IBox {
    dims: Vec<Interval>,
}

impl IBox {
    /// A box from its per-dimension intervals.
    ///
    /// # Panics
    /// If `dims` is empty.
    pub fn new(dims: Vec<Interval>) -> IBox {
        assert!(!dims.is_empty(), "a box has at least one dimension");
        IBox { dims }
    }

    /// The box `[lo, hi]` of two finite corner vectors, or `None` if they differ
    /// in length, are empty, are not finite or `lo > hi` somewhere.
    pub fn from_corners(lo: &[f64], hi: &[f64]) -> Option<IBox> {
        if lo.len() != hi.len() || lo.is_empty() {
            return None;
        }
        let dims = lo
            .iter()
            .zip(hi)
            .map(|(&a, &b)| {
                if a.is_finite() && b.is_finite() {
                    Interval::new(a, b).ok()
                } else {
                    None
                }
            })
            .collect::<Option<Vec<_>>>()?;
        Some(IBox { dims })
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.dims.len()
    }

    /// The interval of dimension `k`.
    pub fn get(&self, k: usize) -> Interval {
        self.dims[k]
    }

    /// All dimensions.
    pub fn dims(&self) -> &[Interval] {
        &self.dims
    }

    /// Lower corner.
    pub fn lo(&self) -> Vec<f64> {
        self.dims.iter().map(|i| i.lo()).collect()
    }

    /// Upper corner.
    pub fn hi(&self) -> Vec<f64> {
        self.dims.iter().map(|i| i.hi()).collect()
    }

    /// `other ⊆ self` (closed boxes).
    pub fn encloses(&self, other: &IBox) -> bool {
        self.every_dim(other, |a, b| a.encloses(b))
    }

    /// The two closed boxes share a point (touching counts).
    pub fn intersects(&self, other: &IBox) -> bool {
        self.every_dim(other, |a, b| a.intersect(b).is_some())
    }

    /// The dimensions agree and `holds` is true of each pair of intervals.
    fn every_dim(&self, other: &IBox, holds: impl Fn(Interval, Interval) -> bool) -> bool {
        self.dim() == other.dim()
            && self
                .dims
                .iter()
                .zip(&other.dims)
                .all(|(a, b)| holds(*a, *b))
    }

    /// The smallest box containing both.
    ///
    /// # Panics
    /// If the dimensions differ: there is no such box, and zipping the two
    /// would silently drop dimensions (a defect of the caller).
    pub fn hull(&self, other: &IBox) -> IBox {
        assert_eq!(
            self.dim(),
            other.dim(),
            "hull of boxes of different dimension"
        );
        IBox {
            dims: self
                .dims
                .iter()
                .zip(&other.dims)
                .map(|(a, b)| a.hull(*b))
                .collect(),
        }
    }

    /// The box grown by `r ≥ 0` in every direction (outward rounded).
    pub fn inflate(&self, r: Interval) -> IBox {
        IBox {
            dims: self
                .dims
                .iter()
                .map(|d| {
                    // [a,b] ⊕ r = [a − r, b + r]; the interval difference and sum
                    // round outward, so their outer bounds enclose a − r and b + r.
                    let lo = (*d - r).lo();
                    let hi = (*d + r).hi();
                    Interval::new(lo.min(d.lo()), hi.max(d.hi()))
                        .expect("inflating by a non-negative radius keeps lo <= hi")
                })
                .collect(),
        }
    }
}
