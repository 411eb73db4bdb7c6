//! TRUSTED. The claim of one obligation, as the branch-and-bound sees it: how to prove a slab,
//! how to re-verify a slab from its recorded separation, and how to find a
//! certain violation at an instant.
//!
//! `prove` may search (which dimension and side, which hyperplane): the search
//! is only a proposal, every accepted slab goes through the same
//! [`details`](super::details) routine that [`Claim::verify`] — and therefore
//! the witness checker — uses. Hyperplanes and hull weights come from the
//! caller's [`Advice`], whose answers are re-proved here.

use super::advice::Advice;
use super::budget::{Budget, LP_UNITS_PER_ENTRY};
use super::details::{self, PointView, SlabView, SIDES};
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

/// Work units of restricting every bound of `seg` to a slab: `(d + 1)³` per
/// bound polynomial of degree `d` (`Bernstein::restrict` runs `d + 1`
/// de Casteljau passes of at most `d + 1` levels over `d + 1` coefficients).
fn restrict_units(seg: &Segment) -> u64 {
    bound_units(seg, 3)
}

/// Work units of evaluating every bound of `seg` at an instant: `(d + 1)²`
/// per bound (one de Casteljau pass).
fn eval_units(seg: &Segment) -> u64 {
    bound_units(seg, 2)
}

fn bound_units(seg: &Segment, power: u32) -> u64 {
    let n = |c: &[f64]| (c.len() as u64).saturating_pow(power);
    (0..seg.dim()).fold(0u64, |acc, k| {
        acc.saturating_add(n(seg.lower_coeffs(k)))
            .saturating_add(n(seg.upper_coeffs(k)))
    })
}

/// Work units of one pass over a hull's points (`points × dimension`).
fn hull_units(points: &crate::geometry::Points) -> u64 {
    points
        .iter()
        .fold(0u64, |acc, p| acc.saturating_add(p.len() as u64))
}

/// An enclosure of `R(t)` for a counterexample.
fn enclosure(of: &str, v: &PointView) -> Enclosure {
    let (lo, hi) = v.outer_box();
    Enclosure {
        of: of.to_string(),
        lo,
        hi,
    }
}

