//! The work budget per obligation (`check::Settings::max_work`): the two
//! hostile plans of the checker review — tubes whose degree-32 bounds are
//! one ulp apart (bisection never separates them) and a 1,000-point convex
//! obstacle one ulp from a tube (an untrusted LP per slab) — end as
//! inconclusive with the *default* settings, having spent at most the
//! budget. Asserted on the deterministic work counts, never on wall time.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::*;
use tubecert::check::{self, Settings, Verdict};
use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::Plan;

type Box2 = ([f64; 2], [f64; 2]);

/// Agents in a 2-D arena, zero radii and clearance, with the given start
/// and target boxes `(lo, hi)`, which hold their tubes at `t = 0` and at the
/// horizon, and extra TOML (obstacles).
fn open_scenario(sets: &[(Box2, Box2)], obstacles: &str) -> Scenario {
    let mut t = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"hostile\"\ndimension = 2\nhorizon = 10.0\nclearance = 0.0\n\
         [arena]\nlo = [-100.0, -100.0]\nhi = [100.0, 100.0]\n{obstacles}\n[defaults]\ndeadline = 10.0\nradius = 0.0\n\
         disturbance = 0.0\nmin_width = 0.01\nmax_width = 2.0\ndynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n"
    );
    for (i, ((slo, shi), (glo, ghi))) in sets.iter().enumerate() {
        t.push_str(&format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {{ lo = {slo:?}, hi = {shi:?} }}\ntarget = {{ lo = {glo:?}, hi = {ghi:?} }}\n"
        ));
    }
    scenario::from_str(&t, Syntax::Toml)
        .unwrap_or_else(|e| panic!("test scenario invalid: {:?}\n{t}", e.issues()))
}

/// Degree-31 coefficients around 1, multiples of 2⁻⁴⁰ (so that elevating
/// them to degree 32 is exact in `f64`).
fn wiggle() -> Vec<f64> {
    let q = 2f64.powi(40);
    (0..32)
        .map(|i| 1.0 + (0.01 * (i as f64).sin() * q).round() / q)
        .collect()
}

/// The same polynomial with degree 32: `c'_j = (j c_{j−1} + (32 − j) c_j) / 32`,
/// every operation exact for [`wiggle`]'s coefficients.
fn elevated(c: &[f64]) -> Vec<f64> {
    let d = c.len(); // new degree
    let mut out = vec![c[0]];
    for j in 1..d {
        let x = (j as f64 * c[j - 1] + (d - j) as f64 * c[j]) / d as f64;
        out.push(x);
    }
    out.push(c[d - 1]);
    out
}

fn down(c: &[f64]) -> Vec<f64> {
    c.iter().map(|x| x.next_down()).collect()
}

fn shift(c: &[f64], d: f64) -> Vec<f64> {
    c.iter().map(|x| x + d).collect()
}

/// a1's lower y-bound is a degree-31 polynomial `q`; a0's upper y-bound is
/// `q` written with degree 32 (exactly), every coefficient one ulp lower.
/// The real gap is positive everywhere, but no interval enclosure shows it
/// — not the interval degree elevation that compares the two, not any
/// restriction to a slab — and no instant is a certain collision, so
/// bisection never decides a slab.
fn degree_32_one_ulp_apart() -> (Scenario, Plan) {
    let q = wiggle();
    let c = down(&elevated(&q));
    assert!(c.iter().zip(elevated(&q)).all(|(a, b)| *a < b));
    // the start and target boxes are R(0) and R(H) (containment is closed)
    let a0 = |y: f64| ([0.0, y - 0.5], [1.0, y]);
    let a1 = |y: f64| ([0.0, y], [1.0, y + 0.5]);
    let s = open_scenario(&[(a0(c[0]), a0(c[32])), (a1(q[0]), a1(q[31]))], "");
    let a = tube(
        "a0",
        vec![seg(
            0.0,
            10.0,
            vec![vec![0.0], shift(&c, -0.5)],
            vec![vec![1.0], c.clone()],
        )],
    );
    let b = tube(
        "a1",
        vec![seg(
            0.0,
            10.0,
            vec![vec![0.0], q.clone()],
            vec![vec![1.0], shift(&q, 0.5)],
        )],
    );
    let p = plan(&s, vec![a, b]);
    (s, p)
}

