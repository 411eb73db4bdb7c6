//! UNTRUSTED. Negotiation: the paper's Algorithm 1 (token passing, freeze and
//! redefine) with the two fixes of docs/design.md §5.
//!
//! The hub agent `i` (the token holder, in sequential order or by priority)
//! asks the certifier's pairwise query which time windows of its tube are not
//! certified disjoint from each other tube — continuous time, never sampling.
//! If there are any, their hull is the collision interval `[t_lo, t_hi]`; the
//! hub freezes at `t_f = t_lo − δ` (the smallest `δ` of a geometric sequence for
//! which the frozen box `B = R_i(t_f)` is certified disjoint from every other
//! tube over `[t_f, t_hi]`) and is redefined from `B` to its target over
//! `[t_hi, t_p]` by the synthesizer.
//!
//! - **Fix 1** (continuity): the paper keeps `R_i` up to `t_lo` and then jumps
//!   back to `R_i(t_lo − δ)`. We switch at `t_f` itself; over `[t_f, t_hi]` the
//!   tube moves linearly from `B` to the redefined tube's start `R'_i(t_hi) ⊆ B`,
//!   a box that never leaves `B`. Every join is exact (C⁰).
//! - **Fix 2** (checked, not assumed): the frozen box is checked with the
//!   certifier's query before it is used, every pair is re-checked every
//!   iteration, rounds are bounded and repeated states are detected, so a
//!   stalemate ends with a report instead of a hang.
//!
//! - **Methods** ([`Method`]): the default `prioritized` runs prioritized
//!   planning in space-time first and this loop as repair, with the space-time
//!   move ([`Services::spacetime`]) tried first in every hub turn
//!   ([`priority`]); `degree` runs this loop with the space-time move in
//!   conflict-degree token order; `paper` runs it exactly as published (with
//!   the two fixes).
//!
//! Nothing here is a proof: a resolved negotiation only *proposes* a plan; the
//! plan is certified (or not) by `check` like any other (`proofs/negotiation.md`).
//!
//! The two services negotiation needs are parameters ([`Services`]), so the
//! algorithm is written once and tested with the real certifier query and
//! synthesizer.

use std::collections::HashSet;

pub mod priority;

/// What a resolved negotiation guarantees, why it terminates, and the two
/// gaps in the paper's argument that the fixes close.
#[doc = include_str!("../../proofs/negotiation.md")]
pub mod proof {}

use crate::plan::{Collision, Failure, Negotiation, NegotiationStatus, Round, TubeVersion};
use crate::scenario::{Aabb, Scenario};
use crate::tube::{Segment, Tube};

/// Token order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    /// Scenario order (the paper's).
    #[default]
    Sequential,
    /// Higher `priority` first; ties in scenario order.
    Priority,
}

impl Order {
    /// The name written in the log.
    pub fn name(self) -> &'static str {
        match self {
            Order::Sequential => "sequential",
            Order::Priority => "priority",
        }
    }
}

/// Which negotiation runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Prioritized planning in space-time (each agent, in token order, plans
    /// its tube around the tubes already planned), then Algorithm 1 turns as
    /// repair with the space-time move first ([`priority`]). The default.
    #[default]
    Prioritized,
    /// Algorithm 1 from the independent tubes, with the space-time move
    /// tried first in every hub turn and the token passed in order of
    /// conflict degree (most conflicts first).
    Degree,
    /// The paper's Algorithm 1 with our two fixes, exactly as published
    /// (freeze, reroute, wait; no space-time move).
    Paper,
}

impl Method {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::Prioritized => "prioritized",
            Method::Degree => "degree",
            Method::Paper => "paper",
        }
    }
}

/// Settings of a negotiation.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Which negotiation.
    pub method: Method,
    /// Token order (the paper's method; the others break ties by it).
    pub order: Order,
    /// Most passes of the token around all agents.
    pub max_iterations: u32,
    /// First freeze offset `δ_0` as a fraction of the horizon.
    pub delta0_fraction: f64,
    /// Growth factor of the geometric sequence of `δ`.
    pub delta_growth: f64,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            method: Method::default(),
            order: Order::Sequential,
            max_iterations: 20,
            delta0_fraction: 1.0 / 2000.0,
            delta_growth: 2.0,
        }
    }
}

/// The certifier's pairwise query: windows within `[w0, w1]` over which two
/// tubes (with their body radii) are not certified disjoint.
pub type ConflictQuery<'a> =
    &'a (dyn Fn(&Tube, f64, &Tube, f64, [f64; 2]) -> Vec<(f64, f64)> + Sync);

/// The certifier's yes/no query: are two tubes (with their body radii)
/// certified disjoint over `[w0, w1]`?
pub type DisjointQuery<'a> = &'a (dyn Fn(&Tube, f64, &Tube, f64, [f64; 2]) -> bool + Sync);

/// The synthesizer's redefinition: agent index, start box, start time.
pub type Replanner<'a> = &'a (dyn Fn(usize, &Aabb, f64) -> Result<Vec<Segment>, String> + Sync);

