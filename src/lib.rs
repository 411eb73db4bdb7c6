//! # tubecert
//!
//! Spatiotemporal tubes for teams of robots and drones: synthesis, negotiation
//! free of collisions, and **certification** — rigorous continuous-time checks
//! in outward-rounded interval arithmetic, a falsification campaign against the
//! tube-following controller, and signed JSON certificates.
//!
//! ## Trust model
//! The trusted path is small and never believes the producers. Its core is
//! what an auditor must read to believe a certificate: every file that
//! [`cert::verify`], the witness checker it runs with
//! ([`cert::obligations`]) and [`check`] reach through their paths, counted
//! in code lines (no blank lines, comments or unit tests).
//! `tests/architecture.rs` computes it — how a path names a file is
//! documented there — prints the file list, fails above its budget of 5,883
//! code lines (lowered as the core shrinks; issue 23's target is 6,000), and fails
//! when this table or that budget is not its figures
//! (`cargo test --release --test architecture -- --nocapture`):
//!
//! <!-- trusted-core:begin -->
//! | module | files | code lines |
//! |---|---|---|
//! | `canonical` | 3 | 705 |
//! | `cert` | 5 | 1,028 |
//! | `check` | 10 | 1,919 |
//! | `geometry` | 1 | 133 |
//! | `input` | 1 | 74 |
//! | `interval` | 2 | 324 |
//! | `json` | 1 | 390 |
//! | `plan` | 1 | 397 |
//! | `poly` | 1 | 176 |
//! | `scenario` | 5 | 478 |
//! | `term` | 1 | 57 |
//! | `tube` | 1 | 202 |
//! | **total** | **32** | **5,883** |
//! <!-- trusted-core:end -->
//!
//! [`geometry`] (shape types) and [`scenario`] are the validated input the
//! trusted path reads; their floating-point helpers are advice that the
//! checker re-proves.
//!
//! Producers — synthesis, negotiation, the controller, falsification — may use
//! floating point, heuristics and solvers; every safety claim is
//! re-established by the checker from the plan alone. [`pipeline`] runs them
//! in order (plan, certify, demo) for the CLI.
//!
//! The modules form layers without cycles: `docs/architecture.md` in the
//! repository has the table of which module may import which, and
//! `tests/architecture.rs` enforces it. File formats: `docs/formats.md`.
//!
//! ## Formats
//! - scenarios (`tubecert-scenario/v1`, TOML or JSON): [`scenario`];
//! - plans (`tubecert-plan/v1`, JSON): [`plan`];
//! - canonical JSON for hashing and signing: [`canonical`].

#![forbid(unsafe_code)]
#![warn(missing_docs)]

// Lets the test tooling in `tests/support/` (written against the public
// `tubecert::` paths) be included in this crate's own unit tests.
#[cfg(test)]
extern crate self as tubecert;

pub mod canonical;
pub mod cert;
pub mod check;
pub mod cli;
pub mod control;
pub mod explain;
pub mod falsify;
pub mod geometry;
pub mod import;
pub mod input;
pub mod interval;
pub mod json;
pub mod junit;
pub mod negotiate;
pub mod nonfinite;
pub mod output;
pub mod pipeline;
pub mod plan;
pub mod poly;
pub mod progress;
pub mod proofs;
pub mod quality;
pub mod report;
pub mod scenario;
pub mod synth;
pub mod term;
pub mod text;
pub mod tube;
pub mod words;

pub use interval::{IBox, Interval};
pub use plan::Plan;
pub use poly::Bernstein;
pub use scenario::Scenario;
pub use tube::{Segment, Tube};
