//! Planning benchmark (issue 25): today's default method (a `tubecert`
//! binary built from the baseline commit, run as a subprocess) against this
//! build's `tubecert plan`, on the same instances in the same run.
//!
//! Every instance is a scenario file written by this build's generator
//! (`tubecert::synth::gen`; the layouts the baseline also has write the same
//! bytes), planned by each binary with a wall-time cap (`plan SCENARIO -o
//! PLAN --quiet --time-limit CAP`, killed only past 1.2 CAP + 5 s), then
//! checked by this build's `tubecert check --format
//! json`: **resolved** means `check` exited 0 (certified). The quality
//! figures are those `check` reports (`quality`, docs/formats.md §6): the
//! sum of arrival times (SoA), the makespan, and SoA over the sum of the
//! lower bounds (max-norm centre distance over the wall-speed limit).
//!
//! Per setting and method: resolved / tried, the median and worst wall time
//! of `plan` (a capped instance counts with the cap), and over the resolved
//! instances the mean SoA, the mean makespan, the mean and worst SoA/LB.
//!
//! ```text
//! cargo run --release --example plan_bench -- \
//!     [--baseline PATH] [--new PATH] [--settings a,b,...] [--seeds N] \
//!     [--cap SECONDS] [--no-limit] [--seed-list 0,7,13] [--keep DIR] \
//!     [--methods new,baseline] [--new-args "ARGS"] [--verbose]
//! ```
//!
//! `--no-limit` runs `plan` without `--time-limit` and kills it at the cap
//! (status `killed`, counted with the cap): the wall time of a user who
//! gives no limit. `--seed-list` runs the listed seeds instead of 1, 2, …;
//! `--keep DIR` keeps the plans there (to `cmp` two binaries' plans).
//!
//! `--baseline` defaults to `$TUBECERT_BASELINE`, else
//! `/work/wt/baseline/tubecert-0e62c1e`; `--new` to this build's
//! `target/release/tubecert`. `--settings` picks settings by name or by a
//! prefix that ends where a name has a `-` (`g2`, `circle`, `door`, `room`,
//! `tight`, `mixed`, `paper`; default all: `g2-10` picks only `g2-10`);
//! `--seeds N` caps the seeds of every setting. The settings:
//!
//! | name | instances |
//! |---|---|
//! | `g2-10`, `g2-20` | `gen` 2-D, 5 obstacles, 20 seeds |
//! | `g2-50` | 10 seeds; `g2-100`, `g2-200`: 3 seeds |
//! | `fleet-g2-500`, `fleet-g2-1000` | `gen` 2-D, 5 obstacles, 1 seed (issue 26; run only when named) |
//! | `g3-50` | `gen` 3-D, 5 obstacles, 10 seeds |
//! | `circle-16`, `circle-32`, `circle-64` | antipodal circles |
//! | `door-10`, `door-20` | doorway swaps through a 1 m gap (20 agents: deadline 32 s) |
//! | `room-20`, `room-50`, `room-65` | r = 0.25 m, 10 m room, 5 boxes, 3 seeds |
//! | `tight-circle-16-1.3`, `tight-circle-16-1.15`, `tight-g2-20-1.3`, `tight-g2-20-1.15` | deadlines 1.3 and 1.15 × the straight-line time (5 seeds for `gen`) |
//! | `mixed-g2-20`, `mixed-circle-16` | mixed radii (r to 3r) and speeds (0.5 to 1.5 × the input bound), 5 seeds for `gen` |
//! | `paper-*` | the shipped scenarios (planning time: best of 3) |

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use tubecert::synth::gen::{self, shapes, Deadlines, GenParams};

/// One setting: its name, number of seeds, and how an instance is made.
struct Setting {
    name: &'static str,
    seeds: u64,
    make: Make,
}

/// How a setting's instance is made from its seed.
type Make = fn(u64) -> Result<String, String>;

fn text(r: Result<(String, tubecert::Scenario), gen::GenError>) -> Result<String, String> {
    r.map(|x| x.0).map_err(|e| e.to_string())
}

fn random(n: usize, dim: usize, seed: u64) -> Result<String, String> {
    text(gen::generate(&GenParams::new(n, dim, 5, seed)))
}

