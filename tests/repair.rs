//! `tubecert plan S --from PLAN.json -o REPAIRED.json` (issue 29, repair),
//! with planted answers.
//!
//! The planted team: `N − 1` robots in lanes 2 m apart (`lane-k` on
//! `y = 1.5 + 2k`, from `x = 1` to `9` over `[0, 8]` s) and one intruder
//! running the other way 0.15 m above lane 2 (`y = 5.65`, from `9` to `1`).
//! With radius 0.1 and tolerance 0.05 the intruder's tube and lane 2's are
//! 0.05 m apart in `y` at `t = 4` (closer than the 0.2 m of the two radii):
//! exactly the pair `lane-2`/`intruder` is refuted; every other lane is 2 m
//! from its neighbours and ≥ 1.85 m from the intruder, certified.

#[path = "support/cli.rs"]
mod cli;
mod import_common;

use import_common::{dir, temp_dir, tubecert};
use std::path::{Path, PathBuf};

const LANES: usize = 5;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn lane_y(k: usize) -> f64 {
    1.5 + 2.0 * k as f64
}

/// The planted scenario (see the module doc), written to `dir`.
fn scenario(dir: &Path) -> PathBuf {
    let mut t = String::from(include_str!("fixtures/repair-lanes.toml"));
    let mut agent = |name: &str, from: [f64; 2], to: [f64; 2]| {
        let b = |c: [f64; 2]| {
            format!(
                "{{ lo = [{:?}, {:?}], hi = [{:?}, {:?}] }}",
                c[0] - 0.25,
                c[1] - 0.25,
                c[0] + 0.25,
                c[1] + 0.25
            )
        };
        t.push_str(&format!(
            "\n[[agents]]\nname = \"{name}\"\nstart = {}\ntarget = {}\n",
            b(from),
            b(to)
        ));
    };
    for k in 0..LANES {
        agent(&format!("lane-{k}"), [1.0, lane_y(k)], [9.0, lane_y(k)]);
    }
    agent("intruder", [9.0, lane_y(2) + 0.15], [1.0, lane_y(2) + 0.15]);
    let p = dir.join("repair-lanes.toml");
    std::fs::write(&p, t).unwrap();
    p
}

/// The trajectories: every robot straight at 1 m/s, samples every 0.5 s.
fn trajectories(dir: &Path) -> PathBuf {
    let mut csv = String::from("agent,t,x,y\n");
    for i in 0..=16 {
        let t = 0.5 * i as f64;
        for k in 0..LANES {
            csv.push_str(&format!("lane-{k},{t:?},{:?},{:?}\n", 1.0 + t, lane_y(k)));
        }
        csv.push_str(&format!(
            "intruder,{t:?},{:?},{:?}\n",
            9.0 - t,
            lane_y(2) + 0.15
        ));
    }
    let p = dir.join("repair-lanes.csv");
    std::fs::write(&p, csv).unwrap();
    p
}

/// A new scratch directory `name` holding the planted scenario and its
/// imported plan: the directory, the scenario and the plan.
fn imported(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = temp_dir(name);
    let sc = scenario(&dir);
    let csv = trajectories(&dir);
    let plan = dir.join("imported.json");
    import(s(&csv), s(&sc), &plan);
    (dir, sc, plan)
}

/// Each tube of a plan file, by agent, as its JSON text (numbers in
/// shortest round-trip form: equal text is equal bits).
fn tubes(plan: &Path) -> std::collections::BTreeMap<String, String> {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(plan).unwrap()).unwrap();
    v["tubes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["agent"].as_str().unwrap().to_string(),
                serde_json::to_string(t).unwrap(),
            )
        })
        .collect()
}

/// `plan SC --from FROM -o OUT --format json`, which must exit 0: the
/// summary's `repair` member.
fn repair(sc: &Path, from: &Path, out: &Path) -> serde_json::Value {
    let (rc, text, err) = tubecert(&[
        "plan",
        s(sc),
        "--from",
        s(from),
        "-o",
        s(out),
        "--format",
        "json",
    ]);
    assert_eq!(rc, 0, "{text}{err}");
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    summary["repair"].clone()
}

/// `import CSV --scenario SC --tolerance 0.05 -o OUT`, which must exit 0.
fn import(csv: &str, sc: &str, out: &Path) {
    let (rc, _, err) = tubecert(&[
        "import",
        csv,
        "--scenario",
        sc,
        "--tolerance",
        "0.05",
        "-o",
        s(out),
        "--quiet",
    ]);
    assert_eq!(rc, 0, "{err}");
}

