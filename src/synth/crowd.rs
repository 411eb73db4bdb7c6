//! UNTRUSTED. The whole team's routes at once for a crowded team: PIBT
//! ([`super::pibt`]) on the team's lattice ([`super::lattice`]), each
//! agent's node sequence flown as a route tube ([`super::route::fly`]).
//!
//! Every step lasts `τ = s / speed`, `s` the lattice spacing (the longest
//! edge in the max norm) and `speed` the team's slowest wall-speed limit
//! less [`super::route::SPEED_MARGIN`], so every move's wall speed is at
//! most `0.99 v` per coordinate; the step times `k·τ` are the same floats
//! for every agent, so the tubes move synchronously as the lattice's test
//! assumed. An agent arrives at the step after which it stays on its target
//! node; that step must come by its deadline. Each tube is self-checked
//! ([`super::verify::segments_in`]); the caller re-checks every pair with
//! the certifier's query, and `check` decides.

use std::time::{Duration, Instant};

use super::lattice::{Lattice, Member};
use super::lns::{arrival, Cost, Limits};
use super::route::{fly, SPEED_MARGIN};
use super::sipp::Visit;
use super::space::World;
use super::{verify, Scenario, Settings};
use crate::tube::Segment;

/// The lattice is refined to half the resting spacing (proofs/negotiation.md:
/// the start and target points then block fewer nodes; the geometric test
/// keeps agents apart at any spacing).
const REFINE: usize = 2;

/// The repair's bounds (no time stop but the plan's: the plan does not
/// depend on the machine's speed).
pub const LIMITS: Limits = Limits {
    stop_at: None,
    iterations: 1500,
    polish: 600,
    expansions: 50_000,
};

