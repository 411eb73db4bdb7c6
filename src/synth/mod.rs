//! UNTRUSTED tube synthesis (docs/design.md §4): for one agent, a smooth
//! piecewise-Bernstein tube from its start set to its target set through free
//! space, safe by construction — and re-checked by `check` anyway.
//!
//! Pipeline per agent ([`synthesize`]):
//! 1. pick a centre in the start and target sets with room for the minimum
//!    width grown by the body radius, clearance and margin;
//! 2. for tube widths from `max_width` down to `min_width` (geometric
//!    levels): inflate the obstacles by half the width + radius + clearance +
//!    margin and find a path by A* ([`path`]); grow a corridor of overlapping
//!    free boxes along it ([`corridor`]); allocate the time up to the
//!    deadline in proportion to path length, or at the wall-speed limit for
//!    earliest arrival; solve the QP ([`qp`]; the fit is in `fit.rs`);
//! 3. post-process the floating-point solution so that the tube is safe by a
//!    margin: the QP already works in boxes shrunk by the margin; the
//!    coefficients are clamped into boxes shrunk by half of it, shared end
//!    points are copied so that joins are exact (`c_d` of one segment equals
//!    `c_0` of the next, bit for bit), and a constant segment holds the tube
//!    in the target from the deadline to the horizon;
//! 4. self-check the result with the hull argument ([`verify`]); a tube that
//!    fails is never returned.
//!
//! Retries, in order of cost: a narrower path width when no path or corridor
//! exists; with an input bound, segments split in two and four when the
//! wall-speed constraint makes the QP infeasible; and for the initial plan a
//! moving start when a start at rest (preferred) is too slow. Solver statuses
//! other than `Solved` are never accepted.
//!
//! Failures are answers ([`Cause`]), never panics. Users: `tubecert plan`,
//! negotiation (through [`freeze`] and [`synthesize_from`], which replans from
//! a frozen box at a later time), benchmarks and property tests; random
//! scenarios for them come from [`gen`].

// Index loops over dimensions and coefficients read like the formulas they
// implement; iterator chains would hide which index is which.
#![allow(clippy::needless_range_loop)]

pub mod corridor;
pub mod crowd;
mod fit;
pub mod gen;
mod index;
pub mod lattice;
pub mod lns;
pub mod meets;
pub mod mission;
pub mod moving;
pub mod parking;
pub mod path;
pub mod pibt;
pub mod qp;
pub mod roulette;
pub mod route;
pub mod sipp;
pub mod space;
pub mod spacetime;
pub mod stsearch;
pub mod timed;
pub mod verify;

use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::scenario::{Aabb, Agent, Scenario};
use crate::tube::{Segment, Tube};
use corridor::Cell;
use fit::{allocate, allocate_at, measure, width_levels, Ctx};
pub use route::{route_tube, RouteSpec};
pub use space::World;

/// Synthesis settings.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Bernstein degree of every moving segment (≥ 3; ≥ 5 gives `C²` joins).
    pub degree: usize,
    /// Safety margin as a fraction of the arena's largest extent: boxes are
    /// shrunk, and obstacles inflated, by it.
    pub margin: f64,
    /// Number of tube widths tried, from `max_width` down to `min_width`.
    pub levels: usize,
    /// When a tube arrives at its target.
    pub arrival: Arrival,
}

/// When a synthesized tube arrives (docs/design.md §4 step 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Arrival {
    /// As early as the wall-speed limit of the input bound allows: time is
    /// allocated along the corridor at 0.9 times the limit (plus time to
    /// turn in each box and to start and stop), stretched only when the QP
    /// cannot fit it, and never past the deadline; the deadline is the
    /// latest arrival. An agent without an input bound has no speed to be
    /// early at and arrives at the deadline.
    #[default]
    Earliest,
    /// At the deadline (the paper's prescribed time `t_p`): the time up to
    /// the deadline is spread over the corridor.
    Prescribed,
}

