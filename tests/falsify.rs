//! Falsification campaigns end to end: the paper scenarios on straight-line
//! tubes (no violation), planted failures (a hold far above the sampled-data
//! hint, an input bound below the wall-speed condition) found, shrunk, saved
//! and replayed; shards and threads do not change the result; the command
//! line's exit codes and outputs.

use std::path::{Path, PathBuf};

use tubecert::falsify::adversary::AdversaryKind;
use tubecert::falsify::counterexample::{replay, Counterexample};
use tubecert::falsify::merge::{merge, Expected};
#[path = "support/campaigns.rs"]
mod campaigns;
#[path = "support/cli.rs"]
mod cli;
#[path = "support/straight_line.rs"]
mod straight_line;
use campaigns::{cases, plan, robots_with_long_hold, scenario, shards};
use straight_line::straight_line_plan;
use tubecert::falsify::{run_campaign, CampaignConfig, Shard, DEFAULT_CASES};
use tubecert::Scenario;

/// The paper's drones with an input bound below the wall-speed condition
/// `g_min·ū ≥ w̄ + v_wall` (0.8·0.01 < 0.02).
fn drones_with_weak_input() -> Scenario {
    let mut sc = scenario("paper-drones-3d");
    for a in &mut sc.agents {
        a.input_bound = Some(0.01);
    }
    sc
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "tubecert-falsify-test-{}-{name}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

#[test]
#[cfg_attr(debug_assertions, ignore = "1,000 cases per agent: run with --release")]
fn paper_scenarios_with_their_disturbance_survive_a_thousand_cases_per_agent() {
    for name in ["paper-robots-2d", "paper-drones-3d"] {
        let sc = scenario(name);
        let p = plan(&sc);
        let cfg = CampaignConfig {
            cases: 1000,
            seed: 7,
            ..CampaignConfig::default()
        };
        let r = run_campaign(&sc, &p, &cfg, None).expect("campaign runs");
        assert_eq!(
            r.failures(),
            0,
            "{name}: {}",
            tubecert::falsify::report::render_human(&r, None)
        );
        assert_eq!(r.stalled(), 0);
        for a in &r.agents {
            assert_eq!(a.cases, 1000);
            let m = a.worst_margin.expect("cases ran");
            assert!(
                m > 0.0 && m < 1e-6,
                "{name}/{}: starts just inside a wall: {m}",
                a.agent
            );
            let settled = a.worst_settled_margin.expect("cases ran");
            // The declared disturbance moves the state only slightly off centre.
            assert!(
                settled > 0.9,
                "{name}/{}: settled margin {settled}",
                a.agent
            );
            assert!(a.worst_margin_time.is_some() && a.worst_settled_margin_time.is_some());
        }
    }
}

#[test]
fn default_campaign_on_the_paper_drones_finds_no_violation() {
    let sc = scenario("paper-drones-3d");
    let cfg = CampaignConfig {
        cases: if cfg!(debug_assertions) {
            4
        } else {
            DEFAULT_CASES
        },
        ..CampaignConfig::default()
    };
    let r = run_campaign(&sc, &plan(&sc), &cfg, None).unwrap();
    assert_eq!((r.failures(), r.stalled()), (0, 0));
    assert!(r.agents.iter().all(|a| a.counterexample.is_none()));
}

fn assert_found_shrunk_and_replayed(sc: &Scenario, what: &str) {
    let p = plan(sc);
    let cfg = CampaignConfig::default();
    let r = run_campaign(sc, &p, &cfg, None).unwrap();
    let dir = temp_dir(what);
    for a in &r.agents {
        assert!(
            a.failures > 0,
            "{what}: {} not falsified within {} cases",
            a.agent,
            cfg.cases
        );
        let first = a.first_failure.as_ref().expect("a first failure");
        let cx = a.counterexample.as_ref().expect("shrunk counterexample");
        assert_eq!((cx.agent.as_str(), cx.case), (a.agent.as_str(), first.case));
        // Shrinking never makes the case "bigger": it still fails, and its
        // initial offsets are no farther out than the original's.
        let original = tubecert::falsify::generate_case(
            &tubecert::falsify::AgentSetup::new(
                sc.agent(&a.agent).unwrap(),
                p.tube(&a.agent).unwrap(),
                a.tube_sha256.clone(),
                None,
                None,
            )
            .unwrap(),
            &cfg,
            first.case,
        )
        .unwrap();
        let norm = |e: &[f64]| e.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(norm(&cx.initial_errors) <= norm(&original.e0));
        assert!(cx.program.len() <= original.program.len());
        // Saved as values, read back bit for bit, replayed to the same violation.
        let path = cx
            .save(&dir, &mut tubecert::output::Outputs::new())
            .unwrap();
        let back = Counterexample::load(&path).unwrap();
        assert_eq!(&back, cx);
        let out = replay(sc, &p, &back).unwrap();
        assert!(
            out.reproduced,
            "{what}: replay of {} gave {:?}, recorded {:?}",
            a.agent, out.result.violation, back.violation
        );
        let v = out.result.violation.unwrap();
        assert_eq!((v.t, v.dim), (back.violation.t, back.violation.dim));
    }
}

#[test]
fn a_hold_far_above_the_sampled_data_hint_is_falsified_shrunk_and_replayed() {
    assert_found_shrunk_and_replayed(&robots_with_long_hold(), "long-hold");
}

#[test]
fn an_input_bound_below_the_wall_speed_condition_is_falsified_shrunk_and_replayed() {
    assert_found_shrunk_and_replayed(&drones_with_weak_input(), "weak-input");
}

#[test]
fn a_replay_against_another_plan_is_rejected() {
    let sc = robots_with_long_hold();
    let p = plan(&sc);
    let r = run_campaign(&sc, &p, &cases(4), None).unwrap();
    let cx = r.agents[0].counterexample.clone().expect("falsified");
    let other = straight_line_plan(&sc, 1, 1).unwrap();
    let e = replay(&sc, &other, &cx).unwrap_err().to_string();
    assert!(e.contains("another plan"), "{e}");
    let mut tampered = cx.clone();
    tampered.disturbance[0].w[0] = 1.0;
    let e = replay(&sc, &p, &tampered).unwrap_err().to_string();
    assert!(e.contains("exceeds the bound"), "{e}");
}

#[test]
fn shards_merge_into_the_unsharded_campaign_in_any_order() {
    let sc = robots_with_long_hold();
    let p = plan(&sc);
    let base = CampaignConfig {
        cases: 9,
        adversary: AdversaryKind::All,
        ..CampaignConfig::default()
    };
    let whole = run_campaign(&sc, &p, &base, None).unwrap();
    let shards = shards(&sc, &p, &base, 3);
    assert_eq!(
        shards.iter().map(|s| s.agents[0].cases).collect::<Vec<_>>(),
        vec![3, 3, 3]
    );
    // What the merge is told: the scenario and plan, nothing else.
    let want = Expected::of(&sc, &p, None, None, None, None, None).unwrap();
    let merged = merge(&shards, &want).unwrap();
    assert!(merged.complete());
    assert_eq!(
        (merged.shard_count, merged.shards.clone()),
        (3, vec![1, 2, 3])
    );
    // Everything but the shard bookkeeping equals the unsharded run.
    let unsharded = |mut r: tubecert::falsify::report::CampaignReport| {
        r.shard_count = 1;
        r.shards = vec![1];
        r
    };
    assert_eq!(unsharded(merged), whole);
    let reversed: Vec<_> = shards.iter().rev().cloned().collect();
    assert_eq!(unsharded(merge(&reversed, &want).unwrap()), whole);
    // Overlapping or foreign shards are refused.
    assert!(merge(&[shards[0].clone(), shards[0].clone()], &want).is_err());
    // Counts that the shards cannot hold are refused: more cases than the
    // shard has (two of them would wrap a sum), more failures than cases,
    // a worst case of another shard.
    let edited = |edit: &dyn Fn(&mut tubecert::falsify::report::AgentSummary)| {
        let mut s = shards.clone();
        edit(&mut s[1].agents[0]);
        merge(&s, &want).unwrap_err().to_string()
    };
    assert!(
        edited(&|a| a.cases = u64::MAX).contains("cases, but shards [2] of 3 hold 3 of the 9"),
        "{}",
        edited(&|a| a.cases = u64::MAX)
    );
    assert!(edited(&|a| a.failures = 4).contains("4 failures and 0 stalled cases of 3 cases"));
    assert!(edited(&|a| a.worst_case = Some(0)).contains("case 0 is not a case of shards [2] of 3"));
    assert!(edited(&|a| a.worst_settled_case = Some(9)).contains("case 9 is not a case"));
    let other_seed = run_campaign(
        &sc,
        &p,
        &CampaignConfig {
            seed: 1,
            shard: Shard { index: 2, count: 3 },
            ..base.clone()
        },
        None,
    )
    .unwrap();
    assert!(merge(&[shards[0].clone(), other_seed], &want).is_err());
    assert!(!merge(&shards[..2], &want).unwrap().complete());
}

#[test]
fn results_do_not_depend_on_the_number_of_threads() {
    let sc = drones_with_weak_input();
    let p = plan(&sc);
    let cfg = cases(6);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_campaign(&sc, &p, &cfg, None).unwrap())
    };
    assert_eq!(run(1), run(3));
}

