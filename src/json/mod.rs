//! Strict JSON reading, shared by the scenario, plan and certificate loaders.
//! (About 880 lines, a third of them the unit tests of the reader, which pin
//! every rejection beside the visitor that makes it.)
//!
//! `serde_json::from_str` silently keeps the last of two equal keys in an
//! object, so `{"verdict":"unsafe","verdict":"safe"}` would read as "safe".
//! A certificate whose bytes can be read two ways must be rejected, so every
//! loader reads its input through [`parse_strict`] (or [`parse_strict_bytes`]),
//! which accepts exactly one JSON document and rejects:
//! - input longer than [`MAX_JSON_BYTES`];
//! - arrays and objects nested deeper than [`MAX_JSON_DEPTH`];
//! - a duplicated key in any object (keys compared after unescaping), naming
//!   the key and the path of the object that holds it;
//! - any syntax error or trailing non-whitespace, with line and column;
//! - for bytes: invalid UTF-8 and a leading byte order mark.
//!
//! Reading is serde_json's own tokenizer driven by a private visitor that
//! hands each value, as it is read, to a [`Sink`] ([`transcode_strict`]):
//! a [`Value`] for [`parse_strict`] — exactly the one `serde_json::from_str`
//! gives for any input that is accepted (same number handling: integers that
//! fit `i64`/`u64` stay integers, other numbers are correctly rounded
//! `f64`s) —, nothing but the keys of the open objects for [`check_strict`],
//! or the canonical form for [`crate::canonical`], which never needs a tree.
//! The depth limit is checked before each nested container is entered, so
//! hostile input such as a million `[` ends in an error, never a stack
//! overflow.
//!
//! The tree ([`parse_strict`], the untrusted `tree` file) is for the
//! commands and producers: `cert::verify` reads a certificate without one
//! (the canonical sink), and the plan and scenario readers through
//! [`read_strict`], so the trusted core holds the reader and its rules, not
//! the tree sink.

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
pub(crate) mod tree;
use std::cell::Cell;
use std::fmt;
pub use tree::{parse_strict, parse_strict_bytes};

/// The largest accepted input, in bytes (64 MiB).
pub const MAX_JSON_BYTES: usize = 64 * 1024 * 1024;

/// The largest certificate `verify` reads, in bytes (1 GiB, the largest plan
/// `check` reads: `plan::MAX_PLAN_BYTES_CAP`), and so the largest `certify`
/// writes (it refuses a larger one): a certificate of 100,000 agents is
/// about 400 MB. What `verify` does before the signature holds is linear in
/// the file and builds nothing per record beyond its text (a few times the
/// file at most); after it, the work is the signer's.
pub const MAX_CERTIFICATE_BYTES: usize = 1 << 30;

/// The deepest accepted nesting of arrays and objects (a bare scalar is depth
/// 0, `[]` depth 1, `[[]]` depth 2).
pub const MAX_JSON_DEPTH: usize = 64;

/// Why an input was not accepted as strict JSON.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StrictJsonError {
    /// The input is longer than `limit` bytes.
    #[error("JSON input is larger than {limit} bytes")]
    TooLarge {
        /// The byte limit ([`MAX_JSON_BYTES`] unless the reader's format
        /// allows more).
        limit: usize,
    },
    /// Arrays and objects are nested deeper than `limit`.
    #[error("JSON nesting is deeper than {limit} levels")]
    TooDeep {
        /// The depth limit, [`MAX_JSON_DEPTH`].
        limit: usize,
    },
    /// An object has the key `key` twice.
    #[error("duplicate key {key:?} at {}", if path.is_empty() { "top level" } else { path.as_str() })]
    DuplicateKey {
        /// The duplicated key, unescaped.
        key: String,
        /// Path of the object holding it, e.g. `signature` or `tubes[0]`;
        /// empty for the top-level object. Keys that are not plain
        /// identifiers are written `["a key"]`.
        path: String,
    },
    /// The input is not one well-formed JSON document.
    #[error("JSON syntax error at line {line}, column {column}: {message}")]
    Syntax {
        /// 1-based line of the error.
        line: usize,
        /// Column of the error within its line (1-based; 0 at end of input
        /// right after a newline).
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// The bytes are not UTF-8.
    #[error("JSON input is not valid UTF-8 (first bad byte at offset {offset})")]
    NotUtf8 {
        /// Byte offset of the first invalid byte.
        offset: usize,
    },
    /// The input starts with a UTF-8 byte order mark, which JSON text must
    /// not have (RFC 8259 §8.1).
    #[error("JSON input starts with a UTF-8 byte order mark (BOM); remove it")]
    Bom,
}

