//! Planning (`tubecert plan`, `certify` without `--plan`, `demo`): every
//! agent synthesized independently, then negotiated into a plan.

use crate::scenario::Scenario;

/// The whole `plan` pipeline as a library call: every agent synthesized
/// independently, then negotiated. `Err` lists the agents synthesis failed
/// for; a failed negotiation still gives a plan (its log says why), which the
/// checker will refute.
pub fn plan_scenario(
    scenario: &Scenario,
    synth_settings: &crate::synth::Settings,
    settings: &crate::negotiate::Settings,
) -> Result<crate::plan::Plan, String> {
    let results = crate::synth::plan_independently(scenario, synth_settings);
    let mut tubes = Vec::with_capacity(results.len());
    let mut failures = Vec::new();
    for r in results {
        match r {
            Ok(s) => tubes.push(s.tube),
            Err(f) => failures.push(f.to_string()),
        }
    }
    if !failures.is_empty() {
        return Err(failures.join("; "));
    }
    let outcome = crate::negotiate::negotiate_with_tubecert(
        scenario,
        tubes,
        synth_settings,
        &crate::check::Settings::default(),
        settings,
    );
    crate::plan::Plan::new(
        scenario.name.clone(),
        Some(scenario.canonical_sha256()),
        outcome.tubes,
        Some(outcome.log),
    )
    .map_err(|e| format!("assembling the plan: {e}"))
}
