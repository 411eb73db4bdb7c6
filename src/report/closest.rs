//! The closest approach between agents, computed by the report from the
//! embedded plan (the certificate's witnesses record separating axes, not
//! distances).
//!
//! Each tube is enclosed over each of up to 160 equal time slabs of the
//! horizon (fewer past 400 agents, at least 48) with the interval kernel: on every segment the slab meets, each
//! bound `γ_L^k`, `γ_U^k` is restricted to the slab's `τ` range (de
//! Casteljau in interval arithmetic, [`crate::poly::Bernstein::restrict`])
//! and its range taken (the hull property), so the box holds `R(t)` for
//! every `t` of the slab. The **margin** of two agents over a slab is the
//! Euclidean distance between their boxes less both radii and the
//! scenario's clearance, rounded down: a lower bound on how much more than
//! the required clearance the two bodies keep, for every instant of the
//! slab (the pair obligation proves it is `≥ 0`; this figure only shows how
//! much room there is). Box enclosures over whole slabs are conservative, so
//! the tightest pairs are refined by bisection ([`REFINE_STEPS`]) before
//! their minimum is reported; a figure below 0 means "not shown to be
//! positive at this resolution", never a collision.
//!
//! The fleet's minimum per slab is found by a sweep along the first axis
//! (pairs whose gap along the first axis already exceeds the slab's bound
//! end the sweep of a box, and pairs whose gap along another axis does are
//! skipped before their rounded margin is computed), so a large team costs
//! about `O(N log N)` per slab. Slabs are enclosed and swept in parallel
//! and merged in slab order, so the figures do not depend on the thread
//! count; a pair is kept from a slab when its margin is within that slab's
//! bound (an upper bound of the slab's [`TIGHTEST`]-th smallest margin), so
//! each of the fleet's tightest pairs is kept at its tightest slab.

use rayon::prelude::*;

use super::names::Agents;
use crate::interval::Interval;
use crate::plan::Plan;
use crate::scenario::Scenario;
use crate::tube::Tube;

/// Most equal time slabs of the horizon (teams of up to 400 agents).
const MAX_SLABS: usize = 160;

/// Tube-slab enclosures computed in all: larger teams get fewer slabs (at
/// least [`MIN_SLABS`]), so the chart costs about the same at 1,000 agents.
const ENCLOSURE_BUDGET: usize = 64_000;

/// Fewest slabs.
const MIN_SLABS: usize = 48;

/// Tightest pairs kept (the table's rows).
pub(crate) const TIGHTEST: usize = 10;

/// Bisection steps spent refining each of the tightest pairs' minimum.
const REFINE_STEPS: usize = 48;

/// One pair's closest approach.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct PairApproach {
    /// The two agents (plan order).
    pub a: String,
    pub b: String,
    /// Lower bound of the margin over the horizon (m).
    pub margin: f64,
    /// The time range where that bound is attained.
    pub when: (f64, f64),
}

/// The closest approach of a plan.
pub(crate) struct Approach {
    /// The slab boundaries `t_0 = 0 < … < t_SLABS = H`.
    pub times: Vec<f64>,
    /// Per slab: the fleet's smallest margin (lower bound), `+∞` for a team
    /// of one.
    pub fleet: Vec<f64>,
    /// The tightest pairs, tightest first.
    pub tightest: Vec<PairApproach>,
    /// Per slab margin of the [`Approach::tightest`] pairs (the first few).
    pub series: Vec<Vec<f64>>,
}

/// A box `[lo, hi]` per dimension.
type Bx = (Vec<f64>, Vec<f64>);

/// Encloses `R(t)` for every `t ∈ [t0, t1]` (`t0 < t1` inside the horizon).
fn enclose(tube: &Tube, t0: f64, t1: f64) -> Bx {
    let d = tube.dim();
    let mut lo = vec![f64::INFINITY; d];
    let mut hi = vec![f64::NEG_INFINITY; d];
    for seg in tube.segments() {
        if seg.t1() < t0 || seg.t0() > t1 {
            continue;
        }
        let a = seg.tau(t0.max(seg.t0()));
        let b = seg.tau(t1.min(seg.t1()));
        // τ ∈ [a.lo, b.hi] ∩ [0, 1] covers the part of the slab on the segment.
        let (ta, tb) = (
            Interval::point(a.lo().max(0.0)),
            Interval::point(b.hi().min(1.0)),
        );
        for k in 0..d {
            let l = seg.lower(k).restrict(ta, tb).range();
            let u = seg.upper(k).restrict(ta, tb).range();
            lo[k] = lo[k].min(l.lo()).min(u.lo());
            hi[k] = hi[k].max(u.hi()).max(l.hi());
        }
    }
    (lo, hi)
}

/// The gap between two boxes along axis `k` (0 where they overlap), in
/// plain floating point: a pre-test of [`margin`]'s rounded one.
fn axis_gap(a: &Bx, b: &Bx, k: usize) -> f64 {
    (b.0[k] - a.1[k]).max(a.0[k] - b.1[k]).max(0.0)
}

