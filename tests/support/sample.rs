//! Hand-made sample certificates in the documented format, for the report's
//! tests, the `report_sample` example and the browser check.
//!
//! They are **not** produced by the checker or the falsifier: the tubes are
//! piecewise-linear hand-made tubes, the obligations placeholders with the
//! documented shapes (`detail` of a refuted obligation with `time`, `boxes`,
//! `reason`; witnesses `{"by": "slabs", "slabs": [...]}`), and the signature
//! is a dummy value. They exist to exercise every part of the report.
//!
//! Test tooling (`tests/support/`), not part of the shipped library: included
//! with `#[path]` by the tests and examples that need it.

#![allow(dead_code)]

use serde_json::{json, Value};

use tubecert::plan::{
    Collision, Failure, Negotiation, NegotiationStatus, Plan, Round, TubeVersion,
};
use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::tube::{Segment, Tube};

/// Which sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sample {
    /// Three robots in 2-D, one freeze, all certified.
    Certified2d,
    /// Three drones in 3-D, all certified.
    Certified3d,
    /// The 2-D sample without the freeze: a refuted pair, an inconclusive
    /// obstacle, failed negotiation and a falsification counterexample.
    Refuted2d,
    /// `n` agents on a grid in 2-D with every pair obligation listed.
    Large(usize),
}

/// A tube through waypoints `(t, lo, hi)`, linear in between (degree 0
/// where a waypoint repeats the previous box). The first waypoint must be at
/// `t = 0`; the last one defines the horizon.
pub fn waypoint_tube(agent: &str, points: &[(f64, Vec<f64>, Vec<f64>)]) -> Tube {
    let segs = points
        .windows(2)
        .map(|w| {
            let (t0, lo0, hi0) = &w[0];
            let (t1, lo1, hi1) = &w[1];
            let coeffs = |a: &[f64], b: &[f64]| -> Vec<Vec<f64>> {
                a.iter()
                    .zip(b)
                    .map(|(x, y)| if x == y { vec![*x] } else { vec![*x, *y] })
                    .collect()
            };
            Segment::new(*t0, *t1, coeffs(lo0, lo1), coeffs(hi0, hi1))
                .expect("sample segments are well formed")
        })
        .collect();
    Tube::new(agent, segs).expect("sample tubes are contiguous")
}

fn boxed(c: &[f64], half: f64) -> (Vec<f64>, Vec<f64>) {
    (
        c.iter().map(|x| x - half).collect(),
        c.iter().map(|x| x + half).collect(),
    )
}

fn lerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect()
}

/// Start centre to target centre by `t_p`, then parked; optionally frozen
/// over `[t_f, t_hi]` (and then finishing by `t_p`).
fn straight(
    agent: &str,
    s: &[f64],
    g: &[f64],
    half: f64,
    t_p: f64,
    h: f64,
    freeze: Option<(f64, f64)>,
) -> Tube {
    let (slo, shi) = boxed(s, half);
    let (glo, ghi) = boxed(g, half);
    let mut pts = vec![(0.0, slo, shi)];
    if let Some((tf, thi)) = freeze {
        let c = lerp(s, g, tf / t_p);
        let (lo, hi) = boxed(&c, half);
        pts.push((tf, lo.clone(), hi.clone()));
        pts.push((thi, lo, hi));
    }
    pts.push((t_p, glo.clone(), ghi.clone()));
    if t_p < h {
        pts.push((h, glo, ghi));
    }
    waypoint_tube(agent, &pts)
}

const DEFAULTS: &str = r#"
[defaults]
deadline = 80.0
radius = 0.0
disturbance = 0.02
min_width = 0.1
max_width = 0.6
dynamics = { model = "single_integrator", gain_min = 0.8, gain_max = 1.2 }
controller = { gain = 1.0 }
"#;

