//! A certificate's outcome for CI, shared by `certify`, `gate` and
//! `verify`: its exit code, and its JUnit test cases — one per obligation,
//! per side condition and per agent of the campaign — each with the part of
//! the scenario it is about (for `gate`'s annotations).

use serde_json::Value;

use super::annotate::Anchor;
use super::Exit;
use crate::cert::model::{CertificateBody, CertificateVerdict, ObligationVerdict};
use crate::junit::{Case, Outcome};

/// The exit code of a certificate verdict.
pub(crate) fn exit_of(v: CertificateVerdict) -> Exit {
    match v {
        CertificateVerdict::Certified => Exit::Ok,
        CertificateVerdict::Refuted
        | CertificateVerdict::Falsified
        | CertificateVerdict::ConditionsFail => Exit::Failed,
        CertificateVerdict::Inconclusive => Exit::Inconclusive,
    }
}

/// The test cases of a certificate body: one per obligation, per side
/// condition and per agent of the campaign, each with its anchor; a
/// falsified agent's message ends with its replay command from `replays`
/// (by agent), and a campaign of no case is a skipped case `campaign/cases`.
pub fn certificate_cases(
    command: &str,
    body: &CertificateBody,
    replays: &std::collections::BTreeMap<String, String>,
) -> Vec<(Case, Anchor)> {
    let mut out = Vec::new();
    for o in &body.obligations {
        let outcome = match o.verdict {
            ObligationVerdict::Certified => Outcome::Passed,
            v => {
                let name = match v {
                    ObligationVerdict::Refuted => "refuted",
                    _ => "inconclusive",
                };
                Outcome::Failure {
                    kind: name.into(),
                    message: obligation_message(&o.id, name, &o.detail),
                    detail: serde_json::to_string_pretty(&o.detail).unwrap_or_default(),
                }
            }
        };
        let anchor = match (o.kind.as_str(), o.id.rsplit('/').next()) {
            ("obstacle", Some(obstacle)) => Anchor::Obstacle(obstacle.to_string()),
            _ => o
                .agents
                .first()
                .map_or(Anchor::File, |a| Anchor::Agent(a.clone())),
        };
        out.push((Case::new(command, &o.kind, &o.id, outcome), anchor));
    }
    for s in &body.side_conditions {
        let agent = s.get("agent").and_then(Value::as_str).unwrap_or("?");
        for what in ["input", "sampling"] {
            let Some(c) = s.get(what) else { continue };
            let status = c.get("status").and_then(Value::as_str).unwrap_or("?");
            let text = format!(
                "{what} side condition of {agent}: {status} ({})",
                compact(c)
            );
            let outcome = match status {
                "holds" => Outcome::Passed,
                "undecided" => Outcome::Skipped {
                    message: text.clone(),
                },
                _ => Outcome::Failure {
                    kind: "side-condition-fails".into(),
                    message: text.clone(),
                    detail: String::new(),
                },
            };
            let mut case = Case::new(
                command,
                "side-condition",
                &format!("side/{agent}/{what}"),
                outcome,
            );
            case.output = text;
            out.push((case, Anchor::Agent(agent.to_string())));
        }
    }
    for a in &body.falsification.agents {
        let agent = a.get("agent").and_then(Value::as_str).unwrap_or("?");
        let num = |k: &str| a.get(k).and_then(Value::as_u64).unwrap_or(0);
        let (cases, failures, stalled) = (num("cases"), num("failures"), num("stalled"));
        let plural = crate::falsify::report::plural;
        let outcome = if failures > 0 {
            let first = a.get("first_failure").cloned().unwrap_or(Value::Null);
            let shrunk = body
                .falsification
                .counterexamples
                .iter()
                .find(|c| c.get("agent").and_then(Value::as_str) == Some(agent))
                .and_then(|c| c.get("violation"))
                .map_or(String::new(), |v| {
                    format!(
                        "; shrunk: component {} leaves at t = {} s",
                        v.get("dim").map_or("?".into(), Value::to_string),
                        v.get("t").map_or("?".into(), Value::to_string)
                    )
                });
            Outcome::Failure {
                kind: "falsified".into(),
                message: format!(
                    "{agent}: {failures} of {cases} {} left the tube; first: case {} at t = {} s{shrunk}{}",
                    plural(cases, "case"),
                    first.get("case").map_or("?".into(), Value::to_string),
                    first.get("t").map_or("?".into(), Value::to_string),
                    replays
                        .get(agent)
                        .map_or(String::new(), |r| format!("; replay: {r}"))
                ),
                detail: String::new(),
            }
        } else if stalled > 0 {
            Outcome::Skipped {
                message: format!(
                    "{agent}: {stalled} {} ran out of their substep budget",
                    plural(stalled, "case")
                ),
            }
        } else {
            Outcome::Passed
        };
        let mut case = Case::new(command, "agent", agent, outcome);
        case.output = format!(
            "{cases} {}, worst settled margin {}",
            plural(cases, "case"),
            a.get("worst_settled_margin")
                .map_or("none".into(), |v| match v {
                    Value::Null => "none".into(),
                    v => v.to_string(),
                })
        );
        out.push((case, Anchor::Agent(agent.to_string())));
    }
    let falsified: std::collections::BTreeSet<&str> = body
        .falsification
        .agents
        .iter()
        .filter(|a| a.get("failures").and_then(Value::as_u64).unwrap_or(0) > 0)
        .filter_map(|a| a.get("agent").and_then(Value::as_str))
        .collect();
    for (agent, replay) in replays
        .iter()
        .filter(|(a, _)| !falsified.contains(a.as_str()))
    {
        // A regression that failed again, for an agent whose own cases passed.
        let case = Case::new(
            command,
            "agent",
            &format!("{agent}/regression"),
            Outcome::Failure {
                kind: "falsified".into(),
                message: format!("{agent}: a regression left its tube again; replay: {replay}"),
                detail: String::new(),
            },
        );
        out.push((case, Anchor::Agent(agent.clone())));
    }
    if body.falsification.cases == 0 {
        let case = Case::new(
            command,
            "campaign",
            "campaign/cases",
            Outcome::Skipped {
                message: "no falsification case ran (--cases 0): the controller was not tested"
                    .into(),
            },
        );
        out.push((case, Anchor::File));
    }
    out
}

/// JSON on one line, for messages.
fn compact(v: &Value) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// `ID: VERDICT: at t = … s: reason` from a certificate's detail record.
fn obligation_message(id: &str, verdict: &str, detail: &Value) -> String {
    let mut m = format!("{id}: {verdict}");
    let detail = detail
        .get("counterexample")
        .or_else(|| detail.get("unresolved"))
        .unwrap_or(detail);
    if let Some(t) = detail.get("time") {
        m.push_str(&format!(" at t = {t} s"));
    }
    if let Some(r) = detail.get("reason").and_then(Value::as_str) {
        m.push_str(&format!(": {r}"));
    }
    if let (Some(t0), Some(t1)) = (detail.get("t0"), detail.get("t1")) {
        m.push_str(&format!(": window [{t0}, {t1}] s not decided"));
    }
    m
}
