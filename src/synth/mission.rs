//! UNTRUSTED synthesis of temporal missions: an agent's tube through every
//! waypoint window in order (`R(t) ⊆ W_k` on `[from_k, to_k]`), around
//! obstacles that exist only part of the time, from the start set at `t = 0`
//! to the target by the deadline (docs/temporal.md).
//!
//! **One mechanism.** The windows become time-indexed corridor constraints
//! ([`super::Request::timed`], [`window_constraints`]) and the tube is built
//! by [`super::synthesize_through`], the same QP the space-time move uses.
//! What this module adds is the *time-indexed corridor* that visits the
//! windows:
//! - the mission is cut into legs at the window times: start (or frozen box)
//!   → `W_0` by `from_0`, a dwell in `W_0` over `[from_0, to_0]`, → `W_1` by
//!   `from_1`, …, → target by the deadline; segment breaks fall exactly on
//!   every `from_k` and `to_k`;
//! - in every window a centre `p_k` is chosen whose cube (half the tube
//!   width plus margins) lies in `W_k` and, grown by radius and clearance,
//!   misses every obstacle active during the window; the dwell box is that
//!   cube grown into free space and cut by `W_k`; an instant window has no
//!   dwell (the QP pins the joint control point into `W_k`); when a leg has
//!   no time (`from_k = to_{k−1}`) the centre is chosen inside the previous
//!   box as well, so that the tube can pass from one box to the next;
//! - **static legs** ([`synthesize_mission`]): each leg is an A* path and a
//!   corridor in the world of the obstacles active at some instant of the
//!   leg ([`World::during`]), with the leg's time allocated along it in
//!   proportion to path length. A timed obstacle thus blocks only the legs
//!   that overlap its active interval — a conservative simplification within
//!   one leg, never a permanent obstacle;
//! - **space-time legs** ([`synthesize_mission_spacetime`]): each leg is a
//!   safe-interval search ([`super::sipp::search`]) whose goal is `p_k`
//!   safe until `to_k`; timed obstacles are held boxes of the moving world
//!   over their active intervals, beside the other agents' tubes. The static
//!   legs fall back to this when a timed obstacle is in the way, and
//!   negotiation's space-time move uses it for agents with windows.
//!
//! Legs are planned one after the other (greedy): a leg that cannot be
//! planned fails the width level, and the next, narrower level is tried.
//! Every finished tube is re-checked against its windows ([`super::timed::verify`])
//! and against the obstacles on their active intervals
//! ([`super::verify::segments_in`]); `check` decides.

use std::time::Instant;

use super::corridor::{self, Cell};
use super::moving::Moving;
use super::path;
use super::sipp::{self, Pace, Query};
use super::{
    allocate, choose_point, width_levels, Cause, Request, Scenario, Settings, StartSpec,
    Synthesized, TimedCorridor, World,
};
use crate::scenario::{Aabb, Agent};

/// Does this agent need mission synthesis (it has windows, or the scenario
/// has an obstacle that exists only part of the time)? Otherwise the plain
/// synthesizer runs, unchanged.
pub fn is_mission(scenario: &Scenario, agent: &Agent) -> bool {
    !agent.windows.is_empty() || scenario.obstacles.iter().any(|o| o.active.is_some())
}

/// The agent's windows still ahead at `t_start`, as time-indexed corridor
/// constraints: every window with `to ≥ t_start`, from `max(from, t_start)`.
/// (Windows that ended before `t_start` belong to the part of the tube before
/// it.)
pub fn window_constraints(agent: &Agent, t_start: f64) -> Vec<(Aabb, [f64; 2])> {
    agent
        .windows
        .iter()
        .filter(|w| w.to >= t_start)
        .map(|w| (w.set.clone(), [w.from.max(t_start), w.to]))
        .collect()
}

/// The first window (0-based index, box, interval) that a constant box `b`
/// held over `[t0, t1]` would break: a window meeting `[t0, t1]` (closed)
/// whose box does not contain `b`. Negotiation uses it to rule out freezes.
pub fn window_broken_by_hold(
    agent: &Agent,
    b: &Aabb,
    t0: f64,
    t1: f64,
) -> Option<(usize, [f64; 2])> {
    agent.windows.iter().enumerate().find_map(|(k, w)| {
        let meets = w.from <= t1 && t0 <= w.to;
        let inside = (0..b.lo.len()).all(|i| w.set.lo[i] <= b.lo[i] && b.hi[i] <= w.set.hi[i]);
        (meets && !inside).then_some((k, [w.from, w.to]))
    })
}

fn cell(b: &Aabb) -> Cell {
    Cell {
        lo: b.lo.clone(),
        hi: b.hi.clone(),
    }
}

