//! Timestamped trajectories (what a navigation stack or a reactive planner
//! such as ORCA logs): CSV `agent,t,x,y[,z]` with a header, or the same
//! samples as JSON (`tubecert-trajectories/v1`). The semantics — linear
//! interpolation, the tolerance as the tube's half-width, the hold after the
//! last sample — are [`super::linear`]'s.
//!
//! # CSV
//!
//! ```text
//! agent,t,x,y
//! robot-1,0,1.0,2.0
//! robot-1,0.5,1.25,2.0
//! robot-2,0,4.0,2.0
//! ```
//!
//! - The header names the columns, in any order: `agent`, `t`, `x`, `y`,
//!   and `z` exactly when the scenario is 3-D. Another column (`yaw`, …) is
//!   refused, or ignored with `--ignore-extra-columns`; a column named twice
//!   is refused. RFC 4180 quoting; fields are trimmed; blank lines are
//!   skipped; a UTF-8 byte order mark is dropped.
//! - Rows of different agents may interleave in any way; each agent's rows
//!   are in time order.
//!
//! # JSON
//!
//! ```json
//! { "format": "tubecert-trajectories/v1",
//!   "tolerance": 0.05,
//!   "trajectories": [
//!     { "agent": "robot-1", "tolerance": 0.1,
//!       "samples": [[0, 1.0, 2.0], [0.5, 1.25, 2.0]] } ] }
//! ```
//!
//! `samples[i] = [t, x, y]` or `[t, x, y, z]`; `tolerance` (global or per
//! trajectory) is optional when `--tolerance` is given: a per-agent value
//! wins over a global one, and the command line's over the file's. Every
//! agent appears once. Strict JSON (unknown fields and duplicate keys are
//! errors); schema: `tubecert schema trajectories`.
//!
//! # Errors (each names the line or the field path)
//!
//! A time not after the agent's previous one (duplicated or going back), a
//! non-finite number (NaN, inf), an unknown agent, an agent with no samples,
//! a first sample after `t = 0`, a first position outside the agent's
//! start set, a sample past the scenario's horizon, a row with another
//! number of fields than the header or a sample with another dimension than
//! the scenario's (mixed dimensions), an empty file or one with a header
//! only, a file larger than [`MAX_CSV_BYTES`], and more samples than
//! [`super::linear::MAX_SAMPLES`] in all or [`crate::tube::MAX_SEGMENTS`]
//! for one agent.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use serde::Deserialize;

use super::error::{invalid, ImportError, Imported};
use super::linear::{self, Collector, Place, Tolerances};
use crate::scenario::Scenario;

/// The format tag of JSON trajectory files.
pub const TRAJECTORIES_FORMAT: &str = "tubecert-trajectories/v1";

/// JSON Schema of the JSON layout (`tubecert schema trajectories`).
pub const SCHEMA: &str = include_str!("trajectories.schema.json");

/// Largest CSV file read, in bytes (it is read as a stream; what it costs
/// is its samples, at most [`super::linear::MAX_SAMPLES`]).
pub const MAX_CSV_BYTES: u64 = 1 << 30;

/// Options of a trajectory import.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The tracking tolerances (`--tolerance`).
    pub tolerances: Tolerances,
    /// Ignore columns other than `agent,t,x,y[,z]` instead of refusing them.
    pub ignore_extra_columns: bool,
}

/// Reads a CSV trajectory file for `scenario` and converts it into a plan.
pub fn load_csv(path: &Path, scenario: &Scenario, opts: &Options) -> Result<Imported, ImportError> {
    read_csv(
        super::error::open_capped(path, MAX_CSV_BYTES)?,
        scenario,
        opts,
    )
}

