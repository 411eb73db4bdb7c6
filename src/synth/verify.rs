//! UNTRUSTED self-check of a synthesized tube against the single-agent
//! obligations, by the hull argument in plain `f64` with a safety margin.
//!
//! A Bernstein polynomial lies between its smallest and largest coefficient,
//! so on each segment `R(t)` lies in the box `[min lower_j, max upper_j]`.
//! If that box, grown by the body radius and clearance (plus a margin), is
//! inside the arena and misses every obstacle, the `arena` and `obstacle`
//! obligations hold on the segment for every `t` — a sufficient condition.
//! The synthesizer runs this before returning a tube, so a floating-point slip
//! becomes a reported failure rather than a tube the certifier refutes; the
//! tests use it as a stand-in for the certifier. It is *not* the certifier:
//! `check` proves the same obligations with the interval kernel.

use crate::geometry;
use crate::scenario::{Agent, Scenario};
use crate::tube::{Segment, Tube};

use super::moving::{highest, lowest};
use super::World;

/// The first obligation the tube fails, in words (`"obstacle/robot-1/O3:
/// segment 4 hull meets the obstacle"`).
pub type Violation = String;

/// Checks `wellformed` (exact C⁰ joins, coefficient widths ≥ `w_min`),
/// `start` (`R(0) ⊆ S`), `reach-stay` (`R(t) ⊆ T` on `[t_p, H]`), `arena`
/// and `obstacle` for `agent`'s tube; `margin ≥ 0` is demanded on top of
/// every inequality that touching would break. Also checks the wall-speed
/// condition when the agent has an input bound.
pub fn single_agent(
    scenario: &Scenario,
    agent: &Agent,
    tube: &Tube,
    margin: f64,
) -> Result<(), Violation> {
    start(scenario, agent, tube)?;
    segments(scenario, agent, tube.segments(), margin)
}

/// The checks of [`single_agent`] that concern the whole tube: it ends at
/// the horizon and `R(0) ⊆ S`.
pub fn start(scenario: &Scenario, agent: &Agent, tube: &Tube) -> Result<(), Violation> {
    let a = &agent.name;
    let d = scenario.dimension;
    if tube.horizon() != scenario.horizon {
        return Err(format!(
            "wellformed/{a}: tube ends at {}, horizon is {}",
            tube.horizon(),
            scenario.horizon
        ));
    }
    let s0 = &tube.segments()[0];
    let st = &agent.start;
    if (0..d).any(|k| !(s0.lower_coeffs(k)[0] >= st.lo[k] && s0.upper_coeffs(k)[0] <= st.hi[k])) {
        return Err(format!("start/{a}: R(0) is not inside the start set"));
    }
    Ok(())
}

/// The checks of [`single_agent`] that apply to a piece of a tube (a
/// redefinition from some time on): joins, widths, arena, obstacles,
/// reach-stay and wall speed.
pub fn segments(
    scenario: &Scenario,
    agent: &Agent,
    segs: &[Segment],
    margin: f64,
) -> Result<(), Violation> {
    check_segments(None, scenario, agent, segs, margin)
}

/// [`segments`], using the prepared world's obstacles (hulls built once by
/// parry) wherever they separate, instead of preparing each shape per
/// segment (same verdicts, faster).
pub fn segments_in(
    world: &World,
    scenario: &Scenario,
    agent: &Agent,
    segs: &[Segment],
    margin: f64,
) -> Result<(), Violation> {
    check_segments(Some(world), scenario, agent, segs, margin)
}

