//! The simulator's trajectories, bit for bit (issue 26 item 4).
//!
//! - `scalar_runs_match_their_golden_digests`: every field of the result of
//!   156 runs (three models; continuous, sampled and saturated loops;
//!   straight-line and synthesised tubes; passing, failing and stalled
//!   cases; the campaign's own generated cases) is digested and compared
//!   with recorded digests: those of the simulator before the batched lanes
//!   existed (commit d25e0f7) until session 15, which changed the
//!   arithmetic once, on purpose (the omni robot's own `sin_cos`,
//!   `control::trig`; one logarithm per component in the law), and recorded
//!   them again at commit 7f4e2e8 (39 of the 156 changed). Session 16
//!   changed the law's `ε` once more, on purpose (fdlibm's series in `e`
//!   below `|e| < 0.1715`, a table-free logarithm above), and recorded them
//!   again on branch ln16 (39 changed; see [`GOLDEN`]). Session 19
//!   changed the omni robot's rotation at a substep's last three stages,
//!   on purpose (angle addition from the first stage's sine and cosine,
//!   `control::trig::Heading::near`, within about 1 ulp of the old
//!   values): a position moves by `h/6` of such a rate difference, mostly
//!   far below its own ulp, so none of the 156 digests moved (checked, not
//!   recorded again). In longer campaigns a few runs do move (a step
//!   decision flips: a few substeps in millions, the verdicts and margins
//!   unchanged; docs/performance.md, session 19).
//! - `lanes_give_every_run_bit_for_bit`: the batched lanes
//!   (`control::simulate_lanes`) give every one of those runs the same
//!   digest, whichever runs share the lanes and in whichever order they
//!   come; `a_few_runs_in_lanes_give_the_scalar_bits` does the same with
//!   fewer runs than lanes.

use std::path::Path;

use tubecert::control::{simulate_lanes_on, Disturbance, Kernel, LaneJob, SimResult, State, LANES};
use tubecert::falsify::adversary::{AdversaryKind, CaseInput, ProgramDisturbance};
use tubecert::falsify::{generate_case, AgentSetup, CampaignConfig};
use tubecert::scenario::Dynamics;
use tubecert::{Plan, Scenario};

#[path = "support/straight_line.rs"]
mod straight_line;
use straight_line::straight_line_plan;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn scenario(name: &str) -> Scenario {
    let path = format!("{ROOT}/scenarios/{name}.toml");
    tubecert::scenario::load(Path::new(&path)).expect("bundled scenario")
}

/// The synthesised plan embedded in a golden certificate (degree-5
/// segments, many of them).
fn golden_plan(name: &str) -> Plan {
    let text = std::fs::read_to_string(format!("{ROOT}/certificates/{name}.json")).expect("golden");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    Plan::from_json_value(v["plan"]["content"].clone()).expect("embedded plan")
}

/// One named run: an agent's setup and a generated case.
pub struct Case {
    pub label: String,
    pub setup: AgentSetup,
    pub input: CaseInput,
}

/// The variants: (label, scenario, plan, a change to every agent, a change
/// to the settings).
/// The straight-line plan of `sc` (3 segments, degree 2).
fn straight(sc: &Scenario) -> Plan {
    straight_line_plan(sc, 3, 2).expect("plan")
}

/// `base` with `edit` applied to every agent, and its straight-line plan.
fn every_agent(
    label: &'static str,
    base: &Scenario,
    edit: impl FnMut(&mut tubecert::scenario::Agent),
) -> (&'static str, Scenario, Plan) {
    let mut sc = base.clone();
    sc.agents.iter_mut().for_each(edit);
    let plan = straight(&sc);
    (label, sc, plan)
}

