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
