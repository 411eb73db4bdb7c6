//! UNTRUSTED. The witness checkers the commands pass to `verify`: the trusted
//! ones of [`obligations`](super::obligations) with the geometry's advice
//! ([`GeometryAdvice`]), whose answers the kernel re-proves, and `verify
//! --full`'s re-derivation ([`FullRecheckAdvised`]), which runs the trusted
//! witness check first and then only compares: it can refuse a certificate
//! the witness check accepts, never accept one it refuses
//! (`proofs/soundness.md` §7). No trusted file names this one.

use std::collections::HashMap;

use super::body::record;
use super::model::ObligationVerdict;
use super::obligations::{AdvisedWitnessChecker, BULK_KIND};
use super::verify::{Authentic, Proof, Rejection, WitnessChecker, WitnessOutcome};
use crate::check::{self, GeometryAdvice, ObligationResult, Problem, Settings, Witness};

/// The evidence checks of [`super::evidence::check`], the rule of every
/// checker the commands pass.
macro_rules! evidence_checks {
    () => {
        fn evidence(&self, certificate: &Authentic<'_>) -> Result<(), Rejection> {
            super::evidence::check(certificate)
        }
    };
}

/// The witness checker of `tubecert verify`: the trusted checker, no search.
#[derive(Debug, Clone, Copy, Default)]
pub struct TrustedWitnessChecker;

impl WitnessChecker for TrustedWitnessChecker {
    evidence_checks!();

    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        let advice = &GeometryAdvice;
        AdvisedWitnessChecker { advice }.recheck(proof)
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
    evidence_checks!();

    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        let full = FullRecheckAdvised {
            settings: self.settings.clone(),
            advice: &GeometryAdvice,
        };
        full.recheck(proof)
    }
}

/// `verify --full`: the witness re-check, then the whole check re-derived
/// from scratch (with the certificate's recorded checker settings), which
/// must reach the same verdict for every obligation.
#[derive(Clone)]
pub struct FullRecheckAdvised<'a> {
    /// The checker settings to re-derive with.
    pub settings: check::Settings,
    /// The proposals for convex obstacles.
    pub advice: &'a dyn check::Advice,
}

impl WitnessChecker for FullRecheckAdvised<'_> {
    evidence_checks!();

    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        let advice = self.advice;
        AdvisedWitnessChecker { advice }.recheck(proof)?;
        let Proof {
            scenario,
            plan,
            obligations,
        } = proof;
        // the piece length the certificate's sweep used (v2), else the default
        let max_piece = obligations
            .iter()
            .find(|r| r.id == check::bulk::ID)
            .and_then(|r| serde_json::from_value::<Witness>(r.witness.clone()).ok())
            .and_then(|w| match w {
                Witness::Sweep { max_piece, .. } => Some(max_piece),
                _ => None,
            })
            .unwrap_or(check::bulk::DEFAULT_MAX_PIECE);
        let fresh = Problem::new(scenario, plan)
            .and_then(|p| check::check_advised(&p, &self.settings, max_piece, self.advice))
            .map_err(|e| Rejection::WitnessRejected {
                obligation: String::new(),
                detail: format!("re-deriving failed: {e}"),
            })?;
        let by_id: HashMap<&str, &ObligationResult> = fresh
            .results
            .iter()
            .map(|r| (r.obligation.id.as_str(), r))
            .collect();
        let v1 = !obligations.iter().any(|r| r.id == check::bulk::ID);
        for rec in obligations {
            if rec.kind == BULK_KIND {
                // every obligation it holds certified afresh too
                let kind = rec.id.trim_start_matches("bulk/");
                let doubted = rec.agents.iter().find(|a| {
                    let r = by_id.get(format!("{kind}/{a}").as_str());
                    !r.is_some_and(|r| r.verdict.is_certified())
                });
                if let Some(a) = doubted {
                    return Err(Rejection::WitnessRejected {
                        obligation: format!("{kind}/{a}"),
                        detail:
                            "held certified in bulk, but not certified when re-derived from scratch"
                                .into(),
                    });
                }
                continue;
            }
            let mut now = by_id.get(rec.id.as_str()).map(|r| record(r).verdict);
            if now.is_none() && v1 && rec.kind == "pair" {
                // a v1 record of a pair the fresh check certified in bulk
                now = fresh
                    .results
                    .iter()
                    .any(|r| r.obligation.kind == check::Kind::PairsBroad)
                    .then_some(ObligationVerdict::Certified);
            }
            if now != Some(rec.verdict) {
                return Err(Rejection::WitnessRejected {
                    obligation: rec.id.clone(),
                    detail: format!(
                        "re-derived from scratch the verdict is {}, the certificate records {:?}",
                        now.map_or("missing".to_string(), |v| format!("{v:?}")),
                        rec.verdict
                    ),
                });
            }
        }
        Ok(WitnessOutcome::Rechecked)
    }
}

/// The checker used until the trusted checker is plugged in: checks
/// nothing and says so.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoWitnessChecker;

impl WitnessChecker for NoWitnessChecker {
    evidence_checks!();

    fn recheck(&self, _: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        Ok(WitnessOutcome::NotRechecked {
            why: "not yet re-checked: no witness checker is available in this build".into(),
        })
    }
}