impl Arrival {
    /// The name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Arrival::Earliest => "earliest",
            Arrival::Prescribed => "prescribed",
        }
    }
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            degree: 5,
            margin: 1e-6,
            levels: 4,
            arrival: Arrival::default(),
        }
    }
}

/// Why no tube was synthesized for an agent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Cause {
    /// A* found no path, or no corridor covered it, at any width.
    #[error("no path from start to target through free space, at any tube width from {widest} down to {narrowest} (body radius and clearance included)")]
    NoPath {
        /// Widest tube tried.
        widest: f64,
        /// Narrowest tube tried (the minimum width).
        narrowest: f64,
    },
    /// The space-time search found no route around the other agents.
    #[error("no space-time route at tube width {width}: {reason}")]
    NoSpaceTimeRoute {
        /// Tube width of the last search.
        width: f64,
        /// Why, in words.
        reason: String,
    },
    /// No sub-box of the start set fits the minimum width, clear of the
    /// arena walls and obstacles once grown by radius and clearance.
    #[error("start set too small: no box of the minimum width {min_width} fits inside it with body radius {radius} clear of walls and obstacles")]
    StartTooSmall {
        /// The agent's minimum width.
        min_width: f64,
        /// Body radius plus clearance.
        radius: f64,
    },
    /// Like [`Cause::StartTooSmall`], for the target set.
    #[error("target set too small: no box of the minimum width {min_width} fits inside it with body radius {radius} clear of walls and obstacles")]
    TargetTooSmall {
        /// The agent's minimum width.
        min_width: f64,
        /// Body radius plus clearance.
        radius: f64,
    },
    /// `g_min·ū − w̄ − f̄ ≤ 0`: the input cannot even reject the disturbance.
    #[error(
        "input bound too small: g_min*u - disturbance - drift = {available} leaves no wall speed"
    )]
    InputTooWeak {
        /// `g_min·ū − w̄ − f̄`.
        available: f64,
    },
    /// The distance to cover in the time left needs walls faster than the
    /// input bound allows.
    #[error("deadline too short for the input bound: {distance} m in {time} s needs more than the wall speed {available} m/s the input bound allows")]
    DeadlineTooShort {
        /// Distance to cover (gap between the sets, or path length).
        distance: f64,
        /// Time available.
        time: f64,
        /// Largest wall speed allowed.
        available: f64,
    },
    /// No time between the start time and the deadline.
    #[error("no time left: start time {t_start} is not before the deadline {deadline}")]
    NoTime {
        /// Start time of the request.
        t_start: f64,
        /// The deadline.
        deadline: f64,
    },
    /// The QP solver ended without `Solved`.
    #[error("QP solver ended with status {status} at tube width {width}")]
    Solver {
        /// Clarabel's status.
        status: String,
        /// Path width tried.
        width: f64,
    },
    /// The post-processed tube failed the self-check (a bug or a numerical
    /// slip; never returned as success).
    #[error("synthesized tube failed its self-check: {0}")]
    SelfCheck(String),
}

/// A failure for a named agent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("agent {agent}: {cause}")]
pub struct SynthFailure {
    /// The agent.
    pub agent: String,
    /// Why.
    pub cause: Cause,
}

/// What synthesis did, for the `plan` summary.
#[derive(Debug, Clone)]
pub struct Report {
    /// Tube segments (moving segments plus the stay segment, if any).
    pub segments: usize,
    /// Corridor boxes.
    pub boxes: usize,
    /// Largest `|dγ/dt|` bound from derivative coefficients (m/s).
    pub wall_speed: f64,
    /// Wall-speed limit from the input bound, if any.
    pub speed_limit: Option<f64>,
    /// Smallest coefficient width `min_j (upper_j − lower_j)` (a lower bound
    /// on the tube width).
    pub min_width: f64,
    /// Largest jump of `dγ/dt` at a join (m/s): the joins are `C¹` up to the
    /// solver's accuracy and the post-processing clamps, so this is tiny.
    pub c1_gap: f64,
    /// Tube width of the path search that succeeded.
    pub path_width: f64,
    /// Length of the path.
    pub path_length: f64,
    /// Interior-point iterations of the QP (the last one solved).
    pub qp_iterations: u32,
    /// Time spent choosing centres, searching the path and growing the
    /// corridor (all width levels tried).
    pub search_time: Duration,
    /// Time spent in the QP and post-processing.
    pub qp_time: Duration,
    /// Wall-clock time in total.
    pub elapsed: Duration,
}

