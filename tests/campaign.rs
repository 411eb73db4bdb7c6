//! Issue 27: the campaign's evidence reaches the certificate. Merges check
//! what they are told (every refusal by its code); shard reports embed
//! their shrunk counterexamples and the merge keeps them; the regressions
//! directory is re-run first and receives what is found; `certify
//! --campaign` and `gate --campaign` bind the merged campaign; annotations
//! at the real line and column, with replay commands that reproduce; and
//! the small things of the issue, each with its test.

use std::path::{Path, PathBuf};
use std::process::Output;

#[path = "support/campaigns.rs"]
mod campaigns;
#[path = "support/cli.rs"]
mod cli;
#[path = "support/straight_line.rs"]
mod straight_line;
use campaigns::{cases, plan, robots_with_long_hold, scenario, shards};
use straight_line::straight_line_plan;
use tubecert::falsify::adversary::AdversaryKind;
use tubecert::falsify::merge::{merge, Expected, MergeError};
use tubecert::falsify::report::CampaignReport;
use tubecert::falsify::{run_campaign, CampaignConfig};
use tubecert::{Plan, Scenario};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn told(sc: &Scenario, p: &Plan) -> Expected {
    Expected::of(sc, p, None, None, None, None, None).unwrap()
}

fn code_of(r: Result<CampaignReport, MergeError>) -> &'static str {
    r.map(|_| "merged").unwrap_or_else(|e| e.code())
}

#[test]
fn a_merge_refuses_what_it_is_not_told_each_by_its_code() {
    let sc = scenario("head-on-swap");
    let p = plan(&sc);
    let cfg = CampaignConfig {
        cases: 6,
        seed: 999,
        ..CampaignConfig::default()
    };
    let s = shards(&sc, &p, &cfg, 3);
    let want = told(&sc, &p);
    assert!(merge(&s, &want).unwrap().complete());
    // The command's own flags are checked against the shards.
    let with = |f: &dyn Fn(&mut Expected)| {
        let mut w = want.clone();
        f(&mut w);
        code_of(merge(&s, &w))
    };
    assert_eq!(with(&|w| w.cases = Some(512)), "cases-mismatch");
    assert_eq!(with(&|w| w.seed = Some(1)), "seed-mismatch");
    assert_eq!(
        with(&|w| w.adversary = Some(AdversaryKind::PushOut)),
        "adversary-mismatch"
    );
    assert_eq!(with(&|w| w.max_shrink_iters = Some(1)), "settings-mismatch");
    let stepped = Expected::of(&sc, &p, Some(0.001), None, None, None, None).unwrap();
    assert_eq!(code_of(merge(&s, &stepped)), "settings-mismatch");
    // Told right, it merges.
    assert_eq!(
        with(&|w| {
            w.cases = Some(6);
            w.seed = Some(999);
            w.adversary = Some(AdversaryKind::All);
        }),
        "merged"
    );
    // Another plan, another scenario.
    let other = straight_line_plan(&sc, 1, 1).unwrap();
    assert_eq!(code_of(merge(&s, &told(&sc, &other))), "plan-mismatch");
    let mut elsewhere = want.clone();
    elsewhere.scenario_sha256 = "0".repeat(64);
    assert_eq!(code_of(merge(&s, &elsewhere)), "scenario-mismatch");
    // The agents must be the scenario's with the plan's tubes.
    let edited = |f: &dyn Fn(&mut Vec<CampaignReport>)| {
        let mut e = s.clone();
        f(&mut e);
        code_of(merge(&e, &want))
    };
    assert_eq!(
        edited(&|e| e.iter_mut().for_each(|r| {
            r.agents.clear();
            r.totals = tubecert::falsify::report::Totals::of(r);
        })),
        "agents-mismatch",
        "shards of no agent"
    );
    assert_eq!(
        edited(&|e| e.iter_mut().for_each(|r| r.agents.reverse())),
        "agents-mismatch"
    );
    assert_eq!(
        edited(&|e| e[1].agents[0].tube_sha256 = "0".repeat(64)),
        "agents-mismatch"
    );
    assert_eq!(edited(&|e| e[2].agents[1].kappa = 2.0), "settings-mismatch");
    assert_eq!(
        edited(&|e| e[0].tool.version = "0.0.1".into()),
        "tool-version"
    );
    // The existing refusals: seeds, cases, settings, shard counts differ
    // between shards; a shard twice, overlapping merges; counts.
    // Shard 2 of another campaign beside shard 1 of this one.
    let beside = |other: CampaignConfig| {
        let second = shards(&sc, &p, &other, 3).swap_remove(1);
        code_of(merge(&[s[0].clone(), second], &want))
    };
    let cfg_with = |f: &dyn Fn(&mut CampaignConfig)| {
        let mut c = cfg.clone();
        f(&mut c);
        c
    };
    assert_eq!(beside(cfg_with(&|c| c.seed = 1)), "seed-mismatch");
    assert_eq!(beside(cfg_with(&|c| c.cases = 9)), "cases-mismatch");
    assert_eq!(
        beside(cfg_with(&|c| c.step = Some(0.005))),
        "settings-mismatch"
    );
    let halves = shards(&sc, &p, &cfg, 2);
    assert_eq!(
        code_of(merge(&[s[0].clone(), halves[1].clone()], &want)),
        "shard-count-mismatch"
    );
    assert_eq!(
        code_of(merge(&[s[0].clone(), s[0].clone()], &want)),
        "duplicate-shard"
    );
    let first_two = merge(&s[..2], &want).unwrap();
    assert!(!first_two.complete(), "a missing shard is not an error");
    assert_eq!(
        code_of(merge(&[first_two, s[1].clone(), s[2].clone()], &want)),
        "duplicate-shard",
        "overlapping merges"
    );
    assert_eq!(
        edited(&|e| e[1].agents[0].cases += 1),
        "counts",
        "more cases than the shard holds"
    );
    assert_eq!(edited(&|e| e[1].shards = vec![4]), "shard-out-of-range");
    assert_eq!(code_of(merge(&[], &want)), "no-reports");
}

