//! `tubecert gate SCENARIO... [--plan-dir DIR] (--key KEY | --unsigned)
//! --junit FILE [--github] [--out-dir DIR]`: the CI gate.
//!
//! For every scenario: take its plan from `--plan-dir` (`DIR/<stem>.plan.json`,
//! else `DIR/<stem>.json`; without `--plan-dir` it is planned), check every
//! obligation, run the falsification campaign, sign the certificate
//! (`OUT/<stem>.cert.json`; with `--attest` also the DSSE attestation
//! `OUT/<stem>.intoto.json`), then verify what was written with the trusted
//! verifier against the signer's public key.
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
//!   `::error file=SCENARIO,line=N,title=…::message` with `N` the line of
//!   the agent (or obstacle) the case is about; `::warning` for skipped
//!   (undecided) cases. GitLab and Jenkins read the JUnit file.
//!
//! Exit status, worst over the scenarios (README table): `0` every scenario
//! certified; `1` refuted, falsified, negotiation stalemate, or a written
//! certificate that does not verify; `3` inconclusive; `2` bad input or I/O.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde_json::Value;

use super::check::Limits;
use super::{keysource, Exit};
use crate::cert::model::{CertificateBody, CertificateVerdict, ObligationVerdict};
use crate::cert::obligations::TrustedWitnessChecker;
use crate::cert::{keys, sign, verify};
use crate::falsify::adversary::AdversaryKind;
use crate::junit::{Case, JunitArgs, Outcome, Suite};
use crate::pipeline::certify;
use crate::plan::{NegotiationStatus, Plan};
use crate::scenario::Scenario;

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
    /// Falsification cases per agent.
    #[arg(long, default_value_t = crate::falsify::DEFAULT_CASES)]
    pub cases: u32,
    /// Falsification seed (default: derived from the scenario and plan hashes).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Falsification adversary.
    #[arg(long, value_enum, default_value_t = AdversaryKind::All)]
    pub adversary: AdversaryKind,
    /// The checker's limits.
    #[command(flatten)]
    pub limits: Limits,
    /// Only the summary line per scenario.
    #[arg(long)]
    pub quiet: bool,
}

/// What a test case is about, for the annotation's line.
#[derive(Debug, Clone, PartialEq)]
pub enum Anchor {
    /// The file as a whole.
    File,
    /// An agent, by name.
    Agent(String),
    /// An obstacle, by name.
    Obstacle(String),
}

