//! Issuing certificates (`tubecert certify`, `tubecert demo`): check the plan,
//! run the falsification campaign, build the body and sign it.
//!
//! This is a producer: it runs the trusted checker and the (untrusted)
//! falsifier and records what they found; `verify` believes none of it and
//! re-checks every obligation from its witness.
//!
//! The falsification seed defaults to [`default_seed`] of the scenario and
//! plan hashes, and `issued_at` comes from `SOURCE_DATE_EPOCH` when it is set,
//! so the same inputs and key give a byte-identical certificate (the checker
//! and the campaign are deterministic regardless of the thread count).

use ed25519_dalek::SigningKey;
use serde_json::Value;

use crate::cert::model::{
    default_seed, BodyError, CampaignBinding, CertificateBody, FalsificationRecord,
};
use crate::cert::sign::{sign, SignError};
use crate::cert::time::{issued_at_now, TimeError};
use crate::check::{self, CheckReport};
use crate::falsify::adversary::AdversaryKind;
use crate::falsify::regressions::Regression;
use crate::falsify::{self, report::CampaignReport, CampaignConfig, FalsifyError};
use crate::plan::Plan;
use crate::progress::Progress;
use crate::scenario::Scenario;

/// What `certify` runs.
#[derive(Debug, Clone)]
pub struct Options {
    /// Falsification cases per agent (of the campaign run here).
    pub cases: u32,
    /// Falsification seed; `None` = [`default_seed`] of the hashes.
    pub seed: Option<u64>,
    /// The adversary.
    pub adversary: AdversaryKind,
    /// Checker limits (recorded in the certificate).
    pub check: check::Settings,
    /// A campaign already run (`--campaign`: a merged report, checked by
    /// the caller against the command's flags with
    /// [`crate::falsify::merge::check_whole`]); `None` runs one here.
    pub campaign: Option<CampaignReport>,
    /// Regressions the campaign run here re-runs first.
    pub regressions: Vec<Regression>,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            cases: falsify::DEFAULT_CASES,
            seed: None,
            adversary: AdversaryKind::All,
            check: check::Settings::default(),
            campaign: None,
            regressions: Vec::new(),
        }
    }
}

/// A signed certificate and what went into it.
#[derive(Debug, Clone)]
pub struct Issued {
    /// The signed certificate (write it with [`crate::cert::sign::to_file_text`]).
    pub certificate: Value,
    /// Its body, typed.
    pub body: CertificateBody,
    /// The checker's report.
    pub check: CheckReport,
    /// The campaign's report.
    pub campaign: CampaignReport,
}

