//! Where `check`'s time and memory go, and how they grow with the team
//! (issue 26 items 1 and 6), on the formation fleet of
//! examples/support/fleet.rs (the generator of `check_bench`, at the same
//! density for every N).
//!
//! Per N the scenario (TOML, JSON above 10,000 agents) and plan (`tubecert-plan/v1` JSON) are written
//! to a temporary folder, then `tubecert check --format json`'s own work is
//! done in this process, phase by phase, each timed (wall and process CPU)
//! with its peak resident memory (VmHWM, reset before the phase):
//! - read: `scenario::load` and `Plan::load_for`, as the CLI reads them;
//! - broad phase: `Problem::new` (the plan matched to the scenario and every
//!   segment's inflated box);
//! - sweep: the bulk sweep of `pairs/broad` (`Problem::sweep`: its pieces
//!   generated lazily, run by run of time buckets, and their candidate
//!   pairs; one phase since the sweep became lazy);
//! - exact obligations: `check::check` less the two phases above (it redoes
//!   them: the difference is the per-agent and candidate-pair
//!   branch-and-bound and the side conditions);
//! - quality: the plan-quality figures the report carries;
//! - witness building and writing: the JSON report as the CLI writes it
//!   (`cli::check::write_json`: the records with their witnesses built,
//!   written and dropped a block at a time; the two are interleaved, so
//!   timed together).
//!
//! `SCALE_BENCH_TREE=1` also times the report written the way it was before
//! the streamed writer (one tree, then its text), in the same run.
//!
//! Then verify: the certificate body built and signed as `certify` does
//! (campaign aside; `SCALE_BENCH_NO_VERIFY=1` skips this), its size, and
//! `verify_text` with the trusted witness checker, timed with its peak.
//!
//! The last lines fit the growth exponent `k` of CPU time and memory in
//! `cost ∝ N^k` (least squares on log–log, over the N measured) for the
//! whole check and for verify.
//!
//! Run: `nice cargo run --release --example scale_bench [N...]` (default
//! 1000 2000 5000 10000); every N up to the format's 100,000 agents is read
//! from its files. `RAYON_NUM_THREADS` sets the threads.

use std::time::Instant;

use tubecert::cert::obligations::TrustedWitnessChecker;
use tubecert::cert::verify::verify_text;
use tubecert::check::{self, Problem, Settings};
use tubecert::Plan;

#[path = "support/fleet.rs"]
mod fleet;
#[path = "support/measure.rs"]
mod measure;
use fleet::{build, certificate_body};
use measure::{peak_mb, process_cpu_seconds, reset_peak};

