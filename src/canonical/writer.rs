//! TRUSTED. The canonical writer: a JSON value, given event by event (a
//! [`crate::json::Sink`]), written in RFC 8785 canonical form.
//!
//! Scalars and arrays go straight to the output; the members of an object
//! are kept (keys and value texts end to end in one buffer) until the
//! object ends, then written sorted by their keys' UTF-16 code units. So
//! memory is the text of the objects still open, whatever the value's
//! shape. The document's own object can be kept instead of written
//! ([`Writer::keeping_root`]), so that one member can be left out (the
//! signed body of a certificate is the document without `signature`).

use std::collections::HashMap;
use std::fmt::Write;

use super::CanonicalError;
use crate::json::Sink;

/// Appends the ECMAScript `Number.prototype.toString` text of a finite
/// double (`ryu-js`; `-0` is `0`).
pub(crate) fn push_number(out: &mut String, x: f64) -> Result<(), CanonicalError> {
    if !x.is_finite() {
        return Err(CanonicalError::NotFinite {
            repr: x.to_string(),
        });
    }
    out.push_str(ryu_js::Buffer::new().format_finite(x));
    Ok(())
}

/// The canonical text of an integer: that of its double, if the double is
/// exactly the integer, or if the integer's decimal text is already the
/// canonical text of that double (as `89126860329840530` is: canonical
/// output of a double between 2^53 and 1e21 reads back as such an integer,
/// and must canonicalise to itself). Anything else would be silently
/// changed, so is an error.
fn integer(wide: i128, x: f64, out: &mut String) -> Result<(), CanonicalError> {
    let mut b = ryu_js::Buffer::new();
    let text = b.format_finite(x);
    // `x as i128` is exact for every finite double below 2^127 in size, and
    // an i64/u64 converts to at most 2^64, so this compares exactly.
    if x as i128 == wide || text == wide.to_string() {
        out.push_str(text);
        Ok(())
    } else {
        Err(CanonicalError::InexactInteger {
            value: wide.to_string(),
        })
    }
}

