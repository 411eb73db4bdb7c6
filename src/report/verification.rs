//! What verification said about the certificate, shown at the top of every
//! report (and, for a certificate that did not verify, on every section).
//!
//! The report renders only what `tubecert verify` accepted, or, when asked
//! explicitly (`tubecert report --render-unverified`), a certificate that it
//! did not accept, under a red **NOT VERIFIED** banner. The standing is the
//! verifier's (the trusted [`crate::cert::verify`] result and the policy
//! applied by the caller), never the verdict the file states: a certificate
//! whose `verdict` was flipped is rejected there and never reaches a clean
//! banner here.

use crate::cert::{CertificateVerdict, Rejection, Verified, WitnessOutcome};

/// The standing a report shows: one of the five verified verdicts, or not
/// verified.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standing {
    /// Verified; every obligation certified, no falsification case failed,
    /// every side condition holds.
    Certified,
    /// Verified; some obligation refuted (a counterexample is shown).
    Refuted,
    /// Verified; no obligation refuted, but a falsification case failed.
    Falsified,
    /// Verified; some obligation (or side condition) undecided within the
    /// checker's limits: nothing is certified about it.
    Inconclusive,
    /// Verified; every obligation certified, but a controller side condition
    /// fails for certain: the tubes are proved, the controller's guarantee
    /// does not apply.
    ConditionsFail,
    /// Not verified (rejected, or no key given): nothing in the report is
    /// vouched for.
    NotVerified,
}

impl Standing {
    /// A stable name (`certified`, …, `not-verified`), used as the banner's
    /// `data-standing` attribute and CSS class.
    pub fn name(self) -> &'static str {
        match self {
            Standing::Certified => "certified",
            Standing::Refuted => "refuted",
            Standing::Falsified => "falsified",
            Standing::Inconclusive => "inconclusive",
            Standing::ConditionsFail => "conditions-fail",
            Standing::NotVerified => "not-verified",
        }
    }

    /// The banner's headline.
    pub fn headline(self) -> &'static str {
        match self {
            Standing::Certified => "VERIFIED: CERTIFIED",
            Standing::Refuted => "VERIFIED: REFUTED",
            Standing::Falsified => "VERIFIED: FALSIFIED",
            Standing::Inconclusive => "VERIFIED: INCONCLUSIVE",
            Standing::ConditionsFail => "VERIFIED: CONDITIONS FAIL",
            Standing::NotVerified => "NOT VERIFIED",
        }
    }

    /// What the standing means, in one sentence.
    pub fn meaning(self) -> &'static str {
        match self {
            Standing::Certified => {
                "The signature, the hashes and every obligation's witness were re-checked: every obligation is certified, every controller side condition holds, and no falsification case failed."
            }
            Standing::Refuted => {
                "The certificate is authentic, and it says the plan is NOT safe: at least one obligation is refuted (counterexample below)."
            }
            Standing::Falsified => {
                "The certificate is authentic; no obligation is refuted, but the falsification campaign found a case where the controller left its tube (below)."
            }
            Standing::Inconclusive => {
                "The certificate is authentic, but it proves NOT everything: at least one obligation or side condition was not decided within the checker's limits, and nothing is certified about it."
            }
            Standing::ConditionsFail => {
                "The certificate is authentic and every tube obligation is certified, but a controller side condition (input bound or sampling period) fails for certain: the controller's guarantee does not apply."
            }
            Standing::NotVerified => {
                "Nothing in this report has been vouched for: it shows what the file claims, which may be forged."
            }
        }
    }
}

/// What verification said, as the report shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Verification {
    /// The standing.
    pub standing: Standing,
    /// Why it did not verify (with the rejection code), for
    /// [`Standing::NotVerified`].
    pub reason: Option<String>,
    /// The rejection's code ([`Rejection::code`]), if it was rejected.
    pub code: Option<String>,
    /// The given key that verified the signature.
    pub key_id: Option<String>,
    /// What the witness re-check said.
    pub witnesses: Option<String>,
    /// The policy applied, in words (`no policy given`, …).
    pub policy: Option<String>,
}

impl Verification {
    /// A certificate accepted by [`crate::cert::verify::verify_text`] (and by
    /// the caller's policy, described by `policy`).
    pub fn verified(v: &Verified, policy: &str) -> Verification {
        let standing = match v.body.verdict {
            CertificateVerdict::Certified => Standing::Certified,
            CertificateVerdict::Refuted => Standing::Refuted,
            CertificateVerdict::Falsified => Standing::Falsified,
            CertificateVerdict::Inconclusive => Standing::Inconclusive,
            CertificateVerdict::ConditionsFail => Standing::ConditionsFail,
        };
        let witnesses = match &v.witnesses {
            WitnessOutcome::Rechecked => "every obligation re-checked from its witness".to_string(),
            WitnessOutcome::NotRechecked { why } => format!("NOT re-checked: {why}"),
        };
        // A certified verdict whose witnesses were not re-checked is not
        // shown as certified.
        let standing = match (&v.witnesses, standing) {
            (WitnessOutcome::NotRechecked { .. }, Standing::Certified) => Standing::Inconclusive,
            (_, s) => s,
        };
        Verification {
            standing,
            reason: None,
            code: None,
            key_id: Some(v.key_id.clone()),
            witnesses: Some(witnesses),
            policy: Some(policy.to_string()),
        }
    }

    /// A certificate that verification rejected (a policy violation too).
    pub fn rejected(r: &Rejection) -> Verification {
        Verification {
            code: Some(r.code().to_string()),
            ..Verification::not_verified(&format!("[{}] {r}", r.code()))
        }
    }

    /// A certificate that was not verified, for the reason given (e.g. no
    /// public key given).
    pub fn not_verified(reason: &str) -> Verification {
        Verification {
            standing: Standing::NotVerified,
            reason: Some(reason.to_string()),
            code: None,
            key_id: None,
            witnesses: None,
            policy: None,
        }
    }

    /// Whether the certificate verified (whatever its verdict).
    pub fn is_verified(&self) -> bool {
        self.standing != Standing::NotVerified
    }

    /// The banner's headline with the reason of a rejection
    /// (`NOT VERIFIED: [bad-signature] …`).
    pub fn headline(&self) -> String {
        match &self.reason {
            Some(r) if !self.is_verified() => format!("{}: {r}", self.standing.headline()),
            _ => self.standing.headline().to_string(),
        }
    }
}
