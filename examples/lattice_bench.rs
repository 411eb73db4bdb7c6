//! Benchmark: the lattice plan of crowded teams alone (PIBT, then large
//! neighbourhood search; `tubecert::synth::crowd`), per team: its times,
//! late agents after PIBT and after the repair, whether every pair of its
//! tubes is certified apart by the certifier's pairwise query, and SoA/LB
//! of the tubes (docs/formats.md's figures).
//!
//! `cargo run --release --example lattice_bench -- [--sizes 50,65]
//! [--seeds 1,2,3] [--layout room|random] [--limit SECONDS] [--iterations N]
//! [--polish N] [--stall N] [--restarts N] [--scenario FILE,...] [--compared] [--compare-polish N] [--compare-cells N]`
//! (defaults: rooms of 50 and 65 agents of r = 0.25 m in 10 m with 5 boxes,
//! seeds 1-3, no time limit, the bounds of `plan`: `--iterations` of the
//! repair while anyone is late, `--polish` after, a restart once the late
//! sum has not fallen for `--stall` iterations, at most `--restarts`). `--layout random` is a generated 2-D team of
//! r = 0.25 m with 10 obstacles. `--scenario` runs the listed scenario files
//! instead (say `tubecert gen` output; a row also says whether `plan` treats
//! the team as crowded or dense, which is when it computes the lattice plan,
//! and the share of the free space its parked footprints cover,
//! `parking::Crowding`).
//! `--compared` plans as `plan` does when the lattice plan is only compared
//! with the first order's complete plan: a polish of `--compare-polish`
//! iterations or `--compare-cells` summed search cells (defaults `plan`'s)
//! and no restart.
//! Single-threaded: the figures are one core's.

use std::time::{Duration, Instant};

use tubecert::check::{self, TubePair};
use tubecert::quality::Quality;
use tubecert::synth::crowd::{crowd_plan, CrowdReport, BOUNDS};
use tubecert::synth::gen::{self, shapes, GenParams};
use tubecert::synth::{parking, Settings, World};
use tubecert::tube::Tube;

fn list<T: std::str::FromStr>(text: &str) -> Vec<T> {
    text.split(',')
        .filter_map(|x| x.trim().parse().ok())
        .collect()
}

