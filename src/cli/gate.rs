//! `tubecert gate SCENARIO... [--plan-dir DIR] (--key KEY | --unsigned)
//! --junit FILE [--github] [--out-dir DIR]`: the CI gate.
//!
//! For every scenario: take its plan from `--plan-dir` (`DIR/<stem>.plan.json`,
//! else `DIR/<stem>.json`; without `--plan-dir` it is planned and the plan
//! written to `OUT/<stem>.plan.json` in a signed run, or when a replay
//! command needs it), check every obligation, take its
//! falsification campaign from `--campaign` (the merged report whose
//! scenario is this one; checked as `certify --campaign` checks it) or run
//! one (re-running the scenario's regressions first), sign the certificate
//! (`OUT/<stem>.cert.json`; with `--attest` also the DSSE attestation
//! `OUT/<stem>.intoto.json`), then verify what was written with the trusted
//! verifier against the signer's public key. Counterexamples are written
//! into the regressions directory, and every falsified agent's message
//! carries the `tubecert falsify … --replay FILE` command.
//!
//! Scenarios whose outputs (`<stem>.cert.json`, …) or `--plan-dir`
//! lookups would be the same file are refused before any work (exit 2).
//!
//! `--unsigned` (pull requests from forks, which get no secrets) runs the
//! same pipeline with a throw-away key and writes no certificate: the JUnit
//! file, the annotations and the exit code are the same as a signed run's.
//!
//! Reports:
//! - `--junit FILE` ([`crate::junit`]): one suite `gate/<scenario>` per
//!   scenario, `file` = the scenario file; one test case per obligation
//!   (`tubecert.gate.<kind>`), per side condition
//!   (`tubecert.gate.side-condition`), per falsified agent
//!   (`tubecert.gate.agent`), plus `plan` (negotiation: a stalemate fails it)
//!   and `certificate` (the written certificate verifies);
//! - `--github`: a GitHub workflow command per failed case on stdout,
//!   `::error file=SCENARIO,line=N,col=C,title=…::message` at the place in
//!   the scenario file the case is about ([`super::annotate`]): the field
//!   of a validation error, the agent (or obstacle) of an obligation, a side
//!   condition or a falsified agent; `::warning` for skipped (undecided)
//!   cases. GitLab and Jenkins read the JUnit file.
//!
//! Exit status, worst over the scenarios (README table): `0` every scenario
//! certified; `1` refuted, falsified, negotiation stalemate, or a written
//! certificate that does not verify; `3` inconclusive; `2` bad input or I/O.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::annotate::{annotation, locate, Anchor};
use super::cases::{certificate_cases, exit_of};
use super::check::Limits;
use super::{keysource, Exit};
use crate::cert::model::CertificateVerdict;
use crate::cert::obligations::TrustedWitnessChecker;
use crate::cert::{keys, sign, verify};
use crate::falsify::report::CampaignReport;
use crate::junit::{Case, JunitArgs, Outcome, Suite};
use crate::output::Outputs;
use crate::pipeline::certify;
use crate::plan::Plan;
use crate::scenario::Scenario;
use crate::term::{errln, outln};

