//! `tubecert falsify SCENARIO PLAN.json [--cases N] [--seed S] [--adversary …]
//! [--shard I/N] [--save DIR] [--replay FILE] [--format human|json] [--junit FILE]`
//!
//! Runs a falsification campaign ([`crate::falsify`]) against the tube
//! controller on every agent of the plan, replays a saved counterexample
//! (`--replay FILE`), or merges the JSON reports of shards (`--merge
//! REPORT...`, deterministic: the same as one unsharded run).
//! The JSON output is the campaign report, whose format is documented in
//! [`crate::falsify::report`]; `--replay` with `--format json` prints
//! `{"replay": {...}}` with the re-simulated violation.
//!
//! Exit codes: 0 no case failed · 1 some case left its tube (or a replay
//! reproduced its violation) · 2 bad input · 3 inconclusive (a case ran out of
//! its substep budget, a replay did not reproduce, or `--merge` was given
//! the reports of only some of the shards: a partial campaign never passes).

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::Ordering;

use anyhow::Context;

use super::{Exit, Format};
use crate::falsify::adversary::AdversaryKind;
use crate::falsify::counterexample::{self, Counterexample};
use crate::falsify::report::{junit_suite, render_human, CampaignReport};
use crate::falsify::{self as fz, CampaignConfig, Shard};
use crate::junit::{self, JunitArgs};
use crate::output::Outputs;
use crate::plan::Plan;
use crate::scenario;
use crate::term::{errln, out, outln};
use crate::words::number;

/// Arguments of `falsify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML or JSON).
    pub scenario: PathBuf,
    /// Plan file (JSON).
    pub plan: PathBuf,
    /// Cases per agent (over all shards; at most 1000000000: memory does not grow with it).
    #[arg(long, default_value_t = fz::DEFAULT_CASES, value_parser = clap::value_parser!(u32).range(0..=i64::from(crate::falsify::MAX_CASES)))]
    pub cases: u32,
    /// Seed of the campaign.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Which adversary generates the disturbances.
    #[arg(long, value_enum, default_value_t = AdversaryKind::All)]
    pub adversary: AdversaryKind,
    /// Run only shard I of N (1-based): the cases i with i mod N = I − 1.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Directory for counterexample files [default: tubecert-counterexamples].
    #[arg(long, value_name = "DIR")]
    pub save: Option<PathBuf>,
    /// Replay a counterexample file instead of running a campaign.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Merge shard reports (`--format json` outputs of `--shard I/N` runs for
    /// this scenario and plan) instead of running a campaign.
    #[arg(long, value_name = "REPORT", num_args = 1.., conflicts_with = "replay")]
    pub merge: Vec<PathBuf>,
    /// Override the simulation step (seconds).
    #[arg(long)]
    pub step: Option<f64>,
    /// Bound on proptest's shrinking steps for a failure.
    #[arg(long, default_value_t = fz::DEFAULT_MAX_SHRINK_ITERS)]
    pub max_shrink_iters: u32,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// JUnit output.
    #[command(flatten)]
    pub junit: JunitArgs,
    /// No progress and no human summary.
    #[arg(long)]
    pub quiet: bool,
    /// Stop after this many seconds: no new case starts and a running one
    /// ends unfinished (not counted); the report says how many cases each
    /// agent got; exit 3 (incomplete) unless a case failed (exit 1).
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Start no new case once this many cases have failed.
    #[arg(long, value_name = "N")]
    pub max_failures: Option<u64>,
}

fn bad(e: impl std::fmt::Display) -> anyhow::Result<Exit> {
    errln!("tubecert falsify: {e}");
    Ok(Exit::BadInput)
}

/// The command's inputs, and its `--junit` file claimed among its outputs
/// ([`crate::output`]); counterexample files are claimed as they are saved.
fn outputs_of(args: &Args) -> Result<Outputs, crate::output::OutputError> {
    let mut outputs = Outputs::new();
    outputs
        .input("the scenario", &args.scenario)
        .input("the plan", &args.plan);
    if let Some(r) = &args.replay {
        outputs.input("the counterexample (--replay)", r);
    }
    for m in &args.merge {
        outputs.input("a shard report (--merge)", m);
    }
    args.junit.claim(&mut outputs)?;
    Ok(outputs)
}

