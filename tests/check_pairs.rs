//! `pair/<a>/<b>`: two tubes, one builder, one test per perturbation; the
//! verdict is asserted first, then the numbers.

mod common;

use common::*;
use tubecert::check::{self, Settings, Verdict, Witness};

/// Robot a0 sweeps x from 0 to 10 over [0, 100] in the band y ∈ [0, 1]; robot
/// a1 sits at x ∈ [4.95, 5.05] with its lower y-bound at `b_lo`.
fn two_robots_crossing(b_lo: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let s = scenario(2, 2, 100.0, 0.0, 0.0, "");
    let a = sweeping_x("a0", 0.1);
    let b = tube(
        "a1",
        vec![still(0.0, 100.0, &[4.95, b_lo], &[5.05, b_lo + 1.0])],
    );
    let p = plan(&s, vec![a, b]);
    (s, p)
}

#[test]
fn two_robots_crossing_separated() {
    let (s, p) = two_robots_crossing(1.5);
    let v = verdict(&s, &p, "pair/a0/a1");
    assert!(v.is_certified(), "{v:?}");
}

#[test]
fn two_robots_crossing_touching_is_a_collision() {
    let (s, p) = two_robots_crossing(1.0);
    let t = refuted_at(&verdict(&s, &p, "pair/a0/a1"));
    // x-ranges overlap while x(t) ∈ [4.85, 5.05], i.e. t ∈ [48.5, 50.5]
    assert!((48.5..=50.5).contains(&t), "{t}");
}

#[test]
fn two_robots_crossing_colliding() {
    let (s, p) = two_robots_crossing(0.5);
    let v = verdict(&s, &p, "pair/a0/a1");
    let t = refuted_at(&v);
    assert!((48.5..=50.5).contains(&t), "{t}");
    let Verdict::Refuted(ce) = v else {
        unreachable!()
    };
    assert_eq!(ce.boxes.len(), 2);
    assert_eq!(ce.boxes[0].of, "a0");
    assert!(ce.boxes[0].lo[0] <= ce.boxes[1].hi[0] && ce.boxes[1].lo[0] <= ce.boxes[0].hi[0]);
}

#[test]
fn two_robots_crossing_gap_of_1e_9() {
    let (s, p) = two_robots_crossing(1.0 + 1e-9);
    assert!(verdict(&s, &p, "pair/a0/a1").is_certified());
}

/// The y-gap of 0.5 against the radii and the clearance (the former
/// `…_radius_closes_the_gap` and `…_clearance_counts` tests, a row each).
#[test]
fn two_robots_crossing_radius_and_clearance_count() {
    let (_, p) = two_robots_crossing(1.5);
    // (row, radius, clearance, refuted)
    for (row, radius, clearance, refuted) in [
        // radii 0.25 each make the inflated boxes touch
        ("radius 0.25 closes the gap", 0.25, 0.0, true),
        ("radius 0.2 leaves a gap", 0.2, 0.0, false),
        // 0.2 + 0.2 + 0.2 > 0.5
        ("clearance 0.2 counts", 0.2, 0.2, true),
        ("clearance 0.05 leaves a gap", 0.2, 0.05, false),
    ] {
        let s = scenario(2, 2, 100.0, radius, clearance, "");
        let v = verdict(&s, &p, "pair/a0/a1");
        if refuted {
            assert!(matches!(v, Verdict::Refuted(_)), "{row}: {v:?}");
        } else {
            assert!(v.is_certified(), "{row}: {v:?}");
        }
    }
}

/// a1 sits still; a0's upper y-bound rises by a parabola-shaped bump whose
/// peak pokes `depth` above a1's lower bound 1.0 at `tstar`, on a short
/// segment; a1 has a breakpoint at 100.05 so the peak is no slab midpoint.
fn short_bump(depth: f64, tstar: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let s = scenario(2, 2, 200.0, 0.0, 0.0, "");
    let (t0, t1) = (tstar - 0.1, tstar + 0.15);
    // peak 1 + depth at t*; height 0.9 at the segment ends is not exact, so
    // the joins use the bump's own end values
    let a_coef = 1.0; // curvature
    let up = parabola(t0, t1, 1.0 + depth, -a_coef, tstar);
    let lo0 = vec![0.0];
    let a = tube(
        "a0",
        vec![
            seg(
                0.0,
                t0,
                vec![lo0.clone(), vec![0.0]],
                vec![vec![1.0], vec![up[0]]],
            ),
            seg(
                t0,
                t1,
                vec![lo0.clone(), vec![0.0]],
                vec![vec![1.0], up.clone()],
            ),
            seg(
                t1,
                200.0,
                vec![lo0, vec![0.0]],
                vec![vec![1.0], vec![up[2]]],
            ),
        ],
    );
    let b = tube(
        "a1",
        vec![
            still(0.0, 100.05, &[0.0, 1.0], &[1.0, 2.0]),
            still(100.05, 200.0, &[0.0, 1.0], &[1.0, 2.0]),
        ],
    );
    (s.clone(), plan(&s, vec![a, b]))
}

