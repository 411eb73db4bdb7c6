//! TRUSTED. The certifier: obligations of docs/design.md §3.3 proved by interval
//! branch-and-bound over time, with witnesses and counterexamples.
//!
//! Users: `tubecert check` (the CLI), certificate issuing and `verify` (which
//! re-checks witnesses with [`verify_witness`]), and negotiation, through the
//! pairwise query [`pair_conflicts`]. This module never imports the producers
//! (synthesis, negotiation, falsification, reports); the only untrusted code
//! it calls are the floating-point searches of [`crate::geometry`] that
//! *propose* separating hyperplanes and barycentric weights, which the
//! interval kernel then verifies.
//!
//! Every obligation gets a [`Verdict`] — an answer, not an error:
//! `Certified(witness)`, `Refuted(counterexample)` or `Inconclusive(window)`.
//! `Err` is only for bad input ([`CheckError`]).
//!
//! | id | claim | window |
//! |---|---|---|
//! | `wellformed/<a>` | exact C⁰ joins, `γ_U − γ_L ≥ w_min` | `[0, H]` |
//! | `start/<a>` | `R(0) ⊆ S` | `t = 0` |
//! | `reach-stay/<a>` | `R(t) ⊆ T` | `[t_p, H]` |
//! | `arena/<a>` | `R(t) ⊕ r ⊆ X` | `[0, H]` |
//! | `max-width/<a>` | `γ_U − γ_L ≤ w_max` in every dimension (only with `check_max_width`) | `[0, H]` |
//! | `window/<a>/<k>` | `R(t) ⊆ W_k` (the agent's `k`-th window, 0-based) | `[from_k, to_k]` |
//! | `obstacle/<a>/<o>` | box, ball: `dist₂(R(t), O) > r + c`; convex hull: `(R(t) ⊕ (r + c)) ∩ O = ∅` | `[0, H]`, or the obstacle's `active` interval |
//! | `pairs/broad` | every pair that is not a candidate of the piece sweep satisfies the `pair` claim (one record, witness `sweep`; [`bulk`]) | `[0, H]` |
//! | `pair/<a>/<b>` | `dist₂(R_a(t), R_b(t)) > r_a + r_b + c`, for the candidate pairs of the sweep | `[0, H]` |
//!
//! Every search is bounded per obligation by [`Settings`]: bisection depth,
//! minimum slab width, slab count and work ([`Settings::max_work`], counted
//! in deterministic kernel operations); what a limit leaves undecided is
//! `Inconclusive`, never certified.
//!
//! Bodies are round: `dist₂` is the Euclidean distance between the boxes
//! (or to the ball's centre, the ball obstacle's radius added to `r + c`),
//! so a pair or a ball or box obstacle is refuted only when the round bodies
//! really meet with clearance `c`. A slab is certified either by box growth
//! (`R ⊕ m` strictly separated along one axis, sufficient) or by the
//! Euclidean bound (witness separation `euclidean`). Convex hulls keep box
//! growth `⊕ ρ` (by `ρ` in every dimension, a box containing the body ball)
//! for both verdicts. Separation is strict: touching is a collision.
//! Containment is closed (`arena`: `R(t) ⊕ r ⊆ X` is exact for a box arena).
//!
//! The per-shape routines are in [`details`]; the soundness argument follows.
//!
#![doc = include_str!("../../proofs/soundness.md")]

mod broad;
pub mod bulk;
mod claims;
pub mod details;
mod search;
pub mod side;
mod witness;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::interval::Interval;
use crate::plan::{Plan, PlanError};
use crate::scenario::{Scenario, Shape};
use crate::tube::Tube;

pub use broad::{
    candidate_pairs, segment_box, segment_boxes, verify_broad, verify_broad_boxes, SegmentBox,
};
pub use details::Side;
pub use side::{side_conditions, wall_speed, SideConditions};
pub use witness::{verify_verdict, verify_witness, SlabProof, Witness, WitnessError};

use claims::Claim;
use details::margin;
use search::{branch_and_bound, Budget, Mode, Outcome};

/// The checker's limits. Recorded in reports and certificates: a verdict is
/// only meaningful together with them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Largest bisection depth below a merged-breakpoint slab.
    pub max_depth: u32,
    /// Slabs narrower than this (seconds) are not bisected.
    pub min_slab: f64,
    /// Most slabs examined per obligation; the rest is unresolved.
    pub max_slabs: u64,
    /// Most work per obligation, in kernel work units; when spent, the slab
    /// being examined and every later one are unresolved. Units are
    /// deterministic counts (the same with any thread count): restricting a
    /// bound polynomial of degree `d` to a slab costs `(d + 1)³`, evaluating
    /// it at an instant `(d + 1)²`, one pass of the kernel over a convex
    /// obstacle's points `P · D` (points × dimension), and one untrusted
    /// proposal search over them (GJK or LP) `1000 · P · D`. A charge is made before the work it pays
    /// for and refused if it does not fit, so an obligation never spends
    /// more than `max_work`.
    pub max_work: u64,
    /// Pairwise query only: refuted slabs are bisected down to this width
    /// (seconds) to delimit the collision windows.
    pub conflict_resolution: f64,
}

