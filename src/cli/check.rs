//! `tubecert check SCENARIO PLAN.json`: every obligation of docs/design.md §3.3, its
//! verdict, the side conditions, and an exit code (0 certified, 1 refuted or
//! `conditions-fail` — every obligation certified but a controller side
//! condition fails —, 3 inconclusive or a side condition undecided, 2 bad
//! input).
//!
//! Human output: one line per refuted or inconclusive obligation, warnings for
//! failed side conditions, and a summary line (on stdout). Pairs separated by
//! the piece sweep are one obligation, `pairs/broad` (counted in the summary
//! as pairs in bulk); only the sweep's candidate pairs have their own
//! `pair/<a>/<b>` obligation, so the output, the JSON report and the JUnit
//! file grow with the agents plus the candidates, not with all pairs.
//!
//! `--junit FILE`: JUnit XML ([`crate::junit`]) with one `<testcase>` per
//! obligation (classname `tubecert.check.<kind>`, name = obligation id);
//! refuted and inconclusive obligations carry a
//! `<failure type="refuted|inconclusive">`; then one `<testcase>` per side
//! condition (classname `tubecert.check.side-condition`, name
//! `side/<agent>/input` or `side/<agent>/sampling`), failing with
//! `side-condition-fails` or `side-condition-undecided` unless it holds.
//!
//! `--threads N` (default: all cores) changes only the speed: the output is
//! the same for every count.
//!
//! `--format json` writes one JSON document, format `tubecert-check/v1`:
//!
//! ```json
//! {
//!   "format": "tubecert-check/v1",
//!   "scenario": "head-on-swap",
//!   "scenario_sha256": "<hex>",
//!   "settings": {"max_depth": 40, "min_slab": 1e-9, "max_slabs": 100000,
//!                "max_work": 250000000, "conflict_resolution": 0.01},
//!   "verdict": "certified | refuted | conditions-fail | inconclusive",
//!   "summary": {"obligations": 13, "certified": 12, "refuted": 1,
//!               "inconclusive": 0, "pairs": 1, "narrow_pairs": 1,
//!               "bulk_pairs": 0, "slabs": 230, "work": 51200},
//!   "obligations": [
//!     {"id": "pairs/broad", "kind": "pairs", "agents": ["west", "east"],
//!      "window": [0.0, 60.0], "verdict": "certified", "slabs": 0, "work": 0,
//!      "witness": {"by": "sweep", "max_piece": 2.0, "pieces": 64,
//!                  "candidates": 1, "pairs": 0}},
//!     {"id": "pair/west/east", "kind": "pair", "agents": ["west", "east"],
//!      "window": [0.0, 60.0], "verdict": "certified", "slabs": 9, "work": 1152,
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
//! `quality` holds the plan-quality figures of [`crate::quality`] (per agent
//! the arrival and its lower bound; SoA, makespan and their ratios to the
//! lower bounds; docs/formats.md §6); the human output prints them on one
//! line before the summary (not with `--quiet`).

use std::io::Write;
use std::path::PathBuf;

use anyhow::Context;

use super::{Exit, Format};
use crate::check::{self, side::Status, CheckReport, ObligationResult, Overall, Settings, Verdict};
use crate::junit;
use crate::plan::Plan;
use crate::term::outln;
use crate::words::number;

/// Arguments of `check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML or JSON).
    pub scenario: PathBuf,
    /// Plan file (`tubecert-plan/v1` JSON).
    #[arg(value_name = "PLAN", required_unless_present = "plan_flag")]
    pub plan: Option<PathBuf>,
    /// The plan file as a flag, as `certify --plan` takes it (instead of the
    /// second argument).
    #[arg(long = "plan", value_name = "PLAN", conflicts_with = "plan")]
    pub plan_flag: Option<PathBuf>,
    /// `--format` and `--junit`.
    #[command(flatten)]
    pub results: super::ResultArgs,
    /// Human output: only the summary line.
    #[arg(long)]
    pub quiet: bool,
    /// The checker's limits.
    #[command(flatten)]
    pub limits: Limits,
    /// Threads (default: all cores); the report is the same for every count.
    #[command(flatten)]
    pub threads: super::threads::Threads,
}

