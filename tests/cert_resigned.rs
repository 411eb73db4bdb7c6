//! Re-signed forgeries (issue 12): a certificate edited and signed again
//! with a trusted key must still be rejected for its own reason — by
//! re-derivation (side conditions, windows), consistency (campaign,
//! negotiation log, names) or the verifier's policy. Checks the committed
//! `certificates/tampered/resigned/` and the same variants made afresh from
//! the golden certificate.

mod resigned;

use std::path::Path;

use serde_json::Value;
use tubecert::cert::keys;
use tubecert::cert::obligations::TrustedWitnessChecker;
use tubecert::cert::policy::Policy;
use tubecert::cert::verify::{verify_text, Rejection};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn outcome(text: &str, policy: Option<&Value>) -> String {
    let key =
        keys::read_public_key(&Path::new(ROOT).join("certificates/TEST-ONLY-signing-key.pub.pem"))
            .unwrap();
    let policy: Policy = policy
        .map(|p| Policy::from_text(&p.to_string(), true).expect("a valid policy"))
        .unwrap_or_default();
    match verify_text(text, &[key], &TrustedWitnessChecker) {
        Err(r) => r.code().to_string(),
        Ok(v) => {
            let violations = policy.violations(&v);
            if violations.is_empty() {
                "verifies".into()
            } else {
                Rejection::PolicyViolation {
                    detail: violations.join("; "),
                }
                .code()
                .to_string()
            }
        }
    }
}

#[test]
fn fresh_forgeries_of_the_golden_certificate_are_rejected_for_their_reason() {
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("certificates/head-on-swap.json")).unwrap();
    let key =
        keys::read_secret_key(&Path::new(ROOT).join("certificates/TEST-ONLY-signing-key.pem"))
            .unwrap();
    let variants = resigned::variants(&text, &key);
    assert!(variants.len() >= 20);
    let mut bad = Vec::new();
    for f in &variants {
        let got = outcome(&f.text, f.policy.as_ref());
        if got != f.expect {
            bad.push(format!("{}: expected {}, got {got}", f.name, f.expect));
        }
        // Without its policy, a policy variant is an authentic certificate.
        if f.policy.is_some() && f.name != "signer-not-pinned" {
            assert_eq!(outcome(&f.text, None), "verifies", "{}", f.name);
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn committed_forgeries_get_their_listed_outcome() {
    let dir = Path::new(ROOT).join("certificates/tampered/resigned");
    let manifest = std::fs::read_to_string(dir.join("expected.tsv")).unwrap();
    let mut n = 0;
    let mut bad = Vec::new();
    for line in manifest
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let cols: Vec<&str> = line.split('\t').collect();
        assert_eq!(cols.len(), 4, "{line}");
        let text = std::fs::read_to_string(dir.join(cols[0])).unwrap();
        let policy: Option<Value> =
            (cols[2] != "-").then(|| serde_json::from_str(cols[2]).unwrap());
        let got = outcome(&text, policy.as_ref());
        if got != cols[1] {
            bad.push(format!("{}: expected {}, got {got}", cols[0], cols[1]));
        }
        n += 1;
    }
    assert!(n >= 20, "{n} variants");
    assert!(bad.is_empty(), "{bad:#?}");
}

#[test]
fn a_large_forged_certificate_is_rejected_at_the_signature() {
    // ~6.4 MB of agents and obligation records with both hashes recomputed:
    // the signature fails, and it is checked before anything that grows
    // faster than the file (timing: `cargo run --release --example dos_verify`).
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("certificates/head-on-swap.json")).unwrap();
    let forged = resigned::forged_large(&text, 6_400_000);
    assert!(forged.len() > 5_000_000, "{}", forged.len());
    assert_eq!(outcome(&forged, None), "bad-signature");
}
