//! Reading a JSON scenario: checked strictly without a tree, then read
//! straight into the [`raw`](super::raw) structs ([`crate::json::read_strict`]),
//! and validated (the form rules, without the placement rules). The `verify`
//! command runs it on a certificate's embedded scenario to tell its user;
//! `cert::verify` reads that scenario with [`read_normal`](super::read_normal).

use super::error::{json_error, parse_issue, ScenarioError};
use super::limits::MAX_SCENARIO_BYTES;
use super::model::Scenario;
use super::raw::RawScenario;
use super::validate::validate;

/// Parses and validates a JSON scenario.
pub fn from_json(text: &str) -> Result<Scenario, ScenarioError> {
    validate(parse_json(text)?).map_err(ScenarioError::Invalid)
}

/// Parses a JSON scenario into the raw (unvalidated) structs.
pub(super) fn parse_json(text: &str) -> Result<RawScenario, ScenarioError> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge {
            size: text.len() as u64,
        });
    }
    if text.trim().is_empty() {
        return Err(empty_file());
    }
    crate::json::read_strict(text).map_err(json_error)
}

/// A file of blank space only (either syntax).
pub(super) fn empty_file() -> ScenarioError {
    parse_issue(String::new(), "empty file: expected a scenario".into())
}