fn scenario_2d() -> Scenario {
    let text = include_str!("../fixtures/sample-robots-2d.toml").replace("{DEFAULTS}", DEFAULTS);
    scenario::from_str(&text, Syntax::Toml).expect("the 2-D sample scenario is valid")
}

fn scenario_3d() -> Scenario {
    let text = include_str!("../fixtures/sample-drones-3d.toml").replace("{DEFAULTS}", DEFAULTS);
    scenario::from_str(&text, Syntax::Toml).expect("the 3-D sample scenario is valid")
}

fn scenario_grid(n: usize) -> Scenario {
    let cols = 15usize;
    let rows = n.div_ceil(cols).max(1);
    let mut text = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"sample-grid-{n}\"\ndescription = \"{n} agents on a grid (report sample)\"\ndimension = 2\nhorizon = 100.0\n[arena]\nlo = [0.0, 0.0]\nhi = [{}.0, {}.0]\n{DEFAULTS}\n",
        cols * 6,
        rows * 5
    );
    for i in 0..n {
        let (r, c) = ((i / cols) as f64, (i % cols) as f64);
        text.push_str(&format!(
            "[[agents]]\nname = \"a{i:04}\"\nstart = {{ lo = [{}, {}], hi = [{}, {}] }}\ntarget = {{ lo = [{}, {}], hi = [{}, {}] }}\n",
            6.0 * c + 1.0,
            5.0 * r + 1.0,
            6.0 * c + 2.0,
            5.0 * r + 2.0,
            6.0 * c + 3.5,
            5.0 * r + 2.5,
            6.0 * c + 4.5,
            5.0 * r + 3.5
        ));
    }
    scenario::from_str(&text, Syntax::Toml).expect("the grid sample scenario is valid")
}

fn version(agent: &str, v: u32) -> TubeVersion {
    TubeVersion {
        agent: agent.to_string(),
        version: v,
    }
}

fn tubes_for(scn: &Scenario, freeze: &[(usize, f64, f64)]) -> Vec<Tube> {
    scn.agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let f = freeze.iter().find(|f| f.0 == i).map(|f| (f.1, f.2));
            straight(
                &a.name,
                &a.start.center(),
                &a.target.center(),
                0.3 * a.start.size()[0],
                a.deadline,
                scn.horizon,
                f,
            )
        })
        .collect()
}

/// A negotiation log with one hub turn per agent; `collisions` lists
/// `(hub index, other index, t_lo, t_hi, t_f)`.
fn negotiation(scn: &Scenario, collisions: &[(usize, usize, f64, f64, f64)]) -> Negotiation {
    let names: Vec<&str> = scn.agents.iter().map(|a| a.name.as_str()).collect();
    let rounds = names
        .iter()
        .enumerate()
        .map(|(i, hub)| {
            let c = collisions.iter().find(|c| c.0 == i);
            Round {
                iteration: 1,
                hub: hub.to_string(),
                uploaded: names
                    .iter()
                    .filter(|n| *n != hub)
                    .map(|n| {
                        let redefined = collisions.iter().any(|c| names[c.0] == *n && c.0 < i);
                        version(n, u32::from(redefined))
                    })
                    .collect(),
                collision: c.map(|c| Collision {
                    with: vec![names[c.1].to_string()],
                    t_lo: c.2,
                    t_hi: c.3,
                }),
                updated: version(hub, u32::from(c.is_some())),
                t_freeze: c.map(|c| c.4),
                action: None,
            }
        })
        .collect();
    Negotiation {
        status: NegotiationStatus::Resolved,
        order: "sequential".into(),
        rounds,
        failure: None,
        repair: None,
    }
}

fn sha(v: &Value) -> String {
    tubecert::canonical::sha256_hex(
        tubecert::canonical::to_canonical_string(v)
            .expect("sample values are canonical")
            .as_bytes(),
    )
}

