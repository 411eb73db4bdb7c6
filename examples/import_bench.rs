//! Benchmark of `tubecert import` at scale (issue 29, item 5): N agents × S
//! timestamped samples (default 1,000 × 1,000: 10⁶ linear segments) written
//! as a CSV trajectory log, imported into a plan, and checked.
//!
//! The fleet flies in formation, as in `check_bench`: every agent follows
//! the same sweep of (40, 15) m over the horizon of 100 s plus its own
//! wiggle of up to 1 m per axis (a sum of two sines) around its cell of a
//! 4 m grid, so no two tubes meet (tolerance 0.05 m, radius 0.2 m) and the
//! verdict is `certified`. Samples every `100 / (S − 1)` s, rows by time
//! (all agents at one instant, then the next), as a simulator logs them.
//!
//! Prints per stage — writing the CSV, `import` (read + convert, then
//! writing the plan), `check` (reading the plan, then checking) — the wall
//! time and the peak resident memory of the stage (VmHWM, reset before each
//! stage through /proc/self/clear_refs), the file sizes, the verdict, and
//! the load average. Stages run in this process through the library calls
//! the CLI makes (`import::trajectory::load_csv`, `import::write_json`,
//! `Plan::load_for`, `check::check`); the command lines to repeat it with
//! the binary under `/usr/bin/time -v` are printed at the end, and the
//! files are kept when `IMPORT_BENCH_KEEP=DIR` is set.
//!
//! Run: `cargo run --release --example import_bench [N] [S]`.

use std::io::Write;
use std::time::Instant;

use tubecert::check::{self, Overall, Settings};
use tubecert::import::linear::Tolerances;
use tubecert::import::trajectory::{self, Options};
use tubecert::scenario::{self, Syntax};
use tubecert::Plan;

const H: f64 = 100.0;
const CELL: f64 = 4.0;
const SWEEP: [f64; 2] = [40.0, 15.0];
const TOL: f64 = 0.05;

/// Agent `i` at time `t`.
fn position(i: usize, side: usize, t: f64) -> [f64; 2] {
    let (cx, cy) = (
        (i % side) as f64 * CELL + 3.0,
        (i / side) as f64 * CELL + 3.0,
    );
    let s = t / H;
    let phase = i as f64 * 0.618;
    let wx = 0.6 * (6.0 * s + phase).sin() + 0.4 * (17.0 * s + 2.0 * phase).sin();
    let wy = 0.6 * (5.0 * s + 3.0 * phase).cos() + 0.4 * (13.0 * s + phase).sin()
        - 0.6 * (3.0 * phase).cos();
    [cx + SWEEP[0] * s + wx, cy + SWEEP[1] * s + wy]
}

fn scenario_toml(n: usize, side: usize) -> String {
    let rows = n.div_ceil(side);
    let mut t = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"import-bench-{n}\"\ndimension = 2\nhorizon = {H:?}\n\n\
         [arena]\nlo = [0.0, 0.0]\nhi = [{:?}, {:?}]\n\n[defaults]\ndeadline = {H:?}\nradius = 0.2\n\
         disturbance = 0.0\nmin_width = 0.05\nmax_width = 0.5\n\
         dynamics = {{ model = \"single_integrator\", gain_min = 1.0, gain_max = 1.0 }}\n\
         controller = {{ gain = 1.0 }}\n\n",
        side as f64 * CELL + SWEEP[0] + 6.0,
        rows as f64 * CELL + SWEEP[1] + 6.0
    );
    let set = |p: [f64; 2]| {
        format!(
            "{{ lo = [{:?}, {:?}], hi = [{:?}, {:?}] }}",
            p[0] - 0.25,
            p[1] - 0.25,
            p[0] + 0.25,
            p[1] + 0.25
        )
    };
    for i in 0..n {
        t += &format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {}\ntarget = {}\n\n",
            set(position(i, side, 0.0)),
            set(position(i, side, H))
        );
    }
    t
}

