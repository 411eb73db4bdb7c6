//! Re-signed forgeries of a valid certificate (issue 12): each edit is
//! signed again with a key `verify` trusts, so the signature holds and only
//! re-derivation, consistency checks or a policy can catch it. Shared by
//! `tests/cert_resigned.rs` and `examples/forge.rs` (which writes
//! `certificates/tampered/resigned/`).
//!
//! Manifest `expected.tsv`: `FILE<TAB>EXPECT<TAB>POLICY<TAB>DESCRIPTION`,
//! with `EXPECT` `verifies` or a rejection code, and `POLICY` `-` or the
//! policy (JSON, [`tubecert::cert::policy::Policy`]) `verify` is given.

#![allow(dead_code)]

use ed25519_dalek::SigningKey;
use serde_json::{json, Value};
use tubecert::cert::model::canonical_sha256;
use tubecert::cert::sign::{sign_value, to_file_text};

/// One forged variant.
pub struct Forged {
    /// File stem.
    pub name: &'static str,
    /// What was done.
    pub description: &'static str,
    /// The certificate text.
    pub text: String,
    /// `verifies` or the rejection code.
    pub expect: &'static str,
    /// The policy given to verify (JSON), if any.
    pub policy: Option<Value>,
}

fn rehash(c: &mut Value, part: &str) {
    let h = canonical_sha256(&c[part]["content"]).expect("canonical");
    // v3: the bound campaign names the hashes it ran against
    if let Some(bound) = c.pointer_mut(&format!("/falsification/campaign/{part}_sha256")) {
        *bound = Value::String(h.clone());
    }
    c[part]["sha256"] = Value::String(h);
}

/// The first obligation record of its own (not a v3 bulk record).
fn own(b: &Value) -> usize {
    let obs = b["obligations"].as_array().expect("obligations");
    obs.iter().position(|o| o["kind"] != "bulk").unwrap_or(0)
}

