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
//! The search itself is a proposal too. [`check_proposed`] takes the
//! verdicts a [`Prover`] proposes — [`Search`], the branch-and-bound of the
//! untrusted `prover`, `prove`, `search` and `budget` files, is the one
//! [`check_advised`] passes — and re-verifies each without search before it
//! becomes a verdict: a witness slab by slab ([`verify_witness`]), a
//! counterexample at its instant ([`verify_verdict_advised`]), the
//! `pairs/broad` witness against the kernel's own sweep. A proposal that
//! does not re-verify is inconclusive, its reason named
//! (`proofs/soundness.md` §7).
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
//! | `prover` | the branch-and-bound prover, whose proposals the kernel re-verifies ([`check_proposed`]), and the entry points that pass it (not part of the trusted core) |
//! | `prove` | the prover's side of a claim: choosing separations, looking for violations and describing them (not part of the trusted core) |
//! | `search` | branch-and-bound over time slabs (the prover's; not part of the trusted core) |
//! | `budget` | the work budget searches are charged against, and the schedule of the whole check's (the prover's; not part of the trusted core) |
//! | `broad`, [`bulk`] | broad phase: segment boxes, and the piece sweep of `pairs/broad` |
//! | `witness` | re-checking witnesses and recorded verdicts without search |
//! | [`advice`] | the interface through which the kernel takes proposals for convex obstacles |
//! | [`proposal`] | the interface through which the kernel takes proposed verdicts ([`Prover`]) |
//! | `advised` | the floating-point advice of [`crate::geometry`] and the entry points that pass it (not part of the trusted core) |
//! | [`side`] | the controller's side conditions (not part of the trusted core) |
//! | `report` | `check`'s report: the kernel's verdicts with the side conditions beside them (not part of the trusted core) |
//! | `summary` | the overall outcome of a report and the worst side condition, for the commands (not part of the trusted core) |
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
pub mod proposal;
mod prove;
mod prover;
mod query;
mod report;
mod search;
pub mod side;
mod summary;
mod witness;

use rayon::prelude::*;

pub use advice::{Advice, NoAdvice};
pub use advised::{
    check, check_obligation, check_until, check_with_pieces, verify_verdict, GeometryAdvice,
};
pub use broad::{segment_box, segment_boxes, verify_broad, verify_broad_boxes, SegmentBox};
pub use details::Side;
pub use model::{
    CheckError, CheckResults, Counterexample, Enclosure, Kind, Obligation, ObligationResult, Sep,
    Settings, SlabProof, Stats, Status, Verdict, Window, Witness, DEFAULT_MAX_WORK,
    DEFAULT_TOTAL_WORK_PER_UNIT,
};
pub use problem::Problem;
pub use proposal::{Prover, Task};
pub use prover::{
    check_advised, check_advised_until, check_obligation_advised, shared_budget, Search,
    TIME_LIMIT_REASON,
};
pub use query::{pair_conflicts, PairReport, TubePair};
pub use report::CheckReport;
pub use side::{side_conditions, wall_speed, SideConditions};
pub use summary::Overall;
pub use witness::{verify_sweep, verify_verdict_advised, verify_witness, WitnessError};

/// `ob` not examined: inconclusive over its whole window, `reason` named.
pub(crate) fn not_examined(ob: &Obligation, reason: String) -> ObligationResult {
    let [t0, t1] = ob.window;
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

/// The kernel's result for `ob` from a prover's proposal: the proposal
/// itself when it is for `ob` and its verdict re-verifies without search
/// ([`verify_verdict_advised`]; with the check's `sweep`, a `pairs/broad`
/// witness must be that sweep's), else inconclusive over the window, the
/// reason named.
fn seal(
    problem: &Problem<'_>,
    ob: &Obligation,
    proposed: Option<ObligationResult>,
    sweep: Option<&bulk::Sweep>,
    advice: &dyn Advice,
) -> ObligationResult {
    let Some(r) = proposed.filter(|r| r.obligation == *ob) else {
        return not_examined(ob, "not examined: no proposal for this obligation".into());
    };
    let checked = match (&r.verdict, sweep) {
        (Verdict::Certified(w), Some(sweep)) if ob.kind == Kind::PairsBroad => {
            let n = problem.scenario().agents.len();
            (*w == sweep.witness(n))
                .then_some(())
                .ok_or_else(|| "the witness is not the check's sweep".to_string())
        }
        (verdict, _) => {
            verify_verdict_advised(problem, ob, verdict, advice).map_err(|e| e.to_string())
        }
    };
    match checked {
        Ok(()) => r,
        Err(e) => ObligationResult {
            slabs: r.slabs,
            work: r.work,
            ..not_examined(
                ob,
                format!(
                    "undecided: the proposed {} verdict does not re-verify ({e})",
                    r.verdict.name()
                ),
            )
        },
    }
}

/// Decides one obligation of the task (no broad phase): `prover`'s
/// proposal, re-verified ([`seal`]).
pub fn check_obligation_proposed(
    task: Task<'_>,
    ob: &Obligation,
    prover: &dyn Prover,
) -> ObligationResult {
    let proposed = prover.propose_one(task, ob);
    seal(task.problem, ob, Some(proposed), None, task.advice)
}

/// Checks every obligation of `problem`, with the sweep's pieces at most
/// `max_piece` seconds long: the obligations are the kernel's
/// ([`Problem::obligations_for`] of its sweep), each verdict is `prover`'s
/// proposal re-verified ([`seal`]; `advice` for convex obstacles, in both).
/// The side conditions, the controller's, are not decided here: `check`'s
/// report adds them ([`CheckReport::new`]). Pairs are certified in bulk by
/// the piece sweep (`pairs/broad`); only its candidate pairs get their own
/// obligation.
pub fn check_proposed(
    task: Task<'_>,
    max_piece: f64,
    prover: &dyn Prover,
) -> Result<CheckResults, CheckError> {
    let Task {
        problem, advice, ..
    } = task;
    let scenario = problem.scenario();
    let sweep = problem.sweep(max_piece).map_err(CheckError::Input)?;
    let obligations = problem.obligations_for(&sweep);
    let n = scenario.agents.len();
    let mut proposed = prover.propose(task, &sweep, &obligations).into_iter();
    let proposed: Vec<Option<ObligationResult>> =
        obligations.iter().map(|_| proposed.next()).collect();
    let results: Vec<ObligationResult> = obligations
        .par_iter()
        .zip(proposed)
        .map(|(ob, r)| seal(problem, ob, r, Some(&sweep), advice))
        .collect();
    let stats = Stats {
        pairs: (n * n.saturating_sub(1) / 2) as u64,
        narrow_pairs: sweep.candidates.len() as u64,
        slabs: results.iter().map(|r| r.slabs).sum(),
        work: results
            .iter()
            .fold(0u64, |acc, r| acc.saturating_add(r.work)),
    };
    Ok(CheckResults { results, stats })
}
