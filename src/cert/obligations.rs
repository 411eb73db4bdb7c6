//! TRUSTED glue between the checker and certificates: the checker's results
//! as certificate records, and the witness checker that `verify` plugs in.
//!
//! Record layout (`obligations[]` of a certificate):
//!
//! | field | certified | refuted | inconclusive |
//! |---|---|---|---|
//! | `detail.window` | `[w0, w1]`, the obligation's time window | same | same |
//! | `detail.slabs` | slabs the search examined | same | same |
//! | `detail.counterexample` | — | `{time, boxes, reason}` ([`check::Counterexample`]) | — |
//! | `detail.unresolved` | — | — | `{t0, t1, pieces, count}` ([`check::Window`]) |
//! | `witness` | [`check::Witness`]: `{"by": "slabs", "slabs": [...]}`, `{"by": "broad-phase"}` or (`pairs/broad`) `{"by": "sweep", "max_piece", "pieces", "candidates", "pairs"}` | `null` | `null` |
//!
//! Bulk records (v3): `bulk/<kind>` (kind `bulk`, one of [`BULK_KINDS`])
//! stands for the obligation `<kind>/<agent>` of every agent it names, each
//! certified by its [`segment_witness`] (its tube's segments clipped to the
//! window, no separation); `detail` is `{}` and `witness` `{"by":
//! "segments"}`. `verify` re-checks each obligation it stands for with that
//! witness, exactly as if it had its own record, and requires every required
//! obligation to be held once: by its own record or by one bulk record.
//!
//! Layouts: a `tubecert-certificate/v2` certificate has one `pairs/broad`
//! record (kind `pairs`, agents: every agent) for all pairs certified in
//! bulk, and a `pair/<a>/<b>` record for exactly the sweep's candidate pairs;
//! a `tubecert-certificate/v1` certificate has one `pair/<a>/<b>` record per
//! pair and no `pairs/broad`.
//!
//! [`TrustedWitnessChecker`] re-derives the list of obligations from the
//! embedded scenario and plan (for v2 by re-running the sweep of the
//! `pairs/broad` witness), requires the records to be exactly that list
//! (same ids, kinds and agents), and re-checks every recorded verdict with
//! [`check::verify_verdict_advised`]: witnesses without search, counterexamples by a
//! rigorous evaluation at their instant. Only the time of a counterexample is
//! used; its recorded boxes are not believed. `detail` has exactly the
//! members above; `detail.window` is re-derived and must match; the rest of
//! `detail` is evidence only (see the certificate's `evidence` labels).

use std::collections::HashMap;

use rayon::prelude::*;
use serde_json::{json, Value};

pub use super::model::BULK_KIND;
use super::model::{ObligationRecord, ObligationVerdict};
use super::verify::{Proof, Rejection, WitnessChecker, WitnessOutcome};
use crate::check::{self, Counterexample, Problem, Verdict, Witness};

/// The per-agent kinds a v3 certificate may hold in bulk.
pub const BULK_KINDS: [&str; 5] = ["wellformed", "start", "reach-stay", "arena", "max-width"];

/// The witness a bulk record implies for `ob`: the slabs of its agent's tube
/// segments clipped to the window (one slab for an instant window), none
/// with a separation; `None` for a kind that is not held in bulk.
pub fn segment_witness(problem: &Problem, ob: &check::Obligation) -> Option<Witness> {
    use check::Kind as K;
    let (K::Wellformed { agent }
    | K::Start { agent }
    | K::ReachStay { agent }
    | K::Arena { agent }
    | K::MaxWidth { agent }) = ob.kind
    else {
        return None;
    };
    let [w0, w1] = ob.window;
    let slab = |t| check::SlabProof { t, sep: None };
    let slabs = if w0 == w1 {
        vec![slab([w0, w0])]
    } else {
        let clip = |s: &crate::tube::Segment| [s.t0().max(w0), s.t1().min(w1)];
        let segments = problem.tube(agent).segments().iter().map(clip);
        segments.filter(|t| t[0] < t[1]).map(slab).collect()
    };
    Some(Witness::Slabs { slabs })
}

