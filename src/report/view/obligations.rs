//! The obligation list of the lenient view, read record by record: counts
//! per verdict and kind, the rows the tables show, the refuted boxes and
//! instants the figures mark, and each witness's shape read from its text.

use std::collections::{HashMap, HashSet};
use std::fmt;

use serde::de::{Deserialize, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_json::value::RawValue;
use serde_json::Value;

use super::raw::*;
use crate::report::limits::{MAX_REFUTED_FIGURES, MAX_TABLE_ROWS, MAX_TUBE_FIGURES};

/// Distinct obligation kinds counted one by one (the rest together).
pub(crate) const MAX_KINDS: usize = MAX_TABLE_ROWS;

/// Boxes of refuted obligations drawn in the arena figure.
pub(crate) const MAX_REFUTED_BOXES: usize = 40;

/// The obligation list, read record by record: counts, and the records the
/// report lists.
#[derive(Default)]
pub(crate) struct Obligations<'a> {
    /// Number of records.
    pub total: usize,
    pub(crate) certified_count: usize,
    pub(crate) refuted_count: usize,
    pub(crate) inconclusive_count: usize,
    /// Number of records whose verdict is not `certified`.
    pub failing_total: usize,
    /// The first [`MAX_TABLE_ROWS`] of them.
    pub failing: Vec<ObView<'a>>,
    /// The first [`MAX_TABLE_ROWS`] certified records.
    pub certified: Vec<ObView<'a>>,
    /// The first [`MAX_REFUTED_FIGURES`] refuted records (of `refuted_count`).
    pub refuted: Vec<ObView<'a>>,
    /// Counts per kind `[certified, refuted, other]`, in order of first
    /// appearance, for at most [`MAX_KINDS`] kinds.
    pub kinds: Vec<(String, [usize; 3])>,
    pub(crate) kind_index: HashMap<String, usize>,
    /// Counts of the records of the kinds past [`MAX_KINDS`], and how many
    /// records they are.
    pub other_kinds: [usize; 3],
    /// The first [`MAX_REFUTED_BOXES`] boxes of refuted obligations, with
    /// their instants.
    pub refuted_boxes: Vec<(f64, NamedBox)>,
    /// Counterexample instants per agent of the plan.
    pub events: HashMap<String, Vec<f64>>,
    /// Agents of the plan named by failing obligations, first seen first
    /// (at most [`MAX_TUBE_FIGURES`]).
    pub failing_agents: Vec<String>,
}

/// One obligation record (its `detail` and `witness` as text).
pub(crate) struct ObView<'a> {
    pub id: String,
    pub kind: String,
    pub agents: Vec<String>,
    pub verdict: String,
    detail: Option<&'a RawValue>,
    witness: Option<&'a RawValue>,
}