/// Arguments of `gate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario files (TOML or JSON).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Directory of committed plans, `<stem>.plan.json` (or `<stem>.json`) per scenario; without it every scenario is planned.
    #[arg(long, value_name = "DIR")]
    pub plan_dir: Option<PathBuf>,
    /// Secret key (PKCS#8 PEM file, `-` for standard input; default: $TUBECERT_KEY).
    #[arg(long, conflicts_with = "unsigned")]
    pub key: Option<PathBuf>,
    /// No key (pull requests from forks): same checks, a throw-away key, no certificate written.
    #[arg(long)]
    pub unsigned: bool,
    /// Refuse a secret key file that group or others may read.
    #[arg(long)]
    pub strict: bool,
    /// Where certificates (and attestations) are written.
    #[arg(long, value_name = "DIR", default_value = "tubecert-certificates")]
    pub out_dir: PathBuf,
    /// Also write an in-toto / DSSE attestation per certificate (`<stem>.intoto.json`).
    #[arg(long)]
    pub attest: bool,
    /// JUnit output.
    #[command(flatten)]
    pub junit: JunitArgs,
    /// Print GitHub workflow-command annotations (`::error file=…,line=…::`).
    #[arg(long)]
    pub github: bool,
    /// Falsification campaigns already run (`falsify -o` reports, usually
    /// merged shards), each bound into the certificate of the scenario it
    /// ran on (by its scenario hash); scenarios without one run their own.
    #[arg(long, value_name = "MERGED.json", num_args = 1..)]
    pub campaign: Vec<PathBuf>,
    /// Cases, adversary and regressions of the campaigns.
    #[command(flatten)]
    pub falsify: super::falsify::CampaignArgs,
    /// Falsification seed [default: derived from the scenario and plan hashes].
    #[arg(long)]
    pub seed: Option<u64>,
    /// The checker's limits.
    #[command(flatten)]
    pub limits: Limits,
    /// Only the summary line per scenario.
    #[arg(long)]
    pub quiet: bool,
}

fn plan_path(dir: &Path, scenario: &Path) -> Option<PathBuf> {
    let stem = scenario.file_stem()?.to_string_lossy().into_owned();
    [format!("{stem}.plan.json"), format!("{stem}.json")]
        .into_iter()
        .map(|n| dir.join(n))
        .find(|p| p.is_file())
}

/// One scenario's suite, its anchors and its exit code.
struct Gated {
    suite: Suite,
    anchors: Vec<Anchor>,
    exit: Exit,
    summary: String,
    /// The scenario, when it loaded (agents' and obstacles' indices).
    scenario: Option<Scenario>,
}

fn error_suite(path: &Path, subject: &str, kind: &str, message: String) -> Gated {
    let mut g = error_cases(path, subject, kind, vec![(message.clone(), Anchor::File)]);
    g.summary = format!("{}: ERROR: {message}", path.display());
    g
}

/// A suite of errors (`bad-input`), one case per message at its anchor.
fn error_cases(path: &Path, subject: &str, kind: &str, errors: Vec<(String, Anchor)>) -> Gated {
    let mut suite = Suite::new("gate", subject);
    suite.file = Some(path.display().to_string());
    let mut anchors = Vec::new();
    let mut all = Vec::new();
    for (i, (message, anchor)) in errors.into_iter().enumerate() {
        let name = if i == 0 {
            kind.to_string()
        } else {
            format!("{kind}/{}", i + 1)
        };
        suite.cases.push(Case::new(
            "gate",
            kind,
            &name,
            Outcome::Error {
                kind: "bad-input".into(),
                message: message.clone(),
            },
        ));
        anchors.push(anchor);
        all.push(message);
    }
    Gated {
        suite,
        anchors,
        exit: Exit::BadInput,
        summary: format!("{}: ERROR: {}", path.display(), all.join("; ")),
        scenario: None,
    }
}

/// The campaigns given with `--campaign`, read before any work.
struct Campaigns {
    reports: Vec<(PathBuf, CampaignReport)>,
    used: std::cell::RefCell<Vec<bool>>,
}

