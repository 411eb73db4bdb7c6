//! `tubecert extract CERT.json [--scenario F] [--plan F] [--counterexamples DIR]
//! [--pubkey PUB.pem]`: the embedded documents of a certificate as files.
//!
//! - `--scenario F` / `--plan F`: the RFC 8785 canonical JSON of
//!   `scenario.content` / `plan.content`, byte for byte the text whose
//!   SHA-256 the certificate records (`sha256sum F` prints
//!   `scenario.sha256` / `plan.sha256`); `tubecert check F_SCENARIO F_PLAN`
//!   and `falsify` read them as they are;
//! - `--counterexamples DIR`: every counterexample of
//!   `falsification.counterexamples`, each as the counterexample file the
//!   falsifier writes (`tubecert falsify F_SCENARIO F_PLAN --replay FILE`
//!   replays it);
//! - `--pubkey PUB.pem`: verify the certificate first (as `verify` does);
//!   without it, the recorded hashes are still checked against the content.
//!
//! A DSSE attestation (`tubecert attest`) is accepted in place of the
//! certificate when `--pubkey` is given (its envelope is checked first).
//!
//! Exit: `0` written; `1` the certificate does not verify or a hash does not
//! match; `2` bad input or I/O.

use std::path::PathBuf;

use anyhow::Context as _;
use serde_json::Value;

use super::Exit;
use crate::cert::{attest, canonical, keys, sha256_hex, verify};
use crate::falsify::counterexample::Counterexample;

/// Arguments of `extract`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The certificate (or, with --pubkey, its DSSE attestation).
    pub certificate: PathBuf,
    /// Write the embedded scenario (canonical JSON) here.
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Write the embedded plan (canonical JSON) here.
    #[arg(long, value_name = "FILE")]
    pub plan: Option<PathBuf>,
    /// Write every embedded counterexample into this directory.
    #[arg(long, value_name = "DIR")]
    pub counterexamples: Option<PathBuf>,
    /// Verify the certificate against these public keys first.
    #[arg(long = "pubkey", num_args = 1..)]
    pub pubkeys: Vec<PathBuf>,
}

/// Runs `extract`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let name = args.certificate.display().to_string();
    let mut text = match super::verify::read_certificate(&args.certificate) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("tubecert extract: {name}: {e}");
            return Ok(Exit::BadInput);
        }
    };
    let mut value = match crate::json::parse_strict(&text) {
        Ok(v) => v,
        Err(e) => {
            eprintln!("tubecert extract: {name}: {e}");
            return Ok(Exit::BadInput);
        }
    };
    if !args.pubkeys.is_empty() {
        let mut trusted = Vec::new();
        for p in &args.pubkeys {
            trusted.push(keys::read_public_key(p).context("reading a --pubkey")?);
        }
        if attest::is_envelope(&value) {
            match attest::open(&value, &trusted) {
                Ok(o) => {
                    trusted = vec![o.key];
                    text = o.certificate;
                    value = crate::json::parse_strict(&text).context("the predicate")?;
                }
                Err(e) => {
                    println!("{name}: REJECTED [{}]: {e}", e.code());
                    return Ok(Exit::Failed);
                }
            }
        }
        if let Err(r) = verify::verify_text(&text, &trusted, &verify::NoWitnessChecker) {
            println!("{name}: REJECTED [{}]: {r}", r.code());
            return Ok(Exit::Failed);
        }
    }
    for (what, out) in [("scenario", &args.scenario), ("plan", &args.plan)] {
        let Some(out) = out else { continue };
        let (Some(content), Some(recorded)) = (
            value.pointer(&format!("/{what}/content")),
            value
                .pointer(&format!("/{what}/sha256"))
                .and_then(Value::as_str),
        ) else {
            eprintln!("tubecert extract: {name}: no {what}.content and {what}.sha256");
            return Ok(Exit::BadInput);
        };
        let bytes = match canonical::to_canonical_bytes(content) {
            Ok(b) => b,
            Err(e) => {
                println!("{name}: {what}.content has no canonical form: {e}");
                return Ok(Exit::Failed);
            }
        };
        let digest = sha256_hex(&bytes);
        if digest != recorded {
            println!("{name}: {what}.sha256 is {recorded} but the content hashes to {digest}");
            return Ok(Exit::Failed);
        }
        std::fs::write(out, &bytes).with_context(|| format!("writing {}", out.display()))?;
        println!("{what}: {} (sha256 {digest})", out.display());
    }
    if let Some(dir) = &args.counterexamples {
        let list = value
            .pointer("/falsification/counterexamples")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        for (i, v) in list.iter().enumerate() {
            let cx = match Counterexample::from_json_str(&v.to_string()) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("tubecert extract: {name}: falsification.counterexamples[{i}]: {e}");
                    return Ok(Exit::BadInput);
                }
            };
            let path = cx
                .save(dir)
                .with_context(|| format!("writing into {}", dir.display()))?;
            println!("counterexample: {} (agent {})", path.display(), cx.agent);
        }
        if list.is_empty() {
            println!("counterexamples: none in this certificate");
        }
    }
    Ok(Exit::Ok)
}
