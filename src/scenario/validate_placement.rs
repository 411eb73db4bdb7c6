//! Where an agent's sets lie: the start, target and window boxes inside the
//! arena and clear of every obstacle active while the tube must be in them
//! (convex obstacles tested within a work budget), consecutive tasks
//! reachable in time under the input bound, and the starts (and the
//! targets) pairwise disjoint, the paper's Assumption 2.
//!
//! UNTRUSTED (user help): each rule here is an obligation `check` refutes
//! anyway (`proofs/soundness.md` §6), so `cert::verify` does not run them and
//! no trusted file reaches this one; the commands' loaders do
//! ([`validate_all`]), so users keep every message. It uses parry's
//! intersection tests ([`geometry::Collider`]).

use std::collections::HashMap;

use super::checks::Ctx;
use super::error::Issue;
use super::limits::{HULL_TEST_OVERHEAD, MAX_AGENT_OBSTACLE_PAIRS, MAX_HULL_WORK, MAX_ISSUES};
use super::model::{Aabb, Agent, Dynamics, Obstacle, Scenario, Shape};
use super::raw::RawScenario;
use super::validate::{begin, finish};
use crate::geometry;

/// Every validation rule of docs/formats.md §1: those of
/// [`validate`](super::validate::validate), then where the agents' sets lie
/// (for the sets that parsed), in one list of issues.
pub fn validate_all(raw: RawScenario) -> Result<Scenario, Vec<Issue>> {
    let mut p = begin(raw)?;
    if let Some(arena) = &p.arena {
        in_arena(&mut p.cx, arena, &p.obstacles, &p.agents, p.horizon);
    }
    disjoint(&mut p.cx, &p.agents);
    finish(p)
}

/// The placement rules alone, on a scenario already validated (for a
/// command that read it through [`from_json`](super::from_json), such as
/// `verify`, and wants to tell its user): every issue, none if it keeps them.
pub fn placement_issues(s: &Scenario) -> Vec<Issue> {
    let mut cx = Ctx::new();
    let agents: Vec<(usize, Agent)> = s.agents.iter().cloned().enumerate().collect();
    in_arena(&mut cx, &s.arena, &s.obstacles, &agents, s.horizon);
    disjoint(&mut cx, &agents);
    cx.finish()
}

/// Every set of every agent (`agents`: with its index in the file) inside
/// `arena` and clear of the obstacles active on the set's time interval;
/// an agent's windows reachable in time.
fn in_arena(
    cx: &mut Ctx,
    arena: &Aabb,
    obstacles: &[Obstacle],
    agents: &[(usize, Agent)],
    horizon: f64,
) {
    if agents.len().saturating_mul(obstacles.len()) > MAX_AGENT_OBSTACLE_PAIRS {
        cx.fail(
            "obstacles",
            format!(
                "too complex to validate: {} agents and {} obstacles exceed the limit of \
                 {MAX_AGENT_OBSTACLE_PAIRS} agent-obstacle pairs (every set of every agent is \
                 tested against every obstacle); use fewer obstacles or split the fleet",
                agents.len(),
                obstacles.len()
            ),
        );
        return;
    }
    let mut hulls = HullBudget::new(obstacles);
    // Each obstacle's bounding box, without a heap list a corner.
    let corner = |v: &[f64]| std::array::from_fn::<f64, 3, _>(|k| v.get(k).copied().unwrap_or(0.0));
    let bounds: Vec<[[f64; 3]; 2]> = (obstacles.iter().map(|o| o.shape.bounding_box()))
        .map(|b| [corner(&b.lo), corner(&b.hi)])
        .collect();
    let meets = |b: &Aabb, [lo, hi]: &[[f64; 3]; 2]| {
        (0..b.lo.len()).all(|k| b.lo[k] <= hi[k] && lo[k] <= b.hi[k])
    };
    for (i, a) in agents {
        // Each set with the closed time interval on which the tube must be
        // inside it: an obstacle matters only if it is active then.
        let mut sets = vec![
            (
                format!("agents[{i}].start"),
                "start set".to_string(),
                &a.start,
                [0.0, 0.0],
            ),
            (
                format!("agents[{i}].target"),
                "target set".to_string(),
                &a.target,
                [a.deadline.min(horizon), horizon],
            ),
        ];
        for (k, w) in a.windows.iter().enumerate() {
            sets.push((
                format!("agents[{i}].windows[{k}].box"),
                format!("window {k}"),
                &w.set,
                [w.from, w.to],
            ));
        }
        for (path, what, b, [t0, t1]) in sets {
            if !arena.contains_box(b) {
                cx.fail(&path, format!("{what} is not inside the arena"));
            }
            for (n, (o, bound)) in obstacles.iter().zip(&bounds).enumerate() {
                if o.active_during(t0, t1, horizon) && meets(b, bound) && hulls.meets(b, n) {
                    let when = match o.active {
                        Some([a0, a1]) => format!(" (active on [{a0}, {a1}])"),
                        None => String::new(),
                    };
                    cx.fail(
                        &path,
                        format!("{what} intersects obstacle {:?}{when}", o.name),
                    );
                }
            }
        }
        if !a.windows.is_empty() {
            reachable_in_time(cx, *i, a, arena);
        }
    }
    if hulls.exhausted {
        // Listed even past MAX_ISSUES: it says why the list is incomplete.
        cx.issues.push(Issue {
            path: "obstacles".into(),
            rule: format!(
                "too complex to validate: the start and target sets lie near convex obstacles \
                 so often that testing them exceeds the work limit ({MAX_HULL_WORK} hull points \
                 in intersection tests); use fewer, smaller or simpler convex obstacles"
            ),
        });
    }
}

