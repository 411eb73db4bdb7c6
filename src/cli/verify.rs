//! `tubecert verify CERT.json... --pubkey PUB.pem...`: checks certificates
//! with [`crate::cert::verify::verify_text`] against the given public keys
//! only, and reports every certificate. `--threads N` (default: all cores)
//! changes only the speed.
//!
//! Outputs:
//! - human: one line per certificate, `FILE: verified (…)` or
//!   `FILE: REJECTED [code]: reason`;
//! - `--format json`: `{"certificates": [ … ]}` with, per file, `file`,
//!   `verified` (bool) and then either `verdict`, `key_id`, `scenario`,
//!   `obligations`, `witnesses` (`rechecked` / `not-rechecked`) and
//!   `witnesses_note`, or `reason {code, message}`, or `error` (unreadable);
//! - `--junit FILE`: one `<testcase>` per certificate, a `<failure>` (type =
//!   the rejection code, or `verdict-…`) unless it verified as certified;
//! - `--dump-canonical FILE` (one certificate only): the exact signed bytes,
//!   and `--dump-signature FILE` the raw 64-byte signature, so that
//!   `openssl pkeyutl -verify -pubin -inkey PUB.pem -rawin -in CANON
//!   -sigfile SIG` checks the signature independently.
//!
//! Exit status, worst over all certificates: `0` verified with verdict
//! `certified`; `1` rejected, or verified with verdict `refuted` or
//! `falsified`; `3` verified with verdict `inconclusive`; `2` a certificate
//! or key could not be read.
//!
//! Every obligation is re-checked from its witness by the trusted checker
//! ([`crate::cert::obligations::TrustedWitnessChecker`], no search);
//! `--full` also re-derives everything from scratch and requires agreement.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde_json::{json, Value};

use super::{Exit, Format};
use crate::cert::model::CertificateVerdict;
use crate::cert::obligations::{FullRecheck, TrustedWitnessChecker};
use crate::cert::policy::{Facts, Policy};
use crate::cert::verify::{self, Rejection, Verified, WitnessChecker, WitnessOutcome};
use crate::cert::{export, keys};
use crate::junit::{Case, Outcome as Case_, Suite};
use crate::term::{errln, outln};

/// Arguments of `verify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Certificate files, or DSSE attestations of certificates (`tubecert attest`).
    pub certificates: Vec<PathBuf>,
    /// Trusted public keys (SPKI PEM); a certificate signed by any other key
    /// is rejected. Files given here that are JSON documents (cosign's order,
    /// `verify --pubkey PUB.pem CERT.json`) are taken as certificates.
    #[arg(long = "pubkey", required = true, num_args = 1..)]
    pub pubkeys: Vec<PathBuf>,
    /// `--format` and `--junit`.
    #[command(flatten)]
    pub results: super::ResultArgs,
    /// Write the exact signed bytes (RFC 8785 canonical body) here; one certificate only.
    #[arg(long)]
    pub dump_canonical: Option<PathBuf>,
    /// Write the raw 64-byte signature here; one certificate only.
    #[arg(long)]
    pub dump_signature: Option<PathBuf>,
    /// Print nothing for certificates that verify as certified.
    #[arg(long)]
    pub quiet: bool,
    /// What is checked beyond the signature and the witnesses.
    #[command(flatten)]
    pub checks: Checks,
    /// Threads (default: all cores); the outcome is the same for every count.
    #[command(flatten)]
    pub threads: super::threads::Threads,
}

