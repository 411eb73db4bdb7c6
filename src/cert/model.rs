//! The certificate format `tubecert-certificate/v3` (docs/formats.md §3), field by
//! field; `verify` still reads `tubecert-certificate/v2` (no bulk records, no
//! `falsification.campaign`) and `tubecert-certificate/v1` (also without
//! `evidence` and `falsification.adversary`, with the v1 verdict rule). This module defines the body that `certify` fills in and
//! [`super::sign()`] signs, and that [`super::verify`] reads back with every
//! unknown field rejected.
//!
//! A certificate is one JSON object: the **body** members below plus
//! `signature`. The signature is Ed25519 over the RFC 8785 canonical JSON
//! ([`crate::canonical`]) of the body — the object *without* its
//! `signature` member — so any formatting or member order of the file
//! verifies, and any change of a value does not.
//!
//! ```text
//! {
//!   "format": "tubecert-certificate/v3",
//!   "tool": { "name": "tubecert", "version": "0.1.0" },
//!   "issued_at": "2023-11-14T22:13:20Z",
//!   "scenario": { "sha256": "…", "content": { …normalised scenario… } },
//!   "plan": { "sha256": "…", "content": { …tubecert-plan/v1… } },
//!   "checker": { "settings": { … } },
//!   "obligations": [ { "id": "pair/robot-1/robot-2", "kind": "pair",
//!                      "agents": ["robot-1", "robot-2"], "verdict": "certified",
//!                      "detail": { … }, "witness": { … } }, … ],
//!   "side_conditions": [ { … }, … ],
//!   "falsification": { "seed": "1234", "cases": 256, "failed": 0,
//!                      "agents": [ { … }, … ], "counterexamples": [],
//!                      "adversary": "all" },
//!   "evidence": { "proved": [ … ], "re_derived": [ … ], "evidence_only": [ … ] },
//!   "verdict": "certified",
//!   "signature": { "alg": "ed25519", "key_id": "sha256:…", "value": "…base64…" }
//! }
//! ```
//!
//! | member | meaning |
//! |---|---|
//! | `format` | [`CERTIFICATE_FORMAT`] (v3), [`CERTIFICATE_FORMAT_V2`] or [`CERTIFICATE_FORMAT_V1`]; anything else is rejected before any other check |
//! | `tool.name`, `tool.version` | the program that issued it (`tubecert`, its crate version) |
//! | `issued_at` | RFC 3339 UTC with whole seconds, `YYYY-MM-DDTHH:MM:SSZ`; from `SOURCE_DATE_EPOCH` when set ([`crate::cert::time`]) |
//! | `scenario.content` | the normalised scenario, [`crate::scenario::Scenario::to_json_value`]: every default explicit |
//! | `scenario.sha256` | lower-case hex SHA-256 of the canonical JSON of `scenario.content` (= [`crate::scenario::Scenario::canonical_sha256`]) |
//! | `plan.content` | the plan checked, [`crate::plan::Plan::to_json_value`] (`tubecert-plan/v1`) |
//! | `plan.sha256` | lower-case hex SHA-256 of the canonical JSON of `plan.content` |
//! | `checker.settings` | the checker's settings `{max_depth, min_slab, max_slabs, max_work, conflict_resolution}` (`check::Settings`; `max_work` is the work budget per obligation, v2 only), as the checker writes them; read strictly by `verify` |
//! | `obligations[]` | one [`ObligationRecord`] per obligation: `id` (e.g. `obstacle/robot-1/pillar`), `kind` (`wellformed`, `max-width`, `start`, `window`, `reach-stay`, `arena`, `obstacle`, `pair`), `agents` involved, `verdict` (`certified` / `refuted` / `inconclusive`), `detail` (counterexample or window, checker-defined), `witness` (what lets `verify` re-check the claim without search, checker-defined) |
//! | `obligations[]` (v3 bulk) | `{"id": "bulk/<kind>", "kind": "bulk", "agents": [...], "verdict": "certified", "detail": {}, "witness": {"by": "segments"}}`: the obligation `<kind>/<a>` of every agent named, each certified on its tube's segments ([`crate::cert::obligations`]) |
//! | `side_conditions[]` | the side conditions of docs/design.md §3.3 (wall speed, input bound, sampled-data hint), one object per agent, as [`crate::check::side`] writes them; `verify` recomputes them from the scenario and plan and requires equality (`side-condition-mismatch`) |
//! | `falsification.seed` | the campaign's seed, a `u64` written as a decimal **string** (canonical JSON numbers are doubles, exact only up to 2^53) |
//! | `falsification.cases` | number of simulated cases run |
//! | `falsification.failed` | how many of them left their tube; `0` ⇔ `counterexamples` is empty |
//! | `falsification.agents[]` | per-agent summary (cases, worst normalised error, …), as the falsifier writes it |
//! | `falsification.counterexamples[]` | failing cases, shrunk, replayable, as the falsifier writes them |
//! | `falsification.adversary` | (v2) the campaign's adversary: `random`, `push-out`, `chatter` or `all` |
//! | `falsification.campaign` | (v3) [`CampaignBinding`]: the campaign report's hash, the hashes it ran against, seed, cases per agent, failed regressions, adversary, settings |
//! | `evidence` | (v2) always [`Evidence::current`]: which fields are proved (`obligations[].verdict`), re-derived by `verify` (hashes, side conditions, windows, counterexample times, verdict), or **evidence only** (the falsification campaign, the negotiation log, slab counts, counterexample boxes and reasons, unresolved windows) — signed, checked for internal consistency, never proof |
//! | `verdict` | v2: [`derive_verdict_v2`]; v1: [`derive_verdict`]. `certified` only if there is at least one obligation, every obligation is `certified`, no case failed (and, v2, no side condition fails or is undecided); else `refuted` if an obligation is refuted, else `falsified` if a case failed, else `inconclusive`; (v2) what would be `certified` is `conditions-fail` if a side condition fails and `inconclusive` if one is undecided |
//! | `signature.alg` | always `ed25519` |
//! | `signature.key_id` | `sha256:` + hex SHA-256 of the signer's raw 32-byte public key; a hint for choosing among the keys given to `verify`, never a reason to trust |
//! | `signature.spki_sha256` | optional: `SHA256:` + hex SHA-256 of the signer's DER SubjectPublicKeyInfo (`openssl pkey -pubin -in PUB.pem -outform DER \| sha256sum`); a hint that must match the verifying key when present |
//! | `signature.value` | standard base64 (with padding) of the 64-byte Ed25519 signature of the canonical body |
//!
//! The parts whose shape belongs to other modules (`witness`, `detail`,
//! `checker.settings`, side conditions, per-agent summaries,
//! counterexamples) are kept here as plain JSON values; their owners
//! convert to and from them.

