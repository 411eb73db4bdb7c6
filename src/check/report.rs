//! UNTRUSTED. `check`'s report: the kernel's verdicts ([`CheckResults`] of
//! [`super::check_proposed`]) with the controller's side conditions
//! ([`super::side`]) beside them, for the commands and certificate issuing.
//! No trusted file names this one.

use super::model::{CheckResults, ObligationResult, Settings, Stats};
use super::problem::Problem;
use super::side::{side_conditions, SideConditions};

/// Everything `check` found.
#[derive(Clone, Debug)]
pub struct CheckReport {
    /// The limits used.
    pub settings: Settings,
    /// One result per obligation, in [`Problem::obligations`] order.
    pub results: Vec<ObligationResult>,
    /// Per agent, in scenario order.
    pub side_conditions: Vec<SideConditions>,
    /// Work done.
    pub stats: Stats,
}

impl CheckReport {
    /// The report of `decided`, the kernel's verdicts on `problem` under
    /// `settings`, with every agent's side conditions.
    pub fn new(problem: &Problem<'_>, settings: &Settings, decided: CheckResults) -> CheckReport {
        let scenario = problem.scenario();
        let side_conditions = scenario
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| side_conditions(a, problem.tube(i), scenario))
            .collect();
        CheckReport {
            settings: settings.clone(),
            results: decided.results,
            side_conditions,
            stats: decided.stats,
        }
    }
}