/// Runs `falsify`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let mut outputs = outputs_of(&args)?;
    let sc = match scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => return bad(format!("{}: {e}", args.scenario.display())),
    };
    let plan = match Plan::load(&args.plan) {
        Ok(p) => p,
        Err(e) => return bad(format!("{}: {e}", args.plan.display())),
    };
    if let Some(path) = &args.replay {
        return replay(&args, &sc, &plan, path);
    }
    if !args.merge.is_empty() {
        return merge_reports(&args, &sc, &plan);
    }
    let cfg = CampaignConfig {
        cases: args.cases,
        seed: args.seed,
        adversary: args.adversary,
        shard: args.shard.unwrap_or(Shard::ALL),
        max_shrink_iters: args.max_shrink_iters,
        step: args.step,
    };
    let limits = fz::Limits {
        deadline: match args.time_limit {
            Some(t) if t.is_finite() && t >= 0.0 => {
                Some(std::time::Instant::now() + std::time::Duration::from_secs_f64(t.min(1e9)))
            }
            Some(_) => return bad("--time-limit must be a non-negative number of seconds"),
            None => None,
        },
        max_failures: args.max_failures,
        ..fz::Limits::default()
    };
    let progress = Progress::new(std::io::stderr().is_terminal(), &limits);
    let progress_fn = |done: u64, total: u64| progress.update(done, total);
    let progress_ref: Option<&(dyn Fn(u64, u64) + Sync)> =
        if args.quiet { None } else { Some(&progress_fn) };
    let clock = std::time::Instant::now();
    let mut report = match fz::run_campaign_limited(&sc, &plan, &cfg, progress_ref, &limits) {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    let dir = args
        .save
        .clone()
        .unwrap_or_else(|| PathBuf::from(counterexample::DEFAULT_DIR));
    for a in &mut report.agents {
        if let Some(cx) = &a.counterexample {
            let path = cx
                .save(&dir, &mut outputs)
                .with_context(|| format!("saving a counterexample under {}", dir.display()))?;
            a.counterexample_file = Some(path.display().to_string());
        }
    }
    if let Some(why) = &report.stopped {
        // Always said, even with --quiet: the exit code is not 0.
        errln!(
            "tubecert falsify: stopped early: {why}; the campaign is incomplete: exit {}",
            if report.failures() > 0 {
                "1 (a case failed)"
            } else {
                "3 (inconclusive: not every case ran)"
            }
        );
    }
    output(&args, &report, clock.elapsed().as_secs_f64(), false)
}

/// Progress lines on standard error: on a terminal one line rewritten at
/// most 10 times a second; elsewhere (CI logs) a new line at most every
/// [`Progress::LOG_INTERVAL`] and at the end. Each says the cases done, the
/// failures so far, the elapsed time and an estimate of the time left.
struct Progress<'a> {
    terminal: bool,
    start: std::time::Instant,
    last: std::sync::Mutex<Option<std::time::Instant>>,
    limits: &'a fz::Limits,
}

impl<'a> Progress<'a> {
    /// Between two lines in a log.
    const LOG_INTERVAL: std::time::Duration = std::time::Duration::from_secs(5);

