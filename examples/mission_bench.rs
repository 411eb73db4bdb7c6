//! Benchmark: synthesis of a whole temporal mission (issue 16) — the authors'
//! 5-waypoint omni-robot mission, `scenarios/temporal/omni-five-waypoints.toml`
//! — by the synthesizer's own timer (the figure `plan` prints per agent),
//! and the wall time of the whole `tubecert plan` process (parse, validate,
//! synthesize, negotiate, write the plan). Targets: synthesis under 10 ms,
//! the process under 50 ms. Best and median of several runs; the load
//! (`/proc/loadavg`) is printed with the figures.
//!
//! `cargo build --release && cargo run --release --example mission_bench [-- RUNS [SCENARIO]]`
//!
//! For comparison (a published figure, not measured here): the authors'
//! spatiotemporal-tube code solves its tube coefficients with the z3 SMT
//! solver, which they report as taking seconds to minutes per segment.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use tubecert::scenario;
use tubecert::synth::{self, Settings, World};

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn stats(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2], v[v.len() - 1])
}

fn binary() -> Option<PathBuf> {
    // The example lives in <target>/release/examples/; the binary one up.
    let exe = std::env::current_exe().ok()?;
    let bin = exe.parent()?.parent()?.join("tubecert");
    bin.exists().then_some(bin)
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(20);
    let path = args
        .next()
        .unwrap_or_else(|| "scenarios/temporal/omni-five-waypoints.toml".into());
    let s = scenario::load(Path::new(&path)).expect("scenario");
    let settings = Settings::default();
    println!("load before: {}", load());

    // In-process: the synthesizer's timer and a wall clock around the call.
    let mut own = Vec::new();
    let mut wall = Vec::new();
    let mut segs = 0;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let world = World::new(&s);
        let mut elapsed = 0.0;
        for i in 0..s.agents.len() {
            let r = synth::synthesize(&world, &s, i, &settings).expect("synthesis");
            elapsed += r.report.elapsed.as_secs_f64() * 1e3;
            segs = r.report.segments;
        }
        wall.push(t.elapsed().as_secs_f64() * 1e3);
        own.push(elapsed);
    }
    let (b, m, w) = stats(own);
    println!(
        "{}: synthesis of the whole mission by the plan's own timer: best {b:.2} ms, median {m:.2} ms, worst {w:.2} ms ({runs} runs, {segs} segments, target < 10 ms)",
        s.name
    );
    let (b, m, _) = stats(wall);
    println!(
        "            in-process wall time (world + synthesis): best {b:.2} ms, median {m:.2} ms"
    );

    // The whole `plan` process.
    match binary() {
        None => println!(
            "tubecert binary not found next to the example: run `cargo build --release` first"
        ),
        Some(bin) => {
            let out =
                std::env::temp_dir().join(format!("mission-bench-{}.json", std::process::id()));
            let mut times = Vec::new();
            for _ in 0..runs.max(1) {
                let t = Instant::now();
                let st = Command::new(&bin)
                    .args(["plan", "--quiet", "-o"])
                    .arg(&out)
                    .arg(&path)
                    .status()
                    .expect("run tubecert plan");
                times.push(t.elapsed().as_secs_f64() * 1e3);
                assert!(st.success(), "tubecert plan failed");
            }
            let st = Command::new(&bin)
                .arg("check")
                .arg(&path)
                .arg(&out)
                .output()
                .expect("run tubecert check");
            let (b, m, w) = stats(times);
            println!(
                "            `tubecert plan` process wall time: best {b:.2} ms, median {m:.2} ms, worst {w:.2} ms ({runs} runs, target < 50 ms); check exit {}",
                st.status.code().unwrap_or(-1)
            );
            std::fs::remove_file(&out).ok();
        }
    }
    println!("load after: {}", load());
    println!("reference (published, not measured here): the authors' z3-based STT synthesis, seconds to minutes per segment");
}