/// The paper's Assumption 2: starts pairwise disjoint, targets pairwise
/// disjoint (closed sets: touching is overlapping).
fn disjoint(cx: &mut Ctx, agents: &[(usize, Agent)]) {
    for set in ["start", "target"] {
        let boxes: Vec<&Aabb> = agents
            .iter()
            .map(|(_, a)| if set == "start" { &a.start } else { &a.target })
            .collect();
        let (pairs, more) = overlapping_pairs(&boxes, MAX_ISSUES);
        cx.uncounted |= more;
        for (i, j) in pairs {
            let (ri, ai) = (&agents[i].0, &agents[i].1);
            let rj = agents[j].0;
            cx.fail(
                format!("agents[{rj}].{set}"),
                format!(
                    "{set} set overlaps the {set} set of agent {:?} (agents[{ri}]); {set} sets must be disjoint",
                    ai.name
                ),
            );
        }
    }
}

/// Box-versus-shape tests (for a box that meets the shape's bounding box),
/// counting the work spent on hulls. Obstacles are prepared (hulls built by
/// parry) on first use, and only those kept.
struct HullBudget<'a> {
    shapes: &'a [Obstacle],
    prepared: HashMap<usize, geometry::Collider>,
    work: usize,
    /// A test was skipped for lack of budget (the scenario is then rejected).
    exhausted: bool,
}

impl<'a> HullBudget<'a> {
    fn new(shapes: &'a [Obstacle]) -> Self {
        HullBudget {
            shapes,
            prepared: HashMap::new(),
            work: 0,
            exhausted: false,
        }
    }

    /// Obstacle `i` meets the closed box `b`.
    fn meets(&mut self, b: &Aabb, i: usize) -> bool {
        let shape = &self.shapes[i].shape;
        if let Shape::Convex { points } = shape {
            let inside = |p: &[f64]| (0..p.len()).all(|k| b.lo[k] <= p[k] && p[k] <= b.hi[k]);
            if points.iter().any(inside) {
                return true;
            }
        }
        let collider = (self.prepared.entry(i)).or_insert_with(|| geometry::Collider::new(shape));
        if let geometry::Collider::Hull(h) = collider {
            let cost = h.vertex_count() + HULL_TEST_OVERHEAD;
            if self.work + cost > MAX_HULL_WORK {
                self.exhausted = true;
                return false;
            }
            self.work += cost;
        }
        collider.meets_box(&b.lo, &b.hi)
    }
}

