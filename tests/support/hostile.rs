//! Hostile plans for the checker's work budget (issue 12, point 6): plans of
//! a few kilobytes that bisection cannot decide. Shared by
//! `tests/check_budget.rs` and `examples/hostile_plans.rs` (which writes
//! them and times `check` with the default budget).
//!
//! - [`degree_32_one_ulp_apart`]: two agents whose degree-32 / degree-31
//!   bounds are one ulp apart everywhere: no slab is ever proved, no instant
//!   is a certain collision;
//! - [`hull_one_ulp_away`]: one agent waiting one ulp of 1 beyond the
//!   diagonal face of a 1,000-point convex obstacle: every slab asks the
//!   untrusted LP for a normal and for weights.

#![allow(dead_code)]

use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::tube::{Segment, Tube};
use tubecert::Plan;

fn seg(t0: f64, t1: f64, lower: Vec<Vec<f64>>, upper: Vec<Vec<f64>>) -> Segment {
    Segment::new(t0, t1, lower, upper).expect("hostile segment valid")
}

fn still(t0: f64, t1: f64, lo: &[f64], hi: &[f64]) -> Segment {
    seg(
        t0,
        t1,
        lo.iter().map(|&x| vec![x]).collect(),
        hi.iter().map(|&x| vec![x]).collect(),
    )
}

fn tube(agent: &str, segments: Vec<Segment>) -> Tube {
    Tube::new(agent, segments).expect("hostile tube valid")
}

fn plan(s: &Scenario, tubes: Vec<Tube>) -> Plan {
    Plan::new(s.name.clone(), None, tubes, None).expect("hostile plan valid")
}

pub type Box2 = ([f64; 2], [f64; 2]);

/// Agents in a 2-D arena, zero radii and clearance, with the given start
/// and target boxes `(lo, hi)`, which hold their tubes at `t = 0` and at the
/// horizon, and extra TOML (obstacles).
pub fn open_scenario(sets: &[(Box2, Box2)], obstacles: &str) -> Scenario {
    let mut t = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"hostile\"\ndimension = 2\nhorizon = 10.0\nclearance = 0.0\n\
         [arena]\nlo = [-100.0, -100.0]\nhi = [100.0, 100.0]\n{obstacles}\n[defaults]\ndeadline = 10.0\nradius = 0.0\n\
         disturbance = 0.0\nmin_width = 0.01\nmax_width = 2.0\ndynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n"
    );
    for (i, ((slo, shi), (glo, ghi))) in sets.iter().enumerate() {
        t.push_str(&format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {{ lo = {slo:?}, hi = {shi:?} }}\ntarget = {{ lo = {glo:?}, hi = {ghi:?} }}\n"
        ));
    }
    scenario::from_str(&t, Syntax::Toml)
        .unwrap_or_else(|e| panic!("test scenario invalid: {:?}\n{t}", e.issues()))
}

/// Degree-31 coefficients around 1, multiples of 2⁻⁴⁰ (so that elevating
/// them to degree 32 is exact in `f64`).
fn wiggle() -> Vec<f64> {
    let q = 2f64.powi(40);
    (0..32)
        .map(|i| 1.0 + (0.01 * (i as f64).sin() * q).round() / q)
        .collect()
}

/// The same polynomial with degree 32: `c'_j = (j c_{j−1} + (32 − j) c_j) / 32`,
/// every operation exact for [`wiggle`]'s coefficients.
fn elevated(c: &[f64]) -> Vec<f64> {
    let d = c.len(); // new degree
    let mut out = vec![c[0]];
    for j in 1..d {
        let x = (j as f64 * c[j - 1] + (d - j) as f64 * c[j]) / d as f64;
        out.push(x);
    }
    out.push(c[d - 1]);
    out
}

fn down(c: &[f64]) -> Vec<f64> {
    c.iter().map(|x| x.next_down()).collect()
}

fn shift(c: &[f64], d: f64) -> Vec<f64> {
    c.iter().map(|x| x + d).collect()
}

/// a1's lower y-bound is a degree-31 polynomial `q`; a0's upper y-bound is
/// `q` written with degree 32 (exactly), every coefficient one ulp lower.
/// The real gap is positive everywhere, but no interval enclosure shows it
/// — not the interval degree elevation that compares the two, not any
/// restriction to a slab — and no instant is a certain collision, so
/// bisection never decides a slab.
pub fn degree_32_one_ulp_apart() -> (Scenario, Plan) {
    let q = wiggle();
    let c = down(&elevated(&q));
    assert!(c.iter().zip(elevated(&q)).all(|(a, b)| *a < b));
    // the start and target boxes are R(0) and R(H) (containment is closed)
    let a0 = |y: f64| ([0.0, y - 0.5], [1.0, y]);
    let a1 = |y: f64| ([0.0, y], [1.0, y + 0.5]);
    let s = open_scenario(&[(a0(c[0]), a0(c[32])), (a1(q[0]), a1(q[31]))], "");
    let a = tube(
        "a0",
        vec![seg(
            0.0,
            10.0,
            vec![vec![0.0], shift(&c, -0.5)],
            vec![vec![1.0], c.clone()],
        )],
    );
    let b = tube(
        "a1",
        vec![seg(
            0.0,
            10.0,
            vec![vec![0.0], q.clone()],
            vec![vec![1.0], shift(&q, 0.5)],
        )],
    );
    let p = plan(&s, vec![a, b]);
    (s, p)
}

