//! `tubecert import`: other tools' output in (formats: [`crate::import`]).
//!
//! ```text
//! tubecert import TUBES.json [--scenario S] -o PLAN.json          # monomial tubes
//! tubecert import TRAJ.csv --scenario S --tolerance TOL -o PLAN.json
//! tubecert import TRAJ.json --scenario S [--tolerance TOL] -o PLAN.json
//! tubecert import --movingai MAP SCEN --agents K --cell C --radius R --speed V -o S.toml
//! tubecert import SOLUTION.txt --scenario S.toml --cell C --speed V --tolerance TOL -o PLAN.json
//! ```
//!
//! The input's format is found from its name and content (`--input-format`
//! says it instead). Prints what was converted and the largest outward
//! rounding; for monomial tubes, every join where the source is certainly
//! discontinuous (left as a jump: `check` then refutes `wellformed/<agent>`).
//! Exit `0` converted, `1` converted but with a discontinuous join (the plan
//! is still written), `2` bad input or I/O.

use std::path::{Path, PathBuf};

use super::Exit;
use crate::import::{self, grid, linear::Tolerances, movingai, trajectory, InputFormat};
use crate::output::Outputs;
use crate::term::{errln, outln};
use crate::words::number;

/// Arguments of `import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The file to convert: monomial tubes (`tubecert-import/v1`),
    /// trajectories (CSV, `tubecert-trajectories/v1`), or a grid solution
    /// (LaCAM / PIBT text, `tubecert-grid-paths/v1`).
    #[arg(required_unless_present = "movingai", conflicts_with = "movingai")]
    pub input: Option<PathBuf>,
    /// A MovingAI map and scenario file, converted into a tubecert scenario
    /// (with --agents, --cell, --radius, --speed).
    #[arg(long, num_args = 2, value_names = ["MAP", "SCEN"])]
    pub movingai: Option<Vec<PathBuf>>,
    /// The input's format (default: from the file name and content).
    #[arg(long, value_enum)]
    pub input_format: Option<InputFormat>,
    /// The scenario the plan is for (required for trajectories and grid
    /// solutions): names and hashes it into the plan, gives the agents,
    /// horizon and start sets.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Tracking tolerance (metres): the tube's half-width around the
    /// trajectory. `TOL` for every agent, `AGENT=TOL` for one (repeatable).
    #[arg(long, value_name = "TOL|AGENT=TOL")]
    pub tolerance: Vec<String>,
    /// CSV: ignore columns other than agent, t, x, y, z (default: refuse them).
    #[arg(long)]
    pub ignore_extra_columns: bool,
    /// Grid: the cell size C (metres).
    #[arg(long)]
    pub cell: Option<f64>,
    /// Grid: the speed V (m/s); a step takes C/V seconds.
    #[arg(long)]
    pub speed: Option<f64>,
    /// --movingai: how many agents (the first K entries of the .scen file).
    #[arg(long)]
    pub agents: Option<usize>,
    /// --movingai: the body radius R (metres).
    #[arg(long)]
    pub radius: Option<f64>,
    /// --movingai: the deadline and horizon (seconds; default 4·(d + K)·C/V,
    /// d the longest agent's distance).
    #[arg(long)]
    pub deadline: Option<f64>,
    /// Where to write the plan (JSON), or with --movingai the scenario (TOML;
    /// its normalised form as JSON if the name ends in `.json`).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print nothing but problems.
    #[arg(long)]
    pub quiet: bool,
}

fn bad(message: impl std::fmt::Display) -> anyhow::Result<Exit> {
    errln!("tubecert: {message}");
    Ok(Exit::BadInput)
}