fn nonempty(c: &Cell) -> bool {
    c.lo.iter().zip(&c.hi).all(|(a, b)| a <= b)
}

/// One task of the mission after the start: reach `set` by `from` and stay
/// in it until `to` (the target: `from = to = deadline`, and it is held to
/// the horizon by the stay segment).
struct Task {
    set: Aabb,
    from: f64,
    to: f64,
    /// Until when the goal of the leg must stay free of moving obstacles
    /// (`to`; the horizon for the target).
    hold: f64,
    /// Obstacles active over `[from, to]` (for the target: to the horizon).
    world: World,
    /// Shown in failures.
    label: String,
}

fn tasks(world: &World, scenario: &Scenario, agent: &Agent, t_start: f64) -> Vec<Task> {
    let mut out: Vec<Task> = agent
        .windows
        .iter()
        .enumerate()
        .filter(|(_, w)| w.to >= t_start)
        .map(|(k, w)| {
            let from = w.from.max(t_start);
            Task {
                set: w.set.clone(),
                from,
                to: w.to,
                hold: w.to,
                world: world.during(from, w.to),
                label: format!("window {k} [{}, {}] s", w.from, w.to),
            }
        })
        .collect();
    out.push(Task {
        set: agent.target.clone(),
        from: agent.deadline,
        to: agent.deadline,
        hold: scenario.horizon,
        world: world.during(agent.deadline, scenario.horizon),
        label: format!("the target by {} s", agent.deadline),
    });
    out
}

/// How the legs between tasks are planned.
enum Legs<'a> {
    /// A* and a corridor per leg, in the world of the obstacles active
    /// during the leg; a leg that has none falls back to a space-time leg
    /// around the timed obstacles (`moving`), if there are any.
    Static {
        timed: Option<(&'a Moving, &'a World)>,
    },
    /// Safe-interval search per leg around `moving` (other tubes and timed
    /// obstacles), in the world of the permanent obstacles.
    SpaceTime {
        moving: &'a Moving,
        permanent: &'a World,
    },
}

/// The start of the mission: a centre, the box the first corridor box must
/// contain (the frozen box under an exact start), and the region a centre
/// chosen for a task without a leg before it must lie in.
struct Begin {
    p: Vec<f64>,
    seed: Option<Cell>,
    region: Cell,
}

fn begin(
    world: &World,
    req: &Request,
    first: &Task,
    halo: f64,
    body: f64,
    grow_limit: f64,
) -> Result<Begin, String> {
    let at_start = world.during(req.t_start, req.t_start);
    match &req.start {
        StartSpec::Within(s) => {
            let mut room = cell(s);
            if first.from <= req.t_start {
                room = room.intersect(&cell(&first.set));
            }
            if !nonempty(&room) {
                return Err(format!("{} does not meet the start set", first.label));
            }
            let p = choose_point(&at_start, &room.aabb(), halo, body)
                .ok_or_else(|| "no room for the tube width in the start set".to_string())?;
            Ok(Begin {
                p,
                seed: None,
                region: cell(s),
            })
        }
        StartSpec::Exactly(b) => {
            if first.from <= req.t_start {
                return Err(format!(
                    "{} is in progress at t = {} s (a redefined tube starts between windows)",
                    first.label, req.t_start
                ));
            }
            let seed = cell(b);
            let half0 =
                0.5 * req.agent.min_width + 2.0 * (body - req.agent.radius - world.clearance);
            let grown = if at_start.box_free(&seed.lo, &seed.hi, body) {
                corridor::grow(&at_start, seed.clone(), half0, grow_limit, body)
            } else {
                seed.clone()
            };
            let p = choose_point(&at_start, &grown.aabb(), halo, body)
                .or_else(|| choose_point(&at_start, &grown.aabb(), half0, body))
                .unwrap_or_else(|| b.center());
            Ok(Begin {
                p,
                seed: Some(grown.clone()),
                region: grown,
            })
        }
    }
}

