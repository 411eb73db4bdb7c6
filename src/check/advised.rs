//! UNTRUSTED. The floating-point advice the commands pass to the kernel, and
//! the entry points that pass it.
//!
//! [`GeometryAdvice`] answers the kernel's [`Advice`] questions with
//! [`crate::geometry`]: separating normals from the axis directions and
//! parry's GJK closest points ([`crate::geometry::separating_normal`]), hull
//! weights from a Clarabel LP ([`crate::geometry::hull_weights_in_box`]).
//! The kernel re-proves each answer, so nothing here is part of the trusted
//! core: no trusted file names this one (`tests/architecture.rs` counts the
//! core without it).

use super::advice::Advice;
use super::model::{CheckError, Obligation, ObligationResult, Settings, Verdict};
use super::problem::Problem;
use super::report::CheckReport;
use super::witness::{verify_verdict_advised, WitnessError};
use super::{check_advised, check_obligation_advised};
use crate::geometry::Points;
use crate::plan::Plan;
use crate::scenario::Scenario;

/// The advice of [`crate::geometry`] (parry's GJK, a Clarabel LP).
#[derive(Debug, Clone, Copy, Default)]
pub struct GeometryAdvice;

impl Advice for GeometryAdvice {
    fn separating_normal(&self, points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
        crate::geometry::separating_normal(points, lo, hi)
    }

    fn hull_weights(&self, points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
        crate::geometry::hull_weights_in_box(points, lo, hi)
    }
}

/// Checks every obligation of a plan against its scenario
/// ([`check_advised`] with [`GeometryAdvice`] and the plan's piece length).
pub fn check(
    scenario: &Scenario,
    plan: &Plan,
    settings: &Settings,
) -> Result<CheckReport, CheckError> {
    let problem = Problem::new(scenario, plan)?;
    check_advised(&problem, settings, problem.max_piece(), &GeometryAdvice)
}

/// [`check`], stopping at `stop_at`: the obligations not decided by then
/// are inconclusive, the time limit named ([`super::check_advised_until`];
/// what `plan --from --time-limit` runs as its final check).
pub fn check_until(
    scenario: &Scenario,
    plan: &Plan,
    settings: &Settings,
    stop_at: std::time::Instant,
) -> Result<CheckReport, CheckError> {
    let problem = Problem::new(scenario, plan)?;
    super::check_advised_until(
        &problem,
        settings,
        problem.max_piece(),
        &GeometryAdvice,
        &|| std::time::Instant::now() >= stop_at,
    )
}

/// [`check`] with the sweep's pieces at most `max_piece` seconds long (what
/// `verify --full` re-derives with, and what the benchmark varies).
pub fn check_with_pieces(
    scenario: &Scenario,
    plan: &Plan,
    settings: &Settings,
    max_piece: f64,
) -> Result<CheckReport, CheckError> {
    check_advised(
        &Problem::new(scenario, plan)?,
        settings,
        max_piece,
        &GeometryAdvice,
    )
}

/// Decides one obligation by branch-and-bound (no broad phase):
/// [`check_obligation_advised`] with [`GeometryAdvice`].
pub fn check_obligation(
    problem: &Problem<'_>,
    ob: &Obligation,
    settings: &Settings,
) -> ObligationResult {
    check_obligation_advised(problem, ob, settings, &GeometryAdvice)
}

/// Re-checks a recorded verdict without search:
/// [`verify_verdict_advised`] with [`GeometryAdvice`].
pub fn verify_verdict(
    problem: &Problem<'_>,
    ob: &Obligation,
    verdict: &Verdict,
) -> Result<(), WitnessError> {
    verify_verdict_advised(problem, ob, verdict, &GeometryAdvice)
}
