//! Loading a scenario from a file or from text, TOML or JSON: the entry
//! point of the commands and the pipeline (untrusted callers; the trusted
//! `cert::verify` reads its embedded scenario as JSON,
//! [`from_json`](super::from_json), and never reaches the TOML reader).

use std::path::Path;

use super::error::{parse_issue, ScenarioError};
use super::json_read::{empty_file, parse_json};
use super::limits::{MAX_SCENARIO_BYTES, MAX_TOML_BYTES};
use super::model::Scenario;
use super::raw::RawScenario;
use super::toml_read;
use super::validate_placement::validate_all;

/// The syntax of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    /// TOML (at most [`MAX_TOML_BYTES`]).
    Toml,
    /// JSON.
    Json,
}

impl Syntax {
    /// By file extension (`.json` → JSON, anything else TOML unless the text
    /// starts with `{`).
    pub fn guess(path: &Path, text: &str) -> Syntax {
        match extension(path) {
            Some(e) => e,
            None if text.trim_start().starts_with('{') => Syntax::Json,
            None => Syntax::Toml,
        }
    }
}

/// The syntax a file's extension names, if it names one.
fn extension(path: &Path) -> Option<Syntax> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("json") => Some(Syntax::Json),
        Some(e) if e.eq_ignore_ascii_case("toml") => Some(Syntax::Toml),
        _ => None,
    }
}

/// Reads, parses and validates a scenario file. A `.toml` file is read only
/// up to the TOML limit.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let toml = extension(path) == Some(Syntax::Toml);
    let limit = if toml {
        MAX_TOML_BYTES
    } else {
        MAX_SCENARIO_BYTES
    };
    let bytes = match crate::input::read_bytes(path, limit as u64) {
        Ok(b) => b,
        Err(crate::input::ReadError::Io { source, .. }) => {
            return Err(ScenarioError::Io {
                path: path.display().to_string(),
                source,
            })
        }
        // Only the bytes read are known: the cap was passed.
        Err(_) if toml => {
            return Err(ScenarioError::TomlTooLarge {
                size: limit as u64 + 1,
            })
        }
        Err(_) => {
            return Err(ScenarioError::TooLarge {
                size: limit as u64 + 1,
            })
        }
    };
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

/// Parses and validates scenario text.
pub fn from_str(text: &str, syntax: Syntax) -> Result<Scenario, ScenarioError> {
    let raw = parse(text, syntax)?;
    validate_all(raw).map_err(ScenarioError::Invalid)
}

/// Parses scenario text into the raw (unvalidated) structs.
pub fn parse(text: &str, syntax: Syntax) -> Result<RawScenario, ScenarioError> {
    match syntax {
        Syntax::Json => parse_json(text),
        Syntax::Toml if text.len() > MAX_TOML_BYTES => Err(ScenarioError::TomlTooLarge {
            size: text.len() as u64,
        }),
        Syntax::Toml if text.trim().is_empty() => Err(empty_file()),
        Syntax::Toml => toml_read::read(text),
    }
}
