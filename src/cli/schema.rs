//! `tubecert schema scenario|plan|certificate`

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
}

/// Arguments of `schema`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The format whose JSON Schema to print.
    #[arg(value_enum)]
    pub which: Which,
}

/// Prints the schema on stdout.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let text = match args.which {
        Which::Scenario => crate::scenario::SCHEMA,
        Which::Plan => crate::plan::SCHEMA,
        Which::Certificate => crate::cert::model::SCHEMA,
    };
    print!("{text}");
    Ok(Exit::Ok)
}
