//! `tubecert extract CERT.json [--scenario F] [--plan F] [--counterexamples DIR]
//! [--pubkey PUB.pem]`: the embedded documents of a certificate as files.
//!
//! Missing folders of the outputs are created.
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
//! The certificate is read without a tree (issue 12): strictly checked,
//! then its members as text (`&RawValue`), the contents made canonical from
//! their text and the counterexamples read one at a time, so a hostile file
//! costs about twice its size.
//!
//! Exit: `0` written; `1` the certificate does not verify or a hash does not
//! match; `2` bad input or I/O.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde::Deserialize;
use serde_json::value::RawValue;

use super::Exit;
use crate::cert::{keys, sha256_hex, verify};
use crate::falsify::counterexample::Counterexample;
use crate::term::outln;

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

/// The members `extract` reads, as text; any other member is skipped
/// unread, and a member of another shape is absent.
#[derive(Default, Deserialize)]
struct Members<'a> {
    #[serde(borrow, default)]
    scenario: Option<&'a RawValue>,
    #[serde(borrow, default)]
    plan: Option<&'a RawValue>,
    #[serde(borrow, default)]
    falsification: Option<&'a RawValue>,
}

/// `scenario` or `plan`: the content and its recorded hash.
#[derive(Deserialize)]
struct Embedded<'a> {
    #[serde(borrow)]
    content: &'a RawValue,
    sha256: String,
}

/// `falsification`: its counterexamples.
#[derive(Deserialize)]
struct Falsified<'a> {
    #[serde(borrow, default)]
    counterexamples: Option<&'a RawValue>,
}

/// `T` read from `raw`, or `None` if it has another shape.
fn lenient<'a, T: Deserialize<'a>>(raw: Option<&'a RawValue>) -> Option<T> {
    raw.and_then(|r| serde_json::from_str(r.get()).ok())
}

/// Runs `extract`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let name = args.certificate.display().to_string();
    let mut outputs = crate::output::Outputs::new();
    outputs.input("the certificate", &args.certificate);
    for p in &args.pubkeys {
        outputs.input("a public key (--pubkey)", p);
    }
    for (what, out) in [
        ("the scenario (--scenario)", &args.scenario),
        ("the plan (--plan)", &args.plan),
    ] {
        if let Some(p) = out {
            // The folders of an output are made, as `--counterexamples DIR` is.
            if let Some(parent) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                crate::output::create_dir(parent)?;
            }
            outputs.claim(what, p)?;
        }
    }
    let mut text = match super::verify::read_certificate(&args.certificate) {
        Ok(t) => t,
        Err(e) => return super::refuse(format_args!("tubecert extract: {name}: {e}")),
    };
    if let Err(e) = crate::json::check_strict(&text) {
        return super::refuse(format_args!("tubecert extract: {name}: {e}"));
    }
    if !args.pubkeys.is_empty() {
        let mut trusted = Vec::new();
        for p in &args.pubkeys {
            trusted.push(keys::read_public_key(p).context("reading a --pubkey")?);
        }
        match super::verify::open_envelope(text, &trusted) {
            Ok(Ok((certificate, key))) => {
                text = certificate;
                if let Some(key) = key {
                    trusted = vec![key];
                }
            }
            Ok(Err(e)) => {
                outln!("{name}: REJECTED [{}]: {e}", e.code());
                return Ok(Exit::Failed);
            }
            Err(e) => return super::refuse(format_args!("tubecert extract: {name}: {e}")),
        }
        if let Err(r) = verify::verify_text(&text, &trusted, &verify::NoWitnessChecker) {
            outln!("{name}: REJECTED [{}]: {r}", r.code());
            return Ok(Exit::Failed);
        }
    }
    // (serde would read a struct from an array too)
    let members: Members = if text.trim_start().starts_with('{') {
        serde_json::from_str(&text).unwrap_or_default()
    } else {
        Members::default()
    };
    for (what, part, out) in [
        ("scenario", members.scenario, &args.scenario),
        ("plan", members.plan, &args.plan),
    ] {
        let Some(out) = out else { continue };
        let Some(part) = lenient::<Embedded>(part) else {
            return super::refuse(format_args!(
                "tubecert extract: {name}: no {what}.content and {what}.sha256"
            ));
        };
        let bytes = match crate::canonical::canonical_text(part.content.get()) {
            Ok(b) => b.into_bytes(),
            Err(e) => {
                outln!("{name}: {what}.content has no canonical form: {e}");
                return Ok(Exit::Failed);
            }
        };
        let digest = sha256_hex(&bytes);
        if digest != part.sha256 {
            let recorded = crate::term::truncate(&crate::term::sanitize(&part.sha256), 80);
            outln!("{name}: {what}.sha256 is {recorded} but the content hashes to {digest}");
            return Ok(Exit::Failed);
        }
        crate::output::write(out, &bytes)?;
        outln!("{what}: {} (sha256 {digest})", out.display());
    }
    if let Some(dir) = &args.counterexamples {
        let list = lenient::<Falsified>(members.falsification).and_then(|f| f.counterexamples);
        crate::output::create_dir(dir)?;
        let written = match list {
            Some(list) => match write_counterexamples(list, dir, &mut outputs) {
                Ok(n) => n,
                Err(Unwritten::Bad(i, e)) => {
                    return super::refuse(format_args!(
                        "tubecert extract: {name}: falsification.counterexamples[{i}]: {e}"
                    ));
                }
                Err(Unwritten::Io(e)) => {
                    return Err(e).with_context(|| format!("writing into {}", dir.display()))
                }
            },
            None => 0,
        };
        if written == 0 {
            outln!("counterexamples: none in this certificate");
        }
    }
    Ok(Exit::Ok)
}

/// Why a counterexample was not written.
enum Unwritten {
    /// The one at this index does not read as a counterexample.
    Bad(usize, String),
    /// Writing it failed (or its file is an input).
    Io(crate::output::OutputError),
}

/// Writes each counterexample of the JSON list `list` into `dir` as it is
/// read (one at a time), printing its file; the number written. Not a list:
/// none. Each file is claimed among the command's `outputs` first.
fn write_counterexamples(
    list: &RawValue,
    dir: &Path,
    outputs: &mut crate::output::Outputs,
) -> Result<usize, Unwritten> {
    struct Each<'d>(&'d Path, &'d mut crate::output::Outputs);
    impl<'de> serde::de::Visitor<'de> for Each<'_> {
        type Value = Result<usize, Unwritten>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a list of counterexamples")
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> Result<Self::Value, A::Error> {
            let mut i = 0;
            while let Some(item) = seq.next_element::<&'de RawValue>()? {
                let stop = match Counterexample::from_json_str(item.get()) {
                    Ok(cx) => match cx.save(self.0, self.1) {
                        Ok(path) => {
                            let agent = crate::term::sanitize(&cx.agent);
                            outln!("counterexample: {} (agent {agent})", path.display());
                            None
                        }
                        Err(e) => Some(Unwritten::Io(e)),
                    },
                    Err(e) => Some(Unwritten::Bad(i, e.to_string())),
                };
                if let Some(stop) = stop {
                    // The reader wants the list to its end.
                    while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {}
                    return Ok(Err(stop));
                }
                i += 1;
            }
            Ok(Ok(i))
        }
    }
    use serde::Deserializer as _;
    let mut de = serde_json::Deserializer::from_str(list.get());
    de.deserialize_seq(Each(dir, outputs)).unwrap_or(Ok(0))
}
