//! UNTRUSTED. Negotiation: tubes for a team, free of collisions between
//! agents — the paper's Algorithm 1 (token passing, freeze and redefine)
//! with the two fixes of docs/design.md §5, and in front of it prioritized
//! planning in space-time.
//!
//! - **Methods** ([`Method`]): the default `prioritized` plans the agents
//!   one after the other in space-time around those planned before, then
//!   repairs what is left with Algorithm 1 whose hub turns try the
//!   space-time move first; `degree` runs Algorithm 1 with the space-time
//!   move in conflict-degree token order; `paper` runs Algorithm 1 exactly
//!   as published (with the two fixes).
//! - **Earliest arrival** ([`earliest`]): when every agent has an input
//!   bound (a speed to be early at) and no mission, `prioritized` flies
//!   every agent's safe-interval route at the wall-speed limit
//!   ([`crate::synth::route_tube`]); an agent that finds no route around
//!   those before it is moved before the agents that block it and the
//!   agents from there on are planned again (priorities found by conflict),
//!   and a portfolio of token orders runs on all cores. Otherwise (and with
//!   [`crate::synth::Arrival::Prescribed`]) the prioritized pass of
//!   [`priority`] runs, with tubes that arrive by the deadline.
//! - **Algorithm 1** ([`algorithm1`]): the hub agent `i` asks the
//!   certifier's pairwise query which time windows of its tube are not
//!   certified disjoint from each other tube — continuous time, never
//!   sampling ([`pairs`]) — and resolves the first connected conflict with
//!   one of its moves ([`moves`]): freeze at `t_f = t_lo − δ` and redefine
//!   from the frozen box (**fix 1**: the switch is at `t_f` itself, so the
//!   tube is continuous; **fix 2**: the frozen box is checked, not
//!   assumed), reroute around the others' sweep, or the space-time move.
//!   Rounds are bounded and repeated states detected, so a stalemate ends
//!   with a report instead of a hang.
//! - **Budget** ([`Settings::stop_at`]): every method stops at the time
//!   limit with the best plan found, marked
//!   [`NegotiationStatus::Unresolved`], naming the agents still in
//!   conflict (the check of what is left ends at [`Settings::finish_by`];
//!   pairs it has not reached count as in conflict); [`Services::progress`]
//!   hears how far it got.
//!
//! Nothing here is a proof: a resolved negotiation only *proposes* a plan; the
//! plan is certified (or not) by `check` like any other (`proofs/negotiation.md`).
//!
//! The services negotiation needs are parameters ([`Services`]), so the
//! algorithms are written once and tested with the real certifier query and
//! synthesizer ([`services`]) as well as with test doubles.

use std::time::Instant;

pub mod algorithm1;
mod crowd;
pub mod earliest;
pub mod moves;
pub mod pairs;
pub mod priority;
pub mod repair;
pub mod services;

/// What a resolved negotiation guarantees, why it terminates, and the two
/// gaps in the paper's argument that the fixes close.
#[doc = include_str!("../../proofs/negotiation.md")]
pub mod proof {}

use crate::plan::{Negotiation, NegotiationStatus, Round, TubeVersion};
use crate::scenario::{Aabb, Scenario};
use crate::tube::{Segment, Tube};

pub use algorithm1::negotiate;
pub use services::negotiate_with_progress;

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
    /// Stop at this instant with the best plan found (status
    /// [`NegotiationStatus::Unresolved`] if conflicts are left); `None`: no
    /// limit.
    pub stop_at: Option<Instant>,
    /// The conflict check of a plan stopped by [`Settings::stop_at`] ends
    /// here: the pairs it has not checked by then count as in conflict (not
    /// certified). `None`: it checks every pair.
    pub finish_by: Option<Instant>,
    /// Token orders the earliest-arrival planner may try ([`earliest`]):
    /// the token order, then deterministic shuffles of it.
    pub variants: usize,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            method: Method::default(),
            order: Order::Sequential,
            max_iterations: 20,
            delta0_fraction: 1.0 / 2000.0,
            delta_growth: 2.0,
            stop_at: None,
            finish_by: None,
            variants: 8,
        }
    }
}