/// What a strict reading feeds, value by value as the document is read: a
/// tree ([`parse_strict`]), nothing but the keys ([`check_strict`]), the
/// canonical form ([`crate::canonical`]) or a summary. The strict rules
/// (size, BOM, depth, duplicate keys, syntax) are the reader's and the same
/// for every sink; the sink only keeps what it needs, and tells whether a key
/// is new in the object being read (the reader's duplicate check).
pub trait Sink {
    /// Why the sink refuses a value (e.g. a number without canonical form).
    type Error;
    /// `null`.
    fn null(&mut self) -> Result<(), Self::Error>;
    /// `true` or `false`.
    fn bool(&mut self, v: bool) -> Result<(), Self::Error>;
    /// An integer that fits an `i64` (and not a `u64`).
    fn i64(&mut self, v: i64) -> Result<(), Self::Error>;
    /// An integer that fits a `u64`.
    fn u64(&mut self, v: u64) -> Result<(), Self::Error>;
    /// Any other number: the correctly rounded finite double.
    fn f64(&mut self, v: f64) -> Result<(), Self::Error>;
    /// A string, unescaped.
    fn str(&mut self, v: &str) -> Result<(), Self::Error>;
    /// An array opens; its items follow, then [`Sink::end_array`].
    fn begin_array(&mut self) -> Result<(), Self::Error>;
    /// The open array ends.
    fn end_array(&mut self) -> Result<(), Self::Error>;
    /// An object opens; each member is a [`Sink::key`] and its value, then
    /// [`Sink::end_object`].
    fn begin_object(&mut self) -> Result<(), Self::Error>;
    /// A member's key; `Ok(false)` if the open object already has it.
    fn key(&mut self, key: &str) -> Result<bool, Self::Error>;
    /// The open object ends. `Ok(Some(key))`: a duplicated key the sink let
    /// pass in [`Sink::key`] (it may check a large object once, at its end):
    /// the key whose second occurrence comes first.
    fn end_object(&mut self) -> Result<Option<String>, Self::Error>;
}

/// Why a strict reading into a [`Sink`] failed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TranscodeError<E> {
    /// The reader's rules.
    Json(StrictJsonError),
    /// The sink's.
    Sink(E),
}

fn only_json(e: TranscodeError<std::convert::Infallible>) -> StrictJsonError {
    match e {
        TranscodeError::Json(e) => e,
        TranscodeError::Sink(never) => match never {},
    }
}

/// Reads one document strictly (the rules of [`parse_strict`]) into `sink`,
/// value by value.
pub fn transcode_strict<S: Sink>(text: &str, sink: &mut S) -> Result<(), TranscodeError<S::Error>> {
    transcode_strict_within(text, sink, MAX_JSON_BYTES)
}

/// [`transcode_strict`] with another size limit than [`MAX_JSON_BYTES`] (at
/// most 4 GiB: key offsets are `u32`), for a reader whose format allows
/// larger documents (a plan for many agents).
pub fn transcode_strict_within<S: Sink>(
    text: &str,
    sink: &mut S,
    limit: usize,
) -> Result<(), TranscodeError<S::Error>> {
    check_size_within(text.len(), limit.min(u32::MAX as usize)).map_err(TranscodeError::Json)?;
    if text.starts_with('\u{feff}') {
        return Err(TranscodeError::Json(StrictJsonError::Bom));
    }
    let stash = Cell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let seed = Seed {
        depth: 0,
        path: &PathNode::Root,
        stash: &stash,
        sink,
    };
    let result = seed.deserialize(&mut de).and_then(|()| de.end());
    result.map_err(|err| {
        stash
            .take()
            .unwrap_or_else(|| TranscodeError::Json(syntax_error(&err)))
    })
}

/// Checks that `text` is one strict JSON document (the rules of
/// [`parse_strict`], the same errors) while building nothing: memory stays
/// within the keys of the objects open at a time (their text plus 4 bytes a
/// key), whatever the document. [`read_strict`] checks with this first, then
/// reads the typed structs straight from the text.
///
/// Objects of up to [`SMALL_OBJECT`] members are checked for duplicate keys
/// as each key is read, exactly like [`parse_strict`]; a larger object (no
/// file format of tubecert has one) is checked once, at its end, by sorting
/// its keys, so an error later inside such an object may be reported before
/// its duplicate. The duplicate reported is the same: the key whose second
/// occurrence comes first.
pub fn check_strict(text: &str) -> Result<(), StrictJsonError> {
    check_strict_within(text, MAX_JSON_BYTES)
}

