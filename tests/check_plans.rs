//! Hand-written plans in `scenarios/plans/` with their expected verdicts
//! (`expected.json`), checked through the library and through the
//! `tubecert check` binary (exit codes, JSON, JUnit).

use std::path::{Path, PathBuf};
#[path = "support/cli.rs"]
mod cli;

use tubecert::check::{self, Settings, Verdict};
use tubecert::{scenario, Plan};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/plans")
}

fn cases() -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir().join("expected.json")).expect("manifest");
    let v: serde_json::Value = serde_json::from_str(&text).expect("manifest JSON");
    v["cases"].as_array().expect("cases").clone()
}

#[test]
fn hand_written_plans_get_their_expected_verdicts() {
    let cases = cases();
    assert!(cases.len() >= 7);
    for c in cases {
        let sc = scenario::load(&dir().join(c["scenario"].as_str().unwrap())).expect("scenario");
        let plan = Plan::load(&dir().join(c["plan"].as_str().unwrap())).expect("plan");
        let report = check::check(&sc, &plan, &Settings::default()).expect("plan matches");
        let name = c["plan"].as_str().unwrap();
        let overall = serde_json::to_value(report.overall()).unwrap();
        assert_eq!(overall, c["verdict"], "{name}");
        let mut refuted: Vec<&str> = report
            .results
            .iter()
            .filter(|r| matches!(r.verdict, Verdict::Refuted(_)))
            .map(|r| r.obligation.id.as_str())
            .collect();
        refuted.sort();
        let mut want: Vec<&str> = c["refuted"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        want.sort();
        assert_eq!(refuted, want, "{name}");
        // every certified obligation's witness re-checks
        let pr = check::Problem::new(&sc, &plan).unwrap();
        for r in &report.results {
            if let Verdict::Certified(w) = &r.verdict {
                check::verify_witness(&pr, &r.obligation, w).unwrap();
            }
        }
        if let Some(id) = c.get("missed_by_10ms_grid").and_then(|x| x.as_str()) {
            let agents: Vec<&str> = id.split('/').skip(1).collect();
            let (a, b) = (plan.tube(agents[0]).unwrap(), plan.tube(agents[1]).unwrap());
            let steps = (plan.horizon / 0.01).round() as usize;
            for k in 0..=steps {
                let t = k as f64 * 0.01;
                let ((al, ah), (bl, bh)) = (a.eval(t), b.eval(t));
                let overlap = (0..al.len()).all(|d| al[d] <= bh[d] && bl[d] <= ah[d]);
                assert!(
                    !overlap,
                    "{name}: the 10 ms grid sees the collision at t = {t}"
                );
            }
        }
    }
}

fn tubecert(args: &[&str]) -> (i32, String) {
    let (code, out, _) = cli::outcome(cli::tubecert_in(&dir(), args));
    (code, out)
}

#[test]
fn cli_exit_codes_json_and_junit() {
    let (code, out) = tubecert(&["check", "../head-on-swap.toml", "head-on-swap-safe.json"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("verdict certified"));
    let (code, out) = tubecert(&["check", "../head-on-swap.toml", "head-on-swap-collide.json"]);
    assert_eq!(code, 1);
    assert!(
        out.lines()
            .any(|l| l.starts_with("REFUTED pair/west/east: at t = ")),
        "{out}"
    );
    // an inconclusive verdict: a slab budget too small to decide anything
    let (code, out) = tubecert(&[
        "check",
        "crossing-2d.toml",
        "crossing-2d-near-miss.json",
        "--max-slabs",
        "1",
    ]);
    assert_eq!(code, 3, "{out}");
    assert!(out.contains("INCONCLUSIVE"));
    // bad input: plan for another scenario, missing file
    let (code, _) = tubecert(&["check", "crossing-2d.toml", "head-on-swap-safe.json"]);
    assert_eq!(code, 2);
    let (code, _) = tubecert(&["check", "crossing-2d.toml", "no-such-plan.json"]);
    assert_eq!(code, 2);

    let junit =
        std::env::temp_dir().join(format!("tubecert-check-junit-{}.xml", std::process::id()));
    let j = junit.to_str().unwrap();
    let (code, out) = tubecert(&[
        "check",
        "crossing-2d.toml",
        "crossing-2d-grazing.json",
        "--format",
        "json",
        "--junit",
        j,
    ]);
    assert_eq!(code, 1);
    let doc: serde_json::Value = serde_json::from_str(&out).expect("one JSON document");
    assert_eq!(doc["format"], "tubecert-check/v1");
    assert_eq!(doc["verdict"], "refuted");
    let obs = doc["obligations"].as_array().unwrap();
    assert_eq!(
        obs.len(),
        doc["summary"]["obligations"].as_u64().unwrap() as usize
    );
    let pair = obs.iter().find(|o| o["id"] == "pair/a/b").unwrap();
    assert_eq!(pair["verdict"], "refuted");
    let t = pair["counterexample"]["time"].as_f64().unwrap();
    assert!((3.0048..3.0052).contains(&t), "{t}");
    assert!(doc["side_conditions"][1]["sampling"]["status"] == "fails");
    let xml = std::fs::read_to_string(&junit).unwrap();
    std::fs::remove_file(&junit).ok();
    // One test case per obligation, then one per side condition (issue 12).
    let sides: usize = doc["side_conditions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| usize::from(c.get("input").is_some()) + usize::from(c.get("sampling").is_some()))
        .sum();
    assert!(sides >= 1);
    assert_eq!(xml.matches("<testcase ").count(), obs.len() + sides);
    assert_eq!(xml.matches("<failure type=\"refuted\"").count(), 1);
    assert!(xml.contains("name=\"side/b/sampling\""), "{xml}");
    assert!(
        xml.contains("<failure type=\"side-condition-fails\""),
        "{xml}"
    );
}

#[test]
fn obligation_ids_round_trip_and_json_witnesses_re_verify() {
    // what `verify` will do: read obligations by id and witnesses from JSON
    let sc = scenario::load(&dir().join("../head-on-swap.toml")).unwrap();
    let plan = Plan::load(&dir().join("head-on-swap-safe.json")).unwrap();
    let report = check::check(&sc, &plan, &Settings::default()).unwrap();
    let pr = check::Problem::new(&sc, &plan).unwrap();
    assert_eq!(pr.obligations().len(), report.results.len());
    for r in &report.results {
        let ob = pr.obligation_by_id(&r.obligation.id).expect("id parses");
        assert_eq!(ob, r.obligation);
        let json = r.to_json();
        assert_eq!(json["verdict"], "certified");
        let w: check::Witness = serde_json::from_value(json["witness"].clone()).unwrap();
        check::verify_witness(&pr, &ob, &w).unwrap();
    }
    assert!(
        pr.obligation_by_id("pair/east/west").is_none(),
        "pairs are ordered"
    );
    assert!(pr.obligation_by_id("pair/west/nobody").is_none());
    assert!(pr.obligation_by_id("bogus/west").is_none());
}