fn certified(id: String, kind: &str, agents: &[&str], horizon: f64) -> Value {
    let witness = if kind == "pair" {
        json!({"by": "broad-phase"})
    } else {
        json!({"by": "slabs", "slabs": [{"t": [0.0, horizon / 2.0]}, {"t": [horizon / 2.0, horizon]}]})
    };
    json!({"id": id, "kind": kind, "agents": agents, "verdict": "certified", "detail": null, "witness": witness})
}

fn obligations(scn: &Scenario) -> Vec<Value> {
    let mut out = Vec::new();
    let h = scn.horizon;
    for a in &scn.agents {
        for kind in ["wellformed", "start", "reach-stay", "arena"] {
            out.push(certified(format!("{kind}/{}", a.name), kind, &[&a.name], h));
        }
        for o in &scn.obstacles {
            out.push(certified(
                format!("obstacle/{}/{}", a.name, o.name),
                "obstacle",
                &[&a.name],
                h,
            ));
        }
    }
    for (i, a) in scn.agents.iter().enumerate() {
        for b in &scn.agents[i + 1..] {
            out.push(certified(
                format!("pair/{}/{}", a.name, b.name),
                "pair",
                &[&a.name, &b.name],
                h,
            ));
        }
    }
    out
}

fn side_conditions(scn: &Scenario, plan: &Plan) -> Vec<Value> {
    scn.agents
        .iter()
        .zip(&plan.tubes)
        .map(|(a, t)| {
            let (lo, _) = t.eval_derivative(1.0);
            let v = lo.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            json!({"agent": a.name, "wall_speed": v, "input": null,
                   "sampling": {"sample_period": 0.01, "limit": 0.05, "status": "holds"}})
        })
        .collect()
}

fn falsification_agents(scn: &Scenario) -> Vec<Value> {
    scn.agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            json!({"agent": a.name, "model": "single_integrator", "cases": 64, "failures": 0, "stalled": 0,
                   "worst_margin": 0.2 + 0.5 * ((i * 7919) % 101) as f64 / 101.0,
                   "worst_margin_time": 10.0 + (i % 50) as f64, "first_failure": null,
                   "settings": {"step": 0.01, "sample_period": null}})
        })
        .collect()
}

