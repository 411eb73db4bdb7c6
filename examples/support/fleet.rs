//! The formation fleet of the check benchmarks (examples/check_bench.rs,
//! examples/scale_bench.rs): `n` agents in 3-D, horizon 100 s, four degree-5
//! segments per tube, plus planted collisions (three of about 0.27 ms
//! between two millisecond grid points, two of a few hundred ms). Every agent
//! follows the same sweep of (40, 15, 5) m over the horizon plus its own
//! random degree-5 wiggle of up to 2 m per axis around its cell of a 4 m
//! grid, so no two formation tubes meet but many neighbours' boxes do. The
//! density (agents per cell) is the same for every `n`.
//!
//! Benchmark tooling, included with `#[path]`.

#![allow(dead_code)]

use tubecert::scenario::{self, Syntax};
use tubecert::synth::gen::SplitMix64;
use tubecert::tube::{Segment, Tube};
use tubecert::Plan;

pub const H: f64 = 100.0;
pub const SEGS: usize = 4;
pub const HW: f64 = 0.15;
const CELL: f64 = 4.0;
const SWEEP: [f64; 3] = [40.0, 15.0, 5.0];

/// Uniform draws from the generators' SplitMix64 (the same sequence the
/// fleet has always used).
struct Rng(SplitMix64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0.unit()
    }
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }
}

/// `[x, y]` with each coordinate as Rust's shortest round-trip text (a
/// slice's `Debug` form), which TOML reads back exactly.
fn pt(p: &[f64]) -> String {
    format!("{p:?}")
}

/// Degree-5 coefficients of the linear function from `a` to `b`.
fn linear5(a: f64, b: f64) -> Vec<f64> {
    (0..=5)
        .map(|j| match j {
            0 => a,
            5 => b,
            _ => a + (b - a) * j as f64 / 5.0,
        })
        .collect()
}

pub struct Bench {
    pub scenario: tubecert::Scenario,
    pub plan: Plan,
    /// Planted pairs and whether the collision is shorter than 1 ms.
    pub planted: Vec<(String, String, bool)>,
    /// The scenario's text (what `CHECK_BENCH_WRITE` writes): TOML up to
    /// [`TOML_AGENTS`] agents, JSON above (TOML is for files written by
    /// hand, and at most 4 MiB).
    pub text: String,
    /// `"toml"` or `"json"`: the extension of a file holding [`Bench::text`].
    pub ext: &'static str,
}

/// Most agents of a fleet written as TOML (the fleets of 10,000 agents and
/// fewer keep their files byte for byte); a larger fleet is written as JSON.
pub const TOML_AGENTS: usize = 10_000;

/// An agent of the fleet as a JSON object (the JSON counterpart of
/// [`agent_toml`]).
fn agent_json(name: &str, s: [f64; 3], g: [f64; 3]) -> String {
    let lo = |c: [f64; 3]| c.map(|x| x - 2.0 * HW);
    let hi = |c: [f64; 3]| c.map(|x| x + 2.0 * HW);
    format!(
        "{{\"name\":\"{name}\",\"start\":{{\"lo\":{},\"hi\":{}}},\"target\":{{\"lo\":{},\"hi\":{}}}}}",
        pt(&lo(s)).replace(' ', ""),
        pt(&hi(s)).replace(' ', ""),
        pt(&lo(g)).replace(' ', ""),
        pt(&hi(g)).replace(' ', "")
    )
}

fn agent_toml(name: &str, s: [f64; 3], g: [f64; 3]) -> String {
    let lo = |c: [f64; 3]| c.map(|x| x - 2.0 * HW);
    let hi = |c: [f64; 3]| c.map(|x| x + 2.0 * HW);
    format!(
        "[[agents]]\nname = \"{name}\"\nstart = {{ lo = {}, hi = {} }}\ntarget = {{ lo = {}, hi = {} }}\n",
        pt(&lo(s)),
        pt(&hi(s)),
        pt(&lo(g)),
        pt(&hi(g))
    )
}