/// The re-derivation and policy flags of `verify`, also taken by `report`
/// (which verifies before it renders).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct Checks {
    /// Also re-derive every obligation from scratch (full search with
    /// exactly the recorded checker settings, read strictly); it must agree
    /// with the certificate.
    #[arg(long)]
    pub full: bool,
    /// Policy file (TOML, or JSON if it ends in `.json`): see
    /// `tubecert::cert::policy`. The flags below add to it.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Require the embedded scenario to be this scenario file (bound by its
    /// canonical SHA-256, so TOML and JSON spellings agree).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Require the embedded scenario to hash to this (64 hex digits).
    #[arg(long)]
    pub scenario_sha256: Option<String>,
    /// Require the signer to be this key: its id (`sha256:…`) or its SPKI fingerprint (`SHA256:…`).
    #[arg(long)]
    pub signer_key_id: Option<String>,
    /// Require at least this many falsification cases for every agent.
    #[arg(long)]
    pub min_cases_per_agent: Option<u64>,
    /// Require the campaign to have covered this adversary (repeatable; `all` covers each).
    #[arg(long = "require-adversary", value_enum)]
    pub adversaries: Vec<crate::falsify::adversary::AdversaryKind>,
    /// Require checker settings no weaker than the defaults.
    #[arg(long)]
    pub require_default_settings: bool,
}

impl Checks {
    /// Names the files these flags read among a command's inputs (so that
    /// no output may overwrite them).
    pub(crate) fn inputs(&self, outputs: &mut crate::output::Outputs) {
        if let Some(p) = &self.policy {
            outputs.input("the policy (--policy)", p);
        }
        if let Some(p) = &self.scenario {
            outputs.input("the scenario (--scenario)", p);
        }
    }
}

/// The policy of the flags and the policy file.
pub(crate) fn policy_of(args: &Checks) -> anyhow::Result<Policy> {
    let mut p = match &args.policy {
        None => Policy::default(),
        Some(path) => {
            let text = crate::input::read_text(path, crate::input::MAX_SMALL_FILE)
                .with_context(|| format!("reading the policy {}", path.display()))?;
            let json = path.extension().is_some_and(|e| e == "json");
            Policy::from_text(&text, json)
                .map_err(|e| anyhow::anyhow!("policy {}: {e}", path.display()))?
        }
    };
    let mut want_hash = |h: String, from: &str| -> anyhow::Result<()> {
        match &p.scenario_sha256 {
            Some(old) if *old != h => anyhow::bail!(
                "{from} gives scenario hash {h}, which contradicts the policy's {old}"
            ),
            _ => {
                p.scenario_sha256 = Some(h);
                Ok(())
            }
        }
    };
    if let Some(h) = &args.scenario_sha256 {
        let h = h.to_ascii_lowercase();
        if h.len() != 64 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
            anyhow::bail!("--scenario-sha256 must be 64 hex digits");
        }
        want_hash(h, "--scenario-sha256")?;
    }
    if let Some(path) = &args.scenario {
        let s = crate::scenario::load(path)
            .map_err(|e| anyhow::anyhow!("--scenario {}: {e}", path.display()))?;
        want_hash(s.canonical_sha256(), "--scenario")?;
    }
    if let Some(k) = &args.signer_key_id {
        p.signer_key_id = Some(k.clone());
    }
    if let Some(n) = args.min_cases_per_agent {
        p.min_cases_per_agent = Some(p.min_cases_per_agent.map_or(n, |m| m.max(n)));
    }
    for a in &args.adversaries {
        p.adversaries.push(a.name().to_string());
    }
    p.settings_at_least_default |= args.require_default_settings;
    Ok(p)
}

/// The outcome for one file.
pub(crate) enum Outcome {
    Unreadable(String),
    Envelope(crate::cert::attest::AttestError),
    Rejected(Rejection),
    Verified(Box<Verified>, Box<Facts>),
}

impl Outcome {
    fn exit(&self) -> Exit {
        match self {
            Outcome::Unreadable(_) => Exit::BadInput,
            Outcome::Rejected(_) | Outcome::Envelope(_) => Exit::Failed,
            Outcome::Verified(v, _) => match v.body.verdict {
                CertificateVerdict::Certified => Exit::Ok,
                CertificateVerdict::Refuted
                | CertificateVerdict::Falsified
                | CertificateVerdict::ConditionsFail => Exit::Failed,
                CertificateVerdict::Inconclusive => Exit::Inconclusive,
            },
        }
    }
}

