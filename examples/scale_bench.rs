//! Where `check`'s time and memory go, and how they grow with the team
//! (issue 26 items 1 and 6), on the formation fleet of
//! examples/support/fleet.rs (the generator of `check_bench`, at the same
//! density for every N).
//!
//! Per N the scenario (TOML) and plan (`tubecert-plan/v1` JSON) are written
//! to a temporary folder, then `tubecert check --format json`'s own work is
//! done in this process, phase by phase, each timed (wall and process CPU)
//! with its peak resident memory (VmHWM, reset before the phase):
//! - read: `scenario::load` and `Plan::load_for`, as the CLI reads them;
//! - broad phase: `Problem::new` (the plan matched to the scenario and every
//!   segment's inflated box);
//! - bulk sweep, in two parts: the piece boxes of `pairs/broad`, and their
//!   candidate pairs;
//! - exact obligations: `check::check` less the two phases above (it redoes
//!   them: the difference is the per-agent and candidate-pair
//!   branch-and-bound and the side conditions);
//! - quality: the plan-quality figures the report carries;
//! - witness building and writing: the JSON report as the CLI writes it
//!   (`cli::check::write_json`: every record with its witness built, written
//!   and dropped in turn; the two are interleaved, so timed together).
//!
//! Then verify: the certificate body built and signed as `certify` does
//! (campaign aside; `SCALE_BENCH_NO_VERIFY=1` skips this), its size, and
//! `verify_text` with the trusted witness checker, timed with its peak.
//!
//! The last lines fit the growth exponent `k` of time and memory in
//! `cost ∝ N^k` (least squares on log–log, over the N measured) for the
//! whole check and for verify.
//!
//! Run: `nice cargo run --release --example scale_bench [N...]` (default
//! 1000 2000 5000 10000; the scenario format allows at most 10,000 agents,
//! so larger N are reported as refused by it). `RAYON_NUM_THREADS` sets the
//! threads.

use std::time::Instant;

use tubecert::cert::model::{CertificateBody, FalsificationRecord};
use tubecert::cert::obligations::{records, TrustedWitnessChecker};
use tubecert::cert::verify::verify_text;
use tubecert::check::{self, bulk, Problem, Settings};
use tubecert::tube::Tube;
use tubecert::Plan;

#[path = "support/fleet.rs"]
mod fleet;
use fleet::{build, process_cpu_seconds};

