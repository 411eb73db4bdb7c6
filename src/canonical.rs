//! RFC 8785 JSON Canonicalization Scheme (JCS) encoder, and the SHA-256 hex
//! digest ([`sha256_hex`]) taken over its bytes (TRUSTED).
//!
//! A certificate is hashed (SHA-256) and signed (Ed25519) over its canonical
//! bytes (and scenarios and plans are hashed over them), so two parties that hold the same JSON value must produce exactly the
//! same bytes. This module is that encoder and nothing else. Users: the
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
//!   IEEE-754 double (§3.2.2.3), including its round-half-even choice of
//!   digits. Integers stored as `i64`/`u64` are converted to `f64`; one whose
//!   canonical text would then differ from its own (e.g. 2^53 + 1) is an
//!   error, never a silent rounding.
//!
//! Two entry points give the same bytes: [`to_canonical_bytes`] for a
//! [`Value`] a producer holds, and [`canonical_text`] /
//! [`canonical_members`] for untrusted text, read by the strict reader
//! ([`crate::json::build_strict`], its size, depth and duplicate-key rules)
//! straight into canonical text, without building a tree: its memory stays
//! a small multiple of the input whatever the input's shape (a tree of
//! small objects costs some 90 bytes per input byte). `verify` hashes and
//! checks the signature this way before it builds anything.

use serde_json::{Map, Number, Value};

use crate::json::{Build, BuildError, StrictJsonError};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;

/// Lower-case hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in digest {
        s.push_str(&format!("{b:02x}"));
    }
    s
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
    /// A number that is not a finite double (NaN, infinity, or a
    /// representation serde_json cannot turn into `f64`).
    #[error("number {repr} is not a finite IEEE-754 double")]
    NotFinite {
        /// The number as serde_json prints it.
        repr: String,
    },
}

/// The RFC 8785 canonical form of `value`, as a string.
pub fn to_canonical_string(value: &Value) -> Result<String, CanonicalError> {
    let mut out = String::new();
    write_value(&mut out, value)?;
    Ok(out)
}

/// The RFC 8785 canonical form of `value`, as the UTF-8 bytes to hash or sign.
pub fn to_canonical_bytes(value: &Value) -> Result<Vec<u8>, CanonicalError> {
    to_canonical_string(value).map(String::into_bytes)
}

/// The ECMAScript `Number.prototype.toString` form of a finite double
/// (RFC 8785 §3.2.2.3): shortest round-trip digits, `-0` written as `0`.
pub fn format_f64(x: f64) -> Result<String, CanonicalError> {
    if !x.is_finite() {
        return Err(CanonicalError::NotFinite {
            repr: x.to_string(),
        });
    }
    let mut out = String::new();
    push_f64(&mut out, x);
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

impl From<BuildError<CanonicalError>> for TextError {
    fn from(e: BuildError<CanonicalError>) -> TextError {
        match e {
            BuildError::Json(e) => TextError::Json(e),
            BuildError::Build(e) => TextError::Canonical(e),
        }
    }
}

/// A value read from text as its canonical form; the document's own object
/// is kept as its members, so one can be left out ([`CanonicalMembers`]).
enum Canon {
    Text(String),
    Root(CanonMembers),
}

impl Canon {
    fn into_text(self) -> String {
        match self {
            Canon::Text(t) => t,
            Canon::Root(m) => m.joined(None),
        }
    }
}

/// The members of an object being read into canonical text: every key and
/// value text in one buffer (no allocation per member), spans into it, and
/// key hashes for the duplicate check.
#[derive(Default)]
struct CanonMembers {
    buf: String,
    /// `(key start, key end = value start, value end)` in `buf`.
    spans: Vec<(usize, usize, usize)>,
    /// Key hash → index of the first member with it (a hash shared by
    /// another key sends the duplicate check to a scan).
    first: std::collections::HashMap<u64, usize>,
}

impl CanonMembers {
    fn key(&self, i: usize) -> &str {
        &self.buf[self.spans[i].0..self.spans[i].1]
    }

    fn value(&self, i: usize) -> &str {
        &self.buf[self.spans[i].1..self.spans[i].2]
    }

    fn hash(key: &str) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        key.hash(&mut h);
        h.finish()
    }

    /// Puts the members in the order of RFC 8785: keys as UTF-16 code units.
    fn sort(&mut self) {
        let mut spans = std::mem::take(&mut self.spans);
        spans.sort_by(|a, b| {
            let key = |s: &(usize, usize, usize)| self.buf[s.0..s.1].encode_utf16();
            key(a).cmp(key(b))
        });
        self.spans = spans;
    }

    /// `{"k":v,…}` of the (sorted) members, without `omit`.
    fn joined(&self, omit: Option<&str>) -> String {
        let mut out = String::with_capacity(self.buf.len() + 4 * self.spans.len() + 2);
        out.push('{');
        for i in (0..self.spans.len()).filter(|&i| Some(self.key(i)) != omit) {
            if out.len() > 1 {
                out.push(',');
            }
            push_string(&mut out, self.key(i));
            out.push(':');
            out.push_str(self.value(i));
        }
        out.push('}');
        out
    }
}

impl Build for Canon {
    type Error = CanonicalError;
    type Members = CanonMembers;
    type Items = String;
    fn null() -> Canon {
        Canon::Text("null".into())
    }
    fn bool(v: bool) -> Canon {
        Canon::Text(if v { "true" } else { "false" }.into())
    }
    fn number(n: Number) -> Result<Canon, CanonicalError> {
        let mut out = String::new();
        push_f64(&mut out, number_to_f64(&n)?);
        Ok(Canon::Text(out))
    }
    fn float(v: f64) -> Result<Canon, CanonicalError> {
        format_f64(v).map(Canon::Text)
    }
    fn string(s: String) -> Canon {
        let mut out = String::with_capacity(s.len() + 2);
        push_string(&mut out, &s);
        Canon::Text(out)
    }
    fn push(items: &mut String, item: Canon) {
        items.push(if items.is_empty() { '[' } else { ',' });
        items.push_str(&item.into_text());
    }
    fn array(mut items: String) -> Result<Canon, CanonicalError> {
        if items.is_empty() {
            items.push('[');
        }
        items.push(']');
        Ok(Canon::Text(items))
    }
    fn has(members: &CanonMembers, key: &str) -> bool {
        match members.first.get(&CanonMembers::hash(key)) {
            None => false,
            Some(&i) if members.key(i) == key => true,
            Some(_) => (0..members.spans.len()).any(|i| members.key(i) == key),
        }
    }
    fn insert(members: &mut CanonMembers, key: String, value: Canon) {
        let start = members.buf.len();
        members.buf.push_str(&key);
        let mid = members.buf.len();
        members.buf.push_str(&value.into_text());
        let index = members.spans.len();
        members.spans.push((start, mid, members.buf.len()));
        members
            .first
            .entry(CanonMembers::hash(&key))
            .or_insert(index);
    }
    fn object(mut members: CanonMembers, depth: usize) -> Result<Canon, CanonicalError> {
        members.sort();
        Ok(if depth == 0 {
            Canon::Root(members)
        } else {
            Canon::Text(members.joined(None))
        })
    }
}

