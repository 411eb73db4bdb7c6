//! Negotiation end to end, with the real certifier query and synthesizer:
//! a "resolved" negotiation never yields a plan that the checker refutes
//! (property test on random crossing scenarios from `gen`), the shipped
//! scenarios resolve, the Example-1 case needs more than one round because
//! resolving one pair creates a new collision, and the stalemate scenario ends
//! with a report naming both agents.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use tubecert::check::{self, Verdict};
use tubecert::plan::{NegotiationStatus, Plan};
use tubecert::scenario::{self, Scenario};
use tubecert::synth::{self, gen};
use tubecert::{negotiate, pipeline};

fn plan(s: &Scenario) -> Plan {
    plan_with(s, negotiate::Method::default())
}

fn plan_with(s: &Scenario, method: negotiate::Method) -> Plan {
    let settings = negotiate::Settings {
        method,
        ..negotiate::Settings::default()
    };
    pipeline::plan_scenario(s, &synth::Settings::default(), &settings)
        .unwrap_or_else(|e| panic!("{}: synthesis failed: {e}", s.name))
}

fn shipped(name: &str) -> Scenario {
    scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml")))
        .unwrap()
}

#[test]
fn shipped_solvable_scenarios_resolve_to_certified_plans() {
    for (name, method) in [
        "paper-robots-2d",
        "paper-drones-3d",
        "example1-four-agents",
        "head-on-swap",
    ]
    .into_iter()
    .flat_map(|n| {
        [
            (n, negotiate::Method::Prioritized),
            (n, negotiate::Method::Paper),
        ]
    }) {
        let s = shipped(name);
        let p = plan_with(&s, method);
        let log = p.negotiation.as_ref().expect("negotiation ran");
        assert_eq!(
            log.status,
            NegotiationStatus::Resolved,
            "{name}: {:?}",
            log.failure
        );
        let r = check::check(&s, &p, &check::Settings::default()).unwrap();
        assert_eq!(r.overall(), check::Overall::Certified, "{name} {method:?}");
    }
}

#[test]
fn antipodal_circle_of_eight_resolves_in_space_time_and_certifies() {
    let (_, s) = gen::circle(&gen::GenParams::new(8, 2, 0, 0)).unwrap();
    let p = plan(&s);
    let log = p.negotiation.clone().unwrap();
    assert_eq!(log.status, NegotiationStatus::Resolved, "{:?}", log.failure);
    assert_eq!(log.order, "prioritized");
    // Everyone crosses the centre: the space-time move did the work.
    assert!(
        log.rounds
            .iter()
            .filter(|r| r.action.as_deref() == Some("spacetime"))
            .count()
            >= 4,
        "{:?}",
        log.rounds
    );
    let r = check::check(&s, &p, &check::Settings::default()).unwrap();
    assert_eq!(r.overall(), check::Overall::Certified);
}

#[test]
fn example1_resolution_creates_a_new_collision_with_a_third_agent() {
    // The paper's table: Algorithm 1 exactly (--method paper).
    let p = plan_with(&shipped("example1-four-agents"), negotiate::Method::Paper);
    let log = p.negotiation.unwrap();
    assert_eq!(log.status, NegotiationStatus::Resolved);
    let hits: Vec<(u32, String, Vec<String>)> = log
        .rounds
        .iter()
        .filter_map(|r| {
            r.collision
                .as_ref()
                .map(|c| (r.iteration, r.hub.clone(), c.with.clone()))
        })
        .collect();
    // Two colliding pairs, 1-3 and 2-4, then agent 4 meets the redefined agent 1.
    assert!(
        hits.iter()
            .any(|(_, h, w)| h == "agent-1" && w.contains(&"agent-3".to_string())),
        "{hits:?}"
    );
    assert!(
        hits.iter()
            .any(|(_, h, w)| h == "agent-2" && w.contains(&"agent-4".to_string())),
        "{hits:?}"
    );
    assert!(
        hits.iter()
            .any(|(_, h, w)| h == "agent-4" && w.contains(&"agent-1".to_string())),
        "{hits:?}"
    );
    assert!(log.rounds.iter().map(|r| r.iteration).max().unwrap() >= 2);
    // The paper's fix 1: each freeze is before its collision interval.
    for r in &log.rounds {
        if let (Some(c), Some(t_f)) = (&r.collision, r.t_freeze) {
            assert!(t_f < c.t_lo, "{r:?}");
        }
    }
}

