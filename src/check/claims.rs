//! TRUSTED. The claim of one obligation, as the kernel decides it: whether a
//! slab is proved by a recorded separation ([`Claim::verify`]), and whether
//! the claim is certainly violated at an instant ([`Claim::violated_at`]).
//!
//! Nothing here searches. Which dimension and side, which hyperplane, which
//! slabs and which instants to try is the prover's part (the untrusted
//! `prove` and `search` files), whose proposals reach the kernel as data: a
//! witness it re-verifies slab by slab with [`Claim::verify`], or a
//! counterexample time it re-evaluates with [`Claim::violated_at`]. Hull
//! weights come from the caller's [`Advice`], whose answers are re-proved
//! here.

use super::advice::Advice;
use super::details::{self, PointView, SlabView};
use super::model::{Counterexample, Enclosure, Sep};
use crate::interval::{IBox, Interval};
use crate::tube::{Segment, Tube};

/// One obligation's claim, with everything it needs.
#[derive(Clone, Debug)]
pub(crate) enum Claim<'a> {
    /// `γ_U − γ_L ≥ w_min` (the join part of `wellformed` is checked apart).
    Width { tube: &'a Tube, wmin: Interval },
    /// `γ_U − γ_L ≤ w_max` in every dimension (`max-width`).
    MaxWidth { tube: &'a Tube, wmax: Interval },
    /// `R(t) ⊕ ρ ⊆ set` (start, window, reach-stay, arena).
    Contain {
        tube: &'a Tube,
        set: IBox,
        rho: Interval,
        set_name: &'a str,
    },
    /// `dist₂(R_a, R_b) > m`, `m = r_a + r_b + c` (round bodies).
    Pair {
        a: &'a Tube,
        b: &'a Tube,
        m: Interval,
    },
    /// `dist₂(R, box) > ρ`, `ρ = r + c` (round body).
    Box {
        tube: &'a Tube,
        o: IBox,
        rho: Interval,
        name: &'a str,
    },
    /// `dist₂(R, centre) > radius + ρ` (round body, round obstacle).
    Ball {
        tube: &'a Tube,
        center: Vec<Interval>,
        radius: Interval,
        rho: Interval,
        name: &'a str,
    },
    /// `(R ⊕ ρ) ∩ hull(points) = ∅` (box growth: a convex obstacle keeps the
    /// max-norm rule).
    Hull {
        tube: &'a Tube,
        points: &'a crate::geometry::Points,
        rho: Interval,
        name: &'a str,
    },
}

/// The segment of `tube` that contains the whole slab `[s0, s1]`, or `None` if
/// the slab straddles a breakpoint or leaves `[0, H]`.
pub(crate) fn segment_for(tube: &Tube, s0: f64, s1: f64) -> Option<&Segment> {
    let segs = tube.segments();
    let i = segs.partition_point(|s| s.t1() <= s0).min(segs.len() - 1);
    let s = &segs[i];
    (s.t0() <= s0 && s0 <= s1 && s1 <= s.t1()).then_some(s)
}

impl<'a> Claim<'a> {
    /// The tubes involved (the second only for pairs).
    pub(crate) fn tubes(&self) -> (&'a Tube, Option<&'a Tube>) {
        match self {
            Claim::Width { tube, .. }
            | Claim::MaxWidth { tube, .. }
            | Claim::Contain { tube, .. }
            | Claim::Box { tube, .. }
            | Claim::Ball { tube, .. }
            | Claim::Hull { tube, .. } => (tube, None),
            Claim::Pair { a, b, .. } => (a, Some(b)),
        }
    }

    /// The segments of the tubes involved that contain the whole slab
    /// `[s0, s1]` (`None` if one does not: [`segment_for`]).
    pub(crate) fn segments(&self, s0: f64, s1: f64) -> Option<(&'a Segment, Option<&'a Segment>)> {
        let (a, b) = self.tubes();
        let sa = segment_for(a, s0, s1)?;
        let sb = match b {
            Some(b) => Some(segment_for(b, s0, s1)?),
            None => None,
        };
        Some((sa, sb))
    }

    /// Re-verifies a slab from its recorded separation, without search
    /// (the witness checker's entry point, and the kernel's check of every
    /// slab a prover proposes). `Err` says why the slab is not proved.
    pub(crate) fn verify(&self, s0: f64, s1: f64, sep: &Option<Sep>) -> Result<(), String> {
        let (sa, sb) = self
            .segments(s0, s1)
            .ok_or("slab is not inside one segment of every tube involved")?;
        let va = SlabView::new(sa, s0, s1);
        let vb = sb.map(|s| SlabView::new(s, s0, s1));
        let dim = va.dim();
        let axis = |sep: &Option<Sep>| match sep {
            Some(Sep::Axis { dim: k, side }) if *k < dim => Ok((*k, *side)),
            Some(Sep::Axis { dim: k, .. }) => Err(format!("dimension {k} out of range")),
            _ => Err("needs an axis separation (dim, side) or euclidean".to_string()),
        };
        let ok = match self {
            Claim::Width { wmin, .. } => {
                no_sep(sep)?;
                details::width_tube(&va, *wmin)
            }
            Claim::MaxWidth { wmax, .. } => {
                no_sep(sep)?;
                details::max_width_tube(&va, *wmax)
            }
            Claim::Contain { set, rho, .. } => {
                no_sep(sep)?;
                details::containment_tube_box(&va, set, *rho)
            }
            Claim::Ball {
                center,
                radius,
                rho,
                ..
            } => {
                no_sep(sep)?;
                details::clearance_tube_ball(&va, center, *radius, *rho)
            }
            Claim::Pair { m, .. } => {
                let vb = vb.expect("a pair has two views");
                if let Some(Sep::Euclidean {}) = sep {
                    details::separation_tube_tube_euclidean(&va, &vb, *m)
                } else {
                    let (k, side) = axis(sep)?;
                    details::separation_tube_tube(&va, &vb, *m, k, side)
                }
            }
            Claim::Box { o, rho, .. } => {
                if let Some(Sep::Euclidean {}) = sep {
                    details::clearance_tube_box_euclidean(&va, o, *rho)
                } else {
                    let (k, side) = axis(sep)?;
                    details::clearance_tube_box(&va, o, *rho, k, side)
                }
            }
            Claim::Hull { points, rho, .. } => match sep {
                Some(Sep::Plane { normal }) => {
                    details::clearance_tube_hull(&va, points, *rho, normal)
                }
                _ => return Err("needs a separating hyperplane normal".to_string()),
            },
        };
        if ok {
            Ok(())
        } else {
            Err(match (self, sep) {
                (_, Some(Sep::Axis { dim, side })) => {
                    format!(
                        "dimension {dim}, side {side:?}: difference coefficients not all positive"
                    )
                }
                (_, Some(Sep::Plane { .. })) => "the hyperplane does not separate".to_string(),
                (_, Some(Sep::Euclidean {})) => {
                    "the Euclidean gap bounds do not exceed the radii and clearance".to_string()
                }
                _ => "coefficient bounds do not establish the claim".to_string(),
            })
        }
    }

    /// A certain violation at the instant `t`: the views of `R(t)` (the
    /// second only for pairs) where the claim certainly fails, `None` where
    /// it may hold.
    ///
    /// **Join rule** (one rule for `check` and `verify`, stated in
    /// `proofs/soundness.md`): `R(t)` at an instant is evaluated on the
    /// segment [`segment_for`]`(t, t)` picks — the one that *starts* at `t`
    /// when `t` is a join, the last one at `H`. Where a prover looked for the
    /// violation does not matter: the instant alone is judged, so a
    /// counterexample `check` records is one `verify` re-establishes.
    ///
    /// Hull weights come from `advice`.
    pub(crate) fn violated_at(
        &self,
        t: f64,
        advice: &dyn Advice,
    ) -> Option<(PointView, Option<PointView>)> {
        let (sa, sb) = self.segments(t, t)?;
        let pa = PointView::new(sa, t);
        let violated = match self {
            Claim::Width { wmin, .. } => details::narrow_tube_at(&pa, *wmin),
            Claim::MaxWidth { wmax, .. } => details::wide_tube_at(&pa, *wmax),
            Claim::Contain { set, rho, .. } => details::escape_tube_box_at(&pa, set, *rho),
            Claim::Pair { m, .. } => {
                let pb = PointView::new(sb.expect("a pair has two segments"), t);
                return details::collision_tube_tube_at(&pa, &pb, *m).then_some((pa, Some(pb)));
            }
            Claim::Box { o, rho, .. } => details::collision_tube_box_at(&pa, o, *rho),
            Claim::Ball {
                center,
                radius,
                rho,
                ..
            } => details::collision_tube_ball_at(&pa, center, *radius, *rho),
            Claim::Hull { points, rho, .. } => {
                // the advice's barycentric weights; the kernel check decides.
                let (lo, hi) = pa.outer_box();
                let r = rho.hi();
                let lo: Vec<f64> = lo.iter().map(|x| x - r).collect();
                let hi: Vec<f64> = hi.iter().map(|x| x + r).collect();
                let lambda = advice.hull_weights(points, &lo, &hi);
                details::collision_tube_hull_at(&pa, points, *rho, lambda.as_deref())
            }
        };
        violated.then_some((pa, None))
    }
}

fn no_sep(sep: &Option<Sep>) -> Result<(), String> {
    match sep {
        None => Ok(()),
        Some(_) => Err("this claim takes no separation data".to_string()),
    }
}

/// The exact-C⁰-join part of `wellformed`: at every breakpoint the last
/// coefficient of each bound equals the next segment's first, bit for bit.
pub(crate) fn check_joins(tube: &Tube) -> Result<(), Counterexample> {
    for w in tube.segments().windows(2) {
        let (p, n) = (&w[0], &w[1]);
        for k in 0..p.dim() {
            let joins = [
                (p.lower_coeffs(k), n.lower_coeffs(k), "lower"),
                (p.upper_coeffs(k), n.upper_coeffs(k), "upper"),
            ];
            for (a, b, side) in joins {
                let (x, y) = (a[a.len() - 1], b[0]);
                if x != y {
                    let end = |s: &Segment| Enclosure {
                        of: tube.agent().to_string(),
                        lo: (0..s.dim()).map(|k| s.lower_coeffs(k)[0]).collect(),
                        hi: (0..s.dim()).map(|k| s.upper_coeffs(k)[0]).collect(),
                    };
                    let mut before = end(p);
                    before.lo = (0..p.dim())
                        .map(|k| *p.lower_coeffs(k).last().expect("non-empty"))
                        .collect();
                    before.hi = (0..p.dim())
                        .map(|k| *p.upper_coeffs(k).last().expect("non-empty"))
                        .collect();
                    return Err(Counterexample {
                        time: p.t1(),
                        boxes: vec![before, end(n)],
                        reason: format!("{side} bound of dimension {k} jumps from {x} to {y} (not an exact C0 join)"),
                    });
                }
            }
        }
    }
    Ok(())
}
