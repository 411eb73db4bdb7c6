//! TRUSTED. The certifier: obligations of docs/design.md §3.3 proved by interval
//! branch-and-bound over time, with witnesses and counterexamples.
//!
//! Users: `tubecert check` (the CLI), certificate issuing and `verify` (which
//! re-checks witnesses with [`verify_witness`]), and negotiation, through the
//! pairwise query [`pair_conflicts`]. This module never imports the producers
//! (synthesis, negotiation, falsification, reports). The floating-point
//! searches that *propose* separating hyperplanes and barycentric weights
//! for convex obstacles reach the kernel only through the [`Advice`] trait,
//! passed in by the caller (`*_advised`); the kernel re-proves every answer.
//! [`check`], [`check_with_pieces`], [`check_obligation`] and
//! [`verify_verdict`] pass [`GeometryAdvice`] (parry's GJK, a Clarabel LP,
//! from [`crate::geometry`]); they live in the untrusted `advised` file, which
//! no trusted file names.
//!
//! Every obligation gets a [`Verdict`] — an answer, not an error:
//! `Certified(witness)`, `Refuted(counterexample)` or `Inconclusive(window)`.
//! `Err` is only for bad input ([`CheckError`]).
//!
//! | id | claim | window |
//! |---|---|---|
//! | `wellformed/<a>` | exact C⁰ joins, `γ_U − γ_L ≥ w_min` | `[0, H]` |
//! | `start/<a>` | `R(0) ⊆ S` | `t = 0` |
//! | `reach-stay/<a>` | `R(t) ⊆ T` | `[t_p, H]` |
//! | `arena/<a>` | `R(t) ⊕ r ⊆ X` | `[0, H]` |
//! | `max-width/<a>` | `γ_U − γ_L ≤ w_max` in every dimension (only with `check_max_width`) | `[0, H]` |
//! | `window/<a>/<k>` | `R(t) ⊆ W_k` (the agent's `k`-th window, 0-based) | `[from_k, to_k]` |
//! | `obstacle/<a>/<o>` | box, ball: `dist₂(R(t), O) > r + c`; convex hull: `(R(t) ⊕ (r + c)) ∩ O = ∅` | `[0, H]`, or the obstacle's `active` interval |
//! | `pairs/broad` | every pair that is not a candidate of the piece sweep satisfies the `pair` claim (one record, witness `sweep`; [`bulk`]) | `[0, H]` |
//! | `pair/<a>/<b>` | `dist₂(R_a(t), R_b(t)) > r_a + r_b + c`, for the candidate pairs of the sweep | `[0, H]` |
//!
//! Every search is bounded per obligation by [`Settings`]: bisection depth,
//! minimum slab width, slab count and work ([`Settings::max_work`], counted
//! in deterministic kernel operations); what a limit leaves undecided is
//! `Inconclusive`, never certified.
//!
//! Bodies are round: `dist₂` is the Euclidean distance between the boxes
//! (or to the ball's centre, the ball obstacle's radius added to `r + c`),
//! so a pair or a ball or box obstacle is refuted only when the round bodies
//! really meet with clearance `c`. A slab is certified either by box growth
//! (`R ⊕ m` strictly separated along one axis, sufficient) or by the
//! Euclidean bound (witness separation `euclidean`). Convex hulls keep box
//! growth `⊕ ρ` (by `ρ` in every dimension, a box containing the body ball)
//! for both verdicts. Separation is strict: touching is a collision.
//! Containment is closed (`arena`: `R(t) ⊕ r ⊆ X` is exact for a box arena).
//!
//! | file | concept |
//! |---|---|
//! | [`model`] | the vocabulary: settings, obligations, verdicts, witnesses, reports |
//! | [`problem`] | a scenario with its plan: the obligations, windows and claims |
//! | `claims` | what each obligation claims, proved on a slab or refuted at an instant |
//! | [`details`] | the per-shape interval routines the claims are made of |
//! | `search` | branch-and-bound over time slabs |
//! | `budget` | the work budget searches are charged against |
//! | `broad`, [`bulk`] | broad phase: segment boxes, and the piece sweep of `pairs/broad` |
//! | `witness` | re-checking witnesses and recorded verdicts without search |
//! | [`advice`] | the interface through which the kernel takes proposals for convex obstacles |
//! | `advised` | the floating-point advice of [`crate::geometry`] and the entry points that pass it (not part of the trusted core) |
//! | [`side`] | the controller's side conditions |
//! | `query` | the pairwise query of negotiation and lookups by id (not part of the trusted core) |
//!
//! The soundness argument follows.
//!
#![doc = include_str!("../../proofs/soundness.md")]