#[test]
fn stalemate_ends_with_a_report_naming_both_agents() {
    // The paper's Algorithm 1 only delays `through`, and `parker` then sits
    // on its only path: a stalemate.
    stalemate_with(&shipped("stalemate-corridor"), negotiate::Method::Paper);
    // With `parker` starting inside the corridor too, the corridor is never
    // free: no method can help, and the default one says so.
    stalemate_with(&blocked_corridor(), negotiate::Method::Prioritized);
}

/// `stalemate-corridor` with `parker` starting inside the corridor (west of
/// its target): `through` can never pass, at any time.
fn blocked_corridor() -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/stalemate-corridor.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let from = "start  = { lo = [9.0, 0.25], hi = [9.5, 0.75] }";
    assert!(text.contains(from));
    let text = text.replace(from, "start  = { lo = [3.25, 1.25], hi = [3.75, 1.75] }");
    scenario::from_str(&text, scenario::Syntax::Toml).unwrap()
}

#[test]
fn the_space_time_move_passes_before_the_parker_arrives() {
    // stalemate-corridor is not impossible: `parker` reaches the corridor
    // only by its deadline, and `through` can pass before. The default
    // method finds that, and the checker certifies it.
    let s = shipped("stalemate-corridor");
    let p = plan(&s);
    let log = p.negotiation.clone().unwrap();
    assert_eq!(log.status, NegotiationStatus::Resolved, "{:?}", log.failure);
    let r = check::check(&s, &p, &check::Settings::default()).unwrap();
    assert_eq!(r.overall(), check::Overall::Certified);
}

fn stalemate_with(s: &Scenario, method: negotiate::Method) {
    let clock = std::time::Instant::now();
    let p = plan_with(s, method);
    // Bounded time (generous for a loaded machine; it takes about a second).
    assert!(clock.elapsed().as_secs() < 120);
    let log = p.negotiation.clone().unwrap();
    assert_eq!(log.status, NegotiationStatus::Failed);
    let f = log.failure.expect("a failure report");
    assert!(f.cause.contains("stalemate"), "{}", f.cause);
    assert!(f.agents.contains(&"through".to_string()) && f.agents.contains(&"parker".to_string()));
    assert!(f.window[0] <= f.window[1]);
    // And the checker agrees that the unresolved plan is not safe.
    let r = check::check(s, &p, &check::Settings::default()).unwrap();
    assert_ne!(r.overall(), check::Overall::Certified);
}

proptest! {
    #![proptest_config(Config {
        cases: 12,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(20261213),
        ..Config::default()
    })]

    /// On random scenarios from `gen` (whose straight routes cross often),
    /// negotiation either resolves — and then the checker certifies every
    /// pair — or reports a failure naming agents; a "resolved" plan that the
    /// checker refutes never happens.
    #[test]
    fn negotiation_never_resolves_to_a_refuted_plan(seed in 0u64..1_000_000, agents in 3usize..7, dim in 2usize..4, paper in proptest::bool::ANY) {
        let (_, s) = gen::generate(&gen::GenParams::new(agents, dim, 2, seed)).unwrap();
        let settings = negotiate::Settings {
            method: if paper { negotiate::Method::Paper } else { negotiate::Method::Prioritized },
            ..negotiate::Settings::default()
        };
        let Ok(p) = pipeline::plan_scenario(&s, &synth::Settings::default(), &settings) else {
            // A synthesis failure is an honest answer, not a resolved plan.
            return Ok(());
        };
        let log = p.negotiation.clone().unwrap();
        let r = check::check(&s, &p, &check::Settings::default()).unwrap();
        match log.status {
            NegotiationStatus::Resolved => {
                for res in &r.results {
                    if res.obligation.id.starts_with("pair/") {
                        prop_assert!(matches!(res.verdict, Verdict::Certified(_)), "{}: {:?}", res.obligation.id, res.verdict);
                    }
                    prop_assert!(!matches!(res.verdict, Verdict::Refuted(_)), "{}: {:?}", res.obligation.id, res.verdict);
                }
            }
            NegotiationStatus::Failed | NegotiationStatus::Unresolved => {
                let f = log.failure.unwrap();
                prop_assert!(!f.agents.is_empty() && !f.cause.is_empty());
            }
        }
    }
}

