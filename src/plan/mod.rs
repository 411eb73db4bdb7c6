//! Plans (`tubecert-plan/v1`, JSON; docs/formats.md §2): one tube per agent plus the
//! negotiation log.
//!
//! Reading is strict — duplicate keys and unknown fields are errors, every
//! structural rule is checked with the field path — so that `check` can accept
//! *any* plan in this format, hand-written ones included. Writing uses
//! shortest round-trip number formatting, so a plan written and read back is
//! bit-identical. Structural validity (finite numbers, contiguous segments from
//! 0 to the horizon, matching dimensions, one tube per scenario agent) is
//! checked here; whether the tubes are *safe* is for `check` to prove.
//!
//! ```json
//! { "format": "tubecert-plan/v1", "scenario": "paper-robots-2d",
//!   "scenario_sha256": "…", "horizon": 200.0,
//!   "tubes": [ { "agent": "robot-1", "segments": [
//!       { "t0": 0.0, "t1": 40.0,
//!         "lower": [[5.1, 5.4, 6.0, 6.2], [9.6, 9.6, 9.5, 9.4]],
//!         "upper": [[5.4, 5.7, 6.3, 6.5], [9.9, 9.9, 9.8, 9.7]] } ] } ],
//!   "negotiation": { "status": "resolved", "order": "sequential", "rounds": [] } }
//! ```
//! `lower[k]` / `upper[k]` are the Bernstein coefficients of dimension `k` on
//! `[t0, t1]`, of any degree `0 ..= MAX_DEGREE` (lower and upper may differ).

mod file;

pub use file::{max_plan_bytes, MAX_PLAN_BYTES_CAP, PLAN_BYTES_PER_AGENT};

use serde::{Deserialize, Serialize};

use crate::scenario::{Issue, Scenario};
use crate::tube::{Segment, Tube};

/// The format tag of plan files.
pub const PLAN_FORMAT: &str = "tubecert-plan/v1";

/// JSON Schema of the plan format (`tubecert schema plan`).
pub const SCHEMA: &str = include_str!("plan.schema.json");

/// Largest plan file accepted without a scenario, and for a scenario of at
/// most 64 agents, in bytes (64 MiB); larger plans: [`max_plan_bytes`].
pub const MAX_PLAN_BYTES: usize = crate::json::MAX_JSON_BYTES;

/// A plan: the tubes and how they were negotiated.
///
/// Invariant (when built by [`Plan::from_json_str`] or [`Plan::new`]): the
/// horizon is finite and positive, every tube ends exactly at it, all tubes
/// have the same dimension and distinct agents.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Name of the scenario it was made for.
    pub scenario: String,
    /// SHA-256 of the scenario's canonical JSON, if recorded.
    pub scenario_sha256: Option<String>,
    /// `H`.
    pub horizon: f64,
    /// One tube per agent, in scenario order when produced by tubecert.
    pub tubes: Vec<Tube>,
    /// The negotiation log, if negotiation ran.
    pub negotiation: Option<Negotiation>,
}

/// How negotiation ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NegotiationStatus {
    /// Every pair certified disjoint by the checker's pairwise query.
    Resolved,
    /// Stalemate, deadline or round limit: see `failure`.
    Failed,
    /// Stopped at the planner's time limit (`plan --time-limit`) with
    /// conflicts left: the best plan found, `failure` names the agents still
    /// in conflict.
    Unresolved,
}

/// The negotiation log (docs/design.md §5), one entry per hub turn, like the paper's
/// "Tube Parameterization" table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Negotiation {
    /// Outcome.
    pub status: NegotiationStatus,
    /// Token order: `sequential` (the paper's) or `priority` for the paper's
    /// method; `prioritized` or `degree` for the space-time methods.
    pub order: String,
    /// Every hub turn, in order.
    pub rounds: Vec<Round>,
    /// Why it failed, when it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<Failure>,
    /// What a repair kept and planned again (`plan --from`); absent for a
    /// plan made from scratch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repair: Option<RepairRecord>,
}

/// The record of a repair (`tubecert plan S --from PLAN.json`): which given
/// tubes were kept byte for byte and which agents were planned again.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RepairRecord {
    /// SHA-256 of the given plan's canonical JSON.
    pub from_sha256: String,
    /// Agents whose given tubes are kept, in scenario order.
    pub kept: Vec<String>,
    /// Agents planned again, in scenario order.
    pub replanned: Vec<String>,
    /// Those of `replanned` that were not asked for: kept agents in the way
    /// of the doubted ones, or everyone when the ordinary negotiation ran.
    pub widened: Vec<String>,
}

