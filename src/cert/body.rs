//! Building a certificate body: what `certify` fills in before signing —
//! the embedded scenario and plan with their hashes, the verdict the records
//! imply, this program's name, the default falsification seed. Not part of
//! the trusted core: `verify` believes none of it and re-derives what it
//! checks ([`super::verify`]).

use serde_json::Value;

use super::model::{
    canonical_sha256, derive_verdict_v2, CertificateBody, Checker, Embedded, Evidence,
    FalsificationRecord, ObligationRecord, ObligationVerdict, Tool, CERTIFICATE_FORMAT,
};
use super::obligations::{segment_witness, BULK_KIND};
use crate::check::{CheckReport, ObligationResult, Problem, Verdict};
use crate::plan::Plan;
use crate::scenario::Scenario;

impl Tool {
    /// This program.
    pub fn this() -> Tool {
        Tool {
            name: env!("CARGO_PKG_NAME").to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

impl CertificateBody {
    /// The body as a JSON object (what is signed, after canonicalisation).
    pub fn to_json_value(&self) -> Value {
        serde_json::to_value(self).expect("a certificate body serialises to JSON")
    }
}

impl FalsificationRecord {
    /// A campaign that ran no case (e.g. `--cases 0`).
    pub fn none(seed: u64) -> FalsificationRecord {
        FalsificationRecord {
            seed,
            cases: 0,
            failed: 0,
            agents: Vec::new(),
            counterexamples: Vec::new(),
            adversary: None,
            campaign: None,
        }
    }
}

/// The falsification seed `certify` uses when none is given: the first 8
/// bytes (big-endian) of SHA-256 of `tubecert-falsification-seed/v1`, the
/// scenario hash and the plan hash, each followed by a newline. A
/// certificate is thus reproducible without extra flags, and another plan
/// gets another campaign.
pub fn default_seed(scenario_sha256: &str, plan_sha256: &str) -> u64 {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for part in [
        "tubecert-falsification-seed/v1",
        scenario_sha256,
        plan_sha256,
    ] {
        h.update(part.as_bytes());
        h.update(b"\n");
    }
    let d = h.finalize();
    u64::from_be_bytes(d[..8].try_into().expect("a SHA-256 digest has 32 bytes"))
}

/// Why a body could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BodyError {
    /// A value has no canonical JSON form (a non-finite number or an integer
    /// beyond 2^53).
    #[error("{what} has no canonical JSON form: {source}")]
    NotCanonical {
        /// Which part.
        what: &'static str,
        /// The encoder's reason.
        source: crate::canonical::CanonicalError,
    },
    /// The plan is not a plan for the scenario.
    #[error("the plan does not fit the scenario: {0}")]
    PlanMismatch(String),
}

impl CertificateBody {
    /// The body for `plan` checked against `scenario`: embeds both with
    /// their hashes and computes the verdict with [`super::model::derive_verdict`]. The
    /// remaining parts are as the checker and falsifier produced them;
    /// `issued_at` comes from [`crate::cert::time::issued_at_now`] in
    /// `certify`.
    pub fn new(
        scenario: &Scenario,
        plan: &Plan,
        checker_settings: Value,
        obligations: Vec<ObligationRecord>,
        side_conditions: Vec<Value>,
        falsification: FalsificationRecord,
        issued_at: String,
    ) -> Result<CertificateBody, BodyError> {
        plan.validate_against(scenario)
            .map_err(|e| BodyError::PlanMismatch(e.to_string()))?;
        let scenario_content = scenario.to_json_value();
        let plan_content = plan.to_json_value();
        let not_canonical = |what| move |source| BodyError::NotCanonical { what, source };
        let scenario_sha256 =
            canonical_sha256(&scenario_content).map_err(not_canonical("the scenario"))?;
        let plan_sha256 = canonical_sha256(&plan_content).map_err(not_canonical("the plan"))?;
        let verdict = derive_verdict_v2(&obligations, &side_conditions, &falsification);
        let body = CertificateBody {
            format: CERTIFICATE_FORMAT.to_string(),
            tool: Tool::this(),
            issued_at,
            scenario: Embedded {
                sha256: scenario_sha256,
                content: scenario_content,
            },
            plan: Embedded {
                sha256: plan_sha256,
                content: plan_content,
            },
            checker: Checker {
                settings: checker_settings,
            },
            obligations,
            side_conditions,
            falsification,
            evidence: Some(Evidence::current()),
            verdict,
        };
        // A value without canonical form elsewhere (say an integer beyond
        // 2^53 in a witness) is reported by signing, which canonicalises
        // the whole body anyway.
        Ok(body)
    }
}

/// One checker result as a certificate record.
pub fn record(r: &ObligationResult) -> ObligationRecord {
    let mut detail = serde_json::json!({ "window": r.obligation.window, "slabs": r.slabs });
    let (verdict, witness) = match &r.verdict {
        Verdict::Certified(w) => (
            ObligationVerdict::Certified,
            serde_json::to_value(w).expect("witness data are finite"),
        ),
        Verdict::Refuted(c) => {
            detail["counterexample"] = serde_json::to_value(c).expect("finite");
            (ObligationVerdict::Refuted, Value::Null)
        }
        Verdict::Inconclusive(w) => {
            detail["unresolved"] = serde_json::to_value(w).expect("finite");
            (ObligationVerdict::Inconclusive, Value::Null)
        }
    };
    ObligationRecord {
        id: r.obligation.id.clone(),
        kind: r.obligation.kind.name().to_string(),
        agents: r.obligation.agents.clone(),
        verdict,
        detail,
        witness,
    }
}

/// Every result of a check as records, in the checker's order.
pub fn records(report: &CheckReport) -> Vec<ObligationRecord> {
    report.results.iter().map(record).collect()
}

/// A check's results as v3 records: every certified per-agent obligation
/// whose witness is its [`segment_witness`] held by the `bulk/<kind>` record
/// of its kind (first, in [`super::obligations::BULK_KINDS`] order), every
/// other one with its own record, in the checker's order.
pub fn compact_records(
    scenario: &Scenario,
    plan: &Plan,
    report: &CheckReport,
) -> Vec<ObligationRecord> {
    let Ok(problem) = Problem::new(scenario, plan) else {
        return records(report);
    };
    let kinds = super::obligations::BULK_KINDS;
    let mut held: Vec<Vec<String>> = vec![Vec::new(); kinds.len()];
    let mut own = Vec::new();
    for r in &report.results {
        let implied = segment_witness(&problem, &r.obligation);
        let slot = kinds.iter().position(|k| *k == r.obligation.kind.name());
        match (&r.verdict, implied, slot) {
            (Verdict::Certified(w), Some(implied), Some(k)) if *w == implied => {
                held[k].extend(r.obligation.agents.iter().cloned())
            }
            _ => own.push(record(r)),
        }
    }
    let bulk = kinds.iter().zip(held).filter(|(_, a)| !a.is_empty());
    let mut out: Vec<ObligationRecord> = bulk
        .map(|(kind, agents)| ObligationRecord {
            id: format!("bulk/{kind}"),
            kind: BULK_KIND.to_string(),
            agents,
            verdict: ObligationVerdict::Certified,
            detail: serde_json::json!({}),
            witness: serde_json::json!({"by": "segments"}),
        })
        .collect();
    out.extend(own);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_seed_depends_on_both_hashes() {
        let (a, b) = ("a".repeat(64), "b".repeat(64));
        assert_eq!(default_seed(&a, &b), default_seed(&a, &b));
        assert_ne!(default_seed(&a, &b), default_seed(&b, &a));
        assert_ne!(default_seed(&a, &b), default_seed(&a, &a));
        // Pinned: changing the derivation changes every certificate.
        let d = {
            use sha2::{Digest, Sha256};
            Sha256::digest(format!("tubecert-falsification-seed/v1\n{a}\n{b}\n").as_bytes())
        };
        assert_eq!(
            default_seed(&a, &b),
            u64::from_be_bytes(d[..8].try_into().unwrap())
        );
    }
}
