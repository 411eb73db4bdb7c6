//! Campaign reports: the JSON format, the human text and JUnit XML. Shard
//! reports are merged by [`super::merge`].
//!
//! ## JSON format (`tubecert falsify --format json` or `-o FILE`, `tubecert-falsify/v2`)
//! One document:
//! ```json
//! { "format": "tubecert-falsify/v2",
//!   "tool": { "name": "tubecert", "version": "0.1.0" },
//!   "totals": { "agents": 3, "cases": 300, "failures": 0, "stalled": 0,
//!               "regressions": 1, "regression_failures": 0 },
//!   "stopped": "time limit reached after 120 of 300 cases (a: 40 cases, b: 40 cases, c: 40 cases)",
//!                (only when stopped early; more than 8 agents: "N agents, LO to HI cases each")
//!   "scenario": "paper-robots-2d", "scenario_sha256": "…", "plan_sha256": "…",
//!   "seed": "0", "cases_per_agent": 100, "adversary": "all",
//!   "shard_count": 1, "shards": [1], "max_shrink_iters": 128,
//!   "regressions": [ { "file": "robot-1-0123456789ab.json", "sha256": "…",
//!                      "agent": "robot-1", "status": "passed", "margin": 0.4 } ],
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
//! - `tool`: the tubecert that ran it (shards of different versions are
//!   not merged: their cases need not be the same);
//! - `seed`: a decimal **string** (a `u64`; canonical JSON numbers are exact
//!   only up to 2^53, and a certificate binds this report by the SHA-256 of
//!   its canonical JSON);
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
//!   lowest such case `{case, t, dim, e}` (`e` null when not finite) — the
//!   case as drawn, before shrinking;
//! - `counterexample`: the **shrunk** first failure, a whole
//!   `tubecert-counterexample/v1` document (replayable as it is), present
//!   only for a failing agent, and only for the first
//!   [`MAX_EMBEDDED_COUNTEREXAMPLES`] failing agents in scenario order whose
//!   document is at most [`MAX_EMBEDDED_BYTES`]; the rule depends on the
//!   counterexamples only, so shards and their merge keep the same ones;
//! - `stalled`: cases whose substep budget ran out (inconclusive);
//! - `counterexample_file`: where the command saved the shrunk first
//!   failure (in the regressions directory, [`super::regressions`]);
//! - `regressions`: the regression files of this scenario re-run before the
//!   campaign, in file-name order, each with its outcome ([`RegressionRecord`]).
//!
//! [`super::merge::merge`] of the reports of all shards of a campaign equals
//! the report of the unsharded campaign field for field, except `shard_count`
//! and `shards` (which say how it was split).

use serde::{Deserialize, Serialize};

use super::adversary::AdversaryKind;
use super::counterexample::{replay_command, seed_text, Counterexample};
use super::{model_name, AgentSetup};
use crate::control::SimSettings;
pub use crate::text::xml_escape;
use crate::words::{decimals, number};

/// The format tag of campaign reports.
pub const REPORT_FORMAT: &str = "tubecert-falsify/v2";

/// The tag of the previous report format (seed a number, no `tool`, no
/// embedded counterexamples), named in the message that refuses it.
pub const REPORT_FORMAT_V1: &str = "tubecert-falsify/v1";

/// Most counterexamples a report embeds (agents first, then regressions).
pub const MAX_EMBEDDED_COUNTEREXAMPLES: usize = 16;

/// Largest counterexample document a report embeds, in bytes of its JSON.
pub const MAX_EMBEDDED_BYTES: usize = 4 * 1024 * 1024;

/// The program that wrote a report (`tool {name, version}`, as certificates
/// record their issuer).
pub use crate::cert::model::Tool;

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
    /// The shrunk counterexample of `first_failure`, when embedded (see
    /// the module documentation for which are).
    #[serde(default, skip_serializing_if = "Option::is_none")]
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

/// The outcome of a regression re-run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RegressionStatus {
    /// Stayed in its tube.
    Passed,
    /// Left its tube again (the campaign is falsified).
    Failed,
    /// Does not apply to this scenario (`reason`): no such agent, or the
    /// case does not fit the agent's model.
    Skipped,
    /// Ended by the time limit, or its substep budget ran out.
    Unfinished,
}

