//! UNTRUSTED earliest-arrival tubes: the safe-interval search's route flown
//! at the wall-speed limit, as a tube of constant width around it.
//!
//! The search ([`super::sipp::route`] with [`Pace::Wall`]) times every move
//! by its max-norm length over the speed `s = (1 − SPEED_MARGIN)·v`, `v` the
//! wall-speed limit of the input bound (`g_min·ū − f̄ − w̄`): the speed the
//! side condition allows each coordinate's walls, less a margin for
//! rounding. The tube's centre then *is* the route: it waits at a visited
//! point from its arrival to its departure and moves on the straight line
//! to the next one at constant velocity; the walls are the centre ± a
//! constant half-width `h`. Every piece is a Bernstein segment of degree 1
//! (degree 0 for a wait), consecutive pieces of the same velocity are one
//! segment, and the joins share their end points bit for bit (exact C⁰; the
//! tube has kinks where the route turns or waits, like the paper's freeze).
//!
//! Why it is clear of what the search avoided: over a wait the tube is the
//! cube of half-width `h ≤ halo` around the point, and over a move it stays
//! in the bounding box of the two cubes (a convex combination of them); the
//! search kept exactly those boxes, grown by the body radius, the clearance
//! and the margin, off the obstacles (lattice occupancy and exact links) and
//! off the other agents' swept boxes over the move's time. So the wall
//! speed is at most `s` per coordinate (each piece moves at most its
//! max-norm length in its time), `R(0) ⊆ S` and `R(t) ⊆ T` from the arrival
//! on hold by the choice of the end points (cubes of `h + margin` inside the
//! sets), and the arrival is the search's: the earliest on the lattice
//! around the others (weight 1), or within the weight of it. None of this
//! is believed: the tube is self-checked ([`super::verify`]), negotiation
//! re-checks pairs with the certifier's query, and `check` decides.

use std::time::Instant;

use super::corridor::Cell;
use super::moving::Moving;
use super::sipp::{self, NoRoute, Pace, Query, Visit};
use super::space::World;
use super::{choose_point, measure, verify, Cause, Report, Scenario, Settings, Synthesized};
use crate::scenario::{Aabb, Agent};
use crate::tube::Segment;

/// Fraction of the wall-speed limit kept in reserve for rounding (the
/// checker's bound of a linear piece's slope is its exact slope rounded up).
pub const SPEED_MARGIN: f64 = 0.01;

/// Heuristic weight of the route search: each route arrives within this
/// factor of the earliest arrival on the lattice around the agents before
/// it. Chosen with `examples/plan_bench` (generated teams, circles,
/// doorways, rooms): against weight 1 the sums of arrival times differ by
/// under 6 % either way (prioritized planning's sums are not monotone in
/// the weight: a route's shape changes the later agents' ones), and the
/// searches that must wait expand up to 3 times fewer states.
pub const ROUTE_WEIGHT: f64 = 1.2;

/// Most states a route search may expand.
pub const MAX_EXPANSIONS: usize = 400_000;

/// What a route request needs beyond the scenario.
#[derive(Debug, Clone, Copy)]
pub struct RouteSpec {
    /// Heuristic weight of the search (1 = earliest arrival on the lattice).
    pub weight: f64,
    /// Most states expanded per width tried.
    pub max_expansions: usize,
    /// Give up at this instant (a time budget).
    pub stop_at: Option<Instant>,
    /// A crowded team ([`super::parking::walled_off`]): the tube of the
    /// minimum width only (a parked or waiting tube of 1.5 times it closes
    /// gaps for everyone else), and the other agents' pieces kept clear in
    /// the Euclidean norm ([`Moving::euclidean`]).
    pub crowded: bool,
}

impl Default for RouteSpec {
    fn default() -> RouteSpec {
        RouteSpec {
            weight: ROUTE_WEIGHT,
            max_expansions: MAX_EXPANSIONS,
            stop_at: None,
            crowded: false,
        }
    }
}

/// The tube widths a route tries, in order: one and a half times the
/// minimum (within the maximum), then the minimum.
pub fn widths(agent: &Agent) -> Vec<f64> {
    let mut w = vec![(1.5 * agent.min_width).min(agent.max_width)];
    if w[0] > agent.min_width {
        w.push(agent.min_width);
    }
    w
}

