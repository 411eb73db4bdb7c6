//! Merging the reports of a campaign's shards, and checking a campaign
//! report against what it is said to be (`falsify --merge`, `certify
//! --campaign`, `gate --campaign`).
//!
//! A shard report is a file, not a proof: everything it claims is checked
//! against what the command is told ([`Expected`]: the scenario and plan
//! given, their agents and tubes, the simulation settings the scenario
//! gives every agent, and each of `--cases`, `--seed`, `--adversary`,
//! `--max-shrink-iters` and `--step` that the command line gives) and
//! against the other shards (which must agree on what the command line
//! does not give). Each refusal is a [`MergeError`] with a stable
//! [`MergeError::code`] (exit 2):
//!
//! | code | refused |
//! |---|---|
//! | `no-reports` | nothing to merge |
//! | `tool-version` | a report of another tubecert (its cases need not be the same) |
//! | `scenario-mismatch` / `plan-mismatch` | a report of another scenario or plan |
//! | `seed-mismatch` / `cases-mismatch` / `adversary-mismatch` | another `--seed`, `--cases`, `--adversary` than the command's or the other shards' |
//! | `settings-mismatch` | another `--max-shrink-iters`, or an agent simulated with other settings (model, κ, `w̄`, step, …) |
//! | `agents-mismatch` | agents other than the scenario's (missing, extra, reordered, renamed) or a tube other than the plan's |
//! | `shard-count-mismatch` | shards of different splits (`--shard I/N` with other `N`) |
//! | `shard-out-of-range` / `duplicate-shard` | a shard outside `1..=N`, or one covered twice (the same report twice, or overlapping merges) |
//! | `counts` | counts the shards cannot hold: more cases than its shards have, more failures than cases, a case of another shard, a substep sum that overflows |
//! | `counterexample-mismatch` | an embedded counterexample that is not the agent's first failure on this scenario and plan, or more than a report embeds |
//! | `regressions-mismatch` | shards that re-ran different regressions or got different outcomes |
//! | `incomplete` | (a campaign for a certificate) shards missing, or stopped early |
//!
//! A merge of only some shards is not an error: it is reported, and exits 3.

use super::adversary::AdversaryKind;
use super::report::{
    AgentSummary, CampaignReport, Tool, Totals, MAX_EMBEDDED_COUNTEREXAMPLES, REPORT_FORMAT,
};
use super::FalsifyError;
use crate::plan::Plan;
use crate::scenario::Scenario;

/// Why reports cannot be merged or a report is not the campaign it is
/// said to be.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct MergeError {
    /// The stable name of the reason (module table).
    pub code: &'static str,
    /// Which report (index in the list merged), when one is to blame.
    pub report: Option<usize>,
    /// What is wrong, in words.
    pub message: String,
}

impl MergeError {
    fn new(code: &'static str, report: Option<usize>, message: String) -> MergeError {
        MergeError {
            code,
            report,
            message,
        }
    }

    /// The stable code.
    pub fn code(&self) -> &'static str {
        self.code
    }
}

/// What a merge (or a campaign for a certificate) is told the campaign is:
/// the scenario and plan always; a campaign parameter only when the
/// command line gives it (`None`: taken from the reports, which must then
/// agree with each other).
#[derive(Debug, Clone, PartialEq)]
pub struct Expected {
    /// The scenario's canonical SHA-256.
    pub scenario_sha256: String,
    /// The plan's canonical SHA-256.
    pub plan_sha256: String,
    /// `--seed`.
    pub seed: Option<u64>,
    /// `--cases`.
    pub cases: Option<u32>,
    /// `--adversary`.
    pub adversary: Option<AdversaryKind>,
    /// `--max-shrink-iters`.
    pub max_shrink_iters: Option<u32>,
    /// `--step`: with it, every agent's settings must be those it gives;
    /// without it, those of the default rule but for the step (and the
    /// substep budget that follows from it).
    pub step: Option<f64>,
    /// Every agent of the scenario, in order, simulated as `step` says
    /// (summaries of no case).
    pub agents: Vec<AgentSummary>,
}