/// The synthesizer's reroute: agent index and extra static boxes to avoid; a
/// whole new tube from the agent's start set.
pub type Rerouter<'a> = &'a (dyn Fn(usize, &[Aabb]) -> Result<Vec<Segment>, String> + Sync);

/// The synthesizer's space-time move: agent index, the agents whose tubes
/// it must avoid, the agents not planned yet (whose start sets early on and
/// target sets after their deadlines it keeps clear of), and every current
/// tube; a whole new tube from the agent's start set that waits for or
/// passes around the avoided tubes.
pub type SpaceTimeMove<'a> =
    &'a (dyn Fn(usize, &[usize], &[usize], &[Tube]) -> Result<Vec<Segment>, String> + Sync);

/// What negotiation asks of the rest of tubecert.
pub struct Services<'a> {
    /// Time windows over which two tubes (with body radii and the scenario
    /// clearance) are NOT certified disjoint; empty = certified disjoint over
    /// the whole horizon. (The certifier's pairwise query.)
    pub conflicts: ConflictQuery<'a>,
    /// Certified disjoint over a window? (The certifier's query, stopping at
    /// the first doubt.)
    pub disjoint: DisjointQuery<'a>,
    /// A tube for `agent` from the start set `from` at time `t_start` to its
    /// target by its deadline, covering `[t_start, H]` (segment times
    /// absolute). (The synthesizer.)
    pub replan: Replanner<'a>,
    /// A whole new tube for `agent` from its start set that avoids the given
    /// boxes as well as the obstacles. (The synthesizer.)
    pub reroute: Rerouter<'a>,
    /// The space-time move, tried first in every hub turn when present
    /// (`None` for the paper's method).
    pub spacetime: Option<SpaceTimeMove<'a>>,
    /// The scenario clearance, when [`Services::conflicts`] is the
    /// certifier's geometric query: then only the candidate pairs of a
    /// broad phase (a BVH over every tube's segment boxes, grown by
    /// `r + c/2`) are asked, every other pair being apart box by box, as the
    /// certifier's own broad phase would find. `None`: every pair is asked
    /// (for queries that are not geometric, as in tests).
    pub broad_phase: Option<f64>,
}

/// The outcome: the final tubes and the log (the plan's `negotiation`).
#[derive(Debug, Clone)]
pub struct Outcome {
    /// One tube per agent, scenario order.
    pub tubes: Vec<Tube>,
    /// The log, with status and failure report.
    pub log: Negotiation,
}

impl Outcome {
    /// Negotiation resolved every conflict.
    pub fn resolved(&self) -> bool {
        self.log.status == NegotiationStatus::Resolved
    }
}

/// Runs Algorithm 1 with the real services: the certifier's pairwise query
/// ([`crate::check::pair_conflicts`]) and the synthesizer's redefinition from
/// a frozen box ([`crate::synth::synthesize_from`] with
/// [`StartSpec::Exactly`](crate::synth::StartSpec::Exactly) and rest at the
/// start).
pub fn negotiate_with_tubecert(
    scenario: &Scenario,
    initial: Vec<Tube>,
    synth_settings: &crate::synth::Settings,
    check_settings: &crate::check::Settings,
    settings: &Settings,
) -> Outcome {
    use crate::synth::{self, Request, StartSpec, World};
    let world = World::new(scenario);
    let clearance = scenario.clearance;
    let conflicts = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| -> Vec<(f64, f64)> {
        match crate::check::pair_conflicts_within(a, ra, b, rb, clearance, w, check_settings) {
            Ok(r) => r.conflicts.iter().map(|w| (w[0], w[1])).collect(),
            // Bad input cannot be certified: treat the whole window as a conflict.
            Err(_) => vec![(w[0], w[1])],
        }
    };
    let disjoint = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| -> bool {
        crate::check::pair_disjoint_within(a, ra, b, rb, clearance, w, check_settings)
            .unwrap_or(false)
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
    let swept = synth::spacetime::SweptCache::default();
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
        let moving = synth::spacetime::Moving::with_boxes_cached(
            scenario.dimension,
            &others,
            0.5 * agent.max_width,
            &held,
            Some(&swept),
        );
        let req = Request {
            agent,
            t_start: 0.0,
            start: StartSpec::Within(agent.start.clone()),
            rest_at_start: false,
            timed: Vec::new(),
        };
        synth::spacetime::synthesize_spacetime(&world, scenario, &req, &moving, synth_settings)
            .map(|(segments, _)| segments)
            .map_err(|cause| cause.to_string())
    };
    let services = Services {
        conflicts: &conflicts,
        disjoint: &disjoint,
        replan: &replan,
        reroute: &reroute,
        spacetime: (settings.method != Method::Paper).then_some(&spacetime as SpaceTimeMove),
        broad_phase: Some(clearance),
    };
    match settings.method {
        Method::Paper => negotiate(scenario, initial, &services, settings),
        Method::Prioritized => priority::prioritized(scenario, initial, &services, settings),
        Method::Degree => priority::by_degree(scenario, initial, &services, settings),
    }
}