/// The checker's limits (`check`, `certify`, `gate`).
#[derive(Debug, Clone, clap::Args)]
pub struct Limits {
    /// Largest bisection depth.
    #[arg(long, default_value_t = Settings::default().max_depth)]
    pub max_depth: u32,
    /// Smallest slab (seconds) that is still bisected.
    #[arg(long, default_value_t = Settings::default().min_slab)]
    pub min_slab: f64,
    /// Most slabs examined per obligation.
    #[arg(long, default_value_t = Settings::default().max_slabs)]
    pub max_slabs: u64,
    /// Most work per obligation, in kernel work units (`check::Settings::max_work`;
    /// at most 2^53, so that certificates record it exactly).
    #[arg(long, default_value_t = Settings::default().max_work)]
    pub max_work: u64,
}

impl Limits {
    /// The checker settings, or the message for a bad `--min-slab`.
    pub fn settings(&self) -> Result<Settings, String> {
        if !(self.min_slab.is_finite() && self.min_slab >= 0.0) {
            return Err("--min-slab must be a non-negative number".into());
        }
        // canonical JSON (RFC 8785) writes numbers as doubles: larger counts
        // would not be recorded exactly in a certificate
        const EXACT: u64 = 1 << 53;
        if self.max_work > EXACT {
            return Err(format!("--max-work must be at most 2^53 = {EXACT}"));
        }
        if self.max_slabs > EXACT {
            return Err(format!("--max-slabs must be at most 2^53 = {EXACT}"));
        }
        Ok(Settings {
            max_depth: self.max_depth,
            min_slab: self.min_slab,
            max_slabs: self.max_slabs,
            max_work: self.max_work,
            ..Settings::default()
        })
    }
}

/// Runs the checker and reports (on `--threads` threads).
pub fn run(args: Args) -> anyhow::Result<Exit> {
    args.threads.run(|| run_on_threads(args))
}

fn run_on_threads(args: Args) -> anyhow::Result<Exit> {
    // clap requires one of the two and refuses both
    let Some(plan_path) = args.plan.as_deref().or(args.plan_flag.as_deref()) else {
        return super::refuse("tubecert: check: give the plan (PLAN or --plan PLAN)");
    };
    let mut outputs = crate::output::Outputs::new();
    outputs
        .input("the scenario", &args.scenario)
        .input("the plan", plan_path);
    args.results.junit.claim(&mut outputs)?;
    // A plan that every scenario accepts is read beside the scenario
    // (`Plan::load_for_any`); any other, or one that does not read, after
    // it, for the scenario's size, as before: the same plan or error.
    let (scenario, early) = rayon::join(
        || super::load_scenario(&args.scenario, "tubecert: "),
        || Plan::load_for_any(plan_path),
    );
    let Some(scenario) = scenario else {
        return Ok(Exit::BadInput);
    };
    // A plan may be larger for a scenario of many agents (plan::max_plan_bytes).
    let plan = match early.map_or_else(|| Plan::load_for(plan_path, scenario.agents.len()), Ok) {
        Ok(p) => p,
        Err(e) => return super::refuse(format_args!("tubecert: {}: {e}", plan_path.display())),
    };
    let settings = match args.limits.settings() {
        Ok(s) => s,
        Err(e) => return super::refuse(format_args!("tubecert: {e}")),
    };
    let clock = std::time::Instant::now();
    // the plan-quality figures and the scenario's hash do not depend on the
    // check: computed beside it, on the same threads (each is
    // deterministic, whatever the schedule)
    let json = matches!(args.results.format, Format::Json);
    let (report, (quality, sha256)) = rayon::join(
        || check::check(&scenario, &plan, &settings),
        || {
            let quality = crate::quality::Quality::of(&scenario, &plan);
            (quality, json.then(|| scenario.canonical_sha256()))
        },
    );
    let report = match report {
        Ok(r) => r,
        Err(e) => return super::refuse(format_args!("tubecert: {}: {e}", plan_path.display())),
    };
    match args.results.format {
        Format::Human => {
            if !args.quiet {
                outln!("{}", quality.summary_line());
            }
            print_human(&report, args.quiet)
        }
        Format::Json => {
            let sha256 = sha256.unwrap_or_else(|| scenario.canonical_sha256());
            let mut head = head_json(&report, &scenario.name, &sha256);
            head.insert(
                "quality".into(),
                serde_json::to_value(&quality).context("writing JSON")?,
            );
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            write_json(&mut out, head, &report.results).context("writing JSON")?;
            writeln!(out).context("writing JSON")?;
            out.flush().context("writing JSON")?;
        }
    }
    args.results.junit.write(&[junit_suite(
        "check",
        &report,
        &scenario.name,
        Some(&args.scenario),
        clock.elapsed().as_secs_f64(),
    )])?;
    Ok(CheckVerdict::of(&report).exit())
}

