//! Campaign summaries: the JSON format, the human text, JUnit XML, and the
//! deterministic merge of shard summaries.
//!
//! ## JSON format (`tubecert falsify --format json`, `tubecert-falsify/v1`)
//! One document on stdout:
//! ```json
//! { "format": "tubecert-falsify/v1",
//!   "totals": { "agents": 3, "cases": 300, "failures": 0, "stalled": 0 },
//!   "stopped": "time limit reached after 120 of 300 cases (a: 40 cases, b: 40 cases, c: 40 cases)",
//!                (only when stopped early; more than 8 agents: "N agents, LO to HI cases each")
//!   "scenario": "paper-robots-2d", "scenario_sha256": "…", "plan_sha256": "…",
//!   "seed": 0, "cases_per_agent": 100, "adversary": "all",
//!   "shard_count": 1, "shards": [1], "max_shrink_iters": 128,
//!   "agents": [
//!     { "agent": "robot-1", "model": "omni", "tube_sha256": "…",
//!       "kappa": 1.0, "disturbance": 0.05,
//!       "settings": { "step": 0.0071, "stiffness": 1.0, "min_step": 1e-18,
//!                     "sample_period": null, "input_bound": null, "max_substeps": 1830000,
//!                     "settle_time": 0.7 },
//!       "cases": 100, "failures": 0, "stalled": 0, "substeps": 2830000,
//!       "worst_margin": 1e-7, "worst_margin_time": 0.0, "worst_case": 17,
//!       "worst_settled_margin": 0.98, "worst_settled_margin_time": 12.5, "worst_settled_case": 3,
//!       "first_failure": null, "counterexample_file": null } ] }
//! ```
//! - `cases`: cases run in the shards listed in `shards` (1-based, of
//!   `shard_count`); case `i` belongs to shard `i mod shard_count + 1`;
//! - `worst_margin`: the smallest `1 − max_t |e(t)|` over the cases (`≤ 0`
//!   for a failure: `1 − |e|` at the violation; `−1.8e308` when `e` was not
//!   finite), at `worst_margin_time` seconds in case `worst_case`; `null` when
//!   no case ran;
//! - `worst_settled_margin`: the same over `t ≥ settings.settle_time`, after
//!   the start transient (cases start as close as `1 − 10⁻⁷` to a wall, so
//!   the overall worst margin is usually the start's);
//! - `failures`: cases with `|e| ≥ 1` at some substep; `first_failure`: the
//!   lowest such case `{case, t, dim, e}` (`e` null when not finite);
//! - `stalled`: cases whose substep budget ran out (inconclusive);
//! - `counterexample_file`: where the shrunk first failure was saved.
//!
//! [`merge`] of the reports of all shards of a campaign equals the report of
//! the unsharded campaign field for field, except `shard_count` and `shards`
//! (which say how it was split).

use serde::{Deserialize, Serialize};

use super::adversary::AdversaryKind;
use super::counterexample::Counterexample;
use super::{model_name, AgentSetup};
use crate::control::SimSettings;
pub use crate::text::xml_escape;
use crate::words::{decimals, number};

/// The format tag of campaign reports.
pub const REPORT_FORMAT: &str = "tubecert-falsify/v1";

/// The first failing case of an agent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureSummary {
    /// Case index (0-based).
    pub case: u64,
    /// Time of the violation (s).
    pub t: f64,
    /// Component.
    pub dim: usize,
    /// Normalised error there (`None` when not finite).
    pub e: Option<f64>,
}

/// One agent's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentSummary {
    /// The agent.
    pub agent: String,
    /// The simulation model.
    pub model: String,
    /// SHA-256 of its tube's canonical JSON.
    pub tube_sha256: String,
    /// κ.
    pub kappa: f64,
    /// `w̄`.
    pub disturbance: f64,
    /// Simulation settings.
    pub settings: SimSettings,
    /// Cases run.
    pub cases: u64,
    /// Cases that left the tube.
    pub failures: u64,
    /// Cases whose substep budget ran out.
    pub stalled: u64,
    /// Accepted RK4 substeps over all cases.
    pub substeps: u64,
    /// Smallest margin `1 − max |e|`.
    pub worst_margin: Option<f64>,
    /// When.
    pub worst_margin_time: Option<f64>,
    /// In which case.
    pub worst_case: Option<u64>,
    /// Smallest margin after the start transient (`t ≥ settings.settle_time`).
    pub worst_settled_margin: Option<f64>,
    /// When.
    pub worst_settled_margin_time: Option<f64>,
    /// In which case.
    pub worst_settled_case: Option<u64>,
    /// The first failing case.
    pub first_failure: Option<FailureSummary>,
    /// Where its counterexample was saved (set by the command line).
    #[serde(default)]
    pub counterexample_file: Option<String>,
    /// The shrunk counterexample of `first_failure` (not part of the JSON
    /// summary; it goes to its own file).
    #[serde(skip)]
    pub counterexample: Option<Counterexample>,
}