fn variants() -> Vec<(&'static str, Scenario, Plan)> {
    let linear = |sc: &mut Scenario| {
        for a in &mut sc.agents {
            a.dynamics = Dynamics::Linear {
                a: vec![vec![-0.05, 0.1], vec![-0.1, 0.02]],
                b: vec![vec![1.1, 0.2], vec![-0.1, 0.9]],
            };
        }
    };
    let mut out = Vec::new();
    let four = scenario("example1-four-agents");
    out.push((
        "example1 single_integrator 2-D",
        four.clone(),
        straight(&four),
    ));
    let drones = scenario("paper-drones-3d");
    out.push((
        "drones single_integrator 3-D",
        drones.clone(),
        straight(&drones),
    ));
    let robots = scenario("paper-robots-2d");
    out.push(("robots omni", robots.clone(), straight(&robots)));
    out.push((
        "robots omni, synthesised plan",
        robots.clone(),
        golden_plan("paper-robots-2d"),
    ));
    out.push((
        "drones, synthesised plan",
        drones.clone(),
        golden_plan("paper-drones-3d"),
    ));
    out.push(every_agent("robots omni, hold 0.5 s", &robots, |a| {
        a.sample_period = Some(0.5)
    }));
    out.push(every_agent("robots omni, input bound 0.06", &robots, |a| {
        a.input_bound = Some(0.06)
    }));
    out.push(every_agent("drones, input bound 0.01", &drones, |a| {
        a.input_bound = Some(0.01)
    }));
    out.push(every_agent("drones, hold 1 ms", &drones, |a| {
        a.sample_period = Some(1e-3)
    }));
    let mut sc = four.clone();
    linear(&mut sc);
    out.push(("example1 linear", sc.clone(), straight(&sc)));
    let mut sc = four.clone();
    linear(&mut sc);
    sc.agents.iter_mut().for_each(|a| {
        a.sample_period = Some(0.05);
        a.input_bound = Some(0.08);
    });
    out.push((
        "example1 linear, hold 50 ms, bound 0.08",
        sc.clone(),
        straight(&sc),
    ));
    out.push(every_agent("example1, input bound 0.03", &four, |a| {
        a.input_bound = Some(0.03)
    }));
    out
}

/// Every run of the test: each variant's first and last agent, cases 0..6
/// of seed 11 (adversary `all`), and for the drones a budget small enough
/// to stall.
pub fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let cfg = CampaignConfig {
        seed: 11,
        adversary: AdversaryKind::All,
        ..CampaignConfig::default()
    };
    for (label, sc, plan) in variants() {
        let last = sc.agents.len() - 1;
        for ai in [0, last] {
            let a = &sc.agents[ai];
            let tube = plan.tube(&a.name).expect("tube");
            let setup = AgentSetup::new(a, tube, String::new(), None, None).expect("setup");
            push_cases(&mut out, &format!("{label}, {}", a.name), &setup, &cfg, 6);
        }
    }
    let drones = scenario("paper-drones-3d");
    let plan = straight_line_plan(&drones, 3, 2).expect("plan");
    let a = &drones.agents[1];
    let mut setup = AgentSetup::new(
        a,
        plan.tube(&a.name).expect("tube"),
        String::new(),
        None,
        None,
    )
    .expect("setup");
    setup.settings.max_substeps = 3000;
    let label = format!("drones, budget 3000, {}", a.name);
    push_cases(&mut out, &label, &setup, &cfg, 12);
    out
}

/// Cases `0..n` of `setup`, labelled `"{label} case {i}"`.
fn push_cases(out: &mut Vec<Case>, label: &str, setup: &AgentSetup, cfg: &CampaignConfig, n: u64) {
    for i in 0..n {
        let input = generate_case(setup, cfg, i).expect("case");
        out.push(Case {
            label: format!("{label} case {i}"),
            setup: setup.clone(),
            input,
        });
    }
}

/// The first 16 hex digits of the SHA-256 of every field of a result, as
/// bits.
pub fn digest(r: &SimResult) -> String {
    let b = |x: f64| format!("{:016x}", x.to_bits());
    let mut s = format!(
        "{} {} {} {} {} {} {} {} {}",
        r.substeps,
        r.rk4_steps,
        b(r.max_abs_e),
        b(r.t_max_abs_e),
        b(r.max_abs_e_settled),
        b(r.t_max_abs_e_settled),
        r.stalled,
        r.interrupted,
        b(r.t_end)
    );
    for k in 0..3 {
        s.push(' ');
        s.push_str(&b(r.state[k]));
    }
    if let Some(v) = r.violation {
        s.push_str(&format!(" violation {} {} {}", b(v.t), v.dim, b(v.e)));
    }
    tubecert::canonical::sha256_hex(s.as_bytes())[..16].to_string()
}

