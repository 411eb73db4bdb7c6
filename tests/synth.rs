//! Tube synthesis (issue 4): every shipped scenario plans, every tube passes
//! the single-agent obligations (checked here independently of the
//! synthesizer: a coefficient-hull argument plus a dense sampling check),
//! failures name the agent and the cause, and arenas with a planted free
//! channel always yield a tube.

use std::path::Path;

use proptest::prelude::*;
use tubecert::geometry::box_meets_shape;
use tubecert::plan::Plan;
use tubecert::scenario::{self, Aabb, Agent, Scenario, Shape, Syntax};
use tubecert::synth::{self, gen, Cause, Request, Settings, StartSpec, World};
use tubecert::tube::{Segment, Tube};
use tubecert::Interval;

/// The hull argument, written independently of `synth::verify`: on every
/// segment `R(t)` lies in `[min lower_j, max upper_j]`; grown by the radius
/// and clearance plus `margin` that box must be in the arena and clear of
/// every obstacle. Also exact joins, coefficient widths, start, reach-stay.
/// The box `[lo, hi]`.
fn aabb(lo: &[f64], hi: &[f64]) -> Aabb {
    Aabb {
        lo: lo.to_vec(),
        hi: hi.to_vec(),
    }
}

/// A shipped scenario, `scenarios/NAME`.
fn shipped(name: &str) -> Scenario {
    scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenarios")
            .join(name),
    )
    .unwrap()
}

/// A new piece for `agent` from exactly `b` at `t_start`, at rest there.
fn at_rest<'a>(agent: &'a Agent, t_start: f64, b: &Aabb) -> Request<'a> {
    Request {
        agent,
        t_start,
        start: StartSpec::Exactly(b.clone()),
        rest_at_start: true,
        timed: Vec::new(),
    }
}

/// The whole tube of `agent` from its start box at t = 0.
fn from_start(agent: &Agent) -> Request<'_> {
    Request::from_start(agent)
}

/// Asserts that `b` grown by `r` meets no obstacle of `s` (the message:
/// `what` meets NAME).
fn clear_of_obstacles(s: &Scenario, b: &Aabb, r: f64, what: &str) {
    for o in &s.obstacles {
        assert!(!box_meets_shape(b, r, &o.shape), "{what} meets {}", o.name);
    }
}

fn hull_check(s: &Scenario, a: &Agent, tube: &Tube, margin: f64) {
    let d = s.dimension;
    let segs = tube.segments();
    assert_eq!(tube.horizon(), s.horizon, "{}: horizon", a.name);
    for w in segs.windows(2) {
        for k in 0..d {
            assert_eq!(
                w[0].lower_coeffs(k).last().unwrap().to_bits(),
                w[1].lower_coeffs(k)[0].to_bits()
            );
            assert_eq!(
                w[0].upper_coeffs(k).last().unwrap().to_bits(),
                w[1].upper_coeffs(k)[0].to_bits()
            );
        }
    }
    let r = a.radius + s.clearance + margin;
    for (i, seg) in segs.iter().enumerate() {
        let lowest = |c: &[f64]| c.iter().copied().fold(f64::INFINITY, f64::min);
        let highest = |c: &[f64]| c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lo: Vec<f64> = (0..d).map(|k| lowest(seg.lower_coeffs(k))).collect();
        let hi: Vec<f64> = (0..d).map(|k| highest(seg.upper_coeffs(k))).collect();
        for k in 0..d {
            assert!(
                lo[k] - r > s.arena.lo[k] && hi[k] + r < s.arena.hi[k],
                "{} segment {i} leaves the arena",
                a.name
            );
            for (l, u) in seg.lower_coeffs(k).iter().zip(seg.upper_coeffs(k)) {
                assert!(u - l > a.min_width, "{} segment {i} too narrow", a.name);
            }
        }
        let hull = aabb(&lo, &hi);
        clear_of_obstacles(s, &hull, r, &format!("{} segment {i}", a.name));
        if seg.t0() >= a.deadline {
            assert!(
                a.target.contains_box(&hull),
                "{} segment {i} leaves the target after t_p",
                a.name
            );
        }
    }
    let (l0, u0) = tube.eval(0.0);
    let first = &segs[0];
    for k in 0..d {
        assert!(
            first.lower_coeffs(k)[0] >= a.start.lo[k] && first.upper_coeffs(k)[0] <= a.start.hi[k]
        );
        assert_eq!(l0[k], first.lower_coeffs(k)[0]);
        assert_eq!(u0[k], first.upper_coeffs(k)[0]);
    }
    let (lp, up) = tube.eval(a.deadline);
    let at_tp = Aabb { lo: lp, hi: up };
    assert!(
        a.target.contains_box(&at_tp),
        "{}: R(t_p) not in the target",
        a.name
    );
}