impl Campaigns {
    /// The campaign of the scenario hashing to `sha256`: none, or the one
    /// (two for one scenario is an error).
    fn of(&self, sha256: &str) -> Result<Option<&(PathBuf, CampaignReport)>, String> {
        let found: Vec<usize> = (0..self.reports.len())
            .filter(|&i| self.reports[i].1.scenario_sha256 == sha256)
            .collect();
        for &i in &found {
            self.used.borrow_mut()[i] = true;
        }
        match found.as_slice() {
            [] => Ok(None),
            [i] => Ok(Some(&self.reports[*i])),
            more => Err(format!(
                "{} campaigns for this scenario: {}",
                more.len(),
                more.iter()
                    .map(|&i| self.reports[i].0.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

fn gate_one(
    args: &Args,
    path: &Path,
    key: &ed25519_dalek::SigningKey,
    campaigns: &Campaigns,
    outputs: &mut Outputs,
) -> anyhow::Result<Gated> {
    let clock = std::time::Instant::now();
    let display = path.display().to_string();
    let scenario: Scenario = match crate::scenario::load(path) {
        Ok(s) => s,
        Err(e) => {
            let issues = e
                .issues()
                .iter()
                .map(|i| (i.to_string(), Anchor::of_issue(i)))
                .collect();
            return Ok(error_cases(path, &display, "scenario", issues));
        }
    };
    // The scenario's suite, failed at stage `stage` for `why`.
    let failed = |stage: &str, why: String| error_suite(path, &scenario.name, stage, why);
    let (plan, plan_file): (Plan, Option<String>) = match &args.plan_dir {
        Some(dir) => {
            let Some(p) = plan_path(dir, path) else {
                let why = format!(
                    "no plan for this scenario in {} (looked for <stem>.plan.json and <stem>.json)",
                    dir.display()
                );
                return Ok(failed("plan", why));
            };
            match Plan::load(&p).map_err(|e| e.to_string()).and_then(|plan| {
                plan.validate_against(&scenario)
                    .map(|()| plan)
                    .map_err(|e| e.to_string())
            }) {
                Ok(plan) => (plan, Some(p.display().to_string())),
                Err(e) => return Ok(failed("plan", format!("{}: {e}", p.display()))),
            }
        }
        None => match crate::pipeline::plan_scenario(
            &scenario,
            &crate::synth::Settings::default(),
            &crate::negotiate::Settings::default(),
        ) {
            Ok(p) => (p, None),
            Err(cause) => {
                let mut g = failed("plan", String::new());
                g.suite.cases[0].outcome = Outcome::Failure {
                    kind: "synthesis-failed".into(),
                    message: format!("planning failed: {cause}"),
                    detail: String::new(),
                };
                g.exit = Exit::Failed;
                g.summary = format!("{}: planning FAILED: {cause}", scenario.name);
                return Ok(g);
            }
        },
    };
    let check = match args.limits.settings() {
        Ok(s) => s,
        Err(e) => return Ok(failed("settings", e)),
    };
    let campaign = match campaigns.of(&scenario.canonical_sha256()) {
        Err(e) => return Ok(failed("campaign", e)),
        Ok(None) => None,
        Ok(Some((file, report))) => {
            let want = crate::falsify::merge::Expected::of(
                &scenario,
                &plan,
                None,
                args.seed,
                args.falsify.cases,
                args.falsify.adversary,
                None,
            );
            let checked = want.map_err(|e| e.to_string()).and_then(|w| {
                crate::falsify::merge::check_whole(report, &w)
                    .map_err(|e| format!("[{}] {e}", e.code()))
            });
            match checked {
                Ok(()) => Some((file.clone(), report.clone())),
                Err(e) => return Ok(failed("campaign", format!("{}: {e}", file.display()))),
            }
        }
    };
    let dir = args.falsify.regressions_dir();
    let kept = match args.falsify.load_regressions(&scenario, campaign.is_some()) {
        Ok(r) => r,
        Err(e) => return Ok(failed("regressions", e.to_string())),
    };
    let campaign_file = campaign.as_ref().map(|(f, _)| f.display().to_string());
    let opts = certify::Options {
        cases: args.falsify.cases_or_default(),
        seed: args.seed,
        adversary: args.falsify.adversary_or_default(),
        check,
        campaign: campaign.map(|(_, r)| r),
        regressions: kept,
    };
    let mut issued = {
        let progress = crate::progress::Progress::start("gate", !args.quiet);
        certify::issue_with(&scenario, &plan, &opts, key, Some(&progress))
            .with_context(|| format!("{display}: issuing the certificate"))?
    };
    if let Some(d) = &dir {
        super::falsify::save_counterexamples(&mut issued.campaign, d, outputs)?;
    }
    let plan_file = match plan_file {
        Some(f) => f,
        None => {
            // The plan planned here, next to its certificate (signed runs),
            // or wherever a replay needs it.
            let out = written_files(args, path).plan;
            let saved = issued
                .campaign
                .agents
                .iter()
                .any(|a| a.counterexample_file.is_some())
                || issued
                    .campaign
                    .regressions
                    .iter()
                    .any(|g| g.counterexample_file.is_some());
            if !args.unsigned || saved {
                if args.unsigned {
                    crate::output::create_dir(&args.out_dir)?;
                    outputs.claim(&format!("the plan of {display}"), &out)?;
                }
                crate::output::write(&out, plan.to_json_string())?;
            }
            out.display().to_string()
        }
    };
    let replays = super::certify::replay_commands(
        &issued.campaign,
        &display,
        Some(plan_file),
        &written_files(args, path).certificate,
    );
    let mut suite = Suite::new("gate", &scenario.name);
    suite.file = Some(display.clone());
    suite.properties.push((
        "scenario_sha256".into(),
        issued.body.scenario.sha256.clone(),
    ));
    suite
        .properties
        .push(("plan_sha256".into(), issued.body.plan.sha256.clone()));
    suite
        .properties
        .push(("verdict".into(), issued.body.verdict.as_str().into()));
    suite.properties.push((
        "falsification_cases".into(),
        issued.body.falsification.cases.to_string(),
    ));
    if let Some(f) = &campaign_file {
        suite.properties.push(("campaign".into(), f.clone()));
    }
    let mut anchors = Vec::new();
    let mut exit = exit_of(issued.body.verdict);
    // Negotiation.
    let stalemate = super::certify::stalemate_text(&plan);
    let plan_case = match &stalemate {
        Some(why) => {
            exit = exit.worst(Exit::Failed);
            let first = plan
                .negotiation
                .as_ref()
                .and_then(|n| n.failure.as_ref())
                .and_then(|f| f.agents.first().cloned());
            anchors.push(first.map_or(Anchor::File, Anchor::Agent));
            Outcome::Failure {
                kind: "stalemate".into(),
                message: format!("negotiation stalemate: {why}"),
                detail: String::new(),
            }
        }
        None => {
            anchors.push(Anchor::File);
            Outcome::Passed
        }
    };
    suite
        .cases
        .push(Case::new("gate", "plan", "plan/negotiation", plan_case));
    for (case, anchor) in certificate_cases("gate", &issued.body, &replays) {
        suite.cases.push(case);
        anchors.push(anchor);
    }
    // The certificate: written (signed mode, no stalemate) and verified.
    let text = sign::to_file_text(&issued.certificate);
    let verified = verify::verify_text(&text, &[key.verifying_key()], &TrustedWitnessChecker);
    let mut written = String::new();
    if !args.unsigned && stalemate.is_none() {
        let files = written_files(args, path);
        crate::output::write(&files.certificate, &text)?;
        written = format!(", certificate {}", files.certificate.display());
        if args.attest {
            let env = crate::cert::attest::envelope(&issued.certificate, key)
                .map_err(|e| anyhow::anyhow!("{display}: attesting: {e}"))?;
            crate::output::write(&files.attestation, env)?;
            written.push_str(&format!(", attestation {}", files.attestation.display()));
        }
    }
    let cert_case = match &verified {
        Ok(v) if v.body.verdict == issued.body.verdict => Outcome::Passed,
        Ok(v) => Outcome::Failure {
            kind: "verify".into(),
            message: format!(
                "the certificate verifies with verdict {} instead of {}",
                v.body.verdict, issued.body.verdict
            ),
            detail: String::new(),
        },
        Err(r) => {
            exit = exit.worst(Exit::Failed);
            Outcome::Failure {
                kind: r.code().into(),
                message: format!("the certificate does not verify: {r}"),
                detail: String::new(),
            }
        }
    };
    suite.cases.push(Case::new(
        "gate",
        "certificate",
        "certificate/verify",
        cert_case,
    ));
    anchors.push(Anchor::File);
    suite.time = clock.elapsed().as_secs_f64();
    let failed = suite.failures();
    let verdict = if stalemate.is_some() {
        "STALEMATE (negotiation failed; no certificate written)".to_string()
    } else {
        match issued.body.verdict {
            CertificateVerdict::Certified if issued.body.falsification.cases == 0 => {
                "certified (the controller was NOT tested: no falsification case ran)".into()
            }
            CertificateVerdict::Certified => "certified".into(),
            v => v.as_str().to_uppercase(),
        }
    };
    let campaign_text = format!(
        ", {}{}",
        crate::words::count(issued.body.falsification.cases, "falsification case"),
        campaign_file.map_or(String::new(), |f| format!(" (campaign {f})"))
    );
    let summary = format!(
        "{}: {verdict}: {}, {failed} failed{campaign_text}{}{written} in {:.2} s",
        scenario.name,
        crate::words::count(suite.cases.len() as u64, "check"),
        if args.unsigned { " (unsigned run)" } else { "" },
        suite.time
    );
    Ok(Gated {
        suite,
        anchors,
        exit,
        summary,
        scenario: Some(scenario),
    })
}

/// The files a run writes for `scenario` in `--out-dir`.
struct Written {
    /// `OUT/<stem>.cert.json` (signed runs).
    certificate: PathBuf,
    /// `OUT/<stem>.intoto.json` (`--attest`).
    attestation: PathBuf,
    /// `OUT/<stem>.plan.json` (a scenario planned here, without `--plan-dir`).
    plan: PathBuf,
}

/// The files a run writes for `scenario`: `OUT/<stem>.cert.json`,
/// `OUT/<stem>.intoto.json` and `OUT/<stem>.plan.json`.
fn written_files(args: &Args, scenario: &Path) -> Written {
    let stem = scenario
        .file_stem()
        .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
    Written {
        certificate: args.out_dir.join(format!("{stem}.cert.json")),
        attestation: args.out_dir.join(format!("{stem}.intoto.json")),
        plan: args.out_dir.join(format!("{stem}.plan.json")),
    }
}

/// Names every input (scenarios, their committed plans, the campaigns, the
/// key file) and claims every output before any work ([`crate::output`]):
/// two scenarios whose certificates (or plans) would have one name, or
/// that would take their plan from one `--plan-dir` file, are refused, as
/// is an output that is an input.
fn claim_outputs(args: &Args) -> anyhow::Result<Outputs> {
    let mut outputs = Outputs::new();
    let mut lookups: Vec<(PathBuf, &PathBuf)> = Vec::new();
    for s in &args.scenarios {
        outputs.input("a scenario", s);
        if let Some(dir) = &args.plan_dir {
            // By stem: scenarios of one stem in two folders share a lookup.
            for p in plan_candidates(dir, s) {
                if let Some((_, other)) = lookups.iter().find(|(q, o)| *q == p && *o != s) {
                    anyhow::bail!(
                        "refusing to gate {} and {} together: both would take their plan from {} (--plan-dir looks plans up by file stem); rename one or gate them in separate runs",
                        other.display(),
                        s.display(),
                        p.display()
                    );
                }
                lookups.push((p, s));
            }
            if let Some(p) = plan_path(dir, s) {
                outputs.input("a plan (--plan-dir)", &p);
            }
        }
    }
    for c in &args.campaign {
        outputs.input("a campaign (--campaign)", c);
    }
    if let Some(k) = &args.key {
        outputs.input("the secret key (--key)", k);
    }
    args.junit.claim(&mut outputs)?;
    if args.unsigned && args.plan_dir.is_none() {
        // The plans an unsigned run may write (it claims them when it does;
        // a signed run claims them below).
        let mut seen: Vec<(PathBuf, &PathBuf)> = Vec::new();
        for s in &args.scenarios {
            let plan = written_files(args, s).plan;
            if let Some((_, other)) = seen.iter().find(|(p, o)| *p == plan && *o != s) {
                anyhow::bail!(
                    "refusing to gate {} and {} together: both would write {} (outputs are named by file stem); rename one or gate them in separate runs",
                    other.display(),
                    s.display(),
                    plan.display()
                );
            }
            seen.push((plan, s));
        }
    }
    if !args.unsigned {
        crate::output::create_dir(&args.out_dir)?;
    }
    for s in &args.scenarios {
        let files = written_files(args, s);
        let name = s.display();
        if !args.unsigned {
            outputs.claim(&format!("the certificate of {name}"), &files.certificate)?;
            if args.attest {
                outputs.claim(&format!("the attestation of {name}"), &files.attestation)?;
            }
            if args.plan_dir.is_none() {
                outputs.claim(&format!("the plan of {name}"), &files.plan)?;
            }
        }
    }
    Ok(outputs)
}

/// The files `--plan-dir` looks at for `scenario` (whether they exist or not).
fn plan_candidates(dir: &Path, scenario: &Path) -> Vec<PathBuf> {
    let stem = scenario
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    vec![
        dir.join(format!("{stem}.plan.json")),
        dir.join(format!("{stem}.json")),
    ]
}

/// Runs the gate.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let mut outputs = claim_outputs(&args)?;
    let mut reports = Vec::new();
    for c in &args.campaign {
        match super::falsify::read_report_file(c) {
            Ok(r) => reports.push((c.clone(), r)),
            Err(e) => return super::refuse(format_args!("tubecert gate: {e}")),
        }
    }
    let campaigns = Campaigns {
        used: std::cell::RefCell::new(vec![false; reports.len()]),
        reports,
    };
    let key = if args.unsigned {
        keys::generate()
    } else {
        match keysource::load(args.key.as_deref(), args.strict) {
            Ok(k) => k,
            Err(e) => {
                return super::refuse(format_args!(
                    "tubecert gate: {e} (or --unsigned for pull requests without a key)"
                ))
            }
        }
    };
    let mut exit = Exit::Ok;
    let mut suites = Vec::new();
    for path in &args.scenarios {
        let g = gate_one(&args, path, &key, &campaigns, &mut outputs)?;
        outln!("{}", g.summary);
        if !args.quiet {
            for c in &g.suite.cases {
                if let Outcome::Failure { message, .. } | Outcome::Error { message, .. } =
                    &c.outcome
                {
                    outln!("  FAILED {} {}: {message}", c.classname, c.name);
                }
            }
        }
        if args.github {
            let text = crate::input::read_text(path, crate::scenario::MAX_SCENARIO_BYTES as u64)
                .unwrap_or_default();
            let syntax = crate::scenario::Syntax::guess(path, &text);
            let file = path.display().to_string();
            for (c, a) in g.suite.cases.iter().zip(&g.anchors) {
                let (level, msg) = match &c.outcome {
                    Outcome::Failure { message, .. } | Outcome::Error { message, .. } => {
                        ("error", message)
                    }
                    Outcome::Skipped { message } => ("warning", message),
                    Outcome::Passed => continue,
                };
                outln!(
                    "{}",
                    annotation(
                        level,
                        &file,
                        locate(&text, syntax, g.scenario.as_ref(), a),
                        &format!("tubecert {}", c.name),
                        msg
                    )
                );
            }
        }
        exit = exit.worst(g.exit);
        suites.push(g.suite);
    }
    args.junit.write(&suites)?;
    for (i, used) in campaigns.used.borrow().iter().enumerate() {
        if !used {
            let (file, r) = &campaigns.reports[i];
            errln!(
                "tubecert gate: {}: a campaign of scenario {:?} (scenario_sha256 {}), which is not gated here",
                file.display(),
                r.scenario,
                r.scenario_sha256
            );
            exit = exit.worst(Exit::BadInput);
        }
    }
    outln!(
        "gate: {}, exit {}",
        crate::words::count(suites.len() as u64, "scenario"),
        exit as u8
    );
    Ok(exit)
}