#[test]
fn shard_reports_embed_their_shrunk_counterexamples_and_the_merge_keeps_them() {
    let sc = robots_with_long_hold();
    let p = plan(&sc);
    let cfg = cases(6);
    let whole = run_campaign(&sc, &p, &cfg, None).unwrap();
    let s = shards(&sc, &p, &cfg, 2);
    for r in &s {
        for a in &r.agents {
            let cx = a.counterexample.as_ref().expect("embedded");
            assert_eq!(Some(cx.case), a.first_failure.as_ref().map(|f| f.case));
        }
        // The embedded counterexample survives the JSON report.
        let back = tubecert::falsify::report::read_report(&serde_json::to_string(r).unwrap())
            .expect("reads back");
        assert_eq!(&back, r);
    }
    let merged = merge(&s, &told(&sc, &p)).unwrap();
    for (m, w) in merged.agents.iter().zip(&whole.agents) {
        assert_eq!(m.counterexample, w.counterexample, "{}", m.agent);
        assert!(m.counterexample.is_some());
    }
    // Shown shrunk in the summary.
    let text = tubecert::falsify::report::render_human(&merged, None);
    assert!(text.contains("    shrunk: initial errors ["), "{text}");
    // An embedded counterexample that is not the agent's first failure is refused.
    let mut forged = s.clone();
    let other = forged[1].agents[1].counterexample.clone();
    forged[0].agents[0].counterexample = other;
    assert_eq!(
        code_of(merge(&forged, &told(&sc, &p))),
        "counterexample-mismatch"
    );
}