/// The default [`Settings::max_work`]: `2.5·10⁸` work units per obligation.
/// On the hostile plans of `tests/check_budget.rs` (degree-32 bounds one ulp
/// apart; a 1,000-point convex obstacle one ulp away) that is about two
/// seconds of one core; a pair of 2-D degree-5 tubes costs about 2,000 units
/// per slab, so for such plans `max_slabs` still binds first. The shipped
/// scenarios spend at most about 14,000 units on any obligation.
pub const DEFAULT_MAX_WORK: u64 = 250_000_000;

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            max_depth: 40,
            min_slab: 1e-9,
            max_slabs: 100_000,
            max_work: DEFAULT_MAX_WORK,
            conflict_resolution: 1e-2,
        }
    }
}

/// How a slab is separated (recorded in witnesses).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Sep {
    /// Along dimension `dim`, the (first) tube on `side` of the other set.
    Axis {
        /// The dimension.
        dim: usize,
        /// The side.
        side: Side,
    },
    /// A hyperplane with this normal: hull points have `n·p` below every
    /// `n·x` of the inflated tube box.
    Plane {
        /// The normal `n` (any scale).
        normal: Vec<f64>,
    },
    /// (Pairs and box obstacles.) The Euclidean bound: lower bounds `ĝ_k` of
    /// the per-dimension gaps between the boxes have `Σ ĝ_k² > m²`
    /// (`{"euclidean": {}}`; no data, no other member).
    Euclidean {},
}

/// An enclosure of a set at the counterexample time: `R(t)` of an agent, or
/// an obstacle's or region's bounding box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Enclosure {
    /// Agent, obstacle or region name.
    pub of: String,
    /// Lower corner (outer bound; `"-inf"` in JSON if unbounded, see
    /// [`crate::nonfinite`]).
    #[serde(with = "crate::nonfinite::vec")]
    pub lo: Vec<f64>,
    /// Upper corner (outer bound; `"+inf"` in JSON if unbounded).
    #[serde(with = "crate::nonfinite::vec")]
    pub hi: Vec<f64>,
}

/// A certain violation: at `time`, for every real value in the enclosures,
/// the claim fails.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Counterexample {
    /// The instant (seconds).
    pub time: f64,
    /// The boxes involved: the tube(s) `R(t)` (not inflated) and the other set.
    pub boxes: Vec<Enclosure>,
    /// What fails, in words.
    pub reason: String,
}

/// The part of an obligation's window that the search could not decide.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// Start of the first unresolved slab.
    pub t0: f64,
    /// End of the last unresolved slab.
    pub t1: f64,
    /// Unresolved slabs (at most 16 listed).
    pub pieces: Vec<[f64; 2]>,
    /// Number of unresolved slabs.
    pub count: usize,
}

/// The answer for one obligation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// Holds for all `t` in the window; the witness lets `verify` re-check it.
    Certified(Witness),
    /// Fails for certain at the counterexample's time.
    Refuted(Counterexample),
    /// Neither, within the settings' limits.
    Inconclusive(Window),
}

impl Verdict {
    /// `certified`, `refuted` or `inconclusive`.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Certified(_) => "certified",
            Verdict::Refuted(_) => "refuted",
            Verdict::Inconclusive(_) => "inconclusive",
        }
    }

    /// Is it certified?
    pub fn is_certified(&self) -> bool {
        matches!(self, Verdict::Certified(_))
    }
}

/// What an obligation is about (indices into the scenario's agents and
/// obstacles).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `wellformed/<a>`.
    Wellformed {
        /// Agent index.
        agent: usize,
    },
    /// `start/<a>`.
    Start {
        /// Agent index.
        agent: usize,
    },
    /// `reach-stay/<a>`.
    ReachStay {
        /// Agent index.
        agent: usize,
    },
    /// `arena/<a>`.
    Arena {
        /// Agent index.
        agent: usize,
    },
    /// `max-width/<a>`.
    MaxWidth {
        /// Agent index.
        agent: usize,
    },
    /// `window/<a>/<k>`.
    Window {
        /// Agent index.
        agent: usize,
        /// Index into the agent's windows.
        window: usize,
    },
    /// `obstacle/<a>/<o>`.
    Obstacle {
        /// Agent index.
        agent: usize,
        /// Obstacle index.
        obstacle: usize,
    },
    /// `pairs/broad`: every pair that is not a sweep candidate.
    PairsBroad,
    /// `pair/<a>/<b>`, `a < b`.
    Pair {
        /// First agent index.
        a: usize,
        /// Second agent index.
        b: usize,
    },
}

impl Kind {
    /// `wellformed`, `max-width`, `start`, `window`, `reach-stay`, `arena`,
    /// `obstacle`, `pairs` (the bulk `pairs/broad`) or `pair`.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Wellformed { .. } => "wellformed",
            Kind::Start { .. } => "start",
            Kind::ReachStay { .. } => "reach-stay",
            Kind::Arena { .. } => "arena",
            Kind::MaxWidth { .. } => "max-width",
            Kind::Window { .. } => "window",
            Kind::Obstacle { .. } => "obstacle",
            Kind::PairsBroad => "pairs",
            Kind::Pair { .. } => "pair",
        }
    }
}