/// Lower bound of the Euclidean distance between two boxes, less `reach`.
fn margin(a: &Bx, b: &Bx, reach: Interval) -> f64 {
    let mut sq = Interval::point(0.0);
    for k in 0..a.0.len() {
        // gap_k = max(lo_b − hi_a, lo_a − hi_b, 0), each difference rounded
        // down (the lower end of the outward-rounded interval).
        let g = (Interval::point(b.0[k]) - Interval::point(a.1[k]))
            .lo()
            .max((Interval::point(a.0[k]) - Interval::point(b.1[k])).lo())
            .max(0.0);
        sq += Interval::point(g).sqr();
    }
    // sqrt is correctly rounded; one step down makes it a lower bound.
    let dist = sq.lo().max(0.0).sqrt().next_down().max(0.0);
    (Interval::point(dist) - reach).lo()
}

/// The radius of each tube's agent (0 if the scenario does not name it).
fn radii(scenario: &Scenario, plan: &Plan) -> Vec<f64> {
    let agents = Agents::of(scenario);
    plan.tubes
        .iter()
        .map(|t| agents.get(t.agent()).map_or(0.0, |a| a.radius))
        .collect()
}

fn reach(ra: f64, rb: f64, c: f64) -> Interval {
    Interval::point(ra) + Interval::point(rb) + Interval::point(c)
}

/// The pair's minimum margin over `[t0, t1]`, refined by bisecting the
/// piece of smallest bound ([`REFINE_STEPS`] times), and where.
fn refine(ta: &Tube, tb: &Tube, r: Interval, t0: f64, t1: f64) -> (f64, (f64, f64)) {
    let m = |s: f64, e: f64| margin(&enclose(ta, s, e), &enclose(tb, s, e), r);
    let mut pieces = vec![(m(t0, t1), t0, t1)];
    for _ in 0..REFINE_STEPS {
        let (i, _) = pieces
            .iter()
            .enumerate()
            .min_by(|x, y| x.1 .0.total_cmp(&y.1 .0))
            .expect("at least one piece");
        let (_, s, e) = pieces.swap_remove(i);
        let mid = 0.5 * (s + e);
        if !(s < mid && mid < e) {
            pieces.push((m(s, e), s, e));
            break;
        }
        pieces.push((m(s, mid), s, mid));
        pieces.push((m(mid, e), mid, e));
    }
    let best = pieces
        .iter()
        .min_by(|x, y| x.0.total_cmp(&y.0))
        .expect("at least one piece");
    (best.0, (best.1, best.2))
}

/// What one slab contributes: the fleet's smallest margin there, and the
/// pairs (`i < j`) whose margin is within the slab's threshold, an upper
/// bound of its [`TIGHTEST`]-th smallest margin (every pair among a slab's
/// tightest [`TIGHTEST`] is kept, so the fleet's tightest pairs are found at
/// their tightest slab).
struct SlabScan {
    min: f64,
    pairs: Vec<((usize, usize), f64)>,
}

/// Scans one slab's `boxes` (see [`SlabScan`]) by a sweep along the first
/// axis: pairs whose first-axis gap already exceeds the threshold are
/// skipped.
fn scan_slab(boxes: &[Bx], radii: &[f64], rmax: f64, c: f64) -> SlabScan {
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    order.sort_by(|&x, &y| boxes[x].0[0].total_cmp(&boxes[y].0[0]));
    let pair_margin =
        |i: usize, j: usize| margin(&boxes[i], &boxes[j], reach(radii[i], radii[j], c));
    // An upper bound of this slab's TIGHTEST-th smallest margin:
    // neighbours along the first axis.
    let mut neighbour: Vec<f64> = order.windows(2).map(|w| pair_margin(w[0], w[1])).collect();
    neighbour.sort_by(f64::total_cmp);
    let slab_kth = neighbour
        .get(TIGHTEST.min(neighbour.len()) - 1)
        .copied()
        .unwrap_or(f64::INFINITY);
    let threshold = slab_kth.max(neighbour[0]);
    // The pair's margin exceeds the threshold when a gap of its boxes along
    // one axis, less the largest reach, does (with room for rounding: the
    // margin is rounded down).
    let beyond = |gap: f64| gap - 2.0 * rmax - c > threshold.max(0.0) + 1e-9 * gap.abs();
    let mut scan = SlabScan {
        min: f64::INFINITY,
        pairs: Vec::new(),
    };
    for (p, &i) in order.iter().enumerate() {
        for &j in &order[p + 1..] {
            // Every later box starts at least this far along axis 0.
            let gap0 = boxes[j].0[0] - boxes[i].1[0];
            if beyond(gap0) {
                break;
            }
            // A gap this wide on another axis puts the pair's margin past the
            // threshold too: it cannot be among the tightest, nor the
            // slab's minimum (the tightest neighbours are within it).
            if (1..boxes[i].0.len()).any(|k| beyond(axis_gap(&boxes[i], &boxes[j], k))) {
                continue;
            }
            let m = pair_margin(i, j);
            scan.min = scan.min.min(m);
            if m <= threshold {
                scan.pairs.push(((i.min(j), i.max(j)), m));
            }
        }
    }
    scan
}

