//! UNTRUSTED plan-quality figures (docs/formats.md §6): per agent the
//! arrival time and a lower bound of it; for the team the sum of arrival
//! times (SoA), the makespan, and SoA against the sum of the lower bounds.
//!
//! - **Arrival** `t_a`: the first time after which the tube stays inside its
//!   target, `inf {t : R(s) ⊆ T for every s ∈ [t, H]}`. Reported as an
//!   *upper bound* proved with the interval kernel: segments are scanned
//!   from the horizon backwards; a segment whose Bernstein coefficients all
//!   lie in `T` is inside it for its whole interval (hull property); the
//!   first one that is not is bisected (de Casteljau restriction in interval
//!   arithmetic, [`crate::poly::Bernstein::restrict`]) from its end towards
//!   its start until the pieces are shorter than [`RESOLUTION`] seconds, and
//!   the arrival is the start of the proved suffix. So `R(s) ⊆ T` holds for
//!   every `s` from the reported arrival on (the true arrival is no later),
//!   and near a clean entry the figure is within about [`RESOLUTION`] of the
//!   true one. A tube that is not inside its target at the horizon has no
//!   arrival (`None`).
//! - **Lower bound** `LB`: the distance between the centres of the start set
//!   and the target set in the max norm, divided by the wall-speed limit
//!   `v = g_min·ū − f̄ − w̄` (the largest wall speed the input-bound side
//!   condition allows). The condition bounds each coordinate's wall speed,
//!   so a tube's centre moves at most `v` per coordinate: the max norm is the
//!   one this speed limits (a Euclidean figure would not bound a diagonal
//!   move, which the model lets run `√d` times faster). `LB` is the
//!   arrival of a centre flown straight from start centre to target centre
//!   at `v`; a tube that starts and ends off-centre in its sets can beat it
//!   by at most half the extents of the two sets less the minimum width,
//!   over `v`. Without an input bound the model limits no speed: there is
//!   no lower bound (`None`), and no ratio.
//! - **SoA** `Σ t_a`, **makespan** `max t_a` (both `None` when some agent has
//!   no arrival), **SoA / LB** = `Σ t_a / Σ LB` (`None` unless every agent
//!   has both and `Σ LB > 0`), and the same for the makespan against
//!   `max LB`.
//!
//! Nothing here is a safety claim: the figures describe a plan's quality;
//! `check` proves its obligations (its `reach-stay` obligation is the
//! deadline, a latest time, not the arrival).

use rayon::prelude::*;
use serde::Serialize;

use crate::interval::Interval;
use crate::plan::Plan;
use crate::poly::Bernstein;
use crate::scenario::{Agent, Dynamics, Scenario};
use crate::tube::{Segment, Tube};

/// Bisection resolution of an arrival (seconds): a segment is bisected
/// until its pieces are shorter than this.
pub const RESOLUTION: f64 = 1e-3;

/// Deepest bisection of one segment (a segment of a 10⁹ s horizon still
/// reaches pieces of about [`RESOLUTION`]).
const MAX_DEPTH: u32 = 40;

/// The figures of one agent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentQuality {
    /// The agent.
    pub agent: String,
    /// Upper bound of the arrival time (s); `None` when the tube is not
    /// inside its target at the horizon.
    pub arrival: Option<f64>,
    /// Lower bound of the arrival (s); `None` without an input bound.
    pub lower_bound: Option<f64>,
    /// The agent's deadline (the latest arrival the scenario allows).
    pub deadline: f64,
}

/// The figures of a plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Quality {
    /// Per agent, in plan order.
    pub agents: Vec<AgentQuality>,
    /// Sum of arrival times (s).
    pub sum_of_arrivals: Option<f64>,
    /// Latest arrival (s).
    pub makespan: Option<f64>,
    /// Sum of the lower bounds (s).
    pub lower_bound_sum: Option<f64>,
    /// Largest lower bound (s).
    pub lower_bound_max: Option<f64>,
    /// `sum_of_arrivals / lower_bound_sum`.
    pub soa_over_lb: Option<f64>,
    /// `makespan / lower_bound_max`.
    pub makespan_over_lb: Option<f64>,
    /// [`RESOLUTION`] (s).
    pub resolution: f64,
}

