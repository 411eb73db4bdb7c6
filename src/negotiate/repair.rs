//! UNTRUSTED. Repair of a given plan (`tubecert plan S --from PLAN.json`):
//! the tubes the certifier has no doubt about are kept exactly as they are,
//! and only the agents it refuted (or could not decide) are planned again,
//! in space-time around the kept tubes.
//!
//! - **Kept tubes are fixed.** They go first in the token order and are
//!   never planned again or moved before ([`super::earliest::place_around`]:
//!   the earliest-arrival pass with priorities by conflict and the
//!   portfolio of orders, among the re-planned agents only). A team that is
//!   not planned for earliest arrival (a mission, prescribed arrival) places
//!   the re-planned agents one after the other with the space-time move
//!   around the kept tubes and those placed before.
//! - **Widening, the honest fallback.** When a re-planned agent finds no
//!   tube clear of the others (no route, or a pair the certifier's query
//!   does not certify disjoint), the kept agents that block its route (as
//!   the pass names them) or that its tube still meets join
//!   the re-planned set and the pass runs again, at most [`MAX_WIDENINGS`]
//!   times. When that does not help (the conflicts are among re-planned
//!   agents only, or the widenings are used up), every agent is planned
//!   again by the ordinary negotiation of the method (its log says so: every
//!   agent is in `widened` or `replanned`). A genuinely impossible case ends
//!   as that negotiation does, failed, naming the agents.
//! - **What is reported** ([`Repaired`]): which agents were kept, which were
//!   asked to be re-planned and which joined them.
//!
//! Nothing here is a proof: the repaired plan is checked like any other.

use super::earliest::place_around;
use super::pairs::Pairs;
use super::services::run_method;
use super::{round_of, token_order, Services, Settings};
use crate::plan::{Failure, Negotiation, NegotiationStatus, Round};
use crate::scenario::Scenario;
use crate::tube::Tube;

/// Most times the re-planned set is widened by the kept agents in the way
/// before every agent is planned again.
pub const MAX_WIDENINGS: usize = 3;

/// A repaired plan and who was kept.
#[derive(Debug, Clone)]
pub struct Repaired {
    /// One tube per agent, scenario order; a kept agent's is the given one.
    pub tubes: Vec<Tube>,
    /// The log of the last pass (status, rounds, failure).
    pub log: Negotiation,
    /// Agents whose given tubes are kept (scenario indices, ascending).
    pub kept: Vec<usize>,
    /// Agents planned again: the asked ones and those that joined them.
    pub replanned: Vec<usize>,
    /// Agents among [`Repaired::replanned`] that were not asked: kept agents
    /// in the way of the asked ones (the fallback of the module doc).
    pub widened: Vec<usize>,
}

