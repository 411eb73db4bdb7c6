//! The CI-facing commands as a CI job runs them: `gate`, `attest`,
//! `extract`, the JUnit files, key sources, and one test per fault of issue
//! 13's list (each fails if the fault comes back).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

#[path = "support/cli.rs"]
mod cli;
use cli::{blocked_corridor, code, file_contains_all, held_scenario, s, set_mode, test_key};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tubecert"));
    c.current_dir(ROOT).env_remove("TUBECERT_KEY");
    c
}

fn run(args: &[&str]) -> Output {
    cli::tubecert_in(Path::new(ROOT), args)
}

fn out(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    cli::tmpdir("gate", name)
}

/// Asserts that the run exited with `want` (both streams in the message).
fn exits(o: &Output, want: i32) {
    assert_eq!(code(o), want, "{}{}", out(o), err(o));
}

/// Asserts that standard error contains `what` (the message gives it).
fn in_err(o: &Output, what: &str) {
    assert!(err(o).contains(what), "{}", err(o));
}

/// Asserts that standard output contains `what` (the message gives it).
fn in_out(o: &Output, what: &str) {
    assert!(out(o).contains(what), "{}", out(o));
}

const SWAP: &str = "scenarios/head-on-swap.toml";
const PUB: &str = "certificates/TEST-ONLY-signing-key.pub.pem";
/// The golden certificate of the swap.
const GOLDEN: &str = "certificates/head-on-swap.json";

fn swap_plan(dir: &Path) -> PathBuf {
    let p = dir.join("head-on-swap.plan.json");
    let o = run(&["plan", SWAP, "-o", s(&p), "--quiet"]);
    assert_eq!(code(&o), 0, "{}", err(&o));
    p
}

#[test]
fn gate_fails_a_refuted_plan_with_junit_and_an_annotation_at_the_agent() {
    let dir = tmp("refuted");
    let plans = dir.join("plans");
    std::fs::create_dir_all(&plans).unwrap();
    std::fs::copy(
        Path::new(ROOT).join("scenarios/plans/head-on-swap-collide.json"),
        plans.join("head-on-swap.plan.json"),
    )
    .unwrap();
    let junit = dir.join("junit.xml");
    let o = run(&[
        "gate",
        "--no-regressions",
        SWAP,
        "--plan-dir",
        s(&plans),
        "--unsigned",
        "--cases",
        "8",
        "--junit",
        s(&junit),
        "--github",
        "--out-dir",
        s(&dir.join("certs")),
    ]);
    exits(&o, 1);
    file_contains_all(
        &junit,
        &[
            "<testsuite name=\"gate/head-on-swap\"",
            "file=\"scenarios/head-on-swap.toml\"",
            "<failure type=\"refuted\"",
            // one case per falsified agent
            "classname=\"tubecert.gate.agent\"",
            "name=\"certificate/verify\"",
        ],
    );
    // The line of `name = "west"` (the pair's first agent).
    let text = std::fs::read_to_string(Path::new(ROOT).join(SWAP)).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("name = \"west\""))
        .unwrap()
        + 1;
    in_out(
        &o,
        &format!("::error file=scenarios/head-on-swap.toml,line={line},"),
    );
    assert!(
        !dir.join("certs").exists(),
        "--unsigned writes no certificate"
    );
}