/// The agent's earliest-arrival tube over `[0, H]` from its start set
/// around `moving` (see the module doc). Needs an input bound (a speed to
/// fly at): `Err(Cause::InputTooWeak)` without one that leaves a speed.
pub fn route_tube(
    world: &World,
    scenario: &Scenario,
    agent: &Agent,
    moving: &Moving,
    settings: &Settings,
    spec: &RouteSpec,
) -> Synthesized {
    let clock = Instant::now();
    let limit = verify::speed_limit(scenario, agent).unwrap_or(0.0);
    if limit <= 0.0 {
        return Err(Cause::InputTooWeak { available: limit });
    }
    let speed = limit * (1.0 - SPEED_MARGIN);
    let delta = settings.margin * world.scale();
    let body = agent.radius + world.clearance + delta;
    let mut cause = Cause::NoPath {
        widest: agent.max_width,
        narrowest: agent.min_width,
    };
    let tried = if spec.crowded {
        vec![agent.min_width]
    } else {
        widths(agent)
    };
    for w in tried {
        // A little over half the width, so that the walls' difference stays
        // at least the width after rounding (and the self-check's margin).
        let h = 0.5 * w + 0.25 * delta;
        let fit = h + delta;
        let halo = h + 2.0 * delta;
        let Some(from) = end_point(world, &agent.start, fit, halo, body) else {
            cause = Cause::StartTooSmall {
                min_width: w,
                radius: agent.radius + world.clearance,
            };
            continue;
        };
        let Some(to) = end_point(world, &agent.target, fit, halo, body) else {
            cause = Cause::TargetTooSmall {
                min_width: w,
                radius: agent.radius + world.clearance,
            };
            continue;
        };
        let q = Query {
            world,
            moving,
            from,
            to,
            halo,
            body,
            t_start: 0.0,
            deadline: agent.deadline,
            horizon: scenario.horizon,
            speed,
            max_expansions: spec.max_expansions,
            pace: Pace::Wall {
                weight: spec.weight,
            },
            stop_at: spec.stop_at,
        };
        let visits = match sipp::route(&q) {
            Ok(v) => v,
            Err(why) => {
                cause = no_route(w, &why);
                continue;
            }
        };
        let segments = match fly(&visits, h, scenario.horizon) {
            Ok(s) => s,
            Err(e) => {
                cause = Cause::SelfCheck(e);
                continue;
            }
        };
        verify::segments_in(world, scenario, agent, &segments, delta / 8.0)
            .map_err(Cause::SelfCheck)?;
        let elapsed = clock.elapsed();
        let report = Report {
            boxes: visits.len(),
            path_width: w,
            path_length: visits
                .windows(2)
                .map(|p| super::path::dist(&p[0].at, &p[1].at))
                .sum(),
            qp_iterations: 0,
            search_time: elapsed,
            qp_time: std::time::Duration::ZERO,
            elapsed,
            ..measure(&segments, Some(limit))
        };
        return Ok((segments, report));
    }
    Err(cause)
}

/// An end point of a route in `set`: the cube of half-width `fit` around
/// it inside `set` and, grown by `body`, in free space ([`choose_point`]),
/// and also the cube of the search's `halo` (a little wider) grown by
/// `body` in free space. The search joins the point to its lattice by links
/// whose boxes contain that cube ([`sipp::route`]), so a point without the
/// wider clearance has no route at all: a set against the arena's wall or
/// an obstacle, whose centre [`choose_point`] clamps onto the boundary of
/// where the `fit` cube is clear (measured: generated teams of r = 0.25 m,
/// an agent whose target touches the wall never routed, in any order). The
/// point of [`choose_point`] when it has the wider clearance (the usual
/// case: the same point as before), else one chosen with it (twice the
/// difference, against the rounding of the boundary), else the first (the
/// search then reports why it found nothing, as before).
pub(super) fn end_point(
    world: &World,
    set: &Aabb,
    fit: f64,
    halo: f64,
    body: f64,
) -> Option<Vec<f64>> {
    let p = choose_point(world, set, fit, body)?;
    let cube = Cell::cube(&p, halo);
    if world.box_free(&cube.lo, &cube.hi, body) {
        return Some(p);
    }
    choose_point(world, set, fit, body + 2.0 * (halo - fit)).or(Some(p))
}

fn no_route(width: f64, why: &NoRoute) -> Cause {
    Cause::NoSpaceTimeRoute {
        width: (width * 1e6).round() / 1e6,
        reason: why.to_string(),
    }
}

