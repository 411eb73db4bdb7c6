//! What the kernel's re-verification of the prover's proposals costs
//! (`check::check_proposed`, `proofs/soundness.md` §7): on the formation
//! fleets of `check_bench` (3-D, four degree-5 segments per tube, planted
//! collisions; the neighbours' boxes meet, so the sweep's candidates go to
//! branch-and-bound), the branch-and-bound prover's proposals alone
//! (`Search::propose`: what `check` did before the split) against the whole
//! sealed check (`check_proposed` with `Search`: the same proposals, each
//! re-verified), best of `R` runs each, in the same process; and the
//! verdicts of both compared.
//!
//! Run: `nice cargo run --release --example prover_bench [N...] [-r R]`
//! (default fleets of 1000 and 3000 agents, R = 5).

use std::time::Instant;

use tubecert::check::{self, GeometryAdvice, Problem, Prover, Search, Settings};

#[path = "support/fleet.rs"]
mod fleet;

fn best<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let mut best = f64::INFINITY;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

fn bench(name: &str, scenario: &tubecert::Scenario, plan: &tubecert::Plan, runs: usize) {
    let problem = Problem::new(scenario, plan).expect("the plan fits");
    let settings = Settings::default();
    let advice = &GeometryAdvice;
    let max_piece = problem.max_piece();
    let sweep = problem.sweep(max_piece).expect("a sweep");
    let obligations = problem.obligations_for(&sweep);
    let task = check::Task {
        problem: &problem,
        settings: &settings,
        advice,
    };
    let (search, proposed) = best(runs, || {
        Search::default().propose(task, &sweep, &obligations)
    });
    let (sealed, report) = best(runs, || {
        check::check_proposed(task, max_piece, &Search::default()).expect("a report")
    });
    // the whole check also builds the sweep and the side conditions
    let (sweep_s, _) = best(runs, || problem.sweep(max_piece).expect("a sweep"));
    let same = proposed == report.results;
    let slabs: u64 = report.results.iter().map(|r| r.slabs).sum();
    println!(
        "{name}: {} obligations, {slabs} slabs examined; search alone {:.3} s + sweep {:.3} s, sealed check {:.3} s: re-verification and side conditions {:.3} s ({:+.1}% of search + sweep); verdicts identical: {same}",
        obligations.len(),
        search,
        sweep_s,
        sealed,
        sealed - search - sweep_s,
        100.0 * (sealed - search - sweep_s) / (search + sweep_s),
    );
    assert!(same, "{name}: the sealed check differs from the proposals");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut runs = 5;
    let mut ns = Vec::new();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a == "-r" {
            runs = it.next().and_then(|r| r.parse().ok()).unwrap_or(runs);
        } else if let Ok(n) = a.parse::<usize>() {
            ns.push(n);
        }
    }
    if ns.is_empty() {
        ns = vec![1000, 3000];
    }
    println!(
        "prover benchmark: best of {runs}; rayon threads: {}",
        rayon::current_num_threads()
    );
    for n in ns {
        let b = fleet::build(n, 42 + n as u64);
        bench(&format!("fleet of {n}"), &b.scenario, &b.plan, runs);
    }
}
