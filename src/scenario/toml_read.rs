//! The TOML scenario reader: for files written by hand, of at most
//! [`MAX_TOML_BYTES`](super::limits::MAX_TOML_BYTES) (a larger scenario is
//! written as JSON), read without a document tree.
//!
//! The text is read from the tokens of `toml_parser`'s lexer (the `toml`
//! crate's own), which come one at a time, with keys and scalars decoded by
//! `toml_parser`. It is read as a stream of items, each with its path of keys
//! from the top: a key's value (its table header's path, then its key), or a
//! header. serde's derives of the [`raw`](super::raw) structs read that
//! stream (the `Deserialize` impls the JSON reader uses: the same messages,
//! field paths and lists that stop at their limit): a table is the items
//! under its path, an array of tables its `[[…]]` elements, a value is read
//! straight from the tokens. Nothing is kept but the structs.
//!
//! The text is read twice: for its syntax first (every value ignored), so
//! that a syntax error anywhere is reported, with its line and column,
//! before any error of a field; then into the structs.
//!
//! Stricter than TOML, for a reader without a tree: each table is written in
//! one place (its keys together, its sub-tables right after it, the
//! `[[…]]` elements of an array one after another), and the keys of an
//! inline table are plain (`box = { lo = […] }`, not `{ box.lo = […] }`).
//! Anything else is refused with the line and column.

use std::borrow::Cow;
use std::collections::HashSet;

use serde::de::{self, DeserializeSeed, IgnoredAny, Unexpected, Visitor};
use serde::Deserialize;
use toml_parser::decoder::ScalarKind;
use toml_parser::lexer::{Lexer, Token, TokenKind as K};
use toml_parser::{ParseError, Raw, Source, Span};

use super::error::ScenarioError;
use super::error::{field_path, friendly, parse_issue, printable};
use super::error_text::{line_column, one_line};
use super::limits::MAX_TOML_DEPTH;
use super::raw::RawScenario;

/// Reads a TOML scenario into the raw (unvalidated) structs.
pub(super) fn read(text: &str) -> Result<RawScenario, ScenarioError> {
    let located = |e: Error| {
        let (line, column) = line_column(text, e.at.unwrap_or(0));
        let rule = one_line(&e.rule);
        let rule = format!("TOML syntax error at line {line}, column {column}: {rule}");
        parse_issue(String::new(), rule)
    };
    IgnoredAny::deserialize(Node::top(&mut Doc::new(text, false))).map_err(located)?;
    let read = serde_path_to_error::deserialize(Node::top(&mut Doc::new(text, true)));
    read.map_err(|e| match e.inner().at {
        Some(_) => located(e.into_inner()),
        None => parse_issue(field_path(e.path()), friendly(&e.inner().rule)),
    })
}

/// An error at a byte offset of the text (syntax, and TOML's rules of
/// definition), or in a field (from serde).
#[derive(Debug, thiserror::Error)]
#[error("{rule}")]
pub(super) struct Error {
    rule: String,
    at: Option<usize>,
}

impl de::Error for Error {
    fn custom<T: std::fmt::Display>(message: T) -> Self {
        let rule = message.to_string();
        Error { rule, at: None }
    }
}

fn at(at: usize, rule: impl Into<String>) -> Error {
    let rule = rule.into();
    Error { rule, at: Some(at) }
}

/// The tokens, one of them looked at ahead.
struct Lex<'t> {
    text: &'t str,
    tokens: Lexer<'t>,
    ahead: Option<Token>,
    /// The end of the file, once lexed (it is the last token).
    end: Option<Token>,
    /// Arrays and inline tables open.
    depth: usize,
    /// Values are read (else ignored: the syntax pass).
    typed: bool,
}

impl<'t> Lex<'t> {
    fn peek(&mut self) -> Token {
        if self.ahead.is_none() {
            let t = self.tokens.next().or(self.end).expect("a last token");
            self.end = self.end.or((t.kind() == K::Eof).then_some(t));
            self.ahead = Some(t);
        }
        self.ahead.expect("just lexed")
    }

    fn kind(&mut self) -> K {
        self.peek().kind()
    }

    fn next(&mut self) -> Token {
        let t = self.peek();
        self.ahead = None;
        t
    }

