//! The falsification tests' inputs: a bundled scenario by name, the paper
//! robots held far above the sampled-data hint (falsified within a few
//! cases), the straight-line plan a campaign runs on, the default campaign
//! of a number of cases, and a campaign cut into shards.
//!
//! Test tooling (`tests/support/`), not part of the shipped library: included
//! with `#[path]` next to `support/straight_line.rs` (as `mod
//! straight_line`), which it plans with.

#![allow(dead_code)]

use std::path::Path;

use crate::straight_line::straight_line_plan;
use tubecert::falsify::report::CampaignReport;
use tubecert::falsify::{run_campaign, CampaignConfig, Shard};
use tubecert::{Plan, Scenario};

/// The bundled `scenarios/NAME.toml`.
pub fn scenario(name: &str) -> Scenario {
    let path = format!("{}/scenarios/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    tubecert::scenario::load(Path::new(&path)).expect("bundled scenario")
}

/// The paper's robots with every agent's sample period set far above the
/// §3.3 hint `h < w_min²/(8 g_max κ)` (0.4² / (8·√2) ≈ 0.014 s): every
/// agent is falsified within a few cases.
pub fn robots_with_long_hold() -> Scenario {
    let mut sc = scenario("paper-robots-2d");
    for a in &mut sc.agents {
        a.sample_period = Some(0.5);
    }
    sc
}

/// The straight-line plan the campaigns run on (3 segments, degree 2).
pub fn plan(sc: &Scenario) -> Plan {
    straight_line_plan(sc, 3, 2).expect("straight-line plan")
}

/// The default campaign with `n` cases per agent.
pub fn cases(n: u32) -> CampaignConfig {
    CampaignConfig {
        cases: n,
        ..CampaignConfig::default()
    }
}

/// The `n` shards of the campaign `cfg`, each run on its own.
pub fn shards(sc: &Scenario, p: &Plan, cfg: &CampaignConfig, n: u32) -> Vec<CampaignReport> {
    (1..=n)
        .map(|index| {
            let cfg = CampaignConfig {
                shard: Shard { index, count: n },
                ..cfg.clone()
            };
            run_campaign(sc, p, &cfg, None).expect("a shard runs")
        })
        .collect()
}
