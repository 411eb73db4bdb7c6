//! `tubecert certify SCENARIO [--plan PLAN.json] --key KEY.pem -o CERT.json`:
//! plans (if no plan is given), checks, runs a falsification campaign and
//! writes the signed certificate (format: [`crate::cert::model`]).
//!
//! The campaign's cases and seed are recorded; the default seed is derived
//! from the scenario and plan hashes, and `issued_at` from `SOURCE_DATE_EPOCH`
//! when set, so the same inputs and key give a byte-identical certificate,
//! for every `--threads N` (default: all cores).
//! A refuted or falsified result is still written, with that verdict.
//!
//! Exit: `0` certified, `1` refuted, falsified, conditions-fail (tubes
//! certified, a controller side condition fails) or planning failed,
//! `3` inconclusive, `2` bad input or I/O error.

use std::path::PathBuf;

use anyhow::Context as _;

use super::cases::exit_of;
use super::{Exit, Format};
use crate::cert::model::CertificateVerdict;
use crate::cert::{keys, sign};
use crate::output::Outputs;
use crate::pipeline::certify::{self, Issued, Options};
use crate::plan::Plan;
use crate::term::{errln, outln};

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
    /// The falsification campaign already run for this scenario and plan (a
    /// `falsify -o` report, usually the `--merge` of its shards): bound into
    /// the certificate instead of running one here. `--cases`, `--seed` and
    /// `--adversary`, when given, must be its own.
    #[arg(long, value_name = "MERGED.json")]
    pub campaign: Option<PathBuf>,
    /// Cases, adversary and regressions of the campaign.
    #[command(flatten)]
    pub falsify: super::falsify::CampaignArgs,
    /// Falsification seed [default: derived from the scenario and plan hashes].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Threads (default: all cores); the certificate is the same for every count.
    #[command(flatten)]
    pub threads: super::threads::Threads,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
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
    let c = &issued.campaign;
    let shards = if c.shard_count > 1 {
        format!(", {} merged", crate::words::count(c.shard_count, "shard"))
    } else {
        String::new()
    };
    out.push(format!(
        "falsification: {} ({} per agent, seed {}{shards}), {} failed{}{}",
        crate::words::count(b.falsification.cases, "case"),
        c.cases_per_agent,
        b.falsification.seed,
        b.falsification.failed,
        worst.map_or(String::new(), |(m, a)| format!(
            ", worst settled margin {} ({a})",
            crate::words::decimals(m, 4)
        )),
        c.regressions_failing()
    ));
    if b.falsification.cases == 0 {
        out.push(
            "  NOTHING TESTED: no falsification case ran (--cases 0): the controller was not tested"
                .into(),
        );
    }
    for line in crate::explain::failing_lines(&issued.check.side_conditions) {
        out.push(format!("  {line}"));
    }
    out.push(format!(
        "verdict: {}{}",
        b.verdict.as_str(),
        match b.verdict {
            CertificateVerdict::ConditionsFail => " (tubes certified, controller conditions fail)",
            CertificateVerdict::Certified if b.falsification.cases == 0 =>
                " (the tubes; the controller was not tested: no falsification case ran)",
            _ => "",
        }
    ));
    out
}

/// Where `--attest` writes the attestation: the certificate's name with
/// `.intoto.json` in place of `.json`.
pub(crate) fn attestation_file(certificate: &std::path::Path) -> PathBuf {
    let name = certificate
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stem = name.strip_suffix(".json").unwrap_or(&name);
    certificate.with_file_name(format!("{stem}.intoto.json"))
}