fn set_enclosure(of: &str, b: &IBox) -> Enclosure {
    Enclosure {
        of: of.to_string(),
        lo: b.lo(),
        hi: b.hi(),
    }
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

    /// The restricted views of the slab, paid for from `budget` (`None` if
    /// the slab is not inside one segment of every tube, or the budget
    /// refuses).
    fn views(&self, s0: f64, s1: f64, budget: &Budget) -> Option<(SlabView, Option<SlabView>)> {
        let (a, b) = self.tubes();
        let sa = segment_for(a, s0, s1)?;
        let sb = match b {
            Some(b) => Some(segment_for(b, s0, s1)?),
            None => None,
        };
        let units = restrict_units(sa).saturating_add(sb.map_or(0, restrict_units));
        if !budget.charge(units) {
            return None;
        }
        Some((
            SlabView::new(sa, s0, s1),
            sb.map(|s| SlabView::new(s, s0, s1)),
        ))
    }

    /// Re-verifies a slab from its recorded separation, without search
    /// (the witness checker's entry point: no budget).
    /// `Err` says why the slab is not proved.
    pub(crate) fn verify(&self, s0: f64, s1: f64, sep: &Option<Sep>) -> Result<(), String> {
        self.verify_within(s0, s1, sep, &Budget::unlimited())
    }

    /// [`Claim::verify`], paying the work from `budget`.
    fn verify_within(
        &self,
        s0: f64,
        s1: f64,
        sep: &Option<Sep>,
        budget: &Budget,
    ) -> Result<(), String> {
        let (va, vb) = self.views(s0, s1, budget).ok_or_else(|| {
            if budget.exhausted() {
                "the work budget is spent".to_string()
            } else {
                "slab is not inside one segment of every tube involved".to_string()
            }
        })?;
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
                    if !budget.charge(hull_units(points)) {
                        return Err("the work budget is spent".to_string());
                    }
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

    /// Tries to prove a slab; returns the separation to record. `hint` carries
    /// the last hyperplane normal found between slabs (convex obstacles);
    /// `advice` proposes new ones. The work is paid from `budget`; `None` if
    /// it refuses.
    pub(crate) fn prove(
        &self,
        s0: f64,
        s1: f64,
        hint: &mut Option<Vec<f64>>,
        budget: &Budget,
        advice: &dyn Advice,
    ) -> Option<Option<Sep>> {
        if let Claim::Width { .. }
        | Claim::MaxWidth { .. }
        | Claim::Contain { .. }
        | Claim::Ball { .. } = self
        {
            // nothing to choose: proving is verifying
            return self.verify_within(s0, s1, &None, budget).ok().map(|_| None);
        }
        let (va, vb) = self.views(s0, s1, budget)?;
        match self {
            Claim::Width { .. }
            | Claim::MaxWidth { .. }
            | Claim::Contain { .. }
            | Claim::Ball { .. } => None,
            Claim::Pair { m, .. } => {
                let vb = vb.expect("a pair has two views");
                // box growth first (one axis), then the Euclidean bound
                for k in 0..va.dim() {
                    for side in SIDES {
                        if details::separation_tube_tube(&va, &vb, *m, k, side) {
                            return Some(Some(Sep::Axis { dim: k, side }));
                        }
                    }
                }
                details::separation_tube_tube_euclidean(&va, &vb, *m)
                    .then_some(Some(Sep::Euclidean {}))
            }
            Claim::Box { o, rho, .. } => {
                for k in 0..va.dim() {
                    for side in SIDES {
                        if details::clearance_tube_box(&va, o, *rho, k, side) {
                            return Some(Some(Sep::Axis { dim: k, side }));
                        }
                    }
                }
                details::clearance_tube_box_euclidean(&va, o, *rho)
                    .then_some(Some(Sep::Euclidean {}))
            }
            Claim::Hull { points, rho, .. } => {
                let pass = hull_units(points);
                if let Some(n) = hint.as_ref() {
                    if !budget.charge(pass) {
                        return None;
                    }
                    if details::clearance_tube_hull(&va, points, *rho, n) {
                        return Some(Some(Sep::Plane { normal: n.clone() }));
                    }
                }
                // the proposal search, then the kernel check of its normal
                if !budget.charge(pass.saturating_mul(LP_UNITS_PER_ENTRY).saturating_add(pass)) {
                    return None;
                }
                // the advice's proposal against the slab's outer box inflated
                // by ρ; only the kernel check below decides.
                let (lo, hi) = va.outer_box();
                let r = rho.hi();
                let lo: Vec<f64> = lo.iter().map(|x| x - r).collect();
                let hi: Vec<f64> = hi.iter().map(|x| x + r).collect();
                let n = advice.separating_normal(points, &lo, &hi)?;
                if details::clearance_tube_hull(&va, points, *rho, &n) {
                    *hint = Some(n.clone());
                    return Some(Some(Sep::Plane { normal: n }));
                }
                None
            }
        }
    }

    /// The claim is certainly violated at every instant of `[s0, s1]`, so no
    /// sub-slab can be proved (pairs only: [`details::collision_tube_tube_throughout`];
    /// `false` for the other claims). The exhaustive pairwise query uses it
    /// to stop bisecting inside a conflict window; it decides nothing else.
    /// The work is paid from `budget`; `false` if it refuses.
    pub(crate) fn violated_throughout(&self, s0: f64, s1: f64, budget: &Budget) -> bool {
        let Claim::Pair { m, .. } = self else {
            return false;
        };
        match self.views(s0, s1, budget) {
            Some((va, Some(vb))) => details::collision_tube_tube_throughout(&va, &vb, *m),
            _ => false,
        }
    }

    /// A certain violation at the instant `t ∈ [s0, s1]`.
    ///
    /// **Join rule** (one rule for `check` and `verify`, stated in
    /// `proofs/soundness.md`): `R(t)` at an instant is evaluated on the
    /// segment [`segment_for`]`(t, t)` picks — the one that *starts* at `t`
    /// when `t` is a join, the last one at `H`. The slab `[s0, s1]` only
    /// says where the search looked; when its midpoint rounds onto the join
    /// at `s1`, the refutation is still judged by the rule, so a
    /// counterexample `check` records is one `verify` re-establishes.
    ///
    /// Hull weights come from `advice`. The work is paid from `budget`;
    /// `None` if it refuses.
    pub(crate) fn refute(
        &self,
        s0: f64,
        s1: f64,
        t: f64,
        budget: &Budget,
        advice: &dyn Advice,
    ) -> Option<Counterexample> {
        debug_assert!(s0 <= t && t <= s1);
        let (a, b) = self.tubes();
        let sa = segment_for(a, t, t)?;
        let sb = match b {
            Some(b) => Some(segment_for(b, t, t)?),
            None => None,
        };
        let mut units = eval_units(sa).saturating_add(sb.map_or(0, eval_units));
        if let Claim::Hull { points, .. } = self {
            // the LP for barycentric weights, the vertex pass and the combination
            let pass = hull_units(points);
            units = units.saturating_add(pass.saturating_mul(LP_UNITS_PER_ENTRY + 2));
        }
        if !budget.charge(units) {
            return None;
        }
        let pa = PointView::new(sa, t);
        let ce = |reason: String, boxes: Vec<Enclosure>| Counterexample {
            time: t,
            boxes,
            reason,
        };
        match self {
            Claim::Width { wmin, tube } => details::narrow_tube_at(&pa, *wmin).then(|| {
                ce(
                    format!("tube narrower than the minimum width {}", wmin.lo()),
                    vec![enclosure(tube.agent(), &pa)],
                )
            }),
            Claim::MaxWidth { wmax, tube } => details::wide_tube_at(&pa, *wmax).then(|| {
                ce(
                    format!("tube wider than the maximum width {}", wmax.hi()),
                    vec![enclosure(tube.agent(), &pa)],
                )
            }),
            Claim::Contain {
                tube,
                set,
                rho,
                set_name,
            } => details::escape_tube_box_at(&pa, set, *rho).then(|| {
                ce(
                    format!("leaves the {set_name}"),
                    vec![enclosure(tube.agent(), &pa), set_enclosure(set_name, set)],
                )
            }),
            Claim::Pair { m, .. } => {
                let b = b.expect("a pair has two tubes");
                let pb = PointView::new(sb.expect("a pair has two segments"), t);
                details::collision_tube_tube_at(&pa, &pb, *m).then(|| {
                    ce(
                        "the bodies meet: the Euclidean distance between the boxes is at most r_a + r_b + c".to_string(),
                        vec![enclosure(a.agent(), &pa), enclosure(b.agent(), &pb)],
                    )
                })
            }
            Claim::Box { tube, o, rho, name } => {
                details::collision_tube_box_at(&pa, o, *rho).then(|| {
                    ce(
                        format!("the body meets obstacle {name}: the Euclidean distance from the box to it is at most r + c"),
                        vec![enclosure(tube.agent(), &pa), set_enclosure(name, o)],
                    )
                })
            }
            Claim::Ball {
                tube,
                center,
                radius,
                rho,
                name,
            } => details::collision_tube_ball_at(&pa, center, *radius, *rho).then(|| {
                let lo = center.iter().map(|c| (*c - *radius).lo()).collect();
                let hi = center.iter().map(|c| (*c + *radius).hi()).collect();
                ce(
                    format!("the body meets ball {name}: the Euclidean distance from the box to its centre is at most radius + r + c"),
                    vec![
                        enclosure(tube.agent(), &pa),
                        Enclosure {
                            of: name.to_string(),
                            lo,
                            hi,
                        },
                    ],
                )
            }),
            Claim::Hull {
                tube,
                points,
                rho,
                name,
            } => {
                // the advice's barycentric weights; the kernel check decides.
                let (lo, hi) = pa.outer_box();
                let r = rho.hi();
                let lo: Vec<f64> = lo.iter().map(|x| x - r).collect();
                let hi: Vec<f64> = hi.iter().map(|x| x + r).collect();
                let lambda = advice.hull_weights(points, &lo, &hi);
                details::collision_tube_hull_at(&pa, points, *rho, lambda.as_deref()).then(|| {
                    let (lo, hi) = bounding(points);
                    ce(
                        format!("the inflated box meets convex obstacle {name}"),
                        vec![
                            enclosure(tube.agent(), &pa),
                            Enclosure {
                                of: name.to_string(),
                                lo,
                                hi,
                            },
                        ],
                    )
                })
            }
        }
    }
}

fn no_sep(sep: &Option<Sep>) -> Result<(), String> {
    match sep {
        None => Ok(()),
        Some(_) => Err("this claim takes no separation data".to_string()),
    }
}

fn bounding(points: &crate::geometry::Points) -> (Vec<f64>, Vec<f64>) {
    let d = points.first().map_or(0, |p| p.len());
    let mut lo = vec![f64::INFINITY; d];
    let mut hi = vec![f64::NEG_INFINITY; d];
    for p in points {
        for k in 0..d.min(p.len()) {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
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
