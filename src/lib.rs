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
//! | `cert` verification | signature, hashes, witness re-check (TRUSTED) |
//!
//! Producers — [`scenario`] validation, synthesis, negotiation, falsification —
//! may use floating point, heuristics and solvers; every safety claim is
//! re-established by the checker from the plan alone.
//!
//! ## Formats
//! - scenarios (`tubecert-scenario/v1`, TOML or JSON): [`scenario`];
//! - plans (`tubecert-plan/v1`, JSON): [`plan`];
//! - canonical JSON for hashing and signing: [`cert::canonical`].

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cert;
pub mod check;
pub mod cli;
pub mod control;
pub mod falsify;
pub mod geometry;
pub mod input;
pub mod interval;
pub mod json;
pub mod negotiate;
pub mod nonfinite;
pub mod plan;
pub mod poly;
pub mod proofs;
pub mod report;
pub mod scenario;
pub mod synth;
pub mod term;
pub mod tube;

pub use interval::{IBox, Interval};
pub use plan::Plan;
pub use poly::Bernstein;
pub use scenario::Scenario;
pub use tube::{Segment, Tube};
