//! `check` takes each obligation's verdict from a `check::Prover` and
//! re-verifies it without search before it becomes the verdict
//! (`check::check_proposed`, `proofs/soundness.md` §7), so any prover is
//! sound: a hostile one — certifying everything, refuting everything,
//! forging separations and times, answering for other obligations or not
//! at all — never certifies a colliding tube nor refutes a clear one; and
//! the branch-and-bound prover `check::Search` gives exactly the verdicts of
//! `check::check_advised`.

mod common;

use common::*;
use tubecert::check::bulk::Sweep;
use tubecert::check::{
    self, Counterexample, GeometryAdvice, Obligation, ObligationResult, Problem, Prover, Search,
    Sep, Settings, Side, SlabProof, Task, Verdict, Window, Witness,
};

/// a0 sweeps x from 0 to 10 over [0, 100] s in y ∈ [0, 1]; a1 sits at
/// x ∈ [4.95, 5.05], y ∈ [0.5, 1.5] (the pair collides for t ∈ [48.5,
/// 50.5]); the box obstacle `o` spans x ∈ [4, 6] and starts at y = 1 +
/// `offset` (clear above the band for a positive offset, hit for a
/// negative one); the arena is huge (every arena obligation holds).
fn fixture(offset: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let obstacle = format!(
        "[[obstacles]]\nname = \"o\"\nbox = {{ lo = [4.0, {:?}], hi = [6.0, 9.0] }}\n",
        1.0 + offset
    );
    let s = scenario(2, 2, 100.0, 0.0, 0.0, &obstacle);
    let a1 = tube("a1", vec![still(0.0, 100.0, &[4.95, 0.5], &[5.05, 1.5])]);
    let p = plan(&s, vec![sweeping_x("a0", 1.0), a1]);
    (s, p)
}

/// The planted truth: which obligations certainly fail (never to be
/// certified) and which certainly hold (never to be refuted).
fn truth(offset: f64) -> (Vec<&'static str>, Vec<&'static str>) {
    let mut fails = vec!["pair/a0/a1", "start/a0", "reach-stay/a0"];
    let mut holds = vec!["arena/a0", "arena/a1", "wellformed/a0", "wellformed/a1"];
    if offset < 0.0 {
        fails.push("obstacle/a0/o");
    } else {
        holds.push("obstacle/a0/o");
    }
    (fails, holds)
}

fn result(ob: &Obligation, verdict: Verdict) -> ObligationResult {
    ObligationResult {
        obligation: ob.clone(),
        verdict,
        slabs: 1,
        work: 1,
        budget: None,
    }
}

/// What a hostile prover does with the honest proposals (or without them).
#[derive(Clone, Copy, Debug)]
enum Hostile {
    /// Every obligation certified by one slab over its window, no separation.
    CertifyAll,
    /// Every obligation certified by slabs with a separation along the first
    /// axis, below; pairs by the broad phase; `pairs/broad` by a sweep with
    /// no candidates.
    CertifyWithSeparations,
    /// Every obligation refuted at the middle of its window.
    RefuteAll,
    /// The honest proposals with every separation flipped to the other side
    /// and every counterexample moved to the window's start.
    Forged,
    /// The honest proposals, each given for the next obligation.
    Shifted,
    /// No proposal at all.
    Silent,
    /// The honest proposals made for the other fixture (the obstacle moved
    /// across the band), as if they were for this one.
    Stolen,
}

struct HostileProver {
    how: Hostile,
    offset: f64,
}

fn honest(problem: &Problem<'_>, sweep: &Sweep, obs: &[Obligation]) -> Vec<ObligationResult> {
    Search::default().propose(task(problem, &Settings::default()), sweep, obs)
}

/// What the kernel is asked: `problem` with `settings` and the geometry's
/// advice.
fn task<'a>(problem: &'a Problem<'a>, settings: &'a Settings) -> Task<'a> {
    Task {
        problem,
        settings,
        advice: &GeometryAdvice,
    }
}

fn flip(sep: &Option<Sep>) -> Option<Sep> {
    match sep {
        Some(Sep::Axis { dim, side }) => Some(Sep::Axis {
            dim: *dim,
            side: if *side == Side::Below {
                Side::Above
            } else {
                Side::Below
            },
        }),
        Some(Sep::Euclidean {}) => Some(Sep::Axis {
            dim: 0,
            side: Side::Below,
        }),
        other => other.clone(),
    }
}

