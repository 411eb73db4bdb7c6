//! Temporal missions (issue 16, part 1): timed windows, timed obstacles, the
//! width cap, derived width defaults, their validation, checking, witness
//! re-checking as `verify` does it, and `tubecert import`.

use std::path::{Path, PathBuf};
use std::process::Command;

use tubecert::cert::obligations::{records, TrustedWitnessChecker};
use tubecert::cert::{ObligationVerdict, WitnessChecker};
use tubecert::check::{self, Settings, Verdict};
use tubecert::import;
use tubecert::scenario::{self, Syntax};
use tubecert::Plan;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn load(rel: &str) -> tubecert::Scenario {
    scenario::load(&root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn plan(rel: &str) -> Plan {
    Plan::load(&root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

// --- compatibility --------------------------------------------------------------

/// The canonical hashes of the shipped scenarios, as they were before the
/// temporal fields existed (taken from the release before this change).
#[test]
fn shipped_scenarios_keep_their_canonical_hashes() {
    let pinned = [
        (
            "scenarios/example1-four-agents.toml",
            "9707f2475e111ab0618b61019d984f252bde7360e366eb4772c95b5b7b834904",
        ),
        (
            "scenarios/head-on-swap.toml",
            "9544693f6751b1412392731de2f8446077473d516b0d7e065d8dbce495c9bcec",
        ),
        (
            "scenarios/paper-drones-3d.toml",
            "24ebc3b5416669400fbec3f8b59c136618483976e205ccd2c78e79577d7694ac",
        ),
        (
            "scenarios/paper-robots-2d.toml",
            "2698e6a53221a4561bb82852c724367bf6b7c6b2a9e162e42de634de6e58aef2",
        ),
        (
            "scenarios/stalemate-corridor.toml",
            "efe39cdc7c100cb306b055f33c2afc75d457e943368bb4f65eb5119f90b3d071",
        ),
        (
            "scenarios/plans/crossing-2d.toml",
            "0eac8f9ea80556d940c3dae87b4c31855d4a7605f8b67663ed49e1b5b3ec2b78",
        ),
        (
            "scenarios/plans/obstacles-2d.toml",
            "7807a1b237d9ee5b78b26c4e5d7f831489f76b432a8d80b5324a864c37555378",
        ),
    ];
    for (file, sha) in pinned {
        let s = load(file);
        assert_eq!(s.canonical_sha256(), sha, "{file}");
        let json = s.canonical_json();
        for field in ["windows", "active", "check_max_width"] {
            assert!(
                !json.contains(field),
                "{file}: {field} in the normalised form"
            );
        }
    }
}

#[test]
fn old_scenarios_get_exactly_the_old_obligation_kinds() {
    let s = load("scenarios/head-on-swap.toml");
    let p = plan("scenarios/plans/head-on-swap-safe.json");
    let pr = check::Problem::new(&s, &p).unwrap();
    let obs = pr.obligations();
    assert!(obs
        .iter()
        .all(|o| !o.id.starts_with("window/") && !o.id.starts_with("max-width/")));
    // per agent 4 + one per obstacle, plus one pair
    let per_agent = 4 + s.obstacles.len();
    assert_eq!(obs.len(), s.agents.len() * per_agent + 1);
    for o in &obs {
        if o.id.starts_with("obstacle/") {
            assert_eq!(o.window, [0.0, s.horizon], "{}", o.id);
        }
    }
}

// --- the format -------------------------------------------------------------------

const BASE: &str = include_str!("fixtures/temporal-t.toml");

/// The result of obligation `id` in `report`.
/// The scenario and plan of these files in `scenarios/plans/`, and
/// `check`'s report on them (default settings).
fn checked(scenario: &str, plan_file: &str) -> (tubecert::Scenario, Plan, check::CheckReport) {
    let dir = "scenarios/plans";
    let (s, p) = (
        load(&format!("{dir}/{scenario}")),
        plan(&format!("{dir}/{plan_file}")),
    );
    let report = check::check(&s, &p, &Settings::default()).unwrap();
    (s, p, report)
}

fn result<'a>(report: &'a check::CheckReport, id: &str) -> &'a check::ObligationResult {
    report
        .results
        .iter()
        .find(|r| r.obligation.id == id)
        .unwrap_or_else(|| panic!("no obligation {id}"))
}

/// The ids of the refuted obligations in `report`, in order.
fn refuted_ids(report: &check::CheckReport) -> Vec<&str> {
    report
        .results
        .iter()
        .filter(|r| matches!(r.verdict, Verdict::Refuted(_)))
        .map(|r| r.obligation.id.as_str())
        .collect()
}

fn parse(text: &str) -> Result<tubecert::Scenario, String> {
    scenario::from_str(text, Syntax::Toml).map_err(|e| e.to_string())
}

#[test]
fn width_defaults_derive_from_the_smallest_set_side() {
    // smallest side: the start's x extent 1.0 (no windows)
    let s = parse(BASE).unwrap();
    assert_eq!((s.agents[0].min_width, s.agents[0].max_width), (0.5, 1.0));
    // a window of side 0.25 makes it smaller
    let w = BASE.replace(
        "deadline = 10.0\n",
        "deadline = 10.0\nwindows = [{ box = { lo = [4.0, 4.0], hi = [4.25, 6.0] }, from = 5.0, to = 5.0 }]\n",
    );
    let s = parse(&w).unwrap();
    assert_eq!(
        (s.agents[0].min_width, s.agents[0].max_width),
        (0.125, 0.25)
    );
    // one given, the other derived
    let s =
        parse(&BASE.replace("deadline = 10.0\n", "deadline = 10.0\nmax_width = 0.3\n")).unwrap();
    assert_eq!((s.agents[0].min_width, s.agents[0].max_width), (0.15, 0.3));
    let s =
        parse(&BASE.replace("deadline = 10.0\n", "deadline = 10.0\nmin_width = 2.0\n")).unwrap();
    assert_eq!((s.agents[0].min_width, s.agents[0].max_width), (2.0, 2.0));
    // the normalised form states them, so it hashes like the explicit file
    let explicit = parse(&BASE.replace(
        "deadline = 10.0\n",
        "deadline = 10.0\nmin_width = 0.5\nmax_width = 1.0\n",
    ))
    .unwrap();
    assert_eq!(
        parse(BASE).unwrap().canonical_sha256(),
        explicit.canonical_sha256()
    );
    // a point start set leaves nothing to derive from
    let e = parse(&BASE.replace("hi = [2.0, 3.0]", "hi = [1.0, 3.0]")).unwrap_err();
    assert!(
        e.contains("agents[0].min_width: missing, and no default can be derived"),
        "{e}"
    );
}

#[test]
fn active_over_the_whole_horizon_normalises_to_absent() {
    let with = |active: &str| {
        BASE.replace(
            "[[agents]]",
            &format!(
                "[[obstacles]]\nname = \"o\"\nbox = {{ lo = [5.0, 0.0], hi = [6.0, 1.0] }}\n{active}\n[[agents]]"
            ),
        )
    };
    let none = parse(&with("")).unwrap();
    let whole = parse(&with("active = [0.0, 10.0]")).unwrap();
    let part = parse(&with("active = [2.0, 3.0]")).unwrap();
    assert_eq!(none.canonical_sha256(), whole.canonical_sha256());
    assert_ne!(none.canonical_sha256(), part.canonical_sha256());
    assert_eq!(part.obstacles[0].active, Some([2.0, 3.0]));
    assert!(part.canonical_json().contains(r#""active":[2,3]"#));
    // the normalised form is a valid scenario with the same hash
    let again = scenario::from_str(&part.canonical_json(), Syntax::Json).unwrap();
    assert_eq!(again.canonical_sha256(), part.canonical_sha256());
}

#[test]
fn a_set_meets_only_obstacles_active_when_it_matters() {
    // the obstacle covers the start set, but appears only at t = 1
    let text = BASE.replace(
        "[[agents]]",
        "[[obstacles]]\nname = \"o\"\nbox = { lo = [0.5, 0.5], hi = [2.5, 2.5] }\nactive = [1.0, 2.0]\n[[agents]]",
    );
    parse(&text).unwrap();
    let e = parse(&text.replace("active = [1.0, 2.0]", "active = [0.0, 2.0]")).unwrap_err();
    assert!(
        e.contains("agents[0].start: start set intersects obstacle \"o\""),
        "{e}"
    );
    // a window on [1.5, 4] meets it; one on [2.5, 4] does not
    let win = |from: f64| {
        text.replace(
            "deadline = 10.0\n",
            &format!("deadline = 10.0\nwindows = [{{ box = {{ lo = [2.0, 2.0], hi = [3.0, 3.0] }}, from = {from}, to = 4.0 }}]\n"),
        )
    };
    let e = parse(&win(1.5)).unwrap_err();
    assert!(
        e.contains(
            "agents[0].windows[0].box: window 0 intersects obstacle \"o\" (active on [1, 2])"
        ),
        "{e}"
    );
    parse(&win(2.5)).unwrap();
}

#[test]
fn impossible_speed_names_both_windows() {
    let text = BASE.replace(
        "deadline = 10.0\n",
        "deadline = 10.0\ninput_bound = 1.0\nwindows = [\n { box = { lo = [2.0, 2.0], hi = [3.0, 3.0] }, from = 1.0, to = 2.0 },\n { box = { lo = [7.0, 2.0], hi = [8.0, 3.0] }, from = 5.0, to = 6.0 },\n]\n",
    );
    // 4 apart in 3 s at speed 1: impossible; at speed 2 fine
    let e = parse(&text).unwrap_err();
    assert!(
        e.contains("agents[0].windows[1]: impossible speed between windows[0] (until t = 2) and windows[1] (from t = 5)"),
        "{e}"
    );
    parse(&text.replace("input_bound = 1.0", "input_bound = 2.0")).unwrap();
    // without an input bound nothing is impossible
    parse(&text.replace("input_bound = 1.0\n", "")).unwrap();
}

// --- the checker --------------------------------------------------------------------

#[test]
fn window_and_width_cap_obligations_in_order_with_their_windows() {
    let s = load("scenarios/plans/windows-2d.toml");
    let p = plan("scenarios/plans/windows-2d-touch-end.json");
    let pr = check::Problem::new(&s, &p).unwrap();
    let ids: Vec<(String, [f64; 2])> = pr
        .obligations()
        .into_iter()
        .map(|o| (o.id, o.window))
        .collect();
    let want = [
        ("wellformed/rover", [0.0, 10.0]),
        ("max-width/rover", [0.0, 10.0]),
        ("start/rover", [0.0, 0.0]),
        ("window/rover/0", [4.0, 6.0]),
        ("window/rover/1", [8.0, 8.0]),
        ("reach-stay/rover", [10.0, 10.0]),
        ("arena/rover", [0.0, 10.0]),
        ("pairs/broad", [0.0, 10.0]),
    ];
    assert_eq!(
        ids,
        want.iter()
            .map(|(i, w)| (i.to_string(), *w))
            .collect::<Vec<_>>()
    );
    for (id, _) in &ids {
        assert_eq!(pr.obligation_by_id(id).unwrap().id, *id);
    }
    for bad in [
        "window/rover/2",
        "window/rover/01",
        "window/rover/+1",
        "window/rover",
        "window/nobody/0",
    ] {
        assert!(pr.obligation_by_id(bad).is_none(), "{bad}");
    }
    // the instant window's witness is the single slab [8, 8]
    let report = check::check(&s, &p, &Settings::default()).unwrap();
    let w1 = result(&report, "window/rover/1");
    match &w1.verdict {
        Verdict::Certified(check::Witness::Slabs { slabs }) => {
            assert_eq!(slabs.len(), 1);
            assert_eq!(slabs[0].t, [8.0, 8.0]);
        }
        other => panic!("{other:?}"),
    }
    // max-width is an obligation only when asked for
    let off = scenario::from_str(
        &std::fs::read_to_string(root().join("scenarios/plans/windows-2d.toml"))
            .unwrap()
            .replace("check_max_width = true\n", ""),
        Syntax::Toml,
    )
    .unwrap();
    let pr = check::Problem::new(&off, &p);
    // the plan names the scenario by name only, so it still matches
    let pr = pr.unwrap();
    assert!(pr.obligation_by_id("max-width/rover").is_none());
    // the six per-agent obligations without max-width, then `pairs/broad`
    assert_eq!(pr.obligations().len(), 7);
}

#[test]
fn a_window_violation_under_a_millisecond_is_refuted_and_a_1ms_grid_misses_it() {
    let (s, p, report) = checked("windows-2d.toml", "windows-2d-blip.json");
    let r = result(&report, "window/rover/0");
    let Verdict::Refuted(ce) = &r.verdict else {
        panic!("{:?}", r.verdict)
    };
    assert!((5.000375..=5.00045).contains(&ce.time), "{}", ce.time);
    // every instant of a 1 ms grid over the window is inside the window box
    let tube = p.tube("rover").unwrap();
    for k in 0..=2000 {
        let t = 4.0 + k as f64 * 1e-3;
        let (lo, hi) = tube.eval(t);
        assert!(
            (0..2).all(|d| 4.0 <= lo[d] && hi[d] <= 6.0),
            "the 1 ms grid sees the blip at t = {t}"
        );
    }
    // and `verify` accepts the counterexample (re-evaluated at its instant)
    let pr = check::Problem::new(&s, &p).unwrap();
    check::verify_verdict(&pr, &r.obligation, &r.verdict).unwrap();
}

#[test]
fn timed_obstacle_is_checked_on_its_active_interval_only() {
    let (_, p, report) = checked(
        "timed-door-2d-inside.toml",
        "timed-door-2d-inside-pass.json",
    );
    let r = result(&report, "obstacle/rover/door");
    assert_eq!(r.obligation.window, [6.12, 10.0]);
    let Verdict::Refuted(ce) = &r.verdict else {
        panic!("{:?}", r.verdict)
    };
    assert!((6.12..=6.125).contains(&ce.time), "{}", ce.time);
    // the same door, static, is met much earlier
    let text = std::fs::read_to_string(root().join("scenarios/plans/timed-door-2d-inside.toml"))
        .unwrap()
        .replace("active = [6.12, 10.0]\n", "");
    let stat = scenario::from_str(&text, Syntax::Toml).unwrap();
    let report = check::check(&stat, &p, &Settings::default()).unwrap();
    let r = result(&report, "obstacle/rover/door");
    assert_eq!(r.obligation.window, [0.0, 10.0]);
    assert!(matches!(r.verdict, Verdict::Refuted(_)));
    // certified just outside: the witness tiles exactly the active interval
    let (_, _, report) = checked("timed-door-2d.toml", "timed-door-2d-pass.json");
    for (id, w) in [
        ("obstacle/rover/door-before", [0.0, 3.874]),
        ("obstacle/rover/door-after", [6.126, 10.0]),
    ] {
        let r = result(&report, id);
        assert_eq!(r.obligation.window, w);
        let Verdict::Certified(check::Witness::Slabs { slabs }) = &r.verdict else {
            panic!("{id}: {:?}", r.verdict)
        };
        assert_eq!(slabs.first().unwrap().t[0], w[0]);
        assert_eq!(slabs.last().unwrap().t[1], w[1]);
    }
}

#[test]
fn verify_requires_exactly_the_temporal_obligations() {
    let (s, p, report) = checked("windows-2d.toml", "windows-2d-touch-end.json");
    let recs = records(&report);
    TrustedWitnessChecker.recheck(&s, &p, &recs).unwrap();
    // dropping a window, the width cap, or replacing one by a duplicate fails
    for id in ["window/rover/1", "max-width/rover"] {
        let fewer: Vec<_> = recs.iter().filter(|r| r.id != id).cloned().collect();
        assert!(
            TrustedWitnessChecker.recheck(&s, &p, &fewer).is_err(),
            "{id}"
        );
    }
    // a window's witness that does not tile its window
    let mut bad = recs.clone();
    let w0 = bad.iter_mut().find(|r| r.id == "window/rover/0").unwrap();
    w0.witness["slabs"][0]["t"][0] = serde_json::json!(4.5);
    assert!(TrustedWitnessChecker.recheck(&s, &p, &bad).is_err());
    // the width-cap record given the kind of another obligation
    let mut bad = recs.clone();
    bad.iter_mut()
        .find(|r| r.id == "max-width/rover")
        .unwrap()
        .kind = "wellformed".into();
    assert!(TrustedWitnessChecker.recheck(&s, &p, &bad).is_err());
    // a refuted plan's records cannot be re-labelled certified
    let blip = plan("scenarios/plans/windows-2d-blip.json");
    let mut forged = records(&check::check(&s, &blip, &Settings::default()).unwrap());
    let good_w0 = recs.iter().find(|r| r.id == "window/rover/0").unwrap();
    let r = forged
        .iter_mut()
        .find(|r| r.id == "window/rover/0")
        .unwrap();
    assert_eq!(r.verdict, ObligationVerdict::Refuted);
    r.verdict = ObligationVerdict::Certified;
    r.witness = good_w0.witness.clone();
    assert!(TrustedWitnessChecker.recheck(&s, &blip, &forged).is_err());
    // a counterexample moved outside a timed obstacle's active interval
    let s = load("scenarios/plans/timed-door-2d-inside.toml");
    let p = plan("scenarios/plans/timed-door-2d-inside-pass.json");
    let mut recs = records(&check::check(&s, &p, &Settings::default()).unwrap());
    TrustedWitnessChecker.recheck(&s, &p, &recs).unwrap();
    let r = recs
        .iter_mut()
        .find(|r| r.id == "obstacle/rover/door")
        .unwrap();
    r.detail["counterexample"]["time"] = serde_json::json!(5.0);
    let e = TrustedWitnessChecker.recheck(&s, &p, &recs).unwrap_err();
    assert!(
        e.to_string().contains("outside the window [6.12, 10]"),
        "{e}"
    );
}

// --- import ---------------------------------------------------------------------------

fn imported(name: &str) -> import::Imported {
    let s = load("scenarios/import/monomial-2d.toml");
    import::load(
        &root().join(format!("scenarios/import/monomial-2d-{name}.json")),
        Some(&s),
    )
    .unwrap()
}

#[test]
fn imported_tubes_get_the_verdicts_of_the_exact_polynomials() {
    let s = load("scenarios/import/monomial-2d.toml");
    // exact: the inflated top is at most 6.3 + 0.1 < 6.45 (clear), or
    // reaches 6.5 + 0.1 > 6.45 at t = 5 under the rock (hit)
    let clear = imported("clear");
    assert!(clear.discontinuities.is_empty());
    assert!(clear.widening < 1e-12, "{}", clear.widening);
    let r = check::check(&s, &clear.plan, &Settings::default()).unwrap();
    assert_eq!(r.overall(), check::Overall::Certified);
    let hit = imported("hit");
    assert!(hit.discontinuities.is_empty());
    let r = check::check(&s, &hit.plan, &Settings::default()).unwrap();
    let refuted = refuted_ids(&r);
    assert_eq!(refuted, ["obstacle/rover/rock"]);
    // the imported tube contains the source at every sampled instant
    // (global time, evaluated in f64 with a margin far below the 0.05 used)
    let tube = clear.plan.tube("rover").unwrap();
    for k in 0..=1000 {
        let t = k as f64 * 0.01;
        let (lo, hi) = tube.eval(t);
        let y = 0.4 * t - 0.04 * t * t;
        assert!((lo[0] - (0.7 + 0.8 * t)).abs() < 1e-9);
        assert!((hi[1] - (5.3 + y)).abs() < 1e-9);
    }
    // joins are exact in the imported plan
    let segs = tube.segments();
    for k in 0..2 {
        assert_eq!(
            segs[0].lower_coeffs(k).last(),
            segs[1].lower_coeffs(k).first()
        );
        assert_eq!(
            segs[0].upper_coeffs(k).last(),
            segs[1].upper_coeffs(k).first()
        );
    }
}

#[test]
fn a_discontinuous_source_join_is_reported_and_refuted_by_wellformed() {
    let s = load("scenarios/import/monomial-2d.toml");
    let jump = imported("jump");
    assert_eq!(jump.discontinuities.len(), 2);
    for d in &jump.discontinuities {
        assert_eq!((d.agent.as_str(), d.time, d.dim), ("rover", 5.0, 0));
        assert!(d.before[1] < d.after[0]);
    }
    let r = check::check(&s, &jump.plan, &Settings::default()).unwrap();
    let wf = result(&r, "wellformed/rover");
    assert!(matches!(wf.verdict, Verdict::Refuted(_)));
}

#[test]
fn bad_import_files_are_rejected_with_the_field() {
    let good =
        std::fs::read_to_string(root().join("scenarios/import/monomial-2d-clear.json")).unwrap();
    let cases = [
        (
            good.replace("\"time\": \"global\"", "\"time\": \"gps\""),
            "time",
        ),
        (
            good.replace("tubecert-import/v1", "tubecert-import/v9"),
            "format",
        ),
        (good.replacen("\"t0\": 5", "\"t0\": 5.5", 1), "tubes[0]"),
        (
            good.replacen(
                "\"agent\": \"rover\"",
                "\"agent\": \"rover\", \"colour\": 1",
                1,
            ),
            "tubes[0]",
        ),
        (
            good.replacen("-0.04", &format!("-0.04{}", ", 1.0".repeat(40)), 1),
            "tubes[0].segments[0].lower[1]",
        ),
        (
            good.replacen("-0.04", "1e308", 1),
            "tubes[0].segments[0].lower[1]",
        ),
        (
            good.replacen("\"lower\"", "\"lower\": [[1.0]], \"lower\"", 1),
            "",
        ),
    ];
    for (text, path) in cases {
        let e = import::parse(&text)
            .and_then(|raw| import::convert(&raw, None))
            .unwrap_err();
        assert!(e.to_string().starts_with(path), "{path}: {e}");
    }
    // a plan for the wrong horizon does not match the scenario
    let s = load("scenarios/import/monomial-2d.toml");
    let short = good.replace("\"t1\": 10", "\"t1\": 9");
    let e = import::convert(&import::parse(&short).unwrap(), Some(&s)).unwrap_err();
    assert!(e.to_string().contains("does not match the scenario"), "{e}");
}

#[test]
fn an_import_files_lists_stop_at_a_plans_limits_while_read() {
    let good =
        std::fs::read_to_string(root().join("scenarios/import/monomial-2d-clear.json")).unwrap();
    let segment = "{\"t0\": 0, \"t1\": 5, \"lower\": [[0.7], [4.7]], \"upper\": [[1.3], [5.3]]}";
    let list = |unit: &str, n: usize| format!("[{}]", vec![unit; n].join(","));
    let with = |key: &str, value: &str| {
        // The first list of that key replaced by `value`.
        let start = good.find(&format!("\"{key}\": [")).unwrap() + key.len() + 4;
        let mut depth = 0;
        let end = start
            + good[start..]
                .char_indices()
                .find(|&(_, c)| {
                    depth += i32::from(c == '[') - i32::from(c == ']');
                    depth == 0
                })
                .unwrap()
                .0;
        format!("{}{value}{}", &good[..start], &good[end + 1..])
    };
    let tube = format!("{{\"agent\": \"a\", \"segments\": [{segment}]}}");
    let cases = [
        (
            with("lower", &list("[1.0]", 4)),
            "tubes[0].segments[0].lower: 4 dimensions exceed the limit 3",
        ),
        (
            with("lower", &format!("[{}, [1.0]]", list("0", 1_000_000))),
            "tubes[0].segments[0].lower[0]: degree 999999 exceeds the limit 32",
        ),
        (
            with("segments", &list(segment, 100_001)),
            "tubes[0].segments: too many segments",
        ),
        (
            with(
                "tubes",
                &list(&tube, tubecert::scenario::validate::MAX_AGENTS + 1),
            ),
            "tubes: more tubes than the agent limit",
        ),
    ];
    for (text, message) in cases {
        let e = import::parse(&text).unwrap_err().to_string();
        assert!(e.starts_with(message), "{message}: {e}");
    }
}

/// Runs `tubecert ARGS` in `scenarios/DIR`: exit code, stdout, stderr.
fn tubecert_in(dir: &str, args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tubecert"))
        .args(args)
        .current_dir(root().join("scenarios").join(dir))
        .output()
        .expect("run tubecert");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tubecert(args: &[&str]) -> (i32, String, String) {
    tubecert_in("import", args)
}

#[test]
fn import_cli_exit_codes() {
    let dir = std::env::temp_dir().join(format!("tubecert-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("p.json");
    let o = out.to_str().unwrap();
    let (code, stdout, _) = tubecert(&[
        "import",
        "monomial-2d-clear.json",
        "--scenario",
        "monomial-2d.toml",
        "-o",
        o,
    ]);
    assert_eq!(code, 0, "{stdout}");
    let (code, _, _) = tubecert(&["check", "monomial-2d.toml", o]);
    assert_eq!(code, 0);
    let (code, _, stderr) = tubecert(&["import", "monomial-2d-jump.json", "-o", o]);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("DISCONTINUOUS rover: at t = 5 s"),
        "{stderr}"
    );
    let (code, _, _) = tubecert(&["check", "monomial-2d.toml", o]);
    assert_eq!(code, 1);
    let (code, _, stderr) = tubecert(&["import", "monomial-2d.toml", "-o", o]);
    assert_eq!(code, 2, "{stderr}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn temporal_mission_scenarios_are_valid() {
    let m = load("scenarios/temporal/omni-five-waypoints.toml");
    let a = &m.agents[0];
    assert_eq!(a.windows.len(), 5);
    assert!(a.check_max_width);
    assert_eq!((a.min_width, a.max_width), (0.42, 0.45));
    let times: Vec<[f64; 2]> = a.windows.iter().map(|w| [w.from, w.to]).collect();
    assert_eq!(
        times,
        [
            [0.0, 1.0],
            [3.0, 4.0],
            [6.0, 7.0],
            [9.0, 10.0],
            [12.0, 13.0]
        ]
    );
    let p = load("scenarios/temporal/patrol-three.toml");
    assert_eq!(p.agents.len(), 3);
    let forklift = p.obstacles.iter().find(|o| o.name == "forklift").unwrap();
    assert_eq!(forklift.active, Some([6.0, 12.0]));
    assert!(p.agents.iter().all(|a| !a.windows.is_empty()));
}

#[test]
fn certify_and_verify_with_and_without_full() {
    let dir = std::env::temp_dir().join(format!("tubecert-temporal-cert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let d = dir.to_str().unwrap();
    let run = |args: &[&str]| {
        let (code, out, err) = tubecert_in("plans", args);
        (code, out + &err)
    };
    assert_eq!(run(&["keygen", "--out", d]).0, 0);
    let key = format!("{d}/tubecert.key");
    let public = format!("{d}/tubecert.pub");
    for (plan, want) in [
        ("windows-2d-touch-end.json", 0),
        ("windows-2d-too-wide.json", 1),
    ] {
        let cert = format!("{d}/{plan}.cert.json");
        let (code, out) = run(&[
            "certify",
            "windows-2d.toml",
            "--plan",
            plan,
            "--key",
            &key,
            "-o",
            &cert,
            "--cases",
            "8",
        ]);
        assert_eq!(code, want, "{out}");
        let text = std::fs::read_to_string(&cert).unwrap();
        for id in ["\"window/rover/0\"", "\"window/rover/1\""] {
            assert!(text.contains(id), "{id}");
        }
        // v3: held in bulk when its segments certify it, else its own record
        assert!(
            text.contains("\"max-width/rover\"") || text.contains("\"bulk/max-width\""),
            "max-width/rover"
        );
        for full in [false, true] {
            let mut args = vec!["verify", cert.as_str(), "--pubkey", public.as_str()];
            if full {
                args.push("--full");
            }
            let (code, out) = run(&args);
            assert_eq!(code, want, "{out}");
            assert!(out.contains("verified: verdict"), "{out}");
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}