/// `gen` 2-D with 20 agents and 5 obstacles, with these deadlines and radii.
fn tuned(seed: u64, deadlines: Deadlines, mixed: bool) -> Result<String, String> {
    text(gen::generate(&GenParams {
        deadlines,
        mixed,
        ..GenParams::new(20, 2, 5, seed)
    }))
}

fn circle(n: usize, deadlines: Deadlines, mixed: bool) -> Result<String, String> {
    text(gen::circle(&GenParams {
        deadlines,
        mixed,
        ..GenParams::new(n, 2, 0, 0)
    }))
}

fn room(n: usize, seed: u64) -> Result<String, String> {
    text(shapes::room(
        &GenParams {
            radius: 0.25,
            ..GenParams::new(n, 2, 5, seed)
        },
        10.0,
    ))
}

fn shipped(name: &str) -> Result<String, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    std::fs::read_to_string(path).map_err(|e| e.to_string())
}

fn settings() -> Vec<Setting> {
    let table: [(&'static str, u64, Make); 26] = [
        ("g2-10", 20, |s| random(10, 2, s)),
        ("g2-20", 20, |s| random(20, 2, s)),
        ("g2-50", 10, |s| random(50, 2, s)),
        ("g2-100", 3, |s| random(100, 2, s)),
        ("g2-200", 3, |s| random(200, 2, s)),
        ("fleet-g2-500", 1, |s| random(500, 2, s)),
        ("fleet-g2-1000", 1, |s| random(1000, 2, s)),
        ("g3-50", 10, |s| random(50, 3, s)),
        ("circle-16", 1, |_| circle(16, Deadlines::Generous, false)),
        ("circle-32", 1, |_| circle(32, Deadlines::Generous, false)),
        ("circle-64", 1, |_| circle(64, Deadlines::Generous, false)),
        ("door-10", 1, |_| {
            text(shapes::doorway(&GenParams::new(10, 2, 0, 0), 1.0))
        }),
        ("door-20", 1, |_| {
            text(shapes::doorway(
                &GenParams {
                    deadlines: Deadlines::Fixed(32.0),
                    ..GenParams::new(20, 2, 0, 0)
                },
                1.0,
            ))
        }),
        ("room-20", 3, |s| room(20, s)),
        ("room-50", 3, |s| room(50, s)),
        ("room-65", 3, |s| room(65, s)),
        ("tight-circle-16-1.3", 1, |_| {
            circle(16, Deadlines::Factor(1.3), false)
        }),
        ("tight-circle-16-1.15", 1, |_| {
            circle(16, Deadlines::Factor(1.15), false)
        }),
        ("tight-g2-20-1.3", 5, |s| {
            tuned(s, Deadlines::Factor(1.3), false)
        }),
        ("tight-g2-20-1.15", 5, |s| {
            tuned(s, Deadlines::Factor(1.15), false)
        }),
        ("mixed-g2-20", 5, |s| tuned(s, Deadlines::Generous, true)),
        ("mixed-circle-16", 1, |_| {
            circle(16, Deadlines::Generous, true)
        }),
        ("paper-robots-2d", 1, |_| shipped("paper-robots-2d")),
        ("paper-drones-3d", 1, |_| shipped("paper-drones-3d")),
        ("paper-example1", 1, |_| shipped("example1-four-agents")),
        ("paper-head-on-swap", 1, |_| shipped("head-on-swap")),
    ];
    table
        .into_iter()
        .map(|(name, seeds, make)| Setting { name, seeds, make })
        .collect()
}

/// What one plan-and-check gave.
struct Run {
    status: String,
    secs: f64,
    soa: Option<f64>,
    makespan: Option<f64>,
    ratio: Option<f64>,
}

/// Runs `cmd` with a wall-time cap; `(exit code or None if capped, wall
/// seconds, stdout)`.
fn capped(mut cmd: Command, cap: f64) -> (Option<i32>, f64, String) {
    let clock = Instant::now();
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let mut out = child.stdout.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut out, &mut s);
        s
    });
    loop {
        match child.try_wait() {
            Ok(Some(status)) => {
                let secs = clock.elapsed().as_secs_f64();
                return (status.code(), secs, reader.join().unwrap_or_default());
            }
            Ok(None) if clock.elapsed().as_secs_f64() > cap => {
                let _ = child.kill();
                let _ = child.wait();
                return (None, cap, String::new());
            }
            _ => std::thread::sleep(Duration::from_millis(10)),
        }
    }
}