/// The certificate JSON of a sample.
pub fn certificate(sample: Sample) -> Value {
    let (scn, tubes, neg) = match sample {
        Sample::Refuted2d => {
            let scn = scenario_2d();
            let tubes = tubes_for(&scn, &[]);
            let mut neg = negotiation(&scn, &[(1, 0, 38.0, 44.0, 30.0)]);
            // The hub found the collision but could not freeze: nothing changed.
            for r in &mut neg.rounds {
                r.t_freeze = None;
                r.updated.version = 0;
                r.uploaded.iter_mut().for_each(|u| u.version = 0);
            }
            neg.status = NegotiationStatus::Failed;
            neg.failure = Some(Failure {
                agents: vec!["robot-1".into(), "robot-2".into()],
                window: [38.0, 44.0],
                cause: "no frozen box is free over the collision window".into(),
            });
            (scn, tubes, neg)
        }
        Sample::Certified2d => {
            let scn = scenario_2d();
            let tubes = tubes_for(&scn, &[(1, 30.0, 45.0)]);
            let neg = negotiation(&scn, &[(1, 0, 38.0, 44.0, 30.0)]);
            (scn, tubes, neg)
        }
        Sample::Certified3d => {
            let scn = scenario_3d();
            let tubes = tubes_for(&scn, &[(2, 25.0, 35.0)]);
            let neg = negotiation(&scn, &[(2, 0, 30.0, 34.0, 25.0)]);
            (scn, tubes, neg)
        }
        Sample::Large(n) => {
            let scn = scenario_grid(n);
            let freezes: Vec<(usize, f64, f64)> =
                (0..n).step_by(37).map(|i| (i, 20.0, 30.0)).collect();
            let coll: Vec<_> = (0..n)
                .step_by(37)
                .map(|i| (i, (i + 1) % n, 25.0, 30.0, 20.0))
                .collect();
            let tubes = tubes_for(&scn, &freezes);
            let neg = negotiation(&scn, &coll);
            (scn, tubes, neg)
        }
    };
    let plan =
        Plan::new(&scn.name, Some(scn.canonical_sha256()), tubes, Some(neg)).expect("sample plan");
    let mut obs = obligations(&scn);
    let mut falsification = json!({"seed": "1234", "cases": 64 * scn.agents.len(), "failed": 0,
        "agents": falsification_agents(&scn), "counterexamples": []});
    let mut verdict = "certified";
    if sample == Sample::Refuted2d {
        verdict = "refuted";
        let t = 40.0;
        let (lo1, hi1) = plan.tubes[0].eval(t);
        let (lo2, hi2) = plan.tubes[1].eval(t);
        for o in obs.iter_mut() {
            if o["id"] == "pair/robot-1/robot-2" {
                o["verdict"] = json!("refuted");
                o["witness"] = Value::Null;
                o["detail"] = json!({"time": t, "boxes": [
                    {"of": "robot-1", "lo": lo1, "hi": hi1},
                    {"of": "robot-2", "lo": lo2, "hi": hi2}],
                    "reason": "the inflated boxes overlap in every dimension"});
            }
            if o["id"] == "obstacle/robot-3/B1" {
                o["verdict"] = json!("inconclusive");
                o["witness"] = Value::Null;
                o["detail"] = json!({"t0": 61.0, "t1": 61.5, "pieces": [[61.0, 61.5]], "count": 1});
            }
        }
        let tube = &plan.tubes[1];
        let trace: Vec<Value> = (0..=40)
            .map(|j| {
                let t = 62.0 * j as f64 / 40.0;
                let (lo, hi) = tube.eval(t);
                // Drifts from the centre to just past the upper wall at the end.
                let s = (j as f64 / 40.0).powi(3) * 1.02;
                let x: Vec<f64> = lo
                    .iter()
                    .zip(&hi)
                    .map(|(l, u)| 0.5 * (l + u) + s * 0.5 * (u - l))
                    .collect();
                json!({"t": t, "x": x})
            })
            .collect();
        let x_end = trace
            .last()
            .and_then(|p| p.get("x"))
            .cloned()
            .unwrap_or(Value::Null);
        falsification["failed"] = json!(1);
        falsification["agents"][1]["failures"] = json!(1);
        falsification["agents"][1]["worst_margin"] = json!(-0.02);
        falsification["agents"][1]["first_failure"] =
            json!({"case": 17, "t": 62.0, "dim": 1, "e": 1.02});
        falsification["counterexamples"] = json!([{
            "agent": "robot-2", "adversary": "push-out", "time": 62.0, "margin": -0.02,
            "initial_state": trace[0]["x"], "state": x_end, "sample_period": 0.5, "trace": trace}]);
    }
    let scenario_content = scn.to_json_value();
    let plan_content = plan.to_json_value();
    json!({
        "format": "tubecert-certificate/v1",
        "tool": {"name": "tubecert", "version": env!("CARGO_PKG_VERSION")},
        "issued_at": "2026-01-01T00:00:00Z",
        "scenario": {"sha256": sha(&scenario_content), "content": scenario_content},
        "plan": {"sha256": sha(&plan_content), "content": plan_content},
        "checker": {"settings": {"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000, "conflict_resolution": 0.01}},
        "obligations": obs,
        "side_conditions": side_conditions(&scn, &plan),
        "falsification": falsification,
        "verdict": verdict,
        "signature": {"alg": "ed25519",
            "key_id": "sha256:0000000000000000000000000000000000000000000000000000000000000000",
            "value": "U0FNUExFIFNJR05BVFVSRSBOT1QgVkFMSUQ="}
    })
}