#[test]
fn overlap_shorter_than_a_millisecond_in_200_s_is_refuted() {
    // depth 1e-7 with curvature 1: overlap for 2·sqrt(1e-7) ≈ 0.63 ms around t*
    let tstar = 100.0034;
    let (s, p) = short_bump(1e-7, tstar);
    let t = refuted_at(&verdict(&s, &p, "pair/a0/a1"));
    assert!((t - tstar).abs() < 3.2e-4, "{t}");
    // a 10 ms grid misses it
    let tube = p.tube("a0").unwrap();
    for k in 0..=20_000 {
        let (_, hi) = tube.eval(k as f64 * 0.01);
        assert!(hi[1] < 1.0, "grid point {k} sees the overlap");
    }
}

#[test]
fn bump_stopping_1e_9_short_is_certified() {
    let (s, p) = short_bump(-1e-9, 100.0034);
    assert!(verdict(&s, &p, "pair/a0/a1").is_certified());
}

#[test]
fn collision_after_one_agents_deadline_is_refuted() {
    // a0 arrives at its target region x ∈ [9, 10] by t = 50 and stays; a1 passes through it at t ≈ 100
    let mut s = scenario(2, 2, 200.0, 0.0, 0.0, "");
    s.agents[0].deadline = 50.0;
    let a = arrive_and_stay(
        "a0",
        50.0,
        200.0,
        vec![vec![0.0, 9.0], vec![0.0]],
        vec![vec![1.0, 10.0], vec![1.0]],
    );
    let b = one_segment(
        "a1",
        [0.0, 200.0],
        vec![vec![9.0], vec![-150.0, 150.0]],
        vec![vec![10.0], vec![-149.0, 151.0]],
    );
    let p = plan(&s, vec![a, b]);
    let t = refuted_at(&verdict(&s, &p, "pair/a0/a1"));
    assert!(t > 50.0 && (t - 100.0).abs() < 0.7, "{t}");
}

#[test]
fn far_apart_pair_is_certified_by_the_broad_phase() {
    let s = scenario(2, 2, 100.0, 0.0, 0.0, "");
    let a = tube("a0", vec![still(0.0, 100.0, &[0.0, 0.0], &[1.0, 1.0])]);
    let b = tube(
        "a1",
        vec![
            still(0.0, 50.0, &[5.0, 5.0], &[6.0, 6.0]),
            still(50.0, 100.0, &[5.0, 5.0], &[6.0, 6.0]),
        ],
    );
    let p = plan(&s, vec![a, b]);
    let r = check::check(&s, &p, &Settings::default()).unwrap();
    // in bulk: no record of its own, `pairs/broad` certified by the sweep
    assert!(r.results.iter().all(|r| r.obligation.id != "pair/a0/a1"));
    let bulk = r
        .results
        .iter()
        .find(|r| r.obligation.id == "pairs/broad")
        .unwrap();
    match &bulk.verdict {
        Verdict::Certified(Witness::Sweep {
            candidates, pairs, ..
        }) => assert_eq!((*candidates, *pairs), (0, 1)),
        other => panic!("pairs/broad: {other:?}"),
    }
    assert_eq!(r.stats.narrow_pairs, 0);
    // the segment-level broad phase agrees for the pair on its own
    let pr = check::Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("pair/a0/a1").unwrap();
    assert!(check::verify_witness(&pr, &ob, &Witness::BroadPhase).is_ok());
}

#[test]
fn pairwise_query_delimits_the_collision_window() {
    let (_, p) = two_robots_crossing(0.5);
    let (a, b) = (p.tube("a0").unwrap(), p.tube("a1").unwrap());
    let r = check::pair_conflicts(a, 0.0, b, 0.0, 0.0, &Settings::default()).unwrap();
    let [lo, hi] = r.window().expect("a conflict");
    // the true collision window is [48.5, 50.5]; the answer contains it and is tight to ~0.01 s
    assert!(lo <= 48.5 && hi >= 50.5, "{lo} {hi}");
    assert!(lo > 48.4 && hi < 50.6, "{lo} {hi}");
    assert!(!r.collisions.is_empty());
    assert!(r.collisions.iter().all(|c| (48.5..=50.5).contains(&c.time)));
    let (_, p) = two_robots_crossing(1.5);
    let r = check::pair_conflicts(
        p.tube("a0").unwrap(),
        0.0,
        p.tube("a1").unwrap(),
        0.0,
        0.0,
        &Settings::default(),
    )
    .unwrap();
    assert!(r.is_disjoint());
    assert!(check::pair_conflicts(a, -1.0, b, 0.0, 0.0, &Settings::default()).is_err());
}

#[test]
fn exhausted_budget_is_inconclusive_never_certified() {
    // linear motions touching along a whole segment: widening makes neither
    // side decidable; the budget runs out
    let s = scenario(2, 2, 100.0, 0.0, 0.0, "");
    let a = one_segment(
        "a0",
        [0.0, 100.0],
        vec![vec![0.0], vec![0.0, 1.0]],
        vec![vec![1.0], vec![1.0, 2.0]],
    );
    let b = one_segment(
        "a1",
        [0.0, 100.0],
        vec![vec![0.0], vec![1.0, 2.0]],
        vec![vec![1.0], vec![2.0, 3.0]],
    );
    let p = plan(&s, vec![a, b]);
    let settings = Settings {
        max_slabs: 500,
        ..Settings::default()
    };
    match verdict_with(&s, &p, "pair/a0/a1", &settings) {
        Verdict::Inconclusive(w) => assert!(w.t0 >= 0.0 && w.t1 <= 100.0 && w.count > 0),
        Verdict::Refuted(_) => {}
        other => panic!("touching must not be certified: {other:?}"),
    }
}