/// The hull argument in the trusted interval kernel (what the certifier does
/// at the least): coefficient ranges as intervals, inflated by the radius and
/// clearance with outward rounding, certainly inside the arena, certainly
/// apart from box and ball obstacles, coefficient widths certainly ≥ w_min,
/// and after the deadline certainly inside the target.
fn interval_check(s: &Scenario, a: &Agent, tube: &Tube) {
    let r = Interval::point(a.radius) + Interval::point(s.clearance);
    let d = s.dimension;
    for (i, seg) in tube.segments().iter().enumerate() {
        let mut lo_r = Vec::new();
        let mut hi_r = Vec::new();
        for k in 0..d {
            let (l, u) = (seg.lower(k), seg.upper(k));
            for c in u.sub(&l).coeffs() {
                assert!(c.lo() >= a.min_width, "{} segment {i}: width {c:?}", a.name);
            }
            if let (Some(ub), tubecert::scenario::Dynamics::SingleIntegrator { gain_min, .. }) =
                (a.input_bound, &a.dynamics)
            {
                // Wall speed: sup |dγ/dt| ≤ max_j |c'_j| / (t1 − t0) < g_min·ū − w̄.
                let v = Interval::point(*gain_min) * Interval::point(ub)
                    - Interval::point(a.disturbance);
                for poly in [&l, &u] {
                    for c in poly.derivative().coeffs() {
                        let speed = c
                            .abs()
                            .checked_div(seg.length())
                            .expect("segment length > 0");
                        assert!(
                            speed.certainly_lt(v),
                            "{} segment {i}: wall speed {speed:?}",
                            a.name
                        );
                    }
                }
            }
            let (lr, ur) = (l.range(), u.range());
            lo_r.push(lr - r);
            hi_r.push(ur + r);
            assert!(
                lo_r[k].lo() >= s.arena.lo[k] && hi_r[k].hi() <= s.arena.hi[k],
                "{} segment {i}: arena",
                a.name
            );
            if seg.t0() >= a.deadline {
                assert!(
                    lr.lo() >= a.target.lo[k] && ur.hi() <= a.target.hi[k],
                    "{} segment {i}: target",
                    a.name
                );
            }
        }
        for o in &s.obstacles {
            let apart = match &o.shape {
                Shape::Box(b) => (0..d).any(|k| {
                    hi_r[k].certainly_lt(Interval::point(b.lo[k]))
                        || Interval::point(b.hi[k]).certainly_lt(lo_r[k])
                }),
                Shape::Ball { center, radius } => {
                    // A lower bound of the squared distance from the centre
                    // to the inflated hull, against an upper bound of R².
                    let mut dist2 = Interval::ZERO;
                    for k in 0..d {
                        let c = Interval::point(center[k]);
                        let g = (c - hi_r[k]).lo().max((lo_r[k] - c).lo()).max(0.0);
                        dist2 += Interval::point(g).sqr();
                    }
                    Interval::point(*radius).sqr().certainly_lt(dist2)
                }
                Shape::Convex { .. } => true, // left to the f64 hull check and the certifier
            };
            assert!(
                apart,
                "{} segment {i}: not certainly apart from {}",
                a.name, o.name
            );
        }
    }
}

/// Dense sampling: R(t) grown by the radius inside the arena and clear of
/// the obstacles, width ≥ w_min, inside the target after t_p.
fn dense_check(s: &Scenario, a: &Agent, tube: &Tube) {
    let r = a.radius + s.clearance;
    let n = 4000;
    for i in 0..=n {
        let t = s.horizon * i as f64 / n as f64;
        let (lo, hi) = tube.eval(t);
        let b = aabb(&lo, &hi);
        for k in 0..s.dimension {
            assert!(hi[k] - lo[k] >= a.min_width, "{} t={t}: width", a.name);
            assert!(
                lo[k] - r >= s.arena.lo[k] && hi[k] + r <= s.arena.hi[k],
                "{} t={t}: arena",
                a.name
            );
        }
        clear_of_obstacles(s, &b, r, &format!("{} t={t}:", a.name));
        if t >= a.deadline {
            assert!(a.target.contains_box(&b), "{} t={t}: not in target", a.name);
        }
    }
}

