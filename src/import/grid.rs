//! Grid solutions of multi-agent path finding (CBS, PBS, LaCAM, PIBT) as
//! plans, under a stated execution model.
//!
//! # Execution model
//!
//! Cell `(x, y)` is column `x`, row `y` (as in MovingAI `.scen` files and
//! in the solvers' output); its centre is `((x + ½)·C, (y + ½)·C)` for the
//! cell size `C`, so the world's `y` axis runs along the map's rows (the
//! layout of [`super::movingai`]'s scenarios). Step `k` of the solution is
//! reached at `t_k = k·τ`, `τ = C / V` for the speed `V`; between steps a
//! robot moves **straight between the cell centres at constant speed**
//! (`V` along the axis of a move to a side neighbour), a repeated cell is a
//! **wait in place**, and after its last step a robot stays. Each robot is
//! the disc of the scenario's radius around that point; the tolerance `TOL`
//! is how far (per axis) the real robot may be from it. This is
//! [`super::linear`]'s trajectory through the cell centres.
//!
//! The tube contains that execution, computed in exact real arithmetic from
//! `C` and `V`, ± `TOL`: the cell centres are enclosed in intervals, and
//! since `t_k` is a double near `k·C/V`, the tolerance is widened by `V` times
//! a bound of that rounding (about `10⁻¹⁵ s` per step).
//!
//! # Layouts
//!
//! - The text that LaCAM and PIBT write: optional `key=value` lines (LaCAM's
//!   `agents=`, `map_file=`, `solved=`, `starts=`, …), a `solution=` line,
//!   then one line per timestep, `k:(x,y),(x,y),…,` with every agent's cell
//!   in scenario order (the trailing comma optional; pypibt writes these
//!   lines without the header). Timesteps are numbered `0, 1, 2, …`.
//! - JSON (`tubecert-grid-paths/v1`): `{"format": …, "paths": [{"agent":
//!   "agent-0", "cells": [[x, y], …]}, …]}`, one path per agent in any
//!   order, `cells[k]` the cell at step `k`; a shorter path holds its last
//!   cell (schema: `tubecert schema grid-paths`).
//!
//! Refused, naming the line or field: a step of more than one cell along an
//! axis (a wait, a side move or a diagonal move per step), a cell whose
//! centre lies outside the arena, a first cell whose centre is outside the
//! agent's start set, a timestep past the horizon, a line with another
//! number of cells than the scenario has agents, a skipped or repeated
//! timestep number, `solved=0`, `agents=` other than the scenario's count,
//! and anything that is not one of the lines above.

use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

use serde::Deserialize;

use super::error::{invalid, ImportError, Imported};
use super::linear::{self, Collector, Place, Tolerances};
use crate::interval::Interval;
use crate::scenario::Scenario;

/// The format tag of JSON grid paths.
pub const GRID_PATHS_FORMAT: &str = "tubecert-grid-paths/v1";

/// JSON Schema of the JSON layout (`tubecert schema grid-paths`).
pub const SCHEMA: &str = include_str!("grid-paths.schema.json");

/// Largest solution text read, in bytes (read line by line).
pub const MAX_SOLUTION_BYTES: u64 = 1 << 30;

/// The execution model's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Cell size `C` (metres), positive and finite.
    pub cell: f64,
    /// Speed `V` (metres per second), positive and finite.
    pub speed: f64,
}

impl Model {
    /// The model, if `C` and `V` are positive finite numbers.
    pub fn new(cell: f64, speed: f64) -> Result<Model, String> {
        if !(cell.is_finite() && cell > 0.0) {
            return Err(format!(
                "--cell must be a positive number (metres), found {cell}"
            ));
        }
        if !(speed.is_finite() && speed > 0.0) {
            return Err(format!(
                "--speed must be a positive number (metres per second), found {speed}"
            ));
        }
        Model { cell, speed }.tau().map(|_| Model { cell, speed })
    }

    /// An enclosure of the step duration `τ = C / V` (a point when the
    /// division is exact).
    fn tau(&self) -> Result<Interval, String> {
        let q = self.cell / self.speed;
        let exact = q.is_finite() && q > 1e-290 && q.mul_add(self.speed, -self.cell) == 0.0;
        let tau = if exact {
            Some(Interval::point(q))
        } else {
            Interval::point(self.cell).checked_div(Interval::point(self.speed))
        };
        tau.filter(|t| t.is_finite() && t.lo() > 0.0)
            .ok_or_else(|| {
                format!(
                    "the step C/V = {}/{} s is not a positive finite duration",
                    self.cell, self.speed
                )
            })
    }
}