impl Expected {
    /// The agents of `scenario` with their tubes in `plan`, and the campaign
    /// parameters given.
    pub fn of(
        scenario: &Scenario,
        plan: &Plan,
        step: Option<f64>,
        seed: Option<u64>,
        cases: Option<u32>,
        adversary: Option<AdversaryKind>,
        max_shrink_iters: Option<u32>,
    ) -> Result<Expected, FalsifyError> {
        let setups = super::setups(scenario, plan, step)?;
        Ok(Expected {
            scenario_sha256: scenario.canonical_sha256(),
            plan_sha256: super::plan_sha256(plan),
            seed,
            cases,
            adversary,
            max_shrink_iters,
            step,
            agents: setups.iter().map(AgentSummary::empty).collect(),
        })
    }

    /// The same, with every parameter the command did not give taken from
    /// `r` (so that other reports must agree with it).
    fn filled_from(&self, r: &CampaignReport) -> Expected {
        let mut e = self.clone();
        e.seed = e.seed.or(Some(r.seed));
        e.cases = e.cases.or(Some(r.cases_per_agent));
        e.adversary = e.adversary.or(Some(r.adversary));
        e.max_shrink_iters = e.max_shrink_iters.or(Some(r.max_shrink_iters));
        if e.step.is_none() {
            for (w, a) in e.agents.iter_mut().zip(&r.agents) {
                w.settings.step = a.settings.step;
                w.settings.max_substeps = a.settings.max_substeps;
            }
            e.step = r.agents.first().map(|a| a.settings.step);
        }
        e
    }
}

/// `given` against `found` of a report: the error if they differ.
fn differs<T: PartialEq + std::fmt::Display>(
    code: &'static str,
    at: Option<usize>,
    what: &str,
    found: T,
    flag: &str,
    given: Option<T>,
) -> Result<(), MergeError> {
    match given {
        Some(g) if g != found => Err(MergeError::new(
            code,
            at,
            format!("{what} {found}, but this command was told {flag} {g}"),
        )),
        _ => Ok(()),
    }
}

