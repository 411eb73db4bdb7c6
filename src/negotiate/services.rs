//! UNTRUSTED. The services of negotiation wired to the rest of tubecert:
//! the certifier's pairwise queries, the synthesizer's redefinition,
//! reroute and space-time moves, and the earliest-arrival route with the
//! agents that block it ([`negotiate_with_progress`]).

use super::{
    algorithm1, earliest, priority, LatticePlan, Method, Outcome, ProgressSink, RouteFailure,
    RouteMove, Services, Settings, SpaceTimeMove,
};
use crate::scenario::{Aabb, Scenario};
use crate::tube::{Segment, Tube};

/// Whether the team is planned for earliest arrival: asked for, and every
/// agent has an input bound that leaves a wall speed and no mission
/// (windows, or a scenario with timed obstacles).
pub fn earliest_capable(scenario: &Scenario, synth_settings: &crate::synth::Settings) -> bool {
    synth_settings.arrival == crate::synth::Arrival::Earliest
        && scenario.agents.iter().all(|a| {
            crate::synth::verify::speed_limit(scenario, a).is_some_and(|v| v > 0.0)
                && !crate::synth::mission::is_mission(scenario, a)
        })
}

/// Runs the negotiation of `settings.method` with the real services: the
/// certifier's pairwise query ([`crate::check::TubePair::conflicts_within`]), the
/// synthesizer's redefinition from a frozen box
/// ([`crate::synth::synthesize_from`] with
/// [`StartSpec::Exactly`](crate::synth::StartSpec::Exactly) and rest at the
/// start), its reroute, and the space-time move: the earliest-arrival route
/// ([`crate::synth::route_tube`]) when the team is
/// [`earliest_capable`], else the tube QP through the search's corridor
/// ([`crate::synth::synthesize_around`]).
pub fn negotiate_with_progress(
    scenario: &Scenario,
    initial: Vec<Tube>,
    synth_settings: &crate::synth::Settings,
    check_settings: &crate::check::Settings,
    settings: &Settings,
    progress: Option<ProgressSink>,
) -> Outcome {
    with_tubecert_services(
        scenario,
        synth_settings,
        check_settings,
        settings,
        progress,
        |services, early| run_method(scenario, initial, services, early, settings),
    )
}

/// The negotiation of `settings.method` with `services` (`early`: the team
/// is [`earliest_capable`]).
pub(crate) fn run_method(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    early: bool,
    settings: &Settings,
) -> Outcome {
    match settings.method {
        Method::Paper => algorithm1::negotiate(scenario, initial, services, settings),
        Method::Prioritized if early => earliest::plan(scenario, initial, services, settings),
        Method::Prioritized => priority::prioritized(scenario, initial, services, settings),
        Method::Degree => priority::by_degree(scenario, initial, services, settings),
    }
}