/// An enclosure of `a·b`: the point `a·b` when the product is exact (its
/// fused residual `a·b − fl(a·b)` is 0 and nothing underflows), else the
/// interval product.
fn product(a: f64, b: Interval) -> Interval {
    if b.lo() == b.hi() {
        let p = a * b.lo();
        let normal = p == 0.0 || p.abs() > 1e-290;
        if p.is_finite() && normal && a.mul_add(b.lo(), -p) == 0.0 {
            return Interval::point(p);
        }
    }
    Interval::point(a) * b
}

/// Builds the samples of a grid execution, step by step.
struct Steps<'s> {
    collector: Collector<'s>,
    scenario: &'s Scenario,
    model: Model,
    tau: Interval,
    /// Per agent, its last cell.
    last: Vec<Option<(u64, u64)>>,
    /// The largest step number seen.
    max_step: u64,
    /// Per agent, its tolerance as given.
    tolerances: Vec<f64>,
}

impl<'s> Steps<'s> {
    /// No steps yet, for `scenario` under `model`, each agent's tolerance
    /// resolved from `tolerances`.
    fn new(
        scenario: &'s Scenario,
        model: Model,
        tolerances: &Tolerances,
    ) -> Result<Steps<'s>, ImportError> {
        let tolerances = tolerances.resolve(scenario, &HashMap::new(), None)?;
        Ok(Steps {
            collector: Collector::new(scenario),
            scenario,
            model,
            tau: model.tau().map_err(|e| invalid("", e))?,
            last: vec![None; scenario.agents.len()],
            max_step: 0,
            tolerances,
        })
    }

    /// Agent `agent` is in `cell` at step `k`.
    fn push(
        &mut self,
        agent: usize,
        k: u64,
        cell: (u64, u64),
        place: Place,
    ) -> Result<(), ImportError> {
        let s = self.scenario;
        let name = &s.agents[agent].name;
        if let Some(prev) = self.last[agent] {
            if prev.0.abs_diff(cell.0) > 1 || prev.1.abs_diff(cell.1) > 1 {
                return Err(invalid(
                    place.to_string(),
                    format!(
                        "agent {name:?} moves from ({}, {}) to ({}, {}) in one step: a step is a wait or a move to a neighbouring cell",
                        prev.0, prev.1, cell.0, cell.1
                    ),
                ));
            }
        }
        self.last[agent] = Some(cell);
        let c = Interval::point(self.model.cell);
        // (x + ½)·C: x + ½ is exact for any cell index below 2^52
        let centre = [cell.0, cell.1].map(|x| product(x as f64 + 0.5, c));
        let lo: Vec<f64> = centre.iter().map(|i| i.lo()).collect();
        let hi: Vec<f64> = centre.iter().map(|i| i.hi()).collect();
        if s.dimension != 2 {
            return Err(invalid(
                place.to_string(),
                format!(
                    "a grid solution is 2-D, the scenario has dimension {}",
                    s.dimension
                ),
            ));
        }
        let inside = (0..2).all(|d| s.arena.lo[d] <= lo[d] && hi[d] <= s.arena.hi[d]);
        if !inside {
            return Err(invalid(
                place.to_string(),
                format!(
                    "agent {name:?} is in cell ({}, {}), whose centre ({}, {}) lies outside the arena [{}, {}] x [{}, {}] (cell size {} m)",
                    cell.0, cell.1, centre[0].mid(), centre[1].mid(),
                    s.arena.lo[0], s.arena.hi[0], s.arena.lo[1], s.arena.hi[1], self.model.cell
                ),
            ));
        }
        let t = product(k as f64, self.tau).mid();
        if t > s.horizon {
            return Err(invalid(
                place.to_string(),
                format!(
                    "step {k} is reached at t = {k}·C/V = {t} s, past the scenario's horizon {} s (a step takes {} s): the scenario needs a later deadline (import --movingai --deadline)",
                    s.horizon,
                    self.tau.mid()
                ),
            ));
        }
        self.max_step = self.max_step.max(k);
        self.collector.push(agent, t, &lo, &hi, place)
    }

    /// The plan, with every tolerance widened by the clock's rounding.
    fn finish(self) -> Result<Imported, ImportError> {
        // |t_k − k·C/V| ≤ e for every step: the enclosure of the last step's time
        let e = product(self.max_step as f64, self.tau).width_up();
        // the execution is V-Lipschitz per axis, and the plan's clock is a
        // time warp of it by at most e: positions differ by at most V·e
        let slack = Interval::point(self.model.speed) * Interval::point(e);
        let widened: Vec<f64> = self
            .tolerances
            .iter()
            .map(|&tol| (Interval::point(tol) + slack).hi())
            .collect();
        let (tracks, samples) = self.collector.finish(&widened)?;
        linear::plan(&tracks, self.scenario, samples)
    }
}