fn check_all(s: &Scenario) -> Vec<Tube> {
    let results = synth::plan_independently(s, &Settings::default());
    let mut tubes = Vec::new();
    for (a, r) in s.agents.iter().zip(results) {
        let syn = r.unwrap_or_else(|e| panic!("{}: {e}", s.name));
        hull_check(s, a, &syn.tube, 0.0);
        interval_check(s, a, &syn.tube);
        dense_check(s, a, &syn.tube);
        assert!(syn.report.min_width >= a.min_width);
        assert!(
            syn.report.c1_gap < 1e-5,
            "{}: C1 gap {}",
            a.name,
            syn.report.c1_gap
        );
        if let Some(v) = synth::verify::speed_limit(s, a) {
            assert!(syn.report.wall_speed <= v);
        }
        tubes.push(syn.tube);
    }
    tubes
}

#[test]
fn every_shipped_scenario_plans_and_passes_the_single_agent_obligations() {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")).unwrap()
    {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml" || e == "json") {
            let s = scenario::load(&path).unwrap();
            let tubes = check_all(&s);
            // The plan is well formed and belongs to its scenario.
            let plan = Plan::new(s.name.clone(), Some(s.canonical_sha256()), tubes, None).unwrap();
            let back = Plan::from_json_str(&plan.to_json_string()).unwrap();
            back.validate_against(&s).unwrap();
            assert_eq!(back, plan);
            // The trusted certifier certifies every single-agent obligation
            // (pairs are negotiation's business: tests/negotiation.rs).
            let report =
                tubecert::check::check(&s, &plan, &tubecert::check::Settings::default()).unwrap();
            for r in report
                .results
                .iter()
                .filter(|r| !r.obligation.id.starts_with("pair/"))
            {
                assert!(
                    r.verdict.is_certified(),
                    "{}: {}: {:?}",
                    s.name,
                    r.obligation.id,
                    r.verdict
                );
            }
            names.push(s.name);
        }
    }
    names.sort();
    assert_eq!(
        names,
        [
            "example1-four-agents",
            "head-on-swap",
            "paper-drones-3d",
            "paper-robots-2d",
            "stalemate-corridor"
        ]
    );
}

/// Slope of a bound at the end (`at_end`) or start of a segment, from its
/// coefficients.
fn slope(c: &[f64], len: f64, at_end: bool) -> f64 {
    let n = c.len() - 1;
    if n == 0 {
        return 0.0;
    }
    let d = if at_end { c[n] - c[n - 1] } else { c[1] - c[0] };
    n as f64 * d / len
}