use serde::{Deserialize, Serialize};
use serde_json::Value;

pub use super::body::{default_seed, BodyError};

/// The format tag of the certificates `certify` writes.
pub const CERTIFICATE_FORMAT: &str = CERTIFICATE_FORMAT_V3;

/// Version 3: v2 plus per-agent obligations certified in bulk (one
/// `bulk/<kind>` record per kind, [`crate::cert::obligations::BULK_KINDS`])
/// and the campaign bound (`falsification.campaign`, [`CampaignBinding`]).
pub const CERTIFICATE_FORMAT_V3: &str = "tubecert-certificate/v3";

/// Version 2: evidence labels, side conditions in the verdict, pairs
/// certified in bulk by one `pairs/broad` record (sweep witness) with
/// `pair/<a>/<b>` records only for the sweep's candidate pairs.
pub const CERTIFICATE_FORMAT_V2: &str = "tubecert-certificate/v2";

/// The previous format tag, still read by `verify` (no `evidence` member,
/// the side conditions do not enter the verdict, see [`derive_verdict`]).
pub const CERTIFICATE_FORMAT_V1: &str = "tubecert-certificate/v1";

/// The certificate format versions `verify` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum FormatVersion {
    /// `tubecert-certificate/v1`.
    V1,
    /// `tubecert-certificate/v2`.
    V2,
    /// `tubecert-certificate/v3`.
    V3,
}