/// What a lattice plan did ([`crowd_plan`]): its figures after PIBT and
/// after the repair, for benchmarks and diagnosis (nothing here is
/// believed).
#[derive(Debug, Clone, Default)]
pub struct CrowdReport {
    /// The step length τ (s).
    pub tau: f64,
    /// Steps to the horizon.
    pub steps: usize,
    /// Summed lattice distances of the agents' starts to their targets
    /// (steps): no plan on the lattice arrives earlier in sum.
    pub distances: u64,
    /// PIBT's time.
    pub pibt: Duration,
    /// Late agents and the objective after PIBT.
    pub pibt_late: usize,
    /// The objective after PIBT.
    pub pibt_cost: Cost,
    /// The repair's time.
    pub lns: Duration,
    /// The repair's counts.
    pub lns_stats: super::lns::Stats,
    /// Late agents after the repair.
    pub late: usize,
    /// The objective after the repair.
    pub cost: Cost,
    /// Each agent late after the repair: its name, arrival, last step by
    /// its deadline and lattice distance from its start (steps).
    pub late_agents: Vec<(String, usize, usize, u32)>,
    /// Per late agent: the agents whose moves meet its rest on its target
    /// after its distance, with the last such step and whether it is that
    /// agent's start or target node it stays on then.
    pub late_blockers: Vec<Vec<(String, usize, &'static str)>>,
}

/// Every agent's tube (scenario order) of the team's lattice plan, or why
/// there is none.
pub fn crowd_tubes(
    world: &World,
    scenario: &Scenario,
    settings: &Settings,
    stop_at: Option<Instant>,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<Vec<Segment>>, String> {
    crowd_plan(
        world,
        scenario,
        settings,
        stop_at,
        cancel,
        &LIMITS,
        &mut CrowdReport::default(),
    )
}

/// [`crowd_tubes`] with the repair's bounds `limits` (its time stop
/// replaced by `stop_at`), what the plan did written to `report`.
pub fn crowd_plan(
    world: &World,
    scenario: &Scenario,
    settings: &Settings,
    stop_at: Option<Instant>,
    cancel: &(dyn Fn() -> bool + Sync),
    limits: &Limits,
    report: &mut CrowdReport,
) -> Result<Vec<Vec<Segment>>, String> {
    let delta = settings.margin * world.scale();
    let mut members = Vec::with_capacity(scenario.agents.len());
    let mut speed = f64::INFINITY;
    for a in &scenario.agents {
        let v = verify::speed_limit(scenario, a).unwrap_or(0.0);
        if v <= 0.0 {
            return Err(format!("{} has no wall speed", a.name));
        }
        speed = speed.min(v * (1.0 - SPEED_MARGIN));
        members.push(Member::of(world, a, delta)?);
    }
    let lattice = Lattice::new(world, members, delta, REFINE)
        .ok_or("no lattice joins every start to its target")?;
    let tau = lattice.spacing() / speed;
    let steps = (scenario.horizon / tau).floor() as usize;
    let n = scenario.agents.len();
    let starts: Vec<usize> = (0..n).map(|a| lattice.start(a)).collect();
    let goals: Vec<usize> = (0..n).map(|a| lattice.target(a)).collect();
    // The last step at or before each deadline.
    let deadlines: Vec<usize> = scenario
        .agents
        .iter()
        .map(|a| {
            let mut k = (a.deadline / tau).floor().max(0.0) as usize;
            while k > 0 && k as f64 * tau > a.deadline {
                k -= 1;
            }
            k.min(steps)
        })
        .collect();
    report.tau = tau;
    report.steps = steps;
    report.distances = (0..n)
        .map(|a| u64::from(super::pibt::Graph::distance(&lattice, a, starts[a])))
        .sum();
    let late_count = |paths: &[Vec<usize>]| {
        (0..n)
            .filter(|&a| arrival(&lattice, a, &paths[a], goals[a]) > deadlines[a])
            .count()
    };
    let clock = Instant::now();
    let mut paths = super::pibt::run(&lattice, &starts, &goals, steps);
    for p in &mut paths {
        let last = *p.last().expect("a start");
        p.resize(steps + 1, last);
    }
    report.pibt = clock.elapsed();
    report.pibt_late = late_count(&paths);
    report.pibt_cost = super::lns::cost(&lattice, &paths, &goals, &deadlines);
    let limits = Limits { stop_at, ..*limits };
    let clock = Instant::now();
    let (cost, stats) =
        super::lns::improve(&lattice, &goals, &deadlines, &mut paths, &limits, cancel);
    report.lns = clock.elapsed();
    report.lns_stats = stats;
    report.cost = cost;
    report.late = late_count(&paths);
    report.late_blockers = (0..n)
        .filter(|&a| arrival(&lattice, a, &paths[a], goals[a]) > deadlines[a])
        .map(|a| {
            let g = &lattice;
            let from = super::pibt::Graph::distance(g, a, starts[a]) as usize;
            (0..n)
                .filter(|&b| b != a)
                .filter_map(|b| {
                    let last = (from..steps).rev().find(|&t| {
                        super::pibt::Graph::meets(
                            g,
                            a,
                            (goals[a], goals[a]),
                            b,
                            (paths[b][t], paths[b][t + 1]),
                        )
                    })?;
                    let on = paths[b][last];
                    let what = if on == starts[b] {
                        "its start"
                    } else if on == goals[b] {
                        "its target"
                    } else {
                        "passing"
                    };
                    Some((scenario.agents[b].name.clone(), last, what))
                })
                .collect()
        })
        .collect();
    report.late_agents = (0..n)
        .filter_map(|a| {
            let k = arrival(&lattice, a, &paths[a], goals[a]);
            let d = super::pibt::Graph::distance(&lattice, a, starts[a]);
            (k > deadlines[a]).then(|| (scenario.agents[a].name.clone(), k, deadlines[a], d))
        })
        .collect();
    if cost.late > 0 {
        let late = report.late;
        return Err(format!(
            "{late} agents on the lattice arrive after their deadlines ({} steps late in all)",
            cost.late
        ));
    }
    let time = |k: usize| k as f64 * tau;
    let mut out = Vec::with_capacity(n);
    for (a, agent) in scenario.agents.iter().enumerate() {
        let path = &paths[a];
        let end = arrival(&lattice, a, path, goals[a]);
        if time(end) > agent.deadline {
            return Err(format!(
                "{} arrives at {:.2} s, after its deadline",
                agent.name,
                time(end)
            ));
        }
        let mut visits: Vec<Visit> = Vec::new();
        for (k, &u) in path[..=end].iter().enumerate() {
            match visits.last_mut() {
                Some(v) if v.at.as_slice() == lattice.at(u) => v.departure = time(k),
                _ => visits.push(Visit {
                    at: lattice.at(u).to_vec(),
                    arrival: time(k),
                    departure: time(k),
                }),
            }
        }
        let segs = fly(&visits, lattice.member(a).half(), scenario.horizon)?;
        verify::segments_in(world, scenario, agent, &segs, delta / 8.0)
            .map_err(|e| format!("{}: {e}", agent.name))?;
        out.push(segs);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::gen::{shapes, GenParams};

    #[test]
    fn a_crowded_room_is_planned_whole_and_every_tube_arrives_in_time() {
        let p = GenParams {
            radius: 0.25,
            ..GenParams::new(40, 2, 5, 3)
        };
        let s = shapes::room(&p, 10.0).unwrap().1;
        let world = World::new(&s);
        let tubes =
            crowd_tubes(&world, &s, &Settings::default(), None, &|| false).expect("planned");
        assert_eq!(tubes.len(), 40);
        // Deterministic: the same plan twice.
        let again = crowd_tubes(&world, &s, &Settings::default(), None, &|| false).unwrap();
        assert_eq!(tubes, again);
        for (segs, a) in tubes.iter().zip(&s.agents) {
            assert_eq!(segs.last().unwrap().t1(), s.horizon);
            let t = crate::tube::Tube::new(a.name.clone(), segs.clone()).unwrap();
            let arrival = crate::quality::arrival(&t, &a.target);
            assert!(arrival.is_some_and(|x| x <= a.deadline), "{}", a.name);
        }
    }
}
