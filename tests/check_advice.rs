//! The checker takes proposals for convex obstacles (separating normals,
//! hull weights) through `check::Advice` and re-proves every answer, so any
//! advice is sound: a wrong, hostile or missing answer can leave a claim
//! undecided, never certify a colliding tube or refute a clear one
//! (`proofs/soundness.md` §2, §3, `check/advice.rs`).

mod common;

use common::*;
use tubecert::check::{self, Advice, GeometryAdvice, NoAdvice, Problem, Settings, Verdict};
use tubecert::geometry::Points;

/// a0 moves along x from 0 to 10 over [0, 100] with y ∈ [0, 1], below a
/// triangle whose lowest edge is at y = 1 + offset.
fn passing(offset: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let obstacle = format!(
        "[[obstacles]]\nname = \"h\"\nconvex = {{ points = [[5.0, {a:?}], [8.0, {a:?}], [5.0, 4.0]] }}\n",
        a = 1.0 + offset,
    );
    let s = scenario(1, 2, 100.0, 0.0, 0.0, &obstacle);
    let a = sweeping_x("a0", 1.0);
    let p = plan(&s, vec![a]);
    (s, p)
}

/// Proposes the reverse of the honest normal and weights on the hull's
/// farthest point, then garbage, by turns.
struct Liar;

impl Advice for Liar {
    fn separating_normal(&self, points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
        match lo.first().map(|x| (x.to_bits() % 3) as u8) {
            Some(0) => GeometryAdvice
                .separating_normal(points, lo, hi)
                .map(|n| n.iter().map(|x| -x).collect()),
            Some(1) => Some(vec![f64::NAN; lo.len()]),
            _ => Some(vec![1.0; lo.len() + 1]),
        }
    }

    fn hull_weights(&self, points: &Points, lo: &[f64], _: &[f64]) -> Option<Vec<f64>> {
        let n = points.len();
        match lo.first().map(|x| (x.to_bits() % 3) as u8) {
            Some(0) => Some((0..n).map(|i| if i == n - 1 { 1.0 } else { 0.0 }).collect()),
            Some(1) => Some(vec![f64::INFINITY; n]),
            _ => Some(vec![-1.0; n + 2]),
        }
    }
}

/// Always a normal along +y (wrong for the hull above the tube) and equal
/// weights (the centroid, outside the tube's box).
struct Fixed;

impl Advice for Fixed {
    fn separating_normal(&self, _: &Points, lo: &[f64], _: &[f64]) -> Option<Vec<f64>> {
        let mut n = vec![0.0; lo.len()];
        n[lo.len() - 1] = 1.0;
        Some(n)
    }

    fn hull_weights(&self, points: &Points, _: &[f64], _: &[f64]) -> Option<Vec<f64>> {
        Some(vec![1.0; points.len()])
    }
}

fn verdict_with(advice: &dyn Advice, offset: f64) -> Verdict {
    let (s, p) = passing(offset);
    let problem = Problem::new(&s, &p).expect("a problem");
    let report = check::check_advised(&problem, &Settings::default(), problem.max_piece(), advice)
        .expect("a report");
    let r = (report.results.iter())
        .find(|r| r.obligation.id == "obstacle/a0/h")
        .expect("the hull obligation");
    r.verdict.clone()
}

#[test]
fn honest_advice_decides_both_ways() {
    assert!(verdict_with(&GeometryAdvice, 0.2).is_certified());
    assert!(matches!(
        verdict_with(&GeometryAdvice, -0.2),
        Verdict::Refuted(_)
    ));
    // `check::check` passes GeometryAdvice
    let (s, p) = passing(0.2);
    let report = check::check(&s, &p, &Settings::default()).expect("a report");
    let r = (report.results.iter())
        .find(|r| r.obligation.id == "obstacle/a0/h")
        .expect("the hull obligation");
    assert_eq!(r.verdict, verdict_with(&GeometryAdvice, 0.2));
}

#[test]
fn no_advice_or_wrong_advice_never_decides_wrongly() {
    let advices: [(&str, &dyn Advice); 3] =
        [("none", &NoAdvice), ("liar", &Liar), ("fixed", &Fixed)];
    for (name, advice) in advices {
        // clear of the hull: never refuted
        let clear = verdict_with(advice, 0.2);
        assert!(!matches!(clear, Verdict::Refuted(_)), "{name}: {clear:?}");
        // through the hull: never certified
        let hit = verdict_with(advice, -0.2);
        assert!(!hit.is_certified(), "{name}: {hit:?}");
    }
    // without a normal nothing is proved
    assert!(matches!(
        verdict_with(&NoAdvice, 0.2),
        Verdict::Inconclusive(_)
    ));
}

#[test]
fn a_refutation_is_re_established_only_with_a_point_the_kernel_accepts() {
    let (s, p) = passing(-0.2);
    let problem = Problem::new(&s, &p).expect("a problem");
    let ob = (problem.obligations().into_iter())
        .find(|o| o.id == "obstacle/a0/h")
        .expect("the hull obligation");
    let v = verdict_with(&GeometryAdvice, -0.2);
    assert!(matches!(v, Verdict::Refuted(_)), "{v:?}");
    check::verify_verdict_advised(&problem, &ob, &v, &GeometryAdvice).expect("re-established");
    check::verify_verdict(&problem, &ob, &v).expect("the same through the entry point");
    // A refutation of the clear tube, forged at any instant, is refused
    // whatever the advice says.
    let Verdict::Refuted(mut ce) = v else {
        unreachable!()
    };
    let (s, p) = passing(0.2);
    let problem = Problem::new(&s, &p).expect("a problem");
    for t in [0.0, 30.0, ce.time, 75.0, 100.0] {
        ce.time = t;
        let forged = Verdict::Refuted(ce.clone());
        for advice in [&GeometryAdvice as &dyn Advice, &Liar, &Fixed, &NoAdvice] {
            assert!(check::verify_verdict_advised(&problem, &ob, &forged, advice).is_err());
        }
    }
}
