//! UNTRUSTED. The whole team's routes at once for a crowded team: PIBT
//! ([`super::pibt`]) on the team's lattice ([`super::lattice`]) repaired
//! by [`super::lns`], restarted with other tie-breaks and seeds when the
//! repair stalls ([`search`]), each agent's node sequence flown as a route
//! tube ([`super::route::fly`]).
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

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::lattice::{Lattice, Member};
use super::lns::{arrival, Cost, Limits};
use super::pibt::Graph;
use super::route::{fly, SPEED_MARGIN};
use super::sipp::Visit;
use super::space::World;
use super::{verify, Scenario, Settings};
use crate::tube::Segment;

/// The lattice is refined to half the resting spacing (proofs/negotiation.md:
/// the start and target points then block fewer nodes; the geometric test
/// keeps agents apart at any spacing).
const REFINE: usize = 2;

/// The lattice plan's search bounds: the repair's, and how many times it
/// restarts when it stalls (no time stop but the plan's: the plan does not
/// depend on the machine's speed).
#[derive(Debug, Clone, Copy)]
pub struct Bounds {
    /// The repair's bounds of each run.
    pub limits: Limits,
    /// Most restarts after the first run (each from PIBT with other
    /// tie-breaks and the repair with another seed).
    pub restarts: usize,
    /// The polish's iterations and summed search cells
    /// ([`super::lns::Cut`]), and no restart, when the plan is only
    /// compared with a complete plan of the first order
    /// (proofs/negotiation.md, "Which plan is taken").
    pub compare: (usize, u64),
}

/// The bounds of `plan` (proofs/negotiation.md, "Crowded teams on a
/// lattice": the stall and the restarts).
pub const BOUNDS: Bounds = Bounds {
    limits: Limits {
        stop_at: None,
        iterations: 1500,
        polish: 600,
        expansions: 50_000,
        stall: 300,
    },
    restarts: 4,
    compare: COMPARE,
};

/// [`Bounds::compare`] of `plan`.
pub const COMPARE: (usize, u64) = (100, 150_000_000);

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
    /// The repair's counts (of the run whose plan is kept).
    pub lns_stats: super::lns::Stats,
    /// Every run of PIBT and the repair (the first, then the restarts):
    /// its objective after PIBT and after the repair, and the repair's
    /// counts.
    pub runs: Vec<(Cost, Cost, super::lns::Stats)>,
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
/// there is none. `compare`: whether the plan is only compared with a
/// complete plan (then [`Bounds::compare`] and no restart); asked
/// once the search reaches either, it may wait until that is known.
pub fn crowd_tubes(
    world: &World,
    scenario: &Scenario,
    settings: &Settings,
    stop_at: Option<Instant>,
    compare: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<Vec<Segment>>, String> {
    crowd_plan(
        world,
        scenario,
        settings,
        (stop_at, &|| false, compare),
        &BOUNDS,
        &mut CrowdReport::default(),
    )
}

/// When a lattice plan stops, or is cut short: the time stop, the caller's
/// cancel (another plan was found), and whether the plan is only compared
/// (see [`crowd_tubes`]).
pub type Stops<'a> = (
    Option<Instant>,
    &'a (dyn Fn() -> bool + Sync),
    &'a (dyn Fn() -> bool + Sync),
);