pub mod advice;
mod advised;
mod broad;
mod budget;
pub mod bulk;
mod claims;
pub mod details;
pub mod model;
pub mod problem;
mod query;
mod search;
pub mod side;
mod witness;

pub use advice::{Advice, NoAdvice};
pub use advised::{
    check, check_obligation, check_until, check_with_pieces, verify_verdict, GeometryAdvice,
};
pub use broad::{segment_box, segment_boxes, verify_broad, verify_broad_boxes, SegmentBox};
pub use details::Side;
pub use model::{
    CheckError, CheckReport, Counterexample, Enclosure, Kind, Obligation, ObligationResult,
    Overall, Sep, Settings, SlabProof, Stats, Verdict, Window, Witness, DEFAULT_MAX_WORK,
    DEFAULT_TOTAL_WORK_PER_UNIT,
};
pub use problem::Problem;
pub use query::{pair_conflicts, pair_conflicts_within, pair_disjoint_within, PairReport};
pub use side::{side_conditions, wall_speed, SideConditions};
pub use witness::{verify_sweep, verify_verdict_advised, verify_witness, WitnessError};

use budget::{Budget, Share};
use claims::check_joins;
use claims::Claim;
use search::{branch_and_bound, Mode, Outcome};

fn verdict_of(out: Outcome) -> Verdict {
    if let Some((_, ce)) = out.refuted.into_iter().next() {
        return Verdict::Refuted(ce);
    }
    if let (Some(first), Some(last)) = (out.unresolved.first(), out.unresolved.last()) {
        return Verdict::Inconclusive(Window {
            t0: first[0],
            t1: last[1],
            pieces: out.unresolved.iter().take(16).copied().collect(),
            count: out.unresolved.len(),
        });
    }
    Verdict::Certified(Witness::Slabs { slabs: out.proofs })
}

/// [`run_claim_with`] without advice (the pairwise query: pairs take none).
fn run_claim(claim: &Claim<'_>, window: [f64; 2], settings: &Settings, mode: Mode) -> Outcome {
    run_claim_with(claim, window, settings, mode, true, &NoAdvice)
}

/// [`run_claim`]; `stop_inside` lets the exhaustive mode stop at slabs
/// violated throughout (off only in the test that shows it changes no
/// window).
fn run_claim_with(
    claim: &Claim<'_>,
    window: [f64; 2],
    settings: &Settings,
    mode: Mode,
    stop_inside: bool,
    advice: &dyn Advice,
) -> Outcome {
    let (a, b) = claim.tubes();
    let bps = a
        .breakpoints()
        .into_iter()
        .chain(b.map(|t| t.breakpoints()).unwrap_or_default());
    let cuts = search::cuts(window[0], window[1], bps);
    let mut hint = None;
    let budget = Budget::new(settings.max_work);
    branch_and_bound(
        &cuts,
        settings,
        mode,
        &budget,
        |s0, s1| claim.prove(s0, s1, &mut hint, &budget, advice),
        |s0, s1, t| claim.refute(s0, s1, t, &budget, advice),
        |s0, s1| stop_inside && claim.violated_throughout(s0, s1, &budget),
    )
}

