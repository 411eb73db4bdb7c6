//! Piecewise-linear trajectories as tubes: the one sound conversion behind
//! trajectory files (CSV, JSON) and grid solutions.
//!
//! A [`Track`] is one agent's samples `(t_i, p_i)` with `0 = t_0 < t_1 < …
//! < t_n ≤ H`, each position known to lie in a box `[lo_i, hi_i]` (a point
//! for a trajectory file; the rounding enclosure of a cell centre for a grid
//! solution), and a tolerance `TOL ≥ 0`. Its trajectory is the linear
//! interpolation of the samples, held at `p_n` from `t_n` to the horizon.
//!
//! The tube has one segment `[t_i, t_{i+1}]` per pair of consecutive samples,
//! of degree 1 (a degree-1 Bernstein polynomial *is* the linear
//! interpolation of its two coefficients), and, when `t_n < H`, a constant
//! hold segment `[t_n, H]`. Every coefficient is computed in outward-rounded
//! interval arithmetic: lower `↓(lo_i − TOL)`, upper `↑(hi_i + TOL)`. As the
//! Bernstein basis is non-negative and sums to one, the lower bound at any
//! `t` is at most the interpolation of the exact `p_i − TOL`, so **the tube
//! contains the trajectory ± TOL (per dimension) at every instant**. The
//! breakpoints are the sample times themselves (no rounding in time), and
//! neighbouring segments share their end coefficient, so joins are exact.
//!
//! A sample equal (bit for bit, in `lo` and `hi`) to the two before it is a
//! wait: it only extends the previous segment, which is the same function.

use std::collections::HashMap;

use super::error::{invalid, ImportError, Imported};
use crate::interval::Interval;
use crate::plan::Plan;
use crate::scenario::Scenario;
use crate::tube::{Segment, Tube, MAX_SEGMENTS};

/// Most samples one import reads over all agents (a hostile file stops
/// here; a plan of this many segments is near the plan reader's largest
/// limit, [`crate::plan::MAX_PLAN_BYTES_CAP`]).
pub const MAX_SAMPLES: usize = 4_000_000;

/// A JSON list of one agent's samples: at most [`MAX_SEGMENTS`] kept while
/// read (a tube's segment limit), the rest only counted.
pub(crate) fn samples<'de, D, T>(d: D) -> Result<Vec<T>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
{
    crate::input::bounded_vec(d, MAX_SEGMENTS, |n| {
        format!("{n} samples, more than {MAX_SEGMENTS} (a tube's segment limit)")
    })
}

/// Where a sample is in the input, for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// A line of a text file (1-based).
    Line(u64),
    /// `LIST[item].FIELD[sample]` of a JSON file.
    Item {
        /// The list (`trajectories`, `paths`).
        list: &'static str,
        /// Its element.
        item: usize,
        /// The element's list of samples (`samples`, `cells`).
        field: &'static str,
        /// The sample.
        sample: usize,
    },
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Place::Line(n) => write!(f, "line {n}"),
            Place::Item {
                list,
                item,
                field,
                sample,
            } => write!(f, "{list}[{item}].{field}[{sample}]"),
        }
    }
}

/// One agent's samples and tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    /// The agent (a scenario agent).
    pub agent: String,
    /// Sample times: `0` first, strictly increasing, at most the horizon.
    pub times: Vec<f64>,
    /// Lower corners of the sample boxes, `times.len() × dim` (sample-major).
    pub lo: Vec<f64>,
    /// Upper corners, the same layout.
    pub hi: Vec<f64>,
    /// The half-width `TOL ≥ 0` around the trajectory.
    pub tolerance: f64,
}

/// Tracking tolerances: a global one and per-agent ones (which win).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tolerances {
    /// For every agent without its own.
    pub global: Option<f64>,
    /// Per agent (by name).
    pub per_agent: HashMap<String, f64>,
}