fn fmt_box(lo: &[f64], hi: &[f64]) -> String {
    let dims: Vec<String> = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| format!("[{}, {}]", number(*a), number(*b)))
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
                number(ce.time),
                ce.reason,
                boxes.join("; ")
            ))
        }
        Verdict::Inconclusive(w) => Some(format!(
            "INCONCLUSIVE {}: window [{}, {}] s not decided ({} slab(s) unresolved within the limits; {} slab(s), {} work units spent){}",
            r.obligation.id,
            number(w.t0),
            number(w.t1),
            w.count,
            r.slabs,
            r.work,
            r.budget.as_deref().map(|why| format!(": {why}")).unwrap_or_default()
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
                outln!("{line}");
            }
        }
        for s in &report.side_conditions {
            let input = s.input.as_ref().map(|i| {
                (
                    i.status,
                    format!(
                        "input bound: g_min*u = {} vs drift + disturbance + wall speed = {}",
                        number(i.available),
                        number(i.needed)
                    ),
                )
            });
            let sampling = s.sampling.as_ref().map(|h| {
                (
                    h.status,
                    format!(
                        "sample period {} s is not below w_min^2/(8 g_max kappa) = {} s",
                        number(h.sample_period),
                        number(h.limit)
                    ),
                )
            });
            for (status, what) in [input, sampling].into_iter().flatten() {
                if status != Status::Holds {
                    outln!("side condition {}: {what} ({})", s.agent, status.name());
                }
            }
        }
    }
    let (c, f, i) = counts(report);
    outln!(
        "{}: {c} certified, {f} refuted, {i} inconclusive; {}: {} in bulk (pairs/broad), {} checked one by one; {} slabs; verdict {}",
        crate::words::count(report.results.len() as u64, "obligation"),
        crate::words::count(report.stats.pairs, "pair"),
        report.stats.pairs - report.stats.narrow_pairs,
        report.stats.narrow_pairs,
        report.stats.slabs,
        overall_name(report)
    );
}

/// The whole report as the `tubecert-check/v1` JSON document.
pub fn to_json(report: &CheckReport, scenario: &str, sha256: &str) -> serde_json::Value {
    let mut doc = head_json(report, scenario, sha256);
    doc.insert(
        "obligations".into(),
        report
            .results
            .iter()
            .map(ObligationResult::to_json)
            .collect(),
    );
    serde_json::Value::Object(doc)
}

/// Writes the document of [`to_json`] (with `head`'s members, which may add
/// some) as `serde_json::to_string_pretty` would, without building the tree
/// of every obligation: the records are built, written and dropped
/// [`RECORD_BLOCK`] at a time, so memory does not grow with the report.
///
/// A block's records are built and printed in parallel, in runs, and
/// written in order between the document's other members: the same bytes
/// for every thread count.
pub fn write_json(
    out: &mut impl Write,
    head: serde_json::Map<String, serde_json::Value>,
    results: &[ObligationResult],
) -> serde_json::Result<()> {
    write_json_in_blocks(out, head, results, RECORD_BLOCK)
}

