//! UNTRUSTED. The checks of what a certificate records beside its proof:
//! the falsification campaign, the negotiation log and the controller's
//! side conditions (docs/formats.md §3). None of them is a safety claim —
//! the campaign and the log are evidence, the side conditions are the
//! controller's (proofs/soundness.md §6) — so they are not the kernel's:
//! [`super::verify::verify_text`] calls them on an authentic certificate,
//! through [`super::verify::WitnessChecker::evidence`], after its own
//! checks of the proof's records and before the witness re-check, and they
//! can only refuse (proofs/soundness.md §8). Every checker the commands
//! pass runs [`check`]; no trusted file names this one.

use std::collections::{HashMap, HashSet};

use serde_json::Value;

use super::model::{CertificateBody, CertificateVerdict, FormatVersion};
use super::verify::{Authentic, Rejection};
use crate::plan::{Negotiation, NegotiationStatus, Plan};
use crate::scenario::Scenario;

fn inconsistent(what: impl Into<String>) -> Rejection {
    Rejection::Inconsistent { what: what.into() }
}

fn name(s: &str) -> String {
    crate::term::sanitize(&crate::term::truncate(s, 200))
}

/// Every check of this file, in order: the campaign (counts add up, agents
/// exist once each, the tested tubes are the plan's, a known adversary, and
/// in v3 the binding), the negotiation log, then the side conditions.
/// The tubes' hashes are those the kernel computed with the plan's.
pub fn check(certificate: &Authentic<'_>) -> Result<(), Rejection> {
    let Authentic {
        body,
        scenario,
        plan,
        tube_hashes,
        version,
    } = *certificate;
    let agents: HashSet<&str> = scenario.agents.iter().map(|a| a.name.as_str()).collect();
    // The falsification campaign: counts add up, agents exist, once each,
    // and tested the plan's tubes.
    let f = &body.falsification;
    if f.failed > f.cases {
        return Err(inconsistent(format!(
            "falsification: {} failed cases out of {} run",
            f.failed, f.cases
        )));
    }
    if (f.failed == 0) != f.counterexamples.is_empty() || f.counterexamples.len() as u64 > f.failed
    {
        return Err(inconsistent(format!(
            "falsification: {} failed cases but {} counterexamples",
            f.failed,
            f.counterexamples.len()
        )));
    }
    if version >= FormatVersion::V2 {
        match f.adversary.as_deref() {
            Some("random" | "push-out" | "chatter" | "all") => {}
            Some(other) => {
                return Err(inconsistent(format!(
                    "falsification.adversary {:?} is not an adversary of this format",
                    name(other)
                )))
            }
            None if f.cases == 0 => {}
            None => {
                return Err(inconsistent(
                    "falsification: a v2 campaign that ran cases names its adversary",
                ))
            }
        }
    }
    // SHA-256 of each tube's canonical JSON, as the falsifier records it.
    let tube_hashes: HashMap<&str, &String> = plan
        .tubes
        .iter()
        .map(|t| t.agent())
        .zip(tube_hashes)
        .collect();
    let mut seen = HashSet::new();
    let (mut cases, mut failures) = (0u64, 0u64);
    for (i, a) in f.agents.iter().enumerate() {
        let at = |what: &str| format!("falsification.agents[{i}]{what}");
        let agent = a
            .get("agent")
            .and_then(Value::as_str)
            .ok_or_else(|| inconsistent(format!("{} is not an agent name", at(".agent"))))?;
        if !agents.contains(agent) {
            return Err(inconsistent(format!(
                "{}: no agent {:?} in the scenario",
                at(""),
                name(agent)
            )));
        }
        if !seen.insert(agent) {
            return Err(inconsistent(format!(
                "{}: agent {:?} appears twice",
                at(""),
                name(agent)
            )));
        }
        let count = |key: &str| {
            a.get(key)
                .and_then(Value::as_u64)
                .ok_or_else(|| inconsistent(format!("{} is not a count", at(&format!(".{key}")))))
        };
        let (c, k) = (count("cases")?, count("failures")?);
        if k > c {
            return Err(inconsistent(format!(
                "{}: {k} failures out of {c} cases",
                at("")
            )));
        }
        cases = cases.saturating_add(c);
        failures = failures.saturating_add(k);
        match a.get("tube_sha256").and_then(Value::as_str) {
            Some(h) if tube_hashes.get(agent).is_some_and(|t| t.as_str() == h) => {}
            _ => {
                return Err(inconsistent(format!(
                    "{}: tube_sha256 is not the hash of agent {:?}'s tube in the plan",
                    at(""),
                    name(agent)
                )))
            }
        }
    }
    if cases != f.cases || failures != f.failed {
        return Err(inconsistent(format!(
            "falsification: the agents' summaries add up to {cases} cases and {failures} failures, the campaign records {} and {}",
            f.cases, f.failed
        )));
    }
    let all = seen.len() == agents.len() || f.agents.is_empty();
    check_campaign(body, version, agents.len(), all)?;
    if let Some(n) = &plan.negotiation {
        check_negotiation(n, &agents, body.verdict)?;
    }
    check_side_conditions(&body.side_conditions, scenario, plan)
}