#[test]
fn joins_are_c1_and_the_tube_arrives_at_rest() {
    for name in [
        "paper-robots-2d.toml",
        "head-on-swap.toml",
        "paper-drones-3d.toml",
    ] {
        let s = shipped(name);
        for r in synth::plan_independently(&s, &Settings::default()) {
            let tube = r.unwrap().tube;
            for w in tube.segments().windows(2) {
                let (a, b) = (&w[0], &w[1]);
                for k in 0..s.dimension {
                    for (ca, cb) in [
                        (a.lower_coeffs(k), b.lower_coeffs(k)),
                        (a.upper_coeffs(k), b.upper_coeffs(k)),
                    ] {
                        let (ea, sb) = (
                            slope(ca, a.t1() - a.t0(), true),
                            slope(cb, b.t1() - b.t0(), false),
                        );
                        assert!(
                            (ea - sb).abs() <= 1e-6 * (1.0 + ea.abs()),
                            "{}: slope {ea} vs {sb} at t = {}",
                            tube.agent(),
                            a.t1()
                        );
                    }
                }
            }
            let last_moving = tube
                .segments()
                .iter()
                .rev()
                .find(|seg| seg.max_degree() > 0)
                .unwrap();
            for k in 0..s.dimension {
                let c = last_moving.lower_coeffs(k);
                assert!(slope(c, last_moving.t1() - last_moving.t0(), true).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn planning_is_deterministic() {
    let s = shipped("paper-robots-2d.toml");
    let a: Vec<Tube> = synth::plan_independently(&s, &Settings::default())
        .into_iter()
        .map(|r| r.unwrap().tube)
        .collect();
    let b: Vec<Tube> = synth::plan_independently(&s, &Settings::default())
        .into_iter()
        .map(|r| r.unwrap().tube)
        .collect();
    assert_eq!(a, b);
}

fn scenario_text(
    arena_hi: &str,
    obstacles: &str,
    defaults: &str,
    start: &str,
    target: &str,
) -> Scenario {
    let mut defaults = defaults.to_string();
    for (key, value) in [
        ("deadline", "50.0"),
        ("min_width", "0.1"),
        ("max_width", "0.4"),
    ] {
        if !defaults.contains(key) {
            defaults = format!("{key} = {value}\n{defaults}");
        }
    }
    let text = format!(
        r#"
format = "tubecert-scenario/v1"
name = "t"
dimension = 2
[arena]
lo = [0.0, 0.0]
hi = {arena_hi}
{obstacles}
[defaults]
disturbance = 0.02
dynamics = {{ model = "single_integrator", gain_min = 0.8, gain_max = 1.2 }}
{defaults}
[[agents]]
name = "solo"
start = {start}
target = {target}
"#
    );
    scenario::from_str(&text, Syntax::Toml).unwrap()
}

fn only_failure(s: &Scenario) -> Cause {
    let r = synth::plan_independently(s, &Settings::default())
        .pop()
        .unwrap();
    let f = r.expect_err("must fail");
    assert_eq!(f.agent, "solo");
    assert!(f.to_string().starts_with("agent solo: "));
    f.cause
}

const START: &str = "{ lo = [0.5, 0.5], hi = [1.0, 1.0] }";
const TARGET: &str = "{ lo = [8.5, 0.5], hi = [9.0, 1.0] }";

#[test]
fn a_wall_without_a_gap_is_no_path() {
    let wall = "[[obstacles]]\nname = \"wall\"\nbox = { lo = [4.0, 0.0], hi = [5.0, 10.0] }";
    let s = scenario_text("[10.0, 10.0]", wall, "", START, TARGET);
    assert!(matches!(only_failure(&s), Cause::NoPath { .. }));
}

#[test]
fn a_gap_narrower_than_the_body_is_no_path_and_a_wider_one_plans() {
    // Gap of 0.25 at y ∈ [5, 5.25]: a w_min = 0.1 tube needs 0.1 + 2·0.1.
    let wall = |top: f64| {
        format!(
            "[[obstacles]]\nname = \"low\"\nbox = {{ lo = [4.0, 0.0], hi = [5.0, 5.0] }}\n[[obstacles]]\nname = \"high\"\nbox = {{ lo = [4.0, {top}], hi = [5.0, 10.0] }}"
        )
    };
    let s = scenario_text("[10.0, 10.0]", &wall(5.25), "radius = 0.1", START, TARGET);
    assert!(matches!(only_failure(&s), Cause::NoPath { .. }));
    let s = scenario_text("[10.0, 10.0]", &wall(5.6), "radius = 0.1", START, TARGET);
    let tubes = check_all(&s);
    // Through the gap the tube is narrower than max_width.
    let (lo, hi) = tubes[0].eval(25.0);
    assert!(hi[1] - lo[1] < 0.4 + 1e-9);
}

#[test]
fn equal_minimum_and_maximum_width_plans() {
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "min_width = 0.2\nmax_width = 0.2",
        START,
        TARGET,
    );
    let tubes = check_all(&s);
    let (lo, hi) = tubes[0].eval(25.0);
    assert!((hi[0] - lo[0] - 0.2).abs() < 1e-3);
}

#[test]
fn a_start_inside_a_narrow_slot_plans_out_along_the_slot() {
    // The slot y ∈ (4.79, 5.21) for x ∈ [0, 2] is 0.42 high; with radius
    // 0.05 a tube at most 0.32 wide fits, narrower than max_width.
    let slot = "[[obstacles]]\nname = \"floor\"\nbox = { lo = [0.0, 4.5], hi = [2.0, 4.79] }\n[[obstacles]]\nname = \"roof\"\nbox = { lo = [0.0, 5.21], hi = [2.0, 5.5] }";
    let start = "{ lo = [0.2, 4.8], hi = [0.7, 5.2] }";
    let s = scenario_text("[10.0, 10.0]", slot, "radius = 0.05", start, TARGET);
    let tubes = check_all(&s);
    let (lo, hi) = tubes[0].eval(0.0);
    assert!(hi[1] - lo[1] <= 0.32 + 1e-9 && hi[1] - lo[1] >= 0.1);
}

#[test]
fn a_start_smaller_than_the_minimum_width_is_reported() {
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "",
        "{ lo = [0.5, 0.5], hi = [0.55, 1.0] }",
        TARGET,
    );
    assert!(matches!(only_failure(&s), Cause::StartTooSmall { .. }));
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "",
        START,
        "{ lo = [8.5, 0.5], hi = [9.0, 0.58] }",
    );
    assert!(matches!(only_failure(&s), Cause::TargetTooSmall { .. }));
}

#[test]
fn a_start_at_the_wall_with_a_body_radius_too_large_is_reported() {
    // The start touches x = 0 and is 0.2 wide: radius 0.08 leaves 0.12 for
    // the tube (≥ w_min = 0.1, it plans); radius 0.12 leaves 0.08 (it fails).
    let start = "{ lo = [0.0, 0.5], hi = [0.2, 1.0] }";
    let s = scenario_text("[10.0, 10.0]", "", "radius = 0.08", start, TARGET);
    check_all(&s);
    let s = scenario_text("[10.0, 10.0]", "", "radius = 0.12", start, TARGET);
    assert!(matches!(only_failure(&s), Cause::StartTooSmall { .. }));
}

#[test]
fn deadline_too_short_for_the_input_bound_is_reported() {
    // 8 m in 5 s needs 1.6 m/s; g_min·ū − w̄ = 0.8 − 0.02 = 0.78.
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "input_bound = 1.0\ndeadline = 5.0",
        START,
        TARGET,
    );
    match only_failure(&s) {
        Cause::DeadlineTooShort { available, .. } => assert!((available - 0.78).abs() < 1e-12),
        c => panic!("{c:?}"),
    }
    // 8 m in 20 s is 0.4 m/s on average; a smooth profile needs more at its
    // peak but stays below 0.78 — it plans and respects the limit.
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "input_bound = 1.0\ndeadline = 20.0",
        START,
        TARGET,
    );
    check_all(&s);
    // 8 m in 11.5 s is 0.70 m/s on average, 90% of the limit: it takes the
    // retries (split segments, moving start) but still plans within it.
    let s = scenario_text(
        "[10.0, 10.0]",
        "",
        "input_bound = 1.0\ndeadline = 11.5",
        START,
        TARGET,
    );
    check_all(&s);
    // An input that cannot beat the disturbance.
    let s = scenario_text("[10.0, 10.0]", "", "input_bound = 0.02", START, TARGET);
    assert!(matches!(only_failure(&s), Cause::InputTooWeak { .. }));
}