/// `n` agents in all: `n − 10` in formation and the 10 planted ones, the
/// scenario read from its text (TOML up to [`TOML_AGENTS`], else JSON).
pub fn build(n: usize, seed: u64) -> Bench {
    let toml_syntax = n <= TOML_AGENTS;
    let n = n.saturating_sub(10);
    let mut agents = Vec::new();
    let mut rng = Rng(SplitMix64::new(seed));
    let side = (n as f64).cbrt().ceil() as usize;
    let l = side as f64 * CELL;
    let top = l + SWEEP[2] + 10.0;
    let mut toml = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"fleet-{n}\"\ndimension = 3\nhorizon = {H:?}\n\
         [arena]\nlo = [-10.0, -10.0, -10.0]\nhi = [{:?}, {:?}, {:?}]\n[defaults]\ndeadline = {H:?}\nradius = 0.0\n\
         disturbance = 0.01\nmin_width = 0.1\nmax_width = 1.0\ndynamics = {{ model = \"single_integrator\" }}\n\
         controller = {{ gain = 1.0 }}\n",
        (l + SWEEP[0] + 10.0).max(60.0),
        l + SWEEP[1] + 10.0,
        top + 10.0
    );
    let mut tubes = Vec::new();
    for i in 0..n {
        let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
        let home = [x, y, z].map(|c| (c as f64 + 0.5) * CELL);
        // waypoints: formation position + wiggle (|wiggle| ≤ 1.5, ends 0)
        let way: Vec<[f64; 3]> = (0..=SEGS)
            .map(|k| {
                let f = k as f64 / SEGS as f64;
                let mut w = [0.0; 3];
                for d in 0..3 {
                    let wig = if k == 0 || k == SEGS {
                        0.0
                    } else {
                        rng.sym(1.5)
                    };
                    w[d] = home[d] + SWEEP[d] * f + wig;
                }
                w
            })
            .collect();
        agents.push((format!("r{i}"), way[0], way[SEGS]));
        let mut segs = Vec::new();
        for k in 0..SEGS {
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            for (&a, &b) in way[k].iter().zip(&way[k + 1]) {
                let mut c = linear5(a, b);
                for cj in c.iter_mut().take(5).skip(1) {
                    *cj += rng.sym(0.35);
                }
                lower.push(c.iter().map(|x| x - HW).collect::<Vec<_>>());
                upper.push(c.iter().map(|x| x + HW).collect::<Vec<_>>());
            }
            let t0 = H * k as f64 / SEGS as f64;
            let t1 = H * (k + 1) as f64 / SEGS as f64;
            segs.push(Segment::new(t0, t1, lower, upper).expect("finite"));
        }
        tubes.push(Tube::new(format!("r{i}"), segs).expect("contiguous"));
    }
    // planted pairs above the fleet: q's upper y-bound climbs `depth` m above
    // p's lower y-bound at t_j = k + 0.0005 s and falls back (overlap about
    // 0.27 ms for depth 1e-5, a few hundred ms for depth 1e-2)
    let mut planted = Vec::new();
    for j in 0..5 {
        let depth = if j < 3 { 1e-5 } else { 1e-2 };
        let x = 5.0 + 8.0 * j as f64;
        let z = top;
        let tj = 17.0005 + 13.0 * j as f64;
        let (p, q) = (format!("p{j}"), format!("q{j}"));
        let pbox = ([x - HW, 5.0 - HW, z - HW], [x + HW, 5.0 + HW, z + HW]);
        let peak = 5.0 - HW + depth;
        let qlo_y = 2.0 - HW;
        agents.push((p.clone(), [x, 5.0, z], [x, 5.0, z]));
        agents.push((q.clone(), [x, 2.0, z], [x, 2.0, z]));
        let still = Segment::new(
            0.0,
            H,
            pbox.0.iter().map(|&v| vec![v]).collect(),
            pbox.1.iter().map(|&v| vec![v]).collect(),
        )
        .expect("finite");
        tubes.push(Tube::new(p.clone(), vec![still]).expect("tube"));
        let q_up = |a: f64, b: f64| vec![vec![x + HW], linear5(a, b), vec![z + HW]];
        let q_lo = |a: f64, b: f64| vec![vec![x - HW], linear5(a, b), vec![z - HW]];
        let w = 2.0 * HW;
        let up =
            Segment::new(0.0, tj, q_lo(qlo_y, peak - w), q_up(qlo_y + w, peak)).expect("finite");
        let down =
            Segment::new(tj, H, q_lo(peak - w, qlo_y), q_up(peak, qlo_y + w)).expect("finite");
        tubes.push(Tube::new(q.clone(), vec![up, down]).expect("tube"));
        planted.push((p, q, j < 3));
    }
    let (text, syntax, ext) = if toml_syntax {
        for (name, s, g) in &agents {
            toml.push_str(&agent_toml(name, *s, *g));
        }
        (toml, Syntax::Toml, "toml")
    } else {
        (json_text(n, l, top, &agents), Syntax::Json, "json")
    };
    let scenario = scenario::from_str(&text, syntax).unwrap_or_else(|e| panic!("{:?}", e.issues()));
    let plan = Plan::new(scenario.name.clone(), None, tubes, None).expect("plan");
    Bench {
        scenario,
        plan,
        planted,
        text,
        ext,
    }
}

/// The fleet's scenario as compact JSON, with the same fields as its TOML.
fn json_text(n: usize, l: f64, top: f64, agents: &[(String, [f64; 3], [f64; 3])]) -> String {
    let mut out = format!(
        "{{\"format\":\"tubecert-scenario/v1\",\"name\":\"fleet-{n}\",\"dimension\":3,\"horizon\":{H:?},\
         \"arena\":{{\"lo\":[-10.0,-10.0,-10.0],\"hi\":[{:?},{:?},{:?}]}},\
         \"defaults\":{{\"deadline\":{H:?},\"radius\":0.0,\"disturbance\":0.01,\"min_width\":0.1,\
         \"max_width\":1.0,\"dynamics\":{{\"model\":\"single_integrator\"}},\"controller\":{{\"gain\":1.0}}}},\
         \"agents\":[\n",
        (l + SWEEP[0] + 10.0).max(60.0),
        l + SWEEP[1] + 10.0,
        top + 10.0
    );
    for (k, (name, s, g)) in agents.iter().enumerate() {
        if k > 0 {
            out.push_str(",\n");
        }
        out.push_str(&agent_json(name, *s, *g));
    }
    out.push_str("\n]}\n");
    out
}

/// The certificate body of a check of the fleet (no campaign: one case
/// recorded, the benchmarks' fixed issue time), as `certify` builds it.
pub fn certificate_body(
    scenario: &tubecert::Scenario,
    plan: &Plan,
    settings: &tubecert::check::Settings,
    report: &tubecert::check::CheckReport,
) -> tubecert::cert::model::CertificateBody {
    tubecert::cert::model::CertificateBody::new(
        scenario,
        plan,
        serde_json::to_value(settings).expect("settings"),
        tubecert::cert::obligations::records(report),
        report
            .side_conditions
            .iter()
            .map(|c| serde_json::to_value(c).expect("side condition"))
            .collect(),
        tubecert::cert::model::FalsificationRecord::none(1),
        "2026-12-18T00:00:00Z".into(),
    )
    .expect("body builds")
}