/// A still box `[0, 1]²` and a convex obstacle of 1,000 points (the most a
/// scenario may have): 999 on
/// the line `x + y = 2 + 2⁻⁵²` (one ulp of 1 beyond the box's corner
/// `(1, 1)`, every coordinate exact) and one far corner. No axis separates,
/// so every slab asks the untrusted LP for a normal, and the kernel check of
/// any normal it returns fails.
pub fn hull_one_ulp_away() -> (Scenario, Plan) {
    let mut pts: Vec<String> = (0..999)
        .map(|i| {
            let s = i as f64 / 1024.0;
            let (x, y) = (1.0 + s, 1.0 + f64::EPSILON - s);
            assert_eq!(x + y, 2.0 + f64::EPSILON, "exact coordinates");
            format!("[{x:?}, {y:?}]")
        })
        .collect();
    pts.push("[3.0, 3.0]".into());
    let obstacle = format!(
        "[[obstacles]]\nname = \"wall\"\nconvex = {{ points = [{}] }}\n",
        pts.join(", ")
    );
    // the agent comes from [-10, -9] x [0, 1] (its start and target, away
    // from the obstacle), waits on [0, 1]^2 for 2 s and goes back
    let home = ([-10.0, 0.0], [-9.0, 1.0]);
    let s = open_scenario(&[(home, home)], &obstacle);
    let go = |t0: f64, t1: f64, from: f64, to: f64| {
        seg(
            t0,
            t1,
            vec![vec![from, to], vec![0.0]],
            vec![vec![from + 1.0, to + 1.0], vec![1.0]],
        )
    };
    let a = tube(
        "a0",
        vec![
            go(0.0, 4.0, -10.0, 0.0),
            still(4.0, 6.0, &[0.0, 0.0], &[1.0, 1.0]),
            go(6.0, 10.0, 0.0, -10.0),
        ],
    );
    let p = plan(&s, vec![a]);
    (s, p)
}

/// One agent with `n` waypoint windows of the same box, and a one-segment
/// tube whose degree-32 upper x bound lies within an ulp of the windows'
/// closed upper edge all along (coefficients one ulp above and below it in
/// turn): the review's shape (issue 24), where every window spends the whole
/// per-obligation budget, so that only the whole check's budget bounds the
/// sum. The start and target hold the tube.
pub fn windows_touching(n: usize) -> (Scenario, Plan) {
    let edge = 10.0f64;
    let ulp = edge - f64::from_bits(edge.to_bits() - 1);
    let horizon = (n + 2) as f64;
    let top: Vec<f64> = (0..33)
        .map(|j| if j % 2 == 1 { edge + ulp } else { edge - ulp })
        .collect();
    let windows: String = (1..=n)
        .map(|k| {
            format!(
                "[[agents.windows]]\nfrom = {k}.0\nto = {k}.5\nbox = {{ lo = [-5.0, -5.0], hi = [10.0, 5.0] }}\n"
            )
        })
        .collect();
    let t = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"windows\"\ndimension = 2\nhorizon = {horizon:?}\nclearance = 0.0\n\
         [arena]\nlo = [-100.0, -100.0]\nhi = [100.0, 100.0]\n[defaults]\ndeadline = {horizon:?}\nradius = 0.0\n\
         disturbance = 0.0\nmin_width = 0.01\ndynamics = {{ model = \"single_integrator\" }}\ncontroller = {{ gain = 1.0 }}\n\
         [[agents]]\nname = \"a\"\nstart = {{ lo = [-2.0, -2.0], hi = [11.0, 2.0] }}\ntarget = {{ lo = [-2.0, -2.0], hi = [11.0, 2.0] }}\n{windows}"
    );
    let s = scenario::from_str(&t, Syntax::Toml)
        .unwrap_or_else(|e| panic!("test scenario invalid: {:?}\n{t}", e.issues()));
    let a = tube(
        "a",
        vec![seg(
            0.0,
            horizon,
            vec![vec![-1.0], vec![-1.0]],
            vec![top, vec![1.0]],
        )],
    );
    let p = plan(&s, vec![a]);
    (s, p)
}