/// The canonical form of the JSON document `text`, read strictly and
/// without a tree: the same bytes as [`to_canonical_bytes`] of the value
/// [`crate::json::parse_strict`] would give.
pub fn canonical_text(text: &str) -> Result<String, TextError> {
    Ok(crate::json::build_strict::<Canon>(text)?.into_text())
}

/// A document object's members in canonical order, each with the canonical
/// text of its value ([`canonical_members`]).
pub struct CanonicalMembers(CanonMembers);

impl CanonicalMembers {
    /// The canonical text of member `key`'s value.
    pub fn get(&self, key: &str) -> Option<&str> {
        (0..self.0.spans.len())
            .find(|&i| self.0.key(i) == key)
            .map(|i| self.0.value(i))
    }

    /// The member names, in canonical order.
    pub fn keys(&self) -> impl Iterator<Item = &str> {
        (0..self.0.spans.len()).map(|i| self.0.key(i))
    }

    /// The canonical form of the object without member `omit`.
    pub fn canonical_without(&self, omit: &str) -> String {
        self.0.joined(Some(omit))
    }
}

/// The members of the JSON object `text` (read as [`canonical_text`]
/// reads), or `None` if the document is not an object.
pub fn canonical_members(text: &str) -> Result<Option<CanonicalMembers>, TextError> {
    Ok(match crate::json::build_strict::<Canon>(text)? {
        Canon::Root(m) => Some(CanonicalMembers(m)),
        Canon::Text(_) => None,
    })
}

fn write_value(out: &mut String, value: &Value) -> Result<(), CanonicalError> {
    match value {
        Value::Null => out.push_str("null"),
        Value::Bool(true) => out.push_str("true"),
        Value::Bool(false) => out.push_str("false"),
        Value::Number(n) => push_f64(out, number_to_f64(n)?),
        Value::String(s) => push_string(out, s),
        Value::Array(items) => {
            out.push('[');
            for (i, item) in items.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_value(out, item)?;
            }
            out.push(']');
        }
        Value::Object(map) => write_object(out, map)?,
    }
    Ok(())
}

fn write_object(out: &mut String, map: &Map<String, Value>) -> Result<(), CanonicalError> {
    let mut members: Vec<(&String, &Value)> = map.iter().collect();
    members.sort_by(|a, b| a.0.encode_utf16().cmp(b.0.encode_utf16()));
    out.push('{');
    for (i, (key, item)) in members.into_iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        push_string(out, key);
        out.push(':');
        write_value(out, item)?;
    }
    out.push('}');
    Ok(())
}

/// The double a JSON number stands for, refusing any integer that would change.
fn number_to_f64(n: &Number) -> Result<f64, CanonicalError> {
    // Accept the integer if the nearest double is exactly it, or if the
    // integer's decimal text is already the canonical text of that double
    // (as `89126860329840530` is: canonical output of a double between 2^53
    // and 1e21 reads back as such an integer, and must canonicalise to
    // itself). Anything else would be silently changed, so is an error.
    let exact = |wide: i128, x: f64| {
        // `x as i128` is exact for every finite double below 2^127 in size, and
        // an i64/u64 converts to at most 2^64, so this compares exactly.
        if x as i128 == wide || format_f64(x).ok() == Some(wide.to_string()) {
            Ok(x)
        } else {
            Err(CanonicalError::InexactInteger {
                value: wide.to_string(),
            })
        }
    };
    if let Some(i) = n.as_i64() {
        exact(i128::from(i), i as f64)
    } else if let Some(u) = n.as_u64() {
        exact(i128::from(u), u as f64)
    } else {
        match n.as_f64() {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(CanonicalError::NotFinite {
                repr: n.to_string(),
            }),
        }
    }
}

/// Appends the ECMAScript form of a finite double.
fn push_f64(out: &mut String, x: f64) {
    if x == 0.0 {
        out.push('0'); // both +0 and -0
        return;
    }
    if x < 0.0 {
        out.push('-');
    }
    let (digits, exp10) = ecma_digits(x.abs());
    let digits = digits.as_str();
    // Lay the digits out by ECMA-262 Number::toString: value = 0.d1..dk × 10^n.
    let k = digits.len() as i32;
    let n = exp10 + 1;
    if k <= n && n <= 21 {
        out.push_str(digits);
        out.extend(std::iter::repeat_n('0', (n - k) as usize));
    } else if 0 < n && n <= 21 {
        let (int_part, frac_part) = digits.split_at(n as usize);
        out.push_str(int_part);
        out.push('.');
        out.push_str(frac_part);
    } else if -6 < n && n <= 0 {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', (-n) as usize));
        out.push_str(digits);
    } else {
        let (first, rest) = digits.split_at(1);
        out.push_str(first);
        if !rest.is_empty() {
            out.push('.');
            out.push_str(rest);
        }
        let sign = if n < 1 { '-' } else { '+' };
        let _ = write!(out, "e{sign}{}", (n - 1).unsigned_abs());
    }
}

/// The shortest round-trip decimal digits of a finite positive double as
/// ECMAScript chooses them, without trailing zeros, and the exponent of the
/// first digit (value ≈ d1.d2..dk × 10^exp).
///
/// Rust's `{:e}` gives the shortest digits closest to the value, as
/// ECMAScript does, but when the value lies exactly halfway between two such
/// digit strings (RFC 8785 Appendix B: 0x43143ff3c1cb0959 is exactly
/// 1424953923781206.25) ECMAScript takes the even one and Rust may not.
fn ecma_digits(ax: f64) -> (String, i32) {
    if !may_tie(ax) {
        return split_sci(&format!("{ax:e}"));
    }
    ecma_digits_exact(ax)
}