#[test]
fn gate_signs_verifies_and_attests_with_the_key_from_the_environment() {
    let dir = tmp("signed");
    let k = std::fs::read_to_string(test_key(&dir)).unwrap();
    let junit = dir.join("junit.xml");
    let certs = dir.join("certs");
    let o = bin()
        .args([
            "gate",
            "--no-regressions",
            SWAP,
            "--cases",
            "8",
            "--attest",
            "--junit",
            s(&junit),
            "--out-dir",
            s(&certs),
        ])
        .env("TUBECERT_KEY", &k)
        .output()
        .unwrap();
    exits(&o, 0);
    let cert = certs.join("head-on-swap.cert.json");
    let env = certs.join("head-on-swap.intoto.json");
    let v = run(&["verify", s(&cert), s(&env), "--pubkey", PUB]);
    exits(&v, 0);
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(x.contains("errors=\"0\"") && x.contains("timestamp=\"") && x.contains(" time=\""));
    assert!(x.contains("classname=\"tubecert.gate.pairs\""), "{x}");
    // Tampering with the envelope's payload is rejected.
    let mut e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&env).unwrap()).unwrap();
    use base64::Engine as _;
    let b64 = base64::engine::general_purpose::STANDARD;
    let p = b64.decode(e["payload"].as_str().unwrap()).unwrap();
    let p = String::from_utf8(p)
        .unwrap()
        .replacen("\"certified\"", "\"refuted\"", 1);
    e["payload"] = serde_json::Value::String(b64.encode(p));
    let t = dir.join("tampered.intoto.json");
    std::fs::write(&t, e.to_string()).unwrap();
    let v = run(&["verify", s(&t), "--pubkey", PUB]);
    assert_eq!(code(&v), 1, "{}", out(&v));
    in_out(&v, "envelope-bad-signature");
}

#[test]
fn merging_an_incomplete_campaign_never_exits_0() {
    let dir = tmp("merge");
    let plan = swap_plan(&dir);
    let falsify = |flags: &[&str]| {
        let base = [
            "falsify",
            "--no-regressions",
            SWAP,
            s(&plan),
            "--cases",
            "8",
        ];
        run(&[&base[..], flags].concat())
    };
    let o = falsify(&["--shard", "1/2", "--format", "json", "--quiet"]);
    assert_eq!(
        code(&o),
        0,
        "a single shard run is complete for what it was asked"
    );
    let shard = dir.join("shard1.json");
    std::fs::write(&shard, o.stdout).unwrap();
    let junit = dir.join("junit.xml");
    let o = falsify(&["--merge", s(&shard), "--quiet", "--junit", s(&junit)]);
    assert_eq!(code(&o), 3, "{}", err(&o));
    assert!(err(&o).contains("incomplete"));
    assert!(std::fs::read_to_string(&junit)
        .unwrap()
        .contains("<error type=\"incomplete\""));
}

#[test]
fn extract_writes_hashed_bytes_and_embedded_counterexamples_replay() {
    let dir = tmp("extract");
    let k = test_key(&dir);
    let sc = held_scenario(&dir);
    let cert = dir.join("held.cert.json");
    let o = run(&[
        "certify",
        "--no-regressions",
        s(&sc),
        "--key",
        s(&k),
        "--cases",
        "16",
        "-o",
        s(&cert),
        "--quiet",
    ]);
    assert_eq!(code(&o), 1, "falsified: {}", err(&o));
    let (fs, fp, cx) = (dir.join("s.json"), dir.join("p.json"), dir.join("cx"));
    let o = run(&[
        "extract",
        s(&cert),
        "--pubkey",
        PUB,
        "--scenario",
        s(&fs),
        "--plan",
        s(&fp),
        "--counterexamples",
        s(&cx),
    ]);
    exits(&o, 0);
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    let sha = |p: &Path| tubecert::cert::sha256_hex(&std::fs::read(p).unwrap());
    assert_eq!(sha(&fs), c["scenario"]["sha256"].as_str().unwrap());
    assert_eq!(sha(&fp), c["plan"]["sha256"].as_str().unwrap());
    // The certificate writes the seed as a string; it replays as it is.
    assert!(c["falsification"]["counterexamples"][0]["seed"].is_string());
    let raw = dir.join("raw.json");
    std::fs::write(&raw, c["falsification"]["counterexamples"][0].to_string()).unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&cx)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(!files.is_empty());
    files.push(raw);
    for f in files {
        let o = run(&["falsify", s(&fs), s(&fp), "--replay", s(&f)]);
        assert_eq!(code(&o), 1, "{}: {}{}", f.display(), out(&o), err(&o));
        in_out(&o, "reproduced");
    }
}

