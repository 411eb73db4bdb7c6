//! `tubecert falsify SCENARIO PLAN.json [--cases N] [--seed S] [--adversary …]
//! [--shard I/N] [--regressions DIR] [--replay FILE] [--merge REPORT...]
//! [--format human|json] [-o REPORT.json] [--junit FILE] [--threads N]`
//!
//! Runs a falsification campaign ([`crate::falsify`]) against the tube
//! controller on every agent of the plan, replays a saved counterexample
//! (`--replay FILE`), or merges the JSON reports of shards (`--merge
//! REPORT...`, deterministic: the same as one unsharded run). `--threads N`
//! (default: all cores) changes only the speed: the report is the same bytes
//! for every count (`tests/campaign_lanes.rs`).
//!
//! - The JSON output (`--format json` on standard output, `-o FILE` to a
//!   file) is the campaign report, whose format is documented in
//!   [`crate::falsify::report`]; `--replay` with `--format json` prints
//!   `{"replay": {...}}` with the re-simulated violation.
//! - Every campaign first re-runs the scenario's regressions
//!   (`--regressions DIR`, default `regressions/`,
//!   [`crate::falsify::regressions`]), and every counterexample it finds —
//!   or a merge's shards embed — is written there, ready to commit (a
//!   `--shard I/N` run's travel in its report: its merge writes them);
//!   `--no-regressions` does neither. Every failure's message carries the
//!   `tubecert falsify … --replay FILE` command that reproduces it.
//! - `--merge` checks what it is told: each of `--cases`, `--seed`,
//!   `--adversary`, `--max-shrink-iters` and `--step` it is given must be
//!   the shards' (what it is not given, the shards must agree on), and the
//!   shards' agents must be the scenario's with the plan's tubes
//!   ([`crate::falsify::merge`], a named error and exit 2 otherwise).
//!
//! Exit codes: 0 no case failed · 1 some case (or regression) left its tube
//! (or a replay reproduced its violation) · 2 bad input · 3 inconclusive (a
//! case ran out of its substep budget, a replay did not reproduce, the
//! campaign was stopped early, or `--merge` was given the reports of only
//! some of the shards: a partial campaign never passes).

use std::path::{Path, PathBuf};

use super::{Exit, Format};
use crate::falsify::adversary::AdversaryKind;
use crate::falsify::counterexample::{self, Counterexample};
use crate::falsify::merge::{self, Expected};
use crate::falsify::regressions;
use crate::falsify::report::{junit_suite, read_report, render_human, CampaignReport, Replay};
use crate::falsify::{self as fz, CampaignConfig, FalsifyError, Shard};
use crate::junit;
use crate::output::Outputs;
use crate::plan::Plan;
use crate::progress::Progress;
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
    /// Cases, adversary and regressions.
    #[command(flatten)]
    pub campaign: CampaignArgs,
    /// Seed of the campaign [default: 0].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Run only shard I of N (1-based): the cases i with i mod N = I − 1.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<Shard>,
    /// Replay a counterexample file instead of running a campaign.
    #[arg(long, value_name = "FILE")]
    pub replay: Option<PathBuf>,
    /// Merge shard reports (`--format json` / `-o` outputs of `--shard I/N`
    /// runs of this scenario, plan and campaign) instead of running a campaign.
    #[arg(long, value_name = "REPORT", num_args = 1.., conflicts_with = "replay")]
    pub merge: Vec<PathBuf>,
    /// Also write the JSON report (of the campaign or the merge) to this file.
    #[arg(short, long, value_name = "FILE", conflicts_with = "replay")]
    pub output: Option<PathBuf>,
    /// Override the simulation step (seconds).
    #[arg(long)]
    pub step: Option<f64>,
    /// Bound on proptest's shrinking steps for a failure [default: 128].
    #[arg(long)]
    pub max_shrink_iters: Option<u32>,
    /// `--format` and `--junit`.
    #[command(flatten)]
    pub results: super::ResultArgs,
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
    /// `--threads N`.
    #[command(flatten)]
    pub threads: super::threads::Threads,
}

/// The campaign flags `falsify`, `certify` and `gate` share (`--seed` is
/// each command's: its default differs).
#[derive(Debug, Clone, clap::Args)]
pub struct CampaignArgs {
    /// Falsification cases per agent, over all shards [default: 100; at most
    /// 1000000000: memory does not grow with it]; with a campaign given
    /// (--merge, --campaign), must be its own.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=i64::from(crate::falsify::MAX_CASES)))]
    pub cases: Option<u32>,
    /// Which adversary generates the disturbances [default: all].
    #[arg(long, value_enum)]
    pub adversary: Option<AdversaryKind>,
    /// The regressions directory: a campaign re-runs its `<scenario>/` files
    /// first, and counterexamples are written there [default: regressions].
    #[arg(long, value_name = "DIR", alias = "save")]
    pub regressions: Option<PathBuf>,
    /// Neither re-run regressions nor write counterexample files.
    #[arg(long, conflicts_with = "regressions")]
    pub no_regressions: bool,
}

