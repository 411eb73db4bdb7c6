//! `tubecert check SCENARIO PLAN.json`: every obligation of DESIGN §3.3, its
//! verdict, the side conditions, and an exit code (0 certified, 1 refuted or
//! `conditions-fail` — every obligation certified but a controller side
//! condition fails —, 3 inconclusive or a side condition undecided, 2 bad
//! input).
//!
//! Human output: one line per refuted or inconclusive obligation, warnings for
//! failed side conditions, and a summary line (on stdout).
//!
//! `--junit FILE`: JUnit XML with one `<testcase>` per obligation (classname
//! `tubecert.check.<kind>`, name = obligation id); refuted and inconclusive
//! obligations carry a `<failure type="refuted|inconclusive">`; then one
//! `<testcase>` per side condition (classname
//! `tubecert.check.side-condition`, name `side/<agent>/input` or
//! `side/<agent>/sampling`), failing with `side-condition-fails` or
//! `side-condition-undecided` unless it holds.
//!
//! `--format json` writes one JSON document, format `tubecert-check/v1`:
//!
//! ```json
//! {
//!   "format": "tubecert-check/v1",
//!   "scenario": "head-on-swap",
//!   "scenario_sha256": "<hex>",
//!   "settings": {"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
//!                "conflict_resolution": 0.01},
//!   "verdict": "certified | refuted | conditions-fail | inconclusive",
//!   "summary": {"obligations": 13, "certified": 12, "refuted": 1,
//!               "inconclusive": 0, "pairs": 1, "narrow_pairs": 1, "slabs": 230},
//!   "obligations": [
//!     {"id": "pair/west/east", "kind": "pair", "agents": ["west", "east"],
//!      "window": [0.0, 60.0], "verdict": "certified", "slabs": 9,
//!      "witness": {"by": "slabs", "slabs": [{"t": [0.0, 30.0],
//!                  "sep": {"axis": {"dim": 1, "side": "below"}}}]}},
//!     {"id": "obstacle/west/pillar", …, "verdict": "refuted",
//!      "counterexample": {"time": 27.1, "reason": "…",
//!                         "boxes": [{"of": "west", "lo": […], "hi": […]}, …]}},
//!     {"id": "arena/east", …, "verdict": "inconclusive",
//!      "unresolved": {"t0": 3.2, "t1": 3.3, "pieces": [[3.2, 3.3]], "count": 1}}
//!   ],
//!   "side_conditions": [
//!     {"agent": "west", "wall_speed": 0.31,
//!      "input": {"gain_min": 1.0, "input_bound": 1.0, "drift": 0.0,
//!                "disturbance": 0.02, "available": 1.0, "needed": 0.33,
//!                "status": "holds"},
//!      "sampling": {"sample_period": 0.01, "limit": 0.0012, "status": "fails"}}
//!   ]
//! }
//! ```
//! `input` and `sampling` appear only when the agent has an input bound or a
//! sample period. Witness, counterexample and window formats are those of
//! [`crate::check`]; times are seconds, numbers shortest round-trip.

use std::path::PathBuf;

use anyhow::Context;

use super::{Exit, Format};
use crate::check::{self, side::Status, CheckReport, ObligationResult, Overall, Settings, Verdict};
use crate::plan::Plan;
use crate::report::xml_escape;
use crate::scenario;

/// Arguments of `check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML or JSON).
    pub scenario: PathBuf,
    /// Plan file (`tubecert-plan/v1` JSON).
    pub plan: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    pub format: Format,
    /// Also write JUnit XML (one test case per obligation) to this file.
    #[arg(long, value_name = "FILE")]
    pub junit: Option<PathBuf>,
    /// Human output: only the summary line.
    #[arg(long)]
    pub quiet: bool,
    /// Largest bisection depth.
    #[arg(long, default_value_t = Settings::default().max_depth)]
    pub max_depth: u32,
    /// Smallest slab (seconds) that is still bisected.
    #[arg(long, default_value_t = Settings::default().min_slab)]
    pub min_slab: f64,
    /// Most slabs examined per obligation.
    #[arg(long, default_value_t = Settings::default().max_slabs)]
    pub max_slabs: u64,
}