/// Reads a LaCAM / PIBT solution text for `scenario`.
pub fn load_text(
    path: &Path,
    scenario: &Scenario,
    model: Model,
    tolerances: &Tolerances,
) -> Result<Imported, ImportError> {
    read_text(
        super::error::open_capped(path, MAX_SOLUTION_BYTES)?,
        scenario,
        model,
        tolerances,
    )
}

/// [`load_text`] of text read from `input`.
pub fn read_text(
    mut input: impl BufRead,
    scenario: &Scenario,
    model: Model,
    tolerances: &Tolerances,
) -> Result<Imported, ImportError> {
    let mut steps = Steps::new(scenario, model, tolerances)?;
    let n = scenario.agents.len();
    let mut line = String::new();
    let mut number = 0u64;
    let mut in_solution = false;
    let mut next_step = 0u64;
    let mut cells = Vec::with_capacity(n);
    loop {
        line.clear();
        let read = input.read_line(&mut line).map_err(|e| {
            invalid(
                "",
                if e.kind() == std::io::ErrorKind::InvalidData {
                    format!("not UTF-8 text after line {number}")
                } else {
                    format!("cannot read: {e}")
                },
            )
        })?;
        if read == 0 {
            break;
        }
        number += 1;
        let at = Place::Line(number);
        let text = line.trim();
        if text.is_empty() {
            continue;
        }
        if text.starts_with(|c: char| c.is_ascii_digit()) {
            in_solution = true;
            let (k, rest) = text
                .split_once(':')
                .ok_or_else(|| invalid(at.to_string(), "a timestep line is k:(x,y),(x,y),..."))?;
            let k: u64 = k.trim().parse().map_err(|_| {
                invalid(
                    at.to_string(),
                    format!("timestep {:?} is not a number", super::error::shown(k)),
                )
            })?;
            if k != next_step {
                return Err(invalid(
                    at.to_string(),
                    format!("timestep {k}, expected {next_step}: timesteps are numbered 0, 1, 2, ... without gaps"),
                ));
            }
            next_step += 1;
            cells.clear();
            parse_cells(rest, &mut cells, n + 1).map_err(|m| invalid(at.to_string(), m))?;
            if cells.len() != n {
                return Err(invalid(
                    at.to_string(),
                    format!(
                        "{} cells, the scenario has {n} agents (one cell per agent, in scenario order)",
                        if cells.len() > n {
                            format!("more than {n}")
                        } else {
                            cells.len().to_string()
                        }
                    ),
                ));
            }
            for (agent, &cell) in cells.iter().enumerate() {
                steps.push(agent, k, cell, at)?;
            }
        } else if let (false, Some((key, value))) = (in_solution, text.split_once('=')) {
            let (key, value) = (key.trim(), value.trim());
            match key {
                "solution" if value.is_empty() => in_solution = true,
                "solved" if value == "0" => {
                    return Err(invalid(
                        at.to_string(),
                        "the solver reports no solution (solved=0)",
                    ))
                }
                "agents" if value != n.to_string() => {
                    return Err(invalid(
                        at.to_string(),
                        format!(
                            "agents={}, the scenario has {n} agents",
                            super::error::shown(value)
                        ),
                    ))
                }
                _ => {}
            }
        } else {
            return Err(invalid(
                at.to_string(),
                format!(
                    "expected {}: {:?}",
                    if in_solution {
                        "a timestep line k:(x,y),(x,y),..."
                    } else {
                        "a key=value line or a timestep line k:(x,y),..."
                    },
                    super::error::shown(text)
                ),
            ));
        }
    }
    if next_step == 0 {
        return Err(invalid(
            "",
            "no timestep lines: expected a solution= line then k:(x,y),(x,y),... lines",
        ));
    }
    steps.finish()
}

