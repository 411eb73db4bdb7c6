//! What goes wrong with a scenario file: an [`Issue`] (a field path and a
//! rule) and a [`ScenarioError`], and the wording every reader of the
//! formats shares: serde's messages in the formats' words, with control
//! characters escaped (a key cannot forge a line of a report). How an issue
//! is shown to people is `error_text`.

use super::limits::{MAX_SCENARIO_BYTES, MAX_TOML_BYTES};

/// One broken rule: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Field path, e.g. `agents[2].target.hi[1]` (empty for the whole file).
    pub path: String,
    /// The rule, in words.
    pub rule: String,
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    // Callers name the file: the message does not repeat it.
    #[error("cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Larger than [`MAX_SCENARIO_BYTES`]. The message gives no size: a
    /// file is read only up to the limit (`/dev/zero` has no size).
    #[error("larger than the limit of {MAX_SCENARIO_BYTES} bytes")]
    TooLarge {
        /// Its size (for a file read from disk, the limit + 1: at least).
        size: u64,
    },
    /// A TOML scenario larger than [`MAX_TOML_BYTES`] (TOML is for files
    /// written by hand).
    #[error(
        "a TOML scenario is limited to {MAX_TOML_BYTES} bytes (4 MiB, for files written by \
         hand): write a scenario this large as JSON (up to {MAX_SCENARIO_BYTES} bytes)"
    )]
    TomlTooLarge {
        /// Its size (for a file read from disk, the limit + 1: at least).
        size: u64,
    },
    /// Not a TOML/JSON document of the scenario's shape (syntax, types, unknown
    /// or missing fields).
    #[error("{0}")]
    Parse(Issue),
    /// Parsed, but breaks validation rules (every violation listed).
    #[error("{}", .0.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Issue>),
}

/// A parse error at `path` (empty: the whole file).
pub(super) fn parse_issue(path: String, rule: String) -> ScenarioError {
    ScenarioError::Parse(Issue { path, rule })
}

/// A JSON scenario that does not read: strict JSON broken (no path), or a
/// value of the wrong type, without serde_json's position (the same words
/// as TOML's; the field path says where).
pub(super) fn json_error(e: crate::json::ReadError) -> ScenarioError {
    match e {
        crate::json::ReadError::Strict(e) => {
            parse_issue(String::new(), printable(&format!("JSON error: {e}")))
        }
        crate::json::ReadError::Typed(e) => parse_issue(
            field_path(e.path()),
            friendly(&crate::json::message_without_position(e.inner())),
        ),
    }
}

/// The path serde reports, with its `.` for the top level made empty and
/// control characters of keys escaped (a key such as `"a\nfile: valid"` must
/// not forge a line of the report, nor a key with ESC drive the terminal).
pub(crate) fn field_path(path: &serde_path_to_error::Path) -> String {
    let p = path.to_string();
    if p == "." {
        String::new()
    } else {
        printable(&p)
    }
}

/// `s` with every control character escaped (`\n`, `\u{1b}`).
pub(super) fn printable(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A serde message on one line (control characters escaped), with Rust type
/// names replaced by the words of the file formats (`expected f64` →
/// `expected a number`).
pub(crate) fn friendly(message: &str) -> String {
    printable(message)
        .replace("expected f64", "expected a number")
        .replace("expected a string", "expected a string (in quotes)")
        .replace("expected a sequence", "expected an array")
        .replace("expected u32", "expected a non-negative integer")
}
