//! UNTRUSTED. The prover's side of a claim: how to find a separation that
//! proves a slab ([`prove`]), and how to look for a certain violation at an
//! instant and describe it ([`refute`]), with the work each costs charged to
//! a [`Budget`].
//!
//! Every answer is the kernel's: a slab is proved only when the separation
//! found passes the same [`details`] routine [`Claim::verify`] runs, and
//! `check` re-verifies every proposed witness with it anyway; a violation
//! is [`Claim::violated_at`]'s, and its counterexample's boxes and reason
//! are explanation (only its time is re-checked).

use super::advice::Advice;
use super::budget::{Budget, LP_UNITS_PER_ENTRY};
use super::claims::Claim;
use super::details::{self, euclidean_meet, gap, max_hi, min_lo, PointView, Side, SlabView};
use super::model::{Counterexample, Enclosure, Sep};
use crate::interval::{IBox, Interval};
use crate::tube::Segment;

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

/// The restricted views of the slab, paid for from `budget` (`None` if the
/// slab is not inside one segment of every tube, or the budget refuses).
fn views(
    claim: &Claim<'_>,
    s0: f64,
    s1: f64,
    budget: &Budget,
) -> Option<(SlabView, Option<SlabView>)> {
    let (sa, sb) = claim.segments(s0, s1)?;
    let units = restrict_units(sa).saturating_add(sb.map_or(0, restrict_units));
    if !budget.charge(units) {
        return None;
    }
    Some((
        SlabView::new(sa, s0, s1),
        sb.map(|s| SlabView::new(s, s0, s1)),
    ))
}

