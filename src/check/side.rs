//! Side conditions (DESIGN §3.3), reported next to the obligations; they do
//! not change the verdict.
//!
//! - `wall_speed`: a rigorous upper bound of `sup |dγ/dt|` over all bounds of
//!   the tube, from the Bernstein coefficients of the τ-derivative divided by
//!   the segment length in interval arithmetic (hull property).
//! - `input`: the necessary condition `g_min·ū ≥ f̄ + w̄ + v_wall` when an
//!   input bound ū is given; `f̄ = 0` for `single_integrator` and `omni`, and
//!   `f̄ ≥ sup |A x|_∞` over the arena for `linear` (interval arithmetic). The
//!   gains come from `Dynamics::gain_bounds()`, which is plain floating point
//!   (eigenvalues, cosines): the status is reliable up to that rounding.
//! - `sampling`: the hint `h < w_min² / (8·g_max·κ)` when a sample period h is
//!   given, with `w_min` the scenario's minimum width.

use serde::Serialize;

use crate::interval::Interval;
use crate::scenario::{Agent, Dynamics, Scenario};
use crate::tube::Tube;

/// Outcome of a side condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Holds (the lower bound of the left side ≥ the upper bound of the right).
    Holds,
    /// Fails for certain.
    Fails,
    /// The enclosures overlap.
    Undecided,
}

/// The input-bound necessary condition `g_min·ū ≥ f̄ + w̄ + v_wall`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputCondition {
    /// `g_min`.
    pub gain_min: f64,
    /// `ū`.
    pub input_bound: f64,
    /// Upper bound of the drift `f̄`.
    pub drift: f64,
    /// `w̄`.
    pub disturbance: f64,
    /// Lower bound of `g_min·ū`.
    pub available: f64,
    /// Upper bound of `f̄ + w̄ + v_wall`.
    pub needed: f64,
    /// Outcome.
    pub status: Status,
}

/// The sampled-data hint `h < w_min² / (8·g_max·κ)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SamplingCondition {
    /// `h`.
    pub sample_period: f64,
    /// Enclosure bound of `w_min² / (8·g_max·κ)` (its lower end).
    pub limit: f64,
    /// Outcome.
    pub status: Status,
}

/// Side conditions of one agent.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SideConditions {
    /// The agent.
    pub agent: String,
    /// Upper bound of the wall speed `sup |dγ/dt|` (m/s); `+∞` if a segment is
    /// too short to divide by.
    pub wall_speed: f64,
    /// With an input bound.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input: Option<InputCondition>,
    /// With a sample period.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sampling: Option<SamplingCondition>,
}

/// Rigorous upper bound of `sup_t |dγ/dt|` over every bound of the tube.
pub fn wall_speed(tube: &Tube) -> f64 {
    let mut v: f64 = 0.0;
    for s in tube.segments() {
        let len = s.length();
        for k in 0..s.dim() {
            for p in [s.lower(k), s.upper(k)] {
                for c in p.derivative().coeffs() {
                    // dγ/dt = (dγ/dτ) / (t1 − t0): the quotient of enclosures encloses it
                    match c.checked_div(len) {
                        Some(q) => v = v.max(q.abs().hi()),
                        None => return f64::INFINITY,
                    }
                }
            }
        }
    }
    v
}

fn compare(lhs: Interval, rhs: Interval) -> Status {
    if lhs.lo() >= rhs.hi() {
        Status::Holds
    } else if lhs.hi() < rhs.lo() {
        Status::Fails
    } else {
        Status::Undecided
    }
}

/// Upper bound of `sup_{x ∈ X} |A x|_∞` for `linear` dynamics; 0 otherwise.
fn drift_bound(agent: &Agent, scenario: &Scenario) -> f64 {
    let Dynamics::Linear { a, .. } = &agent.dynamics else {
        return 0.0;
    };
    let x = scenario.arena.to_ibox();
    let mut m: f64 = 0.0;
    for row in a {
        let mut s = Interval::ZERO;
        for (j, &aij) in row.iter().enumerate() {
            // a_ij · X_j over the arena interval, sums rounded outward
            s += Interval::point(aij) * x.get(j);
        }
        m = m.max(s.abs().hi());
    }
    m
}

/// The side conditions of one agent.
pub fn side_conditions(agent: &Agent, tube: &Tube, scenario: &Scenario) -> SideConditions {
    let v = wall_speed(tube);
    let (gmin, gmax) = agent.dynamics.gain_bounds();
    let input = agent.input_bound.and_then(|u| {
        let f = drift_bound(agent, scenario);
        let avail = Interval::try_point(gmin)? * Interval::point(u);
        let need = Interval::point(f)
            + Interval::point(agent.disturbance)
            + Interval::try_point(v).unwrap_or(Interval::ENTIRE);
        Some(InputCondition {
            gain_min: gmin,
            input_bound: u,
            drift: f,
            disturbance: agent.disturbance,
            available: avail.lo(),
            needed: need.hi(),
            status: compare(avail, need),
        })
    });
    let sampling = agent.sample_period.and_then(|h| {
        let w = Interval::point(agent.min_width);
        let den = Interval::point(8.0)
            * Interval::try_point(gmax)?
            * Interval::point(agent.controller.gain);
        let limit = w.sqr().checked_div(den)?;
        let status = if Interval::point(h).hi() < limit.lo() {
            Status::Holds
        } else if h >= limit.hi() {
            Status::Fails
        } else {
            Status::Undecided
        };
        Some(SamplingCondition {
            sample_period: h,
            limit: limit.lo(),
            status,
        })
    });
    SideConditions {
        agent: agent.name.clone(),
        wall_speed: v,
        input,
        sampling,
    }
}