/// One obligation.
#[derive(Clone, Debug, PartialEq)]
pub struct Obligation {
    /// `kind/agent[/other]`, e.g. `pair/robot-1/robot-2`.
    pub id: String,
    /// What it is about.
    pub kind: Kind,
    /// Agent names involved.
    pub agents: Vec<String>,
    /// The time window `[w0, w1]` it is claimed over.
    pub window: [f64; 2],
}

/// An obligation and its verdict.
#[derive(Clone, Debug, PartialEq)]
pub struct ObligationResult {
    /// The obligation.
    pub obligation: Obligation,
    /// The verdict.
    pub verdict: Verdict,
    /// Slabs examined by the search (0 for broad-phase pairs).
    pub slabs: u64,
    /// Work units spent by the search ([`Settings::max_work`]; 0 for
    /// broad-phase pairs and `pairs/broad`).
    pub work: u64,
}

impl ObligationResult {
    /// The result as JSON: `id`, `kind`, `agents`, `window`, `verdict`,
    /// `slabs`, `work`, and `witness` (certified), `counterexample` (refuted) or
    /// `unresolved` (inconclusive). The element of `obligations` in
    /// `tubecert check --format json` (documented in `cli::check`).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "id": self.obligation.id,
            "kind": self.obligation.kind.name(),
            "agents": self.obligation.agents,
            "window": self.obligation.window,
            "verdict": self.verdict.name(),
            "slabs": self.slabs,
            "work": self.work,
        });
        let (key, detail) = match &self.verdict {
            Verdict::Certified(w) => ("witness", serde_json::to_value(w)),
            Verdict::Refuted(c) => ("counterexample", serde_json::to_value(c)),
            Verdict::Inconclusive(w) => ("unresolved", serde_json::to_value(w)),
        };
        v[key] = detail.expect("verdict data are finite numbers and strings");
        v
    }
}

/// Overall outcome: refuted if any obligation is, else inconclusive if any
/// is, else certified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Overall {
    /// Every obligation certified.
    Certified,
    /// At least one refuted.
    Refuted,
    /// None refuted, at least one inconclusive.
    Inconclusive,
}

/// Counts of the work done.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Stats {
    /// Agent pairs in the plan.
    pub pairs: u64,
    /// Candidate pairs of the piece sweep: the pairs with their own
    /// `pair/<a>/<b>` obligation (every other pair is in `pairs/broad`).
    pub narrow_pairs: u64,
    /// Slabs examined over all obligations.
    pub slabs: u64,
    /// Work units spent over all obligations.
    pub work: u64,
}

/// Everything `check` found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// The limits used.
    pub settings: Settings,
    /// One result per obligation, in [`Problem::obligations`] order.
    pub results: Vec<ObligationResult>,
    /// Per agent, in scenario order.
    pub side_conditions: Vec<SideConditions>,
    /// Work done.
    pub stats: Stats,
}

impl CheckReport {
    /// The overall outcome.
    pub fn overall(&self) -> Overall {
        if self
            .results
            .iter()
            .any(|r| matches!(r.verdict, Verdict::Refuted(_)))
        {
            Overall::Refuted
        } else if self
            .results
            .iter()
            .any(|r| matches!(r.verdict, Verdict::Inconclusive(_)))
        {
            Overall::Inconclusive
        } else {
            Overall::Certified
        }
    }
}

/// Bad input: the plan does not belong to the scenario, or a query's
/// arguments are invalid.
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// The plan does not match the scenario.
    #[error("plan does not match the scenario: {0}")]
    Plan(#[from] PlanError),
    /// Invalid arguments.
    #[error("{0}")]
    Input(String),
}

/// A scenario with a plan that matches it: the checker's view of the input.
#[derive(Clone, Debug)]
pub struct Problem<'a> {
    scenario: &'a Scenario,
    tubes: Vec<&'a Tube>,
    /// Per agent, the broad-phase boxes inflated by `r + c/2`.
    boxes: Vec<Vec<SegmentBox>>,
}