#[test]
fn embedded_counterexamples_are_bounded_in_count_and_size() {
    use tubecert::falsify::report::{MAX_EMBEDDED_BYTES, MAX_EMBEDDED_COUNTEREXAMPLES};
    let sc = robots_with_long_hold();
    let p = plan(&sc);
    let mut r = run_campaign(&sc, &p, &cases(2), None).unwrap();
    let one = r.agents[0].clone();
    r.agents = (0..MAX_EMBEDDED_COUNTEREXAMPLES + 4)
        .map(|_| one.clone())
        .collect();
    // The second is too large to embed.
    let big = r.agents[1].counterexample.as_mut().unwrap();
    let point = big.disturbance[0].clone();
    let n = MAX_EMBEDDED_BYTES / serde_json::to_string(&point).unwrap().len() + 1;
    big.disturbance = vec![point; n];
    r.bound_counterexamples();
    let kept: Vec<bool> = r
        .agents
        .iter()
        .map(|a| a.counterexample.is_some())
        .collect();
    assert!(kept[0] && !kept[1], "{kept:?}");
    assert_eq!(
        kept.iter().filter(|k| **k).count(),
        MAX_EMBEDDED_COUNTEREXAMPLES,
        "{kept:?}"
    );
    assert!(kept[MAX_EMBEDDED_COUNTEREXAMPLES] && !kept[MAX_EMBEDDED_COUNTEREXAMPLES + 1]);
}

// ---- the command line ----

use cli::{code, expect_in, never_says, says, text, tubecert_in as run_in};

fn tmp(name: &str) -> PathBuf {
    cli::tmpdir("campaign", name)
}

/// `dir/NAME.json` (the normalised scenario, which hashes as the TOML
/// does) and `dir/NAME.plan.json` (straight-line tubes).
fn inputs(dir: &Path, name: &str, sc: &Scenario) -> (String, String) {
    let s = dir.join(format!("{name}.json"));
    std::fs::write(
        &s,
        serde_json::to_string_pretty(&sc.to_json_value()).unwrap(),
    )
    .unwrap();
    let pl = dir.join(format!("{name}.plan.json"));
    plan(sc).save(&pl).unwrap();
    (s.display().to_string(), pl.display().to_string())
}

/// `dir/NAME.toml` (a bundled scenario) and its plan as `plan` makes it.
fn planned(dir: &Path, name: &str) -> (String, String) {
    let s = dir.join(format!("{name}.toml"));
    std::fs::copy(format!("{ROOT}/scenarios/{name}.toml"), &s).unwrap();
    let pl = dir.join(format!("{name}.plan.json"));
    expect_in(
        dir,
        0,
        &[
            "plan",
            s.to_str().unwrap(),
            "-o",
            pl.to_str().unwrap(),
            "--quiet",
        ],
    );
    (s.display().to_string(), pl.display().to_string())
}

fn key(dir: &Path) -> String {
    cli::test_key(dir).display().to_string()
}

/// Runs `certify SCENARIO --key KEY FLAGS` in `dir`, asserting the exit code.
fn certify_in(dir: &Path, code: i32, scenario: &str, key: &str, flags: &[&str]) -> Output {
    expect_in(
        dir,
        code,
        &[&["certify", scenario, "--key", key], flags].concat(),
    )
}

/// Runs `falsify SCENARIO PLAN FLAGS` in `dir`.
fn falsify_in(dir: &Path, scenario: &str, plan: &str, flags: &[&str]) -> Output {
    run_in(dir, &[&["falsify", scenario, plan], flags].concat())
}

const PUB: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/certificates/TEST-ONLY-signing-key.pub.pem"
);

/// Shard reports `shard-I.json` of a campaign, written with `-o`.
fn cli_shards(dir: &Path, s: &str, p: &str, flags: &[&str], n: u32) {
    for i in 1..=n {
        let shard = format!("{i}/{n}");
        let out = format!("shard-{i}.json");
        let mut args = vec!["falsify", s, p, "--shard", &shard, "-o", &out, "--quiet"];
        args.extend_from_slice(flags);
        let o = run_in(dir, &args);
        assert!(matches!(code(&o), 0 | 1), "{}", text(&o));
    }
}

