//! Benchmark of `check` at fleet scale (issue 15): random formation plans of
//! N agents in 3-D, horizon 100 s, four degree-5 segments per tube, plus
//! planted collisions (three of about 0.27 ms between two millisecond grid
//! points, two of a few hundred ms).
//!
//! The fleet flies in formation: every agent follows the same sweep of
//! (40, 15, 5) m over the horizon plus its own random degree-5 wiggle of up
//! to 2 m per axis around its cell of a 5 m grid, so no two formation tubes
//! meet, but many neighbours' boxes do (they are the sweep's candidates and
//! go to branch-and-bound).
//!
//! Prints, per N: `check` time **with its JSON report written** (as
//! `tubecert check --format json` writes it), report size, obligations,
//! candidates, slabs, work units (total, largest per obligation, budget),
//! planted collisions refuted; the 1 ms time-sampling
//! baseline (benchmark code only, never a checking mode) on the same plan
//! with the same rayon threads: per instant every tube's box in f64, then
//! sort-and-sweep on x reusing the previous instant's order (its best broad
//! phase); the ratio check / sampler; and the certificate of the check
//! (size, sign and verify times, verify with the trusted witness checker).
//! Memory: run under `/usr/bin/time -v` with one N.
//!
//! Run: `cargo run --release --example check_bench [N...]` (default 1000
//! 10000). `CHECK_BENCH_NO_SAMPLER=1` skips the baseline,
//! `CHECK_BENCH_SAMPLE_SECONDS=T` samples only the first T seconds and
//! extrapolates (said in the output), `CHECK_BENCH_MAX_PIECE=S` sets the
//! sweep's piece length, `CHECK_BENCH_NO_CERT=1` skips the certificate,
//! `CHECK_BENCH_CERT_OUT=FILE.json` also writes it (and `FILE.pub.pem`), to
//! measure `tubecert verify` under `/usr/bin/time -v`.
//! `CHECK_BENCH_WRITE=DIR` writes the scenario and plan of every N as
//! `DIR/fleet-N.toml` (`DIR/fleet-N.json` above 10,000 agents) and
//! `DIR/fleet-N.plan.json` (the files
//! docs/performance.md times `tubecert check` and `certify` on);
//! `CHECK_BENCH_WRITE_ONLY=1` then skips the benchmark itself.

use std::time::Instant;

use rayon::prelude::*;
use tubecert::cert::obligations::TrustedWitnessChecker;
use tubecert::cert::verify::verify_text;
use tubecert::check::{self, bulk, Settings, Verdict};
use tubecert::tube::Tube;

#[path = "support/fleet.rs"]
mod fleet;
#[path = "support/measure.rs"]
mod measure;
use fleet::{build, certificate_body, H, SEGS};
use measure::process_cpu_seconds;

/// Monomial (power-basis) coefficients of Bernstein coefficients `b` in the
/// segment parameter, for Horner evaluation (sampler only, f64).
fn monomial(b: &[f64]) -> Vec<f64> {
    let d = b.len() - 1;
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    };
    (0..=d)
        .map(|j| {
            let mut s = 0.0;
            for (i, &bi) in b.iter().enumerate().take(j + 1) {
                let sign = if (j - i) % 2 == 0 { 1.0 } else { -1.0 };
                s += sign * binom(j, i) * bi;
            }
            binom(d, j) * s
        })
        .collect()
}

/// A tube prepared for fast f64 sampling: per segment, the start time, the
/// inverse length and the monomial coefficients of every bound.
struct FastTube {
    segs: Vec<FastSegment>,
}

/// `(t0, t1, 1/(t1 − t0), per dimension [lower, upper] monomial coefficients)`.
type FastSegment = (f64, f64, f64, Vec<[Vec<f64>; 2]>);

impl FastTube {
    fn new(t: &Tube) -> FastTube {
        FastTube {
            segs: t
                .segments()
                .iter()
                .map(|s| {
                    let dims = (0..s.dim())
                        .map(|k| [monomial(s.lower_coeffs(k)), monomial(s.upper_coeffs(k))])
                        .collect();
                    (s.t0(), s.t1(), 1.0 / (s.t1() - s.t0()), dims)
                })
                .collect(),
        }
    }

    /// Box at `t`; `cursor` is the segment of the previous (earlier) call.
    #[inline]
    fn eval(&self, t: f64, cursor: &mut usize, lo: &mut [f64; 3], hi: &mut [f64; 3]) {
        while *cursor + 1 < self.segs.len() && self.segs[*cursor].1 <= t {
            *cursor += 1;
        }
        let (t0, _, inv, dims) = &self.segs[*cursor];
        let tau = ((t - t0) * inv).clamp(0.0, 1.0);
        for (k, [l, h]) in dims.iter().enumerate() {
            lo[k] = l.iter().rev().fold(0.0, |acc, &c| acc * tau + c);
            hi[k] = h.iter().rev().fold(0.0, |acc, &c| acc * tau + c);
        }
    }
}