/// One regression file re-run before a campaign ([`super::regressions`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegressionRecord {
    /// Its file name in the scenario's regressions directory.
    pub file: String,
    /// SHA-256 of the file's bytes.
    pub sha256: String,
    /// The agent it is a case of.
    pub agent: String,
    /// What the re-run gave.
    pub status: RegressionStatus,
    /// Why it was skipped or unfinished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Its margin `1 − max |e|` when it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
    /// Where it left the tube (`failed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub violation: Option<FailureSummary>,
    /// Where the command saved its counterexample on this plan (`failed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counterexample_file: Option<String>,
    /// The failing case recorded on this plan (`failed`; embedded as the
    /// agents' counterexamples are).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counterexample: Option<Counterexample>,
}

/// A campaign's (or shard's) summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignReport {
    /// Always [`REPORT_FORMAT`].
    pub format: String,
    /// The program that ran it.
    pub tool: Tool,
    /// Sums over the agents and regressions, first so that a reader sees
    /// them at the top (recomputed when reports are merged).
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
    /// The seed (a decimal string in the file).
    #[serde(with = "seed_text")]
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
    /// The regressions re-run first, in file-name order.
    pub regressions: Vec<RegressionRecord>,
    /// Per agent, in scenario order.
    pub agents: Vec<AgentSummary>,
}

/// `totals`: sums over the agents and regressions of a report.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Totals {
    /// Agents.
    pub agents: u64,
    /// Cases run over all agents (regressions not included).
    pub cases: u64,
    /// Failing cases (regressions not included).
    pub failures: u64,
    /// Stalled cases.
    pub stalled: u64,
    /// Regressions re-run.
    pub regressions: u64,
    /// Regressions that failed again.
    pub regression_failures: u64,
}

impl Totals {
    /// The sums of a report.
    pub fn of(r: &CampaignReport) -> Totals {
        Totals {
            agents: r.agents.len() as u64,
            cases: r.agents.iter().map(|a| a.cases).sum(),
            failures: r.agents.iter().map(|a| a.failures).sum(),
            stalled: r.stalled(),
            regressions: r.regressions.len() as u64,
            regression_failures: r.regression_failures(),
        }
    }
}

impl CampaignReport {
    /// Failing cases, regressions included.
    pub fn failures(&self) -> u64 {
        self.agents.iter().map(|a| a.failures).sum::<u64>() + self.regression_failures()
    }

    /// Regressions that failed again.
    pub fn regression_failures(&self) -> u64 {
        self.regressions
            .iter()
            .filter(|r| r.status == RegressionStatus::Failed)
            .count() as u64
    }

    /// `, F of N regressions failing` when regressions were re-run, else
    /// nothing: the tail of the summary lines.
    pub fn regressions_failing(&self) -> String {
        if self.regressions.is_empty() {
            return String::new();
        }
        format!(
            ", {} of {} failing",
            self.regression_failures(),
            crate::words::count(self.regressions.len() as u64, "regression")
        )
    }

    /// Total stalled cases.
    pub fn stalled(&self) -> u64 {
        self.agents.iter().map(|a| a.stalled).sum()
    }

    /// Whether every shard is included.
    pub fn complete(&self) -> bool {
        self.shards.len() == self.shard_count as usize
    }

    /// The counterexamples it embeds: the agents' (scenario order), then
    /// the failed regressions'.
    pub fn counterexamples(&self) -> impl Iterator<Item = &Counterexample> {
        self.agents
            .iter()
            .filter_map(|a| a.counterexample.as_ref())
            .chain(
                self.regressions
                    .iter()
                    .filter_map(|r| r.counterexample.as_ref()),
            )
    }

    /// Keeps only the counterexamples a report embeds: at most
    /// [`MAX_EMBEDDED_COUNTEREXAMPLES`] (agents in order, then
    /// regressions), each at most [`MAX_EMBEDDED_BYTES`] of JSON.
    pub fn bound_counterexamples(&mut self) {
        let mut kept = 0;
        let slots = self
            .agents
            .iter_mut()
            .map(|a| &mut a.counterexample)
            .chain(self.regressions.iter_mut().map(|r| &mut r.counterexample));
        for slot in slots {
            let keep = slot.as_ref().is_some_and(|cx| {
                kept < MAX_EMBEDDED_COUNTEREXAMPLES
                    && cx.to_json_string().len() <= MAX_EMBEDDED_BYTES
            });
            if keep {
                kept += 1;
            } else {
                *slot = None;
            }
        }
    }
}