impl Negotiation {
    /// Every number of the log is finite (JSON has no NaN or infinity, so a
    /// log that is not would not survive being written and read back).
    fn check_finite(&self) -> Result<(), PlanError> {
        let finite = |path: String, x: f64| {
            if x.is_finite() {
                Ok(())
            } else {
                Err(invalid(path, format!("must be a finite number, found {x}")))
            }
        };
        for (i, r) in self.rounds.iter().enumerate() {
            if let Some(c) = &r.collision {
                finite(format!("negotiation.rounds[{i}].collision.t_lo"), c.t_lo)?;
                finite(format!("negotiation.rounds[{i}].collision.t_hi"), c.t_hi)?;
            }
            if let Some(t) = r.t_freeze {
                finite(format!("negotiation.rounds[{i}].t_freeze"), t)?;
            }
        }
        if let Some(f) = &self.failure {
            for (k, &x) in f.window.iter().enumerate() {
                finite(format!("negotiation.failure.window[{k}]"), x)?;
            }
        }
        Ok(())
    }
}

/// A tube and its version (0 = as synthesised; +1 per redefinition).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TubeVersion {
    /// Agent name.
    pub agent: String,
    /// Version number.
    pub version: u32,
}

/// The collision a hub found: with whom and over which window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collision {
    /// Agents whose tubes are not certified disjoint from the hub's.
    pub with: Vec<String>,
    /// Start of the collision interval `t_lo`.
    pub t_lo: f64,
    /// End of the collision interval `t_hi`.
    pub t_hi: f64,
}

/// One hub turn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Round {
    /// Iteration of the outer loop (1-based).
    pub iteration: u32,
    /// The agent holding the token.
    pub hub: String,
    /// The other agents' tubes the hub looked at.
    pub uploaded: Vec<TubeVersion>,
    /// The collision found, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision: Option<Collision>,
    /// The hub's tube after its turn.
    pub updated: TubeVersion,
    /// Freeze time `t_f`, when the hub froze.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub t_freeze: Option<f64>,
    /// What the hub did about the collision: `freeze` (freeze and redefine),
    /// `reroute` (a new route around the other tubes' sweep), `spacetime`
    /// (a new tube planned in space-time around the other tubes), `promote`
    /// (no route around the agents before it: it moves before the first of
    /// them that blocks it, `collision.with`, and the agents from there on
    /// are planned again), or `wait` (no move was possible; left to the
    /// other agents' turns).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub action: Option<String>,
}

/// Why negotiation failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// The agents involved.
    pub agents: Vec<String>,
    /// The unresolved window `[t_lo, t_hi]`.
    pub window: [f64; 2],
    /// The cause, in words.
    pub cause: String,
}

/// Why a plan could not be read.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The file could not be read.
    // Callers name the file: the message does not repeat it.
    #[error("cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Syntax, shape or structure.
    #[error("{0}")]
    Invalid(Issue),
}

fn invalid(path: impl Into<String>, rule: impl Into<String>) -> PlanError {
    PlanError::Invalid(Issue {
        path: path.into(),
        rule: rule.into(),
    })
}

// The file shapes, with unknown fields rejected.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlan {
    format: String,
    scenario: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    scenario_sha256: Option<String>,
    horizon: f64,
    #[serde(deserialize_with = "tubes")]
    tubes: Vec<RawTube>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    negotiation: Option<Negotiation>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTube {
    agent: String,
    #[serde(deserialize_with = "segments")]
    segments: Vec<RawSegment>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSegment {
    t0: f64,
    t1: f64,
    #[serde(deserialize_with = "bounds")]
    lower: Vec<Vec<f64>>,
    #[serde(deserialize_with = "bounds")]
    upper: Vec<Vec<f64>>,
}

// The lists of a plan keep at most their limit while read and count the
// rest (`crate::input::bounded_vec`): a hostile plan costs the limits'
// memory, not its size's. The messages are those of the checks after
// reading. `crate::import` reads its tubes with the same limits.

/// A plan's tubes: at most one per agent of the largest scenario.
pub(crate) fn tubes<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let max = crate::scenario::limits::MAX_AGENTS;
    crate::input::bounded_vec(d, max, |_| "more tubes than the agent limit".into())
}

/// A tube's segments: at most [`crate::tube::MAX_SEGMENTS`].
pub(crate) fn segments<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    crate::input::bounded_vec(d, crate::tube::MAX_SEGMENTS, |_| "too many segments".into())
}

/// `lower` / `upper`: one coefficient list per dimension (a scenario has 2
/// or 3), each of at most `MAX_DEGREE + 1` coefficients.
pub(crate) fn bounds<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Vec<f64>>, D::Error> {
    crate::input::bounded_vec::<_, Coefficients>(d, MAX_PLAN_DIMENSION, |n| {
        format!("{n} dimensions exceed the limit {MAX_PLAN_DIMENSION} (a scenario has 2 or 3)")
    })
    .map(|v| v.into_iter().map(|c| c.0).collect())
}

