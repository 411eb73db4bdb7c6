//! Euclidean bodies (issue 12, point 6): a pair, a ball obstacle or a box
//! obstacle is refuted only when the round bodies really meet. Planted
//! diagonal cases whose max-norm grown boxes overlap but whose Euclidean gap
//! exceeds the radii plus clearance are certified; a real Euclidean contact
//! is still refuted; a near miss by a tiny margin is never refuted, a
//! near contact never certified. One builder per shape, the verdict first.

mod common;

use common::*;
use tubecert::check::{self, Problem, Sep, Settings, Verdict, Witness};

/// a0: the box `[s, s + 1]²` with `s` going from 0 to 10 over [0, 100]
/// (moving along the diagonal). a1: the same box shifted by `(1 + g, 1 + g)`
/// — a parallel path, offset diagonally, with gap `g` in both dimensions, so
/// the Euclidean distance between the boxes is `g√2`.
fn diagonal_followers(g: f64, radius: f64, clearance: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let s = scenario(2, 2, 100.0, radius, clearance, "");
    let mover = |name: &str, off: f64| {
        let lo = vec![off, 10.0 + off];
        let hi = vec![off + 1.0, 11.0 + off];
        tube(
            name,
            vec![seg(0.0, 100.0, vec![lo.clone(), lo], vec![hi.clone(), hi])],
        )
    };
    let p = plan(&s, vec![mover("a0", 0.0), mover("a1", 1.0 + g)]);
    (s, p)
}

/// Radii 0.2 + 0.2 and clearance 0.1: `m = 0.5`.
const R: f64 = 0.2;
const C: f64 = 0.1;
const M: f64 = 0.5;

fn slab_seps(v: &Verdict) -> Vec<Option<Sep>> {
    match v {
        Verdict::Certified(Witness::Slabs { slabs }) => {
            slabs.iter().map(|s| s.sep.clone()).collect()
        }
        other => panic!("expected certified by slabs, got {other:?}"),
    }
}

/// The diagonal gap `g` with `g√2 = m + 0.1`: the bodies keep 0.1 apart,
/// but `g < m`, so the max-norm grown boxes overlap in both dimensions.
const EUCLIDEAN_GAP: f64 = (M + 0.1) / std::f64::consts::SQRT_2;

/// The certified diagonal pair (gap [`EUCLIDEAN_GAP`]).
fn certified_diagonal() -> (tubecert::Scenario, tubecert::Plan) {
    diagonal_followers(EUCLIDEAN_GAP, R, C)
}

#[test]
fn diagonal_followers_with_euclidean_gap_m_plus_0_1_are_certified() {
    // g√2 = m + 0.1, but g < m: the max-norm grown boxes overlap in both
    // dimensions (the old rule refuted this pair)
    const { assert!(EUCLIDEAN_GAP < M) };
    let (s, p) = certified_diagonal();
    let v = verdict(&s, &p, "pair/a0/a1");
    assert!(v.is_certified(), "{v:?}");
    // by the Euclidean separation kind: no single axis separates
    assert!(
        slab_seps(&v).iter().all(|x| *x == Some(Sep::Euclidean {})),
        "{v:?}"
    );
    // the pairwise query of negotiation agrees
    let r = check::pair_conflicts(
        p.tube("a0").unwrap(),
        R,
        p.tube("a1").unwrap(),
        R,
        C,
        &Settings::default(),
    )
    .unwrap();
    assert!(r.is_disjoint(), "{r:?}");
    assert!(r.collisions.is_empty());
}

#[test]
fn diagonal_followers_in_euclidean_contact_are_refuted() {
    // g√2 ≈ 0.42 < m = 0.5: the bodies really meet
    let (s, p) = diagonal_followers(0.3, R, C);
    let v = verdict(&s, &p, "pair/a0/a1");
    let t = refuted_at(&v);
    assert!((0.0..=100.0).contains(&t));
    // verify re-establishes it at the recorded time
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("pair/a0/a1").unwrap();
    check::verify_verdict(&pr, &ob, &v).unwrap();
}