#[test]
fn convex_and_ball_obstacles_are_avoided_in_three_dimensions() {
    let text = include_str!("fixtures/synth-3d.toml");
    let s = scenario::from_str(text, Syntax::Toml).unwrap();
    let tubes = check_all(&s);
    // A stay segment holds each tube from its deadline to the horizon.
    for t in &tubes {
        let last = t.segments().last().unwrap();
        assert_eq!((last.t0(), last.t1(), last.max_degree()), (60.0, 80.0, 0));
    }
}

#[test]
fn replanning_from_a_frozen_box_starts_exactly_there() {
    let s = shipped("head-on-swap.toml");
    let world = World::new(&s);
    let first = synth::synthesize(&world, &s, 0, &Settings::default()).unwrap();
    let t_f = 20.0;
    let (lo, hi) = first.tube.eval(t_f);
    let frozen = Aabb { lo, hi };
    let req = at_rest(&s.agents[0], 30.0, &frozen);
    let (segs, _) = synth::synthesize_from(&world, &s, &req, &Settings::default()).unwrap();
    assert_eq!(segs[0].t0(), 30.0);
    assert_eq!(segs.last().unwrap().t1(), s.horizon);
    for k in 0..2 {
        assert_eq!(segs[0].lower_coeffs(k)[0], frozen.lo[k]);
        assert_eq!(segs[0].upper_coeffs(k)[0], frozen.hi[k]);
        // At rest: the first control points coincide (zero slope).
        let c = segs[0].lower_coeffs(k);
        assert!((c[1] - c[0]).abs() < 1e-6);
    }
    synth::verify::segments(&s, &s.agents[0], &segs, 0.0).unwrap();
    // The whole negotiation splice: head up to t_f, frozen B on [t_f, 30],
    // the new piece from 30: one tube with exact joins that passes.
    let (mut head, b) = synth::freeze(&first.tube, t_f).unwrap();
    assert_eq!(head.last().unwrap().t1(), t_f);
    for k in 0..2 {
        assert!((b.lo[k] - frozen.lo[k]).abs() < 1e-12 && (b.hi[k] - frozen.hi[k]).abs() < 1e-12);
    }
    let d = s.dimension;
    let constant = |v: &[f64]| v.iter().map(|x| vec![*x]).collect::<Vec<_>>();
    head.push(Segment::new(t_f, 30.0, constant(&b.lo), constant(&b.hi)).unwrap());
    let req_b = Request {
        start: StartSpec::Exactly(b.clone()),
        ..req.clone()
    };
    let (tail, _) = synth::synthesize_from(&world, &s, &req_b, &Settings::default()).unwrap();
    head.extend(tail);
    let spliced = Tube::new("west", head).unwrap();
    synth::verify::single_agent(&s, &s.agents[0], &spliced, 0.0).unwrap();
    hull_check(&s, &s.agents[0], &spliced, 0.0);
    interval_check(&s, &s.agents[0], &spliced);
    dense_check(&s, &s.agents[0], &spliced);
    assert_eq!(d, 2);
    let later = Request {
        t_start: 61.0,
        ..req
    };
    assert!(matches!(
        synth::synthesize_from(&world, &s, &later, &Settings::default()),
        Err(Cause::NoTime { .. })
    ));
}

