//! How a scenario's issues are shown to people (untrusted: no decision reads
//! it): an [`Issue`] as `path: rule`, every issue of a [`ScenarioError`],
//! where a byte offset is (line and column) and a parser's message on one
//! line.

use std::fmt;

use super::error::{printable, Issue, ScenarioError};

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.rule)
        } else {
            write!(f, "{}: {}", self.path, self.rule)
        }
    }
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
pub(super) fn one_line(s: &str) -> String {
    let joined = s
        .split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    printable(&joined)
}