/// [`check_strict`] with another size limit ([`transcode_strict_within`]).
pub fn check_strict_within(text: &str, limit: usize) -> Result<(), StrictJsonError> {
    transcode_strict_within(text, &mut KeysSink::default(), limit).map_err(only_json)
}

/// [`check_strict`] for raw bytes, with the rules of [`parse_strict_bytes`].
pub fn check_strict_bytes(bytes: &[u8]) -> Result<&str, StrictJsonError> {
    let text = strict_text(bytes)?;
    check_strict(text)?;
    Ok(text)
}

/// The bytes as JSON text: within [`MAX_JSON_BYTES`], no leading BOM, UTF-8.
fn strict_text(bytes: &[u8]) -> Result<&str, StrictJsonError> {
    check_size(bytes.len())?;
    if bytes.starts_with(b"\xef\xbb\xbf") {
        return Err(StrictJsonError::Bom);
    }
    std::str::from_utf8(bytes).map_err(|e| StrictJsonError::NotUtf8 {
        offset: e.valid_up_to(),
    })
}

/// Why [`read_strict`] refused a document.
#[derive(Debug)]
pub enum ReadError {
    /// Not strict JSON ([`check_strict`]).
    Strict(StrictJsonError),
    /// Strict JSON, but not of the type's shape; the error names the field
    /// path and ends with serde_json's " at line L column C".
    Typed(serde_path_to_error::Error<serde_json::Error>),
}

/// Reads `T` strictly: [`check_strict`] (no tree), then `T` straight from
/// the text (no [`Value`] in between), with the field path of an error.
/// Numbers are read exactly as through a [`Value`]: the same parser makes
/// the same visitor calls (`u64`/`i64` for integers that fit, else a
/// correctly rounded `f64`). What the typed pass allocates is the type's
/// own: readers bound their lists where the format has a limit.
pub fn read_strict<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ReadError> {
    read_strict_within(text, MAX_JSON_BYTES)
}

/// [`read_strict`] with another size limit ([`transcode_strict_within`]).
pub fn read_strict_within<T: serde::de::DeserializeOwned>(
    text: &str,
    limit: usize,
) -> Result<T, ReadError> {
    check_strict_within(text, limit).map_err(ReadError::Strict)?;
    let mut de = serde_json::Deserializer::from_str(text);
    let value: T = serde_path_to_error::deserialize(&mut de).map_err(ReadError::Typed)?;
    // `check_strict` has seen the document end; this only confirms it.
    de.end().map_err(|e| ReadError::Strict(syntax_error(&e)))?;
    Ok(value)
}

/// Objects with at most this many members have their keys compared as they
/// are read ([`check_strict`]).
pub const SMALL_OBJECT: usize = 32;

/// The [`Sink`] of [`check_strict`]: keeps nothing but the keys of the
/// objects being read (`None` for an open array).
#[derive(Default)]
struct KeysSink {
    open: Vec<Option<KeySet>>,
}

/// The keys of one open object, unescaped, end to end in one string.
#[derive(Default)]
struct KeySet {
    text: String,
    ends: Vec<u32>,
}

impl KeySet {
    fn key(&self, i: usize) -> &str {
        let start = if i == 0 { 0 } else { self.ends[i - 1] as usize };
        &self.text[start..self.ends[i] as usize]
    }
}

impl KeySet {
    fn has(&self, key: &str) -> bool {
        self.ends.len() < SMALL_OBJECT && (0..self.ends.len()).any(|i| self.key(i) == key)
    }

    fn insert(&mut self, key: &str) {
        self.text.push_str(key);
        // The text is at most u32::MAX bytes long (transcode_strict_within),
        // and unescaping shortens.
        self.ends
            .push(u32::try_from(self.text.len()).unwrap_or(u32::MAX));
    }