/// The recorded side conditions are those the interval kernel computes ([`crate::check::side::side_conditions`]), entry for entry, in
/// scenario order.
fn check_side_conditions(
    recorded: &[Value],
    scenario: &Scenario,
    plan: &Plan,
) -> Result<(), Rejection> {
    let mismatch = |detail: String| Rejection::SideConditionMismatch { detail };
    if recorded.len() != scenario.agents.len() {
        return Err(mismatch(format!(
            "{} entries recorded, the scenario has {} agents",
            recorded.len(),
            scenario.agents.len()
        )));
    }
    let tubes: std::collections::HashMap<_, _> =
        plan.tubes.iter().map(|t| (t.agent(), t)).collect();
    for (i, (agent, rec)) in scenario.agents.iter().zip(recorded).enumerate() {
        let tube = *tubes
            .get(agent.name.as_str())
            .ok_or_else(|| mismatch(format!("no tube for agent {:?}", agent.name)))?;
        let fresh =
            serde_json::to_value(crate::check::side::side_conditions(agent, tube, scenario))
                .expect("side conditions serialise");
        // Compared in canonical form, as they were signed: the certificate
        // writes `0.0` as `0`, which reads back as an integer, so the two
        // trees differ in number kind where the values are equal.
        let canonical = |v: &Value| crate::canonical::to_canonical_string(v).ok();
        let (rec_text, fresh_text) = (canonical(rec), canonical(&fresh));
        if rec_text.is_none() || rec_text != fresh_text {
            return Err(mismatch(format!(
                "side_conditions[{i}] (agent {:?}) is {}, recomputed {}",
                crate::term::sanitize(&agent.name),
                crate::term::sanitize(&crate::term::truncate(&rec.to_string(), 300)),
                crate::term::truncate(&fresh_text.unwrap_or_default(), 300)
            )));
        }
    }
    Ok(())
}