    /// The next token, which must be of `kind` (else `what` was expected).
    fn expect(&mut self, kind: K, what: &str) -> Result<Token, Error> {
        if self.kind() != kind {
            return Err(self.expected(what));
        }
        Ok(self.next())
    }

    /// `what` was expected where the next token is.
    fn expected(&mut self, what: &str) -> Error {
        let t = self.peek();
        let found = match t.kind() {
            K::Eof => "the end of the file".into(),
            K::Newline => "a line break".into(),
            _ => format!("`{}`", printable(self.raw(t).as_str())),
        };
        at(t.span().start(), format!("expected {what}, found {found}"))
    }

    fn raw(&self, t: Token) -> Raw<'t> {
        let raw = Source::new(self.text).get(t);
        raw.expect("a token lies in its text")
    }

    /// `toml_parser`'s error in decoding `t`, if any, with its offset.
    fn check(&self, error: Option<ParseError>, t: Token) -> Result<(), Error> {
        let Some(e) = error else { return Ok(()) };
        let expected: Vec<String> = (e.expected().unwrap_or(&[]).iter())
            .map(|x| match x {
                toml_parser::Expected::Literal("\n") => "newline".into(),
                toml_parser::Expected::Literal(s) => format!("`{}`", printable(s)),
                toml_parser::Expected::Description(d) => d.to_string(),
                _ => "etc".into(),
            })
            .collect();
        let mut rule = e.description().to_string();
        if !expected.is_empty() {
            rule = format!("{rule}, expected {}", expected.join(", "));
        }
        let place = e.unexpected().map_or(t.span().start(), |s| s.start());
        Err(at(place, rule))
    }

    fn skip_space(&mut self) {
        while self.kind() == K::Whitespace {
            self.next();
        }
    }

    /// Blank space, comments and (unless `one_line`) line breaks, each
    /// checked (a control character in a comment, a lone carriage return).
    fn skip_blank(&mut self, one_line: bool) -> Result<(), Error> {
        loop {
            let t = self.peek();
            let mut error = None;
            match t.kind() {
                K::Whitespace => {}
                K::Comment => self.raw(t).decode_comment(&mut error),
                K::Newline if !one_line => self.raw(t).decode_newline(&mut error),
                _ => return Ok(()),
            }
            self.check(error, t)?;
            self.next();
        }
    }

    /// The end of a line: after a statement or a header.
    fn end_of_line(&mut self) -> Result<(), Error> {
        self.skip_blank(true)?;
        match self.kind() {
            K::Newline | K::Eof => Ok(()),
            _ => Err(self.expected("a line break")),
        }
    }

    /// A key, dotted or not: its parts decoded, with the offset of the last.
    fn key(&mut self) -> Result<(Vec<Cow<'t, str>>, usize), Error> {
        let mut parts = Vec::new();
        loop {
            let t = self.peek();
            if t.kind() != K::Atom && t.kind().encoding().is_none() {
                return Err(self.expected("a key"));
            }
            self.next();
            let (mut key, mut error) = (Cow::Borrowed(""), None);
            self.raw(t).decode_key(&mut key, &mut error);
            self.check(error, t)?;
            parts.push(key);
            if parts.len() > MAX_TOML_DEPTH {
                return Err(too_deep(t));
            }
            self.skip_space();
            if self.kind() != K::Dot {
                return Ok((parts, t.span().start()));
            }
            self.next();
            self.skip_space();
        }
    }

    /// A scalar from its first token: a string, or a run of atoms and dots
    /// (a number, a boolean, a date), given to serde as the `toml` crate
    /// gives it.
    fn scalar<'de, V: Visitor<'de>>(&mut self, first: Token, v: V) -> Result<V::Value, Error> {
        let (start, mut end) = (first.span().start(), first.span().end());
        let encoding = first.kind().encoding();
        while encoding.is_none() && matches!(self.kind(), K::Atom | K::Dot) {
            end = self.next().span().end();
        }
        let span = Span::new_unchecked(start, end);
        let raw = Raw::new_unchecked(&self.text[start..end], encoding, span);
        let (mut decoded, mut error) = (Cow::Borrowed(""), None);
        let kind = raw.decode_scalar(&mut decoded, &mut error);
        self.check(error, first)?;
        let overflow = |what| de::Error::custom(format!("{what} number overflowed"));
        match kind {
            _ if !self.typed => v.visit_unit(),
            ScalarKind::String => v.visit_str(&decoded),
            ScalarKind::Boolean(b) => v.visit_bool(b),
            ScalarKind::Integer(radix) => match i128::from_str_radix(&decoded, radix.value()) {
                Ok(n) if i64::try_from(n).is_ok() => v.visit_i64(n as i64),
                Ok(n) if u64::try_from(n).is_ok() => v.visit_u64(n as u64),
                Ok(n) => v.visit_i128(n),
                Err(_) => match u128::from_str_radix(&decoded, radix.value()) {
                    Ok(n) => v.visit_u128(n),
                    Err(_) => Err(overflow("integer")),
                },
            },
            ScalarKind::Float => match decoded.parse::<f64>() {
                Ok(x) if x.is_finite() || x.is_nan() || decoded.contains("inf") => v.visit_f64(x),
                _ => Err(overflow("floating-point")),
            },
            ScalarKind::DateTime => Err(de::Error::invalid_type(
                Unexpected::Other("a date-time"),
                &v,
            )),
        }
    }
}

