//! Plan files: their size limits, reading one from disk (capped, UTF-8)
//! or from text and writing one, a plan built from tubes ([`Plan::new`]:
//! the producers') and as a JSON value ([`Plan::to_json_value`]), and
//! the reading for the report, which skips the negotiation log. The strict
//! reading of a plan's text is [`Plan::from_json_str`], whose rules are
//! `from_raw`'s (`plan/mod.rs`, which `verify` reads plans with).

use std::path::Path;

use serde::Deserialize;

use super::{
    invalid, raw_tube, read_raw, read_raw_within, Negotiation, Plan, PlanError, RawPlan, RawTube,
    MAX_PLAN_BYTES,
};
use crate::tube::Tube;

/// What a plan may add per agent of its scenario above [`MAX_PLAN_BYTES`]:
/// 1 MiB, some 2,500 segments of a 2-D linear tube as `plan` writes them.
pub const PLAN_BYTES_PER_AGENT: usize = 1 << 20;

/// Largest plan file accepted at all, in bytes (1 GiB): reading is linear
/// in the file (no tree; lists bounded while read), so a hostile plan costs
/// a few times this at most.
pub const MAX_PLAN_BYTES_CAP: usize = 1 << 30;

/// Largest plan file accepted for a scenario of `agents` agents:
/// `agents ×` [`PLAN_BYTES_PER_AGENT`], at least [`MAX_PLAN_BYTES`] and at
/// most [`MAX_PLAN_BYTES_CAP`] (a plan of 1,000 agents may have 1,000 MiB:
/// 10⁶ imported trajectory segments fit).
pub fn max_plan_bytes(agents: usize) -> usize {
    agents
        .saturating_mul(PLAN_BYTES_PER_AGENT)
        .clamp(MAX_PLAN_BYTES, MAX_PLAN_BYTES_CAP)
}

/// [`RawPlan`] with the negotiation log skipped (any JSON value).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlanSkippingLog {
    format: String,
    scenario: String,
    scenario_sha256: Option<String>,
    horizon: f64,
    #[serde(deserialize_with = "super::tubes")]
    tubes: Vec<RawTube>,
    #[serde(default, rename = "negotiation")]
    _negotiation: Option<serde::de::IgnoredAny>,
}

impl Plan {
    /// A plan from tubes, checking the invariant.
    pub fn new(
        scenario: impl Into<String>,
        scenario_sha256: Option<String>,
        tubes: Vec<Tube>,
        negotiation: Option<Negotiation>,
    ) -> Result<Plan, PlanError> {
        let horizon = tubes.first().map(|t| t.horizon()).unwrap_or(f64::NAN);
        let plan = Plan {
            scenario: scenario.into(),
            scenario_sha256,
            horizon,
            tubes,
            negotiation,
        };
        plan.check_invariant()?;
        Ok(plan)
    }

    /// The plan as a JSON value (the form embedded in certificates).
    pub fn to_json_value(&self) -> serde_json::Value {
        serde_json::to_value(self.raw()).expect("plan numbers are finite")
    }

    /// The plan in its file shape.
    fn raw(&self) -> RawPlan {
        self.raw_with(|t| Some(raw_tube(t)))
    }

    /// Reads and parses a plan file of at most [`MAX_PLAN_BYTES`] (no
    /// scenario check; see [`Plan::validate_against`]).
    pub fn load(path: &Path) -> Result<Plan, PlanError> {
        Plan::load_within(path, MAX_PLAN_BYTES)
    }

    /// [`Plan::load`] for a scenario of `agents` agents: the file may have
    /// up to [`max_plan_bytes`]`(agents)` (no scenario check either).
    pub fn load_for(path: &Path, agents: usize) -> Result<Plan, PlanError> {
        Plan::load_within(path, max_plan_bytes(agents))
    }

    /// The plan of [`Plan::load_for`]`(path, agents)` for every `agents`,
    /// read before the scenario is known: `Some` when the file has at most
    /// [`MAX_PLAN_BYTES`] (the least [`max_plan_bytes`] of any scenario,
    /// and the limit only bounds the size) and reads ([`Plan::load`]);
    /// `None` otherwise, leaving the answer, plan or error, to
    /// [`Plan::load_for`] (a larger file is not read here at all).
    pub fn load_for_any(path: &Path) -> Option<Plan> {
        let small = std::fs::metadata(path).is_ok_and(|m| m.len() <= MAX_PLAN_BYTES as u64);
        small.then(|| Plan::load(path).ok()).flatten()
    }

    fn load_within(path: &Path, limit: usize) -> Result<Plan, PlanError> {
        let io = |source| PlanError::Io {
            path: path.display().to_string(),
            source,
        };
        let bytes = match crate::input::read_bytes(path, limit as u64) {
            Ok(b) => b,
            Err(crate::input::ReadError::Io { source, .. }) => return Err(io(source)),
            // The caller names the file: the reason alone.
            Err(e) => return Err(invalid("", e.reason())),
        };
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            invalid(
                "",
                format!(
                    "not UTF-8 text (invalid byte at offset {})",
                    e.valid_up_to()
                ),
            )
        })?;
        Plan::from_raw(read_raw_within(text, limit)?)
    }

    /// Builds a plan from an already parsed JSON value, checking every
    /// structural rule (`verify` reads an embedded plan from its text,
    /// [`Plan::from_json_str`], without a tree).
    pub fn from_json_value(value: serde_json::Value) -> Result<Plan, PlanError> {
        let raw: RawPlan = serde_path_to_error::deserialize(value).map_err(|e| {
            invalid(
                crate::scenario::field_path(e.path()),
                crate::scenario::friendly(&e.inner().to_string()),
            )
        })?;
        Plan::from_raw(raw)
    }

    /// [`Plan::from_json_str`] with the negotiation log skipped unread (the
    /// plan has none; every other rule is checked): for a reader that reads
    /// the log its own way, such as the report, so that a long log costs no
    /// typed copy.
    pub fn from_json_str_without_log(text: &str) -> Result<Plan, PlanError> {
        let raw: RawPlanSkippingLog = read_raw(text)?;
        Plan::from_raw(RawPlan {
            format: raw.format,
            scenario: raw.scenario,
            scenario_sha256: raw.scenario_sha256,
            horizon: raw.horizon,
            tubes: raw.tubes,
            negotiation: None,
        })
    }

    /// Pretty JSON text (shortest round-trip numbers).
    pub fn to_json_string(&self) -> String {
        let mut s =
            serde_json::to_string_pretty(&self.to_json_value()).expect("a JSON value serialises");
        s.push('\n');
        s
    }

    /// Writes the plan to `path`.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_json_string())
    }
}
