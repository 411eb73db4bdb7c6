//! Negotiation benchmark (issue 14): each setting's scenarios planned with
//! the methods asked for (default: the `prioritized` default and the paper's
//! Algorithm 1 as the baseline, on the same seeds in the same run), each
//! instance in a child process with a wall-time cap. A plan counts as
//! resolved only when negotiation resolved AND the trusted checker
//! (`check::check`, the library behind `tubecert check`) certifies every
//! obligation (exit-0 equivalent).
//!
//! Per setting and method: resolved / tried, median and worst wall time of
//! `plan` (synthesis + negotiation; a capped instance counts with the cap),
//! the median CPU time of `plan` (user + system, all threads; the machine is
//! shared, so wall time depends on the load),
//! and over the resolved instances the mean sum of arrival times and the mean
//! makespan (arrival = start of the trailing run of segments whose
//! coefficient hull lies in the target; an upper bound).
//!
//! ```text
//! cargo run --release --example negotiate_bench -- \
//!     [--settings g2-10,g2-20,g2-50,g2-100,g2-200,g3-20,g3-50,circle-8,circle-16,circle-32,shipped] \
//!     [--methods prioritized,paper] [--seeds N] [--cap SECONDS] \
//!     [--baseline-cap SECONDS] [--repeat R] [--verbose]
//! ```
//!
//! `--cap` (default 120 s) stops an instance that runs longer (it counts as
//! unresolved, with the cap as its time); `--baseline-cap` (default 60 s) is
//! the cap of the paper's method, which can run for minutes on large teams.
//! `--seeds N` caps the number of seeds of every setting (the issue's counts
//! otherwise: 20, 20, 10, 3, 3, 10, 10); `--repeat R` plans the shipped
//! scenarios R times and keeps the best time.

#[path = "support/args.rs"]
mod args;
#[path = "support/measure.rs"]
mod measure;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use tubecert::check;
use tubecert::negotiate::{self, Method};
use tubecert::pipeline;
use tubecert::plan::{NegotiationStatus, Plan};
use tubecert::scenario::{self, Scenario};
use tubecert::synth::{self, gen};

const SHIPPED: [&str; 5] = [
    "paper-robots-2d",
    "paper-drones-3d",
    "example1-four-agents",
    "head-on-swap",
    "stalemate-corridor",
];

fn method(name: &str) -> Option<Method> {
    match name {
        "prioritized" => Some(Method::Prioritized),
        "degree" => Some(Method::Degree),
        "paper" => Some(Method::Paper),
        _ => None,
    }
}

/// The scenario of one instance: setting name and seed.
fn instance(setting: &str, seed: u64) -> Result<Scenario, String> {
    if let Some(n) = setting.strip_prefix("circle-") {
        let n: usize = n.parse().map_err(|_| format!("bad setting {setting}"))?;
        return gen::circle(&gen::GenParams::new(n, 2, 0, 0))
            .map(|x| x.1)
            .map_err(|e| e.to_string());
    }
    if let Some(name) = setting.strip_prefix("shipped:") {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
        return scenario::load(&path).map_err(|e| format!("{e:?}"));
    }
    let (dim, n) = match setting.split_once('-') {
        Some(("g2", n)) => (2, n),
        Some(("g3", n)) => (3, n),
        _ => return Err(format!("unknown setting {setting}")),
    };
    let n: usize = n.parse().map_err(|_| format!("bad setting {setting}"))?;
    gen::generate(&gen::GenParams::new(n, dim, 5, seed))
        .map(|x| x.1)
        .map_err(|e| e.to_string())
}

fn seeds_of(setting: &str) -> u64 {
    match setting {
        "g2-10" | "g2-20" => 20,
        "g2-50" | "g3-20" | "g3-50" => 10,
        "g2-100" | "g2-200" => 3,
        _ => 1,
    }
}

/// Arrival times of a plan's tubes (see the module doc).
fn arrivals(s: &Scenario, p: &Plan) -> Vec<f64> {
    p.tubes
        .iter()
        .zip(&s.agents)
        .map(|(t, a)| {
            let mut arrival = t.horizon();
            for seg in t.segments().iter().rev() {
                let inside = (0..seg.dim()).all(|k| {
                    seg.lower_coeffs(k).iter().all(|&x| x >= a.target.lo[k])
                        && seg.upper_coeffs(k).iter().all(|&x| x <= a.target.hi[k])
                });
                if !inside {
                    break;
                }
                arrival = seg.t0();
            }
            arrival
        })
        .collect()
}

/// CPU seconds of this process so far (user + system, from /proc; 0 where
/// there is none).
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // Fields after the command name in parentheses; utime and stime are the
    // 14th and 15th fields, in clock ticks (100 per second on Linux).
    let rest = stat.rsplit_once(')').map(|x| x.1).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}

/// Child mode: plan and check one instance, print one result line.
fn child(setting: &str, seed: u64, m: Method) {
    let s = match instance(setting, seed) {
        Ok(s) => s,
        Err(e) => {
            println!("RESULT error 0 0 0 {e}");
            return;
        }
    };
    let clock = Instant::now();
    let settings = negotiate::Settings {
        method: m,
        ..negotiate::Settings::default()
    };
    let cpu0 = cpu_seconds();
    let p = pipeline::plan_scenario(&s, &synth::Settings::default(), &settings);
    let secs = clock.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - cpu0;
    let p = match p {
        Ok(p) => p,
        Err(e) => {
            println!("RESULT synthfail {secs} 0 0 {e}");
            return;
        }
    };
    let log = p.negotiation.as_ref().expect("negotiation ran");
    if log.status != NegotiationStatus::Resolved {
        let why = log
            .failure
            .as_ref()
            .map(|f| f.cause.chars().take(100).collect::<String>())
            .unwrap_or_default();
        println!("RESULT unresolved {secs} 0 0 {why}");
        return;
    }
    let certified = match check::check(&s, &p, &check::Settings::default()) {
        Ok(r) => r.overall() == check::Overall::Certified,
        Err(_) => false,
    };
    let arr = arrivals(&s, &p);
    let sum: f64 = arr.iter().sum();
    let makespan = arr.iter().copied().fold(0.0, f64::max);
    let status = if certified { "certified" } else { "refuted" };
    println!("RESULT {status} {secs} {sum} {makespan} cpu={cpu:.2}");
}