#[test]
fn extract_reads_attestations_unverified_files_and_odd_shapes() {
    let dir = tmp("extract-shapes");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(Path::new(ROOT).join(GOLDEN)).unwrap())
            .unwrap();
    let sha = |p: &Path| tubecert::cert::sha256_hex(&std::fs::read(p).unwrap());
    let (fs, fp) = (dir.join("s.json"), dir.join("p.json"));
    // Without --pubkey the recorded hashes are still checked, and the bytes
    // are the canonical text that was hashed.
    let o = run(&["extract", GOLDEN, "--scenario", s(&fs), "--plan", s(&fp)]);
    exits(&o, 0);
    assert_eq!(sha(&fs), c["scenario"]["sha256"].as_str().unwrap());
    assert_eq!(sha(&fp), c["plan"]["sha256"].as_str().unwrap());
    let o = run(&["check", s(&fs), s(&fp)]);
    exits(&o, 0);
    // A DSSE attestation in place of the certificate, with --pubkey.
    let env = dir.join("c.intoto.json");
    let k = test_key(&dir);
    let o = run(&["attest", GOLDEN, "--key", s(&k), "-o", s(&env)]);
    exits(&o, 0);
    let fs2 = dir.join("s2.json");
    let o = run(&["extract", s(&env), "--pubkey", PUB, "--scenario", s(&fs2)]);
    exits(&o, 0);
    assert_eq!(std::fs::read(&fs2).unwrap(), std::fs::read(&fs).unwrap());
    // Odd shapes: said, never a panic.
    let write = |name: &str, v: &serde_json::Value| {
        let p = dir.join(name);
        std::fs::write(&p, v.to_string()).unwrap();
        p
    };
    let mut odd = c.clone();
    odd["scenario"] = serde_json::json!(7);
    let p = write("odd.json", &odd);
    let o = run(&["extract", s(&p), "--scenario", s(&dir.join("x.json"))]);
    assert_eq!(code(&o), 2, "{}", out(&o));
    in_err(&o, "no scenario.content and scenario.sha256");
    let mut edited = c.clone();
    edited["plan"]["content"]["horizon"] = serde_json::json!(1e3);
    let p = write("edited.json", &edited);
    let o = run(&["extract", s(&p), "--plan", s(&dir.join("x.json"))]);
    assert_eq!(code(&o), 1, "{}", out(&o));
    in_out(&o, "plan.sha256 is");
    let mut bad_cx = c.clone();
    bad_cx["falsification"]["counterexamples"] = serde_json::json!([{ "agent": 1 }, {}, {}]);
    let p = write("bad-cx.json", &bad_cx);
    let o = run(&["extract", s(&p), "--counterexamples", s(&dir.join("cx"))]);
    assert_eq!(code(&o), 2, "{}", out(&o));
    in_err(&o, "falsification.counterexamples[0]");
    let o = run(&["extract", GOLDEN, "--counterexamples", s(&dir.join("cx"))]);
    assert_eq!(code(&o), 0, "{}", err(&o));
    in_out(&o, "counterexamples: none in this certificate");
    // An array is not a certificate (serde reads a struct from one too).
    let array = serde_json::json!([c["scenario"], c["plan"], c["falsification"]]);
    let p = write("array.json", &array);
    let o = run(&["extract", s(&p), "--scenario", s(&dir.join("x.json"))]);
    assert_eq!(code(&o), 2, "{}", out(&o));
    std::fs::write(dir.join("dup.json"), r#"{"a": 1, "a": 2}"#).unwrap();
    let o = run(&["extract", s(&dir.join("dup.json"))]);
    assert_eq!(code(&o), 2, "{}", out(&o));
}

#[test]
fn certify_writes_junit_and_takes_the_checker_limits() {
    let dir = tmp("certify");
    let k = test_key(&dir);
    let plan = swap_plan(&dir);
    let junit = dir.join("junit.xml");
    let cert = dir.join("c.json");
    let o = run(&[
        "certify",
        "--no-regressions",
        SWAP,
        "--plan",
        s(&plan),
        "--key",
        s(&k),
        "--cases",
        "4",
        "-o",
        s(&cert),
        "--junit",
        s(&junit),
        "--max-slabs",
        "1",
        "--quiet",
    ]);
    assert_eq!(
        code(&o),
        3,
        "one slab per obligation leaves pairs inconclusive: {}",
        err(&o)
    );
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    assert_eq!(c["checker"]["settings"]["max_slabs"], 1);
    let suite = "<testsuite name=\"certify/head-on-swap\"";
    file_contains_all(&junit, &[suite, "<failure type=\"inconclusive\""]);
}

