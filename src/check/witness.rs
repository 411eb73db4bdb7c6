//! TRUSTED. Witnesses of certified obligations, and the witness checker that
//! re-checks them **without search** (used by `tubecert verify`).
//!
//! A witness is compact data that go into signed certificates:
//!
//! ```json
//! {"by": "slabs", "slabs": [
//!    {"t": [0.0, 12.5], "sep": {"axis": {"dim": 1, "side": "below"}}},
//!    {"t": [12.5, 20.0], "sep": {"plane": {"normal": [0.7, -0.3]}}},
//!    {"t": [20.0, 30.0], "sep": {"euclidean": {}}},
//!    {"t": [30.0, 40.0]} ]}
//! {"by": "broad-phase"}
//! ```
//!
//! - `slabs`: the slabs must tile the obligation's window exactly (first
//!   starts at its start, each ends where the next begins, bit for bit, the
//!   last ends at its end; an instant window has the single slab `[t, t]`);
//!   each slab lies inside one segment of every tube involved; on each, the
//!   checker recomputes the restricted difference coefficients and verifies
//!   the recorded separation (`axis`: dimension and side of a pair or box
//!   obstacle, separated by box growth; `euclidean`: a pair or box obstacle
//!   whose per-dimension gap lower bounds give a squared Euclidean distance
//!   above the squared radii plus clearance, no data; `plane`: the
//!   hyperplane normal for a convex obstacle; none for containment, width
//!   and balls, whose bounds need no choice).
//! - `broad-phase`: a pair whose inflated space-time segment boxes never
//!   overlap; re-verified by a merge over both segment lists.
//! - `sweep` (`pairs/broad` only): `{"by": "sweep", "max_piece": 2.0,
//!   "pieces": 16000, "candidates": 12, "pairs": 499488}`; re-verified by
//!   re-running the deterministic piece sweep ([`super::bulk`]) and comparing
//!   the counts. That every candidate has its own record is checked by the
//!   certificate's witness checker, which sees all records.

use super::advice::Advice;
use super::bulk::Sweep;
use super::claims::{check_joins, Claim};
use super::model::{Kind, Obligation, SlabProof, Verdict, Witness};
use super::problem::Problem;

/// Where and why a witness was rejected.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{obligation}: {message}", slab.map(|s| format!("slab [{}, {}] s, ", s[0], s[1])).unwrap_or_default())]
pub struct WitnessError {
    /// The obligation id.
    pub obligation: String,
    /// The slab that failed, if one did.
    pub slab: Option<[f64; 2]>,
    /// What failed.
    pub message: String,
}

/// Re-checks the witness of a certified obligation, without search.
pub fn verify_witness(
    problem: &Problem<'_>,
    ob: &Obligation,
    witness: &Witness,
) -> Result<(), WitnessError> {
    let fail = |slab: Option<[f64; 2]>, message: String| WitnessError {
        obligation: ob.id.clone(),
        slab,
        message,
    };
    if ob.kind == Kind::PairsBroad {
        return verify_sweep(problem, witness)
            .map(|_| ())
            .map_err(|m| fail(None, m));
    }
    let Some(claim) = problem.claim(&ob.kind) else {
        return Err(fail(None, "no claim for this obligation".to_string()));
    };
    if let Kind::Wellformed { agent } = ob.kind {
        if let Err(e) = check_joins(problem.tube(agent)) {
            return Err(fail(None, e.reason));
        }
    }
    let [w0, w1] = problem.window(&ob.kind);
    match witness {
        Witness::BroadPhase => {
            let Kind::Pair { a, b } = ob.kind else {
                return Err(fail(
                    None,
                    "a broad-phase witness is only valid for pairs".to_string(),
                ));
            };
            if problem.broad_disjoint(a, b) {
                Ok(())
            } else {
                Err(fail(None, "inflated segment boxes overlap".to_string()))
            }
        }
        Witness::Sweep { .. } => Err(fail(
            None,
            "a sweep witness is only valid for pairs/broad".to_string(),
        )),
        Witness::Slabs { slabs } => {
            check_tiling(slabs, w0, w1).map_err(|(s, m)| fail(s, m))?;
            verify_slabs(&claim, slabs).map_err(|(s, m)| fail(Some(s), m))
        }
    }
}

impl Sweep {
    /// The `pairs/broad` witness for a plan of `agents` agents.
    pub fn witness(&self, agents: usize) -> Witness {
        let n = agents as u64;
        let all = n * n.saturating_sub(1) / 2;
        Witness::Sweep {
            max_piece: self.max_piece,
            pieces: self.pieces,
            candidates: self.candidates.len() as u64,
            pairs: all - self.candidates.len() as u64,
        }
    }
}