    fn new(terminal: bool, limits: &'a fz::Limits) -> Progress<'a> {
        Progress {
            terminal,
            start: std::time::Instant::now(),
            last: std::sync::Mutex::new(None),
            limits,
        }
    }

    fn update(&self, done: u64, total: u64) {
        let interval = if self.terminal {
            std::time::Duration::from_millis(100)
        } else {
            Self::LOG_INTERVAL
        };
        let now = std::time::Instant::now();
        let end = done == total;
        {
            let Ok(mut last) = self.last.try_lock() else {
                if !end {
                    return;
                }
                return self.print(done, total, now, end);
            };
            if !end && last.is_some_and(|l| now - l < interval) {
                return;
            }
            if !end && last.is_none() && now - self.start < interval && !self.terminal {
                return;
            }
            *last = Some(now);
        }
        self.print(done, total, now, end);
    }

    fn print(&self, done: u64, total: u64, now: std::time::Instant, end: bool) {
        let elapsed = (now - self.start).as_secs_f64();
        let left = if done > 0 {
            elapsed * (total - done) as f64 / done as f64
        } else {
            0.0
        };
        let failures = self.limits.failures.load(Ordering::Relaxed);
        let line = format!(
            "falsify: {done}/{total} cases ({}%), {}, {elapsed:.1} s elapsed, about {left:.1} s left",
            done * 100 / total.max(1),
            crate::words::count(failures, "failure")
        );
        let mut err = std::io::stderr().lock();
        let _ = if self.terminal {
            write!(err, "\r{line}")
        } else {
            writeln!(err, "{line}")
        };
        if self.terminal && end {
            let _ = writeln!(err);
        }
    }
}

/// The exit code of a campaign report: `1` if a case failed, else `3` if a
/// case stalled, the campaign stopped early, or, for a merge (`merged`),
/// shards are missing, else `0`.
/// (A single `--shard I/N` run is complete for what it was asked.)
pub fn exit_of(report: &CampaignReport, merged: bool) -> Exit {
    if report.failures() > 0 {
        Exit::Failed
    } else if report.stalled() > 0 || report.stopped.is_some() || (merged && !report.complete()) {
        Exit::Inconclusive
    } else {
        Exit::Ok
    }
}

fn output(
    args: &Args,
    report: &CampaignReport,
    seconds: f64,
    merged: bool,
) -> anyhow::Result<Exit> {
    match args.format {
        Format::Human => {
            if !args.quiet || report.failures() > 0 {
                out!("{}", render_human(report));
            }
        }
        Format::Json => println!("{}", serde_json::to_string_pretty(report)?),
    }
    args.junit.write(&[junit_suite(
        "falsify",
        report,
        Some(&args.scenario),
        seconds,
        merged,
    )])?;
    Ok(exit_of(report, merged))
}

/// `--merge`: reads shard reports, checks they belong to this scenario and
/// plan, merges them ([`crate::falsify::report::merge`]) and reports like a
/// campaign (exit 1 if any merged case failed).
fn merge_reports(args: &Args, sc: &scenario::Scenario, plan: &Plan) -> anyhow::Result<Exit> {
    let clock = std::time::Instant::now();
    let mut reports = Vec::with_capacity(args.merge.len());
    let (sh, ph) = (sc.canonical_sha256(), fz::plan_sha256(plan));
    for path in &args.merge {
        let text = match crate::input::read_text(path, crate::json::MAX_JSON_BYTES as u64) {
            Ok(t) => t,
            Err(e) => return bad(e.to_string()),
        };
        let r: CampaignReport = match crate::json::read_strict(&text) {
            Ok(r) => r,
            Err(crate::json::ReadError::Strict(e)) => {
                return bad(format!("{}: JSON error: {e}", path.display()))
            }
            Err(crate::json::ReadError::Typed(e)) => {
                return bad(format!("{}: {}: {}", path.display(), e.path(), e.inner()))
            }
        };
        if r.format != crate::falsify::report::REPORT_FORMAT {
            return bad(format!(
                "{}: not a campaign report (format {:?})",
                path.display(),
                r.format
            ));
        }
        if r.scenario_sha256 != sh || r.plan_sha256 != ph {
            return bad(format!(
                "{}: a report for another scenario or plan",
                path.display()
            ));
        }
        reports.push(r);
    }
    match crate::falsify::report::merge(&reports) {
        Ok(m) => {
            if !m.complete() {
                // Always said, even with --quiet: the exit code is not 0.
                errln!(
                    "tubecert falsify: merged shards {:?} of {}: the campaign is incomplete (exit 3 unless a case failed)",
                    m.shards, m.shard_count
                );
            }
            output(args, &m, clock.elapsed().as_secs_f64(), true)
        }
        Err(e) => bad(e),
    }
}

fn replay(
    args: &Args,
    sc: &scenario::Scenario,
    plan: &Plan,
    path: &std::path::Path,
) -> anyhow::Result<Exit> {
    let cx = match Counterexample::load(path) {
        Ok(c) => c,
        Err(e) => return bad(format!("{}: {e}", path.display())),
    };
    let out = match counterexample::replay(sc, plan, &cx) {
        Ok(o) => o,
        Err(e) => return bad(format!("{}: {e}", path.display())),
    };
    let v = out.result.violation;
    match args.format {
        Format::Human => {
            match v {
                Some(v) => outln!(
                    "replay {}: agent {} left its tube at t = {} s, component {}, e = {} ({})",
                    path.display(),
                    cx.agent,
                    number(v.t),
                    v.dim,
                    number(v.e),
                    if out.reproduced {
                        "reproduced: same time and component as recorded"
                    } else {
                        "differs from the recorded violation"
                    }
                ),
                None => outln!(
                    "replay {}: agent {} stayed in its tube (worst margin {}): the recorded violation at t = {} s was NOT reproduced",
                    path.display(),
                    cx.agent,
                    number(out.result.margin()),
                    number(cx.violation.t)
                ),
            }
        }
        Format::Json => {
            let j = serde_json::json!({ "format": "tubecert-replay/v1", "replay": {
                "file": path.display().to_string(),
                "agent": cx.agent,
                "reproduced": out.result.violation.is_some() && out.reproduced,
                "recorded": cx.violation,
                "violation": v.map(|v| serde_json::json!({"t": v.t, "dim": v.dim, "e": fz::finite(v.e)})),
                "margin": out.result.margin(),
                "substeps": out.result.substeps,
            }});
            println!("{}", serde_json::to_string_pretty(&j)?);
        }
    }
    let outcome = match v {
        Some(v) => junit::Outcome::Failure {
            kind: "falsified".into(),
            message: format!(
                "left its tube at t = {} s, component {}",
                number(v.t),
                v.dim
            ),
            detail: String::new(),
        },
        None => junit::Outcome::Skipped {
            message: "the recorded violation was not reproduced".into(),
        },
    };
    let mut suite = junit::Suite::new("falsify", &sc.name);
    suite.file = Some(args.scenario.display().to_string());
    suite
        .cases
        .push(junit::Case::new("falsify", "replay", &cx.agent, outcome));
    args.junit.write(&[suite])?;
    Ok(match (v.is_some(), out.reproduced) {
        (true, _) => Exit::Failed,
        (false, _) => Exit::Inconclusive,
    })
}