fn check_segments(
    world: Option<&World>,
    scenario: &Scenario,
    agent: &Agent,
    segs: &[Segment],
    margin: f64,
) -> Result<(), Violation> {
    let a = &agent.name;
    let d = scenario.dimension;
    for (i, w) in segs.windows(2).enumerate() {
        for k in 0..d {
            let join = |x: &[f64], y: &[f64]| x[x.len() - 1].to_bits() == y[0].to_bits();
            if !join(w[0].lower_coeffs(k), w[1].lower_coeffs(k))
                || !join(w[0].upper_coeffs(k), w[1].upper_coeffs(k))
            {
                return Err(format!(
                    "wellformed/{a}: join {i}/{} in dimension {k} is not exact",
                    i + 1
                ));
            }
        }
    }
    let inflate = agent.radius + scenario.clearance;
    let mut max_speed: f64 = 0.0;
    for (i, s) in segs.iter().enumerate() {
        let mut lo = vec![0.0; d];
        let mut hi = vec![0.0; d];
        for k in 0..d {
            let (l, u) = (s.lower_coeffs(k), s.upper_coeffs(k));
            if l.len() != u.len() {
                return Err(format!(
                    "wellformed/{a}: segment {i} dimension {k}: lower and upper degrees differ"
                ));
            }
            if let Some(j) = (0..l.len())
                .find(|&j| (u[j] - l[j]).is_nan() || u[j] - l[j] < agent.min_width + margin)
            {
                return Err(format!(
                    "wellformed/{a}: segment {i} dimension {k} coefficient {j}: width {} < w_min {}",
                    u[j] - l[j],
                    agent.min_width
                ));
            }
            lo[k] = lowest(l);
            hi[k] = highest(u);
            let len = s.t1() - s.t0();
            for c in [l, u] {
                for dc in crate::poly::derivative_f64(c) {
                    max_speed = max_speed.max(dc.abs() / len);
                }
            }
        }
        let grow = inflate + margin;
        let ar = &scenario.arena;
        if (0..d).any(|k| !(lo[k] - grow >= ar.lo[k] && hi[k] + grow <= ar.hi[k])) {
            return Err(format!(
                "arena/{a}: segment {i} hull {lo:?}..{hi:?} grown by {inflate} leaves the arena"
            ));
        }
        for (n, o) in scenario.obstacles.iter().enumerate() {
            // A timed obstacle matters only on segments that overlap its
            // active interval (closed: a shared instant counts).
            if !o.active_during(s.t0(), s.t1(), scenario.horizon) {
                continue;
            }
            let clear = |lo: &[f64], hi: &[f64]| {
                world.is_some_and(|w| w.misses_scenario_obstacle_fast(n, lo, hi, grow))
                    || !geometry::box_meets_shape(
                        &crate::scenario::Aabb {
                            lo: lo.to_vec(),
                            hi: hi.to_vec(),
                        },
                        grow,
                        &o.shape,
                    )
            };
            if clear(&lo, &hi) {
                continue;
            }
            // A long segment (a straight move across the arena) has a large
            // hull: its pieces' hulls may be clear.
            if !pieces_clear(s, 0.0, 1.0, 0, &clear) {
                return Err(format!(
                    "obstacle/{a}/{}: segment {i} hull {lo:?}..{hi:?} meets the obstacle",
                    o.name
                ));
            }
        }
        // reach-stay: segments that overlap [t_p, H] must lie in T, and the
        // segment ending at t_p must end in T.
        let t = &agent.target;
        let inside = |lo: &[f64], hi: &[f64]| {
            (0..d).all(|k| lo[k] >= t.lo[k] + margin && hi[k] <= t.hi[k] - margin)
        };
        if s.t1() > agent.deadline && !inside(&lo, &hi) {
            return Err(format!(
                "reach-stay/{a}: segment {i} on [{}, {}] leaves the target",
                s.t0(),
                s.t1()
            ));
        }
        if s.t1() == agent.deadline || (s.t0() <= agent.deadline && agent.deadline <= s.t1()) {
            let tau = s.tau_f64(agent.deadline);
            let lo_p: Vec<f64> = (0..d)
                .map(|k| crate::poly::eval_f64(s.lower_coeffs(k), tau))
                .collect();
            let hi_p: Vec<f64> = (0..d)
                .map(|k| crate::poly::eval_f64(s.upper_coeffs(k), tau))
                .collect();
            if !inside(&lo_p, &hi_p) {
                return Err(format!(
                    "reach-stay/{a}: R(t_p) = {lo_p:?}..{hi_p:?} is not inside the target"
                ));
            }
        }
    }
    if let Some(v) = speed_limit(scenario, agent) {
        if max_speed > v {
            return Err(format!("side-condition/{a}: wall speed {max_speed} exceeds the limit {v} the input bound allows"));
        }
    }
    Ok(())
}

/// Every piece of `[a, b]` of the segment (parameter, bisected at most 12
/// times) has a coefficient hull that `clear` accepts (de Casteljau
/// restriction in `f64`: the pieces' hulls contain the curve up to rounding,
/// which the margin absorbs).
fn pieces_clear(
    s: &Segment,
    a: f64,
    b: f64,
    depth: u32,
    clear: &dyn Fn(&[f64], &[f64]) -> bool,
) -> bool {
    let d = s.dim();
    let mut lo = vec![0.0; d];
    let mut hi = vec![0.0; d];
    for k in 0..d {
        lo[k] = super::moving::restricted_hull(s.lower_coeffs(k), a, b).0;
        hi[k] = super::moving::restricted_hull(s.upper_coeffs(k), a, b).1;
    }
    if clear(&lo, &hi) {
        return true;
    }
    if depth >= 12 {
        return false;
    }
    let m = 0.5 * (a + b);
    pieces_clear(s, a, m, depth + 1, clear) && pieces_clear(s, m, b, depth + 1, clear)
}

/// The wall-speed limit `g_min·ū − w̄ − f̄` the input bound allows (docs/design.md
/// §3.3; `f̄` bounds the drift `|A x|_∞` of a linear model over the arena),
/// or `None` without an input bound.
pub fn speed_limit(scenario: &Scenario, agent: &Agent) -> Option<f64> {
    crate::quality::wall_speed_limit(scenario, agent)
}
