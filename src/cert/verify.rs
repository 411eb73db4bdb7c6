//! Certificate verification (TRUSTED; docs/formats.md §3). Used by `tubecert verify`.
//!
//! [`verify_text`] believes nothing the file says about itself. In order:
//! 1. the text is strict JSON (the rules of [`crate::json::parse_strict`]:
//!    a duplicated key, which a lax reader would silently resolve, is a
//!    rejection), read straight into the canonical text of each top-level
//!    member ([`crate::canonical::canonical_members`]) without building a
//!    tree;
//! 2. it is an object whose `format` is [`CERTIFICATE_FORMAT`] (v2) or
//!    [`super::model::CERTIFICATE_FORMAT_V1`] (the version decides the verdict rule,
//!    whether `evidence` is required, and the pair layout: v2 certifies
//!    pairs in bulk with one `pairs/broad` record);
//! 3. the signature record is read, the canonical bytes of the body are
//!    joined, and the body's shape is read from them with unknown fields
//!    rejected (with their path) and every free-form part left as text
//!    ([`CertificateBody`]`<&RawValue>`); the signature is `ed25519` of 64
//!    bytes;
//! 4. `scenario.sha256` and `plan.sha256` are the SHA-256 of the canonical
//!    JSON of the embedded contents;
//! 5. the signature verifies (strictly) under one of the keys given — and
//!    only those: the embedded `key_id` only chooses among them. Steps 1–5
//!    are linear in the file and build nothing in proportion to it beyond
//!    its canonical text; nothing that grows faster (re-validation, name
//!    lookups, witnesses) runs before the signature holds, so a forged file
//!    costs about as much as reading it, in time and in memory; only then is
//!    the body read as values;
//! 6. the embedded scenario reads with the rules the obligations need
//!    ([`crate::scenario::read_normal`], `proofs/soundness.md` §6) and the embedded
//!    plan re-loads, both in normal form (re-serialising them gives the hashed bytes), the
//!    plan fits the scenario, and `plan.content.scenario` names it;
//! 7. the top-level `verdict` is the one the records give;
//!    `checker.settings` read strictly ([`read_settings`]); v2 and v3:
//!    `evidence` is exactly [`Evidence::current`];
//! 8. the records of the proof are consistent (name lookups through hash
//!    maps): `issued_at` well formed, unique obligation ids naming scenario
//!    agents, the pair layout of the format (bulk records in v3 only);
//! 9. what the certificate records beside the proof — the falsification
//!    campaign (evidence), the negotiation log (evidence) and the
//!    controller's side conditions — is checked by the plugged-in
//!    [`WitnessChecker::evidence`] (the commands' checkers run
//!    `cert::evidence`, outside the trusted core: it can only refuse,
//!    `proofs/soundness.md` §8);
//! 10. the obligations are re-checked from their witnesses by the
//!     [`WitnessChecker`] plugged in.
//!
//! The signed bytes are the canonical JSON of the body **as received** (the
//! document minus `signature`), never of a re-serialised struct, so a
//! field the typed reader might normalise cannot slip past the signature;
//! the typed readings are of those same bytes.
//! Every string from the file that reaches a message is sanitized for the
//! terminal ([`crate::term`]). A policy ([`super::policy`]) is applied by
//! the caller on the [`Verified`] result.

use base64::Engine as _;
use ed25519_dalek::{Signature, VerifyingKey};
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::key_id::key_id;
use super::model::{
    CertificateBody, Evidence, FormatVersion, ObligationRecord, SignatureRecord,
    CERTIFICATE_FORMAT, SIGNATURE_ALG,
};
use crate::canonical::{canonical_members, TextError};
use crate::json::StrictJsonError;
use crate::plan::Plan;
use crate::scenario::{self, Scenario};
use serde_json::value::RawValue;

// The checker that checks nothing (and says so), for callers that only
// need the signature and consistency checks.
pub use super::advised::NoWitnessChecker;