impl FormatVersion {
    /// The version a `format` tag names, if any.
    pub fn of(tag: &str) -> Option<FormatVersion> {
        match tag {
            CERTIFICATE_FORMAT_V1 => Some(FormatVersion::V1),
            CERTIFICATE_FORMAT_V2 => Some(FormatVersion::V2),
            CERTIFICATE_FORMAT_V3 => Some(FormatVersion::V3),
            _ => None,
        }
    }
}

/// JSON Schema of the certificate format (`tubecert schema certificate`).
pub const SCHEMA: &str = include_str!("certificate.schema.json");

/// The kind of a bulk record (v3, [`crate::cert::obligations`]).
pub const BULK_KIND: &str = "bulk";

/// The only signature algorithm.
pub const SIGNATURE_ALG: &str = "ed25519";

/// The certificate body: everything that is signed.
///
/// `V` holds the free-form parts (embedded documents, `detail`, `witness`,
/// settings, side conditions, falsification summaries): [`Value`] for the
/// body a producer fills in and `verify` reads once the signature holds;
/// `&RawValue` (their text) for the shape `verify` reads before, so
/// nothing proportional to a forger's content is built ([`super::verify`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CertificateBody<V = Value, A = Vec<String>> {
    /// [`CERTIFICATE_FORMAT_V2`] when the pairs are certified in bulk (a
    /// `pairs/broad` record), else [`CERTIFICATE_FORMAT_V1`].
    pub format: String,
    /// The issuing program.
    pub tool: Tool,
    /// `YYYY-MM-DDTHH:MM:SSZ`.
    pub issued_at: String,
    /// The normalised scenario and its hash.
    pub scenario: Embedded<V>,
    /// The plan and its hash.
    pub plan: Embedded<V>,
    /// The checker's settings.
    pub checker: Checker<V>,
    /// Every obligation with its verdict and witness.
    pub obligations: Vec<ObligationRecord<V, A>>,
    /// Side conditions, as the checker writes them.
    pub side_conditions: Vec<V>,
    /// The falsification campaign.
    pub falsification: FalsificationRecord<V>,
    /// v2: which parts are proved, re-derived by `verify`, or evidence only
    /// (always [`Evidence::current`]); absent in v1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub evidence: Option<Evidence>,
    /// The overall verdict, [`derive_verdict`] (v1) or [`derive_verdict_v2`]
    /// (v2) of the above.
    pub verdict: CertificateVerdict,
}

/// `evidence {proved, re_derived, evidence_only}` (v2): the label that says,
/// in the signed body, what a reader may believe of each part. `verify`
/// requires exactly [`Evidence::current`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Evidence {
    /// Claims proved by the interval kernel and re-checked by `verify` from
    /// their witnesses.
    pub proved: Vec<String>,
    /// Claims `verify` recomputes from the scenario and plan and compares.
    pub re_derived: Vec<String>,
    /// Signed but not proved: tested or reported by untrusted producers;
    /// `verify` checks only their internal consistency.
    pub evidence_only: Vec<String>,
}

impl Evidence {
    /// The labels of this version of tubecert.
    pub fn current() -> Evidence {
        let v = |xs: &[&str]| xs.iter().map(|x| x.to_string()).collect();
        Evidence {
            proved: v(&["obligations[].verdict"]),
            re_derived: v(&[
                "scenario.sha256",
                "plan.sha256",
                "side_conditions",
                "obligations[].detail.window",
                "obligations[].detail.counterexample.time",
                "verdict",
            ]),
            evidence_only: v(&[
                "falsification",
                "plan.content.negotiation",
                "obligations[].detail.slabs",
                "obligations[].detail.counterexample.boxes",
                "obligations[].detail.counterexample.reason",
                "obligations[].detail.unresolved",
            ]),
        }
    }
}