/// Decides one obligation by branch-and-bound (no broad phase), with
/// `advice` for convex obstacles.
pub fn check_obligation_advised(
    problem: &Problem<'_>,
    ob: &Obligation,
    settings: &Settings,
    advice: &dyn Advice,
) -> ObligationResult {
    check_obligation_within(
        problem,
        ob,
        settings,
        Share::Cap(settings.max_work),
        None,
        advice,
    )
}

/// [`check_obligation`] with its share of the whole check's budget
/// ([`budget::decide_shared`]): its work capped at `Share::Cap` (at most
/// `settings.max_work`), or not examined (`Share::Spent`: inconclusive
/// over its whole window, the reason named). `total` is the whole check's
/// budget, for the reason.
fn check_obligation_within(
    problem: &Problem<'_>,
    ob: &Obligation,
    settings: &Settings,
    share: Share,
    total: Option<u64>,
    advice: &dyn Advice,
) -> ObligationResult {
    let total = total.unwrap_or(u64::MAX);
    let cap = match share {
        Share::Cap(cap) => cap.min(settings.max_work),
        Share::Spent => {
            return not_examined(
                problem,
                ob,
                format!(
                    "not examined: the check's work budget ({total} units) was spent by the \
                     obligations decided before it"
                ),
            );
        }
    };
    let done = |verdict, slabs, work| ObligationResult {
        obligation: ob.clone(),
        verdict,
        slabs,
        work,
        budget: None,
    };
    if let Kind::Wellformed { agent } = ob.kind {
        if let Err(ce) = check_joins(problem.tube(agent)) {
            return done(Verdict::Refuted(ce), 0, 0);
        }
    }
    let Some(claim) = problem.claim(&ob.kind) else {
        // pairs/broad: the sweep with the checker's piece length, which
        // fits the plan's piece limit
        return match problem.sweep(problem.max_piece()) {
            Ok(sweep) => done(
                Verdict::Certified(sweep.witness(problem.scenario().agents.len())),
                0,
                0,
            ),
            Err(_) => done(Verdict::Inconclusive(whole(problem)), 0, 0),
        };
    };
    let capped = Settings {
        max_work: cap,
        ..settings.clone()
    };
    let out = run_claim_with(
        &claim,
        problem.window(&ob.kind),
        &capped,
        Mode::FirstRefutation,
        true,
        advice,
    );
    let (slabs, work, exhausted) = (out.examined, out.work, out.exhausted);
    let mut result = done(verdict_of(out), slabs, work);
    if exhausted && matches!(result.verdict, Verdict::Inconclusive(_)) {
        result.budget = Some(if cap < settings.max_work {
            format!(
                "the check's work budget ({total} units) ran out: {cap} units were left for \
                 this obligation"
            )
        } else {
            format!("its work budget of {cap} units (max_work) was spent")
        });
    }
    result
}

/// Why an obligation [`check_advised_until`] stopped before is inconclusive.
pub const TIME_LIMIT_REASON: &str = "not examined: the time limit was reached";

/// `ob` not examined: inconclusive over its whole window, `reason` named.
fn not_examined(problem: &Problem<'_>, ob: &Obligation, reason: String) -> ObligationResult {
    let [t0, t1] = problem.window(&ob.kind);
    ObligationResult {
        obligation: ob.clone(),
        verdict: Verdict::Inconclusive(Window {
            t0,
            t1,
            pieces: vec![[t0, t1]],
            count: 1,
        }),
        slabs: 0,
        work: 0,
        budget: Some(reason),
    }
}

/// The whole check's budget for `obligations` obligations:
/// `total_work_per_unit ×` [`Problem::size_units`] (saturating), `None`
/// without one.
pub fn shared_budget(
    problem: &Problem<'_>,
    settings: &Settings,
    obligations: usize,
) -> Option<u64> {
    settings
        .total_work_per_unit
        .map(|per| per.saturating_mul(problem.size_units(obligations)))
}

