//! The side conditions of the lenient view: counts per condition and
//! status, the rows a table shows, and which report a bad status.

use serde_json::value::RawValue;
use serde_json::Value;

use super::raw::*;
use crate::report::limits::MAX_TABLE_ROWS;

/// Side conditions named one by one whose status is not `holds` (the rest
/// is counted).
pub(crate) const MAX_NAMED_STATUSES: usize = 12;

/// Distinct `(condition, status)` pairs counted.
pub(crate) const MAX_STATUS_KINDS: usize = 32;

/// The side conditions: counts and the rows a table shows.
#[derive(Default)]
pub(crate) struct SideView {
    /// Number of entries.
    pub total: usize,
    /// The first [`MAX_TABLE_ROWS`] entries.
    pub rows: Vec<Value>,
    /// Number of entries reporting a status other than ok.
    pub bad_total: usize,
    /// The first [`MAX_TABLE_ROWS`] of them.
    pub bad: Vec<Value>,
    /// How many entries report each `(condition, status)` (`input`,
    /// `holds`), in order of first appearance.
    pub status_counts: Vec<(String, String, usize)>,
    /// `agent condition: status` of the first [`MAX_NAMED_STATUSES`]
    /// conditions whose status is not `holds`.
    pub not_holding: Vec<String>,
}

pub(crate) fn read_side_conditions(raw: Option<&RawValue>, budget: &mut Budget) -> SideView {
    let mut side = SideView::default();
    let mut add = |x: &RawValue| {
        let v = value_of(x);
        side.total += 1;
        let agent = v.get("agent").and_then(Value::as_str).unwrap_or("?");
        for k in ["input", "sampling"] {
            if let Some(st) = v
                .get(k)
                .and_then(|s| s.get("status"))
                .and_then(Value::as_str)
            {
                let counts = &mut side.status_counts;
                match counts.iter().position(|(c, s, _)| c == k && s == st) {
                    Some(i) => counts[i].2 += 1,
                    None if counts.len() < MAX_STATUS_KINDS => {
                        counts.push((k.to_string(), st.to_string(), 1))
                    }
                    None => {}
                }
                if st != "holds" && side.not_holding.len() < MAX_NAMED_STATUSES {
                    side.not_holding.push(format!("{agent} {k}: {st}"));
                }
            }
        }
        let bad = bad_status(&v);
        let n = x.get().len();
        if bad {
            side.bad_total += 1;
            if side.bad.len() < MAX_TABLE_ROWS {
                side.bad.push(budget.keep(n, v.clone()));
            }
        }
        if side.rows.len() < MAX_TABLE_ROWS {
            side.rows.push(budget.keep(n, v));
        }
    };
    // A list element by element; `null` is none; anything else one entry.
    if let Some(r) = raw.filter(|r| r.get() != "null") {
        if !each(r, &mut add) {
            add(r);
        }
    }
    side
}

/// Whether a side condition (or any part of it) reports a status other than ok.
pub(crate) fn bad_status(v: &Value) -> bool {
    match v {
        Value::Object(m) => m.iter().any(|(k, x)| {
            (k == "status" || k == "holds" || k == "ok")
                && match x {
                    Value::String(s) => {
                        let s = s.to_ascii_lowercase();
                        !matches!(
                            s.as_str(),
                            "ok" | "holds"
                                | "satisfied"
                                | "pass"
                                | "passed"
                                | "met"
                                | "not-applicable"
                                | "n/a"
                        )
                    }
                    Value::Bool(b) => !b,
                    _ => false,
                }
                || bad_status(x)
        }),
        Value::Array(a) => a.iter().any(bad_status),
        _ => false,
    }
}