/// [`load_csv`] of CSV text read from `input`.
pub fn read_csv(
    input: impl Read,
    scenario: &Scenario,
    opts: &Options,
) -> Result<Imported, ImportError> {
    let tolerances = opts.tolerances.resolve(scenario, &HashMap::new(), None)?;
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(input);
    let d = scenario.dimension;
    let mut record = csv::ByteRecord::new();
    let mut read = |record: &mut csv::ByteRecord| -> Result<bool, ImportError> {
        reader.read_byte_record(record).map_err(|e| csv_error(&e))
    };
    if !read(&mut record)? {
        return Err(invalid(
            "",
            "empty file: expected a header line agent,t,x,y (and z in 3-D)",
        ));
    }
    let columns = Columns::of(&record, d, opts.ignore_extra_columns)?;
    let mut collector = Collector::new(scenario);
    let mut lo = [0.0; 3];
    while read(&mut record)? {
        let line = record.position().map_or(0, |p| p.line());
        let place = Place::Line(line);
        if record.len() != columns.count {
            return Err(invalid(
                place.to_string(),
                format!(
                    "{} fields, the header has {} ({}){}",
                    record.len(),
                    columns.count,
                    columns.names,
                    if record.len() < columns.count {
                        " (a missing coordinate: mixed dimensions?)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        let field = |i: usize| record.get(i).unwrap_or_default();
        let name = std::str::from_utf8(field(columns.agent))
            .map_err(|_| invalid(place.to_string(), "the agent name is not UTF-8 text"))?;
        let agent = collector.agent(name, place)?;
        let number = |i: usize, what: &str| -> Result<f64, ImportError> {
            let text = std::str::from_utf8(field(i)).unwrap_or("");
            text.parse::<f64>().map_err(|_| {
                invalid(
                    place.to_string(),
                    format!(
                        "{what} is not a number: {:?}",
                        super::error::shown(&String::from_utf8_lossy(field(i)))
                    ),
                )
            })
        };
        let t = number(columns.t, "t")?;
        for k in 0..d {
            lo[k] = number(columns.coords[k], ["x", "y", "z"][k])?;
        }
        collector.push(agent, t, &lo[..d], &lo[..d], place)?;
    }
    if collector_is_empty(&collector, scenario) {
        return Err(invalid("", "no samples: the file has a header only"));
    }
    let (tracks, samples) = collector.finish(&tolerances)?;
    linear::plan(&tracks, scenario, samples)
}

fn collector_is_empty(c: &Collector<'_>, s: &Scenario) -> bool {
    (0..s.agents.len()).all(|i| c.count(i) == 0)
}

fn csv_error(e: &csv::Error) -> ImportError {
    let place = e
        .position()
        .map_or(String::new(), |p| format!("line {}", p.line()));
    match e.kind() {
        csv::ErrorKind::Io(io) => invalid("", format!("cannot read: {io}")),
        _ => invalid(place, format!("CSV error: {e}")),
    }
}

/// Where the columns are.
struct Columns {
    agent: usize,
    t: usize,
    coords: [usize; 3],
    count: usize,
    names: String,
}

impl Columns {
    fn of(header: &csv::ByteRecord, d: usize, ignore_extra: bool) -> Result<Columns, ImportError> {
        let at = "line 1";
        let mut found: HashMap<&str, usize> = HashMap::new();
        let mut names = Vec::new();
        for (i, raw) in header.iter().enumerate() {
            let name = std::str::from_utf8(raw)
                .map_err(|_| invalid(at, "the header is not UTF-8 text"))?;
            // A byte order mark before the first name is not part of it.
            let name = if i == 0 {
                name.trim_start_matches('\u{feff}')
            } else {
                name
            };
            if names.len() < 10 {
                names.push(super::error::shown(name));
            } else if names.len() == 10 {
                names.push("…".to_string());
            }
            let known = matches!(name, "agent" | "t" | "x" | "y" | "z");
            if known {
                if found.insert(name, i).is_some() {
                    return Err(invalid(at, format!("column {name:?} appears twice")));
                }
            } else if !ignore_extra {
                return Err(invalid(
                    at,
                    format!(
                        "column {} {:?} is not one of agent, t, x, y, z: pass --ignore-extra-columns to ignore it",
                        i + 1,
                        super::error::shown(name)
                    ),
                ));
            }
        }
        let want: &[&str] = if d == 3 {
            &["agent", "t", "x", "y", "z"]
        } else {
            &["agent", "t", "x", "y"]
        };
        if d == 2 && found.contains_key("z") {
            return Err(invalid(
                at,
                "column \"z\": the scenario is 2-D (mixed dimensions)",
            ));
        }
        for w in want {
            if !found.contains_key(w) {
                return Err(invalid(
                    at,
                    format!(
                        "no column {w:?}: the header must name {} (found {})",
                        want.join(","),
                        names.join(",")
                    ),
                ));
            }
        }
        Ok(Columns {
            agent: found["agent"],
            t: found["t"],
            coords: [found["x"], found["y"], found.get("z").copied().unwrap_or(0)],
            count: header.len(),
            names: names.join(","),
        })
    }
}

/// The JSON layout as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrajectories {
    /// Always [`TRAJECTORIES_FORMAT`].
    pub format: String,
    /// Tolerance for every trajectory without its own.
    pub tolerance: Option<f64>,
    /// One per agent.
    #[serde(deserialize_with = "crate::plan::tubes")]
    pub trajectories: Vec<RawTrajectory>,
}

/// One agent's samples.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTrajectory {
    /// The agent.
    pub agent: String,
    /// Its tolerance.
    pub tolerance: Option<f64>,
    /// `[t, x, y]` or `[t, x, y, z]`.
    #[serde(deserialize_with = "super::linear::samples")]
    pub samples: Vec<Sample>,
}

/// `[t, x, y(, z)]`: at most 4 numbers kept while read.
#[derive(Debug)]
pub struct Sample(pub Vec<f64>);

impl<'de> Deserialize<'de> for Sample {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        crate::input::bounded_vec(d, 4, |n| {
            format!("{n} numbers: a sample is [t, x, y] or [t, x, y, z]")
        })
        .map(Sample)
    }
}

/// Largest JSON trajectory file, in bytes (the strict JSON reader's limit).
pub const MAX_JSON_BYTES: usize = crate::json::MAX_JSON_BYTES;

/// Reads a JSON trajectory file for `scenario` and converts it into a plan.
pub fn load_json(
    path: &Path,
    scenario: &Scenario,
    opts: &Options,
) -> Result<Imported, ImportError> {
    let text = super::error::read_text(path, MAX_JSON_BYTES as u64)?;
    convert_json(&parse_json(&text)?, scenario, opts)
}

/// Parses the JSON layout strictly.
pub fn parse_json(text: &str) -> Result<RawTrajectories, ImportError> {
    super::error::read_layout(text, TRAJECTORIES_FORMAT, |r: &RawTrajectories| &r.format)
}

/// Converts the parsed JSON layout into a plan for `scenario`.
pub fn convert_json(
    raw: &RawTrajectories,
    scenario: &Scenario,
    opts: &Options,
) -> Result<Imported, ImportError> {
    let tol_ok = |x: f64| x.is_finite() && x >= 0.0;
    if let Some(t) = raw.tolerance.filter(|&t| !tol_ok(t)) {
        return Err(invalid(
            "tolerance",
            format!("must be a finite number >= 0, found {t}"),
        ));
    }
    let mut collector = Collector::new(scenario);
    let mut file_tols = HashMap::new();
    let mut seen: HashMap<usize, usize> = HashMap::new();
    for (i, tr) in raw.trajectories.iter().enumerate() {
        let path = format!("trajectories[{i}]");
        let agent = collector
            .agent(
                &tr.agent,
                Place::Item {
                    list: "trajectories",
                    item: i,
                    field: "samples",
                    sample: 0,
                },
            )
            .map_err(|_| {
                invalid(
                    format!("{path}.agent"),
                    format!(
                        "unknown agent {:?}: the scenario {:?} has no agent of that name",
                        super::error::shown(&tr.agent),
                        scenario.name
                    ),
                )
            })?;
        if let Some(j) = seen.insert(agent, i) {
            return Err(invalid(
                format!("{path}.agent"),
                format!("agent {:?} already has trajectories[{j}]", tr.agent),
            ));
        }
        if let Some(t) = tr.tolerance {
            if !tol_ok(t) {
                return Err(invalid(
                    format!("{path}.tolerance"),
                    format!("must be a finite number >= 0, found {t}"),
                ));
            }
            file_tols.insert(agent, t);
        }
        if tr.samples.is_empty() {
            return Err(invalid(format!("{path}.samples"), "no samples"));
        }
        for (k, s) in tr.samples.iter().enumerate() {
            let place = Place::Item {
                list: "trajectories",
                item: i,
                field: "samples",
                sample: k,
            };
            let Some((&t, p)) = s.0.split_first() else {
                return Err(invalid(
                    place.to_string(),
                    "an empty sample: [t, x, y] or [t, x, y, z]",
                ));
            };
            collector.push(agent, t, p, p, place)?;
        }
    }
    let tolerances = opts
        .tolerances
        .resolve(scenario, &file_tols, raw.tolerance)?;
    let (tracks, samples) = collector.finish(&tolerances)?;
    linear::plan(&tracks, scenario, samples)
}
