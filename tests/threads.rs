//! `--threads N` changes nothing but the speed (issue 26 item 2): the
//! `check --format json` report, the certificate `certify` writes (fixed key
//! and `SOURCE_DATE_EPOCH`), `verify`'s JSON outcome and `report`'s HTML are byte-identical for
//! 1, 2 and 4 threads, on a generated team whose straight-line plan has
//! certified, refuted and bulk pairs, and on a golden scenario planned from
//! scratch.

#[path = "support/cli.rs"]
mod cli;

#[path = "support/straight_line.rs"]
mod straight_line;

use std::path::Path;
use std::process::{Command, Output};

use cli::{s, text, tmpdir, tubecert};

const KEY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/certificates/TEST-ONLY-signing-key.pem"
);
const PUB: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/certificates/TEST-ONLY-signing-key.pub.pem"
);

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .env_remove("TUBECERT_KEY")
        .env("SOURCE_DATE_EPOCH", "1765584000")
        .output()
        .expect("the binary runs")
}

/// The output of `args` (with `--threads N` after the command) for 1, 2 and
/// 4 threads: all equal, and returned with the exit code.
fn same_for_every_count(args: &[&str], read: impl Fn(&Output, &str) -> Vec<u8>) -> (i32, Vec<u8>) {
    let runs = ["1", "2", "4"].into_iter().map(|n| {
        let mut a = vec![args[0], "--threads", n];
        a.extend(&args[1..]);
        (n.to_string(), run(&a))
    });
    cli::same_outcome(&format!("{args:?} on threads"), runs, read)
}

fn fleet(dir: &Path) -> (String, String) {
    let sc = dir.join("fleet.toml");
    let out = tubecert(&[
        "gen",
        "--agents",
        "60",
        "--dim",
        "2",
        "--obstacles",
        "0",
        "--seed",
        "26",
        "-o",
        s(&sc),
    ]);
    assert!(out.status.success(), "{}", text(&out));
    let scenario = tubecert::scenario::load(&sc).expect("generated scenario");
    let plan = straight_line::straight_line_plan(&scenario, 3, 2).expect("plan");
    let pl = dir.join("fleet.plan.json");
    plan.save(&pl).expect("write plan");
    (s(&sc).to_string(), s(&pl).to_string())
}

#[test]
fn check_json_report_is_the_same_for_1_2_and_4_threads() {
    let dir = tmpdir("threads", "check");
    let (sc, pl) = fleet(&dir);
    let (code, bytes) = same_for_every_count(&["check", &sc, &pl, "--format", "json"], |o, _| {
        o.stdout.clone()
    });
    let doc: serde_json::Value = serde_json::from_slice(&bytes).expect("JSON report");
    // the plan ignores the other agents: some pairs collide, the rest are
    // certified, most of them in bulk
    assert_eq!(code, 1, "refuted");
    assert!(
        doc["summary"]["refuted"].as_u64().unwrap() > 0,
        "{}",
        doc["summary"]
    );
    assert!(
        doc["summary"]["certified"].as_u64().unwrap() > 60,
        "{}",
        doc["summary"]
    );
    assert!(
        doc["summary"]["bulk_pairs"].as_u64().unwrap() > 0,
        "{}",
        doc["summary"]
    );
}

#[test]
fn certificate_verify_outcome_and_report_are_the_same_for_1_2_and_4_threads() {
    let dir = tmpdir("threads", "certify");
    let (sc, pl) = fleet(&dir);
    let out = dir.join("fleet.cert.json");
    let kept = dir.join("fleet.1.cert.json");
    let (code, bytes) = same_for_every_count(
        &[
            "certify",
            &sc,
            "--plan",
            &pl,
            "--key",
            KEY,
            "--cases",
            "20",
            "--quiet",
            "-o",
            s(&out),
        ],
        |_, _| {
            let bytes = std::fs::read(&out).expect("certificate written");
            std::fs::rename(&out, &kept).expect("move");
            bytes
        },
    );
    assert_eq!(code, 1, "the plan is refuted");
    let doc: serde_json::Value = serde_json::from_slice(&bytes).expect("certificate");
    assert_eq!(doc["verdict"], "refuted");
    let (vcode, _) = same_for_every_count(
        &[
            "verify",
            s(&kept),
            "--pubkey",
            PUB,
            "--full",
            "--format",
            "json",
        ],
        |o, _| o.stdout.clone(),
    );
    assert_eq!(vcode, 1, "verified, and its verdict is refuted");
    // The report's figures (the closest approach is computed slab by slab
    // in parallel) are the same bytes too.
    let html = dir.join("fleet.html");
    let (rcode, page) = same_for_every_count(
        &[
            "report",
            s(&kept),
            "--pubkey",
            PUB,
            "--quiet",
            "-o",
            s(&html),
        ],
        |_, _| std::fs::read(&html).expect("report written"),
    );
    assert_eq!(rcode, 0, "a verified refuted certificate is rendered");
    let page = String::from_utf8(page).expect("UTF-8");
    assert!(
        page.contains("id=\"closest\""),
        "the closest approach is drawn"
    );
}

#[test]
fn certify_from_scratch_is_the_same_for_1_2_and_4_threads_and_reproduces_the_golden() {
    let dir = tmpdir("threads", "golden");
    let root = env!("CARGO_MANIFEST_DIR");
    let sc = format!("{root}/scenarios/head-on-swap.toml");
    let out = dir.join("c.json");
    let (code, bytes) = same_for_every_count(
        &["certify", &sc, "--key", KEY, "--quiet", "-o", s(&out)],
        |_, _| {
            let bytes = std::fs::read(&out).expect("certificate written");
            std::fs::remove_file(&out).expect("remove");
            bytes
        },
    );
    assert_eq!(code, 0);
    let golden = std::fs::read(format!("{root}/certificates/head-on-swap.json")).expect("golden");
    assert!(bytes == golden, "the golden certificate is not reproduced");
}
