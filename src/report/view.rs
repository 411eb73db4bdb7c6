//! A lenient view of a certificate for presentation.
//!
//! The report reads the documented JSON format (docs/formats.md §3) as a
//! [`serde_json::Value`] and picks out what it shows. The stable parts — the
//! embedded scenario and plan — are read with the ordinary strict readers;
//! the parts whose shape belongs to other modules (obligation `detail` and
//! `witness`, side conditions, falsification summaries and counterexamples)
//! are looked up under plausible keys and otherwise shown generically. A
//! missing or unexpected field never makes the report fail: it is shown as
//! absent. Nothing here is verified — that is `tubecert verify`'s job.

use serde_json::Value;

use crate::plan::Plan;
use crate::scenario::{self, Scenario, Syntax};

/// Everything the report shows, as far as it could be read.
pub(crate) struct CertView {
    pub format: Option<String>,
    pub tool: Option<String>,
    pub issued_at: Option<String>,
    pub verdict: String,
    pub scenario_sha256: Option<String>,
    pub plan_sha256: Option<String>,
    pub scenario: Result<Scenario, String>,
    pub plan: Result<Plan, String>,
    pub negotiation: Option<NegView>,
    pub checker_settings: Option<Value>,
    pub obligations: Vec<ObView>,
    pub side_conditions: Vec<Value>,
    pub falsification: Option<FalsView>,
    pub signature: Option<SigView>,
}

/// One obligation record.
pub(crate) struct ObView {
    pub id: String,
    pub kind: String,
    pub agents: Vec<String>,
    pub verdict: String,
    pub detail: Value,
    pub witness: Value,
}

/// A box named after the set it encloses (`R(t)` of an agent, an obstacle...).
#[derive(Clone, Debug)]
pub(crate) struct NamedBox {
    pub of: String,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

/// The counterexample of a refuted obligation.
pub(crate) struct CexView {
    pub time: Option<f64>,
    pub boxes: Vec<NamedBox>,
    pub reason: Option<String>,
}

/// The negotiation log, read leniently.
pub(crate) struct NegView {
    pub status: Option<String>,
    pub order: Option<String>,
    pub rounds: Vec<RoundView>,
    pub failure: Option<Value>,
}

/// One hub turn.
pub(crate) struct RoundView {
    pub iteration: Option<u64>,
    pub hub: String,
    pub uploaded: Vec<(String, u64)>,
    pub collision: Option<CollisionView>,
    pub updated: Option<(String, u64)>,
    pub t_freeze: Option<f64>,
}

/// The collision a hub found.
pub(crate) struct CollisionView {
    pub with: Vec<String>,
    pub t_lo: Option<f64>,
    pub t_hi: Option<f64>,
}

/// The falsification campaign.
pub(crate) struct FalsView {
    pub seed: Option<String>,
    pub cases: Option<u64>,
    pub failed: Option<u64>,
    pub agents: Vec<Value>,
    pub counterexamples: Vec<FalsCex>,
}

/// One falsification counterexample, with the parts found under plausible keys.
pub(crate) struct FalsCex {
    pub raw: Value,
    pub agent: Option<String>,
    pub time: Option<f64>,
    pub margin: Option<f64>,
    pub initial_state: Option<Vec<f64>>,
    pub state: Option<Vec<f64>>,
    /// `(t, x)` points of a state trajectory, when the counterexample has one.
    pub trajectory: Vec<(f64, Vec<f64>)>,
}

/// `signature {alg, key_id, value}`.
pub(crate) struct SigView {
    pub alg: Option<String>,
    pub key_id: Option<String>,
    pub value: Option<String>,
}

/// `v[key]` as a string (numbers written in decimal).
pub(crate) fn get_str(v: &Value, key: &str) -> Option<String> {
    match v.get(key)? {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

/// `v[key]` as a finite number.
pub(crate) fn get_f64(v: &Value, key: &str) -> Option<f64> {
    v.get(key)?.as_f64().filter(|x| x.is_finite())
}

/// `v[key]` as a non-negative integer.
pub(crate) fn get_u64(v: &Value, key: &str) -> Option<u64> {
    v.get(key)?.as_u64()
}

/// The first of `keys`, where each key may be a dotted path (`violation.t`).
pub(crate) fn lookup<'a>(v: &'a Value, keys: &[&str]) -> Option<&'a Value> {
    keys.iter().find_map(|k| {
        let mut cur = v;
        for part in k.split('.') {
            cur = cur.get(part)?;
        }
        (!cur.is_null()).then_some(cur)
    })
}

/// The first of `keys` that holds a finite number.
pub(crate) fn lookup_f64(v: &Value, keys: &[&str]) -> Option<f64> {
    keys.iter().find_map(|k| {
        lookup(v, &[k])
            .and_then(Value::as_f64)
            .filter(|x| x.is_finite())
    })
}

/// A JSON array of finite numbers.
pub(crate) fn as_vec_f64(v: &Value) -> Option<Vec<f64>> {
    let a = v.as_array()?;
    a.iter()
        .map(|x| x.as_f64().filter(|x| x.is_finite()))
        .collect()
}

fn strings(v: Option<&Value>) -> Vec<String> {
    v.and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|x| x.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default()
}

fn version(v: Option<&Value>) -> Option<(String, u64)> {
    let v = v?;
    Some((get_str(v, "agent")?, get_u64(v, "version").unwrap_or(0)))
}

impl CertView {
    /// Reads what it can; fails only if `cert` is not a JSON object or
    /// declares a format that is not a tubecert certificate.
    pub fn read(cert: &Value) -> Result<CertView, String> {
        let obj = cert
            .as_object()
            .ok_or_else(|| "a certificate is a JSON object".to_string())?;
        let format = get_str(cert, "format");
        if let Some(f) = &format {
            if !f.starts_with("tubecert-certificate/") {
                return Err(format!("format {f:?} is not a tubecert certificate"));
            }
        }
        let tool = cert.get("tool").map(|t| {
            format!(
                "{} {}",
                get_str(t, "name").unwrap_or_else(|| "?".into()),
                get_str(t, "version").unwrap_or_default()
            )
            .trim()
            .to_string()
        });
        let section = |k: &str| obj.get(k).unwrap_or(&Value::Null);
        let scenario_v = section("scenario");
        let plan_v = section("plan");
        let scenario = match scenario_v.get("content") {
            Some(c) => serde_json::to_string(c)
                .map_err(|e| e.to_string())
                .and_then(|text| {
                    scenario::from_str(&text, Syntax::Json).map_err(|e| e.to_string())
                }),
            None => Err("the certificate has no scenario.content".into()),
        };
        let plan_content = plan_v.get("content");
        let plan = read_plan(plan_content);
        let negotiation = plan_content
            .and_then(|c| c.get("negotiation"))
            .filter(|n| n.is_object())
            .map(read_negotiation);
        let obligations = cert
            .get("obligations")
            .and_then(Value::as_array)
            .map(|a| a.iter().map(read_obligation).collect())
            .unwrap_or_default();
        let side_conditions = match cert.get("side_conditions") {
            Some(Value::Array(a)) => a.clone(),
            Some(Value::Null) | None => Vec::new(),
            Some(other) => vec![other.clone()],
        };
        let falsification = cert
            .get("falsification")
            .filter(|f| f.is_object())
            .map(read_falsification);
        let signature = cert
            .get("signature")
            .filter(|s| s.is_object())
            .map(|s| SigView {
                alg: get_str(s, "alg"),
                key_id: get_str(s, "key_id"),
                value: get_str(s, "value"),
            });
        Ok(CertView {
            format,
            tool,
            issued_at: get_str(cert, "issued_at"),
            verdict: get_str(cert, "verdict").unwrap_or_else(|| "unknown".into()),
            scenario_sha256: get_str(scenario_v, "sha256"),
            plan_sha256: get_str(plan_v, "sha256"),
            scenario,
            plan,
            negotiation,
            checker_settings: cert.get("checker").and_then(|c| c.get("settings")).cloned(),
            obligations,
            side_conditions,
            falsification,
            signature,
        })
    }