/// A synthesized tube and its report.
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// The tube over `[0, H]`.
    pub tube: Tube,
    /// What it took.
    pub report: Report,
}

/// How a requested tube starts.
#[derive(Debug, Clone)]
pub enum StartSpec {
    /// `R(t_start)` inside this box (the agent's start set).
    Within(Aabb),
    /// `R(t_start)` equal to this box (negotiation's frozen box `B`; must be
    /// free of obstacles when grown by radius and clearance).
    Exactly(Aabb),
}

/// A synthesis request: the hook for negotiation (docs/design.md §5 step 3), which
/// redefines a tube from a frozen box at a later time.
#[derive(Debug, Clone)]
pub struct Request<'a> {
    /// The agent (its target, deadline, widths, radius and bounds are used).
    pub agent: &'a Agent,
    /// Where the new piece starts, in time.
    pub t_start: f64,
    /// How it starts, in space.
    pub start: StartSpec,
    /// Zero velocity (and acceleration) at `t_start`, so that the piece
    /// joins a frozen, constant segment smoothly.
    pub rest_at_start: bool,
    /// Time-indexed corridor constraints: `(B, [a, b])` asks for
    /// `R(t) ⊆ B` for every `t ∈ [a, b]` (an instant when `a = b`). The
    /// segments get breakpoints at `a` and `b`; every segment inside
    /// `[a, b]` is kept in `B` (its box is intersected with `B`), an instant
    /// pins the control point at the breakpoint, and a constraint reaching
    /// past the deadline also holds the arrival box (and so the stay
    /// segment) in `B`. The part before `t_start` is the caller's. Checked
    /// again on the finished segments ([`timed::verify`]). Empty for a plain
    /// request; waypoint windows and the space-time move use it.
    pub timed: Vec<(Aabb, [f64; 2])>,
}