/// Every forged variant of the (v3, certified) certificate `text`.
pub fn variants(text: &str, key: &SigningKey) -> Vec<Forged> {
    let cert: Value = serde_json::from_str(text).expect("a certificate is JSON");
    let mut body = cert.clone();
    body.as_object_mut().unwrap().remove("signature");
    let mut out = Vec::new();
    let mut push = |name, description, expect, policy: Option<Value>, f: &dyn Fn(&mut Value)| {
        let mut b = body.clone();
        f(&mut b);
        let signed = sign_value(&b, key).expect("signing");
        out.push(Forged {
            name,
            description,
            text: to_file_text(&signed),
            expect,
            policy,
        });
    };
    let no = None;
    push(
        "genuine",
        "the certificate re-signed unchanged",
        "verifies",
        no.clone(),
        &|_| {},
    );
    push(
        "side-wall-speed-zero",
        "side_conditions[0].wall_speed set to 0",
        "side-condition-mismatch",
        no.clone(),
        &|b| b["side_conditions"][0]["wall_speed"] = json!(0.0),
    );
    push(
        "side-status-holds",
        "side_conditions[0] gains an input condition with status holds",
        "side-condition-mismatch",
        no.clone(),
        &|b| {
            b["side_conditions"][0]["input"] = json!({"gain_min": 1.0, "input_bound": 1.0,
                "drift": 0.0, "disturbance": 0.0, "available": 1.0, "needed": 0.0, "status": "holds"})
        },
    );
    push(
        "side-ghost-agent",
        "side_conditions gains an entry for an agent that does not exist",
        "side-condition-mismatch",
        no.clone(),
        &|b| {
            b["side_conditions"]
                .as_array_mut()
                .unwrap()
                .push(json!({"agent": "ghost", "wall_speed": 0.1}))
        },
    );
    push(
        "side-empty",
        "side_conditions emptied",
        "side-condition-mismatch",
        no.clone(),
        &|b| b["side_conditions"] = json!([]),
    );
    push(
        "falsification-zero-cases",
        "falsification.cases set to 0, the agents' summaries kept",
        "inconsistent",
        no.clone(),
        &|b| b["falsification"]["cases"] = json!(0),
    );
    push(
        "falsification-none",
        "a consistent campaign of 0 cases (every agent's cases 0): verifies, but a policy demanding cases rejects it",
        "policy-violation",
        Some(json!({"min_cases_per_agent": 1})),
        &|b| {
            b["falsification"]["cases"] = json!(0);
            for a in b["falsification"]["agents"].as_array_mut().unwrap() {
                a["cases"] = json!(0);
            }
            b["falsification"]["campaign"]["cases_per_agent"] = json!(0);
        },
    );
    push(
        "falsification-ghost-agent",
        "falsification.agents[0].agent renamed to an agent that does not exist",
        "inconsistent",
        no.clone(),
        &|b| b["falsification"]["agents"][0]["agent"] = json!("ghost"),
    );
    push(
        "falsification-other-tube",
        "falsification.agents[0].tube_sha256 replaced: the campaign tested another tube",
        "inconsistent",
        no.clone(),
        &|b| b["falsification"]["agents"][0]["tube_sha256"] = json!("0".repeat(64)),
    );
    push(
        "falsification-adversary-unknown",
        "falsification.adversary set to a name the falsifier does not have",
        "inconsistent",
        no.clone(),
        &|b| b["falsification"]["adversary"] = json!("gentle"),
    );
    push(
        "falsification-adversary-random",
        "falsification.adversary set to random: verifies, but a policy demanding push-out rejects it",
        "policy-violation",
        Some(json!({"adversaries": ["push-out"]})),
        &|b| {
            b["falsification"]["adversary"] = json!("random");
            b["falsification"]["campaign"]["adversary"] = json!("random");
        },
    );
    push(
        "settings-unknown-field",
        "checker.settings gains a member the checker does not have",
        "unknown-field",
        no.clone(),
        &|b| b["checker"]["settings"]["shortcut"] = json!(true),
    );
    // A limit set to 1, below its default.
    for (name, description, limit) in [
        (
            "settings-weaker",
            "checker.settings.max_slabs set to 1: witnesses still verify, but a policy demanding default settings rejects it",
            "max_slabs",
        ),
        (
            "settings-work-budget-weaker",
            "checker.settings.max_work set to 1: witnesses still verify, but a policy demanding default settings rejects it",
            "max_work",
        ),
    ] {
        push(
            name,
            description,
            "policy-violation",
            Some(json!({"settings_at_least_default": true})),
            &|b| b["checker"]["settings"][limit] = json!(1),
        );
    }
    push(
        "settings-work-budget-removed",
        "checker.settings.max_work deleted: a v2 certificate must record its work budget (verify --full would otherwise guess one)",
        "bad-field",
        no.clone(),
        &|b| {
            b["checker"]["settings"]
                .as_object_mut()
                .expect("settings object")
                .remove("max_work");
        },
    );
    push(
        "settings-work-budget-fractional",
        "checker.settings.max_work set to 2.5e8 written as a non-integer 250000000.5",
        "bad-field",
        no.clone(),
        &|b| b["checker"]["settings"]["max_work"] = json!(250000000.5),
    );
    push(
        "negotiation-failed",
        "plan.content.negotiation says failed (with a failure record), plan.sha256 recomputed",
        "inconsistent",
        no.clone(),
        &|b| {
            let n = &mut b["plan"]["content"]["negotiation"];
            n["status"] = json!("failed");
            let agent = n["rounds"][0]["hub"].clone();
            n["failure"] = json!({"agents": [agent], "window": [0.0, 1.0], "cause": "stalemate"});
            rehash(b, "plan");
        },
    );
    push(
        "negotiation-ghost-agent",
        "plan.content.negotiation.rounds[0].hub renamed to an agent that does not exist, plan.sha256 recomputed",
        "inconsistent",
        no.clone(),
        &|b| {
            b["plan"]["content"]["negotiation"]["rounds"][0]["hub"] = json!("ghost");
            rehash(b, "plan");
        },
    );
    push(
        "negotiation-version-skipped",
        "plan.content.negotiation.rounds[0].updated.version raised by 5, plan.sha256 recomputed",
        "inconsistent",
        no.clone(),
        &|b| {
            let v = &mut b["plan"]["content"]["negotiation"]["rounds"][0]["updated"]["version"];
            *v = json!(v.as_u64().unwrap() + 5);
            rehash(b, "plan");
        },
    );
    push(
        "plan-names-other-scenario",
        "plan.content.scenario names another scenario, plan.sha256 recomputed",
        "plan-scenario-mismatch",
        no.clone(),
        &|b| {
            b["plan"]["content"]["scenario"] = json!("another-scenario");
            rehash(b, "plan");
        },
    );
    push(
        "detail-window-forged",
        "the first own record's detail.window replaced by [0, 1]",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = own(b);
            b["obligations"][i]["detail"]["window"] = json!([0.0, 1.0]);
        },
    );
    push(
        "detail-extra-member",
        "the first own record's detail gains a member (free text)",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = own(b);
            b["obligations"][i]["detail"]["note"] = json!("proved by hand");
        },
    );
    push(
        "detail-slabs-forged",
        "the first own record's detail.slabs changed: evidence only (labelled so), it still verifies",
        "verifies",
        no.clone(),
        &|b| {
            let i = own(b);
            b["obligations"][i]["detail"]["slabs"] = json!(1);
        },
    );
    push(
        "witness-unknown-field",
        "a broad-phase (or the first) witness gains an unknown member",
        "witness-rejected",
        no.clone(),
        &|b| {
            let obs = b["obligations"].as_array_mut().unwrap();
            let i = obs
                .iter()
                .position(|o| o["witness"]["by"] == "broad-phase")
                .unwrap_or(0);
            obs[i]["witness"]["note"] = json!(1);
        },
    );
    push(
        "evidence-removed",
        "the v2 evidence labels removed",
        "bad-evidence",
        no.clone(),
        &|b| {
            b.as_object_mut().unwrap().remove("evidence");
        },
    );
    push(
        "evidence-relabelled",
        "falsification moved from evidence_only to proved",
        "bad-evidence",
        no.clone(),
        &|b| {
            b["evidence"]["evidence_only"]
                .as_array_mut()
                .unwrap()
                .retain(|x| x != "falsification");
            b["evidence"]["proved"]
                .as_array_mut()
                .unwrap()
                .push(json!("falsification"));
        },
    );
    push(
        "scenario-weakened-same-name",
        "scenario.content.agents[0].disturbance halved under the same name, plan.content.scenario_sha256 dropped, both hashes recomputed: verifies, but binding the real scenario rejects it",
        "policy-violation",
        Some(json!({"scenario_sha256": cert["scenario"]["sha256"]})),
        &|b| {
            let d = &mut b["scenario"]["content"]["agents"][0]["disturbance"];
            *d = json!(d.as_f64().unwrap() / 2.0);
            rehash(b, "scenario");
            b["plan"]["content"]
                .as_object_mut()
                .unwrap()
                .remove("scenario_sha256");
            rehash(b, "plan");
        },
    );
    push(
        "verdict-flipped-resigned",
        "verdict flipped to refuted, re-signed: the records give another verdict",
        "inconsistent",
        no.clone(),
        &|b| b["verdict"] = json!("refuted"),
    );
    // v3: the campaign binding.
    push(
        "campaign-other-plan",
        "falsification.campaign.plan_sha256 replaced: the campaign ran against another plan",
        "campaign-mismatch",
        no.clone(),
        &|b| b["falsification"]["campaign"]["plan_sha256"] = json!("0".repeat(64)),
    );
    push(
        "campaign-other-scenario",
        "falsification.campaign.scenario_sha256 replaced: the campaign ran against another scenario",
        "campaign-mismatch",
        no.clone(),
        &|b| b["falsification"]["campaign"]["scenario_sha256"] = json!("1".repeat(64)),
    );
    push(
        "campaign-other-seed",
        "falsification.campaign.seed changed: not the record's seed",
        "campaign-mismatch",
        no.clone(),
        &|b| b["falsification"]["campaign"]["seed"] = json!("7"),
    );
    push(
        "campaign-cases-do-not-add-up",
        "falsification.campaign.cases_per_agent raised by one: the counts do not add up",
        "campaign-mismatch",
        no.clone(),
        &|b| {
            let n = &mut b["falsification"]["campaign"]["cases_per_agent"];
            *n = json!(n.as_u64().unwrap() + 1);
        },
    );
    push(
        "campaign-removed",
        "falsification.campaign deleted from a campaign that ran cases",
        "campaign-mismatch",
        no.clone(),
        &|b| {
            b["falsification"]
                .as_object_mut()
                .unwrap()
                .remove("campaign");
        },
    );
    push(
        "campaign-unknown-field",
        "falsification.campaign gains a member the format does not have",
        "unknown-field",
        no.clone(),
        &|b| b["falsification"]["campaign"]["note"] = json!("trust me"),
    );
    // v3: bulk records.
    let bulk = |b: &mut Value, kind: &str| -> usize {
        let obs = b["obligations"].as_array().unwrap();
        obs.iter()
            .position(|o| o["id"] == format!("bulk/{kind}"))
            .unwrap()
    };
    push(
        "bulk-agent-dropped",
        "an agent dropped from bulk/arena: its arena obligation is held by nothing",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = bulk(b, "arena");
            b["obligations"][i]["agents"].as_array_mut().unwrap().pop();
        },
    );
    push(
        "bulk-agent-twice",
        "an agent named twice in bulk/start",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = bulk(b, "start");
            let first = b["obligations"][i]["agents"][0].clone();
            b["obligations"][i]["agents"]
                .as_array_mut()
                .unwrap()
                .push(first);
        },
    );
    push(
        "bulk-and-own-record",
        "an obligation held in bulk/start also given its own record",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = bulk(b, "start");
            let a = b["obligations"][i]["agents"][0]
                .as_str()
                .unwrap()
                .to_string();
            let own = json!({"id": format!("start/{a}"), "kind": "start", "agents": [a],
                "verdict": "certified", "detail": {"window": [0.0, 0.0], "slabs": 1},
                "witness": {"by": "slabs", "slabs": [{"t": [0.0, 0.0]}]}});
            b["obligations"].as_array_mut().unwrap().push(own);
        },
    );
    push(
        "bulk-obstacle-kind",
        "bulk/arena renamed bulk/obstacle: obstacles are not held in bulk",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = bulk(b, "arena");
            b["obligations"][i]["id"] = json!("bulk/obstacle");
        },
    );
    push(
        "bulk-witness-slabs",
        "bulk/wellformed's witness replaced by an empty slab list",
        "witness-rejected",
        no.clone(),
        &|b| {
            let i = bulk(b, "wellformed");
            b["obligations"][i]["witness"] = json!({"by": "slabs", "slabs": []});
        },
    );
    push(
        "bulk-in-v2",
        "the certificate relabelled tubecert-certificate/v2 (campaign dropped): v2 has no bulk records",
        "inconsistent",
        no.clone(),
        &|b| {
            b["format"] = json!("tubecert-certificate/v2");
            b["falsification"].as_object_mut().unwrap().remove("campaign");
        },
    );
    push(
        "signer-not-pinned",
        "the genuine content, but the policy pins another signer",
        "policy-violation",
        Some(json!({"signer_key_id": format!("sha256:{}", "0".repeat(64))})),
        &|_| {},
    );
    out
}