/// The recorded verdict, typed (the counterexample or witness parsed).
fn verdict_of(rec: &ObligationRecord) -> Result<Verdict, String> {
    match rec.verdict {
        ObligationVerdict::Certified => serde_json::from_value::<Witness>(rec.witness.clone())
            .map(Verdict::Certified)
            .map_err(|e| format!("unreadable witness: {e}")),
        ObligationVerdict::Refuted => {
            let c = rec
                .detail
                .get("counterexample")
                .ok_or("a refuted record needs detail.counterexample")?;
            serde_json::from_value::<Counterexample>(c.clone())
                .map(Verdict::Refuted)
                .map_err(|e| format!("unreadable counterexample: {e}"))
        }
        ObligationVerdict::Inconclusive => {
            let w = rec
                .detail
                .get("unresolved")
                .ok_or("an inconclusive record needs detail.unresolved")?;
            serde_json::from_value::<check::Window>(w.clone())
                .map(Verdict::Inconclusive)
                .map_err(|e| format!("unreadable window: {e}"))
        }
    }
}

/// The `detail` of a record: an object with exactly the members of the
/// table above for its verdict; `window` must be the obligation's window
/// (re-derived from the scenario and plan), `slabs` a count. The
/// counterexample's `time` is re-checked by [`check::verify_verdict_advised`]; its
/// `boxes` and `reason`, the slab count and the unresolved window are
/// evidence only (certificate `evidence` labels), never shown as proof.
fn check_detail(rec: &ObligationRecord, ob: &check::Obligation) -> Result<(), String> {
    let Value::Object(d) = &rec.detail else {
        return Err("detail must be an object".into());
    };
    let extra = match rec.verdict {
        ObligationVerdict::Certified => None,
        ObligationVerdict::Refuted => Some("counterexample"),
        ObligationVerdict::Inconclusive => Some("unresolved"),
    };
    for k in d.keys() {
        if !(k == "window" || k == "slabs" || Some(k.as_str()) == extra) {
            return Err(format!(
                "detail has the member {:?}, which a {:?} record does not have",
                crate::term::sanitize(&crate::term::truncate(k, 100)),
                rec.verdict
            ));
        }
    }
    // Compared as numbers: canonical JSON writes 60.0 as 60, so a
    // certificate that went through canonical form (a DSSE payload) reads
    // back integers.
    let window = d.get("window").and_then(Value::as_array).and_then(|w| {
        let w: Option<Vec<f64>> = w.iter().map(Value::as_f64).collect();
        w.filter(|w| w.len() == 2)
    });
    if window.as_deref() != Some(&ob.window[..]) {
        return Err(format!(
            "detail.window is not the obligation's window {:?}",
            ob.window
        ));
    }
    if !d.get("slabs").is_some_and(Value::is_u64) {
        return Err("detail.slabs must be a count".into());
    }
    Ok(())
}

// The checkers the commands use, with the geometry's advice, and `verify
// --full`'s re-derivation (untrusted: they pass `GeometryAdvice` to the
// checker below, or only compare after it).
pub use super::advised::{FullRecheck, FullRecheckAdvised, TrustedWitnessChecker};
// Building records from a check's results (the producer's side).
pub use super::body::{record, records};

/// The witness checker of `tubecert verify`: the trusted checker, no search;
/// `advice` proposes the hull weights of convex obstacles' refutations
/// (re-proved, [`check::Advice`]).
#[derive(Clone, Copy)]
pub struct AdvisedWitnessChecker<'a> {
    /// The proposals for convex obstacles.
    pub advice: &'a dyn check::Advice,
}

