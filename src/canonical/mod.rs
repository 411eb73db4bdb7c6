//! RFC 8785 JSON Canonicalization Scheme (JCS), and the SHA-256 hex digest
//! ([`sha256_hex`]) taken over its bytes (TRUSTED).
//!
//! A certificate is hashed (SHA-256) and signed (Ed25519) over its canonical
//! bytes (and scenarios and plans are hashed over them), so two parties that
//! hold the same JSON value must produce exactly the same bytes. Users: the
//! certificate signer and verifier in `cert`, and `scenario`, whose
//! normalised form is hashed over these bytes.
//!
//! The rules are those of RFC 8785 §3.2:
//! - no whitespace anywhere;
//! - object members sorted by key, keys compared as arrays of UTF-16 code
//!   units (this differs from UTF-8 byte order for characters above U+FFFF
//!   versus U+E000..U+FFFF);
//! - strings escaped per §3.2.2.2: `"` `\` and the controls below U+0020 only,
//!   everything else written literally as UTF-8;
//! - numbers written as ECMAScript's `Number.prototype.toString` writes the
//!   IEEE-754 double (§3.2.2.3), by the `ryu-js` crate (the number formatting
//!   of the Boa JavaScript engine). Integers stored as `i64`/`u64` are
//!   converted to `f64`; one whose canonical text would then differ from its
//!   own (e.g. 2^53 + 1) is an error, never a silent rounding.
//!
//! **One route to the bytes**: the writer (`canonical/writer.rs`), which takes a value event by
//! event and holds nothing but the members of the objects still open (to
//! sort them). Two readers feed it:
//! - any serialisable value — a [`serde_json::Value`], a certificate body, a
//!   scenario — through the serde `Serializer` in front of it
//!   ([`to_canonical_string`], [`write_canonical`], [`sha256_of_serialized`]);
//! - untrusted text, through the strict reader ([`crate::json`]: its size,
//!   depth and duplicate-key rules) without building a tree
//!   ([`canonical_text`], [`canonical_members`]): memory stays a small
//!   multiple of the input whatever its shape (a tree of small objects costs
//!   some 90 bytes per input byte). `verify` hashes and checks the signature
//!   this way before it builds anything.

mod serialize;
pub(crate) mod writer;

use sha2::{Digest, Sha256};

use crate::json::{StrictJsonError, TranscodeError};
pub use serialize::{
    sha256_of_serialized, to_canonical_bytes, to_canonical_string, write_canonical,
};
use writer::{Members, Writer};

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

pub(crate) fn hex(digest: &[u8]) -> String {
    let mut s = String::with_capacity(2 * digest.len());
    for b in digest {
        s.push_str(&format!("{b:02x}"));
    }
    s
}

/// Canonical text hashed as it is written, so that it is never held whole.
pub(crate) struct Hashing(Sha256);

impl Hashing {
    pub(crate) fn new() -> Hashing {
        Hashing(Sha256::new())
    }

    /// Hashes `s` as the next text.
    pub(crate) fn push(&mut self, s: &str) {
        self.0.update(s.as_bytes());
    }

    /// Lower-case hex of the SHA-256 of all that was written.
    pub(crate) fn hex(self) -> String {
        hex(&self.0.finalize())
    }
}

impl std::fmt::Write for Hashing {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.push(s);
        Ok(())
    }
}

/// Why a value has no canonical form.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CanonicalError {
    /// An integer that no IEEE-754 double represents exactly (|n| > 2^53 and
    /// not a multiple of the spacing there), and whose text is not the
    /// canonical text of its nearest double either: canonicalising it would
    /// change the number.
    #[error("integer {value} is not exactly representable as an IEEE-754 double")]
    InexactInteger {
        /// The integer, in decimal.
        value: String,
    },
    /// A number that is not a finite double (NaN, infinity).
    #[error("number {repr} is not a finite IEEE-754 double")]
    NotFinite {
        /// The number as Rust prints it.
        repr: String,
    },
    /// An object with the same key twice (a map serialised with a repeated
    /// key; text with one is refused by the strict reader first).
    #[error("the key {key:?} appears twice in one object")]
    DuplicateKey {
        /// The key.
        key: String,
    },
    /// A value JSON cannot hold (a map key that is not a string, or what a
    /// `Serialize` implementation refused).
    #[error("no JSON form: {0}")]
    Unsupported(String),
}

/// The ECMAScript `Number.prototype.toString` form of a finite double
/// (RFC 8785 §3.2.2.3): shortest round-trip digits, `-0` written as `0`.
pub fn format_f64(x: f64) -> Result<String, CanonicalError> {
    let mut out = String::new();
    writer::push_number(&mut out, x)?;
    Ok(out)
}

/// Why untrusted text has no canonical form.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TextError {
    /// It is not strict JSON ([`crate::json`]).
    #[error(transparent)]
    Json(#[from] StrictJsonError),
    /// A value has no canonical form.
    #[error(transparent)]
    Canonical(#[from] CanonicalError),
}

impl From<TranscodeError<CanonicalError>> for TextError {
    fn from(e: TranscodeError<CanonicalError>) -> TextError {
        match e {
            TranscodeError::Json(e) => TextError::Json(e),
            TranscodeError::Sink(e) => TextError::Canonical(e),
        }
    }
}

/// The canonical form of the JSON document `text`, read strictly and
/// without a tree: the same bytes as [`to_canonical_bytes`] of the value
/// [`crate::json::parse_strict`] would give.
pub fn canonical_text(text: &str) -> Result<String, TextError> {
    let mut w = Writer::new(String::new());
    crate::json::transcode_strict(text, &mut w)?;
    Ok(w.finish())
}

/// The SHA-256 (hex) of [`canonical_text`]`(text)`, hashed as it is
/// written: the document's canonical text is never held whole.
pub fn canonical_text_sha256_hex(text: &str) -> Result<String, TextError> {
    let mut w = Writer::new(Hashing::new());
    crate::json::transcode_strict(text, &mut w)?;
    Ok(w.finish().hex())
}

/// A document object's members in canonical order, each with the canonical
/// text of its value ([`canonical_members`]).
pub struct CanonicalMembers(Members);

impl CanonicalMembers {
    /// The canonical text of member `key`'s value.
    pub fn get(&self, key: &str) -> Option<&str> {
        (0..self.0.len())
            .find(|&i| self.0.key(i) == key)
            .map(|i| self.0.value(i))
    }

    /// The member names, in canonical order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        (0..self.0.len()).map(|i| self.0.key(i))
    }

    /// The canonical form of the object without member `omit`.
    pub fn canonical_without(&self, omit: &str) -> String {
        let mut out = String::new();
        self.0.join_into(&mut out, Some(omit));
        out
    }
}

/// The members of the JSON object `text` (read as [`canonical_text`]
/// reads, up to a certificate's size, [`crate::json::MAX_CERTIFICATE_BYTES`]),
/// or `None` if the document is not an object.
pub fn canonical_members(text: &str) -> Result<Option<CanonicalMembers>, TextError> {
    let mut w = Writer::keeping_root(String::new());
    crate::json::transcode_strict_within(text, &mut w, crate::json::MAX_CERTIFICATE_BYTES)?;
    Ok(w.root().map(CanonicalMembers))
}

#[cfg(test)]
mod tests;