/// The manifest line of a variant.
pub fn manifest_line(f: &Forged) -> String {
    format!(
        "{}.json\t{}\t{}\t{}",
        f.name,
        f.expect,
        f.policy.as_ref().map_or("-".to_string(), |p| p.to_string()),
        f.description
    )
}

/// A forged certificate of about `target` bytes built from `text`: the
/// scenario grown to thousands of agents and the obligations to tens of
/// thousands of records naming them, with both hashes recomputed, so that
/// only the signature (which is not renewed) is wrong. Before issue 12,
/// `verify` spent minutes on such a file before it looked at the signature.
pub fn forged_large(text: &str, target: usize) -> String {
    let mut cert: Value = serde_json::from_str(text).expect("a certificate is JSON");
    let agent0 = cert["scenario"]["content"]["agents"][0].clone();
    let ob0 = cert["obligations"][0].clone();
    let per_agent = agent0.to_string().len() + 2 * ob0.to_string().len();
    let n = (target / per_agent).max(10);
    let agents: Vec<Value> = (0..n)
        .map(|i| {
            let mut a = agent0.clone();
            a["name"] = json!(format!("forged-agent-{i}"));
            a
        })
        .collect();
    let obligations: Vec<Value> = (0..2 * n)
        .map(|i| {
            let mut o = ob0.clone();
            o["id"] = json!(format!("wellformed/forged-agent-{}/{i}", i / 2));
            o["agents"] = json!([format!("forged-agent-{}", n - 1 - i / 2)]);
            o
        })
        .collect();
    cert["scenario"]["content"]["agents"] = Value::Array(agents);
    cert["obligations"] = Value::Array(obligations);
    rehash(&mut cert, "scenario");
    rehash(&mut cert, "plan");
    serde_json::to_string(&cert).expect("serialises")
}
