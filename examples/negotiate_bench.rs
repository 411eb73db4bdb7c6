//! Negotiation benchmark (issue 5): generated crossing scenarios with N = 10,
//! 50, 200 agents; per N a few seeds. Prints time, iterations, hub turns that
//! met a collision, share resolved, total delay added (sum over agents of the
//! frozen time t_hi − t_f) and reroutes, and whether the checker certifies
//! every pair of the resolved plans.
//!
//! ```text
//! cargo run --release --example negotiate_bench [-- SEEDS]
//! ```

use std::time::Instant;

use tubecert::check;
use tubecert::plan::NegotiationStatus;
use tubecert::synth::{self, gen};
use tubecert::{negotiate, pipeline};

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    println!(
        "negotiation on generated 2-D scenarios (2 obstacles), {seeds} seeds per N, {} threads",
        rayon::current_num_threads()
    );
    println!(
        "{:>5} {:>5} {:>10} {:>6} {:>10} {:>9} {:>9} {:>8} {:>10}",
        "N", "seed", "time s", "iters", "collisions", "resolved", "delay s", "reroutes", "pairs ok"
    );
    for n in [10usize, 50, 200] {
        let mut resolved = 0;
        let mut runs = 0;
        for seed in 1..=seeds {
            let (_, s) = match gen::generate(&gen::GenParams::new(n, 2, 2, seed)) {
                Ok(x) => x,
                Err(e) => {
                    println!("{n:>5} {seed:>5} generator: {e}");
                    continue;
                }
            };
            let clock = Instant::now();
            let p = match pipeline::plan_scenario(
                &s,
                &synth::Settings::default(),
                &negotiate::Settings::default(),
            ) {
                Ok(p) => p,
                Err(e) => {
                    println!("{n:>5} {seed:>5} synthesis failed: {e}");
                    continue;
                }
            };
            let secs = clock.elapsed().as_secs_f64();
            runs += 1;
            let log = p.negotiation.as_ref().expect("negotiation ran");
            let ok = log.status == NegotiationStatus::Resolved;
            resolved += usize::from(ok);
            let iters = log.rounds.iter().map(|r| r.iteration).max().unwrap_or(0);
            let collisions = log.rounds.iter().filter(|r| r.collision.is_some()).count();
            let delay: f64 = log
                .rounds
                .iter()
                .filter_map(|r| Some(r.collision.as_ref()?.t_hi - r.t_freeze?))
                .sum();
            let reroutes = log
                .rounds
                .iter()
                .filter(|r| r.action.as_deref() == Some("reroute"))
                .count();
            let pairs_ok = if ok {
                let r = check::check(&s, &p, &check::Settings::default()).expect("checks");
                let bad = r
                    .results
                    .iter()
                    .filter(|x| x.obligation.id.starts_with("pair/") && !x.verdict.is_certified())
                    .count();
                if bad == 0 {
                    "all".to_string()
                } else {
                    format!("{bad} NOT")
                }
            } else {
                "-".to_string()
            };
            println!(
                "{n:>5} {seed:>5} {secs:>10.2} {iters:>6} {collisions:>10} {:>9} {delay:>9.1} {reroutes:>8} {pairs_ok:>10}",
                if ok { "yes" } else { "no" }
            );
            if let Some(f) = &log.failure {
                println!(
                    "            failure: {} ({} agents)",
                    f.cause.chars().take(110).collect::<String>(),
                    f.agents.len()
                );
            }
        }
        if runs > 0 {
            println!("{n:>5} share resolved: {resolved}/{runs}");
        }
    }
}
