//! `tubecert plan` and `tubecert gen` as a user runs them: exit codes, the
//! summary, and the files they write.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tubecert() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tubecert-cli-plan-gen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

#[test]
fn plan_writes_a_plan_for_its_scenario_and_prints_a_summary_per_agent() {
    let out = tmp("robots.json");
    let run = tubecert()
        .args([
            "plan",
            scenario("paper-robots-2d.toml").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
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
    let s = tubecert::scenario::load(&scenario("paper-robots-2d.toml")).unwrap();
    let plan = tubecert::Plan::load(&out).unwrap();
    plan.validate_against(&s).unwrap();
    assert_eq!(
        plan.scenario_sha256.as_deref(),
        Some(s.canonical_sha256().as_str())
    );
    assert_eq!(plan.tubes.len(), 3);
}

#[test]
fn plan_exits_1_for_an_infeasible_scenario_and_names_the_agent() {
    let path = tmp("walled.toml");
    std::fs::write(
        &path,
        r#"format = "tubecert-scenario/v1"
name = "walled"
dimension = 2
[arena]
lo = [0.0, 0.0]
hi = [10.0, 10.0]
[[obstacles]]
name = "wall"
box = { lo = [4.0, 0.0], hi = [5.0, 10.0] }
[defaults]
deadline = 50.0
min_width = 0.1
max_width = 0.4
dynamics = { model = "single_integrator" }
[[agents]]
name = "stuck"
start = { lo = [0.5, 0.5], hi = [1.0, 1.0] }
target = { lo = [8.5, 0.5], hi = [9.0, 1.0] }
"#,
    )
    .unwrap();
    let out = tmp("walled.json");
    let run = tubecert()
        .args(["plan", path.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let err = String::from_utf8(run.stderr).unwrap();
    assert!(err.contains("agent stuck: no path"), "{err}");
    assert!(!out.exists());
}

#[test]
fn plan_exits_2_for_bad_input() {
    let path = tmp("bad.toml");
    std::fs::write(&path, "format = \"tubecert-scenario/v1\"\nname = 3\n").unwrap();
    let run = tubecert()
        .args([
            "plan",
            path.to_str().unwrap(),
            "-o",
            tmp("bad.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let run = tubecert()
        .args([
            "plan",
            "/nonexistent/x.toml",
            "-o",
            tmp("none.json").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn gen_output_validates_plans_and_is_deterministic() {
    for dim in ["2", "3"] {
        let a = tmp(&format!("gen-{dim}-a.toml"));
        let b = tmp(&format!("gen-{dim}-b.toml"));
        for p in [&a, &b] {
            let run = tubecert()
                .args([
                    "gen",
                    "--agents",
                    "5",
                    "--dim",
                    dim,
                    "--obstacles",
                    "8",
                    "--seed",
                    "11",
                    "-o",
                    p.to_str().unwrap(),
                ])
                .output()
                .unwrap();
            assert_eq!(
                run.status.code(),
                Some(0),
                "{}",
                String::from_utf8_lossy(&run.stderr)
            );
        }
        assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
        let run = tubecert()
            .args(["validate", a.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(
            run.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let run = tubecert()
            .args([
                "plan",
                a.to_str().unwrap(),
                "-o",
                tmp("gen.json").to_str().unwrap(),
                "--format",
                "json",
            ])
            .output()
            .unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        assert_eq!(doc["agents"].as_array().unwrap().len(), 5);
        assert_eq!(
            run.status.code(),
            Some(if doc["feasible"] == true { 0 } else { 1 })
        );
    }
    let run = tubecert().args(["gen", "--dim", "4"]).output().unwrap();
    assert_eq!(run.status.code(), Some(2));
}

#[test]
fn gen_writes_json_for_a_json_file_name_the_same_scenario() {
    let sha = |p: &Path| {
        let run = tubecert()
            .args(["validate", p.to_str().unwrap()])
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&run.stdout).into_owned();
        assert_eq!(run.status.code(), Some(0), "{out}");
        out.split("sha256 ")
            .nth(1)
            .unwrap()
            .trim_end_matches([')', '\n'])
            .to_string()
    };
    let (toml, json) = (tmp("gen-same.toml"), tmp("gen-same.JSON"));
    for p in [&toml, &json] {
        let run = tubecert()
            .args([
                "gen",
                "--agents",
                "4",
                "--dim",
                "3",
                "--obstacles",
                "3",
                "--seed",
                "9",
                "-o",
            ])
            .arg(p)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(0));
    }
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(
        serde_json::from_str::<serde_json::Value>(&text).is_ok(),
        "{text}"
    );
    assert_eq!(sha(&toml), sha(&json));
}