/// The test cases of a certificate body: one per obligation, per side
/// condition and per agent of the campaign, each with its anchor.
pub fn certificate_cases(command: &str, body: &CertificateBody) -> Vec<(Case, Anchor)> {
    let mut out = Vec::new();
    for o in &body.obligations {
        let outcome = match o.verdict {
            ObligationVerdict::Certified => Outcome::Passed,
            v => {
                let name = match v {
                    ObligationVerdict::Refuted => "refuted",
                    _ => "inconclusive",
                };
                Outcome::Failure {
                    kind: name.into(),
                    message: obligation_message(&o.id, name, &o.detail),
                    detail: serde_json::to_string_pretty(&o.detail).unwrap_or_default(),
                }
            }
        };
        let anchor = match (o.kind.as_str(), o.id.rsplit('/').next()) {
            ("obstacle", Some(obstacle)) => Anchor::Obstacle(obstacle.to_string()),
            _ => o
                .agents
                .first()
                .map_or(Anchor::File, |a| Anchor::Agent(a.clone())),
        };
        out.push((Case::new(command, &o.kind, &o.id, outcome), anchor));
    }
    for s in &body.side_conditions {
        let agent = s.get("agent").and_then(Value::as_str).unwrap_or("?");
        for what in ["input", "sampling"] {
            let Some(c) = s.get(what) else { continue };
            let status = c.get("status").and_then(Value::as_str).unwrap_or("?");
            let text = format!(
                "{what} side condition of {agent}: {status} ({})",
                compact(c)
            );
            let outcome = match status {
                "holds" => Outcome::Passed,
                "undecided" => Outcome::Skipped {
                    message: text.clone(),
                },
                _ => Outcome::Failure {
                    kind: "side-condition-fails".into(),
                    message: text.clone(),
                    detail: String::new(),
                },
            };
            let mut case = Case::new(
                command,
                "side-condition",
                &format!("side/{agent}/{what}"),
                outcome,
            );
            case.output = text;
            out.push((case, Anchor::Agent(agent.to_string())));
        }
    }
    for a in &body.falsification.agents {
        let agent = a.get("agent").and_then(Value::as_str).unwrap_or("?");
        let num = |k: &str| a.get(k).and_then(Value::as_u64).unwrap_or(0);
        let (cases, failures, stalled) = (num("cases"), num("failures"), num("stalled"));
        let plural = crate::falsify::report::plural;
        let outcome = if failures > 0 {
            let first = a.get("first_failure").cloned().unwrap_or(Value::Null);
            Outcome::Failure {
                kind: "falsified".into(),
                message: format!(
                    "{agent}: {failures} of {cases} {} left the tube; first: case {} at t = {} s",
                    plural(cases, "case"),
                    first.get("case").map_or("?".into(), Value::to_string),
                    first.get("t").map_or("?".into(), Value::to_string),
                ),
                detail: String::new(),
            }
        } else if stalled > 0 {
            Outcome::Skipped {
                message: format!(
                    "{agent}: {stalled} {} ran out of their substep budget",
                    plural(stalled, "case")
                ),
            }
        } else {
            Outcome::Passed
        };
        let mut case = Case::new(command, "agent", agent, outcome);
        case.output = format!(
            "{cases} {}, worst settled margin {}",
            plural(cases, "case"),
            a.get("worst_settled_margin")
                .map_or("none".into(), |v| match v {
                    Value::Null => "none".into(),
                    v => v.to_string(),
                })
        );
        out.push((case, Anchor::Agent(agent.to_string())));
    }
    out
}

/// JSON on one line, for messages.
fn compact(v: &Value) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// `ID: VERDICT: at t = … s: reason` from a certificate's detail record.
fn obligation_message(id: &str, verdict: &str, detail: &Value) -> String {
    let mut m = format!("{id}: {verdict}");
    let detail = detail
        .get("counterexample")
        .or_else(|| detail.get("unresolved"))
        .unwrap_or(detail);
    if let Some(t) = detail.get("time") {
        m.push_str(&format!(" at t = {t} s"));
    }
    if let Some(r) = detail.get("reason").and_then(Value::as_str) {
        m.push_str(&format!(": {r}"));
    }
    if let (Some(t0), Some(t1)) = (detail.get("t0"), detail.get("t1")) {
        m.push_str(&format!(": window [{t0}, {t1}] s not decided"));
    }
    m
}

/// The 1-based line of the agent or obstacle named `name` in a scenario
/// text (TOML `name = "…"` or JSON `"name": "…"`), preferring one inside
/// the matching `agents` / `obstacles` section; `1` if not found.
pub fn line_of(text: &str, anchor: &Anchor) -> usize {
    let (section, name) = match anchor {
        Anchor::File => return 1,
        Anchor::Agent(n) => ("agents", n),
        Anchor::Obstacle(n) => ("obstacles", n),
    };
    let quoted = match serde_json::to_string(name) {
        Ok(q) => q,
        Err(_) => return 1,
    };
    let names_it = |line: &str| {
        let l = line.trim_start().trim_start_matches('{').trim_start();
        let rest = l
            .strip_prefix("name")
            .or_else(|| l.strip_prefix("\"name\""))
            .map(str::trim_start);
        match rest.and_then(|r| r.strip_prefix('=').or_else(|| r.strip_prefix(':'))) {
            Some(r) => r.trim_start().starts_with(&quoted),
            None => false,
        }
    };
    let mut current = "";
    let mut fallback = None;
    for (i, line) in text.lines().enumerate() {
        for s in ["agents", "obstacles"] {
            if line.contains(&format!("[[{s}]]")) || line.contains(&format!("\"{s}\"")) {
                current = s;
            }
        }
        if names_it(line) {
            if current == section {
                return i + 1;
            }
            fallback.get_or_insert(i + 1);
        }
    }
    fallback.unwrap_or(1)
}

