//! Temporal missions (issue 16, part 2): synthesis through every window in
//! order, timed obstacles that block only while active, and negotiation that
//! never delays an agent through one of its windows. Every plan is judged by
//! the trusted checker.

use std::path::{Path, PathBuf};
use std::process::Command;

use tubecert::check::{self, Overall, Settings, Verdict};
use tubecert::negotiate::{self, Method};
use tubecert::plan::NegotiationStatus;
use tubecert::scenario::{self, Syntax};
use tubecert::synth;
use tubecert::{Plan, Scenario};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn load(rel: &str) -> Scenario {
    scenario::load(&root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn plan_with(s: &Scenario, method: Method) -> Result<Plan, String> {
    let settings = negotiate::Settings {
        method,
        ..negotiate::Settings::default()
    };
    tubecert::pipeline::plan::plan_scenario(s, &synth::Settings::default(), &settings)
}

/// Every obligation certified; returns the obligation ids.
fn certified(s: &Scenario, p: &Plan) -> Vec<String> {
    let report = check::check(s, p, &Settings::default()).unwrap();
    for r in &report.results {
        assert!(
            matches!(r.verdict, Verdict::Certified(_)),
            "{}: {:?}",
            r.obligation.id,
            r.verdict
        );
    }
    assert_eq!(report.overall(), Overall::Certified);
    report
        .results
        .iter()
        .map(|r| r.obligation.id.clone())
        .collect()
}

#[test]
fn the_authors_five_waypoint_mission_is_one_certified_tube() {
    let s = load("scenarios/temporal/omni-five-waypoints.toml");
    // The file says what the issue says.
    assert_eq!(
        (s.arena.lo.clone(), s.arena.hi.clone()),
        (vec![0.0, 0.0], vec![20.0, 20.0])
    );
    let obs: Vec<(Vec<f64>, Vec<f64>)> = s
        .obstacles
        .iter()
        .map(|o| {
            let b = o.shape.bounding_box();
            (b.lo, b.hi)
        })
        .collect();
    assert_eq!(
        obs,
        vec![
            (vec![5.0, 8.0], vec![7.0, 10.0]),
            (vec![15.0, 12.0], vec![17.0, 14.0])
        ]
    );
    let a = &s.agents[0];
    assert_eq!(
        (a.min_width, a.max_width, a.check_max_width),
        (0.42, 0.45, true)
    );
    let (s_box, t1, t2) = (
        [4.0, 4.0, 5.0, 5.0],
        [8.0, 14.0, 9.0, 15.0],
        [14.0, 8.0, 15.0, 9.0],
    );
    let want = [
        (s_box, 0.0, 1.0),
        (t1, 3.0, 4.0),
        (t2, 6.0, 7.0),
        (t1, 9.0, 10.0),
        (t2, 12.0, 13.0),
    ];
    assert_eq!(a.windows.len(), want.len());
    for (w, (b, from, to)) in a.windows.iter().zip(want) {
        assert_eq!(
            (
                w.set.lo[0],
                w.set.lo[1],
                w.set.hi[0],
                w.set.hi[1],
                w.from,
                w.to
            ),
            (b[0], b[1], b[2], b[3], from, to)
        );
    }
    assert_eq!(
        (a.target.lo.clone(), a.deadline, s.horizon),
        (vec![18.0, 18.0], 17.0, 18.0)
    );

    let p = plan_with(&s, Method::default()).unwrap();
    assert_eq!(p.tubes.len(), 1, "one tube for the whole mission");
    let ids = certified(&s, &p);
    for k in 0..5 {
        assert!(ids.contains(&format!("window/robot/{k}")), "{ids:?}");
    }
    assert!(ids.contains(&"max-width/robot".to_string()));
    assert!(ids.contains(&"wellformed/robot".to_string()));
    // Segment breaks at every window time.
    let breaks: Vec<f64> = p.tubes[0].segments().iter().map(|g| g.t0()).collect();
    for w in &a.windows {
        for t in [w.from, w.to] {
            assert!(
                t == 0.0 || breaks.contains(&t),
                "no break at {t}: {breaks:?}"
            );
        }
    }
}

#[test]
fn the_patrol_with_a_timed_forklift_negotiates_and_certifies() {
    let s = load("scenarios/temporal/patrol-three.toml");
    let p = plan_with(&s, Method::default()).unwrap();
    let log = p.negotiation.as_ref().unwrap();
    assert_eq!(log.status, NegotiationStatus::Resolved);
    let ids = certified(&s, &p);
    assert!(ids.iter().any(|i| i == "obstacle/p3/forklift"));
    // Every pair is certified: in bulk by `pairs/broad` (v2), or by its own
    // record when the piece sweep makes it a candidate.
    assert!(ids.iter().any(|i| i == "pairs/broad"), "{ids:?}");
}

/// East must be at the junction on [5, 6] s, exactly when north passes it.
/// The paper's method would freeze east before the junction (it does, once
/// the window is removed); with the window that freeze is not a candidate,
/// and the plan is still resolved and certified.
#[test]
fn negotiation_never_freezes_an_agent_through_its_window() {
    let s = load("scenarios/temporal/crossing-windows.toml");
    for method in [Method::Prioritized, Method::Paper] {
        let p = plan_with(&s, method).unwrap();
        let log = p.negotiation.as_ref().unwrap();
        assert_eq!(log.status, NegotiationStatus::Resolved, "{method:?}");
        certified(&s, &p);
        let east_froze = log
            .rounds
            .iter()
            .any(|r| r.hub == "east" && r.action.as_deref() == Some("freeze"));
        assert!(
            !east_froze,
            "{method:?}: east was frozen through its window"
        );
        assert!(
            log.rounds
                .iter()
                .any(|r| r.action.is_some() && r.action.as_deref() != Some("wait")),
            "{method:?}: negotiation had something to resolve"
        );
    }
    // Without east's window the same conflict is resolved by a freeze.
    let text = std::fs::read_to_string(root().join("scenarios/temporal/crossing-windows.toml"))
        .unwrap()
        .replace(
            "windows = [\n  { box = { lo = [9.0, 9.0], hi = [11.0, 11.0] }, from = 5.0, to = 6.0 },\n]\n",
            "",
        );
    let free = scenario::from_str(&text, Syntax::Toml).unwrap();
    assert!(free.agents[0].windows.is_empty());
    let p = plan_with(&free, Method::Paper).unwrap();
    let log = p.negotiation.as_ref().unwrap();
    assert!(log
        .rounds
        .iter()
        .any(|r| r.hub == "east" && r.action.as_deref() == Some("freeze")));
}

#[test]
fn a_hold_breaks_a_window_it_meets_unless_the_box_is_inside() {
    let s = load("scenarios/temporal/crossing-windows.toml");
    let east = &s.agents[0];
    let inside = tubecert::geometry::Aabb {
        lo: vec![9.5, 9.5],
        hi: vec![10.5, 10.5],
    };
    let outside = tubecert::geometry::Aabb {
        lo: vec![7.0, 9.5],
        hi: vec![8.0, 10.5],
    };
    use synth::mission::window_broken_by_hold as broken;
    assert_eq!(broken(east, &outside, 4.0, 5.0), Some((0, [5.0, 6.0])));
    assert_eq!(broken(east, &outside, 6.0, 7.0), Some((0, [5.0, 6.0])));
    assert_eq!(broken(east, &outside, 3.0, 4.999), None);
    assert_eq!(broken(east, &outside, 6.001, 9.0), None);
    assert_eq!(broken(east, &inside, 4.0, 7.0), None);
}

/// A wall across the whole corridor that exists only part of the time: a
/// planner that treated it as permanent would find no path at all.
fn wall(active: &str) -> Scenario {
    let text =
        include_str!("fixtures/temporal_missions-timed-wall.toml").replace("{active}", active);
    scenario::from_str(&text, Syntax::Toml).unwrap()
}

#[test]
fn a_timed_obstacle_blocks_only_while_it_is_active() {
    // After the deadline (the rover passes first), before the start of the
    // motion (the rover waits), and in the middle (it passes before or after).
    for active in ["[10.5, 12.0]", "[0.0, 3.0]", "[4.0, 6.0]"] {
        let s = wall(active);
        let p = plan_with(&s, Method::default()).unwrap_or_else(|e| panic!("{active}: {e}"));
        let ids = certified(&s, &p);
        assert!(ids.contains(&"obstacle/rover/wall".to_string()));
        // The tube crosses the wall's place: at some time it is there.
        let tube = &p.tubes[0];
        let there = (0..=1200).any(|i| {
            let (lo, hi) = tube.eval(i as f64 * 0.01);
            hi[0] > 9.0 && lo[0] < 11.0
        });
        assert!(there, "{active}");
    }
    // Present over the whole motion, it blocks: synthesis fails.
    let s = wall("[0.0, 11.0]");
    let err = plan_with(&s, Method::default()).unwrap_err();
    assert!(err.contains("rover"), "{err}");
}

#[test]
fn windows_two_agents_cannot_share_fail_with_a_report_naming_the_window() {
    let text = std::fs::read_to_string(root().join("scenarios/temporal/crossing-windows.toml"))
        .unwrap()
        .replace(
            "{ box = { lo = [9.0, 14.0], hi = [11.0, 16.0] }, from = 8.0, to = 8.5 }",
            "{ box = { lo = [9.4, 9.4], hi = [10.6, 10.6] }, from = 5.0, to = 6.0 }",
        )
        .replace(
            "{ box = { lo = [9.0, 9.0], hi = [11.0, 11.0] }, from = 5.0, to = 6.0 }",
            "{ box = { lo = [9.4, 9.4], hi = [10.6, 10.6] }, from = 5.0, to = 6.0 }",
        );
    let s = scenario::from_str(&text, Syntax::Toml).unwrap();
    let p = plan_with(&s, Method::default()).unwrap();
    let log = p.negotiation.as_ref().unwrap();
    assert_eq!(log.status, NegotiationStatus::Failed);
    let f = log.failure.as_ref().unwrap();
    assert!(f.cause.contains("window"), "{}", f.cause);
    let report = check::check(&s, &p, &Settings::default()).unwrap();
    assert_eq!(report.overall(), Overall::Refuted);
}

#[test]
fn plan_and_check_exit_zero_on_the_mission_scenarios() {
    let bin = env!("CARGO_BIN_EXE_tubecert");
    let dir = std::env::temp_dir().join(format!("tubecert-missions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["omni-five-waypoints", "patrol-three", "crossing-windows"] {
        let scen = root().join(format!("scenarios/temporal/{name}.toml"));
        let out = dir.join(format!("{name}.json"));
        let st = Command::new(bin)
            .args(["plan", "--quiet", "-o"])
            .arg(&out)
            .arg(&scen)
            .status()
            .unwrap();
        assert_eq!(st.code(), Some(0), "plan {name}");
        let st = Command::new(bin)
            .arg("check")
            .arg(&scen)
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(st.status.code(), Some(0), "check {name}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