    /// A duplicated key of a large object: the one whose second occurrence
    /// comes first (small objects were checked key by key).
    fn duplicate(&self) -> Option<String> {
        let object = self;
        let n = object.ends.len();
        if n <= SMALL_OBJECT {
            return None; // every key was compared as it came
        }
        let mut order: Vec<u32> = (0..n as u32).collect();
        order.sort_unstable_by(|&a, &b| {
            let (a, b) = (a as usize, b as usize);
            object.key(a).cmp(object.key(b)).then(a.cmp(&b))
        });
        // In each run of equal keys the second entry is the key's second
        // occurrence; the earliest of those is what a key-by-key check finds.
        let mut first_repeat: Option<u32> = None;
        let mut k = 0;
        while k + 1 < n {
            let head = order[k] as usize;
            let mut end = k + 1;
            while end < n && object.key(order[end] as usize) == object.key(head) {
                end += 1;
            }
            if end - k >= 2 {
                let second = order[k + 1];
                first_repeat = Some(first_repeat.map_or(second, |f| f.min(second)));
            }
            k = end;
        }
        first_repeat.map(|i| object.key(i as usize).to_owned())
    }
}

impl Sink for KeysSink {
    type Error = std::convert::Infallible;
    fn null(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
    fn bool(&mut self, _: bool) -> Result<(), Self::Error> {
        Ok(())
    }
    fn i64(&mut self, _: i64) -> Result<(), Self::Error> {
        Ok(())
    }
    fn u64(&mut self, _: u64) -> Result<(), Self::Error> {
        Ok(())
    }
    fn f64(&mut self, _: f64) -> Result<(), Self::Error> {
        Ok(())
    }
    fn str(&mut self, _: &str) -> Result<(), Self::Error> {
        Ok(())
    }
    fn begin_array(&mut self) -> Result<(), Self::Error> {
        self.open.push(None);
        Ok(())
    }
    fn end_array(&mut self) -> Result<(), Self::Error> {
        self.open.pop();
        Ok(())
    }
    fn begin_object(&mut self) -> Result<(), Self::Error> {
        self.open.push(Some(KeySet::default()));
        Ok(())
    }
    fn key(&mut self, key: &str) -> Result<bool, Self::Error> {
        Ok(match self.open.last_mut() {
            Some(Some(keys)) if keys.has(key) => false,
            Some(Some(keys)) => {
                keys.insert(key);
                true
            }
            _ => true,
        })
    }
    fn end_object(&mut self) -> Result<Option<String>, Self::Error> {
        Ok(self.open.pop().flatten().and_then(|keys| keys.duplicate()))
    }
}

fn check_size(len: usize) -> Result<(), StrictJsonError> {
    check_size_within(len, MAX_JSON_BYTES)
}

fn check_size_within(len: usize, limit: usize) -> Result<(), StrictJsonError> {
    if len > limit {
        return Err(StrictJsonError::TooLarge { limit });
    }
    Ok(())
}

/// serde_json's message without its " at line L column C".
pub fn message_without_position(err: &serde_json::Error) -> String {
    let full = err.to_string();
    let suffix = format!(" at line {} column {}", err.line(), err.column());
    full.strip_suffix(&suffix).unwrap_or(&full).to_string()
}

fn syntax_error(err: &serde_json::Error) -> StrictJsonError {
    let (line, column) = (err.line(), err.column());
    let message = message_without_position(err);
    StrictJsonError::Syntax {
        line,
        column,
        message,
    }
}

/// Where a value sits in the document, as a chain of parent links on the stack.
enum PathNode<'a> {
    Root,
    Key(&'a str, &'a PathNode<'a>),
    Index(usize, &'a PathNode<'a>),
}

impl PathNode<'_> {
    /// Appends the path: `a.b[0]`, `["a key"][2]`; nothing for the root.
    fn render_into(&self, out: &mut String) {
        use fmt::Write as _;
        match self {
            PathNode::Root => {}
            PathNode::Index(i, parent) => {
                parent.render_into(out);
                let _ = write!(out, "[{i}]");
            }
            PathNode::Key(key, parent) => {
                parent.render_into(out);
                let mut chars = key.chars();
                let plain = chars
                    .next()
                    .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
                    && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
                if plain {
                    if !out.is_empty() {
                        out.push('.');
                    }
                    out.push_str(key);
                } else {
                    let quoted = serde_json::to_string(key).unwrap_or_else(|_| format!("{key:?}"));
                    let _ = write!(out, "[{quoted}]");
                }
            }
        }
    }
}

/// Reads one value at `path`, `depth` containers deep, into the sink. The
/// real reason for a rejection is put in `stash`; serde only carries a
/// placeholder.
struct Seed<'a, S: Sink> {
    depth: usize,
    path: &'a PathNode<'a>,
    stash: &'a Cell<Option<TranscodeError<S::Error>>>,
    sink: &'a mut S,
}

