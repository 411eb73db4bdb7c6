//! UNTRUSTED. Prioritized planning for earliest arrival, with priorities
//! found by conflict, a portfolio of token orders, and Algorithm 1 as
//! repair (the default method when every agent has an input bound and no
//! mission; `proofs/negotiation.md`).
//!
//! **A pass.** The agents take turns in a token order; each flies its
//! earliest-arrival route ([`Services::route`]: the safe-interval search at
//! the wall-speed limit around the tubes of the agents placed before it,
//! keeping clear of the later agents' start sets while they may still be
//! leaving them, [`crate::synth::route_tube`]). A route found is the agent's
//! tube (action `spacetime`).
//!
//! **Priorities by conflict.** Prioritized planning is incomplete in known
//! ways: an agent placed early may park on a later agent's only way, pass
//! its start before it can leave, or hold its target; the later agent then
//! has no route. Then the agents whose tubes meet the route that agent would
//! fly alone are its *blockers*; the agent moves to just before the first of
//! them in the order (action `promote`, logged with the blockers) and every
//! agent from there on is planned again — the blocker now plans around it.
//! An agent is promoted at most [`MAX_PROMOTIONS`] times and a pass restarts
//! at most `4 N + 16` times, so a pass ends; an agent that still has no
//! route keeps its tube (action `wait`) for the repair.
//!
//! **Portfolio.** Token orders ([`portfolio`]): the token order, the
//! longest straight-line time first, the shortest first, then shuffles
//! ([`variant_order`]; higher `priority` stays first in every one), each
//! followed by its *parked order* when that differs: the order rearranged
//! so that no agent is walled off from its target by the agents before it
//! once they have parked ([`crate::synth::parking::peel`]; dense teams).
//! The first runs alone, then the others in batches of as many as there
//! are threads; the first order (lowest index) whose pass places every
//! agent is taken, so the plan does not depend on the thread count (a pass
//! that places everyone stops the passes of higher index in its batch,
//! which could not be taken). When none does, the pass with the fewest agents unplaced (then
//! the lowest index) goes to the repair.
//!
//! **Repair.** Every pair is then checked with the certifier's pairwise
//! query, and what is left (an agent unplaced, or a pair the search's boxes
//! let through and the certifier does not certify) goes to Algorithm 1
//! ([`super::algorithm1`]) from the next iteration on, its hub turns trying
//! the earliest-arrival route around every other tube first. Its stalemate
//! and cycle detection and its round limit are unchanged, so a genuinely
//! impossible case still ends with a report naming the agents, the window
//! and the cause.
//!
//! **Budget.** At [`Settings::stop_at`] every stage stops: the plan is the
//! tubes so far (placed agents' routes, the others' earlier tubes), marked
//! unresolved with the agents still in conflict.

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use super::algorithm1::{negotiate_from, open_conflicts};
use super::pairs::Pairs;
use super::{token_order, Order, Outcome, Progress, Services, Settings};
use crate::plan::{Collision, Negotiation, NegotiationStatus, Round};
use crate::scenario::Scenario;
use crate::synth::gen::SplitMix64;
use crate::tube::Tube;

/// Most times one agent is moved before its blockers in one pass.
pub const MAX_PROMOTIONS: u32 = 3;

/// What one pass gave.
struct Pass {
    tubes: Vec<Tube>,
    versions: Vec<u32>,
    rounds: Vec<Round>,
    order: Vec<usize>,
    /// Agents without a route of this pass (in the order they failed).
    unplaced: Vec<usize>,
    /// The time limit stopped it.
    stopped: bool,
    /// Iterations logged (restarts + 1).
    passes: u32,
}

