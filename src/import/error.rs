//! What every import returns: the plan with its conversion figures, or an
//! error that names the place in the input (a field path such as
//! `tubes[0].segments[2].lower[1]`, or `line 12` of a text file).

use crate::plan::Plan;

/// A join where the source is certainly discontinuous (monomial import only).
#[derive(Debug, Clone, PartialEq)]
pub struct Discontinuity {
    /// The agent.
    pub agent: String,
    /// The breakpoint (seconds).
    pub time: f64,
    /// The dimension.
    pub dim: usize,
    /// `"lower"` or `"upper"`.
    pub side: &'static str,
    /// Enclosure of the source's value at the end of the earlier segment.
    pub before: [f64; 2],
    /// Enclosure of the source's value at the start of the later segment.
    pub after: [f64; 2],
}

/// The result of an import.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The plan (its tubes contain the source at every instant).
    pub plan: Plan,
    /// Joins where the source is certainly discontinuous (left as jumps).
    pub discontinuities: Vec<Discontinuity>,
    /// The largest outward rounding of a coefficient: the imported bounds
    /// are at most this far outside the exact ones (monomial import: before
    /// join merging, which adds at most the same again).
    pub widening: f64,
    /// Samples read (trajectories and grid solutions; 0 for monomial tubes).
    pub samples: usize,
}

/// Why an import failed.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    // Callers name the file: the message does not repeat it.
    #[error("cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Malformed input, with the place: a field path or `line N`.
    #[error("{}", located(path, message))]
    Invalid {
        /// Field path (`tubes[0].segments[2].lower[1]`), `line N` of a text
        /// file, or empty for the whole file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// `path: message`, or the message alone for the whole file.
fn located(path: &str, message: &str) -> String {
    if path.is_empty() {
        message.to_string()
    } else {
        format!("{path}: {message}")
    }
}

/// An [`ImportError::Invalid`].
pub(crate) fn invalid(path: impl Into<String>, message: impl Into<String>) -> ImportError {
    ImportError::Invalid {
        path: path.into(),
        message: message.into(),
    }
}

/// Reads at most `limit` bytes of `path` as UTF-8 text (the one capped
/// reader, [`crate::input::read_text`]), with an import's errors.
pub(crate) fn read_text(path: &std::path::Path, limit: u64) -> Result<String, ImportError> {
    crate::input::read_text(path, limit).map_err(|e| match e {
        crate::input::ReadError::Io { path, source } => ImportError::Io { path, source },
        other => invalid("", other.reason()),
    })
}

/// Reads `T` from strict JSON text ([`crate::json::read_strict`]: no tree,
/// duplicate keys refused), with the field path of an error.
fn read_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ImportError> {
    crate::json::read_strict(text).map_err(|e| match e {
        crate::json::ReadError::Strict(e) => {
            invalid("", format!("JSON error: {e}").escape_default().to_string())
        }
        crate::json::ReadError::Typed(e) => invalid(
            crate::scenario::field_path(e.path()),
            crate::scenario::friendly(&e.inner().to_string()),
        ),
    })
}

/// Reads a layout `T` from strict JSON text ([`read_json`]) whose `format`
/// tag, `format_of` it, must be `expected` ([`check_format`]).
pub(crate) fn read_layout<T: serde::de::DeserializeOwned>(
    text: &str,
    expected: &str,
    format_of: impl Fn(&T) -> &str,
) -> Result<T, ImportError> {
    let raw: T = read_json(text)?;
    check_format(format_of(&raw), expected)?;
    Ok(raw)
}

/// `path` opened for reading as a stream that fails (an I/O error saying
/// so) once more than `limit` bytes have come: the cap of
/// [`crate::input::read_bytes`] for readers that never hold the whole file.
pub(crate) fn open_capped(
    path: &std::path::Path,
    limit: u64,
) -> Result<impl std::io::BufRead, ImportError> {
    let file = std::fs::File::open(path).map_err(|source| ImportError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(std::io::BufReader::new(Capped {
        inner: file,
        left: limit,
        limit,
    }))
}

/// A reader that fails once more than `limit` bytes have come.
struct Capped<R> {
    inner: R,
    left: u64,
    limit: u64,
}

impl<R: std::io::Read> std::io::Read for Capped<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n as u64 > self.left {
            return Err(std::io::Error::other(format!(
                "larger than the limit of {} bytes",
                self.limit
            )));
        }
        self.left -= n as u64;
        Ok(n)
    }
}

/// Input text for a message: control characters escaped
/// ([`crate::term::sanitize`]) and at most 64 characters (a name or field
/// that long is shown cut, with `…`).
pub(crate) fn shown(text: &str) -> String {
    const MAX: usize = 64;
    match text.char_indices().nth(MAX) {
        Some((end, _)) => format!("{}…", crate::term::sanitize(&text[..end])),
        None => crate::term::sanitize(text),
    }
}

/// A file's `format` tag, which must be `expected`.
fn check_format(found: &str, expected: &str) -> Result<(), ImportError> {
    if found == expected {
        return Ok(());
    }
    Err(invalid(
        "format",
        format!(
            "unsupported format {:?}: expected {expected:?}",
            shown(found)
        ),
    ))
}
