//! `tubecert report`: writes HTML or Markdown (+ figures) from a certificate
//! file, and reports bad input with exit code 2.

use std::path::PathBuf;
use std::process::Command;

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
        .output()
        .expect("runs tubecert");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn report_writes_html_and_markdown_with_figures() {
    let d = scratch("ok");
    let cert = d.join("CERT.json");
    std::fs::write(
        &cert,
        serde_json::to_string_pretty(&certificate(Sample::Refuted2d)).expect("json"),
    )
    .expect("write");
    let html = d.join("REPORT.html");
    let (code, _, err) = tubecert(&[
        "report".as_ref(),
        cert.as_os_str(),
        "-o".as_ref(),
        html.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&html).expect("html written");
    assert!(text.starts_with("<!DOCTYPE html>"));
    assert!(text.contains("class=\"banner\""));

    let md = d.join("PR.md");
    let (code, out, err) = tubecert(&[
        "report".as_ref(),
        cert.as_os_str(),
        "-o".as_ref(),
        md.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("PR-arena-xy.svg"));
    let text = std::fs::read_to_string(&md).expect("md written");
    assert!(text.contains("is **refuted**"));
    assert!(d.join("PR-arena-xy.svg").is_file());
    assert!(d.join("PR-cex-1.svg").is_file());

    let linked = d.join("linked.txt");
    let (code, _, err) = tubecert(&[
        "report".as_ref(),
        cert.as_os_str(),
        "-o".as_ref(),
        linked.as_os_str(),
        "--format".as_ref(),
        "md".as_ref(),
        "--html-link".as_ref(),
        "REPORT.html".as_ref(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&linked).expect("md written");
    assert!(text.contains("](REPORT.html#fig-arena-xy)"));
    assert!(!d.join("linked-arena-xy.svg").exists());
}

#[test]
fn report_rejects_duplicate_keys_and_other_formats_with_exit_2() {
    let d = scratch("bad");
    let dup = d.join("dup.json");
    std::fs::write(&dup, r#"{"verdict": "refuted", "verdict": "certified"}"#).expect("write");
    let out = d.join("R.html");
    let (code, _, err) = tubecert(&[
        "report".as_ref(),
        dup.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("duplicate key"), "{err}");
    assert!(!out.exists());

    let plan = d.join("plan.json");
    std::fs::write(&plan, r#"{"format": "tubecert-plan/v1"}"#).expect("write");
    let (code, _, err) = tubecert(&[
        "report".as_ref(),
        plan.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("not a tubecert certificate"), "{err}");

    let missing = d.join("missing.json");
    let (code, _, _) = tubecert(&[
        "report".as_ref(),
        missing.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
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
        let p = d.join(name);
        std::fs::write(&p, text).expect("write");
        let (code, _, err) = tubecert(&[
            "report".as_ref(),
            p.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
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
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text =
        std::fs::read_to_string(root.join("certificates/head-on-swap.json")).expect("golden");
    let mut cert: serde_json::Value = serde_json::from_str(&text).expect("json");
    let list = cert["obligations"].as_array_mut().expect("list");
    let before = list.len();
    let n = 100_000;
    list.extend((0..n).map(|i| match i % 3 {
        0 => serde_json::json!({}),
        1 => serde_json::json!([]),
        _ => serde_json::json!({"verdict": "certified", "kind": "extra", "witness": [i]}),
    }));
    let p = d.join("long.json");
    std::fs::write(&p, cert.to_string()).expect("write");
    let out = d.join("R.html");
    let (code, _, err) = tubecert(&[
        "report".as_ref(),
        p.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).expect("report");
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
