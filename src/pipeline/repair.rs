//! Repair (`tubecert plan S --from PLAN.json`): the given plan is checked,
//! the agents of every obligation that is not certified (refuted or
//! inconclusive: pairs, windows, clearances, start, reach-stay, …) and the
//! agents without a tube are planned again around the tubes of all the
//! others, which are kept byte for byte ([`crate::negotiate::repair`]); the
//! result is checked again. The repaired plan's negotiation log records
//! who was kept and who was planned again ([`RepairRecord`]), so the
//! certificate and its report carry it.
//!
//! A plan already certified comes back unchanged. A plan of another
//! scenario (another hash, horizon, dimension, scenario name or agents) is
//! refused naming the field.

use crate::check::{self, CheckReport, Overall, Verdict};
use crate::negotiate::{self, repair::Repaired};
use crate::plan::{Negotiation, Plan, PlanError, RepairRecord};
use crate::scenario::Scenario;
use crate::synth;
use crate::tube::{Segment, Tube};

/// What repair did.
#[derive(Debug)]
pub struct Repair {
    /// The repaired plan (the given one, unchanged, when it was certified).
    pub plan: Plan,
    /// The obligations of the given plan that were not certified (ids).
    pub doubted: Vec<String>,
    /// Agents that had no tube in the given plan.
    pub missing: Vec<String>,
    /// Who was kept and who was planned again; `None` when nothing was.
    pub repaired: Option<Repaired>,
    /// The check of the result.
    pub after: CheckReport,
}

impl Repair {
    /// Agent names of `idx` (scenario order).
    pub fn names(scenario: &Scenario, idx: &[usize]) -> Vec<String> {
        idx.iter()
            .map(|&i| scenario.agents[i].name.clone())
            .collect()
    }

    /// The kept agents' names (every agent when nothing was re-planned).
    pub fn kept(&self, scenario: &Scenario) -> Vec<String> {
        match &self.repaired {
            Some(r) => Self::names(scenario, &r.kept),
            None => scenario.agents.iter().map(|a| a.name.clone()).collect(),
        }
    }

    /// The re-planned agents' names.
    pub fn replanned(&self, scenario: &Scenario) -> Vec<String> {
        self.repaired
            .as_ref()
            .map_or_else(Vec::new, |r| Self::names(scenario, &r.replanned))
    }

    /// The re-planned agents that were not asked for (kept agents in the
    /// way, or everyone when the ordinary negotiation ran).
    pub fn widened(&self, scenario: &Scenario) -> Vec<String> {
        self.repaired
            .as_ref()
            .map_or_else(Vec::new, |r| Self::names(scenario, &r.widened))
    }
}

fn invalid(path: &str, rule: String) -> PlanError {
    PlanError::Invalid(crate::scenario::Issue {
        path: path.into(),
        rule,
    })
}

/// A tube that is only the start set over the whole horizon: the stand-in
/// for an agent the given plan has no tube for (it is planned again).
fn stand_in(scenario: &Scenario, i: usize) -> Result<Tube, PlanError> {
    let a = &scenario.agents[i];
    let lower = a.start.lo.iter().map(|&x| vec![x]).collect();
    let upper = a.start.hi.iter().map(|&x| vec![x]).collect();
    Segment::new(0.0, scenario.horizon, lower, upper)
        .and_then(|s| Tube::new(a.name.clone(), vec![s]))
        .map_err(|e| invalid("tubes", format!("agent {:?}: {}", a.name, e.message)))
}