/// The token order of portfolio variant `v` (see the module doc); every
/// variant keeps the agents of higher `priority` first when the token order
/// is by priority.
pub fn variant_order(scenario: &Scenario, base: &[usize], order: Order, v: usize) -> Vec<usize> {
    let mut out = base.to_vec();
    let lb = |i: usize| {
        crate::quality::lower_bound(scenario, &scenario.agents[i])
            .unwrap_or(scenario.agents[i].deadline)
    };
    match v {
        0 => {}
        1 => out.sort_by(|&a, &b| lb(b).total_cmp(&lb(a))),
        2 => out.sort_by(|&a, &b| lb(a).total_cmp(&lb(b))),
        _ => {
            let mut rng = SplitMix64::new(0x5eed_0000 + v as u64);
            for i in (1..out.len()).rev() {
                let j = (rng.next_u64() % (i as u64 + 1)) as usize;
                out.swap(i, j);
            }
        }
    }
    if order == Order::Priority {
        // Stable: within a priority the variant's order stays.
        out.sort_by_key(|&i| std::cmp::Reverse(scenario.agents[i].priority));
    }
    out
}

/// The portfolio's `count` passes, each a token order and whether its
/// routes keep the target holds of a crowded team: each [`variant_order`],
/// followed by its parked order ([`crate::synth::parking::peel`]: no agent
/// walled off by the agents before it, once they have parked) when that
/// differs. A team that is not `crowded` ([`crate::synth::parking::crowded`]:
/// nobody is walled off) gets the variant orders alone, and `peel` is not
/// run: it would return every order unchanged. A crowded team runs each
/// order twice, with the target holds and then without them (neither is a
/// gain everywhere, proofs/negotiation.md).
pub fn portfolio(
    scenario: &Scenario,
    base: &[usize],
    order: Order,
    count: usize,
    crowded: bool,
) -> Vec<(Vec<usize>, bool)> {
    if !crowded {
        return (0..count)
            .map(|v| (variant_order(scenario, base, order, v), false))
            .collect();
    }
    parked_orders(scenario, base, order, count)
        .into_iter()
        .flat_map(|o| [(o.clone(), true), (o, false)])
        .take(count)
        .collect()
}

/// The first `count` of the crowded portfolio's orders: each variant order
/// followed by its parked order when that differs.
fn parked_orders(
    scenario: &Scenario,
    base: &[usize],
    order: Order,
    count: usize,
) -> Vec<Vec<usize>> {
    let world = crate::synth::World::new(scenario);
    let margin = crate::synth::Settings::default().margin;
    let mut out: Vec<Vec<usize>> = Vec::with_capacity(count);
    let mut v = 0;
    while out.len() < count {
        let o = variant_order(scenario, base, order, v);
        let mut peeled = crate::synth::parking::peel(&world, scenario, &o, margin, true);
        if order == Order::Priority {
            peeled.sort_by_key(|&i| std::cmp::Reverse(scenario.agents[i].priority));
        }
        let differs = peeled != o;
        out.push(o);
        if differs && out.len() < count {
            out.push(peeled);
        }
        v += 1;
    }
    out
}