#[test]
fn a_merge_told_other_cases_or_another_seed_fails_with_a_named_error() {
    let dir = tmp("merge-told");
    let (s, p) = inputs(&dir, "swap", &scenario("head-on-swap"));
    // The shards: 2 cases of seed 999 and adversary all.
    cli_shards(&dir, &s, &p, &["--cases", "2", "--seed", "999"], 2);
    let merge = |extra: &[&str]| {
        let mut args = vec!["falsify", &s, &p, "--merge", "shard-1.json", "shard-2.json"];
        args.extend_from_slice(extra);
        run_in(&dir, &args)
    };
    for (flags, code_name) in [
        (
            vec!["--cases", "512", "--seed", "1", "--adversary", "push-out"],
            "seed-mismatch",
        ),
        (vec!["--cases", "512"], "cases-mismatch"),
        (vec!["--adversary", "push-out"], "adversary-mismatch"),
        (vec!["--step", "0.001"], "settings-mismatch"),
        (vec!["--max-shrink-iters", "3"], "settings-mismatch"),
    ] {
        let o = merge(&flags);
        assert_eq!(code(&o), 2, "{flags:?}: {}", text(&o));
        assert!(
            text(&o).contains(&format!(
                "cannot merge campaign reports [{code_name}]: shard-1.json: "
            )),
            "{flags:?}: {}",
            text(&o)
        );
    }
    let o = merge(&[
        "--cases",
        "2",
        "--seed",
        "999",
        "--adversary",
        "all",
        "-o",
        "m.json",
    ]);
    assert_eq!(code(&o), 0, "{}", text(&o));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    assert_eq!(m["seed"], "999", "the seed is a decimal string");
    assert_eq!(m["totals"]["cases"], 4);
    // Empty agent lists, and a report of the previous format, are refused.
    let mut empty: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("shard-1.json")).unwrap()).unwrap();
    empty["agents"] = serde_json::json!([]);
    empty["totals"]["agents"] = 0.into();
    empty["totals"]["cases"] = 0.into();
    std::fs::write(dir.join("empty.json"), empty.to_string()).unwrap();
    let o = expect_in(&dir, 2, &["falsify", &s, &p, "--merge", "empty.json"]);
    says(&o, &["[agents-mismatch]"]);
    empty["format"] = "tubecert-falsify/v1".into();
    std::fs::write(dir.join("v1.json"), empty.to_string()).unwrap();
    let o = expect_in(&dir, 2, &["falsify", &s, &p, "--merge", "v1.json"]);
    says(&o, &["an older tubecert"]);
}

#[test]
fn counterexamples_go_to_regressions_and_are_rerun_first() {
    let dir = tmp("regressions");
    let (s, p) = inputs(&dir, "held", &robots_with_long_hold());
    expect_in(
        &dir,
        1,
        &["falsify", &s, &p, "--cases", "3", "--junit", "j.xml"],
    );
    let kept = dir.join("regressions/paper-robots-2d");
    let mut files: Vec<String> = std::fs::read_dir(&kept)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files.len(), 3, "one per agent: {files:?}");
    assert!(files[0].starts_with("robot-1-") && files[0].ends_with(".json"));
    // Every failure's JUnit message carries the replay command, which reproduces.
    let junit = std::fs::read_to_string(dir.join("j.xml")).unwrap();
    let cmd = junit
        .split("replay: ")
        .nth(1)
        .and_then(|r| r.split(['"', '<']).next())
        .expect("a replay command in the JUnit message")
        .replace("&apos;", "'");
    let words: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(&words[..2], ["tubecert", "falsify"], "{cmd}");
    let o = run_in(&dir, &words[1..]);
    assert_eq!(code(&o), 1, "{cmd}: {}", text(&o));
    says(&o, &["reproduced"]);
    // The next campaign re-runs them first, on the current tubes: they fail again.
    let o = falsify_in(&dir, &s, &p, &["--cases", "1", "--format", "json"]);
    assert_eq!(code(&o), 1);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["totals"]["regressions"], 3);
    assert_eq!(r["totals"]["regression_failures"], 3);
    assert_eq!(r["regressions"][0]["status"], "failed");
    assert_eq!(r["regressions"][0]["file"], files[0].as_str());
    // On the scenario without the long hold they pass; an agent the
    // scenario lacks is skipped; a file that does not read is bad input.
    let (s2, p2) = inputs(&dir, "robots", &scenario("paper-robots-2d"));
    let mut cx: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(kept.join(&files[0])).unwrap()).unwrap();
    cx["agent"] = "nobody".into();
    std::fs::write(kept.join("zz-nobody.json"), cx.to_string()).unwrap();
    let o = falsify_in(&dir, &s2, &p2, &["--cases", "1", "--format", "json"]);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let status: Vec<&str> = r["regressions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["passed", "passed", "passed", "skipped"], "{r}");
    assert_eq!(code(&o), 0, "{}", text(&o));
    std::fs::write(kept.join("broken.json"), "{").unwrap();
    let o = expect_in(&dir, 2, &["falsify", &s2, &p2, "--cases", "1"]);
    says(&o, &["broken.json"]);
    // --no-regressions neither reads nor writes.
    let o = falsify_in(
        &dir,
        &s,
        &p,
        &["--cases", "1", "--no-regressions", "--format", "json"],
    );
    assert_eq!(code(&o), 1);
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["regressions"], serde_json::json!([]));
    assert!(r["agents"][0]["counterexample_file"].is_null());
}

