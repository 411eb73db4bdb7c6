//! The negotiation log of the lenient view: hub turns counted and the first
//! ones kept, the turns with a collision, each agent's final freezes.

use std::collections::{HashMap, HashSet};

use serde_json::value::RawValue;
use serde_json::Value;

use super::raw::*;
use crate::report::limits::MAX_TABLE_ROWS;

/// Hub turns listed in full when there are at most this many (else only
/// those with a collision).
pub(crate) const MAX_QUIET_ROUNDS: usize = 60;

/// Entries of an `uploaded` list named in full.
pub(crate) const MAX_UPLOADED_LISTED: usize = 8;

/// The negotiation log, read leniently.
pub(crate) struct NegView {
    pub status: Option<String>,
    pub order: Option<String>,
    /// Number of hub turns.
    pub rounds_total: usize,
    /// Number of turns with a collision.
    pub collision_total: usize,
    /// The first [`MAX_QUIET_ROUNDS`] turns.
    pub first_rounds: Vec<RoundView>,
    /// The first [`MAX_TABLE_ROWS`] turns with a collision.
    pub collision_rounds: Vec<RoundView>,
    pub failure: Option<Value>,
    /// Per agent of the plan: the freeze windows `[t_f, t_hi]` of the turns
    /// that made its final tube version.
    pub final_freezes: HashMap<String, Vec<(f64, f64)>>,
    /// What a repair (`plan --from`) kept and planned again.
    pub repair: Option<RepairView>,
}

/// A repair's record: each list's first names (as [`raw_strings`] keeps
/// them) and its length.
pub(crate) struct RepairView {
    pub kept: (Vec<String>, usize),
    pub replanned: (Vec<String>, usize),
    pub widened: (Vec<String>, usize),
}

impl RepairView {
    /// One of the lists in words: `none`, or what `counted` writes of its
    /// length and its first names joined by `, `.
    pub(crate) fn words(
        list: &(Vec<String>, usize),
        counted: impl Fn(usize, &str) -> String,
    ) -> String {
        match list {
            (_, 0) => "none".to_string(),
            (first, total) => counted(*total, &first.join(", ")),
        }
    }
}

fn read_repair(raw: &RawValue) -> Option<RepairView> {
    let r: Rep = members(raw)?;
    let list = |x: Option<&RawValue>| (raw_strings(x), raw_string_count(x));
    Some(RepairView {
        kept: list(r.kept),
        replanned: list(r.replanned),
        widened: list(r.widened),
    })
}

/// One hub turn.
pub(crate) struct RoundView {
    pub iteration: Option<u64>,
    pub hub: String,
    pub uploaded: UploadedView,
    pub collision: Option<CollisionView>,
    pub updated: Option<(String, u64)>,
    pub t_freeze: Option<f64>,
}

/// The tubes a hub looked at: how many, and the few a table names.
#[derive(Default)]
pub(crate) struct UploadedView {
    /// Number of entries (with an agent name).
    pub len: usize,
    /// The first [`MAX_UPLOADED_LISTED`] entries.
    pub first: Vec<(String, u64)>,
    /// Number of entries of a version above 0.
    pub changed_total: usize,
    /// The first [`MAX_UPLOADED_LISTED`] of them.
    pub changed: Vec<(String, u64)>,
}

/// The collision a hub found.
pub(crate) struct CollisionView {
    pub with: Vec<String>,
    pub t_lo: Option<f64>,
    pub t_hi: Option<f64>,
}

pub(crate) fn read_negotiation(
    raw: &RawValue,
    plan_agents: &HashSet<&str>,
    budget: &mut Budget,
) -> NegView {
    let n: Neg = members_or_default(Some(raw));
    let mut neg = NegView {
        status: raw_str(n.status),
        order: raw_str(n.order),
        rounds_total: 0,
        collision_total: 0,
        first_rounds: Vec::new(),
        collision_rounds: Vec::new(),
        failure: n
            .failure
            .filter(|f| f.get() != "null")
            .map(|f| budget.keep_raw(f)),
        final_freezes: HashMap::new(),
        repair: n.repair.and_then(read_repair),
    };
    // Per agent of the plan: its highest tube version so far and the
    // freezes of the hub turns that made it (the final plan's, at the end).
    let mut last: HashMap<String, (u64, Vec<(f64, f64)>)> = HashMap::new();
    if let Some(rounds) = n.rounds {
        each(rounds, |x| {
            let r = read_round(x);
            neg.rounds_total += 1;
            if let Some((a, v)) = &r.updated {
                if plan_agents.contains(a.as_str()) {
                    let e = last.entry(a.clone()).or_insert((*v, Vec::new()));
                    if *v > e.0 {
                        *e = (*v, Vec::new());
                    }
                    if *v == e.0 && *a == r.hub {
                        if let Some(tf) = r.t_freeze {
                            let t_hi = r.collision.as_ref().and_then(|c| c.t_hi);
                            e.1.push((tf, t_hi.unwrap_or(tf).max(tf)));
                        }
                    }
                }
            }
            let collided = r.collision.is_some();
            if collided {
                neg.collision_total += 1;
            }
            if neg.first_rounds.len() < MAX_QUIET_ROUNDS {
                if collided && neg.collision_rounds.len() < MAX_TABLE_ROWS {
                    neg.collision_rounds.push(read_round(x));
                }
                neg.first_rounds.push(r);
            } else if collided && neg.collision_rounds.len() < MAX_TABLE_ROWS {
                neg.collision_rounds.push(r);
            }
        });
    }
    neg.final_freezes = last
        .into_iter()
        .filter(|(_, (_, f))| !f.is_empty())
        .map(|(a, (_, f))| (a, f))
        .collect();
    neg
}

pub(crate) fn read_round(raw: &RawValue) -> RoundView {
    let r: Round = members_or_default(Some(raw));
    let mut uploaded = UploadedView::default();
    if let Some(list) = r.uploaded {
        each(list, |x| {
            if let Some((a, v)) = raw_version(Some(x)) {
                uploaded.len += 1;
                if v > 0 {
                    uploaded.changed_total += 1;
                    if uploaded.changed.len() < MAX_UPLOADED_LISTED {
                        uploaded.changed.push((a.clone(), v));
                    }
                }
                if uploaded.first.len() < MAX_UPLOADED_LISTED {
                    uploaded.first.push((a, v));
                }
            }
        });
    }
    RoundView {
        iteration: raw_u64(r.iteration),
        hub: raw_str(r.hub).unwrap_or_else(|| "?".into()),
        uploaded,
        collision: r
            .collision
            .and_then(members::<Coll>)
            .map(|c| CollisionView {
                with: raw_strings(c.with),
                t_lo: raw_f64(c.t_lo),
                t_hi: raw_f64(c.t_hi),
            }),
        updated: raw_version(r.updated),
        t_freeze: raw_f64(r.t_freeze),
    }
}