/// Repairs `given` (one tube per agent, scenario order): the agents of
/// `replan` are planned again around the others' fixed tubes (see the
/// module doc). `early`: the team is planned for earliest arrival
/// ([`super::services::earliest_capable`]).
pub fn repair(
    scenario: &Scenario,
    given: Vec<Tube>,
    replan: &[usize],
    services: &Services,
    early: bool,
    settings: &Settings,
) -> Repaired {
    let n = given.len();
    let mut set = vec![false; n];
    for &i in replan {
        set[i] = true;
    }
    let asked = set.clone();
    let order = token_order(scenario, settings.order);
    let split = |set: &[bool]| -> (Vec<usize>, Vec<usize>) {
        order.iter().copied().partition(|&i| !set[i])
    };
    let finish = |tubes: Vec<Tube>, log: Negotiation, set: &[bool]| {
        let pick = |f: &dyn Fn(usize) -> bool| (0..n).filter(|&i| f(i)).collect::<Vec<_>>();
        Repaired {
            tubes,
            log,
            kept: pick(&|i| !set[i]),
            replanned: pick(&|i| set[i]),
            widened: pick(&|i| set[i] && !asked[i]),
        }
    };
    if !set.contains(&true) {
        let log = Negotiation {
            status: NegotiationStatus::Resolved,
            order: super::Method::Prioritized.name().to_string(),
            rounds: Vec::new(),
            failure: None,
            repair: None,
        };
        return finish(given, log, &set);
    }
    let can_place = early || services.spacetime.is_some();
    for _ in 0..=MAX_WIDENINGS {
        if !can_place || !set.contains(&false) {
            break;
        }
        let (kept, rest) = split(&set);
        let (tubes, rounds, unplaced) = if early {
            let p = place_around(scenario, &given, &kept, &rest, services, settings);
            (p.tubes, p.rounds, p.unplaced)
        } else {
            one_by_one(scenario, &given, &kept, &rest, services)
        };
        // Who is still in the way: every pair with a re-planned agent that
        // the certifier's query does not certify disjoint.
        let versions: Vec<u32> = set.iter().map(|&s| u32::from(s)).collect();
        let mut pairs = Pairs::new(scenario, services, false);
        let everyone: Vec<usize> = (0..n).collect();
        let mut in_way: Vec<usize> = Vec::new();
        // The kept agents an agent without a route names as its blockers
        // (the pass logs them in its `wait` round).
        let stuck: Vec<&str> = unplaced
            .iter()
            .map(|&i| scenario.agents[i].name.as_str())
            .collect();
        for r in rounds
            .iter()
            .filter(|r| r.action.as_deref() == Some("wait") && stuck.contains(&r.hub.as_str()))
        {
            let with = r.collision.as_ref().map_or(&[][..], |c| &c.with[..]);
            in_way.extend(
                with.iter()
                    .filter_map(|b| scenario.agents.iter().position(|a| a.name == *b))
                    .filter(|&j| !set[j]),
            );
        }
        let mut conflicted: Vec<usize> = unplaced.clone();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &i in &rest {
            for (j, w) in pairs.windows(&tubes, &versions, i, &everyone) {
                conflicted.extend([i, j]);
                if !set[j] {
                    in_way.push(j);
                }
                for (a, b) in w {
                    lo = lo.min(a);
                    hi = hi.max(b);
                }
            }
        }
        if conflicted.is_empty() {
            let log = Negotiation {
                status: NegotiationStatus::Resolved,
                order: super::Method::Prioritized.name().to_string(),
                rounds,
                failure: None,
                repair: None,
            };
            return finish(tubes, log, &set);
        }
        if settings.out_of_time() {
            conflicted.sort_unstable();
            conflicted.dedup();
            let log = Negotiation {
                status: NegotiationStatus::Unresolved,
                order: super::Method::Prioritized.name().to_string(),
                rounds,
                failure: Some(Failure {
                    agents: conflicted
                        .iter()
                        .map(|&i| scenario.agents[i].name.clone())
                        .collect(),
                    window: if lo <= hi {
                        [lo.max(0.0), hi]
                    } else {
                        [0.0, scenario.horizon]
                    },
                    cause: "time limit reached while repairing".into(),
                }),
                repair: None,
            };
            return finish(tubes, log, &set);
        }
        if in_way.is_empty() {
            break;
        }
        for j in in_way {
            set[j] = true;
        }
    }
    // Every agent planned again by the method's own negotiation.
    let all = vec![true; n];
    let outcome = run_method(scenario, given, services, early, settings);
    finish(outcome.tubes, outcome.log, &all)
}

/// The re-planned agents `rest` one after the other with the space-time
/// move, each around the `kept` agents and those placed before it (for
/// teams not planned for earliest arrival): the tubes, the log and the
/// agents without a tube (which keep their given one).
fn one_by_one(
    scenario: &Scenario,
    given: &[Tube],
    kept: &[usize],
    rest: &[usize],
    services: &Services,
) -> (Vec<Tube>, Vec<Round>, Vec<usize>) {
    let Some(spacetime) = services.spacetime else {
        return (given.to_vec(), Vec::new(), rest.to_vec());
    };
    let name = |i: usize| scenario.agents[i].name.clone();
    let mut tubes = given.to_vec();
    let mut versions = vec![0u32; given.len()];
    let mut placed: Vec<usize> = kept.to_vec();
    let mut rounds = Vec::new();
    let mut unplaced = Vec::new();
    for (k, &i) in rest.iter().enumerate() {
        let later = &rest[k + 1..];
        let placed_before = placed.len();
        let made = spacetime(i, &placed, later, &tubes)
            .and_then(|segs| Tube::new(name(i), segs).map_err(|e| e.to_string()));
        let action = match made {
            Ok(t) => {
                tubes[i] = t;
                versions[i] += 1;
                placed.push(i);
                "spacetime"
            }
            Err(_) => {
                unplaced.push(i);
                "wait"
            }
        };
        let uploaded = placed[..placed_before].iter().copied();
        rounds.push(Round {
            action: Some(action.into()),
            ..round_of(scenario, 1, i, uploaded, &versions)
        });
    }
    (tubes, rounds, unplaced)
}

/// [`repair`] with the real services
/// ([`super::services::with_tubecert_services`]).
pub fn repair_with_tubecert(
    scenario: &Scenario,
    given: Vec<Tube>,
    replan: &[usize],
    synth_settings: &crate::synth::Settings,
    check_settings: &crate::check::Settings,
    settings: &Settings,
    progress: Option<super::ProgressSink>,
) -> Repaired {
    super::services::with_tubecert_services(
        scenario,
        synth_settings,
        check_settings,
        settings,
        progress,
        |services, early| repair(scenario, given, replan, services, early, settings),
    )
}