impl<'a> Problem<'a> {
    /// Checks that the plan belongs to the scenario ([`Plan::validate_against`]).
    pub fn new(scenario: &'a Scenario, plan: &'a Plan) -> Result<Problem<'a>, CheckError> {
        plan.validate_against(scenario)?;
        let by_name: std::collections::HashMap<&str, &Tube> =
            plan.tubes.iter().map(|t| (t.agent(), t)).collect();
        let tubes = scenario
            .agents
            .iter()
            .map(|a| {
                by_name
                    .get(a.name.as_str())
                    .copied()
                    .ok_or_else(|| CheckError::Input(format!("no tube for agent {:?}", a.name)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let boxes = scenario
            .agents
            .iter()
            .zip(&tubes)
            .map(|(a, t)| segment_boxes(t, broad::half_margin(a.radius, scenario.clearance)))
            .collect();
        Ok(Problem {
            scenario,
            tubes,
            boxes,
        })
    }

    /// The scenario.
    pub fn scenario(&self) -> &'a Scenario {
        self.scenario
    }

    /// The tube of agent `i` (scenario order).
    pub fn tube(&self, i: usize) -> &'a Tube {
        self.tubes[i]
    }

    /// Per agent, the broad-phase inflation `r + c/2`.
    pub fn half_margins(&self) -> Vec<Interval> {
        self.scenario
            .agents
            .iter()
            .map(|a| broad::half_margin(a.radius, self.scenario.clearance))
            .collect()
    }

    /// The piece sweep of `pairs/broad` with pieces of at most `max_piece`
    /// seconds ([`bulk`]): the number of pieces and the candidate pairs.
    pub fn sweep(&self, max_piece: f64) -> bulk::Sweep {
        let pieces = bulk::piece_boxes(&self.tubes, &self.half_margins(), max_piece);
        let n = self.tubes.len();
        let buckets = bulk::bucket_count(pieces.len(), n, self.scenario.horizon, max_piece);
        let candidates = bulk::candidates(&pieces, self.scenario.horizon, buckets);
        bulk::Sweep {
            max_piece,
            pieces: pieces.len() as u64,
            candidates,
        }
    }

    /// Broad phase: the pair's inflated segment boxes never overlap.
    fn broad_disjoint(&self, a: usize, b: usize) -> bool {
        verify_broad_boxes(&self.boxes[a], &self.boxes[b])
    }

    /// The obligations of [`check`], in a fixed order: the per-agent ones
    /// ([`Problem::agent_obligations`]), `pairs/broad`, then the candidate
    /// pairs of the sweep with the default piece length
    /// ([`bulk::DEFAULT_MAX_PIECE`]), lexicographically.
    pub fn obligations(&self) -> Vec<Obligation> {
        self.obligations_for(&self.sweep(bulk::DEFAULT_MAX_PIECE))
    }

    /// The obligations when `sweep` certifies the pairs in bulk: per-agent
    /// ones, `pairs/broad`, then `pair/<a>/<b>` for each candidate
    /// (`O(N + K)`, never all pairs).
    pub fn obligations_for(&self, sweep: &bulk::Sweep) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = self.agent_obligations();
        out.push(self.obligation(
            Kind::PairsBroad,
            bulk::ID.to_string(),
            s.agents.iter().map(|a| a.name.clone()).collect(),
        ));
        for &(i, j) in &sweep.candidates {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (&s.agents[i].name, &s.agents[j].name);
            out.push(self.obligation(
                Kind::Pair { a: i, b: j },
                format!("pair/{a}/{b}"),
                vec![a.clone(), b.clone()],
            ));
        }
        out
    }