/// Why a certificate was rejected. Each variant is one reason; its stable
/// machine-readable name and its message for people are in
/// [`crate::explain`], outside the trusted core.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rejection {
    /// Not one well-formed JSON document (syntax, size, nesting, encoding).
    Syntax {
        /// The reader's message.
        detail: String,
    },
    /// An object has a key twice.
    DuplicateKey {
        /// The key.
        key: String,
        /// Path of the object.
        path: String,
    },
    /// Not a JSON object, or `format` is missing or not [`CERTIFICATE_FORMAT`].
    BadFormat {
        /// What was found.
        found: String,
    },
    /// No `signature` member.
    MissingSignature,
    /// A member the format does not have.
    UnknownField {
        /// Its path, e.g. `tool.comment`.
        path: String,
    },
    /// A member of the wrong type, or a missing one.
    BadField {
        /// Its path.
        path: String,
        /// What is wrong.
        detail: String,
    },
    /// `signature.alg` is not `ed25519`.
    UnsupportedAlgorithm {
        /// The algorithm named.
        alg: String,
    },
    /// `signature.value` is not standard base64 of 64 bytes.
    MalformedSignature {
        /// What is wrong.
        detail: String,
    },
    /// The body has no canonical JSON form, so no signature can be over it.
    NotCanonical {
        /// The encoder's reason.
        detail: String,
    },
    /// `scenario.sha256` is not the hash of the embedded scenario.
    ScenarioHashMismatch {
        /// As recorded.
        recorded: String,
        /// Of the content.
        computed: String,
    },
    /// `plan.sha256` is not the hash of the embedded plan.
    PlanHashMismatch {
        /// As recorded.
        recorded: String,
        /// Of the content.
        computed: String,
    },
    /// The embedded scenario does not validate.
    BadScenario {
        /// The loader's issues.
        detail: String,
    },
    /// The embedded plan does not load.
    BadPlan {
        /// The loader's issue.
        detail: String,
    },
    /// The embedded plan is not a plan for the embedded scenario.
    PlanScenarioMismatch {
        /// Why.
        detail: String,
    },
    /// The records contradict each other (or the verdict does not follow).
    Inconsistent {
        /// What.
        what: String,
    },
    /// Signed (per its `key_id`) by a key not given to verify, and no given
    /// key verifies the signature.
    UnknownKey {
        /// The recorded key id.
        key_id: String,
    },
    /// A given key verifies the signature, but the recorded `key_id` names
    /// another key.
    KeyIdMismatch {
        /// As recorded.
        recorded: String,
        /// Of the key that verifies.
        actual: String,
    },
    /// The signature does not verify under the key it names.
    BadSignature {
        /// The key tried.
        key_id: String,
    },
    /// (Authentic certificate) the recorded side conditions differ from
    /// those the trusted kernel recomputes from the scenario and plan.
    SideConditionMismatch {
        /// Which agent or entry, and how.
        detail: String,
    },
    /// (v3) the bound campaign ran against another scenario or plan, with
    /// another seed or adversary, or its counts do not add up.
    CampaignMismatch {
        /// What differs.
        detail: String,
    },
    /// (v2) the `evidence` labels are not those of this format.
    BadEvidence {
        /// What differs.
        detail: String,
    },
    /// The certificate is authentic and consistent, but the verifier's
    /// policy demands more (see [`super::policy`]).
    PolicyViolation {
        /// Every unmet demand, `; `-separated.
        detail: String,
    },
    /// The witness checker refuted an obligation's record.
    WitnessRejected {
        /// The obligation id.
        obligation: String,
        /// The checker's reason.
        detail: String,
    },
}

/// What the witness re-check said about an authentic, consistent certificate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WitnessOutcome {
    /// Every obligation's recorded verdict was re-established from its
    /// witness, and the obligations are all those the scenario requires.
    Rechecked,
    /// No re-check was done (no checker plugged in).
    NotRechecked {
        /// Why.
        why: String,
    },
}

