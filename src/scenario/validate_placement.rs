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
use super::limits::{HULL_TEST_OVERHEAD, MAX_HULL_WORK, MAX_ISSUES};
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
        let (pairs, total) = overlapping_pairs(&boxes, MAX_ISSUES);
        cx.suppressed += total - pairs.len();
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

/// Pairs `(i, j)`, `i < j`, of boxes that touch or overlap, by sweeping along
/// dimension 0 (so a large team is not compared pair by pair): at most
/// `limit` of them (those are reported), and the number of all such pairs.
fn overlapping_pairs(boxes: &[&Aabb], limit: usize) -> (Vec<(usize, usize)>, usize) {
    let mut order: Vec<usize> = (0..boxes.len()).collect();
    order.sort_by(|&a, &b| boxes[a].lo[0].total_cmp(&boxes[b].lo[0]));
    let mut out = Vec::new();
    let mut total = 0;
    for (n, &i) in order.iter().enumerate() {
        for &j in &order[n + 1..] {
            if boxes[j].lo[0] > boxes[i].hi[0] {
                break;
            }
            if boxes[i].intersects(boxes[j]) {
                total += 1;
                if out.len() < limit {
                    out.push((i.min(j), i.max(j)));
                }
            }
        }
    }
    out.sort_unstable();
    (out, total)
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
