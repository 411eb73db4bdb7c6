//! `tubecert validate` on the scenario files of `scenarios/`: every file in
//! `scenarios/malformed/` is rejected with exit code 2, without a panic, and
//! with the messages listed in its companion `<file>.expected` (one substring
//! per line, typically `path: rule`); every `scenarios/*.toml` is valid; a
//! batch of good and bad files reports each file and exits 2.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")
}

fn validate(args: &[&Path]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .arg("validate")
        .args(args)
        .output()
        .expect("the tubecert binary runs")
}

/// The bad files (everything in `malformed/` but the `.expected` files).
fn malformed_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenarios_dir().join("malformed"))
        .expect("scenarios/malformed exists")
        .map(|e| e.expect("readable directory entry").path())
        .filter(|p| p.extension().is_none_or(|e| e != "expected"))
        .collect();
    files.sort();
    files
}

fn expected_of(file: &Path) -> Vec<String> {
    let mut name = file.as_os_str().to_owned();
    name.push(".expected");
    let text = std::fs::read_to_string(&name)
        .unwrap_or_else(|e| panic!("{}: missing companion .expected file: {e}", file.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect()
}

#[test]
fn every_malformed_file_is_rejected_with_its_message() {
    let files = malformed_files();
    assert!(files.len() >= 30, "only {} malformed files", files.len());
    let mut failures = Vec::new();
    for file in &files {
        let expected = expected_of(file);
        assert!(
            !expected.is_empty(),
            "{}: empty .expected file",
            file.display()
        );
        let out = validate(&[file]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let name = file.file_name().unwrap().to_string_lossy();
        if out.status.code() != Some(2) {
            failures.push(format!(
                "{name}: exit {:?}, expected 2\n{stderr}",
                out.status.code()
            ));
        }
        if stderr.contains("panicked") {
            failures.push(format!("{name}: panicked\n{stderr}"));
        }
        for want in &expected {
            if !stderr.contains(want.as_str()) {
                failures.push(format!("{name}: stderr lacks {want:?}\n{stderr}"));
            }
        }
        // Every message line names the file it is about.
        for line in stderr.lines() {
            if !line.contains(name.as_ref()) {
                failures.push(format!("{name}: line without the file name: {line:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_expected_file_has_its_scenario() {
    let dir = scenarios_dir().join("malformed");
    for entry in std::fs::read_dir(&dir).expect("scenarios/malformed exists") {
        let path = entry.expect("readable entry").path();
        if path.extension().is_some_and(|e| e == "expected") {
            let scenario = path.with_extension("");
            assert!(scenario.exists(), "{} has no scenario file", path.display());
        }
    }
}

#[test]
fn malformed_files_mix_toml_and_json() {
    let files = malformed_files();
    let count = |ext: &str| {
        files
            .iter()
            .filter(|p| p.extension().is_some_and(|e| e == ext))
            .count()
    };
    assert!(count("toml") >= 20, "{} TOML files", count("toml"));
    assert!(count("json") >= 10, "{} JSON files", count("json"));
}

fn good_files() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenarios_dir())
        .expect("scenarios/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_shipped_scenario_is_valid() {
    let files = good_files();
    assert!(files.len() >= 4, "only {} scenarios", files.len());
    let args: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let out = validate(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "stdout:\n{stdout}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in &files {
        let line = stdout
            .lines()
            .find(|l| l.starts_with(&f.display().to_string()))
            .unwrap_or_else(|| panic!("no report for {}", f.display()));
        assert!(line.contains(": valid ("), "{line}");
    }
}

#[test]
fn a_batch_reports_every_file_and_exits_2() {
    let good = good_files();
    let malformed = scenarios_dir().join("malformed");
    let bad1 = malformed.join("duplicate-agent-names.toml");
    let bad2 = malformed.join("nan-token.json");
    let missing = malformed.join("no-such-file.toml");
    // good, bad, good, bad, missing: the bad ones do not stop the batch.
    let args = [good[0].as_path(), &bad1, good[1].as_path(), &bad2, &missing];
    let out = validate(&args);
    assert_eq!(out.status.code(), Some(2));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    for g in &good[..2] {
        let name = g.display().to_string();
        assert!(
            stdout.contains(&format!("{name}: valid (")),
            "{name} not reported valid:\n{stdout}"
        );
    }
    for b in [&bad1, &bad2, &missing] {
        let name = b.display().to_string();
        assert!(
            stderr.contains(&format!("{name}: ")),
            "{name} not reported:\n{stderr}"
        );
        assert!(!stdout.contains(&name), "{name} reported valid");
    }
    assert!(stderr.contains("cannot read"), "{stderr}");

    // The JSON report lists the same five files, in order, with their verdicts.
    let out = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(["validate", "--format", "json"])
        .args(args)
        .output()
        .expect("the tubecert binary runs");
    assert_eq!(out.status.code(), Some(2));
    let report: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("one JSON document on stdout");
    let files = report["files"].as_array().expect("files array");
    let verdicts: Vec<(String, bool)> = files
        .iter()
        .map(|f| {
            (
                f["file"].as_str().unwrap().to_string(),
                f["valid"].as_bool().unwrap(),
            )
        })
        .collect();
    let want: Vec<(String, bool)> = args
        .iter()
        .zip([true, false, true, false, false])
        .map(|(p, v)| (p.display().to_string(), v))
        .collect();
    assert_eq!(verdicts, want);
    let dup = &files[1]["errors"][0];
    assert_eq!(dup["path"], "agents[1].name");
    assert!(dup["rule"]
        .as_str()
        .unwrap()
        .contains("duplicate agent name"));
}

#[test]
fn malformed_files_cover_every_rule() {
    // Each rule of the validator (its message text) appears in some .expected
    // file, so a rule cannot lose its test silently.
    let all: BTreeSet<String> = malformed_files()
        .iter()
        .flat_map(|f| expected_of(f))
        .collect();
    let joined = all.into_iter().collect::<Vec<_>>().join("\n");
    for rule in [
        "unsupported format",
        "must be 2 or 3",
        "must be a finite number, found NaN",
        "must be a finite number, found inf",
        "must be a finite number, found -inf",
        "lo > hi",
        "wrong dimension",
        "start set is not inside the arena",
        "target set is not inside the arena",
        "start set intersects obstacle",
        "target set intersects obstacle",
        "start sets must be disjoint",
        "target set overlaps the target set",
        "duplicate agent name",
        "duplicate obstacle name",
        "invalid name",
        "deadline: must be positive",
        "exceeds the horizon",
        "radius: must not be negative",
        "disturbance: must not be negative",
        "min_width: must be positive",
        "is smaller than min_width",
        "is smaller than gain_min",
        "gain_min: must be positive",
        "controller.gain: must be positive",
        "B + Bᵀ must be positive definite",
        "the omni robot is planar",
        "-pi/2 < lo < hi < pi/2",
        "unknown model",
        "field not allowed for model",
        "magnitude must be at most 2^53",
        "at least one agent",
        "positive extent",
        "horizon: must be positive",
        "clearance: must not be negative",
        "sample_period: must be positive",
        "ball.radius: must not be negative",
        "convex.points: needs 1 to",
        "exactly one of `box`, `ball`, `convex`; found 2",
        "exactly one of `box`, `ball`, `convex`; found 0",
        "unknown field `horizn`",
        "agents[1].colour: unknown field",
        "defaults.raduis: unknown field",
        "obstacles[0].height: unknown field",
        "missing: set `deadline`",
        "missing field `target`",
        "empty file",
        "not UTF-8",
        "JSON nesting is deeper than",
        "recursion",
        "duplicate key",
        "expected value",
        "expected a number",
        "expected the integer 2 or 3",
        "expected an integer",
        "TOML syntax error at line",
    ] {
        assert!(joined.contains(rule), "no malformed file tests {rule:?}");
    }
}