/// v3: the bound campaign ran against this scenario and plan, with the
/// record's seed and adversary, and its counts add up (every agent
/// summarised, or none when no case ran); only v3 binds one, and only a
/// record of no case (no agent, no counterexample) may go without.
fn check_campaign(
    body: &CertificateBody,
    version: FormatVersion,
    n: usize,
    all: bool,
) -> Result<(), Rejection> {
    let f = &body.falsification;
    let mismatch = |why: &str| Err(Rejection::CampaignMismatch { detail: why.into() });
    let Some(c) = &f.campaign else {
        let ran = version == FormatVersion::V3 && !(f.cases == 0 && f.agents.is_empty());
        return if ran {
            mismatch("a v3 campaign that ran cases is bound (falsification.campaign)")
        } else {
            Ok(())
        };
    };
    let want = c
        .cases_per_agent
        .checked_mul(n as u64)
        .and_then(|x| x.checked_add(c.regression_failures));
    let wrong = [
        (c.scenario_sha256 != body.scenario.sha256 || c.plan_sha256 != body.plan.sha256, "it ran against another scenario or plan than the certificate's"),
        (c.seed != f.seed || Some(&c.adversary) != f.adversary.as_ref(), "its seed or adversary is not the record's"),
        (want != Some(f.cases) || !all, "the counts do not add up (cases per agent x agents + failed regressions = cases, every agent summarised)"),
    ];
    match wrong.iter().find(|(w, _)| *w) {
        Some((_, why)) => mismatch(why),
        None => Ok(()),
    }
}

/// The negotiation log (evidence) names only scenario agents, its tube
/// versions follow each other (each hub's update is its previous version
/// plus one, starting from 0; every uploaded version is the current one), and a
/// failed negotiation is not paired with a certified verdict (it would mean
/// the log does not describe these tubes: negotiation fails only when some
/// pair is not certified disjoint).
fn check_negotiation(
    n: &Negotiation,
    agents: &HashSet<&str>,
    verdict: CertificateVerdict,
) -> Result<(), Rejection> {
    let known = |a: &str, at: String| {
        if agents.contains(a) {
            Ok(())
        } else {
            Err(inconsistent(format!(
                "plan.content.negotiation.{at}: no agent {:?} in the scenario",
                name(a)
            )))
        }
    };
    let mut current: HashMap<&str, u32> = Default::default();
    for (i, r) in n.rounds.iter().enumerate() {
        known(&r.hub, format!("rounds[{i}].hub"))?;
        known(&r.updated.agent, format!("rounds[{i}].updated.agent"))?;
        for (k, u) in r.uploaded.iter().enumerate() {
            known(&u.agent, format!("rounds[{i}].uploaded[{k}].agent"))?;
            let now = current.get(u.agent.as_str()).copied().unwrap_or(0);
            if u.version != now {
                return Err(inconsistent(format!(
                    "plan.content.negotiation.rounds[{i}].uploaded[{k}]: version {} of {:?}, but the log's current version is {now}",
                    u.version,
                    name(&u.agent)
                )));
            }
        }
        if let Some(c) = &r.collision {
            for (k, a) in c.with.iter().enumerate() {
                known(a, format!("rounds[{i}].collision.with[{k}]"))?;
            }
        }
        let prev = current.get(r.updated.agent.as_str()).copied().unwrap_or(0);
        if r.updated.version != prev && r.updated.version != prev.saturating_add(1) {
            return Err(inconsistent(format!(
                "plan.content.negotiation.rounds[{i}].updated: version {} of {:?} after version {prev}",
                r.updated.version,
                name(&r.updated.agent)
            )));
        }
        current.insert(r.updated.agent.as_str(), r.updated.version);
    }
    if let Some(fl) = &n.failure {
        for (k, a) in fl.agents.iter().enumerate() {
            known(a, format!("failure.agents[{k}]"))?;
        }
    }
    match (n.status, &n.failure) {
        (NegotiationStatus::Failed | NegotiationStatus::Unresolved, None) => Err(inconsistent(
            "plan.content.negotiation: status failed without a failure record",
        )),
        (NegotiationStatus::Resolved, Some(_)) => Err(inconsistent(
            "plan.content.negotiation: status resolved with a failure record",
        )),
        (NegotiationStatus::Failed | NegotiationStatus::Unresolved, Some(_))
            if verdict == CertificateVerdict::Certified =>
        {
            Err(inconsistent(
                "plan.content.negotiation says negotiation failed, yet every obligation is certified: the log does not describe these tubes",
            ))
        }
        _ => Ok(()),
    }
}