/// Whether a file is a JSON document rather than a PEM key (its first
/// non-blank byte is `{`).
fn looks_like_json(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 64];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .unwrap_or(0);
    head[..n]
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{')
}

/// Reads a certificate file as UTF-8 text, at most the JSON size limit
/// (bytes read, not the size metadata reports).
/// A TOML scenario given where a certificate is expected is named as such
/// (bad input, exit 2), not rejected as a certificate of bad syntax.
pub(crate) fn read_certificate(path: &Path) -> Result<String, String> {
    read_certificate_within(path, crate::json::MAX_JSON_BYTES)
}

/// [`read_certificate`] of at most `limit` bytes (`verify` reads up to
/// [`crate::json::MAX_CERTIFICATE_BYTES`], the largest `certify` writes).
fn read_certificate_within(path: &Path, limit: usize) -> Result<String, String> {
    // The caller names the file: the reason alone.
    let text = crate::input::read_text(path, limit as u64).map_err(|e| e.reason())?;
    let json = matches!(text.trim_start().as_bytes().first(), Some(b'{' | b'['));
    let toml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
        || text.contains("tubecert-scenario/v1");
    if !json && toml {
        return Err(
            "this is a scenario (TOML), not a certificate: give a certificate (`tubecert certify SCENARIO --key KEY -o CERT.json`) or its attestation; a scenario is compared with one by --scenario FILE"
                .into(),
        );
    }
    Ok(text)
}

/// Verifies every certificate and reports each (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    args.threads.run(|| run_on_threads(args))
}

fn run_on_threads(args: Args) -> anyhow::Result<Exit> {
    let mut args = args;
    // cosign's order: `--pubkey PUB.pem CERT.json` gives the certificate to --pubkey.
    let (certs, pubkeys): (Vec<PathBuf>, Vec<PathBuf>) =
        args.pubkeys.drain(..).partition(|p| looks_like_json(p));
    args.certificates.extend(certs);
    args.pubkeys = pubkeys;
    if args.certificates.is_empty() {
        anyhow::bail!("no certificate given (tubecert verify CERT.json... --pubkey PUB.pem)");
    }
    if args.pubkeys.is_empty() {
        anyhow::bail!("no public key given (--pubkey PUB.pem)");
    }
    let dumping = args.dump_canonical.is_some() || args.dump_signature.is_some();
    if dumping && args.certificates.len() != 1 {
        anyhow::bail!("--dump-canonical and --dump-signature take exactly one certificate");
    }
    let mut outputs = crate::output::Outputs::new();
    for p in &args.certificates {
        outputs.input("a certificate", p);
    }
    for p in &args.pubkeys {
        outputs.input("a public key (--pubkey)", p);
    }
    args.checks.inputs(&mut outputs);
    if let Some(p) = &args.dump_canonical {
        outputs.claim("the signed bytes (--dump-canonical)", p)?;
    }
    if let Some(p) = &args.dump_signature {
        outputs.claim("the signature (--dump-signature)", p)?;
    }
    args.results.junit.claim(&mut outputs)?;
    let mut policy = policy_of(&args.checks)?;
    let mut keys = Vec::with_capacity(args.pubkeys.len());
    for p in &args.pubkeys {
        keys.push(keys::read_public_key(p).context("reading a --pubkey")?);
    }
    policy.resolve_signer(&keys);
    let mut exit = Exit::Ok;
    let mut reports = Vec::new();
    let mut outcomes = Vec::new();
    for path in &args.certificates {
        let read = read_certificate_within(path, crate::json::MAX_CERTIFICATE_BYTES);
        let outcome = match read.and_then(|t| open_envelope(t, &keys)) {
            Err(e) => Outcome::Unreadable(e),
            Ok(Err(r)) => Outcome::Envelope(r),
            Ok(Ok((text, signer))) => {
                if let Some(out) = &args.dump_canonical {
                    let bytes = export::signed_bytes(&text).map_err(|r| {
                        anyhow::anyhow!("{}: cannot dump the signed bytes: {r}", path.display())
                    })?;
                    crate::output::write(out, bytes)?;
                }
                if let Some(out) = &args.dump_signature {
                    let bytes = export::signature_bytes(&text).map_err(|r| {
                        anyhow::anyhow!("{}: cannot dump the signature: {r}", path.display())
                    })?;
                    crate::output::write(out, bytes)?;
                }
                // An envelope's certificate must be signed by the envelope's key.
                let trusted = signer.map_or(keys.clone(), |k| vec![k]);
                verify_one(&text, &trusted, args.checks.full, &policy)
            }
        };
        exit = exit.worst(outcome.exit());
        let file = path.display().to_string();
        let file = crate::term::sanitize(&file);
        if args.results.format == Format::Human {
            print_human(&file, &outcome, args.quiet, policy.is_empty());
        }
        reports.push(json_report(&file, &outcome));
        outcomes.push((file, outcome));
    }
    if args.results.format == Format::Json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &json!({ "format": "tubecert-verify/v1", "certificates": reports })
            )?
        );
    }
    args.results.junit.write(&junit_suites(&outcomes))?;
    Ok(exit)
}