impl<S: Sink> Seed<'_, S> {
    fn reject<E: de::Error>(&self, err: StrictJsonError) -> E {
        let placeholder = E::custom(&err);
        self.stash.set(Some(TranscodeError::Json(err)));
        placeholder
    }

    /// One scalar fed to the sink by `feed`, a refusal stashed
    /// ([`Seed::refuse`]).
    fn put<E: de::Error>(self, feed: impl FnOnce(&mut S) -> Result<(), S::Error>) -> Result<(), E> {
        let r = feed(&mut *self.sink);
        self.refuse(r)
    }

    /// The sink's refusal, stashed like the reader's.
    fn refuse<E: de::Error, T>(&self, r: Result<T, S::Error>) -> Result<T, E> {
        r.map_err(|e| {
            self.stash.set(Some(TranscodeError::Sink(e)));
            E::custom("refused by the sink")
        })
    }

    /// Called on entering an array or object: rejects it if it would nest
    /// deeper than [`MAX_JSON_DEPTH`], before any of its content is read.
    fn enter<E: de::Error>(&self) -> Result<(), E> {
        if self.depth >= MAX_JSON_DEPTH {
            return Err(self.reject(StrictJsonError::TooDeep {
                limit: MAX_JSON_DEPTH,
            }));
        }
        Ok(())
    }
}