/// Runs the checker and reports.
pub fn run(args: Args) -> anyhow::Result<Exit> {
    let scenario = match scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            for i in e.issues() {
                eprintln!("tubecert: {}: {i}", args.scenario.display());
            }
            return Ok(Exit::BadInput);
        }
    };
    let plan = match Plan::load(&args.plan) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("tubecert: {}: {e}", args.plan.display());
            return Ok(Exit::BadInput);
        }
    };
    if !(args.min_slab.is_finite() && args.min_slab >= 0.0) {
        eprintln!("tubecert: --min-slab must be a non-negative number");
        return Ok(Exit::BadInput);
    }
    let settings = Settings {
        max_depth: args.max_depth,
        min_slab: args.min_slab,
        max_slabs: args.max_slabs,
        ..Settings::default()
    };
    let report = match check::check(&scenario, &plan, &settings) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("tubecert: {}: {e}", args.plan.display());
            return Ok(Exit::BadInput);
        }
    };
    match args.format {
        Format::Human => print_human(&report, args.quiet),
        Format::Json => {
            let doc = to_json(&report, &scenario.name, &scenario.canonical_sha256());
            println!(
                "{}",
                serde_json::to_string_pretty(&doc).context("writing JSON")?
            );
        }
    }
    if let Some(path) = &args.junit {
        std::fs::write(path, junit(&report, &scenario.name))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(CheckVerdict::of(&report).exit())
}

fn fmt_box(lo: &[f64], hi: &[f64]) -> String {
    let dims: Vec<String> = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| format!("[{a}, {b}]"))
        .collect();
    dims.join(" x ")
}

/// One line describing a verdict that is not certified (`None` if certified).
fn describe(r: &ObligationResult) -> Option<String> {
    match &r.verdict {
        Verdict::Certified(_) => None,
        Verdict::Refuted(ce) => {
            let boxes: Vec<String> = ce.boxes.iter().map(|b| format!("{} {}", b.of, fmt_box(&b.lo, &b.hi))).collect();
            Some(format!(
                "REFUTED {}: at t = {} s: {}; {}",
                r.obligation.id,
                ce.time,
                ce.reason,
                boxes.join("; ")
            ))
        }
        Verdict::Inconclusive(w) => Some(format!(
            "INCONCLUSIVE {}: window [{}, {}] s not decided ({} slab(s) unresolved within the limits)",
            r.obligation.id, w.t0, w.t1, w.count
        )),
    }
}

fn counts(report: &CheckReport) -> (usize, usize, usize) {
    let mut c = (0, 0, 0);
    for r in &report.results {
        match r.verdict {
            Verdict::Certified(_) => c.0 += 1,
            Verdict::Refuted(_) => c.1 += 1,
            Verdict::Inconclusive(_) => c.2 += 1,
        }
    }
    c
}

/// The whole verdict: the obligations' overall verdict, except that when
/// every obligation is certified, a side condition that fails gives
/// `conditions-fail` (exit 1) and one undecided `inconclusive` (exit 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CheckVerdict {
    /// Every obligation certified, every side condition holds.
    Certified,
    /// Some obligation refuted.
    Refuted,
    /// Every obligation certified, but a side condition fails for certain.
    ConditionsFail,
    /// Otherwise.
    Inconclusive,
}

impl CheckVerdict {
    /// The verdict of a report.
    pub fn of(report: &CheckReport) -> CheckVerdict {
        use crate::check::side::{worst, Status as S};
        match (report.overall(), worst(&report.side_conditions)) {
            (Overall::Refuted, _) => CheckVerdict::Refuted,
            (Overall::Certified, S::Fails) => CheckVerdict::ConditionsFail,
            (Overall::Certified, S::Holds) => CheckVerdict::Certified,
            _ => CheckVerdict::Inconclusive,
        }
    }

    /// The word in every output.
    pub fn name(self) -> &'static str {
        match self {
            CheckVerdict::Certified => "certified",
            CheckVerdict::Refuted => "refuted",
            CheckVerdict::ConditionsFail => "conditions-fail",
            CheckVerdict::Inconclusive => "inconclusive",
        }
    }

    /// The exit code.
    pub fn exit(self) -> Exit {
        match self {
            CheckVerdict::Certified => Exit::Ok,
            CheckVerdict::Refuted | CheckVerdict::ConditionsFail => Exit::Failed,
            CheckVerdict::Inconclusive => Exit::Inconclusive,
        }
    }
}