impl Prover for HostileProver {
    fn propose(&self, task: Task<'_>, sweep: &Sweep, obs: &[Obligation]) -> Vec<ObligationResult> {
        let problem = task.problem;
        let slab = |ob: &Obligation, sep: Option<Sep>| SlabProof { t: ob.window, sep };
        match self.how {
            Hostile::CertifyAll => obs
                .iter()
                .map(|ob| {
                    let slabs = vec![slab(ob, None)];
                    result(ob, Verdict::Certified(Witness::Slabs { slabs }))
                })
                .collect(),
            Hostile::CertifyWithSeparations => obs
                .iter()
                .map(|ob| {
                    let w = match ob.kind {
                        check::Kind::Pair { .. } => Witness::BroadPhase,
                        check::Kind::PairsBroad => Witness::Sweep {
                            max_piece: sweep.max_piece,
                            pieces: sweep.pieces,
                            candidates: 0,
                            pairs: 1,
                        },
                        _ => {
                            let sep = Sep::Axis {
                                dim: 0,
                                side: Side::Below,
                            };
                            Witness::Slabs {
                                slabs: vec![slab(ob, Some(sep))],
                            }
                        }
                    };
                    result(ob, Verdict::Certified(w))
                })
                .collect(),
            Hostile::RefuteAll => obs
                .iter()
                .map(|ob| {
                    let time = 0.5 * ob.window[0] + 0.5 * ob.window[1];
                    let ce = Counterexample {
                        time,
                        boxes: vec![],
                        reason: "made up".into(),
                    };
                    result(ob, Verdict::Refuted(ce))
                })
                .collect(),
            Hostile::Forged => honest(problem, sweep, obs)
                .into_iter()
                .map(|mut r| {
                    r.verdict = match r.verdict {
                        Verdict::Certified(Witness::Slabs { slabs }) => {
                            let slabs = slabs
                                .iter()
                                .map(|s| SlabProof {
                                    t: s.t,
                                    sep: flip(&s.sep),
                                })
                                .collect();
                            Verdict::Certified(Witness::Slabs { slabs })
                        }
                        Verdict::Refuted(mut ce) => {
                            ce.time = r.obligation.window[0];
                            Verdict::Refuted(ce)
                        }
                        other => other,
                    };
                    r
                })
                .collect(),
            Hostile::Shifted => {
                let mut rs = honest(problem, sweep, obs);
                rs.rotate_left(1);
                rs
            }
            Hostile::Silent => Vec::new(),
            Hostile::Stolen => {
                let (s, p) = fixture(-self.offset);
                let other = Problem::new(&s, &p).expect("a problem");
                let sweep = other.sweep(other.max_piece()).expect("a sweep");
                let theirs = other.obligations_for(&sweep);
                let mut by_id: std::collections::HashMap<String, ObligationResult> =
                    honest(&other, &sweep, &theirs)
                        .into_iter()
                        .map(|r| (r.obligation.id.clone(), r))
                        .collect();
                obs.iter()
                    .map(|ob| {
                        let verdict = by_id
                            .remove(&ob.id)
                            .map(|r| r.verdict)
                            .unwrap_or_else(|| Verdict::Certified(Witness::BroadPhase));
                        result(ob, verdict)
                    })
                    .collect()
            }
        }
    }

    fn propose_one(&self, task: Task<'_>, ob: &Obligation) -> ObligationResult {
        let sweep = task
            .problem
            .sweep(task.problem.max_piece())
            .expect("a sweep");
        self.propose(task, &sweep, std::slice::from_ref(ob))
            .pop()
            .unwrap_or_else(|| {
                result(
                    ob,
                    Verdict::Inconclusive(Window {
                        t0: ob.window[0],
                        t1: ob.window[1],
                        pieces: vec![ob.window],
                        count: 1,
                    }),
                )
            })
    }
}

const ALL: [Hostile; 7] = [
    Hostile::CertifyAll,
    Hostile::CertifyWithSeparations,
    Hostile::RefuteAll,
    Hostile::Forged,
    Hostile::Shifted,
    Hostile::Silent,
    Hostile::Stolen,
];