impl<'de, S: Sink> DeserializeSeed<'de> for Seed<'_, S> {
    type Value = ();

    fn deserialize<D: de::Deserializer<'de>>(self, deserializer: D) -> Result<(), D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de, S: Sink> Visitor<'de> for Seed<'_, S> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<(), E> {
        self.put(|sink| sink.bool(v))
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<(), E> {
        self.put(|sink| sink.i64(v))
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<(), E> {
        self.put(|sink| sink.u64(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<(), E> {
        self.put(|sink| sink.f64(v))
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<(), E> {
        self.put(|sink| sink.str(v))
    }

    fn visit_unit<E: de::Error>(self) -> Result<(), E> {
        self.put(|sink| sink.null())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        self.enter()?;
        let r = self.sink.begin_array();
        self.refuse(r)?;
        for index in 0.. {
            let path = PathNode::Index(index, self.path);
            let child = Seed {
                depth: self.depth + 1,
                path: &path,
                stash: self.stash,
                sink: &mut *self.sink,
            };
            if seq.next_element_seed(child)?.is_none() {
                break;
            }
        }
        let r = self.sink.end_array();
        self.refuse(r)
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        self.enter()?;
        let r = self.sink.begin_object();
        self.refuse(r)?;
        while let Some(key) = map.next_key::<String>()? {
            let r = self.sink.key(&key);
            if !self.refuse(r)? {
                let mut path = String::new();
                self.path.render_into(&mut path);
                return Err(self.reject(StrictJsonError::DuplicateKey { key, path }));
            }
            let path = PathNode::Key(&key, self.path);
            let child = Seed {
                depth: self.depth + 1,
                path: &path,
                stash: self.stash,
                sink: &mut *self.sink,
            };
            map.next_value_seed(child)?;
        }
        let r = self.sink.end_object();
        if let Some(key) = self.refuse(r)? {
            let mut path = String::new();
            self.path.render_into(&mut path);
            return Err(self.reject(StrictJsonError::DuplicateKey { key, path }));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use serde_json::json;
    use serde_json::Value;

    fn dup(key: &str, path: &str) -> StrictJsonError {
        let (key, path) = (key.to_string(), path.to_string());
        StrictJsonError::DuplicateKey { key, path }
    }

    #[test]
    fn duplicate_keys_rejected_with_path() {
        for (text, key, path) in [
            (r#"{"a":1,"a":2}"#, "a", ""),
            (r#"{"a":1,"b":{},"a":1}"#, "a", ""),
            (r#"{"a":1,"\u0061":2}"#, "a", ""),
            (
                r#"{"signature":{"verdict":"unsafe","verdict":"safe"}}"#,
                "verdict",
                "signature",
            ),
            (r#"{"tubes":[{"id":1},{"id":1,"id":2}]}"#, "id", "tubes[1]"),
            (r#"{"tubes":[{"id":1,"id":2}]}"#, "id", "tubes[0]"),
            (r#"[[0,{"k":0,"k":0}]]"#, "k", "[0][1]"),
            (r#"{"a":{"b":[[{"c":{"":0,"":1}}]]}}"#, "", "a.b[0][0].c"),
            (r#"{"a b":{"x.y":{"d":1,"d":2}}}"#, "d", r#"["a b"]["x.y"]"#),
        ] {
            assert_eq!(parse_strict(text), Err(dup(key, path)), "{text}");
        }
        // serde_json itself would have kept the last value.
        let loose = serde_json::from_str::<Value>(r#"{"a":1,"a":2}"#).ok();
        assert_eq!(loose, Some(json!({"a": 2})));
    }

    #[test]
    fn error_messages_name_the_location() {
        for (text, expected) in [
            (
                r#"{"signature":{"verdict":1,"verdict":2}}"#,
                r#"duplicate key "verdict" at signature"#,
            ),
            (
                r#"{"tubes":[{"t":0,"t":1}]}"#,
                r#"duplicate key "t" at tubes[0]"#,
            ),
            (r#"{"v":1,"v":1}"#, r#"duplicate key "v" at top level"#),
            (
                "{\n  \"a\": [1,,2]\n}",
                "JSON syntax error at line 2, column 11: expected value",
            ),
            (&"[".repeat(100), "JSON nesting is deeper than 64 levels"),
        ] {
            let message = parse_strict(text).map_err(|e| e.to_string()).err();
            assert_eq!(message.as_deref(), Some(expected));
        }
    }

    #[test]
    fn same_key_in_different_objects_is_fine() {
        let text = r#"{"a":{"id":1,"x":{"id":2}},"b":[{"id":3},{"id":4}],"id":5}"#;
        let value = json!({"a":{"id":1,"x":{"id":2}},"b":[{"id":3},{"id":4}],"id":5});
        assert_eq!(parse_strict(text), Ok(value));
    }

    #[test]
    fn depth_limit() {
        let nested = |n: usize| "[".repeat(n) + &"]".repeat(n);
        assert!(parse_strict(&nested(MAX_JSON_DEPTH)).is_ok());
        let too_deep = Err(StrictJsonError::TooDeep {
            limit: MAX_JSON_DEPTH,
        });
        assert_eq!(parse_strict(&nested(MAX_JSON_DEPTH + 1)), too_deep);
        assert_eq!(parse_strict(&nested(100)), too_deep);
        assert_eq!(parse_strict(&nested(1_000_000)), too_deep);
        assert_eq!(parse_strict(&"[".repeat(1_000_000)), too_deep);
        assert_eq!(parse_strict(&r#"{"a":"#.repeat(1_000_000)), too_deep);
        assert_eq!(parse_strict(&r#"[{"a":"#.repeat(500_000)), too_deep);
        let objects = |n: usize| r#"{"a":"#.repeat(n) + "0" + &"}".repeat(n);
        assert!(parse_strict(&objects(MAX_JSON_DEPTH)).is_ok());
        assert_eq!(parse_strict(&objects(MAX_JSON_DEPTH + 1)), too_deep);
        assert_eq!(parse_strict_bytes(nested(1_000_000).as_bytes()), too_deep);
    }

    #[test]
    fn size_limit() {
        let big = " ".repeat(MAX_JSON_BYTES) + "0";
        let too_large = Err(StrictJsonError::TooLarge {
            limit: MAX_JSON_BYTES,
        });
        assert_eq!(parse_strict(&big), too_large);
        assert_eq!(parse_strict_bytes(big.as_bytes()), too_large);
        assert_eq!(parse_strict(&big[1..]), Ok(json!(0)));
    }

    #[test]
    fn syntax_errors_rejected() {
        let cases = r#"{} x | [1] [2] | 1 2 | {"a":1}} | [1,] | {"a":1,} | {a:1} | 'a' | NaN | -
            Infinity | 01 | 1. | .5 | +1 | [1 2] | {"a" 1} | "abc | "\x" | // c | ["\ud800"]
            1e400 | tru | nul | {"a":1 | [ | { | "\u12" | [1,2"#;
        let cases = cases
            .lines()
            .flat_map(|line| line.split(" | "))
            .map(str::trim);
        for text in cases.chain(["", " ", "\n\n", "\"\u{1}\""]) {
            match parse_strict(text) {
                Err(StrictJsonError::Syntax { line, message, .. }) => {
                    assert!(line >= 1 && !message.is_empty(), "{text:?}: {message}");
                    assert!(!message.contains(" at line "), "{message}");
                }
                other => panic!("{text:?} gave {other:?}"),
            }
        }
        let message = "trailing characters".to_string();
        let trailing = StrictJsonError::Syntax {
            line: 1,
            column: 4,
            message,
        };
        assert_eq!(parse_strict("{} x"), Err(trailing));
        // Trailing whitespace alone is fine.
        assert_eq!(parse_strict(" {\"a\":[]} \n\t\r "), Ok(json!({"a": []})));
    }

    #[test]
    fn numbers_match_serde_json() {
        let text = r#"[0, -0, 1, -1, 18446744073709551615, 18446744073709551616, -9223372036854775808,
            -9223372036854775809, 9007199254740993, 1.0, 2.5e-3, 1e308, 1.7976931348623157e308,
            5e-324, 2e-324, 1e-400, 333333333.33333329, 0.1, 123456789012345678901234567890,
            2.2250738585072011e-308, 4.9406564584124654e-324]"#;
        let strict = parse_strict(text).expect("valid");
        assert_eq!(strict, serde_json::from_str::<Value>(text).expect("valid"));
        let items = strict.as_array().expect("array");
        assert_eq!(items[4].as_u64(), Some(u64::MAX));
        assert!(items[5].is_f64());
        assert_eq!(items[6].as_i64(), Some(i64::MIN));
        assert!(items[7].is_f64());
        assert_eq!(items[8].as_u64(), Some(9007199254740993));
        let third = items[16].as_f64().map(f64::to_bits);
        assert_eq!(third, Some(333333333.3333333f64.to_bits()));
    }

    #[test]
    fn bytes_entry_point() {
        use StrictJsonError::{Bom, NotUtf8};
        for (bytes, expected) in [
            (&br#"{"a":[1,"x"]}"#[..], Ok(json!({"a":[1,"x"]}))),
            (b"[\"ok\", \"\xff\"]", Err(NotUtf8 { offset: 8 })),
            (b"\xc3", Err(NotUtf8 { offset: 0 })),
            (b"\xef\xbb\xbf{}", Err(Bom)),
            (br#"{"k":0,"k":0}"#, Err(dup("k", ""))),
        ] {
            assert_eq!(parse_strict_bytes(bytes), expected);
        }
        assert_eq!(parse_strict("\u{feff}{}"), Err(Bom));
        assert!(Bom.to_string().contains("byte order mark"));
    }

    #[test]
    fn valid_documents_match_serde_json() {
        let cases = r#"null | true | false | 0 | -1.5e+10 | "" | "\u00e9\ud83d\ude00\n\"" | [] | {}
            [[],{},[{}]] | {"a":{"b":{"c":[1,2,{"d":null}]}}} | {"":0," ":1,"a b":{"":[]}}
            { "x" : [ 1 , 2 ] , "y" : "é" } | [1e2, 1E-2, -0.0, 0.5, 10, -10]"#;
        let cases = cases
            .lines()
            .flat_map(|line| line.split(" | "))
            .map(str::trim);
        for text in cases.chain(["\n{ \"x\" : [ 1 , 2 ] ,\r\n\t\"y\" : \"é\" }\n"]) {
            let loose = serde_json::from_str::<Value>(text).expect("valid JSON");
            assert_eq!(parse_strict(text), Ok(loose), "{text}");
        }
    }

    /// `check_strict` gives exactly `parse_strict`'s verdict.
    fn same_verdict(text: &str) {
        assert_eq!(check_strict(text).err(), parse_strict(text).err(), "{text}");
    }

    #[test]
    fn check_strict_agrees_with_parse_strict() {
        for text in [
            r#"{"a":1,"a":2}"#,
            r#"{"tubes":[{"id":1},{"id":1,"id":2}]}"#,
            r#"{"a b":{"x.y":{"d":1,"d":2}}}"#,
            "{\n  \"a\": [1,,2]\n}",
            "{} x",
            r#"[1e400]"#,
            r#"{"a":{"b":[[{"c":{"":0,"":1}}]]}}"#,
            " {\"a\":[]} ",
        ] {
            same_verdict(text);
        }
        same_verdict(&"[".repeat(1_000_000));
        same_verdict(&r#"{"a":"#.repeat(100));
        assert!(check_strict(&" ".repeat(MAX_JSON_BYTES + 1)).is_err());
        assert_eq!(
            check_strict_bytes(b"\xef\xbb\xbf{}"),
            Err(StrictJsonError::Bom)
        );
        assert_eq!(check_strict_bytes(b"[1]"), Ok("[1]"));
    }

    #[test]
    fn large_objects_report_the_first_repeated_key() {
        // More members than SMALL_OBJECT: checked at the object's end, with
        // the same key reported as a key-by-key check would.
        let keys = |n: usize| (0..n).map(|i| format!("\"k{i}\":0")).collect::<Vec<_>>();
        for extra in [
            vec![r#""k40":1"#, r#""k3":1"#],
            vec![r#""k3":1"#, r#""k40":1"#],
            vec![r#""k99":1"#, r#""k99":2"#, r#""k5":0"#],
        ] {
            let mut members = keys(SMALL_OBJECT + 20);
            members.extend(extra.iter().map(|s| s.to_string()));
            let text = format!("{{\"x\":[{{{}}}]}}", members.join(","));
            same_verdict(&text);
        }
        let mut members = keys(SMALL_OBJECT + 100);
        members.push(r#""k7":1"#.into());
        let text = format!("{{{}}}", members.join(","));
        assert_eq!(check_strict(&text), Err(dup("k7", "")));
        let unique = format!("{{{}}}", keys(5000).join(","));
        assert_eq!(check_strict(&unique), Ok(()));
        // Escaped keys are compared unescaped, also in large objects.
        let mut members = keys(SMALL_OBJECT + 1);
        members.push(r#""\u006b1":1"#.into());
        same_verdict(&format!("{{{}}}", members.join(",")));
    }

    #[test]
    fn typed_reading_matches_the_value_route() {
        #[derive(serde::Deserialize, Debug, PartialEq)]
        struct T {
            xs: Vec<f64>,
            n: Option<i64>,
        }
        let text = r#"{"xs":[0, -0, 1, 18446744073709551615, 18446744073709551616,
            9007199254740993, 2.5e-3, 1e308, 5e-324, 2e-324, 1e-400, 333333333.33333329, 0.1,
            123456789012345678901234567890, 2.2250738585072011e-308, -9223372036854775809],
            "n": -5}"#;
        let typed: T = read_strict(text).expect("valid");
        let via_value: T = serde_json::from_value(parse_strict(text).expect("valid")).expect("T");
        let bits = |t: &T| t.xs.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&typed), bits(&via_value));
        assert_eq!(typed.n, Some(-5));
        // The strict rules come first; a typed error names the field.
        assert!(matches!(
            read_strict::<T>(r#"{"xs":[],"xs":[1]}"#),
            Err(ReadError::Strict(StrictJsonError::DuplicateKey { .. }))
        ));
        match read_strict::<T>(r#"{"xs":[1,"a"]}"#) {
            Err(ReadError::Typed(e)) => {
                assert_eq!(e.path().to_string(), "xs[1]");
                assert!(
                    e.inner().to_string().ends_with("at line 1 column 12"),
                    "{e}"
                );
                assert!(!message_without_position(e.inner()).contains("line"));
            }
            other => panic!("{other:?}"),
        }
    }

    /// Any JSON, with any `f64`, `i64` and `u64` as numbers.
    fn any_json() -> impl Strategy<Value = Value> {
        let numbers = prop_oneof![
            any::<f64>().prop_map(Value::from),
            any::<i64>().prop_map(Value::from),
            any::<u64>().prop_map(Value::from),
        ];
        super::tree::any_json_of(numbers.boxed(), 6, 64, 8)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(1000))]

        #[test]
        fn round_trips_like_serde_json(value in any_json()) {
            for text in [serde_json::to_string(&value), serde_json::to_string_pretty(&value)] {
                let text = text.expect("serialisable");
                let strict = parse_strict(&text).expect("valid document");
                prop_assert_eq!(&strict, &value);
                let loose = serde_json::from_str::<Value>(&text).ok();
                prop_assert_eq!(Some(strict), loose);
            }
        }

        #[test]
        fn check_strict_agrees_on_any_document(value in any_json()) {
            let text = serde_json::to_string(&value).expect("serialisable");
            prop_assert_eq!(check_strict(&text), Ok(()));
        }

        #[test]
        fn check_strict_agrees_on_hostile_text(text in "[\\[\\]{}\":,a-c0-9.eE+\\- \\\\u]{0,64}") {
            prop_assert_eq!(check_strict(&text).err(), parse_strict(&text).err());
        }

        #[test]
        fn hostile_text_never_panics(text in "[\\[\\]{}\":,a-c0-9.eE+\\- \\\\u]{0,64}") {
            // Whatever strict accepts, serde_json reads the same way.
            if let Ok(strict) = parse_strict(&text) {
                prop_assert_eq!(Some(strict), serde_json::from_str::<Value>(&text).ok());
            }
        }
    }
}
