//! Generators that plant the answer (docs/design.md §10): plans safe by construction
//! are never refuted (and, with gaps ≥ 1e-9, certified); plans with a planted
//! overlap are never certified (and are refuted at a time inside the overlap).
//!
//! The planted shape: agent a1's lower bound in dimension 1 is the parabola
//! `1 + g + a (t − t*)²` on a segment, agent a0's upper bound is 1; the pair
//! is disjoint iff `g > 0`. The parabola's coefficients dip below its minimum,
//! so no single slab decides it: bisection must zoom in on `t*`. Breakpoints
//! of both tubes are random, so `t*` is nowhere special.

mod common;

use common::*;
use proptest::prelude::*;
use tubecert::check::{self, Settings, Verdict};

struct Planted {
    scenario: tubecert::Scenario,
    plan: tubecert::Plan,
    gap: f64,
    tstar: f64,
    curvature: f64,
}

/// `dim`-dimensional pair over [0, h]; a1's parabola lives on segment
/// [t0, t1] ∋ t*, a0 has its own breakpoints `cuts`.
#[allow(clippy::too_many_arguments)] // a test builder: every parameter is a planted quantity
fn planted(
    dim: usize,
    h: f64,
    t0: f64,
    t1: f64,
    tstar: f64,
    curvature: f64,
    gap: f64,
    cuts: &[f64],
) -> Planted {
    let s = scenario(2, dim, h, 0.0, 0.0, "");
    let p = parabola(t0, t1, 1.0 + gap, curvature, tstar);
    let lo_other = |c: Vec<f64>| {
        let mut v = vec![vec![0.0]; dim];
        v[1] = c;
        v
    };
    let hi_other = |c: Vec<f64>| {
        let mut v = vec![vec![1.0]; dim];
        v[1] = c;
        v
    };
    let b = tube(
        "a1",
        vec![
            seg(0.0, t0, lo_other(vec![p[0]]), hi_other(vec![p[0] + 1.0])),
            seg(
                t0,
                t1,
                lo_other(p.clone()),
                hi_other(vec![p[0] + 1.0, p[1] + 1.0, p[2] + 1.0]),
            ),
            seg(t1, h, lo_other(vec![p[2]]), hi_other(vec![p[2] + 1.0])),
        ],
    );
    let mut bps: Vec<f64> = cuts.iter().copied().filter(|&c| c > 0.0 && c < h).collect();
    bps.sort_by(f64::total_cmp);
    bps.dedup();
    let mut edges = vec![0.0];
    edges.extend(bps);
    edges.push(h);
    let segs = edges
        .windows(2)
        .map(|w| still(w[0], w[1], &vec![0.0; dim], &vec![1.0; dim]))
        .collect();
    let a = tube("a0", segs);
    Planted {
        plan: plan(&s, vec![a, b]),
        scenario: s,
        gap,
        tstar,
        curvature,
    }
}

fn case() -> impl Strategy<Value = (usize, f64, f64, f64, f64, f64, Vec<f64>)> {
    (
        2usize..=3,
        prop_oneof![Just(200.0), Just(100.0), 10.0..300.0f64],
        0.05..0.95f64,
        0.01..10.0f64,
        0.001..1.0f64,
        0.01..1.0f64,
        prop::collection::vec(0.0..1.0f64, 0..6),
    )
        .prop_map(|(dim, h, pos, len, curv, frac, cuts)| {
            let tstar = pos * h;
            let len = len.min(0.9 * tstar).min(0.9 * (h - tstar));
            let t0 = tstar - frac * len;
            let t1 = t0 + len;
            (
                dim,
                h,
                t0,
                t1,
                tstar,
                curv,
                cuts.iter().map(|c| c * h).collect(),
            )
        })
}