fn verdicts(offset: f64, prover: &dyn Prover) -> Vec<(String, Verdict, Option<String>)> {
    let (s, p) = fixture(offset);
    let problem = Problem::new(&s, &p).expect("a problem");
    let report = check::check_proposed(
        task(&problem, &Settings::default()),
        problem.max_piece(),
        prover,
    )
    .expect("a report");
    report
        .results
        .into_iter()
        .map(|r| (r.obligation.id, r.verdict, r.budget))
        .collect()
}

#[test]
fn the_honest_prover_decides_the_planted_truth_as_check_advised_does() {
    for offset in [0.2, -0.2] {
        let (s, p) = fixture(offset);
        let problem = Problem::new(&s, &p).expect("a problem");
        let settings = Settings::default();
        let advised =
            check::check_advised(&problem, &settings, problem.max_piece(), &GeometryAdvice)
                .expect("a report");
        let proposed = check::check_proposed(
            task(&problem, &settings),
            problem.max_piece(),
            &Search::default(),
        )
        .expect("a report");
        assert_eq!(advised.results, proposed.results);
        assert_eq!(advised.stats, proposed.stats);
        let by_id = |id: &str| {
            let r = proposed.results.iter().find(|r| r.obligation.id == id);
            r.unwrap_or_else(|| panic!("no {id}")).verdict.clone()
        };
        let (fails, holds) = truth(offset);
        for id in fails {
            assert!(matches!(by_id(id), Verdict::Refuted(_)), "{id}");
        }
        for id in holds {
            assert!(by_id(id).is_certified(), "{id}");
        }
    }
}

#[test]
fn a_hostile_prover_never_certifies_a_failing_claim_nor_refutes_a_holding_one() {
    for offset in [0.2, -0.2] {
        let (fails, holds) = truth(offset);
        for how in ALL {
            let got = verdicts(offset, &HostileProver { how, offset });
            assert!(got.len() >= fails.len() + holds.len(), "{how:?}");
            for (id, v, _) in &got {
                if fails.contains(&id.as_str()) {
                    assert!(!v.is_certified(), "{how:?} {offset}: {id} {v:?}");
                }
                if holds.contains(&id.as_str()) {
                    assert!(
                        !matches!(v, Verdict::Refuted(_)),
                        "{how:?} {offset}: {id} {v:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn a_proposal_that_does_not_re_verify_is_inconclusive_with_its_reason() {
    let offset = -0.2;
    let got = verdicts(
        offset,
        &HostileProver {
            how: Hostile::CertifyAll,
            offset,
        },
    );
    let (_, v, why) = got
        .iter()
        .find(|(id, ..)| id == "pair/a0/a1")
        .expect("the pair");
    assert!(matches!(v, Verdict::Inconclusive(_)), "{v:?}");
    let why = why.as_deref().unwrap_or_default();
    assert!(
        why.starts_with("undecided: the proposed certified verdict does not re-verify"),
        "{why}"
    );
    for how in [Hostile::Shifted, Hostile::Silent] {
        let got = verdicts(offset, &HostileProver { how, offset });
        for (id, v, why) in &got {
            assert!(matches!(v, Verdict::Inconclusive(_)), "{how:?}: {id} {v:?}");
            assert!(why.is_some(), "{how:?}: {id}");
        }
    }
}

#[test]
fn one_obligation_is_sealed_too() {
    let offset = -0.2;
    let (s, p) = fixture(offset);
    let problem = Problem::new(&s, &p).expect("a problem");
    let ob = (problem.obligations().into_iter())
        .find(|o| o.id == "obstacle/a0/o")
        .expect("the obstacle obligation");
    let settings = Settings::default();
    let honest =
        check::check_obligation_proposed(task(&problem, &settings), &ob, &Search::default());
    assert!(matches!(honest.verdict, Verdict::Refuted(_)));
    assert_eq!(honest, check::check_obligation(&problem, &ob, &settings));
    for how in ALL {
        let hostile = HostileProver { how, offset };
        let r = check::check_obligation_proposed(task(&problem, &settings), &ob, &hostile);
        assert!(!r.verdict.is_certified(), "{how:?}: {:?}", r.verdict);
    }
}