/// [`ecma_digits`] without the [`may_tie`] filter.
fn ecma_digits_exact(ax: f64) -> (String, i32) {
    let (digits, exp) = split_sci(&format!("{ax:e}"));
    let k = digits.len();
    // A tie is x = (P + 1/2)·10^q with q = exp − k + 1, P an integer, i.e.
    // x = (2P + 1)·5^q·2^(q − 1). For q ≥ 1 that is an integer; for q ≤ 0,
    // x·2^(1 − q) = (2P + 1)/5^(−q) is dyadic with a power-of-5 denominator,
    // hence an integer. Scaling by a power of two is exact (no underflow:
    // the factor is ≥ 2); if either test fails there is no tie, which is
    // almost always the case, and the slow exact probes below are skipped.
    let q = exp - k as i32 + 1;
    let scaled = if q >= 1 {
        Some(ax)
    } else if 1 - q <= 1023 {
        Some(ax * 2f64.powi(1 - q))
    } else {
        None
    };
    if let Some(y) = scaled {
        if y.is_finite() && y.fract() != 0.0 {
            return (digits, exp);
        }
    }
    // A tie needs the exact value to be `p5` with p of k digits. Probe with
    // k + 2 correctly rounded digits first, then confirm with all the digits
    // (a double has at most 767 significant decimal digits).
    let (probe, probe_exp) = split_sci(&format!("{ax:.prec$e}", prec = k + 1));
    let lower = match probe.strip_suffix('5') {
        Some(p) if probe_exp == exp && p.len() == k => p.to_string(),
        _ => return (digits, exp),
    };
    let (exact, exact_exp) = split_sci(&format!("{ax:.800e}"));
    if exact_exp != exp
        || exact.len() != k + 1
        || !exact.starts_with(&lower)
        || !exact.ends_with('5')
    {
        return (digits, exp);
    }
    let (even, even_exp) = if lower.ends_with(['0', '2', '4', '6', '8']) {
        (lower, exp)
    } else {
        increment(&lower, exp)
    };
    let (even, even_exp) = trim_zeros(even, even_exp);
    if even == digits && even_exp == exp {
        return (digits, exp);
    }
    // Use the even neighbour only if it reads back as the same double.
    let shift = even_exp - (even.len() as i32 - 1);
    match format!("{even}e{shift}").parse::<f64>() {
        Ok(back) if back == ax => (even, even_exp),
        _ => (digits, exp),
    }
}

/// Whether the exact decimal value of the finite positive double `ax` has
/// at most 18 significant digits — a necessary condition for a tie between
/// two shortest digit strings of at most 17 digits. `ax = m·2^e` with `m`
/// odd: for `e ≥ 0` the value is an integer whose shortest digits are exact
/// or end in an even digit (no tie); for `e = −q < 0` its exact digits are
/// those of the odd integer `m·5^q`, more than 18 of them once
/// `m·5^q ≥ 10^18` (always for `q ≥ 26`). This skips the two slow exact
/// formattings below for nearly every double.
fn may_tie(ax: f64) -> bool {
    let bits = ax.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let frac = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if biased == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), biased - 1075)
    };
    if m == 0 {
        return false;
    }
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i32;
    if e >= 0 {
        return false;
    }
    let q = (-e) as u32;
    if q >= 26 {
        return false;
    }
    (m as u128) * 5u128.pow(q) < 1_000_000_000_000_000_000u128
}

/// Splits Rust's `{:e}` output `d.ddde-x` into its digits (trailing zeros
/// removed, at least one digit) and its exponent; never fails.
fn split_sci(sci: &str) -> (String, i32) {
    let (mantissa, exponent) = sci.split_once('e').unwrap_or((sci, "0"));
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    trim_zeros(digits, exponent.parse().unwrap_or(0))
}

fn trim_zeros(mut digits: String, exp: i32) -> (String, i32) {
    while digits.len() > 1 && digits.ends_with('0') {
        digits.pop();
    }
    (digits, exp)
}

/// The digit string one unit in its last place larger (`199` → `200`,
/// `99` → `100` with the exponent raised by one).
fn increment(digits: &str, exp: i32) -> (String, i32) {
    let nines = digits.len() - digits.trim_end_matches('9').len();
    let head = &digits[..digits.len() - nines];
    match head.chars().last().and_then(|d| d.to_digit(10)) {
        Some(d) => {
            let bumped = format!("{}{}", &head[..head.len() - 1], d + 1);
            (bumped + &"0".repeat(nines), exp)
        }
        None => ("1".to_string() + &"0".repeat(nines - 1), exp + 1),
    }
}

/// Appends a JSON string literal escaped per RFC 8785 §3.2.2.2.
fn push_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\u{8}' => out.push_str("\\b"),
            '\t' => out.push_str("\\t"),
            '\n' => out.push_str("\\n"),
            '\u{c}' => out.push_str("\\f"),
            '\r' => out.push_str("\\r"),
            c if c < '\u{20}' => {
                let _ = write!(out, "\\u{:04x}", u32::from(c));
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

/// Writes the canonical form of a serialisable value (the bytes of
/// [`to_canonical_string`] of `serde_json::to_value(value)`) to `out`, as
/// it goes: no tree and no buffer of the text (issue 12: a scenario's tree
/// cost some 100 bytes a hull point). Each object is serialised once to
/// learn its keys and then once per key, in canonical order, writing only
/// that member, so only the keys are ever held. An error (a shape the tree
/// would map in ways this does not follow: enum variants with data outside
/// `flatten`, byte strings, keys that are not strings, a key twice) means
/// "take the tree": callers fall back to [`to_canonical_string`].
pub fn write_canonical<T: serde::Serialize + ?Sized>(
    value: &T,
    out: &mut dyn std::fmt::Write,
) -> Result<(), StreamError> {
    match value.serialize(stream::Keys)? {
        Some(mut keys) => {
            keys.sort_by(|a, b| a.encode_utf16().cmp(b.encode_utf16()));
            if keys.windows(2).any(|w| w[0] == w[1]) {
                return Err(StreamError("a key twice".into()));
            }
            put(out, "{")?;
            for (i, key) in keys.iter().enumerate() {
                let mut text = String::new();
                if i > 0 {
                    text.push(',');
                }
                push_string(&mut text, key);
                text.push(':');
                put(out, &text)?;
                value.serialize(stream::Pick { key, out })?;
            }
            put(out, "}")
        }
        None => value.serialize(stream::Direct { out }),
    }
}

/// Lower-case hex SHA-256 of [`write_canonical`]'s bytes, hashed as written.
pub fn sha256_of_serialized<T: serde::Serialize + ?Sized>(
    value: &T,
) -> Result<String, StreamError> {
    struct Hasher(Sha256);
    impl std::fmt::Write for Hasher {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            self.0.update(s.as_bytes());
            Ok(())
        }
    }
    let mut h = Hasher(Sha256::new());
    write_canonical(value, &mut h)?;
    let mut s = String::with_capacity(64);
    for b in h.0.finalize() {
        s.push_str(&format!("{b:02x}"));
    }
    Ok(s)
}

