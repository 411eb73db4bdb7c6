//! UNTRUSTED. The witness checkers the commands pass to `verify`: the trusted
//! ones of [`obligations`](super::obligations) with the geometry's advice
//! ([`GeometryAdvice`]), whose answers the kernel re-proves. No trusted file
//! names this one.

use super::model::ObligationRecord;
use super::obligations::{AdvisedWitnessChecker, FullRecheckAdvised};
use super::verify::{Rejection, WitnessChecker, WitnessOutcome};
use crate::check::{GeometryAdvice, Settings};
use crate::plan::Plan;
use crate::scenario::Scenario;

/// The witness checker of `tubecert verify`: the trusted checker, no search.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrustedWitnessChecker;

impl WitnessChecker for TrustedWitnessChecker {
    fn recheck(
        &self,
        scenario: &Scenario,
        plan: &Plan,
        obligations: &[ObligationRecord],
    ) -> Result<WitnessOutcome, Rejection> {
        let advice = &GeometryAdvice;
        AdvisedWitnessChecker { advice }.recheck(scenario, plan, obligations)
    }
}

/// `verify --full`: the witness re-check, then the whole check re-derived
/// from scratch (with the certificate's recorded checker settings), which
/// must reach the same verdict for every obligation.
#[derive(Debug, Clone)]
pub struct FullRecheck {
    /// The checker settings to re-derive with.
    pub settings: Settings,
}

impl WitnessChecker for FullRecheck {
    fn recheck(
        &self,
        scenario: &Scenario,
        plan: &Plan,
        obligations: &[ObligationRecord],
    ) -> Result<WitnessOutcome, Rejection> {
        let full = FullRecheckAdvised {
            settings: self.settings.clone(),
            advice: &GeometryAdvice,
        };
        full.recheck(scenario, plan, obligations)
    }
}
