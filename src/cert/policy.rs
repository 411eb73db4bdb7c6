//! What a verifier may demand of an authentic certificate beyond its
//! signature (TRUSTED; `tubecert verify --policy FILE` and the policy flags).
//!
//! A certificate proves what its obligations say about the scenario *it
//! embeds*, under the checker settings *it records*, with the falsification
//! campaign *its signer chose*. A policy pins these down:
//!
//! | member | demand |
//! |---|---|
//! | `scenario_sha256` | the embedded scenario hashes to this ([`crate::scenario::Scenario::canonical_sha256`]); `verify --scenario FILE` sets it from a scenario file, `--scenario-sha256 HEX` directly |
//! | `signer_key_id` | the signature is by this key, even if other keys are trusted: its tubecert id (`sha256:…`, [`super::keys::key_id`]) or its SPKI fingerprint (`SHA256:…`, [`super::keys::spki_key_id`], as `openssl` and cosign print it; matched through the given keys by [`Policy::resolve_signer`]) |
//! | `min_cases_per_agent` | every agent of the scenario was simulated at least this often |
//! | `adversaries` | the campaign covered each of these adversaries (`all` covers every one) |
//! | `settings_at_least_default` | the checker settings are no weaker than [`crate::check::Settings::default`] (depth, slab count and work budget at least, minimum slab and conflict resolution at most the defaults) |
//!
//! A policy file is TOML or JSON (by extension `.json`, else TOML) with
//! exactly these optional members; unknown members are rejected. Without a
//! policy, `verify` prints the [`Facts`] so that a reviewer sees them.

use serde::{Deserialize, Serialize};

use super::verify::Verified;
use crate::check::Settings;

/// A verifier's demands (every member optional).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Policy {
    /// Required hash of the embedded scenario.
    pub scenario_sha256: Option<String>,
    /// Required signer.
    pub signer_key_id: Option<String>,
    /// Required falsification cases per agent.
    pub min_cases_per_agent: Option<u64>,
    /// Adversaries the campaign must have covered.
    #[serde(default)]
    pub adversaries: Vec<String>,
    /// Checker settings no weaker than the defaults.
    #[serde(default)]
    pub settings_at_least_default: bool,
}

impl Policy {
    /// Whether the policy demands anything.
    pub fn is_empty(&self) -> bool {
        *self == Policy::default()
    }

    /// Reads a policy file's text (`json` selects JSON, else TOML).
    pub fn from_text(text: &str, json: bool) -> Result<Policy, String> {
        let p: Policy = if json {
            let v = crate::json::parse_strict(text).map_err(|e| e.to_string())?;
            serde_json::from_value(v).map_err(|e| e.to_string())?
        } else {
            toml::from_str(text).map_err(|e| e.to_string())?
        };
        for a in &p.adversaries {
            if !ADVERSARIES.contains(&a.as_str()) {
                return Err(format!(
                    "adversaries: {:?} is not one of {}",
                    crate::term::sanitize(a),
                    ADVERSARIES.join(", ")
                ));
            }
        }
        if let Some(h) = &p.scenario_sha256 {
            if !is_sha256_hex(h) {
                return Err("scenario_sha256 must be 64 lower-case hex digits".into());
            }
        }
        Ok(p)
    }

    /// Accepts both key-id forms: a `signer_key_id` in the SPKI form
    /// (`SHA256:<hex>`) that is the fingerprint of one of the given `keys`
    /// is held as that key's tubecert id (`sha256:<hex>`), the form
    /// [`Verified::key_id`] has. An SPKI id of no given key stays as it is:
    /// no given key can have signed, and the violation says so.
    pub fn resolve_signer(&mut self, keys: &[ed25519_dalek::VerifyingKey]) {
        let Some(wanted) = &self.signer_key_id else {
            return;
        };
        let spki = |k| super::keys::spki_key_id(k).to_ascii_lowercase();
        if let Some(k) = keys.iter().find(|k| spki(k) == wanted.to_ascii_lowercase()) {
            self.signer_key_id = Some(super::keys::key_id(k));
        }
    }

