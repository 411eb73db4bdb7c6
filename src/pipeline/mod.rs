//! Orchestration (UNTRUSTED): the library calls behind `tubecert plan`,
//! `certify` and `demo`, which run the producers and the trusted checker in
//! order and hand the results to the CLI, which only parses arguments and
//! prints.
//!
//! | module | runs |
//! |---|---|
//! | [`mod@plan`] | synthesis of every agent, then negotiation ([`plan_scenario`]) |
//! | [`certify`] | check, falsification campaign, certificate body, signature |
//! | [`demo`] | plan → certify → verify from the file → report, on the embedded scenario |
//!
//! This is the top layer below the CLI (see `docs/architecture.md`): nothing
//! but `cli` imports it, and `cert` keeps only the format, signing, keys and
//! the trusted verification.

pub mod certify;
pub mod demo;
pub mod plan;
pub mod repair;

pub use plan::{plan_scenario, plan_steps, plan_steps_with_progress, Planned, Synthesized};