struct Outcome {
    status: String,
    secs: f64,
    sum: f64,
    makespan: f64,
    note: String,
}

fn run_child(setting: &str, seed: u64, m: &str, cap: f64) -> Outcome {
    let exe = std::env::current_exe().expect("own path");
    let mut c = Command::new(exe)
        .args(["--child", setting, &seed.to_string(), m])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the child");
    let clock = Instant::now();
    loop {
        match c.try_wait() {
            Ok(Some(_)) => break,
            Ok(None) if clock.elapsed().as_secs_f64() > cap => {
                let _ = c.kill();
                let _ = c.wait();
                return Outcome {
                    status: "capped".into(),
                    secs: cap,
                    sum: 0.0,
                    makespan: 0.0,
                    note: format!("stopped at the {cap} s cap"),
                };
            }
            _ => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    let out = c.wait_with_output().expect("child output");
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("RESULT "))
        .unwrap_or("RESULT crashed 0 0 0 no result line");
    let f: Vec<&str> = line.splitn(6, ' ').collect();
    let num = |i: usize| f.get(i).and_then(|x| x.parse().ok()).unwrap_or(0.0);
    Outcome {
        status: f.get(1).unwrap_or(&"crashed").to_string(),
        secs: num(2),
        sum: num(3),
        makespan: num(4),
        note: f.get(5).unwrap_or(&"").to_string(),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if args.get(1).map(String::as_str) == Some("--child") {
        let m = method(&args[4]).expect("method");
        child(&args[2], args[3].parse().expect("seed"), m);
        return;
    }
    let mut settings: Vec<String> =
        "g2-10,g2-20,g2-50,g2-100,g2-200,g3-20,g3-50,circle-8,circle-16,circle-32,shipped"
            .split(',')
            .map(String::from)
            .collect();
    let mut methods: Vec<String> = vec!["prioritized".into(), "paper".into()];
    let mut max_seeds = u64::MAX;
    let mut cap = 120.0;
    let mut baseline_cap = 60.0;
    let mut repeat = 1;
    let mut verbose = false;
    for (flag, val) in args::flags(&args[1..], &["--verbose"]) {
        match flag.as_str() {
            "--settings" => settings = args::list(&val),
            "--methods" => methods = args::list(&val),
            "--seeds" => max_seeds = val.parse().expect("--seeds N"),
            "--cap" => cap = val.parse().expect("--cap SECONDS"),
            "--baseline-cap" => baseline_cap = val.parse().expect("--baseline-cap SECONDS"),
            "--repeat" => repeat = val.parse().expect("--repeat R"),
            "--verbose" => verbose = true,
            other => panic!("unknown argument {other}"),
        }
    }
    for m in &methods {
        assert!(method(m).is_some(), "unknown method {m}");
    }
    let expanded: Vec<String> = settings
        .iter()
        .flat_map(|s| {
            if s == "shipped" {
                SHIPPED.iter().map(|n| format!("shipped:{n}")).collect()
            } else {
                vec![s.clone()]
            }
        })
        .collect();
    println!(
        "negotiation benchmark: methods {}, cap {cap} s per instance ({baseline_cap} s for paper), {} threads",
        methods.join(","),
        rayon::current_num_threads()
    );
    println!(
        "{:<32} {:<12} {:>9} {:>9} {:>9} {:>9} {:>11} {:>9}",
        "setting", "method", "resolved", "median s", "worst s", "cpu med", "sum arr s", "makespan"
    );
    for setting in &expanded {
        let seeds = seeds_of(setting).min(max_seeds);
        for m in &methods {
            let (mut ok, mut times, mut sums, mut spans) = (0, Vec::new(), Vec::new(), Vec::new());
            let mut cpus = Vec::new();
            let mut notes = Vec::new();
            let reps = if setting.starts_with("shipped:") {
                repeat
            } else {
                1
            };
            for seed in 1..=seeds {
                let c = if m == "paper" { baseline_cap } else { cap };
                let o = measure::best_of(reps, || run_child(setting, seed, m, c), |o| o.secs);
                if verbose {
                    println!(
                        "    {setting} seed {seed} {m}: {} {:.2} s wall {}",
                        o.status, o.secs, o.note
                    );
                }
                times.push(o.secs);
                if let Some(c) = o
                    .note
                    .strip_prefix("cpu=")
                    .and_then(|c| c.parse::<f64>().ok())
                {
                    cpus.push(c);
                }
                if o.status == "certified" {
                    ok += 1;
                    sums.push(o.sum);
                    spans.push(o.makespan);
                } else {
                    notes.push(format!("seed {seed}: {} {}", o.status, o.note));
                }
            }
            let worst = times.iter().copied().fold(0.0, f64::max);
            let mean = |v: &[f64]| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            println!(
                "{:<32} {:<12} {:>9} {:>9.2} {:>9.2} {:>9.2} {:>11.1} {:>9.1}",
                setting,
                m,
                format!("{ok}/{seeds}"),
                median(&mut times),
                worst,
                median(&mut cpus),
                mean(&sums),
                mean(&spans)
            );
            for n in notes.iter().take(3) {
                println!("      {}", n.chars().take(140).collect::<String>());
            }
        }
    }
}
