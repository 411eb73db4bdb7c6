//! `tubecert certify SCENARIO [--plan PLAN.json] --key KEY.pem -o CERT.json`:
//! plans (if no plan is given), checks, runs a falsification campaign and
//! writes the signed certificate (format: [`crate::cert::model`]).
//!
//! The campaign's cases and seed are recorded; the default seed is derived
//! from the scenario and plan hashes, and `issued_at` from `SOURCE_DATE_EPOCH`
//! when set, so the same inputs and key give a byte-identical certificate.
//! A refuted or falsified result is still written, with that verdict.
//!
//! Exit: `0` certified, `1` refuted, falsified, conditions-fail (tubes
//! certified, a controller side condition fails) or planning failed,
//! `3` inconclusive, `2` bad input or I/O error.

use std::path::PathBuf;

use anyhow::Context as _;

use super::{Exit, Format};
use crate::cert::model::CertificateVerdict;
use crate::cert::{keys, sign};
use crate::falsify::adversary::AdversaryKind;
use crate::pipeline::certify::{self, Issued, Options};
use crate::plan::Plan;
use crate::scenario::{self, Scenario};

/// Arguments of `certify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML or JSON).
    pub scenario: PathBuf,
    /// The plan to certify; without it the scenario is planned first (synthesis and negotiation).
    #[arg(long)]
    pub plan: Option<PathBuf>,
    /// Secret key (PKCS#8 PEM from `tubecert keygen`; `-` reads standard input; default: $TUBECERT_KEY).
    #[arg(long)]
    pub key: Option<PathBuf>,
    /// Refuse a secret key file that group or others may read (otherwise a warning).
    #[arg(long)]
    pub strict: bool,
    /// Sign and write the certificate even when negotiation ended in a
    /// stalemate (its verdict is then `refuted`); without it a stalemate
    /// writes no certificate and exits 1.
    #[arg(long)]
    pub sign_stalemate: bool,
    /// Also write the in-toto / DSSE attestation next to the certificate (`<name>.intoto.json`).
    #[arg(long)]
    pub attest: bool,
    /// JUnit output (one test case per obligation, side condition and falsified agent).
    #[command(flatten)]
    pub junit: crate::junit::JunitArgs,
    /// The checker's limits (recorded in the certificate).
    #[command(flatten)]
    pub limits: super::check::Limits,
    /// Where to write the certificate.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Falsification cases per agent (recorded in the certificate).
    #[arg(long, default_value_t = crate::falsify::DEFAULT_CASES)]
    pub cases: u32,
    /// Falsification seed (default: derived from the scenario and plan hashes).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Falsification adversary.
    #[arg(long, value_enum, default_value_t = AdversaryKind::All)]
    pub adversary: AdversaryKind,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// Loads the scenario, printing every issue; `None` means bad input.
pub(crate) fn load_scenario(path: &std::path::Path) -> Option<Scenario> {
    match scenario::load(path) {
        Ok(s) => Some(s),
        Err(e) => {
            for i in e.issues() {
                eprintln!("{}: {i}", path.display());
            }
            None
        }
    }
}

/// The exit code of a certificate verdict.
pub(crate) fn exit_of(v: CertificateVerdict) -> Exit {
    match v {
        CertificateVerdict::Certified => Exit::Ok,
        CertificateVerdict::Refuted
        | CertificateVerdict::Falsified
        | CertificateVerdict::ConditionsFail => Exit::Failed,
        CertificateVerdict::Inconclusive => Exit::Inconclusive,
    }
}

/// One line per counted outcome, for people.
pub(crate) fn summary_lines(issued: &Issued) -> Vec<String> {
    let b = &issued.body;
    let count =
        |v: crate::cert::ObligationVerdict| b.obligations.iter().filter(|o| o.verdict == v).count();
    let mut out = vec![format!(
        "obligations: {} certified, {} refuted, {} inconclusive",
        count(crate::cert::ObligationVerdict::Certified),
        count(crate::cert::ObligationVerdict::Refuted),
        count(crate::cert::ObligationVerdict::Inconclusive)
    )];
    for o in b
        .obligations
        .iter()
        .filter(|o| o.verdict != crate::cert::ObligationVerdict::Certified)
    {
        let name = match o.verdict {
            crate::cert::ObligationVerdict::Certified => "certified",
            crate::cert::ObligationVerdict::Refuted => "refuted",
            crate::cert::ObligationVerdict::Inconclusive => "inconclusive",
        };
        out.push(format!("  {} {name}", o.id));
    }
    let worst = issued
        .campaign
        .agents
        .iter()
        .filter_map(|a| a.worst_settled_margin.map(|m| (m, a.agent.as_str())))
        .min_by(|x, y| x.0.total_cmp(&y.0));
    out.push(format!(
        "falsification: {} cases (seed {}), {} failed{}",
        b.falsification.cases,
        b.falsification.seed,
        b.falsification.failed,
        worst.map_or(String::new(), |(m, a)| format!(
            ", worst settled margin {m:.4} ({a})"
        ))
    ));
    for line in crate::check::side::failing_lines(&issued.check.side_conditions) {
        out.push(format!("  {line}"));
    }
    out.push(format!(
        "verdict: {}{}",
        b.verdict.as_str(),
        if b.verdict == CertificateVerdict::ConditionsFail {
            " (tubes certified, controller conditions fail)"
        } else {
            ""
        }
    ));
    out
}