impl Quality {
    /// The figures of `plan` for `scenario` (tubes matched to agents by
    /// name; a tube of an agent the scenario does not have is skipped).
    pub fn of(scenario: &Scenario, plan: &Plan) -> Quality {
        // by name through a map: a scan per tube is quadratic in the team
        let by_name: std::collections::HashMap<&str, &Agent> = scenario
            .agents
            .iter()
            .map(|a| (a.name.as_str(), a))
            .collect();
        let pairs: Vec<(&Agent, &Tube)> = plan
            .tubes
            .iter()
            .filter_map(|t| by_name.get(t.agent()).map(|a| (*a, t)))
            .collect();
        Quality::of_tubes(scenario, &pairs)
    }

    /// The figures of the given agents' tubes.
    pub fn of_tubes(scenario: &Scenario, tubes: &[(&Agent, &Tube)]) -> Quality {
        // agents in parallel, collected in their order
        let agents: Vec<AgentQuality> = tubes
            .par_iter()
            .map(|(a, t)| AgentQuality {
                agent: a.name.clone(),
                arrival: arrival(t, &a.target),
                lower_bound: lower_bound(scenario, a),
                deadline: a.deadline,
            })
            .collect();
        let all = |f: fn(&AgentQuality) -> Option<f64>| -> Option<Vec<f64>> {
            agents.iter().map(f).collect()
        };
        let arrivals = all(|a| a.arrival).filter(|v| !v.is_empty());
        let bounds = all(|a| a.lower_bound).filter(|v| !v.is_empty());
        let sum = |v: &Vec<f64>| v.iter().sum::<f64>();
        let max = |v: &Vec<f64>| v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let sum_of_arrivals = arrivals.as_ref().map(sum);
        let makespan = arrivals.as_ref().map(max);
        let lower_bound_sum = bounds.as_ref().map(sum);
        let lower_bound_max = bounds.as_ref().map(max);
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) if b > 0.0 => Some(a / b),
            _ => None,
        };
        Quality {
            soa_over_lb: ratio(sum_of_arrivals, lower_bound_sum),
            makespan_over_lb: ratio(makespan, lower_bound_max),
            agents,
            sum_of_arrivals,
            makespan,
            lower_bound_sum,
            lower_bound_max,
            resolution: RESOLUTION,
        }
    }

    /// One line for the human output of `plan` and `check`.
    pub fn summary_line(&self) -> String {
        let s = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.2} s"));
        let r = |x: Option<f64>| x.map_or("n/a".to_string(), |x| format!("{x:.3}"));
        format!(
            "quality: sum of arrivals {}, makespan {}, lower bound {} (SoA/LB {}, makespan/LB {})",
            s(self.sum_of_arrivals),
            s(self.makespan),
            s(self.lower_bound_sum),
            r(self.soa_over_lb),
            r(self.makespan_over_lb)
        )
    }
}

/// The wall-speed limit `g_min·ū − f̄ − w̄` of an agent (floating point:
/// a figure, not a proof); `None` without an input bound.
pub fn wall_speed_limit(scenario: &Scenario, agent: &Agent) -> Option<f64> {
    let u = agent.input_bound?;
    let (gmin, _) = agent.dynamics.gain_bounds();
    let drift = match &agent.dynamics {
        // |A x|_∞ over the arena, as the side condition bounds it.
        Dynamics::Linear { a, .. } => a
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .map(|(j, x)| {
                        x.abs() * scenario.arena.lo[j].abs().max(scenario.arena.hi[j].abs())
                    })
                    .sum::<f64>()
            })
            .fold(0.0, f64::max),
        _ => 0.0,
    };
    Some(gmin * u - agent.disturbance - drift)
}

/// The agent's lower bound (see the module doc); `None` without an input
/// bound or when the bound leaves no wall speed.
pub fn lower_bound(scenario: &Scenario, agent: &Agent) -> Option<f64> {
    let v = wall_speed_limit(scenario, agent).filter(|v| *v > 0.0)?;
    Some(centre_distance(agent) / v)
}

