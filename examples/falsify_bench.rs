//! Falsification benchmarks; prints its figures.
//!
//! `cargo run --release --example falsify_bench [-- CASES [campaigns]]`
//! (`campaigns`: only the campaigns, e.g. under `perf record`)
//!
//! - **Substeps per CPU-second** (RK4 attempts, rejected halvings
//!   included, per CPU-second of this thread; best of 3 rounds of at least
//!   0.3 s each) of a campaign's own runs — 32 generated cases of one agent
//!   (adversary `all`: push-out, chatter, random and mixed disturbances;
//!   starts also next to a wall) — for `single_integrator` (2-D and 3-D),
//!   `omni` and `linear`, each with continuous evaluation, with a sample
//!   period and with an input bound, three ways: `reference`
//!   (`simulate_reference`: the scalar reference law, the scheme before
//!   issue 15), `scalar` (`simulate`, one run at a time), `batched 2`
//!   (`simulate_lanes_on(Kernel::Baseline)`: 2 lanes on the baseline
//!   x86-64 instructions the crate is built for) and `batched N` (the
//!   widest kernel this CPU runs, `Kernel::detect`: 8 lanes with AVX-512,
//!   4 with AVX2; issue 26). Every batched run, on every kernel the CPU
//!   runs, is checked to give the scalar run's bits before it is timed.
//! - **Campaigns** on the paper scenarios with straight-line tubes
//!   (`tests/support/straight_line.rs`), default settings, on a 1-thread
//!   pool and on the default rayon pool: cases and substeps per CPU-second.

use std::time::Instant;

use tubecert::control::simulate_reference;
use tubecert::control::{simulate_lanes_on, Kernel, LaneJob, SimResult, TubeController};
use tubecert::falsify::adversary::{CaseInput, ProgramDisturbance};
use tubecert::falsify::{generate_case, run_campaign, AgentSetup, CampaignConfig};
use tubecert::scenario::Dynamics;
use tubecert::Scenario;

#[path = "../tests/support/straight_line.rs"]
mod straight_line;
use straight_line::straight_line_plan;

fn scenario(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    tubecert::scenario::load(std::path::Path::new(&path)).expect("bundled scenario")
}

/// CPU time of this thread in seconds (Linux `/proc/thread-self/schedstat`),
/// so that figures are per core even on a loaded machine; `None` elsewhere.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// Timed rounds per figure (the best is printed).
const RUNS: usize = 3;

/// Best of [`RUNS`] rounds (each ≥ 0.3 s of CPU) of `work`, which returns
/// the RK4 attempts it made, in attempts per CPU-second of this thread.
fn rate(work: &dyn Fn() -> u64) -> f64 {
    let mut best = 0.0f64;
    for _ in 0..RUNS {
        let start = Instant::now();
        let cpu0 = thread_cpu_seconds();
        let mut steps = 0u64;
        while start.elapsed().as_secs_f64() < 0.3 || steps == 0 {
            steps += work();
        }
        let wall = start.elapsed().as_secs_f64();
        let cpu = cpu0
            .and_then(|c0| thread_cpu_seconds().map(|c1| c1 - c0))
            .unwrap_or(wall);
        best = best.max(steps as f64 / cpu);
    }
    best
}

/// CPU time of the whole process in seconds (Linux `/proc/self/stat`,
/// utime + stime in clock ticks of 10 ms); `None` elsewhere.
fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the
    // 14th and 15th fields of the line.
    let rest = s.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Cases per row.
const CASES: u64 = 32;

/// Every field of a result as bits, to compare batched with scalar runs.
fn bits(r: &SimResult) -> Vec<u64> {
    let mut v = vec![
        r.substeps,
        r.rk4_steps,
        r.max_abs_e.to_bits(),
        r.t_max_abs_e.to_bits(),
        r.max_abs_e_settled.to_bits(),
        r.t_max_abs_e_settled.to_bits(),
        u64::from(r.stalled),
        r.t_end.to_bits(),
    ];
    v.extend(r.state.iter().map(|x| x.to_bits()));
    if let Some(x) = r.violation {
        v.extend([x.t.to_bits(), x.dim as u64, x.e.to_bits()]);
    }
    v
}

/// The batched runs of `inputs` (results by index).
fn batched(
    setup: &AgentSetup,
    ctrl: &TubeController,
    inputs: &[CaseInput],
    kernel: Kernel,
) -> Vec<SimResult> {
    let mut out: Vec<Option<SimResult>> = vec![None; inputs.len()];
    let mut queue = inputs.iter().enumerate();
    simulate_lanes_on(
        kernel,
        || {
            let (i, c) = queue.next()?;
            let job = LaneJob {
                ctrl,
                plant: setup.plant(&c.gains).expect("plant"),
                x0: setup.initial_state(c),
                dist: ProgramDisturbance::new(
                    &c.program,
                    setup.agent.disturbance,
                    setup.state_dim(),
                ),
                settings: &setup.settings,
            };
            Some((i, job))
        },
        |i, r| out[i] = Some(r),
    );
    out.into_iter()
        .map(|r| r.expect("every run reported"))
        .collect()
}