/// Prioritized planning for earliest arrival, then Algorithm 1 as repair
/// (see the module doc). Needs [`Services::route`].
pub fn plan(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let base = token_order(scenario, settings.order);
    let variants = settings.variants.max(1);
    let orders = portfolio(scenario, &base, settings.order, variants, services.crowded);
    let batch = rayon::current_num_threads().max(1);
    let mut chosen: Option<Pass> = None;
    let mut best: Option<Pass> = None;
    let mut k = 0;
    // A crowded team: the first order and the lattice plan side by side
    // (proofs/negotiation.md, item 6); the first order's plan when it
    // places everyone, else the lattice plan when it is taken, else the
    // portfolio goes on. Both run to the end, so the choice does not
    // depend on the thread count.
    // The lattice plan gives up once the first order has placed everyone
    // (it could not be taken then).
    if services.crowded && services.lattice.is_some() {
        let (o, holds) = orders[0].clone();
        let never = || false;
        let placed = AtomicBool::new(false);
        let (first, lattice) = rayon::join(
            || {
                let p = pass(scenario, &initial, o, holds, services, settings, &never);
                if p.unplaced.is_empty() && !p.stopped {
                    placed.store(true, Ordering::Relaxed);
                }
                p
            },
            || {
                let cancel = || placed.load(Ordering::Relaxed);
                lattice_pass(scenario, &initial, &base, services, settings, &cancel)
            },
        );
        if first.unplaced.is_empty() && !first.stopped {
            chosen = Some(first);
        } else {
            best = Some(first);
            chosen = lattice;
        }
        k = 1;
    }
    while k < variants && chosen.is_none() {
        // The first order alone: it usually places everyone, and a pass
        // beside it would halve its share of a loaded machine's CPU (the
        // batch waits for both). The others then run `batch` at a time.
        let width = if k == 0 { 1 } else { batch };
        let ids: Vec<usize> = (k..(k + width).min(variants)).collect();
        // The lowest variant of the batch that placed everyone: the passes
        // of higher variants stop (none of them can be taken).
        let won = AtomicUsize::new(usize::MAX);
        let passes: Vec<Pass> = ids
            .par_iter()
            .map(|&v| {
                let beaten = || won.load(Ordering::Relaxed) < v;
                let (o, holds) = orders[v].clone();
                let p = pass(scenario, &initial, o, holds, services, settings, &beaten);
                if p.unplaced.is_empty() && !p.stopped {
                    won.fetch_min(v, Ordering::Relaxed);
                }
                p
            })
            .collect();
        for p in passes {
            if p.unplaced.is_empty() && !p.stopped {
                chosen = Some(p);
                break;
            }
            let better = best
                .as_ref()
                .is_none_or(|b| p.unplaced.len() < b.unplaced.len());
            if better {
                best = Some(p);
            }
        }
        if settings.out_of_time() {
            break;
        }
        k += width;
    }
    let p = chosen.or(best).expect("at least one variant ran");
    let mut pairs = Pairs::new(scenario, services, false);
    let order_name = super::Method::Prioritized.name().to_string();
    if p.stopped || settings.out_of_time() {
        let left = open_conflicts(scenario, &p.tubes, &p.versions, &mut pairs, settings);
        let status = if left.is_some() {
            NegotiationStatus::Unresolved
        } else {
            NegotiationStatus::Resolved
        };
        return Outcome {
            tubes: p.tubes,
            log: Negotiation {
                status,
                order: order_name,
                rounds: p.rounds,
                failure: left,
                repair: None,
            },
        };
    }
    negotiate_from(
        scenario,
        p.tubes,
        p.versions,
        p.rounds,
        &p.order,
        p.passes + 1,
        services,
        settings,
        &mut pairs,
    )
}

/// A crowded team's lattice plan as a pass that placed everyone
/// ([`super::crowd::lattice_plan`]).
fn lattice_pass(
    scenario: &Scenario,
    initial: &[Tube],
    base: &[usize],
    services: &Services,
    settings: &Settings,
    cancel: &(dyn Fn() -> bool + Sync),
) -> Option<Pass> {
    super::crowd::lattice_plan(scenario, initial, services, settings, cancel).map(
        |(tubes, versions, rounds)| Pass {
            tubes,
            versions,
            rounds,
            order: base.to_vec(),
            unplaced: Vec::new(),
            stopped: false,
            passes: 1,
        },
    )
}

/// The state of a pass: tubes, versions, which agents have their route of
/// this pass, the placement order, and the log.
#[derive(Clone)]
struct Placing {
    tubes: Vec<Tube>,
    versions: Vec<u32>,
    routed: Vec<bool>,
    order: Vec<usize>,
    rounds: Vec<Round>,
    passes: u32,
    /// `order[..fixed]` are pinned (repair, [`place_around`]): routed from
    /// the start, never planned again, never a blocker to move before.
    fixed: usize,
    /// A crowded team's routes keep the target holds.
    target_holds: bool,
}

/// Most levels of nested repairs ([`Placing::repair`]).
const MAX_REPAIR_DEPTH: u32 = 2;

impl Placing {
    fn name(scenario: &Scenario, i: usize) -> String {
        scenario.agents[i].name.clone()
    }