fn too_deep(t: Token) -> Error {
    let rule = format!("nested deeper than {MAX_TOML_DEPTH} levels (recursion limit)");
    at(t.span().start(), rule)
}

/// The rest of a serde `Deserializer`: every type read as what the text
/// holds, and a value is never absent (TOML has no null).
macro_rules! read_any {
    () => {
        fn deserialize_option<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
            v.visit_some(self)
        }

        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf unit unit_struct newtype_struct seq tuple tuple_struct map struct
            enum identifier ignored_any
        }
    };
}

/// A value, read from the tokens.
impl<'de> de::Deserializer<'de> for &mut Lex<'_> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        let t = self.next();
        let close = match t.kind() {
            K::LeftSquareBracket => K::RightSquareBracket,
            K::LeftCurlyBracket => K::RightCurlyBracket,
            K::Atom | K::Dot => return self.scalar(t, v),
            k if k.encoding().is_some() => return self.scalar(t, v),
            _ => {
                self.ahead = Some(t);
                return Err(self.expected("a value"));
            }
        };
        self.depth += 1;
        if self.depth > MAX_TOML_DEPTH {
            return Err(too_deep(t));
        }
        let mut items = Items {
            lex: self,
            close,
            first: true,
            done: false,
            count: 0,
        };
        let value = match close {
            K::RightSquareBracket => v.visit_seq(&mut items)?,
            _ => v.visit_map(&mut items)?,
        };
        // The rest of a list its visitor left is too long (serde's words).
        let read = items.count;
        while items.more()? {
            IgnoredAny::deserialize(&mut *items.lex)?;
        }
        if items.count > read {
            let expected = format!("{read} elements");
            return Err(de::Error::invalid_length(items.count, &expected.as_str()));
        }
        Ok(value)
    }

    read_any!();
}

/// The items of an array, or the entries of an inline table (TOML 1.1:
/// across lines, a comma after the last).
struct Items<'a, 't> {
    lex: &'a mut Lex<'t>,
    close: K,
    first: bool,
    done: bool,
    count: usize,
}

impl Items<'_, '_> {
    /// Before an item: its separator, and whether the list goes on.
    fn more(&mut self) -> Result<bool, Error> {
        if self.done {
            return Ok(false);
        }
        self.lex.skip_blank(false)?;
        if !std::mem::take(&mut self.first) && self.lex.kind() != self.close {
            let close = if self.close == K::RightCurlyBracket {
                "}"
            } else {
                "]"
            };
            self.lex.expect(K::Comma, &format!("`,` or `{close}`"))?;
            self.lex.skip_blank(false)?;
        }
        self.done = self.lex.kind() == self.close;
        if self.done {
            self.lex.next();
            self.lex.depth -= 1;
        }
        self.count += usize::from(!self.done);
        Ok(!self.done)
    }
}

