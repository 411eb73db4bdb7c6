//! Benchmark of the auditor report at fleet scale (issue 28, point 5): a
//! certificate is verified (as `tubecert report` does, with the trusted
//! witness checker) and rendered as HTML, best of several runs; prints the
//! verification and rendering times, the page's size and its figures'
//! share, against the targets (under 5 s, under 20 MB).
//!
//! Run: `cargo run --release --example report_bench CERT.json PUB.pem [RUNS]`.
//! A 1,000-agent certificate: `CHECK_BENCH_NO_SAMPLER=1
//! CHECK_BENCH_CERT_OUT=fleet-1000.json cargo run --release --example
//! check_bench 1000` (formation flight with planted collisions: refuted),
//! or `tubecert gen --agents 1000 … -o S.toml` and `tubecert certify S.toml
//! --cases 1 …`.

use std::time::Instant;

use tubecert::cert::keys::read_public_key;
use tubecert::cert::obligations::TrustedWitnessChecker;
use tubecert::cert::verify::verify_text;
use tubecert::report::{render_html, Verification};

/// CPU seconds (user + system) of this process so far, from
/// `/proc/self/stat` (clock ticks of 1/100 s); `NaN` elsewhere.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // The fields after the command name (which may hold spaces) in parentheses.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|x| x.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (ticks(11) + ticks(12)) / 100.0
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (cert, key) = match (args.first(), args.get(1)) {
        (Some(c), Some(k)) => (c, k),
        _ => {
            eprintln!("usage: report_bench CERT.json PUB.pem [RUNS]");
            std::process::exit(2);
        }
    };
    let runs: usize = args.get(2).map_or(Ok(3), |r| r.parse())?;
    let text = std::fs::read_to_string(cert)?;
    let key = read_public_key(std::path::Path::new(key))?;
    let (mut best_verify, mut best_render) = (f64::INFINITY, f64::INFINITY);
    let (mut cpu_verify, mut cpu_render) = (f64::INFINITY, f64::INFINITY);
    let mut html = String::new();
    let mut standing = String::new();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let c = cpu_seconds();
        let verification = match verify_text(&text, &[key], &TrustedWitnessChecker) {
            Ok(v) => Verification::verified(&v, "no policy given"),
            Err(r) => Verification::rejected(&r),
        };
        best_verify = best_verify.min(t.elapsed().as_secs_f64());
        cpu_verify = cpu_verify.min(cpu_seconds() - c);
        let t = Instant::now();
        let c = cpu_seconds();
        html = render_html(&text, &verification)?;
        best_render = best_render.min(t.elapsed().as_secs_f64());
        cpu_render = cpu_render.min(cpu_seconds() - c);
        standing = verification.headline();
    }
    let svg: usize = html
        .match_indices("<svg")
        .filter_map(|(i, _)| html[i..].find("</svg>").map(|e| e + 6))
        .sum();
    let total = best_verify + best_render;
    println!(
        "{cert}: {:.1} MB certificate; {standing}; best of {runs}: verify {best_verify:.2} s ({cpu_verify:.2} CPU-s) + render {best_render:.2} s ({cpu_render:.2} CPU-s) = {total:.2} s (target < 5 s: {}); HTML {:.2} MB (target < 20 MB: {}), {:.2} MB of it in {} figures",
        text.len() as f64 / 1e6,
        if total < 5.0 { "met" } else { "NOT met" },
        html.len() as f64 / 1e6,
        if html.len() < 20_000_000 { "met" } else { "NOT met" },
        svg as f64 / 1e6,
        html.matches("<svg").count(),
    );
    Ok(())
}