    /// The agents of `order[..pos]` with a route.
    fn placed_before(&self, pos: usize) -> Vec<usize> {
        self.order[..pos]
            .iter()
            .copied()
            .filter(|&j| self.routed[j])
            .collect()
    }

    /// A round of the log for hub `i` planned around `before`.
    fn round(&self, scenario: &Scenario, i: usize, before: &[usize]) -> Round {
        super::round_of(
            scenario,
            self.passes,
            i,
            before.iter().copied(),
            &self.versions,
        )
    }

    /// Agent `i` (at `order[pos]`) flies its route around the placed agents
    /// before it, keeping clear of the starts of the agents after it.
    fn fly(
        &mut self,
        services: &Services,
        i: usize,
        pos: usize,
    ) -> Result<Tube, super::RouteFailure> {
        let route = services
            .route
            .expect("the earliest-arrival planner needs the route service");
        let before = self.placed_before(pos);
        let later: Vec<usize> = self.order[pos + 1..].to_vec();
        route(i, &before, &later, &self.tubes, self.target_holds).and_then(|segs| {
            Tube::new(self.tubes[i].agent(), segs).map_err(|e| super::RouteFailure {
                cause: format!("route tube is malformed: {e}"),
                blockers: Vec::new(),
            })
        })
    }

    /// Keeps `t` as agent `i`'s route and logs it in `round`.
    fn accept(&mut self, i: usize, t: Tube, mut round: Round) {
        self.tubes[i] = t;
        self.versions[i] += 1;
        self.routed[i] = true;
        round.updated.version = self.versions[i];
        round.action = Some("spacetime".into());
        self.rounds.push(round);
    }

    /// Local repair of a failed route: agent `i` (at `order[pos]`, no
    /// route) goes before its `blockers` among the agents placed before it,
    /// which are then planned again after it, around every placed agent
    /// (nested up to [`MAX_REPAIR_DEPTH`] levels when one of them fails in
    /// turn). On success the prefix `order[..=pos]` holds the same agents,
    /// all routed; on failure nothing changes.
    fn repair(
        &mut self,
        scenario: &Scenario,
        services: &Services,
        i: usize,
        pos: usize,
        blockers: &[usize],
        depth: u32,
    ) -> bool {
        let mut bs: Vec<usize> = self.order[self.fixed..pos]
            .iter()
            .copied()
            .filter(|j| self.routed[*j] && blockers.contains(j))
            .collect();
        if bs.is_empty() || depth > MAX_REPAIR_DEPTH {
            return false;
        }
        let saved = self.clone();
        // i first, then the blockers, in the prefix.
        let mut prefix: Vec<usize> = self.order[..pos]
            .iter()
            .copied()
            .filter(|j| !bs.contains(j))
            .collect();
        let first = prefix.len();
        prefix.push(i);
        prefix.append(&mut bs.clone());
        self.order.splice(..=pos, prefix);
        for &b in &bs {
            self.routed[b] = false;
        }
        let before = self.placed_before(first);
        let mut round = self.round(scenario, i, &before);
        round.collision = Some(Collision {
            with: bs.iter().map(|&j| Self::name(scenario, j)).collect(),
            t_lo: 0.0,
            t_hi: scenario.agents[i].deadline,
        });
        match self.fly(services, i, first) {
            Ok(t) => self.accept(i, t, round),
            Err(_) => {
                *self = saved;
                return false;
            }
        }
        for (k, b) in bs.drain(..).enumerate() {
            let at = first + 1 + k;
            let before = self.placed_before(at);
            let round = self.round(scenario, b, &before);
            match self.fly(services, b, at) {
                Ok(t) => self.accept(b, t, round),
                Err(f) => {
                    if !self.repair(scenario, services, b, at, &f.blockers, depth + 1) {
                        *self = saved;
                        return false;
                    }
                }
            }
        }
        true
    }
}

