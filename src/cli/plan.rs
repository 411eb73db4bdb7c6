//! `tubecert plan SCENARIO -o PLAN.json`: synthesize a tube per agent and
//! write the plan (docs/formats.md §2).
//!
//! Every agent is first planned independently; then negotiation (by default
//! prioritized planning in space-time with Algorithm 1 as repair;
//! `--method paper` for docs/design.md §5, the paper's Algorithm 1 with its fixes,
//! alone) resolves the pairs that the
//! certifier's pairwise query cannot certify disjoint, and its log is written
//! into the plan and printed as a table like the paper's "Tube
//! Parameterization" table. `--no-negotiate` skips it.
//!
//! Tubes arrive as early as the input bound allows (`--arrival earliest`,
//! the default; the deadline is the latest arrival) or at the deadline
//! (`--arrival prescribed`, the paper's prescribed time); agents without an
//! input bound arrive at the deadline either way.
//!
//! `--time-limit S` stops negotiation within `S` seconds: the best plan found
//! is written with status `unresolved`, the agents still in conflict are
//! named, and the exit code is 3. Progress goes to standard error: a bar on
//! a terminal (indicatif), otherwise a line at most every 5 s (agents placed,
//! conflicts left, elapsed); `--quiet` prints none. `--threads N` runs on `N`
//! threads (default: all cores); the plan does not depend on it (without a
//! time limit that stops it).
//!
//! Exit 0 when every agent has a tube and negotiation resolved (or was
//! skipped), 1 when some agent has none (each failure names the agent and the
//! cause) or negotiation failed (the report names the agents, the window and
//! the cause; the unresolved plan is still written, with status `failed`), 3
//! when the time limit stopped it with conflicts left (status `unresolved`), 2
//! for bad input or I/O errors.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;

use super::negotiation_text::{negotiation_table, stand};
use super::{Exit, Format};
use crate::negotiate::{self, Order};
use crate::output::Outputs;
use crate::plan::{Negotiation, NegotiationStatus, Plan};
use crate::synth::{Arrival, Settings};
use crate::term::{errln, out, outln};
use crate::words::{decimals, number};

/// Token order on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum OrderArg {
    /// Scenario order (the paper's).
    #[default]
    Sequential,
    /// Higher `priority` first.
    Priority,
}

/// When tubes arrive, on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum ArrivalArg {
    /// As early as the input bound allows; the deadline is the latest time.
    #[default]
    Earliest,
    /// At the deadline (the paper's prescribed time).
    Prescribed,
}

/// Negotiation method on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum MethodArg {
    /// Prioritized planning in space-time, then Algorithm 1 as repair.
    #[default]
    Prioritized,
    /// Algorithm 1 with the space-time move, conflict-degree token order.
    Degree,
    /// The paper's Algorithm 1 (with our two fixes) exactly.
    Paper,
}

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
    /// Skip negotiation: write the independently planned tubes.
    #[arg(long)]
    pub no_negotiate: bool,
    /// Negotiation method: `prioritized` (default; each agent plans in
    /// space-time around those planned before it, then Algorithm 1 repairs),
    /// `degree`, or `paper` (the paper's Algorithm 1 exactly).
    #[arg(long, value_enum, default_value_t)]
    pub method: MethodArg,
    /// Token order of negotiation.
    #[arg(long, value_enum, default_value_t)]
    pub order: OrderArg,
    /// Most passes of the negotiation token around all agents.
    #[arg(long, default_value_t = 20)]
    pub max_iterations: u32,
    /// When tubes arrive: `earliest` (default; the deadline is the latest
    /// arrival) or `prescribed` (at the deadline, as the paper).
    #[arg(long, value_enum, default_value_t)]
    pub arrival: ArrivalArg,
    /// Stop negotiating after this many seconds: the best plan found is
    /// written, marked unresolved (exit 3) if conflicts are left.
    #[arg(long, value_name = "SECONDS")]
    pub time_limit: Option<f64>,
    /// Repair this plan (an imported or earlier one) instead of planning
    /// from scratch: tubes in no refuted or inconclusive obligation are kept
    /// byte for byte, the other agents are planned again around them
    /// (`tubecert plan S --from PLAN.json -o REPAIRED.json`).
    #[arg(long, value_name = "PLAN.json", conflicts_with = "no_negotiate")]
    pub from: Option<PathBuf>,
    /// Threads (default: all cores); the plan is the same for every count.
    #[command(flatten)]
    pub threads: super::threads::Threads,
}