/// Runs Algorithm 1 on the initial tubes (scenario order).
///
/// Each hub turn: find the collision interval; if there is one, try the
/// moves in order — freeze and redefine (the paper's move), then reroute
/// around the other tubes' sweep over the collision window (a hub that has
/// already been redefined twice tries the reroute first, which breaks
/// head-on ping-pong). If neither is possible the hub *waits*: the conflict
/// is left to the other agents' turns. A pass in which nobody changed while
/// conflicts remain is a stalemate.
pub fn negotiate(
    scenario: &Scenario,
    initial: Vec<Tube>,
    services: &Services,
    settings: &Settings,
) -> Outcome {
    let order = token_order(scenario, settings.order);
    let mut pairs = Pairs::new(scenario, services, settings.method == Method::Paper);
    negotiate_fresh(scenario, initial, &order, services, settings, &mut pairs)
}

/// [`negotiate_from`] the initial tubes (version 0, nothing logged yet,
/// passes numbered from 1) in the given token order.
pub(crate) fn negotiate_fresh(
    scenario: &Scenario,
    initial: Vec<Tube>,
    order: &[usize],
    services: &Services,
    settings: &Settings,
    pairs: &mut Pairs,
) -> Outcome {
    let n = initial.len();
    negotiate_from(
        scenario,
        initial,
        vec![0; n],
        Vec::new(),
        order,
        1,
        services,
        settings,
        pairs,
    )
}

/// Answers of the pairwise query by (agent, agent, version, version).
type PairMemo = std::collections::HashMap<(usize, usize, u32, u32), Vec<(f64, f64)>>;

/// The pairwise queries of one negotiation: which pairs to ask (the broad
/// phase, [`Services::broad_phase`]) and the answers kept per tube version.
pub(crate) struct Pairs<'s> {
    scenario: &'s Scenario,
    services: &'s Services<'s>,
    /// The paper's method: sequential, every query asked afresh (as
    /// published); otherwise answers are kept by version and fresh ones are
    /// asked in parallel, the yes/no query first.
    paper: bool,
    memo: PairMemo,
    /// The broad phase's BVH and the versions it was built for.
    broad: Option<(crate::synth::spacetime::Moving, Vec<u32>)>,
    /// Every tube's segment boxes, kept while the tube is unchanged.
    swept: crate::synth::spacetime::SweptCache,
}

impl<'s> Pairs<'s> {
    pub(crate) fn new(scenario: &'s Scenario, services: &'s Services<'s>, paper: bool) -> Self {
        Pairs {
            scenario,
            services,
            paper,
            memo: PairMemo::new(),
            broad: None,
            swept: Default::default(),
        }
    }

    /// The agents of `others` (not `i`) that the broad phase cannot rule out
    /// for agent `i` (all of them without a broad phase).
    fn candidates(
        &mut self,
        tubes: &[Tube],
        versions: &[u32],
        i: usize,
        others: &[usize],
    ) -> Vec<usize> {
        let others = others.iter().copied().filter(|&j| j != i);
        let Some(clearance) = self.services.broad_phase else {
            return others.collect();
        };
        let half = |j: usize| self.scenario.agents[j].radius + 0.5 * clearance;
        if self.broad.as_ref().is_none_or(|(_, v)| v != versions) {
            let list: Vec<(&Tube, f64)> = tubes
                .iter()
                .enumerate()
                .map(|(j, t)| (t, half(j)))
                .collect();
            let moving = crate::synth::spacetime::Moving::with_boxes_cached(
                self.scenario.dimension,
                &list,
                0.0,
                &[],
                Some(&self.swept),
            );
            self.broad = Some((moving, versions.to_vec()));
        }
        let (moving, _) = self.broad.as_ref().expect("built above");
        let near = moving.owners_meeting(&tubes[i], half(i));
        others.filter(|j| near.binary_search(j).is_ok()).collect()
    }

    /// Conflict windows of agent `i`'s tube with each agent of `others`
    /// (non-empty ones only, in the order of `others`): everything outside
    /// them is certified disjoint by the certifier's query (or apart in the
    /// broad phase).
    pub(crate) fn windows(
        &mut self,
        tubes: &[Tube],
        versions: &[u32],
        i: usize,
        others: &[usize],
    ) -> Vec<(usize, Vec<(f64, f64)>)> {
        use rayon::prelude::*;
        let candidates = self.candidates(tubes, versions, i, others);
        let (scenario, services) = (self.scenario, self.services);
        let r = |j: usize| scenario.agents[j].radius;
        let whole = [0.0, scenario.horizon];
        let query = |j: usize| (services.conflicts)(&tubes[i], r(i), &tubes[j], r(j), whole);
        if self.paper {
            return candidates
                .into_iter()
                .map(|j| (j, query(j)))
                .filter(|(_, w)| !w.is_empty())
                .collect();
        }
        // A pair whose two tubes have not changed since it was asked (in
        // either order: outside its windows the pair is certified disjoint,
        // whichever tube came first) keeps its answer.
        let key = |j: usize| {
            let (a, b) = (i.min(j), i.max(j));
            (a, b, versions[a], versions[b])
        };
        let fresh: Vec<(usize, Vec<(f64, f64)>)> = candidates
            .par_iter()
            .filter(|&&j| !self.memo.contains_key(&key(j)))
            .map(|&j| {
                if (services.disjoint)(&tubes[i], r(i), &tubes[j], r(j), whole) {
                    (j, Vec::new())
                } else {
                    (j, query(j))
                }
            })
            .collect();
        for (j, w) in fresh {
            self.memo.insert(key(j), w);
        }
        candidates
            .into_iter()
            .map(|j| (j, self.memo[&key(j)].clone()))
            .filter(|(_, w)| !w.is_empty())
            .collect()
    }
}