fn overall_name(report: &CheckReport) -> String {
    match CheckVerdict::of(report) {
        CheckVerdict::ConditionsFail => {
            "conditions-fail (tubes certified, controller conditions fail)".to_string()
        }
        v => v.name().to_string(),
    }
}

fn print_human(report: &CheckReport, quiet: bool) {
    if !quiet {
        for r in &report.results {
            if let Some(line) = describe(r) {
                println!("{line}");
            }
        }
        for s in &report.side_conditions {
            if let Some(i) = &s.input {
                if i.status != Status::Holds {
                    println!(
                        "side condition {}: input bound: g_min*u = {} vs drift + disturbance + wall speed = {} ({:?})",
                        s.agent, i.available, i.needed, i.status
                    );
                }
            }
            if let Some(h) = &s.sampling {
                if h.status != Status::Holds {
                    println!(
                        "side condition {}: sample period {} s is not below w_min^2/(8 g_max kappa) = {} s ({:?})",
                        s.agent, h.sample_period, h.limit, h.status
                    );
                }
            }
        }
    }
    let (c, f, i) = counts(report);
    println!(
        "{} obligations: {c} certified, {f} refuted, {i} inconclusive; {} pairs, {} after the broad phase; {} slabs; verdict {}",
        report.results.len(),
        report.stats.pairs,
        report.stats.narrow_pairs,
        report.stats.slabs,
        overall_name(report)
    );
}

/// The whole report as the `tubecert-check/v1` JSON document.
pub fn to_json(report: &CheckReport, scenario: &str, sha256: &str) -> serde_json::Value {
    let (c, f, i) = counts(report);
    serde_json::json!({
        "format": "tubecert-check/v1",
        "scenario": scenario,
        "scenario_sha256": sha256,
        "settings": report.settings,
        "verdict": CheckVerdict::of(report).name(),
        "summary": {
            "obligations": report.results.len(),
            "certified": c,
            "refuted": f,
            "inconclusive": i,
            "pairs": report.stats.pairs,
            "narrow_pairs": report.stats.narrow_pairs,
            "slabs": report.stats.slabs,
        },
        "obligations": report.results.iter().map(ObligationResult::to_json).collect::<Vec<_>>(),
        "side_conditions": report.side_conditions,
    })
}

/// JUnit XML: one test case per obligation.
pub fn junit(report: &CheckReport, scenario: &str) -> String {
    let (_, f, i) = counts(report);
    let side = crate::check::side::cases(&report.side_conditions);
    let side_failures = side
        .iter()
        .filter(|c| c.1 != crate::check::side::Status::Holds)
        .count();
    let n = report.results.len() + side.len();
    let (f, i) = (f + side_failures, i);
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str(&format!(
        "<testsuites name=\"tubecert check\" tests=\"{n}\" failures=\"{}\">\n<testsuite name=\"{}\" tests=\"{n}\" failures=\"{}\" errors=\"0\" skipped=\"0\">\n",
        f + i,
        xml_escape(scenario),
        f + i
    ));
    for r in &report.results {
        let head = format!(
            "  <testcase classname=\"tubecert.check.{}\" name=\"{}\"",
            r.obligation.kind.name(),
            xml_escape(&r.obligation.id)
        );
        match describe(r) {
            None => x.push_str(&format!("{head}/>\n")),
            Some(msg) => x.push_str(&format!(
                "{head}>\n    <failure type=\"{}\" message=\"{}\"/>\n  </testcase>\n",
                r.verdict.name(),
                xml_escape(&msg)
            )),
        }
    }
    for (name, status, msg) in &side {
        let head = format!(
            "  <testcase classname=\"tubecert.check.side-condition\" name=\"{}\"",
            xml_escape(name)
        );
        if *status == crate::check::side::Status::Holds {
            x.push_str(&format!("{head}/>\n"));
        } else {
            x.push_str(&format!(
                "{head}>\n    <failure type=\"side-condition-{}\" message=\"{}\"/>\n  </testcase>\n",
                status.name(),
                xml_escape(msg)
            ));
        }
    }
    x.push_str("</testsuite>\n</testsuites>\n");
    x
}
