//! The work budget per obligation (`check::Settings::max_work`): the two
//! hostile plans of the checker review — tubes whose degree-32 bounds are
//! one ulp apart (bisection never separates them) and a 1,000-point convex
//! obstacle one ulp from a tube (an untrusted LP per slab) — end as
//! inconclusive with the *default* settings, having spent at most the
//! budget. Asserted on the deterministic work counts, never on wall time.

#[path = "support/cli.rs"]
mod cli;
mod common;
#[path = "support/hostile.rs"]
mod hostile;

use std::path::PathBuf;

use cli::certify_args;
use common::*;
use hostile::{degree_32_one_ulp_apart, hull_one_ulp_away, open_scenario, windows_touching};
use tubecert::check::{self, Settings, Verdict};
use tubecert::scenario::Scenario;
use tubecert::Plan;

/// The default settings with a work budget of `max_work` units.
fn budget(max_work: u64) -> Settings {
    Settings {
        max_work,
        ..Settings::default()
    }
}

/// Checks with `settings`; returns the result of obligation `id`.
fn result_of(s: &Scenario, p: &Plan, id: &str, settings: &Settings) -> check::ObligationResult {
    let r = check::check(s, p, settings).expect("plan matches");
    r.results
        .into_iter()
        .find(|r| r.obligation.id == id)
        .unwrap_or_else(|| panic!("no obligation {id}"))
}

/// The obligation ends inconclusive because the work budget ran out (not
/// the slab budget), having spent at most the budget.
fn assert_budget_spent(r: &check::ObligationResult, settings: &Settings) {
    let Verdict::Inconclusive(w) = &r.verdict else {
        panic!(
            "{}: expected inconclusive, got {:?}",
            r.obligation.id, r.verdict
        );
    };
    assert!(w.count > 0);
    assert!(
        r.work <= settings.max_work,
        "{} > {}",
        r.work,
        settings.max_work
    );
    assert!(
        r.slabs < settings.max_slabs,
        "the slab budget, not the work budget, ended the search ({} slabs)",
        r.slabs
    );
    // the budget was really used up: the next slab did not fit
    assert!(
        r.work > settings.max_work / 2,
        "only {} of {} units spent",
        r.work,
        settings.max_work
    );
}

/// Both hostile plans (one case each, named in the messages): the obligation
/// under attack spends the default budget, and as every other obligation
/// holds, the plan as a whole is inconclusive.
#[test]
fn both_hostile_plans_end_inconclusive_within_the_default_budget() {
    for (name, (s, p), id) in [
        (
            "degree-32 bounds one ulp apart",
            degree_32_one_ulp_apart(),
            "pair/a0/a1",
        ),
        (
            "convex obstacle one ulp away",
            hull_one_ulp_away(),
            "obstacle/a0/wall",
        ),
    ] {
        let settings = Settings::default();
        let r = result_of(&s, &p, id, &settings);
        assert_budget_spent(&r, &settings);
        let report = check::check(&s, &p, &settings).unwrap();
        assert_eq!(report.overall(), check::Overall::Inconclusive, "{name}");
    }
}

#[test]
fn the_work_count_is_deterministic_and_a_smaller_budget_spends_less() {
    let (s, p) = degree_32_one_ulp_apart();
    let small = budget(5_000_000);
    let r1 = result_of(&s, &p, "pair/a0/a1", &small);
    let r2 = result_of(&s, &p, "pair/a0/a1", &small);
    assert_budget_spent(&r1, &small);
    assert_eq!((r1.work, r1.slabs), (r2.work, r2.slabs));
    assert_eq!(r1.verdict, r2.verdict);
    // and across thread counts: the search of one obligation is sequential
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let r3 = pool.install(|| result_of(&s, &p, "pair/a0/a1", &small));
    assert_eq!((r1.work, r1.slabs), (r3.work, r3.slabs));
}

#[test]
fn a_budget_of_zero_certifies_nothing_that_needs_a_slab() {
    let (s, p) = two_still_boxes();
    let zero = budget(0);
    let r = result_of(&s, &p, "arena/a0", &zero);
    assert!(
        matches!(r.verdict, Verdict::Inconclusive(_)),
        "{:?}",
        r.verdict
    );
    assert_eq!(r.work, 0);
    // with the default budget the same obligation is certified
    let r = result_of(&s, &p, "arena/a0", &Settings::default());
    assert!(r.verdict.is_certified(), "{:?}", r.verdict);
    assert!(r.work > 0);
}

fn two_still_boxes() -> (Scenario, Plan) {
    let (u, v) = (([0.0, 0.0], [1.0, 1.0]), ([3.0, 3.0], [4.0, 4.0]));
    let s = open_scenario(&[(u, u), (v, v)], "");
    let a = tube("a0", vec![still(0.0, 10.0, &[0.0, 0.0], &[1.0, 1.0])]);
    let b = tube("a1", vec![still(0.0, 10.0, &[3.0, 3.0], &[4.0, 4.0])]);
    let p = plan(&s, vec![a, b]);
    (s, p)
}