/// [`negotiate`] from given tube versions, after the rounds already logged,
/// with an explicit token order and numbering passes from `first`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn negotiate_from(
    scenario: &Scenario,
    initial: Vec<Tube>,
    mut versions: Vec<u32>,
    mut rounds: Vec<Round>,
    order: &[usize],
    first: u32,
    services: &Services,
    settings: &Settings,
    pairs: &mut Pairs,
) -> Outcome {
    let n = initial.len();
    let mut tubes = initial;
    let mut seen: HashSet<Vec<u64>> = HashSet::new();
    seen.insert(fingerprint(&tubes));
    let all: Vec<usize> = (0..n).collect();
    let name = |i: usize| scenario.agents[i].name.clone();
    let order_name = match settings.method {
        Method::Paper => settings.order.name(),
        m => m.name(),
    };
    let log = |rounds: Vec<Round>, status, failure| Negotiation {
        status,
        order: order_name.to_string(),
        rounds,
        failure,
    };

    for iteration in first..first + settings.max_iterations {
        let mut updated = false;
        // The first unresolved conflict of this pass: (agents, window, cause).
        let mut stuck: Option<Failure> = None;
        for &i in order {
            let uploaded: Vec<TubeVersion> = (0..n)
                .filter(|&j| j != i)
                .map(|j| TubeVersion {
                    agent: name(j),
                    version: versions[j],
                })
                .collect();
            // Collision interval: the first connected part of the union of
            // every window not certified disjoint (see `first_conflict`).
            let per_agent = pairs.windows(&tubes, &versions, i, &all);
            let (window, with) = match first_conflict(&per_agent) {
                Some((w, with)) => (Some(w), with),
                None => (None, Vec::new()),
            };
            let mut round = Round {
                iteration,
                hub: name(i),
                uploaded,
                collision: None,
                updated: TubeVersion {
                    agent: name(i),
                    version: versions[i],
                },
                t_freeze: None,
                action: None,
            };
            let Some((t_lo, t_hi)) = window else {
                rounds.push(round);
                continue;
            };
            round.collision = Some(Collision {
                with: with.iter().map(|&j| name(j)).collect(),
                t_lo,
                t_hi,
            });
            let reroute_first = versions[i] >= 2;
            let mut causes = Vec::new();
            let mut result: Option<(Tube, &'static str, Option<f64>)> = None;
            let mut attempts: Vec<u8> = Vec::new();
            if services.spacetime.is_some() {
                attempts.push(2);
            }
            attempts.extend(if reroute_first { [1, 0] } else { [0, 1] });
            for attempt in attempts {
                let r = match attempt {
                    0 => freeze_move(
                        scenario, &tubes, i, &with, &all, t_lo, t_hi, services, settings,
                    )
                    .map(|(t, t_f)| (t, "freeze", Some(t_f))),
                    1 => reroute_move(scenario, &tubes, i, &with, t_lo, t_hi, services)
                        .map(|t| (t, "reroute", None)),
                    _ => priority::spacetime_move(scenario, &tubes, i, services)
                        .map(|t| (t, "spacetime", None)),
                };
                match r {
                    Ok(x) => {
                        result = Some(x);
                        break;
                    }
                    Err(c) => causes.push(c),
                }
            }
            match result {
                Some((tube, action, t_f)) => {
                    tubes[i] = tube;
                    versions[i] += 1;
                    updated = true;
                    round.updated.version = versions[i];
                    round.t_freeze = t_f;
                    round.action = Some(action.to_string());
                }
                None => {
                    round.action = Some("wait".to_string());
                    if stuck.is_none() {
                        let mut agents = vec![name(i)];
                        agents.extend(with.iter().map(|&j| name(j)));
                        stuck = Some(Failure {
                            agents,
                            window: [t_lo, t_hi],
                            cause: causes.join("; "),
                        });
                    }
                }
            }
            rounds.push(round);
        }
        if !updated {
            return match stuck {
                None => Outcome {
                    tubes,
                    log: log(rounds, NegotiationStatus::Resolved, None),
                },
                Some(mut f) => {
                    f.cause = format!(
                        "stalemate: no agent can resolve its conflicts ({})",
                        f.cause
                    );
                    Outcome {
                        tubes,
                        log: log(rounds, NegotiationStatus::Failed, Some(f)),
                    }
                }
            };
        }
        if !seen.insert(fingerprint(&tubes)) {
            let f = stuck.unwrap_or(Failure {
                agents: Vec::new(),
                window: [0.0, scenario.horizon],
                cause: String::new(),
            });
            return Outcome {
                tubes,
                log: log(
                    rounds,
                    NegotiationStatus::Failed,
                    Some(Failure {
                        cause: "stalemate: the tubes returned to an earlier state (negotiation would cycle)".into(),
                        ..f
                    }),
                ),
            };
        }
    }
    let last = rounds.iter().rev().find(|r| r.collision.is_some());
    let failure = Failure {
        agents: last
            .map(|r| {
                let mut a = vec![r.hub.clone()];
                a.extend(r.collision.iter().flat_map(|c| c.with.iter().cloned()));
                a
            })
            .unwrap_or_default(),
        window: last
            .and_then(|r| r.collision.as_ref().map(|c| [c.t_lo, c.t_hi]))
            .unwrap_or([0.0, scenario.horizon]),
        cause: format!(
            "round limit: conflicts remain after {} iterations",
            first + settings.max_iterations - 1
        ),
    };
    Outcome {
        tubes,
        log: log(rounds, NegotiationStatus::Failed, Some(failure)),
    }
}

/// The paper's move: freeze at `t_f = t_lo − δ` and redefine from the frozen
/// box at `t_hi`. The frozen box must be certified clear of the tubes of
/// `others` (every other agent in Algorithm 1; the planned ones in the
/// prioritized pass) over `[t_f, t_hi]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn freeze_move(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    with: &[usize],
    others: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
    settings: &Settings,
) -> Result<(Tube, f64), String> {
    let agent = &scenario.agents[i];
    if t_hi >= agent.deadline {
        return Err(format!(
            "{} would have to wait until t = {t_hi} s, past its deadline {} s",
            agent.name, agent.deadline
        ));
    }
    // An agent that has arrived stays: waiting for it cannot end the conflict.
    if let Some(&j) = with.iter().find(|&&j| parked_from(&tubes[j], t_lo)) {
        return Err(format!(
            "{} stays at its target from before t = {t_lo} s on, across {}'s route: waiting cannot help",
            scenario.agents[j].name, agent.name
        ));
    }
    let (t_f, head, frozen) =
        choose_freeze(scenario, tubes, i, others, t_lo, t_hi, services, settings)
        .map_err(|broken| match broken {
            Some((k, w)) => format!(
                "every freeze of {} before t = {t_lo} s held until t = {t_hi} s would break its window {k} [{}, {}] s",
                agent.name, w[0], w[1]
            ),
            None => format!(
                "no box of {}'s tube before t = {t_lo} s stays clear of the others until t = {t_hi} s",
                agent.name
            ),
        })?;
    let redefined = (services.replan)(i, &frozen, t_hi).map_err(|cause| {
        format!(
            "cannot redefine {} from the frozen box at t = {t_hi} s: {cause}",
            agent.name
        )
    })?;
    let tube = splice(tubes[i].agent(), head, t_f, &frozen, t_hi, redefined)?;
    Ok((tube, t_f))
}

