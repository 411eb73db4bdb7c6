//! Tables of JSON values whose shape belongs to other modules (obligation
//! details, side conditions, falsification summaries), shown generically.

use std::fmt::Write as _;

use serde_json::Value;

use super::markup::esc;
use crate::report::format::{shorten, sig as short};

/// A JSON value for a table cell: scalars as text, small arrays inline,
/// objects as nested key/value tables (bounded in depth and length).
pub(crate) fn value_html(v: &Value, depth: usize) -> String {
    match v {
        Value::Null => "—".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => esc(&short(x)),
            _ => n.to_string(),
        },
        Value::String(s) => esc(s),
        Value::Array(a) => {
            let scalars = a.iter().all(|x| !x.is_array() && !x.is_object());
            if a.is_empty() {
                "[]".into()
            } else if scalars {
                let shown: Vec<String> = a
                    .iter()
                    .take(12)
                    .map(|x| value_html(x, depth + 1))
                    .collect();
                let more = if a.len() > 12 {
                    format!(", … ({} entries)", a.len())
                } else {
                    String::new()
                };
                format!("[{}{more}]", shown.join(", "))
            } else if depth >= 2 {
                format!("{} entries", a.len())
            } else {
                let mut o = format!(
                    "<details><summary>{} entries</summary><ol start=\"0\">",
                    a.len()
                );
                for x in a.iter().take(20) {
                    let _ = write!(o, "<li>{}</li>", value_html(x, depth + 1));
                }
                if a.len() > 20 {
                    let _ = write!(o, "<li>… {} more</li>", a.len() - 20);
                }
                o.push_str("</ol></details>");
                o
            }
        }
        Value::Object(m) => {
            if m.is_empty() {
                return "{}".into();
            }
            if depth >= 3 {
                let mut s = v.to_string();
                shorten(&mut s, 200);
                return format!("<code>{}</code>", esc(&s));
            }
            let mut o = String::from("<table class=\"kv\">");
            for (k, x) in m.iter().take(40) {
                let _ = write!(
                    o,
                    "<tr><th>{}</th><td>{}</td></tr>",
                    esc(k),
                    value_html(x, depth + 1)
                );
            }
            if m.len() > 40 {
                let _ = write!(
                    o,
                    "<tr><td colspan=\"2\">… {} more keys</td></tr>",
                    m.len() - 40
                );
            }
            o.push_str("</table>");
            o
        }
    }
}

/// A table of objects: one column per key (in order of first appearance).
pub(crate) fn object_table(rows: &[&Value]) -> String {
    object_table_with(rows, &[], 16)
}

/// Per-agent falsification summaries: the telling columns first.
pub(crate) const SUMMARY_COLUMNS: [&str; 9] = [
    "agent",
    "cases",
    "failures",
    "worst_margin",
    "worst_margin_time",
    "worst_settled_margin",
    "first_failure",
    "stalled",
    "model",
];

/// A table of objects with the `preferred` keys first, at most `max_cols`
/// columns (a note counts the keys left out).
pub(crate) fn object_table_with(rows: &[&Value], preferred: &[&str], max_cols: usize) -> String {
    let mut keys: Vec<String> = Vec::new();
    let mut all: Vec<String> = Vec::new();
    for p in preferred {
        if rows.iter().any(|r| r.get(*p).is_some()) {
            all.push(p.to_string());
        }
    }
    for r in rows {
        if let Some(m) = r.as_object() {
            for k in m.keys() {
                if !all.contains(k) {
                    all.push(k.clone());
                }
            }
        }
    }
    let left_out = all.len().saturating_sub(max_cols);
    keys.extend(all.into_iter().take(max_cols));
    let mut o = String::from("<table><tr>");
    if keys.is_empty() {
        o.push_str("<th>value</th></tr>");
        for r in rows {
            let _ = write!(o, "<tr><td>{}</td></tr>", value_html(r, 0));
        }
    } else {
        for k in &keys {
            let _ = write!(o, "<th>{}</th>", esc(k));
        }
        o.push_str("</tr>");
        for r in rows {
            o.push_str("<tr>");
            for k in &keys {
                let _ = write!(
                    o,
                    "<td>{}</td>",
                    r.get(k)
                        .map(|x| value_html(x, 1))
                        .unwrap_or_else(|| "—".into())
                );
            }
            o.push_str("</tr>");
        }
    }
    o.push_str("</table>");
    if left_out > 0 {
        let _ = write!(o, "<p class=\"note\">{left_out} more fields not shown.</p>");
    }
    o
}