/// Why a certificate could not be issued (bad input or an internal fault; a
/// refuted or falsified plan still gets a certificate with that verdict).
#[derive(Debug, thiserror::Error)]
pub enum CertifyError {
    /// The checker refused the input.
    #[error("checking: {0}")]
    Check(#[from] check::CheckError),
    /// The falsifier refused the input.
    #[error("falsification: {0}")]
    Falsify(#[from] FalsifyError),
    /// The body could not be built.
    #[error("building the certificate: {0}")]
    Body(#[from] BodyError),
    /// `issued_at` could not be determined.
    #[error("issue time: {0}")]
    Time(#[from] TimeError),
    /// Signing failed.
    #[error("signing: {0}")]
    Sign(#[from] SignError),
    /// The campaign given is not of this scenario and plan.
    #[error("the campaign: {0}")]
    Campaign(String),
}

/// Checks, falsifies, builds and signs.
pub fn issue(
    scenario: &Scenario,
    plan: &Plan,
    opts: &Options,
    key: &SigningKey,
) -> Result<Issued, CertifyError> {
    issue_with(scenario, plan, opts, key, None)
}

/// [`issue`], saying its phases (checking, the campaign) on `progress`.
pub fn issue_with(
    scenario: &Scenario,
    plan: &Plan,
    opts: &Options,
    key: &SigningKey,
    progress: Option<&Progress>,
) -> Result<Issued, CertifyError> {
    if let Some(p) = progress {
        p.phase(
            &format!(
                "checking {} ({})",
                scenario.name,
                crate::words::count(scenario.agents.len() as u64, "agent")
            ),
            None,
            "",
        );
    }
    let report = check::check(scenario, plan, &opts.check)?;
    let scenario_sha = scenario.canonical_sha256();
    let plan_sha =
        crate::cert::model::canonical_sha256(&plan.to_json_value()).map_err(|source| {
            BodyError::NotCanonical {
                what: "the plan",
                source,
            }
        })?;
    let seed = opts
        .seed
        .unwrap_or_else(|| default_seed(&scenario_sha, &plan_sha));
    let campaign = match &opts.campaign {
        Some(c) => {
            if c.scenario_sha256 != scenario_sha || c.plan_sha256 != plan_sha {
                return Err(CertifyError::Campaign(
                    "it ran against another scenario or plan".into(),
                ));
            }
            c.clone()
        }
        None => {
            let cfg = CampaignConfig {
                cases: opts.cases,
                seed,
                adversary: opts.adversary,
                regressions: opts.regressions.clone(),
                ..CampaignConfig::default()
            };
            let on_case = |done: u64, _total: u64| {
                if let Some(p) = progress {
                    p.set_done(done);
                }
            };
            if let Some(p) = progress {
                p.phase(
                    &format!("campaign {}", scenario.name),
                    Some(cfg.shard_cases() * scenario.agents.len() as u64),
                    "case",
                );
            }
            falsify::run_campaign(scenario, plan, &cfg, Some(&on_case))?
        }
    };
    let falsification = falsification_record(&campaign)?;
    let side_conditions = report
        .side_conditions
        .iter()
        .map(|s| serde_json::to_value(s).expect("side conditions serialise"))
        .collect();
    let settings = serde_json::to_value(&report.settings).expect("settings serialise");
    let body = CertificateBody::new(
        scenario,
        plan,
        settings,
        crate::cert::body::compact_records(scenario, plan, &report),
        side_conditions,
        falsification,
        issued_at_now()?,
    )?;
    let certificate = sign(&body, key)?;
    Ok(Issued {
        certificate,
        body,
        check: report,
        campaign,
    })
}

/// The campaign as the certificate records it: per-agent summaries (without
/// machine-local file paths), the shrunk counterexamples as values, and the
/// campaign bound ([`CampaignBinding`]: the SHA-256 of the report's canonical
/// JSON, the hashes it ran against, its seed, cases and settings). A `u64`
/// seed is written as a decimal string, since canonical JSON numbers are
/// exact only up to 2^53.
pub fn falsification_record(c: &CampaignReport) -> Result<FalsificationRecord, BodyError> {
    let report = serde_json::to_value(c).expect("a campaign report serialises");
    let report_sha256 = crate::cert::model::canonical_sha256(&report).map_err(|source| {
        BodyError::NotCanonical {
            what: "the campaign report",
            source,
        }
    })?;
    let settings = serde_json::json!({
        "tool": report["tool"],
        "shard_count": c.shard_count,
        "shards": c.shards,
        "max_shrink_iters": c.max_shrink_iters,
    });
    let campaign = CampaignBinding {
        report_sha256,
        scenario_sha256: c.scenario_sha256.clone(),
        plan_sha256: c.plan_sha256.clone(),
        seed: c.seed,
        cases_per_agent: u64::from(c.cases_per_agent),
        regression_failures: c.regression_failures(),
        adversary: c.adversary.name().to_string(),
        settings,
    };
    // A regression that failed again counts as a failing case of its agent.
    let failed_again = |agent: &str| {
        c.regressions
            .iter()
            .filter(|g| g.agent == agent && g.status == falsify::report::RegressionStatus::Failed)
            .count() as u64
    };
    let agents: Vec<Value> = c
        .agents
        .iter()
        .map(|a| {
            let mut a = a.clone();
            a.counterexample_file = None;
            a.counterexample = None;
            let again = failed_again(&a.agent);
            a.cases += again;
            a.failures += again;
            serde_json::to_value(&a).expect("summaries serialise")
        })
        .collect();
    // Counterexample seeds are decimal strings (canonical JSON numbers are
    // exact only up to 2^53).
    let counterexamples = c
        .counterexamples()
        .map(|cx| serde_json::to_value(cx).expect("counterexamples serialise"))
        .collect();
    Ok(FalsificationRecord {
        seed: c.seed,
        cases: c.agents.iter().map(|a| a.cases).sum::<u64>() + c.regression_failures(),
        failed: c.failures(),
        agents,
        counterexamples,
        adversary: Some(c.adversary.name().to_string()),
        campaign: Some(campaign),
    })
}