/// 1 ms sampling baseline over `[0, t_end]`, instants split over the rayon
/// pool in contiguous chunks: per instant every box in f64 (Horner, segment
/// cursors), insertion sort on the best axis from the previous instant's
/// order (nearly sorted: linear), sweep-and-prune. Returns the colliding
/// pairs seen.
fn sample(tubes: &[&Tube], dt: f64, t_end: f64) -> Vec<(usize, usize)> {
    let fast: Vec<FastTube> = tubes.iter().map(|t| FastTube::new(t)).collect();
    let n = tubes.len();
    let steps = (t_end / dt).round() as usize + 1;
    let chunks = rayon::current_num_threads() * 8;
    let per = steps.div_ceil(chunks);
    let mut hits: Vec<(usize, usize)> = (0..chunks)
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut lo = vec![[0.0f64; 3]; n];
            let mut hi = vec![[0.0f64; 3]; n];
            let mut cursor = vec![0usize; n];
            let mut order: Vec<usize> = (0..n).collect();
            let mut hits = Vec::new();
            let mut axis = 0;
            for (step, k) in (c * per..((c + 1) * per).min(steps)).enumerate() {
                let t = k as f64 * dt;
                for i in 0..n {
                    fast[i].eval(t, &mut cursor[i], &mut lo[i], &mut hi[i]);
                }
                if step % 1000 == 0 {
                    // re-choose the sweep axis: least total extent per spread
                    let mut best = f64::INFINITY;
                    for d in 0..3 {
                        let (mut a, mut b, mut e) = (f64::INFINITY, f64::NEG_INFINITY, 0.0);
                        for i in 0..n {
                            a = a.min(lo[i][d]);
                            b = b.max(hi[i][d]);
                            e += hi[i][d] - lo[i][d];
                        }
                        if e / (b - a) < best {
                            best = e / (b - a);
                            axis = d;
                        }
                    }
                }
                // insertion sort: the order changes little between instants
                for i in 1..n {
                    let mut j = i;
                    while j > 0 && lo[order[j - 1]][axis] > lo[order[j]][axis] {
                        order.swap(j - 1, j);
                        j -= 1;
                    }
                }
                for (ai, &a) in order.iter().enumerate() {
                    for &b in &order[ai + 1..] {
                        if lo[b][axis] > hi[a][axis] {
                            break;
                        }
                        if (0..3).all(|d| lo[a][d] <= hi[b][d] && lo[b][d] <= hi[a][d]) {
                            hits.push((a.min(b), a.max(b)));
                        }
                    }
                }
            }
            hits.sort_unstable();
            hits.dedup();
            hits
        })
        .collect();
    hits.sort_unstable();
    hits.dedup();
    hits
}