/// Why [`write_canonical`] did not write a value (the caller takes the
/// tree instead).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("no streamed canonical form: {0}")]
pub struct StreamError(String);

impl serde::ser::Error for StreamError {
    fn custom<M: std::fmt::Display>(msg: M) -> Self {
        StreamError(msg.to_string())
    }
}

fn put(out: &mut dyn std::fmt::Write, s: &str) -> Result<(), StreamError> {
    out.write_str(s)
        .map_err(|_| StreamError("the output refused".into()))
}

/// The three passes of [`write_canonical`]: [`stream::Keys`] (an object's
/// keys, or `None` for any other value), [`stream::Pick`] (one member's
/// value of an object) and [`stream::Direct`] (a value that is not an
/// object).
mod stream {
    use super::{number_to_f64, push_f64, push_string, put, write_canonical, StreamError};
    use serde::ser::{self, Impossible, Serialize};
    use serde_json::Number;
    use std::fmt::Write;

    type R<T> = Result<T, StreamError>;

    fn unsupported<T>(what: &str) -> R<T> {
        Err(StreamError(format!("{what} is not streamed")))
    }

    /// A map key as the tree holds it (a string).
    fn key_text<T: Serialize + ?Sized>(key: &T) -> R<String> {
        match serde_json::to_value(key) {
            Ok(serde_json::Value::String(s)) => Ok(s),
            _ => unsupported("a key that is not a string"),
        }
    }

    /// Every scalar method of a serializer in terms of `$scalar(text)`
    /// (the canonical text of the scalar).
    macro_rules! scalars {
        () => {
            fn serialize_bool(self, v: bool) -> R<Self::Ok> {
                self.scalar(if v { "true" } else { "false" })
            }
            fn serialize_i8(self, v: i8) -> R<Self::Ok> {
                self.serialize_i64(v.into())
            }
            fn serialize_i16(self, v: i16) -> R<Self::Ok> {
                self.serialize_i64(v.into())
            }
            fn serialize_i32(self, v: i32) -> R<Self::Ok> {
                self.serialize_i64(v.into())
            }
            fn serialize_i64(self, v: i64) -> R<Self::Ok> {
                self.number(Number::from(v))
            }
            fn serialize_u8(self, v: u8) -> R<Self::Ok> {
                self.serialize_u64(v.into())
            }
            fn serialize_u16(self, v: u16) -> R<Self::Ok> {
                self.serialize_u64(v.into())
            }
            fn serialize_u32(self, v: u32) -> R<Self::Ok> {
                self.serialize_u64(v.into())
            }
            fn serialize_u64(self, v: u64) -> R<Self::Ok> {
                self.number(Number::from(v))
            }
            fn serialize_f32(self, v: f32) -> R<Self::Ok> {
                self.serialize_f64(v.into())
            }
            fn serialize_f64(self, v: f64) -> R<Self::Ok> {
                // The tree holds a non-finite double as `null`.
                match Number::from_f64(v) {
                    Some(n) => self.number(n),
                    None => self.scalar("null"),
                }
            }
            fn serialize_char(self, v: char) -> R<Self::Ok> {
                self.serialize_str(v.encode_utf8(&mut [0; 4]))
            }
            fn serialize_str(self, v: &str) -> R<Self::Ok> {
                let mut text = String::with_capacity(v.len() + 2);
                push_string(&mut text, v);
                self.scalar(&text)
            }
            fn serialize_bytes(self, _: &[u8]) -> R<Self::Ok> {
                unsupported("a byte string")
            }
            fn serialize_none(self) -> R<Self::Ok> {
                self.scalar("null")
            }
            fn serialize_unit(self) -> R<Self::Ok> {
                self.scalar("null")
            }
            fn serialize_unit_struct(self, _: &'static str) -> R<Self::Ok> {
                self.scalar("null")
            }
            fn serialize_unit_variant(
                self,
                _: &'static str,
                _: u32,
                variant: &'static str,
            ) -> R<Self::Ok> {
                self.serialize_str(variant)
            }
            fn serialize_newtype_variant<T: Serialize + ?Sized>(
                self,
                _: &'static str,
                _: u32,
                _: &'static str,
                _: &T,
            ) -> R<Self::Ok> {
                unsupported("an enum variant with data")
            }
            fn serialize_tuple_variant(
                self,
                _: &'static str,
                _: u32,
                _: &'static str,
                _: usize,
            ) -> R<Self::SerializeTupleVariant> {
                unsupported("an enum variant with data")
            }
            fn serialize_struct_variant(
                self,
                _: &'static str,
                _: u32,
                _: &'static str,
                _: usize,
            ) -> R<Self::SerializeStructVariant> {
                unsupported("an enum variant with data")
            }
        };
    }

    /// An object's keys (`Some`), or `None` for any other value.
    pub(super) struct Keys;

    /// The keys of the object being serialised (a map's pending key is
    /// taken from its entry).
    pub(super) struct KeyList(Vec<String>);

    impl Keys {
        fn scalar(self, _: &str) -> R<Option<Vec<String>>> {
            Ok(None)
        }
        fn number(self, _: Number) -> R<Option<Vec<String>>> {
            Ok(None)
        }
    }

