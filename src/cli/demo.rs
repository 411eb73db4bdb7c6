//! `tubecert demo [--out DIR]`: the whole pipeline on the embedded paper 2-D
//! scenario (case study 1), run by [`crate::pipeline::demo`]: plan (synthesis
//! and negotiation), check, falsify, certify with a key generated into DIR,
//! verify the certificate from the file with the trusted checker, and write
//! the auditor report. Prints every verdict and where every file is.
//!
//! The key pair in DIR is reused when both files exist (so a second run gives
//! the same key id); otherwise a new one is generated.
//!
//! Exit: `0` when the certificate is certified and verifies, `1` otherwise,
//! `2` for I/O errors.

use std::path::{Path, PathBuf};

use super::certify::summary_lines;
use super::Exit;
use crate::cert::model::CertificateVerdict;
use crate::pipeline::demo::{self, DemoError};
use crate::term::{errln, out, outln};

/// Arguments of `demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory for every file the demo writes.
    #[arg(long, default_value = "tubecert-demo")]
    pub out: PathBuf,
    /// Falsification cases per agent (at most 1000000000).
    #[arg(long, default_value_t = crate::falsify::DEFAULT_CASES, value_parser = clap::value_parser!(u32).range(0..=i64::from(crate::falsify::MAX_CASES)))]
    pub cases: u32,
}

/// Runs the demo.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let d = match demo::run(&args.out, args.cases) {
        Ok(d) => d,
        Err(DemoError::Planning(cause)) => {
            errln!("tubecert: planning failed: {cause}");
            return Ok(Exit::Failed);
        }
        Err(DemoError::Other(e)) => return Err(e),
    };
    let (scenario, issued, files) = (&d.scenario, &d.issued, &d.files);
    outln!(
        "scenario  {}: {}, {}, t_p = {} s (the paper's case study 1)",
        scenario.name,
        crate::words::count(scenario.agents.len() as u64, "agent"),
        crate::words::count(scenario.obstacles.len() as u64, "obstacle"),
        scenario.horizon
    );
    if let Some(n) = &d.plan.negotiation {
        out!("{}", super::negotiation_text::negotiation_table(n));
    }
    let stats = &issued.check.stats;
    outln!(
        "check     {} obligations, {} pairs ({} after the broad phase), {} slabs",
        issued.check.results.len(),
        stats.pairs,
        stats.narrow_pairs,
        stats.slabs
    );
    for l in summary_lines(issued) {
        outln!("          {l}");
    }
    let verified_ok = match &d.verified {
        Ok(v) => {
            outln!(
                "verify    signature by {}: valid; hashes match; {} obligations re-checked from their witnesses: verdict {}",
                d.key_id,
                v.body.obligations.len(),
                v.body.verdict.as_str()
            );
            true
        }
        Err(r) => {
            outln!("verify    REJECTED [{}]: {r}", r.code());
            false
        }
    };

    let show = |p: &Path| p.display().to_string();
    outln!("files     (in {:.2} s)", d.elapsed.as_secs_f64());
    for (what, p) in [
        ("scenario", &files.scenario),
        ("plan", &files.plan),
        ("certificate", &files.certificate),
        ("signed body (RFC 8785)", &files.body),
        ("signature (raw 64 bytes)", &files.signature),
        ("public key", &files.public_key),
        ("secret key (0600)", &files.secret_key),
        ("report", &files.report),
        ("PR summary", &files.summary),
    ] {
        outln!("          {what:<26} {}", show(p));
    }
    outln!(
        "re-check  tubecert verify {} --pubkey {}",
        show(&files.certificate),
        show(&files.public_key)
    );
    outln!(
        "          openssl pkeyutl -verify -pubin -inkey {} -rawin -in {} -sigfile {}",
        show(&files.public_key),
        show(&files.body),
        show(&files.signature)
    );
    let certified = issued.body.verdict == CertificateVerdict::Certified;
    outln!(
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