fn check(sc: &Path, plan: &Path) -> (i32, String) {
    let (rc, out, err) = tubecert(&["check", s(sc), s(plan)]);
    (rc, out + &err)
}

#[test]
fn one_refuted_pair_among_n_keeps_the_others_byte_identical_and_certifies() {
    let (d, sc, plan) = imported("repair-pair");
    let (rc, out) = check(&sc, &plan);
    assert_eq!(rc, 1, "{out}");
    let refuted: Vec<&str> = out.lines().filter(|l| l.starts_with("REFUTED")).collect();
    assert_eq!(refuted.len(), 1, "{out}");
    assert!(
        refuted[0].starts_with("REFUTED pair/lane-2/intruder"),
        "{out}"
    );

    let repaired = d.join("repaired.json");
    let r = &repair(&sc, &plan, &repaired);
    let names = |k: &str| -> Vec<String> {
        r[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect()
    };
    assert_eq!(names("replanned"), ["lane-2", "intruder"]);
    assert_eq!(names("kept"), ["lane-0", "lane-1", "lane-3", "lane-4"]);
    assert!(names("widened").is_empty());
    assert_eq!(r["check"], "certified");

    let (before, after) = (tubes(&plan), tubes(&repaired));
    for k in [0, 1, 3, 4] {
        let a = format!("lane-{k}");
        assert_eq!(before[&a], after[&a], "{a} was not kept byte for byte");
    }
    for a in ["lane-2", "intruder"] {
        assert_ne!(before[a], after[a], "{a} was not planned again");
    }
    // The kept tubes' text is the imported text (same layout as the input).
    let text = std::fs::read_to_string(&repaired).unwrap();
    let input = std::fs::read_to_string(&plan).unwrap();
    for line in input.lines().filter(|l| l.contains("\"lower\"")) {
        let in_kept = ["lane-0", "lane-1", "lane-3", "lane-4"]
            .iter()
            .any(|a| before[*a].contains(line.trim().trim_end_matches(',')));
        if in_kept {
            assert!(text.contains(line.trim()), "segment text changed: {line}");
        }
    }
    let (rc, out) = check(&sc, &repaired);
    assert_eq!(rc, 0, "{out}");
    // The plan file records the repair in its negotiation log.
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let record = &doc["negotiation"]["repair"];
    assert_eq!(
        record["kept"],
        serde_json::json!(["lane-0", "lane-1", "lane-3", "lane-4"])
    );
    assert_eq!(
        record["replanned"],
        serde_json::json!(["lane-2", "intruder"])
    );
    assert_eq!(record["widened"], serde_json::json!([]));
    let given: serde_json::Value = serde_json::from_str(&input).unwrap();
    assert_eq!(
        record["from_sha256"],
        tubecert::canonical::sha256_of_serialized(&given).unwrap(),
        "the record names the given plan by its canonical hash"
    );

    // The human summary names both sets.
    let (rc, out, err) = tubecert(&["plan", s(&sc), "--from", s(&plan), "-o", s(&repaired)]);
    assert_eq!(rc, 0, "{err}");
    assert!(
        out.contains("kept (4): lane-0, lane-1, lane-3, lane-4"),
        "{out}"
    );
    assert!(out.contains("re-planned (2): lane-2, intruder"), "{out}");
}

#[test]
fn a_certified_plan_comes_back_unchanged() {
    let d = temp_dir("repair-certified");
    // The clear lanes (no contact), as import writes them, and a plan by
    // `plan` (indented layout): both come back byte for byte.
    let lanes = dir().join("lanes-2d.toml");
    let clear = d.join("clear.json");
    import("lanes-2d-clear.csv", "lanes-2d.toml", &clear);
    let planned = d.join("planned.json");
    let (rc, _, err) = tubecert(&["plan", "lanes-2d.toml", "-o", s(&planned), "--quiet"]);
    assert_eq!(rc, 0, "{err}");
    for given in [&clear, &planned] {
        assert_eq!(check(&lanes, given).0, 0);
        let out = d.join("again.json");
        let r = repair(&lanes, given, &out);
        assert_eq!(r["replanned"], serde_json::json!([]));
        assert_eq!(r["kept"], serde_json::json!(["west", "east"]));
        assert_eq!(
            std::fs::read(given).unwrap(),
            std::fs::read(&out).unwrap(),
            "{} did not come back unchanged",
            given.display()
        );
    }
}

#[test]
fn an_agent_without_a_tube_is_planned_again_and_the_rest_kept() {
    let (d, sc, plan) = imported("repair-missing");
    // Drop lane-4's tube and the intruder's contact: lane-4 is planned
    // again, lane-2/intruder as before, lanes 0, 1, 3 kept.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v["tubes"]
        .as_array_mut()
        .unwrap()
        .retain(|t| t["agent"] != "lane-4");
    let partial = d.join("partial.json");
    std::fs::write(&partial, serde_json::to_string(&v).unwrap()).unwrap();
    let out = d.join("repaired.json");
    let r = repair(&sc, &partial, &out);
    assert_eq!(r["missing"], serde_json::json!(["lane-4"]));
    assert_eq!(r["kept"], serde_json::json!(["lane-0", "lane-1", "lane-3"]));
    let (before, after) = (tubes(&plan), tubes(&out));
    for a in ["lane-0", "lane-1", "lane-3"] {
        assert_eq!(before[a], after[a]);
    }
    assert!(after.contains_key("lane-4"));
    assert_eq!(check(&sc, &out).0, 0);
}

#[test]
fn bad_from_input_exits_2_naming_the_file_and_the_field() {
    let (d, sc, plan) = imported("repair-bad");
    let out = d.join("out.json");
    let run = |from: &Path| {
        let (rc, _, err) = tubecert(&["plan", s(&sc), "--from", s(from), "-o", s(&out)]);
        (rc, err)
    };
    // Missing file.
    let missing = d.join("no-such-plan.json");
    let (rc, err) = run(&missing);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("no-such-plan.json"), "{err}");
    // A plan of another scenario (the lanes of scenarios/import/).
    let other = d.join("other.json");
    import("lanes-2d-clear.csv", "lanes-2d.toml", &other);
    let (rc, err) = run(&other);
    assert_eq!(rc, 2, "{err}");
    assert!(
        err.contains("other.json") && err.contains("scenario"),
        "{err}"
    );
    // The same scenario name, another hash.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v["scenario_sha256"] = serde_json::json!("0".repeat(64));
    let hashed = d.join("hashed.json");
    std::fs::write(&hashed, serde_json::to_string(&v).unwrap()).unwrap();
    let (rc, err) = run(&hashed);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("hashed.json: scenario_sha256"), "{err}");
    // A tube of an agent the scenario does not have.
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("scenario_sha256");
    v["tubes"][1]["agent"] = serde_json::json!("ghost");
    let ghost = d.join("ghost.json");
    std::fs::write(&ghost, serde_json::to_string(&v).unwrap()).unwrap();
    let (rc, err) = run(&ghost);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("ghost.json: tubes[1].agent"), "{err}");
    // Malformed: truncated JSON, a segment field of the wrong type.
    let text = std::fs::read_to_string(&plan).unwrap();
    let cut = d.join("cut.json");
    std::fs::write(&cut, &text[..text.len() / 2]).unwrap();
    let (rc, err) = run(&cut);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("cut.json"), "{err}");
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["tubes"][0]["segments"][0]["t0"] = serde_json::json!("zero");
    let typed = d.join("typed.json");
    std::fs::write(&typed, serde_json::to_string(&v).unwrap()).unwrap();
    let (rc, err) = run(&typed);
    assert_eq!(rc, 2, "{err}");
    assert!(err.contains("typed.json: tubes[0].segments[0].t0"), "{err}");
    // Nothing was written by any of them.
    assert!(!out.exists());
}

