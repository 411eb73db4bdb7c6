//! Planning (`tubecert plan`, `certify` without `--plan`, `demo`): every
//! agent synthesized independently, then negotiated into a plan.

use std::time::{Duration, Instant};

use crate::negotiate;
use crate::plan::{Negotiation, Plan};
use crate::scenario::Scenario;
use crate::synth::{self, SynthFailure, Synthesis};
use crate::tube::Tube;

/// Each agent's independent synthesis, in scenario order.
pub type Synthesized = Vec<Result<Synthesis, SynthFailure>>;

/// What planning did, step by step (what `tubecert plan` reports).
#[derive(Debug)]
pub struct Planned {
    /// Per agent, in scenario order: its independent synthesis.
    pub synthesized: Synthesized,
    /// Wall time of the independent synthesis of all agents.
    pub synth_time: Duration,
    /// The negotiation log; `None` when negotiation did not run (not asked
    /// for, or synthesis failed for an agent).
    pub negotiation: Option<Negotiation>,
    /// The plan's tubes, one per agent; empty when synthesis failed for an
    /// agent.
    pub tubes: Vec<Tube>,
    /// Wall time of the whole planning.
    pub total: Duration,
}

impl Planned {
    /// Whether synthesis failed for some agent (then there is no plan).
    pub fn synthesis_failed(&self) -> bool {
        self.synthesized.iter().any(|r| r.is_err())
    }
}

/// Synthesizes every agent independently, tells `synthesized` (so a caller
/// can report progress before the negotiation starts), then negotiates with
/// `settings` (skipped when `None`, or when synthesis failed for an agent).
pub fn plan_steps(
    scenario: &Scenario,
    synth_settings: &synth::Settings,
    settings: Option<&negotiate::Settings>,
    synthesized: &mut dyn FnMut(&Synthesized),
) -> Planned {
    plan_steps_with_progress(scenario, synth_settings, settings, synthesized, None)
}

/// [`plan_steps`], telling `progress` how far negotiation got.
pub fn plan_steps_with_progress(
    scenario: &Scenario,
    synth_settings: &synth::Settings,
    settings: Option<&negotiate::Settings>,
    synthesized: &mut dyn FnMut(&Synthesized),
    progress: Option<negotiate::ProgressSink>,
) -> Planned {
    let clock = Instant::now();
    let results = synth::plan_independently(scenario, synth_settings);
    let synth_time = clock.elapsed();
    synthesized(&results);
    let synthesized = results;
    let mut planned = Planned {
        synthesized,
        synth_time,
        negotiation: None,
        tubes: Vec::new(),
        total: synth_time,
    };
    if !planned.synthesis_failed() {
        let tubes: Vec<Tube> = planned
            .synthesized
            .iter()
            .filter_map(|r| r.as_ref().ok().map(|s| s.tube.clone()))
            .collect();
        planned.tubes = match settings {
            None => tubes,
            Some(settings) => {
                let outcome = negotiate::negotiate_with_progress(
                    scenario,
                    tubes,
                    synth_settings,
                    &crate::check::Settings::default(),
                    settings,
                    progress,
                );
                planned.negotiation = Some(outcome.log);
                outcome.tubes
            }
        };
    }
    planned.total = clock.elapsed();
    planned
}

/// The whole `plan` pipeline as a library call: every agent synthesized
/// independently, then negotiated. `Err` lists the agents synthesis failed
/// for; a failed negotiation still gives a plan (its log says why), which the
/// checker will refute.
pub fn plan_scenario(
    scenario: &Scenario,
    synth_settings: &synth::Settings,
    settings: &negotiate::Settings,
) -> Result<Plan, String> {
    let planned = plan_steps(scenario, synth_settings, Some(settings), &mut |_| {});
    let failures: Vec<String> = planned
        .synthesized
        .iter()
        .filter_map(|r| r.as_ref().err().map(|f| f.to_string()))
        .collect();
    if !failures.is_empty() {
        return Err(failures.join("; "));
    }
    Plan::new(
        scenario.name.clone(),
        Some(scenario.canonical_sha256()),
        planned.tubes,
        planned.negotiation,
    )
    .map_err(|e| format!("assembling the plan: {e}"))
}