impl CampaignArgs {
    /// `--cases`, or the default.
    pub fn cases_or_default(&self) -> u32 {
        self.cases.unwrap_or(fz::DEFAULT_CASES)
    }

    /// `--adversary`, or the default.
    pub fn adversary_or_default(&self) -> AdversaryKind {
        self.adversary.unwrap_or(AdversaryKind::All)
    }

    /// The regressions directory, unless `--no-regressions`.
    pub fn regressions_dir(&self) -> Option<PathBuf> {
        (!self.no_regressions).then(|| {
            self.regressions
                .clone()
                .unwrap_or_else(|| PathBuf::from(regressions::DEFAULT_DIR))
        })
    }

    /// The regressions of `scenario` to re-run, unless a campaign is given.
    pub fn load_regressions(
        &self,
        scenario: &scenario::Scenario,
        given: bool,
    ) -> Result<Vec<regressions::Regression>, FalsifyError> {
        match (self.regressions_dir(), given) {
            (Some(d), false) => regressions::load(&d, scenario),
            _ => Ok(Vec::new()),
        }
    }
}

fn bad(e: impl std::fmt::Display) -> anyhow::Result<Exit> {
    errln!("tubecert falsify: {e}");
    Ok(Exit::BadInput)
}

/// The command's inputs, and its `--junit` and `-o` files claimed among
/// its outputs ([`crate::output`]); counterexample files are claimed as
/// they are saved.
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
    args.results.junit.claim(&mut outputs)?;
    if let Some(o) = &args.output {
        outputs.claim("the report (-o)", o)?;
    }
    Ok(outputs)
}

impl Args {
    fn replay_paths(&self) -> (String, String) {
        (
            self.scenario.display().to_string(),
            self.plan.display().to_string(),
        )
    }
}

/// Runs `falsify` (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    args.threads.run(|| run_on_threads(args))
}

