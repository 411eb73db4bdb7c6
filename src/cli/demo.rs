//! `tubecert demo [--out DIR]`: the whole pipeline on the embedded paper 2-D
//! scenario (case study 1): plan (synthesis and negotiation), check, falsify,
//! certify with a key generated into DIR, verify the certificate from the
//! file with the trusted checker, and write the auditor report. Prints every
//! verdict and where every file is.
//!
//! The key pair in DIR is reused when both files exist (so a second run gives
//! the same key id); otherwise a new one is generated.
//!
//! Exit: `0` when the certificate is certified and verifies, `1` otherwise,
//! `2` for I/O errors.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::certify::summary_lines;
use super::Exit;
use crate::cert::certify::{self, Options};
use crate::cert::model::CertificateVerdict;
use crate::cert::obligations::TrustedWitnessChecker;
use crate::cert::{keys, sign, verify};
use crate::report::{self, MarkdownOptions};
use crate::scenario::{self, Syntax};

/// The embedded scenario: case study 1 of the paper.
pub const DEMO_SCENARIO: &str = include_str!("../../scenarios/paper-robots-2d.toml");

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for every file the demo writes.
    #[arg(long, default_value = "tubecert-demo")]
    pub out: PathBuf,
    /// Falsification cases per agent.
    #[arg(long, default_value_t = crate::falsify::DEFAULT_CASES)]
    pub cases: u32,
}

fn write(path: &Path, bytes: impl AsRef<[u8]>) -> anyhow::Result<()> {
    std::fs::write(path, bytes).with_context(|| format!("writing {}", path.display()))
}

/// Runs the demo.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let dir = &args.out;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let file = |name: &str| dir.join(name);
    let clock = std::time::Instant::now();

    let scenario =
        scenario::from_str(DEMO_SCENARIO, Syntax::Toml).context("the embedded scenario")?;
    write(&file("scenario.toml"), DEMO_SCENARIO)?;
    println!(
        "scenario  {}: {}, {}, t_p = {} s (the paper's case study 1)",
        scenario.name,
        crate::words::count(scenario.agents.len() as u64, "agent"),
        crate::words::count(scenario.obstacles.len() as u64, "obstacle"),
        scenario.horizon
    );

    // 1. Plan: synthesis, then negotiation.
    let plan = match crate::negotiate::plan_scenario(
        &scenario,
        &crate::synth::Settings::default(),
        &crate::negotiate::Settings::default(),
    ) {
        Ok(p) => p,
        Err(cause) => {
            eprintln!("tubecert: planning failed: {cause}");
            return Ok(Exit::Failed);
        }
    };
    plan.save(&file("plan.json"))
        .with_context(|| format!("writing {}", file("plan.json").display()))?;
    if let Some(n) = &plan.negotiation {
        print!("{}", super::plan::negotiation_table(n));
    }

    // 2. Keys (reused if present).
    let (secret, public) = (file("tubecert.key"), file("tubecert.pub"));
    let key = if secret.exists() && public.exists() {
        keys::read_secret_key(&secret).context("reading the demo key")?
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
            cases: args.cases,
            ..Options::default()
        },
        &key,
    )
    .context("issuing the certificate")?;
    let cert_path = file("certificate.json");
    let text = sign::to_file_text(&issued.certificate);
    write(&cert_path, &text)?;
    let stats = &issued.check.stats;
    println!(
        "check     {} obligations, {} pairs ({} after the broad phase), {} slabs",
        issued.check.results.len(),
        stats.pairs,
        stats.narrow_pairs,
        stats.slabs
    );
    for l in summary_lines(&issued) {
        println!("          {l}");
    }

    // 6. Verify the written file with the trusted checker, as an auditor would.
    let pubkey = keys::read_public_key(&public).context("reading the demo public key")?;
    let verified = verify::verify_text(&text, &[pubkey], &TrustedWitnessChecker);
    let verified_ok = match &verified {
        Ok(v) => {
            println!(
                "verify    signature by {key_id}: valid; hashes match; {} obligations re-checked from their witnesses: verdict {}",
                v.body.obligations.len(),
                v.body.verdict.as_str()
            );
            true
        }
        Err(r) => {
            println!("verify    REJECTED [{}]: {r}", r.code());
            false
        }
    };
    let body = verify::signed_bytes(&text).map_err(|r| anyhow::anyhow!("{r}"))?;
    let sig = verify::signature_bytes(&text).map_err(|r| anyhow::anyhow!("{r}"))?;
    write(&file("certificate.body"), body)?;
    write(&file("certificate.sig"), sig)?;

    // 7. Report.
    let html = report::render_html(&issued.certificate).context("rendering the report")?;
    write(&file("report.html"), html)?;
    let md = report::render_markdown(
        &issued.certificate,
        &MarkdownOptions {
            figure_stem: "report".into(),
            html_link: None,
        },
    )
    .context("rendering the Markdown summary")?;
    write(&file("report.md"), &md.text)?;
    for f in &md.figures {
        write(&file(&f.file_name), &f.svg)?;
    }

    let show = |p: &Path| p.display().to_string();
    println!("files     (in {:.2} s)", clock.elapsed().as_secs_f64());
    for (what, p) in [
        ("scenario", file("scenario.toml")),
        ("plan", file("plan.json")),
        ("certificate", cert_path.clone()),
        ("signed body (RFC 8785)", file("certificate.body")),
        ("signature (raw 64 bytes)", file("certificate.sig")),
        ("public key", public.clone()),
        ("secret key (0600)", secret.clone()),
        ("report", file("report.html")),
        ("PR summary", file("report.md")),
    ] {
        println!("          {what:<26} {}", show(&p));
    }
    println!(
        "re-check  tubecert verify {} --pubkey {}",
        show(&cert_path),
        show(&public)
    );
    println!(
        "          openssl pkeyutl -verify -pubin -inkey {} -rawin -in {} -sigfile {}",
        show(&public),
        show(&file("certificate.body")),
        show(&file("certificate.sig"))
    );
    let certified = issued.body.verdict == CertificateVerdict::Certified;
    println!(
        "verdict   {}",
        if certified && verified_ok {
            "CERTIFIED and verified"
        } else {
            "NOT certified"
        }
    );
    Ok(if certified && verified_ok {
        Exit::Ok
    } else {
        Exit::Failed
    })
}
