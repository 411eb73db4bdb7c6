//! The two sections every report has, as plain sentences (each medium
//! escapes them): **what this certificate proves** — by interval
//! arithmetic, for all times — and **what was tested** — by falsification,
//! as evidence only. Nothing here is verified: the sentences restate the
//! certificate's records.

use std::collections::BTreeMap;

use serde_json::Value;

use super::view::CertView;

/// A piece of a sentence: text, or a command set as code. Each medium
/// renders both (`<code>` in HTML, a code span in Markdown) and escapes the
/// text; certificate strings are only ever [`Span::Text`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Span {
    /// Plain text (may come from the certificate).
    Text(String),
    /// A command, from this module only.
    Code(&'static str),
}

/// One sentence of a section.
pub(crate) type Line = Vec<Span>;

/// A sentence without code.
fn plain(s: String) -> Line {
    vec![Span::Text(s)]
}

/// What each obligation kind proves, in words.
fn kind_sentence(kind: &str) -> &'static str {
    match kind {
        "wellformed" => {
            "the tube is well formed: finite, joined continuously, at least the minimum width"
        }
        "start" => "the tube starts inside the start set: R(0) ⊆ S",
        "reach-stay" => {
            "the tube reaches the target by the deadline and stays there to the horizon"
        }
        "arena" => "the tube, grown by the body radius, stays inside the arena",
        "obstacle" => {
            "the round body keeps the clearance from a box or ball obstacle (Euclidean distance from the tube above radius plus clearance); the tube, grown by radius and clearance in every dimension, never meets a convex obstacle"
        }
        "pair" => {
            "the two round bodies keep the clearance from each other (Euclidean distance between the tubes above both radii plus the clearance), up to the horizon"
        }
        "pairs" => {
            "every pair not listed on its own: their tubes, grown by both radii and the clearance, never meet, shown in bulk by a sweep that verify re-runs"
        }
        "window" => "the tube lies inside the waypoint's region for its whole time window",
        "max-width" => "the tube is never wider than the scenario's maximum width",
        _ => "an obligation of this format",
    }
}

/// Lines of "What this certificate proves".
pub(crate) fn proves(view: &CertView) -> Vec<Line> {
    let mut by_kind: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    for (kind, c) in &view.obligations.kinds {
        let e = by_kind.entry(kind.as_str()).or_default();
        e.0 += c.iter().sum::<usize>();
        e.1 += c[0];
    }
    let mut out = vec![vec![
        Span::Text("Method: interval branch-and-bound over the Bernstein form of every tube bound, with outward rounding, for every instant of each obligation's window (continuous time, not samples). Each certified obligation carries a witness that ".into()),
        Span::Code("tubecert verify"),
        Span::Text(" re-checks without search.".into()),
    ]];
    for (kind, (n, ok)) in &by_kind {
        out.push(plain(format!(
            "{kind}: {ok} of {n} certified ({})",
            kind_sentence(kind)
        )));
    }
    let c = view.obligations.other_kinds;
    if c.iter().sum::<usize>() > 0 {
        out.push(plain(format!(
            "obligations of further kinds (past the first {}): {} of {} certified",
            super::view::MAX_KINDS,
            c[0],
            c.iter().sum::<usize>()
        )));
    }
    if let Ok(s) = &view.scenario {
        let mut models: Vec<String> = s
            .agents
            .iter()
            .map(|a| {
                serde_json::to_value(&a.dynamics)
                    .ok()
                    .and_then(|v| v.get("model").and_then(Value::as_str).map(str::to_string))
                    .unwrap_or_else(|| "?".into())
            })
            .collect();
        models.sort();
        models.dedup();
        let wmax = s.agents.iter().map(|a| a.disturbance).fold(0.0, f64::max);
        out.push(plain(format!(
            "Assumptions: the proof is about the tubes. That a robot stays in its tube is the controller's guarantee, which assumes the dynamics model ({}), disturbances bounded by {} (largest over agents), and the side conditions below.",
            models.join(", "),
            super::format::sig(wmax)
        )));
    }
    out.push(plain(side_sentence(&view.side_conditions)));
    if let Some(s) = &view.checker_settings {
        out.push(plain(format!(
            "Checker limits: {} (an obligation not decided within them is inconclusive, never certified).",
            limits_sentence(s)
        )));
    }
    out
}