impl AgentSummary {
    /// A summary with no case run yet.
    pub fn empty(s: &AgentSetup) -> AgentSummary {
        AgentSummary {
            agent: s.agent.name.clone(),
            model: model_name(&s.agent.dynamics).to_string(),
            tube_sha256: s.tube_sha256.clone(),
            kappa: s.agent.controller.gain,
            disturbance: s.agent.disturbance,
            settings: s.settings,
            cases: 0,
            failures: 0,
            stalled: 0,
            substeps: 0,
            worst_margin: None,
            worst_margin_time: None,
            worst_case: None,
            worst_settled_margin: None,
            worst_settled_margin_time: None,
            worst_settled_case: None,
            first_failure: None,
            counterexample_file: None,
            counterexample: None,
        }
    }
}

/// A campaign's (or shard's) summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignReport {
    /// Always [`REPORT_FORMAT`].
    pub format: String,
    /// Sums over the agents, first so that a reader sees them at the top
    /// (recomputed when reports are merged; optional in older reports).
    #[serde(default)]
    pub totals: Totals,
    /// Why the campaign stopped early (`--time-limit`, `--max-failures`);
    /// absent when every case ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<String>,
    /// Scenario name.
    pub scenario: String,
    /// Scenario canonical SHA-256.
    pub scenario_sha256: String,
    /// Plan canonical SHA-256.
    pub plan_sha256: String,
    /// The seed.
    pub seed: u64,
    /// Cases per agent over all shards.
    pub cases_per_agent: u32,
    /// The adversary.
    pub adversary: AdversaryKind,
    /// Shards the campaign is split into.
    pub shard_count: u32,
    /// The shards (1-based) this report covers, ascending.
    pub shards: Vec<u32>,
    /// Bound on shrinking steps.
    pub max_shrink_iters: u32,
    /// Per agent, in scenario order.
    pub agents: Vec<AgentSummary>,
}

/// `totals`: sums over the agents of a report.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Totals {
    /// Agents.
    pub agents: u64,
    /// Cases run over all agents.
    pub cases: u64,
    /// Failing cases.
    pub failures: u64,
    /// Stalled cases.
    pub stalled: u64,
}

impl Totals {
    /// The sums of a report.
    pub fn of(r: &CampaignReport) -> Totals {
        Totals {
            agents: r.agents.len() as u64,
            cases: r.agents.iter().map(|a| a.cases).sum(),
            failures: r.failures(),
            stalled: r.stalled(),
        }
    }
}

impl CampaignReport {
    /// Total failing cases.
    pub fn failures(&self) -> u64 {
        self.agents.iter().map(|a| a.failures).sum()
    }

    /// Total stalled cases.
    pub fn stalled(&self) -> u64 {
        self.agents.iter().map(|a| a.stalled).sum()
    }

    /// Whether every shard is included.
    pub fn complete(&self) -> bool {
        self.shards.len() == self.shard_count as usize
    }
}

/// Why shard reports cannot be merged.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("cannot merge campaign reports: {0}")]
pub struct MergeError(pub String);