    impl ser::Serializer for Keys {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        type SerializeSeq = Ignore;
        type SerializeTuple = Ignore;
        type SerializeTupleStruct = Ignore;
        type SerializeTupleVariant = Impossible<Self::Ok, StreamError>;
        type SerializeMap = KeyList;
        type SerializeStruct = KeyList;
        type SerializeStructVariant = Impossible<Self::Ok, StreamError>;
        scalars!();
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R<Self::Ok> {
            v.serialize(self)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            v: &T,
        ) -> R<Self::Ok> {
            v.serialize(self)
        }
        fn serialize_seq(self, _: Option<usize>) -> R<Ignore> {
            Ok(Ignore)
        }
        fn serialize_tuple(self, _: usize) -> R<Ignore> {
            Ok(Ignore)
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> R<Ignore> {
            Ok(Ignore)
        }
        fn serialize_map(self, _: Option<usize>) -> R<KeyList> {
            Ok(KeyList(Vec::new()))
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> R<KeyList> {
            Ok(KeyList(Vec::new()))
        }
    }

    /// The items of a list, skipped (only objects have keys).
    pub(super) struct Ignore;

    impl ser::SerializeSeq for Ignore {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        fn serialize_element<T: Serialize + ?Sized>(&mut self, _: &T) -> R<()> {
            Ok(())
        }
        fn end(self) -> R<Self::Ok> {
            Ok(None)
        }
    }

    impl ser::SerializeTuple for Ignore {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        fn serialize_element<T: Serialize + ?Sized>(&mut self, _: &T) -> R<()> {
            Ok(())
        }
        fn end(self) -> R<Self::Ok> {
            Ok(None)
        }
    }

    impl ser::SerializeTupleStruct for Ignore {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        fn serialize_field<T: Serialize + ?Sized>(&mut self, _: &T) -> R<()> {
            Ok(())
        }
        fn end(self) -> R<Self::Ok> {
            Ok(None)
        }
    }

    impl ser::SerializeMap for KeyList {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> R<()> {
            self.0.push(key_text(key)?);
            Ok(())
        }
        fn serialize_value<T: Serialize + ?Sized>(&mut self, _: &T) -> R<()> {
            Ok(())
        }
        fn end(self) -> R<Self::Ok> {
            Ok(Some(self.0))
        }
    }

    impl ser::SerializeStruct for KeyList {
        type Ok = Option<Vec<String>>;
        type Error = StreamError;
        fn serialize_field<T: Serialize + ?Sized>(&mut self, key: &'static str, _: &T) -> R<()> {
            self.0.push(key.to_string());
            Ok(())
        }
        fn end(self) -> R<Self::Ok> {
            Ok(Some(self.0))
        }
    }

    /// Writes the value of member `key` of the object being serialised.
    pub(super) struct Pick<'a, 'o> {
        pub(super) key: &'a str,
        pub(super) out: &'a mut (dyn Write + 'o),
    }

    /// [`Pick`] inside the object, with a map's pending key.
    pub(super) struct Picking<'a, 'o> {
        key: &'a str,
        out: &'a mut (dyn Write + 'o),
        pending: Option<String>,
    }

    impl Pick<'_, '_> {
        fn scalar(self, _: &str) -> R<()> {
            unsupported("a member of a value that is not an object")
        }
        fn number(self, _: Number) -> R<()> {
            unsupported("a member of a value that is not an object")
        }
    }

    impl<'a, 'o> ser::Serializer for Pick<'a, 'o> {
        type Ok = ();
        type Error = StreamError;
        type SerializeSeq = Impossible<(), StreamError>;
        type SerializeTuple = Impossible<(), StreamError>;
        type SerializeTupleStruct = Impossible<(), StreamError>;
        type SerializeTupleVariant = Impossible<(), StreamError>;
        type SerializeMap = Picking<'a, 'o>;
        type SerializeStruct = Picking<'a, 'o>;
        type SerializeStructVariant = Impossible<(), StreamError>;
        scalars!();
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R<()> {
            v.serialize(self)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R<()> {
            v.serialize(self)
        }
        fn serialize_seq(self, _: Option<usize>) -> R<Self::SerializeSeq> {
            unsupported("a member of a list")
        }
        fn serialize_tuple(self, _: usize) -> R<Self::SerializeTuple> {
            unsupported("a member of a list")
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> R<Self::SerializeTuple> {
            unsupported("a member of a list")
        }
        fn serialize_map(self, _: Option<usize>) -> R<Picking<'a, 'o>> {
            Ok(Picking {
                key: self.key,
                out: self.out,
                pending: None,
            })
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> R<Picking<'a, 'o>> {
            self.serialize_map(None)
        }
    }

    impl ser::SerializeMap for Picking<'_, '_> {
        type Ok = ();
        type Error = StreamError;
        fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> R<()> {
            self.pending = Some(key_text(key)?);
            Ok(())
        }
        fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> R<()> {
            if self.pending.take().as_deref() == Some(self.key) {
                write_canonical(value, self.out)?;
            }
            Ok(())
        }
        fn end(self) -> R<()> {
            Ok(())
        }
    }

    impl ser::SerializeStruct for Picking<'_, '_> {
        type Ok = ();
        type Error = StreamError;
        fn serialize_field<T: Serialize + ?Sized>(
            &mut self,
            key: &'static str,
            value: &T,
        ) -> R<()> {
            if key == self.key {
                write_canonical(value, self.out)?;
            }
            Ok(())
        }
        fn end(self) -> R<()> {
            Ok(())
        }
    }

    /// Writes a value that is not an object (its items through
    /// [`write_canonical`]).
    pub(super) struct Direct<'a, 'o> {
        pub(super) out: &'a mut (dyn Write + 'o),
    }

    /// The items of a list being written (`first`: none written yet).
    pub(super) struct Items<'a, 'o> {
        out: &'a mut (dyn Write + 'o),
        first: bool,
    }

    impl Direct<'_, '_> {
        fn scalar(self, text: &str) -> R<()> {
            put(self.out, text)
        }
        fn number(self, n: Number) -> R<()> {
            let x = number_to_f64(&n).map_err(|e| StreamError(e.to_string()))?;
            let mut text = String::new();
            push_f64(&mut text, x);
            put(self.out, &text)
        }
    }

