//! # tubecert
//!
//! Spatiotemporal tubes for teams of robots and drones: synthesis, negotiation
//! free of collisions, and **certification** — rigorous continuous-time checks
//! in outward-rounded interval arithmetic, a falsification campaign against the
//! tube-following controller, and signed JSON certificates.
//!
//! ## Trust model
//! The trusted path is small and never believes the producers:
//!
//! | module | role |
//! |---|---|
//! | [`interval`] | outward-rounded interval arithmetic (TRUSTED) |
//! | [`poly`] | Bernstein polynomials with interval coefficients (TRUSTED) |
//! | [`tube`] | tubes as contiguous Bernstein segments (TRUSTED) |
//! | [`check`] | obligations by branch-and-bound (TRUSTED) |
//! | [`cert`] | certificate format, signing, keys; verification: signature, hashes, witness re-check (TRUSTED) |
//! | [`canonical`] | RFC 8785 canonical JSON and SHA-256 (TRUSTED) |
//! | [`json`] | the strict JSON reader (TRUSTED) |
//! | [`plan`] | the plan format and its strict reader (TRUSTED) |
//!
//! About 7,300 lines with their unit tests (interval 550, poly 344, tube
//! 397, check 2,526, cert 2,032, canonical 508, json 488, plan 484;
//! `cargo test --release --test architecture -- --nocapture` prints the
//! current count). [`geometry`] (shape types) and [`scenario`] are the
//! validated input the trusted path reads; their floating-point helpers are
//! advice that the checker re-proves.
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