#[test]
fn replanning_from_a_narrow_frozen_box_next_to_an_obstacle() {
    // B is barely wider than w_min = 0.1 and next to the pillar once grown by
    // the radius 0.1: not even the narrowest search cube fits around its
    // centre, so the corridor starts with B itself as a box.
    let s = shipped("head-on-swap.toml");
    let world = World::new(&s);
    // x: width 0.10002 (w_min + 2δ, δ = 1e-5 of the 10 m arena), right side
    // 1.5δ from the pillar once grown by the radius.
    let b = aabb(&[4.299965, 2.0], &[4.399985, 2.15]);
    let req = at_rest(&s.agents[0], 10.0, &b);
    let (segs, _) = synth::synthesize_from(&world, &s, &req, &Settings::default()).unwrap();
    for k in 0..2 {
        assert_eq!(&segs[0].lower_coeffs(k)[..3], &[b.lo[k]; 3]);
        assert_eq!(&segs[0].upper_coeffs(k)[..3], &[b.hi[k]; 3]);
    }
    synth::verify::segments(&s, &s.agents[0], &segs, 0.0).unwrap();
    let mut all = vec![Segment::new(
        0.0,
        10.0,
        vec![vec![b.lo[0]], vec![b.lo[1]]],
        vec![vec![b.hi[0]], vec![b.hi[1]]],
    )
    .unwrap()];
    all.extend(segs);
    let tube = Tube::new("west", all).unwrap();
    // Not a full plan (R(0) = B is not in the start set): check the rest.
    dense_check(&s, &s.agents[0], &tube);
    interval_check(&s, &s.agents[0], &tube);
}

#[test]
fn generated_scenarios_plan_and_their_tubes_pass() {
    for dim in [2, 3] {
        for seed in 0..3 {
            let (_, s) = gen::generate(&gen::GenParams::new(4, dim, 10, seed)).unwrap();
            let results = synth::plan_independently(&s, &Settings::default());
            let mut ok = 0;
            for (a, r) in s.agents.iter().zip(results) {
                match r {
                    Ok(syn) => {
                        hull_check(&s, a, &syn.tube, 0.0);
                        interval_check(&s, a, &syn.tube);
                        dense_check(&s, a, &syn.tube);
                        ok += 1;
                    }
                    Err(e) => eprintln!("{}: {e}", s.name),
                }
            }
            assert!(ok >= 3, "{}: only {ok} of 4 agents planned", s.name);
        }
    }
}