/// A path as an argument.
fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn tubecert(args: &[&str], cwd: &Path) -> (i32, String, String) {
    cli::outcome(cli::tubecert_in(cwd, args))
}

fn write_inputs(dir: &Path, sc: &Scenario) -> (String, String) {
    write_files(dir, sc, &plan(sc))
}

/// `dir/scenario.json` (pretty) and `dir/plan.json`: their paths.
fn write_files(dir: &Path, sc: &Scenario, p: &tubecert::Plan) -> (String, String) {
    let s = dir.join("scenario.json");
    std::fs::write(
        &s,
        serde_json::to_string_pretty(&sc.to_json_value()).unwrap(),
    )
    .unwrap();
    let pp = dir.join("plan.json");
    p.save(&pp).unwrap();
    (s.display().to_string(), pp.display().to_string())
}

#[test]
fn cli_reports_a_planted_failure_saves_it_in_the_working_directory_and_replays_it() {
    let dir = temp_dir("cli-fail");
    let (s, p) = write_inputs(&dir, &robots_with_long_hold());
    let falsify = |flags: &[&str]| tubecert(&[&["falsify", &s, &p][..], flags].concat(), &dir);
    let junit = dir.join("junit.xml");
    let (code, out, err) = falsify(&["--cases", "3", "--format", "json", "--junit", arg(&junit)]);
    assert_eq!(code, 1, "{out}{err}");
    let report: serde_json::Value = serde_json::from_str(&out).expect("one JSON document");
    assert_eq!(report["format"], "tubecert-falsify/v2");
    let a0 = &report["agents"][0];
    assert_eq!(a0["cases"], 3);
    assert!(a0["failures"].as_u64().unwrap() > 0);
    let file = a0["counterexample_file"]
        .as_str()
        .expect("saved")
        .to_string();
    // Kept in the regressions directory, ready to commit.
    assert!(
        file.starts_with("regressions/paper-robots-2d/robot-1-"),
        "{file}"
    );
    assert_eq!(
        a0["counterexample"]["agent"], "robot-1",
        "the shrunk counterexample is embedded in the report"
    );
    assert!(dir.join(&file).is_file());
    let xml = std::fs::read_to_string(&junit).unwrap();
    assert!(xml.contains("<failure") && xml.contains("robot-1"));
    let (code, out, _) = falsify(&["--replay", &file]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("reproduced"), "{out}");
    let (code, out, _) = falsify(&["--replay", &file, "--format", "json"]);
    assert_eq!(code, 1);
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["replay"]["reproduced"], true);
    assert_eq!(j["replay"]["violation"]["t"], j["replay"]["recorded"]["t"]);
}