#[test]
fn scalar_runs_match_their_golden_digests() {
    let cases = cases();
    let got: Vec<String> = cases
        .iter()
        .map(|c| digest(&c.setup.run(&c.input).expect("runs")))
        .collect();
    // The runs cover every outcome: passes, violations (at a stage, at a
    // substep end, while held, while saturated) and stalls.
    let results: Vec<SimResult> = cases
        .iter()
        .map(|c| c.setup.run(&c.input).expect("runs"))
        .collect();
    let failed = results.iter().filter(|r| r.violation.is_some()).count();
    let stalled = results.iter().filter(|r| r.stalled).count();
    let passed = results.len() - failed - stalled;
    assert!(
        failed >= 40 && stalled >= 10 && passed >= 60,
        "{failed} failed, {stalled} stalled, {passed} passed"
    );
    let mut bad = Vec::new();
    for (i, (c, g)) in cases.iter().zip(&got).enumerate() {
        if GOLDEN.get(i) != Some(&g.as_str()) {
            bad.push(format!("{i} {}: {g}", c.label));
        }
    }
    assert!(
        bad.is_empty() && GOLDEN.len() == got.len(),
        "{} of {} runs differ from their golden digests:\n{}\nall: {:?}",
        bad.len(),
        got.len(),
        bad.join("\n"),
        got
    );
}

/// Runs `order` of `cases` through the lanes of `kernel`, grouped by model
/// and loop as a campaign groups them, and returns each run's digest by
/// case index.
fn lane_digests(cases: &[Case], order: &[usize], kernel: Kernel) -> Vec<Option<String>> {
    lane_digests_with(cases, order, kernel, |d| d)
}

/// [`lane_digests`] with each run's disturbance `wrap`ped.
fn lane_digests_with<D: Disturbance>(
    cases: &[Case],
    order: &[usize],
    kernel: Kernel,
    wrap: impl Fn(ProgramDisturbance) -> D,
) -> Vec<Option<String>> {
    let ctrls: Vec<_> = cases.iter().map(|c| c.setup.controller()).collect();
    let mut out = vec![None; cases.len()];
    let key = |c: &Case| {
        (
            format!("{:?}", std::mem::discriminant(&c.setup.agent.dynamics)),
            c.setup.settings.sample_period.is_some(),
        )
    };
    let mut keys: Vec<_> = order.iter().map(|&i| key(&cases[i])).collect();
    keys.sort();
    keys.dedup();
    for k in keys {
        let mut queue = order.iter().copied().filter(|&i| key(&cases[i]) == k);
        simulate_lanes_on(
            kernel,
            || {
                let i = queue.next()?;
                let c = &cases[i];
                let job = LaneJob {
                    ctrl: &ctrls[i],
                    plant: c.setup.plant(&c.input.gains).expect("plant"),
                    x0: c.setup.initial_state(&c.input),
                    dist: wrap(ProgramDisturbance::new(
                        &c.input.program,
                        c.setup.agent.disturbance,
                        c.setup.state_dim(),
                    )),
                    settings: &c.setup.settings,
                };
                Some((i, job))
            },
            |i, r| {
                assert!(out[i].is_none(), "case {i} reported twice");
                out[i] = Some(digest(&r));
            },
        );
    }
    out
}

#[test]
fn lanes_give_every_run_bit_for_bit() {
    let cases = cases();
    // In order (lanes of one agent's cases, then the next agent's), in
    // reverse, and interleaved (agents, tubes and run lengths mixed in the
    // lanes; short failing runs leave lanes to refill).
    let n = cases.len();
    let forward: Vec<usize> = (0..n).collect();
    let reverse: Vec<usize> = (0..n).rev().collect();
    let mixed: Vec<usize> = (0..n).map(|i| (i * 37) % n).collect();
    assert_ne!(n % 37, 0, "the mixed order must be a permutation");
    let kernels = Kernel::available();
    assert_eq!(kernels[0], Kernel::Baseline);
    for kernel in kernels {
        for (name, order) in [
            ("forward", &forward),
            ("reverse", &reverse),
            ("mixed", &mixed),
        ] {
            let got = lane_digests(&cases, order, kernel);
            for (i, c) in cases.iter().enumerate() {
                assert_eq!(
                    got[i].as_deref(),
                    Some(GOLDEN[i]),
                    "{kernel:?} {name}: run {i} ({}) differs from the scalar run",
                    c.label
                );
            }
        }
    }
}