/// The tube of half-width `h` whose centre flies `visits` (waits, then
/// straight moves at constant velocity) and holds the last point to
/// `horizon`: degree-1 segments for moves, degree 0 for waits, one segment
/// per run of equal velocity, exact joins.
pub fn fly(visits: &[Visit], h: f64, horizon: f64) -> Result<Vec<Segment>, String> {
    let first = visits.first().ok_or("a route without points")?;
    let d = first.at.len();
    // The centre's (time, point) knots: arrival and departure of each point.
    let mut knots: Vec<(f64, &[f64])> = Vec::with_capacity(2 * visits.len() + 1);
    for v in visits {
        for t in [v.arrival, v.departure] {
            match knots.last() {
                Some(&(t0, _)) if t <= t0 => {}
                _ => knots.push((t, &v.at)),
            }
        }
    }
    let last = visits.last().expect("non-empty");
    match knots.last() {
        Some(&(t0, _)) if horizon > t0 => knots.push((horizon, &last.at)),
        Some(&(t0, _)) if horizon < t0 => {
            return Err(format!(
                "the route arrives at {t0} s, after the horizon {horizon} s"
            ))
        }
        _ => {}
    }
    if knots.len() < 2 {
        return Err("a route without time".into());
    }
    // Merge runs of equal velocity: knot k is dropped when the velocity
    // before and after it agree (to a relative 1e-12).
    let velocity = |a: (f64, &[f64]), b: (f64, &[f64])| -> Vec<f64> {
        (0..d).map(|k| (b.1[k] - a.1[k]) / (b.0 - a.0)).collect()
    };
    let mut keep: Vec<(f64, &[f64])> = vec![knots[0]];
    for k in 1..knots.len() - 1 {
        let prev = *keep.last().expect("non-empty");
        let (u, w) = (velocity(prev, knots[k]), velocity(knots[k], knots[k + 1]));
        let same = u.iter().zip(&w).all(|(a, b)| {
            let scale = a.abs().max(b.abs()).max(1e-300);
            (a - b).abs() <= 1e-12 * scale || (a == b)
        });
        if !same {
            keep.push(knots[k]);
        }
    }
    keep.push(*knots.last().expect("two knots"));
    let lo = |p: &[f64]| -> Vec<f64> { p.iter().map(|x| x - h).collect() };
    let hi = |p: &[f64]| -> Vec<f64> { p.iter().map(|x| x + h).collect() };
    let mut out = Vec::with_capacity(keep.len() - 1);
    for w in keep.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        let (la, ha, lb, hb) = (lo(a), hi(a), lo(b), hi(b));
        let moves = a != b;
        let coeffs = |x: &[f64], y: &[f64]| -> Vec<Vec<f64>> {
            (0..d)
                .map(|k| if moves { vec![x[k], y[k]] } else { vec![x[k]] })
                .collect()
        };
        out.push(
            Segment::new(t0, t1, coeffs(&la, &lb), coeffs(&ha, &hb)).map_err(|e| e.to_string())?,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn visit(at: [f64; 2], arrival: f64, departure: f64) -> Visit {
        Visit {
            at: at.to_vec(),
            arrival,
            departure,
        }
    }

    #[test]
    fn a_route_is_flown_as_waits_and_straight_moves_with_exact_joins() {
        // Wait 1 s, then two moves of the same velocity (one segment), a
        // turn, then hold to the horizon.
        let v = [
            visit([0.0, 0.0], 0.0, 1.0),
            visit([1.0, 0.0], 2.0, 2.0),
            visit([2.0, 0.0], 3.0, 3.0),
            visit([2.0, 1.0], 4.0, 4.0),
        ];
        let s = fly(&v, 0.1, 10.0).unwrap();
        let spans: Vec<(f64, f64)> = s.iter().map(|x| (x.t0(), x.t1())).collect();
        assert_eq!(spans, vec![(0.0, 1.0), (1.0, 3.0), (3.0, 4.0), (4.0, 10.0)]);
        assert_eq!(s[0].lower_coeffs(0), &[-0.1]);
        assert_eq!(s[1].lower_coeffs(0), &[-0.1, 1.9]);
        assert_eq!(s[1].upper_coeffs(1), &[0.1, 0.1]);
        assert_eq!(s[2].upper_coeffs(1), &[0.1, 1.1]);
        assert_eq!(s[3].lower_coeffs(1), &[0.9]);
        for w in s.windows(2) {
            for k in 0..2 {
                assert_eq!(w[0].lower_coeffs(k).last(), w[1].lower_coeffs(k).first());
                assert_eq!(w[0].upper_coeffs(k).last(), w[1].upper_coeffs(k).first());
            }
        }
    }

    #[test]
    fn a_route_past_the_horizon_is_an_error() {
        let v = [visit([0.0, 0.0], 0.0, 0.0), visit([1.0, 0.0], 5.0, 5.0)];
        assert!(fly(&v, 0.1, 4.0).is_err());
        assert_eq!(fly(&v, 0.1, 5.0).unwrap().len(), 1);
    }
}
