//! UNTRUSTED. Side conditions (docs/design.md §3.3), reported next to the
//! obligations; they do not change the verdict of any obligation. They are
//! the controller's necessary conditions, not safety claims
//! (proofs/soundness.md §6, §8), so they are outside the trusted core:
//! `check`'s report ([`super::CheckReport`]) adds them beside the kernel's
//! verdicts, and `verify` recomputes a certificate's with them in its
//! evidence checks (`cert::evidence`). They are still computed in interval
//! arithmetic where the formula allows.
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

pub use super::model::Status;
pub use super::summary::worst;
use serde::Serialize;

use crate::interval::Interval;
use crate::scenario::{Agent, Dynamics, Scenario};
use crate::tube::Tube;

/// The input-bound necessary condition `g_min·ū ≥ f̄ + w̄ + v_wall`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputCondition {
    /// `g_min`.
    pub gain_min: f64,
    /// `ū`.
    pub input_bound: f64,
    /// Upper bound of the drift `f̄`.
    #[serde(with = "crate::nonfinite::one")]
    pub drift: f64,
    /// `w̄`.
    pub disturbance: f64,
    /// Lower bound of `g_min·ū`.
    #[serde(with = "crate::nonfinite::one")]
    pub available: f64,
    /// Upper bound of `f̄ + w̄ + v_wall`.
    #[serde(with = "crate::nonfinite::one")]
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
    #[serde(with = "crate::nonfinite::one")]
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
    #[serde(with = "crate::nonfinite::one")]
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
        // The drift bound overflows to +∞ for a huge `A` or arena: then the
        // needed side is unbounded above (never a panic).
        let f = drift_bound(agent, scenario);
        let up = |x: f64| Interval::try_point(x).unwrap_or(Interval::ENTIRE);
        let avail = Interval::try_point(gmin)? * up(u);
        let need = up(f) + up(agent.disturbance) + up(v);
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
        let w = Interval::try_point(agent.min_width)?;
        let den = Interval::point(8.0)
            * Interval::try_point(gmax)?
            * Interval::try_point(agent.controller.gain)?;
        let limit = w.sqr().checked_div(den)?;
        let status = if h < limit.lo() {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tube::Segment;

    fn tube(lo: Vec<f64>, hi: Vec<f64>, t1: f64) -> Tube {
        let s = Segment::new(0.0, t1, vec![lo, vec![0.0]], vec![hi, vec![1.0]]).unwrap();
        Tube::new("a", vec![s]).unwrap()
    }

    #[test]
    fn wall_speed_of_a_linear_tube_is_its_slope_rounded_up() {
        // x bounds move 10 m in 20 s: 0.5 m/s
        let v = wall_speed(&tube(vec![0.0, 10.0], vec![1.0, 11.0], 20.0));
        assert!((0.5..0.5 + 1e-12).contains(&v), "{v}");
        // a cubic with interior control points: the bound is the largest coefficient slope
        let v = wall_speed(&tube(
            vec![0.0, 3.0, -3.0, 0.0],
            vec![1.0, 4.0, -2.0, 1.0],
            3.0,
        ));
        // τ-derivative coefficients 3·(3, −6, 3) = (9, −18, 9); divided by 3 s: 6 m/s
        assert!((6.0..6.0 + 1e-12).contains(&v), "{v}");
    }

    /// The side conditions of one agent (`dynamics`, and `extra` lines)
    /// whose tube's walls move at 0.5 m/s.
    fn conditions(extra: &str, dynamics: &str) -> SideConditions {
        let text = include_str!("../../tests/fixtures/side-one-agent.toml")
            .replace("{dynamics}", dynamics)
            .replace("{extra}", extra);
        let s = crate::scenario::from_str(&text, crate::scenario::Syntax::Toml).unwrap();
        side_conditions(
            &s.agents[0],
            &tube(vec![0.0, 10.0], vec![1.0, 11.0], 20.0),
            &s,
        )
    }

    #[test]
    fn input_bound_condition_holds_and_fails() {
        let si = "{ model = \"single_integrator\", gain_min = 0.8, gain_max = 1.2 }";
        // 0.8 · 1.0 ≥ 0 + 0.1 + 0.5
        let c = conditions("input_bound = 1.0", si);
        assert_eq!(c.input.as_ref().unwrap().status, Status::Holds);
        // 0.8 · 0.5 < 0.6
        let c = conditions("input_bound = 0.5", si);
        assert_eq!(c.input.as_ref().unwrap().status, Status::Fails);
        assert!(c.sampling.is_none());
        // linear drift: A = diag(1, 0) over the arena x ∈ [-2, 20] gives f̄ = 20
        let lin =
            "{ model = \"linear\", a = [[1.0, 0.0], [0.0, 0.0]], b = [[1.0, 0.0], [0.0, 1.0]] }";
        let c = conditions("input_bound = 10.0", lin);
        let i = c.input.unwrap();
        assert!(i.drift >= 20.0 && i.drift < 20.0 + 1e-12);
        assert_eq!(i.status, Status::Fails);
    }

    #[test]
    fn a_huge_drift_bound_is_unbounded_not_a_panic() {
        // A = 1e308 (all entries) over an arena of size 20 overflows the drift bound.
        let lin = "{ model = \"linear\", a = [[1e308, 1e308], [1e308, 1e308]], b = [[1.0, 0.0], [0.0, 1.0]] }";
        let c = conditions("input_bound = 10.0", lin);
        let i = c.input.clone().unwrap();
        assert_eq!(i.drift, f64::INFINITY);
        assert_eq!(i.needed, f64::INFINITY);
        assert_ne!(i.status, Status::Holds);
        // Written with "+inf", never null, and read back by the same rule.
        let j = serde_json::to_value(&c).unwrap();
        assert_eq!(j["input"]["drift"], "+inf");
        assert!(!j.to_string().contains("null"));
    }

    #[test]
    fn sampling_hint_compares_with_w_min_squared_over_8_g_max_kappa() {
        let si = "{ model = \"single_integrator\", gain_min = 0.8, gain_max = 1.25 }";
        // limit = 0.04 / (8 · 1.25 · 2) = 0.002
        let c = conditions("sample_period = 0.001", si).sampling.unwrap();
        assert_eq!(c.status, Status::Holds);
        assert!((c.limit - 0.002).abs() < 1e-12);
        let c = conditions("sample_period = 0.01", si).sampling.unwrap();
        assert_eq!(c.status, Status::Fails);
    }
}