/// [`write_json`] with blocks of `block` records.
fn write_json_in_blocks(
    out: &mut impl Write,
    head: serde_json::Map<String, serde_json::Value>,
    results: &[ObligationResult],
    block: usize,
) -> serde_json::Result<()> {
    use rayon::prelude::*;
    // the document without its records: `"obligations": []` is the only
    // member at that indent (two spaces) with that key
    let head = &head;
    let frame = serde_json::to_vec_pretty(&Streamed { head, results: &[] })?;
    const MEMBER: &[u8] = b"\n  \"obligations\": [";
    let at: Vec<usize> = frame
        .windows(MEMBER.len() + 1)
        .enumerate()
        .filter(|(_, w)| w[..MEMBER.len()] == *MEMBER && w[MEMBER.len()] == b']')
        .map(|(i, _)| i + MEMBER.len())
        .collect();
    let (&[at], false) = (&at[..], results.is_empty()) else {
        // no records (the frame is the document) or no single place for them
        return serde_json::to_writer_pretty(out, &Streamed { head, results });
    };
    let io = serde_json::Error::io;
    out.write_all(&frame[..at]).map_err(io)?;
    // a run of records is printed as the document of those records alone,
    // `{"obligations": [...]}`: between its list's brackets are the bytes
    // the whole document has for them (the same depth), the first record
    // without the `,` that separates it from the record before it
    let empty = serde_json::Map::new();
    const OPEN: &[u8] = b"{\n  \"obligations\": [";
    const CLOSE: &[u8] = b"\n  ]\n}";
    for (b, records) in results.chunks(block.max(1)).enumerate() {
        let runs: Vec<Vec<u8>> = records
            .par_chunks(RECORD_RUN)
            .map(|run| {
                serde_json::to_vec_pretty(&Streamed {
                    head: &empty,
                    results: run,
                })
            })
            .collect::<serde_json::Result<_>>()?;
        for (i, text) in runs.iter().enumerate() {
            let inner = text
                .strip_prefix(OPEN)
                .and_then(|t| t.strip_suffix(CLOSE))
                .ok_or_else(|| io(std::io::Error::other("a run of records printed otherwise")))?;
            if b > 0 || i > 0 {
                out.write_all(b",").map_err(io)?;
            }
            out.write_all(inner).map_err(io)?;
        }
    }
    out.write_all(b"\n  ").map_err(io)?;
    out.write_all(&frame[at..]).map_err(io)
}

/// Records [`write_json`] builds and prints at once (memory, not bytes).
pub const RECORD_BLOCK: usize = 2048;

/// Records one task of [`write_json`] prints (work, not bytes).
const RECORD_RUN: usize = 64;

/// The document's members in key order (serde_json's maps are sorted), the
/// obligations serialized one by one in place of theirs.
struct Streamed<'a> {
    head: &'a serde_json::Map<String, serde_json::Value>,
    results: &'a [ObligationResult],
}

impl serde::Serialize for Streamed<'_> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        struct Records<'a>(&'a [ObligationResult]);
        impl serde::Serialize for Records<'_> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.collect_seq(self.0.iter().map(ObligationResult::to_json))
            }
        }
        const KEY: &str = "obligations";
        let mut map = s.serialize_map(Some(self.head.len() + 1))?;
        let mut pending = true;
        for (k, v) in self.head {
            if pending && k.as_str() > KEY {
                map.serialize_entry(KEY, &Records(self.results))?;
                pending = false;
            }
            map.serialize_entry(k, v)?;
        }
        if pending {
            map.serialize_entry(KEY, &Records(self.results))?;
        }
        map.end()
    }
}

/// Every member of [`to_json`] but `obligations`.
pub fn head_json(
    report: &CheckReport,
    scenario: &str,
    sha256: &str,
) -> serde_json::Map<String, serde_json::Value> {
    let (c, f, i) = counts(report);
    let serde_json::Value::Object(head) = serde_json::json!({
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
            "bulk_pairs": report.stats.pairs - report.stats.narrow_pairs,
            "slabs": report.stats.slabs,
            "work": report.stats.work,
        },
        "side_conditions": report.side_conditions,
    }) else {
        unreachable!("a JSON object literal")
    };
    head
}

