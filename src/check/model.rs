//! TRUSTED. The checker's vocabulary: its settings, the obligations and
//! their kinds, verdicts with their witnesses, counterexamples and
//! undecided windows, and the report of a whole check. Every type here is
//! data; the modules beside it decide ([`super::problem`],
//! [`super::search`], [`super::claims`]) and re-check ([`super::witness`]).
//! Recorded in reports and certificates through serde, so field names and
//! shapes are part of the formats (docs/formats.md).

use serde::{Deserialize, Serialize};

use super::details::Side;
use crate::plan::PlanError;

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
    /// The budget of the whole check, per unit of the input's size: the
    /// obligations of one check together spend at most
    /// `total_work_per_unit ×` the input's size ([`super::shared_budget`])
    /// work units
    /// (the unit of [`Settings::max_work`]), and an obligation that finds
    /// the shared budget spent is inconclusive with the reason named
    /// (`check::budget`; docs/formats.md, "Checker settings"). `None`: no
    /// whole-check budget, how `tubecert-certificate/v1` and `/v2`
    /// certificates (which do not record it) are re-derived. Written when
    /// set, as `"total_work_per_unit": <integer>` (`tubecert-certificate/v3`
    /// and `tubecert-check/v1` reports record it); absent it reads as `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub total_work_per_unit: Option<u64>,
}

/// The default [`Settings::total_work_per_unit`]: `10⁶` work units per
/// unit of the input's size (a plan coefficient, a hull coordinate, an
/// obligation), about 12 ms of one core. The shipped scenarios spend at
/// most about 14,000 units on any obligation; the 10,000-agent benchmark
/// (`examples/check_bench.rs`) spends about 0.01 % of its budget.
pub const DEFAULT_TOTAL_WORK_PER_UNIT: u64 = 1_000_000;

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
            total_work_per_unit: Some(DEFAULT_TOTAL_WORK_PER_UNIT),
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
    /// The budget that ended an inconclusive search, in words, when one
    /// did: the whole check's shared budget
    /// ([`Settings::total_work_per_unit`]) or the obligation's own
    /// ([`Settings::max_work`]). `None` otherwise (the depth, slab width or
    /// slab count limits, or a verdict). Shown by `check`, never recorded in
    /// a certificate.
    pub budget: Option<String>,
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

/// The kernel's verdicts of a whole check ([`super::check_proposed`]);
/// `check`'s report adds the controller's side conditions
/// (`CheckReport`, untrusted).
#[derive(Clone, Debug)]
pub struct CheckResults {
    /// One result per obligation, in [`Problem::obligations`] order.
    pub results: Vec<ObligationResult>,
    /// Work done.
    pub stats: Stats,
}

/// Outcome of a side condition, as the side conditions
/// ([`super::side`]) and a certificate's verdict rule read it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Holds (the lower bound of the left side ≥ the upper bound of the right).
    Holds,
    /// Fails for certain.
    Fails,
    /// The enclosures overlap.
    Undecided,
}

impl Status {
    /// `holds`, `fails` or `undecided` (as in the JSON).
    pub fn name(self) -> &'static str {
        match self {
            Status::Holds => "holds",
            Status::Fails => "fails",
            Status::Undecided => "undecided",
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

/// One proved slab: `t = [s0, s1]` and the separation used (if the claim
/// needs one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlabProof {
    /// The slab `[s0, s1]`, `s0 ≤ s1`.
    pub t: [f64; 2],
    /// How it is separated; absent for claims that need no choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sep: Option<Sep>,
}

/// Why an obligation is certified.
///
/// Read strictly: unknown members are rejected in every variant (serde
/// ignores them on a unit variant of an internally tagged enum, so reading
/// goes through [`WitnessRepr`], where `broad-phase` is an empty struct).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "by",
    rename_all = "kebab-case",
    deny_unknown_fields,
    from = "WitnessRepr"
)]
pub enum Witness {
    /// Slabs tiling the window, each with its separation.
    Slabs {
        /// In time order.
        slabs: Vec<SlabProof>,
    },
    /// (Pairs only.) The inflated space-time boxes of the two tubes' segments
    /// never overlap.
    BroadPhase,
    /// (`pairs/broad` only.) The piece sweep of [`super::bulk`]: pieces of at
    /// most `max_piece` seconds; every pair that is not one of the
    /// `candidates` is disjoint. Re-checked by re-running the sweep.
    Sweep {
        /// Largest piece duration (seconds).
        max_piece: f64,
        /// Pieces over all agents.
        pieces: u64,
        /// Candidate pairs (each has its own `pair/<a>/<b>` record).
        candidates: u64,
        /// Pairs certified in bulk: all pairs minus the candidates.
        pairs: u64,
    },
}

/// The strict reading form of [`Witness`].
#[derive(Deserialize)]
#[serde(tag = "by", rename_all = "kebab-case", deny_unknown_fields)]
enum WitnessRepr {
    Slabs {
        slabs: Vec<SlabProof>,
    },
    BroadPhase {},
    Sweep {
        max_piece: f64,
        pieces: u64,
        candidates: u64,
        pairs: u64,
    },
}

impl From<WitnessRepr> for Witness {
    fn from(r: WitnessRepr) -> Witness {
        match r {
            WitnessRepr::Slabs { slabs } => Witness::Slabs { slabs },
            WitnessRepr::BroadPhase {} => Witness::BroadPhase,
            WitnessRepr::Sweep {
                max_piece,
                pieces,
                candidates,
                pairs,
            } => Witness::Sweep {
                max_piece,
                pieces,
                candidates,
                pairs,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn witnesses_reject_unknown_fields_in_every_variant() {
        let ok: Witness = serde_json::from_str(r#"{"by": "broad-phase"}"#).unwrap();
        assert_eq!(ok, Witness::BroadPhase);
        let e: Witness = serde_json::from_str(
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "sep": {"euclidean": {}}}]}"#,
        )
        .unwrap();
        assert_eq!(
            e,
            Witness::Slabs {
                slabs: vec![SlabProof {
                    t: [0.0, 1.0],
                    sep: Some(Sep::Euclidean {})
                }]
            }
        );
        assert_eq!(
            serde_json::to_string(&Sep::Euclidean {}).unwrap(),
            r#"{"euclidean":{}}"#
        );
        for bad in [
            r#"{"by": "broad-phase", "note": 1}"#,
            r#"{"by": "slabs", "slabs": [], "note": 1}"#,
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "note": 1}]}"#,
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "sep": {"axis": {"dim": 0, "side": "below", "x": 1}}}]}"#,
            r#"{"by": "guess"}"#,
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "sep": {"euclidean": {"dim": 0}}}]}"#,
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "sep": {"euclidean": null}}]}"#,
            r#"{"by": "slabs", "slabs": [{"t": [0.0, 1.0], "sep": {"euclidean": {}, "axis": {"dim": 0, "side": "below"}}}]}"#,
        ] {
            assert!(serde_json::from_str::<Witness>(bad).is_err(), "{bad}");
        }
    }
}
