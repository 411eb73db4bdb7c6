//! `tubecert keygen` and `tubecert verify` as a user runs them: file modes,
//! exit codes, reports, and an independent check of the signature with
//! `openssl pkeyutl` on the dumped canonical body.

#[path = "support/cli.rs"]
mod cli;
#[path = "cert_common/mod.rs"]
mod common;
use cli::{s, tubecert};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use tubecert::cert::model::ObligationVerdict;

fn tmpdir(name: &str) -> PathBuf {
    cli::tmpdir("cli", name)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A new scratch directory `name` and, in it, the public key of test key 1.
fn with_pub1(name: &str) -> (PathBuf, PathBuf) {
    let dir = tmpdir(name);
    let pub1 = write_pub(&dir, 1);
    (dir, pub1)
}

fn write_pub(dir: &Path, n: u8) -> PathBuf {
    let p = dir.join(format!("key{n}.pub"));
    std::fs::write(
        &p,
        tubecert::cert::keys::public_key_pem(&common::key(n).verifying_key()),
    )
    .unwrap();
    p
}

/// Asserts that `key` is readable by its owner only (0600; nothing off Unix).
fn assert_secret_mode(key: &Path) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(key).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600, "mode {mode:o}");
    }
    let _ = key;
}

#[test]
fn keygen_writes_a_0600_secret_key_and_never_prints_it() {
    let dir = tmpdir("keygen");
    let out = dir.join("keys");
    let o = tubecert(&["keygen", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let secret = std::fs::read_to_string(out.join("tubecert.key")).unwrap();
    assert!(secret.starts_with("-----BEGIN PRIVATE KEY-----\n"));
    let pubkey = std::fs::read_to_string(out.join("tubecert.pub")).unwrap();
    assert!(pubkey.starts_with("-----BEGIN PUBLIC KEY-----\n"));
    // Nothing of the secret's base64 on stdout or stderr.
    let b64 = secret.lines().nth(1).unwrap();
    assert!(!stdout(&o).contains(b64) && !stderr(&o).contains(b64));
    assert!(!stdout(&o).contains("BEGIN PRIVATE KEY"));
    let vk = tubecert::cert::keys::read_public_key(&out.join("tubecert.pub")).unwrap();
    let sk = tubecert::cert::keys::read_secret_key(&out.join("tubecert.key")).unwrap();
    assert_eq!(sk.verifying_key(), vk);
    assert!(
        stdout(&o).contains(&tubecert::cert::keys::key_id(&vk)),
        "{}",
        stdout(&o)
    );
    assert_secret_mode(&out.join("tubecert.key"));
    // A second run refuses to overwrite, and leaves the key alone.
    let o = tubecert(&["keygen", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("already exists"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("tubecert.key")).unwrap(),
        secret
    );
    // --force replaces it, still 0600.
    let o = tubecert(&["keygen", "--out", s(&out), "--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_ne!(
        std::fs::read_to_string(out.join("tubecert.key")).unwrap(),
        secret
    );
    assert_secret_mode(&out.join("tubecert.key"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn verify_exit_codes_and_reports() {
    let (dir, pub1) = with_pub1("verify");
    let good = dir.join("good.json");
    std::fs::write(
        &good,
        common::certificate_text(&common::body(), &common::key(1)),
    )
    .unwrap();
    let other = dir.join("other-key.json");
    std::fs::write(
        &other,
        common::certificate_text(&common::body(), &common::key(2)),
    )
    .unwrap();
    let refuted = dir.join("refuted.json");
    let body = common::body_with(ObligationVerdict::Refuted, common::falsification());
    std::fs::write(&refuted, common::certificate_text(&body, &common::key(1))).unwrap();
    let inconclusive = dir.join("inconclusive.json");
    let body = common::body_with(ObligationVerdict::Inconclusive, common::falsification());
    std::fs::write(
        &inconclusive,
        common::certificate_text(&body, &common::key(1)),
    )
    .unwrap();

    let o = tubecert(&["verify", s(&good), "--pubkey", s(&pub1)]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("verified: verdict certified"),
        "{}",
        stdout(&o)
    );

    let o = tubecert(&["verify", s(&inconclusive), "--pubkey", s(&pub1)]);
    assert_eq!(o.status.code(), Some(3), "{}", stdout(&o));

    let junit = dir.join("junit.xml");
    let o = tubecert(&[
        "verify",
        s(&good),
        s(&other),
        s(&refuted),
        "--pubkey",
        s(&pub1),
        "--junit",
        s(&junit),
        "--format",
        "json",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let report: Value = serde_json::from_str(&stdout(&o)).expect("one JSON document on stdout");
    let certs = report["certificates"].as_array().unwrap();
    assert_eq!(certs.len(), 3);
    assert_eq!(certs[0]["verified"], true);
    assert_eq!(certs[0]["verdict"], "certified");
    assert_eq!(certs[1]["verified"], false);
    assert_eq!(certs[1]["reason"]["code"], "unknown-key");
    assert_eq!(certs[2]["verified"], true);
    assert_eq!(certs[2]["verdict"], "refuted");
    let xml = std::fs::read_to_string(&junit).unwrap();
    // One suite per certificate, each opening with `certificate/verify`;
    // verified certificates also list their obligations (issue 13).
    assert_eq!(xml.matches("<testsuite ").count(), 3, "{xml}");
    assert_eq!(
        xml.matches("name=\"certificate/verify\"").count(),
        3,
        "{xml}"
    );
    assert!(xml.contains("classname=\"tubecert.verify.pair\""), "{xml}");
    let suites: Vec<&str> = xml.split("<testsuite ").skip(1).collect();
    assert!(suites[0].contains("failures=\"0\" errors=\"0\""), "{xml}");
    assert!(suites[1].contains("tests=\"1\" failures=\"1\""), "{xml}");
    assert!(xml.contains("type=\"unknown-key\""), "{xml}");
    assert!(xml.contains("type=\"verdict-refuted\""), "{xml}");

    // Both keys given: the other-key certificate now verifies too.
    let pub2 = write_pub(&dir, 2);
    let o = tubecert(&[
        "verify",
        s(&good),
        s(&other),
        "--pubkey",
        s(&pub1),
        s(&pub2),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));

    // Unreadable certificate: 2, and the batch keeps going.
    let o = tubecert(&[
        "verify",
        s(&dir.join("missing.json")),
        s(&good),
        "--pubkey",
        s(&pub1),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stdout(&o).contains("good.json: verified"), "{}", stdout(&o));

    // A secret key given as --pubkey: 2, with the reason.
    let sk = dir.join("secret.pem");
    std::fs::write(
        &sk,
        tubecert::cert::keys::secret_key_pem(&common::key(1)).as_bytes(),
    )
    .unwrap();
    let o = tubecert(&["verify", s(&good), "--pubkey", s(&sk)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("secret (private) key"),
        "{}",
        stderr(&o)
    );

    // --dump-canonical needs exactly one certificate.
    let o = tubecert(&[
        "verify",
        s(&good),
        s(&good),
        "--pubkey",
        s(&pub1),
        "--dump-canonical",
        s(&dir.join("c.bin")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("exactly one certificate"),
        "{}",
        stderr(&o)
    );

    // --quiet prints nothing for a certified certificate.
    let o = tubecert(&["verify", s(&good), "--pubkey", s(&pub1), "--quiet"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stdout(&o), "");

    // A garbled certificate is a rejection (1) naming the reason.
    let bad = dir.join("garbled.json");
    std::fs::write(&bad, "{\"format\": ").unwrap();
    let o = tubecert(&["verify", s(&bad), "--pubkey", s(&pub1)]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("REJECTED [syntax]"), "{}", stdout(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dump_canonical_is_verified_by_openssl() {
    let (dir, pub1) = with_pub1("openssl");
    let cert = dir.join("cert.json");
    let text = common::certificate_text(&common::body(), &common::key(1));
    std::fs::write(&cert, &text).unwrap();
    let canon = dir.join("canon.bin");
    let sig_dump = dir.join("sig-dump.bin");
    let o = tubecert(&[
        "verify",
        s(&cert),
        "--pubkey",
        s(&pub1),
        "--dump-canonical",
        s(&canon),
        "--dump-signature",
        s(&sig_dump),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let dumped = std::fs::read(&canon).unwrap();
    assert_eq!(
        dumped,
        tubecert::cert::canonical::to_canonical_bytes(&common::body().to_json_value()).unwrap()
    );
    // Decode the base64 signature ourselves; it matches --dump-signature.
    use base64::Engine as _;
    let v: Value = serde_json::from_str(&text).unwrap();
    let sig = base64::engine::general_purpose::STANDARD
        .decode(v["signature"]["value"].as_str().unwrap())
        .unwrap();
    assert_eq!(sig.len(), 64);
    assert_eq!(std::fs::read(&sig_dump).unwrap(), sig);
    let sig_file = dir.join("sig.bin");
    std::fs::write(&sig_file, &sig).unwrap();

    let openssl = |inkey: &Path, input: &Path| {
        Command::new("openssl")
            .args([
                "pkeyutl",
                "-verify",
                "-pubin",
                "-inkey",
                s(inkey),
                "-rawin",
                "-in",
                s(input),
                "-sigfile",
            ])
            .arg(&sig_file)
            .output()
    };
    let o = match openssl(&pub1, &canon) {
        Ok(o) => o,
        Err(e) => {
            println!("note: openssl not runnable ({e}); skipping the independent signature check");
            let _ = std::fs::remove_dir_all(&dir);
            return;
        }
    };
    assert!(
        o.status.success(),
        "openssl rejected: {}{}",
        stdout(&o),
        stderr(&o)
    );
    assert!(
        stdout(&o).contains("Signature Verified Successfully"),
        "{}",
        stdout(&o)
    );
    // One byte changed: openssl refuses too.
    let mut bytes = dumped.clone();
    let i = bytes.iter().position(|&b| b == b'4').unwrap();
    bytes[i] = b'5';
    let tampered = dir.join("tampered.bin");
    std::fs::write(&tampered, bytes).unwrap();
    let o = openssl(&pub1, &tampered).unwrap();
    assert!(!o.status.success(), "openssl accepted a changed body");
    // Another key: openssl refuses.
    let pub2 = write_pub(&dir, 2);
    let o = openssl(&pub2, &canon).unwrap();
    assert!(!o.status.success(), "openssl accepted another key");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn openssl_generated_keys_sign_and_verify() {
    let dir = tmpdir("openssl-keys");
    let sk = dir.join("k.pem");
    let pk = dir.join("k.pub");
    let gen = Command::new("openssl")
        .args(["genpkey", "-algorithm", "ed25519", "-out", s(&sk)])
        .output();
    match gen {
        Ok(o) if o.status.success() => {}
        other => {
            println!("note: openssl genpkey unavailable ({other:?}); skipping");
            let _ = std::fs::remove_dir_all(&dir);
            return;
        }
    }
    let o = Command::new("openssl")
        .args(["pkey", "-in", s(&sk), "-pubout", "-out", s(&pk)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let key =
        tubecert::cert::keys::read_secret_key(&sk).expect("openssl's PKCS#8 Ed25519 key reads");
    let vk = tubecert::cert::keys::read_public_key(&pk).expect("openssl's SPKI Ed25519 key reads");
    assert_eq!(key.verifying_key(), vk);
    let cert = dir.join("cert.json");
    std::fs::write(&cert, common::certificate_text(&common::body(), &key)).unwrap();
    let o = tubecert(&["verify", s(&cert), "--pubkey", s(&pk)]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // An RSA key is named as the wrong algorithm.
    let rsa = dir.join("rsa.pem");
    let o = Command::new("openssl")
        .args([
            "genpkey",
            "-algorithm",
            "rsa",
            "-pkeyopt",
            "rsa_keygen_bits:1024",
            "-out",
            s(&rsa),
        ])
        .output()
        .unwrap();
    if o.status.success() {
        let err = tubecert::cert::keys::read_secret_key(&rsa).unwrap_err();
        assert!(
            matches!(err, tubecert::cert::keys::KeyError::WrongAlgorithm { .. }),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A generated team with an input bound: its side conditions hold numbers
/// such as a drift of `0.0` and a bound of `1.0`, which the certificate
/// writes as `0` and `1` (canonical JSON). `verify` recomputes the side
/// conditions and must compare them as signed, not as trees whose number
/// kinds differ (it rejected every such certificate as
/// `side-condition-mismatch`).
#[test]
fn a_generated_team_with_an_input_bound_is_certified_and_verified() {
    let dir = tmpdir("gen-input-bound");
    let o = tubecert(&["gen", "--agents", "3", "--obstacles", "2", "--seed", "77"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let scenario = dir.join("team.toml");
    std::fs::write(&scenario, &o.stdout).unwrap();
    assert!(stdout(&o).contains("input_bound = 1.0"), "{}", stdout(&o));
    let keys = dir.join("keys");
    let o = tubecert(&["keygen", "--out", s(&keys)]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let cert = dir.join("team.json");
    let o = tubecert(&[
        "certify",
        s(&scenario),
        "--key",
        s(&keys.join("tubecert.key")),
        "-o",
        s(&cert),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&cert).unwrap();
    // An integral number in the side conditions (written `0.0`, signed as
    // `0` in the canonical body that verify reads).
    assert!(
        text.contains("\"drift\":0.0,") || text.contains("\"drift\": 0.0,"),
        "{text}"
    );
    for full in [false, true] {
        let mut args = vec!["verify", s(&cert), "--pubkey"];
        let key = keys.join("tubecert.pub");
        args.push(s(&key));
        if full {
            args.push("--full");
        }
        let o = tubecert(&args);
        assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
        assert!(
            stdout(&o).contains("verified: verdict certified"),
            "{}",
            stdout(&o)
        );
    }
}

/// `verify` on a certificate of the shipped test scenario edited by `edit`
/// and read by `read` (the edit keeps the scenario valid for it), checked,
/// signed: its output, after asserting that the plan is certified.
fn verify_signed_edit(
    name: &str,
    edit: impl Fn(&mut Value),
    read: fn(&str) -> Result<tubecert::scenario::Scenario, tubecert::scenario::ScenarioError>,
) -> Output {
    let mut v = common::scenario().to_json_value();
    edit(&mut v);
    let sc = read(&v.to_string()).expect("valid for the reader");
    let p = common::plan(&sc);
    let report = tubecert::check::check(&sc, &p, &tubecert::check::Settings::default()).unwrap();
    assert_eq!(report.overall(), tubecert::check::Overall::Certified);
    let body = tubecert::cert::model::CertificateBody::new(
        &sc,
        &p,
        serde_json::to_value(&report.settings).unwrap(),
        tubecert::cert::obligations::records(&report),
        report
            .side_conditions
            .iter()
            .map(|c| serde_json::to_value(c).unwrap())
            .collect(),
        tubecert::cert::model::FalsificationRecord::none(1),
        tubecert::cert::time::issued_at_from_source_date_epoch("1700000000").unwrap(),
    )
    .unwrap();
    let d = tmpdir(name);
    let cert = d.join("c.json");
    std::fs::write(&cert, common::certificate_text(&body, &common::key(1))).unwrap();
    tubecert(&["verify", s(&cert), "--pubkey", s(&write_pub(&d, 1))])
}

/// A signed certificate whose scenario breaks only a placement rule (two
/// targets overlap) verifies as far as the trusted decision goes
/// (proofs/soundness.md §6), but `verify` refuses it as the loaders refuse
/// such a scenario: bad-scenario, naming the rule.
#[test]
fn verify_refuses_a_signed_scenario_that_breaks_a_placement_rule() {
    let overlap = |v: &mut Value| v["agents"][1]["target"]["lo"] = serde_json::json!([9.0, 0.25]);
    let mut v = common::scenario().to_json_value();
    overlap(&mut v);
    let sc = tubecert::scenario::from_json(&v.to_string()).expect("valid but for placement");
    assert!(
        !tubecert::scenario::placement_issues(&sc).is_empty(),
        "the edit breaks a placement rule"
    );
    let o = verify_signed_edit("placement", overlap, tubecert::scenario::from_json);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("REJECTED [bad-scenario]") && stdout(&o).contains("overlap"),
        "{}",
        stdout(&o)
    );
}

/// The same for a rule only the controller needs (a positive sample
/// period): the trusted normal-form reader accepts the scenario
/// (proofs/soundness.md §6), the loaders do not, and neither does `verify`,
/// with the loaders' message.
#[test]
fn verify_refuses_a_signed_scenario_that_breaks_a_controller_rule() {
    let negative = |v: &mut Value| v["agents"][0]["sample_period"] = serde_json::json!(-0.5);
    let mut v = common::scenario().to_json_value();
    negative(&mut v);
    let e = tubecert::scenario::from_json(&v.to_string()).unwrap_err();
    let rule = "agents[0].sample_period: must be positive, found -0.5";
    assert!(e.to_string().contains(rule), "{e}");
    let o = verify_signed_edit("controller", negative, tubecert::scenario::read_normal);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("REJECTED [bad-scenario]") && stdout(&o).contains(rule),
        "{}",
        stdout(&o)
    );
}