/// A box named after the set it encloses (`R(t)` of an agent, an obstacle...).
#[derive(Clone, Debug)]
pub(crate) struct NamedBox {
    pub of: String,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The counterexample of a refuted obligation.
pub(crate) struct CexView {
    pub time: Option<f64>,
    pub boxes: Vec<NamedBox>,
    pub reason: Option<String>,
}

impl<'a> Obligations<'a> {
    /// Reads one record.
    pub(crate) fn add(&mut self, raw: &'a RawValue, plan_agents: &HashSet<&str>) {
        let r: Ob<'a> = members_or_default(Some(raw));
        let ob = ObView {
            id: raw_str(r.id).unwrap_or_else(|| "?".into()),
            kind: raw_str(r.kind).unwrap_or_default(),
            agents: raw_strings(r.agents),
            verdict: raw_str(r.verdict).unwrap_or_else(|| "unknown".into()),
            detail: r.detail,
            witness: r.witness,
        };
        self.total += 1;
        let slot = match ob.verdict.as_str() {
            "certified" => {
                self.certified_count += 1;
                0
            }
            "refuted" => {
                self.refuted_count += 1;
                1
            }
            "inconclusive" => {
                self.inconclusive_count += 1;
                2
            }
            _ => 2,
        };
        match self.kind_index.get(&ob.kind) {
            Some(&i) => self.kinds[i].1[slot] += 1,
            None if self.kinds.len() < MAX_KINDS => {
                self.kind_index.insert(ob.kind.clone(), self.kinds.len());
                let mut c = [0; 3];
                c[slot] = 1;
                self.kinds.push((ob.kind.clone(), c));
            }
            None => self.other_kinds[slot] += 1,
        }
        if let Some(c) = ob.counterexample() {
            if let Some(t) = c.time {
                for a in &ob.agents {
                    if plan_agents.contains(a.as_str()) {
                        mark(&mut self.events, a, t);
                    }
                }
            }
            for b in c.boxes {
                if self.refuted_boxes.len() < MAX_REFUTED_BOXES {
                    self.refuted_boxes.push((c.time.unwrap_or(f64::NAN), b));
                }
            }
        }
        if slot == 0 {
            if self.certified.len() < MAX_TABLE_ROWS {
                self.certified.push(ob);
            }
            return;
        }
        self.failing_total += 1;
        for a in &ob.agents {
            if self.failing_agents.len() < MAX_TUBE_FIGURES
                && plan_agents.contains(a.as_str())
                && !self.failing_agents.contains(a)
            {
                self.failing_agents.push(a.clone());
            }
        }
        if slot == 1 && self.refuted.len() < MAX_REFUTED_FIGURES {
            self.refuted.push(ObView {
                id: ob.id.clone(),
                kind: ob.kind.clone(),
                agents: ob.agents.clone(),
                verdict: ob.verdict.clone(),
                detail: ob.detail,
                witness: ob.witness,
            });
        }
        if self.failing.len() < MAX_TABLE_ROWS {
            self.failing.push(ob);
        }
    }
}

/// How a witness looks, read from its text without a tree: the fields
/// [`ObView::witness_size`] and [`ObView::witness_by`] need.
#[derive(Default)]
pub(crate) struct WitnessShape {
    size: Option<usize>,
    by: Option<String>,
    kind: Option<String>,
}

/// One member of a witness object: a scalar as text, an array's length.
pub(crate) enum Peek {
    Text(String),
    Len(usize),
    Other,
}

impl<'de> Deserialize<'de> for Peek {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Peek, D::Error> {
        struct P;
        impl<'de> Visitor<'de> for P {
            type Value = Peek;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_str<E>(self, s: &str) -> Result<Peek, E> {
                Ok(Peek::Text(s.to_string()))
            }
            fn visit_bool<E>(self, b: bool) -> Result<Peek, E> {
                Ok(Peek::Text(b.to_string()))
            }
            fn visit_u64<E>(self, n: u64) -> Result<Peek, E> {
                Ok(Peek::Text(n.to_string()))
            }
            fn visit_i64<E>(self, n: i64) -> Result<Peek, E> {
                Ok(Peek::Text(n.to_string()))
            }
            fn visit_f64<E>(self, x: f64) -> Result<Peek, E> {
                Ok(serde_json::Number::from_f64(x)
                    .map_or(Peek::Other, |n| Peek::Text(n.to_string())))
            }
            fn visit_unit<E>(self) -> Result<Peek, E> {
                Ok(Peek::Other)
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Peek, A::Error> {
                let mut n = 0;
                while seq.next_element::<IgnoredAny>()?.is_some() {
                    n += 1;
                }
                Ok(Peek::Len(n))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Peek, A::Error> {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(Peek::Other)
            }
        }
        d.deserialize_any(P)
    }
}

pub(crate) fn witness_shape(raw: &RawValue) -> WitnessShape {
    let text = raw.get();
    if text == "null" {
        return WitnessShape::default();
    }
    if !is_object(raw) {
        let size = match serde_json::from_str::<Peek>(text) {
            Ok(Peek::Len(n)) => n,
            _ => 1,
        };
        return WitnessShape {
            size: Some(size),
            ..WitnessShape::default()
        };
    }
    struct Shape;
    impl<'de> Visitor<'de> for Shape {
        type Value = WitnessShape;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("an object")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<WitnessShape, A::Error> {
            const PREFERRED: [&str; 4] = ["slabs", "entries", "pieces", "items"];
            let mut preferred: [Option<usize>; 4] = [None; 4];
            // The array member of the smallest key (a `Value` map's first).
            let mut first: Option<(String, usize)> = None;
            let mut out = WitnessShape::default();
            while let Some(k) = map.next_key::<std::borrow::Cow<'de, str>>()? {
                let v: Peek = map.next_value()?;
                match v {
                    Peek::Len(n) => {
                        if let Some(i) = PREFERRED.iter().position(|p| *p == k) {
                            preferred[i] = Some(n);
                        }
                        if first.as_ref().is_none_or(|(f, _)| *k < **f) {
                            first = Some((k.into_owned(), n));
                        }
                    }
                    Peek::Text(s) if k == "by" => out.by = Some(s),
                    Peek::Text(s) if k == "kind" => out.kind = Some(s),
                    _ => {}
                }
            }
            out.size = preferred
                .iter()
                .find_map(|n| *n)
                .or(first.map(|(_, n)| n))
                .or(Some(1));
            Ok(out)
        }
    }
    let mut de = serde_json::Deserializer::from_str(text);
    de.deserialize_map(Shape).unwrap_or_default()
}

impl ObView<'_> {
    /// The `detail` member as a [`Value`] (`null` when absent).
    pub fn detail(&self) -> Value {
        self.detail.map(value_of).unwrap_or(Value::Null)
    }

    /// The witness size: the number of slabs or entries it lists.
    pub fn witness_size(&self) -> Option<usize> {
        self.witness.and_then(|w| witness_shape(w).size)
    }

    /// How the witness proves the claim (`slabs`, `broad-phase`, ...).
    pub fn witness_by(&self) -> Option<String> {
        let w = witness_shape(self.witness?);
        w.by.or(w.kind)
    }

    /// The counterexample of a refuted obligation, from `detail`.
    pub fn counterexample(&self) -> Option<CexView> {
        if self.verdict != "refuted" {
            return None;
        }
        let detail = self.detail();
        // The documented shape is `{time, boxes, reason}`; accept it wrapped
        // once, too.
        let d = ["counterexample", "refuted"]
            .iter()
            .find_map(|k| detail.get(*k).filter(|v| v.is_object()))
            .unwrap_or(&detail);
        let boxes = lookup(d, &["boxes", "enclosures"])
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|b| {
                        Some(NamedBox {
                            of: get_str(b, "of")
                                .or_else(|| get_str(b, "name"))
                                .unwrap_or_else(|| "?".into()),
                            lo: b.get("lo").and_then(as_vec_f64)?,
                            hi: b.get("hi").and_then(as_vec_f64)?,
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        Some(CexView {
            time: lookup_f64(d, &["time", "t"]),
            boxes,
            reason: lookup(d, &["reason", "message"]).and_then(|r| r.as_str().map(str::to_string)),
        })
    }
}