/// The time-indexed corridor through every task, at tube half-width
/// `halo`, and the path length. `Err` names the task that failed.
#[allow(clippy::too_many_arguments)]
fn corridor_through(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    legs: &Legs,
    halo: f64,
    body: f64,
    grow_limit: f64,
    speed_limit: Option<f64>,
) -> Result<(TimedCorridor, f64), String> {
    let agent = req.agent;
    let all = tasks(world, scenario, agent, req.t_start);
    let b = begin(world, req, &all[0], halo, body, grow_limit)?;
    let mut out: TimedCorridor = Vec::new();
    let mut length = 0.0;
    let (mut p, mut t, mut prev) = (b.p, req.t_start, b.region);
    let mut seed = b.seed;
    for task in &all {
        let mut room = cell(&task.set);
        if task.from <= t {
            // No time to move: the centre must also lie in the box before.
            room = room.intersect(&prev);
        }
        if !nonempty(&room) {
            return Err(format!(
                "{} cannot be entered from the box before it",
                task.label
            ));
        }
        let q = choose_point(&task.world, &room.aabb(), halo, body).ok_or_else(|| {
            format!(
                "no room for the tube width in {} clear of the obstacles active then",
                task.label
            )
        })?;
        if task.from > t {
            let around = |moving: &Moving, permanent: &World| {
                spacetime_leg(
                    permanent,
                    moving,
                    &p,
                    &q,
                    halo,
                    body,
                    t,
                    task,
                    speed_limit,
                    scenario.horizon,
                )
            };
            let leg = match legs {
                Legs::Static { timed } => {
                    let lw = world.during(t, task.from);
                    let r = static_leg(
                        &lw,
                        &p,
                        &q,
                        halo,
                        body,
                        grow_limit,
                        seed.as_ref(),
                        t,
                        task.from,
                        agent.max_width,
                    );
                    match (r, timed, &seed) {
                        (Err(why), Some((moving, permanent)), None) => around(moving, permanent)
                            .map_err(|st| format!("{why}; around the timed obstacles: {st}")),
                        (r, _, _) => r,
                    }
                }
                Legs::SpaceTime { moving, permanent } => around(moving, permanent),
            }
            .map_err(|why| format!("no way to {}: {why}", task.label))?;
            if let Some(v) = speed_limit {
                if leg.1 > v * (task.from - t) {
                    return Err(format!(
                        "{} needs {:.3} m in {:.3} s, more than the wall speed {v} m/s allows",
                        task.label,
                        leg.1,
                        task.from - t
                    ));
                }
            }
            length += leg.1;
            out.extend(leg.0);
            seed = None;
        } else if let Some(s) = seed.take() {
            // An exact start with a task at once: the start box must already
            // be inside (ruled out by `begin`).
            prev = s;
        }
        if task.to > task.from {
            let cube = Cell::cube(&q, halo);
            let dwell = match legs {
                Legs::Static { .. } => {
                    corridor::grow(&task.world, cube, 0.5 * halo, grow_limit, body)
                        .intersect(&cell(&task.set))
                }
                Legs::SpaceTime { moving, .. } => {
                    if moving
                        .blocked_until(&cube.lo, &cube.hi, body, [task.from, task.to])
                        .is_some()
                    {
                        return Err(format!("{} is taken by another agent", task.label));
                    }
                    cube
                }
            };
            out.push((dwell.aabb(), [task.from, task.to]));
            prev = dwell;
        } else if let Some(last) = out.last() {
            prev = cell(&last.0);
        }
        p = q;
        t = task.to;
    }
    if out.is_empty() {
        return Err("no time to move".into());
    }
    Ok((out, length))
}

#[allow(clippy::too_many_arguments)]
fn static_leg(
    world: &World,
    from: &[f64],
    to: &[f64],
    halo: f64,
    body: f64,
    grow_limit: f64,
    seed: Option<&Cell>,
    t0: f64,
    t1: f64,
    pad: f64,
) -> Result<(TimedCorridor, f64), String> {
    let path = path::find(world, from, to, halo, halo + body)
        .ok_or_else(|| "no path through the obstacles active then".to_string())?;
    let cor = corridor::build(world, &path, halo, body, grow_limit, seed)
        .ok_or_else(|| "no corridor along the path".to_string())?;
    let times = allocate(&cor.lengths, t0, t1, pad);
    let out = cor
        .boxes
        .iter()
        .zip(times.windows(2))
        .map(|(b, w)| (b.aabb(), [w[0], w[1]]))
        .collect();
    Ok((out, path::length(&path)))
}