impl<'de> de::SeqAccess<'de> for Items<'_, '_> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        match self.more()? {
            true => seed.deserialize(&mut *self.lex).map(Some),
            false => Ok(None),
        }
    }
}

impl<'de> de::MapAccess<'de> for Items<'_, '_> {
    type Error = Error;

    fn next_key_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Error> {
        if !self.more()? {
            return Ok(None);
        }
        let (mut key, offset) = self.lex.key()?;
        if key.len() > 1 {
            let rule = "a dotted key in an inline table: write the table inline, e.g. \
                        `box = { lo = [...], hi = [...] }`";
            return Err(at(offset, rule));
        }
        self.lex.skip_blank(false)?;
        self.lex.expect(K::Equals, "`=`")?;
        self.lex.skip_blank(false)?;
        let key = key.pop().expect("a key has a part");
        seed.deserialize(de::value::CowStrDeserializer::new(key))
            .map(Some)
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, Error> {
        seed.deserialize(&mut *self.lex)
    }
}

/// The document as a stream of items.
struct Doc<'t> {
    lex: Lex<'t>,
    /// The last header's path.
    header: Vec<Cow<'t, str>>,
    /// The next item, read but not taken.
    next: Option<Item<'t>>,
    /// A value was taken: its line ends before the next item.
    in_value: bool,
}

/// A key's value, or a header, with its path of keys from the top and the
/// offset of its last key.
struct Item<'t> {
    path: Vec<Cow<'t, str>>,
    kind: Kind,
    at: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// `key = value` (the lexer is at the value).
    Value,
    /// `[table]`.
    Table,
    /// `[[table]]`.
    Element,
    /// The end of the file.
    End,
}

impl<'t> Doc<'t> {
    fn new(text: &'t str, typed: bool) -> Doc<'t> {
        let tokens = Source::new(text).lex();
        let lex = Lex {
            text,
            tokens,
            ahead: None,
            end: None,
            depth: 0,
            typed,
        };
        Doc {
            lex,
            header: Vec::new(),
            next: None,
            in_value: false,
        }
    }

    fn peek(&mut self) -> Result<&Item<'t>, Error> {
        if self.next.is_none() {
            self.next = Some(self.read()?);
        }
        Ok(self.next.as_ref().expect("just read"))
    }

    fn take(&mut self) {
        let item = self.next.take().expect("an item peeked");
        self.in_value = item.kind == Kind::Value;
    }

    fn read(&mut self) -> Result<Item<'t>, Error> {
        let lex = &mut self.lex;
        if std::mem::take(&mut self.in_value) {
            lex.end_of_line()?;
        }
        lex.skip_blank(false)?;
        let kind = match lex.kind() {
            K::Eof => {
                let (path, at) = (Vec::new(), lex.peek().span().start());
                return Ok(Item {
                    path,
                    kind: Kind::End,
                    at,
                });
            }
            K::LeftSquareBracket => {
                lex.next();
                let array = lex.kind() == K::LeftSquareBracket;
                if array {
                    lex.next();
                }
                lex.skip_space();
                self.header.clear();
                if array {
                    Kind::Element
                } else {
                    Kind::Table
                }
            }
            _ => Kind::Value,
        };
        let (key, at) = lex.key()?;
        let mut path = self.header.clone();
        path.extend(key);
        if kind == Kind::Value {
            lex.expect(K::Equals, "`=`")?;
            lex.skip_space();
        } else {
            let close = if kind == Kind::Table { "`]`" } else { "`]]`" };
            for _ in 0..1 + usize::from(kind == Kind::Element) {
                lex.expect(K::RightSquareBracket, close)?;
            }
            lex.end_of_line()?;
            self.header.clone_from(&path);
        }
        Ok(Item { path, kind, at })
    }
}

/// What serde reads at `prefix`, and how it ends.
struct Node<'a, 't> {
    doc: &'a mut Doc<'t>,
    prefix: Vec<Cow<'t, str>>,
    mode: Mode,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// A table: the items under `prefix`.
    Table,
    /// A table opened by the header of a table under it: `[prefix]` may
    /// still come, once.
    Implicit,
    /// An element of an array of tables: it ends at the next `[[prefix]]`.
    Element,
    /// An array of tables: its `[[prefix]]` elements, one after another.
    Array,
}