/// Verifies one certificate's text, then applies the policy.
pub(crate) fn verify_one(
    text: &str,
    keys: &[ed25519_dalek::VerifyingKey],
    full: bool,
    policy: &Policy,
) -> Outcome {
    let checker: Box<dyn WitnessChecker> = if full {
        match export::recorded_settings(text) {
            Ok(settings) => Box::new(FullRecheck { settings }),
            Err(r) => return Outcome::Rejected(r),
        }
    } else {
        Box::new(TrustedWitnessChecker)
    };
    match verify::verify_text(text, keys, checker.as_ref()) {
        // Once the signature holds, a scenario the loaders refuse is refused
        // as they refuse it, with every issue in their words (the trusted
        // reader names only the first rule it needs, and only those).
        Err(r) if authentic(&r) => match embedded_scenario(text).and_then(|s| issues(&s, false)) {
            Some(detail) => Outcome::Rejected(Rejection::BadScenario { detail }),
            None => Outcome::Rejected(r),
        },
        Err(r) => Outcome::Rejected(r),
        Ok(v) => {
            // The rules only the controller, the falsifier and the planner
            // need, and the placement rules, are user help, not part of the
            // trusted decision (proofs/soundness.md §6), but a signed
            // scenario that breaks one is refused as the loaders refuse it.
            if let Some(detail) = issues(&v.scenario.canonical_json(), true) {
                return Outcome::Rejected(Rejection::BadScenario { detail });
            }
            let violations = policy.violations(&v);
            if violations.is_empty() {
                let facts = Facts::of(&v);
                Outcome::Verified(Box::new(v), Box::new(facts))
            } else {
                Outcome::Rejected(Rejection::PolicyViolation {
                    detail: violations.join("; "),
                })
            }
        }
    }
}

/// A rejection made once the signature held: the scenario is read first
/// then (`cert::verify` step 6), so the loaders' rules come before it.
fn authentic(r: &Rejection) -> bool {
    matches!(
        r,
        Rejection::BadScenario { .. }
            | Rejection::Inconsistent { .. }
            | Rejection::BadPlan { .. }
            | Rejection::PlanScenarioMismatch { .. }
            | Rejection::SideConditionMismatch { .. }
            | Rejection::BadEvidence { .. }
            | Rejection::CampaignMismatch { .. }
            | Rejection::WitnessRejected { .. }
    )
}

