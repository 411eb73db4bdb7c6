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
//! **Crowded teams** ([`first_or_lattice`]): the first order runs beside
//! the team's lattice plan ([`super::crowd`]). If the first order meets an
//! agent that its route search cannot place (its *event*, before the local
//! repair) and the lattice plan is taken (every agent on time, every pair
//! certified), the lattice plan is the plan, and the first order stops once
//! both are known; if it places everyone without the event, its plan is
//! checked and repaired, and when the lattice plan is taken too the better
//! of the two is the plan ([`better`]: the lower sum of arrival times, then
//! makespan; the first order's on a tie); otherwise the portfolio goes on
//! (proofs/negotiation.md, "Which plan is taken").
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
use std::sync::{Condvar, Mutex, OnceLock};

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
    /// Every pair is already certified apart (the lattice plan, whose pairs
    /// [`super::crowd::lattice_plan`] checked): taken as it is.
    certified: bool,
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
    // A crowded or dense team: the first order and the lattice plan side
    // by side (proofs/negotiation.md, "Which plan is taken").
    if services.lattice.is_some() {
        let (first, lattice) =
            first_or_lattice(scenario, &initial, &base, &orders[0], services, settings);
        match (first, lattice) {
            // Both plans: the better of the two.
            (First::Planned(first), Some(l)) => {
                return better(scenario, first, l, services, settings)
            }
            (First::Planned(first), None) => return first,
            // The pass met its event (or was stopped): the lattice plan
            // when taken, else the pass (placed everyone after its event),
            // else the portfolio goes on.
            (First::Pass(first), Some(l)) => {
                best = Some(first);
                chosen = Some(l);
            }
            (First::Pass(first), None) if first.unplaced.is_empty() && !first.stopped => {
                chosen = Some(first)
            }
            (First::Pass(first), None) => best = Some(first),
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
    finish(scenario, p, services, settings)
}

/// The plan of pass `p`: as it is when its pairs are certified already
/// (the lattice plan), else its pairs checked and what is left repaired by
/// Algorithm 1 (or, past the time limit, marked unresolved with the agents
/// still in conflict).
fn finish(scenario: &Scenario, p: Pass, services: &Services, settings: &Settings) -> Outcome {
    let order_name = super::Method::Prioritized.name().to_string();
    if p.certified {
        // Its pairs were checked when it was taken; checking them again
        // would change nothing.
        return Outcome {
            tubes: p.tubes,
            log: Negotiation {
                status: NegotiationStatus::Resolved,
                order: order_name,
                rounds: p.rounds,
                failure: None,
                repair: None,
            },
        };
    }
    let mut pairs = Pairs::new(scenario, services, false);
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

/// How good a resolved plan is, lower first: its sum of arrival times, then
/// its makespan ([`crate::quality::Quality`]; a plan without an arrival
/// for every agent ranks last).
fn rank(scenario: &Scenario, tubes: &[Tube]) -> (f64, f64) {
    let pairs: Vec<_> = scenario.agents.iter().zip(tubes).collect();
    let q = crate::quality::Quality::of_tubes(scenario, &pairs);
    let or_last = |x: Option<f64>| x.unwrap_or(f64::INFINITY);
    (or_last(q.sum_of_arrivals), or_last(q.makespan))
}

/// The better of a crowded team's two plans when both exist
/// (proofs/negotiation.md, "Which plan is taken"): the first order's plan
/// (its pairs checked and repaired, [`finish`]) and the lattice plan (every
/// agent on time; its pairs certified here if it is the better). The
/// lattice plan is taken when it ranks before the first order's plan (a
/// lower sum of arrival times, or the same with a lower makespan, or the
/// first order's plan not resolved) and every pair of it is certified; on
/// a tie the first order's plan stays (the fixed tie-break). Both plans
/// are fixed by the scenario, and so is the choice.
fn better(
    scenario: &Scenario,
    first: Outcome,
    lattice: Pass,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let n = first.tubes.len();
    let lattice_ranks_first = !first.resolved() || {
        let (a, b) = (rank(scenario, &first.tubes), rank(scenario, &lattice.tubes));
        b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)).is_lt()
    };
    if !lattice_ranks_first {
        services.tell(Progress {
            placed: n,
            agents: n,
            conflicts: 0,
            stage: "the first order's plan kept: the lattice plan arrives no earlier",
        });
        return first;
    }
    let taken = if lattice.certified {
        Some(lattice)
    } else {
        super::crowd::certified(scenario, lattice.tubes, services, settings)
            .map(|p| lattice_of(p, &lattice.order, true))
    };
    match taken {
        Some(l) => finish(scenario, l, services, settings),
        None => first,
    }
}