/// Tries to prove a slab; returns the separation to record. `hint` carries
/// the last hyperplane normal found between slabs (convex obstacles);
/// `advice` proposes new ones. The work is paid from `budget`; `None` if it
/// refuses.
pub(crate) fn prove(
    claim: &Claim<'_>,
    s0: f64,
    s1: f64,
    hint: &mut Option<Vec<f64>>,
    budget: &Budget,
    advice: &dyn Advice,
) -> Option<Option<Sep>> {
    if let Claim::Width { .. }
    | Claim::MaxWidth { .. }
    | Claim::Contain { .. }
    | Claim::Ball { .. } = claim
    {
        // nothing to choose: proving is verifying
        let (sa, sb) = claim.segments(s0, s1)?;
        let units = restrict_units(sa).saturating_add(sb.map_or(0, restrict_units));
        if !budget.charge(units) {
            return None;
        }
        return claim.verify(s0, s1, &None).ok().map(|_| None);
    }
    let (va, vb) = views(claim, s0, s1, budget)?;
    match claim {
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
            details::separation_tube_tube_euclidean(&va, &vb, *m).then_some(Some(Sep::Euclidean {}))
        }
        Claim::Box { o, rho, .. } => {
            for k in 0..va.dim() {
                for side in SIDES {
                    if details::clearance_tube_box(&va, o, *rho, k, side) {
                        return Some(Some(Sep::Axis { dim: k, side }));
                    }
                }
            }
            details::clearance_tube_box_euclidean(&va, o, *rho).then_some(Some(Sep::Euclidean {}))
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
            let (lo, hi) = outer_box(&va);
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
/// sub-slab can be proved (pairs only: [`collision_tube_tube_throughout`];
/// `false` for the other claims). The exhaustive pairwise query uses it
/// to stop bisecting inside a conflict window; it decides nothing else.
/// The work is paid from `budget`; `false` if it refuses.
pub(crate) fn violated_throughout(claim: &Claim<'_>, s0: f64, s1: f64, budget: &Budget) -> bool {
    let Claim::Pair { m, .. } = claim else {
        return false;
    };
    match views(claim, s0, s1, budget) {
        Some((va, Some(vb))) => collision_tube_tube_throughout(&va, &vb, *m),
        _ => false,
    }
}

/// A certain violation at the instant `t ∈ [s0, s1]` ([`Claim::violated_at`],
/// whose join rule judges the instant alone: the slab only says where the
/// search looked), with its description. The work is paid from `budget`;
/// `None` if it refuses.
pub(crate) fn refute(
    claim: &Claim<'_>,
    s0: f64,
    s1: f64,
    t: f64,
    budget: &Budget,
    advice: &dyn Advice,
) -> Option<Counterexample> {
    debug_assert!(s0 <= t && t <= s1);
    let (sa, sb) = claim.segments(t, t)?;
    let mut units = eval_units(sa).saturating_add(sb.map_or(0, eval_units));
    if let Claim::Hull { points, .. } = claim {
        // the LP for barycentric weights, the vertex pass and the combination
        let pass = hull_units(points);
        units = units.saturating_add(pass.saturating_mul(LP_UNITS_PER_ENTRY + 2));
    }
    if !budget.charge(units) {
        return None;
    }
    let (pa, pb) = claim.violated_at(t, advice)?;
    Some(counterexample(claim, t, &pa, pb.as_ref()))
}

/// The description of a violation at `t` (`R(t)` as `pa`, and `pb` for a
/// pair): the reason and the boxes involved.
fn counterexample(
    claim: &Claim<'_>,
    t: f64,
    pa: &PointView,
    pb: Option<&PointView>,
) -> Counterexample {
    let ce = |reason: String, boxes: Vec<Enclosure>| Counterexample {
        time: t,
        boxes,
        reason,
    };
    match claim {
        Claim::Width { wmin, tube } => ce(
            format!("tube narrower than the minimum width {}", wmin.lo()),
            vec![enclosure(tube.agent(), pa)],
        ),
        Claim::MaxWidth { wmax, tube } => ce(
            format!("tube wider than the maximum width {}", wmax.hi()),
            vec![enclosure(tube.agent(), pa)],
        ),
        Claim::Contain { tube, set, set_name, .. } => ce(
            format!("leaves the {set_name}"),
            vec![enclosure(tube.agent(), pa), set_enclosure(set_name, set)],
        ),
        Claim::Pair { a, b, .. } => ce(
            "the bodies meet: the Euclidean distance between the boxes is at most r_a + r_b + c".to_string(),
            vec![
                enclosure(a.agent(), pa),
                enclosure(b.agent(), pb.expect("a pair has two views")),
            ],
        ),
        Claim::Box { tube, o, name, .. } => ce(
            format!("the body meets obstacle {name}: the Euclidean distance from the box to it is at most r + c"),
            vec![enclosure(tube.agent(), pa), set_enclosure(name, o)],
        ),
        Claim::Ball {
            tube,
            center,
            radius,
            name,
            ..
        } => {
            let lo = center.iter().map(|c| (*c - *radius).lo()).collect();
            let hi = center.iter().map(|c| (*c + *radius).hi()).collect();
            ce(
                format!("the body meets ball {name}: the Euclidean distance from the box to its centre is at most radius + r + c"),
                vec![enclosure(tube.agent(), pa), Enclosure { of: name.to_string(), lo, hi }],
            )
        }
        Claim::Hull {
            tube, points, name, ..
        } => {
            let (lo, hi) = bounding(points);
            let hull = Enclosure {
                of: name.to_string(),
                lo,
                hi,
            };
            ce(
                format!("the inflated box meets convex obstacle {name}"),
                vec![enclosure(tube.agent(), pa), hull],
            )
        }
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

/// Both sides, in search order.
const SIDES: [Side; 2] = [Side::Below, Side::Above];

/// Outer `f64` bounds `(lo, hi)` of the tube over the slab (what the advice
/// is asked about).
fn outer_box(v: &SlabView) -> (Vec<f64>, Vec<f64>) {
    (
        v.lower.iter().map(min_lo).collect(),
        v.upper.iter().map(max_hi).collect(),
    )
}

/// Pair on a slab: the round bodies certainly meet at *every* instant of the
/// slab: both boxes are non-empty throughout (`γ_U^k − γ_L^k ≥ 0`, smallest
/// coefficient) and, with `g_k` an upper bound over the slab of the gap
/// `max(0, γ_L^{b,k} − γ_U^{a,k}, γ_L^{a,k} − γ_U^{b,k})` (largest
/// coefficients, hull property), `Σ g_k² ≤ m²`. Then the instant test
/// [`details::collision_tube_tube_at`]'s conclusion holds at every `t` of the slab, so
/// no part of the slab can be certified; the pairwise query uses it to stop
/// bisecting the inside of a conflict window (it proves no safety claim).
fn collision_tube_tube_throughout(a: &SlabView, b: &SlabView, m: Interval) -> bool {
    let nonempty = |v: &SlabView| {
        (0..v.dim()).all(|k| min_lo(&gap(&v.upper[k], &v.lower[k], Interval::ZERO)) >= 0.0)
    };
    if !(nonempty(a) && nonempty(b)) {
        return false;
    }
    let mut g = Vec::with_capacity(a.dim());
    for k in 0..a.dim() {
        let x = max_hi(&gap(&b.lower[k], &a.upper[k], Interval::ZERO))
            .max(max_hi(&gap(&a.lower[k], &b.upper[k], Interval::ZERO)))
            .max(0.0);
        if !x.is_finite() {
            return false;
        }
        g.push(x);
    }
    euclidean_meet(&g, m)
}
