//! `tubecert attest CERT.json --key KEY -o CERT.intoto.json`: the in-toto
//! Statement v1 of a certificate in a DSSE envelope ([`crate::cert::attest`]),
//! signed with the certificate's own key.
//!
//! The certificate is verified first (against the key's public half), so an
//! attestation is never made for a certificate that does not verify.
//!
//! Exit: `0` written; `1` the certificate does not verify under the key;
//! `2` bad input or I/O.

use std::path::PathBuf;

use anyhow::Context as _;

use super::{keysource, Exit};
use crate::cert::{attest, keys, verify};
use crate::term::{errln, outln};

/// Arguments of `attest`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The signed certificate.
    pub certificate: PathBuf,
    /// Secret key that signed it (PKCS#8 PEM file, `-` for standard input; default: $TUBECERT_KEY).
    #[arg(long)]
    pub key: Option<PathBuf>,
    /// Refuse a secret key file that group or others may read.
    #[arg(long)]
    pub strict: bool,
    /// Where to write the envelope [default: CERT with `.intoto.json` in place of `.json`].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `attest`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| super::certify::attestation_file(&args.certificate));
    let mut outputs = crate::output::Outputs::new();
    outputs.input("the certificate", &args.certificate);
    if let Some(k) = &args.key {
        outputs.input("the secret key (--key)", k);
    }
    outputs.claim("the attestation (-o)", &out)?;
    let key = match keysource::load(args.key.as_deref(), args.strict) {
        Ok(k) => k,
        Err(e) => return super::refuse(format_args!("tubecert attest: {e}")),
    };
    let text = match super::verify::read_certificate(&args.certificate) {
        Ok(t) => t,
        Err(e) => {
            return super::refuse(format_args!(
                "tubecert attest: {}: {e}",
                args.certificate.display()
            ))
        }
    };
    if let Err(r) = verify::verify_text(&text, &[key.verifying_key()], &verify::NoWitnessChecker) {
        errln!(
            "tubecert attest: {}: does not verify under this key [{}]: {r}",
            args.certificate.display(),
            r.code()
        );
        return Ok(Exit::Failed);
    }
    let cert = crate::json::parse_strict(&text).context("re-reading the certificate")?;
    let env = attest::envelope(&cert, &key)?;
    crate::output::write(&out, env)?;
    outln!(
        "{}: attestation written to {} (key {}, {})",
        args.certificate.display(),
        out.display(),
        keys::key_id(&key.verifying_key()),
        keys::spki_key_id(&key.verifying_key())
    );
    Ok(Exit::Ok)
}