impl<'a, 't> Node<'a, 't> {
    fn top(doc: &'a mut Doc<'t>) -> Self {
        Node {
            doc,
            prefix: Vec::new(),
            mode: Mode::Table,
        }
    }
}

impl<'de> de::Deserializer<'de> for Node<'_, '_> {
    type Error = Error;

    fn deserialize_any<V: Visitor<'de>>(self, v: V) -> Result<V::Value, Error> {
        match self.mode {
            Mode::Array => v.visit_seq(self),
            _ => v.visit_map(Table {
                node: self,
                keys: HashSet::new(),
                last: None,
            }),
        }
    }

    read_any!();
}

/// The elements of an array of tables.
impl<'de> de::SeqAccess<'de> for Node<'_, '_> {
    type Error = Error;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, Error> {
        let item = self.doc.peek()?;
        if item.kind != Kind::Element || item.path != self.prefix {
            return Ok(None);
        }
        self.doc.take();
        let (doc, prefix) = (&mut *self.doc, self.prefix.clone());
        seed.deserialize(Node {
            doc,
            prefix,
            mode: Mode::Element,
        })
        .map(Some)
    }
}

/// A table: of each item under its path, the next key; each key once.
struct Table<'a, 't> {
    node: Node<'a, 't>,
    keys: HashSet<Cow<'t, str>>,
    last: Option<Cow<'t, str>>,
}

impl<'de> de::MapAccess<'de> for Table<'_, '_> {
    type Error = Error;

    fn next_key_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, Error> {
        let n = &mut self.node;
        let item = n.doc.peek()?;
        if item.kind == Kind::End || !item.path.starts_with(&n.prefix) {
            return Ok(None);
        }
        let (at, key) = (item.at, item.path.get(n.prefix.len()).cloned());
        match (key, item.kind, n.mode) {
            (None, Kind::Element, Mode::Element) => Ok(None),
            (None, Kind::Table, Mode::Implicit) => {
                n.mode = Mode::Table;
                n.doc.take();
                self.next_key_seed(seed)
            }
            (Some(key), ..) if new_key(&mut self.keys, key.clone(), n.doc.lex.typed) => {
                self.last = Some(key.clone());
                seed.deserialize(de::value::CowStrDeserializer::new(key))
                    .map(Some)
            }
            (key, ..) => {
                let what = if key.is_some() { "key" } else { "table" };
                let path: Vec<&str> = n
                    .prefix
                    .iter()
                    .map(|k| &**k)
                    .chain(key.as_deref())
                    .collect();
                let rule = format!(
                    "duplicate {what} `{}` (a scenario writes each table in one place: its keys \
                     together, its sub-tables right after it, the `[[...]]` elements of an array \
                     one after another)",
                    printable(&path.join("."))
                );
                Err(self::at(at, rule))
            }
        }
    }

    fn next_value_seed<S: DeserializeSeed<'de>>(&mut self, seed: S) -> Result<S::Value, Error> {
        let n = &mut self.node;
        let mut prefix = n.prefix.clone();
        prefix.push(self.last.clone().expect("a key given"));
        let item = n.doc.peek()?;
        let mode = match (item.path.len() == prefix.len(), item.kind) {
            (true, Kind::Value) => {
                n.doc.take();
                return seed.deserialize(&mut n.doc.lex);
            }
            (true, Kind::Element) => Mode::Array,
            (true, _) => {
                n.doc.take();
                Mode::Table
            }
            (false, Kind::Value) => Mode::Table,
            (false, _) => Mode::Implicit,
        };
        seed.deserialize(Node {
            doc: &mut *n.doc,
            prefix,
            mode,
        })
    }
}

/// `key` is not in the table's `keys` yet; it is recorded. (The syntax
/// pass records a table's first 64 keys: a scenario's tables have at most
/// 15, and a larger one is refused for its unknown keys when typed.)
fn new_key<'t>(keys: &mut HashSet<Cow<'t, str>>, key: Cow<'t, str>, typed: bool) -> bool {
    if keys.contains(&key) {
        return false;
    }
    if typed || keys.len() < 64 {
        keys.insert(key);
    }
    true
}