#[path = "support/measure.rs"]
mod measure;
use measure::{peak_mb, reset_peak};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(1000);
    let samples = args.get(1).copied().unwrap_or(1000).max(2);
    let side = (n as f64).sqrt().ceil() as usize;
    let dir = match std::env::var("IMPORT_BENCH_KEEP") {
        Ok(d) => std::path::PathBuf::from(d),
        Err(_) => {
            std::env::temp_dir().join(format!("tubecert-import-bench-{}", std::process::id()))
        }
    };
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (sc_path, csv_path, plan_path) = (
        dir.join("scenario.toml"),
        dir.join("trajectories.csv"),
        dir.join("plan.json"),
    );
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "import_bench: {n} agents x {samples} samples ({} segments), threads {}, load average {}",
        n * (samples - 1),
        rayon::current_num_threads(),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );

    let text = scenario_toml(n, side);
    std::fs::write(&sc_path, &text).expect("write scenario");
    let scenario = scenario::from_str(&text, Syntax::Toml).expect("valid scenario");
    drop(text);

    reset_peak();
    let clock = Instant::now();
    {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&csv_path).expect("csv"));
        writeln!(w, "agent,t,x,y").expect("write");
        let dt = H / (samples - 1) as f64;
        for k in 0..samples {
            let t = if k + 1 == samples { H } else { k as f64 * dt };
            for i in 0..n {
                let p = position(i, side, t);
                writeln!(w, "a{i},{t},{},{}", p[0], p[1]).expect("write");
            }
        }
        w.flush().expect("flush");
    }
    let csv_bytes = std::fs::metadata(&csv_path).map_or(0, |m| m.len());
    println!(
        "write CSV:      {:7.2} s  peak {:7.1} MB  ({:.1} MB)",
        clock.elapsed().as_secs_f64(),
        peak_mb(),
        csv_bytes as f64 / 1e6
    );

    reset_peak();
    let clock = Instant::now();
    let opts = Options {
        tolerances: Tolerances {
            global: Some(TOL),
            ..Tolerances::default()
        },
        ignore_extra_columns: false,
    };
    let imported = trajectory::load_csv(&csv_path, &scenario, &opts).expect("import");
    let converted = clock.elapsed().as_secs_f64();
    let file = std::fs::File::create(&plan_path).expect("plan");
    let plan_bytes = tubecert::import::write_json(&imported.plan, std::io::BufWriter::new(file))
        .expect("write plan");
    let segments: usize = imported.plan.tubes.iter().map(|t| t.segments().len()).sum();
    let import_total = clock.elapsed().as_secs_f64();
    println!(
        "import:         {import_total:7.2} s  peak {:7.1} MB  (read + convert {converted:.2} s, write {:.2} s; {segments} segments, plan {:.1} MB, limit for {n} agents {:.1} MB)",
        peak_mb(),
        import_total - converted,
        plan_bytes as f64 / 1e6,
        tubecert::plan::max_plan_bytes(n) as f64 / 1e6
    );
    drop(imported);

    reset_peak();
    let clock = Instant::now();
    let plan = Plan::load_for(&plan_path, scenario.agents.len()).expect("read plan");
    let read = clock.elapsed().as_secs_f64();
    let report = check::check(&scenario, &plan, &Settings::default()).expect("check");
    let check_total = clock.elapsed().as_secs_f64();
    let verdict = match report.overall() {
        Overall::Certified => "certified",
        Overall::Refuted => "refuted",
        Overall::Inconclusive => "inconclusive",
    };
    println!(
        "check:          {check_total:7.2} s  peak {:7.1} MB  (read plan {read:.2} s, check {:.2} s; {} obligations, {} candidate pairs, {} slabs: {verdict})",
        peak_mb(),
        check_total - read,
        report.results.len(),
        report.stats.narrow_pairs,
        report.stats.slabs
    );
    println!("import + check: {:7.2} s", import_total + check_total);
    println!(
        "with the binary: /usr/bin/time -v tubecert import {} --scenario {} --tolerance {TOL} -o {}; /usr/bin/time -v tubecert check {} {} --quiet",
        csv_path.display(), sc_path.display(), plan_path.display(), sc_path.display(), plan_path.display()
    );
    if std::env::var("IMPORT_BENCH_KEEP").is_err() {
        std::fs::remove_dir_all(&dir).ok();
    }
}