/// Writes the scenario (as JSON) and the plan to a fresh directory.
fn write_files(s: &Scenario, p: &Plan, tag: &str) -> (PathBuf, PathBuf) {
    let dir = std::env::temp_dir().join(format!("tubecert-budget-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let sp = dir.join("scenario.json");
    let pp = dir.join("plan.json");
    std::fs::write(&sp, s.to_json_value().to_string()).unwrap();
    p.save(&pp).unwrap();
    (sp, pp)
}

fn tubecert(args: &[&str]) -> (i32, String) {
    let (code, out, _) = cli::outcome(cli::tubecert(args));
    (code, out)
}

#[test]
fn check_cli_exits_3_on_both_hostile_plans_and_reports_the_work() {
    for (tag, (s, p), id) in [
        ("deg32", degree_32_one_ulp_apart(), "pair/a0/a1"),
        ("hull", hull_one_ulp_away(), "obstacle/a0/wall"),
    ] {
        let (sp, pp) = write_files(&s, &p, tag);
        let (code, out) = tubecert(&["check", cli::s(&sp), cli::s(&pp), "--format", "json"]);
        assert_eq!(code, 3, "{tag}: {out}");
        let doc: serde_json::Value = serde_json::from_str(&out).expect("JSON");
        assert_eq!(doc["verdict"], "inconclusive", "{tag}");
        let max = Settings::default().max_work;
        assert_eq!(doc["settings"]["max_work"], max);
        let ob = doc["obligations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .unwrap();
        assert_eq!(ob["verdict"], "inconclusive", "{tag}");
        let work = ob["work"].as_u64().unwrap();
        assert!(work <= max && work > max / 2, "{tag}: {work}");
        std::fs::remove_dir_all(sp.parent().unwrap()).ok();
    }
}

#[test]
fn check_cli_takes_max_work_and_rejects_counts_above_2_pow_53() {
    let (s, p) = degree_32_one_ulp_apart();
    let (sp, pp) = write_files(&s, &p, "flag");
    let (sp, pp) = (cli::s(&sp), cli::s(&pp));
    let (code, out) = tubecert(&["check", sp, pp, "--max-work", "1000000", "--format", "json"]);
    assert_eq!(code, 3, "{out}");
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(doc["settings"]["max_work"], 1_000_000);
    assert!(doc["summary"]["work"].as_u64().unwrap() > 0);
    for o in doc["obligations"].as_array().unwrap() {
        assert!(o["work"].as_u64().unwrap() <= 1_000_000, "{o}");
    }
    let (code, _) = tubecert(&["check", sp, pp, "--max-work", "9007199254740993"]);
    assert_eq!(code, 2);
    std::fs::remove_dir_all(std::path::Path::new(sp).parent().unwrap()).ok();
}

#[test]
fn certify_records_the_budget_and_verify_full_re_derives_with_it() {
    // the hostile pair, certified with a small budget: inconclusive (exit 3),
    // the budget recorded; verify --full re-derives with exactly it and
    // reaches the same verdicts (exit 3: authentic, inconclusive)
    let (s, p) = degree_32_one_ulp_apart();
    let (sp, pp) = write_files(&s, &p, "certify");
    let dir = sp.parent().unwrap().to_path_buf();
    let (code, _) = tubecert(&["keygen", "--out", cli::s(&dir)]);
    assert_eq!(code, 0);
    let key = dir.join("tubecert.key");
    let cert = dir.join("c.json");
    let flags = ["--cases", "4", "--max-work", "3000000", "--quiet"];
    let (code, out) = tubecert(&certify_args(
        cli::s(&sp),
        cli::s(&pp),
        cli::s(&key),
        cli::s(&cert),
        &flags,
    ));
    assert_eq!(code, 3, "{out}");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    assert_eq!(c["checker"]["settings"]["max_work"], 3_000_000);
    assert_eq!(c["verdict"], "inconclusive");
    let pubkey = dir.join("tubecert.pub");
    let (code, out) = tubecert(&[
        "verify",
        "--full",
        cli::s(&cert),
        "--pubkey",
        cli::s(&pubkey),
    ]);
    assert_eq!(code, 3, "{out}");
    // a policy demanding default settings rejects the weaker budget
    let (code, out) = tubecert(&[
        "verify",
        cli::s(&cert),
        "--pubkey",
        cli::s(&pubkey),
        "--require-default-settings",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("weaker than the defaults"), "{out}");
    std::fs::remove_dir_all(dir).ok();
}

/// Issue 24 item 1: windows touching their edges each spend the whole
/// per-obligation budget; the whole check's budget
/// (`total_work_per_unit × size`) bounds the sum. The cheap obligations are
/// decided first and still certified; every window is inconclusive with the
/// budget named; the total spent is at most the shared budget; and the
/// verdicts are the same with one thread or several.
#[test]
fn many_windows_touching_their_edges_share_one_budget() {
    let (s, p) = windows_touching(40);
    let settings = Settings::default();
    let report = check::check(&s, &p, &settings).expect("plan matches");
    let problem = check::Problem::new(&s, &p).unwrap();
    let total = check::shared_budget(&problem, &settings, report.results.len()).unwrap();
    let spent: u64 = report.results.iter().map(|r| r.work).sum();
    assert!(spent <= total, "{spent} > {total}");
    assert!(spent > total / 2, "the budget was used: {spent} of {total}");
    for r in &report.results {
        if r.obligation.id.starts_with("window/") {
            assert!(
                matches!(r.verdict, Verdict::Inconclusive(_)),
                "{}: {:?}",
                r.obligation.id,
                r.verdict
            );
            let why = r.budget.as_deref().expect("the reason is named");
            assert!(why.contains("the check's work budget"), "{why}");
        } else {
            assert!(
                r.verdict.is_certified(),
                "{}: {:?}",
                r.obligation.id,
                r.verdict
            );
        }
    }
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| check::check(&s, &p, &settings).unwrap());
    assert_eq!(one.results, report.results);
    // without the shared budget each window gets max_work: more work
    let first = report
        .results
        .iter()
        .find(|r| r.obligation.id == "window/a/0")
        .unwrap();
    assert!(first.work < settings.max_work, "{}", first.work);
}