/// The corridor: walls `[3, 7] × [0, 1.15]` and `[3, 7] × [1.85, 3]` leave
/// a 0.7 m corridor; `parker` (kept: its tube is clear of everyone) waits
/// in its middle until `t = 10`, its body and tolerance filling
/// `[1.35, 1.65]`, and `runner` (deadline 9.5) took a shortcut through the
/// upper wall (refuted `obstacle/runner/high`). Beside the parked tube 0.2 m
/// are left on either side, less than a body (0.2 m) and a tube of the
/// minimum width (0.01 m): no route before the deadline, so the pass names
/// `parker` as the blocker; it joins the re-planned set, and `loner` (far
/// off, clear) stays kept.
#[test]
fn a_kept_agent_in_the_only_way_is_re_planned_too() {
    let d = temp_dir("repair-widen");
    let sc = d.join("corridor.toml");
    let b = |x: f64, y: f64| {
        format!(
            "{{ lo = [{:?}, {:?}], hi = [{:?}, {:?}] }}",
            x - 0.25,
            y - 0.25,
            x + 0.25,
            y + 0.25
        )
    };
    let toml = include_str!("fixtures/repair-corridor.toml")
        .replace("{runner.start}", &b(1.0, 1.5))
        .replace("{runner.target}", &b(9.0, 0.5))
        .replace("{parker.start}", &b(5.0, 1.5))
        .replace("{parker.target}", &b(9.0, 2.5))
        .replace("{loner.start}", &b(0.4, 0.4))
        .replace("{loner.target}", &b(2.6, 0.4));
    std::fs::write(&sc, toml).unwrap();
    let csv = d.join("corridor.csv");
    std::fs::write(
        &csv,
        "agent,t,x,y\n\
         runner,0,1,1.5\nrunner,1,2,2.5\nrunner,7,8,2.5\nrunner,9,9,0.5\n\
         parker,0,5,1.5\nparker,10,5,1.5\nparker,11,8,1.5\nparker,12,9,2.5\n\
         loner,0,0.4,0.4\nloner,4,2.6,0.4\n",
    )
    .unwrap();
    let plan = d.join("imported.json");
    import(s(&csv), s(&sc), &plan);
    let (rc, out) = check(&sc, &plan);
    assert_eq!(rc, 1, "{out}");
    let refuted: Vec<&str> = out.lines().filter(|l| l.starts_with("REFUTED")).collect();
    assert!(!refuted.is_empty(), "{out}");
    assert!(
        refuted
            .iter()
            .all(|l| l.starts_with("REFUTED obstacle/runner/high")),
        "{out}"
    );
    let repaired = d.join("repaired.json");
    let r = &repair(&sc, &plan, &repaired);
    assert_eq!(r["kept"], serde_json::json!(["loner"]), "{r}");
    assert_eq!(
        r["replanned"],
        serde_json::json!(["runner", "parker"]),
        "{r}"
    );
    assert_eq!(r["widened"], serde_json::json!(["parker"]), "{r}");
    assert_eq!(tubes(&plan)["loner"], tubes(&repaired)["loner"]);
    assert_eq!(check(&sc, &repaired).0, 0);
}