impl Tolerances {
    /// From `--tolerance` values: `TOL` (global; at most one) or
    /// `AGENT=TOL`, each finite and `≥ 0`.
    pub fn parse(values: &[String]) -> Result<Tolerances, String> {
        let mut out = Tolerances::default();
        for v in values {
            let (agent, number) = match v.rsplit_once('=') {
                Some((a, n)) => (Some(a), n),
                None => (None, v.as_str()),
            };
            let tol: f64 = number
                .trim()
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| {
                    format!(
                        "--tolerance {:?}: expected TOL or AGENT=TOL with TOL a finite number >= 0 (metres)",
                        v.escape_default().to_string()
                    )
                })?;
            match agent {
                None if out.global.is_some() => {
                    return Err("--tolerance: more than one global tolerance".into())
                }
                None => out.global = Some(tol),
                Some(a) => {
                    if out.per_agent.insert(a.to_string(), tol).is_some() {
                        return Err(format!("--tolerance: agent {a:?} given twice"));
                    }
                }
            }
        }
        Ok(out)
    }

    /// Per scenario agent, the tolerance: its own here, else `file` (the
    /// input's own per-agent value), else the global one here, else
    /// `file_global`. An agent named here that the scenario lacks, or an
    /// agent left without one, is an error.
    pub fn resolve(
        &self,
        scenario: &Scenario,
        file: &HashMap<usize, f64>,
        file_global: Option<f64>,
    ) -> Result<Vec<f64>, ImportError> {
        for name in self.per_agent.keys() {
            if scenario.agent(name).is_none() {
                return Err(invalid(
                    "",
                    format!("--tolerance names agent {name:?}, which is not in the scenario"),
                ));
            }
        }
        scenario
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| {
                self.per_agent
                    .get(&a.name)
                    .or(file.get(&i))
                    .copied()
                    .or(self.global)
                    .or(file_global)
                    .ok_or_else(|| {
                        invalid(
                            "",
                            format!(
                                "no tracking tolerance for agent {:?}: pass --tolerance TOL (metres)",
                                a.name
                            ),
                        )
                    })
            })
            .collect()
    }
}

/// One agent's samples while read.
#[derive(Default)]
struct Partial {
    times: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    last: Option<Place>,
}

/// Collects samples agent by agent, checking as they come every rule a
/// sample must keep: finite, time `0` first, then strictly increasing, not
/// past the horizon, the scenario's dimension, the first position inside
/// the agent's start set, and the limits.
pub struct Collector<'s> {
    scenario: &'s Scenario,
    names: HashMap<&'s str, usize>,
    tracks: Vec<Partial>,
    total: usize,
}

