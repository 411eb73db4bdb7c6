//! Every validation rule of docs/formats.md §1, applied to a parsed file. Each
//! violation is an [`Issue`] naming the field path (`agents[2].target.hi[1]`) and
//! the rule; all violations of a file are collected, not just the first.

use std::collections::HashSet;
use std::f64::consts::FRAC_PI_2;

use super::model::*;
use super::raw::*;
use super::Issue;
use crate::geometry;

/// Most agents in one scenario.
pub const MAX_AGENTS: usize = 10_000;
/// Most obstacles in one scenario.
pub const MAX_OBSTACLES: usize = 10_000;
/// Most points of one convex obstacle.
pub const MAX_HULL_POINTS: usize = 1_000;
/// Longest agent or obstacle name.
pub const MAX_NAME_LEN: usize = 64;
/// Longest scenario name or description.
pub const MAX_TEXT_LEN: usize = 4096;
/// Most timed windows of one agent.
pub const MAX_WINDOWS: usize = 1_000;
/// Largest magnitude of an integer priority (exact in an `f64`).
pub const MAX_PRIORITY: i64 = 1 << 53;

/// Most issues listed for one file; the rest are counted in a final issue (a
/// hostile file with 10,000 identical start sets has 50 million overlapping
/// pairs, which must not become 50 million messages).
pub const MAX_ISSUES: usize = 100;

struct Ctx {
    issues: Vec<Issue>,
    seen: HashSet<(String, String)>,
    /// Issues not listed because [`MAX_ISSUES`] were listed already.
    suppressed: usize,
}

impl Ctx {
    fn fail(&mut self, path: impl Into<String>, rule: impl Into<String>) {
        let issue = Issue {
            path: path.into(),
            rule: rule.into(),
        };
        // One bad value in [defaults] is reported once, not once per agent.
        if self
            .seen
            .contains(&(issue.path.clone(), issue.rule.clone()))
        {
            return;
        }
        if self.issues.len() >= MAX_ISSUES {
            self.suppressed += 1;
            return;
        }
        self.seen.insert((issue.path.clone(), issue.rule.clone()));
        self.issues.push(issue);
    }

    /// The issues, with a last one counting those not listed.
    fn finish(mut self) -> Vec<Issue> {
        if self.suppressed > 0 {
            self.issues.push(Issue {
                path: String::new(),
                rule: format!(
                    "... and {} more issues (only the first {MAX_ISSUES} are listed)",
                    self.suppressed
                ),
            });
        }
        self.issues
    }

    fn finite(&mut self, path: &str, x: f64) -> bool {
        if x.is_finite() {
            true
        } else {
            self.fail(path, format!("must be a finite number, found {x}"));
            false
        }
    }

    fn positive(&mut self, path: &str, x: f64) -> bool {
        if !self.finite(path, x) {
            return false;
        }
        if x > 0.0 {
            true
        } else {
            self.fail(path, format!("must be positive, found {x}"));
            false
        }
    }

    fn non_negative(&mut self, path: &str, x: f64) -> bool {
        if !self.finite(path, x) {
            return false;
        }
        if x >= 0.0 {
            true
        } else {
            self.fail(path, format!("must not be negative, found {x}"));
            false
        }
    }

    fn vector(&mut self, path: &str, v: &[f64], dim: usize) -> bool {
        if v.len() != dim {
            return self.wrong_dimension(path, v.len(), dim);
        }
        let mut ok = true;
        for (k, &x) in v.iter().enumerate() {
            ok &= self.finite(&format!("{path}[{k}]"), x);
        }
        ok
    }

    /// A vector of `n` entries where `dim` are needed (always `false`).
    fn wrong_dimension(&mut self, path: &str, n: usize, dim: usize) -> bool {
        self.fail(
            path,
            format!("wrong dimension: has {n} entries, the scenario has dimension {dim}"),
        );
        false
    }