/// `tool {name, version}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tool {
    /// `tubecert`.
    pub name: String,
    /// The crate version.
    pub version: String,
}

/// An embedded document with the SHA-256 of its canonical JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Embedded<V = Value> {
    /// Lower-case hex SHA-256 of the RFC 8785 canonical JSON of `content`.
    pub sha256: String,
    /// The document.
    pub content: V,
}

/// `checker {settings}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checker<V = Value> {
    /// As the checker writes them.
    pub settings: V,
}

/// The verdict of one obligation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObligationVerdict {
    /// Proved for every time of its range.
    Certified,
    /// Certainly violated somewhere (see `detail`).
    Refuted,
    /// Neither proved nor refuted within the checker's limits (see `detail`).
    Inconclusive,
}

/// One obligation of docs/design.md §3.3.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObligationRecord<V = Value, A = Vec<String>> {
    /// Unique id, e.g. `pair/robot-1/robot-2`.
    pub id: String,
    /// `wellformed`, `max-width`, `start`, `window`, `reach-stay`, `arena`,
    /// `obstacle` or `pair`.
    pub kind: String,
    /// The agents involved (one, or two for `pair`; those it stands for in a
    /// bulk record); text (`&RawValue`) in the shape read before the
    /// signature.
    pub agents: A,
    /// Its verdict.
    pub verdict: ObligationVerdict,
    /// Counterexample, window or other explanation (checker-defined).
    pub detail: V,
    /// What lets `verify` re-check the verdict without search (checker-defined).
    pub witness: V,
}

/// The falsification campaign.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FalsificationRecord<V = Value> {
    /// The seed (a decimal string in the file; see the module table).
    #[serde(with = "decimal_u64")]
    pub seed: u64,
    /// Number of cases run.
    pub cases: u64,
    /// Number of cases that left their tube.
    pub failed: u64,
    /// Per-agent summaries (falsifier-defined).
    pub agents: Vec<V>,
    /// Failing cases (falsifier-defined).
    pub counterexamples: Vec<V>,
    /// v2: the adversary of the campaign (`random`, `push-out`, `chatter`
    /// or `all`); absent in v1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub adversary: Option<String>,
    /// v3: the campaign bound to the certificate; absent before v3.
    #[serde(default = "Option::default", skip_serializing_if = "Option::is_none")]
    pub campaign: Option<CampaignBinding<V>>,
}

/// `falsification.campaign` (v3): the campaign report the record was made
/// of, bound by the signature. `verify` requires its hashes to be the
/// certificate's, its seed and adversary the record's, and the counts to add
/// up (`cases_per_agent` × agents + `regression_failures` = `cases`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignBinding<V = Value> {
    /// SHA-256 (hex) of the RFC 8785 canonical JSON of the campaign report
    /// (`tubecert-falsify/v2`; the merged file given to `--campaign`).
    pub report_sha256: String,
    /// The scenario hash the campaign ran against.
    pub scenario_sha256: String,
    /// The plan hash the campaign ran against.
    pub plan_sha256: String,
    /// Its seed (a decimal string).
    #[serde(with = "decimal_u64")]
    pub seed: u64,
    /// Cases per agent over all shards.
    pub cases_per_agent: u64,
    /// Regressions re-run that failed again (each counted as a case).
    pub regression_failures: u64,
    /// Its adversary.
    pub adversary: String,
    /// Its other settings, as the report has them (`shard_count`, `shards`,
    /// `max_shrink_iters`, `tool`): evidence.
    pub settings: V,
}