/// Re-runs the sweep of a `pairs/broad` witness and checks its counts: the
/// piece length must be a positive finite number, the number of pieces,
/// candidates and bulk pairs those the sweep gives. Returns the sweep, whose
/// candidates must each have their own record (the caller checks that).
pub fn verify_sweep(problem: &Problem<'_>, witness: &Witness) -> Result<Sweep, String> {
    let Witness::Sweep {
        max_piece,
        pieces,
        candidates,
        pairs,
    } = witness
    else {
        return Err("pairs/broad needs a sweep witness".to_string());
    };
    if !(max_piece.is_finite() && *max_piece > 0.0) {
        return Err(format!(
            "max_piece must be a positive finite number, found {max_piece}"
        ));
    }
    let sweep = problem.sweep(*max_piece)?;
    let again = sweep.witness(problem.scenario().agents.len());
    if again != *witness {
        let Witness::Sweep {
            pieces: p,
            candidates: c,
            pairs: b,
            ..
        } = again
        else {
            unreachable!("Sweep::witness gives a sweep witness")
        };
        return Err(format!(
            "the sweep gives {p} pieces, {c} candidate pairs and {b} pairs in bulk; the witness records {pieces}, {candidates} and {pairs}"
        ));
    }
    Ok(sweep)
}

/// Re-checks a recorded verdict without search (what `tubecert verify` runs
/// for every obligation of a certificate):
///
/// - **certified**: its witness is re-verified ([`verify_witness`]);
/// - **refuted**: the claim is re-evaluated rigorously at the
///   counterexample's instant, which must lie in the obligation's window, and
///   must certainly fail there (for `wellformed`, an inexact C⁰ join also
///   counts). The recorded boxes are not trusted, only the time;
/// - **inconclusive**: claims nothing, so there is nothing to re-check.
///
/// `advice` proposes the hull weights of a convex obstacle's refutation
/// (re-proved here, [`Advice`]).
pub fn verify_verdict_advised(
    problem: &Problem<'_>,
    ob: &Obligation,
    verdict: &Verdict,
    advice: &dyn Advice,
) -> Result<(), WitnessError> {
    match verdict {
        Verdict::Certified(w) => verify_witness(problem, ob, w),
        Verdict::Inconclusive(_) => Ok(()),
        Verdict::Refuted(ce) => {
            let fail = |message: String| WitnessError {
                obligation: ob.id.clone(),
                slab: None,
                message,
            };
            if let Kind::Wellformed { agent } = ob.kind {
                if check_joins(problem.tube(agent)).is_err() {
                    return Ok(());
                }
            }
            let t = ce.time;
            let [w0, w1] = problem.window(&ob.kind);
            if !(t.is_finite() && w0 <= t && t <= w1) {
                return Err(fail(format!(
                    "counterexample time {t} is outside the window [{w0}, {w1}]"
                )));
            }
            let Some(claim) = problem.claim(&ob.kind) else {
                return Err(fail(
                    "pairs/broad holds by construction of the sweep; it cannot be refuted".into(),
                ));
            };
            if claim.violated_at(t, advice).is_some() {
                Ok(())
            } else {
                Err(fail(format!(
                    "no certain violation at the counterexample time t = {t} s"
                )))
            }
        }
    }
}

/// Every slab re-verified from its recorded separation.
pub(crate) fn verify_slabs(
    claim: &Claim<'_>,
    slabs: &[SlabProof],
) -> Result<(), ([f64; 2], String)> {
    for s in slabs {
        claim.verify(s.t[0], s.t[1], &s.sep).map_err(|m| (s.t, m))?;
    }
    Ok(())
}

/// The slabs tile `[w0, w1]` exactly.
fn check_tiling(slabs: &[SlabProof], w0: f64, w1: f64) -> Result<(), (Option<[f64; 2]>, String)> {
    let (Some(first), Some(last)) = (slabs.first(), slabs.last()) else {
        return Err((None, "no slabs".to_string()));
    };
    if first.t[0] != w0 {
        return Err((
            Some(first.t),
            format!("the first slab must start at the window start {w0}"),
        ));
    }
    if last.t[1] != w1 {
        return Err((
            Some(last.t),
            format!("the last slab must end at the window end {w1}"),
        ));
    }
    for s in slabs {
        let ok = if w0 == w1 {
            s.t[0] == s.t[1] && slabs.len() == 1
        } else {
            s.t[0] < s.t[1]
        };
        if !ok {
            return Err((
                Some(s.t),
                "slab is empty, inverted or not finite".to_string(),
            ));
        }
    }
    for w in slabs.windows(2) {
        if w[0].t[1] != w[1].t[0] {
            return Err((
                Some(w[1].t),
                format!(
                    "slabs must be contiguous: previous slab ends at {}",
                    w[0].t[1]
                ),
            ));
        }
    }
    Ok(())
}