/// The given plan's tubes in scenario order, with stand-ins for the agents
/// it has none for (their names in the second part); `Err` when the plan
/// belongs to another scenario (the field named).
pub fn tubes_for(scenario: &Scenario, given: &Plan) -> Result<(Vec<Tube>, Vec<usize>), PlanError> {
    if given.scenario != scenario.name {
        return Err(invalid(
            "scenario",
            format!(
                "plan is for scenario {:?}, not {:?}",
                given.scenario, scenario.name
            ),
        ));
    }
    let mut tubes = Vec::with_capacity(scenario.agents.len());
    let mut missing = Vec::new();
    for (i, a) in scenario.agents.iter().enumerate() {
        match given.tube(&a.name) {
            Some(t) => tubes.push(t.clone()),
            None => {
                tubes.push(stand_in(scenario, i)?);
                missing.push(i);
            }
        }
    }
    // Hash, horizon, dimensions and names, as `check` validates them.
    let full = Plan {
        tubes: tubes.clone(),
        ..given.clone()
    };
    full.validate_against(scenario)?;
    for (k, t) in given.tubes.iter().enumerate() {
        if !scenario.agents.iter().any(|a| a.name == t.agent()) {
            return Err(invalid(
                &format!("tubes[{k}].agent"),
                format!("no agent {:?} in the scenario", t.agent()),
            ));
        }
    }
    Ok((tubes, missing))
}

/// Repairs `given` for `scenario` (see the module doc): `Err` when it is a
/// plan of another scenario, or the check cannot run on it.
pub fn repair_plan(
    scenario: &Scenario,
    given: &Plan,
    synth_settings: &synth::Settings,
    settings: &negotiate::Settings,
    progress: Option<negotiate::ProgressSink>,
) -> Result<Repair, PlanError> {
    let (tubes, missing) = tubes_for(scenario, given)?;
    let check_settings = check::Settings::default();
    let full = Plan {
        tubes: tubes.clone(),
        ..given.clone()
    };
    let before = check::check(scenario, &full, &check_settings)
        .map_err(|e| invalid("", format!("cannot be checked: {e}")))?;
    let index: std::collections::HashMap<&str, usize> = scenario
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| (a.name.as_str(), i))
        .collect();
    let mut replan: Vec<usize> = missing.clone();
    let mut doubted = Vec::new();
    for r in &before.results {
        if matches!(r.verdict, Verdict::Certified(_)) {
            continue;
        }
        doubted.push(r.obligation.id.clone());
        if r.obligation.agents.is_empty() {
            // A bulk obligation not certified names nobody: everyone.
            replan.extend(0..scenario.agents.len());
        }
        replan.extend(
            r.obligation
                .agents
                .iter()
                .filter_map(|n| index.get(n.as_str())),
        );
    }
    replan.sort_unstable();
    replan.dedup();
    if replan.is_empty() && before.overall() == Overall::Certified {
        return Ok(Repair {
            plan: given.clone(),
            doubted,
            missing: Vec::new(),
            repaired: None,
            after: before,
        });
    }
    let repaired = negotiate::repair::repair_with_tubecert(
        scenario,
        tubes,
        &replan,
        synth_settings,
        &check_settings,
        settings,
        progress,
    );
    let from_sha256 = crate::canonical::sha256_of_serialized(&given.to_json_value())
        .map_err(|e| invalid("", format!("hashing the given plan: {e}")))?;
    let log = Negotiation {
        repair: Some(RepairRecord {
            from_sha256,
            kept: Repair::names(scenario, &repaired.kept),
            replanned: Repair::names(scenario, &repaired.replanned),
            widened: Repair::names(scenario, &repaired.widened),
        }),
        ..repaired.log.clone()
    };
    let plan = Plan::new(
        scenario.name.clone(),
        Some(scenario.canonical_sha256()),
        repaired.tubes.clone(),
        Some(log),
    )
    .map_err(|e| invalid("", format!("assembling the repaired plan: {e}")))?;
    // The final check within the time limit, if there is one.
    let after = match settings.finish_by {
        Some(t) => check::check_until(scenario, &plan, &check_settings, t),
        None => check::check(scenario, &plan, &check_settings),
    }
    .map_err(|e| invalid("", format!("the repaired plan cannot be checked: {e}")))?;
    Ok(Repair {
        plan,
        doubted,
        missing: Repair::names(scenario, &missing),
        repaired: Some(repaired),
        after,
    })
}