    fn aabb(&mut self, path: &str, b: &RawBox, dim: usize) -> Option<Aabb> {
        let ok_lo = self.vector(&format!("{path}.lo"), &b.lo, dim);
        let ok_hi = self.vector(&format!("{path}.hi"), &b.hi, dim);
        if !(ok_lo && ok_hi) {
            return None;
        }
        let mut ok = true;
        for k in 0..dim {
            if b.lo[k] > b.hi[k] {
                self.fail(
                    format!("{path}.hi[{k}]"),
                    format!(
                        "lo > hi: lo[{k}] = {} is greater than hi[{k}] = {}",
                        b.lo[k], b.hi[k]
                    ),
                );
                ok = false;
            }
        }
        ok.then(|| Aabb {
            lo: b.lo.clone(),
            hi: b.hi.clone(),
        })
    }

    fn name(&mut self, path: &str, name: &str) {
        let valid = !name.is_empty()
            && name.len() <= MAX_NAME_LEN
            && name
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphanumeric())
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !valid {
            self.fail(
                path,
                format!(
                    "invalid name {name:?}: use 1 to {MAX_NAME_LEN} characters from A-Z a-z 0-9 _ - ., starting with a letter or digit"
                ),
            );
        }
    }
}

/// Where a merged agent field came from, for error paths.
fn source(agent_has: bool, i: usize, field: &str) -> String {
    if agent_has {
        format!("agents[{i}].{field}")
    } else {
        format!("defaults.{field}")
    }
}

