//! UNTRUSTED. The moves of a hub turn (docs/design.md §5): the paper's freeze
//! and redefine (with the two fixes), the reroute around the others' sweep,
//! and the space-time move.

use super::{Services, Settings};
use crate::scenario::{Aabb, Scenario};
use crate::tube::{Segment, Tube};

/// The paper's move: freeze at `t_f = t_lo − δ` and redefine from the frozen
/// box at `t_hi`. The frozen box must be certified clear of the tubes of
/// `others` (every other agent in Algorithm 1; the planned ones in the
/// prioritized pass) over `[t_f, t_hi]`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn freeze_move(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    with: &[usize],
    others: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
    settings: &Settings,
) -> Result<(Tube, f64), String> {
    let agent = &scenario.agents[i];
    if t_hi >= agent.deadline {
        return Err(format!(
            "{} would have to wait until t = {t_hi} s, past its deadline {} s",
            agent.name, agent.deadline
        ));
    }
    // An agent that has arrived stays: waiting for it cannot end the conflict.
    if let Some(&j) = with.iter().find(|&&j| parked_from(&tubes[j], t_lo)) {
        return Err(format!(
            "{} stays at its target from before t = {t_lo} s on, across {}'s route: waiting cannot help",
            scenario.agents[j].name, agent.name
        ));
    }
    let (t_f, head, frozen) =
        choose_freeze(scenario, tubes, i, others, t_lo, t_hi, services, settings)
        .map_err(|broken| match broken {
            Some((k, w)) => format!(
                "every freeze of {} before t = {t_lo} s held until t = {t_hi} s would break its window {k} [{}, {}] s",
                agent.name, w[0], w[1]
            ),
            None => format!(
                "no box of {}'s tube before t = {t_lo} s stays clear of the others until t = {t_hi} s",
                agent.name
            ),
        })?;
    let redefined = (services.replan)(i, &frozen, t_hi).map_err(|cause| {
        format!(
            "cannot redefine {} from the frozen box at t = {t_hi} s: {cause}",
            agent.name
        )
    })?;
    let tube = splice(tubes[i].agent(), head, t_f, &frozen, t_hi, redefined)?;
    Ok((tube, t_f))
}

/// The reroute move: a new tube from the start, avoiding (as static boxes)
/// the other tubes' sweep around the collision window. The window is widened
/// (`[t_lo − Δ, t_hi + Δ]`, `Δ` from the horizon down to 0) as far as the swept
/// boxes leave the hub's start and target free, so that the new route keeps
/// well away from the other agents' paths (a head-on swap then passes the
/// obstacle on the other side).
pub(crate) fn reroute_move(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    with: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
) -> Result<Tube, String> {
    let agent = &scenario.agents[i];
    let pad = agent.radius + scenario.clearance;
    let grow = |b: &Aabb, r: f64| Aabb {
        lo: b.lo.iter().map(|x| x - r).collect(),
        hi: b.hi.iter().map(|x| x + r).collect(),
    };
    let start = grow(&agent.start, pad);
    let target = grow(&agent.target, pad);
    let mut delta = scenario.horizon;
    let mut tried = 0;
    while tried < 12 {
        tried += 1;
        let boxes: Vec<Aabb> = with
            .iter()
            .map(|&j| {
                let r = scenario.agents[j].radius;
                grow(
                    &swept(
                        &tubes[j],
                        (t_lo - delta).max(0.0),
                        (t_hi + delta).min(scenario.horizon),
                    ),
                    r,
                )
            })
            .collect();
        let free = boxes
            .iter()
            .all(|b| !b.intersects(&start) && !b.intersects(&target));
        if free {
            if let Ok(segs) = (services.reroute)(i, &boxes) {
                return Tube::new(agent.name.clone(), segs)
                    .map_err(|e| format!("rerouted tube is malformed: {e}"));
            }
        }
        if delta == 0.0 {
            break;
        }
        delta = if delta < 1e-3 * scenario.horizon {
            0.0
        } else {
            delta / 2.0
        };
    }
    Err(format!(
        "no route for {} around the others' sweep over [{t_lo}, {t_hi}] s",
        agent.name
    ))
}

/// The space-time move of a hub turn: a new tube from the start set around
/// every other agent's current tube.
pub(crate) fn spacetime_move(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    services: &Services,
) -> Result<Tube, String> {
    let Some(st) = services.spacetime else {
        return Err("no space-time move".into());
    };
    let avoid: Vec<usize> = (0..tubes.len()).filter(|&j| j != i).collect();
    let segments = st(i, &avoid, &[], tubes).map_err(|c| {
        format!(
            "no space-time route for {} around the other tubes: {c}",
            scenario.agents[i].name
        )
    })?;
    Tube::new(tubes[i].agent(), segments).map_err(|e| format!("space-time tube is malformed: {e}"))
}

/// The tube holds one constant box over `[t, H]` (its agent has arrived).
fn parked_from(tube: &Tube, t: f64) -> bool {
    let segs = &tube.segments()[tube.segment_index(t)..];
    let first = &segs[0];
    let constant = |s: &Segment| {
        (0..s.dim()).all(|k| {
            let same = |c: &[f64], v: f64| c.iter().all(|&x| x == v);
            same(s.lower_coeffs(k), first.lower_coeffs(k)[0])
                && same(s.upper_coeffs(k), first.upper_coeffs(k)[0])
        })
    };
    segs.iter().all(constant)
}