/// The side conditions summarised: counts per condition and status, the
/// first conditions that do not hold named.
fn side_sentence(side: &super::view::SideView) -> String {
    if side.status_counts.is_empty() {
        return "Side conditions: none apply (no input bound or sampling period given); wall speeds are reported as bounds.".to_string();
    }
    let mut by_condition: Vec<(String, Vec<String>)> = Vec::new();
    for (cond, status, n) in &side.status_counts {
        let words = format!("{status} for {}", crate::words::count(*n as u64, "agent"));
        match by_condition.iter_mut().find(|(c, _)| c == cond) {
            Some(e) => e.1.push(words),
            None => by_condition.push((cond.clone(), vec![words])),
        }
    }
    let parts: Vec<String> = by_condition
        .iter()
        .map(|(c, w)| format!("{} {}", condition_name(c), w.join(", ")))
        .collect();
    let mut s = format!("Side conditions: {}.", parts.join("; "));
    if !side.not_holding.is_empty() {
        s.push_str(&format!(" Not holding: {}", side.not_holding.join(", ")));
        let named = side.not_holding.len();
        let all: usize = side
            .status_counts
            .iter()
            .filter(|(_, st, _)| st != "holds")
            .map(|(_, _, n)| n)
            .sum();
        if all > named {
            s.push_str(&format!(", … ({all} in all)"));
        }
        s.push('.');
    }
    s
}

/// The words for a side condition's key.
fn condition_name(key: &str) -> &str {
    match key {
        "input" => "input bound",
        "sampling" => "sampling period",
        other => other,
    }
}

/// What each checker limit means, with its unit.
pub(crate) const LIMITS: [(&str, &str, &str); 5] = [
    ("max_depth", "deepest bisection of a time window", ""),
    ("min_slab", "shortest time slab", "s"),
    ("max_slabs", "most slabs per obligation", ""),
    ("max_work", "work budget per obligation", "work units"),
    (
        "conflict_resolution",
        "negotiation's conflict resolution",
        "s",
    ),
];

/// The checker limits in words (`deepest bisection 40, ...`); unknown
/// members by their key.
fn limits_sentence(settings: &Value) -> String {
    let Some(m) = settings.as_object() else {
        return match settings {
            Value::String(s) => s.clone(),
            other => other.to_string(),
        };
    };
    m.iter()
        .map(|(k, v)| {
            let (words, unit) = LIMITS
                .iter()
                .find(|(key, _, _)| key == k)
                .map_or((k.as_str(), ""), |(_, w, u)| (*w, *u));
            let value = match v.as_f64() {
                Some(x) => super::format::quantity(x, unit),
                None => v.to_string(),
            };
            format!("{words} {value}")
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Lines of "What was tested".
pub(crate) fn tested(view: &CertView) -> Vec<Line> {
    let Some(f) = &view.falsification else {
        return vec![plain("No falsification campaign is recorded.".into())];
    };
    let adversary = f.adversary.as_deref().unwrap_or("not recorded");
    vec![
        plain(format!(
            "Falsification campaign: {} simulated cases, {} failed; adversary {}; seed {}.",
            f.cases.map_or("?".into(), |c| c.to_string()),
            f.failed.map_or("?".into(), |c| c.to_string()),
            adversary,
            f.seed.as_deref().unwrap_or("?")
        )),
        vec![
            Span::Text("This is evidence only: the campaign samples initial states and disturbances and cannot show that no failure exists. It is signed but not proved, and ".into()),
            Span::Code("tubecert verify"),
            Span::Text(" checks only its consistency.".into()),
        ],
    ]
}