/// The portfolio's first order of a crowded team and its lattice plan,
/// side by side (proofs/negotiation.md, "Which plan is taken"): the first
/// order's plan when its pass placed everyone without its *event* (an agent
/// that its route search could not place, [`Pinned::stuck`]), already
/// checked and repaired ([`finish`], beside the lattice plan), else its
/// pass; the lattice plan when it was taken (every agent on time, every
/// pair certified).
///
/// The lattice plan is always computed (it is compared with the first
/// order's plan, or taken in its place); the pass stops once it has met the
/// event and the lattice plan is taken (its plan could not be taken then).
/// At the event, a lattice plan that no thread has started is computed on
/// the spot (one thread). What is returned depends only on the pass, its
/// event and the lattice plan, all the same whatever the timing, so the
/// plan does not depend on the thread count or the machine's speed (only
/// the time limit can change it).
fn first_or_lattice(
    scenario: &Scenario,
    initial: &[Tube],
    base: &[usize],
    first: &(Vec<usize>, bool),
    services: &Services,
    settings: &Settings,
) -> (First, Option<Pass>) {
    let (o, holds) = first.clone();
    let n = initial.len();
    let met = AtomicBool::new(false);
    let decision = Decision::default();
    let compare = || decision.compare();
    let once = Once::default();
    let build = || lattice_pass(scenario, initial, base, services, settings, &compare);
    let stuck = |routed: usize| {
        met.store(true, Ordering::SeqCst);
        decision.set(false);
        if !once.started() {
            services.tell(Progress {
                placed: routed,
                agents: n,
                conflicts: n - routed,
                stage: "an agent found no route: building the lattice plan",
            });
        }
        once.run(&build);
    };
    let taken = || met.load(Ordering::SeqCst) && once.taken();
    // The first order's progress says that the lattice plan is built
    // beside it, and once the order has met its event that the lattice plan
    // decides; once that plan is taken, the lattice's own line stands.
    let beside = |p: &Progress| {
        let stage = if !met.load(Ordering::SeqCst) {
            "prioritized, the lattice plan beside it"
        } else if once.taken() {
            return;
        } else {
            "prioritized, an agent found no route: the lattice plan beside it decides"
        };
        services.tell(Progress { stage, ..*p })
    };
    let first_services = Services {
        progress: services.progress.map(|_| &beside as super::ProgressSink),
        ..*services
    };
    let pinned = Pinned {
        fixed: 0,
        target_holds: holds,
        stuck: &stuck,
    };
    let (first, ()) = rayon::join(
        || {
            let p = pass_pinned(
                scenario,
                initial,
                o,
                pinned,
                &first_services,
                settings,
                &taken,
            );
            let complete = p.unplaced.is_empty() && !p.stopped && !met.load(Ordering::SeqCst);
            decision.set(complete);
            if complete {
                // Taken, or compared with the lattice plan: certified
                // either way, while the lattice plan is still built.
                First::Planned(finish(scenario, p, services, settings))
            } else {
                First::Pass(p)
            }
        },
        || once.run(&build),
    );
    (first, once.take())
}

/// What a crowded team's first order gave ([`first_or_lattice`]).
enum First {
    /// Its pass placed everyone without its event: its plan, checked and
    /// repaired ([`finish`]).
    Planned(Outcome),
    /// Otherwise its pass.
    Pass(Pass),
}

/// A value computed once, by whichever side of a join comes to it first
/// ([`Once::run`]; the other side does not wait for it).
#[derive(Default)]
struct Once {
    claimed: AtomicBool,
    value: OnceLock<Option<Pass>>,
}

impl Once {
    /// Computes the value with `f` unless a side has started it.
    fn run(&self, f: &dyn Fn() -> Option<Pass>) {
        if !self.claimed.swap(true, Ordering::SeqCst) {
            let _ = self.value.set(f());
        }
    }