/// A still box `[0, 1]²` and a convex obstacle of 1,000 points (the most a
/// scenario may have): 999 on
/// the line `x + y = 2 + 2⁻⁵²` (one ulp of 1 beyond the box's corner
/// `(1, 1)`, every coordinate exact) and one far corner. No axis separates,
/// so every slab asks the untrusted LP for a normal, and the kernel check of
/// any normal it returns fails.
fn hull_one_ulp_away() -> (Scenario, Plan) {
    let mut pts: Vec<String> = (0..999)
        .map(|i| {
            let s = i as f64 / 1024.0;
            let (x, y) = (1.0 + s, 1.0 + f64::EPSILON - s);
            assert_eq!(x + y, 2.0 + f64::EPSILON, "exact coordinates");
            format!("[{x:?}, {y:?}]")
        })
        .collect();
    pts.push("[3.0, 3.0]".into());
    let obstacle = format!(
        "[[obstacles]]\nname = \"wall\"\nconvex = {{ points = [{}] }}\n",
        pts.join(", ")
    );
    // the agent comes from [-10, -9] x [0, 1] (its start and target, away
    // from the obstacle), waits on [0, 1]^2 for 2 s and goes back
    let home = ([-10.0, 0.0], [-9.0, 1.0]);
    let s = open_scenario(&[(home, home)], &obstacle);
    let go = |t0: f64, t1: f64, from: f64, to: f64| {
        seg(
            t0,
            t1,
            vec![vec![from, to], vec![0.0]],
            vec![vec![from + 1.0, to + 1.0], vec![1.0]],
        )
    };
    let a = tube(
        "a0",
        vec![
            go(0.0, 4.0, -10.0, 0.0),
            still(4.0, 6.0, &[0.0, 0.0], &[1.0, 1.0]),
            go(6.0, 10.0, 0.0, -10.0),
        ],
    );
    let p = plan(&s, vec![a]);
    (s, p)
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

#[test]
fn degree_32_bounds_one_ulp_apart_end_inconclusive_within_the_default_budget() {
    let (s, p) = degree_32_one_ulp_apart();
    let settings = Settings::default();
    let r = result_of(&s, &p, "pair/a0/a1", &settings);
    assert_budget_spent(&r, &settings);
    // every other obligation holds, so the plan as a whole is inconclusive
    let report = check::check(&s, &p, &settings).unwrap();
    assert_eq!(report.overall(), check::Overall::Inconclusive);
}

#[test]
fn convex_obstacle_one_ulp_away_ends_inconclusive_within_the_default_budget() {
    let (s, p) = hull_one_ulp_away();
    let settings = Settings::default();
    let r = result_of(&s, &p, "obstacle/a0/wall", &settings);
    assert_budget_spent(&r, &settings);
    let report = check::check(&s, &p, &settings).unwrap();
    assert_eq!(report.overall(), check::Overall::Inconclusive);
}

#[test]
fn the_work_count_is_deterministic_and_a_smaller_budget_spends_less() {
    let (s, p) = degree_32_one_ulp_apart();
    let small = Settings {
        max_work: 5_000_000,
        ..Settings::default()
    };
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
    let zero = Settings {
        max_work: 0,
        ..Settings::default()
    };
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
    let out = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .output()
        .expect("run tubecert");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
    )
}

#[test]
fn check_cli_exits_3_on_both_hostile_plans_and_reports_the_work() {
    for (tag, (s, p), id) in [
        ("deg32", degree_32_one_ulp_apart(), "pair/a0/a1"),
        ("hull", hull_one_ulp_away(), "obstacle/a0/wall"),
    ] {
        let (sp, pp) = write_files(&s, &p, tag);
        let (code, out) = tubecert(&[
            "check",
            sp.to_str().unwrap(),
            pp.to_str().unwrap(),
            "--format",
            "json",
        ]);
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
    let (sp, pp) = (sp.to_str().unwrap(), pp.to_str().unwrap());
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
    let (code, _) = tubecert(&["keygen", "--out", dir.to_str().unwrap()]);
    assert_eq!(code, 0);
    let key = dir.join("tubecert.key");
    let cert = dir.join("c.json");
    let (code, out) = tubecert(&[
        "certify",
        sp.to_str().unwrap(),
        "--plan",
        pp.to_str().unwrap(),
        "--key",
        key.to_str().unwrap(),
        "--cases",
        "4",
        "--max-work",
        "3000000",
        "-o",
        cert.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, 3, "{out}");
    let c: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cert).unwrap()).unwrap();
    assert_eq!(c["checker"]["settings"]["max_work"], 3_000_000);
    assert_eq!(c["verdict"], "inconclusive");
    let pubkey = dir.join("tubecert.pub");
    let (code, out) = tubecert(&[
        "verify",
        "--full",
        cert.to_str().unwrap(),
        "--pubkey",
        pubkey.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{out}");
    // a policy demanding default settings rejects the weaker budget
    let (code, out) = tubecert(&[
        "verify",
        cert.to_str().unwrap(),
        "--pubkey",
        pubkey.to_str().unwrap(),
        "--require-default-settings",
    ]);
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("weaker than the defaults"), "{out}");
    std::fs::remove_dir_all(dir).ok();
}