/// Lanes that hold fewer runs than the kernel's width (it narrows to 4, 2
/// and 1 lanes) give the same bits, on every kernel the CPU runs.
#[test]
fn a_few_runs_in_lanes_give_the_scalar_bits() {
    let cases = cases();
    for kernel in Kernel::available() {
        for take in [1, 2, 3, 5, LANES + 1] {
            let order: Vec<usize> = (0..take).map(|i| 13 + 6 * i).collect();
            let got = lane_digests(&cases, &order, kernel);
            for &i in &order {
                assert_eq!(
                    got[i].as_deref(),
                    Some(GOLDEN[i]),
                    "{kernel:?}, {take} runs: run {i}"
                );
            }
        }
    }
}

/// Digests of [`cases`] recorded on branch ln16 (issue 26 item 4, session
/// 16), when the law's `ε` changed on purpose: `2e + e·R(e²)` (fdlibm's
/// series in `e` itself) for `|e| < 0.1715`, and a table-free logarithm of
/// the quotient above (the 128-entry table logarithm before). 39 of the 156
/// changed: 34 omni runs (24-47, 65-67, 72, 74, 75, 78, 79, 82, 83), two
/// drone runs (15, 48) and three linear ones (117, 127, 139), where a last
/// bit of `ε` moved a state. Before they were recorded at commit 7f4e2e8 (session 15:
/// the omni robot's own `sin_cos`, one logarithm per component), and before
/// that they were the digests of d25e0f7, the simulator before the lanes.
const GOLDEN: &[&str] = &[
    "03c2e52815af9b5c",
    "3921b620e00ed301",
    "78dea545286292cc",
    "4d4803da276ac5b0",
    "ad2fe77981639885",
    "3a14f166bd4017a6",
    "911a0cea3bcf0ed6",
    "1138bb749dfbc410",
    "4b3c5d72f69402a2",
    "ffa45362c3ea3df1",
    "758dc92c6550c628",
    "c58b2a3202b9d104",
    "1428ead8c0f45875",
    "464335d2586f3d81",
    "bcec3ae45f1bdc3d",
    "3ede4a07f46555e6",
    "4a449c028ca67ac3",
    "b1de77565b2d66fd",
    "970c6799b4f42fcd",
    "7a3b79bfc2b91d97",
    "57283cdf8ccdd63b",
    "d4581f9dd77ca8c1",
    "d33be6861e09f1a6",
    "17e99dd11c442586",
    "0b976d8e24b26992",
    "044a2fcb3812972b",
    "8791eefa9dde54c9",
    "0edd66dbafb82913",
    "0b20784a385bef26",
    "3c73d8ba6b4a709d",
    "86d3daca53e03d16",
    "73ead326367056a9",
    "48eb97481a2dc75b",
    "9fc6b626a7277df5",
    "435bfc80b9bf888d",
    "e2f5515e28e38fef",
    "d328f87a973f86f0",
    "7270fad98a342f79",
    "865b189785eda837",
    "bfb0fa1f0a242ace",
    "de8f228ed616a1da",
    "704012b1bc52665e",
    "a8fdd1f47d3470ef",
    "1b3d55983c7584a4",
    "634369c9545e527c",
    "78af78bb04b39bb9",
    "7b9428bf30f26480",
    "c0a84b2b03615bee",
    "b466a582d7b9acb4",
    "54422de2cb759914",
    "a8b90c7272dbc6a2",
    "d5b33f6b9ae9458d",
    "104fe6ef13c6b5f8",
    "2f6c27820a6f7d3d",
    "340911b4e67f0257",
    "368366245b160db4",
    "368b6ff1fd8cabce",
    "c66179ce97f7709a",
    "a39b8c3a279ef8a6",
    "7674c1d5c4f8c0ae",
    "fd78cafaeb10246e",
    "68f41775bea7ec6a",
    "187a9b50413ec2a8",
    "82cc18c8190177f1",
    "59db9509dcd54e0d",
    "acf4cd4d9953bee9",
    "95e9e59390aa1091",
    "7525ee32d893f59a",
    "8e1d51993abcdfc2",
    "b3ef14784f12f11a",
    "ef42bb3a8c9a2afd",
    "43bc44e303eb7510",
    "b98e8f78f346d160",
    "d7c5929b86017f22",
    "5a3dc1d647a130c9",
    "4876b0abd2f0bc9d",
    "5ccd528f1cf0f8f2",
    "0a7b54f935a1aadd",
    "d0ff48068b616ca0",
    "eab42d060aed1b2c",
    "9c41021a388f34d4",
    "d6f713d819228382",
    "c33b0f3fc16b3391",
    "ef4915148ce8666f",
    "6509fe0985e6ebe1",
    "01147637d4cd8b76",
    "b2968234fa0d95cb",
    "49f2feda81eeda11",
    "d32f5634ccfe1e1f",
    "668452fd8516d8d7",
    "6b4a965158ac91fa",
    "9d0684987e7941b3",
    "81bbae3b7d8ae850",
    "1454b31475febe81",
    "2c983d6832fb197b",
    "f5e0d4859fbd74a8",
    "781cca7488f5d151",
    "1f421f4c436db079",
    "1584146f4630f33a",
    "d6f92bc686fe0f9f",
    "efacd94e83a49f66",
    "08f66bb8cdd2107c",
    "5c61cdf5c7f45c1f",
    "4f9d4684a63a38dc",
    "51651605b76b8ecb",
    "77dfb4253a0e6d10",
    "e7bc18717adf72cd",
    "910c2b5485986253",
    "9cb8e64d9c0e66b2",
    "e4bc8ce1e3033229",
    "78f0f0310a29324f",
    "7ced1be72eaff78e",
    "cd2b16fb197523d5",
    "ec7ca8c53cd2de8f",
    "f3fb513e6ea86317",
    "e8cd8e6b063ad0ac",
    "de3732a5275ec357",
    "22f632dba0b582ce",
    "2cf30a8d5cb24950",
    "c3b1e0ba8a4164b2",
    "8d64c0447f07a1d7",
    "2df98793b01d4596",
    "aef3c16c8ea6b577",
    "644182f47d9dc0c9",
    "c36c4536f95df736",
    "529104b02b696153",
    "d609102e5e78abf1",
    "7c900200e3a60455",
    "2eb10775963bd1fe",
    "ef62590f2571811c",
    "dd8348704877c15e",
    "62ff053dd62d1c91",
    "72a993cdeb7ce201",
    "c5c1fc79ccc28178",
    "34f983ae75e06e0f",
    "fef8473d03398efa",
    "b247481ab1c0a4b6",
    "99a7e920f80d3e72",
    "dcf02f4b59356436",
    "b204b5b49beecd97",
    "1407afcb954dd4ab",
    "ea79dfc415fcfd80",
    "f0db1302ccbbeb8c",
    "572f1ec29365c648",
    "7457cb0c524bed29",
    "d547c85d2a8ebbf1",
    "121f9d834407ff39",
    "70dc56b25e27e16d",
    "8fd6c0f7d3caa0c6",
    "5c9cd5da6d8a20af",
    "b2abadb9849b723c",
    "68b1674cebe38fd1",
    "bf56d0873251ec81",
    "25d242027be2e604",
    "f4e3aa15f36645fe",
    "ecc7bf6a7064befe",
];

/// A disturbance that keeps no held span ([`Disturbance::held_span`] is
/// `None`), so the lanes hand every substep of its runs back to the scalar
/// stepping.
struct Unheld(ProgramDisturbance);

impl Disturbance for Unheld {
    fn at(&mut self, t: f64, e: &[f64; 3]) -> State {
        self.0.at(t, e)
    }
    fn next_switch(&self, t: f64) -> f64 {
        self.0.next_switch(t)
    }
    fn interrupted(&self) -> bool {
        self.0.interrupted()
    }
}

#[test]
fn runs_stepped_by_their_run_alone_give_the_bits_of_the_lanes_stepping() {
    // Every substep through `Run` (no held span), against the digests the
    // lanes' own stepping gives (which match the golden ones).
    let cases = cases();
    let order: Vec<usize> = (0..cases.len()).collect();
    let kernel = Kernel::detect();
    let alone = lane_digests_with(&cases, &order, kernel, Unheld);
    let held = lane_digests(&cases, &order, kernel);
    for i in order {
        assert_eq!(
            alone[i].as_deref(),
            Some(GOLDEN[i]),
            "run {i} stepped alone"
        );
        assert_eq!(held[i].as_deref(), Some(GOLDEN[i]), "run {i} in the lanes");
    }
}