    /// The obligations of a `tubecert-certificate/v1` certificate: the
    /// per-agent ones, then every pair `(a, b)`, `a < b`, lexicographically
    /// (quadratic; only for reading v1 certificates).
    pub fn obligations_v1(&self) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = self.agent_obligations();
        for i in 0..s.agents.len() {
            for j in i + 1..s.agents.len() {
                let (a, b) = (&s.agents[i].name, &s.agents[j].name);
                out.push(self.obligation(
                    Kind::Pair { a: i, b: j },
                    format!("pair/{a}/{b}"),
                    vec![a.clone(), b.clone()],
                ));
            }
        }
        out
    }

    /// Per agent (scenario order): `wellformed`, `start`, `reach-stay`,
    /// `arena`, `obstacle/…` (scenario order).
    pub fn agent_obligations(&self) -> Vec<Obligation> {
        let s = self.scenario;
        let mut out = Vec::new();
        for (i, a) in s.agents.iter().enumerate() {
            let mut kinds = vec![Kind::Wellformed { agent: i }];
            if a.check_max_width {
                kinds.push(Kind::MaxWidth { agent: i });
            }
            kinds.push(Kind::Start { agent: i });
            let windows = (0..a.windows.len()).map(|k| Kind::Window {
                agent: i,
                window: k,
            });
            kinds.extend(windows);
            kinds.push(Kind::ReachStay { agent: i });
            kinds.push(Kind::Arena { agent: i });
            for kind in kinds {
                let id = match kind {
                    Kind::Window { window, .. } => format!("window/{}/{window}", a.name),
                    _ => format!("{}/{}", kind.name(), a.name),
                };
                out.push(self.obligation(kind, id, vec![a.name.clone()]));
            }
            for (o, obs) in s.obstacles.iter().enumerate() {
                let kind = Kind::Obstacle {
                    agent: i,
                    obstacle: o,
                };
                out.push(self.obligation(
                    kind,
                    format!("obstacle/{}/{}", a.name, obs.name),
                    vec![a.name.clone()],
                ));
            }
        }
        out
    }

    fn obligation(&self, kind: Kind, id: String, agents: Vec<String>) -> Obligation {
        Obligation {
            id,
            kind,
            agents,
            window: self.window(&kind),
        }
    }

    /// The obligation with this id (as written in reports and certificates).
    pub fn obligation_by_id(&self, id: &str) -> Option<Obligation> {
        let s = self.scenario;
        let agent = |n: &str| s.agents.iter().position(|a| a.name == n);
        if id == bulk::ID {
            let agents = s.agents.iter().map(|a| a.name.clone()).collect();
            return Some(self.obligation(Kind::PairsBroad, id.to_string(), agents));
        }
        let parts: Vec<&str> = id.split('/').collect();
        let kind = match parts.as_slice() {
            ["wellformed", a] => Kind::Wellformed { agent: agent(a)? },
            ["start", a] => Kind::Start { agent: agent(a)? },
            ["reach-stay", a] => Kind::ReachStay { agent: agent(a)? },
            ["arena", a] => Kind::Arena { agent: agent(a)? },
            ["max-width", a] => {
                let agent = agent(a)?;
                if !s.agents[agent].check_max_width {
                    return None;
                }
                Kind::MaxWidth { agent }
            }
            ["window", a, k] => {
                let agent = agent(a)?;
                let window: usize = k.parse().ok()?;
                // the canonical spelling only (`01`, `+1` are not ids)
                if window.to_string() != *k || window >= s.agents[agent].windows.len() {
                    return None;
                }
                Kind::Window { agent, window }
            }
            ["obstacle", a, o] => Kind::Obstacle {
                agent: agent(a)?,
                obstacle: s.obstacles.iter().position(|x| x.name == *o)?,
            },
            ["pair", a, b] => {
                let (a, b) = (agent(a)?, agent(b)?);
                if a >= b {
                    return None;
                }
                Kind::Pair { a, b }
            }
            _ => return None,
        };
        let agents = parts[1..parts.len().min(if kind.name() == "pair" { 3 } else { 2 })]
            .iter()
            .map(|x| x.to_string())
            .collect();
        Some(self.obligation(kind, id.to_string(), agents))
    }

    /// The window `[w0, w1]` of an obligation (closed).
    pub fn window(&self, kind: &Kind) -> [f64; 2] {
        let s = self.scenario;
        let h = s.horizon;
        match *kind {
            Kind::Start { .. } => [0.0, 0.0],
            Kind::ReachStay { agent } => [s.agents[agent].deadline.min(h), h],
            Kind::Window { agent, window } => {
                let w = &s.agents[agent].windows[window];
                [w.from, w.to]
            }
            Kind::Obstacle { obstacle, .. } => s.obstacles[obstacle].active_window(h),
            _ => [0.0, h],
        }
    }

    /// The claim of an obligation; `None` for `pairs/broad`, which is
    /// decided by the sweep ([`bulk`]), not by branch-and-bound.
    pub(crate) fn claim(&self, kind: &Kind) -> Option<Claim<'a>> {
        let s = self.scenario;
        let c = s.clearance;
        Some(match *kind {
            Kind::PairsBroad => return None,
            Kind::Wellformed { agent } => Claim::Width {
                tube: self.tubes[agent],
                wmin: Interval::point(s.agents[agent].min_width),
            },
            Kind::Start { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].start.to_ibox(),
                rho: Interval::ZERO,
                set_name: "start set",
            },
            Kind::ReachStay { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].target.to_ibox(),
                rho: Interval::ZERO,
                set_name: "target set",
            },
            Kind::MaxWidth { agent } => Claim::MaxWidth {
                tube: self.tubes[agent],
                wmax: Interval::point(s.agents[agent].max_width),
            },
            Kind::Window { agent, window } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.agents[agent].windows[window].set.to_ibox(),
                rho: Interval::ZERO,
                set_name: "window set",
            },
            Kind::Arena { agent } => Claim::Contain {
                tube: self.tubes[agent],
                set: s.arena.to_ibox(),
                rho: margin(&[s.agents[agent].radius]),
                set_name: "arena",
            },
            Kind::Obstacle { agent, obstacle } => {
                let tube = self.tubes[agent];
                let rho = margin(&[s.agents[agent].radius, c]);
                let o = &s.obstacles[obstacle];
                match &o.shape {
                    Shape::Box(b) => Claim::Box {
                        tube,
                        o: b.to_ibox(),
                        rho,
                        name: &o.name,
                    },
                    Shape::Ball { center, radius } => Claim::Ball {
                        tube,
                        center: center.iter().map(|&x| Interval::point(x)).collect(),
                        radius: Interval::point(*radius),
                        rho,
                        name: &o.name,
                    },
                    Shape::Convex { points } => Claim::Hull {
                        tube,
                        points,
                        rho,
                        name: &o.name,
                    },
                }
            }
            Kind::Pair { a, b } => Claim::Pair {
                a: self.tubes[a],
                b: self.tubes[b],
                m: margin(&[s.agents[a].radius, s.agents[b].radius, c]),
            },
        })
    }
}

