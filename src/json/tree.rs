//! UNTRUSTED. The strict reader's tree: [`parse_strict`] feeds the reader
//! of [`super::transcode_strict`] (whose rules are the trusted ones) into a
//! [`Value`]. For the commands and producers (exports, attestations,
//! policies, reports); no trusted file names this one: `cert::verify` reads
//! without a tree.

use serde_json::{Map, Value};

use super::{only_json, strict_text, transcode_strict, Sink, StrictJsonError};

/// Parses one JSON document strictly (see the module documentation).
pub fn parse_strict(text: &str) -> Result<Value, StrictJsonError> {
    let mut sink = ValueSink::default();
    transcode_strict(text, &mut sink).map_err(only_json)?;
    Ok(sink.done.unwrap_or(Value::Null))
}

/// Like [`parse_strict`], for raw bytes: also rejects invalid UTF-8
/// ([`StrictJsonError::NotUtf8`]) and a leading BOM ([`StrictJsonError::Bom`]).
pub fn parse_strict_bytes(bytes: &[u8]) -> Result<Value, StrictJsonError> {
    parse_strict(strict_text(bytes)?)
}

/// The [`Sink`] of [`parse_strict`]: the tree, built as it is read.
#[derive(Default)]
struct ValueSink {
    /// The open arrays and objects (an object with its pending key).
    open: Vec<(Value, Option<String>)>,
    /// The document, once read.
    done: Option<Value>,
}

impl ValueSink {
    fn put(&mut self, v: Value) -> Result<(), std::convert::Infallible> {
        match self.open.last_mut() {
            None => self.done = Some(v),
            Some((Value::Array(items), _)) => items.push(v),
            Some((Value::Object(m), key)) => {
                m.insert(key.take().unwrap_or_default(), v);
            }
            Some(_) => {}
        }
        Ok(())
    }
}

impl Sink for ValueSink {
    type Error = std::convert::Infallible;
    fn null(&mut self) -> Result<(), Self::Error> {
        self.put(Value::Null)
    }
    fn bool(&mut self, v: bool) -> Result<(), Self::Error> {
        self.put(Value::Bool(v))
    }
    fn i64(&mut self, v: i64) -> Result<(), Self::Error> {
        self.put(Value::from(v))
    }
    fn u64(&mut self, v: u64) -> Result<(), Self::Error> {
        self.put(Value::from(v))
    }
    fn f64(&mut self, v: f64) -> Result<(), Self::Error> {
        self.put(Value::from(v)) // serde_json's own rule: non-finite would be null
    }
    fn str(&mut self, v: &str) -> Result<(), Self::Error> {
        self.put(Value::String(v.to_owned()))
    }
    fn begin_array(&mut self) -> Result<(), Self::Error> {
        self.open.push((Value::Array(Vec::new()), None));
        Ok(())
    }
    fn end_array(&mut self) -> Result<(), Self::Error> {
        let (v, _) = self.open.pop().unwrap_or((Value::Null, None));
        self.put(v)
    }
    fn begin_object(&mut self) -> Result<(), Self::Error> {
        self.open.push((Value::Object(Map::new()), None));
        Ok(())
    }
    fn key(&mut self, key: &str) -> Result<bool, Self::Error> {
        Ok(match self.open.last_mut() {
            Some((Value::Object(m), pending)) if !m.contains_key(key) => {
                *pending = Some(key.to_owned());
                true
            }
            _ => false,
        })
    }
    fn end_object(&mut self) -> Result<Option<String>, Self::Error> {
        self.end_array().map(|()| None)
    }
}

/// Arbitrary JSON documents for property tests: null, booleans, any string
/// and the given `numbers` as leaves, in arrays and objects of up to
/// `width - 1` members, `depth` levels deep and about `size` nodes in all.
#[cfg(test)]
pub(crate) fn any_json_of(
    numbers: proptest::strategy::BoxedStrategy<Value>,
    depth: u32,
    size: u32,
    width: usize,
) -> impl proptest::strategy::Strategy<Value = Value> {
    use proptest::prelude::*;
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        numbers,
        any::<String>().prop_map(Value::String),
    ];
    leaf.prop_recursive(depth, size, width as u32, move |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..width).prop_map(Value::Array),
            prop::collection::vec((any::<String>(), inner), 0..width)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}