impl<'s> Collector<'s> {
    /// An empty collector for the scenario's agents.
    pub fn new(scenario: &'s Scenario) -> Collector<'s> {
        Collector {
            scenario,
            names: scenario
                .agents
                .iter()
                .enumerate()
                .map(|(i, a)| (a.name.as_str(), i))
                .collect(),
            tracks: (0..scenario.agents.len())
                .map(|_| Partial::default())
                .collect(),
            total: 0,
        }
    }

    /// The scenario index of agent `name`, or the error at `place`.
    pub fn agent(&self, name: &str, place: Place) -> Result<usize, ImportError> {
        self.names.get(name).copied().ok_or_else(|| {
            invalid(
                place.to_string(),
                format!(
                    "unknown agent {:?}: the scenario {:?} has no agent of that name",
                    super::error::shown(name),
                    self.scenario.name
                ),
            )
        })
    }

    /// The samples of agent `agent` so far.
    pub fn count(&self, agent: usize) -> usize {
        self.tracks[agent].times.len()
    }

    /// Adds a sample of agent `agent` (a scenario index) at time `t`, its
    /// position in the box `[lo, hi]`.
    pub fn push(
        &mut self,
        agent: usize,
        t: f64,
        lo: &[f64],
        hi: &[f64],
        place: Place,
    ) -> Result<(), ImportError> {
        let s = self.scenario;
        let a = &s.agents[agent];
        let d = s.dimension;
        let at = || place.to_string();
        if lo.len() != d || hi.len() != d {
            return Err(invalid(
                at(),
                format!(
                    "{} coordinates, the scenario has dimension {d} (mixed dimensions)",
                    lo.len()
                ),
            ));
        }
        if !t.is_finite() {
            return Err(invalid(
                at(),
                format!("time t = {t} is not a finite number"),
            ));
        }
        if let Some(k) = lo.iter().chain(hi).position(|x| !x.is_finite()) {
            let x = lo.iter().chain(hi).nth(k).copied().unwrap_or(f64::NAN);
            return Err(invalid(
                at(),
                format!(
                    "coordinate {} = {x} is not a finite number",
                    ["x", "y", "z"][k % d]
                ),
            ));
        }
        let track = &mut self.tracks[agent];
        match (track.times.last(), track.last) {
            (None, _) => {
                if t != 0.0 {
                    return Err(invalid(
                        at(),
                        format!(
                            "the first sample of agent {:?} is at t = {t} s: a trajectory starts at t = 0 (its start set is checked there)",
                            a.name
                        ),
                    ));
                }
                let inside = (0..d).all(|k| a.start.lo[k] <= lo[k] && hi[k] <= a.start.hi[k]);
                if !inside {
                    return Err(invalid(
                        at(),
                        format!(
                            "agent {:?} starts at {}, outside its start set {}",
                            a.name,
                            point_text(lo, hi),
                            box_text(&a.start.lo, &a.start.hi)
                        ),
                    ));
                }
            }
            (Some(&prev), Some(prev_place)) if t <= prev => {
                let how = if t == prev {
                    "duplicates"
                } else {
                    "goes back before"
                };
                return Err(invalid(
                    at(),
                    format!(
                        "time t = {t} s of agent {:?} {how} its previous sample at t = {prev} s ({prev_place}): times must increase",
                        a.name
                    ),
                ));
            }
            _ => {}
        }
        if t > s.horizon {
            return Err(invalid(
                at(),
                format!(
                    "time t = {t} s is past the scenario's horizon {} s",
                    s.horizon
                ),
            ));
        }
        let n = track.times.len();
        let same =
            |i: usize| track.lo[i * d..(i + 1) * d] == *lo && track.hi[i * d..(i + 1) * d] == *hi;
        if n >= 2 && same(n - 1) && same(n - 2) {
            // a wait continuing a wait: the same constant segment, longer
            track.times[n - 1] = t;
        } else {
            self.total += 1;
            if self.total > MAX_SAMPLES {
                return Err(invalid(
                    at(),
                    format!("more than {MAX_SAMPLES} samples in all (the import limit)"),
                ));
            }
            if n >= MAX_SEGMENTS {
                return Err(invalid(
                    at(),
                    format!(
                        "agent {:?} has more than {MAX_SEGMENTS} samples (a tube's segment limit)",
                        a.name
                    ),
                ));
            }
            track.times.push(t);
            track.lo.extend_from_slice(lo);
            track.hi.extend_from_slice(hi);
        }
        track.last = Some(place);
        Ok(())
    }

    /// The tracks in scenario order, with their tolerances; every agent
    /// must have a sample.
    pub fn finish(self, tolerances: &[f64]) -> Result<(Vec<Track>, usize), ImportError> {
        let mut out = Vec::with_capacity(self.tracks.len());
        for ((a, p), &tolerance) in self.scenario.agents.iter().zip(self.tracks).zip(tolerances) {
            if p.times.is_empty() {
                return Err(invalid(
                    "",
                    format!(
                        "no samples for agent {:?}: every agent of the scenario needs a trajectory (missing agent)",
                        a.name
                    ),
                ));
            }
            out.push(Track {
                agent: a.name.clone(),
                times: p.times,
                lo: p.lo,
                hi: p.hi,
                tolerance,
            });
        }
        Ok((out, self.total))
    }
}

/// A sample's position: the point, or the middle of its enclosure.
fn point_text(lo: &[f64], hi: &[f64]) -> String {
    let parts: Vec<String> = lo
        .iter()
        .zip(hi)
        .map(|(&a, &b)| format!("{}", Interval::new(a, b).map_or(a, |i| i.mid())))
        .collect();
    format!("({})", parts.join(", "))
}

fn box_text(lo: &[f64], hi: &[f64]) -> String {
    let parts: Vec<String> = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| format!("[{a}, {b}]"))
        .collect();
    parts.join(" x ")
}