/// Runs `import`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    if let Some(files) = &args.movingai {
        return run_movingai(&args, &files[0], &files[1]);
    }
    let Some(input) = args.input.clone() else {
        return bad("import needs a file to convert, or --movingai MAP SCEN");
    };
    for (given, flag) in [
        (args.agents.is_some(), "--agents"),
        (args.radius.is_some(), "--radius"),
        (args.deadline.is_some(), "--deadline"),
    ] {
        if given {
            return bad(format!("{flag} applies only to --movingai"));
        }
    }
    let format = match args.input_format {
        Some(f) => f,
        None => {
            let head = match read_head(&input) {
                Ok(h) => h,
                Err(e) => return bad(format!("{}: cannot read: {e}", input.display())),
            };
            match InputFormat::detect(&input, &head) {
                Ok(f) => f,
                Err(e) => return bad(format!("{}: {e}", input.display())),
            }
        }
    };
    let grid_format = matches!(format, InputFormat::Grid | InputFormat::GridPaths);
    if !grid_format && (args.cell.is_some() || args.speed.is_some()) {
        return bad("--cell and --speed apply only to grid solutions");
    }
    if format != InputFormat::Csv && args.ignore_extra_columns {
        return bad("--ignore-extra-columns applies only to CSV trajectories");
    }
    let sc = match &args.scenario {
        Some(p) => match super::load_scenario(p, "tubecert: ") {
            Some(s) => Some(s),
            None => return Ok(Exit::BadInput),
        },
        None => None,
    };
    let mut outputs = Outputs::new();
    outputs.input(
        match format {
            InputFormat::Monomial => "the tubes",
            InputFormat::Csv | InputFormat::Trajectories => "the trajectories",
            InputFormat::Grid | InputFormat::GridPaths => "the grid solution",
        },
        &input,
    );
    if let Some(p) = &args.scenario {
        outputs.input("the scenario (--scenario)", p);
    }
    outputs.claim("the plan (-o)", &args.output)?;
    let tolerances = match Tolerances::parse(&args.tolerance) {
        Ok(t) => t,
        Err(e) => return bad(e),
    };
    let clock = std::time::Instant::now();
    let result = match format {
        InputFormat::Monomial => {
            if !args.tolerance.is_empty() {
                return bad(
                    "--tolerance does not apply to monomial tubes (they are tubes already)",
                );
            }
            import::load(&input, sc.as_ref())
        }
        _ => {
            let Some(sc) = &sc else {
                return bad(format!(
                    "{}: --scenario is required: it gives the agents, the horizon and the start sets",
                    input.display()
                ));
            };
            let opts = trajectory::Options {
                tolerances,
                ignore_extra_columns: args.ignore_extra_columns,
            };
            match format {
                InputFormat::Csv => trajectory::load_csv(&input, sc, &opts),
                InputFormat::Trajectories => trajectory::load_json(&input, sc, &opts),
                _ => {
                    let (Some(c), Some(v)) = (args.cell, args.speed) else {
                        return bad("a grid solution needs --cell C and --speed V (a step takes C/V seconds)");
                    };
                    let model = match grid::Model::new(c, v) {
                        Ok(m) => m,
                        Err(e) => return bad(e),
                    };
                    if format == InputFormat::Grid {
                        grid::load_text(&input, sc, model, &opts.tolerances)
                    } else {
                        grid::load_json(&input, sc, model, &opts.tolerances)
                    }
                }
            }
        }
    };
    let imported = match result {
        Ok(i) => i,
        Err(e) => return bad(format!("{}: {e}", input.display())),
    };
    let converted = clock.elapsed();
    let limit = crate::plan::max_plan_bytes(imported.plan.tubes.len());
    let bytes = match write_plan(&imported.plan, &args.output, limit as u64)? {
        Ok(bytes) => bytes,
        Err(bytes) => {
            // check would refuse it: say so now rather than there
            return bad(format!(
                "{}: the plan is {bytes} bytes, more than the {limit} bytes a plan of {} agents may have (plan::max_plan_bytes): not written",
                args.output.display(),
                imported.plan.tubes.len()
            ));
        }
    };
    for d in &imported.discontinuities {
        errln!(
            "DISCONTINUOUS {}: at t = {} s, {} bound of dimension {} jumps from [{}, {}] to [{}, {}] in the source (left as a jump: wellformed/{} will be refuted)",
            d.agent,
            number(d.time),
            d.side,
            d.dim,
            number(d.before[0]),
            number(d.before[1]),
            number(d.after[0]),
            number(d.after[1]),
            d.agent
        );
    }
    if !args.quiet {
        let segments: usize = imported.plan.tubes.iter().map(|t| t.segments().len()).sum();
        let samples = if imported.samples > 0 {
            format!("{} samples, ", imported.samples)
        } else {
            String::new()
        };
        outln!(
            "{}: {} tubes, {samples}{segments} segments imported into {} ({bytes} bytes; converted in {:.2} s, written in {:.2} s; largest coefficient widening {}; {} discontinuous joins)",
            input.display(),
            imported.plan.tubes.len(),
            args.output.display(),
            converted.as_secs_f64(),
            (clock.elapsed() - converted).as_secs_f64(),
            number(imported.widening),
            imported.discontinuities.len()
        );
    }
    Ok(if imported.discontinuities.is_empty() {
        Exit::Ok
    } else {
        Exit::Failed
    })
}

