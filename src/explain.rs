//! Words for what the trusted core decided (untrusted: nothing here is
//! read by a decision). The trusted core decides and returns data — a
//! [`Rejection`], an [`ObligationResult`], [`SideConditions`] — and this
//! module says it for people and tools: the stable names and messages of
//! rejections, an obligation's result as the JSON of `check --format json`,
//! and side conditions as test cases and lines. Keeping these out of
//! `cert::verify` and `check` keeps the code an auditor must read to
//! believe a certificate to what decides it (`tests/architecture.rs` counts
//! it; an `impl` here of a type of the core may only be `Display`/`Error`,
//! or a method the core never calls).

use std::fmt;

use crate::cert::model::CERTIFICATE_FORMAT_V1;
use crate::cert::model::{CERTIFICATE_FORMAT, SIGNATURE_ALG};
use crate::cert::verify::Rejection;
use crate::check::side::{SideConditions, Status};
use crate::check::{ObligationResult, Verdict};

impl Rejection {
    /// Stable kebab-case name of the reason (JSON output, JUnit, the
    /// tampered-certificates manifest).
    pub fn code(&self) -> &'static str {
        match self {
            Rejection::Syntax { .. } => "syntax",
            Rejection::DuplicateKey { .. } => "duplicate-key",
            Rejection::BadFormat { .. } => "bad-format",
            Rejection::MissingSignature => "missing-signature",
            Rejection::UnknownField { .. } => "unknown-field",
            Rejection::BadField { .. } => "bad-field",
            Rejection::UnsupportedAlgorithm { .. } => "unsupported-algorithm",
            Rejection::MalformedSignature { .. } => "malformed-signature",
            Rejection::NotCanonical { .. } => "not-canonical",
            Rejection::ScenarioHashMismatch { .. } => "scenario-hash-mismatch",
            Rejection::PlanHashMismatch { .. } => "plan-hash-mismatch",
            Rejection::BadScenario { .. } => "bad-scenario",
            Rejection::BadPlan { .. } => "bad-plan",
            Rejection::PlanScenarioMismatch { .. } => "plan-scenario-mismatch",
            Rejection::Inconsistent { .. } => "inconsistent",
            Rejection::UnknownKey { .. } => "unknown-key",
            Rejection::KeyIdMismatch { .. } => "key-id-mismatch",
            Rejection::BadSignature { .. } => "bad-signature",
            Rejection::SideConditionMismatch { .. } => "side-condition-mismatch",
            Rejection::BadEvidence { .. } => "bad-evidence",
            Rejection::CampaignMismatch { .. } => "campaign-mismatch",
            Rejection::PolicyViolation { .. } => "policy-violation",
            Rejection::WitnessRejected { .. } => "witness-rejected",
        }
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::Syntax { detail } => write!(f, "not strict JSON: {detail}"),
            Rejection::DuplicateKey { key, path } => {
                let at = if path.is_empty() {
                    "the top level"
                } else {
                    path
                };
                write!(
                    f,
                    "duplicate key {key:?} at {at}: the file can be read two ways"
                )
            }
            Rejection::BadFormat { found } => {
                write!(
                    f,
                    "not a {CERTIFICATE_FORMAT} or {CERTIFICATE_FORMAT_V1} certificate: {found}"
                )
            }
            Rejection::MissingSignature => write!(f, "no `signature` member"),
            Rejection::UnknownField { path } => write!(f, "unknown field {path}"),
            Rejection::BadField { path, detail } => write!(f, "{path}: {detail}"),
            Rejection::UnsupportedAlgorithm { alg } => {
                write!(
                    f,
                    "signature.alg {alg:?} is not supported (only {SIGNATURE_ALG:?})"
                )
            }
            Rejection::MalformedSignature { detail } => {
                write!(f, "malformed signature.value: {detail}")
            }
            Rejection::NotCanonical { detail } => {
                write!(f, "the body has no canonical JSON form: {detail}")
            }
            Rejection::ScenarioHashMismatch { recorded, computed } => write!(
                f,
                "scenario.sha256 is {recorded} but the embedded scenario hashes to {computed}"
            ),
            Rejection::PlanHashMismatch { recorded, computed } => {
                write!(
                    f,
                    "plan.sha256 is {recorded} but the embedded plan hashes to {computed}"
                )
            }
            Rejection::BadScenario { detail } => {
                write!(f, "the embedded scenario is invalid: {detail}")
            }
            Rejection::BadPlan { detail } => write!(f, "the embedded plan is invalid: {detail}"),
            Rejection::PlanScenarioMismatch { detail } => {
                write!(
                    f,
                    "the embedded plan does not fit the embedded scenario: {detail}"
                )
            }
            Rejection::Inconsistent { what } => write!(f, "inconsistent certificate: {what}"),
            Rejection::UnknownKey { key_id } => {
                write!(f, "signed by a key not given to verify (key_id {key_id})")
            }
            Rejection::KeyIdMismatch { recorded, actual } => write!(
                f,
                "signature.key_id is {recorded} but the signature is by the given key {actual}"
            ),
            Rejection::BadSignature { key_id } => {
                write!(
                    f,
                    "bad signature: the body does not verify under key {key_id}"
                )
            }
            Rejection::SideConditionMismatch { detail } => write!(
                f,
                "side_conditions differ from those recomputed from the scenario and plan: {detail}"
            ),
            Rejection::BadEvidence { detail } => write!(f, "evidence labels: {detail}"),
            Rejection::CampaignMismatch { detail } => write!(f, "the bound campaign: {detail}"),
            Rejection::PolicyViolation { detail } => {
                write!(f, "authentic, but the policy is not met: {detail}")
            }
            Rejection::WitnessRejected { obligation, detail } => {
                write!(
                    f,
                    "obligation {obligation}: witness re-check failed: {detail}"
                )
            }
        }
    }
}

