//! The trusted reader of a scenario in normal form: what `cert::verify`
//! reads a certificate's embedded scenario with ([`read_normal`]).
//!
//! A certificate embeds the *normalised* scenario (every default explicit,
//! docs/formats.md §1), and `verify` accepts it only if its canonical bytes
//! are those of the scenario read back (the normal-form check of
//! `cert::verify`). So this reader needs no defaults, no derived widths and
//! no raw mirror of the file: the model reads the normal form as it is
//! written (`Deserialize`), and anything else (a `[defaults]` table, a left
//! out width, an unknown field) reads back to other bytes and is refused by
//! that check. Then [`read_normal`] applies the rules the obligations need
//! (`proofs/soundness.md` §6): the format; the dimension and the length of
//! every vector; non-empty boxes, an arena of positive extent; positive
//! horizon, deadlines (within it) and widths; non-negative radii,
//! disturbances and clearance; windows ordered inside `[0, deadline]`;
//! obstacle `active` inside `[0, H]`; valid unique names (obligation ids
//! name agents and obstacles); the size limits; priorities exact as JSON
//! numbers. The rules the controller, the falsifier and the planner need
//! (dynamics, gains, the heading band, the sample period, the input bound,
//! the controller gain) and where the sets lie are the loaders' (`validate`,
//! `validate_placement`: untrusted explanation, every message there), and
//! the `verify` command runs them too (`cli/verify.rs`).

use std::collections::HashSet;

use serde::{Deserialize, Deserializer};

use super::error::{json_error, Issue, ScenarioError};
use super::limits::{
    MAX_AGENTS, MAX_HULL_POINTS, MAX_NAME_LEN, MAX_OBSTACLES, MAX_PRIORITY, MAX_TEXT_LEN,
    MAX_WINDOWS,
};
use super::model::{Aabb, Agent, Dynamics, Obstacle, Scenario, Shape, SCENARIO_FORMAT};
use crate::geometry::Points;

/// Reads a scenario in normal form and applies the trusted rules; the first
/// broken rule is the error. Whether `text` *is* the normal form is the
/// caller's check (the canonical bytes of the result).
///
/// The text is a certificate's embedded scenario, so its limit is the
/// certificate's ([`crate::json::MAX_CERTIFICATE_BYTES`]): the normal form
/// writes every agent's fields in full, so the normal form of a scenario
/// file of [`super::limits::MAX_SCENARIO_BYTES`] may be larger than that (100,000 agents
/// written with `defaults` are 13 MB, about 60 MB in normal form).
pub fn read_normal(text: &str) -> Result<Scenario, ScenarioError> {
    let limit = crate::json::MAX_CERTIFICATE_BYTES;
    let s: Scenario = crate::json::read_strict_within(text, limit).map_err(json_error)?;
    rules(&s).map_err(|i| ScenarioError::Invalid(vec![i]))?;
    Ok(s)
}

/// A valid agent or obstacle name: 1 to [`MAX_NAME_LEN`] characters of
/// `A-Z a-z 0-9 _ - .`, the first a letter or digit.
pub(super) fn valid_name(name: &str) -> bool {
    name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
}

type Rule = Result<(), Issue>;

/// The issue at `path` (formatted as `format!`) unless `holds`.
macro_rules! ensure {
    ($holds:expr, $path:expr, $($rule:tt)+) => {
        let holds: bool = $holds;
        if !holds {
            let (path, rule) = ($path.to_string(), format!($($rule)+));
            return Err(Issue { path, rule });
        }
    };
}

// Every number read is finite: JSON has no other (the strict reader
// refuses `1e400`, a test below), so no rule asks.

/// `dim` entries.
fn vector(path: &str, v: &[f64], dim: usize) -> Rule {
    let n = v.len();
    ensure!(
        n == dim,
        path,
        "wrong dimension: has {n} entries, the scenario has dimension {dim}"
    );
    Ok(())
}

/// Corners of `dim` entries, `lo ≤ hi`.
fn aabb(path: &str, b: &Aabb, dim: usize) -> Rule {
    vector(&format!("{path}.lo"), &b.lo, dim)?;
    vector(&format!("{path}.hi"), &b.hi, dim)?;
    for k in 0..dim {
        let (lo, hi) = (b.lo[k], b.hi[k]);
        let at = format!("{path}.hi[{k}]");
        ensure!(
            lo <= hi,
            at,
            "lo > hi: lo[{k}] = {lo} is greater than hi[{k}] = {hi}"
        );
    }
    Ok(())
}

