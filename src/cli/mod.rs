//! The command line (DESIGN §7): clap definitions, one file per subcommand.
//!
//! Every subcommand returns an [`Exit`] code; `main` only maps it to the
//! process exit status and prints the error chain of an `Err`.
//!
//! Exit codes: `0` certified / verified / valid · `1` refuted, rejected,
//! negotiation failed, falsified · `2` usage, input or I/O error ·
//! `3` inconclusive.

mod falsify;
mod schema;
mod validate;

use clap::{Parser, Subcommand, ValueEnum};

/// Process exit codes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Exit {
    /// Certified, verified, valid.
    Ok = 0,
    /// Refuted, rejected, negotiation failed, falsified.
    Failed = 1,
    /// Usage, input or I/O error.
    BadInput = 2,
    /// Inconclusive.
    Inconclusive = 3,
}

impl Exit {
    /// Combines outcomes of a batch: bad input dominates, then failure, then
    /// inconclusive, then success.
    pub fn worst(self, other: Exit) -> Exit {
        let rank = |e: Exit| match e {
            Exit::Ok => 0,
            Exit::Inconclusive => 1,
            Exit::Failed => 2,
            Exit::BadInput => 3,
        };
        if rank(other) > rank(self) {
            other
        } else {
            self
        }
    }
}

/// Output format of the reporting subcommands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    /// Lines for people.
    #[default]
    Human,
    /// One JSON document on stdout (logs on stderr).
    Json,
}

const EXIT_CODES: &str = "Exit codes: 0 certified / verified / valid, 1 refuted / rejected / negotiation failed / falsified, 2 usage, input or I/O error, 3 inconclusive.";

/// tubecert: spatiotemporal tubes for multi-agent plans — synthesis,
/// negotiation, rigorous continuous-time certification, signed certificates.
#[derive(Debug, Parser)]
#[command(name = "tubecert", version, after_help = EXIT_CODES)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate scenario files (every file is reported; exit 0 only if all are valid).
    #[command(after_help = EXIT_CODES)]
    Validate(validate::Args),
    /// Print the JSON Schema of a file format.
    Schema(schema::Args),
    /// Falsification campaign against the tube controller (or --replay a counterexample).
    #[command(after_help = EXIT_CODES)]
    Falsify(falsify::Args),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<Exit> {
    match cli.command {
        Command::Validate(a) => validate::run(a),
        Command::Schema(a) => schema::run(a),
        Command::Falsify(a) => falsify::run(a),
    }
}
