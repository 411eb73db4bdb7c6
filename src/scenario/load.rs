//! Loading a scenario from a file or from text, TOML or JSON: the entry
//! point of the commands and the pipeline (untrusted callers; the trusted
//! `cert::verify` reads its embedded scenario as JSON,
//! [`from_json`](super::from_json), and never reaches the TOML reader).

use std::path::Path;

use super::error::{parse_issue, ScenarioError};
use super::json_read::{empty_file, parse_json};
use super::limits::MAX_SCENARIO_BYTES;
use super::model::Scenario;
use super::raw::RawScenario;
use super::validate::validate;
use super::{toml_read, toml_scan};

/// The syntax of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    /// TOML.
    Toml,
    /// JSON.
    Json,
}

impl Syntax {
    /// By file extension (`.json` → JSON, anything else TOML unless the text
    /// starts with `{`).
    pub fn guess(path: &Path, text: &str) -> Syntax {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Syntax::Json,
            Some(e) if e.eq_ignore_ascii_case("toml") => Syntax::Toml,
            _ if text.trim_start().starts_with('{') => Syntax::Json,
            _ => Syntax::Toml,
        }
    }
}

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let bytes = read_limited(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        parse_issue(
            String::new(),
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.valid_up_to()
            ),
        )
    })?;
    from_str(text, Syntax::guess(path, text))
}

/// Reads a file of at most [`MAX_SCENARIO_BYTES`].
fn read_limited(path: &Path) -> Result<Vec<u8>, ScenarioError> {
    match crate::input::read_bytes(path, MAX_SCENARIO_BYTES as u64) {
        Ok(b) => Ok(b),
        Err(crate::input::ReadError::Io { source, .. }) => Err(ScenarioError::Io {
            path: path.display().to_string(),
            source,
        }),
        // Only the bytes read are known: the cap was passed.
        Err(_) => Err(ScenarioError::TooLarge {
            size: MAX_SCENARIO_BYTES as u64 + 1,
        }),
    }
}

/// Parses and validates scenario text.
pub fn from_str(text: &str, syntax: Syntax) -> Result<Scenario, ScenarioError> {
    let raw = parse(text, syntax)?;
    validate(raw).map_err(ScenarioError::Invalid)
}

/// Parses scenario text into the raw (unvalidated) structs.
pub fn parse(text: &str, syntax: Syntax) -> Result<RawScenario, ScenarioError> {
    match syntax {
        Syntax::Json => parse_json(text),
        Syntax::Toml => {
            if text.len() > MAX_SCENARIO_BYTES {
                return Err(ScenarioError::TooLarge {
                    size: text.len() as u64,
                });
            }
            if text.trim().is_empty() {
                return Err(empty_file());
            }
            // Bounds the document tree before the `toml` crate builds it.
            let layout = toml_scan::scan(text)?;
            toml_read::parse_toml(text, &layout)
        }
    }
}
