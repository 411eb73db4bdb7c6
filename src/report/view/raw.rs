//! The plumbing of the lenient view: borrowed members of JSON text
//! (`&RawValue` slices, read without a tree), arrays element by element,
//! scalars, and the few small parts read as [`Value`]s within a budget.

use std::collections::HashMap;
use std::fmt;

use serde::de::{Deserialize, Deserializer, SeqAccess, Visitor};
use serde_json::value::RawValue;
use serde_json::Value;

/// The largest part of a certificate read into a [`Value`] at a time, in
/// bytes of text (a tree costs up to ~90 bytes a byte of tiny objects).
pub(crate) const MAX_VALUE_BYTES: usize = 256 << 10;

/// The text of all parts one report keeps as [`Value`]s, together.
pub(crate) const VALUE_BUDGET: usize = 512 << 10;

/// Counterexample instants marked per agent and source (obligations,
/// falsification): distinct, the first ones.
pub(crate) const MAX_EVENTS: usize = 100;

/// Names read from one list of agents (an obligation's, a collision's);
/// the rest is counted.
pub(crate) const MAX_NAMES: usize = 64;

/// `v[key]` as a string (numbers written in decimal).
pub(crate) fn get_str(v: &Value, key: &str) -> Option<String> {
    scalar_str(v.get(key)?)
}

pub(crate) fn scalar_str(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

/// The first of `keys`, where each key may be a dotted path (`violation.t`).
pub(crate) fn lookup<'v>(v: &'v Value, keys: &[&str]) -> Option<&'v Value> {
    keys.iter().find_map(|k| {
        let mut cur = v;
        for part in k.split('.') {
            cur = cur.get(part)?;
        }
        (!cur.is_null()).then_some(cur)
    })
}

/// The first of `keys` that holds a finite number.
pub(crate) fn lookup_f64(v: &Value, keys: &[&str]) -> Option<f64> {
    keys.iter().find_map(|k| {
        lookup(v, &[k])
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
    })
}

/// A JSON array of finite numbers.
pub(crate) fn as_vec_f64(v: &Value) -> Option<Vec<f64>> {
    let a = v.as_array()?;
    a.iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()))
        .collect()
}

/// What is shown for a part too large to read as a whole.
pub(crate) fn too_large(bytes: usize) -> Value {
    Value::String(format!("({bytes} bytes of JSON, not shown)"))
}

/// The part as a [`Value`], if its text is at most [`MAX_VALUE_BYTES`];
/// else its size. Transient: for the few parts looked into.
pub(crate) fn value_of(raw: &RawValue) -> Value {
    let text = raw.get();
    if text.len() > MAX_VALUE_BYTES {
        return too_large(text.len());
    }
    serde_json::from_str(text).unwrap_or(Value::Null)
}

/// The text kept as [`Value`]s so far, against [`VALUE_BUDGET`].
#[derive(Default)]
pub(crate) struct Budget {
    used: usize,
}

impl Budget {
    /// `value` (read from `bytes` of text) kept, or its size once the
    /// budget is spent.
    pub(crate) fn keep(&mut self, bytes: usize, value: Value) -> Value {
        if bytes > MAX_VALUE_BYTES || self.used + bytes > VALUE_BUDGET {
            return too_large(bytes);
        }
        self.used += bytes;
        value
    }

    pub(crate) fn keep_raw(&mut self, raw: &RawValue) -> Value {
        let n = raw.get().len();
        if n > MAX_VALUE_BYTES || self.used + n > VALUE_BUDGET {
            return too_large(n);
        }
        self.keep(n, value_of(raw))
    }
}

// ---- Text (borrowed members, element by element) ----

/// A member of a struct below, present (JSON `null` included, as a
/// [`Value`] lookup would give it) or absent.
pub(crate) fn present<'de, D: Deserializer<'de>>(d: D) -> Result<Option<&'de RawValue>, D::Error> {
    <&'de RawValue>::deserialize(d).map(Some)
}

/// Structs of borrowed members; other members are skipped unread.
macro_rules! members {
    ($name:ident { $($field:ident),* $(,)? }) => {
        #[derive(serde::Deserialize, Default)]
        pub(crate) struct $name<'a> {
            $(
                #[serde(default, borrow, deserialize_with = "present")]
                pub(crate) $field: Option<&'a RawValue>,
            )*
        }
    };
}

members!(Top {
    format,
    tool,
    issued_at,
    verdict,
    scenario,
    plan,
    checker,
    obligations,
    side_conditions,
    falsification,
    signature,
});

members!(NameVersion { name, version });

members!(Section { content, sha256 });

members!(Checker { settings });

members!(Sig { alg, key_id, value });