fn main() {
    let mut sizes = vec![50usize, 65];
    let mut seeds = vec![1u64, 2, 3];
    let mut layout = "room".to_string();
    let mut limit: Option<f64> = None;
    let mut bounds = BOUNDS;
    let mut files: Vec<String> = Vec::new();
    let mut compared = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_default();
        match a.as_str() {
            "--sizes" => sizes = list(&value()),
            "--seeds" => seeds = list(&value()),
            "--layout" => layout = value(),
            "--limit" => limit = value().parse().ok(),
            "--iterations" => {
                let l = &mut bounds.limits;
                l.iterations = value().parse().unwrap_or(l.iterations)
            }
            "--polish" => {
                let l = &mut bounds.limits;
                l.polish = value().parse().unwrap_or(l.polish)
            }
            "--stall" => {
                let l = &mut bounds.limits;
                l.stall = value().parse().unwrap_or(l.stall)
            }
            "--restarts" => bounds.restarts = value().parse().unwrap_or(bounds.restarts),
            "--scenario" => files = list(&value()),
            "--compared" => compared = true,
            "--compare-polish" => bounds.compare.0 = value().parse().unwrap_or(bounds.compare.0),
            "--compare-cells" => bounds.compare.1 = value().parse().unwrap_or(bounds.compare.1),
            "--help" | "-h" => {
                println!(
                    "lattice_bench [--sizes 50,65] [--seeds 1,2,3] [--layout room|random] [--limit S] [--iterations N] [--polish N] [--stall N] [--restarts N] [--scenario FILE,...] [--compared] [--compare-polish N] [--compare-cells N]"
                );
                return;
            }
            other => {
                eprintln!("unknown argument {other}");
                std::process::exit(2);
            }
        }
    }
    println!(
        "| team | PIBT s | late after PIBT | LNS s | iterations (kept, improved, on time at) | late after LNS | pairs not certified | lattice SoA/dist | SoA/LB | total s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let mut ratios = Vec::new();
    let mut teams: Vec<(String, tubecert::Scenario)> = Vec::new();
    for f in &files {
        match tubecert::scenario::load(std::path::Path::new(f)) {
            Ok(s) => teams.push((f.clone(), s)),
            Err(e) => println!("| {f} | not read: {e} |"),
        }
    }
    for &n in sizes.iter().filter(|_| files.is_empty()) {
        for &seed in &seeds {
            let p = GenParams {
                radius: 0.25,
                ..GenParams::new(n, 2, if layout == "room" { 5 } else { 10 }, seed)
            };
            let made = if layout == "room" {
                shapes::room(&p, 10.0)
            } else {
                gen::generate(&p)
            };
            match made {
                Ok((_, s)) => teams.push((format!("{layout}-{n} seed {seed}"), s)),
                Err(e) => println!("| {layout}-{n} seed {seed} | generator: {e} |"),
            }
        }
    }
    for (label, scenario) in teams {
        {
            let clock = Instant::now();
            let world = World::new(&scenario);
            let crowding = parking::crowding(&world, &scenario, Settings::default().margin);
            let stop_at = limit.map(|s| Instant::now() + Duration::from_secs_f64(s));
            let mut report = CrowdReport::default();
            let planned = crowd_plan(
                &world,
                &scenario,
                &Settings::default(),
                (stop_at, &|| false, &|| compared),
                &bounds,
                &mut report,
            );
            let total = clock.elapsed().as_secs_f64();
            let (pairs, quality) = match &planned {
                Ok(segments) => {
                    let tubes: Vec<Tube> = scenario
                        .agents
                        .iter()
                        .zip(segments)
                        .map(|(a, s)| Tube::new(a.name.clone(), s.clone()).expect("a tube"))
                        .collect();
                    let settings = check::Settings::default();
                    let mut open = 0;
                    for i in 0..tubes.len() {
                        for j in i + 1..tubes.len() {
                            let (a, b) = (&scenario.agents[i], &scenario.agents[j]);
                            let pair = TubePair::new(
                                &tubes[i],
                                a.radius,
                                &tubes[j],
                                b.radius,
                                scenario.clearance,
                            );
                            let h = tubes[i].horizon().min(tubes[j].horizon());
                            let ok = pair
                                .conflicts_within([0.0, h], &settings)
                                .is_ok_and(|r| r.is_disjoint());
                            open += usize::from(!ok);
                        }
                    }
                    let pairs: Vec<_> = scenario.agents.iter().zip(&tubes).collect();
                    let q = Quality::of_tubes(&scenario, &pairs);
                    (open.to_string(), q.soa_over_lb)
                }
                Err(e) => (format!("no plan: {e}"), None),
            };
            for ((name, k, d, dist), blockers) in
                report.late_agents.iter().zip(&report.late_blockers)
            {
                println!(
                    "|   late: {name} arrives at step {k}, deadline step {d}, lattice distance {dist}; its rest on the target is met by {blockers:?} |"
                );
            }
            for (r, (start, end, s)) in report.runs.iter().enumerate() {
                println!(
                    "|   run {r}: late {} → {} steps in {} iterations, longest run without the late sum falling {}{}, polish cells {} |",
                    start.late,
                    end.late,
                    s.iterations,
                    s.late_gap,
                    if s.stalled { ", stalled" } else { "" },
                    s.cells,
                );
            }
            if let Some(q) = quality {
                ratios.push(q);
            }
            let s = &report.lns_stats;
            println!(
                "| {label}{}, covered {:.3} | {:.2} | {} ({} steps) | {:.2} | {} ({}, {}, {}) | {} ({} steps) | {pairs} | {:.3} | {} | {total:.2} |",
                match (crowding.crowded, crowding.dense()) {
                    (true, _) => " (crowded)",
                    (false, true) => " (dense)",
                    (false, false) => " (neither)",
                },
                crowding.covered,
                report.pibt.as_secs_f64(),
                report.pibt_late,
                report.pibt_cost.late,
                report.lns.as_secs_f64(),
                s.iterations,
                s.kept,
                s.improved,
                s.on_time_at.map_or("-".into(), |k| k.to_string()),
                report.late,
                report.cost.late,
                report.cost.arrivals as f64 / report.distances.max(1) as f64,
                quality.map_or("-".into(), |q| format!("{q:.3}")),
            );
        }
    }
    if !ratios.is_empty() {
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        println!("SoA/LB of the planned teams: mean {mean:.3}, worst {worst:.3}");
    }
}