fn run_on_threads(args: Args) -> anyhow::Result<Exit> {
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
        return merge_reports(&args, &sc, &plan, &mut outputs);
    }
    let dir = args.campaign.regressions_dir();
    let kept = match args.campaign.load_regressions(&sc, false) {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    let cfg = CampaignConfig {
        cases: args.campaign.cases_or_default(),
        seed: args.seed.unwrap_or(0),
        adversary: args.campaign.adversary_or_default(),
        shard: args.shard.unwrap_or(Shard::ALL),
        max_shrink_iters: args
            .max_shrink_iters
            .unwrap_or(fz::DEFAULT_MAX_SHRINK_ITERS),
        step: args.step,
        regressions: kept,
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
    let clock = std::time::Instant::now();
    let report = {
        let progress = Progress::start("falsify", !args.quiet);
        progress.phase(
            &format!("campaign {}", sc.name),
            Some(cfg.shard_cases() * sc.agents.len() as u64),
            "case",
        );
        let progress_fn = |done: u64, _total: u64| {
            progress.set_done(done);
            progress.set_failures(limits.failures.load(std::sync::atomic::Ordering::Relaxed));
        };
        fz::run_campaign_limited(&sc, &plan, &cfg, Some(&progress_fn), &limits)
    };
    let mut report = match report {
        Ok(r) => r,
        Err(e) => return bad(e),
    };
    // A shard's counterexamples travel in its report, and its merge writes
    // them: shards run one after another in one checkout would otherwise
    // re-run each other's finds as regressions, and disagree.
    if let (Some(dir), 1) = (&dir, cfg.shard.count) {
        save_counterexamples(&mut report, dir, &mut outputs)?;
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

/// Writes every counterexample of `report` (failed regressions first, then
/// the agents') into the regressions directory `dir`, and records where.
/// A case saved twice in one run (an agent's failure that is a regression
/// failing again) keeps its first file.
pub(crate) fn save_counterexamples(
    report: &mut CampaignReport,
    dir: &Path,
    outputs: &mut Outputs,
) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let mut saved = std::collections::BTreeSet::new();
    let mut save = |cx: &Counterexample| -> anyhow::Result<String> {
        let path = regressions::file_of(dir, cx);
        if !saved.contains(&path) {
            regressions::save(dir, cx, outputs)
                .with_context(|| format!("saving a counterexample under {}", dir.display()))?;
            saved.insert(path.clone());
        }
        Ok(path.display().to_string())
    };
    for g in &mut report.regressions {
        if let Some(cx) = &g.counterexample {
            g.counterexample_file = Some(save(cx)?);
        }
    }
    for a in &mut report.agents {
        if let Some(cx) = &a.counterexample {
            a.counterexample_file = Some(save(cx)?);
        }
    }
    Ok(())
}

/// The exit code of a campaign report: `1` if a case or a regression
/// failed, else `3` if a case stalled, the campaign stopped early, or, for
/// a merge (`merged`), shards are missing, else `0`.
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
    let (s, p) = args.replay_paths();
    let replay = Replay {
        scenario: &s,
        plan: &p,
    };
    let json = || -> anyhow::Result<String> { Ok(serde_json::to_string_pretty(report)? + "\n") };
    if let Some(o) = &args.output {
        crate::output::write(o, json()?)?;
    }
    match args.results.format {
        Format::Human => {
            if !args.quiet || report.failures() > 0 {
                out!("{}", render_human(report, Some(&replay)));
            }
            if report.totals.cases == 0 && report.stopped.is_none() && !args.quiet {
                outln!(
                    "note: no case ran (--cases {}{}): the controller was not tested",
                    report.cases_per_agent,
                    if report.complete() || merged {
                        String::new()
                    } else {
                        format!(", shard {:?} of {}", report.shards, report.shard_count)
                    }
                );
            }
        }
        Format::Json => out!("{}", json()?),
    }
    args.results.junit.write(&[junit_suite(
        "falsify",
        report,
        Some(&args.scenario),
        seconds,
        merged,
        Some(&replay),
    )])?;
    Ok(exit_of(report, merged))
}

/// Reads a campaign report file (`--merge`, `certify --campaign`, `gate
/// --campaign`); the error names the file.
pub(crate) fn read_report_file(path: &Path) -> Result<CampaignReport, String> {
    let text = crate::input::read_text(path, crate::json::MAX_JSON_BYTES as u64)
        .map_err(|e| e.to_string())?;
    read_report(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads the campaign report `path` (`certify --campaign`) and checks that
/// it is the whole campaign of `scenario` and `plan`, with the `--seed`,
/// `--cases` and `--adversary` given ([`merge::check_whole`]); the error
/// names the file and the reason's code.
pub(crate) fn load_campaign(
    path: &Path,
    scenario: &scenario::Scenario,
    plan: &Plan,
    seed: Option<u64>,
    cases: Option<u32>,
    adversary: Option<AdversaryKind>,
) -> Result<CampaignReport, String> {
    let r = read_report_file(path)?;
    let want = Expected::of(scenario, plan, None, seed, cases, adversary, None)
        .map_err(|e| e.to_string())?;
    merge::check_whole(&r, &want).map_err(|e| format!("{}: [{}] {e}", path.display(), e.code()))?;
    Ok(r)
}

/// `--merge`: reads shard reports, checks each against the campaign the
/// command describes and the others ([`merge::merge`]), merges them and
/// reports like a campaign (exit 1 if any merged case failed); the
/// embedded counterexamples are written into the regressions directory.
fn merge_reports(
    args: &Args,
    sc: &scenario::Scenario,
    plan: &Plan,
    outputs: &mut Outputs,
) -> anyhow::Result<Exit> {
    let clock = std::time::Instant::now();
    if args.shard.is_some() || args.time_limit.is_some() || args.max_failures.is_some() {
        return bad("--merge takes no --shard, --time-limit or --max-failures: it runs no case");
    }
    let want = match Expected::of(
        sc,
        plan,
        args.step,
        args.seed,
        args.campaign.cases,
        args.campaign.adversary,
        args.max_shrink_iters,
    ) {
        Ok(w) => w,
        Err(e) => return bad(e),
    };
    let mut reports = Vec::with_capacity(args.merge.len());
    for path in &args.merge {
        match read_report_file(path) {
            Ok(r) => reports.push(r),
            Err(e) => return bad(e),
        }
    }
    let mut m = match merge::merge(&reports, &want) {
        Ok(m) => m,
        Err(e) => {
            let file = e
                .report
                .and_then(|i| args.merge.get(i))
                .map_or(String::new(), |p| format!("{}: ", p.display()));
            return bad(format!(
                "cannot merge campaign reports [{}]: {file}{e}",
                e.code()
            ));
        }
    };
    if let Some(dir) = args.campaign.regressions_dir() {
        save_counterexamples(&mut m, &dir, outputs)?;
    }
    if !m.complete() {
        // Always said, even with --quiet: the exit code is not 0.
        errln!(
            "tubecert falsify: merged shards {:?} of {}: the campaign is incomplete (exit 3 unless a case failed)",
            m.shards,
            m.shard_count
        );
    }
    output(args, &m, clock.elapsed().as_secs_f64(), true)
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
    match args.results.format {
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
    args.results.junit.write(&[suite])?;
    Ok(match (v.is_some(), out.reproduced) {
        (true, _) => Exit::Failed,
        (false, _) => Exit::Inconclusive,
    })
}