#[test]
fn diagonal_near_miss_by_1e_9_is_never_refuted() {
    let g = (M + 1e-9) / std::f64::consts::SQRT_2;
    let (s, p) = diagonal_followers(g, R, C);
    let v = verdict(&s, &p, "pair/a0/a1");
    assert!(!matches!(v, Verdict::Refuted(_)), "{v:?}");
}

#[test]
fn diagonal_near_contact_by_1e_9_is_never_certified() {
    let g = (M - 1e-9) / std::f64::consts::SQRT_2;
    let (s, p) = diagonal_followers(g, R, C);
    let v = verdict(&s, &p, "pair/a0/a1");
    assert!(!v.is_certified(), "{v:?}");
}

#[test]
fn corners_touching_exactly_are_a_collision() {
    // still boxes [0, 1]² and [1, 2]², radii 0 and clearance 0: the corners
    // touch (distance exactly 0, decided exactly: constant bounds, exact
    // squares); with radii 0.1 each, [1.2, 2]² is 0.2√2 ≈ 0.28 away, more
    // than 0.2 although 0.2 is not more than 0.2 along either axis
    let s = scenario(2, 2, 10.0, 0.0, 0.0, "");
    let a = tube("a0", vec![still(0.0, 10.0, &[0.0, 0.0], &[1.0, 1.0])]);
    let b = tube("a1", vec![still(0.0, 10.0, &[1.0, 1.0], &[2.0, 2.0])]);
    let p = plan(&s, vec![a.clone(), b]);
    refuted_at(&verdict(&s, &p, "pair/a0/a1"));
    let s = scenario(2, 2, 10.0, 0.1, 0.0, "");
    let b = tube("a1", vec![still(0.0, 10.0, &[1.2, 1.2], &[2.0, 2.0])]);
    let p = plan(&s, vec![a.clone(), b]);
    let v = verdict(&s, &p, "pair/a0/a1");
    assert_eq!(slab_seps(&v), vec![Some(Sep::Euclidean {})]);
    // a gap of 1.2 − 1.0 (a hair below the stored 0.2 = 0.1 + 0.1) along one
    // axis and overlap along the other: the bodies meet, refuted
    let b = tube("a1", vec![still(0.0, 10.0, &[1.2, 0.5], &[2.0, 2.0])]);
    let p = plan(&s, vec![a, b]);
    refuted_at(&verdict(&s, &p, "pair/a0/a1"));
}

#[test]
fn a_max_norm_refutation_time_is_rejected_by_verify() {
    // the certified diagonal pair: a counterexample at any time (where the
    // old rule's grown boxes overlap) is no certain violation
    let (s, p) = certified_diagonal();
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("pair/a0/a1").unwrap();
    let forged = Verdict::Refuted(check::Counterexample {
        time: 50.0,
        boxes: vec![],
        reason: "the inflated boxes share a point".into(),
    });
    let e = check::verify_verdict(&pr, &ob, &forged).unwrap_err();
    assert!(e.message.contains("no certain violation"), "{e}");
}

#[test]
fn a_euclidean_witness_is_re_checked_and_a_forged_one_rejected() {
    // certified by the Euclidean kind: the witness re-checks
    let (s, p) = certified_diagonal();
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("pair/a0/a1").unwrap();
    let good = Witness::Slabs {
        slabs: vec![tubecert::check::SlabProof {
            t: [0.0, 100.0],
            sep: Some(Sep::Euclidean {}),
        }],
    };
    check::verify_witness(&pr, &ob, &good).unwrap();
    // the same witness for the pair in contact is rejected
    let (s, p) = diagonal_followers(0.3, R, C);
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("pair/a0/a1").unwrap();
    let e = check::verify_witness(&pr, &ob, &good).unwrap_err();
    assert!(e.message.contains("Euclidean"), "{e}");
    // and the kind is not accepted for a claim that takes no separation
    let ob = pr.obligation_by_id("arena/a0").unwrap();
    assert!(check::verify_witness(&pr, &ob, &good).is_err());
}

/// a0: the box `[s, s + 1]²`, `s` from 0 to 10 over [0, 100], radius `r`.
/// The obstacle TOML is given.
fn diagonal_mover(obstacle: &str, r: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let s = scenario(1, 2, 100.0, r, 0.0, obstacle);
    let lo = vec![0.0, 10.0];
    let hi = vec![1.0, 11.0];
    let a = tube(
        "a0",
        vec![seg(0.0, 100.0, vec![lo.clone(), lo], vec![hi.clone(), hi])],
    );
    (s.clone(), plan(&s, vec![a]))
}