fn main() {
    let ns: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ns = if ns.is_empty() {
        vec![1000, 10_000]
    } else {
        ns
    };
    let env_f = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<f64>().ok());
    let max_piece = env_f("CHECK_BENCH_MAX_PIECE").unwrap_or(bulk::DEFAULT_MAX_PIECE);
    println!(
        "check benchmark: 3-D formation fleets, horizon {H} s, {SEGS} degree-5 segments per tube, 5 planted collisions (3 of ~0.27 ms); sweep pieces <= {max_piece} s; rayon threads: {}",
        rayon::current_num_threads()
    );
    let settings = Settings::default();
    for n in ns {
        let b = build(n, 42 + n as u64);
        if let Some(dir) = std::env::var_os("CHECK_BENCH_WRITE") {
            // the scenario and plan as files, for timing `tubecert check`
            // and `certify` themselves
            let dir = std::path::PathBuf::from(dir);
            std::fs::create_dir_all(&dir).expect("create CHECK_BENCH_WRITE");
            let sc = dir.join(format!("fleet-{n}.{}", b.ext));
            let pl = dir.join(format!("fleet-{n}.plan.json"));
            std::fs::write(&sc, &b.text).expect("write scenario");
            b.plan.save(&pl).expect("write plan");
            println!("wrote {} and {}", sc.display(), pl.display());
            if std::env::var_os("CHECK_BENCH_WRITE_ONLY").is_some() {
                continue;
            }
        }
        let t = Instant::now();
        let cpu0 = process_cpu_seconds();
        let report = check::check_with_pieces(&b.scenario, &b.plan, &settings, max_piece)
            .expect("plan matches");
        let json =
            tubecert::cli::check::to_json(&report, &b.scenario.name, "0".repeat(64).as_str());
        let text = serde_json::to_string_pretty(&json).expect("json");
        let path = std::env::temp_dir().join(format!("check_bench_{n}.json"));
        std::fs::write(&path, &text).expect("write report");
        let check_s = t.elapsed().as_secs_f64();
        let check_cpu = process_cpu_seconds() - cpu0;
        let (mut cert, mut refu, mut inc) = (0, 0, 0);
        for r in report
            .results
            .iter()
            .filter(|r| r.obligation.id.starts_with("pair"))
        {
            match r.verdict {
                Verdict::Certified(_) => cert += 1,
                Verdict::Refuted(_) => refu += 1,
                Verdict::Inconclusive(_) => inc += 1,
            }
        }
        let refuted = |p: &str, q: &str| {
            let id = format!("pair/{p}/{q}");
            report
                .results
                .iter()
                .any(|r| r.obligation.id == id && matches!(r.verdict, Verdict::Refuted(_)))
        };
        let found = b.planted.iter().filter(|(p, q, _)| refuted(p, q)).count();
        println!(
            "N = {n} agents (10 of them planted): check + JSON report {check_s:.3} s ({check_cpu:.2} CPU-s); report {:.2} MB; {} obligations; {} pairs: {} in bulk, {} candidates; {} slabs; work {} units, at most {} in one obligation (budget {}); pair records certified {cert}, refuted {refu}, inconclusive {inc}; planted collisions refuted {found}/{}",
            text.len() as f64 / 1e6,
            report.results.len(),
            report.stats.pairs,
            report.stats.pairs - report.stats.narrow_pairs,
            report.stats.narrow_pairs,
            report.stats.slabs,
            report.stats.work,
            report.results.iter().map(|r| r.work).max().unwrap_or(0),
            report.settings.max_work,
            b.planted.len(),
        );
        drop(text);
        if std::env::var_os("CHECK_BENCH_NO_SAMPLER").is_none() {
            let tubes: Vec<&Tube> = b
                .scenario
                .agents
                .iter()
                .map(|a| b.plan.tube(&a.name).expect("tube"))
                .collect();
            let t_end = env_f("CHECK_BENCH_SAMPLE_SECONDS").unwrap_or(H).min(H);
            let t = Instant::now();
            let cpu0 = process_cpu_seconds();
            let hits = sample(&tubes, 1e-3, t_end);
            let sample_s = t.elapsed().as_secs_f64() * (H / t_end);
            let sample_cpu = (process_cpu_seconds() - cpu0) * (H / t_end);
            // the planted pairs sampled on their own over the whole horizon
            let missed: Vec<String> = b
                .planted
                .iter()
                .filter(|(p, q, _)| {
                    let pair = [b.plan.tube(p).expect("tube"), b.plan.tube(q).expect("tube")];
                    sample(&pair, 1e-3, H).is_empty()
                })
                .map(|(p, q, short)| format!("{p}/{q}{}", if *short { " (<1 ms)" } else { "" }))
                .collect();
            println!(
                "        1 ms sampler: {sample_s:.3} s ({sample_cpu:.2} CPU-s){}; {} colliding pairs seen; planted collisions missed (planted pairs sampled over the whole horizon): {}/{} {missed:?}; ratio check/sampler = {:.3} wall, {:.3} CPU",
                if t_end < H { format!(" (extrapolated x{} from the first {t_end} s)", H / t_end) } else { String::new() },
                hits.len(),
                missed.len(),
                b.planted.len(),
                check_s / sample_s,
                check_cpu / sample_cpu,
            );
        }
        if std::env::var_os("CHECK_BENCH_NO_CERT").is_none() {
            let key = ed25519_dalek::SigningKey::from_bytes(&[42; 32]);
            let t = Instant::now();
            let body = certificate_body(&b.scenario, &b.plan, &settings, &report);
            let build_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let signed = tubecert::cert::sign(&body, &key).expect("signs");
            let sign_s = t.elapsed().as_secs_f64();
            let text = tubecert::cert::sign::to_file_text(&signed);
            if let Some(path) = std::env::var_os("CHECK_BENCH_CERT_OUT") {
                // For measuring `tubecert verify` itself (peak memory with
                // `/usr/bin/time -v`); the public key is the bench's fixed
                // test key.
                std::fs::write(&path, &text).expect("write certificate");
                let pem = tubecert::cert::keys::public_key_pem(&key.verifying_key());
                let mut pub_path = std::path::PathBuf::from(&path);
                pub_path.set_extension("pub.pem");
                std::fs::write(&pub_path, pem).expect("write public key");
                println!(
                    "        certificate written (public key {})",
                    pub_path.display()
                );
            }
            let t = Instant::now();
            let cpu0 = process_cpu_seconds();
            let v = verify_text(&text, &[key.verifying_key()], &TrustedWitnessChecker);
            let verify_s = t.elapsed().as_secs_f64();
            let verify_cpu = process_cpu_seconds() - cpu0;
            println!(
                "        certificate: {:.2} MB, {} records; build {build_s:.3} s, sign {sign_s:.3} s, verify (trusted witness re-check) {verify_s:.3} s ({verify_cpu:.2} CPU-s): {}",
                text.len() as f64 / 1e6,
                body.obligations.len(),
                match v {
                    Ok(_) => "accepted".to_string(),
                    Err(e) => format!("REJECTED: {e}"),
                }
            );
        }
    }
}