impl<'a> Request<'a> {
    /// The plain request: the agent's whole tube, from anywhere in its start
    /// set at time 0, with no time-indexed constraints.
    pub fn from_start(agent: &'a Agent) -> Request<'a> {
        Request {
            agent,
            t_start: 0.0,
            start: StartSpec::Within(agent.start.clone()),
            rest_at_start: false,
            timed: Vec::new(),
        }
    }
}

/// Synthesizes the tube of `scenario.agents[index]` over `[0, H]`.
pub fn synthesize(
    world: &World,
    scenario: &Scenario,
    index: usize,
    settings: &Settings,
) -> Result<Synthesis, SynthFailure> {
    let agent = &scenario.agents[index];
    let req = Request::from_start(agent);
    let fail = |cause| SynthFailure {
        agent: agent.name.clone(),
        cause,
    };
    // Agents start at rest where the deadline allows it; otherwise the tube
    // may start moving. Missions (windows, timed obstacles) go through every
    // window in order.
    let (segments, report) = if mission::is_mission(scenario, agent) {
        mission::synthesize_mission(world, scenario, &req, settings)
    } else {
        synthesize_impl(world, scenario, &req, settings, true).or_else(|cause| {
            // For earliest arrival, a time the QP cannot fit may still be
            // flown: the route at the wall-speed limit (piecewise linear).
            let limited = verify::speed_limit(scenario, agent).is_some_and(|v| v > 0.0);
            if settings.arrival == Arrival::Earliest && limited {
                let none = moving::Moving::new(scenario.dimension, &[], 1.0);
                route::route_tube(
                    world,
                    scenario,
                    agent,
                    &none,
                    settings,
                    &RouteSpec::default(),
                )
                .map_err(|_| cause)
            } else {
                Err(cause)
            }
        })
    }
    .map_err(fail)?;
    let tube = Tube::new(agent.name.clone(), segments)
        .map_err(|e| fail(Cause::SelfCheck(e.to_string())))?;
    verify::start(scenario, agent, &tube).map_err(|v| fail(Cause::SelfCheck(v)))?;
    Ok(Synthesis { tube, report })
}

/// Synthesizes every agent independently (in parallel; the result is in
/// scenario order and does not depend on the thread count).
///
/// Negotiation (docs/design.md §5) takes these tubes as version 0 and resolves the
/// pairs the checker cannot certify disjoint; until it exists `tubecert plan`
/// uses these tubes as they are.
pub fn plan_independently(
    scenario: &Scenario,
    settings: &Settings,
) -> Vec<Result<Synthesis, SynthFailure>> {
    let world = World::new(scenario);
    (0..scenario.agents.len())
        .into_par_iter()
        .map(|i| synthesize(&world, scenario, i, settings))
        .collect()
}

/// A centre `p` in `set` such that the cube of half-width `half` around it
/// lies in `set` and, grown by `body`, in free space. Tries the centre of
/// the set (clamped into the feasible range) first, then a lattice of
/// candidates by distance to the centre.
fn choose_point(world: &World, set: &Aabb, half: f64, body: f64) -> Option<Vec<f64>> {
    let d = world.dim;
    let mut flo = vec![0.0; d];
    let mut fhi = vec![0.0; d];
    for k in 0..d {
        flo[k] = (set.lo[k] + half).max(world.arena.lo[k] + half + body);
        fhi[k] = (set.hi[k] - half).min(world.arena.hi[k] - half - body);
        if flo[k] > fhi[k] {
            return None;
        }
    }
    let centre = set.center();
    let first: Vec<f64> = (0..d).map(|k| centre[k].clamp(flo[k], fhi[k])).collect();
    let ok = |p: &[f64]| {
        let c = Cell::cube(p, half);
        world.box_free(&c.lo, &c.hi, body)
    };
    if ok(&first) {
        return Some(first);
    }
    const N: usize = 7;
    let mut cands: Vec<Vec<f64>> = Vec::new();
    let steps = |k: usize| {
        (0..N)
            .map(move |i| i as f64 / (N - 1) as f64)
            .map(move |f| (k, f))
    };
    let grid1: Vec<Vec<f64>> = (0..d)
        .map(|k| {
            steps(k)
                .map(|(k, f)| flo[k] + f * (fhi[k] - flo[k]))
                .collect()
        })
        .collect();
    let mut idx = vec![0usize; d];
    loop {
        cands.push((0..d).map(|k| grid1[k][idx[k]]).collect());
        let mut k = 0;
        while k < d {
            idx[k] += 1;
            if idx[k] < N {
                break;
            }
            idx[k] = 0;
            k += 1;
        }
        if k == d {
            break;
        }
    }
    let dist2 = |p: &[f64]| (0..d).map(|k| (p[k] - centre[k]).powi(2)).sum::<f64>();
    cands.sort_by(|a, b| dist2(a).total_cmp(&dist2(b)));
    cands.into_iter().find(|p| ok(p))
}

/// A synthesized tube's segments with its report, or why there is none.
pub type Synthesized = Result<(Vec<Segment>, Report), Cause>;

/// Synthesizes the segments of a tube from `req.t_start` to the horizon:
/// moving segments up to the agent's deadline, then (if the horizon is
/// later) one constant segment inside the target. The negotiation hook: the
/// caller splices the result after its frozen segment (the first
/// coefficient equals the frozen box exactly with [`StartSpec::Exactly`]).
pub fn synthesize_from(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    settings: &Settings,
) -> Synthesized {
    if mission::is_mission(scenario, req.agent) {
        return mission::synthesize_mission(world, scenario, req, settings);
    }
    synthesize_impl(world, scenario, req, settings, false)
}

/// The space-time move with the tube QP ([`spacetime::synthesize_spacetime`])
/// for `req.agent` around the tubes and held boxes of `moving`; an agent with
/// a mission goes through every window ([`mission::synthesize_mission_spacetime`],
/// `moving` then holds the timed obstacles too).
pub fn synthesize_around(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    moving: &moving::Moving,
    settings: &Settings,
) -> Synthesized {
    if mission::is_mission(scenario, req.agent) {
        return mission::synthesize_mission_spacetime(world, scenario, req, moving, settings);
    }
    spacetime::synthesize_spacetime(world, scenario, req, moving, settings)
}

/// A time-indexed corridor: the tube lies in box `k` over its time interval
/// (consecutive intervals abut, consecutive boxes overlap). The space-time
/// search of [`spacetime`] produces one; [`synthesize_through`] turns it into
/// a tube.
pub type TimedCorridor = Vec<(Aabb, [f64; 2])>;

/// Like [`synthesize_from`], but through a given time-indexed corridor
/// instead of a path search and a time allocation: `corridor[k] = (B_k,
/// [a_k, b_k])` asks for `R(t) ⊆ B_k` on `[a_k, b_k]`; the intervals must
/// run from `req.t_start` to the agent's deadline without gaps, and the last
/// box must meet the target. Segment breakpoints are the `a_k` (split further
/// when the wall-speed limit needs it), and `req.timed` applies on top.
pub fn synthesize_through(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    corridor: &[(Aabb, [f64; 2])],
    settings: &Settings,
) -> Synthesized {
    let clock = Instant::now();
    let ctx = Ctx::new(world, scenario, req, settings, false)?;
    let deadline = req.agent.deadline;
    let bad = |why: String| Cause::SelfCheck(format!("malformed time-indexed corridor: {why}"));
    let (Some(first), Some(last)) = (corridor.first(), corridor.last()) else {
        return Err(bad("no box".into()));
    };
    if first.1[0] != req.t_start || last.1[1] != deadline {
        return Err(bad(format!(
            "it covers [{}, {}] instead of [{}, {deadline}]",
            first.1[0], last.1[1], req.t_start
        )));
    }
    let mut times = vec![req.t_start];
    for (k, (_, w)) in corridor.iter().enumerate() {
        if w[0] != *times.last().expect("non-empty")
            || w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)
        {
            return Err(bad(format!(
                "interval {k} [{}, {}] does not continue",
                w[0], w[1]
            )));
        }
        times.push(w[1]);
    }
    let boxes: Vec<Cell> = corridor
        .iter()
        .map(|(b, _)| Cell {
            lo: b.lo.clone(),
            hi: b.hi.clone(),
        })
        .collect();
    let mut length = 0.0;
    for w in corridor.windows(2) {
        let (a, b) = (w[0].0.center(), w[1].0.center());
        length += (0..a.len())
            .map(|k| (a[k] - b[k]).powi(2))
            .sum::<f64>()
            .sqrt();
    }
    let search_done = clock.elapsed();
    let width = req.agent.max_width;
    let (segments, iterations) = ctx.solve(&boxes, &times, width, length)?;
    let elapsed = clock.elapsed();
    let report = Report {
        boxes: boxes.len(),
        path_width: width,
        path_length: length,
        qp_iterations: iterations,
        search_time: search_done,
        qp_time: elapsed - search_done,
        elapsed,
        ..measure(&segments, ctx.limit)
    };
    Ok((segments, report))
}