/// Pairs `(i, j)`, `i < j`, of boxes that touch or overlap: at most `limit`
/// of them (those are reported), and whether there are more. The search
/// stops at the `limit + 1`-th pair, so its cost is `O(N log^d N)` plus the
/// pairs found, whatever the boxes: no pair is tested merely because the
/// boxes overlap along one axis (a hostile file of 100,000 identical start
/// sets, or of slabs stacked along one axis and spanning the others, costs
/// what a valid file does).
fn overlapping_pairs(boxes: &[&Aabb], limit: usize) -> (Vec<(usize, usize)>, bool) {
    let dims = boxes.first().map_or(0, |b| b.lo.len());
    let mut search = PairSearch {
        boxes,
        found: std::collections::BTreeSet::new(),
        limit,
    };
    if dims > 0 {
        let all: Vec<usize> = (0..boxes.len()).collect();
        search.stream(all.clone(), all, dims - 1);
    }
    let more = search.found.len() > limit;
    (search.found.into_iter().take(limit).collect(), more)
}

/// Below this many intervals or points, a [`PairSearch::stream`] call tests
/// every pair of them.
const BRUTE_FORCE: usize = 24;

/// The segment-tree search of Edelsbrunner's box intersection (streamed, as
/// in Zomorodian and Edelsbrunner's "Fast software for box intersections"):
/// two closed boxes meet iff in every dimension the lower end of one lies in
/// the other's interval. In dimension `d` the boxes play two roles, as
/// intervals `[lo, hi]` and as points `lo`; a node of the (implicit) tree
/// over the points' lower ends hands the intervals that span all its points
/// down to dimension `d − 1` with its points (once per role), and the rest to
/// the children whose points they may contain.
struct PairSearch<'a> {
    boxes: &'a [&'a Aabb],
    /// Distinct meeting pairs found, `(min, max)`.
    found: std::collections::BTreeSet<(usize, usize)>,
    /// The search stops when more than this many are found.
    limit: usize,
}

impl PairSearch<'_> {
    fn full(&self) -> bool {
        self.found.len() > self.limit
    }

    fn report(&mut self, i: usize, j: usize) {
        if i != j && self.boxes[i].intersects(self.boxes[j]) {
            self.found.insert((i.min(j), i.max(j)));
        }
    }

    /// Reports every pair of an interval of `ints` and a point of `pts`
    /// whose boxes meet and whose point's lower end in dimension `d` lies in
    /// the interval's `[lo, hi]` (the pairs of the two sets meet in every
    /// dimension above `d` already); it may report other meeting pairs.
    fn stream(&mut self, ints: Vec<usize>, mut pts: Vec<usize>, d: usize) {
        if self.full() || ints.is_empty() || pts.is_empty() {
            return;
        }
        if ints.len() <= BRUTE_FORCE || pts.len() <= BRUTE_FORCE {
            for &i in &ints {
                for &p in &pts {
                    self.report(i, p);
                    if self.full() {
                        return;
                    }
                }
            }
            return;
        }
        let b = self.boxes;
        let (lo, hi) = (|i: usize| b[i].lo[d], |i: usize| b[i].hi[d]);
        if d == 0 {
            // one dimension left: for each interval, the points whose lower
            // end it holds, by binary search in the sorted points
            pts.sort_by(|&p, &q| lo(p).total_cmp(&lo(q)));
            for &i in &ints {
                let first = pts.partition_point(|&p| lo(p) < lo(i));
                for &p in &pts[first..] {
                    if lo(p) > hi(i) {
                        break;
                    }
                    self.report(i, p);
                    if self.full() {
                        return;
                    }
                }
            }
            return;
        }
        let (pmin, pmax) = (pts.iter()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, z), &p| {
            (a.min(lo(p)), z.max(lo(p)))
        });
        let (span, rest): (Vec<usize>, Vec<usize>) = (ints.into_iter())
            .filter(|&i| lo(i) <= pmax && hi(i) >= pmin)
            .partition(|&i| lo(i) <= pmin && hi(i) >= pmax);
        if !span.is_empty() {
            self.stream(span.clone(), pts.clone(), d - 1);
            self.stream(pts.clone(), span, d - 1);
        }
        if rest.is_empty() || pmin == pmax {
            // (with one lower end among the points, every interval holding
            // it spans them all)
            return;
        }
        let m = pts.len() / 2;
        pts.select_nth_unstable_by(m, |&p, &q| lo(p).total_cmp(&lo(q)));
        let mid = lo(pts[m]);
        // both sides non-empty: `mid` is the lowest end only if some end
        // lies above it
        let left_of = |p: usize| {
            if mid > pmin {
                lo(p) < mid
            } else {
                lo(p) <= mid
            }
        };
        let (left, right): (Vec<usize>, Vec<usize>) = pts.into_iter().partition(|&p| left_of(p));
        let left_max = (left.iter()).fold(f64::NEG_INFINITY, |z, &p| z.max(lo(p)));
        let right_min = (right.iter()).fold(f64::INFINITY, |a, &p| a.min(lo(p)));
        let to_left = (rest.iter())
            .copied()
            .filter(|&i| lo(i) <= left_max)
            .collect();
        let to_right = (rest.into_iter()).filter(|&i| hi(i) >= right_min).collect();
        self.stream(to_left, left, d);
        self.stream(to_right, right, d);
    }
}

