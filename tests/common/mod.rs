//! Builders shared by the checker's test files: scenarios with far-apart
//! start/target boxes (so that only the obligations under test matter), tubes
//! from explicit Bernstein coefficients, and planted shapes.
#![allow(dead_code)]

use tubecert::check::{self, Obligation, Problem, Settings, Verdict};
use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::tube::{Segment, Tube};
use tubecert::Plan;

/// A scenario with `n` agents `a0..` in dimension `dim`, arena `[-1000, 1000]^dim`,
/// starts and targets far away from everything, and extra TOML (obstacles,
/// clearance) appended before the agents.
pub fn scenario(
    n: usize,
    dim: usize,
    horizon: f64,
    radius: f64,
    clearance: f64,
    obstacles: &str,
) -> Scenario {
    let v = |x: f64| {
        vec![x; dim]
            .iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut t = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"test\"\ndimension = {dim}\nhorizon = {horizon:?}\nclearance = {clearance:?}\n\
         [arena]\nlo = [{}]\nhi = [{}]\n{obstacles}\n[defaults]\ndeadline = {horizon:?}\nradius = {radius:?}\n\
         disturbance = 0.0\nmin_width = 0.01\nmax_width = 1.0\ndynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n",
        v(-1000.0),
        v(1000.0)
    );
    for i in 0..n {
        let x = -900.0 + 3.0 * i as f64;
        let mut lo = vec![x; dim];
        let mut hi = vec![x + 1.0; dim];
        lo[1] = -990.0;
        hi[1] = -989.0;
        let s = format!("{{ lo = {lo:?}, hi = {hi:?} }}");
        lo[1] = 989.0;
        hi[1] = 990.0;
        let g = format!("{{ lo = {lo:?}, hi = {hi:?} }}");
        t.push_str(&format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {s}\ntarget = {g}\n"
        ));
    }
    scenario::from_str(&t, Syntax::Toml)
        .unwrap_or_else(|e| panic!("test scenario invalid: {:?}\n{t}", e.issues()))
}

/// A segment from per-dimension coefficient lists.
pub fn seg(t0: f64, t1: f64, lower: Vec<Vec<f64>>, upper: Vec<Vec<f64>>) -> Segment {
    Segment::new(t0, t1, lower, upper).expect("test segment valid")
}

/// A constant box over `[t0, t1]`.
pub fn still(t0: f64, t1: f64, lo: &[f64], hi: &[f64]) -> Segment {
    seg(
        t0,
        t1,
        lo.iter().map(|&x| vec![x]).collect(),
        hi.iter().map(|&x| vec![x]).collect(),
    )
}

/// A tube for `agent` that sweeps x from 0 to 10 over [0, 100] s (x-width
/// `width`) in the band y ∈ [0, 1].
pub fn sweeping_x(agent: &str, width: f64) -> Tube {
    tube(
        agent,
        vec![seg(
            0.0,
            100.0,
            vec![vec![0.0, 10.0], vec![0.0]],
            vec![vec![width, 10.0 + width], vec![1.0]],
        )],
    )
}

/// A tube.
pub fn tube(agent: &str, segments: Vec<Segment>) -> Tube {
    Tube::new(agent, segments).expect("test tube valid")
}

/// A tube for `agent` of one segment over `window`.
pub fn one_segment(
    agent: &str,
    window: [f64; 2],
    lower: Vec<Vec<f64>>,
    upper: Vec<Vec<f64>>,
) -> Tube {
    tube(agent, vec![seg(window[0], window[1], lower, upper)])
}

/// A tube for `agent` that moves over `[0, t_arrive]` (one segment of
/// Bernstein coefficients) and then rests until `t_end` in the box it
/// arrived in (the last coefficients).
pub fn arrive_and_stay(
    agent: &str,
    t_arrive: f64,
    t_end: f64,
    lower: Vec<Vec<f64>>,
    upper: Vec<Vec<f64>>,
) -> Tube {
    let end = |c: &[Vec<f64>]| -> Vec<f64> { c.iter().map(|d| d[d.len() - 1]).collect() };
    let (lo, hi) = (end(&lower), end(&upper));
    tube(
        agent,
        vec![
            seg(0.0, t_arrive, lower, upper),
            still(t_arrive, t_end, &lo, &hi),
        ],
    )
}

/// Bernstein coefficients (degree 2) of `base + a (t − t*)²` on `[t0, t1]`.
pub fn parabola(t0: f64, t1: f64, base: f64, a: f64, tstar: f64) -> Vec<f64> {
    let l = t1 - t0;
    let d = t0 - tstar;
    let alpha = base + a * d * d;
    let beta = 2.0 * a * d * l;
    let gamma = a * l * l;
    vec![alpha, alpha + beta / 2.0, alpha + beta + gamma]
}

/// A plan for the scenario.
pub fn plan(s: &Scenario, tubes: Vec<Tube>) -> Plan {
    Plan::new(s.name.clone(), None, tubes, None).expect("test plan valid")
}

/// Verdict of one obligation by id, with default settings.
pub fn verdict(s: &Scenario, p: &Plan, id: &str) -> Verdict {
    verdict_with(s, p, id, &Settings::default())
}

/// Verdict of one obligation by id.
pub fn verdict_with(s: &Scenario, p: &Plan, id: &str, settings: &Settings) -> Verdict {
    let pr = Problem::new(s, p).expect("plan matches scenario");
    let ob: Obligation = pr
        .obligation_by_id(id)
        .unwrap_or_else(|| panic!("no obligation {id}"));
    let r = check::check_obligation(&pr, &ob, settings);
    if let Verdict::Certified(w) = &r.verdict {
        check::verify_witness(&pr, &ob, w)
            .unwrap_or_else(|e| panic!("witness of {id} rejected: {e}"));
    }
    r.verdict
}

/// Refutation time, or panic with the verdict.
pub fn refuted_at(v: &Verdict) -> f64 {
    match v {
        Verdict::Refuted(ce) => ce.time,
        other => panic!("expected refuted, got {other:?}"),
    }
}