/// The exact-C⁰-join part of `wellformed`: at every breakpoint the last
/// coefficient of each bound equals the next segment's first, bit for bit.
pub(crate) fn check_joins(tube: &Tube) -> Result<(), Counterexample> {
    for w in tube.segments().windows(2) {
        let (p, n) = (&w[0], &w[1]);
        for k in 0..p.dim() {
            let joins = [
                (p.lower_coeffs(k), n.lower_coeffs(k), "lower"),
                (p.upper_coeffs(k), n.upper_coeffs(k), "upper"),
            ];
            for (a, b, side) in joins {
                let (x, y) = (a[a.len() - 1], b[0]);
                if x != y {
                    let end = |s: &crate::tube::Segment| Enclosure {
                        of: tube.agent().to_string(),
                        lo: (0..s.dim()).map(|k| s.lower_coeffs(k)[0]).collect(),
                        hi: (0..s.dim()).map(|k| s.upper_coeffs(k)[0]).collect(),
                    };
                    let mut before = end(p);
                    before.lo = (0..p.dim())
                        .map(|k| *p.lower_coeffs(k).last().expect("non-empty"))
                        .collect();
                    before.hi = (0..p.dim())
                        .map(|k| *p.upper_coeffs(k).last().expect("non-empty"))
                        .collect();
                    return Err(Counterexample {
                        time: p.t1(),
                        boxes: vec![before, end(n)],
                        reason: format!("{side} bound of dimension {k} jumps from {x} to {y} (not an exact C0 join)"),
                    });
                }
            }
        }
    }
    Ok(())
}

fn verdict_of(out: Outcome) -> Verdict {
    if let Some((_, ce)) = out.refuted.into_iter().next() {
        return Verdict::Refuted(ce);
    }
    if let (Some(first), Some(last)) = (out.unresolved.first(), out.unresolved.last()) {
        return Verdict::Inconclusive(Window {
            t0: first[0],
            t1: last[1],
            pieces: out.unresolved.iter().take(16).copied().collect(),
            count: out.unresolved.len(),
        });
    }
    Verdict::Certified(Witness::Slabs { slabs: out.proofs })
}

fn run_claim(claim: &Claim<'_>, window: [f64; 2], settings: &Settings, mode: Mode) -> Outcome {
    run_claim_with(claim, window, settings, mode, true)
}

/// [`run_claim`]; `stop_inside` lets the exhaustive mode stop at slabs
/// violated throughout (off only in the test that shows it changes no
/// window).
fn run_claim_with(
    claim: &Claim<'_>,
    window: [f64; 2],
    settings: &Settings,
    mode: Mode,
    stop_inside: bool,
) -> Outcome {
    let (a, b) = claim.tubes();
    let bps = a
        .breakpoints()
        .into_iter()
        .chain(b.map(|t| t.breakpoints()).unwrap_or_default());
    let cuts = search::cuts(window[0], window[1], bps);
    let mut hint = None;
    let budget = Budget::new(settings.max_work);
    branch_and_bound(
        &cuts,
        settings,
        mode,
        &budget,
        |s0, s1| claim.prove(s0, s1, &mut hint, &budget),
        |s0, s1, t| claim.refute(s0, s1, t, &budget),
        |s0, s1| stop_inside && claim.violated_throughout(s0, s1, &budget),
    )
}

/// Decides one obligation by branch-and-bound (no broad phase).
pub fn check_obligation(
    problem: &Problem<'_>,
    ob: &Obligation,
    settings: &Settings,
) -> ObligationResult {
    let done = |verdict, slabs, work| ObligationResult {
        obligation: ob.clone(),
        verdict,
        slabs,
        work,
    };
    if let Kind::Wellformed { agent } = ob.kind {
        if let Err(ce) = check_joins(problem.tube(agent)) {
            return done(Verdict::Refuted(ce), 0, 0);
        }
    }
    let Some(claim) = problem.claim(&ob.kind) else {
        // pairs/broad: the sweep with the default piece length
        let sweep = problem.sweep(bulk::DEFAULT_MAX_PIECE);
        return done(
            Verdict::Certified(sweep.witness(problem.scenario.agents.len())),
            0,
            0,
        );
    };
    let out = run_claim(
        &claim,
        problem.window(&ob.kind),
        settings,
        Mode::FirstRefutation,
    );
    let (slabs, work) = (out.examined, out.work);
    done(verdict_of(out), slabs, work)
}

/// Checks every obligation of a plan against its scenario. Obligations are
/// decided in parallel; the result order is [`Problem::obligations`] order
/// regardless of the thread count. Pairs are certified in bulk by the piece
/// sweep (`pairs/broad`); only its candidate pairs get their own obligation,
/// so time and memory grow with the agents plus the candidates.
pub fn check(
    scenario: &Scenario,
    plan: &Plan,
    settings: &Settings,
) -> Result<CheckReport, CheckError> {
    check_with_pieces(scenario, plan, settings, bulk::DEFAULT_MAX_PIECE)
}

