//! The messages of issue 24 item 5, each named right: the signer of a DSSE
//! envelope around a certificate of another key, both key-id forms in a
//! policy, the file (not an empty field) in import errors, and numbers
//! written short at every magnitude.

use std::path::PathBuf;

#[path = "support/cli.rs"]
mod cli;
use cli::{s, text, tubecert};
use tubecert::cert::keys;

fn tmpdir(name: &str) -> PathBuf {
    cli::tmpdir("messages", name)
}

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/head-on-swap.toml");

/// A new scratch directory `name` with two key pairs and a certificate
/// signed by the first: the directory, the certificate, the first public
/// key, the second secret and public keys.
fn signed(name: &str) -> (PathBuf, PathBuf, PathBuf, PathBuf, PathBuf) {
    let dir = &tmpdir(name);
    for k in ["k1", "k2"] {
        let o = tubecert(&["keygen", "--out", s(&dir.join(k))]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let plan = dir.join("p.json");
    let o = tubecert(&["plan", SCENARIO, "-o", s(&plan), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let cert = dir.join("c.json");
    let o = tubecert(&[
        "certify",
        SCENARIO,
        "--plan",
        s(&plan),
        "--key",
        s(&dir.join("k1/tubecert.key")),
        "-o",
        s(&cert),
        "--cases",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    (
        dir.clone(),
        cert,
        dir.join("k1/tubecert.pub"),
        dir.join("k2/tubecert.key"),
        dir.join("k2/tubecert.pub"),
    )
}

#[test]
fn an_envelope_of_another_key_names_both_signers() {
    let (dir, cert, pub1, key2, pub2) = signed("envelope");
    let k2 = keys::read_secret_key(&key2).unwrap();
    let k1 = keys::read_public_key(&pub1).unwrap();
    let value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    let env = dir.join("c.intoto.json");
    std::fs::write(&env, tubecert::cert::attest::envelope(&value, &k2).unwrap()).unwrap();
    let o = tubecert(&["verify", s(&env), "--pubkey", s(&pub1), s(&pub2)]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(t.contains("envelope-signer-mismatch"), "{t}");
    assert!(
        t.contains(&format!("signed by {}", keys::key_id(&k2.verifying_key()))),
        "the envelope's signer: {t}"
    );
    assert!(
        t.contains(&format!(
            "names the signer {} (a key also given to verify)",
            keys::key_id(&k1)
        )),
        "the certificate's signer: {t}"
    );
    assert!(!t.contains("not given to verify ("), "{t}");
}

#[test]
fn a_policy_takes_the_signer_in_both_key_id_forms() {
    let (dir, cert, pub1, _, pub2) = signed("policy");
    let k1 = keys::read_public_key(&pub1).unwrap();
    let k2 = keys::read_public_key(&pub2).unwrap();
    let verify_signer = |id: &str| {
        tubecert(&[
            "verify",
            s(&cert),
            "--pubkey",
            s(&pub1),
            s(&pub2),
            "--signer-key-id",
            id,
        ])
    };
    for id in [
        keys::key_id(&k1),
        keys::spki_key_id(&k1),
        // Hex in upper case, as some tools print it.
        keys::spki_key_id(&k1).to_uppercase(),
    ] {
        let o = verify_signer(&id);
        assert_eq!(o.status.code(), Some(0), "{id}: {}", text(&o));
        // The same in a policy file.
        let policy = dir.join("policy.toml");
        std::fs::write(&policy, format!("signer_key_id = \"{id}\"\n")).unwrap();
        let o = tubecert(&[
            "verify",
            s(&cert),
            "--pubkey",
            s(&pub1),
            "--policy",
            s(&policy),
        ]);
        assert_eq!(o.status.code(), Some(0), "{id}: {}", text(&o));
    }
    for id in [keys::key_id(&k2), keys::spki_key_id(&k2)] {
        let o = verify_signer(&id);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(1), "{id}: {t}");
        assert!(
            t.contains(&format!("signed by {}", keys::key_id(&k1))),
            "{t}"
        );
    }
}

#[test]
fn import_errors_name_the_file_and_no_empty_field() {
    let dir = tmpdir("import");
    let root = env!("CARGO_MANIFEST_DIR");
    let mut v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{root}/scenarios/import/monomial-2d-clear.json"))
            .unwrap(),
    )
    .unwrap();
    let mut second = v["tubes"][0].clone();
    second["agent"] = "nobody".into();
    v["tubes"].as_array_mut().unwrap().push(second);
    let bad = dir.join("tubes.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let o = tubecert(&[
        "import",
        s(&bad),
        "--scenario",
        &format!("{root}/scenarios/import/monomial-2d.toml"),
        "-o",
        s(&dir.join("plan.json")),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.starts_with(&format!(
            "tubecert: {}: the plan does not match",
            bad.display()
        )),
        "{t}"
    );
    assert!(t.contains("tubes[1].agent"), "{t}");
    assert!(!t.contains(": : "), "{t}");
    let truncated = dir.join("cut.json");
    std::fs::write(&truncated, "{\"format\": \"tubecert-import/v1\"").unwrap();
    let o = tubecert(&["import", s(&truncated), "-o", s(&dir.join("plan.json"))]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    assert!(
        t.starts_with(&format!("tubecert: {}: JSON error", truncated.display())),
        "{t}"
    );
}

#[test]
fn check_writes_tiny_and_huge_numbers_short() {
    // min_width = 1e-300 and an input bound of 1e300: the side conditions
    // carry such numbers (the sampling limit w_min^2/(8 g_max kappa)).
    let dir = tmpdir("numbers");
    let text_of = |w: f64| {
        format!(
            "format = \"tubecert-scenario/v1\"\nname = \"tiny\"\ndimension = 2\nhorizon = 10.0\n\
             [arena]\nlo = [0.0, 0.0]\nhi = [10.0, 10.0]\n[[agents]]\nname = \"a\"\n\
             start = {{ lo = [1.0, 1.0], hi = [2.0, 2.0] }}\ntarget = {{ lo = [1.0, 1.0], hi = [2.0, 2.0] }}\n\
             deadline = 10.0\nradius = 0.0\nmin_width = {w:e}\nmax_width = 1.0\nsample_period = 0.001\ninput_bound = 1e300\n\
             dynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n"
        )
    };
    let sc = dir.join("tiny.toml");
    std::fs::write(&sc, text_of(1e-300)).unwrap();
    let plan = dir.join("tiny.json");
    let p = serde_json::json!({
        "format": "tubecert-plan/v1", "scenario": "tiny", "horizon": 10.0,
        "tubes": [{"agent": "a", "segments": [{"t0": 0.0, "t1": 10.0,
            "lower": [[1.0], [1.0]], "upper": [[2.0], [2.0]]}]}]
    });
    std::fs::write(&plan, p.to_string()).unwrap();
    let o = tubecert(&["check", s(&sc), s(&plan)]);
    let t = text(&o);
    assert!(matches!(o.status.code(), Some(0..=3)), "{t}");
    for line in t.lines() {
        for word in line.split(|c: char| c.is_whitespace() || c == ',' || c == '[') {
            let digits = word.chars().filter(char::is_ascii_digit).count();
            assert!(digits <= 24, "a number of {digits} digits: {word}\n{t}");
        }
    }
    assert!(t.contains("side condition a: sample period"), "{t}");
}