/// Names the inputs (scenario, plan, key file) and claims every output
/// (certificate, attestation, JUnit file) before any work ([`crate::output`]).
fn claim_outputs(args: &Args, attestation: Option<&std::path::Path>) -> anyhow::Result<Outputs> {
    let mut outputs = Outputs::new();
    outputs.input("the scenario", &args.scenario);
    if let Some(p) = &args.plan {
        outputs.input("the plan (--plan)", p);
    }
    if let Some(k) = &args.key {
        outputs.input("the secret key (--key)", k);
    }
    if let Some(c) = &args.campaign {
        outputs.input("the campaign (--campaign)", c);
    }
    outputs.claim("the certificate (-o)", &args.output)?;
    if let Some(a) = attestation {
        outputs.claim("the attestation (--attest)", a)?;
    }
    args.junit.claim(&mut outputs)?;
    Ok(outputs)
}

/// The negotiation stalemate of a plan, in words (the cause without its
/// own `stalemate:` prefix, the agents and the window), if it ended so.
pub(crate) fn stalemate_text(plan: &Plan) -> Option<String> {
    let n = plan
        .negotiation
        .as_ref()
        .filter(|n| n.status != crate::plan::NegotiationStatus::Resolved)?;
    Some(
        n.failure
            .as_ref()
            .map_or("negotiation failed".to_string(), |f| {
                let cause = f.cause.strip_prefix("stalemate: ").unwrap_or(&f.cause);
                format!(
                    "{cause} (agents {}, window [{}, {}] s)",
                    f.agents.join(", "),
                    crate::words::number(f.window[0]),
                    crate::words::number(f.window[1])
                )
            }),
    )
}

/// The replay command of every agent's (and failed regression's) saved
/// counterexample, by agent. Without a plan file, the plan is first
/// extracted from the certificate `certificate` next to it.
pub(crate) fn replay_commands(
    campaign: &crate::falsify::report::CampaignReport,
    scenario: &str,
    plan: Option<String>,
    certificate: &std::path::Path,
) -> std::collections::BTreeMap<String, String> {
    use crate::falsify::counterexample::{replay_command, shell_word};
    let extracted = || {
        let name = certificate
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = name.strip_suffix(".json").unwrap_or(&name).to_string();
        certificate
            .with_file_name(format!("{stem}.plan.json"))
            .display()
            .to_string()
    };
    let (plan, prefix) = match plan {
        Some(p) => (p, String::new()),
        None => {
            let p = extracted();
            let prefix = format!(
                "tubecert extract {} --plan {} && ",
                shell_word(&certificate.display().to_string()),
                shell_word(&p)
            );
            (p, prefix)
        }
    };
    let mut out = std::collections::BTreeMap::new();
    let files = campaign
        .regressions
        .iter()
        .filter_map(|g| Some((&g.agent, g.counterexample_file.as_ref()?)))
        .chain(
            campaign
                .agents
                .iter()
                .filter_map(|a| Some((&a.agent, a.counterexample_file.as_ref()?))),
        );
    for (agent, file) in files {
        out.insert(
            agent.clone(),
            format!("{prefix}{}", replay_command(scenario, &plan, file)),
        );
    }
    out
}

/// Runs `certify` (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    args.threads.run(|| run_on_threads(args))
}