/// Distance between the centres of the start and target sets, max norm.
pub fn centre_distance(agent: &Agent) -> f64 {
    let (s, t) = (agent.start.center(), agent.target.center());
    s.iter()
        .zip(&t)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The target as intervals per dimension.
fn target_intervals(target: &crate::scenario::Aabb) -> Vec<Interval> {
    target
        .lo
        .iter()
        .zip(&target.hi)
        .map(|(&lo, &hi)| Interval::new(lo, hi).unwrap_or(Interval::ENTIRE))
        .collect()
}

/// Upper bound of the arrival of `tube` in `target` (see the module doc).
pub fn arrival(tube: &Tube, target: &crate::scenario::Aabb) -> Option<f64> {
    let t = target_intervals(target);
    let segs = tube.segments();
    for (i, s) in segs.iter().enumerate().rev() {
        let lower: Vec<Bernstein> = (0..s.dim()).map(|k| s.lower(k)).collect();
        let upper: Vec<Bernstein> = (0..s.dim()).map(|k| s.upper(k)).collect();
        let inside = |a: f64, b: f64| piece_inside(&lower, &upper, &t, a, b);
        if inside(0.0, 1.0) {
            continue;
        }
        let tau = proved_suffix(&inside, 0.0, 1.0, s, 0);
        if tau >= 1.0 {
            // Not even the segment's end is proved inside.
            return (i + 1 < segs.len()).then(|| segs[i + 1].t0());
        }
        return Some(time_up(s, tau));
    }
    Some(0.0)
}

/// `R(τ) ⊆ T` proved for every `τ ∈ [a, b]` of the segment.
fn piece_inside(lower: &[Bernstein], upper: &[Bernstein], t: &[Interval], a: f64, b: f64) -> bool {
    let (a, b) = (Interval::point(a), Interval::point(b));
    lower.iter().zip(upper).zip(t).all(|((l, u), t)| {
        let (l, u) = if (a.lo(), b.lo()) == (0.0, 1.0) {
            (l.range(), u.range())
        } else {
            (l.restrict(a, b).range(), u.restrict(a, b).range())
        };
        l.lo() >= t.lo() && u.hi() <= t.hi()
    })
}

/// The smallest `τ ∈ [a, b]` such that `[τ, b]` is proved inside (`b` if
/// none): bisection from the end, each half tried whole first.
fn proved_suffix(
    inside: &dyn Fn(f64, f64) -> bool,
    a: f64,
    b: f64,
    s: &Segment,
    depth: u32,
) -> f64 {
    if inside(a, b) {
        return a;
    }
    let short = (b - a) * (s.t1() - s.t0()) < RESOLUTION;
    if short || depth >= MAX_DEPTH {
        return b;
    }
    let m = 0.5 * (a + b);
    let r = proved_suffix(inside, m, b, s, depth + 1);
    if r > m {
        return r;
    }
    proved_suffix(inside, a, m, s, depth + 1)
}

/// `t0 + τ (t1 − t0)` rounded up (an upper bound stays one).
fn time_up(s: &Segment, tau: f64) -> f64 {
    let t = Interval::point(s.t0()) + Interval::point(tau) * s.length();
    t.hi().min(s.t1())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{from_str, Aabb, Syntax};

    fn seg(t0: f64, t1: f64, lo: Vec<Vec<f64>>, hi: Vec<Vec<f64>>) -> Segment {
        Segment::new(t0, t1, lo, hi).unwrap()
    }

    fn target() -> Aabb {
        Aabb {
            lo: vec![9.0, 0.0],
            hi: vec![10.0, 1.0],
        }
    }

    /// A tube of width 0.2 moving at 1 m/s along x from [0, 0.2] at t = 0:
    /// its lower wall reaches x = 9 at t = 9 s, its upper wall stays below
    /// 10 until t = 9.8 s (the segment ends at t = 9.5 s, then it holds).
    fn straight() -> Tube {
        Tube::new(
            "a",
            vec![
                seg(
                    0.0,
                    9.5,
                    vec![vec![0.0, 9.5], vec![0.4, 0.4]],
                    vec![vec![0.2, 9.7], vec![0.6, 0.6]],
                ),
                seg(
                    9.5,
                    20.0,
                    vec![vec![9.5], vec![0.4]],
                    vec![vec![9.7], vec![0.6]],
                ),
            ],
        )
        .unwrap()
    }

    #[test]
    fn a_straight_tube_arrives_when_its_back_wall_enters_the_target() {
        let a = arrival(&straight(), &target()).unwrap();
        assert!(a >= 9.0, "an upper bound: {a}");
        assert!(a <= 9.0 + 2.0 * RESOLUTION, "within the resolution: {a}");
    }

    /// A tube at rest in the box `[lo, hi]` on `[0, 5]`.
    fn resting(lo: [f64; 2], hi: [f64; 2]) -> Tube {
        let (lo, hi) = (lo.map(|x| vec![x]).to_vec(), hi.map(|x| vec![x]).to_vec());
        Tube::new("a", vec![seg(0.0, 5.0, lo, hi)]).unwrap()
    }

    #[test]
    fn a_tube_inside_from_the_start_arrives_at_zero_and_one_outside_never() {
        let inside = resting([9.2, 0.2], [9.8, 0.8]);
        assert_eq!(arrival(&inside, &target()), Some(0.0));
        let outside = resting([1.0, 0.2], [1.5, 0.8]);
        assert_eq!(arrival(&outside, &target()), None);
    }

    #[test]
    fn a_tube_that_leaves_and_comes_back_arrives_at_its_last_entry() {
        // Inside on [0, 2], out to x = 8 on [2, 4] (linear out and back in
        // degree 2: x(τ) = 9.2 - 4.8 τ (1 - τ)... lowest at τ = 0.5), then in.
        let t = Tube::new(
            "a",
            vec![
                seg(
                    0.0,
                    2.0,
                    vec![vec![9.2], vec![0.2]],
                    vec![vec![9.8], vec![0.8]],
                ),
                seg(
                    2.0,
                    4.0,
                    vec![vec![9.2, 6.8, 9.2], vec![0.2, 0.2, 0.2]],
                    vec![vec![9.8, 7.4, 9.8], vec![0.8, 0.8, 0.8]],
                ),
                seg(
                    4.0,
                    6.0,
                    vec![vec![9.2], vec![0.2]],
                    vec![vec![9.8], vec![0.8]],
                ),
            ],
        )
        .unwrap();
        // γ_L(τ) = 9.2 − 4.8 τ (1 − τ) is ≥ 9 where τ (1 − τ) ≤ 1/24, i.e.
        // τ ≥ (1 + sqrt(1 − 1/6)) / 2 on the way back in.
        let tau = (1.0 + (1.0f64 - 1.0 / 6.0).sqrt()) / 2.0;
        let exact = 2.0 + 2.0 * tau;
        let a = arrival(&t, &target()).unwrap();
        assert!(
            a >= exact - 1e-12 && a <= exact + 2.0 * RESOLUTION,
            "{a} vs {exact}"
        );
    }

    /// One agent crossing the arena, with `input_bound` (a line of its
    /// `[defaults]`, or nothing).
    fn scenario(input_bound: &str) -> Scenario {
        let text = include_str!("../tests/fixtures/quality-one-agent.toml");
        from_str(&text.replace("{input_bound}", input_bound), Syntax::Toml).unwrap()
    }

    #[test]
    fn the_lower_bound_is_the_centre_distance_over_the_wall_speed_limit() {
        // v = 0.8 * 1.5 - 0.2 = 1.0; centres 0.1 and 9.5 apart in x.
        let s = scenario("input_bound = 1.5");
        let lb = lower_bound(&s, &s.agents[0]).unwrap();
        assert!((lb - 9.4).abs() < 1e-12, "{lb}");
        let plan = Plan::new("q".to_string(), None, vec![straight()], None).unwrap();
        let q = Quality::of(&s, &plan);
        let a = q.agents[0].arrival.unwrap();
        assert_eq!(q.sum_of_arrivals, Some(a));
        assert_eq!(q.makespan, Some(a));
        assert!((q.soa_over_lb.unwrap() - a / 9.4).abs() < 1e-12);
        assert!(
            q.summary_line().contains("SoA/LB 0.9"),
            "{}",
            q.summary_line()
        );
    }

    #[test]
    fn without_an_input_bound_there_is_no_lower_bound_and_no_ratio() {
        let s = scenario("");
        assert_eq!(lower_bound(&s, &s.agents[0]), None);
        let plan = Plan::new("q".to_string(), None, vec![straight()], None).unwrap();
        let q = Quality::of(&s, &plan);
        assert!(q.sum_of_arrivals.is_some());
        assert_eq!((q.lower_bound_sum, q.soa_over_lb), (None, None));
        assert!(q.summary_line().contains("SoA/LB n/a"));
    }
}