    /// Has a side started it?
    fn started(&self) -> bool {
        self.claimed.load(Ordering::SeqCst)
    }

    /// Computed, and a plan?
    fn taken(&self) -> bool {
        self.value.get().is_some_and(|v| v.is_some())
    }

    fn take(self) -> Option<Pass> {
        self.value.into_inner().flatten()
    }
}

/// A crowded team's lattice plan as a pass that placed everyone
/// ([`super::crowd::lattice_plan`]; its pairs not yet certified when it is
/// only compared, `compare`).
fn lattice_pass(
    scenario: &Scenario,
    initial: &[Tube],
    base: &[usize],
    services: &Services,
    settings: &Settings,
    compare: &(dyn Fn() -> bool + Sync),
) -> Option<Pass> {
    let plan = super::crowd::lattice_plan(scenario, initial, services, settings, compare);
    plan.map(|(p, certified)| lattice_of(p, base, certified))
}

/// A lattice plan's tubes, versions and log as a pass.
fn lattice_of(plan: super::crowd::Plan, base: &[usize], certified: bool) -> Pass {
    let (tubes, versions, rounds) = plan;
    Pass {
        tubes,
        versions,
        rounds,
        order: base.to_vec(),
        unplaced: Vec::new(),
        stopped: false,
        passes: 1,
        certified,
    }
}

/// What a crowded team's first order has decided for the lattice plan
/// beside it: whether that plan is only compared with the order's complete
/// plan (the pass placed everyone without its event) or may be taken in
/// its place (the event met, or the pass stopped). Set once; the lattice
/// plan's search waits for it where its bounds differ.
#[derive(Default)]
struct Decision {
    compare: Mutex<Option<bool>>,
    known: Condvar,
}

impl Decision {
    /// Decides, unless decided already.
    fn set(&self, compare: bool) {
        let mut c = self.compare.lock().unwrap_or_else(|e| e.into_inner());
        if c.is_none() {
            *c = Some(compare);
            self.known.notify_all();
        }
    }

    /// Only compared? Waits until decided.
    fn compare(&self) -> bool {
        let mut c = self.compare.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(v) = *c {
                return v;
            }
            c = self.known.wait(c).unwrap_or_else(|e| e.into_inner());
        }
    }
}

/// The state of a pass: tubes, versions, which agents have their route of
/// this pass, the placement order, and the log.
#[derive(Clone)]
struct Placing<'a> {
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
    /// The pass stops (the time limit, or it cannot be taken): a repair
    /// under way gives up before its next route.
    stop: &'a (dyn Fn() -> bool + Sync),
}

/// Most levels of nested repairs ([`Placing::repair`]).
const MAX_REPAIR_DEPTH: u32 = 2;

impl Placing<'_> {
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
        if bs.is_empty() || depth > MAX_REPAIR_DEPTH || (self.stop)() {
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
            if (self.stop)() {
                *self = saved;
                return false;
            }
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
        stuck: &|_| {},
    };
    pass_pinned(scenario, initial, order, pinned, services, settings, beaten)
}