#[test]
fn certify_does_not_sign_a_stalemate_silently() {
    let dir = tmp("stalemate");
    let k = test_key(&dir);
    let cert = dir.join("c.json");
    // The shipped stalemate-corridor is solved by the default space-time
    // negotiation (through passes before parker arrives); with parker starting
    // inside the corridor no method can help, so planning must stall.
    let blocked = blocked_corridor(&dir);
    let certify = |flags: &[&str]| {
        let base = ["certify", "--no-regressions", s(&blocked), "--key", s(&k)];
        run(&[&base[..], &["--cases", "4", "-o", s(&cert)], flags].concat())
    };
    let o = certify(&[]);
    assert_eq!(code(&o), 1);
    assert!(
        err(&o).contains("stalemate") && err(&o).contains("STALEMATE"),
        "{}",
        err(&o)
    );
    assert!(!cert.exists(), "no certificate without --sign-stalemate");
    let o = certify(&["--sign-stalemate"]);
    assert_eq!(code(&o), 1);
    in_out(&o, "STALEMATE");
    assert!(cert.exists());
}

#[test]
fn verify_accepts_cosigns_argument_order_and_details_its_junit() {
    let dir = tmp("verify");
    let junit = dir.join("junit.xml");
    let o = run(&["verify", "--pubkey", PUB, GOLDEN, "--junit", s(&junit)]);
    exits(&o, 0);
    file_contains_all(
        &junit,
        &[
            "name=\"certificate/verify\"",
            // one case per obligation
            "classname=\"tubecert.verify.pairs\"",
            "name=\"pairs/broad\"",
        ],
    );
}

#[test]
fn broken_pipe_exits_cleanly() {
    let dir = tmp("pipe");
    let mut child = bin()
        .args([
            "plan",
            "scenarios/example1-four-agents.toml",
            "-o",
            s(&dir.join("p.json")),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(code(&o), 0, "{}", err(&o));
    assert!(!err(&o).contains("panicked"), "{}", err(&o));
}

#[test]
fn no_rust_debug_text_and_counted_nouns() {
    let dir = tmp("words");
    let sc = held_scenario(&dir);
    let plan = dir.join("p.json");
    assert_eq!(code(&run(&["plan", s(&sc), "-o", s(&plan), "--quiet"])), 0);
    let o = run(&["check", s(&sc), s(&plan)]);
    in_out(&o, "(fails)");
    assert!(!out(&o).contains("(Fails)"));
    let junit = dir.join("f.xml");
    run(&[
        "falsify",
        s(&sc),
        s(&plan),
        "--cases",
        "4",
        "--quiet",
        "--junit",
        s(&junit),
        "--save",
        s(&dir),
    ]);
    let x = std::fs::read_to_string(&junit).unwrap();
    assert!(!x.contains("Some(") && !x.contains("None"), "{x}");
    let o = run(&["validate", SWAP]);
    assert!(out(&o).contains("(2 agents, 1 obstacle,"), "{}", out(&o));
}

#[test]
fn io_errors_are_said_once() {
    let o = run(&["verify", GOLDEN, "--pubkey", "/nonexistent/key.pub"]);
    assert_eq!(code(&o), 2);
    assert_eq!(
        err(&o).matches("No such file or directory").count(),
        1,
        "{}",
        err(&o)
    );
}

#[test]
fn report_refuses_an_extension_it_cannot_render() {
    let dir = tmp("report");
    let o = run(&["report", GOLDEN, "-o", s(&dir.join("x.txt"))]);
    assert_eq!(code(&o), 2);
    in_err(&o, "--format");
    assert!(!dir.join("x.txt").exists());
}

#[test]
fn plan_checks_its_output_before_working() {
    let o = run(&[
        "plan",
        "scenarios/paper-drones-3d.toml",
        "-o",
        "/nonexistent-dir/p.json",
    ]);
    assert_eq!(code(&o), 2);
    in_err(&o, "cannot write");
    // Refused before synthesis: no per-agent synthesis line was printed.
    assert!(out(&o).is_empty(), "{}", out(&o));
}

/// `certify` of the swap with `plan`, 2 cases, to `cert`, then `flags`.
fn certify_swap<'a>(plan: &'a str, cert: &'a str, flags: &[&'a str]) -> Vec<&'a str> {
    let base = ["certify", "--no-regressions", SWAP, "--plan", plan];
    [&base[..], &["--cases", "2", "-o", cert], flags].concat()
}