/// Most dimensions of a plan's tubes (a scenario has 2 or 3).
pub const MAX_PLAN_DIMENSION: usize = 3;

struct Coefficients(Vec<f64>);

impl<'de> Deserialize<'de> for Coefficients {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let max = crate::poly::MAX_DEGREE + 1;
        crate::input::bounded_vec(d, max, |n| {
            format!(
                "degree {} exceeds the limit {}",
                n - 1,
                crate::poly::MAX_DEGREE
            )
        })
        .map(Coefficients)
    }
}

impl Plan {
    fn check_invariant(&self) -> Result<(), PlanError> {
        if self.tubes.is_empty() {
            return Err(invalid("tubes", "a plan needs at least one tube"));
        }
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return Err(invalid(
                "horizon",
                format!("must be a positive finite number, found {}", self.horizon),
            ));
        }
        let dim = self.tubes[0].dim();
        let mut names = std::collections::HashSet::new();
        for (i, t) in self.tubes.iter().enumerate() {
            if !names.insert(t.agent()) {
                return Err(invalid(
                    format!("tubes[{i}].agent"),
                    format!("duplicate tube for agent {:?}", t.agent()),
                ));
            }
            if t.dim() != dim {
                return Err(invalid(
                    format!("tubes[{i}]"),
                    format!("has dimension {}, tubes[0] has {dim}", t.dim()),
                ));
            }
            if t.horizon() != self.horizon {
                let last = t.segments().len() - 1;
                return Err(invalid(
                    format!("tubes[{i}].segments[{last}].t1"),
                    format!(
                        "the last segment must end at the horizon {}, found {}",
                        self.horizon,
                        t.horizon()
                    ),
                ));
            }
        }
        if let Some(n) = &self.negotiation {
            n.check_finite()?;
        }
        if let Some(h) = &self.scenario_sha256 {
            if h.len() != 64
                || !h
                    .bytes()
                    .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
            {
                return Err(invalid(
                    "scenario_sha256",
                    "must be 64 lower-case hex digits",
                ));
            }
        }
        Ok(())
    }

    /// The tube of `agent`.
    pub fn tube(&self, agent: &str) -> Option<&Tube> {
        self.tubes.iter().find(|t| t.agent() == agent)
    }

    /// Parses plan JSON, checking every structural rule (text of up to a
    /// certificate's size, which embeds a plan; file readers cap the file).
    pub fn from_json_str(text: &str) -> Result<Plan, PlanError> {
        Plan::from_raw(read_raw_within(text, crate::json::MAX_CERTIFICATE_BYTES)?)
    }

    /// Checks every structural rule of the plan as read.
    fn from_raw(raw: RawPlan) -> Result<Plan, PlanError> {
        if raw.format != PLAN_FORMAT {
            return Err(invalid(
                "format",
                format!(
                    "unsupported format {:?}: expected {PLAN_FORMAT:?}",
                    raw.format
                ),
            ));
        }
        if !raw.horizon.is_finite() || raw.horizon <= 0.0 {
            return Err(invalid(
                "horizon",
                format!("must be a positive finite number, found {}", raw.horizon),
            ));
        }
        if raw.tubes.len() > crate::scenario::limits::MAX_AGENTS {
            return Err(invalid("tubes", "more tubes than the agent limit"));
        }
        let mut tubes = Vec::with_capacity(raw.tubes.len());
        for (i, rt) in raw.tubes.into_iter().enumerate() {
            if rt.segments.len() > crate::tube::MAX_SEGMENTS {
                return Err(invalid(format!("tubes[{i}].segments"), "too many segments"));
            }
            let mut segs = Vec::with_capacity(rt.segments.len());
            for (j, s) in rt.segments.into_iter().enumerate() {
                let seg = Segment::new(s.t0, s.t1, s.lower, s.upper).map_err(|e| {
                    invalid(format!("tubes[{i}].segments[{j}].{}", e.path), e.message)
                })?;
                segs.push(seg);
            }
            let tube = Tube::new(rt.agent, segs)
                .map_err(|e| invalid(format!("tubes[{i}].{}", e.path), e.message))?;
            tubes.push(tube);
        }
        let plan = Plan {
            scenario: raw.scenario,
            scenario_sha256: raw.scenario_sha256,
            horizon: raw.horizon,
            tubes,
            negotiation: raw.negotiation,
        };
        plan.check_invariant()?;
        Ok(plan)
    }

    /// Checks the plan against its scenario: the hash (when recorded), the
    /// horizon, the dimension, and exactly one tube per scenario agent.
    pub fn validate_against(&self, scenario: &Scenario) -> Result<(), PlanError> {
        if let Some(h) = &self.scenario_sha256 {
            let want = scenario.canonical_sha256();
            if *h != want {
                return Err(invalid(
                    "scenario_sha256",
                    format!("plan was made for another scenario: recorded {h}, this scenario hashes to {want}"),
                ));
            }
        }
        if self.horizon != scenario.horizon {
            return Err(invalid(
                "horizon",
                format!(
                    "plan horizon {} differs from the scenario horizon {}",
                    self.horizon, scenario.horizon
                ),
            ));
        }
        // hashed names: a plan of N agents is validated in O(N), not O(N²)
        let agents: std::collections::HashSet<&str> =
            scenario.agents.iter().map(|a| a.name.as_str()).collect();
        let tubes: std::collections::HashSet<&str> = self.tubes.iter().map(|t| t.agent()).collect();
        for (i, t) in self.tubes.iter().enumerate() {
            if t.dim() != scenario.dimension {
                return Err(invalid(
                    format!("tubes[{i}]"),
                    format!(
                        "has dimension {}, the scenario has dimension {}",
                        t.dim(),
                        scenario.dimension
                    ),
                ));
            }
            if !agents.contains(t.agent()) {
                return Err(invalid(
                    format!("tubes[{i}].agent"),
                    format!("no agent {:?} in the scenario", t.agent()),
                ));
            }
        }
        for a in &scenario.agents {
            if !tubes.contains(a.name.as_str()) {
                return Err(invalid("tubes", format!("no tube for agent {:?}", a.name)));
            }
        }
        Ok(())
    }

    /// The SHA-256 (hex) of the canonical JSON of [`Plan::to_json_value`],
    /// and of each tube's in order, written as serialised and one tube at a
    /// time: no `Value` tree, and no text of more than one tube (the same
    /// bytes, tested in tests/plan_format.rs).
    pub fn canonical_sha256s(
        &self,
    ) -> Result<(String, Vec<String>), crate::canonical::CanonicalError> {
        use crate::canonical::{sha256_hex, to_canonical_string};
        use sha2::{Digest, Sha256};
        let head = to_canonical_string(&self.raw_with(|_| None))?;
        // `tubes` sorts last among the root's members, so the canonical plan
        // is `head` up to its closing `]}`, the tubes' texts and `]}`.
        let mut plan = Sha256::new();
        plan.update(head.strip_suffix("]}").expect("tubes sorts last"));
        let mut tubes = Vec::with_capacity(self.tubes.len());
        for (i, t) in self.tubes.iter().enumerate() {
            let text = to_canonical_string(&raw_tube(t))?;
            plan.update([if i == 0 { "" } else { "," }, &text].concat());
            tubes.push(sha256_hex(text.as_bytes()));
        }
        plan.update("]}");
        Ok((crate::canonical::hex(&plan.finalize()), tubes))
    }

    /// The plan in its file shape, with the tubes `tube` gives.
    fn raw_with(&self, tube: impl Fn(&Tube) -> Option<RawTube>) -> RawPlan {
        RawPlan {
            format: PLAN_FORMAT.to_string(),
            scenario: self.scenario.clone(),
            scenario_sha256: self.scenario_sha256.clone(),
            horizon: self.horizon,
            tubes: self.tubes.iter().filter_map(tube).collect(),
            negotiation: self.negotiation.clone(),
        }
    }
}

/// A tube in its file shape.
fn raw_tube(t: &Tube) -> RawTube {
    RawTube {
        agent: t.agent().to_string(),
        segments: t
            .segments()
            .iter()
            .map(|s| RawSegment {
                t0: s.t0(),
                t1: s.t1(),
                lower: s.lower_all().to_vec(),
                upper: s.upper_all().to_vec(),
            })
            .collect(),
    }
}

/// Strict JSON, read straight from the text (no tree), with the path of a
/// typed error.
pub(crate) fn read_raw<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, PlanError> {
    read_raw_within(text, MAX_PLAN_BYTES)
}

/// [`read_raw`] of text of at most `limit` bytes.
pub(crate) fn read_raw_within<T: serde::de::DeserializeOwned>(
    text: &str,
    limit: usize,
) -> Result<T, PlanError> {
    crate::json::read_strict_within(text, limit).map_err(|e| match e {
        crate::json::ReadError::Strict(e) => {
            invalid("", crate::scenario::friendly(&format!("JSON error: {e}")))
        }
        crate::json::ReadError::Typed(e) => invalid(
            crate::scenario::field_path(e.path()),
            crate::scenario::friendly(&e.inner().to_string()),
        ),
    })
}