/// Peak resident memory (VmHWM) in MB since the last [`reset_peak`].
fn peak_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn reset_peak() {
    // "5" resets VmHWM to the current RSS (Linux ≥ 4.0)
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// One timed phase: wall seconds, CPU seconds, peak MB.
struct Phase {
    name: &'static str,
    wall: f64,
    cpu: f64,
    peak: f64,
}

fn timed<T>(phases: &mut Vec<Phase>, name: &'static str, work: impl FnOnce() -> T) -> T {
    reset_peak();
    let (t, c) = (Instant::now(), process_cpu_seconds());
    let out = work();
    phases.push(Phase {
        name,
        wall: t.elapsed().as_secs_f64(),
        cpu: process_cpu_seconds() - c,
        peak: peak_mb(),
    });
    out
}

/// Least-squares slope of `ln y` against `ln x`.
fn exponent(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

fn main() {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ns = if ns.is_empty() {
        vec![1000, 2000, 5000, 10_000]
    } else {
        ns
    };
    let verify = std::env::var_os("SCALE_BENCH_NO_VERIFY").is_none();
    println!(
        "scale benchmark: formation fleets (examples/support/fleet.rs), rayon threads {}",
        rayon::current_num_threads()
    );
    let dir = std::env::temp_dir().join(format!("scale_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let settings = Settings::default();
    let (mut check_growth, mut verify_growth) = (Vec::new(), Vec::new());
    for n in ns {
        if n > tubecert::scenario::validate::MAX_AGENTS {
            println!(
                "N = {n}: not run: the scenario format allows at most {} agents",
                tubecert::scenario::validate::MAX_AGENTS
            );
            continue;
        }
        let (sc, pl) = (dir.join("fleet.toml"), dir.join("fleet.plan.json"));
        {
            let b = build(n, 42 + n as u64);
            std::fs::write(&sc, &b.toml).expect("write scenario");
            b.plan.save(&pl).expect("write plan");
        }
        let plan_mb = std::fs::metadata(&pl).map_or(0.0, |m| m.len() as f64 / 1e6);
        let mut ph = Vec::new();
        let (scenario, plan) = timed(&mut ph, "read", || {
            let s = tubecert::scenario::load(&sc).expect("scenario");
            let p = Plan::load_for(&pl, s.agents.len()).expect("plan");
            (s, p)
        });
        let problem = timed(&mut ph, "broad phase", || {
            Problem::new(&scenario, &plan).expect("plan matches")
        });
        // the sweep of `Problem::sweep`, in its two parts
        let max_piece = problem.max_piece();
        let tubes: Vec<&Tube> = scenario
            .agents
            .iter()
            .map(|a| plan.tube(&a.name).expect("tube"))
            .collect();
        let pieces = timed(&mut ph, "sweep: pieces", || {
            bulk::piece_boxes(&tubes, &problem.half_margins(), max_piece).expect("pieces")
        });
        let candidates = timed(&mut ph, "sweep: candidates", || {
            let buckets = bulk::bucket_count(pieces.len(), n, scenario.horizon, max_piece);
            bulk::candidates(&pieces, scenario.horizon, buckets)
        });
        let piece_count = pieces.len();
        drop((pieces, problem, tubes));
        let report = timed(&mut ph, "exact obligations", || {
            check::check(&scenario, &plan, &settings).expect("check")
        });
        // check::check redid the broad phase and the sweep: take them off
        let (b_wall, b_cpu) = (
            ph[1..4].iter().map(|p| p.wall).sum::<f64>(),
            ph[1..4].iter().map(|p| p.cpu).sum::<f64>(),
        );
        ph[4].wall = (ph[4].wall - b_wall).max(0.0);
        ph[4].cpu = (ph[4].cpu - b_cpu).max(0.0);
        let quality = timed(&mut ph, "quality", || {
            tubecert::quality::Quality::of(&scenario, &plan)
        });
        // as the CLI does: the report's head, then every record built and
        // written in turn (`cli::check::write_json`)
        let out = dir.join("report.json");
        let report_mb = timed(&mut ph, "witness+writing", || {
            let mut head = tubecert::cli::check::head_json(
                &report,
                &scenario.name,
                &scenario.canonical_sha256(),
            );
            head.insert(
                "quality".into(),
                serde_json::to_value(&quality).expect("quality"),
            );
            let file = std::fs::File::create(&out).expect("report file");
            let mut w = std::io::BufWriter::new(file);
            tubecert::cli::check::write_json(&mut w, head, &report.results).expect("write report");
            std::io::Write::flush(&mut w).expect("write report");
            std::fs::metadata(&out).map_or(0.0, |m| m.len() as f64 / 1e6)
        });
        let wall: f64 = ph.iter().map(|p| p.wall).sum();
        let cpu: f64 = ph.iter().map(|p| p.cpu).sum();
        let peak = ph.iter().map(|p| p.peak).fold(0.0, f64::max);
        println!(
            "N = {n}: check --format json {wall:.3} s wall, {cpu:.2} CPU-s, peak {peak:.0} MB; plan {plan_mb:.1} MB, report {report_mb:.1} MB; {} obligations, {} candidate pairs, {} sweep pieces",
            report.results.len(),
            candidates.len(),
            piece_count
        );
        for p in &ph {
            println!(
                "    {:<18} {:>8.3} s ({:>5.1} %) {:>7.2} CPU-s  peak {:>6.0} MB",
                p.name,
                p.wall,
                100.0 * p.wall / wall,
                p.cpu,
                p.peak
            );
        }
        check_growth.push((n as f64, wall, peak));
        if verify {
            let key = ed25519_dalek::SigningKey::from_bytes(&[42; 32]);
            let body = CertificateBody::new(
                &scenario,
                &plan,
                serde_json::to_value(&settings).expect("settings"),
                records(&report),
                report
                    .side_conditions
                    .iter()
                    .map(|c| serde_json::to_value(c).expect("side condition"))
                    .collect(),
                FalsificationRecord::none(1),
                "2026-12-18T00:00:00Z".into(),
            )
            .expect("body builds");
            let signed = tubecert::cert::sign(&body, &key).expect("signs");
            drop(body);
            let text = tubecert::cert::sign::to_file_text(&signed);
            drop(signed);
            drop((report, plan, scenario));
            let mut vp = Vec::new();
            let ok = timed(&mut vp, "verify", || {
                verify_text(&text, &[key.verifying_key()], &TrustedWitnessChecker).is_ok()
            });
            let v = &vp[0];
            println!(
                "    verify (trusted witness re-check) of its {:.1} MB certificate: {:.3} s wall, {:.2} CPU-s, peak {:.0} MB ({:.1}x the file): {}",
                text.len() as f64 / 1e6,
                v.wall,
                v.cpu,
                v.peak,
                v.peak / (text.len() as f64 / 1048576.0),
                if ok { "accepted" } else { "REJECTED" }
            );
            verify_growth.push((n as f64, v.wall, v.peak));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    for (what, g) in [("check", &check_growth), ("verify", &verify_growth)] {
        if g.len() >= 2 {
            let t: Vec<(f64, f64)> = g.iter().map(|p| (p.0, p.1)).collect();
            let m: Vec<(f64, f64)> = g.iter().map(|p| (p.0, p.2)).collect();
            println!(
                "growth of {what}: time ~ N^{:.2}, peak memory ~ N^{:.2} (over N = {:?}; N log N over this range fits N^{:.2})",
                exponent(&t),
                exponent(&m),
                g.iter().map(|p| p.0 as usize).collect::<Vec<_>>(),
                exponent(&g.iter().map(|p| (p.0, p.0 * p.0.ln())).collect::<Vec<_>>()),
            );
        }
    }
}
