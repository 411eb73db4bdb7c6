//! The demo (`tubecert demo`): the whole pipeline on the embedded paper 2-D
//! scenario (case study 1) — plan (synthesis and negotiation), check,
//! falsify, certify with a key generated into the directory (reused when both
//! files exist, so a second run gives the same key id), verify the written
//! certificate from the file with the trusted checker, and write the auditor
//! report. The CLI prints what [`run`] returns.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context as _;

use super::certify::{self, Issued, Options};
use crate::cert::obligations::TrustedWitnessChecker;
use crate::cert::{export, keys, sign, verify, Rejection, Verified};
use crate::plan::Plan;
use crate::report::{self, MarkdownOptions};
use crate::scenario::{self, Scenario, Syntax};

/// The embedded scenario: case study 1 of the paper.
pub const DEMO_SCENARIO: &str = include_str!("../../scenarios/paper-robots-2d.toml");

/// Every file the demo writes.
#[derive(Debug, Clone)]
pub struct Files {
    /// The scenario (a copy of [`DEMO_SCENARIO`]).
    pub scenario: PathBuf,
    /// The plan.
    pub plan: PathBuf,
    /// The signed certificate.
    pub certificate: PathBuf,
    /// The signed bytes (RFC 8785 canonical body).
    pub body: PathBuf,
    /// The raw 64-byte signature.
    pub signature: PathBuf,
    /// The public key (SPKI PEM).
    pub public_key: PathBuf,
    /// The secret key (PKCS#8 PEM, mode 0600).
    pub secret_key: PathBuf,
    /// The HTML report.
    pub report: PathBuf,
    /// The Markdown PR summary.
    pub summary: PathBuf,
}

impl Files {
    fn in_dir(dir: &Path) -> Files {
        let f = |name: &str| dir.join(name);
        Files {
            scenario: f("scenario.toml"),
            plan: f("plan.json"),
            certificate: f("certificate.json"),
            body: f("certificate.body"),
            signature: f("certificate.sig"),
            public_key: f("tubecert.pub"),
            secret_key: f("tubecert.key"),
            report: f("report.html"),
            summary: f("report.md"),
        }
    }
}

/// What the demo did.
#[derive(Debug)]
pub struct Demo {
    /// The embedded scenario.
    pub scenario: Scenario,
    /// The negotiated plan.
    pub plan: Plan,
    /// The issued certificate with the checker's and the campaign's reports.
    pub issued: Issued,
    /// Key id of the signing key.
    pub key_id: String,
    /// The trusted verification of the written file.
    pub verified: Result<Verified, Rejection>,
    /// Every file written.
    pub files: Files,
    /// Wall time of the whole run.
    pub elapsed: Duration,
}

/// Why the demo stopped.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// Synthesis failed for some agent (a failed negotiation still gives a
    /// plan, which the checker refutes).
    #[error("planning failed: {0}")]
    Planning(String),
    /// I/O or an internal fault.
    #[error(transparent)]
    Other(#[from] anyhow::Error),
}

/// Writes one of the demo's files whole ([`crate::output`]).
fn write(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    Ok(crate::output::write(path, bytes)?)
}

/// Runs the demo into `dir` with `cases` falsification cases per agent.
pub fn run(dir: &Path, cases: u32) -> Result<Demo, DemoError> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let files = Files::in_dir(dir);
    // The demo's own files (the key pair is reused, not claimed): never a
    // secret key or a directory in their place.
    let mut outputs = crate::output::Outputs::new();
    for (what, p) in [
        ("the scenario", &files.scenario),
        ("the plan", &files.plan),
        ("the certificate", &files.certificate),
        ("the signed bytes", &files.body),
        ("the signature", &files.signature),
        ("the report", &files.report),
        ("the summary", &files.summary),
    ] {
        outputs.claim(what, p).map_err(anyhow::Error::from)?;
    }
    let clock = std::time::Instant::now();

    let scenario =
        scenario::from_str(DEMO_SCENARIO, Syntax::Toml).context("the embedded scenario")?;
    write(&files.scenario, DEMO_SCENARIO)?;

    // 1. Plan: synthesis, then negotiation.
    let plan = super::plan_scenario(
        &scenario,
        &crate::synth::Settings::default(),
        &crate::negotiate::Settings::default(),
    )
    .map_err(DemoError::Planning)?;
    write(&files.plan, plan.to_json_string())?;

    // 2. Keys (reused if present).
    let key = if files.secret_key.exists() && files.public_key.exists() {
        keys::read_secret_key(&files.secret_key).context("reading the demo key")?
    } else {
        let k = keys::generate();
        keys::write_key_pair(dir, &k, true).context("writing the demo key pair")?;
        k
    };
    let key_id = keys::key_id(&key.verifying_key());

    // 3-5. Check, falsify, certify.
    let issued = certify::issue(
        &scenario,
        &plan,
        &Options {
            cases,
            ..Options::default()
        },
        &key,
    )
    .context("issuing the certificate")?;
    let text = sign::to_file_text(&issued.certificate);
    write(&files.certificate, &text)?;

    // 6. Verify the written file with the trusted checker, as an auditor would.
    let pubkey = keys::read_public_key(&files.public_key).context("reading the demo public key")?;
    let verified = verify::verify_text(&text, &[pubkey], &TrustedWitnessChecker);
    let body = export::signed_bytes(&text).map_err(|r| anyhow::anyhow!("{r}"))?;
    let sig = export::signature_bytes(&text).map_err(|r| anyhow::anyhow!("{r}"))?;
    write(&files.body, body)?;
    write(&files.signature, sig)?;

    // 7. Report, under the banner of what verification said (with the
    // demo's public key).
    let standing = match &verified {
        Ok(v) => report::Verification::verified(v, "no policy given"),
        Err(r) => report::Verification::rejected(r),
    };
    let html = report::render_html(&text, &standing).context("rendering the report")?;
    write(&files.report, html)?;
    let md = report::render_markdown(
        &text,
        &standing,
        &MarkdownOptions {
            figure_stem: "report".into(),
            html_link: None,
            figure_base_url: None,
        },
    )
    .context("rendering the Markdown summary")?;
    write(&files.summary, &md.text)?;
    for f in &md.figures {
        write(&dir.join(&f.file_name), &f.svg)?;
    }
    Ok(Demo {
        scenario,
        plan,
        issued,
        key_id,
        verified,
        files,
        elapsed: clock.elapsed(),
    })
}