/// One pass in `order` with priorities by conflict (see the module doc).
/// `beaten`: a pass of a lower variant has placed everyone, so this one
/// cannot be taken and stops (as at the time limit).
fn pass(
    scenario: &Scenario,
    initial: &[Tube],
    order: Vec<usize>,
    target_holds: bool,
    services: &Services,
    settings: &Settings,
    beaten: &(dyn Fn() -> bool + Sync),
) -> Pass {
    let pinned = Pinned {
        fixed: 0,
        target_holds,
    };
    pass_pinned(scenario, initial, order, pinned, services, settings, beaten)
}

/// How a pass runs: its first `fixed` agents pinned, and whether a crowded
/// team's routes keep the target holds ([`super::RouteMove`]).
struct Pinned {
    fixed: usize,
    target_holds: bool,
}

/// [`pass`] with the first `fixed` agents of `order` pinned: their tubes
/// of `initial` stay as they are, every other agent plans around them, and
/// no agent is moved before them.
fn pass_pinned(
    scenario: &Scenario,
    initial: &[Tube],
    order: Vec<usize>,
    pinned: Pinned,
    services: &Services,
    settings: &Settings,
    beaten: &(dyn Fn() -> bool + Sync),
) -> Pass {
    let fixed = pinned.fixed;
    let n = initial.len();
    let name = |i: usize| scenario.agents[i].name.clone();
    let mut routed = vec![false; n];
    for &j in &order[..fixed] {
        routed[j] = true;
    }
    let mut st = Placing {
        tubes: initial.to_vec(),
        versions: vec![0u32; n],
        routed,
        order,
        rounds: Vec::new(),
        passes: 1,
        fixed,
        target_holds: pinned.target_holds,
    };
    let mut promotions = vec![0u32; n];
    let mut restarts = 0usize;
    let max_restarts = 4 * n + 16;
    let mut unplaced: Vec<usize> = Vec::new();
    let mut stopped = false;
    let mut pairs = Pairs::new(scenario, services, false);
    let mut pos = fixed;
    while pos < n {
        if settings.out_of_time() || beaten() {
            stopped = true;
            unplaced.extend(st.order[pos..].iter().copied().filter(|&j| !st.routed[j]));
            break;
        }
        let i = st.order[pos];
        let before = st.placed_before(pos);
        let mut round = st.round(scenario, i, &before);
        // The log's collision case: what the agent's own tube met among
        // the tubes placed before it (as in the prioritized pass of
        // `priority`).
        let own = std::mem::replace(&mut st.tubes[i], initial[i].clone());
        let own_version = std::mem::replace(&mut st.versions[i], 0);
        let met = pairs.windows(&st.tubes, &st.versions, i, &before);
        st.tubes[i] = own;
        st.versions[i] = own_version;
        if !met.is_empty() {
            let all = met.iter().flat_map(|(_, w)| w.iter().copied());
            let (t_lo, t_hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| {
                (a.min(w.0), b.max(w.1))
            });
            round.collision = Some(Collision {
                with: met.iter().map(|(j, _)| name(*j)).collect(),
                t_lo: t_lo.max(0.0),
                t_hi,
            });
        }
        match st.fly(services, i, pos) {
            Ok(t) => st.accept(i, t, round),
            Err(f) => {
                // First the local repair: i before its blockers, which plan
                // again after it.
                if st.repair(scenario, services, i, pos, &f.blockers, 0) {
                    pos += 1;
                    continue;
                }
                // Then the restart from the first blocker.
                let first_blocker = f
                    .blockers
                    .iter()
                    .filter_map(|b| st.order[..pos].iter().position(|x| x == b))
                    .filter(|&p| p >= st.fixed)
                    .min();
                round.collision = Some(Collision {
                    with: f.blockers.iter().map(|&j| name(j)).collect(),
                    t_lo: 0.0,
                    t_hi: scenario.agents[i].deadline,
                });
                match first_blocker {
                    Some(bp) if promotions[i] < MAX_PROMOTIONS && restarts < max_restarts => {
                        round.action = Some("promote".into());
                        st.rounds.push(round);
                        st.order.remove(pos);
                        st.order.insert(bp, i);
                        promotions[i] += 1;
                        restarts += 1;
                        st.passes += 1;
                        for &j in &st.order[bp..] {
                            st.routed[j] = false;
                        }
                        unplaced.retain(|&j| st.order[..bp].contains(&j));
                        pos = bp;
                        continue;
                    }
                    _ => {
                        round.action = Some("wait".into());
                        unplaced.push(i);
                        st.rounds.push(round);
                    }
                }
            }
        }
        pos += 1;
        let placed = st.routed.iter().filter(|&&r| r).count();
        services.tell(Progress {
            placed,
            agents: n,
            conflicts: n - placed,
            stage: "prioritized",
        });
    }
    Pass {
        tubes: st.tubes,
        versions: st.versions,
        rounds: st.rounds,
        order: st.order,
        unplaced,
        stopped,
        passes: st.passes,
    }
}