/// Appends a JSON string literal escaped per RFC 8785 §3.2.2.2.
pub(crate) fn push_string(out: &mut String, s: &str) {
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

/// The members of an object being written: every raw key and value text end
/// to end in one buffer (no allocation per member), spans into it, and key
/// hashes for the duplicate check of a large object.
#[derive(Default)]
pub(crate) struct Members {
    buf: String,
    /// `(key start, key end = value start, value end)` in `buf`.
    spans: Vec<(usize, usize, usize)>,
    /// The member whose value is being written: `(key start, key end)`.
    pending: Option<(usize, usize)>,
    /// Key hash → index of the first member with it (a hash shared by
    /// another key sends the duplicate check to a scan), for the first
    /// `hashed` members; an object of fewer than [`SCAN_MEMBERS`] members
    /// is scanned instead.
    first: HashMap<u64, usize>,
    hashed: usize,
}

/// Up to this many members, the duplicate check compares the keys directly
/// (cheaper than hashing for the small objects most documents are made of).
const SCAN_MEMBERS: usize = 16;

/// The largest buffers a closed object's [`Members`] may have to be kept for
/// the next object: a large one is freed, so that it does not sit beside the
/// copy of its text in the enclosing object.
const SPARE_BYTES: usize = 4096;
const SPARE_SPANS: usize = 64;

impl Members {
    pub(crate) fn len(&self) -> usize {
        self.spans.len()
    }

    pub(crate) fn key(&self, i: usize) -> &str {
        &self.buf[self.spans[i].0..self.spans[i].1]
    }

    pub(crate) fn value(&self, i: usize) -> &str {
        &self.buf[self.spans[i].1..self.spans[i].2]
    }

    pub(crate) fn text_len(&self) -> usize {
        self.buf.len() + 4 * self.spans.len()
    }

    fn hash(key: &str) -> u64 {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        key.hash(&mut h);
        h.finish()
    }

    fn has(&mut self, key: &str) -> bool {
        if self.spans.len() < SCAN_MEMBERS {
            return (0..self.spans.len()).any(|i| self.key(i) == key);
        }
        while self.hashed < self.spans.len() {
            let h = Members::hash(self.key(self.hashed));
            self.first.entry(h).or_insert(self.hashed);
            self.hashed += 1;
        }
        match self.first.get(&Members::hash(key)) {
            None => false,
            Some(&i) if self.key(i) == key => true,
            Some(_) => (0..self.spans.len()).any(|i| self.key(i) == key),
        }
    }

    /// Ends the member being written, if any.
    fn close(&mut self) {
        if let Some((k0, k1)) = self.pending.take() {
            self.spans.push((k0, k1, self.buf.len()));
        }
    }

    /// A new member's key (`false`: the object has it already).
    fn open(&mut self, key: &str) -> bool {
        self.close();
        if self.has(key) {
            return false;
        }
        let start = self.buf.len();
        reserve_for(&mut self.buf, key.len());
        self.buf.push_str(key);
        self.pending = Some((start, self.buf.len()));
        true
    }

    /// Puts the members in the order of RFC 8785: keys as UTF-16 code units.
    fn sort(&mut self) {
        self.close();
        let mut spans = std::mem::take(&mut self.spans);
        spans.sort_by(|a, b| {
            let key = |s: &(usize, usize, usize)| self.buf[s.0..s.1].encode_utf16();
            key(a).cmp(key(b))
        });
        self.spans = spans;
        self.first = HashMap::new();
        self.hashed = 0;
    }

    /// Empty, for the next object, if its buffers are small (else `None`:
    /// they are freed).
    fn recycled(mut self) -> Option<Members> {
        if self.buf.capacity() > SPARE_BYTES || self.spans.capacity() > SPARE_SPANS {
            return None;
        }
        self.buf.clear();
        self.spans.clear();
        self.pending = None;
        self.first.clear();
        self.hashed = 0;
        Some(self)
    }

    /// Appends `{"k":v,…}` of the (sorted) members, without `omit`.
    pub(crate) fn join_into(&self, out: &mut String, omit: Option<&str>) {
        // Room for all of it at once: a key escapes to at most 6 bytes a
        // byte (`\u001f`), 5 more than it holds in `buf`.
        let keys: usize = self.spans.iter().map(|s| s.1 - s.0).sum();
        reserve_for(out, self.text_len() + 5 * keys + 2);
        out.push('{');
        let mut first = true;
        for i in (0..self.spans.len()).filter(|&i| Some(self.key(i)) != omit) {
            if !std::mem::take(&mut first) {
                out.push(',');
            }
            push_string(out, self.key(i));
            out.push(':');
            out.push_str(self.value(i));
        }
        out.push('}');
    }
}

/// Makes room in `buf` for `additional` more bytes, growing it by a quarter
/// at least, not by std's doubling: while objects close, a document's big
/// member is held in the buffers of its object and of each enclosing one in
/// turn, and one doubled buffer of it would cost the address space the
/// readers' bounds leave (4x the file + 64 MiB). Still amortised linear.
fn reserve_for(buf: &mut String, additional: usize) {
    if buf.capacity() - buf.len() < additional {
        buf.reserve_exact(additional.max(buf.len() / 4).max(64));
    }
}

/// What is open, innermost last.
enum Open {
    /// An array; `true` until its first item.
    Array(bool),
    /// An object (its members are the last of [`Writer::objects`]).
    Object,
}

/// Writes one value in canonical form to `out`.
pub(crate) struct Writer<W: Write> {
    out: W,
    open: Vec<Open>,
    objects: Vec<Members>,
    /// Closed objects' emptied [`Members`], reused so that a document of
    /// many small objects does not allocate for each.
    spare: Vec<Members>,
    /// The text of a scalar being written (reused).
    scratch: String,
    /// Keep the document's object as members instead of writing it.
    keep_root: bool,
    root: Option<Members>,
    /// `out` refused text (a `fmt::Write` that fails).
    failed: bool,
}

impl<W: Write> Writer<W> {
    pub(crate) fn new(out: W) -> Writer<W> {
        Writer {
            out,
            open: Vec::new(),
            objects: Vec::new(),
            spare: Vec::new(),
            scratch: String::new(),
            keep_root: false,
            root: None,
            failed: false,
        }
    }

    /// A writer that keeps the document's object ([`Writer::root`]).
    pub(crate) fn keeping_root(out: W) -> Writer<W> {
        Writer {
            keep_root: true,
            ..Writer::new(out)
        }
    }

    /// The document's object, if it was one and kept.
    pub(crate) fn root(self) -> Option<Members> {
        self.root
    }

    /// The output, all written.
    pub(crate) fn finish(self) -> W {
        self.out
    }

    /// Appends text where the value being written goes.
    fn emit(&mut self, text: &str) -> Result<(), CanonicalError> {
        match self.objects.last_mut() {
            Some(m) => {
                reserve_for(&mut m.buf, text.len());
                m.buf.push_str(text)
            }
            None => self.failed |= self.out.write_str(text).is_err(),
        }
        if self.failed {
            return Err(CanonicalError::Unsupported(
                "the output refused the text".into(),
            ));
        }
        Ok(())
    }

    /// Before a value: the comma between array items.
    fn item(&mut self) -> Result<(), CanonicalError> {
        if let Some(Open::Array(first)) = self.open.last_mut() {
            if !std::mem::take(first) {
                return self.emit(",");
            }
        }
        Ok(())
    }

    fn scalar(&mut self, text: &str) -> Result<(), CanonicalError> {
        self.item()?;
        self.emit(text)
    }

    /// A scalar whose text `write` appends (to a reused buffer).
    fn scalar_with(
        &mut self,
        write: impl FnOnce(&mut String) -> Result<(), CanonicalError>,
    ) -> Result<(), CanonicalError> {
        let mut text = std::mem::take(&mut self.scratch);
        text.clear();
        let done = write(&mut text).and_then(|()| self.scalar(&text));
        self.scratch = text;
        done
    }
}

impl<W: Write> Sink for Writer<W> {
    type Error = CanonicalError;

    fn null(&mut self) -> Result<(), CanonicalError> {
        self.scalar("null")
    }

    fn bool(&mut self, v: bool) -> Result<(), CanonicalError> {
        self.scalar(if v { "true" } else { "false" })
    }

    fn f64(&mut self, v: f64) -> Result<(), CanonicalError> {
        self.scalar_with(|text| push_number(text, v))
    }

    fn i64(&mut self, v: i64) -> Result<(), CanonicalError> {
        self.scalar_with(|text| integer(i128::from(v), v as f64, text))
    }

    fn u64(&mut self, v: u64) -> Result<(), CanonicalError> {
        self.scalar_with(|text| integer(i128::from(v), v as f64, text))
    }

    fn str(&mut self, v: &str) -> Result<(), CanonicalError> {
        self.scalar_with(|text| {
            push_string(text, v);
            Ok(())
        })
    }

    fn begin_array(&mut self) -> Result<(), CanonicalError> {
        self.item()?;
        self.emit("[")?;
        self.open.push(Open::Array(true));
        Ok(())
    }

    fn end_array(&mut self) -> Result<(), CanonicalError> {
        self.open.pop();
        self.emit("]")
    }

    fn begin_object(&mut self) -> Result<(), CanonicalError> {
        self.item()?;
        self.open.push(Open::Object);
        let members = self.spare.pop().unwrap_or_default();
        self.objects.push(members);
        Ok(())
    }

    fn key(&mut self, key: &str) -> Result<bool, CanonicalError> {
        Ok(self.objects.last_mut().is_some_and(|m| m.open(key)))
    }

    fn end_object(&mut self) -> Result<Option<String>, CanonicalError> {
        self.open.pop();
        let mut members = self.objects.pop().unwrap_or_default();
        members.sort();
        if self.open.is_empty() && self.keep_root {
            self.root = Some(members);
            return Ok(None);
        }
        match self.objects.last_mut() {
            Some(parent) => {
                members.join_into(&mut parent.buf, None);
                self.spare.extend(members.recycled());
            }
            // Straight to the output, member by member: no second copy of
            // the document's text.
            None => {
                self.emit("{")?;
                for i in 0..members.len() {
                    let mut key = String::with_capacity(members.key(i).len() + 4);
                    if i > 0 {
                        key.push(',');
                    }
                    push_string(&mut key, members.key(i));
                    key.push(':');
                    self.emit(&key)?;
                    self.emit(members.value(i))?;
                }
                self.emit("}")?;
            }
        }
        Ok(None)
    }
}
