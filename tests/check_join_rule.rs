//! One evaluation rule for an instant on a join (issue 12): `R(t)` at a
//! join is the segment that starts there. A tube that jumps at a join of a
//! 1-ulp segment, whose refuting midpoint rounds onto the join, must give a
//! refutation that `verify` re-establishes with the same rule.

use tubecert::cert::obligations::{records, TrustedWitnessChecker};
use tubecert::cert::verify::{Proof, WitnessChecker};
use tubecert::check::{self, Settings};
use tubecert::scenario::{self, Syntax};
use tubecert::{Plan, Segment, Tube};

const SCENARIO: &str = include_str!("fixtures/check_join_rule-join-rule.toml");

fn constant(t0: f64, t1: f64, lo: f64, hi: f64) -> Segment {
    Segment::new(t0, t1, vec![vec![lo], vec![1.0]], vec![vec![hi], vec![2.0]]).unwrap()
}

#[test]
fn check_and_verify_agree_on_every_join_instant() {
    let s = scenario::from_str(SCENARIO, Syntax::Toml).unwrap();
    // Joins at 10 and at the next doubles: each 1-ulp segment jumps into
    // the wall and out again, so a refutation can only sit on or next to
    // a join.
    for steps in 1..4u32 {
        let j0 = 10.0_f64;
        let mut j1 = j0;
        for _ in 0..steps {
            j1 = j1.next_up();
        }
        let tube = Tube::new(
            "a",
            vec![
                constant(0.0, j0, 0.5, 1.5),
                constant(j0, j1, 9.5, 10.5),
                constant(j1, 20.0, 0.5, 1.5),
            ],
        )
        .unwrap();
        let plan = Plan::new(s.name.clone(), Some(s.canonical_sha256()), vec![tube], None).unwrap();
        let report = check::check(&s, &plan, &Settings::default()).unwrap();
        let recs = records(&report);
        // Whatever the checker concluded, verify re-establishes it.
        let proof = Proof {
            scenario: &s,
            plan: &plan,
            obligations: &recs,
        };
        TrustedWitnessChecker
            .recheck(proof)
            .unwrap_or_else(|e| panic!("steps {steps}: {e}"));
        let wall = recs.iter().find(|r| r.id == "obstacle/a/wall").unwrap();
        assert_eq!(
            wall.verdict,
            tubecert::cert::ObligationVerdict::Refuted,
            "steps {steps}: the tube is inside the wall on [{j0}, {j1})"
        );
    }
}