#[test]
fn random_scenarios_do_exercise_negotiation() {
    // The property above is only worth something if the generated scenarios
    // really collide before negotiation: count them.
    let mut negotiated = 0;
    let mut resolved = 0;
    for seed in 1..=10u64 {
        let (_, s) = gen::generate(&gen::GenParams::new(6, 2, 2, seed)).unwrap();
        let Ok(p) = pipeline::plan_scenario(
            &s,
            &synth::Settings::default(),
            &negotiate::Settings::default(),
        ) else {
            continue;
        };
        let log = p.negotiation.unwrap();
        if log.rounds.iter().any(|r| r.collision.is_some()) {
            negotiated += 1;
            if log.status == NegotiationStatus::Resolved {
                resolved += 1;
            }
        }
    }
    assert!(
        negotiated >= 3,
        "only {negotiated} of 10 scenarios needed negotiation"
    );
    assert!(
        resolved >= 1,
        "none of the {negotiated} negotiated scenarios resolved"
    );
    eprintln!("{negotiated} of 10 random scenarios needed negotiation, {resolved} resolved");
}

/// Three agents of r = 0.25 m with sets against the arena's walls (see the
/// fixture's comment).
const AGAINST_THE_WALLS: &str = include_str!("fixtures/negotiation-against-the-walls.toml");

#[test]
fn sets_against_the_arena_walls_get_their_earliest_arrival_routes() {
    let s = scenario::from_str(AGAINST_THE_WALLS, scenario::Syntax::Toml).unwrap();
    // Alone, every agent has its route (before the fix, `west`, `east` and
    // `north` had none: the end point chosen on the boundary of the clear
    // region could not be joined to the search's lattice).
    let world = synth::World::new(&s);
    let none = synth::moving::Moving::new(2, &[], 1.0);
    for a in &s.agents {
        let r = synth::route_tube(
            &world,
            &s,
            a,
            &none,
            &synth::Settings::default(),
            &synth::RouteSpec::default(),
        );
        assert!(r.is_ok(), "{}: {:?}", a.name, r.err());
    }
    // Together: every agent flies its route in the first pass, the plan is
    // certified, and the arrivals are near the lower bounds.
    let p = plan(&s);
    let log = p.negotiation.clone().unwrap();
    assert_eq!(log.status, NegotiationStatus::Resolved, "{:?}", log.failure);
    for r in log.rounds.iter().filter(|r| r.iteration == 1) {
        assert_eq!(r.action.as_deref(), Some("spacetime"), "{}", r.hub);
    }
    let r = check::check(&s, &p, &check::Settings::default()).unwrap();
    assert_eq!(r.overall(), check::Overall::Certified);
    let (mut soa, mut lb) = (0.0, 0.0);
    for (a, t) in s.agents.iter().zip(&p.tubes) {
        soa += tubecert::quality::arrival(t, &a.target).expect("arrives");
        lb += tubecert::quality::lower_bound(&s, a).unwrap();
    }
    assert!(soa <= 1.3 * lb, "SoA {soa} against LB {lb}");
}
