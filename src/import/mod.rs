//! `tubecert import`: what other tools write, converted soundly into
//! tubecert plans and scenarios, so that `check` can certify or refute any
//! planner's output (docs/formats.md §7 has the formats and their
//! semantics; docs/temporal.md the monomial layout).
//!
//! One file per input format:
//!
//! | file | input | output |
//! |---|---|---|
//! | [`monomial`] | `tubecert-import/v1`: polynomial tubes in the monomial basis | plan |
//! | [`trajectory`] | timestamped trajectories, CSV `agent,t,x,y[,z]` or `tubecert-trajectories/v1` JSON | plan |
//! | [`grid`] | grid MAPF solutions: the LaCAM / PIBT text, or `tubecert-grid-paths/v1` JSON | plan |
//! | [`movingai`] | a MovingAI `.map` + `.scen` pair | scenario |
//!
//! [`linear`] holds the one conversion of piecewise-linear trajectories
//! into tubes that trajectories and grid solutions share; `error` the
//! result and error types; [`write_json`] writes an imported plan as a
//! stream, one segment a line.
//!
//! Every imported tube is an ordinary plan tube: the plan says nothing
//! about where it came from, so every command that reads plans (`check`,
//! `certify`, a repair that keeps some tubes) takes it as it is.

mod error;
pub mod grid;
pub mod linear;
pub mod monomial;
pub mod movingai;
mod output;
pub mod trajectory;

use std::path::Path;

pub use error::{Discontinuity, ImportError, Imported};
pub use monomial::{
    convert, load, parse, RawImport, RawImportSegment, RawImportTube, TimeBase, IMPORT_FORMAT,
    MAX_IMPORT_BYTES,
};
pub use output::write_json;

/// JSON Schema of `tubecert-import/v1` (`tubecert schema import`).
pub const MONOMIAL_SCHEMA: &str = include_str!("import.schema.json");

/// What an input file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum InputFormat {
    /// `tubecert-import/v1` JSON: polynomial tubes in the monomial basis.
    Monomial,
    /// Trajectories as CSV, `agent,t,x,y[,z]` with a header.
    Csv,
    /// `tubecert-trajectories/v1` JSON.
    Trajectories,
    /// A grid solution as LaCAM / PIBT write it (`solution=`, then `k:(x,y),...`).
    Grid,
    /// `tubecert-grid-paths/v1` JSON.
    GridPaths,
}

impl InputFormat {
    /// The format of `path`: `.csv`, or text whose first line has a column
    /// `agent`, is CSV; JSON (`.json`, or text that starts with `{`) by its
    /// `format` tag; anything else a grid solution text. `head` is the
    /// file's first bytes.
    pub fn detect(path: &Path, head: &[u8]) -> Result<InputFormat, ImportError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        let text = String::from_utf8_lossy(head);
        let json = ext.as_deref() == Some("json")
            || text
                .trim_start_matches('\u{feff}')
                .trim_start()
                .starts_with('{');
        // a CSV header names the agent column first or later: `agent,t,x,y`
        let first = text
            .trim_start_matches('\u{feff}')
            .lines()
            .next()
            .unwrap_or("");
        let header = first
            .split(',')
            .any(|c| c.trim().trim_matches('"') == "agent");
        if ext.as_deref() == Some("csv") || (!json && header) {
            return Ok(InputFormat::Csv);
        }
        if !json {
            return Ok(InputFormat::Grid);
        }
        // the tag is read from the head; its value decides
        for (tag, format) in [
            (IMPORT_FORMAT, InputFormat::Monomial),
            (trajectory::TRAJECTORIES_FORMAT, InputFormat::Trajectories),
            (grid::GRID_PATHS_FORMAT, InputFormat::GridPaths),
        ] {
            if text.contains(&format!("\"{tag}\"")) {
                return Ok(format);
            }
        }
        Err(ImportError::Invalid {
            path: "format".into(),
            message: format!(
                "no known format tag near the top of the file: expected {IMPORT_FORMAT:?}, {:?} or {:?} (or pass --input-format)",
                trajectory::TRAJECTORIES_FORMAT,
                grid::GRID_PATHS_FORMAT
            ),
        })
    }
}