/// Merges the reports of shards of one campaign (same scenario, plan, seed,
/// cases, adversary, shard count, settings; disjoint shards). The result does
/// not depend on the order of `reports`, and merging all shards gives the
/// unsharded report (up to `shard_count` and `shards`).
pub fn merge(reports: &[CampaignReport]) -> Result<CampaignReport, MergeError> {
    let first = reports
        .first()
        .ok_or_else(|| MergeError("no reports".into()))?;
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
    for r in reports {
        let same = r.format == first.format
            && r.scenario_sha256 == first.scenario_sha256
            && r.plan_sha256 == first.plan_sha256
            && r.seed == first.seed
            && r.cases_per_agent == first.cases_per_agent
            && r.adversary == first.adversary
            && r.shard_count == first.shard_count
            && r.max_shrink_iters == first.max_shrink_iters
            && r.agents.len() == first.agents.len();
        if !same {
            return Err(MergeError(
                "reports are from different campaigns (scenario, plan, seed, cases, adversary or shard count differ)"
                    .into(),
            ));
        }
        for &s in &r.shards {
            if s == 0 || s > r.shard_count {
                return Err(MergeError(format!(
                    "shard {s} is not in 1..={}",
                    r.shard_count
                )));
            }
            if out.shards.contains(&s) {
                return Err(MergeError(format!(
                    "shard {s}/{} appears twice",
                    r.shard_count
                )));
            }
            out.shards.push(s);
        }
        check_counts(r)?;
        for (m, a) in out.agents.iter_mut().zip(&r.agents) {
            if a.agent != m.agent || a.tube_sha256 != m.tube_sha256 || a.settings != m.settings {
                return Err(MergeError(format!(
                    "agent {} differs between reports",
                    crate::term::sanitize(&a.agent)
                )));
            }
            // Within the campaign's cases (checked above), so no sum overflows
            // but the substeps, which are counted.
            m.cases += a.cases;
            m.failures += a.failures;
            m.stalled += a.stalled;
            m.substeps = m.substeps.checked_add(a.substeps).ok_or_else(|| {
                MergeError(format!(
                    "agent {}: the substep counts overflow",
                    crate::term::sanitize(&a.agent)
                ))
            })?;
            if let (Some(wm), Some(wc)) = (a.worst_margin, a.worst_case) {
                // Smallest margin; ties go to the lower case index, as in a
                // single run (which scans cases in order).
                let better = match (m.worst_margin, m.worst_case) {
                    (Some(mm), Some(mc)) => wm < mm || (wm == mm && wc < mc),
                    _ => true,
                };
                if better {
                    m.worst_margin = a.worst_margin;
                    m.worst_margin_time = a.worst_margin_time;
                    m.worst_case = a.worst_case;
                }
            }
            if let (Some(wm), Some(wc)) = (a.worst_settled_margin, a.worst_settled_case) {
                let better = match (m.worst_settled_margin, m.worst_settled_case) {
                    (Some(mm), Some(mc)) => wm < mm || (wm == mm && wc < mc),
                    _ => true,
                };
                if better {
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
        }
    }
    out.shards.sort_unstable();
    out.stopped = reports.iter().find_map(|r| r.stopped.clone());
    out.totals = Totals::of(&out);
    Ok(out)
}

/// Checks a report's counts against its campaign (a shard report is a file,
/// not a proof; its shards are in `1..=N`, checked by the caller): each
/// agent ran the cases of its shards (fewer if the campaign stopped at a
/// limit), at most that many failed or stalled, and every case it names is
/// one of them.
fn check_counts(r: &CampaignReport) -> Result<(), MergeError> {
    let (n, cases) = (u64::from(r.shard_count), u64::from(r.cases_per_agent));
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
        let bad = |what: String| Err(MergeError(format!("agent {agent}: {what}")));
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
    Ok(())
}

fn settings_text(s: &SimSettings) -> String {
    let eval = match s.sample_period {
        Some(h) => format!("zero-order hold {} s", number(h)),
        None => "continuous evaluation".into(),
    };
    let sat = match s.input_bound {
        Some(b) => format!("|u| ≤ {}", number(b)),
        None => "unbounded input".into(),
    };
    format!("step {:.3e} s, {eval}, {sat}", s.step)
}

/// The report for people: one line per agent, then the totals.
pub fn render_human(r: &CampaignReport) -> String {
    let mut out = format!(
        "falsify {}: seed {}, adversary {}, {} cases per agent, shard{} {} of {}\n",
        r.scenario,
        r.seed,
        r.adversary.name(),
        r.cases_per_agent,
        if r.shards.len() == 1 { "" } else { "s" },
        r.shards
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(","),
        r.shard_count
    );
    for a in &r.agents {
        let worst = match (a.worst_margin, a.worst_margin_time, a.worst_case) {
            (Some(m), Some(t), Some(c)) => {
                format!(
                    "worst margin {} at t = {} s (case {c})",
                    decimals(m, 6),
                    decimals(t, 4)
                )
            }
            _ => "no cases".into(),
        };
        let settled = match (
            a.worst_settled_margin,
            a.worst_settled_margin_time,
            a.worst_settled_case,
        ) {
            (Some(m), Some(t), Some(c)) => format!(
                ", after the start transient ({} s) {} at t = {} s (case {c})",
                decimals(a.settings.settle_time, 3),
                decimals(m, 6),
                decimals(t, 4)
            ),
            _ => String::new(),
        };
        out.push_str(&format!(
            "  {}: {}, {}{}, {worst}{settled}; {} {}, κ = {}, w̄ = {}\n",
            a.agent,
            crate::words::count(a.cases, "case"),
            crate::words::count(a.failures, "failure"),
            if a.stalled > 0 {
                format!(", {} stalled", a.stalled)
            } else {
                String::new()
            },
            a.model,
            settings_text(&a.settings),
            number(a.kappa),
            number(a.disturbance)
        ));
        if let Some(f) = &a.first_failure {
            let e = f.e.map_or("not finite".to_string(), |e| decimals(e, 6));
            out.push_str(&format!(
                "    first failure: case {}, component {} left its tube at t = {} s (e = {e})\n",
                f.case,
                f.dim,
                decimals(f.t, 6)
            ));
        }
        if let Some(p) = &a.counterexample_file {
            out.push_str(&format!("    counterexample saved: {p}\n"));
        }
    }
    let verdict = if r.failures() > 0 {
        "FALSIFIED"
    } else if r.stalled() > 0 {
        "INCONCLUSIVE"
    } else if r.stopped.is_some() {
        "INCOMPLETE"
    } else {
        "no violation found"
    };
    if let Some(why) = &r.stopped {
        out.push_str(&format!("stopped early: {why}\n"));
    }
    out.push_str(&format!(
        "{verdict}: {} failing, {} stalled\n",
        crate::words::count(r.failures(), "case"),
        r.stalled()
    ));
    out
}

/// The campaign as a JUnit suite `COMMAND/SCENARIO` ([`crate::junit`]):
/// one test case per agent (`tubecert.COMMAND.agent`), failed if any case
/// left the tube, skipped if cases stalled only; an incomplete merge
/// (`merged`, shards missing) is an extra errored case `campaign/shards`.
pub fn junit_suite(
    command: &str,
    r: &CampaignReport,
    file: Option<&std::path::Path>,
    seconds: f64,
    merged: bool,
) -> crate::junit::Suite {
    use crate::junit::{Case, Outcome, Suite};
    let mut suite = Suite::new(command, &r.scenario);
    suite.file = file.map(|f| f.display().to_string());
    suite.time = seconds;
    suite.properties.push(("seed".into(), r.seed.to_string()));
    suite
        .properties
        .push(("adversary".into(), r.adversary.name().into()));
    for a in &r.agents {
        let outcome = if let Some(f) = &a.first_failure {
            Outcome::Failure {
                kind: "falsified".into(),
                message: format!(
                    "{} of {} {} left the tube; first: case {} at t = {} s, component {}{}",
                    a.failures,
                    a.cases,
                    plural(a.cases, "case"),
                    f.case,
                    number(f.t),
                    f.dim,
                    a.counterexample_file
                        .as_ref()
                        .map(|p| format!(" (counterexample {p})"))
                        .unwrap_or_default()
                ),
                detail: String::new(),
            }
        } else if a.stalled > 0 {
            Outcome::Skipped {
                message: format!(
                    "{} {} ran out of their substep budget",
                    a.stalled,
                    plural(a.stalled, "case")
                ),
            }
        } else {
            Outcome::Passed
        };
        let mut case = Case::new(command, "agent", &a.agent, outcome);
        case.output = format!(
            "{} {}, worst margin {} at t = {} s, seed {}, {}",
            a.cases,
            plural(a.cases, "case"),
            opt_num(a.worst_margin),
            opt_num(a.worst_margin_time),
            r.seed,
            settings_text(&a.settings)
        );
        suite.cases.push(case);
    }
    if merged && !r.complete() {
        suite.cases.push(Case::new(
            command,
            "campaign",
            "campaign/shards",
            Outcome::Error {
                kind: "incomplete".into(),
                message: format!(
                    "only shards {:?} of {} were merged",
                    r.shards, r.shard_count
                ),
            },
        ));
    }
    suite
}

/// `word` or `words` for a count.
pub fn plural(n: u64, word: &str) -> String {
    if n == 1 {
        word.to_string()
    } else {
        format!("{word}s")
    }
}

/// A number, or `none`.
fn opt_num(x: Option<f64>) -> String {
    x.map_or_else(|| "none".to_string(), |v| v.to_string())
}