/// Hull of a tube's boxes sampled over `[t0, t1]` (untrusted; a hint for
/// routing, which the checker re-verifies).
fn swept(tube: &Tube, t0: f64, t1: f64) -> Aabb {
    let (mut lo, mut hi) = tube.eval(t0);
    let steps = 64;
    for s in 1..=steps {
        let t = t0 + (t1 - t0) * s as f64 / steps as f64;
        let (l, h) = tube.eval(t);
        for k in 0..lo.len() {
            lo[k] = lo[k].min(l[k]);
            hi[k] = hi[k].max(h[k]);
        }
    }
    Aabb { lo, hi }
}

/// The smallest `δ` of the geometric sequence whose frozen box `R_i(t_lo − δ)`
/// is certified disjoint from the tubes of `others` (`i` is skipped) over
/// `[t_f, t_hi]` and
/// breaks none of the agent's windows (a freeze holds `B` over `[t_f, t_hi]`:
/// a window meeting that interval must contain `B`, and the redefined tube
/// must still make every later window). `Err` carries the last window that
/// ruled a candidate out, if any.
#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn choose_freeze(
    scenario: &Scenario,
    tubes: &[Tube],
    i: usize,
    others: &[usize],
    t_lo: f64,
    t_hi: f64,
    services: &Services,
    settings: &Settings,
) -> Result<(f64, Vec<Segment>, Aabb), Option<(usize, [f64; 2])>> {
    let agent = &scenario.agents[i];
    let mut broken = None;
    let mut delta = settings.delta0_fraction * scenario.horizon;
    let mut candidates = Vec::new();
    while t_lo - delta > 0.0 {
        candidates.push(t_lo - delta);
        delta *= settings.delta_growth;
    }
    candidates.push(0.0);
    for t_f in candidates {
        let Some((head, frozen)) = cut(&tubes[i], t_f) else {
            continue;
        };
        if frozen.lo.iter().zip(&frozen.hi).any(|(a, b)| a >= b) {
            continue;
        }
        if let Some(w) = crate::synth::mission::window_broken_by_hold(agent, &frozen, t_f, t_hi) {
            broken = Some(w);
            continue;
        }
        // A probe tube that holds the frozen box; it is queried over
        // [t_f, t_hi] only.
        let Ok(probe) = Tube::new(
            tubes[i].agent(),
            vec![constant_segment(0.0, scenario.horizon, &frozen)],
        ) else {
            continue;
        };
        let clear = others.iter().copied().filter(|&j| j != i).all(|j| {
            (services.disjoint)(
                &probe,
                scenario.agents[i].radius,
                &tubes[j],
                scenario.agents[j].radius,
                [t_f, t_hi],
            )
        });
        if clear {
            return Ok((t_f, head, frozen));
        }
    }
    Err(broken)
}

/// The tube cut at `t_f`: the head on `[0, t_f]` and the frozen box
/// `B = R(t_f)`, bit-equal to the head's end ([`crate::synth::freeze`]);
/// at `t_f = 0` the head is empty and `B = R(0)`.
fn cut(tube: &Tube, t_f: f64) -> Option<(Vec<Segment>, Aabb)> {
    if t_f == 0.0 {
        let s = &tube.segments()[0];
        let d = s.dim();
        let b = Aabb {
            lo: (0..d).map(|k| s.lower_coeffs(k)[0]).collect(),
            hi: (0..d).map(|k| s.upper_coeffs(k)[0]).collect(),
        };
        return Some((Vec::new(), b));
    }
    crate::synth::freeze(tube, t_f)
}

/// A degree-0 segment holding `b` over `[t0, t1]`.
fn constant_segment(t0: f64, t1: f64, b: &Aabb) -> Segment {
    Segment::new(
        t0,
        t1,
        b.lo.iter().map(|&x| vec![x]).collect(),
        b.hi.iter().map(|&x| vec![x]).collect(),
    )
    .expect("a finite box over t0 < t1 is a valid segment")
}

/// The head of `R_i` on `[0, t_f]` (ending exactly in the frozen box
/// `B = R_i(t_f)`), then a linear move from `B` to the redefined tube's first
/// box over `[t_f, t_hi]`, then the redefined tube. Joins are exact: the
/// bridge copies the shared values.
fn splice(
    agent: &str,
    head: Vec<Segment>,
    t_f: f64,
    frozen: &Aabb,
    t_hi: f64,
    redefined: Vec<Segment>,
) -> Result<Tube, String> {
    let dim = frozen.lo.len();
    let mut segs = head;
    let first = redefined
        .first()
        .ok_or("the synthesizer returned no segment")?;
    if first.t0() != t_hi {
        return Err(format!(
            "the redefined tube starts at {} instead of {t_hi}",
            first.t0()
        ));
    }
    // Bridge from B to the redefined tube's first box (which lies inside B).
    let lower: Vec<Vec<f64>> = (0..dim)
        .map(|k| vec![frozen.lo[k], first.lower_coeffs(k)[0]])
        .collect();
    let upper: Vec<Vec<f64>> = (0..dim)
        .map(|k| vec![frozen.hi[k], first.upper_coeffs(k)[0]])
        .collect();
    segs.push(Segment::new(t_f, t_hi, lower, upper).map_err(|e| e.to_string())?);
    segs.extend(redefined);
    Tube::new(agent, segs).map_err(|e| format!("spliced tube is malformed: {e}"))
}
