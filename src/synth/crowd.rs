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

use std::time::Instant;

use super::lattice::{Lattice, Member};
use super::lns::{arrival, Limits};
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
const LIMITS: Limits = Limits {
    stop_at: None,
    iterations: 1500,
    polish: 100,
    expansions: 50_000,
};

/// Every agent's tube (scenario order) of the team's lattice plan, or why
/// there is none.
pub fn crowd_tubes(
    world: &World,
    scenario: &Scenario,
    settings: &Settings,
    stop_at: Option<Instant>,
    cancel: &(dyn Fn() -> bool + Sync),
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
    let mut paths = super::pibt::run(&lattice, &starts, &goals, steps);
    for p in &mut paths {
        let last = *p.last().expect("a start");
        p.resize(steps + 1, last);
    }
    let limits = Limits { stop_at, ..LIMITS };
    let cost = super::lns::improve(&lattice, &goals, &deadlines, &mut paths, &limits, cancel);
    if cost.late > 0 {
        let late = (0..n)
            .filter(|&a| arrival(&lattice, a, &paths[a], goals[a]) > deadlines[a])
            .count();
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
        for (segs, a) in tubes.iter().zip(&s.agents) {
            assert_eq!(segs.last().unwrap().t1(), s.horizon);
            let t = crate::tube::Tube::new(a.name.clone(), segs.clone()).unwrap();
            let arrival = crate::quality::arrival(&t, &a.target);
            assert!(arrival.is_some_and(|x| x <= a.deadline), "{}", a.name);
        }
    }
}