    impl<'a, 'o> ser::Serializer for Direct<'a, 'o> {
        type Ok = ();
        type Error = StreamError;
        type SerializeSeq = Items<'a, 'o>;
        type SerializeTuple = Items<'a, 'o>;
        type SerializeTupleStruct = Items<'a, 'o>;
        type SerializeTupleVariant = Impossible<(), StreamError>;
        type SerializeMap = Impossible<(), StreamError>;
        type SerializeStruct = Impossible<(), StreamError>;
        type SerializeStructVariant = Impossible<(), StreamError>;
        scalars!();
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> R<()> {
            v.serialize(self)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(self, _: &'static str, v: &T) -> R<()> {
            v.serialize(self)
        }
        fn serialize_seq(self, _: Option<usize>) -> R<Items<'a, 'o>> {
            put(self.out, "[")?;
            Ok(Items {
                out: self.out,
                first: true,
            })
        }
        fn serialize_tuple(self, _: usize) -> R<Items<'a, 'o>> {
            self.serialize_seq(None)
        }
        fn serialize_tuple_struct(self, _: &'static str, _: usize) -> R<Items<'a, 'o>> {
            self.serialize_seq(None)
        }
        fn serialize_map(self, _: Option<usize>) -> R<Self::SerializeMap> {
            unsupported("an object outside the keys pass")
        }
        fn serialize_struct(self, _: &'static str, _: usize) -> R<Self::SerializeStruct> {
            unsupported("an object outside the keys pass")
        }
    }

    impl Items<'_, '_> {
        fn item<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
            if !std::mem::take(&mut self.first) {
                put(self.out, ",")?;
            }
            write_canonical(v, self.out)
        }
    }

    impl ser::SerializeSeq for Items<'_, '_> {
        type Ok = ();
        type Error = StreamError;
        fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
            self.item(v)
        }
        fn end(self) -> R<()> {
            put(self.out, "]")
        }
    }

