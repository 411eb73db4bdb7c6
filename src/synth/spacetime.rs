//! UNTRUSTED space-time move with the tube QP: a tube that waits, detours
//! or passes behind other agents whose tubes are already fixed, smooth, and
//! arriving by the deadline.
//!
//! The safe-interval search ([`super::sipp`], at a nominal pace: moves at
//! 0.4 and then 0.7 times the wall-speed limit, which leaves the QP room
//! for the tube's turns) finds the waits and moves around the other agents'
//! swept boxes ([`super::moving::Moving`]). They become a time-indexed
//! corridor (`(box, [t0, t1])` pairs), consecutive steps merged greedily
//! while the merged box stays clear of obstacles and of every swept box over
//! the merged window ([`super::sipp::merge`]); [`synthesize_spacetime`]
//! hands it to the QP ([`super::synthesize_through`]) with the arrival cube
//! held over `[deadline, H]`. Every box is clear of the others over its
//! interval, so the tube is clear of them — up to floating point, which is
//! why negotiation re-checks the pair with the certifier's query and
//! `check` decides.
//!
//! This is the space-time move of the prescribed-time planner (agents
//! without an input bound, missions, `plan --arrival prescribed`); the
//! earliest-arrival planner flies the search's route itself
//! ([`super::route`]).

use std::time::Instant;

use super::corridor::Cell;
use super::moving::Moving;
use super::path;
use super::sipp::{merge, search, NoRoute, Pace, Query};
use super::space::World;
use super::{Cause, Ctx, Request, Scenario, Settings, Synthesized};
use crate::scenario::Aabb;

/// Synthesizes the agent's tube from `req.t_start` (a start set, or an exact
/// box) around the other agents' tubes in `moving`: space-time search, then
/// the QP through the time-indexed corridor. Tube widths are tried from
/// narrow-but-roomy (1.5 × the minimum) to the minimum. Agents with a
/// mission go through [`super::synthesize_around`] instead.
pub fn synthesize_spacetime(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    moving: &Moving,
    settings: &Settings,
) -> Synthesized {
    let clock = Instant::now();
    let ctx = Ctx::new(world, scenario, req, settings, false)?;
    let agent = req.agent;
    let span = agent.deadline - req.t_start;
    let straight = path::dist(&ctx.p_s, &ctx.p_t);
    // Nominal speeds of the search's moves: comfortably below the wall-speed
    // limit (the QP must also fit the tube's turns), then faster when every
    // route at the first speed arrives too late.
    let speeds = match ctx.limit {
        Some(v) => [0.4 * v, 0.7 * v],
        None => {
            let s = (4.0 * straight / span).max(1e-3 * world.scale() / span);
            [s, 2.0 * s]
        }
    };
    let mut widths = vec![(1.5 * agent.min_width).min(agent.max_width)];
    // Widths in the messages are rounded to a micrometre.
    let widths_shown = (widths[0] * 1e6).round() / 1e6;
    if widths[0] > agent.min_width {
        widths.push(agent.min_width);
    }
    let mut cause = Cause::NoPath {
        widest: widths_shown,
        narrowest: agent.min_width,
    };
    let attempts: Vec<(f64, f64)> = widths
        .iter()
        .flat_map(|&w| speeds.iter().map(move |&v| (w, v)))
        .collect();
    let mut late = true;
    for (n, &(w, speed)) in attempts.iter().enumerate() {
        if n % 2 == 1 && !late {
            continue;
        }
        let halo = 0.5 * w + 2.0 * ctx.delta;
        let q = Query {
            pace: Pace::Nominal,
            stop_at: None,
            world,
            moving,
            from: ctx.p_s.clone(),
            to: ctx.p_t.clone(),
            halo,
            body: ctx.body,
            t_start: req.t_start,
            deadline: agent.deadline,
            horizon: scenario.horizon,
            speed,
            max_expansions: 400_000,
        };
        let steps = match search(&q) {
            Ok(s) => s,
            Err(why) => {
                late = matches!(why, NoRoute::Late(_));
                cause = Cause::NoSpaceTimeRoute {
                    width: (w * 1e6).round() / 1e6,
                    reason: why.to_string(),
                };
                continue;
            }
        };
        // A route was found: a QP failure is not about lateness.
        late = false;
        let merged = merge(world, moving, &steps, ctx.body);
        let corridor: Vec<(Aabb, [f64; 2])> = merged.iter().map(|(c, t)| (c.aabb(), *t)).collect();
        // The arrival cube is clear of the others until the horizon: keep
        // the stay segment inside it.
        let goal = Cell::cube(&ctx.p_t, halo);
        let mut timed = req.timed.clone();
        timed.push((goal.aabb(), [agent.deadline, scenario.horizon]));
        let req2 = Request {
            timed,
            ..req.clone()
        };
        match super::through_at_width(world, scenario, &req2, &corridor, settings, w, clock) {
            Ok(done) => return Ok(done),
            Err(c) => cause = c,
        }
    }
    Err(cause)
}
