//! Benchmark of certificate signing and verification (issue 7): builds
//! synthetic certificates for 2, 100 and 1000 agents (2-D lanes, each tube
//! four cubic segments, placeholder obligation records of realistic size)
//! and times body building, signing, writing, and verification
//! (strict parse, typed reading, hashes, scenario/plan re-load, signature).
//! The witness re-check is not included (the checker plugs in later).
//!
//! ```text
//! cargo run --release --example bench_cert
//! ```

use std::time::Instant;

use serde_json::json;
use tubecert::cert::model::{
    CertificateBody, FalsificationRecord, ObligationRecord, ObligationVerdict,
};
use tubecert::cert::verify::{verify_text, NoWitnessChecker};
use tubecert::scenario::{self, Syntax};
use tubecert::{Plan, Segment, Tube};

fn scenario_toml(n: usize) -> String {
    let mut s = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"bench-{n}\"\ndimension = 2\n\
         [arena]\nlo = [0.0, 0.0]\nhi = [10.0, {}.0]\n\
         [defaults]\ndeadline = 20.0\nradius = 0.05\ndisturbance = 0.01\nmin_width = 0.1\nmax_width = 0.4\n\
         dynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n",
        n
    );
    for i in 0..n {
        let y = i as f64 + 0.25;
        s.push_str(&format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {{ lo = [0.5, {y}], hi = [1.0, {}] }}\ntarget = {{ lo = [9.0, {y}], hi = [9.5, {}] }}\n",
            y + 0.5,
            y + 0.5
        ));
    }
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let key = ed25519_dalek::SigningKey::from_bytes(&[42; 32]);
    let keys = [key.verifying_key()];
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>12}",
        "agents", "bytes", "build ms", "sign ms", "write ms", "verify ms"
    );
    for n in [2usize, 100, 1000] {
        let s = scenario::from_str(&scenario_toml(n), Syntax::Toml)
            .expect("generated scenario is valid");
        let tubes: Vec<Tube> = s
            .agents
            .iter()
            .map(|a| {
                let (ylo, yhi) = (a.start.lo[1] + 0.05, a.start.hi[1] - 0.05);
                let segs = (0..4)
                    .map(|k| {
                        let (t0, t1) = (5.0 * k as f64, 5.0 * (k + 1) as f64);
                        let x0 = 0.6 + 2.1 * k as f64;
                        Segment::new(
                            t0,
                            t1,
                            vec![vec![x0, x0 + 0.7, x0 + 1.4, x0 + 2.1], vec![ylo; 4]],
                            vec![vec![x0 + 0.3, x0 + 1.0, x0 + 1.7, x0 + 2.4], vec![yhi; 4]],
                        )
                        .expect("valid segment")
                    })
                    .collect();
                Tube::new(a.name.clone(), segs).expect("valid tube")
            })
            .collect();
        let plan =
            Plan::new(s.name.clone(), Some(s.canonical_sha256()), tubes, None).expect("valid plan");
        let mut obligations = Vec::new();
        for (i, a) in s.agents.iter().enumerate() {
            for kind in ["wellformed", "start", "reach-stay", "arena"] {
                obligations.push(ObligationRecord {
                    id: format!("{kind}/{}", a.name),
                    kind: kind.into(),
                    agents: vec![a.name.clone()],
                    verdict: ObligationVerdict::Certified,
                    detail: serde_json::Value::Null,
                    witness: json!({ "slabs": (0..4).map(|k| json!({"t": [5.0 * k as f64, 5.0 * (k + 1) as f64], "dim": 0, "side": "lower"})).collect::<Vec<_>>() }),
                });
            }
            if i + 1 < s.agents.len() {
                let b = &s.agents[i + 1];
                obligations.push(ObligationRecord {
                    id: format!("pair/{}/{}", a.name, b.name),
                    kind: "pair".into(),
                    agents: vec![a.name.clone(), b.name.clone()],
                    verdict: ObligationVerdict::Certified,
                    detail: serde_json::Value::Null,
                    witness: json!({ "slabs": [{"t": [0.0, 20.0], "dim": 1, "side": "upper"}] }),
                });
            }
        }
        let reps = if n >= 1000 { 5 } else { 20 };
        let (mut tb, mut ts, mut tw, mut tv) = (vec![], vec![], vec![], vec![]);
        let mut size = 0;
        for _ in 0..reps {
            let t = Instant::now();
            let body = CertificateBody::new(
                &s,
                &plan,
                json!({"max_depth": 24}),
                obligations.clone(),
                vec![],
                FalsificationRecord::none(1),
                "2023-11-14T22:13:20Z".into(),
            )
            .expect("body builds");
            tb.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let cert = tubecert::cert::sign(&body, &key).expect("signs");
            ts.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let text = tubecert::cert::sign::to_file_text(&cert);
            tw.push(t.elapsed().as_secs_f64() * 1e3);
            size = text.len();
            let t = Instant::now();
            let v = verify_text(&text, &keys, &NoWitnessChecker).expect("verifies");
            tv.push(t.elapsed().as_secs_f64() * 1e3);
            assert_eq!(v.body.obligations.len(), obligations.len());
        }
        println!(
            "{n:>6} {size:>10} {:>10.2} {:>10.2} {:>10.2} {:>12.2}",
            median(tb),
            median(ts),
            median(tw),
            median(tv)
        );
    }
}