/// The real services of [`negotiate_with_progress`], handed to `f` with
/// whether the team is [`earliest_capable`] (also for repair,
/// [`super::repair`]).
pub fn with_tubecert_services<R>(
    scenario: &Scenario,
    synth_settings: &crate::synth::Settings,
    check_settings: &crate::check::Settings,
    settings: &Settings,
    progress: Option<ProgressSink>,
    f: impl FnOnce(&Services, bool) -> R,
) -> R {
    use crate::synth::{self, Request, StartSpec, World};
    let world = World::new(scenario);
    let clearance = scenario.clearance;
    let conflicts = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| -> Vec<(f64, f64)> {
        let pair = crate::check::TubePair::new(a, ra, b, rb, clearance);
        match pair.conflicts_within(w, check_settings) {
            Ok(r) => r.conflicts.iter().map(|w| (w[0], w[1])).collect(),
            // Bad input cannot be certified: treat the whole window as a conflict.
            Err(_) => vec![(w[0], w[1])],
        }
    };
    let disjoint = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| -> bool {
        let pair = crate::check::TubePair::new(a, ra, b, rb, clearance);
        pair.disjoint_within(w, check_settings).unwrap_or(false)
    };
    let replan = |i: usize, from: &Aabb, t_start: f64| -> Result<Vec<Segment>, String> {
        let req = Request {
            agent: &scenario.agents[i],
            t_start,
            start: StartSpec::Exactly(from.clone()),
            rest_at_start: true,
            timed: Vec::new(),
        };
        synth::synthesize_from(&world, scenario, &req, synth_settings)
            .map(|(segments, _)| segments)
            .map_err(|cause| cause.to_string())
    };
    let reroute = |i: usize, avoid: &[Aabb]| -> Result<Vec<Segment>, String> {
        let mut detour = scenario.clone();
        for (k, b) in avoid.iter().enumerate() {
            detour.obstacles.push(crate::scenario::Obstacle {
                name: format!("negotiation-sweep-{k}"),
                shape: crate::scenario::Shape::Box(b.clone()),
                active: None,
            });
        }
        let world = World::new(&detour);
        synth::synthesize(&world, &detour, i, synth_settings)
            .map(|s| s.tube.segments().to_vec())
            .map_err(|f| f.cause.to_string())
    };
    // The others' pieces, cut once per tube version for every space-time move.
    let swept = synth::moving::SweptCache::default();
    // The placed tubes' pieces for the routes, in persistent indices.
    let placed = synth::moving::SweptIndex::default();
    let spacetime = |i: usize,
                     avoid: &[usize],
                     reserve: &[usize],
                     tubes: &[Tube]|
     -> Result<Vec<Segment>, String> {
        let agent = &scenario.agents[i];
        let others: Vec<(&Tube, f64)> = avoid
            .iter()
            .filter(|&&j| j != i)
            .map(|&j| (&tubes[j], scenario.agents[j].radius))
            .collect();
        let grow = |b: &Aabb, r: f64| Aabb {
            lo: b.lo.iter().map(|x| x - r).collect(),
            hi: b.hi.iter().map(|x| x + r).collect(),
        };
        let early = 0.05 * scenario.horizon;
        let mut held: Vec<(Aabb, [f64; 2])> = Vec::new();
        for &j in reserve.iter().filter(|&&j| j != i) {
            let a = &scenario.agents[j];
            held.push((grow(&a.start, a.radius), [0.0, early.min(a.deadline)]));
            held.push((grow(&a.target, a.radius), [a.deadline, scenario.horizon]));
        }
        // Timed obstacles are moving obstacles: boxes held over their
        // active intervals (the search's world keeps the permanent ones).
        held.extend(world.timed_obstacles(scenario.horizon));
        let moving = synth::moving::Moving::with_boxes_cached(
            scenario.dimension,
            &others,
            0.5 * agent.max_width,
            &held,
            Some(&swept),
        );
        let req = Request::from_start(agent);
        synth::synthesize_around(&world, scenario, &req, &moving, synth_settings)
            .map(|(segments, _)| segments)
            .map_err(|cause| cause.to_string())
    };
    // Earliest arrival: every agent's route flown at the wall-speed limit.
    let early = earliest_capable(scenario, synth_settings);
    // Computed once per plan: the route search, the portfolio and the
    // lattice plan share it.
    let crowding = early.then(|| synth::parking::crowding(&world, scenario, synth_settings.margin));
    let crowded = crowding.is_some_and(|c| c.crowded);
    // A dense team that is not crowded is planned as any other, and its
    // lattice plan is built beside the first order (proofs/negotiation.md,
    // "Which plan is taken").
    let on_lattice = crowding.is_some_and(|c| c.crowded || c.dense());
    let spec = synth::RouteSpec {
        stop_at: settings.stop_at,
        crowded,
        ..synth::RouteSpec::default()
    };
    let solo: std::sync::Mutex<std::collections::HashMap<usize, Option<Tube>>> = Default::default();
    let solo_tube = |i: usize| -> Option<Tube> {
        if let Some(t) = solo.lock().unwrap_or_else(|e| e.into_inner()).get(&i) {
            return t.clone();
        }
        let agent = &scenario.agents[i];
        let none = synth::moving::Moving::new(scenario.dimension, &[], 1.0);
        let t = synth::route_tube(&world, scenario, agent, &none, synth_settings, &spec)
            .ok()
            .and_then(|(s, _)| Tube::new(agent.name.clone(), s).ok());
        solo.lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(i, t.clone());
        t
    };
    let route = |i: usize,
                 avoid: &[usize],
                 reserve: &[usize],
                 tubes: &[Tube],
                 target_holds: bool|
     -> Result<Vec<Segment>, RouteFailure> {
        let agent = &scenario.agents[i];
        let avoid: Vec<usize> = avoid.iter().copied().filter(|&j| j != i).collect();
        let others: Vec<(usize, &Tube, f64)> = avoid
            .iter()
            .map(|&j| (j, &tubes[j], scenario.agents[j].radius))
            .collect();
        // The later agents' start sets, while they can still be leaving
        // them: a courtesy, dropped when no route keeps it.
        let held: Vec<(Aabb, [f64; 2])> = reserve
            .iter()
            .filter(|&&j| j != i)
            .filter_map(|&j| {
                let a = &scenario.agents[j];
                let v = synth::verify::speed_limit(scenario, a)?;
                let r = a.radius + clearance;
                let leave =
                    (a.start.size().into_iter().fold(0.0, f64::max) + 2.0 * r + a.max_width) / v;
                let grown = Aabb {
                    lo: a.start.lo.iter().map(|x| x - r).collect(),
                    hi: a.start.hi.iter().map(|x| x + r).collect(),
                };
                Some((grown, [0.0, leave.min(a.deadline)]))
            })
            .collect();
        // In a crowded team, when asked, also the later agents' target
        // sets, from half way between their lower bound and their deadline
        // on: an agent planned early must not cross a later one's target so
        // late that the later one can no longer arrive by its deadline (the
        // same courtesy, dropped with the start sets).
        let mut held = held;
        if spec.crowded && target_holds {
            held.extend(reserve.iter().filter(|&&j| j != i).map(|&j| {
                let a = &scenario.agents[j];
                let r = a.radius + clearance;
                let lb = crate::quality::lower_bound(scenario, a).unwrap_or(0.0);
                let grown = Aabb {
                    lo: a.target.lo.iter().map(|x| x - r).collect(),
                    hi: a.target.hi.iter().map(|x| x + r).collect(),
                };
                let from = (0.5 * (lb + a.deadline)).min(a.deadline);
                (grown, [from, scenario.horizon])
            }));
        }
        let step = 0.5 * agent.min_width;
        let fly = |held: &[(Aabb, [f64; 2])]| {
            let moving = placed
                .moving(scenario.dimension, &others, step, held)
                .euclidean(spec.crowded);
            let r = synth::route_tube(&world, scenario, agent, &moving, synth_settings, &spec);
            (moving, r)
        };
        let (moving, result) = match fly(&held) {
            (_, Ok(x)) => return Ok(x.0),
            (m, Err(_)) if !held.is_empty() => {
                // Given back to the index before the second search takes it.
                drop(m);
                let (m2, r2) = fly(&[]);
                match r2 {
                    Ok(x) => return Ok(x.0),
                    Err(c) => (m2, c),
                }
            }
            (m, Err(c)) => (m, c),
        };
        // Who is in the way: the avoided agents whose tubes meet the route
        // the agent flies alone.
        let blockers: Vec<usize> = solo_tube(i)
            .map(|t| {
                moving
                    .owners_meeting_pieces(&t, agent.radius + clearance, step)
                    .into_iter()
                    .map(|k| avoid[k])
                    .collect()
            })
            .unwrap_or_default();
        Err(RouteFailure {
            cause: result.to_string(),
            blockers,
        })
    };
    let route_move = |i: usize,
                      avoid: &[usize],
                      reserve: &[usize],
                      tubes: &[Tube]|
     -> Result<Vec<Segment>, String> {
        route(i, avoid, reserve, tubes, true).map_err(|f| f.cause)
    };
    // A crowded or dense team planned whole on a lattice (tried by the
    // portfolio).
    // A dense team's is always bounded as a compared one is (counts, no
    // restart): it does not wait for the first order to decide.
    let lattice = |compare: &(dyn Fn() -> bool + Sync)| {
        let stop_at = settings.stop_at;
        let bounded = || !crowded || compare();
        synth::crowd::crowd_tubes(&world, scenario, synth_settings, stop_at, &bounded)
    };
    let services = Services {
        conflicts: &conflicts,
        disjoint: &disjoint,
        replan: &replan,
        reroute: &reroute,
        spacetime: match (settings.method, early) {
            (Method::Paper, _) => None,
            (_, true) => Some(&route_move as SpaceTimeMove),
            (_, false) => Some(&spacetime as SpaceTimeMove),
        },
        route: early.then_some(&route as RouteMove),
        broad_phase: Some(clearance),
        crowded,
        lattice: on_lattice.then_some(&lattice as LatticePlan),
        progress,
    };
    f(&services, early)
}
