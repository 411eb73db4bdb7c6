//! The one file reader for input (bottom layer): it caps the bytes it
//! **reads**, never trusting the size that metadata reports, so `/dev/zero`,
//! FIFOs, process substitution and files that grow while read all stop at
//! the cap (reading at most `limit + 1` bytes, then refusing).
//!
//! Its child [`bounded`] holds the bounded lists of the typed readers
//! ([`bounded_vec`]): a list with a limit in its format keeps at most that
//! many items and only counts the rest, so the memory a hostile list costs
//! is the limit's, not the file's.

pub mod bounded;

use std::io::Read;
use std::path::Path;

pub use bounded::{bounded_option, bounded_vec};

/// Cap for small inputs (policy files and the like): 1 MiB.
pub const MAX_SMALL_FILE: u64 = 1024 * 1024;

/// Why a file could not be read. Shown as `path: reason`;
/// [`ReadError::reason`] is the reason alone, for callers that name the
/// file themselves.
#[derive(Debug)]
pub enum ReadError {
    /// The operating system refused.
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// More than the cap.
    TooLarge {
        /// The file.
        path: String,
        /// The cap.
        limit: u64,
    },
    /// Not UTF-8.
    NotUtf8 {
        /// The file.
        path: String,
        /// First invalid byte.
        offset: usize,
    },
}

impl ReadError {
    /// The file, as shown (control characters replaced).
    pub fn path(&self) -> &str {
        match self {
            ReadError::Io { path, .. }
            | ReadError::TooLarge { path, .. }
            | ReadError::NotUtf8 { path, .. } => path,
        }
    }

    /// Why, without the file's name.
    pub fn reason(&self) -> String {
        match self {
            ReadError::Io { source, .. } => source.to_string(),
            ReadError::TooLarge { limit, .. } => format!("larger than the limit of {limit} bytes"),
            ReadError::NotUtf8 { offset, .. } => {
                format!("not UTF-8 text (invalid byte at offset {offset})")
            }
        }
    }
}

impl std::fmt::Display for ReadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path(), self.reason())
    }
}

/// No `source`: the OS error is part of the message already, and a chain
/// (`anyhow`'s `{:#}`) would print it twice.
impl std::error::Error for ReadError {}

fn shown(path: &Path) -> String {
    crate::term::sanitize(&path.display().to_string())
}

/// At most `limit` bytes of `path`; more is [`ReadError::TooLarge`].
pub fn read_bytes(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let io = |source| ReadError::Io {
        path: shown(path),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    // Sized by the file's length (within the limit), so that a big file is
    // held once, not in a buffer grown by doubling to up to twice its size.
    let size = file.metadata().map_or(0, |m| m.len().min(limit));
    let mut bytes = Vec::with_capacity(usize::try_from(size).unwrap_or(0).saturating_add(1));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge {
            path: shown(path),
            limit,
        });
    }
    Ok(bytes)
}

/// As [`read_bytes`], as UTF-8 text.
pub fn read_text(path: &Path, limit: u64) -> Result<String, ReadError> {
    let bytes = read_bytes(path, limit)?;
    String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8 {
        path: shown(path),
        offset: e.utf8_error().valid_up_to(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[cfg(unix)]
    fn dev_zero_stops_at_the_cap() {
        let e = read_bytes(Path::new("/dev/zero"), 1000).unwrap_err();
        assert!(matches!(e, ReadError::TooLarge { limit: 1000, .. }), "{e}");
    }

    #[test]
    fn small_files_read_whole() {
        let dir = std::env::temp_dir().join(format!("tubecert-input-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        std::fs::write(&p, "héllo").unwrap();
        assert_eq!(read_text(&p, 6).unwrap(), "héllo");
        assert!(matches!(read_text(&p, 5), Err(ReadError::TooLarge { .. })));
        std::fs::write(&p, [0xff, 0x41]).unwrap();
        assert!(matches!(
            read_text(&p, 10),
            Err(ReadError::NotUtf8 { offset: 0, .. })
        ));
    }
}