/// The reroute move: a new tube from the start, avoiding (as static boxes)
/// the other tubes' sweep around the collision window. The window is widened
/// (`[t_lo − Δ, t_hi + Δ]`, `Δ` from the horizon down to 0) as far as the swept
/// boxes leave the hub's start and target free, so that the new route keeps
/// well away from the other agents' paths (a head-on swap then passes the
/// obstacle on the other side).
fn reroute_move(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    with: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
) -> Result<Tube, String> {
    let agent = &scenario.agents[i];
    let pad = agent.radius + scenario.clearance;
    let grow = |b: &Aabb, r: f64| Aabb {
        lo: b.lo.iter().map(|x| x - r).collect(),
        hi: b.hi.iter().map(|x| x + r).collect(),
    };
    let start = grow(&agent.start, pad);
    let target = grow(&agent.target, pad);
    let mut delta = scenario.horizon;
    let mut tried = 0;
    while tried < 12 {
        tried += 1;
        let boxes: Vec<Aabb> = with
            .iter()
            .map(|&j| {
                let r = scenario.agents[j].radius;
                grow(
                    &swept(
                        &tubes[j],
                        (t_lo - delta).max(0.0),
                        (t_hi + delta).min(scenario.horizon),
                    ),
                    r,
                )
            })
            .collect();
        let free = boxes
            .iter()
            .all(|b| !b.intersects(&start) && !b.intersects(&target));
        if free {
            if let Ok(segs) = (services.reroute)(i, &boxes) {
                return Tube::new(agent.name.clone(), segs)
                    .map_err(|e| format!("rerouted tube is malformed: {e}"));
            }
        }
        if delta == 0.0 {
            break;
        }
        delta = if delta < 1e-3 * scenario.horizon {
            0.0
        } else {
            delta / 2.0
        };
    }
    Err(format!(
        "no route for {} around the others' sweep over [{t_lo}, {t_hi}] s",
        agent.name
    ))
}

/// The tube holds one constant box over `[t, H]` (its agent has arrived).
fn parked_from(tube: &Tube, t: f64) -> bool {
    let segs = &tube.segments()[tube.segment_index(t)..];
    let first = &segs[0];
    let constant = |s: &Segment| {
        (0..s.dim()).all(|k| {
            let same = |c: &[f64], v: f64| c.iter().all(|&x| x == v);
            same(s.lower_coeffs(k), first.lower_coeffs(k)[0])
                && same(s.upper_coeffs(k), first.upper_coeffs(k)[0])
        })
    };
    segs.iter().all(constant)
}

