//! Writes the re-signed forgeries of a valid v2 certificate (issue 12) into
//! a directory with their manifest `expected.tsv`
//! (`FILE<TAB>EXPECT<TAB>POLICY<TAB>DESCRIPTION`):
//!
//! ```text
//! cargo run --release --example forge -- certificates/head-on-swap.json \
//!     certificates/TEST-ONLY-signing-key.pem certificates/tampered/resigned
//! ```
//! The key must be one `verify` trusts (here the TEST-ONLY key), so that only
//! re-derivation, consistency checks or a policy can reject the variants.
//! `tests/cert_resigned.rs` checks the committed directory.

#[path = "../tests/resigned/mod.rs"]
mod resigned;

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: forge CERT.json SECRET-KEY.pem OUTDIR";
    let cert = PathBuf::from(args.next().ok_or(usage)?);
    let key = PathBuf::from(args.next().ok_or(usage)?);
    let out = PathBuf::from(args.next().ok_or(usage)?);
    let text = std::fs::read_to_string(&cert)?;
    let key = tubecert::cert::keys::read_secret_key(&key)?;
    std::fs::create_dir_all(&out)?;
    let mut manifest = String::from("# file\texpect\tpolicy (JSON or -)\tdescription\n");
    for f in resigned::variants(&text, &key) {
        std::fs::write(out.join(format!("{}.json", f.name)), &f.text)?;
        manifest.push_str(&resigned::manifest_line(&f));
        manifest.push('\n');
        println!("{}.json: expect {}", f.name, f.expect);
    }
    std::fs::write(out.join("expected.tsv"), manifest)?;
    Ok(())
}
