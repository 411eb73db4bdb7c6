//! The hostile plans of the checker review (issue 12, point 6) against the
//! work budget: writes each (scenario JSON + plan JSON) to a directory, then
//! checks it with the default settings and prints, per plan, the verdict,
//! the slabs and work units of its undecided obligation, the budget, and
//! the wall time (best of `RUNS`, default 3; note the load with `uptime`).
//! Without the budget only `max_slabs` (100,000 slabs per obligation)
//! bounded them: about 57× (degree 32) and 1,000× (hull) the slabs the
//! default budget allows, each slab costing the same.
//!
//!
//! Then the review's windows shape (issue 24 item 1): one agent with N
//! waypoint windows and a tube touching each window's closed edge, every
//! window able to spend the whole per-obligation budget (N = 100 took 325 s
//! before the whole check's budget): per N, the work spent against the
//! shared budget (`Settings::total_work_per_unit × size`), the windows
//! left inconclusive, and the time.
//!
//! Run: `cargo run --release --example hostile_plans [DIR]` (default: a
//! temporary directory). Then `tubecert check DIR/NAME.scenario.json
//! DIR/NAME.plan.json` exits 3.

#[path = "../tests/support/hostile.rs"]
mod hostile;

use std::time::Instant;

use tubecert::check::{self, Settings, Verdict};

/// Checks `plan` `runs` times (at least once): the last report and the best
/// wall time in seconds.
fn best_check(
    scenario: &tubecert::Scenario,
    plan: &tubecert::Plan,
    settings: &Settings,
    runs: usize,
) -> (check::CheckReport, f64) {
    let mut best = f64::INFINITY;
    let mut last = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let r = check::check(scenario, plan, settings).expect("the plan fits its scenario");
        best = best.min(t.elapsed().as_secs_f64());
        last = Some(r);
    }
    (last.expect("at least one run"), best)
}

fn main() {
    let dir = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("tubecert-hostile-plans"));
    std::fs::create_dir_all(&dir).expect("create the output directory");
    let runs: usize = std::env::var("RUNS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(3);
    let settings = Settings::default();
    for (name, (s, p), id) in [
        (
            "degree-32-one-ulp-apart",
            hostile::degree_32_one_ulp_apart(),
            "pair/a0/a1",
        ),
        (
            "hull-1000-one-ulp-away",
            hostile::hull_one_ulp_away(),
            "obstacle/a0/wall",
        ),
    ] {
        let sp = dir.join(format!("{name}.scenario.json"));
        let pp = dir.join(format!("{name}.plan.json"));
        std::fs::write(&sp, s.to_json_value().to_string()).expect("write the scenario");
        p.save(&pp).expect("write the plan");
        let (r, best) = best_check(&s, &p, &settings, runs);
        let ob = r
            .results
            .iter()
            .find(|x| x.obligation.id == id)
            .expect("the hostile obligation");
        let unresolved = match &ob.verdict {
            Verdict::Inconclusive(w) => w.count,
            _ => 0,
        };
        println!(
            "{name}: overall {:?}; {id} {} ({unresolved} slabs unresolved), {} slabs, {} work units of {} ({:.0}%); check {best:.2} s (best of {runs}); files {} ({} bytes) and {} ({} bytes)",
            r.overall(),
            ob.verdict.name(),
            ob.slabs,
            ob.work,
            settings.max_work,
            100.0 * ob.work as f64 / settings.max_work as f64,
            sp.display(),
            std::fs::metadata(&sp).map(|m| m.len()).unwrap_or(0),
            pp.display(),
            std::fs::metadata(&pp).map(|m| m.len()).unwrap_or(0),
        );
    }
    for n in [100, 1000] {
        let (s, p) = hostile::windows_touching(n);
        let (r, best) = best_check(&s, &p, &settings, runs);
        let problem = check::Problem::new(&s, &p).expect("the plan fits");
        let total = check::shared_budget(&problem, &settings, r.results.len()).unwrap_or(0);
        let inconclusive = r
            .results
            .iter()
            .filter(|x| matches!(x.verdict, Verdict::Inconclusive(_)))
            .count();
        println!(
            "windows-touching-{n}: overall {:?}; {} obligations, {inconclusive} inconclusive; work {} units of the shared budget {total} ({:.0}%); check {best:.2} s (best of {runs})",
            r.overall(),
            r.results.len(),
            r.stats.work,
            100.0 * r.stats.work as f64 / total.max(1) as f64,
        );
    }
}
