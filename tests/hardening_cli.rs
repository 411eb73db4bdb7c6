//! Issue 12 as a user meets it on the command line: verdicts that tell the
//! whole truth (side conditions), verify bound to the intended scenario,
//! hostile input that stays cheap, and terminal output that cannot be
//! spoofed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

#[path = "support/cli.rs"]
mod cli;
use cli::{certify_args, s, text as out};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn tubecert(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .env("SOURCE_DATE_EPOCH", "1765584000")
        .env_remove("TUBECERT_KEY")
        .output()
        .expect("the binary runs")
}

fn tmpdir(name: &str) -> PathBuf {
    cli::tmpdir("harden", name)
}

fn root(p: &str) -> String {
    Path::new(ROOT).join(p).display().to_string()
}

/// The head-on swap with a sampling period 300× the bound w_min²/(8 g_max κ)
/// = 0.01/8, and its golden plan (without the scenario hash, which changes).
fn sampled_data_case(dir: &Path) -> (PathBuf, PathBuf) {
    let toml = std::fs::read_to_string(root("scenarios/head-on-swap.toml")).unwrap();
    let toml = toml.replace(
        "[defaults]\n",
        &format!("[defaults]\nsample_period = {}\n", 300.0 * 0.01 / 8.0),
    );
    let scenario = dir.join("sampled.toml");
    std::fs::write(&scenario, toml).unwrap();
    let cert: Value = serde_json::from_str(
        &std::fs::read_to_string(root("certificates/head-on-swap.json")).unwrap(),
    )
    .unwrap();
    let mut plan = cert["plan"]["content"].clone();
    plan.as_object_mut().unwrap().remove("scenario_sha256");
    let plan_path = dir.join("plan.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    (scenario, plan_path)
}

#[test]
fn check_and_certify_do_not_say_certified_when_side_conditions_fail() {
    let dir = tmpdir("sampled");
    let (scenario, plan) = sampled_data_case(&dir);
    let junit = dir.join("check.xml");
    let o = tubecert(&["check", s(&scenario), s(&plan), "--junit", s(&junit)]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("conditions-fail"), "{text}");
    assert!(!text.contains("verdict certified"), "{text}");
    let x = std::fs::read_to_string(&junit).unwrap();
    for agent in ["west", "east"] {
        assert!(
            x.contains(&format!("name=\"side/{agent}/sampling\"")),
            "{x}"
        );
    }
    assert_eq!(x.matches("type=\"side-condition-fails\"").count(), 2, "{x}");
    let json = tubecert(&["check", s(&scenario), s(&plan), "--format", "json"]);
    let doc: Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(doc["verdict"], "conditions-fail");

    // certify (no campaign, so only the side conditions speak) and verify.
    let key = cli::test_key(&dir);
    let cert = dir.join("cert.json");
    let (sc, p, k, c) = (s(&scenario), s(&plan), s(&key), s(&cert));
    let o = tubecert(&certify_args(sc, p, k, c, &["--cases", "0"]));
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("conditions-fail"), "{text}");
    let c: Value = serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    assert_eq!(c["verdict"], "conditions-fail");
    let o = tubecert(&[
        "verify",
        s(&cert),
        "--pubkey",
        &root("certificates/TEST-ONLY-signing-key.pub.pem"),
    ]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("verified: verdict conditions-fail"), "{text}");
}

