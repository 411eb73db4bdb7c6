//! UNTRUSTED. Straight-line tubes for campaigns, tests and benchmarks.
//!
//! The controller does not care about obstacles, so a campaign can be run on
//! any continuous tube. [`straight_line_plan`] gives each agent a tube of
//! constant width (the largest that fits its start and target sets and its
//! `max_width`) whose centre moves from the start centre to the target centre
//! over `[0, t_p]` along a Bernstein polynomial of degree 1–3 (degree 3 has
//! zero slope at both ends), split into equal segments, and then stays put
//! until the horizon. It ignores obstacles and other agents: it is *not* a
//! planner, and its plans are for exercising the controller.
//!
//! Test tooling (`tests/support/`), not part of the shipped library: included
//! with `#[path]` by the tests and examples that need it.

#![allow(dead_code)]

use tubecert::plan::{Plan, PlanError};
use tubecert::scenario::Scenario;
use tubecert::tube::{Segment, Tube};

/// Splits Bernstein coefficients at `τ` into those of `[0, τ]` and `[τ, 1]`
/// (de Casteljau; the shared endpoint is the same `f64` in both).
pub fn split(c: &[f64], tau: f64) -> (Vec<f64>, Vec<f64>) {
    let mut w = c.to_vec();
    let n = w.len();
    let mut left = Vec::with_capacity(n);
    let mut right = vec![0.0; n];
    left.push(w[0]);
    right[n - 1] = w[n - 1];
    for r in 1..n {
        for j in 0..n - r {
            w[j] = (1.0 - tau) * w[j] + tau * w[j + 1];
        }
        left.push(w[0]);
        right[n - 1 - r] = w[n - 1 - r];
    }
    (left, right)
}

/// The centre's coefficients from `a` to `b` in degree `degree` (1..=3).
fn motion(a: f64, b: f64, degree: usize) -> Vec<f64> {
    match degree {
        1 => vec![a, b],
        2 => vec![a, 0.5 * (a + b), b],
        _ => vec![a, a, b, b],
    }
}

/// A plan with one straight-line tube per agent (see the module docs);
/// `degree` in 1..=3, `pieces ≥ 1` segments for the motion.
pub fn straight_line_plan(
    scenario: &Scenario,
    degree: usize,
    pieces: usize,
) -> Result<Plan, PlanError> {
    let pieces = pieces.max(1);
    let degree = degree.clamp(1, 3);
    let mut tubes = Vec::with_capacity(scenario.agents.len());
    for a in &scenario.agents {
        let d = scenario.dimension;
        let (sc, tc) = (a.start.center(), a.target.center());
        let (ss, ts) = (a.start.size(), a.target.size());
        let width: Vec<f64> = (0..d)
            .map(|k| {
                let fit = ss[k].min(ts[k]);
                if a.max_width < fit {
                    a.max_width
                } else {
                    0.98 * fit
                }
            })
            .collect();
        let mut rest: Vec<Vec<f64>> = (0..d).map(|k| motion(sc[k], tc[k], degree)).collect();
        let mut segs = Vec::new();
        let tp = a.deadline;
        let mut t0 = 0.0;
        for i in 0..pieces {
            let remaining = pieces - i;
            let t1 = if remaining == 1 {
                tp
            } else {
                tp * (i + 1) as f64 / pieces as f64
            };
            let mut centre = Vec::with_capacity(d);
            for r in rest.iter_mut() {
                if remaining == 1 {
                    centre.push(r.clone());
                } else {
                    let (l, rr) = split(r, 1.0 / remaining as f64);
                    centre.push(l);
                    *r = rr;
                }
            }
            segs.push(bounds(t0, t1, &centre, &width, i)?);
            t0 = t1;
        }
        if tp < scenario.horizon {
            let hold: Vec<Vec<f64>> = (0..d).map(|k| vec![tc[k]]).collect();
            segs.push(bounds(tp, scenario.horizon, &hold, &width, pieces)?);
        }
        let tube = Tube::new(a.name.clone(), segs)
            .map_err(|e| PlanError::Invalid(issue(e.path, e.message)))?;
        tubes.push(tube);
    }
    Plan::new(
        scenario.name.clone(),
        Some(scenario.canonical_sha256()),
        tubes,
        None,
    )
}

fn bounds(
    t0: f64,
    t1: f64,
    centre: &[Vec<f64>],
    width: &[f64],
    i: usize,
) -> Result<Segment, PlanError> {
    let lower = centre
        .iter()
        .zip(width)
        .map(|(c, w)| c.iter().map(|x| x - 0.5 * w).collect())
        .collect();
    let upper = centre
        .iter()
        .zip(width)
        .map(|(c, w)| c.iter().map(|x| x + 0.5 * w).collect())
        .collect();
    Segment::new(t0, t1, lower, upper)
        .map_err(|e| PlanError::Invalid(issue(format!("segments[{i}].{}", e.path), e.message)))
}

fn issue(path: String, rule: String) -> tubecert::scenario::Issue {
    tubecert::scenario::Issue { path, rule }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_halves_meet_exactly_and_evaluate_like_the_whole() {
        let c = [0.0, 0.0, 3.0, 3.0];
        let (l, r) = split(&c, 0.25);
        assert_eq!(l[3], r[0]);
        for i in 0..=8 {
            let s = i as f64 / 8.0;
            let whole_l = tubecert::poly::eval_f64(&c, 0.25 * s);
            let whole_r = tubecert::poly::eval_f64(&c, 0.25 + 0.75 * s);
            assert!((tubecert::poly::eval_f64(&l, s) - whole_l).abs() < 1e-12);
            assert!((tubecert::poly::eval_f64(&r, s) - whole_r).abs() < 1e-12);
        }
    }

    #[test]
    fn straight_plans_start_in_the_start_set_and_end_in_the_target() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/paper-drones-3d.toml"
        ))
        .unwrap();
        let sc = tubecert::scenario::from_str(&text, tubecert::scenario::Syntax::Toml).unwrap();
        for (deg, pieces) in [(1, 1), (2, 2), (3, 3)] {
            let plan = straight_line_plan(&sc, deg, pieces).unwrap();
            plan.validate_against(&sc).unwrap();
            for a in &sc.agents {
                let tube = plan.tube(&a.name).unwrap();
                let (lo0, hi0) = tube.eval(0.0);
                let (lo1, hi1) = tube.eval(sc.horizon);
                for k in 0..3 {
                    assert!(a.start.lo[k] <= lo0[k] && hi0[k] <= a.start.hi[k]);
                    assert!(a.target.lo[k] <= lo1[k] && hi1[k] <= a.target.hi[k]);
                    assert!(hi0[k] - lo0[k] >= a.min_width);
                }
            }
        }
    }
}