/// Reads a campaign report (a `--format json` / `-o` output of
/// `falsify`): strict JSON ([`crate::json::read_strict`]), format
/// [`REPORT_FORMAT`]; a report of the previous format is named as such.
pub fn read_report(text: &str) -> Result<CampaignReport, String> {
    #[derive(Deserialize)]
    struct Tag {
        format: Option<serde_json::Value>,
    }
    crate::json::check_strict(text).map_err(|e| format!("JSON error: {e}"))?;
    let tag = serde_json::from_str::<Tag>(text)
        .ok()
        .and_then(|t| t.format)
        .and_then(|f| f.as_str().map(str::to_string));
    match tag.as_deref() {
        Some(REPORT_FORMAT) => {}
        Some(REPORT_FORMAT_V1) => {
            return Err(format!(
                "a {REPORT_FORMAT_V1} report (an older tubecert): run the campaign again with this one ({REPORT_FORMAT})"
            ))
        }
        Some(other) => {
            return Err(format!(
                "not a campaign report (format {:?}, expected {REPORT_FORMAT:?})",
                crate::term::truncate(other, 80)
            ))
        }
        None => return Err(format!("not a campaign report (no format {REPORT_FORMAT:?})")),
    }
    crate::json::read_strict(text).map_err(|e| match e {
        crate::json::ReadError::Strict(e) => format!("JSON error: {e}"),
        crate::json::ReadError::Typed(e) => format!("{}: {}", e.path(), e.inner()),
    })
}

/// Where a report's files are, for replay commands in messages.
#[derive(Debug, Clone, Copy)]
pub struct Replay<'a> {
    /// The scenario file as the command was given it.
    pub scenario: &'a str,
    /// The plan file.
    pub plan: &'a str,
}

impl Replay<'_> {
    /// The `tubecert falsify … --replay FILE` command for a saved
    /// counterexample.
    pub fn command(&self, file: &str) -> String {
        replay_command(self.scenario, self.plan, file)
    }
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

/// A margin `1 − max |e|` for people: six decimals, or its significant
/// digits when that would print zeros (`1.0e-7`, never `0.000000`).
pub fn margin_text(m: f64) -> String {
    if m != 0.0 && m.abs() < 1e-3 {
        format!("{m:.1e}")
    } else {
        decimals(m, 6)
    }
}

/// A time for people: `t = 0` (the start) or `t = 2.5 s`.
fn at_text(t: f64) -> String {
    if t == 0.0 {
        "at the start (t = 0 s)".into()
    } else {
        format!("at t = {} s", decimals(t, 4))
    }
}

/// The shrunk case of a counterexample, on one line.
pub fn shrunk_text(cx: &Counterexample) -> String {
    let list = |xs: &[f64]| {
        format!(
            "[{}]",
            xs.iter().map(|x| number(*x)).collect::<Vec<_>>().join(", ")
        )
    };
    let mut pieces: Vec<String> = cx
        .program
        .iter()
        .take(4)
        .map(|p| {
            let mode = match &p.mode {
                super::adversary::Mode::Constant(f) => format!("constant {}", list(f)),
                super::adversary::Mode::PushOut => "push-out".into(),
                super::adversary::Mode::Chatter { signs, period } => {
                    format!("chatter {} every {} s", list(signs), number(*period))
                }
            };
            format!("{mode} for {} s", number(p.duration))
        })
        .collect();
    if cx.program.len() > 4 {
        pieces.push(format!("… {} more", cx.program.len() - 4));
    }
    let e = cx
        .violation
        .e
        .map_or("not finite".to_string(), |e| decimals(e, 6));
    format!(
        "initial errors {}{}, disturbance {}; component {} leaves its tube at t = {} s (e = {e})",
        list(&cx.initial_errors),
        if cx.gains.is_empty() {
            String::new()
        } else {
            format!(", gains {}", list(&cx.gains))
        },
        if pieces.is_empty() {
            "none".to_string()
        } else {
            pieces.join(", then ")
        },
        cx.violation.dim,
        decimals(cx.violation.t, 6)
    )
}