/// [`synthesize_through`], its report naming the path width `w` it was
/// planned at and the time since `clock` (the callers' width loops).
fn through_at_width(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    corridor: &[(Aabb, [f64; 2])],
    settings: &Settings,
    w: f64,
    clock: Instant,
) -> Synthesized {
    let (segments, mut report) = synthesize_through(world, scenario, req, corridor, settings)?;
    report.path_width = w;
    report.elapsed = clock.elapsed();
    Ok((segments, report))
}

/// [`synthesize_from`]; with `prefer_rest`, a start at rest is tried first
/// even when the request does not require one.
fn synthesize_impl(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    settings: &Settings,
    prefer_rest: bool,
) -> Synthesized {
    let clock = Instant::now();
    let ctx = Ctx::new(world, scenario, req, settings, prefer_rest)?;
    let agent = req.agent;
    let deadline = agent.deadline;
    let t_move = deadline - req.t_start;
    let (delta, body, limit) = (ctx.delta, ctx.body, ctx.limit);
    let grow_limit = (2.0 * agent.max_width).max(0.1 * world.scale());
    let levels = width_levels(agent.min_width, agent.max_width, settings.levels);
    let mut cause = Cause::NoPath {
        widest: agent.max_width,
        narrowest: agent.min_width,
    };
    for &w in &levels {
        let halo = 0.5 * w + 2.0 * delta;
        let Some(path) = path::find(world, &ctx.p_s, &ctx.p_t, halo, halo + body) else {
            continue;
        };
        let Some(cor) = corridor::build(world, &path, halo, body, grow_limit, ctx.seed.as_ref())
        else {
            continue;
        };
        let path_length = path::length(&path);
        if let Some(v) = limit {
            if path_length > v * t_move {
                cause = Cause::DeadlineTooShort {
                    distance: path_length,
                    time: t_move,
                    available: v,
                };
                continue;
            }
        }
        let search_done = clock.elapsed();
        // Earliest arrival: the corridor at 0.9 times the wall-speed limit,
        // stretched while the QP cannot fit it; then (and for prescribed
        // arrival) the time up to the deadline spread over it.
        let mut schedules: Vec<Vec<f64>> = Vec::new();
        if let (Arrival::Earliest, Some(v)) = (settings.arrival, limit) {
            let fast = allocate_at(&cor.max_lengths, req.t_start, 0.9 * v, agent.max_width / v);
            for stretch in [1.0, 1.25, 1.6, 2.0] {
                let t: Vec<f64> = fast
                    .iter()
                    .map(|&x| req.t_start + stretch * (x - req.t_start))
                    .collect();
                if *t.last().expect("two breakpoints") >= deadline {
                    break;
                }
                schedules.push(t);
            }
        }
        schedules.push(allocate(
            &cor.lengths,
            req.t_start,
            deadline,
            agent.max_width,
        ));
        let mut solved = None;
        for (n, base_times) in schedules.iter().enumerate() {
            match ctx.solve(&cor.boxes, base_times, w, path_length) {
                Ok(x) => {
                    solved = Some(x);
                    break;
                }
                Err(Cause::NoTime { t_start, deadline }) => {
                    return Err(Cause::NoTime { t_start, deadline })
                }
                // A faster schedule that fails says nothing the deadline's
                // would not: keep the last cause.
                Err(c) if n + 1 == schedules.len() => cause = c,
                Err(_) => {}
            }
        }
        let Some((segments, iterations)) = solved else {
            continue;
        };
        let elapsed = clock.elapsed();
        let report = Report {
            boxes: cor.boxes.len(),
            path_width: w,
            path_length,
            qp_iterations: iterations,
            search_time: search_done,
            qp_time: elapsed - search_done,
            elapsed,
            ..measure(&segments, limit)
        };
        return Ok((segments, report));
    }
    Err(cause)
}