/// The first 64 KiB of `path` (for format detection).
fn read_head(path: &Path) -> std::io::Result<Vec<u8>> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)?
        .take(64 * 1024)
        .read_to_end(&mut head)?;
    Ok(head)
}

/// Writes the plan streamed and atomically; its size, or `Err(size)` (and
/// nothing written) when it is over `limit` bytes.
fn write_plan(
    plan: &crate::plan::Plan,
    path: &Path,
    limit: u64,
) -> anyhow::Result<Result<u64, u64>> {
    let mut size = 0;
    let written = crate::output::write_with(path, |w| {
        size = crate::import::write_json(plan, w)?;
        if size > limit {
            return Err(std::io::Error::other("over the plan size limit"));
        }
        Ok(())
    });
    match written {
        Ok(()) => Ok(Ok(size)),
        Err(_) if size > limit => Ok(Err(size)),
        Err(e) => Err(e.into()),
    }
}

fn run_movingai(args: &Args, map: &Path, scen: &Path) -> anyhow::Result<Exit> {
    if args.scenario.is_some() || !args.tolerance.is_empty() || args.input_format.is_some() {
        return bad(
            "--movingai makes a scenario: --scenario, --tolerance and --input-format do not apply",
        );
    }
    let (Some(agents), Some(cell), Some(radius), Some(speed)) =
        (args.agents, args.cell, args.radius, args.speed)
    else {
        return bad("--movingai MAP SCEN needs --agents K --cell C --radius R --speed V");
    };
    let params = movingai::Params {
        agents,
        cell,
        radius,
        speed,
        deadline: args.deadline,
    };
    let mut outputs = Outputs::new();
    outputs.input("the map (--movingai MAP)", map);
    outputs.input("the scenarios (--movingai SCEN)", scen);
    outputs.claim("the scenario (-o)", &args.output)?;
    let made = match movingai::load(map, scen, &params) {
        Ok(m) => m,
        Err(e) => return bad(e),
    };
    let json = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let text = if json {
        let mut t = serde_json::to_string_pretty(&made.scenario)
            .expect("a validated scenario has only finite numbers");
        t.push('\n');
        t
    } else {
        made.toml.clone()
    };
    crate::output::write(&args.output, &text)?;
    for w in &made.warnings {
        errln!("tubecert: warning: {w}");
    }
    if !args.quiet {
        let s = &made.scenario;
        outln!(
            "{}: {} agents, {} blocked cells as {} boxes, arena {} x {} m, deadline and horizon {} s (a step takes {} s) written to {}",
            map.display(),
            s.agents.len(),
            made.blocked,
            made.boxes,
            s.arena.hi[0],
            s.arena.hi[1],
            s.horizon,
            cell / speed,
            args.output.display()
        );
    }
    Ok(Exit::Ok)
}
