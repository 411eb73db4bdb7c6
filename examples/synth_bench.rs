//! Benchmark: per-agent tube synthesis time on generated 10-obstacle arenas
//! in 2-D and 3-D (docs/design.md §9 target: median under 10 ms per agent).
//!
//! `cargo run --release --example synth_bench [-- AGENTS_PER_SCENARIO SCENARIOS]`
//! (defaults 10 and 12: 120 agents per dimension). Single-threaded, so the
//! figures are per core.

use std::time::Instant;

use tubecert::synth::{self, gen, Settings, World};

fn main() {
    let mut args = std::env::args().skip(1);
    let per: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(10);
    let count: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(12);
    let settings = Settings::default();
    for dim in [2, 3] {
        let mut times = Vec::new();
        let mut failures = Vec::new();
        let mut segments = 0usize;
        let mut search = Vec::new();
        let mut qp = Vec::new();
        for seed in 0..count {
            let (_, s) =
                gen::generate(&gen::GenParams::new(per, dim, 10, seed)).expect("generator");
            let world = World::new(&s);
            for i in 0..s.agents.len() {
                let t = Instant::now();
                let r = synth::synthesize(&world, &s, i, &settings);
                times.push(t.elapsed().as_secs_f64() * 1e3);
                match r {
                    Ok(syn) => {
                        segments += syn.report.segments;
                        search.push(syn.report.search_time.as_secs_f64() * 1e3);
                        qp.push(syn.report.qp_time.as_secs_f64() * 1e3);
                    }
                    Err(e) => failures.push(format!("{} {e}", s.name)),
                }
            }
        }
        times.sort_by(f64::total_cmp);
        let n = times.len();
        let pct = |p: f64| times[((n - 1) as f64 * p).round() as usize];
        println!(
            "{dim}-D: {n} agents on {count} arenas with 10 obstacles: median {:.2} ms, p90 {:.2} ms, worst {:.2} ms, mean {:.2} ms; {} failed; {:.1} segments per tube",
            pct(0.5),
            pct(0.9),
            times[n - 1],
            times.iter().sum::<f64>() / n as f64,
            failures.len(),
            segments as f64 / (n - failures.len()).max(1) as f64
        );
        let median = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(0.0)
        };
        println!(
            "      median split: path search + corridor {:.2} ms, QP + post-processing {:.2} ms",
            median(&mut search),
            median(&mut qp)
        );
        for f in failures.iter().take(5) {
            println!("  failed: {f}");
        }
    }
}
