//! Makes the tampered variants of a valid certificate (issue 7,
//! `certificates/tampered/`), each with the rejection it must get, and
//! checks them when given the trusted public key(s).
//!
//! ```text
//! cargo run --example tamper -- CERT.json OUTDIR [--pubkey PUB.pem]...
//! ```
//! Writes `OUTDIR/<variant>.json` and `OUTDIR/expected.tsv` (one line per
//! variant: `FILE<TAB>EXPECT<TAB>DESCRIPTION`, `EXPECT` being `verifies` or a
//! `tubecert verify` rejection code; `tamper::check_dir` checks a directory
//! against it). With `--pubkey`, every
//! variant is verified and the program exits 1 if any outcome differs from
//! its expectation.

use std::path::PathBuf;
use std::process::ExitCode;

use tubecert::cert::obligations::TrustedWitnessChecker;
#[path = "../tests/support/tamper.rs"]
mod tamper;
use tubecert::cert::verify::verify_text;

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("tamper: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<ExitCode, Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: tamper CERT.json OUTDIR [--pubkey PUB.pem]...";
    let cert = PathBuf::from(args.next().ok_or(usage)?);
    let out = PathBuf::from(args.next().ok_or(usage)?);
    let mut keys = Vec::new();
    while let Some(a) = args.next() {
        if a != "--pubkey" {
            return Err(format!("unexpected argument {a:?}; {usage}").into());
        }
        let p = PathBuf::from(args.next().ok_or(usage)?);
        keys.push(tubecert::cert::keys::read_public_key(&p)?);
    }
    let text = std::fs::read_to_string(&cert).map_err(|e| format!("{}: {e}", cert.display()))?;
    if !keys.is_empty() {
        verify_text(&text, &keys, &TrustedWitnessChecker)
            .map_err(|r| format!("{} does not verify to begin with: {r}", cert.display()))?;
    }
    let variants = tamper::variants(&text)?;
    tamper::write_variants(&out, &variants)?;
    let mut ok = true;
    for v in &variants {
        let file = out.join(format!("{}.json", v.name));
        if keys.is_empty() {
            println!("{}: expect {}", file.display(), v.expect.as_str());
            continue;
        }
        let got = match verify_text(&v.text, &keys, &TrustedWitnessChecker) {
            Ok(_) => "verifies".to_string(),
            Err(r) => r.code().to_string(),
        };
        let mark = if got == v.expect.as_str() {
            "ok"
        } else {
            "MISMATCH"
        };
        ok &= got == v.expect.as_str();
        println!(
            "{}: expect {}, got {got}: {mark}",
            file.display(),
            v.expect.as_str()
        );
    }
    println!(
        "wrote {} variants and {} to {}",
        variants.len(),
        tamper::EXPECTED_FILE,
        out.display()
    );
    Ok(if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
