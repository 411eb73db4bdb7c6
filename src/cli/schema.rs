//! `tubecert schema NAME`: the JSON Schema (draft 2020-12) of every file
//! format and of every `--format json` output. Input formats live with their
//! readers; output schemas in `schemas/`.

use super::Exit;

/// Which format.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Which {
    /// `tubecert-scenario/v1`.
    Scenario,
    /// `tubecert-plan/v1`.
    Plan,
    /// `tubecert-certificate/v2`.
    Certificate,
    /// `check --format json` (`tubecert-check/v1`).
    Check,
    /// `falsify --format json` / `-o` (`tubecert-falsify/v2`).
    Falsify,
    /// Counterexample files (`tubecert-counterexample/v1`).
    Counterexample,
    /// `falsify --replay … --format json` (`tubecert-replay/v1`).
    Replay,
    /// `validate --format json` (`tubecert-validate/v1`).
    Validate,
    /// `verify --format json` (`tubecert-verify/v1`).
    Verify,
    /// `plan --format json` (`tubecert-plan-summary/v1`).
    PlanSummary,
    /// `certify --format json` (`tubecert-certify/v1`).
    Certify,
    /// DSSE attestation envelopes (`attest`, `certify --attest`).
    Attestation,
    /// `import` input: monomial tubes (`tubecert-import/v1`).
    Import,
    /// `import` input: timestamped trajectories (`tubecert-trajectories/v1`).
    Trajectories,
    /// `import` input: grid MAPF paths (`tubecert-grid-paths/v1`).
    GridPaths,
}

/// Arguments of `schema`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The format whose JSON Schema to print.
    #[arg(value_enum)]
    pub which: Which,
}

/// The schema text of a format.
pub fn text(which: Which) -> &'static str {
    match which {
        Which::Scenario => crate::scenario::SCHEMA,
        Which::Plan => crate::plan::SCHEMA,
        Which::Certificate => crate::cert::model::SCHEMA,
        Which::Check => include_str!("../../schemas/check.schema.json"),
        Which::Falsify => include_str!("../../schemas/falsify.schema.json"),
        Which::Counterexample => include_str!("../../schemas/counterexample.schema.json"),
        Which::Replay => include_str!("../../schemas/replay.schema.json"),
        Which::Validate => include_str!("../../schemas/validate.schema.json"),
        Which::Verify => include_str!("../../schemas/verify.schema.json"),
        Which::PlanSummary => include_str!("../../schemas/plan-summary.schema.json"),
        Which::Certify => include_str!("../../schemas/certify.schema.json"),
        Which::Attestation => include_str!("../../schemas/attestation.schema.json"),
        Which::Import => crate::import::MONOMIAL_SCHEMA,
        Which::Trajectories => crate::import::trajectory::SCHEMA,
        Which::GridPaths => crate::import::grid::SCHEMA,
    }
}

/// Prints the schema on stdout.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    print!("{}", text(args.which));
    Ok(Exit::Ok)
}