#[test]
fn certify_binds_the_merged_campaign_and_refuses_another() {
    let dir = tmp("certify");
    let (s, p) = planned(&dir, "head-on-swap");
    cli_shards(&dir, &s, &p, &["--cases", "6", "--seed", "1"], 3);
    expect_in(
        &dir,
        0,
        &[
            "falsify",
            &s,
            &p,
            "--cases",
            "6",
            "--seed",
            "1",
            "--merge",
            "shard-1.json",
            "shard-2.json",
            "shard-3.json",
            "-o",
            "merged.json",
            "--quiet",
        ],
    );
    let k = key(&dir);
    // The exact form.
    let o = expect_in(
        &dir,
        0,
        &[
            "certify",
            &s,
            "--plan",
            &p,
            "--campaign",
            "merged.json",
            "--key",
            &k,
            "--output",
            "C.json",
        ],
    );
    says(
        &o,
        &["falsification: 12 cases (6 per agent, seed 1, 3 shards merged)"],
    );
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("C.json")).unwrap()).unwrap();
    let total: u64 = (1..=3)
        .map(|i| {
            let r: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(dir.join(format!("shard-{i}.json"))).unwrap(),
            )
            .unwrap();
            r["totals"]["cases"].as_u64().unwrap()
        })
        .sum();
    assert_eq!(c["falsification"]["cases"], total);
    assert_eq!(c["falsification"]["seed"], "1");
    expect_in(&dir, 0, &["verify", "C.json", "--pubkey", PUB]);
    // Refused: another plan, a shard alone, flags that are not the campaign's.
    let other = dir.join("other.plan.json");
    straight_line_plan(&scenario("head-on-swap"), 1, 1)
        .unwrap()
        .save(&other)
        .unwrap();
    for (args, why) in [
        (
            vec![
                "--plan",
                other.to_str().unwrap(),
                "--campaign",
                "merged.json",
            ],
            "[plan-mismatch]",
        ),
        (
            vec!["--plan", &p, "--campaign", "shard-1.json"],
            "[incomplete]",
        ),
        (
            vec!["--plan", &p, "--campaign", "merged.json", "--seed", "2"],
            "[seed-mismatch]",
        ),
        (
            vec!["--plan", &p, "--campaign", "merged.json", "--cases", "7"],
            "[cases-mismatch]",
        ),
    ] {
        let mut all = vec!["certify", s.as_str()];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["--key", &k, "-o", "D.json"]);
        let o = run_in(&dir, &all);
        assert_eq!(code(&o), 2, "{args:?}: {}", text(&o));
        assert!(text(&o).contains(why), "{args:?}: {}", text(&o));
        assert!(!dir.join("D.json").exists());
    }
}

