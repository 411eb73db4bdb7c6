//! Campaigns stream (issue 24 item 3): memory does not depend on `--cases`
//! (cases are issued in blocks, never listed), a time limit ends the whole
//! run with every agent having had cases and says how many each got, a
//! running case past the limit is ended unfinished, and `--cases` has a
//! maximum. Without a limit the report is unchanged (tests/falsify.rs:
//! shards and threads give the same report; certificates_golden: the golden
//! certificates byte for byte).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

#[path = "support/campaigns.rs"]
mod campaigns;
#[path = "support/straight_line.rs"]
mod straight_line;
use campaigns::{cases, plan, scenario};
use tubecert::falsify::{run_campaign_limited, Limits, MAX_CASES};

#[test]
fn a_time_limit_gives_every_agent_cases_and_says_how_many() {
    let sc = scenario("example1-four-agents");
    let plan = plan(&sc);
    let cfg = cases(MAX_CASES);
    let limits = Limits {
        deadline: Some(Instant::now() + Duration::from_millis(300)),
        ..Limits::default()
    };
    let r = run_campaign_limited(&sc, &plan, &cfg, None, &limits).expect("runs");
    let stopped = r.stopped.clone().expect("the limit stopped it");
    assert!(stopped.starts_with("time limit reached after"), "{stopped}");
    let counts: Vec<u64> = r.agents.iter().map(|a| a.cases).collect();
    assert!(
        counts.iter().all(|&c| c > 0),
        "every agent had cases: {counts:?}"
    );
    // Case-major order: no agent is more than a block's worth of parallel
    // cases ahead of another.
    let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
    assert!(hi - lo <= 64, "{counts:?}");
    for a in &r.agents {
        assert!(
            stopped.contains(&format!("{}: {} case", a.agent, a.cases)),
            "{stopped}"
        );
    }
}

#[test]
fn more_cases_than_the_maximum_are_refused() {
    let sc = scenario("head-on-swap");
    let plan = plan(&sc);
    let cfg = cases(MAX_CASES + 1);
    let e = run_campaign_limited(&sc, &plan, &cfg, None, &Limits::default()).unwrap_err();
    assert!(e.to_string().contains("maximum"), "{e}");
    let o = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args([
            "falsify",
            &format!("{}/scenarios/head-on-swap.toml", env!("CARGO_MANIFEST_DIR")),
            &format!(
                "{}/scenarios/plans/head-on-swap-safe.json",
                env!("CARGO_MANIFEST_DIR")
            ),
            "--cases",
            "4000000000",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--cases"));
}

/// Two still agents over a horizon of 10⁹ s: one case runs for minutes.
fn long_horizon(dir: &Path) -> (String, String) {
    let sc = dir.join("long.json");
    std::fs::write(
        &sc,
        r#"{"format":"tubecert-scenario/v1","name":"long","dimension":2,"horizon":1e9,
        "arena":{"lo":[-10,-10],"hi":[10,10]},"defaults":{"deadline":1e9,"radius":0,
        "disturbance":0,"min_width":0.01,"dynamics":{"model":"single_integrator"},
        "controller":{"gain":1}},"agents":[
        {"name":"a","start":{"lo":[0,0],"hi":[1,1]},"target":{"lo":[0,0],"hi":[1,1]}},
        {"name":"b","start":{"lo":[3,0],"hi":[4,1]},"target":{"lo":[3,0],"hi":[4,1]}}]}"#,
    )
    .unwrap();
    let pl = dir.join("long.plan.json");
    let tube = |a: &str, x: f64| {
        format!(
            r#"{{"agent":"{a}","segments":[{{"t0":0,"t1":1e9,"lower":[[{x}],[0]],"upper":[[{}],[1]]}}]}}"#,
            x + 1.0
        )
    };
    std::fs::write(
        &pl,
        format!(
            r#"{{"format":"tubecert-plan/v1","scenario":"long","horizon":1e9,"tubes":[{},{}]}}"#,
            tube("a", 0.0),
            tube("b", 3.0)
        ),
    )
    .unwrap();
    (sc.display().to_string(), pl.display().to_string())
}

#[test]
fn a_case_running_past_the_time_limit_is_ended_and_not_counted() {
    let dir = std::env::temp_dir().join(format!("tubecert-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (sc, pl) = long_horizon(&dir);
    let clock = Instant::now();
    let o = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args([
            "falsify",
            &sc,
            &pl,
            "--cases",
            "2",
            "--time-limit",
            "1",
            "--format",
            "json",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("time limit reached after 0 of 4 cases"),
        "{err}"
    );
    assert!(err.contains("exit 3 (inconclusive"), "{err}");
    // Minutes of simulation were cut at the limit (a loose bound: the
    // machine may be busy).
    assert!(clock.elapsed() < Duration::from_secs(60));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["totals"]["cases"], 0);
    let _ = std::fs::remove_dir_all(&dir);
}
