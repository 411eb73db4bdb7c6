//! `tubecert gen --agents N --dim D --obstacles M --seed S -o SCENARIO.toml`:
//! write a random valid scenario (see [`crate::synth::gen`]); the same
//! arguments always give the same file (`-o SCENARIO.json`: its normalised
//! form as JSON). `--layout circle` writes the
//! antipodal circle instead.

use std::path::PathBuf;

use super::Exit;
use crate::output::Outputs;
use crate::synth::gen::{self, GenParams};
use crate::term::errln;

/// Layout of the generated scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Layout {
    /// Random starts, targets and obstacles.
    #[default]
    Random,
    /// The antipodal circle: robots on a circle, each to the opposite point
    /// (2-D, no obstacles; `--obstacles` and `--seed` are ignored).
    Circle,
}

/// Arguments of `gen`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Layout.
    #[arg(long, value_enum, default_value_t)]
    pub layout: Layout,
    /// Number of agents.
    #[arg(long, default_value_t = 3)]
    pub agents: usize,
    /// Dimension (2 or 3).
    #[arg(long, default_value_t = 2)]
    pub dim: usize,
    /// Number of obstacles.
    #[arg(long, default_value_t = 10)]
    pub obstacles: usize,
    /// Seed of the generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Body radius of every agent.
    #[arg(long, default_value_t = 0.05)]
    pub radius: f64,
    /// Input bound of every agent (0 = unbounded).
    #[arg(long, default_value_t = 1.0)]
    pub input_bound: f64,
    /// Where to write the scenario: TOML, or its normalised form as JSON if
    /// the name ends in `.json`; standard output (TOML) if absent.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `gen`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    if !(args.radius.is_finite() && args.radius >= 0.0 && args.radius <= 1.0) {
        errln!(
            "tubecert: --radius must be in [0, 1], found {}",
            args.radius
        );
        return Ok(Exit::BadInput);
    }
    if !(args.input_bound.is_finite() && args.input_bound >= 0.0) {
        errln!(
            "tubecert: --input-bound must be a non-negative number, found {}",
            args.input_bound
        );
        return Ok(Exit::BadInput);
    }
    if let Some(path) = &args.output {
        Outputs::new().claim("the scenario (-o)", path)?;
    }
    let params = GenParams {
        radius: args.radius,
        input_bound: (args.input_bound > 0.0).then_some(args.input_bound),
        ..GenParams::new(args.agents, args.dim, args.obstacles, args.seed)
    };
    let made = match args.layout {
        Layout::Random => gen::generate(&params),
        Layout::Circle => gen::circle(&params),
    };
    let json = args.output.as_ref().is_some_and(|p| {
        p.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
    });
    let text = match made {
        // The normalised scenario reads back as the same scenario (the same
        // hash), as every reader of JSON scenarios takes it.
        Ok((_, scenario)) if json => {
            let mut text = serde_json::to_string_pretty(&scenario)
                .expect("a validated scenario has only finite numbers");
            text.push('\n');
            text
        }
        Ok((text, _)) => text,
        Err(e) => {
            errln!("tubecert: {e}");
            return Ok(Exit::BadInput);
        }
    };
    match &args.output {
        Some(path) => crate::output::write(path, &text)?,
        None => print!("{text}"),
    }
    Ok(Exit::Ok)
}