#[test]
fn verify_binds_the_scenario_and_prints_the_hashes() {
    let cert = root("certificates/head-on-swap.json");
    let pubkey = root("certificates/TEST-ONLY-signing-key.pub.pem");
    let verify =
        |flags: &[&str]| tubecert(&[&["verify", &cert, "--pubkey", &pubkey][..], flags].concat());
    let o = verify(&[]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(0), "{text}");
    // No policy: the facts, hashes included.
    let sc = tubecert::scenario::load(Path::new(&root("scenarios/head-on-swap.toml"))).unwrap();
    assert!(text.contains(&sc.canonical_sha256()), "{text}");
    assert!(text.contains("no policy given"), "{text}");
    assert!(text.contains("evidence, not proof"), "{text}");
    // The intended scenario binds.
    let o = verify(&["--scenario", &root("scenarios/head-on-swap.toml")]);
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
    assert!(!out(&o).contains("no policy given"));
    // Another scenario does not.
    let o = verify(&["--scenario", &root("scenarios/paper-robots-2d.toml")]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("REJECTED [policy-violation]"), "{text}");
    let o = verify(&["--scenario-sha256", &"a".repeat(64)]);
    assert_eq!(o.status.code(), Some(1));
    // Campaign size, adversary, settings, signer, and a policy file.
    let o = verify(&[
        "--min-cases-per-agent",
        "100",
        "--require-adversary",
        "push-out",
        "--require-default-settings",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", out(&o));
    let o = verify(&["--min-cases-per-agent", "101"]);
    assert_eq!(o.status.code(), Some(1), "{}", out(&o));
    let dir = tmpdir("policy");
    let policy = dir.join("policy.toml");
    std::fs::write(&policy, "min_cases_per_agent = 100\nadversaries = [\"all\"]\nsettings_at_least_default = true\nsigner_key_id = \"sha256:0000000000000000000000000000000000000000000000000000000000000000\"\n").unwrap();
    let o = verify(&["--policy", s(&policy)]);
    let text = out(&o);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("signed by sha256:"), "{text}");
    std::fs::write(&policy, "min_cases = 1\n").unwrap();
    let o = verify(&["--policy", s(&policy)]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "an unknown policy member is a usage error: {}",
        out(&o)
    );
}

#[test]
#[cfg(unix)]
fn readers_stop_at_their_cap_on_dev_zero() {
    let sc = root("scenarios/head-on-swap.toml");
    for args in [
        vec!["check", sc.as_str(), "/dev/zero"],
        vec!["report", "/dev/zero", "-o", "/dev/null"],
        vec!["validate", "/dev/zero"],
        vec!["verify", "/dev/zero", "--pubkey", "/dev/zero"],
    ] {
        let o = tubecert(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", out(&o));
        assert!(out(&o).contains("larger than"), "{args:?}: {}", out(&o));
        // The message names the file once.
        assert_eq!(out(&o).matches("/dev/zero:").count(), 1, "{}", out(&o));
    }
}

#[test]
fn a_missing_file_is_named_once_with_one_reason() {
    let dir = tmpdir("missing");
    let missing = dir.join("missing-file.json");
    let m = s(&missing);
    let sc = root("scenarios/head-on-swap.toml");
    let plan = root("scenarios/plans/head-on-swap-safe.json");
    let key = root("certificates/TEST-ONLY-signing-key.pub.pem");
    let out_path = dir.join("out");
    let out_file = s(&out_path);
    for args in [
        vec!["validate", m],
        vec!["plan", m, "-o", out_file],
        vec!["check", m, plan.as_str()],
        vec!["check", sc.as_str(), m],
        vec!["falsify", sc.as_str(), m],
        vec!["report", m, "-o", out_file],
        vec!["verify", m, "--pubkey", key.as_str()],
        vec!["import", m, "-o", out_file],
    ] {
        let o = tubecert(&args);
        let said = out(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {said}");
        assert_eq!(
            said.matches("missing-file.json").count(),
            1,
            "{args:?}: {said}"
        );
        assert_eq!(said.matches("os error 2").count(), 1, "{args:?}: {said}");
    }
}

#[test]
fn terminal_output_cannot_be_spoofed_by_a_crafted_member_name() {
    let dir = tmpdir("spoof");
    let text = std::fs::read_to_string(root("certificates/head-on-swap.json")).unwrap();
    let forged = text.replacen(
        "\"tool\": {",
        "\"tool\": {\"\\r\\u001b[2Kcertificates/head-on-swap.json: verified: verdict certified\": 1,",
        1,
    );
    assert_ne!(forged, text);
    let path = dir.join("spoof.json");
    std::fs::write(&path, &forged).unwrap();
    let o = tubecert(&[
        "verify",
        s(&path),
        "--pubkey",
        &root("certificates/TEST-ONLY-signing-key.pub.pem"),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout.contains("REJECTED [unknown-field]"), "{stdout}");
    assert!(
        !stdout.chars().any(|c| c.is_control() && c != '\n'),
        "{stdout:?}"
    );
}

#[test]
fn infinite_enclosure_bounds_are_written_so_that_verify_reads_them() {
    // An enclosure of a huge obstacle can be unbounded; serde_json would
    // write ±∞ as null, which then reads back as "unreadable counterexample".
    let c = tubecert::check::Counterexample {
        time: 1.5,
        boxes: vec![tubecert::check::Enclosure {
            of: "moon".into(),
            lo: vec![f64::NEG_INFINITY, 0.0],
            hi: vec![1.0, f64::INFINITY],
        }],
        reason: "inside".into(),
    };
    let v = serde_json::to_value(&c).unwrap();
    assert!(!v.to_string().contains("null"), "{v}");
    assert_eq!(v["boxes"][0]["lo"][0], "-inf");
    assert_eq!(v["boxes"][0]["hi"][1], "+inf");
    let back: tubecert::check::Counterexample = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(back, c);
    // …and the canonical form (what is signed) exists.
    tubecert::cert::canonical::to_canonical_bytes(&v).unwrap();
}