/// The hook for the trusted witness checker of `src/check/`.
///
/// Called only on an authentic certificate (signature verified, hashes
/// matching, scenario and plan re-loaded and fitting). The implementation
/// must confirm that `obligations` is the complete list the scenario
/// requires, and that each recorded verdict follows from its witness on
/// `plan` with the trusted kernel, without search; any failure is an `Err`
/// naming the obligation.
pub trait WitnessChecker {
    /// Re-checks the obligation records.
    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection>;

    /// Checks what the certificate records beside its proof (step 9): the
    /// falsification campaign, the negotiation log and the side conditions.
    /// None is a safety claim, so these checks are not the kernel's: they
    /// can only refuse an authentic certificate, before [`Self::recheck`].
    /// The commands' checkers run `cert::evidence::check`
    /// (`proofs/soundness.md` §8); by default nothing is checked.
    fn evidence(&self, _certificate: &Authentic<'_>) -> Result<(), Rejection> {
        Ok(())
    }
}

/// An authentic certificate as the trusted checks have read it (signature,
/// hashes, normal forms and the proof's records checked), for the evidence
/// checks of step 9.
#[derive(Debug, Clone, Copy)]
pub struct Authentic<'a> {
    /// The body, typed, its embedded documents `null`.
    pub body: &'a CertificateBody,
    /// The re-loaded scenario.
    pub scenario: &'a Scenario,
    /// The re-loaded plan.
    pub plan: &'a Plan,
    /// The SHA-256 of each tube's canonical JSON, in plan order.
    pub tube_hashes: &'a [String],
    /// The format version.
    pub version: FormatVersion,
}

/// What [`WitnessChecker::recheck`] re-checks: the obligation records, on
/// the scenario and plan they are about.
#[derive(Debug, Clone, Copy)]
pub struct Proof<'a> {
    /// The re-loaded scenario.
    pub scenario: &'a Scenario,
    /// The re-loaded plan.
    pub plan: &'a Plan,
    /// The obligation records, as the certificate lists them.
    pub obligations: &'a [ObligationRecord],
}