/// The report for people: one line per regression re-run, one per agent,
/// then the totals. With `replay`, each saved counterexample's replay command.
pub fn render_human(r: &CampaignReport, replay: Option<&Replay>) -> String {
    let count = |n: u64, word: &str| crate::words::count(n, word);
    let mut out = format!(
        "falsify {}: seed {}, adversary {}, {} per agent, shard{} {} of {}\n",
        r.scenario,
        r.seed,
        r.adversary.name(),
        count(u64::from(r.cases_per_agent), "case"),
        if r.shards.len() == 1 { "" } else { "s" },
        r.shards
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(","),
        r.shard_count
    );
    for g in &r.regressions {
        let what = match g.status {
            RegressionStatus::Passed => format!(
                "passed{}",
                g.margin
                    .map_or(String::new(), |m| format!(" (margin {})", margin_text(m)))
            ),
            RegressionStatus::Failed => match &g.violation {
                Some(v) => format!(
                    "FAILED: component {} left its tube at t = {} s",
                    v.dim,
                    decimals(v.t, 6)
                ),
                None => "FAILED".into(),
            },
            RegressionStatus::Skipped => {
                format!("skipped: {}", g.reason.as_deref().unwrap_or("?"))
            }
            RegressionStatus::Unfinished => {
                format!("unfinished: {}", g.reason.as_deref().unwrap_or("?"))
            }
        };
        out.push_str(&format!("  regression {} ({}): {what}\n", g.file, g.agent));
        push_saved(&mut out, g.counterexample_file.as_deref(), replay);
    }
    for a in &r.agents {
        let worst = match (a.worst_margin, a.worst_margin_time, a.worst_case) {
            (Some(m), Some(t), Some(c)) => {
                format!("worst margin {} {} (case {c})", margin_text(m), at_text(t))
            }
            _ => "no cases".into(),
        };
        let settled = match (
            a.worst_settled_margin,
            a.worst_settled_margin_time,
            a.worst_settled_case,
        ) {
            (Some(m), Some(t), Some(c)) => format!(
                ", after the start transient ({} s) {} {} (case {c})",
                decimals(a.settings.settle_time, 3),
                margin_text(m),
                at_text(t)
            ),
            _ => String::new(),
        };
        out.push_str(&format!(
            "  {}: {}, {}{}, {worst}{settled}; {} {}, κ = {}, w̄ = {}\n",
            a.agent,
            count(a.cases, "case"),
            count(a.failures, "failure"),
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
        if let Some(cx) = &a.counterexample {
            out.push_str(&format!("    shrunk: {}\n", shrunk_text(cx)));
        }
        push_saved(&mut out, a.counterexample_file.as_deref(), replay);
    }
    let verdict = if r.failures() > 0 {
        "FALSIFIED"
    } else if r.stalled() > 0 {
        "INCONCLUSIVE"
    } else if r.stopped.is_some() {
        "INCOMPLETE"
    } else if r.totals.cases == 0 {
        "NOTHING TESTED (no case ran)"
    } else {
        "no violation found"
    };
    if let Some(why) = &r.stopped {
        out.push_str(&format!("stopped early: {why}\n"));
    }
    out.push_str(&format!(
        "{verdict}: {} failing, {} stalled{}\n",
        count(r.totals.failures, "case"),
        r.stalled(),
        r.regressions_failing()
    ));
    out
}

fn push_saved(out: &mut String, file: Option<&str>, replay: Option<&Replay>) {
    if let Some(p) = file {
        out.push_str(&format!("    counterexample saved: {p}\n"));
        if let Some(r) = replay {
            out.push_str(&format!("    replay: {}\n", r.command(p)));
        }
    }
}

/// The replay part of a failure message: `; replay: tubecert falsify …`,
/// or where the counterexample is when no file was saved.
fn replay_text(file: Option<&str>, replay: Option<&Replay>, embedded: bool) -> String {
    match (file, replay) {
        (Some(f), Some(r)) => format!("; replay: {}", r.command(f)),
        (Some(f), None) => format!(" (counterexample {f})"),
        (None, _) if embedded => "; the shrunk counterexample is in the report".into(),
        (None, _) => String::new(),
    }
}

/// The campaign as a JUnit suite `COMMAND/SCENARIO` ([`crate::junit`]):
/// one test case per agent (`tubecert.COMMAND.agent`), failed if any case
/// left the tube (the message carries the shrunk case and its replay
/// command), skipped if cases stalled only; one per regression
/// (`tubecert.COMMAND.regression`); an incomplete merge (`merged`, shards
/// missing) is an extra errored case `campaign/shards`.
pub fn junit_suite(
    command: &str,
    r: &CampaignReport,
    file: Option<&std::path::Path>,
    seconds: f64,
    merged: bool,
    replay: Option<&Replay>,
) -> crate::junit::Suite {
    use crate::junit::{Case, Outcome, Suite};
    let mut suite = Suite::new(command, &r.scenario);
    suite.file = file.map(|f| f.display().to_string());
    suite.time = seconds;
    suite.properties.push(("seed".into(), r.seed.to_string()));
    suite
        .properties
        .push(("adversary".into(), r.adversary.name().into()));
    suite
        .properties
        .push(("cases".into(), r.totals.cases.to_string()));
    for a in &r.agents {
        let outcome = if let Some(f) = &a.first_failure {
            Outcome::Failure {
                kind: "falsified".into(),
                message: format!(
                    "{} of {} left the tube; first: case {} at t = {} s, component {}{}",
                    a.failures,
                    crate::words::count(a.cases, "case"),
                    f.case,
                    number(f.t),
                    f.dim,
                    replay_text(
                        a.counterexample_file.as_deref(),
                        replay,
                        a.counterexample.is_some()
                    )
                ),
                detail: a
                    .counterexample
                    .as_ref()
                    .map(|cx| format!("shrunk: {}", shrunk_text(cx)))
                    .unwrap_or_default(),
            }
        } else if a.stalled > 0 {
            Outcome::Skipped {
                message: format!(
                    "{} ran out of their substep budget",
                    crate::words::count(a.stalled, "case")
                ),
            }
        } else {
            Outcome::Passed
        };
        let mut case = Case::new(command, "agent", &a.agent, outcome);
        case.output = format!(
            "{}, worst margin {} at t = {} s, seed {}, {}",
            crate::words::count(a.cases, "case"),
            opt_num(a.worst_margin),
            opt_num(a.worst_margin_time),
            r.seed,
            settings_text(&a.settings)
        );
        suite.cases.push(case);
    }
    for g in &r.regressions {
        let outcome = match g.status {
            RegressionStatus::Passed => Outcome::Passed,
            RegressionStatus::Failed => Outcome::Failure {
                kind: "falsified".into(),
                message: format!(
                    "regression {} of {} left its tube again{}{}",
                    g.file,
                    g.agent,
                    g.violation.as_ref().map_or(String::new(), |v| format!(
                        " at t = {} s, component {}",
                        number(v.t),
                        v.dim
                    )),
                    replay_text(
                        g.counterexample_file.as_deref(),
                        replay,
                        g.counterexample.is_some()
                    )
                ),
                detail: String::new(),
            },
            RegressionStatus::Skipped | RegressionStatus::Unfinished => Outcome::Skipped {
                message: g.reason.clone().unwrap_or_default(),
            },
        };
        suite.cases.push(Case::new(
            command,
            "regression",
            &format!("regression/{}", g.file),
            outcome,
        ));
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
    crate::words::noun(n, word)
}

/// A number, or `none`.
fn opt_num(x: Option<f64>) -> String {
    x.map_or_else(|| "none".to_string(), number)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_keep_a_significant_digit() {
        assert_eq!(margin_text(1e-7), "1.0e-7");
        assert_eq!(margin_text(4.6e-5), "4.6e-5");
        assert_eq!(margin_text(0.987964), "0.987964");
        assert_eq!(margin_text(0.0), "0.000000");
        assert_eq!(margin_text(-0.25), "-0.250000");
        assert_eq!(at_text(0.0), "at the start (t = 0 s)");
        assert_eq!(at_text(29.48), "at t = 29.4800 s");
    }
}