/// Hull of a tube's boxes sampled over `[t0, t1]` (untrusted; a hint for
/// routing, which the checker re-verifies).
fn swept(tube: &Tube, t0: f64, t1: f64) -> Aabb {
    let (mut lo, mut hi) = tube.eval(t0);
    let steps = 64;
    for s in 1..=steps {
        let t = t0 + (t1 - t0) * s as f64 / steps as f64;
        let (l, h) = tube.eval(t);
        for k in 0..lo.len() {
            lo[k] = lo[k].min(l[k]);
            hi[k] = hi[k].max(h[k]);
        }
    }
    Aabb { lo, hi }
}

/// The hub's collision interval: the first connected part `[t_lo, t_hi]` of
/// the union of its conflict windows with every other agent, and the agents
/// whose windows meet it. (The paper takes the hull of *all* conflicts; a hub
/// with several separate conflicts would then wait through all of them at
/// once, often past its deadline. Later conflicts are resolved in later turns,
/// and every pair is re-checked every pass, so nothing is lost.)
pub(crate) fn first_conflict(
    per_agent: &[(usize, Vec<(f64, f64)>)],
) -> Option<((f64, f64), Vec<usize>)> {
    let mut all: Vec<(f64, f64)> = per_agent
        .iter()
        .flat_map(|(_, w)| w.iter().copied())
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    let (mut lo, mut hi) = *all.first()?;
    for &(a, b) in &all[1..] {
        if a > hi {
            break;
        }
        hi = hi.max(b);
    }
    let with = per_agent
        .iter()
        .filter(|(_, w)| w.iter().any(|&(a, b)| a <= hi && b >= lo))
        .map(|(j, _)| *j)
        .collect();
    lo = lo.max(0.0);
    Some(((lo, hi), with))
}

/// The agents in token order.
fn token_order(scenario: &Scenario, order: Order) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..scenario.agents.len()).collect();
    if order == Order::Priority {
        // Stable sort: ties keep scenario order.
        idx.sort_by_key(|&i| std::cmp::Reverse(scenario.agents[i].priority));
    }
    idx
}

/// The smallest `δ` of the geometric sequence whose frozen box `R_i(t_lo − δ)`
/// is certified disjoint from the tubes of `others` (`i` is skipped) over
/// `[t_f, t_hi]` and
/// breaks none of the agent's windows (a freeze holds `B` over `[t_f, t_hi]`:
/// a window meeting that interval must contain `B`, and the redefined tube
/// must still make every later window). `Err` carries the last window that
/// ruled a candidate out, if any.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn choose_freeze(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    others: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
    settings: &Settings,
) -> Result<(f64, Vec<Segment>, Aabb), Option<(usize, [f64; 2])>> {
    let agent = &scenario.agents[i];
    let mut broken = None;
    let mut delta = settings.delta0_fraction * scenario.horizon;
    let mut candidates = Vec::new();
    while t_lo - delta > 0.0 {
        candidates.push(t_lo - delta);
        delta *= settings.delta_growth;
    }
    candidates.push(0.0);
    for t_f in candidates {
        let Some((head, frozen)) = cut(&tubes[i], t_f) else {
            continue;
        };
        if frozen.lo.iter().zip(&frozen.hi).any(|(a, b)| a >= b) {
            continue;
        }
        if let Some(w) = crate::synth::mission::window_broken_by_hold(agent, &frozen, t_f, t_hi) {
            broken = Some(w);
            continue;
        }
        // A probe tube that holds the frozen box; it is queried over
        // [t_f, t_hi] only.
        let Ok(probe) = Tube::new(
            tubes[i].agent(),
            vec![constant_segment(0.0, scenario.horizon, &frozen)],
        ) else {
            continue;
        };
        let clear = others.iter().copied().filter(|&j| j != i).all(|j| {
            (services.disjoint)(
                &probe,
                scenario.agents[i].radius,
                &tubes[j],
                scenario.agents[j].radius,
                [t_f, t_hi],
            )
        });
        if clear {
            return Ok((t_f, head, frozen));
        }
    }
    Err(broken)
}

/// The tube cut at `t_f`: the head on `[0, t_f]` and the frozen box
/// `B = R(t_f)`, bit-equal to the head's end ([`crate::synth::freeze`]);
/// at `t_f = 0` the head is empty and `B = R(0)`.
fn cut(tube: &Tube, t_f: f64) -> Option<(Vec<Segment>, Aabb)> {
    if t_f == 0.0 {
        let s = &tube.segments()[0];
        let d = s.dim();
        let b = Aabb {
            lo: (0..d).map(|k| s.lower_coeffs(k)[0]).collect(),
            hi: (0..d).map(|k| s.upper_coeffs(k)[0]).collect(),
        };
        return Some((Vec::new(), b));
    }
    crate::synth::freeze(tube, t_f)
}

/// A degree-0 segment holding `b` over `[t0, t1]`.
fn constant_segment(t0: f64, t1: f64, b: &Aabb) -> Segment {
    Segment::new(
        t0,
        t1,
        b.lo.iter().map(|&x| vec![x]).collect(),
        b.hi.iter().map(|&x| vec![x]).collect(),
    )
    .expect("a finite box over t0 < t1 is a valid segment")
}