/// Any function of the right shape is a witness checker, so a caller can
/// plug in `|proof: Proof<'_>| …` directly.
impl<F> WitnessChecker for F
where
    F: Fn(Proof<'_>) -> Result<WitnessOutcome, Rejection>,
{
    fn recheck(&self, proof: Proof<'_>) -> Result<WitnessOutcome, Rejection> {
        self(proof)
    }
}

/// An accepted certificate.
#[derive(Debug, Clone)]
pub struct Verified {
    /// Its format version.
    pub version: FormatVersion,
    /// The checker settings it records, read strictly.
    pub settings: crate::check::Settings,
    /// The body, typed, with `scenario.content` and `plan.content` left
    /// `null`: the embedded documents are `scenario` and `plan` below,
    /// re-loaded from the signed text and proved to be in normal form (their
    /// `to_json_value` is the signed content).
    pub body: CertificateBody,
    /// The re-loaded scenario.
    pub scenario: Scenario,
    /// The re-loaded plan.
    pub plan: Plan,
    /// Key id of the given key that verified the signature.
    pub key_id: String,
    /// What the witness checker said.
    pub witnesses: WitnessOutcome,
}

impl From<TextError> for Rejection {
    fn from(e: TextError) -> Rejection {
        match e {
            TextError::Json(StrictJsonError::DuplicateKey { key, path }) => {
                Rejection::DuplicateKey { key, path }
            }
            TextError::Json(other) => Rejection::Syntax {
                detail: other.to_string(),
            },
            TextError::Canonical(e) => Rejection::NotCanonical {
                detail: e.to_string(),
            },
        }
    }
}

/// Typed reading with the path of the first problem; `prefix` is the path
/// of `value` in the certificate.
pub(crate) fn typed<T: DeserializeOwned>(value: &Value, prefix: &str) -> Result<T, Rejection> {
    serde_path_to_error::deserialize(value).map_err(|e| typed_error(e, prefix))
}

/// Typed reading of JSON text with the path of the first problem (serde's
/// position suffix, which would point into the canonical text, is dropped).
fn typed_text<'a, T: serde::Deserialize<'a>>(text: &'a str, prefix: &str) -> Result<T, Rejection> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = serde_path_to_error::deserialize(&mut de).map_err(|e| typed_error(e, prefix))?;
    de.end().map_err(|e| Rejection::Syntax {
        detail: e.to_string(),
    })?;
    Ok(value)
}

fn typed_error(e: serde_path_to_error::Error<serde_json::Error>, prefix: &str) -> Rejection {
    {
        let inner = e.path().to_string();
        let path = match (prefix.is_empty(), inner.as_str()) {
            (true, _) => inner.clone(),
            (false, ".") => prefix.to_string(),
            (false, _) => format!("{prefix}.{inner}"),
        };
        let inner = e.inner();
        let full = inner.to_string();
        let suffix = format!(" at line {} column {}", inner.line(), inner.column());
        let msg = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
        if let Some(rest) = msg.strip_prefix("unknown field `") {
            // serde_path_to_error's path normally ends with the unknown key;
            // append it if a serde version stops at the enclosing object.
            let name = rest.split('`').next().unwrap_or_default();
            let path = if path == "." || path.is_empty() {
                name.to_string()
            } else if path == name || path.ends_with(&format!(".{name}")) {
                path
            } else {
                format!("{path}.{name}")
            };
            Rejection::UnknownField {
                path: crate::term::sanitize(&crate::term::truncate(&path, 200)),
            }
        } else {
            Rejection::BadField {
                path: crate::term::sanitize(&crate::term::truncate(&path, 200)),
                detail: crate::term::sanitize(&crate::term::truncate(&msg, 400)),
            }
        }
    }
}

pub(crate) fn decode_signature(value: &str) -> Result<Signature, Rejection> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(value)
        .map_err(|e| Rejection::MalformedSignature {
            detail: format!("not standard padded base64: {e}"),
        })?;
    let array: [u8; 64] =
        bytes
            .as_slice()
            .try_into()
            .map_err(|_| Rejection::MalformedSignature {
                detail: format!("{} bytes, an Ed25519 signature has 64", bytes.len()),
            })?;
    Ok(Signature::from_bytes(&array))
}

fn inconsistent(what: impl Into<String>) -> Rejection {
    Rejection::Inconsistent { what: what.into() }
}