/// Every name of a list valid and none repeated.
fn names<'a>(list: &str, names: impl Iterator<Item = &'a str>) -> Rule {
    let mut seen = HashSet::new();
    for (i, name) in names.enumerate() {
        let path = format!("{list}[{i}].name");
        ensure!(valid_name(name), path, "invalid name {name:?}");
        ensure!(seen.insert(name), path, "duplicate name {name:?}");
    }
    Ok(())
}

/// The rules the obligations need (see the module text).
fn rules(s: &Scenario) -> Rule {
    let (dim, h) = (s.dimension, s.horizon);
    ensure!(
        s.format == SCENARIO_FORMAT,
        "format",
        "expected {SCENARIO_FORMAT:?}"
    );
    let text = |t: &str| t.len() <= MAX_TEXT_LEN && !t.chars().any(char::is_control);
    ensure!(
        !s.name.is_empty() && text(&s.name),
        "name",
        "1 to {MAX_TEXT_LEN} characters"
    );
    ensure!(
        s.description.len() <= MAX_TEXT_LEN,
        "description",
        "over {MAX_TEXT_LEN} bytes"
    );
    ensure!(
        dim == 2 || dim == 3,
        "dimension",
        "must be 2 or 3, found {dim}"
    );
    let agents = s.agents.len();
    ensure!(
        (1..=MAX_AGENTS).contains(&agents),
        "agents",
        "needs 1 to {MAX_AGENTS} agents"
    );
    ensure!(
        s.obstacles.len() <= MAX_OBSTACLES,
        "obstacles",
        "over {MAX_OBSTACLES} obstacles"
    );
    aabb("arena", &s.arena, dim)?;
    let extent = (0..dim).all(|k| s.arena.lo[k] < s.arena.hi[k]);
    ensure!(
        extent,
        "arena",
        "the arena must have positive extent in every dimension"
    );
    ensure!(s.clearance >= 0.0, "clearance", "must not be negative");
    ensure!(h > 0.0, "horizon", "must be positive");
    names("obstacles", s.obstacles.iter().map(|o| o.name.as_str()))?;
    for (i, o) in s.obstacles.iter().enumerate() {
        let p = format!("obstacles[{i}]");
        match &o.shape {
            Shape::Box(b) => aabb(&format!("{p}.box"), b, dim)?,
            Shape::Ball { center, radius } => {
                vector(&format!("{p}.ball.center"), center, dim)?;
                ensure!(
                    *radius >= 0.0,
                    format!("{p}.ball.radius"),
                    "must not be negative"
                );
            }
            Shape::Convex { points } => {
                let n = points.len();
                let ok = (1..=MAX_HULL_POINTS).contains(&n) && points.dim() == dim;
                let at = format!("{p}.convex.points");
                ensure!(
                    ok,
                    at,
                    "needs 1 to {MAX_HULL_POINTS} points of dimension {dim}"
                );
            }
        }
        if let Some([t0, t1]) = o.active {
            let ok = 0.0 <= t0 && t0 <= t1 && t1 <= h;
            ensure!(
                ok,
                format!("{p}.active"),
                "must satisfy 0 <= t0 <= t1 <= H = {h}"
            );
        }
    }
    names("agents", s.agents.iter().map(|a| a.name.as_str()))?;
    for (i, a) in s.agents.iter().enumerate() {
        agent(&format!("agents[{i}]"), a, dim, h)?;
    }
    Ok(())
}

fn agent(p: &str, a: &Agent, dim: usize, horizon: f64) -> Rule {
    let f = |field: &str| format!("{p}.{field}");
    aabb(&f("start"), &a.start, dim)?;
    aabb(&f("target"), &a.target, dim)?;
    let d = a.deadline;
    ensure!(
        d > 0.0 && d <= horizon,
        f("deadline"),
        "must be in (0, H = {horizon}]"
    );
    ensure!(a.radius >= 0.0, f("radius"), "must not be negative");
    ensure!(
        a.disturbance >= 0.0,
        f("disturbance"),
        "must not be negative"
    );
    ensure!(a.min_width > 0.0, f("min_width"), "must be positive");
    ensure!(
        a.max_width >= a.min_width,
        f("max_width"),
        "smaller than min_width"
    );
    ensure!(
        a.windows.len() <= MAX_WINDOWS,
        f("windows"),
        "over {MAX_WINDOWS} windows"
    );
    let mut end = 0.0;
    for (k, w) in a.windows.iter().enumerate() {
        let wp = f(&format!("windows[{k}]"));
        aabb(&format!("{wp}.box"), &w.set, dim)?;
        let ok = end <= w.from && w.from <= w.to && w.to <= d;
        ensure!(
            ok,
            wp,
            "windows must be ordered without overlap, ending by the deadline"
        );
        end = w.to;
    }
    // The dynamics' form only (the side conditions read it); the values are
    // the controller's (`validate_agent`).
    if let Dynamics::Linear { a: ma, b: mb } = &a.dynamics {
        for (name, m) in [("a", ma), ("b", mb)] {
            let path = f(&format!("dynamics.{name}"));
            ensure!(m.len() == dim, path, "wrong dimension: needs {dim} rows");
            (m.iter().enumerate())
                .try_for_each(|(r, row)| vector(&format!("{path}[{r}]"), row, dim))?;
        }
    }
    let exact = a.priority.unsigned_abs() <= MAX_PRIORITY.unsigned_abs();
    ensure!(
        exact,
        f("priority"),
        "magnitude must be at most 2^53 (exact as a JSON number)"
    );
    Ok(())
}

