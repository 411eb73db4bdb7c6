//! `tubecert plan` and `tubecert gen` as a user runs them: exit codes, the
//! summary, and the files they write.

#[path = "support/cli.rs"]
mod cli;

use cli::{expect, s, tubecert};
use std::path::{Path, PathBuf};
use std::process::Output;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tubecert-cli-plan-gen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A scenario of this file's tests in tests/fixtures.
fn fixture(name: &str) -> PathBuf {
    in_repo("tests/fixtures", name)
}

/// A shipped scenario (scenarios/).
fn scenario(name: &str) -> PathBuf {
    in_repo("scenarios", name)
}

/// `FOLDER/NAME` in the repository.
fn in_repo(folder: &str, name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join(folder)
        .join(name)
}

/// Runs `tubecert plan SCENARIO -o OUT FLAGS`, asserting the exit code.
fn plan_to(code: i32, scenario: &Path, out: &Path, flags: &[&str]) -> Output {
    expect(
        code,
        &[&["plan", s(scenario), "-o", s(out)], flags].concat(),
    )
}

#[test]
fn plan_writes_a_plan_for_its_scenario_and_prints_a_summary_per_agent() {
    let out = tmp("robots.json");
    let robots = scenario("paper-robots-2d.toml");
    let run = plan_to(0, &robots, &out, &[]);
    let text = String::from_utf8(run.stdout).unwrap();
    for a in ["robot-1", "robot-2", "robot-3"] {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{a}:")))
            .unwrap();
        assert!(
            line.contains("segment")
                && line.contains("wall speed")
                && line.contains("min width")
                && line.contains(" ms")
        );
    }
    let sc = tubecert::scenario::load(&robots).unwrap();
    let plan = tubecert::Plan::load(&out).unwrap();
    plan.validate_against(&sc).unwrap();
    assert_eq!(
        plan.scenario_sha256.as_deref(),
        Some(sc.canonical_sha256().as_str())
    );
    assert_eq!(plan.tubes.len(), 3);
}

#[test]
fn plan_exits_1_for_an_infeasible_scenario_and_names_the_agent() {
    let out = tmp("walled.json");
    let run = plan_to(1, &fixture("cli_plan_gen-walled.toml"), &out, &[]);
    let err = String::from_utf8(run.stderr).unwrap();
    assert!(err.contains("agent stuck: no path"), "{err}");
    assert!(!out.exists());
}

#[test]
fn plan_exits_2_for_bad_input() {
    let path = tmp("bad.toml");
    std::fs::write(&path, "format = \"tubecert-scenario/v1\"\nname = 3\n").unwrap();
    plan_to(2, &path, &tmp("bad.json"), &[]);
    expect(
        2,
        &["plan", "/nonexistent/x.toml", "-o", s(&tmp("none.json"))],
    );
}

#[test]
fn gen_output_validates_plans_and_is_deterministic() {
    for dim in ["2", "3"] {
        let a = tmp(&format!("gen-{dim}-a.toml"));
        let b = tmp(&format!("gen-{dim}-b.toml"));
        for p in [&a, &b] {
            let gen = ["gen", "--agents", "5", "--dim", dim, "--obstacles", "8"];
            expect(0, &[&gen[..], &["--seed", "11", "-o", s(p)]].concat());
        }
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        expect(0, &["validate", s(&a)]);
        let run = tubecert(&["plan", s(&a), "-o", s(&tmp("gen.json")), "--format", "json"]);
        let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(doc["agents"].as_array().unwrap().len(), 5);
        assert_eq!(
            run.status.code(),
            Some(if doc["feasible"] == true { 0 } else { 1 })
        );
    }
    expect(2, &["gen", "--dim", "4"]);
}

#[test]
fn gen_writes_json_for_a_json_file_name_the_same_scenario() {
    let sha = |p: &Path| {
        let run = expect(0, &["validate", s(p)]);
        let out = String::from_utf8_lossy(&run.stdout).into_owned();
        out.split("sha256 ")
            .nth(1)
            .unwrap()
            .trim_end_matches([')', '\n'])
            .to_string()
    };
    let (toml, json) = (tmp("gen-same.toml"), tmp("gen-same.JSON"));
    for p in [&toml, &json] {
        let gen = ["gen", "--agents", "4", "--dim", "3", "--obstacles", "3"];
        expect(0, &[&gen[..], &["--seed", "9", "-o", s(p)]].concat());
    }
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(
        serde_json::from_str::<serde_json::Value>(&text).is_ok(),
        "{text}"
    );
    assert_eq!(sha(&toml), sha(&json));
}