/// Runs `certify`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let Some(scenario) = load_scenario(&args.scenario) else {
        return Ok(Exit::BadInput);
    };
    if let Err(e) = super::check_writable(&args.output) {
        eprintln!("tubecert: {e}");
        return Ok(Exit::BadInput);
    }
    let key = match super::keysource::load(args.key.as_deref(), args.strict) {
        Ok(k) => k,
        Err(e) => {
            eprintln!("tubecert: {e}");
            return Ok(Exit::BadInput);
        }
    };
    let check = match args.limits.settings() {
        Ok(s) => s,
        Err(e) => {
            eprintln!("tubecert: {e}");
            return Ok(Exit::BadInput);
        }
    };
    let plan = match &args.plan {
        Some(p) => {
            let plan = match Plan::load(p) {
                Ok(plan) => plan,
                Err(e) => {
                    eprintln!("{}: {e}", p.display());
                    return Ok(Exit::BadInput);
                }
            };
            if let Err(e) = plan.validate_against(&scenario) {
                eprintln!("{}: {e}", p.display());
                return Ok(Exit::BadInput);
            }
            plan
        }
        None => match crate::pipeline::plan_scenario(
            &scenario,
            &crate::synth::Settings::default(),
            &crate::negotiate::Settings::default(),
        ) {
            Ok(p) => p,
            Err(cause) => {
                eprintln!("tubecert: planning {} failed: {cause}", scenario.name);
                return Ok(Exit::Failed);
            }
        },
    };
    let stalemate = plan
        .negotiation
        .as_ref()
        .filter(|n| n.status != crate::plan::NegotiationStatus::Resolved)
        .map(|n| {
            n.failure
                .as_ref()
                .map_or("negotiation failed".to_string(), |f| {
                    format!(
                        "{} (agents {}, window [{}, {}] s)",
                        f.cause,
                        f.agents.join(", "),
                        f.window[0],
                        f.window[1]
                    )
                })
        });
    if let Some(why) = &stalemate {
        eprintln!("tubecert: {}: negotiation stalemate: {why}", scenario.name);
    }
    let opts = Options {
        cases: args.cases,
        seed: args.seed,
        adversary: args.adversary,
        check,
    };
    let clock = std::time::Instant::now();
    let issued =
        certify::issue(&scenario, &plan, &opts, &key).context("issuing the certificate")?;
    let mut suite = crate::junit::Suite::new("certify", &scenario.name);
    suite.file = Some(args.scenario.display().to_string());
    suite.time = clock.elapsed().as_secs_f64();
    for (c, _) in super::gate::certificate_cases("certify", &issued.body) {
        suite.cases.push(c);
    }
    if let Some(why) = &stalemate {
        suite.cases.insert(
            0,
            crate::junit::Case::new(
                "certify",
                "plan",
                "plan/negotiation",
                crate::junit::Outcome::Failure {
                    kind: "stalemate".into(),
                    message: format!("negotiation stalemate: {why}"),
                    detail: String::new(),
                },
            ),
        );
    }
    args.junit.write(&[suite])?;
    if stalemate.is_some() && !args.sign_stalemate {
        if !args.quiet {
            for l in summary_lines(&issued) {
                println!("{l}");
            }
        }
        eprintln!(
            "tubecert: {}: STALEMATE: no certificate written (the plan is refuted; --sign-stalemate signs it anyway)",
            scenario.name
        );
        return Ok(Exit::Failed);
    }
    std::fs::write(&args.output, sign::to_file_text(&issued.certificate))
        .with_context(|| format!("writing {}", args.output.display()))?;
    let attestation = if args.attest {
        let name = args
            .output
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = name.strip_suffix(".json").unwrap_or(&name).to_string();
        let path = args.output.with_file_name(format!("{stem}.intoto.json"));
        let env = crate::cert::attest::envelope(&issued.certificate, &key)?;
        std::fs::write(&path, env).with_context(|| format!("writing {}", path.display()))?;
        Some(path)
    } else {
        None
    };
    match args.format {
        Format::Human => {
            if !args.quiet {
                for l in summary_lines(&issued) {
                    println!("{l}");
                }
                if stalemate.is_some() {
                    println!("negotiation: STALEMATE (signed with --sign-stalemate)");
                }
                println!(
                    "{}: certificate written to {} in {:.2} s (key {}, {})",
                    scenario.name,
                    args.output.display(),
                    clock.elapsed().as_secs_f64(),
                    keys::key_id(&key.verifying_key()),
                    keys::spki_key_id(&key.verifying_key())
                );
                if let Some(p) = &attestation {
                    println!("attestation (in-toto / DSSE) written to {}", p.display());
                }
            }
        }
        Format::Json => {
            let doc = serde_json::json!({
                "format": "tubecert-certify/v1",
                "scenario": scenario.name,
                "certificate": args.output.display().to_string(),
                "verdict": issued.body.verdict.as_str(),
                "obligations": issued.body.obligations.len(),
                "falsification": { "seed": issued.body.falsification.seed.to_string(), "cases": issued.body.falsification.cases, "failed": issued.body.falsification.failed },
                "key_id": keys::key_id(&key.verifying_key()),
                "spki_sha256": keys::spki_key_id(&key.verifying_key()),
                "stalemate": stalemate,
                "attestation": attestation.map(|p| p.display().to_string()),
                "seconds": clock.elapsed().as_secs_f64(),
            });
            println!("{}", serde_json::to_string_pretty(&doc)?);
        }
    }
    Ok(exit_of(issued.body.verdict))
}