/// Checks one report against what it must be (the table's codes but the
/// shard bookkeeping between reports); `at` names it in errors.
pub fn check_report(
    r: &CampaignReport,
    want: &Expected,
    at: Option<usize>,
) -> Result<(), MergeError> {
    let err = |code, m: String| Err(MergeError::new(code, at, m));
    if r.format != REPORT_FORMAT {
        return err(
            "tool-version",
            format!("format {:?}, expected {REPORT_FORMAT:?}", r.format),
        );
    }
    if r.tool != Tool::this() {
        return err(
            "tool-version",
            format!(
                "made by {} {}, this is {} {}",
                crate::term::sanitize(&r.tool.name),
                crate::term::sanitize(&r.tool.version),
                Tool::this().name,
                Tool::this().version
            ),
        );
    }
    // A campaign of another scenario or plan: the report's hash (untrusted
    // text, so sanitised and cut) against the one of the input given.
    for (code, input, got, given) in [
        (
            "scenario-mismatch",
            "scenario",
            &r.scenario_sha256,
            &want.scenario_sha256,
        ),
        ("plan-mismatch", "plan", &r.plan_sha256, &want.plan_sha256),
    ] {
        if got != given {
            return err(
                code,
                format!(
                    "a campaign of another {input} ({input}_sha256 {}, the {input} given hashes to {given})",
                    crate::term::truncate(&crate::term::sanitize(got), 80),
                ),
            );
        }
    }
    differs("seed-mismatch", at, "seed", r.seed, "--seed", want.seed)?;
    differs(
        "cases-mismatch",
        at,
        "cases per agent",
        r.cases_per_agent,
        "--cases",
        want.cases,
    )?;
    differs(
        "adversary-mismatch",
        at,
        "adversary",
        r.adversary.name(),
        "--adversary",
        want.adversary.map(|a| a.name()),
    )?;
    differs(
        "settings-mismatch",
        at,
        "max_shrink_iters",
        r.max_shrink_iters,
        "--max-shrink-iters",
        want.max_shrink_iters,
    )?;
    if r.agents.len() != want.agents.len() {
        return err(
            "agents-mismatch",
            format!(
                "{} agents, the scenario has {}",
                r.agents.len(),
                want.agents.len()
            ),
        );
    }
    for (i, (a, w)) in r.agents.iter().zip(&want.agents).enumerate() {
        let name = crate::term::sanitize(&crate::term::truncate(&a.agent, 80));
        if a.agent != w.agent {
            return err(
                "agents-mismatch",
                format!(
                    "agents[{i}] is {name:?}, the scenario's agent {i} is {:?}",
                    crate::term::sanitize(&w.agent)
                ),
            );
        }
        if a.tube_sha256 != w.tube_sha256 {
            return err(
                "agents-mismatch",
                format!("agent {name}: simulated on a tube other than the plan's"),
            );
        }
        if a.model != w.model || a.kappa != w.kappa || a.disturbance != w.disturbance {
            return err(
                "settings-mismatch",
                format!("agent {name}: model, κ or w̄ other than the scenario's"),
            );
        }
        let mut settings = w.settings;
        if want.step.is_none() {
            // The step (and the substep budget it gives) is the campaign's
            // `--step`, not given to this command.
            settings.step = a.settings.step;
            settings.max_substeps = a.settings.max_substeps;
        }
        if a.settings != settings {
            return err(
                "settings-mismatch",
                format!(
                    "agent {name}: simulated with settings {} other than {} ({})",
                    serde_json::to_string(&a.settings).unwrap_or_default(),
                    serde_json::to_string(&settings).unwrap_or_default(),
                    if want.step.is_some() {
                        "the scenario's with this --step"
                    } else {
                        "the scenario's (and the first report's step)"
                    }
                ),
            );
        }
    }
    check_counts(r, at)?;
    check_counterexamples(r, at)
}

/// Checks a report's counts against its campaign (its shards are in
/// `1..=N`, checked by the caller): each agent ran the cases of its shards
/// (fewer if the campaign stopped at a limit), at most that many failed or
/// stalled, and every case it names is one of them.
fn check_counts(r: &CampaignReport, at: Option<usize>) -> Result<(), MergeError> {
    let (n, cases) = (u64::from(r.shard_count), u64::from(r.cases_per_agent));
    if let Some(&s) = r.shards.iter().find(|&&s| s == 0 || s > r.shard_count) {
        return Err(MergeError::new(
            "shard-out-of-range",
            at,
            format!("shard {s} is not in 1..={}", r.shard_count),
        ));
    }
    let ours = |case: u64| case < cases && n > 0 && r.shards.contains(&((case % n) as u32 + 1));
    // The cases `i < cases` with `i mod n = s − 1`, over the shards.
    let expected: u64 = r
        .shards
        .iter()
        .map(|&s| u64::from(s - 1))
        .filter(|&k| k < cases)
        .map(|k| (cases - k).div_ceil(n))
        .sum();
    for a in &r.agents {
        let agent = crate::term::sanitize(&a.agent);
        let bad = |what: String| {
            Err(MergeError::new(
                "counts",
                at,
                format!("agent {agent}: {what}"),
            ))
        };
        let ran = if r.stopped.is_some() {
            a.cases <= expected
        } else {
            a.cases == expected
        };
        if !ran {
            return bad(format!(
                "{} cases, but shards {:?} of {n} hold {expected} of the {cases} cases per agent",
                a.cases, r.shards
            ));
        }
        if a.failures > a.cases || a.stalled > a.cases {
            return bad(format!(
                "{} failures and {} stalled cases of {} cases",
                a.failures, a.stalled, a.cases
            ));
        }
        if (a.failures > 0) != a.first_failure.is_some() {
            return bad(format!(
                "{} failures, and {} first failure",
                a.failures,
                if a.first_failure.is_some() { "a" } else { "no" }
            ));
        }
        let named = [
            a.worst_case,
            a.worst_settled_case,
            a.first_failure.as_ref().map(|f| f.case),
        ];
        if let Some(c) = named.into_iter().flatten().find(|&c| !ours(c)) {
            return bad(format!(
                "case {c} is not a case of shards {:?} of {n}",
                r.shards
            ));
        }
    }
    if r.totals != Totals::of(r) {
        return Err(MergeError::new(
            "counts",
            at,
            "totals are not the sums over the agents and regressions".into(),
        ));
    }
    Ok(())
}