/// The overall verdict of a certificate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CertificateVerdict {
    /// Every obligation certified and no falsification case failed.
    Certified,
    /// Some obligation refuted.
    Refuted,
    /// No obligation refuted, but a falsification case failed.
    Falsified,
    /// (v2) Every obligation certified and no case failed, but a side
    /// condition of the controller fails for certain: the tubes are proved,
    /// the controller's guarantee does not apply.
    ConditionsFail,
    /// Otherwise (an obligation inconclusive, or no obligation at all).
    Inconclusive,
}

impl CertificateVerdict {
    /// The word used in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            CertificateVerdict::Certified => "certified",
            CertificateVerdict::Refuted => "refuted",
            CertificateVerdict::Falsified => "falsified",
            CertificateVerdict::ConditionsFail => "conditions-fail",
            CertificateVerdict::Inconclusive => "inconclusive",
        }
    }
}

impl std::fmt::Display for CertificateVerdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The overall verdict the obligations and the campaign imply: refuted
/// beats falsified beats inconclusive; `certified` needs at least one
/// obligation, all certified, and no failed case.
pub fn derive_verdict<V, A>(
    obligations: &[ObligationRecord<V, A>],
    falsification: &FalsificationRecord<V>,
) -> CertificateVerdict {
    if obligations
        .iter()
        .any(|o| o.verdict == ObligationVerdict::Refuted)
    {
        CertificateVerdict::Refuted
    } else if falsification.failed > 0 || !falsification.counterexamples.is_empty() {
        CertificateVerdict::Falsified
    } else if obligations.is_empty()
        || obligations
            .iter()
            .any(|o| o.verdict != ObligationVerdict::Certified)
    {
        CertificateVerdict::Inconclusive
    } else {
        CertificateVerdict::Certified
    }
}

/// The worst status over side-condition records (as the checker writes
/// them): any member `status` (at any depth) equal to `fails`, else
/// `undecided`, else holds.
pub fn side_condition_status(side_conditions: &[Value]) -> crate::check::model::Status {
    use crate::check::model::Status;
    fn walk(v: &Value, worst: &mut Status) {
        match v {
            Value::Object(m) => {
                for (k, x) in m {
                    match (k.as_str(), x.as_str()) {
                        ("status", Some("fails")) => *worst = Status::Fails,
                        ("status", Some("undecided")) if *worst == Status::Holds => {
                            *worst = Status::Undecided
                        }
                        _ => walk(x, worst),
                    }
                }
            }
            Value::Array(xs) => xs.iter().for_each(|x| walk(x, worst)),
            _ => {}
        }
    }
    let mut worst = Status::Holds;
    side_conditions.iter().for_each(|v| walk(v, &mut worst));
    worst
}

/// The v2 verdict: as [`derive_verdict`], but where that gives `certified`,
/// a side condition that fails makes it `conditions-fail` (the tubes are
/// certified, the controller conditions fail) and one that is undecided
/// makes it `inconclusive`.
pub fn derive_verdict_v2(
    obligations: &[ObligationRecord],
    side_conditions: &[Value],
    falsification: &FalsificationRecord,
) -> CertificateVerdict {
    use crate::check::model::Status;
    let v1 = derive_verdict(obligations, falsification);
    match (v1, side_condition_status(side_conditions)) {
        (CertificateVerdict::Certified, Status::Fails) => CertificateVerdict::ConditionsFail,
        (CertificateVerdict::Certified, Status::Undecided) => CertificateVerdict::Inconclusive,
        _ => v1,
    }
}

/// SHA-256 (lower-case hex) of the canonical JSON of `value`.
pub fn canonical_sha256(value: &Value) -> Result<String, crate::canonical::CanonicalError> {
    crate::canonical::to_canonical_bytes(value).map(|b| crate::canonical::sha256_hex(&b))
}

impl CertificateBody {
    /// The body as a JSON object (what is signed, after canonicalisation).
    pub fn to_json_value(&self) -> Value {
        serde_json::to_value(self).expect("a certificate body serialises to JSON")
    }
}

impl CertificateBody {
    /// The format version of this body, if it names a known one.
    pub fn version(&self) -> Option<FormatVersion> {
        FormatVersion::of(&self.format)
    }

