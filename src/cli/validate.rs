//! `tubecert validate SCENARIO...`

use std::path::PathBuf;

use super::{Exit, Format};
use crate::scenario;
use crate::term::{errln, outln};

/// Arguments of `validate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario files (TOML or JSON).
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Print nothing for valid files.
    #[arg(long)]
    pub quiet: bool,
}

/// Validates every file and reports each; exit 0 only if all are valid.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let mut exit = Exit::Ok;
    let mut reports = Vec::new();
    for path in &args.scenarios {
        match scenario::load(path) {
            Ok(s) => {
                if args.format == Format::Human && !args.quiet {
                    outln!(
                        "{}: valid ({}, {}, dimension {}, horizon {} s, sha256 {})",
                        path.display(),
                        crate::words::count(s.agents.len() as u64, "agent"),
                        crate::words::count(s.obstacles.len() as u64, "obstacle"),
                        s.dimension,
                        s.horizon,
                        s.canonical_sha256()
                    );
                }
                reports.push(serde_json::json!({
                    "file": path.display().to_string(),
                    "valid": true,
                    "name": s.name,
                    "sha256": s.canonical_sha256(),
                }));
            }
            Err(e) => {
                exit = Exit::BadInput;
                let issues = e.issues();
                if args.format == Format::Human {
                    for i in &issues {
                        errln!("{}: {i}", path.display());
                    }
                }
                reports.push(serde_json::json!({
                    "file": path.display().to_string(),
                    "valid": false,
                    "errors": issues.iter().map(|i| serde_json::json!({"path": i.path, "rule": i.rule})).collect::<Vec<_>>(),
                }));
            }
        }
    }
    if args.format == Format::Json {
        println!(
            "{}",
            serde_json::to_string_pretty(
                &serde_json::json!({ "format": "tubecert-validate/v1", "files": reports })
            )?
        );
    }
    Ok(exit)
}