/// [`check`] with the sweep's pieces at most `max_piece` seconds long (what
/// `verify --full` re-derives with, and what the benchmark varies).
pub fn check_with_pieces(
    scenario: &Scenario,
    plan: &Plan,
    settings: &Settings,
    max_piece: f64,
) -> Result<CheckReport, CheckError> {
    let problem = Problem::new(scenario, plan)?;
    let sweep = problem.sweep(max_piece);
    let obligations = problem.obligations_for(&sweep);
    let n = scenario.agents.len();
    let results: Vec<ObligationResult> = obligations
        .par_iter()
        .map(|ob| {
            if ob.kind == Kind::PairsBroad {
                return ObligationResult {
                    obligation: ob.clone(),
                    verdict: Verdict::Certified(sweep.witness(n)),
                    slabs: 0,
                    work: 0,
                };
            }
            if let Kind::Pair { a, b } = ob.kind {
                if problem.broad_disjoint(a, b) {
                    return ObligationResult {
                        obligation: ob.clone(),
                        verdict: Verdict::Certified(Witness::BroadPhase),
                        slabs: 0,
                        work: 0,
                    };
                }
            }
            check_obligation(&problem, ob, settings)
        })
        .collect();
    let side_conditions = scenario
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| side_conditions(a, problem.tube(i), scenario))
        .collect();
    let stats = Stats {
        pairs: (n * n.saturating_sub(1) / 2) as u64,
        narrow_pairs: sweep.candidates.len() as u64,
        slabs: results.iter().map(|r| r.slabs).sum(),
        work: results
            .iter()
            .fold(0u64, |acc, r| acc.saturating_add(r.work)),
    };
    Ok(CheckReport {
        settings: settings.clone(),
        results,
        side_conditions,
        stats,
    })
}

/// The answer of the pairwise query [`pair_conflicts`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairReport {
    /// Maximal time windows `[t0, t1]` not certified disjoint, in time order
    /// and disjoint from each other (adjacent slabs merged). Everything
    /// outside them is certified disjoint.
    pub conflicts: Vec<[f64; 2]>,
    /// Certain collisions found (time and both boxes), in the order found.
    pub collisions: Vec<Counterexample>,
    /// Slabs examined.
    pub slabs: u64,
    /// Work units spent ([`Settings::max_work`]).
    pub work: u64,
}

impl PairReport {
    /// Certified disjoint over the whole window.
    pub fn is_disjoint(&self) -> bool {
        self.conflicts.is_empty()
    }

    /// The hull `[t_lo, t_hi]` of the conflict windows (negotiation's
    /// collision interval), if any.
    pub fn window(&self) -> Option<[f64; 2]> {
        Some([self.conflicts.first()?[0], self.conflicts.last()?[1]])
    }
}

/// Pairwise query for negotiation: where are the tubes `a` (body radius `ra`)
/// and `b` (radius `rb`) **not** certified disjoint with clearance
/// `clearance`, over `[0, min(H_a, H_b)]`?
///
/// The answer comes from the same continuous-time branch-and-bound as the
/// `pair` obligation (never from sampling): the conflict windows are unions
/// of slabs that could not be certified — each either holds a certain
/// collision (listed in `collisions`, with its time and both boxes) or was
/// left unresolved at the settings' limits. Refuted slabs are bisected down to
/// `settings.conflict_resolution` seconds, so the windows are tight to about
/// that width; a refuted slab on which the bodies certainly meet throughout
/// is not bisected (no part of it could be certified), so only a window's
/// ends cost bisections. A disjoint answer (`conflicts` empty) is as rigorous as a
/// certified `pair` obligation.
///
/// `Err` for bad input: different dimensions, or radii or clearance that
/// are negative or not finite.
pub fn pair_conflicts(
    a: &Tube,
    ra: f64,
    b: &Tube,
    rb: f64,
    clearance: f64,
    settings: &Settings,
) -> Result<PairReport, CheckError> {
    let h = a.horizon().min(b.horizon());
    pair_conflicts_within(a, ra, b, rb, clearance, [0.0, h], settings)
}

/// Are the tubes certified disjoint over the window `[w0, w1]`? Like
/// [`pair_conflicts_within`], but stops at the first slab that is refuted or
/// left unresolved (negotiation's check of a candidate frozen box).
pub fn pair_disjoint_within(
    a: &Tube,
    ra: f64,
    b: &Tube,
    rb: f64,
    clearance: f64,
    window: [f64; 2],
    settings: &Settings,
) -> Result<bool, CheckError> {
    let report = pair_conflicts_mode(
        a,
        ra,
        b,
        rb,
        clearance,
        window,
        settings,
        Mode::FirstRefutation,
    )?;
    Ok(report.conflicts.is_empty())
}

/// [`pair_conflicts`] restricted to the time window `[w0, w1]` (clamped to
/// both horizons): everything in the window outside the returned conflicts is
/// certified disjoint. Negotiation uses it to check a frozen box over
/// `[t_f, t_hi]` only.
pub fn pair_conflicts_within(
    a: &Tube,
    ra: f64,
    b: &Tube,
    rb: f64,
    clearance: f64,
    window: [f64; 2],
    settings: &Settings,
) -> Result<PairReport, CheckError> {
    let mode = Mode::Exhaustive {
        resolution: settings.conflict_resolution,
    };
    pair_conflicts_mode(a, ra, b, rb, clearance, window, settings, mode)
}