#[test]
fn cli_passes_a_clean_campaign_and_rejects_bad_input() {
    let dir = temp_dir("cli-ok");
    let (s, p) = write_inputs(&dir, &scenario("paper-drones-3d"));
    let falsify = |flags: &[&str]| tubecert(&[&["falsify", &s, &p][..], flags].concat(), &dir);
    let save = dir.join("cx");
    let (code, out, err) = falsify(&[
        "--cases",
        "2",
        "--seed",
        "5",
        "--shard",
        "1/2",
        "--save",
        arg(&save),
    ]);
    assert_eq!(code, 0, "{out}{err}");
    assert!(out.contains("drone-6: 1 case, 0 failures"), "{out}");
    // Off a terminal progress comes as lines at a bounded rate (issue 13):
    // a run this short prints only the final one.
    assert!(
        err.matches("cases (").count() <= 1 && !err.contains('\r'),
        "progress off a terminal: lines, at most one for a short run: {err}"
    );
    assert!(!save.exists(), "nothing to save");
    for bad in [
        vec!["falsify", &s, &p, "--shard", "3/2"],
        vec!["falsify", &s, "missing.json"],
        vec!["falsify", &s, &p, "--step", "-1"],
        vec!["falsify", &s, &p, "--replay", "missing.json"],
    ] {
        let (code, out, err) = tubecert(&bad, &dir);
        assert_eq!(code, 2, "{bad:?}: {out}{err}");
    }
    // A plan for another scenario.
    let (s2, _) = write_inputs(&temp_dir("cli-other"), &scenario("paper-robots-2d"));
    let (code, _, err) = tubecert(&["falsify", &s2, &p], &dir);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_linear_model_with_a_sign_definite_input_matrix_stays_in_its_tube() {
    let text = include_str!("fixtures/falsify-linear-pair.toml");
    let sc = tubecert::scenario::from_str(text, tubecert::scenario::Syntax::Toml)
        .expect("valid scenario");
    let cfg = cases(if cfg!(debug_assertions) { 4 } else { 50 });
    let r = run_campaign(&sc, &plan(&sc), &cfg, None).unwrap();
    assert_eq!(
        (r.failures(), r.stalled()),
        (0, 0),
        "{}",
        tubecert::falsify::report::render_human(&r, None)
    );
    assert!(r
        .agents
        .iter()
        .all(|a| a.model == "linear" && a.worst_settled_margin.unwrap() > 0.5));
    // Saturated below what the drift, disturbance and wall speed need: it leaves.
    let mut weak = sc.clone();
    for a in &mut weak.agents {
        a.input_bound = Some(0.03);
    }
    let r = run_campaign(&weak, &plan(&weak), &cases(4), None).unwrap();
    assert!(r.agents.iter().all(|a| a.failures > 0));
}

#[test]
fn cli_merges_shard_reports_into_the_unsharded_report() {
    let dir = temp_dir("cli-merge");
    let (s, p) = write_inputs(&dir, &robots_with_long_hold());
    let run = |extra: &[&str]| {
        let args = ["falsify", &s, &p, "--cases", "4", "--format", "json"];
        let (code, out, err) = tubecert(&[&args[..], extra].concat(), &dir);
        assert_eq!(code, 1, "{out}{err}");
        out
    };
    let whole: serde_json::Value = serde_json::from_str(&run(&[])).unwrap();
    for i in 1..=2 {
        std::fs::write(
            dir.join(format!("shard{i}.json")),
            run(&["--shard", &format!("{i}/2")]),
        )
        .unwrap();
    }
    let merged: serde_json::Value =
        serde_json::from_str(&run(&["--merge", "shard2.json", "shard1.json"])).unwrap();
    assert_eq!(merged["shards"], serde_json::json!([1, 2]));
    assert_eq!(merged["shard_count"], 2);
    for key in ["agents", "seed", "cases_per_agent", "plan_sha256"] {
        assert_eq!(merged[key], whole[key], "{key}");
    }
    // The same shard twice, or a report of another plan, is bad input.
    let (code, _, err) = tubecert(
        &["falsify", &s, &p, "--merge", "shard1.json", "shard1.json"],
        &dir,
    );
    assert_eq!(code, 2, "{err}");
    let other = dir.join("other.json");
    straight_line_plan(&robots_with_long_hold(), 1, 1)
        .unwrap()
        .save(&other)
        .unwrap();
    let other = other.to_str().unwrap();
    let (code, _, err) = tubecert(&["falsify", &s, other, "--merge", "shard1.json"], &dir);
    assert_eq!(code, 2, "{err}");
}

/// `tube` with its last segment split 10⁻¹² s after its start (de
/// Casteljau): the same bands, one more breakpoint.
fn with_picosecond_segment(tube: &tubecert::tube::Tube) -> tubecert::tube::Tube {
    use tubecert::tube::{Segment, Tube};
    let segs = tube.segments();
    let last = &segs[segs.len() - 1];
    let cut = last.t0() + 1e-12;
    assert!(cut > last.t0() && cut < last.t1());
    let tau = (cut - last.t0()) / (last.t1() - last.t0());
    let halves = |c: &[Vec<f64>]| -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
        c.iter().map(|p| straight_line::split(p, tau)).unzip()
    };
    let (lo_a, lo_b) = halves(last.lower_all());
    let (hi_a, hi_b) = halves(last.upper_all());
    let mut out = segs[..segs.len() - 1].to_vec();
    out.push(Segment::new(last.t0(), cut, lo_a, hi_a).unwrap());
    out.push(Segment::new(cut, last.t1(), lo_b, hi_b).unwrap());
    Tube::new(tube.agent(), out).unwrap()
}

