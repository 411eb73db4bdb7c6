//! Scenarios: the model, the TOML/JSON loader and the validator (docs/formats.md §1).
//!
//! A scenario file (`tubecert-scenario/v1`) is read into [`raw`] structs that
//! reject unknown fields, `[defaults]` are merged into each agent (a table such
//! as `dynamics` is replaced whole, not merged key by key), and [`validate`]
//! applies every rule of docs/formats.md §1, collecting all violations with their
//! field paths. The result is a [`Scenario`] with every setting explicit; its
//! canonical SHA-256 ([`Scenario::canonical_sha256`]) is the same whichever
//! syntax the file used.
//!
//! Users: every subcommand that takes a scenario; certificates embed the
//! normalised form.
//!
//! Reading is bounded (issue 12): JSON is checked strictly without a tree
//! and read straight into [`raw`] ([`crate::json::read_strict`]); TOML is
//! first scanned token by token ([`toml_scan`], which documents why a scan
//! and its limits) and only then read by the `toml` crate, one bounded piece
//! at a time (`toml_read`: an `[[agents]]` or `[[obstacles]]` table, or the
//! rest), with the whole document's structs or first error. Lists with a
//! limit stop at it while read, in both syntaxes; a hull's points are
//! fixed-size rows ([`raw::RawPoints`]), and the normalised form is hashed
//! as serialised ([`crate::canonical::write_canonical`]).
//!
//! # Temporal fields (optional; absent from the normalised form when not given)
//!
//! - agent `windows = [{ box = {lo, hi}, from, to }, …]`: `R(t) ⊆ box` on
//!   the closed `[from, to]` (an instant if equal); ordered by time without
//!   overlap, inside the arena, ending by the deadline, not meeting an
//!   obstacle active during the window, and reachable from the previous task
//!   under the input bound (see [`validate`]). Per agent only, not in
//!   `[defaults]`. Obligations `window/<agent>/<k>`.
//! - agent (or `[defaults]`) `check_max_width = true`: the obligation
//!   `max-width/<agent>`.
//! - `min_width` / `max_width` may be left out: with `m` the smallest side of
//!   the start, target and window boxes, `max_width = max(m, min_width)` and
//!   `min_width = min(m, max_width) / 2`; the normalised form states them.
//! - obstacle `active = [t0, t1]`, `0 ≤ t0 ≤ t1 ≤ H`: present only then
//!   (default the whole horizon; `[0, H]` normalises to absent).
//!
//! The whole description, with the obligations, is `docs/temporal.md`.

mod model;
pub mod raw;
mod toml_read;
pub mod toml_scan;
pub mod validate;

use std::fmt;
use std::path::Path;

pub use model::*;

/// JSON Schema of the scenario format (`tubecert schema scenario`).
pub const SCHEMA: &str = include_str!("scenario.schema.json");

/// Largest scenario file accepted, in bytes (a hostile file stops here).
pub const MAX_SCENARIO_BYTES: usize = 16 * 1024 * 1024;

/// One broken rule: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Field path, e.g. `agents[2].target.hi[1]` (empty for the whole file).
    pub path: String,
    /// The rule, in words.
    pub rule: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.rule)
        } else {
            write!(f, "{}: {}", self.path, self.rule)
        }
    }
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
    /// Not a TOML/JSON document of the scenario's shape (syntax, types, unknown
    /// or missing fields).
    #[error("{0}")]
    Parse(Issue),
    /// Parsed, but breaks validation rules (every violation listed).
    #[error("{}", .0.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Issue>),
}

impl ScenarioError {
    /// Every issue (one for I/O and parse errors).
    pub fn issues(&self) -> Vec<Issue> {
        match self {
            ScenarioError::Invalid(v) => v.clone(),
            ScenarioError::Parse(i) => vec![i.clone()],
            other => vec![Issue {
                path: String::new(),
                rule: other.to_string(),
            }],
        }
    }
}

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
        ScenarioError::Parse(Issue {
            path: String::new(),
            rule: format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.valid_up_to()
            ),
        })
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
    validate::validate(raw).map_err(ScenarioError::Invalid)
}

fn parse_issue(path: String, rule: String) -> ScenarioError {
    ScenarioError::Parse(Issue { path, rule })
}

/// Parses scenario text into the raw (unvalidated) structs.
pub fn parse(text: &str, syntax: Syntax) -> Result<raw::RawScenario, ScenarioError> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge {
            size: text.len() as u64,
        });
    }
    if text.trim().is_empty() {
        return Err(parse_issue(
            String::new(),
            "empty file: expected a scenario".into(),
        ));
    }
    match syntax {
        Syntax::Toml => {
            // Bounds the document tree before the `toml` crate builds it.
            let layout = toml_scan::scan(text)?;
            toml_read::parse_toml(text, &layout)
        }
        Syntax::Json => {
            // Checked strictly without a tree, then read straight from the text.
            crate::json::read_strict(text).map_err(|e| match e {
                crate::json::ReadError::Strict(e) => {
                    parse_issue(String::new(), printable(&format!("JSON error: {e}")))
                }
                // Without serde_json's position: the same words as TOML's
                // (the field path says where).
                crate::json::ReadError::Typed(e) => parse_issue(
                    field_path(e.path()),
                    friendly(&crate::json::message_without_position(e.inner())),
                ),
            })
        }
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
fn printable(s: &str) -> String {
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

/// 1-based line and column (in characters) of the byte offset `at` of `text`
/// (also where `gate --github` annotates a field).
pub(crate) fn line_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// Collapses a multi-line parser message into one line, with the control
/// characters that remain (from quoted keys and values) escaped.
fn one_line(s: &str) -> String {
    let joined = s
        .split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    printable(&joined)
}