impl WitnessChecker for AdvisedWitnessChecker<'_> {
    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        let Proof {
            scenario,
            plan,
            obligations,
        } = proof;
        let reject = |obligation: &str, detail: String| Rejection::WitnessRejected {
            obligation: obligation.to_string(),
            detail,
        };
        let problem = Problem::new(scenario, plan).map_err(|e| reject("", e.to_string()))?;
        // Layout: with a `pairs/broad` record (v2), the pairs are certified in
        // bulk and exactly the sweep's candidates have their own record;
        // without (v1), every pair has its own record. `verify` ties the
        // layout to the format (step 7).
        let bulk = obligations.iter().find(|r| r.id == check::bulk::ID);
        let required = match bulk {
            None => problem.obligations_v1(),
            Some(rec) => {
                if rec.verdict != ObligationVerdict::Certified {
                    return Err(reject(
                        &rec.id,
                        "pairs/broad must be certified by a sweep witness".into(),
                    ));
                }
                let witness = serde_json::from_value::<Witness>(rec.witness.clone())
                    .map_err(|e| reject(&rec.id, format!("unreadable witness: {e}")))?;
                let sweep =
                    check::verify_sweep(&problem, &witness).map_err(|m| reject(&rec.id, m))?;
                problem.obligations_for(&sweep)
            }
        };
        let by_id: HashMap<&str, &check::Obligation> =
            required.iter().map(|o| (o.id.as_str(), o)).collect();
        let (bulks, obligations): (Vec<&ObligationRecord>, Vec<&ObligationRecord>) =
            obligations.iter().partition(|r| r.kind == BULK_KIND);
        let held = held_in_bulk(&bulks, &obligations, &by_id).map_err(|(id, m)| reject(&id, m))?;
        if obligations.len() + held.len() != required.len() {
            let missing = required
                .iter()
                .find(|o| !obligations.iter().any(|r| r.id == o.id) && !held.contains(&o.id))
                .map(|o| format!("; no record for {}", o.id))
                .unwrap_or_default();
            return Err(reject(
                "",
                format!(
                    "the scenario and plan require {} obligations, the certificate records {}{missing}",
                    required.len(),
                    obligations.len() + held.len()
                ),
            ));
        }
        // Ids are unique (checked before this hook) and none held in bulk, so
        // equal counts and every record known means the records are exactly
        // the required list.
        let in_bulk = held.par_iter().map(|id| {
            let ob = by_id[id.as_str()];
            let witness = segment_witness(&problem, ob).expect("a bulk kind");
            check::verify_verdict_advised(&problem, ob, &Verdict::Certified(witness), self.advice)
                .map_err(|e| reject(id, e.to_string()))
        });
        in_bulk.collect::<Result<Vec<()>, Rejection>>()?;
        let outcomes: Vec<Result<(), Rejection>> = obligations
            .par_iter()
            .map(|rec| {
                let ob = by_id.get(rec.id.as_str()).ok_or_else(|| {
                    reject(
                        &rec.id,
                        "not an obligation of this scenario and plan".into(),
                    )
                })?;
                if rec.kind != ob.kind.name() || rec.agents != ob.agents {
                    return Err(reject(
                        &rec.id,
                        "kind or agents differ from the obligation".into(),
                    ));
                }
                if ob.kind == check::Kind::PairsBroad {
                    // re-checked above, once: the sweep is the costly part
                    return Ok(());
                }
                check_detail(rec, ob).map_err(|m| reject(&rec.id, m))?;
                let verdict = verdict_of(rec).map_err(|m| reject(&rec.id, m))?;
                check::verify_verdict_advised(&problem, ob, &verdict, self.advice)
                    .map_err(|e| reject(&rec.id, e.to_string()))
            })
            .collect();
        outcomes
            .into_iter()
            .collect::<Result<Vec<()>, Rejection>>()?;
        Ok(WitnessOutcome::Rechecked)
    }
}

/// The ids of the obligations the bulk records hold, each checked to be a
/// required obligation of the record's kind held nowhere else; an `Err`
/// names the record.
fn held_in_bulk(
    bulks: &[&ObligationRecord],
    own: &[&ObligationRecord],
    required: &HashMap<&str, &check::Obligation>,
) -> Result<std::collections::HashSet<String>, (String, String)> {
    let ids: std::collections::HashSet<&str> = own.iter().map(|r| r.id.as_str()).collect();
    let mut held = std::collections::HashSet::new();
    for rec in bulks {
        let fail = |m: String| (rec.id.clone(), m);
        let kind = rec
            .id
            .strip_prefix("bulk/")
            .filter(|k| BULK_KINDS.contains(k));
        let Some(kind) = kind else {
            return Err(fail(format!(
                "a bulk record's id is bulk/<kind> for a kind of {BULK_KINDS:?}"
            )));
        };
        if rec.verdict != ObligationVerdict::Certified
            || rec.detail != json!({})
            || rec.witness != json!({"by": "segments"})
        {
            return Err(fail(
                "a bulk record is certified, with detail {} and witness {\"by\": \"segments\"}"
                    .into(),
            ));
        }
        for a in &rec.agents {
            let id = format!("{kind}/{a}");
            let of_kind = required
                .get(id.as_str())
                .is_some_and(|o| o.kind.name() == kind);
            if !of_kind || ids.contains(id.as_str()) {
                return Err(fail(format!(
                    "{} is not a required obligation, or is held twice",
                    crate::term::sanitize(&crate::term::truncate(&id, 200))
                )));
            }
            if !held.insert(id) {
                return Err(fail(format!(
                    "agent {:?} named twice",
                    crate::term::sanitize(a)
                )));
            }
        }
    }
    Ok(held)
}