    /// The verdict the records imply under this body's format version.
    pub fn derived_verdict(&self) -> CertificateVerdict {
        match self.version() {
            Some(FormatVersion::V1) => derive_verdict(&self.obligations, &self.falsification),
            _ => derive_verdict_v2(
                &self.obligations,
                &self.side_conditions,
                &self.falsification,
            ),
        }
    }
}

/// `signature {alg, key_id, value}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignatureRecord {
    /// Always [`SIGNATURE_ALG`].
    pub alg: String,
    /// `sha256:` + hex SHA-256 of the raw public key (a hint).
    pub key_id: String,
    /// Standard padded base64 of the 64-byte signature.
    pub value: String,
    /// [`crate::cert::keys::spki_key_id`] of the signer: `SHA256:` + hex
    /// SHA-256 of the DER SPKI (the fingerprint OpenSSL and cosign users
    /// compute). Outside the signed body, a hint like `key_id`; when present
    /// it must name the key that verifies. Absent in older certificates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spki_sha256: Option<String>,
}

/// `u64` as a decimal JSON string (canonical JSON numbers are doubles).
mod decimal_u64 {
    use serde::{de, Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&v.to_string())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
        let s = String::deserialize(d)?;
        // Only plain digits, no sign, no leading zeros (one spelling per value).
        let ok = !s.is_empty()
            && s.bytes().all(|b| b.is_ascii_digit())
            && (s == "0" || !s.starts_with('0'));
        if !ok {
            return Err(de::Error::custom(format!(
                "seed {s:?} is not a decimal u64 without leading zeros"
            )));
        }
        s.parse()
            .map_err(|_| de::Error::custom(format!("seed {s:?} is larger than a u64")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ob(v: ObligationVerdict) -> ObligationRecord {
        ObligationRecord {
            id: "start/a".into(),
            kind: "start".into(),
            agents: vec!["a".into()],
            verdict: v,
            detail: Value::Null,
            witness: Value::Null,
        }
    }

    #[test]
    fn verdict_rules() {
        use CertificateVerdict as C;
        use ObligationVerdict as O;
        let none = FalsificationRecord::none(1);
        let mut failed = FalsificationRecord::none(1);
        failed.cases = 10;
        failed.failed = 1;
        assert_eq!(derive_verdict(&[ob(O::Certified)], &none), C::Certified);
        assert_eq!(
            derive_verdict::<Value, Vec<String>>(&[], &none),
            C::Inconclusive
        );
        assert_eq!(
            derive_verdict(&[ob(O::Certified), ob(O::Inconclusive)], &none),
            C::Inconclusive
        );
        assert_eq!(derive_verdict(&[ob(O::Certified)], &failed), C::Falsified);
        assert_eq!(
            derive_verdict(&[ob(O::Inconclusive)], &failed),
            C::Falsified
        );
        assert_eq!(derive_verdict(&[ob(O::Refuted)], &failed), C::Refuted);
        assert_eq!(
            derive_verdict(&[ob(O::Inconclusive), ob(O::Refuted)], &none),
            C::Refuted
        );
    }

    #[test]
    fn seed_is_a_decimal_string() {
        let mut f = FalsificationRecord::none(u64::MAX);
        let v = serde_json::to_value(&f).expect("serialises");
        assert_eq!(v["seed"], Value::String("18446744073709551615".into()));
        let back: FalsificationRecord = serde_json::from_value(v).expect("reads back");
        assert_eq!(back, f);
        f.seed = 0;
        let v = serde_json::to_value(&f).expect("serialises");
        assert_eq!(v["seed"], Value::String("0".into()));
        for bad in ["", "01", "-1", "1.0", "18446744073709551616", " 1"] {
            let mut v = v.clone();
            v["seed"] = Value::String(bad.into());
            assert!(
                serde_json::from_value::<FalsificationRecord>(v).is_err(),
                "{bad:?}"
            );
        }
    }
}
