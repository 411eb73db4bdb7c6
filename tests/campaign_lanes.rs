//! A campaign's record and its certificate do not depend on how many SIMD
//! lanes the CPU has or how many threads run (issue 26 item 4): the lane
//! count is forced to 1, 2, 4 and 8 (`TUBECERT_LANES`, read only by
//! `control::simulate_lanes`) on 1 and 2 threads, and the JSON reports of
//! `falsify` and the certificates of `certify` are compared byte for byte.
//!
//! The team mixes models (robot-2 is sampled, the others are continuous),
//! so the lanes run the block's jobs out of case order, and robot-2's hold
//! is long enough that most of its cases fail: `--max-failures` then bites
//! in the middle of a batch of lanes, with runs in flight past the cut.

#[path = "support/cli.rs"]
mod cli;

use std::path::Path;
use std::process::{Command, Output};

use cli::{s, text, tmpdir, tubecert};

const LANES: [&str; 4] = ["1", "2", "4", "8"];
const THREADS: [&str; 2] = ["1", "2"];

/// `tubecert ARGS` with `lanes` lanes on `threads` threads.
fn run(args: &[&str], lanes: &str, threads: &str) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .env_remove("TUBECERT_KEY")
        .env("TUBECERT_LANES", lanes)
        .env("RAYON_NUM_THREADS", threads)
        .env("SOURCE_DATE_EPOCH", "1765584000")
        .output()
        .expect("the binary runs")
}

/// The paper robots with robot-2 sampled every 3 ms (ten times the hint of
/// its narrowest band), planned.
fn mixed_team(dir: &Path) -> (String, String) {
    let sc = cli::edited_shipped(
        dir,
        "paper-robots-2d.toml",
        "name = \"robot-2\"\n",
        "name = \"robot-2\"\nsample_period = 0.003\n",
        "mixed.toml",
    );
    let plan = dir.join("mixed.plan.json");
    let o = tubecert(&["plan", s(&sc), "-o", s(&plan), "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    (s(&sc).to_string(), s(&plan).to_string())
}

/// What `read` takes from the run of `args(tag)` for every lane count and
/// thread count (`tag` names the two): all equal; returned with the exit
/// code.
fn same_everywhere(
    what: &str,
    args: impl Fn(&str) -> Vec<String>,
    read: impl Fn(&Output, &str) -> Vec<u8>,
) -> (i32, Vec<u8>) {
    let runs = THREADS
        .iter()
        .flat_map(|threads| LANES.iter().map(move |lanes| (lanes, threads)));
    let runs = runs.map(|(lanes, threads)| {
        let tag = format!("{lanes}-lanes-{threads}-threads");
        let a = args(&tag);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let o = run(&a, lanes, threads);
        (tag, o)
    });
    cli::same_outcome(what, runs, read)
}

#[test]
fn a_stopped_campaigns_record_is_the_same_for_every_lane_and_thread_count() {
    let dir = tmpdir("lanes", "stopped");
    let (sc, plan) = mixed_team(&dir);
    for limit in ["5", "11"] {
        let args = |_: &str| {
            [
                "falsify",
                "--no-regressions",
                &sc,
                &plan,
                "--cases",
                "40",
                "--max-failures",
                limit,
                "--format",
                "json",
                "--quiet",
            ]
            .map(String::from)
            .to_vec()
        };
        let (code, report) = same_everywhere("falsify", args, |o, _| o.stdout.clone());
        assert_eq!(code, 1, "a case failed");
        let v: serde_json::Value = serde_json::from_slice(&report).expect("a JSON report");
        // Cut in case order: exactly the limit's failures, and fewer cases
        // than the campaign has.
        assert_eq!(
            v["totals"]["failures"].to_string(),
            limit,
            "{}",
            v["totals"]
        );
        let cases = v["totals"]["cases"].as_u64().unwrap();
        assert!(cases < 120, "stopped early: {}", v["totals"]);
        let stopped = v["stopped"].as_str().unwrap();
        assert!(
            stopped.contains(&format!(
                "failure limit {limit} reached after {cases} of 120"
            )),
            "{stopped}"
        );
        // Case-major order: robot-1 ran at least as many cases as robot-2,
        // robot-2 at least as many as robot-3, and robot-3 at most one
        // fewer than robot-1.
        let per: Vec<u64> = v["agents"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["cases"].as_u64().unwrap())
            .collect();
        assert!(
            per[0] >= per[1] && per[1] >= per[2] && per[0] <= per[2] + 1,
            "{per:?}"
        );
    }
}

#[test]
fn a_certificate_is_the_same_for_every_lane_and_thread_count() {
    let dir = tmpdir("lanes", "certify");
    let (sc, plan) = mixed_team(&dir);
    let key = cli::test_key(&dir);
    let cert = |tag: &str| dir.join(format!("cert-{tag}.json"));
    let args = |tag: &str| {
        let out = cert(tag);
        [
            "certify",
            &sc,
            "--plan",
            &plan,
            "--key",
            s(&key),
            "-o",
            s(&out),
            "--cases",
            "12",
            "--no-regressions",
            "--quiet",
        ]
        .map(String::from)
        .to_vec()
    };
    let (_, bytes) = same_everywhere("certify", args, |o, tag| {
        std::fs::read(cert(tag)).unwrap_or_else(|e| panic!("{tag}: {e}: {}", text(o)))
    });
    let v: serde_json::Value = serde_json::from_slice(&bytes).expect("a JSON certificate");
    let campaign = v.to_string();
    assert!(
        campaign.contains("robot-2") && campaign.contains("\"failures\""),
        "the certificate holds the campaign's record"
    );
}

#[test]
fn falsify_threads_flag_changes_nothing_but_the_speed() {
    let dir = tmpdir("lanes", "threads-flag");
    let (sc, plan) = mixed_team(&dir);
    let falsify = |threads: &str| {
        let args = [
            "falsify",
            "--threads",
            threads,
            "--no-regressions",
            &sc,
            &plan,
            "--cases",
            "12",
            "--max-failures",
            "5",
            "--format",
            "json",
            "--quiet",
        ];
        Command::new(env!("CARGO_BIN_EXE_tubecert"))
            .args(args)
            .env_remove("RAYON_NUM_THREADS")
            .env_remove("TUBECERT_LANES")
            .output()
            .expect("the binary runs")
    };
    let runs = THREADS
        .iter()
        .map(|n| (format!("--threads {n}"), falsify(n)));
    let (code, report) = cli::same_outcome("falsify --threads", runs, |o, _| o.stdout.clone());
    assert_eq!(code, 1, "robot-2's held input fails some case");
    let v: serde_json::Value = serde_json::from_slice(&report).expect("a JSON report");
    assert_eq!(v["totals"]["failures"].as_u64(), Some(5), "{}", v["totals"]);
    // A count of 0 is bad input, named.
    let zero = falsify("0");
    assert_eq!(zero.status.code(), Some(2), "{}", text(&zero));
    assert!(text(&zero).contains("--threads"), "{}", text(&zero));
}