/// How `plan` is bounded: `plan --time-limit CAP` (killed only past
/// 1.2 CAP + 5 s), or no limit and killed at CAP (`--no-limit`).
#[derive(Clone, Copy)]
enum Bound {
    Limit(f64),
    Kill(f64),
}

fn plan_and_check(
    bin: &Path,
    checker: &Path,
    extra: &[String],
    scenario: &Path,
    plan: &Path,
    bound: Bound,
) -> Run {
    let _ = std::fs::remove_file(plan);
    let mut cmd = Command::new(bin);
    cmd.arg("plan")
        .arg(scenario)
        .arg("-o")
        .arg(plan)
        .arg("--quiet");
    let kill = match bound {
        Bound::Limit(cap) => {
            cmd.arg("--time-limit").arg(format!("{cap}"));
            // `plan` stops itself within the limit (+10 %) and writes its
            // best plan; the kill is only a backstop.
            1.2 * cap + 5.0
        }
        Bound::Kill(cap) => cap,
    };
    cmd.args(extra);
    let (code, secs, _) = capped(cmd, kill);
    let failed = |status: &str| Run {
        status: status.to_string(),
        secs,
        soa: None,
        makespan: None,
        ratio: None,
    };
    match code {
        None if matches!(bound, Bound::Kill(_)) => return failed("killed"),
        None => return failed("capped"),
        Some(0) => {}
        Some(c) if !plan.exists() => return failed(&format!("plan-exit-{c}")),
        Some(_) => {}
    }
    let mut cmd = Command::new(checker);
    cmd.arg("check")
        .arg(scenario)
        .arg(plan)
        .args(["--format", "json"]);
    let (ccode, _, out) = capped(cmd, 600.0);
    let doc: serde_json::Value = serde_json::from_str(&out).unwrap_or_default();
    let q = &doc["quality"];
    let status = match (code, ccode) {
        (Some(0), Some(0)) => "certified".to_string(),
        (Some(c), Some(0)) => format!("plan-exit-{c}"),
        (_, Some(c)) => format!("check-exit-{c}"),
        (_, None) => "check-capped".to_string(),
    };
    Run {
        status,
        secs,
        soa: q["sum_of_arrivals"].as_f64(),
        makespan: q["makespan"].as_f64(),
        ratio: q["soa_over_lb"].as_f64(),
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The benchmark's arguments (see the module documentation).
#[derive(clap::Parser)]
#[command(
    about = "Planning benchmark: a baseline tubecert binary against this build's, same instances, same run"
)]
struct Args {
    /// The baseline binary [default: $TUBECERT_BASELINE, else /work/wt/baseline/tubecert-0e62c1e].
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// The new binary [default: this build's target/release/tubecert].
    #[arg(long)]
    new: Option<PathBuf>,
    /// Settings by name or by a prefix ending at a `-`, comma-separated [default: all but fleet-*].
    #[arg(long, value_delimiter = ',')]
    settings: Vec<String>,
    /// At most this many seeds per setting.
    #[arg(long, default_value_t = u64::MAX, hide_default_value = true)]
    seeds: u64,
    /// Wall-time limit per plan, passed as `plan --time-limit` (s).
    #[arg(long, default_value_t = 120.0)]
    cap: f64,
    /// Run `plan` without `--time-limit`, killed at the cap (status
    /// `killed`, counted with the cap): the wall time a user waits without
    /// a limit.
    #[arg(long)]
    no_limit: bool,
    /// These seeds of every setting instead of 1, 2, ... (comma-separated;
    /// settings of one instance ignore them).
    #[arg(long, value_delimiter = ',')]
    seed_list: Vec<u64>,
    /// Keep every plan in this directory (`SETTING-SEED-METHOD.plan.json`),
    /// e.g. to compare two binaries' plans byte for byte.
    #[arg(long)]
    keep: Option<PathBuf>,
    /// Which binaries run, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "baseline,new")]
    methods: Vec<String>,
    /// Extra arguments for the new binary's `plan`, space-separated.
    #[arg(long, default_value = "")]
    new_args: String,
    /// One line per instance.
    #[arg(long)]
    verbose: bool,
}

/// Whether `--settings` entry `o` picks the setting `name`: its whole name,
/// or a family prefix ending where the name has a `-` (`g2` picks `g2-10`
/// and `g2-100`, `g2-10` only `g2-10`).
fn picks(name: &str, o: &str) -> bool {
    name.strip_prefix(o)
        .is_some_and(|rest| rest.is_empty() || rest.starts_with('-'))
}

