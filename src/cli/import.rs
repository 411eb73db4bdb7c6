//! `tubecert import TUBES.json [--scenario SCENARIO] -o PLAN.json`: polynomial
//! tubes in the monomial basis (layout: [`crate::import`]) converted soundly
//! into a plan.
//!
//! Prints the largest coefficient widening and every join where the source is
//! certainly discontinuous (left as a jump: `check` then refutes
//! `wellformed/<agent>`). Exit `0` converted, `1` converted but with a
//! discontinuous join (the plan is still written), `2` bad input or I/O.

use std::path::PathBuf;

use super::Exit;
use crate::import;
use crate::output::Outputs;
use crate::scenario;
use crate::term::{errln, outln};
use crate::words::number;

/// Arguments of `import`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The tubes in monomial form (`tubecert-import/v1` JSON).
    pub input: PathBuf,
    /// The scenario the plan is for: names and hashes it into the plan and
    /// checks that the plan matches it (agents, dimension, horizon).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Where to write the plan (JSON).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Print nothing but problems.
    #[arg(long)]
    pub quiet: bool,
}

/// Converts, writes the plan, reports widening and discontinuities.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let sc = match &args.scenario {
        Some(p) => match scenario::load(p) {
            Ok(s) => Some(s),
            Err(e) => {
                for i in e.issues() {
                    errln!("{}: {i}", p.display());
                }
                return Ok(Exit::BadInput);
            }
        },
        None => None,
    };
    let mut outputs = Outputs::new();
    outputs.input("the tubes", &args.input);
    if let Some(p) = &args.scenario {
        outputs.input("the scenario (--scenario)", p);
    }
    outputs.claim("the plan (-o)", &args.output)?;
    let imported = match import::load(&args.input, sc.as_ref()) {
        Ok(i) => i,
        Err(e) => {
            errln!("{}: {e}", args.input.display());
            return Ok(Exit::BadInput);
        }
    };
    crate::output::write(&args.output, imported.plan.to_json_string())?;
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
        outln!(
            "{}: {} tubes, {} segments imported into {} (largest coefficient widening {}; {} discontinuous joins)",
            args.input.display(),
            imported.plan.tubes.len(),
            imported
                .plan
                .tubes
                .iter()
                .map(|t| t.segments().len())
                .sum::<usize>(),
            args.output.display(),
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