#[test]
fn a_falsified_campaign_gates_red_with_a_replay_annotation_and_its_regression() {
    let dir = tmp("gate-red");
    let scn = cli::held_scenario(&dir);
    expect_in(
        &dir,
        0,
        &["plan", "held.toml", "-o", "held.plan.json", "--quiet"],
    );
    cli_shards(
        &dir,
        "held.toml",
        "held.plan.json",
        &["--cases", "4", "--seed", "1"],
        2,
    );
    expect_in(
        &dir,
        1,
        &[
            "falsify",
            "held.toml",
            "held.plan.json",
            "--cases",
            "4",
            "--seed",
            "1",
            "--merge",
            "shard-1.json",
            "shard-2.json",
            "-o",
            "campaign.json",
            "--quiet",
            "--no-regressions",
        ],
    );
    let o = run_in(
        &dir,
        &[
            "gate",
            "held.toml",
            "--campaign",
            "campaign.json",
            "--unsigned",
            "--github",
            "--out-dir",
            "certs",
            "--junit",
            "gate.xml",
        ],
    );
    assert_eq!(code(&o), 1, "a red gate: {}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let line = out
        .lines()
        .find(|l| {
            l.starts_with("::error file=held.toml,") && l.contains("title=tubecert robot-1::")
        })
        .unwrap_or_else(|| panic!("no annotation for robot-1: {out}"));
    // At robot-1's name, line and column.
    let text_of = std::fs::read_to_string(&scn).unwrap();
    let at = text_of
        .lines()
        .position(|l| l.contains("name = \"robot-1\""))
        .unwrap()
        + 1;
    assert!(line.contains(&format!(",line={at},col=8,")), "{line}");
    let cmd = line.split("replay: ").nth(1).expect("a replay command");
    let words: Vec<&str> = cmd.split_whitespace().collect();
    assert_eq!(&words[..2], ["tubecert", "falsify"], "{cmd}");
    let o = run_in(&dir, &words[1..]);
    assert_eq!(code(&o), 1, "{cmd}: {}", text(&o));
    says(&o, &["reproduced"]);
    assert!(
        words[5].starts_with("regressions/paper-robots-2d/robot-1-"),
        "{cmd}"
    );
    assert!(dir.join(words[5]).is_file());
    let junit = std::fs::read_to_string(dir.join("gate.xml")).unwrap();
    assert!(
        junit.contains("name=\"falsification_cases\" value=\"12\""),
        "{junit}"
    );
    assert!(
        junit.contains(
            "replay: tubecert falsify held.toml certs/held.plan.json --replay regressions/"
        ),
        "{junit}"
    );
}

#[test]
fn gate_refuses_a_campaign_for_no_scenario_and_shared_plan_lookups() {
    let dir = tmp("gate-refusals");
    let (s, p) = inputs(&dir, "swap", &scenario("head-on-swap"));
    cli_shards(&dir, &s, &p, &["--cases", "2"], 1);
    let robots = format!("{ROOT}/scenarios/paper-robots-2d.toml");
    let o = expect_in(
        &dir,
        2,
        &[
            "gate",
            &robots,
            "--campaign",
            "shard-1.json",
            "--unsigned",
            "--cases",
            "1",
            "--quiet",
        ],
    );
    says(&o, &["which is not gated here"]);
    // Two scenarios of one stem take one --plan-dir plan: refused before any work.
    for d in ["a", "b"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
        std::fs::copy(
            format!("{ROOT}/scenarios/head-on-swap.toml"),
            dir.join(d).join("s.toml"),
        )
        .unwrap();
    }
    std::fs::create_dir_all(dir.join("plans")).unwrap();
    std::fs::copy(&p, dir.join("plans/s.plan.json")).unwrap();
    let o = expect_in(
        &dir,
        2,
        &[
            "gate",
            "a/s.toml",
            "b/s.toml",
            "--plan-dir",
            "plans",
            "--unsigned",
            "--junit",
            "g.xml",
        ],
    );
    says(&o, &["both would take their plan from plans/s.plan.json"]);
    assert!(!dir.join("g.xml").exists(), "nothing written");
    // And unsigned without --plan-dir: their plans would have one name.
    let o = expect_in(&dir, 2, &["gate", "a/s.toml", "b/s.toml", "--unsigned"]);
    says(&o, &["both would write"]);
}

#[test]
fn a_validation_error_on_line_40_is_annotated_at_line_40() {
    let dir = tmp("line-40");
    let mut t = String::from(
        "format = \"tubecert-scenario/v1\"\nname = \"forty\"\ndimension = 2\n\n[arena]\nlo = [0.0, 0.0]\nhi = [10.0, 10.0]\n\n[defaults]\ndeadline = 10.0\nradius = 0.0\ndisturbance = 0.0\nmin_width = 0.1\nmax_width = 0.5\ndynamics = { model = \"single_integrator\" }\ncontroller = { gain = 1.0 }\n",
    );
    while t.lines().count() < 36 {
        t.push_str("# padding\n");
    }
    t.push_str("[[agents]]\nname = \"a\"\nstart = { lo = [1.0, 1.0], hi = [1.5, 1.5] }\ntarget = { lo = [8.0, 8.0], hi = [8.5, 18.5] }\n");
    assert!(t.lines().nth(39).unwrap().starts_with("target"));
    std::fs::write(dir.join("forty.toml"), &t).unwrap();
    let o = expect_in(
        &dir,
        2,
        &[
            "gate",
            "forty.toml",
            "--unsigned",
            "--github",
            "--junit",
            "g.xml",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        out.contains(
            "::error file=forty.toml,line=40,col=10,title=tubecert scenario::agents[0].target: "
        ),
        "{out}"
    );
    // The same in JSON: the value's line and column.
    let json = "{\"format\": \"tubecert-scenario/v1\", \"name\": \"j\", \"dimension\": 2,\n\"arena\": {\"lo\": [0, 0], \"hi\": [10, 10]},\n\"defaults\": {\"deadline\": 10, \"radius\": 0, \"disturbance\": 0, \"min_width\": 0.1, \"max_width\": 0.5, \"dynamics\": {\"model\": \"single_integrator\"}, \"controller\": {\"gain\": 1}},\n\"agents\": [\n  {\"name\": \"a\", \"start\": {\"lo\": [1, 1], \"hi\": [1.5, 1.5]},\n   \"target\": {\"lo\": [8, 8], \"hi\": [8.5, 18.5]}}]}\n";
    std::fs::write(dir.join("j.json"), json).unwrap();
    let o = expect_in(&dir, 2, &["gate", "j.json", "--unsigned", "--github"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("::error file=j.json,line=6,col=14,"),
        "{}",
        text(&o)
    );
}

// ---- the small things ----

#[test]
fn plan_to_standard_output_is_refused_and_writes_no_file_named_dash() {
    let dir = tmp("plan-dash");
    let o = expect_in(
        &dir,
        2,
        &[
            "plan",
            &format!("{ROOT}/scenarios/head-on-swap.toml"),
            "-o",
            "-",
        ],
    );
    says(&o, &["`-` is not a file name here"]);
    assert!(!dir.join("-").exists());
}

#[test]
fn extract_creates_the_folders_of_its_outputs_and_the_digests_are_sha256sum() {
    let dir = tmp("extract");
    let cert = format!("{ROOT}/certificates/head-on-swap.json");
    expect_in(
        &dir,
        0,
        &[
            "extract",
            &cert,
            "--scenario",
            "a/b/s.json",
            "--plan",
            "c/p.json",
        ],
    );
    // The attestation's subjects are these files' SHA-256 (what `sha256sum` prints).
    let k = key(&dir);
    expect_in(&dir, 0, &["attest", &cert, "--key", &k, "-o", "env.json"]);
    let env: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("env.json")).unwrap()).unwrap();
    use base64::Engine as _;
    let statement: serde_json::Value = serde_json::from_slice(
        &base64::engine::general_purpose::STANDARD
            .decode(env["payload"].as_str().unwrap())
            .unwrap(),
    )
    .unwrap();
    for (i, f) in ["a/b/s.json", "c/p.json"].iter().enumerate() {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert_eq!(
            statement["subject"][i]["digest"]["sha256"],
            tubecert::canonical::sha256_hex(&bytes),
            "{f}"
        );
    }
}

#[test]
fn verify_of_a_toml_scenario_says_it_is_a_scenario() {
    let o = run_in(
        Path::new(ROOT),
        &["verify", "scenarios/head-on-swap.toml", "--pubkey", PUB],
    );
    assert_eq!(code(&o), 2, "{}", text(&o));
    says(&o, &["this is a scenario (TOML), not a certificate"]);
}

#[test]
fn a_zero_case_campaign_is_not_reported_as_certified_silently() {
    let dir = tmp("zero");
    let (s, p) = planned(&dir, "head-on-swap");
    let k = key(&dir);
    let o = certify_in(
        &dir,
        0,
        &s,
        &k,
        &[
            "--plan", &p, "--cases", "0", "-o", "c.json", "--junit", "j.xml",
        ],
    );
    says(
        &o,
        &[
            "NOTHING TESTED: no falsification case ran",
            "the controller was not tested",
        ],
    );
    let junit = std::fs::read_to_string(dir.join("j.xml")).unwrap();
    assert!(junit.contains("name=\"campaign/cases\""), "{junit}");
    let o = falsify_in(&dir, &s, &p, &["--cases", "0"]);
    says(&o, &["NOTHING TESTED (no case ran)"]);
    let o = run_in(&dir, &["gate", &s, "--cases", "0", "--unsigned"]);
    says(&o, &["the controller was NOT tested"]);
}

#[test]
fn counts_margins_and_stalemates_read_right() {
    let dir = tmp("words");
    let (s, p) = planned(&dir, "head-on-swap");
    let o = falsify_in(&dir, &s, &p, &["--cases", "1"]);
    let t = text(&o);
    assert!(t.contains("1 case per agent"), "{t}");
    assert!(!t.contains("1 cases"), "{t}");
    // A margin near zero keeps its significant digits; t = 0 is the start.
    assert!(!t.contains("0.000000 at"), "{t}");
    assert!(t.contains("at the start (t = 0 s)"), "{t}");
    let k = key(&dir);
    certify_in(
        &dir,
        0,
        &s,
        &k,
        &["--plan", &p, "--cases", "1", "-o", "c.json"],
    );
    let o = run_in(&dir, &["verify", "c.json", "--pubkey", PUB]);
    says(&o, &["falsification (evidence, not proof) 2 cases"]);
    // A stalemate says so once.
    cli::blocked_corridor(&dir);
    let o = certify_in(
        &dir,
        1,
        "blocked.toml",
        &k,
        &["--cases", "1", "-o", "b.json"],
    );
    says(&o, &["negotiation stalemate: "]);
    never_says(&o, &["stalemate: stalemate:"]);
}

#[test]
fn a_public_key_given_as_the_signing_key_gets_no_chmod_advice() {
    let dir = tmp("pubkey");
    let pubkey = dir.join("tubecert.pub");
    std::fs::copy(PUB, &pubkey).unwrap();
    cli::set_mode(&pubkey, 0o644);
    let shipped = format!("{ROOT}/scenarios/head-on-swap.toml");
    let o = certify_in(&dir, 2, &shipped, "tubecert.pub", &["-o", "c.json"]);
    says(&o, &["this is a public key"]);
    never_says(&o, &["chmod"]);
}

#[test]
fn progress_off_a_terminal_is_a_line_at_most_every_five_seconds() {
    let dir = tmp("progress");
    let (s, p) = inputs(&dir, "drones", &scenario("paper-drones-3d"));
    let clock = std::time::Instant::now();
    let o = falsify_in(
        &dir,
        &s,
        &p,
        &[
            "--cases",
            "1000000",
            "--time-limit",
            "7",
            "--no-regressions",
        ],
    );
    let secs = clock.elapsed().as_secs_f64();
    assert_eq!(code(&o), 3, "{}", text(&o));
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("falsify: campaign "))
        .collect();
    assert!(!lines.is_empty(), "a 7 s run says how far it is: {err}");
    assert!(
        lines.len() as f64 <= secs / 5.0 + 1.0,
        "{} lines in {secs:.1} s: {err}",
        lines.len()
    );
    assert!(lines[0].contains(" cases ("), "{err}");
    assert!(!err.contains('\r'), "no redrawn line off a terminal");
    // The stop says how many cases each agent got and what exit 3 means.
    assert!(
        err.contains("stopped early: time limit reached after"),
        "{err}"
    );
    assert!(
        err.contains("exit 3 (inconclusive: not every case ran)"),
        "{err}"
    );
}