fn main() {
    let args = <Args as clap::Parser>::parse();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let baseline = args.baseline.unwrap_or_else(|| {
        PathBuf::from(
            std::env::var("TUBECERT_BASELINE")
                .unwrap_or_else(|_| "/work/wt/baseline/tubecert-0e62c1e".into()),
        )
    });
    let new = args
        .new
        .unwrap_or_else(|| root.join("target/release/tubecert"));
    let only = args.settings;
    let max_seeds = args.seeds;
    let cap = args.cap;
    let methods = args.methods;
    let new_args: Vec<String> = args.new_args.split_whitespace().map(String::from).collect();
    let verbose = args.verbose;
    let bound = if args.no_limit {
        Bound::Kill(cap)
    } else {
        Bound::Limit(cap)
    };
    let dir = std::env::temp_dir().join(format!("tubecert-plan-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let kept = args.keep.clone().unwrap_or_else(|| dir.clone());
    std::fs::create_dir_all(&kept).expect("the --keep directory");
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "plan benchmark: baseline {} vs new {} {}; {} {cap} s; load {}",
        baseline.display(),
        new.display(),
        new_args.join(" "),
        if args.no_limit {
            "no time limit, killed at"
        } else {
            "cap (--time-limit)"
        },
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "{:<22} {:<9} {:>8} {:>8} {:>8} {:>9} {:>8} {:>8} {:>8}",
        "setting", "method", "resolved", "med s", "worst s", "SoA s", "mkspan", "SoA/LB", "worst"
    );
    for s in settings() {
        let fleet = only.is_empty() && s.name.starts_with("fleet-");
        if fleet || !only.is_empty() && !only.iter().any(|o| picks(s.name, o)) {
            continue;
        }
        let seeds = s.seeds.min(max_seeds);
        let paper = s.name.starts_with("paper-");
        let mut files = Vec::new();
        let list: Vec<u64> = if args.seed_list.is_empty() || s.seeds == 1 {
            (1..=seeds).collect()
        } else {
            args.seed_list.clone()
        };
        for seed in list {
            match (s.make)(seed) {
                Ok(t) => {
                    let f = dir.join(format!("{}-{seed}.toml", s.name));
                    std::fs::write(&f, t).expect("write scenario");
                    files.push((seed, f));
                }
                Err(e) => println!("  {} seed {seed}: not generated: {e}", s.name),
            }
        }
        for m in &methods {
            let (bin, extra): (&Path, &[String]) = match m.as_str() {
                "baseline" => (&baseline, &[]),
                _ => (&new, &new_args),
            };
            let mut times = Vec::new();
            let (mut soa, mut span, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
            let mut ok = 0;
            let mut notes = Vec::new();
            for (seed, f) in &files {
                let plan = kept.join(format!("{}-{seed}-{m}.plan.json", s.name));
                let reps = if paper { 3 } else { 1 };
                let mut best: Option<Run> = None;
                for _ in 0..reps {
                    let r = plan_and_check(bin, &new, extra, f, &plan, bound);
                    if best.as_ref().is_none_or(|b| r.secs < b.secs) {
                        best = Some(r);
                    }
                }
                let r = best.expect("one run");
                if verbose {
                    println!(
                        "    {} seed {seed} {m}: {} {:.2} s SoA {:?} SoA/LB {:?}",
                        s.name, r.status, r.secs, r.soa, r.ratio
                    );
                }
                times.push(r.secs);
                if r.status == "certified" {
                    ok += 1;
                    soa.extend(r.soa);
                    span.extend(r.makespan);
                    ratio.extend(r.ratio);
                } else {
                    notes.push(format!("seed {seed}: {}", r.status));
                }
            }
            let worst_t = times.iter().copied().fold(0.0, f64::max);
            let worst_r = ratio.iter().copied().fold(f64::NAN, f64::max);
            println!(
                "{:<22} {:<9} {:>8} {:>8.2} {:>8.2} {:>9.1} {:>8.1} {:>8.3} {:>8.3}",
                s.name,
                m,
                format!("{ok}/{}", files.len()),
                median(&mut times),
                worst_t,
                mean(&soa),
                mean(&span),
                mean(&ratio),
                worst_r
            );
            if !notes.is_empty() {
                println!("      {}", notes.join(", "));
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