/// An obstacle as the normal form writes it: its name, exactly one of
/// `box`, `ball`, `convex`, and `active` when it is not the whole horizon.
impl<'de> Deserialize<'de> for Obstacle {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Obstacle, D::Error> {
        #[derive(Deserialize)]
        struct Written {
            name: String,
            #[serde(rename = "box")]
            box_: Option<Aabb>,
            ball: Option<Ball>,
            convex: Option<Convex>,
            active: Option<[f64; 2]>,
        }
        #[derive(Deserialize)]
        struct Ball {
            center: Vec<f64>,
            radius: f64,
        }
        #[derive(Deserialize)]
        struct Convex {
            points: Points,
        }
        let w = Written::deserialize(d)?;
        let shape = match (w.box_, w.ball, w.convex) {
            (Some(b), None, None) => Shape::Box(b),
            (None, Some(Ball { center, radius }), None) => Shape::Ball { center, radius },
            (None, None, Some(Convex { points })) => Shape::Convex { points },
            _ => {
                return Err(serde::de::Error::custom(
                    "an obstacle needs exactly one of `box`, `ball`, `convex`",
                ))
            }
        };
        Ok(Obstacle {
            name: w.name,
            shape,
            active: w.active,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every shipped scenario reads back from its normal form as itself.
    #[test]
    fn the_normal_form_of_every_shipped_scenario_reads_back() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_some_and(|x| x == "toml") {
                let s = super::super::load(&path).unwrap();
                let again = read_normal(&s.canonical_json()).unwrap();
                assert_eq!(again, s, "{}", path.display());
                assert_eq!(again.canonical_sha256(), s.canonical_sha256());
                n += 1;
            }
        }
        assert!(n >= 4, "only {n} scenarios");
    }

    /// The kernel's rules refuse a normal form that breaks one, naming it.
    #[test]
    fn a_broken_rule_is_named() {
        let s = super::super::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios/paper-robots-2d.toml"),
        )
        .unwrap();
        let v = s.to_json_value();
        let broken = |edit: &dyn Fn(&mut serde_json::Value), path: &str| {
            let mut v = v.clone();
            edit(&mut v);
            let e = read_normal(&v.to_string()).unwrap_err();
            assert!(e.to_string().starts_with(path), "{e} (want {path})");
        };
        broken(
            &|v| v["agents"][0]["min_width"] = 0.0.into(),
            "agents[0].min_width",
        );
        broken(
            &|v| v["agents"][1]["name"] = v["agents"][0]["name"].clone(),
            "agents[1].name",
        );
        broken(
            &|v| v["agents"][0]["start"]["lo"][0] = 99.0.into(),
            "agents[0].start.hi[0]",
        );
        broken(
            &|v| v["agents"][0]["deadline"] = 1e9.into(),
            "agents[0].deadline",
        );
        broken(
            &|v| v["agents"][0]["priority"] = (1i64 << 60).into(),
            "agents[0].priority",
        );
        broken(&|v| v["arena"]["hi"] = serde_json::json!([1.0]), "arena.hi");
        broken(&|v| v["dimension"] = 4.into(), "dimension");
        broken(&|v| v["format"] = "x".into(), "format");
        broken(
            &|v| v["agents"][0]["radius"] = (-1.0).into(),
            "agents[0].radius",
        );
        let huge = v
            .to_string()
            .replacen("\"radius\":", "\"radius\":1e400,\"r\":", 1);
        assert!(
            read_normal(&huge).is_err(),
            "1e400 is not a number JSON reads"
        );
    }
}