/// Verifies certificate text against the trusted `keys` (see the module
/// documentation for every step).
pub fn verify_text(
    text: &str,
    keys: &[VerifyingKey],
    checker: &dyn WitnessChecker,
) -> Result<Verified, Rejection> {
    // 1-2. Strict JSON read straight into the canonical text of each
    // top-level member (linear time; no tree, so memory stays a small
    // multiple of the file whatever its shape), an object, format first (a
    // future format is named as such).
    let members = canonical_members(text)?.ok_or_else(|| Rejection::BadFormat {
        found: "not a JSON object".into(),
    })?;
    let version = match members.get("format").map(serde_json::from_str::<String>) {
        Some(Ok(s)) => FormatVersion::of(&s).ok_or_else(|| Rejection::BadFormat {
            found: format!("format is {:?}", crate::term::sanitize(&s)),
        })?,
        Some(Err(_)) => {
            return Err(Rejection::BadFormat {
                found: "format is not a string".into(),
            })
        }
        None => {
            return Err(Rejection::BadFormat {
                found: "no `format` member".into(),
            })
        }
    };
    // 3. Split off the signature; the canonical rest, as received, is what
    // was signed. The body's shape is read from those bytes with the
    // free-form parts left as text (`&RawValue`): unknown fields are
    // rejected with their path, and nothing proportional to the content is
    // built before the signature holds.
    let signature_text = members
        .get("signature")
        .ok_or(Rejection::MissingSignature)?;
    let signature: SignatureRecord = typed_text(signature_text, "signature")?;
    let signed = members.canonical_without("signature");
    drop(members);
    let shape: CertificateBody<&RawValue, &RawValue> = typed_text(&signed, "")?;
    // 4.
    if signature.alg != SIGNATURE_ALG {
        return Err(Rejection::UnsupportedAlgorithm { alg: signature.alg });
    }
    let sig = decode_signature(&signature.value)?;
    // 5. Hashes of the embedded documents. Linear work, like the signature
    // itself. `signed` is canonical, so each member's text in it is that
    // member's canonical text: it is hashed as it is, not written again.
    let hash = |raw: &RawValue| crate::canonical::sha256_hex(raw.get().as_bytes());
    let scenario_hash = hash(shape.scenario.content);
    if scenario_hash != shape.scenario.sha256 {
        return Err(Rejection::ScenarioHashMismatch {
            recorded: shape.scenario.sha256.clone(),
            computed: scenario_hash,
        });
    }
    let plan_hash = hash(shape.plan.content);
    if plan_hash != shape.plan.sha256 {
        return Err(Rejection::PlanHashMismatch {
            recorded: shape.plan.sha256.clone(),
            computed: plan_hash,
        });
    }
    // 7. The signature, under the given keys only; the recorded key id
    // chooses the first to try. Nothing that costs more than linear time in
    // the file, or builds anything in proportion to it, runs before this.
    let recorded = &signature.key_id;
    let mut order: Vec<&VerifyingKey> = keys.iter().filter(|k| key_id(k) == *recorded).collect();
    let named_given = !order.is_empty();
    order.extend(keys.iter().filter(|k| key_id(k) != *recorded));
    let verifier = order
        .into_iter()
        .find(|k| k.verify_strict(signed.as_bytes(), &sig).is_ok());
    let verifier = match verifier {
        Some(k) => k,
        None if named_given => {
            return Err(Rejection::BadSignature {
                key_id: crate::term::sanitize(recorded),
            })
        }
        None => {
            return Err(Rejection::UnknownKey {
                key_id: crate::term::sanitize(recorded),
            })
        }
    };
    let actual = key_id(verifier);
    if actual != *recorded {
        return Err(Rejection::KeyIdMismatch {
            recorded: crate::term::sanitize(recorded),
            actual,
        });
    }
    if let Some(spki) = &signature.spki_sha256 {
        let actual = super::key_id::spki_key_id(verifier);
        if *spki != actual {
            return Err(Rejection::KeyIdMismatch {
                recorded: crate::term::sanitize(spki),
                actual,
            });
        }
    }
    // 8. Re-load what was hashed (authentic from here on: the checks below
    // catch a signer's mistakes or lies, not a forger's). The embedded
    // documents are read once, straight from their signed text, into the
    // scenario and the plan (a `Value` tree of a plan costs some 8 times its
    // text); then the signed bytes are dropped, and the rest of the body is
    // typed from them as they were with the two documents left `null`. So
    // the file, the signed bytes and the typed body are never held at once.
    let rest = without_contents(&signed, &shape);
    let scenario = scenario::read_normal(shape.scenario.content.get()).map_err(|e| match e {
        // not the normal form's shape (a field left out, a `defaults` table)
        scenario::ScenarioError::Parse(i) => {
            inconsistent(format!("scenario.content is not in normal form ({i})"))
        }
        e => Rejection::BadScenario {
            detail: e.to_string().replace('\n', "; "),
        },
    })?;
    if scenario.canonical_sha256() != scenario_hash {
        return Err(inconsistent(
            "scenario.content is not in normal form (it re-validates to a different scenario)",
        ));
    }
    // The plan's normal form is hashed as it is written (no tree): the same
    // canonical bytes, or the certificate is rejected. Each tube's hash is
    // kept for the campaign's records.
    let plan = Plan::from_json_str(shape.plan.content.get()).map_err(|e| Rejection::BadPlan {
        detail: e.to_string(),
    })?;
    drop(shape);
    drop(signed);
    let body: CertificateBody = typed_text(&rest, "")?;
    drop(rest);
    let (normal_hash, tube_hashes) =
        plan.canonical_sha256s()
            .map_err(|e| Rejection::NotCanonical {
                detail: e.to_string(),
            })?;
    if normal_hash != plan_hash {
        return Err(inconsistent(
            "plan.content is not in normal form (it re-loads to a different plan)",
        ));
    }
    plan.validate_against(&scenario)
        .map_err(|e| Rejection::PlanScenarioMismatch {
            detail: e.to_string(),
        })?;
    if plan.scenario != scenario.name {
        return Err(Rejection::PlanScenarioMismatch {
            detail: format!(
                "plan.content.scenario is {:?} but the embedded scenario is {:?}",
                crate::term::sanitize(&plan.scenario),
                crate::term::sanitize(&scenario.name)
            ),
        });
    }
    // 9. The verdict follows from the records; settings, evidence labels,
    // consistency, side conditions.
    let derived = body.derived_verdict();
    if derived != body.verdict {
        return Err(inconsistent(format!(
            "verdict is {} but the obligations, side conditions and falsification campaign give {derived}",
            body.verdict
        )));
    }
    let settings = read_settings(&body.checker.settings, version)?;
    if version >= FormatVersion::V2 {
        check_evidence(&body)?;
    }
    check_consistency(&body, &scenario, version)?;
    // 9. What the certificate records beside the proof, by the checker's
    // own rules (untrusted: it can only refuse).
    checker.evidence(&Authentic {
        body: &body,
        scenario: &scenario,
        plan: &plan,
        tube_hashes: &tube_hashes,
        version,
    })?;
    // 10.
    let witnesses = checker.recheck(Proof {
        scenario: &scenario,
        plan: &plan,
        obligations: &body.obligations,
    })?;
    Ok(Verified {
        version,
        settings,
        body,
        scenario,
        plan,
        key_id: actual,
        witnesses,
    })
}

