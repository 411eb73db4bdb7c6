//! `tubecert report`: writes HTML or Markdown (+ figures) from a certificate
//! file, and reports bad input with exit code 2.

use std::path::PathBuf;
use std::process::Command;

#[path = "support/cli.rs"]
mod cli;
#[path = "support/sample.rs"]
mod sample;
use sample::{certificate, Sample};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tubecert-report-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

fn tubecert(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .env_remove("TUBECERT_KEY")
        .output()
        .expect("runs tubecert");
    cli::outcome(out)
}

fn root(p: &str) -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn pubkey() -> PathBuf {
    root("certificates/TEST-ONLY-signing-key.pub.pem")
}

/// `tubecert report CERT -o OUT EXTRA...` (no public key unless `extra`
/// gives one).
fn report_without_key(
    cert: &std::path::Path,
    out: &std::path::Path,
    extra: &[&str],
) -> (i32, String, String) {
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "report".as_ref(),
        cert.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    tubecert(&args)
}

/// `tubecert report CERT -o OUT --pubkey PUB EXTRA...`.
fn report(cert: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> (i32, String, String) {
    let key = pubkey();
    let with_key = [&["--pubkey", cli::s(&key)][..], extra].concat();
    report_without_key(cert, out, &with_key)
}

/// [`report`] refused: exit `code`, `says` on standard error, no `out`
/// written.
fn refused(cert: &std::path::Path, out: &std::path::Path, extra: &[&str], code: i32, says: &str) {
    let (got, _, err) = report(cert, out, extra);
    assert_eq!(got, code, "{extra:?}: {err}");
    assert!(err.contains(says), "{extra:?}: {err}");
    assert!(!out.exists(), "{extra:?}: {} written", out.display());
}

/// The banner's standing (`data-standing`) of a written HTML report; every
/// standing a page shows (there must be exactly one).
fn standings(html: &str) -> Vec<String> {
    html.match_indices("data-standing=\"")
        .map(|(i, m)| {
            let rest = &html[i + m.len()..];
            rest[..rest.find('"').expect("closed attribute")].to_string()
        })
        .collect()
}

#[test]
fn report_writes_html_and_markdown_of_an_unverified_sample_only_on_request() {
    let d = scratch("ok");
    let unsigned = serde_json::to_string_pretty(&certificate(Sample::Refuted2d)).expect("json");
    let cert = cli::write_file(&d, "CERT.json", unsigned);
    let html = d.join("REPORT.html");
    // The sample is unsigned: refused, nothing written.
    refused(&cert, &html, &[], 1, "NOT VERIFIED");
    // On request: rendered under the NOT VERIFIED banner, still exit 1.
    let (code, _, err) = report(&cert, &html, &["--render-unverified"]);
    assert_eq!(code, 1, "{err}");
    let text = std::fs::read_to_string(&html).expect("html written");
    assert!(text.starts_with("<!DOCTYPE html>"));
    assert_eq!(standings(&text), ["not-verified"]);
    assert!(
        text.contains("class=\"banner\""),
        "the counterexample is shown"
    );
    // Under every section heading.
    let sections = text.matches("<section id=").count();
    assert!(sections >= 9);
    assert!(text.matches("class=\"nv-strip\"").count() >= sections);

    let md = d.join("PR.md");
    let (code, _, err) = report(&cert, &md, &["--render-unverified"]);
    assert_eq!(code, 1, "{err}");
    let text = std::fs::read_to_string(&md).expect("md written");
    assert!(text.starts_with("## ⛔ NOT VERIFIED: "), "{text}");
    assert!(text.contains("claims the verdict **refuted**"), "{text}");
    assert!(!text.contains("]("), "no link without an address: {text}");
    assert!(!d.join("PR-arena-xy.svg").exists());
    for line in text.lines().filter(|l| l.starts_with("### ")) {
        assert!(line.starts_with("### ⛔ NOT VERIFIED · "), "{line}");
    }

    // Figures as images from a base address, their files written to publish.
    let (code, out, err) = report(
        &cert,
        &md,
        &[
            "--render-unverified",
            "--figure-base-url",
            "https://example.org/run/7/",
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(out.contains("PR-arena-xy.svg"));
    let text = std::fs::read_to_string(&md).expect("md written");
    assert!(
        text.contains("](https://example.org/run/7/PR-arena-xy.svg)"),
        "{text}"
    );
    assert!(d.join("PR-arena-xy.svg").is_file());
    assert!(d.join("PR-cex-1.svg").is_file());

    let linked = d.join("linked.txt");
    let (code, _, err) = report(
        &cert,
        &linked,
        &[
            "--render-unverified",
            "--format",
            "md",
            "--html-link",
            "https://ci.example/REPORT.html",
        ],
    );
    assert_eq!(code, 1, "{err}");
    let text = std::fs::read_to_string(&linked).expect("md written");
    assert!(text.contains("](https://ci.example/REPORT.html#fig-arena-xy)"));
    assert!(!d.join("linked-arena-xy.svg").exists());
    // A relative address would be a broken link in a PR comment: refused.
    for flag in ["--html-link", "--figure-base-url"] {
        let extra = ["--render-unverified", flag, "REPORT.html"];
        refused(&cert, &d.join("rel.md"), &extra, 2, "absolute");
    }
}

/// Without --pubkey nothing can be verified: a usage error, or, on request,
/// a report under the NOT VERIFIED banner naming why.
#[test]
fn report_without_a_public_key_is_refused_or_marked_not_verified() {
    let d = scratch("nokey");
    let cert = root("certificates/head-on-swap.json");
    let out = d.join("R.html");
    let (code, _, err) = report_without_key(&cert, &out, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--pubkey"), "{err}");
    assert!(!out.exists());
    let (code, _, err) = report_without_key(&cert, &out, &["--render-unverified"]);
    assert_eq!(code, 1, "{err}");
    let html = std::fs::read_to_string(&out).expect("written");
    assert_eq!(standings(&html), ["not-verified"]);
    assert!(html.contains("NOT VERIFIED: no public key given"));
    assert!(!html.contains("class=\"standing s-certified\""));
}

/// Signed certificates of every verdict, made by `certify` with the test
/// key: `(name, file, standing, headline)`.
fn signed_certificates(
    d: &std::path::Path,
) -> Vec<(&'static str, PathBuf, &'static str, &'static str)> {
    let key = cli::test_key(d);
    let certify = |scenario: &std::path::Path, extra: &[&str], out: &std::path::Path| {
        let mut args: Vec<&std::ffi::OsStr> = vec![
            "certify".as_ref(),
            scenario.as_os_str(),
            "--key".as_ref(),
            key.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ];
        args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
        let (code, o, e) = tubecert(&args);
        assert!(
            out.is_file(),
            "certify wrote no certificate (exit {code}): {o}{e}"
        );
    };
    let swap = root("scenarios/head-on-swap.toml");
    let collide = root("scenarios/plans/head-on-swap-collide.json");
    let collide = collide.to_str().expect("utf-8 path");
    let refuted = d.join("refuted.json");
    certify(&swap, &["--plan", collide, "--cases", "0"], &refuted);
    let inconclusive = d.join("inconclusive.json");
    certify(
        &swap,
        &["--plan", collide, "--cases", "0", "--max-slabs", "1"],
        &inconclusive,
    );
    // A hold of 0.5 s (the sampled-data controller): the campaign fails.
    let held = cli::held_scenario(d);
    let falsified = d.join("falsified.json");
    // Its counterexamples go to the test's folder, not the checkout's
    // regressions/.
    let saved = d.join("regressions");
    let saved = saved.to_str().expect("utf-8 path");
    certify(
        &held,
        &["--cases", "32", "--regressions", saved],
        &falsified,
    );
    // A sampling period 300x the bound, no campaign: only the side
    // conditions speak (tests/hardening_cli.rs).
    let swap_text = std::fs::read_to_string(&swap).expect("scenario");
    let sampled = cli::write_file(
        d,
        "sampled.toml",
        swap_text.replace(
            "[defaults]\n",
            &format!("[defaults]\nsample_period = {}\n", 300.0 * 0.01 / 8.0),
        ),
    );
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root("certificates/head-on-swap.json")).expect("golden"),
    )
    .expect("json");
    let mut plan = golden["plan"]["content"].clone();
    plan.as_object_mut()
        .expect("plan")
        .remove("scenario_sha256");
    let plan_path = cli::write_file(d, "plan.json", plan.to_string());
    let conditions = d.join("conditions.json");
    certify(
        &sampled,
        &["--plan", plan_path.to_str().expect("utf-8"), "--cases", "0"],
        &conditions,
    );
    vec![
        (
            "certified",
            root("certificates/head-on-swap.json"),
            "certified",
            "VERIFIED: CERTIFIED",
        ),
        ("refuted", refuted, "refuted", "VERIFIED: REFUTED"),
        (
            "inconclusive",
            inconclusive,
            "inconclusive",
            "VERIFIED: INCONCLUSIVE",
        ),
        ("falsified", falsified, "falsified", "VERIFIED: FALSIFIED"),
        (
            "conditions-fail",
            conditions,
            "conditions-fail",
            "VERIFIED: CONDITIONS FAIL",
        ),
    ]
}

/// Each verdict of a verified certificate gets its own banner, in HTML and
/// in Markdown, and the exit status 0 (the report was written).
#[test]
fn each_verified_verdict_has_its_own_banner() {
    let d = scratch("verdicts");
    let all = signed_certificates(&d);
    for (name, cert, standing, headline) in &all {
        let verdict: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(cert).expect("cert")).expect("json");
        assert_eq!(verdict["verdict"], *standing, "{name}: the planted verdict");
        let out = d.join(format!("{name}.html"));
        let (code, stdout, err) = report(cert, &out, &[]);
        assert_eq!(code, 0, "{name}: {err}");
        assert!(stdout.starts_with(headline), "{name}: {stdout}");
        let html = std::fs::read_to_string(&out).expect("written");
        assert_eq!(standings(&html), [*standing], "{name}");
        assert!(
            html.contains(&format!("class=\"standing s-{standing}\"")),
            "{name}"
        );
        assert!(html.contains(&format!("<h2>{headline}</h2>")), "{name}");
        assert!(!html.contains("class=\"nv-strip\""), "{name}");
        for other in [
            "certified",
            "refuted",
            "inconclusive",
            "falsified",
            "conditions-fail",
            "not-verified",
        ] {
            if other != *standing {
                assert!(
                    !html.contains(&format!("class=\"standing s-{other}\"")),
                    "{name} shows {other}"
                );
            }
        }
        let md = d.join(format!("{name}.md"));
        let (code, _, err) = report(cert, &md, &[]);
        assert_eq!(code, 0, "{name}: {err}");
        let text = std::fs::read_to_string(&md).expect("written");
        let first = text.lines().next().unwrap_or_default();
        assert!(first.contains(headline), "{name}: {first}");
    }
    // A policy the certificate does not meet: refused like verify refuses it.
    let policy = ["--min-cases-per-agent", "1000000"];
    refused(
        &all[0].1,
        &d.join("policy.html"),
        &policy,
        1,
        "policy-violation",
    );
}

/// Every committed forgery (certificates/tampered/, and the re-signed ones
/// under their policy) is refused, or, on request, rendered under the NOT
/// VERIFIED banner only; the ones listed as verifying render clean.
#[test]
fn tampered_certificates_are_never_rendered_as_a_clean_report() {
    let d = scratch("tampered");
    let mut seen = 0;
    // (dir, whether its manifest's third column is a policy)
    for (dir, with_policy) in [
        ("certificates/tampered", false),
        ("certificates/tampered/resigned", true),
    ] {
        let manifest = std::fs::read_to_string(root(dir).join("expected.tsv")).expect("manifest");
        for line in manifest
            .lines()
            .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        {
            let cols: Vec<&str> = line.split('\t').collect();
            let (file, expect) = (cols[0], cols[1]);
            let mut extra: Vec<String> = Vec::new();
            if let Some(policy) = cols.get(2).filter(|p| with_policy && **p != "-") {
                let p = cli::write_file(&d, &format!("{file}.policy.json"), policy);
                extra.extend(["--policy".to_string(), p.display().to_string()]);
            }
            let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
            let cert = root(dir).join(file);
            let out = d.join(format!("{file}.html"));
            let (code, _, err) = report(&cert, &out, &extra);
            seen += 1;
            if expect == "verifies" {
                assert_eq!(code, 0, "{file}: {err}");
                let html = std::fs::read_to_string(&out).expect("written");
                assert_eq!(standings(&html), ["certified"], "{file}");
                continue;
            }
            // Not strict JSON, or not a certificate format at all: an
            // input error (exit 2), never rendered.
            let strict_json = !matches!(expect, "duplicate-key" | "bad-format");
            assert_eq!(code, if strict_json { 1 } else { 2 }, "{file}: {err}");
            if strict_json {
                assert!(
                    err.contains(&format!("NOT VERIFIED: [{expect}]")),
                    "{file}: {err}"
                );
            }
            assert!(!out.exists(), "{file}: a report was written");
            let mut on_request = extra.clone();
            on_request.push("--render-unverified");
            let (code, _, err) = report(&cert, &out, &on_request);
            if !strict_json {
                assert_eq!(code, 2, "{file}: {err}");
                assert!(!out.exists());
                continue;
            }
            assert_eq!(code, 1, "{file}: {err}");
            let html = std::fs::read_to_string(&out).expect("written on request");
            assert_eq!(standings(&html), ["not-verified"], "{file}");
            assert!(
                html.contains(&format!("NOT VERIFIED: [{expect}]")),
                "{file}"
            );
            assert!(!html.contains("VERIFIED: CERTIFIED"), "{file}");
            let sections = html.matches("<section id=").count();
            assert!(
                html.matches("class=\"nv-strip\"").count() >= sections,
                "{file}"
            );
        }
    }
    assert!(seen >= 40, "{seen} forgeries");
}

#[test]
fn report_rejects_duplicate_keys_and_other_formats_with_exit_2() {
    let d = scratch("bad");
    let dup = cli::write_file(
        &d,
        "dup.json",
        r#"{"verdict": "refuted", "verdict": "certified"}"#,
    );
    let out = d.join("R.html");
    let (code, _, err) = report_without_key(&dup, &out, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("duplicate key"), "{err}");
    assert!(!out.exists());

    let plan = cli::write_file(&d, "plan.json", r#"{"format": "tubecert-plan/v1"}"#);
    for extra in [&[][..], &["--render-unverified"][..]] {
        refused(&plan, &out, extra, 2, "not a tubecert certificate");
    }

    let missing = d.join("missing.json");
    let (code, _, _) = report_without_key(&missing, &out, &[]);
    assert_eq!(code, 2);
}

/// Text that is not JSON at all is a clear input error (exit 2), and no
/// report is written.
#[test]
fn report_of_a_file_that_is_not_json_is_exit_2() {
    let d = scratch("notjson");
    let out = d.join("R.html");
    for (name, text) in [
        ("words.json", "this is not JSON"),
        (
            "cut.json",
            "{\"format\": \"tubecert-certificate/v2\", \"obligations\": [{}",
        ),
        ("two.json", "{} {}"),
    ] {
        let p = cli::write_file(&d, name, text);
        let (code, _, err) = report_without_key(&p, &out, &[]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains("reading") && err.contains(name),
            "{name}: {err}"
        );
        assert!(!out.exists(), "{name}");
    }
}

/// A golden certificate with a hundred thousand extra tiny obligation
/// records (the shape that cost a tree ~90 bytes a byte): every record is
/// counted, every odd one shown as absent.
#[test]
fn report_counts_every_record_of_a_long_obligation_list() {
    let d = scratch("long");
    let text = std::fs::read_to_string(root("certificates/head-on-swap.json")).expect("golden");
    let mut cert: serde_json::Value = serde_json::from_str(&text).expect("json");
    let list = cert["obligations"].as_array_mut().expect("list");
    let before = list.len();
    let n = 100_000;
    list.extend((0..n).map(|i| match i % 3 {
        0 => serde_json::json!({}),
        1 => serde_json::json!([]),
        _ => serde_json::json!({"verdict": "certified", "kind": "extra", "witness": [i]}),
    }));
    let p = cli::write_file(&d, "long.json", cert.to_string());
    let out = d.join("R.html");
    // The extra records break the signature: rendered on request only.
    let (code, _, err) = report(&p, &out, &["--render-unverified"]);
    assert_eq!(code, 1, "{err}");
    let html = std::fs::read_to_string(&out).expect("report");
    assert_eq!(standings(&html), ["not-verified"]);
    let certified = before + n / 3;
    assert!(
        html.contains(&format!(
            "{} total: {certified} certified, 0 refuted, 0 inconclusive",
            before + n
        )),
        "counts"
    );
    assert!(html.contains(&format!(
        "<tr><td>extra</td><td>{}</td><td>0</td><td>0</td></tr>",
        n / 3
    )));
    assert!(html.contains(&format!("… and {} more rows not listed.", n - n / 3 - 300)));
}