/// The head of `R_i` on `[0, t_f]` (ending exactly in the frozen box
/// `B = R_i(t_f)`), then a linear move from `B` to the redefined tube's first
/// box over `[t_f, t_hi]`, then the redefined tube. Joins are exact: the
/// bridge copies the shared values.
fn splice(
    agent: &str,
    head: Vec<Segment>,
    t_f: f64,
    frozen: &Aabb,
    t_hi: f64,
    redefined: Vec<Segment>,
) -> Result<Tube, String> {
    let dim = frozen.lo.len();
    let mut segs = head;
    let first = redefined
        .first()
        .ok_or("the synthesizer returned no segment")?;
    if first.t0() != t_hi {
        return Err(format!(
            "the redefined tube starts at {} instead of {t_hi}",
            first.t0()
        ));
    }
    // Bridge from B to the redefined tube's first box (which lies inside B).
    let lower: Vec<Vec<f64>> = (0..dim)
        .map(|k| vec![frozen.lo[k], first.lower_coeffs(k)[0]])
        .collect();
    let upper: Vec<Vec<f64>> = (0..dim)
        .map(|k| vec![frozen.hi[k], first.upper_coeffs(k)[0]])
        .collect();
    segs.push(Segment::new(t_f, t_hi, lower, upper).map_err(|e| e.to_string())?);
    segs.extend(redefined);
    Tube::new(agent, segs).map_err(|e| format!("spliced tube is malformed: {e}"))
}