/// A genuinely impossible case (CI's blocked corridor: `parker` starts in
/// the corridor `through` must cross and parks at its only way out): `plan`
/// fails and writes its plan; repairing that plan re-plans everyone, fails
/// too, and exits 1 naming both agents.
#[test]
fn an_impossible_repair_exits_1_naming_the_agents() {
    let d = temp_dir("repair-impossible");
    let sc = cli::blocked_corridor(&d);
    let plan = d.join("failed.json");
    let (rc, _, err) = tubecert(&["plan", s(&sc), "-o", s(&plan), "--quiet"]);
    assert_eq!(rc, 1, "{err}");
    let out = d.join("repaired.json");
    let (rc, text, err) = tubecert(&["plan", s(&sc), "--from", s(&plan), "-o", s(&out)]);
    assert_eq!(rc, 1, "{text}{err}");
    assert!(text.contains("re-planned (2): through, parker"), "{text}");
    assert!(
        err.contains("parker") && err.contains("through"),
        "no report naming both agents: {err}"
    );
}

/// `--time-limit` bounds the final check too: a limit spent before it
/// leaves its obligations not examined (inconclusive, exit 3, said), never
/// certified; with time enough the same repair certifies.
#[test]
fn the_time_limit_stops_the_final_check_inconclusive() {
    let (d, sc, plan) = imported("repair-time-limit");
    let out = d.join("repaired.json");
    let within = |limit: &str| {
        tubecert(&[
            "plan",
            s(&sc),
            "--from",
            s(&plan),
            "-o",
            s(&out),
            "--time-limit",
            limit,
        ])
    };
    let (rc, text, err) = within("0.0001");
    assert_eq!(rc, 3, "{text}{err}");
    assert!(
        err.contains("the time limit stopped the final check") && err.contains("not examined"),
        "{err}"
    );
    assert!(text.contains("check inconclusive"), "{text}");
    let (rc, text, err) = within("60");
    assert_eq!(rc, 0, "{text}{err}");
    assert!(!err.contains("time limit"), "{err}");
}