    /// Obligations that are not certified.
    pub fn failing(&self) -> impl Iterator<Item = &ObView> {
        self.obligations.iter().filter(|o| o.verdict != "certified")
    }

    /// Number of obligations with this verdict.
    pub fn count(&self, verdict: &str) -> usize {
        self.obligations
            .iter()
            .filter(|o| o.verdict == verdict)
            .count()
    }
}

/// The plan, strictly; if only the negotiation log does not fit the plan
/// reader (its shape is still evolving), the tubes without it.
fn read_plan(content: Option<&Value>) -> Result<Plan, String> {
    let content = content.ok_or_else(|| "the certificate has no plan.content".to_string())?;
    match Plan::from_json_value(content.clone()) {
        Ok(p) => Ok(p),
        Err(first) => {
            let stripped: serde_json::Map<String, Value> = match content.as_object() {
                Some(o) => o
                    .iter()
                    .filter(|(k, _)| *k != "negotiation")
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
                None => return Err(first.to_string()),
            };
            Plan::from_json_value(Value::Object(stripped)).map_err(|_| first.to_string())
        }
    }
}

fn read_obligation(v: &Value) -> ObView {
    ObView {
        id: get_str(v, "id").unwrap_or_else(|| "?".into()),
        kind: get_str(v, "kind").unwrap_or_default(),
        agents: strings(v.get("agents")),
        verdict: get_str(v, "verdict").unwrap_or_else(|| "unknown".into()),
        detail: v.get("detail").cloned().unwrap_or(Value::Null),
        witness: v.get("witness").cloned().unwrap_or(Value::Null),
    }
}

fn read_negotiation(v: &Value) -> NegView {
    let rounds = v
        .get("rounds")
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .map(|r| RoundView {
                    iteration: get_u64(r, "iteration"),
                    hub: get_str(r, "hub").unwrap_or_else(|| "?".into()),
                    uploaded: r
                        .get("uploaded")
                        .and_then(Value::as_array)
                        .map(|u| u.iter().filter_map(|x| version(Some(x))).collect())
                        .unwrap_or_default(),
                    collision: r.get("collision").filter(|c| c.is_object()).map(|c| {
                        CollisionView {
                            with: strings(c.get("with")),
                            t_lo: get_f64(c, "t_lo"),
                            t_hi: get_f64(c, "t_hi"),
                        }
                    }),
                    updated: version(r.get("updated")),
                    t_freeze: get_f64(r, "t_freeze"),
                })
                .collect()
        })
        .unwrap_or_default();
    NegView {
        status: get_str(v, "status"),
        order: get_str(v, "order"),
        rounds,
        failure: v.get("failure").filter(|f| !f.is_null()).cloned(),
    }
}