/// Bit pattern of every coefficient and breakpoint: equal fingerprints mean
/// equal tubes (used to detect cycles).
fn fingerprint(tubes: &[Tube]) -> Vec<u64> {
    let mut h = Vec::new();
    for t in tubes {
        h.push(t.segments().len() as u64);
        for s in t.segments() {
            h.push(s.t0().to_bits());
            for k in 0..s.dim() {
                h.extend(s.lower_coeffs(k).iter().map(|x| x.to_bits()));
                h.extend(s.upper_coeffs(k).iter().map(|x| x.to_bits()));
            }
        }
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{self, Syntax};

    #[test]
    fn collision_interval_is_the_first_connected_conflict() {
        // Agent 1 conflicts over [1, 2] and [5, 6]; agent 2 over [1.5, 3];
        // agent 3 only later, over [5.5, 7]: the hub first waits for [1, 3]
        // with agents 1 and 2, not through [1, 7] with everyone.
        let per_agent = vec![
            (1, vec![(1.0, 2.0), (5.0, 6.0)]),
            (2, vec![(1.5, 3.0)]),
            (3, vec![(5.5, 7.0)]),
        ];
        let (w, with) = first_conflict(&per_agent).unwrap();
        assert_eq!(w, (1.0, 3.0));
        assert_eq!(with, vec![1, 2]);
        assert!(first_conflict(&[]).is_none());
    }

    /// Two agents on crossing straight lines through (5, 5) at t = 50 s.
    fn crossing() -> Scenario {
        let text = r#"
format = "tubecert-scenario/v1"
name = "cross"
dimension = 2
arena = { lo = [0.0, 0.0], hi = [10.0, 10.0] }
[defaults]
deadline = 100.0
min_width = 0.1
max_width = 0.5
dynamics = { model = "single_integrator" }
[[agents]]
name = "a"
start = { lo = [0.75, 4.75], hi = [1.25, 5.25] }
target = { lo = [8.75, 4.75], hi = [9.25, 5.25] }
[[agents]]
name = "b"
start = { lo = [4.75, 0.75], hi = [5.25, 1.25] }
target = { lo = [4.75, 8.75], hi = [5.25, 9.25] }
"#;
        scenario::from_str(text, Syntax::Toml).unwrap()
    }

    /// A straight tube from box `from` at `t0` to the centre of `to` by `t1`,
    /// then constant until `h` (test replanner).
    fn line(from: &Aabb, to: &Aabb, t0: f64, t1: f64, h: f64) -> Vec<Segment> {
        let half: Vec<f64> = from.size().iter().map(|s| 0.4 * s).collect();
        let end_c = to.center();
        let lo_end: Vec<f64> = end_c
            .iter()
            .zip(&half)
            .map(|(c, w)| c - w.min(0.2))
            .collect();
        let hi_end: Vec<f64> = end_c
            .iter()
            .zip(&half)
            .map(|(c, w)| c + w.min(0.2))
            .collect();
        let start = from.clone();
        let mut v = vec![Segment::new(
            t0,
            t1,
            (0..2).map(|k| vec![start.lo[k], lo_end[k]]).collect(),
            (0..2).map(|k| vec![start.hi[k], hi_end[k]]).collect(),
        )
        .unwrap()];
        if t1 < h {
            v.push(
                Segment::new(
                    t1,
                    h,
                    lo_end.iter().map(|&x| vec![x]).collect(),
                    hi_end.iter().map(|&x| vec![x]).collect(),
                )
                .unwrap(),
            );
        }
        v
    }

    /// Test oracle: dense sampling (adequate for these slow, wide tubes; the
    /// real service is the certifier's continuous-time query).
    fn sampled_conflicts(a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]) -> Vec<(f64, f64)> {
        let h = a.horizon();
        let n = 20_000;
        let mut out: Vec<(f64, f64)> = Vec::new();
        for s in 0..=n {
            let t = h * s as f64 / n as f64;
            if t < w[0] || t > w[1] {
                continue;
            }
            let (al, ah) = a.eval(t);
            let (bl, bh) = b.eval(t);
            let hit = (0..al.len()).all(|k| al[k] - ra <= bh[k] + rb && bl[k] - rb <= ah[k] + ra);
            if hit {
                let dt = h / n as f64;
                match out.last_mut() {
                    Some(w) if t - w.1 <= 1.5 * dt => w.1 = t + dt,
                    _ => out.push(((t - dt).max(0.0), t + dt)),
                }
            }
        }
        out
    }

    fn initial(s: &Scenario) -> Vec<Tube> {
        s.agents
            .iter()
            .map(|a| {
                Tube::new(
                    &a.name,
                    line(&a.start, &a.target, 0.0, a.deadline, s.horizon),
                )
                .unwrap()
            })
            .collect()
    }

    #[test]
    fn crossing_pair_is_resolved_by_a_continuous_freeze() {
        let s = crossing();
        let replan = |i: usize, from: &Aabb, t: f64| -> Result<Vec<Segment>, String> {
            let a = &s.agents[i];
            if t >= a.deadline {
                return Err("no time left".into());
            }
            Ok(line(from, &a.target, t, a.deadline, s.horizon))
        };
        let reroute = |_: usize, _: &[Aabb]| -> Result<Vec<Segment>, String> {
            Err("no reroute in this test".into())
        };
        let sampled_disjoint = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| {
            sampled_conflicts(a, ra, b, rb, w).is_empty()
        };
        let services = Services {
            conflicts: &sampled_conflicts,
            disjoint: &sampled_disjoint,
            replan: &replan,
            reroute: &reroute,
            spacetime: None,
            broad_phase: None,
        };
        let out = negotiate(&s, initial(&s), &services, &Settings::default());
        assert!(out.resolved(), "{:?}", out.log.failure);
        // The first hub met the other around t = 50 s and froze before it.
        let r = &out.log.rounds[0];
        let c = r.collision.as_ref().expect("a collision in round 1");
        assert!(
            c.t_lo > 30.0 && c.t_lo < 50.0 && c.t_hi > 50.0 && c.t_hi < 70.0,
            "{c:?}"
        );
        let t_f = r.t_freeze.expect("froze");
        assert!(t_f < c.t_lo);
        assert_eq!(r.updated.version, 1);
        // No conflicts remain, and the spliced tube has exact joins.
        assert!(sampled_conflicts(&out.tubes[0], 0.0, &out.tubes[1], 0.0, [0.0, 100.0]).is_empty());
        for t in &out.tubes {
            for w in t.segments().windows(2) {
                for k in 0..2 {
                    assert_eq!(w[0].lower_coeffs(k).last(), w[1].lower_coeffs(k).first());
                    assert_eq!(w[0].upper_coeffs(k).last(), w[1].upper_coeffs(k).first());
                }
            }
        }
    }

    #[test]
    fn collision_lasting_past_the_deadline_is_a_stalemate() {
        // b's target lies on a's straight route: once b has arrived it stays
        // there, so a would have to wait past its deadline.
        let mut s = crossing();
        s.agents[1].target = Aabb {
            lo: vec![4.75, 4.75],
            hi: vec![5.25, 5.25],
        };
        s.agents[1].deadline = 20.0;
        let tubes = initial(&s);
        let replan = |i: usize, from: &Aabb, t: f64| -> Result<Vec<Segment>, String> {
            Ok(line(
                from,
                &s.agents[i].target,
                t,
                s.agents[i].deadline,
                s.horizon,
            ))
        };
        let reroute = |_: usize, _: &[Aabb]| -> Result<Vec<Segment>, String> {
            Err("no reroute in this test".into())
        };
        let sampled_disjoint = |a: &Tube, ra: f64, b: &Tube, rb: f64, w: [f64; 2]| {
            sampled_conflicts(a, ra, b, rb, w).is_empty()
        };
        let services = Services {
            conflicts: &sampled_conflicts,
            disjoint: &sampled_disjoint,
            replan: &replan,
            reroute: &reroute,
            spacetime: None,
            broad_phase: None,
        };
        let out = negotiate(&s, tubes, &services, &Settings::default());
        assert!(!out.resolved());
        let f = out.log.failure.expect("a failure report");
        assert!(f.cause.contains("stalemate"), "{}", f.cause);
        assert!(f.cause.contains("waiting cannot help"), "{}", f.cause);
        assert!(f.agents.contains(&"a".to_string()) && f.agents.contains(&"b".to_string()));
        // The window is where the arrived agent b is met after its deadline.
        assert!(
            f.window[0] < f.window[1] && f.window[1] > s.agents[1].deadline,
            "{f:?}"
        );
    }
}