/// A ball of radius 0.2 diagonally off the path: at `s = 5` the box corner
/// `(6, 5)` is `g` from the centre `(6 + g, 5 − g)` in both dimensions, and
/// that is the closest approach (squared distance `(5 + g − s)² + (s − 5 + g)²`).
fn ball_beside(g: f64) -> String {
    format!(
        "[[obstacles]]\nname = \"b\"\nball = {{ center = [{:?}, {:?}], radius = 0.2 }}\n",
        6.0 + g,
        5.0 - g
    )
}

#[test]
fn robot_passing_a_ball_diagonally_with_a_wide_margin_is_certified() {
    // body radius 1, ball radius 0.2: the Euclidean distance g√2 ≈ 1.56
    // exceeds 1.2 by 0.36; the max-norm grown box (corner 1 + 1 beyond)
    // reaches the ball (the old rule refuted this)
    let (s, p) = diagonal_mover(&ball_beside(1.1), 1.0);
    let v = verdict(&s, &p, "obstacle/a0/b");
    assert!(v.is_certified(), "{v:?}");
}

#[test]
fn robot_meeting_a_ball_diagonally_is_refuted() {
    // g√2 ≈ 1.13 < 1.2
    let (s, p) = diagonal_mover(&ball_beside(0.8), 1.0);
    let v = verdict(&s, &p, "obstacle/a0/b");
    let t = refuted_at(&v);
    assert!((30.0..=70.0).contains(&t), "{t}");
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("obstacle/a0/b").unwrap();
    check::verify_verdict(&pr, &ob, &v).unwrap();
}

#[test]
fn ball_near_miss_is_never_refuted_and_near_contact_never_certified() {
    let g = 1.2 / std::f64::consts::SQRT_2;
    for (gap, miss) in [(g + 1e-9, true), (g - 1e-9, false)] {
        let (s, p) = diagonal_mover(&ball_beside(gap), 1.0);
        let v = verdict(&s, &p, "obstacle/a0/b");
        if miss {
            assert!(!matches!(v, Verdict::Refuted(_)), "{v:?}");
        } else {
            assert!(!v.is_certified(), "{v:?}");
        }
    }
}

/// A unit box obstacle diagonally off the path: its corner `(6 + g, 5 − g)`
/// faces the mover's corner `(6, 5)` at `s = 5`.
fn box_beside(g: f64) -> String {
    format!(
        "[[obstacles]]\nname = \"o\"\nbox = {{ lo = [{:?}, {:?}], hi = [{:?}, {:?}] }}\n",
        6.0 + g,
        4.0 - g,
        7.0 + g,
        5.0 - g
    )
}

#[test]
fn box_obstacle_diagonal_gap_is_euclidean() {
    // r = 0.5: g√2 = 0.6 > 0.5 certified (by the Euclidean kind), although
    // g ≈ 0.42 < 0.5 in each dimension; g = 0.3 (g√2 ≈ 0.42) refuted
    let g = 0.6 / std::f64::consts::SQRT_2;
    let (s, p) = diagonal_mover(&box_beside(g), 0.5);
    let v = verdict(&s, &p, "obstacle/a0/o");
    assert!(v.is_certified(), "{v:?}");
    assert!(slab_seps(&v).contains(&Some(Sep::Euclidean {})), "{v:?}");
    let (s, p) = diagonal_mover(&box_beside(0.3), 0.5);
    let v = verdict(&s, &p, "obstacle/a0/o");
    refuted_at(&v);
    let pr = Problem::new(&s, &p).unwrap();
    let ob = pr.obligation_by_id("obstacle/a0/o").unwrap();
    check::verify_verdict(&pr, &ob, &v).unwrap();
    // a near miss is never refuted
    let (s, p) = diagonal_mover(&box_beside((0.5 + 1e-9) / std::f64::consts::SQRT_2), 0.5);
    assert!(!matches!(
        verdict(&s, &p, "obstacle/a0/o"),
        Verdict::Refuted(_)
    ));
}