/// A bound on `|ẋ|_∞` that no admissible input and disturbance exceeds
/// (`None` without an input bound): `g_max·ū + w̄` for the single integrator
/// and the omni robot (`|R(θ)u|_∞ ≤ √2·ū`), and `max_i Σ_j |a_ij|·max|x_j| +
/// max_i Σ_j |b_ij|·ū + w̄` over the arena for the linear model. Generous on
/// purpose: it only rejects windows that *no* trajectory can connect.
fn speed_bound(a: &Agent, arena: &Aabb) -> Option<f64> {
    let u = a.input_bound?;
    let w = a.disturbance;
    let v = match &a.dynamics {
        Dynamics::SingleIntegrator { gain_max, .. } => gain_max * u + w,
        Dynamics::Omni { .. } => std::f64::consts::SQRT_2 * u + w,
        Dynamics::Linear { a: am, b } => {
            let xmax: Vec<f64> = (0..arena.lo.len())
                .map(|j| arena.lo[j].abs().max(arena.hi[j].abs()))
                .collect();
            let drift = am
                .iter()
                .map(|row| row.iter().zip(&xmax).map(|(x, m)| x.abs() * m).sum::<f64>())
                .fold(0.0, f64::max);
            let gain = b
                .iter()
                .map(|row| row.iter().map(|x| x.abs()).sum::<f64>())
                .fold(0.0, f64::max);
            drift + gain * u + w
        }
    };
    v.is_finite().then_some(v)
}

