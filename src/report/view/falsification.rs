//! The falsification campaign of the lenient view: per-agent summaries
//! sorted (failures first, then worst margin) over the whole list, the
//! smallest margins, and the counterexamples with their parts found under
//! plausible keys.

use std::collections::{HashMap, HashSet};

use serde_json::value::RawValue;
use serde_json::Value;

use super::raw::*;
use crate::report::limits::{MAX_CEX_FIGURES, MAX_TABLE_ROWS, MAX_TUBE_FIGURES};

/// Per-agent worst margins kept for the Markdown summary.
pub(crate) const MAX_MARGINS: usize = 16;

/// The falsification campaign.
pub(crate) struct FalsView<'a> {
    pub seed: Option<String>,
    pub cases: Option<u64>,
    pub failed: Option<u64>,
    pub adversary: Option<String>,
    /// Number of per-agent summaries.
    pub agents_total: usize,
    /// The first [`MAX_TABLE_ROWS`] summaries, sorted by failures (agents
    /// with failures first), then worst margin.
    pub agents: Vec<Value>,
    /// `(agent, worst margin, failures)` of the [`MAX_MARGINS`] summaries of
    /// smallest margin, smallest first.
    pub margins: Vec<(String, f64, u64)>,
    /// Number of counterexamples.
    pub counterexamples_total: usize,
    /// The first [`MAX_TABLE_ROWS`] counterexamples.
    pub counterexamples: Vec<FalsCex<'a>>,
    /// Counterexample instants per agent of the plan.
    pub events: HashMap<String, Vec<f64>>,
    /// Agents of the plan with a counterexample, first seen first (at most
    /// [`MAX_TUBE_FIGURES`]).
    pub cex_agents: Vec<String>,
}

/// One falsification counterexample, with the parts found under plausible keys.
pub(crate) struct FalsCex<'a> {
    /// Its text (read as a value when shown, [`FalsCex::value`]).
    raw: &'a RawValue,
    pub agent: Option<String>,
    pub time: Option<f64>,
    pub margin: Option<f64>,
    pub initial_state: Option<Vec<f64>>,
    pub state: Option<Vec<f64>>,
    /// `(t, x)` points of a state trajectory, when the counterexample has
    /// one (read for the first [`MAX_CEX_FIGURES`], which are drawn).
    pub trajectory: Vec<(f64, Vec<f64>)>,
}

/// The `k` smallest of `items` under `key` (ties: first come first), sorted.
pub(crate) struct Smallest<T> {
    k: usize,
    items: Vec<(T, usize)>,
    seen: usize,
}

impl<T> Smallest<T> {
    fn new(k: usize) -> Self {
        Smallest {
            k,
            items: Vec::new(),
            seen: 0,
        }
    }

    fn push(&mut self, x: T, cmp: impl Fn(&T, &T) -> std::cmp::Ordering) {
        self.items.push((x, self.seen));
        self.seen += 1;
        if self.items.len() >= 2 * self.k.max(1) {
            self.settle(&cmp);
        }
    }

    fn settle(&mut self, cmp: &impl Fn(&T, &T) -> std::cmp::Ordering) {
        self.items
            .sort_by(|a, b| cmp(&a.0, &b.0).then(a.1.cmp(&b.1)));
        self.items.truncate(self.k);
    }

    fn finish(mut self, cmp: impl Fn(&T, &T) -> std::cmp::Ordering) -> Vec<T> {
        self.settle(&cmp);
        self.items.into_iter().map(|(x, _)| x).collect()
    }
}

/// The table's order of per-agent summaries: with failures first, then by
/// worst margin.
pub(crate) type SummaryKey = (bool, f64);

pub(crate) fn summary_order(
    a: &(SummaryKey, &RawValue),
    b: &(SummaryKey, &RawValue),
) -> std::cmp::Ordering {
    a.0 .0.cmp(&b.0 .0).then(a.0 .1.total_cmp(&b.0 .1))
}

pub(crate) fn margin_order(a: &(String, f64, u64), b: &(String, f64, u64)) -> std::cmp::Ordering {
    a.1.total_cmp(&b.1)
}