/// `pairs/broad` undecided over the whole horizon (its sweep is refused).
fn whole(problem: &Problem<'_>) -> Window {
    let h = problem.scenario().horizon;
    Window {
        t0: 0.0,
        t1: h,
        pieces: vec![[0.0, h]],
        count: 1,
    }
}

/// One obligation of [`check_advised`]: `pairs/broad` by the sweep, a pair by its
/// segment boxes if they are apart, else by its search within `share`.
fn decide_one(
    problem: &Problem<'_>,
    sweep: &bulk::Sweep,
    ob: &Obligation,
    settings: &Settings,
    share: Share,
    total: Option<u64>,
    advice: &dyn Advice,
) -> ObligationResult {
    let done = |verdict| ObligationResult {
        obligation: ob.clone(),
        verdict,
        slabs: 0,
        work: 0,
        budget: None,
    };
    if ob.kind == Kind::PairsBroad {
        return done(Verdict::Certified(
            sweep.witness(problem.scenario().agents.len()),
        ));
    }
    if let Kind::Pair { a, b } = ob.kind {
        if problem.broad_disjoint(a, b) {
            return done(Verdict::Certified(Witness::BroadPhase));
        }
    }
    check_obligation_within(problem, ob, settings, share, total, advice)
}

/// Checks every obligation of `problem`, with the sweep's pieces at most
/// `max_piece` seconds long and `advice` for convex obstacles. Every
/// obligation is decided under the whole check's budget, cheap ones first
/// ([`budget::decide_shared`]); the result order is [`Problem::obligations`]
/// order, and the results are the same for every thread count. Pairs are
/// certified in bulk by the piece sweep (`pairs/broad`); only its candidate
/// pairs get their own obligation, so time and memory grow with the agents
/// plus the candidates.
pub fn check_advised(
    problem: &Problem<'_>,
    settings: &Settings,
    max_piece: f64,
    advice: &dyn Advice,
) -> Result<CheckReport, CheckError> {
    check_advised_until(problem, settings, max_piece, advice, &|| false)
}

/// [`check_advised`], except that the obligations whose turn comes once
/// `stop()` holds are not examined: inconclusive over their window, the
/// reason named. So `stop` can only turn verdicts inconclusive, never
/// certified; `plan --from --time-limit` stops its final check with it
/// (`certify` and `verify` never do).
pub fn check_advised_until(
    problem: &Problem<'_>,
    settings: &Settings,
    max_piece: f64,
    advice: &dyn Advice,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<CheckReport, CheckError> {
    let scenario = problem.scenario();
    let sweep = problem.sweep(max_piece).map_err(CheckError::Input)?;
    let obligations = problem.obligations_for(&sweep);
    let n = scenario.agents.len();
    // every obligation under the whole check's budget, cheap ones first
    let total = shared_budget(problem, settings, obligations.len());
    let results: Vec<ObligationResult> = budget::decide_shared(
        &obligations,
        |ob| problem.cost_estimate(&ob.kind),
        settings.max_work,
        total,
        |ob, share| {
            let r = if stop() {
                not_examined(problem, ob, TIME_LIMIT_REASON.into())
            } else {
                decide_one(problem, &sweep, ob, settings, share, total, advice)
            };
            let work = r.work;
            (r, work)
        },
    );
    let side_conditions = scenario
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| side_conditions(a, problem.tube(i), scenario))
        .collect();
    let stats = Stats {
        pairs: (n * n.saturating_sub(1) / 2) as u64,
        narrow_pairs: sweep.candidates.len() as u64,
        slabs: results.iter().map(|r| r.slabs).sum(),
        work: results
            .iter()
            .fold(0u64, |acc, r| acc.saturating_add(r.work)),
    };
    Ok(CheckReport {
        settings: settings.clone(),
        results,
        side_conditions,
        stats,
    })
}
