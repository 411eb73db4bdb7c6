//! `tubecert gen --agents N --dim D --obstacles M --seed S -o SCENARIO.toml`:
//! write a random valid scenario (see [`crate::synth::gen`]); the same
//! arguments always give the same file.

use std::path::PathBuf;

use anyhow::Context;

use super::Exit;
use crate::synth::gen::{self, GenParams};

/// Arguments of `gen`.
#[derive(Debug, clap::Args)]
pub struct Args {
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
    /// Where to write the scenario (TOML); standard output if absent.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `gen`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    if !(args.radius.is_finite() && args.radius >= 0.0 && args.radius <= 1.0) {
        eprintln!(
            "tubecert: --radius must be in [0, 1], found {}",
            args.radius
        );
        return Ok(Exit::BadInput);
    }
    if !(args.input_bound.is_finite() && args.input_bound >= 0.0) {
        eprintln!(
            "tubecert: --input-bound must be a non-negative number, found {}",
            args.input_bound
        );
        return Ok(Exit::BadInput);
    }
    let params = GenParams {
        radius: args.radius,
        input_bound: (args.input_bound > 0.0).then_some(args.input_bound),
        ..GenParams::new(args.agents, args.dim, args.obstacles, args.seed)
    };
    let text = match gen::generate(&params) {
        Ok((text, _)) => text,
        Err(e) => {
            eprintln!("tubecert: {e}");
            return Ok(Exit::BadInput);
        }
    };
    match &args.output {
        Some(path) => {
            std::fs::write(path, &text).with_context(|| format!("writing {}", path.display()))?
        }
        None => print!("{text}"),
    }
    Ok(Exit::Ok)
}