fn run_on_threads(args: Args) -> anyhow::Result<Exit> {
    let Some(scenario) = super::load_scenario(&args.scenario, "") else {
        return Ok(Exit::BadInput);
    };
    let attestation_path = args.attest.then(|| attestation_file(&args.output));
    let mut outputs = claim_outputs(&args, attestation_path.as_deref())?;
    let key = match super::keysource::load(args.key.as_deref(), args.strict) {
        Ok(k) => k,
        Err(e) => return super::refuse(format_args!("tubecert: {e}")),
    };
    let check = match args.limits.settings() {
        Ok(s) => s,
        Err(e) => return super::refuse(format_args!("tubecert: {e}")),
    };
    let plan = match &args.plan {
        Some(p) => {
            // as `check` reads it: larger for a scenario of many agents
            let plan = match Plan::load_for(p, scenario.agents.len()) {
                Ok(plan) => plan,
                Err(e) => return super::refuse(format_args!("{}: {e}", p.display())),
            };
            if let Err(e) = plan.validate_against(&scenario) {
                return super::refuse(format_args!("{}: {e}", p.display()));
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
                errln!("tubecert: planning {} failed: {cause}", scenario.name);
                return Ok(Exit::Failed);
            }
        },
    };
    let stalemate = stalemate_text(&plan);
    if let Some(why) = &stalemate {
        errln!("tubecert: {}: negotiation stalemate: {why}", scenario.name);
    }
    let campaign = match &args.campaign {
        Some(path) => match super::falsify::load_campaign(
            path,
            &scenario,
            &plan,
            args.seed,
            args.falsify.cases,
            args.falsify.adversary,
        ) {
            Ok(c) => Some(c),
            Err(e) => return super::refuse(format_args!("tubecert certify: {e}")),
        },
        None => None,
    };
    let dir = args.falsify.regressions_dir();
    let kept = match args.falsify.load_regressions(&scenario, campaign.is_some()) {
        Ok(r) => r,
        Err(e) => return super::refuse(format_args!("tubecert certify: {e}")),
    };
    let opts = Options {
        cases: args.falsify.cases_or_default(),
        seed: args.seed,
        adversary: args.falsify.adversary_or_default(),
        check,
        campaign,
        regressions: kept,
    };
    let clock = std::time::Instant::now();
    let mut issued = {
        let progress = crate::progress::Progress::start("certify", !args.quiet);
        certify::issue_with(&scenario, &plan, &opts, &key, Some(&progress))
            .context("issuing the certificate")?
    };
    if let Some(d) = &dir {
        super::falsify::save_counterexamples(&mut issued.campaign, d, &mut outputs)?;
    }
    let replays = replay_commands(
        &issued.campaign,
        &args.scenario.display().to_string(),
        args.plan.as_ref().map(|p| p.display().to_string()),
        &args.output,
    );
    let mut suite = crate::junit::Suite::new("certify", &scenario.name);
    suite.file = Some(args.scenario.display().to_string());
    suite.time = clock.elapsed().as_secs_f64();
    for (c, _) in super::cases::certificate_cases("certify", &issued.body, &replays) {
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
                outln!("{l}");
            }
        }
        errln!(
            "tubecert: {}: STALEMATE: no certificate written (the plan is refuted; --sign-stalemate signs it anyway)",
            scenario.name
        );
        return Ok(Exit::Failed);
    }
    let text = sign::to_file_text(&issued.certificate);
    if text.len() > crate::json::MAX_CERTIFICATE_BYTES {
        // every certificate written can be verified: `verify` reads this much
        errln!(
            "tubecert: {}: the certificate would be {} bytes, more than the {} bytes `verify` reads (json::MAX_CERTIFICATE_BYTES): not written",
            scenario.name,
            text.len(),
            crate::json::MAX_CERTIFICATE_BYTES
        );
        return Ok(Exit::BadInput);
    }
    crate::output::write(&args.output, text)?;
    let attestation = match attestation_path {
        Some(path) => {
            let env = crate::cert::attest::envelope(&issued.certificate, &key)?;
            crate::output::write(&path, env)?;
            Some(path)
        }
        None => None,
    };
    match args.format {
        Format::Human => {
            if !args.quiet {
                for l in summary_lines(&issued) {
                    outln!("{l}");
                }
                if stalemate.is_some() {
                    outln!("negotiation: STALEMATE (signed with --sign-stalemate)");
                }
                outln!(
                    "{}: certificate written to {} in {:.2} s (key {}, {})",
                    scenario.name,
                    args.output.display(),
                    clock.elapsed().as_secs_f64(),
                    keys::key_id(&key.verifying_key()),
                    keys::spki_key_id(&key.verifying_key())
                );
                if let Some(p) = &attestation {
                    outln!("attestation (in-toto / DSSE) written to {}", p.display());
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