/// Cuts a tube at the freeze time `t_f` (negotiation, docs/design.md §5 step 2):
/// the segments covering `[0, t_f]` — the one containing `t_f` restricted by
/// de Casteljau subdivision in `f64` (its new coefficients are convex
/// combinations of the old ones, so it stays inside the old hull up to
/// rounding, which the synthesis margin absorbs) — and the frozen box
/// `B = R(t_f)`, equal bit for bit to the last coefficients of the head.
///
/// The negotiator then appends a constant segment `B` on `[t_f, t_hi]` and
/// the piece [`synthesize_from`] returns for a [`Request`] starting at `t_hi`
/// with [`StartSpec::Exactly`]`(B)` and `rest_at_start`; every join is exact.
/// `None` when `t_f` is outside `(0, H)`.
pub fn freeze(tube: &Tube, t_f: f64) -> Option<(Vec<Segment>, Aabb)> {
    if t_f.is_nan() || t_f <= 0.0 || t_f >= tube.horizon() {
        return None;
    }
    let mut head = Vec::new();
    for s in tube.segments() {
        if s.t1() <= t_f {
            head.push(s.clone());
            if s.t1() == t_f {
                break;
            }
            continue;
        }
        let tau = (t_f - s.t0()) / (s.t1() - s.t0());
        let lower = s.lower_all().iter().map(|c| moving::left(c, tau)).collect();
        let upper = s.upper_all().iter().map(|c| moving::left(c, tau)).collect();
        head.push(Segment::new(s.t0(), t_f, lower, upper).ok()?);
        break;
    }
    let last = head.last()?;
    let d = last.dim();
    let b = Aabb {
        lo: (0..d)
            .map(|k| *last.lower_coeffs(k).last().expect("non-empty"))
            .collect(),
        hi: (0..d)
            .map(|k| *last.upper_coeffs(k).last().expect("non-empty"))
            .collect(),
    };
    Some((head, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn freeze_cuts_inside_a_segment_and_at_a_breakpoint() {
        let seg = |t0: f64, t1: f64, lo: Vec<f64>, hi: Vec<f64>| {
            Segment::new(t0, t1, vec![lo], vec![hi]).unwrap()
        };
        let tube = Tube::new(
            "a",
            vec![
                seg(0.0, 2.0, vec![0.0, 1.0, 2.0], vec![1.0, 2.0, 3.0]),
                seg(2.0, 4.0, vec![2.0], vec![3.0]),
            ],
        )
        .unwrap();
        // γ_L(t) = t on [0, 2] (quadratic Bernstein form of a line).
        let (head, b) = freeze(&tube, 1.0).unwrap();
        assert_eq!(head.len(), 1);
        assert_eq!((head[0].t0(), head[0].t1()), (0.0, 1.0));
        assert_eq!(head[0].lower_coeffs(0), &[0.0, 0.5, 1.0]);
        assert_eq!((b.lo[0], b.hi[0]), (1.0, 2.0));
        let (head, b) = freeze(&tube, 2.0).unwrap();
        assert_eq!(head.len(), 1);
        assert_eq!((b.lo[0], b.hi[0]), (2.0, 3.0));
        let (head, _) = freeze(&tube, 3.0).unwrap();
        assert_eq!(head.len(), 2);
        assert!(
            freeze(&tube, 0.0).is_none()
                && freeze(&tube, 4.0).is_none()
                && freeze(&tube, f64::NAN).is_none()
        );
    }

    #[test]
    fn width_levels_run_from_max_to_min() {
        let l = width_levels(0.1, 0.4, 3);
        assert_eq!(l.len(), 3);
        assert_eq!(l[0], 0.4);
        assert_eq!(l[2], 0.1);
        assert!((l[1] - 0.2).abs() < 1e-12);
        assert_eq!(width_levels(0.2, 0.2, 4), vec![0.2]);
    }

    #[test]
    fn allocation_ends_exactly_at_the_deadline() {
        let t = allocate(&[1.0, 3.0, 0.0], 0.0, 100.0, 0.4);
        assert_eq!(t.len(), 4);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[3], 100.0);
        assert!(t.windows(2).all(|w| w[1] > w[0]));
        assert!(t[2] - t[1] > t[1] - t[0]);
    }
}