/// Each embedded counterexample is its agent's first failure on this
/// scenario and plan, and there are at most as many as a report embeds.
fn check_counterexamples(r: &CampaignReport, at: Option<usize>) -> Result<(), MergeError> {
    let bad = |m: String| Err(MergeError::new("counterexample-mismatch", at, m));
    if r.counterexamples().count() > MAX_EMBEDDED_COUNTEREXAMPLES {
        return bad(format!(
            "more than {MAX_EMBEDDED_COUNTEREXAMPLES} embedded counterexamples"
        ));
    }
    for a in &r.agents {
        let Some(cx) = &a.counterexample else {
            continue;
        };
        let first = a.first_failure.as_ref().map(|f| f.case);
        let ours = cx.agent == a.agent
            && Some(cx.case) == first
            && cx.seed == r.seed
            && cx.adversary == r.adversary
            && cx.scenario_sha256 == r.scenario_sha256
            && cx.plan_sha256 == r.plan_sha256
            && cx.tube_sha256 == a.tube_sha256
            && cx.settings == a.settings;
        if !ours {
            return bad(format!(
                "agent {}: the embedded counterexample is not its first failure on this scenario and plan",
                crate::term::sanitize(&a.agent)
            ));
        }
    }
    for g in &r.regressions {
        if let Some(cx) = &g.counterexample {
            if cx.agent != g.agent
                || cx.plan_sha256 != r.plan_sha256
                || cx.scenario_sha256 != r.scenario_sha256
            {
                return bad(format!(
                    "regression {}: its counterexample is not of agent {} on this plan",
                    crate::term::sanitize(&g.file),
                    crate::term::sanitize(&g.agent)
                ));
            }
        }
    }
    Ok(())
}

/// Merges the reports of shards of the campaign `want` (same scenario,
/// plan, tubecert, seed, cases, adversary, settings, shard count and
/// regressions; disjoint shards). The result does not depend on the order
/// of `reports`, and merging all shards gives the unsharded report (up to
/// `shard_count` and `shards`).
pub fn merge(reports: &[CampaignReport], want: &Expected) -> Result<CampaignReport, MergeError> {
    let first = reports
        .first()
        .ok_or_else(|| MergeError::new("no-reports", None, "no reports to merge".into()))?;
    // What the command does not give is the first report's, for all.
    let want = &want.filled_from(first);
    for (i, r) in reports.iter().enumerate() {
        check_report(r, want, Some(i))?;
        if r.shard_count != first.shard_count {
            return Err(MergeError::new(
                "shard-count-mismatch",
                Some(i),
                format!(
                    "shards of {} ({:?}), the first report's are of {}",
                    r.shard_count, r.shards, first.shard_count
                ),
            ));
        }
        if r.regressions != first.regressions {
            return Err(MergeError::new(
                "regressions-mismatch",
                Some(i),
                "its regressions (files or outcomes) differ from the first report's".into(),
            ));
        }
    }
    let mut out = first.clone();
    out.shards.clear();
    for a in &mut out.agents {
        a.cases = 0;
        a.failures = 0;
        a.stalled = 0;
        a.substeps = 0;
        a.worst_margin = None;
        a.worst_margin_time = None;
        a.worst_case = None;
        a.worst_settled_margin = None;
        a.worst_settled_margin_time = None;
        a.worst_settled_case = None;
        a.first_failure = None;
        a.counterexample_file = None;
        a.counterexample = None;
    }
    for (i, r) in reports.iter().enumerate() {
        for &s in &r.shards {
            if out.shards.contains(&s) {
                return Err(MergeError::new(
                    "duplicate-shard",
                    Some(i),
                    format!("shard {s}/{} appears twice", r.shard_count),
                ));
            }
            out.shards.push(s);
        }
        for (m, a) in out.agents.iter_mut().zip(&r.agents) {
            fold(m, a).map_err(|e| MergeError::new("counts", Some(i), e))?;
        }
    }
    out.shards.sort_unstable();
    out.stopped = reports.iter().find_map(|r| r.stopped.clone());
    out.totals = Totals::of(&out);
    Ok(out)
}

