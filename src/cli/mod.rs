//! The command line (the README, "Commands"): clap definitions, one file per subcommand.
//!
//! Every subcommand returns an [`Exit`] code; `main` only maps it to the
//! process exit status and prints the error chain of an `Err`.
//!
//! Exit codes: `0` certified / verified / valid · `1` refuted, rejected,
//! negotiation failed, falsified · `2` usage, input or I/O error ·
//! `3` inconclusive.

mod annotate;
mod attest;
mod cases;
mod certify;
pub mod check;
mod demo;
mod extract;
mod falsify;
mod gate;
mod gen;
mod import;
mod keygen;
mod keysource;
mod negotiation_text;
mod plan;
mod repair;
mod report;
mod schema;
mod threads;
mod validate;
mod verify;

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

/// How a command's results are written: `--format` on standard output and
/// the `--junit` file (`check`, `falsify`, `verify`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ResultArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// JUnit output.
    #[command(flatten)]
    pub junit: crate::junit::JunitArgs,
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
    /// Check every obligation of a plan (continuous time, interval arithmetic):
    /// verdicts, witnesses, counterexamples and side conditions.
    #[command(after_help = EXIT_CODES)]
    Check(check::Args),
    /// Print the JSON Schema of a file format.
    Schema(schema::Args),
    /// Synthesize a tube per agent and write the plan (JSON).
    #[command(after_help = EXIT_CODES)]
    Plan(plan::Args),
    /// Write a random valid scenario, deterministic for a seed.
    #[command(after_help = EXIT_CODES)]
    Gen(gen::Args),
    /// Other planners' output into a plan (timestamped trajectories, grid MAPF
    /// solutions, monomial tubes), or a MovingAI benchmark into a scenario.
    #[command(after_help = EXIT_CODES)]
    Import(import::Args),
    /// Generate an Ed25519 key pair for signing certificates (tubecert.key 0600 + tubecert.pub).
    Keygen(keygen::Args),
    /// Verify signed certificates against the given public keys only (exit 0 only if every one verifies as certified).
    #[command(after_help = EXIT_CODES)]
    Verify(verify::Args),
    /// Write the auditor report of a certificate: self-contained HTML, or Markdown for pull requests.
    Report(report::Args),
    /// Falsification campaign against the tube controller (or --replay a counterexample).
    #[command(after_help = EXIT_CODES)]
    Falsify(falsify::Args),
    /// Plan (unless a plan is given), check, falsify and write a signed certificate.
    #[command(after_help = EXIT_CODES)]
    Certify(certify::Args),
    /// The CI gate: certify (or, --unsigned, check and falsify) every
    /// scenario; one JUnit file, GitHub annotations, one exit code.
    #[command(after_help = EXIT_CODES)]
    Gate(gate::Args),
    /// Write the in-toto / DSSE attestation of a certificate.
    #[command(after_help = EXIT_CODES)]
    Attest(attest::Args),
    /// Write the scenario, plan and counterexamples embedded in a certificate as files.
    #[command(after_help = EXIT_CODES)]
    Extract(extract::Args),
    /// The whole pipeline on the embedded paper 2-D scenario: plan, check,
    /// falsify, certify with a generated key, verify, report.
    #[command(after_help = EXIT_CODES)]
    Demo(demo::Args),
}

/// The text of an error and its causes, `: `-separated, without repeating a
/// cause whose text the previous message already ends with (errors that
/// print their source, such as `path: No such file or directory (os error
/// 2)`, would otherwise show it twice).
/// Control and bidirectional characters are escaped
/// ([`crate::term::sanitize_lines`]).
pub fn error_text(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !out.ends_with(&c) {
            out.push_str(": ");
            out.push_str(&c);
        }
    }
    crate::term::sanitize_lines(&out).into_owned()
}

/// Says `message` on standard error and gives [`Exit::BadInput`]: how a
/// command refuses an input it cannot use.
pub(crate) fn refuse(message: impl std::fmt::Display) -> anyhow::Result<Exit> {
    crate::term::errln!("{message}");
    Ok(Exit::BadInput)
}

/// Loads a scenario, printing every issue as `PREFIXPATH: ISSUE`; `None`
/// means bad input.
pub(crate) fn load_scenario(path: &std::path::Path, prefix: &str) -> Option<crate::Scenario> {
    match crate::scenario::load(path) {
        Ok(s) => Some(s),
        Err(e) => {
            for i in e.issues() {
                crate::term::errln!("{prefix}{}: {i}", path.display());
            }
            None
        }
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<Exit> {
    match cli.command {
        Command::Validate(a) => validate::run(a),
        Command::Check(a) => check::run(a),
        Command::Schema(a) => schema::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Gen(a) => gen::run(a),
        Command::Import(a) => import::run(a),
        Command::Keygen(a) => keygen::run(a),
        Command::Verify(a) => verify::run(a),
        Command::Report(a) => report::run(a),
        Command::Falsify(a) => falsify::run(a),
        Command::Certify(a) => certify::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Gate(a) => gate::run(a),
        Command::Attest(a) => attest::run(a),
        Command::Extract(a) => extract::run(a),
    }
}
