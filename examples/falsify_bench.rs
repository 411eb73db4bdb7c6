//! Falsification benchmarks; prints its figures.
//!
//! `cargo run --release --example falsify_bench [-- CASES]`
//!
//! - RK4 substeps per CPU-second on one thread, best of 5 rounds, before
//!   (`simulate_reference`: the scalar reference law at every stage, the
//!   scheme before issue 15) and after (`simulate`), for `single_integrator`
//!   (an example1-four-agents tube, 2-D; a paper-drones-3d tube, 3-D, also
//!   with a 1 ms zero-order hold) and `omni` (a paper-robots-2d tube, 2-D
//!   plus heading), continuous evaluation unless noted, constant disturbance
//!   (with continuous evaluation every substep evaluates the law 4 times);
//! - campaign cases per second on the paper scenarios with straight-line
//!   tubes (`tests/support/straight_line.rs`), default settings, on a 1-thread
//!   pool and on the default rayon pool.

use std::time::Instant;

use tubecert::control::sim::simulate_reference;
use tubecert::control::sim::ConstantDisturbance;
use tubecert::control::{simulate, Band, Plant, SimSettings, State, TubeController};
use tubecert::falsify::{run_campaign, CampaignConfig};

#[path = "../tests/support/straight_line.rs"]
mod straight_line;
use straight_line::straight_line_plan;

fn scenario(name: &str) -> tubecert::Scenario {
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

/// Best of `RUNS` timed rounds (each ≥ 0.4 s of CPU) of one loop, in RK4
/// substeps per CPU-second of this thread.
const RUNS: usize = 5;

fn rate(sim: &dyn Fn() -> u64) -> (f64, u64) {
    let mut best = 0.0f64;
    let mut per_run = 0;
    for _ in 0..RUNS {
        let start = Instant::now();
        let cpu0 = thread_cpu_seconds();
        let mut steps = 0u64;
        while start.elapsed().as_secs_f64() < 0.4 {
            per_run = sim();
            steps += per_run;
        }
        let wall = start.elapsed().as_secs_f64();
        let cpu = cpu0
            .and_then(|c0| thread_cpu_seconds().map(|c1| c1 - c0))
            .unwrap_or(wall);
        best = best.max(steps as f64 / cpu);
    }
    (best, per_run)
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

fn substeps_per_second(
    label: &str,
    ctrl: &TubeController,
    plant: &Plant,
    x0: State,
    w: State,
    hold: Option<f64>,
) {
    let s = SimSettings::choose(ctrl, plant, hold, None);
    let fast = simulate(ctrl, plant, x0, &mut ConstantDisturbance(w), &s);
    let reference = simulate_reference(ctrl, plant, x0, &mut ConstantDisturbance(w), &s);
    assert!(fast.violation.is_none() && reference.violation.is_none());
    let (before, n) =
        rate(&|| simulate_reference(ctrl, plant, x0, &mut ConstantDisturbance(w), &s).rk4_steps);
    let (after, _) = rate(&|| simulate(ctrl, plant, x0, &mut ConstantDisturbance(w), &s).rk4_steps);
    println!(
        "{label:<34} before {before:>8.2e}  after {after:>8.2e} RK4 substeps per CPU-second  ({:.2}x; {n} substeps a run, step {:.3e} s; end states differ by {:.1e})",
        after / before,
        s.step,
        (fast.state - reference.state).amax()
    );
}

fn main() {
    let cases: u32 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(tubecert::falsify::DEFAULT_CASES);
    let drones = scenario("paper-drones-3d");
    let robots = scenario("paper-robots-2d");
    let dplan = straight_line_plan(&drones, 3, 2).expect("plan");
    let rplan = straight_line_plan(&robots, 3, 2).expect("plan");

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average (1, 5, 15 min): {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!("substeps: best of {RUNS} rounds; before = simulate_reference (scalar law, libm ln, divisions), after = simulate (fast bands and law)");
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool");
    let four = scenario("example1-four-agents");
    let fplan = straight_line_plan(&four, 3, 2).expect("plan");
    one.install(|| {
        let tube = &fplan.tubes[0];
        let c = TubeController::new(tube, 1.0, None);
        let p = Plant::SingleIntegrator {
            gains: State::new(1.0, 1.0, 0.0),
        };
        let x0 = c.state_from_errors(0.0, &[0.5, -0.5]);
        substeps_per_second(
            "single_integrator 2-D",
            &c,
            &p,
            x0,
            State::new(0.02, -0.02, 0.0),
            None,
        );
        let tube = &dplan.tubes[0];
        let c = TubeController::new(tube, 1.0, None);
        let p = Plant::SingleIntegrator {
            gains: State::new(0.8, 1.0, 1.2),
        };
        let x0 = c.state_from_errors(0.0, &[0.5, -0.5, 0.2]);
        let w = State::new(0.02, -0.02, 0.02);
        substeps_per_second("single_integrator 3-D", &c, &p, x0, w, None);
        substeps_per_second(
            "single_integrator 3-D, hold 1 ms",
            &c,
            &p,
            x0,
            w,
            Some(1e-3),
        );
        let tube = &rplan.tubes[0];
        let c = TubeController::new(tube, 1.0, Some(Band { lo: -0.5, hi: 0.5 }));
        let x0 = c.state_from_errors(0.0, &[0.5, -0.5, 0.2]);
        substeps_per_second(
            "omni",
            &c,
            &Plant::Omni,
            x0,
            State::new(0.05, -0.05, 0.05),
            None,
        );
    });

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
            // Cases per CPU-second stays constant when the campaign scales
            // (no serial phase, no contention); cases per wall-second then
            // grows with the cores the machine actually gives us.
            println!(
                "campaign {:<16} {label:<12} ({} threads): {n} cases in {secs:.2} s = {:.1} cases/s, {} cases per CPU-second, {:.2e} substeps/s, {} failures",
                sc.name,
                pool.current_num_threads(),
                n as f64 / secs,
                cpu.map_or("?".to_string(), |c| format!("{:.1}", n as f64 / c)),
                sub as f64 / secs,
                r.failures()
            );
        }
    }
}