/// `(x,y),(x,y),…` with an optional trailing comma, into `out`; at most
/// `max` cells are kept (more are not read: the count is wrong anyway).
fn parse_cells(text: &str, out: &mut Vec<(u64, u64)>, max: usize) -> Result<(), String> {
    let mut rest = text.trim();
    while !rest.is_empty() && out.len() < max {
        let body = rest
            .strip_prefix('(')
            .and_then(|r| r.split_once(')'))
            .ok_or_else(|| format!("cell {} is not (x,y)", out.len() + 1))?;
        let (inner, after) = body;
        let (x, y) = inner
            .split_once(',')
            .ok_or_else(|| format!("cell {} is not (x,y)", out.len() + 1))?;
        let coord = |v: &str| {
            v.trim().parse::<u64>().map_err(|_| {
                format!(
                    "cell {} ({}): coordinates are non-negative integers",
                    out.len() + 1,
                    super::error::shown(inner)
                )
            })
        };
        out.push((coord(x)?, coord(y)?));
        let after = after.trim_start();
        rest = match after.strip_prefix(',') {
            Some(r) => r.trim_start(),
            None if after.is_empty() => after,
            None => return Err(format!("a comma after cell {}", out.len())),
        };
    }
    Ok(())
}

/// The JSON layout as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGridPaths {
    /// Always [`GRID_PATHS_FORMAT`].
    pub format: String,
    /// One per agent.
    #[serde(deserialize_with = "crate::plan::tubes")]
    pub paths: Vec<RawPath>,
}

/// One agent's cells, step by step.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPath {
    /// The agent.
    pub agent: String,
    /// `cells[k] = [x, y]` at step `k`.
    #[serde(deserialize_with = "super::linear::samples")]
    pub cells: Vec<Cell>,
}

/// `[x, y]`: column and row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell(pub u64, pub u64);

impl<'de> Deserialize<'de> for Cell {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v: Vec<u64> =
            crate::input::bounded_vec(d, 2, |n| format!("{n} numbers: a cell is [x, y]"))?;
        match v[..] {
            [x, y] => Ok(Cell(x, y)),
            _ => Err(serde::de::Error::custom(format!(
                "{} numbers: a cell is [x, y]",
                v.len()
            ))),
        }
    }
}

/// Largest JSON grid-path file, in bytes (the strict JSON reader's limit).
pub const MAX_JSON_BYTES: usize = crate::json::MAX_JSON_BYTES;

/// Reads a JSON grid-path file for `scenario`.
pub fn load_json(
    path: &Path,
    scenario: &Scenario,
    model: Model,
    tolerances: &Tolerances,
) -> Result<Imported, ImportError> {
    let text = super::error::read_text(path, MAX_JSON_BYTES as u64)?;
    convert_json(&parse_json(&text)?, scenario, model, tolerances)
}

/// Parses the JSON layout strictly.
pub fn parse_json(text: &str) -> Result<RawGridPaths, ImportError> {
    super::error::read_layout(text, GRID_PATHS_FORMAT, |r: &RawGridPaths| &r.format)
}

/// Converts parsed grid paths into a plan for `scenario`.
pub fn convert_json(
    raw: &RawGridPaths,
    scenario: &Scenario,
    model: Model,
    tolerances: &Tolerances,
) -> Result<Imported, ImportError> {
    let mut steps = Steps::new(scenario, model, tolerances)?;
    let mut seen: HashMap<usize, usize> = HashMap::new();
    for (i, p) in raw.paths.iter().enumerate() {
        let agent = steps
            .collector
            .agent(
                &p.agent,
                Place::Item {
                    list: "paths",
                    item: i,
                    field: "cells",
                    sample: 0,
                },
            )
            .map_err(|e| match e {
                ImportError::Invalid { message, .. } => {
                    invalid(format!("paths[{i}].agent"), message)
                }
                other => other,
            })?;
        if let Some(j) = seen.insert(agent, i) {
            return Err(invalid(
                format!("paths[{i}].agent"),
                format!("agent {:?} already has paths[{j}]", p.agent),
            ));
        }
        if p.cells.is_empty() {
            return Err(invalid(format!("paths[{i}].cells"), "no cells"));
        }
        for (k, &Cell(x, y)) in p.cells.iter().enumerate() {
            let place = Place::Item {
                list: "paths",
                item: i,
                field: "cells",
                sample: k,
            };
            steps.push(agent, k as u64, (x, y), place)?;
        }
    }
    steps.finish()
}