/// A straight, hand-written plan of known arrival: `check --format json`
/// and the human output report the arrival (an upper bound within the
/// resolution), the lower bound and their ratio.
#[test]
fn check_reports_the_arrival_and_lower_bound_of_a_straight_tube() {
    let scen = fixture("cli_plan_gen-straight.toml");
    // Width 0.2 at 1 m/s along x: the back wall enters the target (x ≥ 9) at
    // t = 9 s, where the tube stops and stays. Wall speed 1, below the
    // limit 0.8 * 1.5 - 0.1 = 1.1; the centres are 9 m apart: LB = 9 / 1.1 s.
    let plan = tmp("straight.json");
    std::fs::write(
        &plan,
        r#"{"format": "tubecert-plan/v1", "scenario": "straight", "horizon": 20.0,
  "tubes": [{"agent": "a", "segments": [
    {"t0": 0.0, "t1": 9.0, "lower": [[0.0, 9.0], [0.4, 0.4]], "upper": [[0.2, 9.2], [0.6, 0.6]]},
    {"t0": 9.0, "t1": 20.0, "lower": [[9.0], [0.4]], "upper": [[9.2], [0.6]]}]}]}"#,
    )
    .unwrap();
    let run = expect(0, &["check", s(&scen), s(&plan), "--format", "json"]);
    let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let q = &doc["quality"];
    let arrival = q["agents"][0]["arrival"].as_f64().unwrap();
    assert!((9.0..=9.002).contains(&arrival), "{q}");
    let lb = 9.0 / 1.1;
    assert!((q["agents"][0]["lower_bound"].as_f64().unwrap() - lb).abs() < 1e-12);
    assert_eq!(q["sum_of_arrivals"].as_f64(), Some(arrival));
    assert_eq!(q["makespan"].as_f64(), Some(arrival));
    let ratio = q["soa_over_lb"].as_f64().unwrap();
    assert!((1.1 - 1e-12..=1.1003).contains(&ratio), "{q}");
    let run = tubecert(&["check", s(&scen), s(&plan)]);
    let text = String::from_utf8(run.stdout).unwrap();
    assert!(
        text.contains(
            "quality: sum of arrivals 9.00 s, makespan 9.00 s, lower bound 8.18 s (SoA/LB 1.100"
        ),
        "{text}"
    );
    // plan --format json carries the same figures for the plan it wrote.
    let out = tmp("straight-planned.json");
    let run = plan_to(0, &scen, &out, &["--format", "json"]);
    let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let q = &doc["quality"];
    let arrival = q["agents"][0]["arrival"].as_f64().unwrap();
    assert!(arrival >= lb - 0.2 / 1.1 && arrival <= 20.0, "{q}");
    assert!((q["lower_bound_sum"].as_f64().unwrap() - lb).abs() < 1e-12);
}

/// `tubecert gen` with `args`, written to `name`.
fn gen(name: &str, args: &[&str]) -> PathBuf {
    let path = tmp(name);
    expect(0, &[&["gen"], args, &["-o", s(&path)]].concat());
    path
}

#[test]
fn plan_time_limit_writes_the_best_plan_unresolved_names_the_agents_and_exits_3() {
    // 65 robots of r = 0.25 m in a 10 m room do not resolve in half a second.
    let scen = gen(
        "room65.toml",
        &[
            "--layout",
            "room",
            "--agents",
            "65",
            "--radius",
            "0.25",
            "--obstacles",
            "5",
            "--seed",
            "1",
        ],
    );
    let out = tmp("room65.json");
    let run = expect(
        3,
        &[
            "plan",
            s(&scen),
            "-o",
            s(&out),
            "--time-limit",
            "0.5",
            "--quiet",
        ],
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("negotiation unresolved"), "{stderr}");
    assert!(stderr.contains("time limit"), "{stderr}");
    let plan: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let n = &plan["negotiation"];
    assert_eq!(n["status"], "unresolved", "{n}");
    let named = n["failure"]["agents"].as_array().unwrap();
    assert!(!named.is_empty());
    // Every agent named is in the message, and is one of the team.
    for a in named {
        let a = a.as_str().unwrap();
        assert!(a.starts_with("agent-"), "{a}");
        assert!(stderr.contains(a), "{a} not named in {stderr}");
    }
    // The plan still has a tube for every agent and matches its scenario.
    let sc = tubecert::scenario::load(&scen).unwrap();
    tubecert::Plan::load(&out)
        .unwrap()
        .validate_against(&sc)
        .unwrap();
}

#[test]
fn plan_gives_the_same_plan_bytes_for_every_thread_count() {
    // 20 robots swapping sides through a 1 m doorway: the portfolio and
    // the repair both run. 30 robots of r = 0.25 m among 10 obstacles: a
    // dense team nobody is walled off in, its lattice plan compared with
    // the first order's.
    let door = ["--layout", "doorway", "--agents", "20"];
    let dense = [
        "--agents",
        "30",
        "--radius",
        "0.25",
        "--obstacles",
        "10",
        "--seed",
        "5",
    ];
    for (name, args) in [("door20", &door[..]), ("dense30", &dense[..])] {
        let scen = gen(&format!("{name}.toml"), args);
        let mut plans = Vec::new();
        for threads in ["1", "2"] {
            let out = tmp(&format!("{name}-{threads}.json"));
            let run = [
                "plan",
                s(&scen),
                "-o",
                s(&out),
                "--threads",
                threads,
                "--quiet",
            ];
            expect(0, &run);
            plans.push(std::fs::read(&out).unwrap());
        }
        assert!(
            plans[0] == plans[1],
            "{name}: --threads 1 and 2 wrote different plans"
        );
    }
}

#[test]
fn plan_refuses_bad_time_limits_and_thread_counts_naming_the_flag() {
    let scen = scenario("paper-robots-2d.toml");
    let out = tmp("bad-limit.json");
    for (flag, value) in [
        ("--time-limit", "0"),
        ("--time-limit", "-1"),
        ("--time-limit", "nan"),
        ("--time-limit", "inf"),
        ("--time-limit", "abc"),
        ("--time-limit", "1e10"),
        ("--threads", "0"),
        ("--threads", "two"),
    ] {
        let run = tubecert(&["plan", s(&scen), "-o", s(&out), &format!("{flag}={value}")]);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{flag} {value}: {stderr}");
        assert!(stderr.contains(flag), "{flag} {value}: {stderr}");
    }
    assert!(!out.exists(), "a refused run wrote a plan");
}