fn substeps_per_second(label: &str, sc: &Scenario) {
    let plan = straight_line_plan(sc, 3, 2).expect("plan");
    let a = &sc.agents[0];
    let setup = AgentSetup::new(
        a,
        plan.tube(&a.name).expect("tube"),
        String::new(),
        None,
        None,
    )
    .expect("setup");
    let cfg = CampaignConfig {
        seed: 1,
        ..CampaignConfig::default()
    };
    let inputs: Vec<CaseInput> = (0..CASES)
        .map(|i| generate_case(&setup, &cfg, i).expect("case"))
        .collect();
    let ctrl = setup.controller();
    let scalar: Vec<SimResult> = inputs.iter().map(|c| setup.run(c).expect("run")).collect();
    for kernel in Kernel::available() {
        let lanes = batched(&setup, &ctrl, &inputs, kernel);
        let same = scalar.iter().zip(&lanes).all(|(s, b)| bits(s) == bits(b));
        assert!(
            same,
            "{label}: {kernel:?} batched runs differ from the scalar runs"
        );
    }
    let failed = scalar.iter().filter(|r| r.violation.is_some()).count();
    let per_round: u64 = scalar.iter().map(|r| r.rk4_steps).sum();
    let reference = rate(&|| {
        inputs
            .iter()
            .map(|c| {
                let plant = setup.plant(&c.gains).expect("plant");
                let mut d =
                    ProgramDisturbance::new(&c.program, setup.agent.disturbance, setup.state_dim());
                simulate_reference(
                    &ctrl,
                    &plant,
                    setup.initial_state(c),
                    &mut d,
                    &setup.settings,
                )
                .rk4_steps
            })
            .sum()
    });
    let one = rate(&|| {
        inputs
            .iter()
            .map(|c| setup.run(c).expect("run").rk4_steps)
            .sum()
    });
    let on = |kernel: Kernel| {
        rate(&|| {
            batched(&setup, &ctrl, &inputs, kernel)
                .iter()
                .map(|r| r.rk4_steps)
                .sum()
        })
    };
    let two = on(Kernel::Baseline);
    let kernel = Kernel::detect();
    let wide = on(kernel);
    println!(
        "{label:<31} reference {reference:>8.2e}  scalar {one:>8.2e}  batched 2 {two:>8.2e}  batched {} {wide:>8.2e}  ({:.2}x scalar, {:.2}x batched 2; {per_round} substeps in {CASES} cases, {failed} failing; bit-identical)",
        kernel.lanes(),
        wide / one,
        wide / two
    );
}

fn main() {
    let cases: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(tubecert::falsify::DEFAULT_CASES);
    let drones = scenario("paper-drones-3d");
    let robots = scenario("paper-robots-2d");
    let four = scenario("example1-four-agents");
    let dplan = straight_line_plan(&drones, 3, 2).expect("plan");
    let rplan = straight_line_plan(&robots, 3, 2).expect("plan");

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average (1, 5, 15 min): {} on {} CPUs",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" "),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!(
        "RK4 substeps per CPU-second, best of {RUNS}; widest kernel {:?} ({} lanes); target 2e7 (issue 26)",
        Kernel::detect(),
        Kernel::detect().lanes()
    );
    let with = |sc: &Scenario, f: &dyn Fn(&mut tubecert::scenario::Agent)| {
        let mut sc = sc.clone();
        sc.agents.iter_mut().for_each(f);
        sc
    };
    let linear = with(&four, &|a| {
        a.dynamics = Dynamics::Linear {
            a: vec![vec![-0.05, 0.1], vec![-0.1, 0.02]],
            b: vec![vec![1.1, 0.2], vec![-0.1, 0.9]],
        }
    });
    let rows: Vec<(&str, Scenario)> = vec![
        ("single_integrator 2-D", four.clone()),
        ("single_integrator 3-D", drones.clone()),
        (
            "single_integrator 3-D, hold 1ms",
            with(&drones, &|a| a.sample_period = Some(1e-3)),
        ),
        (
            "single_integrator 3-D, bound",
            with(&drones, &|a| a.input_bound = Some(0.1)),
        ),
        ("omni", robots.clone()),
        (
            "omni, hold 10 ms",
            with(&robots, &|a| a.sample_period = Some(1e-2)),
        ),
        ("omni, bound", with(&robots, &|a| a.input_bound = Some(0.3))),
        ("linear 2-D", linear.clone()),
        (
            "linear 2-D, hold 10 ms",
            with(&linear, &|a| a.sample_period = Some(1e-2)),
        ),
        (
            "linear 2-D, bound",
            with(&linear, &|a| a.input_bound = Some(0.3)),
        ),
    ];
    let only_campaigns = std::env::args().nth(2).as_deref() == Some("campaigns");
    for (label, sc) in rows.iter().filter(|_| !only_campaigns) {
        substeps_per_second(label, sc);
    }

    for (sc, plan) in [(&robots, &rplan), (&drones, &dplan)] {
        let cfg = CampaignConfig {
            cases,
            ..CampaignConfig::default()
        };
        for (label, threads) in [("1 thread", 1), ("default pool", 0)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let start = Instant::now();
            let cpu0 = process_cpu_seconds();
            let r = pool
                .install(|| run_campaign(sc, plan, &cfg, None))
                .expect("campaign");
            let secs = start.elapsed().as_secs_f64();
            let cpu = cpu0.and_then(|c0| process_cpu_seconds().map(|c1| c1 - c0));
            let n: u64 = r.agents.iter().map(|a| a.cases).sum();
            let sub: u64 = r.agents.iter().map(|a| a.substeps).sum();
            // Per CPU-second figures stay constant when the campaign scales
            // (no serial phase, no contention); per wall-second ones grow
            // with the cores the machine actually gives us.
            let per_cpu = |x: f64| cpu.map_or("?".to_string(), |c| format!("{:.3e}", x / c));
            println!(
                "campaign {:<16} {label:<12} ({} threads): {n} cases in {secs:.2} s = {:.1} cases/s, {} cases and {} accepted substeps per CPU-second, {} failures",
                sc.name,
                pool.current_num_threads(),
                n as f64 / secs,
                per_cpu(n as f64),
                per_cpu(sub as f64),
                r.failures()
            );
        }
    }
}
