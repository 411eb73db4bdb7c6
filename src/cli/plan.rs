//! `tubecert plan SCENARIO -o PLAN.json`: synthesize a tube per agent and
//! write the plan (DESIGN §6.2).
//!
//! Until negotiation exists every agent is planned independently; the plan
//! then carries no negotiation log, and pairs of tubes may still collide
//! (`tubecert check` says which). Exit 0 when every agent has a tube, 1 when
//! some agent has none (each failure names the agent and the cause), 2 for
//! bad input or I/O errors.

use std::path::PathBuf;

use anyhow::Context;

use super::{Exit, Format};
use crate::plan::Plan;
use crate::scenario;
use crate::synth::{self, Settings};

/// Arguments of `plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML or JSON).
    pub scenario: PathBuf,
    /// Where to write the plan (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Bernstein degree of the moving segments (3 to 12; 5 gives C2 joins).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(3..=12))]
    pub degree: u64,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Print nothing on success.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs `plan`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let scenario = match scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            for i in e.issues() {
                eprintln!("{}: {i}", args.scenario.display());
            }
            return Ok(Exit::BadInput);
        }
    };
    let settings = Settings {
        degree: args.degree as usize,
        ..Settings::default()
    };
    let clock = std::time::Instant::now();
    let results = synth::plan_independently(&scenario, &settings);
    // Negotiation (DESIGN §5) plugs in here: it takes these tubes as version 0
    // and returns the resolved tubes with its log for `Plan::new`.
    let negotiation = None;
    let total = clock.elapsed();

    let mut rows = Vec::new();
    let mut tubes = Vec::new();
    let mut failed = false;
    for (agent, r) in scenario.agents.iter().zip(&results) {
        match r {
            Ok(s) => {
                let rep = &s.report;
                if args.format == Format::Human && !args.quiet {
                    let limit = rep
                        .speed_limit
                        .map_or("unbounded".to_string(), |v| format!("{v:.3}"));
                    println!(
                        "  {}: {} segment{}, wall speed {:.4} m/s (limit {limit}), min width {:.4} m, path width {:.3} m, path {:.2} m, {:.1} ms",
                        agent.name,
                        rep.segments,
                        if rep.segments == 1 { "" } else { "s" },
                        rep.wall_speed,
                        rep.min_width,
                        rep.path_width,
                        rep.path_length,
                        rep.elapsed.as_secs_f64() * 1e3
                    );
                }
                rows.push(serde_json::json!({
                    "agent": agent.name, "ok": true, "segments": rep.segments,
                    "corridor_boxes": rep.boxes, "wall_speed": rep.wall_speed,
                    "speed_limit": rep.speed_limit, "min_width": rep.min_width,
                    "c1_gap": rep.c1_gap,
                    "path_width": rep.path_width, "path_length": rep.path_length,
                    "qp_iterations": rep.qp_iterations,
                    "millis": rep.elapsed.as_secs_f64() * 1e3,
                }));
                tubes.push(s.tube.clone());
            }
            Err(f) => {
                failed = true;
                if args.format == Format::Human {
                    eprintln!("tubecert: {f}");
                }
                rows.push(serde_json::json!({ "agent": agent.name, "ok": false, "cause": f.cause.to_string() }));
            }
        }
    }
    let written = if failed {
        None
    } else {
        let plan = Plan::new(
            scenario.name.clone(),
            Some(scenario.canonical_sha256()),
            tubes,
            negotiation,
        )
        .context("assembling the plan")?;
        plan.save(&args.output)
            .with_context(|| format!("writing {}", args.output.display()))?;
        Some(args.output.display().to_string())
    };
    match args.format {
        Format::Human => {
            if let Some(out) = &written {
                if !args.quiet {
                    println!(
                        "{}: {} agent{} planned independently (negotiation not run) in {:.1} ms -> {out}",
                        scenario.name,
                        scenario.agents.len(),
                        if scenario.agents.len() == 1 { "" } else { "s" },
                        total.as_secs_f64() * 1e3
                    );
                }
            } else {
                eprintln!("{}: infeasible, no plan written", scenario.name);
            }
        }
        Format::Json => {
            let doc = serde_json::json!({
                "scenario": scenario.name, "feasible": !failed, "plan": written,
                "negotiation": "not run", "agents": rows,
                "millis": total.as_secs_f64() * 1e3,
            });
            println!("{}", serde_json::to_string_pretty(&doc)?);
        }
    }
    Ok(if failed { Exit::Failed } else { Exit::Ok })
}
