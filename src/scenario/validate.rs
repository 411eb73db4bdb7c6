//! Every validation rule of docs/formats.md §1, applied to a parsed file. Each
//! violation is an [`Issue`] naming the field path (`agents[2].target.hi[1]`) and
//! the rule; all violations of a file are collected, not just the first.
//!
//! The rules of the whole file are here; those of one agent are in
//! `validate_agent` and of one obstacle in `validate_obstacle`. Where the
//! agents' sets lie (`validate_placement`: in the arena, clear of obstacles,
//! reachable in time, disjoint) is help for users, not a decision: every
//! such rule is an obligation that `check` refutes anyway
//! (`proofs/soundness.md` §6). So [`validate`] (run by
//! [`from_json`](super::from_json)) leaves it out, and the loaders
//! of the commands run [`validate_placement::validate_all`](super::validate_placement)
//! (this file's rules, then those, in one list of issues).
//!
//! UNTRUSTED (explanation): `cert::verify` reads a certificate's scenario
//! in normal form with only the rules its obligations need
//! ([`read_normal`](super::read_normal)); these files hold every rule of
//! the file format, defaults and derived widths included, in the users'
//! words, and the `verify` command runs them too.

use super::checks::{repeated, Ctx};
use super::error::Issue;
use super::model::{Scenario, SCENARIO_FORMAT};
use super::raw::RawScenario;
use super::{validate_agent, validate_obstacle};
use crate::geometry::Aabb;

// The limits, where callers have always named them (`validate::MAX_AGENTS`).
pub use super::limits::{
    HULL_TEST_OVERHEAD, MAX_AGENTS, MAX_HULL_POINTS, MAX_HULL_WORK, MAX_ISSUES, MAX_NAME_LEN,
    MAX_OBSTACLES, MAX_PRIORITY, MAX_TEXT_LEN, MAX_WINDOWS,
};

/// Validates a parsed file and builds the normalised [`Scenario`], with
/// every rule but the placement rules (see above).
pub fn validate(raw: RawScenario) -> Result<Scenario, Vec<Issue>> {
    finish(begin(raw)?)
}

/// A file checked up to the placement rules: the issues so far and what
/// parsed (agents with their index in the file).
pub(super) struct Parts {
    pub(super) cx: Ctx,
    pub(super) arena: Option<Aabb>,
    pub(super) obstacles: Vec<super::model::Obstacle>,
    pub(super) agents: Vec<(usize, super::model::Agent)>,
    pub(super) horizon: f64,
    count: usize,
    name: String,
    description: String,
    dimension: usize,
    clearance: f64,
}

/// Every rule of this file and of one agent or obstacle; `Err` only where
/// the file cannot be checked further (format, dimension, size limits).
pub(super) fn begin(mut raw: RawScenario) -> Result<Parts, Vec<Issue>> {
    let mut cx = Ctx::new();
    if raw.format != SCENARIO_FORMAT {
        cx.fail(
            "format",
            format!(
                "unsupported format {:?}: expected {SCENARIO_FORMAT:?}",
                raw.format
            ),
        );
    }
    if raw.name.is_empty()
        || raw.name.len() > MAX_TEXT_LEN
        || raw.name.chars().any(char::is_control)
    {
        cx.fail(
            "name",
            format!("must be 1 to {MAX_TEXT_LEN} characters without control characters"),
        );
    }
    let description = raw.description.clone().unwrap_or_default();
    if description.len() > MAX_TEXT_LEN {
        cx.fail("description", format!("longer than {MAX_TEXT_LEN} bytes"));
    }
    let dim = match raw.dimension {
        2 => 2,
        3 => 3,
        other => {
            cx.fail("dimension", format!("must be 2 or 3, found {other}"));
            return Err(cx.finish());
        }
    };

    // Size limits first: a hostile file stops here before any quadratic work.
    if raw.agents.is_empty() {
        cx.fail("agents", "a scenario needs at least one agent");
    }
    if raw.agents.len() > MAX_AGENTS {
        cx.fail(
            "agents",
            format!("{} agents exceed the limit {MAX_AGENTS}", raw.agents.len()),
        );
    }
    if raw.obstacles.len() > MAX_OBSTACLES {
        cx.fail(
            "obstacles",
            format!(
                "{} obstacles exceed the limit {MAX_OBSTACLES}",
                raw.obstacles.len()
            ),
        );
    }
    if !cx.issues.is_empty() {
        return Err(cx.finish());
    }

    let arena = cx.aabb("arena", &raw.arena, dim);
    if let Some(a) = &arena {
        for k in 0..dim {
            if a.lo[k] >= a.hi[k] {
                cx.fail(
                    format!("arena.hi[{k}]"),
                    "the arena must have positive extent in every dimension",
                );
            }
        }
    }
    let clearance = raw.clearance.unwrap_or(0.0);
    cx.non_negative("clearance", clearance);

    // The horizon defaults to the largest deadline.
    let defaults = raw.defaults.take().unwrap_or_default();
    let largest_deadline = (raw.agents.iter())
        .filter_map(|a| a.deadline.or(defaults.deadline))
        .filter(|d| d.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let horizon = match raw.horizon {
        Some(h) => {
            cx.positive("horizon", h);
            h
        }
        None => largest_deadline,
    };
    let obstacles =
        validate_obstacle::obstacles(&mut cx, std::mem::take(&mut raw.obstacles), dim, horizon);

    // Each raw agent is read into the model and dropped, its settings merged
    // with the defaults one at a time: the raw agents (boxed, some 350 bytes
    // each) give their memory back while the model is built.
    let repeated = repeated(raw.agents.iter().map(|a| a.name.as_str()));
    let count = raw.agents.len();
    let mut agents = Vec::with_capacity(count);
    for (i, ra) in std::mem::take(&mut raw.agents).into_iter().enumerate() {
        let p = format!("agents[{i}]");
        cx.name(&p, "agent", &ra.name, repeated.contains(&i));
        let m = &ra.merged(&defaults);
        if let Some(agent) = validate_agent::agent(&mut cx, i, &ra, m, dim, horizon) {
            agents.push((i, agent));
        }
    }

    Ok(Parts {
        cx,
        arena,
        obstacles,
        agents,
        horizon,
        count,
        name: raw.name,
        description,
        dimension: dim,
        clearance,
    })
}

/// The scenario of `parts`, or every issue found.
pub(super) fn finish(parts: Parts) -> Result<Scenario, Vec<Issue>> {
    let Parts {
        mut cx,
        arena,
        obstacles,
        agents,
        horizon,
        count,
        name,
        description,
        dimension,
        clearance,
    } = parts;
    if !cx.issues.is_empty() || arena.is_none() || agents.len() != count {
        if cx.issues.is_empty() {
            cx.fail("agents", "invalid agent");
        }
        return Err(cx.finish());
    }
    Ok(Scenario {
        format: SCENARIO_FORMAT.to_string(),
        name,
        description,
        dimension,
        horizon,
        clearance,
        arena: arena.expect("checked above"),
        obstacles,
        agents: agents.into_iter().map(|(_, a)| a).collect(),
    })
}
