//! UNTRUSTED. Prioritized planning in space-time, with Algorithm 1 as repair
//! (the default [`Method::Prioritized`](super::Method::Prioritized)), and
//! Algorithm 1 with the space-time move in conflict-degree token order
//! ([`Method::Degree`](super::Method::Degree)).
//!
//! **Prioritized planning.** The agents take turns in token order (higher
//! `priority` first, ties in scenario order). An agent whose independent
//! tube is certified disjoint (by the certifier's pairwise query) from every
//! tube planned before it keeps it. Otherwise the cheap move is tried first:
//! the paper's freeze before its first conflict with the planned tubes (the
//! frozen box certified clear of them until the conflict ends, then the tube
//! redefined from it), kept only if the new tube is certified disjoint from
//! every planned tube. When it is not, the agent is replanned in space-time
//! around the planned tubes ([`Services::spacetime`]: safe-interval search
//! over the synthesizer's lattice with the planned tubes as moving obstacles,
//! then the QP through the time-indexed corridor); if that fails too it
//! keeps its independent tube and the conflict is left to the repair. This
//! pass is logged as iteration 1: one round per agent, with the conflict its
//! independent tube had with the planned ones (if any), `uploaded` = the
//! planned tubes, and the action `freeze` (with its `t_freeze`), `spacetime`
//! (replanned) or `wait` (kept). A single wait resolves most conflicts of
//! a few agents, and costs one QP where the space-time search explores the
//! lattice while the other agent passes.
//!
//! **Repair.** Then Algorithm 1 runs from iteration 2 on every pair (not only
//! the planned ones), with the space-time move tried first in each hub turn
//! (around every other tube), then the paper's freeze and the reroute. Its
//! stalemate and cycle detection and its round limit are unchanged, so a
//! genuinely impossible case still ends with a report naming the agents, the
//! window and the cause.

use rayon::prelude::*;

use super::algorithm1::{first_conflict, negotiate_fresh, negotiate_from};
use super::moves::freeze_move;
use super::pairs::Pairs;
use super::{round_of, token_order, Outcome, Services, Settings};
use crate::plan::Collision;
use crate::scenario::Scenario;
use crate::tube::Tube;

/// Prioritized planning in space-time, then Algorithm 1 as repair.
pub fn prioritized(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let n = initial.len();
    let order = token_order(scenario, settings.order);
    let mut pairs = Pairs::new(scenario, services, false);
    let mut tubes = initial;
    let mut versions = vec![0u32; n];
    let mut planned = vec![false; n];
    let mut rounds = Vec::new();
    let name = |i: usize| scenario.agents[i].name.clone();
    for &i in &order {
        let before: Vec<usize> = (0..n).filter(|&j| planned[j]).collect();
        let mut round = round_of(scenario, 1, i, before.iter().copied(), &versions);
        let per_agent = pairs.windows(&tubes, &versions, i, &before);
        if !per_agent.is_empty() {
            let all: Vec<(f64, f64)> = per_agent
                .iter()
                .flat_map(|(_, w)| w.iter().copied())
                .collect();
            let t_lo = all.iter().map(|w| w.0).fold(f64::INFINITY, f64::min);
            let t_hi = all.iter().map(|w| w.1).fold(f64::NEG_INFINITY, f64::max);
            round.collision = Some(Collision {
                with: per_agent.iter().map(|(j, _)| name(*j)).collect(),
                t_lo: t_lo.max(0.0),
                t_hi,
            });
            let r = |j: usize| scenario.agents[j].radius;
            let whole = [0.0, scenario.horizon];
            let frozen = first_conflict(&per_agent)
                .and_then(|((t_lo, t_hi), with)| {
                    freeze_move(
                        scenario, &tubes, i, &with, &before, t_lo, t_hi, services, settings,
                    )
                    .ok()
                })
                .filter(|(t, _)| {
                    before
                        .par_iter()
                        .all(|&j| (services.disjoint)(t, r(i), &tubes[j], r(j), whole))
                });
            if let Some((t, t_f)) = frozen {
                tubes[i] = t;
                versions[i] += 1;
                round.updated.version = versions[i];
                round.t_freeze = Some(t_f);
                round.action = Some("freeze".into());
                planned[i] = true;
                rounds.push(round);
                continue;
            }
            let later: Vec<usize> = (0..n).filter(|&j| !planned[j] && j != i).collect();
            let replanned = services
                .spacetime
                .ok_or_else(|| "no space-time move".to_string())
                .and_then(|st| {
                    // Keeping clear of the later agents' starts and targets
                    // is a courtesy; without it the route may still exist.
                    st(i, &before, &later, &tubes).or_else(|_| st(i, &before, &[], &tubes))
                })
                .and_then(|segs| Tube::new(tubes[i].agent(), segs).map_err(|e| e.to_string()));
            match replanned {
                Ok(t) => {
                    tubes[i] = t;
                    versions[i] += 1;
                    round.updated.version = versions[i];
                    round.action = Some("spacetime".into());
                }
                Err(_) => round.action = Some("wait".into()),
            }
        }
        planned[i] = true;
        rounds.push(round);
    }
    negotiate_from(
        scenario, tubes, versions, rounds, &order, 2, services, settings, &mut pairs,
    )
}

/// Algorithm 1 with the space-time move, the token passed in order of
/// conflict degree of the independent tubes (most conflicting agents first;
/// ties by the settings' order).
pub fn by_degree(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let mut pairs = Pairs::new(scenario, services, false);
    let order = degree_order(&initial, token_order(scenario, settings.order), &mut pairs);
    negotiate_fresh(scenario, initial, &order, services, settings, &mut pairs)
}

/// `base` sorted by the conflict degree of the `initial` tubes, most
/// conflicting first (stable: ties keep `base`'s order).
fn degree_order(initial: &[Tube], mut base: Vec<usize>, pairs: &mut Pairs<'_>) -> Vec<usize> {
    let n = initial.len();
    let all: Vec<usize> = (0..n).collect();
    let versions = vec![0; n];
    let degree: Vec<usize> = (0..n)
        .map(|i| pairs.windows(initial, &versions, i, &all).len())
        .collect();
    base.sort_by_key(|&i| std::cmp::Reverse(degree[i]));
    base
}