/// The issues of a scenario's JSON text that the loaders find, joined
/// (`None` if it keeps them, or is beyond their size limit: nothing to
/// tell): with the placement rules (`all`, every rule of docs/formats.md
/// §1 in one list, as `validate` lists them), or the form rules alone.
fn issues(json: &str, all: bool) -> Option<String> {
    let e = if all {
        crate::scenario::from_str(json, crate::scenario::Syntax::Json).err()?
    } else {
        crate::scenario::from_json(json).err()?
    };
    match e {
        crate::scenario::ScenarioError::TooLarge { .. } => None,
        e => Some(e.to_string().replace('\n', "; ")),
    }
}

/// A certificate's embedded scenario, as JSON text.
fn embedded_scenario(text: &str) -> Option<String> {
    let members = crate::canonical::canonical_members(text).ok()??;
    let embedded: serde_json::Value = serde_json::from_str(members.get("scenario")?).ok()?;
    Some(embedded.get("content")?.to_string())
}

fn witness_note(w: &WitnessOutcome) -> (&'static str, String) {
    match w {
        WitnessOutcome::Rechecked => (
            "rechecked",
            "every obligation re-checked from its witness".into(),
        ),
        WitnessOutcome::NotRechecked { why } => ("not-rechecked", why.clone()),
    }
}

fn print_human(file: &str, outcome: &Outcome, quiet: bool, no_policy: bool) {
    use crate::term::sanitize;
    match outcome {
        Outcome::Unreadable(e) => errln!("{file}: cannot read: {}", sanitize(e)),
        Outcome::Rejected(r) => outln!(
            "{file}: REJECTED [{}]: {}",
            r.code(),
            sanitize(&r.to_string())
        ),
        Outcome::Envelope(r) => outln!(
            "{file}: REJECTED [{}]: {}",
            r.code(),
            sanitize(&r.to_string())
        ),
        Outcome::Verified(v, facts) => {
            if quiet && v.body.verdict == CertificateVerdict::Certified {
                return;
            }
            let (_, note) = witness_note(&v.witnesses);
            outln!(
                "{file}: verified: verdict {}, scenario {:?} (sha256 {}), plan sha256 {}, {}, signed by {}, issued {}; witnesses: {}",
                v.body.verdict,
                sanitize(&v.scenario.name),
                facts.scenario_sha256,
                facts.plan_sha256,
                crate::words::count(v.body.obligations.len() as u64, "obligation"),
                v.key_id,
                sanitize(&v.body.issued_at),
                sanitize(&note)
            );
            if no_policy {
                println!(
                    "  no policy given; the signer chose: format {}, checker settings {} ({}), falsification (evidence, not proof) {}, at least {} per agent, adversary {}, seed {}{}",
                    sanitize(&facts.format),
                    serde_json::to_string(&facts.settings).unwrap_or_default(),
                    if facts.settings_at_least_default { "no weaker than the defaults" } else { "WEAKER than the defaults" },
                    crate::words::count(facts.cases, "case"),
                    facts.min_cases_per_agent,
                    facts.adversary.as_deref().unwrap_or("not recorded (v1)"),
                    facts.seed,
                    facts.negotiation.as_deref().map(|n| format!(", negotiation log (evidence) {n}")).unwrap_or_default()
                );
                outln!("  bind it with --scenario FILE or --scenario-sha256 {}, --min-cases-per-agent N, --require-adversary A, --require-default-settings, or --policy FILE", facts.scenario_sha256);
            }
        }
    }
}

fn json_report(file: &str, outcome: &Outcome) -> Value {
    match outcome {
        Outcome::Unreadable(e) => json!({ "file": file, "verified": false, "error": e }),
        Outcome::Envelope(r) => json!({
            "file": file,
            "verified": false,
            "reason": { "code": r.code(), "message": r.to_string() },
        }),
        Outcome::Rejected(r) => json!({
            "file": file,
            "verified": false,
            "reason": { "code": r.code(), "message": r.to_string() },
        }),
        Outcome::Verified(v, facts) => {
            let (code, note) = witness_note(&v.witnesses);
            json!({
                "facts": facts,
                "file": file,
                "verified": true,
                "verdict": v.body.verdict.as_str(),
                "key_id": v.key_id,
                "scenario": v.scenario.name,
                "obligations": v.body.obligations.len(),
                "issued_at": v.body.issued_at,
                "witnesses": code,
                "witnesses_note": note,
            })
        }
    }
}

