//! Test certificates built from a small in-memory scenario, a hand-made plan
//! of simple tubes, and placeholder obligation records (the real checker and
//! falsifier records are plugged in by `certify`).

#![allow(dead_code)]

use ed25519_dalek::SigningKey;
use serde_json::{json, Value};
use tubecert::cert::model::{
    CertificateBody, FalsificationRecord, ObligationRecord, ObligationVerdict,
};
use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::{Plan, Segment, Tube};

pub const SCENARIO: &str = include_str!("../fixtures/cert_common-cert-test-pair.toml");

pub fn scenario() -> Scenario {
    scenario::from_str(SCENARIO, Syntax::Toml).expect("the test scenario is valid")
}

/// Two segments per agent: a cubic ramp along x, then a constant box.
pub fn plan(s: &Scenario) -> Plan {
    let tubes = s
        .agents
        .iter()
        .map(|a| {
            let (ylo, yhi) = (a.start.lo[1] + 0.05, a.start.hi[1] - 0.05);
            let ramp = Segment::new(
                0.0,
                10.0,
                vec![vec![0.6, 3.0, 6.0, 9.1], vec![ylo]],
                vec![vec![0.9, 3.3, 6.3, 9.4], vec![yhi]],
            )
            .expect("valid segment");
            let stay = Segment::new(
                10.0,
                s.horizon,
                vec![vec![9.1], vec![ylo]],
                vec![vec![9.4], vec![yhi]],
            )
            .expect("valid segment");
            Tube::new(a.name.clone(), vec![ramp, stay]).expect("valid tube")
        })
        .collect();
    Plan::new(s.name.clone(), Some(s.canonical_sha256()), tubes, None).expect("valid plan")
}

/// An obligation record of `agents` (no detail unless given).
fn record(
    id: String,
    kind: &str,
    agents: &[&str],
    verdict: ObligationVerdict,
    detail: Value,
    witness: Value,
) -> ObligationRecord {
    ObligationRecord {
        id,
        kind: kind.into(),
        agents: agents.iter().map(|a| a.to_string()).collect(),
        verdict,
        detail,
        witness,
    }
}

pub fn obligations(s: &Scenario, verdict_of_last: ObligationVerdict) -> Vec<ObligationRecord> {
    let mut out = Vec::new();
    let certified = ObligationVerdict::Certified;
    for a in &s.agents {
        let name = [a.name.as_str()];
        for kind in ["wellformed", "start", "reach-stay", "arena"] {
            let slab = json!({ "t": [0.0, 10.0], "dim": 0, "side": "lower", "margin": 0.125 });
            let witness = json!({ "slabs": [slab] });
            let id = format!("{kind}/{}", a.name);
            out.push(record(id, kind, &name, certified, Value::Null, witness));
        }
        let slab = json!({ "t": [0.0, 20.0], "dim": 1, "side": "upper", "certain": true });
        let id = format!("obstacle/{}/pillar", a.name);
        let detail = json!({ "note": "separated in y" });
        out.push(record(
            id,
            "obstacle",
            &name,
            certified,
            detail,
            json!({ "slabs": [slab] }),
        ));
    }
    let slab = json!({ "t": [0.0, 20.0], "dim": 1, "gap": 2.4 });
    let witness = json!({ "broad_phase": false, "slabs": [slab] });
    let pair = ["south", "north"];
    let id = "pair/south/north".to_string();
    out.push(record(
        id,
        "pair",
        &pair,
        verdict_of_last,
        Value::Null,
        witness,
    ));
    out
}

pub fn falsification() -> FalsificationRecord {
    FalsificationRecord {
        // Above 2^53: must survive as a decimal string.
        seed: 12_345_678_901_234_567_890,
        cases: 64,
        failed: 0,
        agents: vec![
            json!({ "agent": "south", "cases": 32, "worst_error": 0.4375, "inside": true }),
            json!({ "agent": "north", "cases": 32, "worst_error": 0.5, "inside": true }),
        ],
        counterexamples: vec![],
        adversary: Some("all".into()),
        campaign: None,
    }
}

/// A body whose obligation records are the real checker's, so that the
/// trusted witness re-check of `tubecert verify` accepts them. `Refuted`:
/// the north tube is moved into the south lane (the pair collides);
/// `Inconclusive`: the checker runs with no slab budget (nothing decided
/// beyond the broad phase); `Certified`: the plan as it is.
pub fn body_with(last: ObligationVerdict, f: FalsificationRecord) -> CertificateBody {
    let s = scenario();
    let mut p = plan(&s);
    let mut settings = tubecert::check::Settings::default();
    match last {
        ObligationVerdict::Certified => {}
        ObligationVerdict::Refuted => {
            let south = p.tubes[0].segments().to_vec();
            p = Plan::new(
                s.name.clone(),
                Some(s.canonical_sha256()),
                vec![
                    p.tubes[0].clone(),
                    Tube::new("north", south).expect("valid tube"),
                ],
                None,
            )
            .expect("valid plan");
        }
        ObligationVerdict::Inconclusive => settings.max_slabs = 0,
    }
    // The campaign's summaries name the tubes they tested, as the falsifier
    // writes them (verify checks this).
    let mut f = f;
    let hashes: std::collections::HashMap<String, String> =
        tubecert::falsify::tube_sha256s(&p).into_iter().collect();
    for a in &mut f.agents {
        if let Some(h) = a["agent"].as_str().and_then(|n| hashes.get(n)) {
            if a.get("tube_sha256").is_none() {
                a["tube_sha256"] = json!(h);
            }
        }
        if a.get("failures").is_none() {
            a["failures"] = json!(0);
        }
    }
    let report = tubecert::check::check(&s, &p, &settings).expect("the test plan checks");
    let records = tubecert::cert::obligations::records(&report);
    let mut body = CertificateBody::new(
        &s,
        &p,
        serde_json::to_value(&report.settings).expect("settings serialise"),
        records,
        report
            .side_conditions
            .iter()
            .map(|c| serde_json::to_value(c).expect("serialise"))
            .collect(),
        f,
        tubecert::cert::time::issued_at_from_source_date_epoch("1700000000").expect("valid epoch"),
    )
    .expect("the test body builds");
    bind_campaign(&mut body);
    body
}

/// Binds (v3) a campaign of the body's record: its hashes, seed, adversary
/// and cases per agent, as `certify` writes it (no campaign when no agent
/// was tested).
pub fn bind_campaign(body: &mut CertificateBody) {
    let f = &body.falsification;
    if f.agents.is_empty() {
        return;
    }
    body.falsification.campaign = Some(tubecert::cert::model::CampaignBinding {
        report_sha256: "0".repeat(64),
        scenario_sha256: body.scenario.sha256.clone(),
        plan_sha256: body.plan.sha256.clone(),
        seed: f.seed,
        cases_per_agent: f.cases / f.agents.len() as u64,
        regression_failures: 0,
        adversary: f.adversary.clone().unwrap_or_default(),
        settings: json!({}),
    });
}

pub fn body() -> CertificateBody {
    body_with(ObligationVerdict::Certified, falsification())
}

/// A fixed test key (never use for anything real).
pub fn key(n: u8) -> SigningKey {
    SigningKey::from_bytes(&[n; 32])
}

/// A signed certificate, as the text of a file.
pub fn certificate_text(body: &CertificateBody, k: &SigningKey) -> String {
    tubecert::cert::sign::to_file_text(&tubecert::cert::sign(body, k).expect("signs"))
}