pub(crate) fn read_falsification<'a>(
    raw: &'a RawValue,
    plan_agents: &HashSet<&str>,
    budget: &mut Budget,
) -> FalsView<'a> {
    let f: Fals<'a> = members_or_default(Some(raw));
    let mut agents_total = 0;
    let mut by_summary = Smallest::new(MAX_TABLE_ROWS);
    let mut by_margin = Smallest::new(MAX_MARGINS);
    if let Some(list) = f.agents.filter(|l| is_array(l)) {
        each(list, |x| {
            agents_total += 1;
            let v = value_of(x);
            let key = (
                summary_failures(&v).unwrap_or(0) == 0,
                summary_margin(&v).unwrap_or(f64::INFINITY),
            );
            if let Some(m) = summary_margin(&v) {
                let agent = v.get("agent").and_then(Value::as_str).unwrap_or("?");
                let failures = summary_failures(&v).unwrap_or(0);
                by_margin.push((agent.to_string(), m, failures), margin_order);
            }
            by_summary.push((key, x), summary_order);
        });
    }
    let agents = by_summary
        .finish(summary_order)
        .into_iter()
        .map(|(_, x)| budget.keep_raw(x))
        .collect();
    let mut fv = FalsView {
        seed: raw_str(f.seed),
        cases: raw_u64(f.cases),
        failed: raw_u64(f.failed),
        adversary: scalar(f.adversary).and_then(|v| v.as_str().map(str::to_string)),
        agents_total,
        agents,
        margins: by_margin.finish(margin_order),
        counterexamples_total: 0,
        counterexamples: Vec::new(),
        events: HashMap::new(),
        cex_agents: Vec::new(),
    };
    if let Some(list) = f.counterexamples {
        each(list, |x| {
            let i = fv.counterexamples_total;
            fv.counterexamples_total += 1;
            let v = value_of(x);
            let c = read_falsification_cex(x, &v, i < MAX_CEX_FIGURES);
            if let Some(a) = c
                .agent
                .as_ref()
                .filter(|a| plan_agents.contains(a.as_str()))
            {
                if let Some(t) = c.time {
                    mark(&mut fv.events, a, t);
                }
                if fv.cex_agents.len() < MAX_TUBE_FIGURES && !fv.cex_agents.contains(a) {
                    fv.cex_agents.push(a.clone());
                }
            }
            if fv.counterexamples.len() < MAX_TABLE_ROWS {
                fv.counterexamples.push(c);
            }
        });
    }
    fv
}

pub(crate) fn read_falsification_cex<'a>(
    raw: &'a RawValue,
    v: &Value,
    with_trajectory: bool,
) -> FalsCex<'a> {
    let state_keys = ["x", "state", "position", "p"];
    let trajectory = if with_trajectory {
        lookup(v, &["trajectory", "trace", "states"])
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|p| {
                        let t = lookup_f64(p, &["t", "time"])?;
                        let x = lookup(p, &state_keys).and_then(as_vec_f64)?;
                        Some((t, x))
                    })
                    .collect()
            })
            .unwrap_or_default()
    } else {
        Vec::new()
    };
    FalsCex {
        agent: lookup(v, &["agent", "case.agent"]).and_then(|a| a.as_str().map(str::to_string)),
        time: lookup_f64(
            v,
            &[
                "time",
                "t",
                "violation.t",
                "violation.time",
                "t_fail",
                "t_worst",
            ],
        ),
        margin: lookup_f64(v, &["margin", "worst_margin", "violation.margin"])
            .or_else(|| lookup_f64(v, &["max_abs_e", "violation.e", "e"]).map(|e| 1.0 - e.abs())),
        initial_state: lookup(v, &["initial_state", "x0", "state0", "input.x0"])
            .and_then(as_vec_f64),
        state: lookup(
            v,
            &["state", "final_state", "violation.state", "violation.x"],
        )
        .and_then(as_vec_f64),
        trajectory,
        raw,
    }
}

impl FalsCex<'_> {
    /// The whole counterexample as a [`Value`] (its size if too large).
    pub fn value(&self) -> Value {
        value_of(self.raw)
    }
}

/// Worst margin of a per-agent falsification summary, under plausible keys.
pub(crate) fn summary_margin(v: &Value) -> Option<f64> {
    lookup_f64(v, &["worst_margin", "margin", "min_margin"])
        .or_else(|| lookup_f64(v, &["max_abs_e", "worst_e"]).map(|e| 1.0 - e.abs()))
}

/// Failures of a per-agent falsification summary.
pub(crate) fn summary_failures(v: &Value) -> Option<u64> {
    lookup(v, &["failures", "failed"]).and_then(Value::as_u64)
}