#[test]
fn keys_from_stdin_and_loose_modes() {
    let dir = tmp("keys");
    let k = test_key(&dir);
    let plan = swap_plan(&dir);
    let cert = dir.join("c.json");
    let (plan, cert) = (s(&plan), s(&cert));
    let certify = |flags: &[&str]| run(&certify_swap(plan, cert, flags));
    let mut child = bin()
        .args(certify_swap(plan, cert, &["--key", "-", "--quiet"]))
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&std::fs::read(&k).unwrap())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(code(&o), 0, "{}", err(&o));
    #[cfg(unix)]
    {
        set_mode(&k, 0o644);
        let o = certify(&["--key", s(&k), "--quiet"]);
        assert_eq!(code(&o), 0);
        assert!(
            err(&o).contains("warning") && err(&o).contains("0644"),
            "{}",
            err(&o)
        );
        let o = certify(&["--key", s(&k), "--quiet", "--strict"]);
        assert_eq!(code(&o), 2, "{}", err(&o));
    }
    let o = certify(&[]);
    assert_eq!(code(&o), 2);
    in_err(&o, "TUBECERT_KEY");
}

#[test]
fn the_spki_key_id_is_the_fingerprint_of_the_der_public_key() {
    let text = std::fs::read_to_string(Path::new(ROOT).join(PUB)).unwrap();
    let k = tubecert::cert::keys::parse_public_key_pem(&text, "pub").unwrap();
    // The PEM body is the DER SubjectPublicKeyInfo.
    let b64: String = text.lines().filter(|l| !l.starts_with("-----")).collect();
    use base64::Engine as _;
    let der = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .unwrap();
    assert_eq!(tubecert::cert::keys::spki_der(&k), der);
    assert_eq!(
        tubecert::cert::keys::spki_key_id(&k),
        format!("SHA256:{}", tubecert::cert::sha256_hex(&der))
    );
    let c = std::fs::read_to_string(Path::new(ROOT).join(GOLDEN)).unwrap();
    assert!(c.contains(&tubecert::cert::keys::spki_key_id(&k)));
}

#[test]
fn campaigns_stop_at_their_limits_and_put_totals_first() {
    let dir = tmp("limits");
    let sc = held_scenario(&dir);
    let plan = dir.join("p.json");
    assert_eq!(code(&run(&["plan", s(&sc), "-o", s(&plan), "--quiet"])), 0);
    let o = run(&[
        "falsify",
        s(&sc),
        s(&plan),
        "--cases",
        "200",
        "--max-failures",
        "2",
        "--format",
        "json",
        "--save",
        s(&dir),
    ]);
    assert_eq!(code(&o), 1, "{}", err(&o));
    let text = out(&o);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["totals"]["failures"].as_u64().unwrap() >= 2);
    assert!(
        v["totals"]["cases"].as_u64().unwrap() < 600,
        "stopped early: {}",
        v["totals"]
    );
    assert!(v["stopped"].as_str().unwrap().contains("failure limit 2"));
    assert!(
        text.find("\"totals\"").unwrap() < text.find("\"scenario\"").unwrap(),
        "totals at the top"
    );
    let o = run(&[
        "falsify",
        "--no-regressions",
        s(&sc),
        s(&plan),
        "--cases",
        "200",
        "--time-limit",
        "0",
        "--format",
        "json",
        "--quiet",
    ]);
    assert_eq!(
        code(&o),
        3,
        "a campaign stopped before any case is inconclusive: {}",
        err(&o)
    );
    let v: serde_json::Value = serde_json::from_str(&out(&o)).unwrap();
    assert_eq!(v["totals"]["cases"], 0);
}