/// `signed` with the text of `scenario.content` and `plan.content` (slices
/// of it, as `shape` borrows them) replaced by `null`.
fn without_contents(signed: &str, shape: &CertificateBody<&RawValue, &RawValue>) -> String {
    let at = |text: &str| text.as_ptr() as usize - signed.as_ptr() as usize;
    let mut cut = [shape.scenario.content.get(), shape.plan.content.get()];
    cut.sort_by_key(|c| at(c));
    let (a, b) = (at(cut[0]), at(cut[1]));
    let (a_end, b_end) = (a + cut[0].len(), b + cut[1].len());
    [
        &signed[..a],
        "null",
        &signed[a_end..b],
        "null",
        &signed[b_end..],
    ]
    .concat()
}

/// The checker settings a certificate records, read strictly (unknown or
/// missing members are rejections naming `checker.settings.…`). `verify
/// --full` re-derives with exactly these.
///
/// v2 records the work budget `max_work` (required). v1 checkers had none:
/// in a v1 certificate the member is optional, and without it the
/// certificate is re-derived with no work limit (`u64::MAX`), as it was
/// made.
pub fn read_settings(
    settings: &Value,
    version: FormatVersion,
) -> Result<crate::check::Settings, Rejection> {
    let s: crate::check::Settings = match version {
        FormatVersion::V2 | FormatVersion::V3 => typed(settings, "checker.settings")?,
        FormatVersion::V1 => {
            // no work budget in v1: re-derived without a work limit
            let mut v1 = settings.clone();
            if let Some(m) = v1.as_object_mut() {
                m.entry("max_work").or_insert(Value::from(u64::MAX));
            }
            typed(&v1, "checker.settings")?
        }
    };
    // A certificate that records no whole-check budget (v1, v2) is
    // re-derived under the default one, so that the work of `verify --full`
    // is bounded for every certificate (a re-derivation the budget stops is
    // inconclusive, and then differs from the record).
    let mut s = s;
    s.total_work_per_unit = s
        .total_work_per_unit
        .or(Some(crate::check::DEFAULT_TOTAL_WORK_PER_UNIT));
    let bad = |path: &str, detail: &str| Rejection::BadField {
        path: format!("checker.settings.{path}"),
        detail: detail.to_string(),
    };
    if !(s.min_slab.is_finite() && s.min_slab >= 0.0) {
        return Err(bad("min_slab", "must be a finite number ≥ 0"));
    }
    if !(s.conflict_resolution.is_finite() && s.conflict_resolution >= 0.0) {
        return Err(bad("conflict_resolution", "must be a finite number ≥ 0"));
    }
    Ok(s)
}