    /// Every unmet demand (empty: the policy holds).
    pub fn violations(&self, v: &Verified) -> Vec<String> {
        let facts = Facts::of(v);
        let mut out = Vec::new();
        if let Some(h) = &self.scenario_sha256 {
            if *h != facts.scenario_sha256 {
                out.push(format!(
                    "the embedded scenario {:?} hashes to {}, the policy requires {h}",
                    crate::term::sanitize(&facts.scenario),
                    facts.scenario_sha256
                ));
            }
        }
        if let Some(k) = &self.signer_key_id {
            if !k.eq_ignore_ascii_case(&facts.key_id) {
                out.push(format!(
                    "signed by {}, the policy requires {}",
                    facts.key_id,
                    crate::term::sanitize(k)
                ));
            }
        }
        if let Some(n) = self.min_cases_per_agent {
            if facts.min_cases_per_agent < n {
                out.push(format!(
                    "{} falsification cases for the least-tested agent, the policy requires {n}",
                    facts.min_cases_per_agent
                ));
            }
        }
        for a in &self.adversaries {
            let covered = match facts.adversary.as_deref() {
                Some("all") => true,
                Some(used) => used == a,
                None => false,
            };
            if !covered {
                out.push(format!(
                    "the campaign's adversary is {}, the policy requires {a}",
                    facts.adversary.as_deref().unwrap_or("unrecorded")
                ));
            }
        }
        if self.settings_at_least_default && !facts.settings_at_least_default {
            out.push(format!(
                "checker settings {} are weaker than the defaults {}",
                serde_json::to_string(&v.settings).unwrap_or_default(),
                serde_json::to_string(&Settings::default()).unwrap_or_default()
            ));
        }
        out
    }
}

/// The adversary names of the falsifier.
pub const ADVERSARIES: [&str; 4] = ["random", "push-out", "chatter", "all"];

fn is_sha256_hex(s: &str) -> bool {
    s.len() == 64 && s.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

/// Whether `s` is no weaker than the default settings.
pub fn at_least_default(s: &Settings) -> bool {
    let d = Settings::default();
    s.max_depth >= d.max_depth
        && s.min_slab <= d.min_slab
        && s.max_slabs >= d.max_slabs
        && s.max_work >= d.max_work
        && s.conflict_resolution <= d.conflict_resolution
}

/// What a reviewer needs to judge an authentic certificate (printed by
/// `verify` when no policy is given, and always in `--format json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Facts {
    /// The format tag.
    pub format: String,
    /// The embedded scenario's name.
    pub scenario: String,
    /// Its canonical SHA-256.
    pub scenario_sha256: String,
    /// The plan's canonical SHA-256.
    pub plan_sha256: String,
    /// The signer.
    pub key_id: String,
    /// Checker settings (read strictly).
    pub settings: Settings,
    /// Whether they are no weaker than the defaults.
    pub settings_at_least_default: bool,
    /// Cases of the least-tested agent (0 if an agent was not tested).
    pub min_cases_per_agent: u64,
    /// Cases in all.
    pub cases: u64,
    /// The campaign's adversary (v1: not recorded).
    pub adversary: Option<String>,
    /// The campaign's seed.
    pub seed: String,
    /// Negotiation status (evidence), if the plan has a log.
    pub negotiation: Option<String>,
}

impl Facts {
    /// The facts of a verified certificate.
    pub fn of(v: &Verified) -> Facts {
        use std::collections::HashMap;
        let f = &v.body.falsification;
        let per_agent: HashMap<&str, u64> = f
            .agents
            .iter()
            .filter_map(|a| Some((a.get("agent")?.as_str()?, a.get("cases")?.as_u64()?)))
            .collect();
        let min_cases = v
            .scenario
            .agents
            .iter()
            .map(|a| per_agent.get(a.name.as_str()).copied().unwrap_or(0))
            .min()
            .unwrap_or(0);
        Facts {
            format: v.body.format.clone(),
            scenario: v.scenario.name.clone(),
            scenario_sha256: v.body.scenario.sha256.clone(),
            plan_sha256: v.body.plan.sha256.clone(),
            key_id: v.key_id.clone(),
            settings: v.settings.clone(),
            settings_at_least_default: at_least_default(&v.settings),
            min_cases_per_agent: min_cases,
            cases: f.cases,
            adversary: f.adversary.clone(),
            seed: f.seed.to_string(),
            negotiation: v.plan.negotiation.as_ref().map(|n| {
                match n.status {
                    crate::plan::NegotiationStatus::Resolved => "resolved",
                    crate::plan::NegotiationStatus::Failed => "failed",
                    crate::plan::NegotiationStatus::Unresolved => "unresolved",
                }
                .to_string()
            }),
        }
    }
}