members!(PlanContent { negotiation });

members!(Ob {
    id,
    kind,
    agents,
    verdict,
    detail,
    witness,
});

members!(Neg {
    status,
    order,
    rounds,
    failure,
    repair,
});

members!(Rep {
    kept,
    replanned,
    widened,
});

members!(Round {
    iteration,
    hub,
    uploaded,
    collision,
    updated,
    t_freeze,
});

members!(Coll { with, t_lo, t_hi });

members!(Version { agent, version });

members!(Fals {
    seed,
    cases,
    failed,
    adversary,
    agents,
    counterexamples,
});

pub(crate) fn is_object(raw: &RawValue) -> bool {
    raw.get().starts_with('{')
}

pub(crate) fn is_array(raw: &RawValue) -> bool {
    raw.get().starts_with('[')
}

/// The members of an object; `None` if `raw` is not an object.
pub(crate) fn members<'a, T: Deserialize<'a>>(raw: &'a RawValue) -> Option<T> {
    if !is_object(raw) {
        return None;
    }
    serde_json::from_str(raw.get()).ok()
}

/// [`members`], with every member absent if `raw` is absent or not an object.
pub(crate) fn members_or_default<'a, T: Deserialize<'a> + Default>(raw: Option<&'a RawValue>) -> T {
    raw.and_then(members).unwrap_or_default()
}

/// A scalar member as a [`Value`] (`None` for arrays and objects).
pub(crate) fn scalar(raw: Option<&RawValue>) -> Option<Value> {
    let text = raw?.get();
    if text.starts_with('[') || text.starts_with('{') {
        return None;
    }
    serde_json::from_str(text).ok()
}

/// A member as a string (numbers written in decimal), like [`get_str`].
pub(crate) fn raw_str(raw: Option<&RawValue>) -> Option<String> {
    scalar_str(&scalar(raw)?)
}

pub(crate) fn raw_f64(raw: Option<&RawValue>) -> Option<f64> {
    scalar(raw)?.as_f64().filter(|x| x.is_finite())
}

pub(crate) fn raw_u64(raw: Option<&RawValue>) -> Option<u64> {
    scalar(raw)?.as_u64()
}

/// Calls `f` on each element of a JSON array, in order; `false` if `raw` is
/// not an array.
pub(crate) fn each<'a>(raw: &'a RawValue, mut f: impl FnMut(&'a RawValue)) -> bool {
    struct Each<'f, F>(&'f mut F);
    impl<'de, F: FnMut(&'de RawValue)> Visitor<'de> for Each<'_, F> {
        type Value = ();
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("an array")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
            while let Some(x) = seq.next_element::<&'de RawValue>()? {
                (self.0)(x);
            }
            Ok(())
        }
    }
    if !is_array(raw) {
        return false;
    }
    let mut de = serde_json::Deserializer::from_str(raw.get());
    de.deserialize_seq(Each(&mut f)).is_ok()
}

/// The strings of an array (other elements skipped), the first
/// [`MAX_NAMES`] of them, then `… (N in all)` if there are more.
pub(crate) fn raw_strings(raw: Option<&RawValue>) -> Vec<String> {
    let mut out = Vec::new();
    let mut n = 0usize;
    if let Some(raw) = raw {
        each(raw, |x| {
            if x.get().starts_with('"') {
                if let Ok(s) = serde_json::from_str::<String>(x.get()) {
                    n += 1;
                    if n <= MAX_NAMES {
                        out.push(s);
                    }
                }
            }
        });
    }
    if n > MAX_NAMES {
        out.push(format!("… ({n} in all)"));
    }
    out
}

/// The number of strings in an array (other elements not counted).
pub(crate) fn raw_string_count(raw: Option<&RawValue>) -> usize {
    let mut n = 0usize;
    if let Some(raw) = raw {
        each(raw, |x| n += usize::from(x.get().starts_with('"')));
    }
    n
}

/// `{agent, version}` as `(agent, version or 0)`.
pub(crate) fn raw_version(raw: Option<&RawValue>) -> Option<(String, u64)> {
    let v: Version = members(raw?)?;
    Some((raw_str(v.agent)?, raw_u64(v.version).unwrap_or(0)))
}

/// Marks the instant `t` on agent `a`, once, up to [`MAX_EVENTS`] instants.
pub(crate) fn mark(events: &mut HashMap<String, Vec<f64>>, a: &str, t: f64) {
    if let Some(ts) = events.get_mut(a) {
        if ts.len() < MAX_EVENTS && !ts.contains(&t) {
            ts.push(t);
        }
    } else {
        events.insert(a.to_string(), vec![t]);
    }
}