/// A DSSE envelope is opened (its signature checked against the given keys
/// only, its statement against its certificate) and its certificate returned
/// with the signer; any other text is returned as it is.
#[allow(clippy::type_complexity)]
pub(crate) fn open_envelope(
    text: String,
    keys: &[ed25519_dalek::VerifyingKey],
) -> Result<
    Result<(String, Option<ed25519_dalek::VerifyingKey>), crate::cert::attest::AttestError>,
    String,
> {
    use crate::cert::attest;
    if !attest::looks_like_envelope(&text) {
        return Ok(Ok((text, None)));
    }
    // Not strict JSON: left to the certificate's reader, which says why.
    if crate::json::check_strict(&text).is_err() {
        return Ok(Ok((text, None)));
    }
    Ok(attest::open(&text, keys).map(|o| (o.certificate, Some(o.key))))
}

/// One JUnit suite `verify/FILE` per certificate: `certificate/verify`
/// (authentic and consistent, or the rejection code as the failure type),
/// then, for a verified certificate, one case per obligation, side condition
/// and falsified agent, as `gate` writes them.
fn junit_suites(outcomes: &[(String, Outcome)]) -> Vec<Suite> {
    let mut suites = Vec::new();
    for (file, o) in outcomes {
        let mut suite = Suite::new("verify", file);
        suite.file = Some(file.clone());
        let first = match o {
            Outcome::Unreadable(e) => Case_::Error {
                kind: "unreadable".into(),
                message: e.clone(),
            },
            Outcome::Envelope(r) => Case_::Failure {
                kind: r.code().into(),
                message: r.to_string(),
                detail: String::new(),
            },
            Outcome::Rejected(r) => Case_::Failure {
                kind: r.code().into(),
                message: r.to_string(),
                detail: String::new(),
            },
            Outcome::Verified(v, _) if v.body.verdict != CertificateVerdict::Certified => {
                Case_::Failure {
                    kind: format!("verdict-{}", v.body.verdict),
                    message: format!(
                        "authentic certificate (key {}) for scenario {:?} with verdict {}: {}",
                        v.key_id,
                        v.scenario.name,
                        v.body.verdict,
                        not_certified(&v.body)
                    ),
                    detail: String::new(),
                }
            }
            Outcome::Verified(..) => Case_::Passed,
        };
        suite.cases.push(Case::new(
            "verify",
            "certificate",
            "certificate/verify",
            first,
        ));
        if let Outcome::Verified(v, _) = o {
            suite
                .properties
                .push(("scenario".into(), v.scenario.name.clone()));
            suite.properties.push(("key_id".into(), v.key_id.clone()));
            for (c, _) in super::cases::certificate_cases("verify", &v.body, &Default::default()) {
                suite.cases.push(c);
            }
        }
        suites.push(suite);
    }
    suites
}

/// What keeps a verified certificate from `certified`, in a few words.
fn not_certified(body: &crate::cert::CertificateBody) -> String {
    let bad: Vec<String> = body
        .obligations
        .iter()
        .filter(|o| o.verdict != crate::cert::ObligationVerdict::Certified)
        .map(|o| o.id.clone())
        .collect();
    let mut parts = Vec::new();
    if !bad.is_empty() {
        parts.push(format!(
            "{} {} not certified ({})",
            bad.len(),
            if bad.len() == 1 {
                "obligation"
            } else {
                "obligations"
            },
            bad.join(", ")
        ));
    }
    if body.falsification.failed > 0 {
        parts.push(format!(
            "{} falsification {} failed",
            body.falsification.failed,
            if body.falsification.failed == 1 {
                "case"
            } else {
                "cases"
            }
        ));
    }
    parts.join("; ")
}