    impl ser::SerializeTuple for Items<'_, '_> {
        type Ok = ();
        type Error = StreamError;
        fn serialize_element<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
            self.item(v)
        }
        fn end(self) -> R<()> {
            put(self.out, "]")
        }
    }

    impl ser::SerializeTupleStruct for Items<'_, '_> {
        type Ok = ();
        type Error = StreamError;
        fn serialize_field<T: Serialize + ?Sized>(&mut self, v: &T) -> R<()> {
            self.item(v)
        }
        fn end(self) -> R<()> {
            put(self.out, "]")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use serde_json::json;

    fn canon(text: &str) -> String {
        let value: Value = serde_json::from_str(text).expect("test JSON parses");
        to_canonical_string(&value).expect("canonical form exists")
    }

    /// [`write_canonical`] of `v` is the canonical form of its tree.
    fn streamed_is_tree<T: serde::Serialize>(v: &T) -> String {
        let tree = to_canonical_string(&serde_json::to_value(v).unwrap()).unwrap();
        let mut streamed = String::new();
        write_canonical(v, &mut streamed).expect("streamed");
        assert_eq!(streamed, tree);
        assert_eq!(
            sha256_of_serialized(v).unwrap(),
            sha256_hex(tree.as_bytes())
        );
        tree
    }

    #[test]
    fn streamed_serialisation_is_the_trees_canonical_form() {
        use serde::Serialize;
        #[derive(Serialize)]
        #[serde(tag = "model")]
        enum Tagged {
            #[serde(rename = "b")]
            B { z: f64, a: Vec<Vec<f64>> },
        }
        #[derive(Serialize)]
        enum Shape {
            #[serde(rename = "box")]
            Box(Inner),
            #[serde(rename = "convex")]
            Convex { points: Vec<[f64; 2]> },
        }
        #[derive(Serialize)]
        struct Inner {
            lo: Vec<f64>,
            hi: Vec<f64>,
        }
        #[derive(Serialize)]
        struct Outer {
            name: String,
            #[serde(flatten)]
            shape: Shape,
            #[serde(skip_serializing_if = "Option::is_none")]
            active: Option<[f64; 2]>,
            tagged: Tagged,
            #[serde(rename = "\u{e000}")]
            private_use: u64,
            #[serde(rename = "\u{10000}")]
            astral: i64,
            unit: (),
            none: Option<u8>,
            text: &'static str,
            map: std::collections::BTreeMap<String, bool>,
        }
        let outer = |shape, active| Outer {
            name: "o\n\"1\u{1f}".into(),
            shape,
            active,
            tagged: Tagged::B {
                z: -0.0,
                a: vec![vec![1e21, 1e-7, 0.1], vec![]],
            },
            private_use: 1 << 53,
            astral: -5,
            unit: (),
            none: None,
            text: "\u{7f}é",
            map: [("b".to_string(), true), ("a".to_string(), false)].into(),
        };
        let text = streamed_is_tree(&outer(
            Shape::Convex {
                points: vec![[1.5, 2.0], [9e15, -3.0]],
            },
            Some([0.0, 1.0]),
        ));
        // UTF-16 order: U+10000 (a surrogate pair) before U+E000.
        assert!(text.find("\u{10000}").unwrap() < text.find("\u{e000}").unwrap());
        assert!(text.contains(r#""convex":{"points":[[1.5,2],[9000000000000000,-3]]}"#));
        streamed_is_tree(&outer(
            Shape::Box(Inner {
                lo: vec![0.0],
                hi: vec![1.0],
            }),
            None,
        ));
        streamed_is_tree(&vec![Some(1u8), None]);
        streamed_is_tree(&"x");
        // An integer without an exact double has no canonical form here
        // either (the caller's fallback reports it as the tree does).
        assert!(write_canonical(&((1u64 << 53) + 1), &mut String::new()).is_err());
        // Variants with data outside `flatten` are left to the tree.
        assert!(write_canonical(
            &Shape::Box(Inner {
                lo: vec![],
                hi: vec![]
            }),
            &mut String::new()
        )
        .is_err());
    }

    /// Checks a table of whitespace-separated `input expected` pairs.
    fn check_table(table: &str, read: impl Fn(&str) -> f64) {
        let tokens: Vec<&str> = table.split_whitespace().collect();
        assert!(tokens.len().is_multiple_of(2) && !tokens.is_empty());
        for pair in tokens.chunks(2) {
            let x = read(pair[0]);
            assert_eq!(format_f64(x).as_deref(), Ok(pair[1]), "{}", pair[0]);
            assert_eq!(to_canonical_string(&Value::from(x)).as_deref(), Ok(pair[1]));
        }
    }

    fn from_hex(hex: &str) -> f64 {
        f64::from_bits(u64::from_str_radix(hex, 16).expect("hex in table"))
    }

    #[test]
    fn appendix_b_numbers() {
        // RFC 8785 Appendix B (NaN and Infinity rows cannot be JSON values).
        check_table(
            "0000000000000000 0                        8000000000000000 0
             0000000000000001 5e-324                   8000000000000001 -5e-324
             7fefffffffffffff 1.7976931348623157e+308  ffefffffffffffff -1.7976931348623157e+308
             4340000000000000 9007199254740992         c340000000000000 -9007199254740992
             4430000000000000 295147905179352830000    44b52d02c7e14af5 9.999999999999997e+22
             44b52d02c7e14af6 1e+23                    44b52d02c7e14af7 1.0000000000000001e+23
             444b1ae4d6e2ef4e 999999999999999700000    444b1ae4d6e2ef4f 999999999999999900000
             444b1ae4d6e2ef50 1e+21                    3eb0c6f7a0b5ed8c 9.999999999999997e-7
             3eb0c6f7a0b5ed8d 0.000001                 41b3de4355555553 333333333.3333332
             41b3de4355555554 333333333.33333325       41b3de4355555555 333333333.3333333
             41b3de4355555556 333333333.3333334        41b3de4355555557 333333333.33333343
             becbf647612f3696 -0.0000033333333333333333
             43143ff3c1cb0959 1424953923781206.2",
            from_hex,
        );
    }

    #[test]
    fn the_tie_filter_keeps_the_appendix_b_tie() {
        // 1424953923781206.25 (RFC 8785 Appendix B) is a tie: it must reach
        // the slow path; typical coefficients do not.
        assert!(may_tie(f64::from_bits(0x43143ff3c1cb0959)));
        assert!(may_tie(0.5) && may_tie(0.25));
        assert!(!may_tie(0.1));
        assert!(!may_tie(0.8502118152785747));
        assert!(!may_tie(1e300) && !may_tie(3.0));
    }

    #[test]
    fn exact_ties_take_the_even_digit() {
        // Values exactly halfway between two shortest digit strings, where
        // Rust's `{:e}` rounds up; expected strings from Node.js `String(x)`.
        check_table(
            "42aeb698a4ec2e20 16884796913175.062   c2aeb698a4ec2e20 -16884796913175.062
             43015d3529895a02 610944689449792.2    41df1eef02ad4000 2088483850.7070312
             4304c949c4f19b52 731352276022122.2",
            from_hex,
        );
        assert_eq!(increment("199", 0), ("200".to_string(), 0));
        assert_eq!(increment("123", 0), ("124".to_string(), 0));
        assert_eq!(increment("99", 4), ("10".to_string(), 5));
    }

    #[test]
    fn number_layout_boundaries() {
        check_table(
            "1e20 100000000000000000000  1e21 1e+21  1e-7 1e-7  0.000001 0.000001
             123e-20 1.23e-18  1.5 1.5  -2.0 -2  100 100  0.1 0.1  -0.0 0  1e300 1e+300
             1.25e-300 1.25e-300  123456789 123456789  2.2250738585072014e-308 2.2250738585072014e-308
             4.5 4.5  0.002 0.002  1e-27 1e-27  1E30 1e+30  999999999999999999999 1e+21",
            |text| text.parse().expect("number in table"),
        );
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                format_f64(x),
                Err(CanonicalError::NotFinite { .. })
            ));
        }
    }

    #[test]
    fn integers_exact_or_rejected() {
        // Exact, or already the canonical text of their double: accepted.
        for (text, expected) in [
            ("0", "0"),
            ("-17", "-17"),
            ("9007199254740992", "9007199254740992"),
            ("1152921504606846976", "1152921504606847000"), // 2^60: shortest digits
            ("1152921504606847000", "1152921504606847000"),
            ("89126860329840530", "89126860329840530"),
            ("-89126860329840530", "-89126860329840530"),
            ("-9223372036854775808", "-9223372036854776000"),
            ("9223372036854775808", "9223372036854776000"),
        ] {
            let value: Value = serde_json::from_str(text).expect("integer");
            assert!(value.is_i64() || value.is_u64(), "{text}");
            assert_eq!(to_canonical_string(&value).as_deref(), Ok(expected));
        }
        // Would silently change: rejected.
        for text in "9007199254740993 -9007199254740993 89126860329840531 1152921504606846977
            18446744073709551615 9223372036854775807 -9223372036854775807"
            .split_whitespace()
        {
            let value: Value = serde_json::from_str(text).expect("integer");
            let value_text = text.to_string();
            let err = Err(CanonicalError::InexactInteger { value: value_text });
            assert_eq!(to_canonical_string(&value), err);
        }
        // Nested too: the error is not lost inside a container.
        assert!(to_canonical_bytes(&json!({"a": [1, {"b": u64::MAX}]})).is_err());
    }

    #[test]
    fn rfc_key_sorting_example() {
        // RFC 8785 §3.2.3.
        let input = r#"{
            "\u20ac": "Euro Sign",
            "\r": "Carriage Return",
            "\ufb33": "Hebrew Letter Dalet With Dagesh",
            "1": "One",
            "\ud83d\ude00": "Emoji: Grinning Face",
            "\u0080": "Control",
            "\u00f6": "Latin Small Letter O With Diaeresis"
        }"#;
        let expected = "{\"\\r\":\"Carriage Return\",\"1\":\"One\",\"\u{80}\":\"Control\",\
            \"\u{f6}\":\"Latin Small Letter O With Diaeresis\",\"\u{20ac}\":\"Euro Sign\",\
            \"\u{1f600}\":\"Emoji: Grinning Face\",\"\u{fb33}\":\"Hebrew Letter Dalet With Dagesh\"}";
        assert_eq!(canon(input), expected);
        // UTF-16 order differs from UTF-8 byte order here.
        assert!("\u{1f600}".as_bytes() > "\u{fb33}".as_bytes());
    }

    #[test]
    fn rfc_string_and_literal_example() {
        // RFC 8785 §3.2.2.
        let input = r#"{
            "numbers": [333333333.33333329, 1E30, 4.50, 2e-3, 0.000000000000000000000000001],
            "string": "\u20ac$\u000F\u000aA'\u0042\u0022\u005c\\\"\/",
            "literals": [null, true, false]
        }"#;
        let expected = r#"{"literals":[null,true,false],"numbers":[333333333.3333333,1e+30,4.5,0.002,1e-27],"string":"€$\u000f\nA'B\"\\\\\"/"}"#;
        assert_eq!(canon(input), expected);
    }

    #[test]
    fn string_escapes() {
        let s: String =
            (0u32..0x20).filter_map(char::from_u32).collect::<String>() + "\u{7f}\"\\/é😀";
        let expected =
            "\"\\u0000\\u0001\\u0002\\u0003\\u0004\\u0005\\u0006\\u0007\\b\\t\\n\\u000b\\f\\r\
            \\u000e\\u000f\\u0010\\u0011\\u0012\\u0013\\u0014\\u0015\\u0016\\u0017\\u0018\\u0019\
            \\u001a\\u001b\\u001c\\u001d\\u001e\\u001f\u{7f}\\\"\\\\/é😀\"";
        let got = to_canonical_string(&Value::String(s));
        assert_eq!(got.as_deref(), Ok(expected));
    }

    #[test]
    fn text_entry_points_follow_the_strict_reader() {
        // The strict reader's rules, and the encoder's number rules.
        assert!(matches!(
            canonical_text(r#"{"a":1,"a":2}"#),
            Err(TextError::Json(StrictJsonError::DuplicateKey { .. }))
        ));
        assert!(matches!(
            canonical_text(&"[".repeat(100_000)),
            Err(TextError::Json(StrictJsonError::TooDeep { .. }))
        ));
        assert!(matches!(
            canonical_text("9007199254740993"),
            Err(TextError::Canonical(CanonicalError::InexactInteger { .. }))
        ));
        assert!(matches!(canonical_text("[1,]"), Err(TextError::Json(_))));
        // The RFC's sorting example, and members of the document object.
        let text = r#"{"\u20ac":"Euro Sign","\r":"Carriage Return","\ufb33":"Hebrew","1":"One","\ud83d\ude00":"Emoji","\u0080":"Control","\u00f6":"o"}"#;
        let value: Value = serde_json::from_str(text).expect("json");
        let want = to_canonical_string(&value).expect("canonical");
        assert_eq!(canonical_text(text).expect("canonical"), want);
        let members = canonical_members(text).expect("ok").expect("object");
        let keys: Vec<&str> = members.keys().collect();
        assert_eq!(
            keys,
            [
                "\r",
                "1",
                "\u{80}",
                "\u{f6}",
                "\u{20ac}",
                "\u{1f600}",
                "\u{fb33}"
            ]
        );
        assert_eq!(members.get("1"), Some("\"One\""));
        assert_eq!(
            members.canonical_without("1"),
            to_canonical_string(&{
                let mut v = value.clone();
                v.as_object_mut().expect("object").remove("1");
                v
            })
            .expect("canonical")
        );
        assert_eq!(
            canonical_text(" [ 1.0 , -0 , 1e2 ] ").expect("ok"),
            "[1,0,100]"
        );
    }

    #[test]
    fn nested_objects_and_arrays() {
        let input = r#" { "z": [ 3, { "b": 1.0, "a": [ ] } , "x" ], "a": { "y": { }, "x": null },
                         "m": [ [ [ -0.0 ] ] ] } "#;
        assert_eq!(
            canon(input),
            r#"{"a":{"x":null,"y":{}},"m":[[[0]]],"z":[3,{"a":[],"b":1},"x"]}"#
        );
        for (value, text) in [(json!([]), "[]"), (json!({}), "{}"), (json!(""), "\"\"")] {
            assert_eq!(to_canonical_bytes(&value), Ok(text.as_bytes().to_vec()));
        }
    }

    fn any_finite_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            prop::num::f64::ANY,
            (0u64..1u64 << 52).prop_map(f64::from_bits), // subnormals and +0
            (0u64..1u64 << 52).prop_map(|b| -f64::from_bits(b)),
            (-1e6f64..1e6).prop_map(f64::trunc),
            (1u64 << 53..u64::MAX).prop_map(|u| u as f64), // integers read back as u64
            (0i64..1 << 53).prop_map(|i| i as f64 / 4.0 + 1e15), // exact-tie region
            Just(-0.0),
            Just(f64::MAX),
            Just(f64::MIN),
        ]
        .prop_filter("finite", |x| x.is_finite())
    }

    fn any_json() -> impl Strategy<Value = Value> {
        let leaf = prop_oneof![
            Just(Value::Null),
            any::<bool>().prop_map(Value::Bool),
            any_finite_f64().prop_map(Value::from),
            (-(1i64 << 53)..=(1i64 << 53)).prop_map(Value::from),
            any::<String>().prop_map(Value::String),
        ];
        leaf.prop_recursive(4, 48, 6, |inner| {
            prop_oneof![
                prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
                prop::collection::vec((any::<String>(), inner), 0..6)
                    .prop_map(|m| Value::Object(m.into_iter().collect())),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        #[test]
        fn the_tie_filter_never_changes_the_digits(x in any_finite_f64()) {
            let ax = x.abs();
            if ax > 0.0 {
                prop_assert_eq!(ecma_digits(ax), ecma_digits_exact(ax));
            }
        }

        #[test]
        fn number_round_trips(x in any_finite_f64()) {
            let text = format_f64(x).expect("finite");
            let back: f64 = text.parse().expect("canonical number parses");
            let want = if x == 0.0 { 0.0f64 } else { x };
            prop_assert_eq!(back.to_bits(), want.to_bits(), "{} -> {}", x, text);
            // Canonicalising the reparsed number is idempotent.
            let value: Value = serde_json::from_str(&text).expect("valid JSON number");
            prop_assert_eq!(to_canonical_string(&value).expect("canonical"), text);
        }

        #[test]
        fn text_and_value_give_the_same_bytes(value in any_json(), pretty in any::<bool>()) {
            let text = if pretty {
                serde_json::to_string_pretty(&value)
            } else {
                serde_json::to_string(&value)
            }
            .expect("serialisable");
            let want = to_canonical_string(&value).expect("canonical");
            prop_assert_eq!(canonical_text(&text).expect("canonical"), want.clone());
            if let Value::Object(map) = &value {
                let members = canonical_members(&text).expect("canonical").expect("object");
                for (k, v) in map {
                    let own = to_canonical_string(v).expect("c");
                    prop_assert_eq!(members.get(k), Some(own.as_str()));
                    let mut rest = map.clone();
                    rest.remove(k);
                    prop_assert_eq!(
                        members.canonical_without(k),
                        to_canonical_string(&Value::Object(rest)).expect("c")
                    );
                }
            } else {
                prop_assert!(canonical_members(&text).expect("canonical").is_none());
            }
        }

        #[test]
        fn canonicalisation_is_idempotent(value in any_json()) {
            let once = to_canonical_bytes(&value).expect("canonical");
            let reparsed: Value = serde_json::from_slice(&once).expect("canonical output is JSON");
            let twice = to_canonical_bytes(&reparsed).expect("canonical");
            prop_assert_eq!(once, twice);
        }
    }
}