/// How a pass runs: its first `fixed` agents pinned, whether a crowded
/// team's routes keep the target holds ([`super::RouteMove`]), and whom it
/// tells when its first agent finds no route.
struct Pinned<'a> {
    fixed: usize,
    target_holds: bool,
    /// Told once, when the first agent of the pass finds no route (before
    /// its local repair: the pass's *event*).
    stuck: &'a (dyn Fn(usize) + Sync),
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
    let stop = || settings.out_of_time() || beaten();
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
        stop: &stop,
    };
    let mut promotions = vec![0u32; n];
    let mut restarts = 0usize;
    let max_restarts = 4 * n + 16;
    let mut unplaced: Vec<usize> = Vec::new();
    let mut stopped = false;
    let mut pairs = Pairs::new(scenario, services, false);
    let mut asked = false;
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
                if !asked {
                    asked = true;
                    (pinned.stuck)(st.routed.iter().filter(|&&r| r).count());
                }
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
        certified: false,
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
                    stuck: &|_| {},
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
    use crate::scenario::Aabb;
    use crate::synth::gen::{self, GenParams};
    use crate::tube::Segment;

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

    /// A tube holding box `[x, x + 0.1]^2` over the whole horizon.
    fn hold(h: f64, x: f64) -> Vec<Segment> {
        let c = |v: f64| vec![vec![v], vec![v]];
        vec![Segment::new(0.0, h, c(x), c(x + 0.1)).unwrap()]
    }

    /// How the planted crowded team's route search behaves.
    #[derive(Clone, Copy)]
    enum Routes {
        /// Every agent finds its route.
        All,
        /// Agent 1 never finds one (no blockers: the pass leaves it waiting).
        NeverAgent1,
        /// Agent 1's first search fails, blocked by agent 0; after that every
        /// search succeeds (the local repair places everyone after all).
        Agent1Once,
    }

    /// Agent `i`'s tube of a planted plan: box `[x, x + 0.1]^2` until `t`,
    /// then its whole target set to the horizon (it arrives at `t`).
    fn arrive(s: &Scenario, i: usize, x: f64, t: f64) -> Vec<Segment> {
        let target = &s.agents[i].target;
        let c = |v: &[f64]| v.iter().map(|&v| vec![v]).collect::<Vec<_>>();
        let mut segs = hold(t, x);
        segs.push(Segment::new(t, s.horizon, c(&target.lo), c(&target.hi)).unwrap());
        segs
    }

    /// The stage added when the planted lattice plan was told that it is
    /// only compared (its search cut short).
    const ONLY_COMPARED: &str = "planted: only compared";

    /// When the planted routes arrive (agent by agent): SoA 14 s, makespan
    /// 5 s.
    const ROUTES_AT: [f64; 4] = [2.0, 3.0, 4.0, 5.0];

    /// Plans a planted team of 4 with test doubles (every pair apart,
    /// routes held at `1 + i` until [`ROUTES_AT`], the lattice plan held at
    /// `10 + i` until `lattice`, after 5 ms, or late when `None`) on
    /// `threads` threads, the team `crowded` or only dense (a lattice plan,
    /// the portfolio of a team nobody is walled off in); the outcome, the
    /// routes searched, and the progress stages told.
    fn planted(
        routes: Routes,
        lattice: Option<[f64; 4]>,
        threads: usize,
        crowded: bool,
    ) -> (Outcome, usize, Vec<String>) {
        let (_, s) = gen::generate(&GenParams::new(4, 2, 0, 5)).unwrap();
        let h = s.horizon;
        assert!(h > 10.0, "{h}");
        let searches = AtomicUsize::new(0);
        let agent1_failed = AtomicBool::new(false);
        let route = |i: usize, _: &[usize], _: &[usize], _: &[Tube], _: bool| {
            searches.fetch_add(1, Ordering::SeqCst);
            let fail = match routes {
                Routes::All => false,
                Routes::NeverAgent1 => i == 1,
                Routes::Agent1Once => i == 1 && !agent1_failed.swap(true, Ordering::SeqCst),
            };
            if fail {
                let blockers = match routes {
                    Routes::Agent1Once => vec![0],
                    _ => Vec::new(),
                };
                return Err(crate::negotiate::RouteFailure {
                    cause: "planted: no route".into(),
                    blockers,
                });
            }
            Ok(arrive(&s, i, 1.0 + i as f64, ROUTES_AT[i]))
        };
        let compared = AtomicBool::new(false);
        let lattice = |compare: &(dyn Fn() -> bool + Sync)| -> Result<Vec<Vec<Segment>>, String> {
            // Later than the first order's routes on two threads; asks, as
            // the search does, whether it is only compared (on two threads
            // it waits for the first order's pass).
            std::thread::sleep(std::time::Duration::from_millis(5));
            compared.store(compare(), Ordering::SeqCst);
            match lattice {
                Some(at) => Ok((0..4)
                    .map(|i| arrive(&s, i, 10.0 + i as f64, at[i]))
                    .collect()),
                None => Err("planted: agents late on the lattice".to_string()),
            }
        };
        let apart = |_: &Tube, _: f64, _: &Tube, _: f64, _: [f64; 2]| Vec::new();
        let disjoint = |_: &Tube, _: f64, _: &Tube, _: f64, _: [f64; 2]| true;
        let replan =
            |_: usize, _: &Aabb, _: f64| -> Result<Vec<Segment>, String> { Err("none".into()) };
        let reroute = |_: usize, _: &[Aabb]| -> Result<Vec<Segment>, String> { Err("none".into()) };
        let stages = std::sync::Mutex::new(Vec::new());
        let sink = |p: &Progress| stages.lock().unwrap().push(p.stage.to_string());
        let services = Services {
            conflicts: &apart,
            disjoint: &disjoint,
            replan: &replan,
            reroute: &reroute,
            spacetime: None,
            route: Some(&route),
            broad_phase: None,
            crowded,
            lattice: Some(&lattice),
            progress: Some(&sink),
        };
        let initial: Vec<Tube> = s
            .agents
            .iter()
            .map(|a| Tube::new(&a.name, hold(h, 0.0)).unwrap())
            .collect();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = pool.install(|| plan(&s, initial, &services, &Settings::default()));
        let mut stages = stages.into_inner().unwrap();
        if compared.into_inner() {
            stages.push(ONLY_COMPARED.to_string());
        }
        (out, searches.into_inner(), stages)
    }

    /// Plans the planted team on 1 and 2 threads, crowded and only dense:
    /// each resolves, with the agents' tubes held at `held`, and the plan
    /// (tubes and log) of a team is the same for both thread counts; the
    /// routes searched and the stages told, per run.
    fn resolves_to(
        routes: Routes,
        lattice: Option<[f64; 4]>,
        held: [f64; 4],
    ) -> Vec<(usize, Vec<String>)> {
        let runs: Vec<(Outcome, usize, Vec<String>)> =
            [(1, true), (2, true), (1, false), (2, false)]
                .into_iter()
                .map(|(threads, crowded)| planted(routes, lattice, threads, crowded))
                .collect();
        for (out, _, _) in &runs {
            assert!(out.resolved(), "{:?}", out.log.failure);
            let at: Vec<f64> = out
                .tubes
                .iter()
                .map(|t| t.segments()[0].lower_coeffs(0)[0])
                .collect();
            assert_eq!(at, held);
        }
        for team in runs.chunks(2) {
            assert_eq!(team[0].0.tubes, team[1].0.tubes);
            assert_eq!(team[0].0.log, team[1].0.log);
        }
        runs.into_iter().map(|(_, n, st)| (n, st)).collect()
    }

    #[test]
    fn a_crowded_first_order_that_fails_an_agent_takes_the_lattice_plan() {
        for (searches, stages) in resolves_to(Routes::NeverAgent1, LATER, [10.0, 11.0, 12.0, 13.0])
        {
            assert!(searches >= 2, "{searches}");
            // Taken in the first order's place: its search is not cut.
            assert!(!stages.iter().any(|s| s == ONLY_COMPARED), "{stages:?}");
            assert!(
                stages.iter().any(|s| s.starts_with("lattice plan taken")),
                "{stages:?}"
            );
        }
        // The lattice plan's pairs are checked once: its log is its own
        // round per agent, no second pass of checks.
        for crowded in [true, false] {
            let (out, _, _) = planted(Routes::NeverAgent1, LATER, 2, crowded);
            assert_eq!(out.log.rounds.len(), 4);
            assert!(out.log.rounds.iter().all(|r| r.iteration == 1));
        }
    }

    #[test]
    fn a_dense_team_that_is_not_crowded_gets_its_lattice_plan_beside_the_first_order() {
        // Not crowded (nobody walled off), but dense: the lattice plan is
        // built beside the first order and compared with its plan.
        let lattice = Some([1.0; 4]);
        let (out, searches, stages) = planted(Routes::All, lattice, 1, false);
        assert_eq!(searches, 4);
        assert!(stages.iter().any(|s| s == ONLY_COMPARED), "{stages:?}");
        assert_eq!(soa_and_makespan(&out), (4.0, 1.0));
        // The portfolio of a team that is not crowded: the variant orders
        // alone, no parked order and no target holds.
        let (_, s) = gen::generate(&GenParams::new(4, 2, 0, 5)).unwrap();
        let base = token_order(&s, Order::Priority);
        let orders = portfolio(&s, &base, Order::Priority, 4, false);
        assert!(orders.iter().all(|(_, holds)| !holds));
        assert!(out.log.rounds.iter().all(|r| r.iteration == 1));
    }

    #[test]
    fn the_lattice_plan_is_taken_when_the_first_order_needed_its_repair() {
        // The first order places everyone after agent 1's failed search (its
        // local repair): the event has happened, so the lattice plan is
        // taken, whatever the timing and the thread count, though it
        // arrives later (the first order stops once it is taken: its plan
        // is not waited for).
        resolves_to(Routes::Agent1Once, LATER, [10.0, 11.0, 12.0, 13.0]);
    }

    /// A lattice plan that arrives later than the planted routes (SoA 18 s).
    const LATER: Option<[f64; 4]> = Some([3.0, 4.0, 5.0, 6.0]);

    /// The sum of arrivals and the makespan of the planted team's plan.
    fn soa_and_makespan(out: &Outcome) -> (f64, f64) {
        let (_, s) = gen::generate(&GenParams::new(4, 2, 0, 5)).unwrap();
        rank(&s, &out.tubes)
    }

    /// The planted team's first order places everyone without its event:
    /// of the two plans, the one taken (held at `held`, with these figures,
    /// said by a progress line starting with `told`), on 1 and 2 threads.
    fn both_plans(lattice: [f64; 4], held: [f64; 4], figures: (f64, f64), told: &str) {
        for (searches, stages) in resolves_to(Routes::All, Some(lattice), held) {
            assert_eq!(searches, 4);
            assert!(stages.iter().any(|s| s.starts_with(told)), "{stages:?}");
            assert!(stages.iter().any(|s| s == ONLY_COMPARED), "{stages:?}");
        }
        for crowded in [true, false] {
            let (out, _, _) = planted(Routes::All, Some(lattice), 2, crowded);
            assert_eq!(soa_and_makespan(&out), figures);
        }
    }

    #[test]
    fn a_crowded_first_order_that_places_everyone_keeps_its_better_plan() {
        // The lattice plan arrives later: SoA 18 s against 14 s.
        let kept = "the first order's plan kept";
        both_plans(
            [3.0, 4.0, 5.0, 6.0],
            [1.0, 2.0, 3.0, 4.0],
            (14.0, 5.0),
            kept,
        );
        // A tie in both figures: the first order's plan (the tie-break).
        both_plans(
            [5.0, 4.0, 3.0, 2.0],
            [1.0, 2.0, 3.0, 4.0],
            (14.0, 5.0),
            kept,
        );
        // No lattice plan: the first order's, as it is.
        let runs = resolves_to(Routes::All, None, [1.0, 2.0, 3.0, 4.0]);
        assert!(runs.iter().all(|(searches, _)| *searches == 4));
    }

    #[test]
    fn a_better_lattice_plan_is_taken_although_the_first_order_places_everyone() {
        // SoA 4 s against the first order's 14 s.
        let taken = "lattice plan taken";
        let lattice = [10.0, 11.0, 12.0, 13.0];
        both_plans([1.0; 4], lattice, (4.0, 1.0), taken);
        // The same SoA, a lower makespan (3.5 s against 5 s).
        both_plans([3.5; 4], lattice, (14.0, 3.5), taken);
        // Its pairs are checked once: its log is its own round per agent.
        for crowded in [true, false] {
            let (out, _, _) = planted(Routes::All, Some([1.0; 4]), 1, crowded);
            assert_eq!(out.log.rounds.len(), 4);
            assert!(out.log.rounds.iter().all(|r| r.iteration == 1));
        }
    }

    #[test]
    fn a_lattice_plan_not_taken_leaves_the_portfolio_to_go_on() {
        // Agent 1 has no route in any order: it keeps its initial tube, and
        // every pair is apart, so the repair resolves.
        for (searches, stages) in resolves_to(Routes::NeverAgent1, None, [1.0, 0.0, 3.0, 4.0]) {
            // Every order of the portfolio was tried.
            assert!(searches > 8, "{searches}");
            assert!(
                stages
                    .iter()
                    .any(|s| s.starts_with("lattice plan not taken")),
                "{stages:?}"
            );
        }
    }
}