#[test]
fn cli_campaign_on_a_plan_with_a_picosecond_segment_finishes_without_stalling() {
    // Issue 12: one 1e-12 s segment made the global step 6e-14 s, so
    // `falsify --cases 1` (and `certify`) ran 10⁹ substeps per case and
    // stalled. With the local rule the segment costs 16 substeps. (On the
    // old rule this test stalls; the time limit only ends it sooner.)
    let dir = temp_dir("cli-picosecond");
    let sc = scenario("head-on-swap");
    let mut p = plan(&sc);
    let plain = run_campaign(&sc, &p, &cases(1), None).unwrap();
    for t in &mut p.tubes {
        *t = with_picosecond_segment(t);
    }
    let (s, pp) = write_files(&dir, &sc, &p);
    let args = ["falsify", &s, &pp, "--cases", "1", "--format", "json"];
    let (code, out, err) = tubecert(&[&args[..], &["--time-limit", "300"]].concat(), &dir);
    assert_eq!(code, 0, "{out}{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("JSON report");
    assert_eq!(v["totals"]["cases"], 2, "{out}");
    assert_eq!(v["totals"]["stalled"], 0, "{out}");
    assert_eq!(v["totals"]["failures"], 0, "{out}");
    assert!(v["stopped"].is_null(), "{out}");
    for (a, before) in v["agents"].as_array().unwrap().iter().zip(&plain.agents) {
        // The same step as without the short segment (up to the sampling
        // of the smallest width, which now also samples the short
        // segment), and about the same substeps, not 10⁹.
        let step = a["settings"]["step"].as_f64().unwrap();
        assert!((step - before.settings.step).abs() <= 1e-9 * step, "{a}");
        let n = a["substeps"].as_u64().unwrap();
        assert!(
            n >= 16 && n <= 2 * before.substeps + 1000,
            "{}: {n} substeps, {} without the short segment",
            before.agent,
            before.substeps
        );
    }
}