#[allow(clippy::too_many_arguments)]
fn pair_conflicts_mode(
    a: &Tube,
    ra: f64,
    b: &Tube,
    rb: f64,
    clearance: f64,
    window: [f64; 2],
    settings: &Settings,
    mode: Mode,
) -> Result<PairReport, CheckError> {
    if a.dim() != b.dim() {
        return Err(CheckError::Input(format!(
            "tubes of {} and {} have dimensions {} and {}",
            a.agent(),
            b.agent(),
            a.dim(),
            b.dim()
        )));
    }
    for (what, x) in [
        ("radius of a", ra),
        ("radius of b", rb),
        ("clearance", clearance),
    ] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(CheckError::Input(format!(
                "{what} must be a non-negative finite number, found {x}"
            )));
        }
    }
    let empty = PairReport {
        conflicts: Vec::new(),
        collisions: Vec::new(),
        slabs: 0,
        work: 0,
    };
    if verify_broad(
        a,
        broad::half_margin(ra, clearance),
        b,
        broad::half_margin(rb, clearance),
    ) {
        return Ok(empty);
    }
    let claim = Claim::Pair {
        a,
        b,
        m: margin(&[ra, rb, clearance]),
    };
    let h = a.horizon().min(b.horizon());
    let (w0, w1) = (window[0].max(0.0), window[1].min(h));
    if w0.is_nan() || w1.is_nan() || w0 > w1 {
        return Err(CheckError::Input(format!(
            "window [{}, {}] is empty or outside [0, {h}]",
            window[0], window[1]
        )));
    }
    let out = run_claim(&claim, [w0, w1], settings, mode);
    Ok(PairReport {
        conflicts: conflict_windows(&out),
        collisions: out.violations,
        slabs: out.examined,
        work: out.work,
    })
}

/// The slabs of a search not proved (unresolved or refuted), in time order,
/// touching ones merged.
fn conflict_windows(out: &Outcome) -> Vec<[f64; 2]> {
    let mut windows: Vec<[f64; 2]> = out
        .unresolved
        .iter()
        .copied()
        .chain(out.refuted.iter().map(|(w, _)| *w))
        .collect();
    windows.sort_by(|x, y| x[0].total_cmp(&y[0]));
    let mut conflicts: Vec<[f64; 2]> = Vec::new();
    for w in windows {
        match conflicts.last_mut() {
            Some(last) if w[0] <= last[1] => last[1] = last[1].max(w[1]),
            _ => conflicts.push(w),
        }
    }
    conflicts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tube::Segment;

    /// A small deterministic generator (xorshift).
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// A tube of `n` segments of degree 3 in `dim` dimensions over `[0, 10]`,
    /// continuous at the joins, width between 0.2 and 1 (random centres
    /// inside `[0, 4]`, so random pairs meet often).
    fn random_tube(rng: &mut Rng, name: &str, dim: usize, n: usize) -> Tube {
        let mut segs = Vec::new();
        let mut start: Vec<(f64, f64)> = (0..dim)
            .map(|_| {
                let c = rng.range(0.0, 4.0);
                let r = rng.range(0.1, 0.5);
                (c - r, c + r)
            })
            .collect();
        for i in 0..n {
            let (t0, t1) = (10.0 * i as f64 / n as f64, 10.0 * (i + 1) as f64 / n as f64);
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            let mut end = Vec::new();
            for &(l0, u0) in start.iter() {
                let mut lo = vec![l0];
                let mut up = vec![u0];
                for _ in 0..3 {
                    let c = rng.range(0.0, 4.0);
                    let r = rng.range(0.1, 0.5);
                    lo.push(c - r);
                    up.push(c + r);
                }
                end.push((lo[3], up[3]));
                lower.push(lo);
                upper.push(up);
            }
            segs.push(Segment::new(t0, t1, lower, upper).unwrap());
            start = end;
        }
        Tube::new(name, segs).unwrap()
    }

    /// Stopping at slabs violated throughout changes no conflict window of
    /// the exhaustive pairwise query (the union of the leaves is the same),
    /// and it examines fewer slabs where a window is long.
    #[test]
    fn stopping_inside_conflict_windows_keeps_every_window() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let settings = Settings::default();
        let mode = Mode::Exhaustive {
            resolution: settings.conflict_resolution,
        };
        let (mut saved, mut conflicting) = (0u64, 0);
        for case in 0..60 {
            let dim = 2 + case % 2;
            let a = random_tube(&mut rng, "a", dim, 1 + case % 3);
            let b = random_tube(&mut rng, "b", dim, 1 + (case / 3) % 3);
            let m = margin(&[rng.range(0.0, 0.3), rng.range(0.0, 0.3), 0.05]);
            let claim = Claim::Pair { a: &a, b: &b, m };
            let fast = run_claim_with(&claim, [0.0, 10.0], &settings, mode, true);
            let full = run_claim_with(&claim, [0.0, 10.0], &settings, mode, false);
            assert_eq!(
                conflict_windows(&fast),
                conflict_windows(&full),
                "case {case}"
            );
            assert!(fast.examined <= full.examined, "case {case}");
            assert!(fast.refuted.iter().all(|(w, _)| full
                .violations
                .iter()
                .any(|v| w[0] <= v.time && v.time <= w[1])));
            saved += full.examined - fast.examined;
            conflicting += usize::from(!conflict_windows(&full).is_empty());
        }
        assert!(
            conflicting >= 20,
            "the generator makes pairs that meet: {conflicting}"
        );
        assert!(
            saved > 1000,
            "long windows are not tiled: {saved} slabs saved"
        );
    }
}
