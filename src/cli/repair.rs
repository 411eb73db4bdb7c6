//! `tubecert plan S --from PLAN.json -o REPAIRED.json`: repair a given plan
//! (an imported one, or an earlier plan) instead of planning from scratch
//! ([`crate::pipeline::repair`]). The tubes in no refuted or inconclusive
//! obligation are kept byte for byte; the other agents are planned again
//! around them; the result is checked. Prints (or, with `--format json`,
//! reports in the summary's `repair` member) which agents were kept, which
//! were re-planned and which of those joined because they were in the way.
//!
//! Exit 0 when the repaired plan is certified, 1 when it is refuted or the
//! negotiation failed (the agents named), 3 when it is inconclusive or the
//! time limit stopped it, 2 for bad input (the `--from` file named, with the
//! field).

use std::path::Path;
use std::time::Instant;

use super::negotiation_text::{negotiation_table, stand};
use super::{Exit, Format};
use crate::check::{self, Overall, Verdict};
use crate::negotiate;
use crate::plan::{NegotiationStatus, Plan};
use crate::scenario::Scenario;
use crate::synth::Settings;
use crate::term::{errln, out, outln};

/// Where and how `plan --from` writes and prints.
pub(super) struct Shown<'a> {
    /// The repaired plan (`-o`).
    pub output: &'a Path,
    /// Text or JSON.
    pub format: Format,
    /// Print nothing but problems.
    pub quiet: bool,
}

/// Runs the repair of `from` (see the module doc); the outputs are claimed.
pub(super) fn run(
    args: &Shown,
    scenario: &Scenario,
    from: &Path,
    settings: &Settings,
    nsettings: &negotiate::Settings,
    clock: Instant,
) -> anyhow::Result<Exit> {
    let given = match Plan::load_for(from, scenario.agents.len()) {
        Ok(p) => p,
        Err(e) => return super::refuse(format_args!("tubecert: {}: {e}", from.display())),
    };
    let result = {
        let progress = crate::progress::Progress::start("plan", !args.quiet);
        progress.phase("repairing", Some(scenario.agents.len() as u64), "agent");
        let sink = |p: &negotiate::Progress| stand(&progress, p);
        crate::pipeline::repair::repair_plan(scenario, &given, settings, nsettings, Some(&sink))
    };
    let repair = match result {
        Ok(r) => r,
        Err(e) => return super::refuse(format_args!("tubecert: {}: {e}", from.display())),
    };
    write_repaired(&repair, &given, from, scenario, args.output)?;
    let quality = crate::quality::Quality::of(scenario, &repair.plan);
    let (kept, replanned, widened) = (
        repair.kept(scenario),
        repair.replanned(scenario),
        repair.widened(scenario),
    );
    let overall = repair.after.overall();
    let status = repair.repaired.as_ref().map(|r| r.log.status);
    let left: Vec<String> = {
        let mut v: Vec<String> = repair
            .after
            .results
            .iter()
            .filter(|r| !matches!(r.verdict, Verdict::Certified(_)))
            .flat_map(|r| r.obligation.agents.iter().cloned())
            .collect();
        v.sort();
        v.dedup();
        v
    };
    let overall_name = match overall {
        Overall::Certified => "certified",
        Overall::Refuted => "refuted",
        Overall::Inconclusive => "inconclusive",
    };
    let list = |v: &[String]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    match args.format {
        Format::Human => {
            if !args.quiet {
                outln!(
                    "repair of {}: {} not certified{}",
                    from.display(),
                    crate::words::count(repair.doubted.len() as u64, "obligation"),
                    if repair.doubted.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", repair.doubted.join(", "))
                    }
                );
                if !repair.missing.is_empty() {
                    outln!("  without a tube: {}", repair.missing.join(", "));
                }
                outln!("  kept ({}): {}", kept.len(), list(&kept));
                outln!("  re-planned ({}): {}", replanned.len(), list(&replanned));
                if !widened.is_empty() {
                    outln!(
                        "  of them in the way of the doubted agents, not asked for ({}): {}",
                        widened.len(),
                        list(&widened)
                    );
                }
                if let Some(r) = &repair.repaired {
                    out!("{}", negotiation_table(&r.log));
                }
                outln!("{}", quality.summary_line());
                outln!(
                    "{}: {} agents {} in {:.1} ms, check {overall_name} -> {}",
                    scenario.name,
                    scenario.agents.len(),
                    if repair.repaired.is_some() {
                        "repaired"
                    } else {
                        "already certified, plan unchanged"
                    },
                    clock.elapsed().as_secs_f64() * 1e3,
                    args.output.display()
                );
            }
            if let Some(f) = repair
                .repaired
                .as_ref()
                .and_then(|r| r.log.failure.as_ref())
            {
                errln!(
                    "tubecert: repair negotiation {}: {} (agents {}, window [{}, {}] s)",
                    match status {
                        Some(NegotiationStatus::Unresolved) => "unresolved",
                        _ => "failed",
                    },
                    f.cause,
                    f.agents.join(", "),
                    crate::words::number(f.window[0]),
                    crate::words::number(f.window[1])
                );
            }
            if overall != Overall::Certified {
                errln!(
                    "tubecert: the repaired plan is {overall_name}: agents {}",
                    list(&left)
                );
            }
            let unexamined = repair
                .after
                .results
                .iter()
                .filter(|r| r.budget.as_deref() == Some(check::TIME_LIMIT_REASON))
                .count();
            if unexamined > 0 {
                errln!(
                    "tubecert: the time limit stopped the final check: {} not examined \
                     (run `tubecert check` on the plan for the full verdict)",
                    crate::words::count(unexamined as u64, "obligation")
                );
            }
        }
        Format::Json => {
            let doc = serde_json::json!({
                "format": "tubecert-plan-summary/v1",
                "scenario": scenario.name, "feasible": true,
                "plan": args.output.display().to_string(),
                "negotiation": repair.plan.negotiation, "agents": [],
                "quality": quality,
                "millis": clock.elapsed().as_secs_f64() * 1e3,
                "repair": {
                    "from": from.display().to_string(),
                    "doubted": repair.doubted, "missing": repair.missing,
                    "kept": kept, "replanned": replanned, "widened": widened,
                    "check": overall_name, "left": left,
                },
            });
            println!("{}", serde_json::to_string_pretty(&doc)?);
        }
    }
    Ok(match (overall, status) {
        (Overall::Certified, _) => Exit::Ok,
        (_, Some(NegotiationStatus::Failed)) | (Overall::Refuted, _) => Exit::Failed,
        _ => Exit::Inconclusive,
    })
}

