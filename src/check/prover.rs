//! UNTRUSTED. The branch-and-bound prover ([`Search`]): for every obligation
//! it proposes a verdict, found by the search over time slabs
//! ([`super::search`]) under the work budgets ([`super::budget`]), and the
//! kernel ([`super::check_proposed`]) re-verifies each proposal before it
//! becomes a verdict: a witness slab by slab, a counterexample at its
//! instant. The entry points here pass it to the kernel.

use super::advice::{Advice, NoAdvice};
use super::budget::{self, Budget, Costs, Share};
use super::bulk;
use super::claims::{check_joins, Claim};
use super::model::{
    CheckError, Kind, Obligation, ObligationResult, Settings, Verdict, Window, Witness,
};
use super::problem::Problem;
use super::proposal::{Prover, Task};
use super::report::CheckReport;
use super::search::{self, branch_and_bound, Mode, Outcome};
use super::{check_obligation_proposed, check_proposed, not_examined};

/// The branch-and-bound prover, which stops proposing once `stop()` holds:
/// the obligations whose turn comes then are not examined (inconclusive over
/// their window, the reason named).
#[derive(Clone, Copy)]
pub struct Search<'a> {
    /// Whether to stop (`plan --from --time-limit`; never for `certify` and
    /// `verify`).
    pub stop: &'a (dyn Fn() -> bool + Sync),
}

fn never() -> bool {
    false
}

impl Default for Search<'_> {
    fn default() -> Self {
        Search { stop: &never }
    }
}

impl Prover for Search<'_> {
    fn propose(
        &self,
        task: Task<'_>,
        sweep: &bulk::Sweep,
        obligations: &[Obligation],
    ) -> Vec<ObligationResult> {
        let Task {
            problem, settings, ..
        } = task;
        // every obligation under the whole check's budget, cheap ones first
        let costs = Costs::of(problem);
        let total = shared_budget_of(&costs, settings, obligations.len());
        budget::decide_shared(
            obligations,
            |ob| costs.estimate(problem, &ob.kind),
            settings.max_work,
            total,
            |ob, share| {
                let r = if (self.stop)() {
                    not_examined(ob, TIME_LIMIT_REASON.into())
                } else {
                    decide_one(task, sweep, ob, share, total)
                };
                let work = r.work;
                (r, work)
            },
        )
    }

    fn propose_one(&self, task: Task<'_>, ob: &Obligation) -> ObligationResult {
        check_obligation_within(task, ob, Share::Cap(task.settings.max_work), None)
    }
}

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
pub(crate) fn run_claim(
    claim: &Claim<'_>,
    window: [f64; 2],
    settings: &Settings,
    mode: Mode,
) -> Outcome {
    run_claim_with(claim, window, settings, mode, true, &NoAdvice)
}

/// The search of one claim over `window`; `stop_inside` lets the
/// exhaustive mode stop at slabs violated throughout (off only in the test
/// that shows it changes no window).
pub(crate) fn run_claim_with(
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
        |s0, s1| super::prove::prove(claim, s0, s1, &mut hint, &budget, advice),
        |s0, s1, t| super::prove::refute(claim, s0, s1, t, &budget, advice),
        |s0, s1| stop_inside && super::prove::violated_throughout(claim, s0, s1, &budget),
    )
}

/// Decides one obligation by branch-and-bound (no broad phase), with
/// `advice` for convex obstacles: [`Search`]'s proposal, re-verified by the
/// kernel ([`check_obligation_proposed`]).
pub fn check_obligation_advised(
    problem: &Problem<'_>,
    ob: &Obligation,
    settings: &Settings,
    advice: &dyn Advice,
) -> ObligationResult {
    let task = Task {
        problem,
        settings,
        advice,
    };
    check_obligation_proposed(task, ob, &Search::default())
}

/// One obligation's search with its share of the whole check's budget
/// ([`budget::decide_shared`]): its work capped at `Share::Cap` (at most
/// `settings.max_work`), or not examined (`Share::Spent`: inconclusive
/// over its whole window, the reason named). `total` is the whole check's
/// budget, for the reason.
fn check_obligation_within(
    task: Task<'_>,
    ob: &Obligation,
    share: Share,
    total: Option<u64>,
) -> ObligationResult {
    let Task {
        problem,
        settings,
        advice,
    } = task;
    let total = total.unwrap_or(u64::MAX);
    let cap = match share {
        Share::Cap(cap) => cap.min(settings.max_work),
        Share::Spent => {
            return not_examined(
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

/// The whole check's budget for `obligations` obligations:
/// `total_work_per_unit ×` the input's size ([`Costs::size_units`]: the
/// plan's coefficients, the scenario's hull coordinates and the
/// obligations; saturating), `None` without one.
pub fn shared_budget(
    problem: &Problem<'_>,
    settings: &Settings,
    obligations: usize,
) -> Option<u64> {
    shared_budget_of(&Costs::of(problem), settings, obligations)
}

fn shared_budget_of(costs: &Costs, settings: &Settings, obligations: usize) -> Option<u64> {
    settings
        .total_work_per_unit
        .map(|per| per.saturating_mul(costs.size_units(obligations)))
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

/// One obligation of the check: `pairs/broad` by the sweep, a pair by its
/// segment boxes if they are apart, else by its search within `share`.
fn decide_one(
    task: Task<'_>,
    sweep: &bulk::Sweep,
    ob: &Obligation,
    share: Share,
    total: Option<u64>,
) -> ObligationResult {
    let problem = task.problem;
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
    check_obligation_within(task, ob, share, total)
}

/// Checks every obligation of `problem`, with the sweep's pieces at most
/// `max_piece` seconds long and `advice` for convex obstacles:
/// [`Search`]'s proposals, each re-verified by the kernel
/// ([`check_proposed`]). Every obligation is searched under the whole
/// check's budget, cheap ones first ([`budget::decide_shared`]); the result
/// order is [`Problem::obligations`] order, and the results are the same
/// for every thread count. Pairs are certified in bulk by the piece sweep
/// (`pairs/broad`); only its candidate pairs get their own obligation, so
/// time and memory grow with the agents plus the candidates.
pub fn check_advised(
    problem: &Problem<'_>,
    settings: &Settings,
    max_piece: f64,
    advice: &dyn Advice,
) -> Result<CheckReport, CheckError> {
    check_advised_until(problem, settings, max_piece, advice, &never)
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
    let task = Task {
        problem,
        settings,
        advice,
    };
    check_proposed(task, max_piece, &Search { stop })
        .map(|d| CheckReport::new(problem, settings, d))
}