/// Runs `plan` (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let clock = Instant::now();
    if let Some(t) = args.time_limit {
        if !(t.is_finite() && t > 0.0 && t <= 1e9) {
            return super::refuse(format_args!(
                "tubecert: --time-limit must be a positive number of seconds, found {t}"
            ));
        }
    }
    args.threads.run(|| run_planned(args, clock))
}

fn run_planned(args: Args, clock: Instant) -> anyhow::Result<Exit> {
    let Some(scenario) = super::load_scenario(&args.scenario, "") else {
        return Ok(Exit::BadInput);
    };
    // Fail before the work, not after it, on an output that cannot be
    // written or would replace an input.
    let mut outputs = Outputs::new();
    outputs.input("the scenario", &args.scenario);
    if let Some(from) = &args.from {
        outputs.input("the plan (--from)", from);
    }
    outputs.claim("the plan (-o)", &args.output)?;
    let settings = Settings {
        degree: args.degree as usize,
        arrival: match args.arrival {
            ArrivalArg::Earliest => Arrival::Earliest,
            ArrivalArg::Prescribed => Arrival::Prescribed,
        },
        ..Settings::default()
    };
    // The search stops at 85 % of the limit, the check of what is left at
    // 95 %, which leaves a margin for writing the plan.
    let at = |f: f64| {
        args.time_limit
            .map(|t| clock + Duration::from_secs_f64(f * t))
    };
    let (stop_at, finish_by) = (at(0.85), at(0.95));
    let nsettings = (!args.no_negotiate).then(|| negotiate::Settings {
        method: match args.method {
            MethodArg::Prioritized => negotiate::Method::Prioritized,
            MethodArg::Degree => negotiate::Method::Degree,
            MethodArg::Paper => negotiate::Method::Paper,
        },
        order: match args.order {
            OrderArg::Sequential => Order::Sequential,
            OrderArg::Priority => Order::Priority,
        },
        max_iterations: args.max_iterations,
        stop_at,
        finish_by,
        ..negotiate::Settings::default()
    });
    if let (Some(from), Some(nsettings)) = (&args.from, &nsettings) {
        let shown = super::repair::Shown {
            output: &args.output,
            format: args.format,
            quiet: args.quiet,
        };
        return super::repair::run(&shown, &scenario, from, &settings, nsettings, clock);
    }
    let mut rows = Vec::new();
    let mut report = |results: &crate::pipeline::Synthesized| {
        for (agent, r) in scenario.agents.iter().zip(results) {
            match r {
                Ok(s) => {
                    let rep = &s.report;
                    if args.format == Format::Human && !args.quiet {
                        let limit = rep
                            .speed_limit
                            .map_or("unbounded".to_string(), |v| decimals(v, 3));
                        outln!(
                            "  {}: {} segment{}, wall speed {} m/s (limit {limit}), min width {} m, path width {} m, path {} m, {:.1} ms",
                            agent.name,
                            rep.segments,
                            if rep.segments == 1 { "" } else { "s" },
                            decimals(rep.wall_speed, 4),
                            decimals(rep.min_width, 4),
                            decimals(rep.path_width, 3),
                            decimals(rep.path_length, 2),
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
                }
                Err(f) => {
                    if args.format == Format::Human {
                        errln!("tubecert: {f}");
                    }
                    rows.push(serde_json::json!({ "agent": agent.name, "ok": false, "cause": f.cause.to_string() }));
                }
            }
        }
    };
    let planned = {
        let progress = crate::progress::Progress::start("plan", !args.quiet);
        progress.phase("planning", Some(scenario.agents.len() as u64), "agent");
        // A crowded team's lattice plan says where it stands (it places
        // every agent at once: no conflicts to count).
        let sink = |p: &negotiate::Progress| {
            if p.stage.starts_with("lattice plan") {
                progress.stand(p.placed as u64, p.agents as u64, p.stage)
            } else {
                stand(&progress, p)
            }
        };
        crate::pipeline::plan_steps_with_progress(
            &scenario,
            &settings,
            nsettings.as_ref(),
            &mut report,
            Some(&sink),
        )
    };
    let (synth_time, total) = (planned.synth_time, planned.total);
    let failed = planned.synthesis_failed();
    let negotiation: Option<Negotiation> = planned.negotiation;
    let tubes = planned.tubes;
    let negotiation_failed = negotiation
        .as_ref()
        .is_some_and(|n| n.status == NegotiationStatus::Failed);
    let unresolved = negotiation
        .as_ref()
        .is_some_and(|n| n.status == NegotiationStatus::Unresolved);
    if args.format == Format::Human && !args.quiet {
        if let Some(n) = &negotiation {
            out!("{}", negotiation_table(n));
        }
    }
    if let Some(f) = negotiation.as_ref().and_then(|n| n.failure.as_ref()) {
        if args.format == Format::Human {
            errln!(
                "tubecert: negotiation {}: {} (agents {}, window [{}, {}] s)",
                if unresolved { "unresolved" } else { "failed" },
                f.cause,
                f.agents.join(", "),
                number(f.window[0]),
                number(f.window[1])
            );
        }
    }
    let (written, quality) = if failed {
        (None, None)
    } else {
        let plan = Plan::new(
            scenario.name.clone(),
            Some(scenario.canonical_sha256()),
            tubes,
            negotiation.clone(),
        )
        .context("assembling the plan")?;
        crate::output::write(&args.output, plan.to_json_string())?;
        let quality = crate::quality::Quality::of(&scenario, &plan);
        (Some(args.output.display().to_string()), Some(quality))
    };
    match args.format {
        Format::Human => {
            if let Some(out) = &written {
                if !args.quiet {
                    if let Some(q) = &quality {
                        outln!("{}", q.summary_line());
                    }
                    let how = match &negotiation {
                        None => "planned independently (negotiation not run)".to_string(),
                        Some(n) => format!(
                            "planned, negotiation {} after {} turns",
                            match n.status {
                                NegotiationStatus::Resolved => "resolved",
                                NegotiationStatus::Failed => "FAILED",
                                NegotiationStatus::Unresolved => "UNRESOLVED (time limit)",
                            },
                            n.rounds.len()
                        ),
                    };
                    outln!(
                        "{}: {} agents {how} in {:.1} ms (synthesis {:.1} ms) -> {out}",
                        scenario.name,
                        scenario.agents.len(),
                        total.as_secs_f64() * 1e3,
                        synth_time.as_secs_f64() * 1e3
                    );
                }
            } else {
                errln!("{}: infeasible, no plan written", scenario.name);
            }
        }
        Format::Json => {
            let doc = serde_json::json!({
                "format": "tubecert-plan-summary/v1",
                "scenario": scenario.name, "feasible": !failed, "plan": written,
                "negotiation": negotiation, "agents": rows, "quality": quality,
                "millis": total.as_secs_f64() * 1e3,
            });
            println!("{}", serde_json::to_string_pretty(&doc)?);
        }
    }
    Ok(if failed || negotiation_failed {
        Exit::Failed
    } else if unresolved {
        Exit::Inconclusive
    } else {
        Exit::Ok
    })
}