/// Per N measured: N, CPU seconds, peak MB.
type Growth = Vec<(f64, f64, f64)>;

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
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::env::temp_dir().join(format!("scale_bench_{}", std::process::id()));
    match args.first().map(String::as_str) {
        // children: one N's check, or one certificate's verify, each in its
        // own process so that its peak memory is its own
        Some("--check") => {
            let dir = std::path::PathBuf::from(&args[2]);
            return check_one(args[1].parse().expect("N"), &dir);
        }
        Some("--verify") => {
            return verify_one(std::path::Path::new(&args[1]), args[2].parse().expect("N"))
        }
        _ => {}
    }
    let ns: Vec<usize> = args.iter().filter_map(|a| a.parse().ok()).collect();
    let ns = if ns.is_empty() {
        vec![1000, 2000, 5000, 10_000]
    } else {
        ns
    };
    let verify = std::env::var_os("SCALE_BENCH_NO_VERIFY").is_none();
    println!(
        "scale benchmark: formation fleets (examples/support/fleet.rs), rayon threads {}; each check and each verify in its own process",
        rayon::current_num_threads()
    );
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let exe = std::env::current_exe().expect("this program");
    let (mut check_growth, mut verify_growth) = (Growth::new(), Growth::new());
    let child = |args: &[&str], growth: &mut Growth| {
        let out = std::process::Command::new(&exe)
            .args(args)
            .output()
            .expect("child runs");
        for line in String::from_utf8_lossy(&out.stdout).lines() {
            match line.strip_prefix("GROWTH ") {
                Some(g) => {
                    let v: Vec<f64> = g.split(' ').filter_map(|x| x.parse().ok()).collect();
                    growth.push((v[0], v[1], v[2]));
                }
                None => println!("{line}"),
            }
        }
        if !out.status.success() {
            println!("    FAILED: {}", String::from_utf8_lossy(&out.stderr));
        }
    };
    for n in ns {
        let cert = dir.join("fleet.cert.json");
        let _ = std::fs::remove_file(&cert);
        child(
            &["--check", &n.to_string(), dir.to_str().expect("path")],
            &mut check_growth,
        );
        if verify && cert.exists() {
            child(
                &["--verify", cert.to_str().expect("path"), &n.to_string()],
                &mut verify_growth,
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    for (what, g) in [("check", &check_growth), ("verify", &verify_growth)] {
        if g.len() >= 2 {
            let t: Vec<(f64, f64)> = g.iter().map(|p| (p.0, p.1)).collect();
            let m: Vec<(f64, f64)> = g.iter().map(|p| (p.0, p.2)).collect();
            println!(
                "growth of {what}: CPU time ~ N^{:.2}, peak memory ~ N^{:.2} (over N = {:?}; N log N over this range fits N^{:.2})",
                exponent(&t),
                exponent(&m),
                g.iter().map(|p| p.0 as usize).collect::<Vec<_>>(),
                exponent(&g.iter().map(|p| (p.0, p.0 * p.0.ln())).collect::<Vec<_>>()),
            );
        }
    }
}

/// One N: the check's phases (and, unless `SCALE_BENCH_NO_VERIFY`, the
/// certificate written to `dir/fleet.cert.json` for [`verify_one`]).
fn check_one(n: usize, dir: &std::path::Path) {
    let verify = std::env::var_os("SCALE_BENCH_NO_VERIFY").is_none();
    let settings = Settings::default();
    let pl = dir.join("fleet.plan.json");
    let sc = {
        let b = build(n, 42 + n as u64);
        let sc = dir.join(format!("fleet.{}", b.ext));
        std::fs::write(&sc, &b.text).expect("write scenario");
        b.plan.save(&pl).expect("write plan");
        sc
    };
    let plan_mb = std::fs::metadata(&pl).map_or(0.0, |m| m.len() as f64 / 1e6);
    let mut ph = Vec::new();
    let (scenario, plan) = timed(&mut ph, "read", || {
        let s = tubecert::scenario::load(&sc).expect("scenario");
        let p = Plan::load_for(&pl, s.agents.len()).expect("plan");
        (s, p)
    });
    let first = ph.len();
    let problem = timed(&mut ph, "broad phase", || {
        Problem::new(&scenario, &plan).expect("plan matches")
    });
    // the sweep of `Problem::sweep` (pieces generated lazily, bucket run by
    // bucket run, and swept: one phase since the sweep became lazy)
    let max_piece = problem.max_piece();
    let sweep = timed(&mut ph, "sweep", || {
        problem.sweep(max_piece).expect("sweep")
    });
    let (piece_count, candidate_count) = (sweep.pieces, sweep.candidates.len());
    drop((sweep, problem));
    let report = timed(&mut ph, "exact obligations", || {
        check::check(&scenario, &plan, &settings).expect("check")
    });
    // check::check redid the broad phase and the sweep: take them off
    let (b_wall, b_cpu) = (
        ph[first..first + 2].iter().map(|p| p.wall).sum::<f64>(),
        ph[first..first + 2].iter().map(|p| p.cpu).sum::<f64>(),
    );
    ph[first + 2].wall = (ph[first + 2].wall - b_wall).max(0.0);
    ph[first + 2].cpu = (ph[first + 2].cpu - b_cpu).max(0.0);
    let quality = timed(&mut ph, "quality", || {
        tubecert::quality::Quality::of(&scenario, &plan)
    });
    // as the CLI does: the report's head, then every record built and
    // written in turn (`cli::check::write_json`)
    let out = dir.join("report.json");
    let report_mb = timed(&mut ph, "witness+writing", || {
        let mut head =
            tubecert::cli::check::head_json(&report, &scenario.name, &scenario.canonical_sha256());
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
    let mut before = String::new();
    if std::env::var_os("SCALE_BENCH_TREE").is_some() {
        // the way before the streamed writer, for comparison in the same
        // run (not counted in the totals): the whole tree, then its text
        let mut old = Vec::new();
        let mb = timed(&mut old, "tree+text (before)", || {
            let mut doc = tubecert::cli::check::to_json(
                &report,
                &scenario.name,
                &scenario.canonical_sha256(),
            );
            doc["quality"] = serde_json::to_value(&quality).expect("quality");
            let text = serde_json::to_string_pretty(&doc).expect("JSON");
            std::fs::write(dir.join("tree.json"), &text).expect("write");
            text.len() as f64 / 1e6
        });
        let same = std::fs::read(dir.join("tree.json")).ok() == std::fs::read(&out).ok();
        before = format!(
            "    (before: the report as one tree, then its text: {:.3} s, {:.2} CPU-s, peak {:.0} MB, {mb:.1} MB; the same bytes as streamed: {same})",
            old[0].wall, old[0].cpu, old[0].peak
        );
    }
    let wall: f64 = ph.iter().map(|p| p.wall).sum();
    let cpu: f64 = ph.iter().map(|p| p.cpu).sum();
    let peak = ph.iter().map(|p| p.peak).fold(0.0, f64::max);
    println!(
        "N = {n}: check --format json {wall:.3} s wall, {cpu:.2} CPU-s, peak {peak:.0} MB; plan {plan_mb:.1} MB, report {report_mb:.1} MB; {} obligations, {} candidate pairs, {} sweep pieces",
        report.results.len(),
        candidate_count,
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
    if !before.is_empty() {
        println!("{before}");
    }
    // growth is fitted on CPU time: on a loaded machine wall time is noise
    println!("GROWTH {n} {cpu} {peak}");
    if verify {
        let key = ed25519_dalek::SigningKey::from_bytes(&[42; 32]);
        let body = certificate_body(&scenario, &plan, &settings, &report);
        let signed = tubecert::cert::sign(&body, &key).expect("signs");
        drop(body);
        let text = tubecert::cert::sign::to_file_text(&signed);
        drop(signed);
        drop((report, plan, scenario));
        std::fs::write(dir.join("fleet.cert.json"), &text).expect("write certificate");
    }
}

/// Verifies one certificate (the benchmark's fixed key) from its file, in a
/// process of its own: time, and the whole process's peak.
fn verify_one(path: &std::path::Path, agents: usize) {
    let key = ed25519_dalek::SigningKey::from_bytes(&[42; 32]);
    let (t, c) = (Instant::now(), process_cpu_seconds());
    let text = std::fs::read_to_string(path).expect("certificate");
    let ok = verify_text(&text, &[key.verifying_key()], &TrustedWitnessChecker).is_ok();
    let (wall, cpu, peak) = (
        t.elapsed().as_secs_f64(),
        process_cpu_seconds() - c,
        peak_mb(),
    );
    println!(
        "    verify (read + trusted witness re-check) of its {:.1} MB certificate: {wall:.3} s wall, {cpu:.2} CPU-s, peak {peak:.0} MB ({:.1}x the file): {}",
        text.len() as f64 / 1e6,
        peak / (text.len() as f64 / 1048576.0),
        if ok { "accepted" } else { "REJECTED" }
    );
    println!("GROWTH {agents} {cpu} {peak}");
}