/// A GitHub workflow command (`::error file=…,line=…,title=…::message`),
/// with the escapes GitHub defines for data and properties.
pub fn annotation(level: &str, file: &str, line: usize, title: &str, message: &str) -> String {
    let data = |s: &str| {
        s.replace('%', "%25")
            .replace('\r', "%0D")
            .replace('\n', "%0A")
    };
    let prop = |s: &str| data(s).replace(':', "%3A").replace(',', "%2C");
    format!(
        "::{level} file={},line={line},title={}::{}",
        prop(file),
        prop(title),
        data(message)
    )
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
}

fn error_suite(path: &Path, subject: &str, kind: &str, message: String) -> Gated {
    let mut suite = Suite::new("gate", subject);
    suite.file = Some(path.display().to_string());
    suite.cases.push(Case::new(
        "gate",
        kind,
        kind,
        Outcome::Error {
            kind: "bad-input".into(),
            message: message.clone(),
        },
    ));
    Gated {
        suite,
        anchors: vec![Anchor::File],
        exit: Exit::BadInput,
        summary: format!("{}: ERROR: {message}", path.display()),
    }
}

fn gate_one(args: &Args, path: &Path, key: &ed25519_dalek::SigningKey) -> anyhow::Result<Gated> {
    let clock = std::time::Instant::now();
    let display = path.display().to_string();
    let scenario: Scenario = match crate::scenario::load(path) {
        Ok(s) => s,
        Err(e) => {
            let issues: Vec<String> = e.issues().iter().map(|i| i.to_string()).collect();
            return Ok(error_suite(path, &display, "scenario", issues.join("; ")));
        }
    };
    let plan: Plan = match &args.plan_dir {
        Some(dir) => {
            let Some(p) = plan_path(dir, path) else {
                return Ok(error_suite(
                    path,
                    &scenario.name,
                    "plan",
                    format!(
                        "no plan for this scenario in {} (looked for <stem>.plan.json and <stem>.json)",
                        dir.display()
                    ),
                ));
            };
            match Plan::load(&p).map_err(|e| e.to_string()).and_then(|plan| {
                plan.validate_against(&scenario)
                    .map(|()| plan)
                    .map_err(|e| e.to_string())
            }) {
                Ok(plan) => plan,
                Err(e) => {
                    return Ok(error_suite(
                        path,
                        &scenario.name,
                        "plan",
                        format!("{}: {e}", p.display()),
                    ))
                }
            }
        }
        None => match crate::pipeline::plan_scenario(
            &scenario,
            &crate::synth::Settings::default(),
            &crate::negotiate::Settings::default(),
        ) {
            Ok(p) => p,
            Err(cause) => {
                let mut g = error_suite(path, &scenario.name, "plan", String::new());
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
    let opts = certify::Options {
        cases: args.cases,
        seed: args.seed,
        adversary: args.adversary,
        check: match args.limits.settings() {
            Ok(s) => s,
            Err(e) => return Ok(error_suite(path, &scenario.name, "settings", e)),
        },
    };
    let issued = certify::issue(&scenario, &plan, &opts, key)
        .with_context(|| format!("{display}: issuing the certificate"))?;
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
    let mut anchors = Vec::new();
    let mut exit = super::certify::exit_of(issued.body.verdict);
    // Negotiation.
    let stalemate = plan
        .negotiation
        .as_ref()
        .filter(|n| n.status != NegotiationStatus::Resolved);
    let plan_case = match stalemate {
        Some(n) => {
            exit = exit.worst(Exit::Failed);
            let (why, agents) = n
                .failure
                .as_ref()
                .map(|f| (f.cause.clone(), f.agents.clone()))
                .unwrap_or_else(|| ("negotiation failed".into(), Vec::new()));
            anchors.push(
                agents
                    .first()
                    .map_or(Anchor::File, |a| Anchor::Agent(a.clone())),
            );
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
    for (case, anchor) in certificate_cases("gate", &issued.body) {
        suite.cases.push(case);
        anchors.push(anchor);
    }
    // The certificate: written (signed mode, no stalemate) and verified.
    let text = sign::to_file_text(&issued.certificate);
    let verified = verify::verify_text(&text, &[key.verifying_key()], &TrustedWitnessChecker);
    let mut written = String::new();
    if !args.unsigned && stalemate.is_none() {
        std::fs::create_dir_all(&args.out_dir)
            .with_context(|| format!("creating {}", args.out_dir.display()))?;
        let stem = path
            .file_stem()
            .map_or("scenario".into(), |s| s.to_string_lossy().into_owned());
        let out = args.out_dir.join(format!("{stem}.cert.json"));
        std::fs::write(&out, &text).with_context(|| format!("writing {}", out.display()))?;
        written = format!(", certificate {}", out.display());
        if args.attest {
            let env = crate::cert::attest::envelope(&issued.certificate, key)
                .map_err(|e| anyhow::anyhow!("{display}: attesting: {e}"))?;
            let a = args.out_dir.join(format!("{stem}.intoto.json"));
            std::fs::write(&a, env).with_context(|| format!("writing {}", a.display()))?;
            written.push_str(&format!(", attestation {}", a.display()));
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
            CertificateVerdict::Certified => "certified".into(),
            v => v.as_str().to_uppercase(),
        }
    };
    let summary = format!(
        "{}: {verdict}: {} {}, {failed} failed{}{written} in {:.2} s",
        scenario.name,
        suite.cases.len(),
        if suite.cases.len() == 1 {
            "check"
        } else {
            "checks"
        },
        if args.unsigned { " (unsigned run)" } else { "" },
        suite.time
    );
    Ok(Gated {
        suite,
        anchors,
        exit,
        summary,
    })
}

/// Runs the gate.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let key = if args.unsigned {
        keys::generate()
    } else {
        match keysource::load(args.key.as_deref(), args.strict) {
            Ok(k) => k,
            Err(e) => {
                eprintln!("tubecert gate: {e} (or --unsigned for pull requests without a key)");
                return Ok(Exit::BadInput);
            }
        }
    };
    let mut exit = Exit::Ok;
    let mut suites = Vec::new();
    for path in &args.scenarios {
        let g = gate_one(&args, path, &key)?;
        println!("{}", g.summary);
        if !args.quiet {
            for c in &g.suite.cases {
                if let Outcome::Failure { message, .. } | Outcome::Error { message, .. } =
                    &c.outcome
                {
                    println!("  FAILED {} {}: {message}", c.classname, c.name);
                }
            }
        }
        if args.github {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            let file = path.display().to_string();
            for (c, a) in g.suite.cases.iter().zip(&g.anchors) {
                let (level, msg) = match &c.outcome {
                    Outcome::Failure { message, .. } | Outcome::Error { message, .. } => {
                        ("error", message)
                    }
                    Outcome::Skipped { message } => ("warning", message),
                    Outcome::Passed => continue,
                };
                println!(
                    "{}",
                    annotation(
                        level,
                        &file,
                        line_of(&text, a),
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
    println!(
        "gate: {} {}, exit {}",
        suites.len(),
        if suites.len() == 1 {
            "scenario"
        } else {
            "scenarios"
        },
        exit as u8
    );
    Ok(exit)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_of_agents_and_obstacles() {
        let toml = "name = \"s\"\n[[obstacles]]\nname = \"west\"\n[[agents]]\nname = \"west\"\n";
        assert_eq!(line_of(toml, &Anchor::Agent("west".into())), 5);
        assert_eq!(line_of(toml, &Anchor::Obstacle("west".into())), 3);
        assert_eq!(line_of(toml, &Anchor::Agent("nobody".into())), 1);
        let json = "{\n \"agents\": [\n  {\"name\": \"a\"},\n  { \"name\" : \"b\" }\n ]\n}";
        assert_eq!(line_of(json, &Anchor::Agent("b".into())), 4);
    }

    #[test]
    fn annotations_escape_properties_and_data() {
        assert_eq!(
            annotation("error", "a,b:c.toml", 3, "t", "50%\nnext"),
            "::error file=a%2Cb%3Ac.toml,line=3,title=t::50%25%0Anext"
        );
    }
}
