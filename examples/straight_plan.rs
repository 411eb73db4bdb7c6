//! Writes a straight-line plan (ignoring obstacles; for exercising the
//! controller, see `tests/support/straight_line.rs`):
//! `cargo run --example straight_plan -- SCENARIO OUT.json [DEGREE] [PIECES]`.

use std::path::PathBuf;

#[path = "../tests/support/straight_line.rs"]
mod straight_line;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        anyhow::bail!("usage: straight_plan SCENARIO OUT.json [DEGREE] [PIECES]");
    }
    let sc = tubecert::scenario::load(&PathBuf::from(&args[0]))?;
    let degree = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(3);
    let pieces = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(2);
    let plan = straight_line::straight_line_plan(&sc, degree, pieces)?;
    plan.save(&PathBuf::from(&args[1]))?;
    println!(
        "wrote {} ({} tubes, degree {degree}, {pieces} motion segments)",
        args[1],
        plan.tubes.len()
    );
    Ok(())
}