/// The `check` results as a JUnit suite `COMMAND/SCENARIO`: one test case
/// per obligation (`tubecert.COMMAND.<kind>`; refuted and inconclusive →
/// failure of that type) and one per side condition
/// (`tubecert.COMMAND.side-condition`, named `side/<agent>/input` or
/// `side/<agent>/sampling`; failing or undecided → failure of type
/// `side-condition-fails` / `side-condition-undecided`).
pub fn junit_suite(
    command: &str,
    report: &CheckReport,
    scenario: &str,
    file: Option<&std::path::Path>,
    seconds: f64,
) -> junit::Suite {
    let mut suite = junit::Suite::new(command, scenario);
    suite.file = file.map(|f| f.display().to_string());
    suite.time = seconds;
    suite
        .properties
        .push(("verdict".into(), overall_name(report)));
    for r in &report.results {
        let outcome = match (&r.verdict, describe(r)) {
            (Verdict::Certified(_), _) | (_, None) => junit::Outcome::Passed,
            (Verdict::Refuted(_), Some(msg)) => junit::Outcome::Failure {
                kind: "refuted".into(),
                message: msg,
                detail: serde_json::to_string_pretty(&r.to_json()).unwrap_or_default(),
            },
            (Verdict::Inconclusive(_), Some(msg)) => junit::Outcome::Failure {
                kind: "inconclusive".into(),
                message: msg,
                detail: serde_json::to_string_pretty(&r.to_json()).unwrap_or_default(),
            },
        };
        suite.cases.push(junit::Case::new(
            command,
            r.obligation.kind.name(),
            &r.obligation.id,
            outcome,
        ));
    }
    for (name, status, msg) in crate::explain::side_cases(&report.side_conditions) {
        let outcome = if status == Status::Holds {
            junit::Outcome::Passed
        } else {
            junit::Outcome::Failure {
                kind: format!("side-condition-{}", status.name()),
                message: msg.clone(),
                detail: String::new(),
            }
        };
        let mut case = junit::Case::new(command, "side-condition", &name, outcome);
        case.output = msg;
        suite.cases.push(case);
    }
    suite
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streamed report is the tree's pretty text byte for byte, on every
    /// hand-written plan (certified, refuted, inconclusive, windows,
    /// obstacles) and with `quality` added as the CLI adds it.
    #[test]
    fn streamed_report_is_the_pretty_tree_byte_for_byte() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/plans");
        let expected: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("expected.json")).expect("expected.json"),
        )
        .expect("JSON");
        let cases = expected["cases"].as_array().expect("cases");
        assert!(cases.len() >= 5);
        for case in cases {
            let sc = crate::scenario::load(&dir.join(case["scenario"].as_str().unwrap())).unwrap();
            let plan = Plan::load(&dir.join(case["plan"].as_str().unwrap())).unwrap();
            let report = check::check(&sc, &plan, &Settings::default()).unwrap();
            let quality = serde_json::to_value(crate::quality::Quality::of(&sc, &plan)).unwrap();
            let mut tree = to_json(&report, &sc.name, "ab");
            tree["quality"] = quality.clone();
            let mut head = head_json(&report, &sc.name, "ab");
            head.insert("quality".into(), quality);
            // in blocks of every size up to the records and beyond
            let pretty = serde_json::to_string_pretty(&tree).unwrap();
            for block in [1, 2, 3, 7, RECORD_BLOCK] {
                let mut streamed = Vec::new();
                write_json_in_blocks(&mut streamed, head.clone(), &report.results, block).unwrap();
                assert_eq!(
                    String::from_utf8(streamed).unwrap(),
                    pretty,
                    "{} in blocks of {block}",
                    case["plan"]
                );
            }
            // and without members after `obligations` to place it before
            let mut streamed = Vec::new();
            write_json(&mut streamed, serde_json::Map::new(), &report.results).unwrap();
            let only = serde_json::json!({"obligations": tree["obligations"]});
            assert_eq!(streamed, serde_json::to_vec_pretty(&only).unwrap());
        }
    }
}