/// Consecutive tasks of an agent (start set at 0, its windows, the target at
/// the deadline) must be connectable under the input bound: the max-norm gap
/// between two consecutive boxes may not exceed the [`speed_bound`] times the
/// time between them. The error names both.
fn reachable_in_time(cx: &mut Ctx, i: usize, a: &Agent, arena: &Aabb) {
    let Some(v) = speed_bound(a, arena) else {
        return;
    };
    // (path, name, box, from, to)
    let mut tasks = vec![(
        format!("agents[{i}].start"),
        "the start set".to_string(),
        &a.start,
        0.0,
        0.0,
    )];
    for (k, w) in a.windows.iter().enumerate() {
        tasks.push((
            format!("agents[{i}].windows[{k}]"),
            format!("windows[{k}]"),
            &w.set,
            w.from,
            w.to,
        ));
    }
    tasks.push((
        format!("agents[{i}].target"),
        "the target set".to_string(),
        &a.target,
        a.deadline,
        a.deadline,
    ));
    for pair in tasks.windows(2) {
        let (_, prev, pb, _, end) = &pair[0];
        let (path, next, nb, begin, _) = &pair[1];
        let gap = (0..pb.lo.len())
            .map(|k| (nb.lo[k] - pb.hi[k]).max(pb.lo[k] - nb.hi[k]).max(0.0))
            .fold(0.0, f64::max);
        let dt = (begin - end).max(0.0);
        // a relative tolerance: only a clearly impossible move is an error
        if gap > v * dt * (1.0 + 1e-9) + 1e-12 {
            cx.fail(
                path,
                format!(
                    "impossible speed between {prev} (until t = {end}) and {next} (from t = {begin}): \
                     they are {gap} apart (max norm), more than the {} that the largest speed {v} \
                     (gain x input_bound + disturbance) covers in {dt} s",
                    v * dt
                ),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every meeting pair, pair by pair (the reference).
    fn brute(boxes: &[Aabb]) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for i in 0..boxes.len() {
            for j in i + 1..boxes.len() {
                if boxes[i].intersects(&boxes[j]) {
                    out.push((i, j));
                }
            }
        }
        out
    }

    /// Seeded boxes of `dims` dimensions on a coarse grid (so that ends tie
    /// and boxes touch), some of them points and some long slabs.
    fn random_boxes(n: usize, dims: usize, seed: u64) -> Vec<Aabb> {
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut next = move |m: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % m) as f64
        };
        (0..n)
            .map(|_| {
                let lo: Vec<f64> = (0..dims).map(|_| next(40)).collect();
                let hi = (lo.iter())
                    .map(|&l| match next(10) as u32 {
                        0 => l,
                        1 => l + 30.0,
                        _ => l + next(4),
                    })
                    .collect();
                Aabb { lo, hi }
            })
            .collect()
    }

    #[test]
    fn the_search_finds_every_meeting_pair() {
        for dims in 1..=3 {
            for (n, seed) in [(0, 1), (1, 2), (30, 3), (200, 4), (600, 5)] {
                let boxes = random_boxes(n, dims, seed + 10 * dims as u64);
                let refs: Vec<&Aabb> = boxes.iter().collect();
                let want = brute(&boxes);
                let (got, more) = overlapping_pairs(&refs, usize::MAX - 1);
                assert_eq!((got, more), (want.clone(), false), "{dims}-D, {n} boxes");
                // with a limit: that many of them, and "more"
                if want.len() > 5 {
                    let (got, more) = overlapping_pairs(&refs, 5);
                    assert!(more && got.len() == 5, "{dims}-D, {n} boxes");
                    assert!(got.iter().all(|p| want.contains(p)));
                }
            }
        }
    }

    #[test]
    fn hostile_sets_stop_at_the_limit_or_cost_no_pair_tests() {
        let unit = |lo: [f64; 3], hi: [f64; 3]| Aabb {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        };
        // 100,000 identical boxes: 5·10⁹ meeting pairs, 101 found
        let same = vec![unit([0.0; 3], [1.0; 3]); 100_000];
        let refs: Vec<&Aabb> = same.iter().collect();
        let (got, more) = overlapping_pairs(&refs, MAX_ISSUES);
        assert!(more);
        assert_eq!(got.len(), MAX_ISSUES);
        // slabs stacked along each axis in turn, each spanning the other
        // two: every pair overlaps along two axes, none meets
        let slabs: Vec<Aabb> = (0..60_000)
            .map(|i| {
                let (axis, k) = (i % 3, (i / 3) as f64);
                let mut lo = [-1e6; 3];
                let mut hi = [1e6; 3];
                lo[axis] = 2.0 * k;
                hi[axis] = 2.0 * k + 1.0;
                unit(lo, hi)
            })
            .collect();
        // (slabs of different axes cross: keep one axis per third)
        let per_axis: Vec<Aabb> = slabs
            .iter()
            .enumerate()
            .filter(|(i, _)| i % 3 == 0)
            .map(|(_, b)| b.clone())
            .collect();
        let refs: Vec<&Aabb> = per_axis.iter().collect();
        assert_eq!(overlapping_pairs(&refs, MAX_ISSUES), (vec![], false));
        let refs: Vec<&Aabb> = slabs.iter().collect();
        let (got, more) = overlapping_pairs(&refs, MAX_ISSUES);
        assert!(more && got.len() == MAX_ISSUES);
    }
}