/// Adds a shard's summary `a` of an agent into the merged `m` (counts
/// within the campaign's, checked before, so no sum overflows but the
/// substeps, which are counted).
fn fold(m: &mut AgentSummary, a: &AgentSummary) -> Result<(), String> {
    m.cases += a.cases;
    m.failures += a.failures;
    m.stalled += a.stalled;
    m.substeps = m.substeps.checked_add(a.substeps).ok_or_else(|| {
        format!(
            "agent {}: the substep counts overflow",
            crate::term::sanitize(&a.agent)
        )
    })?;
    // Smallest margin; ties go to the lower case index, as in a single run
    // (which scans cases in order).
    let better = |wm: f64, wc: u64, mm: Option<f64>, mc: Option<u64>| match (mm, mc) {
        (Some(mm), Some(mc)) => wm < mm || (wm == mm && wc < mc),
        _ => true,
    };
    if let (Some(wm), Some(wc)) = (a.worst_margin, a.worst_case) {
        if better(wm, wc, m.worst_margin, m.worst_case) {
            m.worst_margin = a.worst_margin;
            m.worst_margin_time = a.worst_margin_time;
            m.worst_case = a.worst_case;
        }
    }
    if let (Some(wm), Some(wc)) = (a.worst_settled_margin, a.worst_settled_case) {
        if better(wm, wc, m.worst_settled_margin, m.worst_settled_case) {
            m.worst_settled_margin = a.worst_settled_margin;
            m.worst_settled_margin_time = a.worst_settled_margin_time;
            m.worst_settled_case = a.worst_settled_case;
        }
    }
    if let Some(f) = &a.first_failure {
        if m.first_failure.as_ref().is_none_or(|g| f.case < g.case) {
            m.first_failure = Some(f.clone());
            m.counterexample_file = a.counterexample_file.clone();
            m.counterexample = a.counterexample.clone();
        }
    }
    Ok(())
}

/// Checks that `r` is the whole campaign `want` describes, as a
/// certificate needs it: a valid report ([`check_report`]) of every shard,
/// not stopped early.
pub fn check_whole(r: &CampaignReport, want: &Expected) -> Result<(), MergeError> {
    check_report(r, want, None)?;
    let mut shards = r.shards.clone();
    shards.sort_unstable();
    shards.dedup();
    if shards.len() != r.shards.len() {
        return Err(MergeError::new(
            "duplicate-shard",
            None,
            format!("shards {:?} name a shard twice", r.shards),
        ));
    }
    if !r.complete() {
        return Err(MergeError::new(
            "incomplete",
            None,
            format!(
                "the campaign is incomplete: shards {:?} of {} (merge every shard's report with falsify --merge)",
                r.shards, r.shard_count
            ),
        ));
    }
    if let Some(why) = &r.stopped {
        return Err(MergeError::new(
            "incomplete",
            None,
            format!(
                "the campaign stopped early ({}): a certificate records a whole campaign",
                crate::term::sanitize(why)
            ),
        ));
    }
    Ok(())
}