/// v2: the labels must be exactly those of the format.
fn check_evidence(body: &CertificateBody) -> Result<(), Rejection> {
    let want = Evidence::current();
    match &body.evidence {
        None => Err(Rejection::BadEvidence {
            detail: "a v2 certificate needs the `evidence` member".into(),
        }),
        Some(e) if *e != want => Err(Rejection::BadEvidence {
            detail: format!(
                "they are not the labels of {CERTIFICATE_FORMAT} (expected {})",
                serde_json::to_string(&want).expect("labels serialise")
            ),
        }),
        Some(_) => Ok(()),
    }
}

/// Step 8: the records of the proof agree with each other and with the
/// scenario. Lookups by name go through hash maps, so the work is linear in
/// the file.
fn check_consistency(
    body: &CertificateBody,
    scenario: &Scenario,
    version: FormatVersion,
) -> Result<(), Rejection> {
    use std::collections::HashSet;
    let name = |s: &str| crate::term::sanitize(&crate::term::truncate(s, 200));
    if super::timestamp::fields(&body.issued_at).is_none() {
        return Err(inconsistent(format!(
            "issued_at {:?} is not of the form YYYY-MM-DDTHH:MM:SSZ",
            name(&body.issued_at)
        )));
    }
    // the pair layout is the format's: v2 certifies pairs in bulk
    let bulk = body
        .obligations
        .iter()
        .any(|o| o.id == crate::check::bulk::ID);
    if version < FormatVersion::V3 && bulk != (version == FormatVersion::V2) {
        return Err(inconsistent(format!(
            "a {} certificate {} a pairs/broad record",
            name(&body.format),
            if bulk { "cannot have" } else { "must have" }
        )));
    }
    let in_bulk = body
        .obligations
        .iter()
        .any(|o| o.kind == super::model::BULK_KIND);
    if in_bulk && version < FormatVersion::V3 {
        return Err(inconsistent(format!(
            "a {} certificate cannot have bulk records",
            name(&body.format)
        )));
    }
    let agents: HashSet<&str> = scenario.agents.iter().map(|a| a.name.as_str()).collect();
    let mut ids = HashSet::new();
    for (i, o) in body.obligations.iter().enumerate() {
        if !ids.insert(o.id.as_str()) {
            return Err(inconsistent(format!(
                "obligations[{i}]: id {:?} appears twice",
                name(&o.id)
            )));
        }
        if o.agents.is_empty() {
            return Err(inconsistent(format!(
                "obligations[{i}] ({}): names no agent",
                name(&o.id)
            )));
        }
        if let Some(a) = o.agents.iter().find(|a| !agents.contains(a.as_str())) {
            return Err(inconsistent(format!(
                "obligations[{i}] ({}): no agent {:?} in the scenario",
                name(&o.id),
                name(a)
            )));
        }
    }
    Ok(())
}
