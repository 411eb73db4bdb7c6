//! Nothing lost (issue 24 item 0): every command that writes refuses, with
//! exit 2 and a named error, an output aimed at one of its inputs or its key
//! (the input left byte for byte as it was), or at another of its outputs;
//! an output symlink is replaced, its target never written; and control and
//! bidirectional characters never reach a terminal, a CI log or a JUnit
//! file raw.

use std::path::PathBuf;

#[path = "support/cli.rs"]
mod cli;
use cli::{certify_args, s, tubecert};

fn tmpdir(name: &str) -> PathBuf {
    cli::tmpdir("outputs", name)
}

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/head-on-swap.toml");

/// A directory with a scenario, its plan, a key pair, a signed certificate
/// and its attestation, a shard report and a counterexample-free replay
/// input: every kind of input a command reads.
struct Fixture {
    dir: PathBuf,
    scenario: PathBuf,
    plan: PathBuf,
    key: PathBuf,
    pubkey: PathBuf,
    cert: PathBuf,
    envelope: PathBuf,
    report: PathBuf,
}

fn fixture(name: &str) -> Fixture {
    let dir = tmpdir(name);
    let scenario = dir.join("s.toml");
    std::fs::copy(SCENARIO, &scenario).unwrap();
    let plan = dir.join("p.json");
    let o = tubecert(&["plan", s(&scenario), "-o", s(&plan), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let keys = dir.join("k");
    let o = tubecert(&["keygen", "--out", s(&keys)]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let key = keys.join("tubecert.key");
    let pubkey = keys.join("tubecert.pub");
    let cert = dir.join("c.json");
    let (sc, p, k, c) = (s(&scenario), s(&plan), s(&key), s(&cert));
    let o = tubecert(&certify_args(sc, p, k, c, &["--cases", "2", "--attest"]));
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    let envelope = dir.join("c.intoto.json");
    assert!(envelope.is_file());
    let report = dir.join("shard.json");
    let o = tubecert(&[
        "falsify", sc, p, "--cases", "2", "--format", "json", "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    std::fs::write(&report, &o.stdout).unwrap();
    Fixture {
        dir,
        scenario,
        plan,
        key,
        pubkey,
        cert,
        envelope,
        report,
    }
}

impl Fixture {
    /// Every input file with its bytes now.
    fn snapshot(&self) -> Vec<(PathBuf, Vec<u8>)> {
        [
            &self.scenario,
            &self.plan,
            &self.key,
            &self.pubkey,
            &self.cert,
            &self.envelope,
            &self.report,
        ]
        .iter()
        .map(|p| ((*p).clone(), std::fs::read(p).unwrap()))
        .collect()
    }
}

/// Runs `args` and asserts a refusal: exit 2, a message naming `words`,
/// every input unchanged.
fn refused<S: AsRef<str>>(f: &Fixture, args: &[S], words: &str) {
    let args: Vec<&str> = args.iter().map(AsRef::as_ref).collect();
    let before = f.snapshot();
    let o = tubecert(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains("refusing to write"), "{args:?}: {err}");
    assert!(err.contains(words), "{args:?}: {err}");
    for (p, bytes) in before {
        assert_eq!(
            std::fs::read(&p).unwrap(),
            bytes,
            "{args:?} changed {}",
            p.display()
        );
    }
}

#[test]
fn certify_never_writes_over_its_key_scenario_or_plan() {
    let f = fixture("certify");
    let (sc, p, k) = (s(&f.scenario), s(&f.plan), s(&f.key));
    let certify = |out: &str, extra: &[&str]| -> Vec<String> {
        let cases = [&["--cases", "2"][..], extra].concat();
        let args = certify_args(sc, p, k, out, &cases);
        args.into_iter().map(String::from).collect()
    };
    for (out, words) in [
        (k, "the secret key (--key)"),
        (sc, "the scenario"),
        (p, "the plan (--plan)"),
    ] {
        refused(&f, &certify(out, &[]), words);
    }
    // The same key by another spelling, and the JUnit file aimed at the key.
    let other = format!("{}/k/../k/tubecert.key", f.dir.display());
    refused(&f, &certify(&other, &[]), "secret key");
    let fresh = f.dir.join("fresh.json");
    refused(&f, &certify(s(&fresh), &["--junit", k]), "secret key");
    // Two outputs of one file, neither existing yet.
    refused(
        &f,
        &certify(s(&fresh), &["--junit", s(&fresh)]),
        "same file",
    );
    assert!(!fresh.exists());
    // The attestation's derived name aimed at an input: -o s.json → s.intoto.json.
    let a = certify(s(&f.dir.join("c.json")), &["--attest"]);
    let o = tubecert(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(
        o.status.code(),
        Some(0),
        "re-certifying over an old output is fine"
    );
    // Another secret key that is not an input is never replaced either.
    let spare = f.dir.join("spare.key");
    std::fs::copy(&f.key, &spare).unwrap();
    refused(&f, &certify(s(&spare), &[]), "holds a secret key");
    assert_eq!(
        std::fs::read(&spare).unwrap(),
        std::fs::read(&f.key).unwrap()
    );
}

#[test]
fn plan_import_and_gen_never_write_over_their_inputs() {
    let f = fixture("plan");
    let (sc, p) = (s(&f.scenario), s(&f.plan));
    refused(&f, &["plan", sc, "-o", sc], "the scenario");
    // Repair: the plan it starts from is an input too.
    refused(&f, &["plan", sc, "--from", p, "-o", p], "the plan (--from)");
    refused(&f, &["gen", "-o", s(&f.key)], "holds a secret key");
    let tubes = f.dir.join("tubes.json");
    let root = env!("CARGO_MANIFEST_DIR");
    std::fs::copy(
        format!("{root}/scenarios/import/monomial-2d-clear.json"),
        &tubes,
    )
    .unwrap();
    let isc = f.dir.join("import.toml");
    std::fs::copy(format!("{root}/scenarios/import/monomial-2d.toml"), &isc).unwrap();
    let before = std::fs::read(&tubes).unwrap();
    for (out, words) in [(&tubes, "the tubes"), (&isc, "the scenario (--scenario)")] {
        refused(
            &f,
            &["import", s(&tubes), "--scenario", s(&isc), "-o", s(out)],
            words,
        );
    }
    assert_eq!(std::fs::read(&tubes).unwrap(), before);
}

#[test]
fn check_falsify_and_verify_never_write_a_junit_file_over_an_input() {
    let f = fixture("junit");
    let (sc, p) = (s(&f.scenario), s(&f.plan));
    refused(&f, &["check", sc, p, "--junit", sc], "the scenario");
    refused(&f, &["check", sc, p, "--junit", p], "the plan");
    refused(
        &f,
        &["falsify", sc, p, "--cases", "2", "--junit", p],
        "the plan",
    );
    let r = s(&f.report);
    refused(
        &f,
        &["falsify", sc, p, "--cases", "2", "--merge", r, "--junit", r],
        "a shard report (--merge)",
    );
    let (c, pk) = (s(&f.cert), s(&f.pubkey));
    refused(
        &f,
        &["verify", c, "--pubkey", pk, "--junit", c],
        "a certificate",
    );
    refused(
        &f,
        &["verify", c, "--pubkey", pk, "--junit", pk],
        "a public key",
    );
    refused(
        &f,
        &["verify", c, "--pubkey", pk, "--dump-canonical", c],
        "a certificate",
    );
    refused(
        &f,
        &["verify", c, "--pubkey", pk, "--policy", sc, "--junit", sc],
        "the policy",
    );
}

#[test]
fn attest_extract_and_report_never_write_over_the_certificate() {
    let f = fixture("cert");
    let (c, k) = (s(&f.cert), s(&f.key));
    refused(&f, &["attest", c, "--key", k, "-o", c], "the certificate");
    refused(&f, &["attest", c, "--key", k, "-o", k], "the secret key");
    refused(&f, &["extract", c, "--scenario", c], "the certificate");
    refused(&f, &["extract", c, "--plan", c], "the certificate");
    let x = f.dir.join("x.json");
    refused(
        &f,
        &["extract", c, "--scenario", s(&x), "--plan", s(&x)],
        "same file",
    );
    refused(
        &f,
        &[
            "extract",
            c,
            "--pubkey",
            s(&f.pubkey),
            "--plan",
            s(&f.pubkey),
        ],
        "a public key",
    );
    refused(
        &f,
        &[
            "report",
            c,
            "--pubkey",
            s(&f.pubkey),
            "-o",
            c,
            "--format",
            "html",
        ],
        "the certificate",
    );
    // A Markdown report's figures are outputs too: one named like the
    // certificate is refused before anything is written.
    let md_cert = f.dir.join("r-arena-xy.svg");
    std::fs::copy(&f.cert, &md_cert).unwrap();
    let before = std::fs::read(&md_cert).unwrap();
    let md = f.dir.join("r.md");
    let o = tubecert(&[
        "report",
        s(&md_cert),
        "--pubkey",
        s(&f.pubkey),
        "--figure-base-url",
        "https://example.com/figures/",
        "-o",
        s(&md),
    ]);
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("refusing to write"), "{err}");
    assert!(err.contains("the certificate"), "{err}");
    assert_eq!(std::fs::read(&md_cert).unwrap(), before);
    assert!(
        !md.exists(),
        "nothing is written when one output is refused"
    );
}

#[test]
fn gate_refuses_outputs_on_inputs_and_colliding_certificates() {
    let f = fixture("gate");
    let (sc, k) = (s(&f.scenario), s(&f.key));
    let out = f.dir.join("certs");
    // gate SCENARIOS --key KEY --cases 2, then `flags`.
    let gate = |scenarios: &[&str], flags: &[&str]| -> Vec<String> {
        let args = [&["gate"], scenarios, &["--key", k, "--cases", "2"], flags].concat();
        args.into_iter().map(String::from).collect()
    };
    let to = ["--out-dir", s(&out)];
    refused(
        &f,
        &gate(&[sc], &[&["--junit", sc][..], &to].concat()),
        "a scenario",
    );
    refused(
        &f,
        &gate(&[sc], &[&["--junit", k][..], &to].concat()),
        "the secret key",
    );
    // Two scenarios of one stem would write one certificate name.
    let other = f.dir.join("b");
    std::fs::create_dir_all(&other).unwrap();
    let twin = other.join("s.toml");
    std::fs::copy(&f.scenario, &twin).unwrap();
    refused(&f, &gate(&[sc, s(&twin)], &to), "same file");
    // A committed plan found in --plan-dir is an input too.
    let pd = f.dir.join("plans");
    std::fs::create_dir_all(&pd).unwrap();
    let committed = pd.join("s.plan.json");
    std::fs::copy(&f.plan, &committed).unwrap();
    let before = std::fs::read(&committed).unwrap();
    let flags = [&["--plan-dir", s(&pd), "--junit", s(&committed)][..], &to].concat();
    refused(&f, &gate(&[sc], &flags), "a plan (--plan-dir)");
    assert_eq!(std::fs::read(&committed).unwrap(), before);
    // The certificate's name aimed at the committed plan by --out-dir.
    let named = pd.join("s.cert.json");
    std::fs::copy(&f.plan, &named).unwrap();
    let a = gate(&[sc], &["--plan-dir", s(&pd), "--out-dir", s(&pd)]);
    let o = tubecert(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert_eq!(
        std::fs::read(&committed).unwrap(),
        before,
        "the plan is kept"
    );
}

#[test]
#[cfg(unix)]
fn an_output_symlink_is_replaced_and_its_target_never_written() {
    let f = fixture("symlink");
    let victim = f.dir.join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = f.dir.join("link.html");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let o = tubecert(&[
        "report",
        s(&f.cert),
        "--pubkey",
        s(&f.pubkey),
        "-o",
        s(&link),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    let m = std::fs::symlink_metadata(&link).unwrap();
    assert!(
        m.file_type().is_file(),
        "the link was replaced by the report"
    );
    // A link to the secret key, given as the key itself, is the key.
    let klink = f.dir.join("key-link.pem");
    std::os::unix::fs::symlink(&f.key, &klink).unwrap();
    let (sc, p, k) = (s(&f.scenario), s(&f.plan), s(&klink));
    refused(&f, &certify_args(sc, p, k, k, &[]), "the secret key");
    assert!(std::fs::symlink_metadata(&klink)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn a_failed_write_leaves_the_old_file_whole() {
    let f = fixture("failed");
    // A plan that cannot be made (the scenario is malformed) leaves the old
    // output as it was, and no temporary file beside it.
    let out = f.dir.join("old.json");
    std::fs::write(&out, "old plan").unwrap();
    let bad = f.dir.join("bad.toml");
    std::fs::write(&bad, "name = 1\n").unwrap();
    let o = tubecert(&["plan", s(&bad), "-o", s(&out)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "old plan");
    let o = tubecert(&["plan", s(&f.scenario), "-o", s(&out), "--quiet"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(std::fs::read_to_string(&out)
        .unwrap()
        .contains("tubecert-plan/v1"));
    let temporaries = std::fs::read_dir(&f.dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .count();
    assert_eq!(temporaries, 0);
}

#[test]
fn bidirectional_names_are_escaped_in_gate_lines_junit_and_annotations() {
    let dir = tmpdir("bidi");
    let text = std::fs::read_to_string(SCENARIO).unwrap();
    let name_line = text
        .lines()
        .find(|l| l.starts_with("name"))
        .expect("the scenario has a name")
        .to_string();
    let evil = text.replacen(&name_line, "name = \"swap\u{202e}gnp.exe\u{2066}x\"", 1);
    let sc = dir.join("evil.toml");
    std::fs::write(&sc, evil).unwrap();
    let junit = dir.join("gate.xml");
    let o = tubecert(&[
        "gate",
        s(&sc),
        "--unsigned",
        "--cases",
        "2",
        "--junit",
        s(&junit),
        "--github",
    ]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(0), "{out}{err}");
    let bidi = |t: &str| {
        t.chars()
            .any(|c| matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'))
    };
    assert!(!bidi(&out) && !bidi(&err), "{out}{err}");
    assert!(
        out.contains("swap\\u{202e}gnp.exe\\u{2066}x: certified"),
        "{out}"
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(!bidi(&xml), "{xml}");
    assert!(xml.contains("gate/swap\\u{202e}gnp.exe\\u{2066}x"), "{xml}");
    // certify's human summary too.
    let plan = dir.join("p.json");
    let o = tubecert(&["plan", s(&sc), "-o", s(&plan)]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(o.status.code(), Some(0), "{out}");
    assert!(!bidi(&out), "{out}");
    assert!(out.contains("\\u{202e}"), "{out}");
}