impl Settings {
    /// Past the time limit?
    pub fn out_of_time(&self) -> bool {
        self.stop_at.is_some_and(|t| Instant::now() >= t)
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

/// Why the earliest-arrival route of an agent failed: the cause in words and
/// the agents (indices into the scenario) whose tubes block the route the
/// agent would fly alone.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteFailure {
    /// Why, in words.
    pub cause: String,
    /// Agents among those avoided whose tubes meet the agent's own route.
    pub blockers: Vec<usize>,
}

/// The synthesizer's earliest-arrival route: agent index, the agents whose
/// tubes it must avoid, the agents not planned yet (whose start sets early
/// on it keeps clear of, as a courtesy it drops when no route keeps it), and
/// every current tube, and whether a crowded team's route also keeps clear
/// of the not-planned agents' target sets late on (*target holds*, the same
/// courtesy); a whole new tube from the agent's start set flown at the
/// wall-speed limit.
pub type RouteMove<'a> = &'a (dyn Fn(usize, &[usize], &[usize], &[Tube], bool) -> Result<Vec<Segment>, RouteFailure>
         + Sync);

/// The whole crowded or dense team planned at once on a lattice
/// ([`crate::synth::crowd::crowd_tubes`]): every agent's route tube in
/// scenario order, or why there is none; its search is cut short when the
/// argument says that the plan is only compared with a complete plan
/// (asked once, it may wait until that is known). It is never cancelled:
/// it is taken, or compared (proofs/negotiation.md).
pub type LatticePlan<'a> =
    &'a (dyn Fn(&(dyn Fn() -> bool + Sync)) -> Result<Vec<Vec<Segment>>, String> + Sync);

/// How far a negotiation got (for progress lines and bars).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    /// Agents with a tube planned around the others so far.
    pub placed: usize,
    /// Agents in the team.
    pub agents: usize,
    /// Agents not planned yet or still in conflict.
    pub conflicts: usize,
    /// Which stage: `"prioritized"`, `"repair"`.
    pub stage: &'static str,
}

/// Hears progress ([`Progress`]); called from the negotiating thread.
pub type ProgressSink<'a> = &'a (dyn Fn(&Progress) + Sync);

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
    /// The earliest-arrival route ([`earliest`]); `None` when the team
    /// cannot be planned for earliest arrival (an agent without an input
    /// bound, a mission, or prescribed arrival asked for).
    pub route: Option<RouteMove<'a>>,
    /// The scenario clearance, when [`Services::conflicts`] is the
    /// certifier's geometric query: then only the candidate pairs of a
    /// broad phase (a BVH over every tube's segment boxes, grown by
    /// `r + c/2`) are asked, every other pair being apart box by box, as the
    /// certifier's own broad phase would find. `None`: every pair is asked
    /// (for queries that are not geometric, as in tests).
    pub broad_phase: Option<f64>,
    /// The team is crowded ([`crate::synth::parking::crowded`]; only for
    /// earliest arrival): its route search flies the narrowest tubes, and
    /// the portfolio adds parked orders ([`earliest::portfolio`]).
    pub crowded: bool,
    /// A crowded or dense team's lattice plan
    /// ([`crate::synth::parking::Crowding`]; [`earliest`] builds it beside
    /// the first order of its portfolio and takes it when that order meets
    /// an agent its route search cannot place, or leaves agents unplaced,
    /// or places everyone with a later sum of arrivals); `None` for other
    /// teams.
    pub lattice: Option<LatticePlan<'a>>,
    /// Hears progress.
    pub progress: Option<ProgressSink<'a>>,
}

impl Services<'_> {
    /// Tells the progress sink, if any.
    pub(crate) fn tell(&self, p: Progress) {
        if let Some(f) = self.progress {
            f(&p);
        }
    }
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

/// A round of the negotiation log: `hub` at pass `iteration`, planned
/// around the tubes of `uploaded`, each at its version; no collision, freeze
/// or action recorded yet.
pub(crate) fn round_of(
    scenario: &Scenario,
    iteration: u32,
    hub: usize,
    uploaded: impl IntoIterator<Item = usize>,
    versions: &[u32],
) -> Round {
    let version = |j: usize| TubeVersion {
        agent: scenario.agents[j].name.clone(),
        version: versions[j],
    };
    Round {
        iteration,
        hub: scenario.agents[hub].name.clone(),
        uploaded: uploaded.into_iter().map(version).collect(),
        collision: None,
        updated: version(hub),
        t_freeze: None,
        action: None,
    }
}

/// The agents in token order.
pub(crate) fn token_order(scenario: &Scenario, order: Order) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..scenario.agents.len()).collect();
    if order == Order::Priority {
        // Stable sort: ties keep scenario order.
        idx.sort_by_key(|&i| std::cmp::Reverse(scenario.agents[i].priority));
    }
    idx
}