/// The tube of a track up to `horizon` (module documentation), and the
/// largest outward rounding of a coefficient.
pub fn tube(track: &Track, dim: usize, horizon: f64) -> Result<(Tube, f64), ImportError> {
    let tol = Interval::point(track.tolerance);
    let n = track.times.len();
    let mut widening = 0.0_f64;
    // per sample and dimension: ↓(lo − TOL) and ↑(hi + TOL)
    let mut lower = Vec::with_capacity(n * dim);
    let mut upper = Vec::with_capacity(n * dim);
    for (&lo, &hi) in track.lo.iter().zip(&track.hi) {
        let l = Interval::point(lo) - tol; // [lo − TOL] rounded outward
        let u = Interval::point(hi) + tol; // [hi + TOL] rounded outward
        widening = widening.max(l.width_up()).max(u.width_up());
        lower.push(l.lo());
        upper.push(u.hi());
    }
    let coeffs = |v: &[f64], i: usize, j: usize| -> Vec<Vec<f64>> {
        (0..dim)
            .map(|k| {
                if i == j {
                    vec![v[i * dim + k]]
                } else {
                    vec![v[i * dim + k], v[j * dim + k]]
                }
            })
            .collect()
    };
    let mut segments = Vec::with_capacity(n);
    for i in 0..n.saturating_sub(1) {
        segments.push(
            Segment::new(
                track.times[i],
                track.times[i + 1],
                coeffs(&lower, i, i + 1),
                coeffs(&upper, i, i + 1),
            )
            .map_err(|e| invalid("", format!("agent {:?}: {e}", track.agent)))?,
        );
    }
    let last = track.times[n - 1];
    if last < horizon {
        // after its last sample the agent holds its position
        segments.push(
            Segment::new(
                last,
                horizon,
                coeffs(&lower, n - 1, n - 1),
                coeffs(&upper, n - 1, n - 1),
            )
            .map_err(|e| invalid("", format!("agent {:?}: {e}", track.agent)))?,
        );
    }
    let tube = Tube::new(track.agent.clone(), segments)
        .map_err(|e| invalid("", format!("agent {:?}: {e}", track.agent)))?;
    Ok((tube, widening))
}

/// The plan of the scenario's tracks (one per agent, scenario order): named
/// and hashed for the scenario, and checked against it.
pub fn plan(
    tracks: &[Track],
    scenario: &Scenario,
    samples: usize,
) -> Result<Imported, ImportError> {
    use rayon::prelude::*;
    let built: Vec<(Tube, f64)> = tracks
        .par_iter()
        .map(|t| tube(t, scenario.dimension, scenario.horizon))
        .collect::<Result<_, _>>()?;
    let widening = built.iter().fold(0.0_f64, |m, (_, w)| m.max(*w));
    let tubes = built.into_iter().map(|(t, _)| t).collect();
    let plan = Plan::new(
        scenario.name.clone(),
        Some(scenario.canonical_sha256()),
        tubes,
        None,
    )
    .map_err(|e| invalid("", e.to_string()))?;
    plan.validate_against(scenario)
        .map_err(|e| invalid("", format!("the plan does not match the scenario: {e}")))?;
    Ok(Imported {
        plan,
        discontinuities: Vec::new(),
        widening,
        samples,
    })
}