impl std::error::Error for Rejection {}

impl ObligationResult {
    /// The result as JSON: `id`, `kind`, `agents`, `window`, `verdict`,
    /// `slabs`, `work`, and `witness` (certified), `counterexample` (refuted) or
    /// `unresolved` (inconclusive, with `budget` when a work budget ended the
    /// search). The element of `obligations` in
    /// `tubecert check --format json` (documented in `cli::check`).
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::json!({
            "id": self.obligation.id,
            "kind": self.obligation.kind.name(),
            "agents": self.obligation.agents,
            "window": self.obligation.window,
            "verdict": self.verdict.name(),
            "slabs": self.slabs,
            "work": self.work,
        });
        let (key, detail) = match &self.verdict {
            Verdict::Certified(w) => ("witness", serde_json::to_value(w)),
            Verdict::Refuted(c) => ("counterexample", serde_json::to_value(c)),
            Verdict::Inconclusive(w) => ("unresolved", serde_json::to_value(w)),
        };
        v[key] = detail.expect("verdict data are finite numbers and strings");
        if let Some(why) = &self.budget {
            v["budget"] = why.as_str().into();
        }
        v
    }
}

/// Each side condition of `all` as a test case: `(name, status, message)`
/// with names `side/<agent>/input` and `side/<agent>/sampling` (only the
/// conditions that apply; the wall speed is a bound, not a condition).
pub fn side_cases(all: &[SideConditions]) -> Vec<(String, Status, String)> {
    let mut out = Vec::new();
    for s in all {
        let input = s.input.as_ref().map(|i| {
            (
                "input",
                i.status,
                format!(
                    "input bound g_min*u = {:e} (lower bound) against drift + disturbance + wall speed = {:e} (upper bound)",
                    i.available, i.needed
                ),
            )
        });
        let sampling = s.sampling.as_ref().map(|h| {
            (
                "sampling",
                h.status,
                format!(
                    "sample period h = {:e} s against the limit w_min^2/(8 g_max kappa) = {:e} s",
                    h.sample_period, h.limit
                ),
            )
        });
        for (kind, status, message) in [input, sampling].into_iter().flatten() {
            out.push((format!("side/{}/{kind}", s.agent), status, message));
        }
    }
    out
}

/// One line per side condition that does not hold, for people.
pub fn failing_lines(all: &[SideConditions]) -> Vec<String> {
    side_cases(all)
        .into_iter()
        .filter(|c| c.1 != Status::Holds)
        .map(|(n, st, m)| format!("{} {}: {m}", crate::term::sanitize(&n), st.name()))
        .collect()
}