/// A wall across the arena (x ∈ [wx, wx + thick]) with a planted gap, start
/// on the left, target on the right, and extra obstacles kept away from the
/// channel start → gap → target.
fn planted(
    dim: usize,
    wx: f64,
    thick: f64,
    gap_lo: f64,
    gap: f64,
    extras: &[(f64, f64, f64)],
    radius: f64,
) -> Scenario {
    let side = 10.0;
    // `[x, y]`: a slice's `Debug` form is a TOML array of exact floats.
    let v = |x: &[f64]| format!("{x:?}");
    let mut obs = String::new();
    let mut push = |name: &str, lo: Vec<f64>, hi: Vec<f64>| {
        obs += &format!(
            "[[obstacles]]\nname = \"{name}\"\nbox = {{ lo = {}, hi = {} }}\n",
            v(&lo),
            v(&hi)
        );
    };
    let ext = |xy: [f64; 2], z: f64| {
        let mut p = xy.to_vec();
        if dim == 3 {
            p.push(z);
        }
        p
    };
    // Below and above the gap in y (full depth in z); in 3-D also below and
    // above it in z, leaving a square hole.
    push(
        "below",
        ext([wx, 0.0], 0.0),
        ext([wx + thick, gap_lo], side),
    );
    push(
        "above",
        ext([wx, gap_lo + gap], 0.0),
        ext([wx + thick, side], side),
    );
    if dim == 3 {
        push(
            "floor",
            vec![wx, gap_lo, 0.0],
            vec![wx + thick, gap_lo + gap, gap_lo],
        );
        push(
            "ceiling",
            vec![wx, gap_lo, gap_lo + gap],
            vec![wx + thick, gap_lo + gap, side],
        );
    }
    let mid = gap_lo + 0.5 * gap;
    let start_c = vec![1.0; dim];
    let target_c = vec![9.0; dim];
    let hole: Vec<f64> = (0..dim)
        .map(|k| if k == 0 { wx + 0.5 * thick } else { mid })
        .collect();
    // Channel legs: start → hole and hole → target, as boxes grown by 0.8.
    let legs = [
        (start_c.clone(), hole.clone()),
        (hole.clone(), target_c.clone()),
    ];
    for (i, &(x, y, r)) in extras.iter().enumerate() {
        let mut c = vec![x, y];
        if dim == 3 {
            c.push(0.5 * (x + y));
        }
        let clear = legs.iter().all(|(a, b)| {
            (0..dim).any(|k| c[k] + r < a[k].min(b[k]) - 0.8 || c[k] - r > a[k].max(b[k]) + 0.8)
        }) && (c[0] + r < wx - 0.3 || c[0] - r > wx + thick + 0.3);
        if clear {
            obs += &format!(
                "[[obstacles]]\nname = \"x{i}\"\nball = {{ center = {}, radius = {r:?} }}\n",
                v(&c)
            );
        }
    }
    let set = |c: &[f64]| {
        let lo: Vec<f64> = c.iter().map(|x| x - 0.25).collect();
        let hi: Vec<f64> = c.iter().map(|x| x + 0.25).collect();
        format!("{{ lo = {}, hi = {} }}", v(&lo), v(&hi))
    };
    let text = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"planted\"\ndimension = {dim}\n[arena]\nlo = {}\nhi = {}\n{obs}\n[defaults]\ndeadline = 200.0\nradius = {radius:?}\nmin_width = 0.1\nmax_width = 0.4\ndisturbance = 0.02\ninput_bound = 1.0\ndynamics = {{ model = \"single_integrator\", gain_min = 0.8, gain_max = 1.2 }}\n[[agents]]\nname = \"a\"\nstart = {}\ntarget = {}\n",
        v(&vec![0.0; dim]),
        v(&vec![side; dim]),
        set(&start_c),
        set(&target_c)
    );
    scenario::from_str(&text, Syntax::Toml).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    #[test]
    fn a_planted_channel_always_yields_a_safe_tube(
        dim in 2usize..=3,
        wx in 3.0f64..6.0,
        thick in 0.05f64..1.5,
        gap_lo in 1.5f64..7.5,
        gap in 0.5f64..1.5,
        radius in 0.0f64..0.08,
        extras in proptest::collection::vec((0.5f64..9.5, 0.5f64..9.5, 0.1f64..0.8), 0..8),
    ) {
        let s = planted(dim, wx, thick, gap_lo, gap, &extras, radius);
        let tubes = check_all(&s);
        prop_assert_eq!(tubes.len(), 1);
        // The trusted certifier agrees: every single-agent obligation
        // (wellformed, start, reach-stay, arena, each obstacle) is certified.
        let plan = tubecert::Plan::new(s.name.clone(), Some(s.canonical_sha256()), tubes.clone(), None).unwrap();
        let report = tubecert::check::check(&s, &plan, &tubecert::check::Settings::default()).unwrap();
        for r in &report.results {
            prop_assert!(r.verdict.is_certified(), "{}: {:?}", r.obligation.id, r.verdict);
        }
        // The tube crosses the wall, and where it does it is inside the gap.
        let mut crossed = false;
        for i in 0..=2000 {
            let (lo, hi) = tubes[0].eval(200.0 * i as f64 / 2000.0);
            if hi[0] > wx && lo[0] < wx + thick {
                crossed = true;
                for k in 1..dim {
                    prop_assert!(lo[k] - radius > gap_lo && hi[k] + radius < gap_lo + gap);
                }
            }
        }
        prop_assert!(crossed);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, .. ProptestConfig::default() })]

    /// Random generated scenarios: every tube synthesized passes the checks;
    /// the only acceptable failure is a genuine lack of a path.
    #[test]
    fn generated_scenarios_give_safe_tubes_or_no_path(
        seed in any::<u64>(),
        dim in 2usize..=3,
        obstacles in 0usize..25,
        radius in 0.0f64..0.1,
        bounded in any::<bool>(),
    ) {
        let params = gen::GenParams {
            radius,
            input_bound: bounded.then_some(1.0),
            ..gen::GenParams::new(4, dim, obstacles, seed)
        };
        let (_, s) = gen::generate(&params).unwrap();
        for (a, r) in s.agents.iter().zip(synth::plan_independently(&s, &Settings::default())) {
            match r {
                Ok(syn) => {
                    hull_check(&s, a, &syn.tube, 0.0);
                    interval_check(&s, a, &syn.tube);
                    dense_check(&s, a, &syn.tube);
                }
                Err(e) => prop_assert!(matches!(e.cause, Cause::NoPath { .. }), "{}: {e}", s.name),
            }
        }
    }
}