fn pair(p: &Planted) -> Verdict {
    verdict(&p.scenario, &p.plan, "pair/a0/a1")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn safe_by_construction_is_never_refuted(
        (dim, h, t0, t1, tstar, curv, cuts) in case(),
        gexp in -9.0..-1.0f64,
    ) {
        let gap = 10f64.powf(gexp);
        let p = planted(dim, h, t0, t1, tstar, curv, gap, &cuts);
        let v = pair(&p);
        prop_assert!(!matches!(v, Verdict::Refuted(_)), "safe plan refuted: {v:?}");
        prop_assert!(v.is_certified(), "gap {} at t* = {}, curvature {}: {v:?}", p.gap, p.tstar, p.curvature);
    }

    #[test]
    fn planted_overlap_is_never_certified(
        (dim, h, t0, t1, tstar, curv, cuts) in case(),
        dexp in -7.0..-1.0f64,
    ) {
        let depth = 10f64.powf(dexp);
        let p = planted(dim, h, t0, t1, tstar, curv, -depth, &cuts);
        let v = pair(&p);
        prop_assert!(!v.is_certified(), "planted overlap certified");
        // overlap where a (clamp(t, t0, t1) − t*)² < depth (constant outside the segment)
        let half = (depth / p.curvature).sqrt();
        let ol = if tstar - t0 < half { 0.0 } else { tstar - half };
        let or = if t1 - tstar < half { h } else { tstar + half };
        let inside = |t: f64| t >= ol - 1e-9 * h && t <= or + 1e-9 * h;
        match v {
            Verdict::Refuted(ce) => prop_assert!(inside(ce.time), "refuted at {} outside [{ol}, {or}]", ce.time),
            other => prop_assert!(false, "expected refuted, got {other:?}"),
        }
        // the pairwise query's windows contain the overlap and its collisions are real
        let r = check::pair_conflicts(p.plan.tube("a0").unwrap(), 0.0, p.plan.tube("a1").unwrap(), 0.0, 0.0, &Settings::default()).unwrap();
        let [lo, hi] = r.window().expect("conflict");
        prop_assert!(lo <= ol + 1e-9 * h && hi >= or - 1e-9 * h, "window [{lo}, {hi}] vs overlap [{ol}, {or}]");
        prop_assert!(r.collisions.iter().all(|c| inside(c.time)));
    }
}

#[test]
fn exact_touching_is_never_certified() {
    // gap 0: a1's parabola touches a0's upper bound at exactly one instant
    for &(tstar, curv) in &[(50.0, 1.0), (123.456, 0.01), (7.0, 10.0)] {
        let p = planted(
            2,
            200.0,
            tstar - 1.0,
            tstar + 2.0,
            tstar,
            curv,
            0.0,
            &[33.0, 100.0],
        );
        let v = pair(&p);
        assert!(!v.is_certified(), "touching certified at {tstar}");
    }
}

#[test]
fn many_agents_in_separate_lanes_are_certified() {
    // 12 agents, each in its own y-lane of height 1 with gaps of 1e-9 .. 1e-1,
    // wiggling arbitrarily in x: safe by construction
    let n = 12;
    let s = scenario(n, 2, 100.0, 0.0, 0.0, "");
    let mut y = 0.0;
    let mut tubes = Vec::new();
    for i in 0..n {
        let gap = 10f64.powi(-(1 + (i as i32 % 9)));
        let xs = [0.0, 7.0 * (i as f64).sin(), -3.0, 5.0, 1.0 + i as f64];
        let lo: Vec<f64> = xs.to_vec();
        let hi: Vec<f64> = xs.iter().map(|x| x + 1.0).collect();
        tubes.push(tube(
            &format!("a{i}"),
            vec![seg(0.0, 100.0, vec![lo, vec![y]], vec![hi, vec![y + 1.0]])],
        ));
        y = y + 1.0 + gap;
    }
    let p = plan(&s, tubes);
    let r = check::check(&s, &p, &Settings::default()).unwrap();
    for res in r
        .results
        .iter()
        .filter(|r| r.obligation.id.starts_with("pair/"))
    {
        assert!(
            res.verdict.is_certified(),
            "{}: {:?}",
            res.obligation.id,
            res.verdict
        );
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let p = planted(
        3,
        200.0,
        90.0,
        110.0,
        100.0034,
        0.5,
        -1e-6,
        &[17.0, 99.0, 150.0],
    );
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| check::check(&p.scenario, &p.plan, &Settings::default()).unwrap())
    };
    let (one, four) = (run(1), run(4));
    assert_eq!(one.results, four.results);
    assert!(one
        .results
        .iter()
        .any(|r| matches!(r.verdict, Verdict::Refuted(_))));
}
