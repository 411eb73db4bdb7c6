//! `tubecert gen --agents N --dim D --obstacles M --seed S -o SCENARIO.toml`:
//! write a random valid scenario (see [`crate::synth::gen`]); the same
//! arguments always give the same file (`-o SCENARIO.json`: its normalised
//! form as JSON). `--layout circle` writes the
//! antipodal circle instead, `--layout doorway` a swap through a gap in a
//! wall (`--gap`), `--layout room` a room with boxes (`--size`,
//! `--obstacles`); `--deadline-factor F` sets every deadline to `F` times the
//! straight-line time, `--deadline S` to `S` seconds, and `--mixed` draws
//! each agent's radius and input bound ([`crate::synth::gen::shapes`]).

use std::path::PathBuf;

use super::Exit;
use crate::output::Outputs;
use crate::synth::gen::{self, Deadlines, GenParams};

/// Layout of the generated scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Default)]
pub enum Layout {
    /// Random starts, targets and obstacles.
    #[default]
    Random,
    /// The antipodal circle: robots on a circle, each to the opposite point
    /// (2-D, no obstacles; `--obstacles` and `--seed` are ignored).
    Circle,
    /// Two halves of the team swap sides through a gap in a wall (2-D;
    /// `--gap` metres; `--obstacles` and `--seed` are ignored).
    Doorway,
    /// A square room (`--size` metres) with `--obstacles` boxes, starts and
    /// targets at random (2-D).
    Room,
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
    /// Width of the doorway's gap (metres; `--layout doorway`).
    #[arg(long, default_value_t = 1.0)]
    pub gap: f64,
    /// Side of the room (metres; `--layout room`).
    #[arg(long, default_value_t = 10.0)]
    pub size: f64,
    /// Every deadline `F` times the agent's straight-line time (Euclidean
    /// distance of the set centres at the wall-speed limit g_min*u -
    /// disturbance), rounded up to 0.1 s, instead of the generous default.
    #[arg(long, value_name = "F", conflicts_with = "deadline")]
    pub deadline_factor: Option<f64>,
    /// The same deadline (seconds) for every agent.
    #[arg(long, value_name = "S")]
    pub deadline: Option<f64>,
    /// Mixed radii and speeds: each agent's radius in [r, 3r] and input bound
    /// in [0.5u, 1.5u], drawn from the seed.
    #[arg(long)]
    pub mixed: bool,
    /// Where to write the scenario: TOML, or its normalised form as JSON if
    /// the name ends in `.json`; standard output (TOML) if absent.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// Runs `gen`.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    if !(args.radius.is_finite() && args.radius >= 0.0 && args.radius <= 1.0) {
        return super::refuse(format_args!(
            "tubecert: --radius must be in [0, 1], found {}",
            args.radius
        ));
    }
    if !(args.input_bound.is_finite() && args.input_bound >= 0.0) {
        return super::refuse(format_args!(
            "tubecert: --input-bound must be a non-negative number, found {}",
            args.input_bound
        ));
    }
    let deadlines = match (args.deadline_factor, args.deadline) {
        (Some(f), _) if !(f.is_finite() && (0.1..=1000.0).contains(&f)) => {
            return super::refuse(format_args!(
                "tubecert: --deadline-factor must be in [0.1, 1000], found {f}"
            ));
        }
        (_, Some(d)) if !(d.is_finite() && d > 0.0 && d <= 1e9) => {
            return super::refuse(format_args!(
                "tubecert: --deadline must be a positive number of seconds, found {d}"
            ));
        }
        (Some(f), _) => Deadlines::Factor(f),
        (None, Some(d)) => Deadlines::Fixed(d),
        (None, None) => Deadlines::Generous,
    };
    if let Some(path) = &args.output {
        Outputs::new().claim("the scenario (-o)", path)?;
    }
    let params = GenParams {
        radius: args.radius,
        input_bound: (args.input_bound > 0.0).then_some(args.input_bound),
        deadlines,
        mixed: args.mixed,
        ..GenParams::new(args.agents, args.dim, args.obstacles, args.seed)
    };
    let made = match args.layout {
        Layout::Random => gen::generate(&params),
        Layout::Circle => gen::circle(&params),
        Layout::Doorway => gen::shapes::doorway(&params, args.gap),
        Layout::Room => gen::shapes::room(&params, args.size),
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
        Err(e) => return super::refuse(format_args!("tubecert: {e}")),
    };
    match &args.output {
        Some(path) => crate::output::write(path, &text)?,
        None => print!("{text}"),
    }
    Ok(Exit::Ok)
}