/// [`crowd_tubes`] with the search's bounds `bounds` (the repair's time stop
/// replaced by the first of `stops`), what the plan did written to
/// `report`.
pub fn crowd_plan(
    world: &World,
    scenario: &Scenario,
    settings: &Settings,
    stops: Stops,
    bounds: &Bounds,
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
    let found = search(&lattice, &starts, &goals, &deadlines, steps, bounds, stops);
    report.pibt = found.pibt;
    report.lns = found.lns;
    if let Some(&(start, _, _)) = found.runs.first() {
        report.pibt_cost = start;
    }
    report.pibt_late = found.pibt_late;
    report.runs = found.runs;
    report.lns_stats = found.stats;
    let (cost, paths) = (found.cost, found.paths);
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

/// What [`search`] found: the plan kept and what each run did.
pub struct Found {
    /// Every agent's node at each step (the kept run's).
    pub paths: Vec<Vec<usize>>,
    /// Its objective.
    pub cost: Cost,
    /// Its repair's counts.
    pub stats: super::lns::Stats,
    /// Every run in index order: the objective after PIBT and after the
    /// repair, and the repair's counts.
    pub runs: Vec<(Cost, Cost, super::lns::Stats)>,
    /// The first PIBT's time.
    pub pibt: Duration,
    /// The first PIBT's late agents.
    pub pibt_late: usize,
    /// The repairs' summed time (of every core).
    pub lns: Duration,
}

/// One run: PIBT with tie-break salt `r`, then the repair seeded with `r`.
struct Run {
    paths: Vec<Vec<usize>>,
    start: Cost,
    late: usize,
    cost: Cost,
    stats: super::lns::Stats,
    pibt: Duration,
    lns: Duration,
}

/// The team's paths on `g` (proofs/negotiation.md, "Crowded teams on a
/// lattice"): run 0 is PIBT and the repair; while no run is on time and the
/// last ones stalled or ran out of iterations, restarts 1, 2, … (at most
/// `bounds.restarts`; none when some agent's distance exceeds its deadline)
/// run two at a time, each from PIBT with other tie-breaks and the repair
/// with another seed. The plan kept is the lowest-numbered run on time, else
/// the lowest objective (the lower number among equals): the same for any
/// number of threads, since every run is deterministic and a run is only
/// cancelled once a lower-numbered one is on time. When the plan is only
/// compared (the third of `stops`, asked once a run's polish reaches
/// [`Bounds::compare`] or before the first restart), the polish
/// stops there and no restart runs: the answer is fixed by the caller, so
/// the plan is still the same whatever the timing.
pub fn search<G: Graph + Sync>(
    g: &G,
    starts: &[usize],
    goals: &[usize],
    deadlines: &[usize],
    steps: usize,
    bounds: &Bounds,
    stops: Stops,
) -> Found {
    let (stop_at, cancel, compare) = stops;
    let n = starts.len();
    let cut = super::lns::Cut {
        polish: bounds.compare.0,
        cells: bounds.compare.1,
        applies: compare,
    };
    let limits = Limits {
        stop_at,
        ..bounds.limits
    };
    let run = |r: usize, cancel: &dyn Fn() -> bool| {
        let clock = Instant::now();
        let mut paths = super::pibt::run(g, starts, goals, steps, r as u64);
        for p in &mut paths {
            let last = *p.last().expect("a start");
            p.resize(steps + 1, last);
        }
        let start = super::lns::cost(g, &paths, goals, deadlines);
        let late = (0..n)
            .filter(|&a| arrival(g, a, &paths[a], goals[a]) > deadlines[a])
            .count();
        let pibt = clock.elapsed();
        let clock = Instant::now();
        let (cost, stats) = super::lns::improve(
            g,
            goals,
            deadlines,
            &mut paths,
            &limits,
            r as u64,
            cancel,
            Some(cut),
        );
        Run {
            paths,
            start,
            late,
            cost,
            stats,
            pibt,
            lns: clock.elapsed(),
        }
    };
    // Restarts only help when every agent can be on time at all.
    let feasible = (0..n).all(|a| g.distance(a, starts[a]) as usize <= deadlines[a]);
    let count = if feasible { bounds.restarts + 1 } else { 1 };
    let first = run(0, cancel);
    let mut found = Found {
        pibt: first.pibt,
        pibt_late: first.late,
        lns: Duration::ZERO,
        runs: Vec::new(),
        paths: Vec::new(),
        cost: first.cost,
        stats: first.stats,
    };
    let mut best: Option<Run> = None;
    let mut batch = vec![first];
    let mut r = 1;
    loop {
        for x in batch {
            found.lns += x.lns;
            found.runs.push((x.start, x.cost, x.stats));
            if best
                .as_ref()
                .is_none_or(|b| b.cost.late > 0 && x.cost < b.cost)
            {
                best = Some(x);
            }
        }
        let done = best.as_ref().is_some_and(|b| b.cost.late == 0);
        let out_of_time = stop_at.is_some_and(|t| Instant::now() >= t) || cancel();
        if done || out_of_time || r >= count || compare() {
            break;
        }
        batch = if r + 1 < count {
            let on_time = AtomicBool::new(false);
            let (x, y) = rayon::join(
                || {
                    let x = run(r, cancel);
                    on_time.store(x.cost.late == 0, Ordering::SeqCst);
                    x
                },
                || run(r + 1, &|| cancel() || on_time.load(Ordering::SeqCst)),
            );
            vec![x, y]
        } else {
            vec![run(r, cancel)]
        };
        r += batch.len();
    }
    let best = best.expect("one run");
    found.paths = best.paths;
    found.cost = best.cost;
    found.stats = best.stats;
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::gen::{shapes, GenParams};
    use crate::synth::pibt::tests::Plain;

    /// Bounds with no clock: a stall of 3 iterations, `restarts` restarts.
    fn small(restarts: usize) -> Bounds {
        Bounds {
            limits: Limits {
                stop_at: None,
                iterations: 40,
                polish: 5,
                expansions: 1_000,
                stall: 3,
            },
            restarts,
            compare: (2, u64::MAX),
        }
    }

    /// No time stop, no cancel, not only compared.
    const UNCUT: Stops<'static> = (None, &|| false, &|| false);

    #[test]
    fn a_stalled_search_restarts_and_keeps_the_best_run_for_any_thread_count() {
        // A bare corridor 0-1-2-3: agent 0 goes 0 → 3 and agent 1 goes
        // 3 → 0, each by step 10 (its distance is 3). They cannot pass, so
        // every run stays late and stalls: all 1 + 3 runs are made, and the
        // plan kept is the least late (the lowest-numbered among equals),
        // whether the restarts run one or two at a time.
        let goals = [3, 0];
        let g = Plain::new(Plain::line(4), &goals);
        let pool = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
        };
        let solve = || search(&g, &[0, 3], &goals, &[10, 10], 12, &small(3), UNCUT);
        let one = pool(1).install(solve);
        assert_eq!(one.runs.len(), 4, "{:?}", one.runs);
        assert!(one.runs.iter().all(|r| r.1.late > 0 && r.2.stalled));
        let least = one.runs.iter().map(|r| r.1).min().unwrap();
        assert_eq!(one.cost, least);
        let two = pool(2).install(solve);
        assert_eq!(one.paths, two.paths);
        assert_eq!(one.cost, two.cost);
        // A plan that is only compared runs no restart.
        let compared = search(
            &g,
            &[0, 3],
            &goals,
            &[10, 10],
            12,
            &small(3),
            (None, &|| false, &|| true),
        );
        assert_eq!(compared.runs.len(), 1, "{:?}", compared.runs);
        // An agent whose distance exceeds its deadline: no restart helps.
        let hopeless = search(&g, &[0, 3], &goals, &[2, 10], 12, &small(3), UNCUT);
        assert_eq!(hopeless.runs.len(), 1);
    }

    #[test]
    fn a_run_on_time_ends_the_search() {
        // The corridor with a bay of the repair's tests: agent 0 goes
        // 0 → 5 by step 8, agent 1 from the bay (6, off node 2) to 1 by
        // step 16; the first run is on time, so no restart runs.
        let goals = [5, 1];
        let g = Plain::new(Plain::line_with_bay(6, 2), &goals);
        let found = search(&g, &[0, 6], &goals, &[8, 16], 16, &small(3), UNCUT);
        assert_eq!(found.cost.late, 0, "{:?}", found.runs);
        assert_eq!(found.runs.len(), 1);
        for (a, p) in found.paths.iter().enumerate() {
            assert_eq!(p.len(), 17);
            assert_eq!(p[16], goals[a]);
        }
    }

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