/// Validates a parsed file and builds the normalised [`Scenario`].
pub fn validate(mut raw: RawScenario) -> Result<Scenario, Vec<Issue>> {
    let mut cx = Ctx {
        issues: Vec::new(),
        seen: HashSet::new(),
        suppressed: 0,
    };
    if raw.format != SCENARIO_FORMAT {
        cx.fail(
            "format",
            format!(
                "unsupported format {:?}: expected {SCENARIO_FORMAT:?}",
                raw.format
            ),
        );
    }
    if raw.name.is_empty()
        || raw.name.len() > MAX_TEXT_LEN
        || raw.name.chars().any(char::is_control)
    {
        cx.fail(
            "name",
            format!("must be 1 to {MAX_TEXT_LEN} characters without control characters"),
        );
    }
    let description = raw.description.clone().unwrap_or_default();
    if description.len() > MAX_TEXT_LEN {
        cx.fail("description", format!("longer than {MAX_TEXT_LEN} bytes"));
    }
    let dim = match raw.dimension {
        2 => 2,
        3 => 3,
        other => {
            cx.fail("dimension", format!("must be 2 or 3, found {other}"));
            return Err(cx.finish());
        }
    };

    // Size limits first: a hostile file stops here before any quadratic work.
    if raw.agents.is_empty() {
        cx.fail("agents", "a scenario needs at least one agent");
    }
    if raw.agents.len() > MAX_AGENTS {
        cx.fail(
            "agents",
            format!("{} agents exceed the limit {MAX_AGENTS}", raw.agents.len()),
        );
    }
    if raw.obstacles.len() > MAX_OBSTACLES {
        cx.fail(
            "obstacles",
            format!(
                "{} obstacles exceed the limit {MAX_OBSTACLES}",
                raw.obstacles.len()
            ),
        );
    }
    if !cx.issues.is_empty() {
        return Err(cx.finish());
    }

    let arena = cx.aabb("arena", &raw.arena, dim);
    if let Some(a) = &arena {
        for k in 0..dim {
            if a.lo[k] >= a.hi[k] {
                cx.fail(
                    format!("arena.hi[{k}]"),
                    "the arena must have positive extent in every dimension",
                );
            }
        }
    }
    let clearance = raw.clearance.unwrap_or(0.0);
    cx.non_negative("clearance", clearance);

    // The horizon defaults to the largest deadline.
    let defaults = raw.defaults.clone().unwrap_or_default();
    let merged: Vec<RawAgentFields> = raw.agents.iter().map(|a| a.merged(&defaults)).collect();
    let largest_deadline = merged
        .iter()
        .filter_map(|m| m.deadline)
        .filter(|d| d.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let horizon = match raw.horizon {
        Some(h) => {
            cx.positive("horizon", h);
            h
        }
        None => largest_deadline,
    };
    let obstacles = validate_obstacles(&mut cx, &mut raw.obstacles, dim, horizon);

    let mut agents = Vec::with_capacity(raw.agents.len());
    let mut names = HashSet::new();
    for (i, (ra, m)) in raw.agents.iter().zip(&merged).enumerate() {
        let p = format!("agents[{i}]");
        cx.name(&format!("{p}.name"), &ra.name);
        if !names.insert(ra.name.as_str()) {
            cx.fail(
                format!("{p}.name"),
                format!("duplicate agent name {:?}", ra.name),
            );
        }
        if let Some(agent) = validate_agent(&mut cx, i, ra, m, dim, horizon) {
            agents.push((i, agent));
        }
    }

    // Geometry against the arena and obstacles (only for boxes that parsed).
    if let Some(arena) = &arena {
        let mut hulls = HullBudget::new(&obstacles);
        let bounds: Vec<Aabb> = obstacles.iter().map(|o| o.shape.bounding_box()).collect();
        for (i, a) in &agents {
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
                    if o.active_during(t0, t1, horizon) && b.intersects(bound) && hulls.meets(b, n)
                    {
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
                reachable_in_time(&mut cx, *i, a, arena);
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
    // The paper's Assumption 2: starts pairwise disjoint, targets pairwise
    // disjoint (closed sets: touching is overlapping).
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

    if !cx.issues.is_empty() || arena.is_none() || agents.len() != raw.agents.len() {
        if cx.issues.is_empty() {
            cx.fail("agents", "invalid agent");
        }
        return Err(cx.finish());
    }
    Ok(Scenario {
        format: SCENARIO_FORMAT.to_string(),
        name: raw.name.clone(),
        description,
        dimension: dim,
        horizon,
        clearance,
        arena: arena.expect("checked above"),
        obstacles,
        agents: agents.into_iter().map(|(_, a)| a).collect(),
    })
}

/// Work limit of the box-versus-hull tests of one scenario, in hull points
/// summed over the GJK tests run (plus [`HULL_TEST_OVERHEAD`] each).
/// Each hull is built once (parry) and every test scans its vertices a few
/// times, so 2,000 agents near twenty 1,000-point hulls (a 1 MB file) would
/// still cost minutes; with the limit the worst case is well under a second.
/// Realistic scenarios stay far below: a test runs only for a box that meets
/// a hull's bounding box but contains none of its points.
pub const MAX_HULL_WORK: usize = 200_000;

/// Fixed cost of one box-versus-hull test in the [`MAX_HULL_WORK`] budget.
pub const HULL_TEST_OVERHEAD: usize = 50;

/// Box-versus-shape tests (for a box that meets the shape's bounding box),
/// counting the work spent on hulls. Obstacles are prepared (hulls built by
/// parry) on first use.
struct HullBudget<'a> {
    shapes: &'a [Obstacle],
    prepared: Vec<Option<geometry::Collider>>,
    work: usize,
    /// A test was skipped for lack of budget (the scenario is then rejected).
    exhausted: bool,
}

impl<'a> HullBudget<'a> {
    fn new(shapes: &'a [Obstacle]) -> Self {
        HullBudget {
            shapes,
            prepared: vec![None; shapes.len()],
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
        let collider = self.prepared[i].get_or_insert_with(|| geometry::Collider::new(shape));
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

fn validate_obstacles(
    cx: &mut Ctx,
    raw: &mut [RawObstacle],
    dim: usize,
    horizon: f64,
) -> Vec<Obstacle> {
    let mut out = Vec::new();
    let mut names = HashSet::new();
    for (i, o) in raw.iter_mut().enumerate() {
        let p = format!("obstacles[{i}]");
        cx.name(&format!("{p}.name"), &o.name);
        if !names.insert(o.name.as_str()) {
            cx.fail(
                format!("{p}.name"),
                format!("duplicate obstacle name {:?}", o.name),
            );
        }
        let given = [o.box_.is_some(), o.ball.is_some(), o.convex.is_some()]
            .iter()
            .filter(|&&b| b)
            .count();
        if given != 1 {
            cx.fail(
                p.clone(),
                format!("an obstacle needs exactly one of `box`, `ball`, `convex`; found {given}"),
            );
            continue;
        }
        let shape = if let Some(b) = &o.box_ {
            cx.aabb(&format!("{p}.box"), b, dim).map(Shape::Box)
        } else if let Some(b) = &o.ball {
            let ok = cx.vector(&format!("{p}.ball.center"), &b.center, dim);
            let ok_r = cx.non_negative(&format!("{p}.ball.radius"), b.radius);
            (ok && ok_r).then(|| Shape::Ball {
                center: b.center.clone(),
                radius: b.radius,
            })
        } else {
            let c = o.convex.as_mut().expect("exactly one shape");
            if c.points.is_empty() || c.points.len() > MAX_HULL_POINTS {
                cx.fail(
                    format!("{p}.convex.points"),
                    format!(
                        "needs 1 to {MAX_HULL_POINTS} points, found {}",
                        c.points.len()
                    ),
                );
                None
            } else {
                let mut ok = true;
                for (j, (n, kept)) in c.points.iter().enumerate() {
                    let path = format!("{p}.convex.points[{j}]");
                    ok &= if n == dim {
                        cx.vector(&path, kept, dim)
                    } else {
                        cx.wrong_dimension(&path, n, dim)
                    };
                }
                // Moved, not copied: the rows read are the shape's.
                ok.then(|| c.points.take_rows(dim))
                    .flatten()
                    .map(|points| Shape::Convex { points })
            }
        };
        let active = match &o.active {
            None => Some(None),
            Some(v) => {
                let path = format!("{p}.active");
                if v.len() != 2 {
                    cx.fail(
                        &path,
                        format!("needs two entries [t0, t1] (seconds), found {}", v.len()),
                    );
                    None
                } else if cx.finite(&format!("{path}[0]"), v[0])
                    & cx.finite(&format!("{path}[1]"), v[1])
                {
                    if !(0.0 <= v[0] && v[0] <= v[1]) {
                        cx.fail(
                            &path,
                            format!("must satisfy 0 <= t0 <= t1, found [{}, {}]", v[0], v[1]),
                        );
                        None
                    } else if horizon.is_finite() && v[1] > horizon {
                        cx.fail(
                            &path,
                            format!("ends at {} after the horizon {horizon}", v[1]),
                        );
                        None
                    } else if v[0] == 0.0 && v[1] == horizon {
                        // the whole horizon: the same as leaving it out
                        Some(None)
                    } else {
                        Some(Some([v[0], v[1]]))
                    }
                } else {
                    None
                }
            }
        };
        if let (Some(shape), Some(active)) = (shape, active) {
            out.push(Obstacle {
                name: o.name.clone(),
                shape,
                active,
            });
        }
    }
    out
}

fn validate_agent(
    cx: &mut Ctx,
    i: usize,
    ra: &RawAgent,
    m: &RawAgentFields,
    dim: usize,
    horizon: f64,
) -> Option<Agent> {
    let p = format!("agents[{i}]");
    let start = cx.aabb(&format!("{p}.start"), &ra.start, dim);
    let target = cx.aabb(&format!("{p}.target"), &ra.target, dim);
    let mut ok = start.is_some() && target.is_some();

    let mut required = |cx: &mut Ctx, v: Option<f64>, field: &str| -> f64 {
        match v {
            Some(x) => x,
            None => {
                cx.fail(
                    format!("{p}.{field}"),
                    format!("missing: set `{field}` on the agent or in [defaults]"),
                );
                ok = false;
                f64::NAN
            }
        }
    };
    let deadline = required(cx, m.deadline, "deadline");
    let windows = validate_windows(cx, &p, ra, dim, horizon, m.deadline);
    ok &= windows.is_some();
    let windows = windows.unwrap_or_default();
    let (min_width, max_width) = match width_defaults(&start, &target, &windows, m) {
        Ok(w) => w,
        Err(rule) => {
            cx.fail(format!("{p}.min_width"), rule);
            ok = false;
            (f64::NAN, f64::NAN)
        }
    };
    let radius = m.radius.unwrap_or(0.0);
    let disturbance = m.disturbance.unwrap_or(0.0);

    let src = |has: bool, f: &str| source(has, i, f);
    if m.deadline.is_some() {
        let path = src(ra.deadline.is_some(), "deadline");
        if cx.positive(&path, deadline) && horizon.is_finite() && deadline > horizon {
            cx.fail(
                path,
                format!("deadline {deadline} exceeds the horizon {horizon}"),
            );
            ok = false;
        }
    }
    ok &= cx.non_negative(&src(ra.radius.is_some(), "radius"), radius);
    ok &= cx.non_negative(&src(ra.disturbance.is_some(), "disturbance"), disturbance);
    if m.min_width.is_some() {
        ok &= cx.positive(&src(ra.min_width.is_some(), "min_width"), min_width);
    }
    if m.max_width.is_some() && m.min_width.is_none() {
        ok &= cx.positive(&src(ra.max_width.is_some(), "max_width"), max_width);
    }
    if m.max_width.is_some() && m.min_width.is_some() {
        let path = src(ra.max_width.is_some(), "max_width");
        if cx.positive(&path, max_width) && max_width < min_width {
            cx.fail(
                path,
                format!("max_width {max_width} is smaller than min_width {min_width}"),
            );
            ok = false;
        }
    }
    if let Some(h) = m.sample_period {
        ok &= cx.positive(&src(ra.sample_period.is_some(), "sample_period"), h);
    }
    if let Some(u) = m.input_bound {
        ok &= cx.positive(&src(ra.input_bound.is_some(), "input_bound"), u);
    }
    let priority = m.priority.unwrap_or(0);
    // `unsigned_abs`: `i64::MIN.abs()` overflows (and wraps to a negative
    // number in release builds, which would pass the test).
    if priority.unsigned_abs() > MAX_PRIORITY.unsigned_abs() {
        cx.fail(
            src(ra.priority.is_some(), "priority"),
            format!("magnitude must be at most 2^53 (exact as a JSON number), found {priority}"),
        );
        ok = false;
    }
    let controller = match &m.controller {
        Some(c) => {
            ok &= cx.positive(
                &format!("{}.gain", src(ra.controller.is_some(), "controller")),
                c.gain,
            );
            Controller { gain: c.gain }
        }
        None => Controller { gain: 1.0 },
    };
    let dynamics = match &m.dynamics {
        Some(d) => validate_dynamics(cx, &src(ra.dynamics.is_some(), "dynamics"), d, dim),
        None => {
            cx.fail(
                format!("{p}.dynamics"),
                "missing: set `dynamics` on the agent or in [defaults]",
            );
            None
        }
    };
    if !ok {
        return None;
    }
    Some(Agent {
        name: ra.name.clone(),
        start: start?,
        target: target?,
        deadline,
        radius,
        disturbance,
        min_width,
        max_width,
        check_max_width: m.check_max_width.unwrap_or(false),
        windows,
        dynamics: dynamics?,
        controller,
        sample_period: m.sample_period,
        input_bound: m.input_bound,
        priority,
    })
}

/// `min_width` and `max_width`, each as given or derived from `m`, the
/// smallest side of the start, target and window boxes: `max_width =
/// max(m, min_width)` and `min_width = min(m, max_width) / 2`. `Err` if a
/// default is needed and `m` is not positive (a box of zero extent).
fn width_defaults(
    start: &Option<Aabb>,
    target: &Option<Aabb>,
    windows: &[TimedWindow],
    m: &RawAgentFields,
) -> Result<(f64, f64), String> {
    if let (Some(lo), Some(hi)) = (m.min_width, m.max_width) {
        return Ok((lo, hi));
    }
    let (Some(start), Some(target)) = (start, target) else {
        // reported at the boxes; no default to derive
        return Ok((f64::NAN, f64::NAN));
    };
    let mut smallest = f64::INFINITY;
    let mut which = String::new();
    let named = [("start set", start), ("target set", target)]
        .into_iter()
        .map(|(n, b)| (n.to_string(), b))
        .chain(
            windows
                .iter()
                .enumerate()
                .map(|(k, w)| (format!("window {k}"), &w.set)),
        );
    for (name, b) in named {
        for (k, side) in b.size().into_iter().enumerate() {
            if side < smallest {
                smallest = side;
                which = format!("{name}, dimension {k}");
            }
        }
    }
    if !(smallest > 0.0 && smallest.is_finite()) {
        return Err(format!(
            "missing, and no default can be derived: the smallest side of the start, target and \
             window boxes is {smallest} ({which}); set `min_width` and `max_width`"
        ));
    }
    let max_width = m.max_width.unwrap_or(match m.min_width {
        Some(lo) => smallest.max(lo),
        None => smallest,
    });
    let min_width = m.min_width.unwrap_or(0.5 * smallest.min(max_width));
    Ok((min_width, max_width))
}

/// The agent's `windows`: boxes, `0 ≤ from ≤ to ≤ min(deadline, H)`, ordered
/// by time without overlap (`from_k ≥ to_{k-1}`). `None` if any is invalid.
fn validate_windows(
    cx: &mut Ctx,
    p: &str,
    ra: &RawAgent,
    dim: usize,
    horizon: f64,
    deadline: Option<f64>,
) -> Option<Vec<TimedWindow>> {
    let Some(raw) = &ra.windows else {
        return Some(Vec::new());
    };
    if raw.len() > MAX_WINDOWS {
        cx.fail(
            format!("{p}.windows"),
            format!("{} windows exceed the limit {MAX_WINDOWS}", raw.len()),
        );
        return None;
    }
    let mut out = Vec::with_capacity(raw.len());
    let mut ok = true;
    // the last window that parsed: its index and end
    let mut last: Option<(usize, f64)> = None;
    for (k, w) in raw.iter().enumerate() {
        let wp = format!("{p}.windows[{k}]");
        let set = cx.aabb(&format!("{wp}.box"), &w.box_, dim);
        let times = cx.non_negative(&format!("{wp}.from"), w.from)
            & cx.non_negative(&format!("{wp}.to"), w.to);
        if !(set.is_some() && times) {
            ok = false;
            continue;
        }
        if w.from > w.to {
            cx.fail(
                format!("{wp}.to"),
                format!(
                    "from {} is after to {} (an instant has from = to)",
                    w.from, w.to
                ),
            );
            ok = false;
        }
        if horizon.is_finite() && w.to > horizon {
            cx.fail(
                format!("{wp}.to"),
                format!("window ends at {} after the horizon {horizon}", w.to),
            );
            ok = false;
        } else if let Some(d) = deadline.filter(|d| d.is_finite() && w.to > *d) {
            cx.fail(
                format!("{wp}.to"),
                format!(
                    "window ends at {} after the deadline {d}: the target is the last task \
                     (reach-stay covers [deadline, horizon])",
                    w.to
                ),
            );
            ok = false;
        }
        if let Some((j, prev)) = last {
            if w.from < prev {
                cx.fail(
                    format!("{wp}.from"),
                    format!(
                        "windows must be ordered by time without overlap: windows[{k}] starts at {} \
                         before windows[{j}] ends at {prev}",
                        w.from
                    ),
                );
                ok = false;
            }
        }
        last = Some((k, w.to));
        out.push(TimedWindow {
            set: set.expect("checked"),
            from: w.from,
            to: w.to,
        });
    }
    ok.then_some(out)
}

fn validate_dynamics(cx: &mut Ctx, p: &str, d: &RawDynamics, dim: usize) -> Option<Dynamics> {
    let allowed: &[&str] = match d.model.as_str() {
        "single_integrator" => &["gain_min", "gain_max"],
        "omni" => &["heading_band"],
        "linear" => &["a", "b"],
        other => {
            cx.fail(
                format!("{p}.model"),
                format!("unknown model {other:?}: expected \"single_integrator\", \"omni\" or \"linear\""),
            );
            return None;
        }
    };
    let present = [
        ("gain_min", d.gain_min.is_some()),
        ("gain_max", d.gain_max.is_some()),
        ("heading_band", d.heading_band.is_some()),
        ("a", d.a.is_some()),
        ("b", d.b.is_some()),
    ];
    let mut ok = true;
    for (field, has) in present {
        if has && !allowed.contains(&field) {
            cx.fail(
                format!("{p}.{field}"),
                format!(
                    "field not allowed for model {:?} (its fields: model, {})",
                    d.model,
                    allowed.join(", ")
                ),
            );
            ok = false;
        }
    }
    let dynamics = match d.model.as_str() {
        "single_integrator" => {
            let gmin = d.gain_min.unwrap_or(1.0);
            let gmax = d.gain_max.unwrap_or(gmin.max(1.0));
            ok &= cx.positive(&format!("{p}.gain_min"), gmin);
            if cx.positive(&format!("{p}.gain_max"), gmax) && gmax < gmin {
                cx.fail(
                    format!("{p}.gain_max"),
                    format!("gain_max {gmax} is smaller than gain_min {gmin}"),
                );
                ok = false;
            }
            Dynamics::SingleIntegrator {
                gain_min: gmin,
                gain_max: gmax,
            }
        }
        "omni" => {
            if dim != 2 {
                cx.fail(
                    format!("{p}.model"),
                    format!("the omni robot is planar: needs dimension 2, found {dim}"),
                );
                ok = false;
            }
            let band = d.heading_band.clone().unwrap_or(vec![-0.5, 0.5]);
            let path = format!("{p}.heading_band");
            if band.len() != 2 {
                cx.fail(
                    &path,
                    format!("needs two entries [lo, hi], found {}", band.len()),
                );
                return None;
            }
            let fin = cx.finite(&format!("{path}[0]"), band[0])
                & cx.finite(&format!("{path}[1]"), band[1]);
            if fin && !(-FRAC_PI_2 < band[0] && band[0] < band[1] && band[1] < FRAC_PI_2) {
                cx.fail(&path, "must satisfy -pi/2 < lo < hi < pi/2 (keeps the rotation's symmetric part positive definite)");
                ok = false;
            }
            ok &= fin;
            Dynamics::Omni {
                heading_band: [band[0], band[1]],
            }
        }
        _ => {
            let mut mat = |name: &str, v: &Option<RawMatrix>| -> Option<Vec<Vec<f64>>> {
                let path = format!("{p}.{name}");
                let Some(m) = v else {
                    cx.fail(&path, format!("missing: the linear model needs `{name}`"));
                    return None;
                };
                if m.len != dim || m.rows.len() != dim {
                    cx.fail(
                        &path,
                        format!("wrong dimension: needs {dim} rows, found {}", m.len),
                    );
                    return None;
                }
                let mut good = true;
                for (r, row) in m.rows.iter().enumerate() {
                    good &= cx.vector(&format!("{path}[{r}]"), row, dim);
                }
                good.then(|| m.rows.clone())
            };
            let a = mat("a", &d.a);
            let b = mat("b", &d.b);
            let (a, b) = (a?, b?);
            // Scaled by the largest entry so that B + Bᵀ cannot overflow
            // (1e308 + 1e308 = inf would make the eigenvalues NaN); a NaN or
            // an eigen-solver that does not converge counts as "not positive
            // definite".
            let n = dim;
            let scale = b.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
            let sym: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..n).map(|j| b[i][j] / scale + b[j][i] / scale).collect())
                .collect();
            let positive_definite = scale > 0.0 && min_eigenvalue_sym(&sym) > 0.0;
            if !positive_definite {
                cx.fail(format!("{p}.b"), "B + Bᵀ must be positive definite (the controller needs a sign-definite input matrix)");
                ok = false;
            }
            Dynamics::Linear { a, b }
        }
    };
    ok.then_some(dynamics)
}

/// Smallest eigenvalue of a small symmetric matrix (untrusted, `f64`); NaN if
/// an entry is not finite or the iteration does not converge.
pub(crate) fn min_eigenvalue_sym(m: &[Vec<f64>]) -> f64 {
    let n = m.len();
    if m.iter().flatten().any(|x| !x.is_finite()) {
        return f64::NAN;
    }
    let mat = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i][j]);
    match nalgebra::SymmetricEigen::try_new(mat, f64::EPSILON, 10_000) {
        // `fold` with `f64::min` would skip a NaN eigenvalue.
        Some(eig) => eig.eigenvalues.iter().copied().fold(f64::INFINITY, |m, x| {
            if x.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.min(x)
            }
        }),
        None => f64::NAN,
    }
}