/// Writes the repaired plan: a plan that came back unchanged as the very
/// bytes read (when they still read as it); otherwise in the layout of the
/// given file (one segment a line, as `import` writes, or indented, as
/// `plan` writes), so that the kept tubes' text is the given text.
fn write_repaired(
    repair: &crate::pipeline::repair::Repair,
    given: &Plan,
    from: &Path,
    scenario: &Scenario,
    output: &Path,
) -> anyhow::Result<()> {
    let limit = crate::plan::max_plan_bytes(scenario.agents.len()) as u64;
    let bytes = crate::input::read_bytes(from, limit).ok();
    if repair.repaired.is_none() {
        // Only bytes that read as the plan that was checked.
        let same = bytes.as_deref().filter(|b| {
            std::str::from_utf8(b)
                .ok()
                .and_then(|t| Plan::from_json_str(t).ok())
                .is_some_and(|p| p == *given)
        });
        if let Some(b) = same {
            crate::output::write(output, b)?;
            return Ok(());
        }
    }
    let mark: &[u8] = b"{\"lower\":";
    let one_a_line = bytes
        .as_deref()
        .is_some_and(|b| b.windows(mark.len()).any(|w| w == mark));
    if one_a_line {
        crate::output::write_with(output, |w| {
            crate::import::write_json(&repair.plan, w).map(|_| ())
        })?;
    } else {
        crate::output::write(output, repair.plan.to_json_string())?;
    }
    Ok(())
}
