//! The committed certificates (`certificates/`): every golden certificate
//! verifies with the committed test-only public key and the trusted witness
//! checker, covers every solvable scenario, and every tampered variant in
//! `certificates/tampered/` gets exactly the outcome listed for it.

use std::path::Path;

use tubecert::cert::keys;
use tubecert::cert::model::CertificateVerdict;
use tubecert::cert::obligations::{FullRecheck, TrustedWitnessChecker};
#[path = "support/tamper.rs"]
mod tamper;
use tubecert::cert::verify::verify_text;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const SOLVABLE: [&str; 4] = [
    "paper-robots-2d",
    "paper-drones-3d",
    "example1-four-agents",
    "head-on-swap",
];

fn test_key() -> ed25519_dalek::VerifyingKey {
    keys::read_public_key(&Path::new(ROOT).join("certificates/TEST-ONLY-signing-key.pub.pem"))
        .expect("the committed test public key reads")
}

/// The text of the certificate at `rel` and what verifying it with `key` and
/// the trusted witness checker gives (a panic naming the file if it does not
/// read or verify).
fn golden(rel: &str, key: ed25519_dalek::VerifyingKey) -> (String, tubecert::cert::Verified) {
    let path = Path::new(ROOT).join(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v = verify_text(&text, &[key], &TrustedWitnessChecker)
        .unwrap_or_else(|r| panic!("{rel}: rejected: {r}"));
    (text, v)
}

#[test]
fn every_solvable_scenario_has_a_verifying_certified_certificate() {
    let key = test_key();
    for name in SOLVABLE {
        let (text, v) = golden(&format!("certificates/{name}.json"), key);
        assert_eq!(v.body.verdict, CertificateVerdict::Certified, "{name}");
        // The embedded scenario is the one in scenarios/.
        let s = tubecert::scenario::load(&Path::new(ROOT).join(format!("scenarios/{name}.toml")))
            .unwrap();
        assert_eq!(v.body.scenario.sha256, s.canonical_sha256(), "{name}");
        // Re-deriving everything from scratch agrees.
        let full = FullRecheck {
            settings: tubecert::check::Settings::default(),
        };
        verify_text(&text, &[key], &full).unwrap_or_else(|r| panic!("{name}: --full: {r}"));
    }
}

#[test]
fn every_tampered_certificate_is_rejected_for_its_own_reason() {
    let dir = Path::new(ROOT).join("certificates/tampered");
    let checked = tamper::check_dir(&dir, &[test_key()], &TrustedWitnessChecker)
        .expect("the tampered directory reads");
    assert!(checked.len() >= 12, "only {} variants", checked.len());
    let bad: Vec<String> = checked
        .iter()
        .filter(|c| !c.ok())
        .map(|c| format!("{}: expected {}, got {}", c.file, c.expected, c.got))
        .collect();
    assert!(bad.is_empty(), "{bad:#?}");
    let rejections = checked.iter().filter(|c| c.expected != "verifies").count();
    assert!(rejections >= 10, "{rejections} rejections");
}

#[test]
fn v1_certificates_still_verify() {
    // Copies of the golden certificates as they were before the v2 format
    // (`certificates/v1/`): verify keeps reading v1.
    let key = test_key();
    let mut n = 0;
    for name in SOLVABLE {
        let (text, v) = golden(&format!("certificates/v1/{name}.json"), key);
        assert_eq!(v.version, tubecert::cert::model::FormatVersion::V1);
        assert_eq!(v.body.verdict, CertificateVerdict::Certified, "{name}");
        let agents = v.scenario.agents.len();
        let pairs = v
            .body
            .obligations
            .iter()
            .filter(|o| o.kind == "pair")
            .count();
        assert_eq!(
            pairs,
            agents * (agents - 1) / 2,
            "{name}: one record per pair"
        );
        assert!(v.body.evidence.is_none());
        let full = FullRecheck {
            settings: tubecert::cert::export::recorded_settings(&text).unwrap(),
        };
        verify_text(&text, &[key], &full).unwrap_or_else(|r| panic!("v1 {name}: --full: {r}"));
        n += 1;
    }
    assert_eq!(n, SOLVABLE.len());
    // The goldens themselves are v3.
    let text =
        std::fs::read_to_string(Path::new(ROOT).join("certificates/head-on-swap.json")).unwrap();
    let v = verify_text(&text, &[key], &TrustedWitnessChecker).unwrap();
    assert_eq!(v.version, tubecert::cert::model::FormatVersion::V3);
    assert_eq!(
        v.body.evidence,
        Some(tubecert::cert::model::Evidence::current())
    );
}

#[test]
fn v2_certificates_still_verify() {
    // Copies of the golden certificates as they were before the v3 format
    // (`certificates/v2/`): pairs in bulk, every per-agent obligation with
    // its own record, no bound campaign.
    let key = test_key();
    for name in SOLVABLE {
        let (text, v) = golden(&format!("certificates/v2/{name}.json"), key);
        assert_eq!(v.version, tubecert::cert::model::FormatVersion::V2);
        assert_eq!(v.body.verdict, CertificateVerdict::Certified, "{name}");
        assert!(
            v.body.obligations.iter().all(|o| o.kind != "bulk"),
            "{name}"
        );
        assert!(v.body.falsification.campaign.is_none(), "{name}");
        let full = FullRecheck {
            settings: tubecert::cert::export::recorded_settings(&text).unwrap(),
        };
        verify_text(&text, &[key], &full).unwrap_or_else(|r| panic!("v2 {name}: --full: {r}"));
    }
}

#[test]
fn golden_certificates_are_version_3_with_pairs_and_per_agent_obligations_in_bulk() {
    for name in SOLVABLE {
        let path = Path::new(ROOT).join(format!("certificates/{name}.json"));
        let text = std::fs::read_to_string(&path).expect("reads");
        let v = verify_text(&text, &[test_key()], &TrustedWitnessChecker).expect("verifies");
        assert_eq!(v.body.format, "tubecert-certificate/v3", "{name}");
        assert!(
            v.body.obligations.iter().any(|o| o.kind == "bulk"),
            "{name}"
        );
        let c = v
            .body
            .falsification
            .campaign
            .as_ref()
            .expect("a bound campaign");
        assert_eq!(c.plan_sha256, v.body.plan.sha256, "{name}");
        assert_eq!(
            v.body
                .obligations
                .iter()
                .filter(|o| o.id == "pairs/broad")
                .count(),
            1,
            "{name}"
        );
    }
}