/// What [`place_around`] gave.
pub struct Placed {
    /// One tube per agent: the kept agents' as given, the others' routes
    /// (an agent without one keeps its given tube).
    pub tubes: Vec<Tube>,
    /// The log of the pass.
    pub rounds: Vec<Round>,
    /// Agents without a route (in the order they failed).
    pub unplaced: Vec<usize>,
}

/// Repair's pass (`plan --from`, [`super::repair`]): the `kept` agents'
/// tubes of `given` are pinned first in the order, never moved and never
/// moved before; the `rest` fly their routes around them and each other in
/// the portfolio's orders of `rest` (the first that places everyone, else
/// the one with the fewest unplaced). Needs [`Services::route`].
pub fn place_around(
    scenario: &Scenario,
    given: &[Tube],
    kept: &[usize],
    rest: &[usize],
    services: &Services,
    settings: &Settings,
) -> Placed {
    let variants = settings.variants.max(1);
    let batch = rayon::current_num_threads().max(1);
    let mut best: Option<Pass> = None;
    let mut k = 0;
    while k < variants {
        let ids: Vec<usize> = (k..(k + batch).min(variants)).collect();
        let passes: Vec<Pass> = ids
            .par_iter()
            .map(|&v| {
                let mut order = kept.to_vec();
                order.extend(variant_order(scenario, rest, settings.order, v));
                let pinned = Pinned {
                    fixed: kept.len(),
                    target_holds: true,
                };
                pass_pinned(scenario, given, order, pinned, services, settings, &|| {
                    false
                })
            })
            .collect();
        for p in passes {
            if best
                .as_ref()
                .is_none_or(|b| p.unplaced.len() < b.unplaced.len())
            {
                best = Some(p);
            }
        }
        let done = best.as_ref().is_some_and(|b| b.unplaced.is_empty());
        if done || settings.out_of_time() {
            break;
        }
        k += batch;
    }
    let p = best.expect("at least one variant ran");
    Placed {
        tubes: p.tubes,
        rounds: p.rounds,
        unplaced: p.unplaced,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::gen::{self, GenParams};

    #[test]
    fn variant_orders_are_permutations_and_keep_priorities_first() {
        let (_, mut s) = gen::generate(&GenParams::new(12, 2, 0, 5)).unwrap();
        s.agents[7].priority = 3;
        s.agents[2].priority = 3;
        let base = token_order(&s, Order::Priority);
        for v in 0..6 {
            let o = variant_order(&s, &base, Order::Priority, v);
            let mut sorted = o.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..12).collect::<Vec<_>>());
            let mut top = o[..2].to_vec();
            top.sort_unstable();
            assert_eq!(top, vec![2, 7], "variant {v}: {o:?}");
        }
        let o1 = variant_order(&s, &base, Order::Sequential, 1);
        let lb = |i: usize| crate::quality::lower_bound(&s, &s.agents[i]).unwrap();
        assert!(o1.windows(2).all(|w| lb(w[0]) >= lb(w[1])));
        assert_ne!(
            variant_order(&s, &base, Order::Sequential, 3),
            variant_order(&s, &base, Order::Sequential, 4)
        );
    }
}