/// Two agents on crossing straight lines in an open 10 m arena (a: west to
/// east at y = 5, b: south to north at x = 5), both with deadline 60 s.
fn crossing_pair() -> Scenario {
    let text = include_str!("fixtures/synth-cross.toml");
    scenario::from_str(text, Syntax::Toml).unwrap()
}

#[test]
fn time_indexed_constraints_hold_the_tube_in_their_boxes_over_their_windows() {
    let s = crossing_pair();
    let world = World::new(&s);
    let w1 = aabb(&[2.0, 4.6], &[3.0, 5.4]);
    let w2 = aabb(&[7.0, 4.6], &[8.0, 5.4]);
    let req = Request {
        timed: vec![(w1.clone(), [10.0, 20.0]), (w2.clone(), [40.0, 40.0])],
        ..from_start(&s.agents[0])
    };
    let (segs, _) = synth::synthesize_from(&world, &s, &req, &Settings::default()).unwrap();
    assert!(segs.iter().any(|x| x.t0() == 10.0) && segs.iter().any(|x| x.t0() == 20.0));
    assert!(segs.iter().any(|x| x.t0() == 40.0));
    synth::timed::verify(&segs, &req.timed).unwrap();
    let tube = Tube::new("a", segs).unwrap();
    synth::verify::single_agent(&s, &s.agents[0], &tube, 0.0).unwrap();
    // Independently, by evaluation: inside W1 all over [10, 20], inside W2 at 40.
    let inside = |b: &Aabb, t: f64| {
        let (lo, hi) = tube.eval(t);
        (0..2).all(|k| lo[k] >= b.lo[k] && hi[k] <= b.hi[k])
    };
    for i in 0..=200 {
        let t = 10.0 + 10.0 * i as f64 / 200.0;
        assert!(inside(&w1, t), "R({t}) leaves W1");
    }
    assert!(inside(&w2, 40.0));
    // Without the constraints the tube is elsewhere at 40 s (the constraint
    // did something).
    let plain = Request {
        timed: Vec::new(),
        ..req.clone()
    };
    let (free, _) = synth::synthesize_from(&world, &s, &plain, &Settings::default()).unwrap();
    let free = Tube::new("a", free).unwrap();
    let (lo, hi) = free.eval(40.0);
    assert!(!(0..2).all(|k| lo[k] >= w2.lo[k] && hi[k] <= w2.hi[k]));
}

#[test]
fn the_space_time_move_waits_for_or_passes_another_agent_and_the_certifier_agrees() {
    let s = crossing_pair();
    let world = World::new(&s);
    let a = synth::synthesize(&world, &s, 0, &Settings::default())
        .unwrap()
        .tube;
    let b = synth::synthesize(&world, &s, 1, &Settings::default())
        .unwrap()
        .tube;
    // The independent tubes meet at the crossing.
    let with_b = |x: &Tube| {
        let settings = tubecert::check::Settings::default();
        tubecert::check::pair_conflicts(x, 0.05, &b, 0.05, 0.0, &settings).unwrap()
    };
    let before = with_b(&a);
    assert!(!before.is_disjoint());
    let moving = synth::moving::Moving::new(2, &[(&b, 0.05)], 0.2);
    let req = from_start(&s.agents[0]);
    let (segs, _) =
        synth::spacetime::synthesize_spacetime(&world, &s, &req, &moving, &Settings::default())
            .unwrap();
    let a2 = Tube::new("a", segs).unwrap();
    synth::verify::single_agent(&s, &s.agents[0], &a2, 0.0).unwrap();
    let after = with_b(&a2);
    assert!(after.is_disjoint(), "{:?}", after.conflicts);
}

#[test]
fn the_space_time_search_fails_when_the_target_is_held_by_another() {
    // b parks on a's target from t = 0: no safe interval at the target lasts
    // to the horizon, so there is no space-time route (an answer, not a hang).
    let s = crossing_pair();
    let world = World::new(&s);
    let held = aabb(&[8.5, 4.5], &[9.5, 5.5]);
    let moving = synth::moving::Moving::with_boxes(2, &[], 0.2, &[(held, [0.0, 60.0])]);
    let req = from_start(&s.agents[0]);
    assert!(synth::spacetime::synthesize_spacetime(
        &world,
        &s,
        &req,
        &moving,
        &Settings::default()
    )
    .is_err());
}