fn read_falsification(v: &Value) -> FalsView {
    FalsView {
        seed: get_str(v, "seed"),
        cases: get_u64(v, "cases"),
        failed: get_u64(v, "failed"),
        agents: v
            .get("agents")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default(),
        counterexamples: v
            .get("counterexamples")
            .and_then(Value::as_array)
            .map(|a| a.iter().map(read_falsification_cex).collect())
            .unwrap_or_default(),
    }
}

fn read_falsification_cex(v: &Value) -> FalsCex {
    let state_keys = ["x", "state", "position", "p"];
    let trajectory = lookup(v, &["trajectory", "trace", "states"])
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|p| {
                    let t = lookup_f64(p, &["t", "time"])?;
                    let x = lookup(p, &state_keys).and_then(as_vec_f64)?;
                    Some((t, x))
                })
                .collect()
        })
        .unwrap_or_default();
    FalsCex {
        agent: lookup(v, &["agent", "case.agent"]).and_then(|a| a.as_str().map(str::to_string)),
        time: lookup_f64(
            v,
            &[
                "time",
                "t",
                "violation.t",
                "violation.time",
                "t_fail",
                "t_worst",
            ],
        ),
        margin: lookup_f64(v, &["margin", "worst_margin", "violation.margin"])
            .or_else(|| lookup_f64(v, &["max_abs_e", "violation.e", "e"]).map(|e| 1.0 - e.abs())),
        initial_state: lookup(v, &["initial_state", "x0", "state0", "input.x0"])
            .and_then(as_vec_f64),
        state: lookup(
            v,
            &["state", "final_state", "violation.state", "violation.x"],
        )
        .and_then(as_vec_f64),
        trajectory,
        raw: v.clone(),
    }
}

impl ObView {
    /// The witness size: the number of slabs or entries it lists.
    pub fn witness_size(&self) -> Option<usize> {
        match &self.witness {
            Value::Null => None,
            Value::Array(a) => Some(a.len()),
            Value::Object(o) => {
                for k in ["slabs", "entries", "pieces", "items"] {
                    if let Some(Value::Array(a)) = o.get(k) {
                        return Some(a.len());
                    }
                }
                o.values()
                    .find_map(|x| x.as_array().map(Vec::len))
                    .or(Some(1))
            }
            _ => Some(1),
        }
    }

    /// How the witness proves the claim (`slabs`, `broad-phase`, ...).
    pub fn witness_by(&self) -> Option<String> {
        get_str(&self.witness, "by").or_else(|| get_str(&self.witness, "kind"))
    }

    /// The counterexample of a refuted obligation, from `detail`.
    pub fn counterexample(&self) -> Option<CexView> {
        if self.verdict != "refuted" {
            return None;
        }
        // The documented shape is `{time, boxes, reason}`; accept it wrapped
        // once, too.
        let d = ["counterexample", "refuted"]
            .iter()
            .find_map(|k| self.detail.get(*k).filter(|v| v.is_object()))
            .unwrap_or(&self.detail);
        let boxes = lookup(d, &["boxes", "enclosures"])
            .and_then(Value::as_array)
            .map(|a| {
                a.iter()
                    .filter_map(|b| {
                        Some(NamedBox {
                            of: get_str(b, "of")
                                .or_else(|| get_str(b, "name"))
                                .unwrap_or_else(|| "?".into()),
                            lo: b.get("lo").and_then(as_vec_f64)?,
                            hi: b.get("hi").and_then(as_vec_f64)?,
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        Some(CexView {
            time: lookup_f64(d, &["time", "t"]),
            boxes,
            reason: lookup(d, &["reason", "message"]).and_then(|r| r.as_str().map(str::to_string)),
        })
    }
}

/// Worst margin of a per-agent falsification summary, under plausible keys.
pub(crate) fn summary_margin(v: &Value) -> Option<f64> {
    lookup_f64(v, &["worst_margin", "margin", "min_margin"])
        .or_else(|| lookup_f64(v, &["max_abs_e", "worst_e"]).map(|e| 1.0 - e.abs()))
}

/// Failures of a per-agent falsification summary.
pub(crate) fn summary_failures(v: &Value) -> Option<u64> {
    lookup(v, &["failures", "failed"]).and_then(Value::as_u64)
}