#[allow(clippy::too_many_arguments)]
fn spacetime_leg(
    permanent: &World,
    moving: &Moving,
    from: &[f64],
    to: &[f64],
    halo: f64,
    body: f64,
    t0: f64,
    task: &Task,
    speed_limit: Option<f64>,
    horizon: f64,
) -> Result<(TimedCorridor, f64), String> {
    let span = task.from - t0;
    let straight = path::dist(from, to);
    let need = 1.5 * straight / span;
    let speed = match speed_limit {
        Some(v) => (0.4 * v).max(need.min(0.8 * v)),
        None => (4.0 * straight / span).max(1e-3 * permanent.scale() / span),
    };
    // The goal must stay safe through the dwell (to the horizon for the
    // target, which is held there).
    let hold = task.hold.min(horizon);
    let goal = Cell::cube(to, halo);
    let free_to_the_end = moving
        .safe_intervals(&goal.lo, &goal.hi, body, [t0, hold.max(task.from)])
        .last()
        .is_some_and(|iv| iv.1 >= hold.max(task.from));
    if !free_to_the_end {
        return Err(format!(
            "its centre is not free of the other agents and timed obstacles until t = {} s",
            hold.max(task.from)
        ));
    }
    let q = Query {
        pace: Pace::Nominal,
        stop_at: None,
        world: permanent,
        moving,
        from: from.to_vec(),
        to: to.to_vec(),
        halo,
        body,
        t_start: t0,
        deadline: task.from,
        horizon: hold.max(task.from),
        speed,
        max_expansions: 400_000,
    };
    let steps = sipp::search(&q).map_err(|e| e.to_string())?;
    let merged = sipp::merge(permanent, moving, &steps, body);
    let mut length = 0.0;
    for w in merged.windows(2) {
        length += path::dist(&w[0].0.aabb().center(), &w[1].0.aabb().center());
    }
    Ok((merged.iter().map(|(c, t)| (c.aabb(), *t)).collect(), length))
}

/// The mission tube with the given legs, trying the widths in order.
fn run(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    settings: &Settings,
    legs: &Legs,
    widths: &[f64],
) -> Synthesized {
    let clock = Instant::now();
    let agent = req.agent;
    let delta = settings.margin * world.scale();
    let body = agent.radius + world.clearance + delta;
    let grow_limit = (2.0 * agent.max_width).max(0.1 * world.scale());
    let limit = super::verify::speed_limit(scenario, agent);
    let permanent = world.permanent(scenario.horizon);
    let mut timed = req.timed.clone();
    timed.extend(window_constraints(agent, req.t_start));
    let mut cause = Cause::NoPath {
        widest: agent.max_width,
        narrowest: agent.min_width,
    };
    for &w in widths {
        let halo = 0.5 * w + 2.0 * delta;
        let (cor, _length) =
            match corridor_through(world, scenario, req, legs, halo, body, grow_limit, limit) {
                Ok(x) => x,
                Err(reason) => {
                    cause = Cause::NoSpaceTimeRoute {
                        width: (w * 1e6).round() / 1e6,
                        reason,
                    };
                    continue;
                }
            };
        let mut timed_w = timed.clone();
        if let Legs::SpaceTime { .. } = legs {
            // The arrival cube is clear of the others until the horizon.
            if let Some(last) = cor.last() {
                timed_w.push((last.0.clone(), [agent.deadline, scenario.horizon]));
            }
        }
        let req2 = Request {
            timed: timed_w,
            ..req.clone()
        };
        match super::through_at_width(&permanent, scenario, &req2, &cor, settings, w, clock) {
            Ok(done) => return Ok(done),
            Err(c) => cause = c,
        }
    }
    Err(cause)
}

/// The mission tube from `req.t_start` (start set or frozen box) through
/// every window still ahead to the target, with static legs; when that
/// fails and the scenario has timed obstacles, with space-time legs around
/// them ([`synthesize_mission_spacetime`] with no other agents).
pub fn synthesize_mission(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    settings: &Settings,
) -> Synthesized {
    let agent = req.agent;
    let widths = width_levels(agent.min_width, agent.max_width, settings.levels);
    let timed = world.timed_obstacles(scenario.horizon);
    let moving = Moving::with_boxes(scenario.dimension, &[], 0.5 * agent.max_width, &timed);
    let permanent = world.permanent(scenario.horizon);
    let legs = Legs::Static {
        timed: (!timed.is_empty()).then_some((&moving, &permanent)),
    };
    let r = run(world, scenario, req, settings, &legs, &widths);
    if r.is_err() && !timed.is_empty() {
        // When the space-time legs fail too, the static search's error
        // names the cause.
        if let Ok(x) = synthesize_mission_spacetime(world, scenario, req, &moving, settings) {
            return Ok(x);
        }
    }
    r
}

/// The mission tube with space-time legs around `moving` (which must hold
/// the other agents' tubes and the timed obstacles,
/// [`World::timed_obstacles`]); the static search uses the permanent
/// obstacles only. Tube widths from the maximum down to the minimum.
pub fn synthesize_mission_spacetime(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    moving: &Moving,
    settings: &Settings,
) -> Synthesized {
    let agent = req.agent;
    let permanent = world.permanent(scenario.horizon);
    let legs = Legs::SpaceTime {
        moving,
        permanent: &permanent,
    };
    let mut widths = width_levels(agent.min_width, agent.max_width, settings.levels.min(3));
    widths.dedup();
    run(world, scenario, req, settings, &legs, &widths)
}