impl Approach {
    /// The closest approach of `plan`'s tubes; `None` without two tubes of
    /// the scenario's dimension.
    pub(crate) fn of(scenario: &Scenario, plan: &Plan) -> Option<Approach> {
        let n = plan.tubes.len();
        let h = plan.horizon;
        if n < 2 || !(h.is_finite() && h > 0.0) {
            return None;
        }
        let radii = radii(scenario, plan);
        let rmax = radii.iter().copied().fold(0.0, f64::max);
        let c = scenario.clearance;
        let slabs = (ENCLOSURE_BUDGET / n).clamp(MIN_SLABS, MAX_SLABS);
        let times: Vec<f64> = (0..=slabs).map(|i| h * i as f64 / slabs as f64).collect();
        // Each slab is scanned on its own (in parallel; the result does not
        // depend on the thread count), then the slabs' candidates are merged
        // in slab order.
        let scans: Vec<SlabScan> = (0..slabs)
            .into_par_iter()
            .map(|s| {
                let (t0, t1) = (times[s], times[s + 1]);
                let boxes: Vec<Bx> = plan.tubes.iter().map(|t| enclose(t, t0, t1)).collect();
                scan_slab(&boxes, &radii, rmax, c)
            })
            .collect();
        let mut fleet = Vec::with_capacity(slabs);
        // Per pair (i < j) its smallest slab margin so far, for the pairs
        // that came within the running threshold.
        let mut best: std::collections::HashMap<(usize, usize), (f64, usize)> =
            std::collections::HashMap::new();
        let mut kth = f64::INFINITY;
        for (s, scan) in scans.into_iter().enumerate() {
            fleet.push(scan.min);
            for (key, m) in scan.pairs {
                if m <= kth {
                    let e = best.entry(key).or_insert((m, s));
                    if m < e.0 {
                        *e = (m, s);
                    }
                }
            }
            if best.len() >= TIGHTEST {
                let mut v: Vec<f64> = best.values().map(|x| x.0).collect();
                v.sort_by(f64::total_cmp);
                kth = v[TIGHTEST - 1];
                // Keep the map small: pairs past the threshold cannot return.
                best.retain(|_, x| x.0 <= kth);
            }
        }
        let mut pairs: Vec<((usize, usize), (f64, usize))> = best.into_iter().collect();
        pairs.sort_by(|x, y| x.1 .0.total_cmp(&y.1 .0).then(x.0.cmp(&y.0)));
        pairs.truncate(TIGHTEST);
        let mut tightest: Vec<PairApproach> = pairs
            .iter()
            .map(|&((i, j), (_, s))| {
                let (ta, tb) = (&plan.tubes[i], &plan.tubes[j]);
                let r = reach(radii[i], radii[j], c);
                let (m, when) = refine(ta, tb, r, times[s], times[s + 1]);
                PairApproach {
                    a: ta.agent().to_string(),
                    b: tb.agent().to_string(),
                    margin: m,
                    when,
                }
            })
            .collect();
        tightest.sort_by(|x, y| x.margin.total_cmp(&y.margin));
        let index = |a: &str| plan.tubes.iter().position(|t| t.agent() == a);
        let series = tightest
            .iter()
            .take(5)
            .filter_map(|p| Some((index(&p.a)?, index(&p.b)?)))
            .map(|(i, j)| {
                let r = reach(radii[i], radii[j], c);
                (0..slabs)
                    .map(|s| {
                        let (t0, t1) = (times[s], times[s + 1]);
                        margin(
                            &enclose(&plan.tubes[i], t0, t1),
                            &enclose(&plan.tubes[j], t0, t1),
                            r,
                        )
                    })
                    .collect()
            })
            .collect();
        Some(Approach {
            times,
            fleet,
            tightest,
            series,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(lo: &[f64], hi: &[f64]) -> Bx {
        (lo.to_vec(), hi.to_vec())
    }

    #[test]
    fn margin_is_the_box_distance_less_the_reach() {
        // Boxes 3 apart in x and 4 in y: distance 5; reach 1.
        let a = bx(&[0.0, 0.0], &[1.0, 1.0]);
        let b = bx(&[4.0, 5.0], &[5.0, 6.0]);
        let m = margin(&a, &b, Interval::point(1.0));
        assert!(m <= 4.0 && m > 4.0 - 1e-12, "{m}");
        // Overlapping boxes: distance 0, margin −reach.
        let c = bx(&[0.5, 0.5], &[2.0, 2.0]);
        assert!(margin(&a, &c, Interval::point(0.25)) <= -0.25);
    }
}
