//! UNTRUSTED. Running a block of a campaign's cases, [`LANES`] at a time
//! per thread (issue 26).
//!
//! A campaign's cases are issued in blocks, case-major
//! ([`Campaign::run_cases`]). Here a block's jobs are grouped by what the lanes of
//! [`simulate_lanes`] share — the model and whether the loop is sampled —
//! in block order, and each group is worked off by one lane pool per
//! thread, every pool taking the group's next job from a shared cursor when
//! one of its lanes is free. Cases of one agent can cost 15× those of
//! another (a narrower tube means a shorter step); taking jobs one at a
//! time keeps the threads busy to the end of the group.
//!
//! A job is generated ([`super::generate_case`]) when a lane takes it, so
//! no case starts after the time limit, and a case ended by the time limit
//! is not counted. Each run gives the bits it gives alone
//! ([`crate::control::lanes`]), and outcomes are returned by job, so the
//! report does not depend on the lanes, the threads or the order in which
//! runs end.
//!
//! **The failure limit is a cut in case order.** The campaign keeps the
//! jobs before the first one at which the failures so far (in job order)
//! reach `--max-failures`, as one thread running one case at a time would
//! ([`Campaign::run_cases`] makes that cut). Runs in flight on other
//! lanes or threads may go past it; their outcomes are dropped. To save the
//! work, a job is not started once the failures *already known* before it
//! reach the limit ([`Cut::passed`]): then the cut lies at or before it
//! whatever the jobs still running give. So how many lanes a CPU has, and
//! how many threads run, change only the speed, never the record
//! (`tests/campaign_lanes.rs`).

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, AtomicU8, AtomicUsize, Ordering};
use std::sync::Mutex;

use rayon::prelude::*;

use super::adversary::ProgramDisturbance;
use super::{
    generate_case, AgentSetup, AgentSummary, CampaignConfig, CaseOutcome, FalsifyError, Limits,
};
use crate::control::{simulate_lanes, LaneJob, SimResult, TubeController, LANES};

/// What one job (case `i` of agent `a`) gave: `Ok(None)` when it did not
/// run (stopped), `Err` when its case could not be made.
pub(super) type JobOutcome = Result<Option<CaseOutcome>, String>;

/// The shared state of a campaign that its jobs read and update.
pub(super) struct Campaign<'a, 'c> {
    /// The agents.
    pub setups: &'a [AgentSetup],
    /// Their controllers (built once).
    pub ctrls: &'a [TubeController<'c>],
    /// The campaign.
    pub cfg: &'a CampaignConfig,
    /// Its early stops.
    pub limits: &'a Limits,
    /// 0 = not stopped, 1 = time limit, 2 = failure limit.
    pub stop: &'a AtomicU8,
    /// Cases run so far.
    pub done: &'a AtomicU64,
    /// Progress callback.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// Cases of the campaign (shard).
    pub total: u64,
}

impl Campaign<'_, '_> {
    /// Sets `stop` to `why` unless it is already set.
    fn stop_for(&self, why: u8) {
        let _ = self
            .stop
            .compare_exchange(0, why, Ordering::Relaxed, Ordering::Relaxed);
    }

    /// Whether a new case may start before the time limit (updating
    /// `stop`).
    fn may_start(&self) -> bool {
        if self
            .limits
            .deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.stop_for(1);
        }
        self.stop.load(Ordering::Relaxed) != 1
    }

    /// The outcome of job `idx`'s finished run.
    fn outcome(&self, idx: usize, r: &SimResult, cut: &Cut) -> Option<CaseOutcome> {
        if r.interrupted {
            // Ended by the time limit: not a case that ran.
            self.stop_for(1);
            return None;
        }
        if r.violation.is_some() {
            // For the progress line (it may count runs past the cut).
            self.limits.failures.fetch_add(1, Ordering::Relaxed);
            cut.failed(idx);
        }
        let n = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        if let Some(p) = self.progress {
            p(n, self.total);
        }
        Some(CaseOutcome {
            margin: r.margin(),
            time: r.margin_time(),
            settled: r.settled_margin(),
            settled_time: r.settled_margin_time(),
            violation: r.violation,
            stalled: r.stalled,
            substeps: r.substeps,
        })
    }

    /// Runs the shard's cases `first + k·step` for `k < cases`, in blocks
    /// of [`super::BLOCK_JOBS`] jobs, case-major, and folds the outcomes
    /// into `summaries` in case order, cut where the failures (`failed` so
    /// far, the regressions') reach the failure limit (the module docs).
    pub(super) fn run_cases(
        &self,
        (first, step, shard_cases): (u64, u64, u64),
        mut failed: u64,
        summaries: &mut [AgentSummary],
    ) -> Result<(), FalsifyError> {
        let per_block = (super::BLOCK_JOBS / self.setups.len().max(1)).max(1) as u64;
        let mut k0 = 0u64;
        while k0 < shard_cases && self.stop.load(Ordering::Relaxed) == 0 {
            let k1 = (k0 + per_block).min(shard_cases);
            let jobs: Vec<(u64, usize)> = (k0..k1)
                .flat_map(|k| (0..self.setups.len()).map(move |a| (first + k * step, a)))
                .collect();
            let allowed = self.limits.max_failures.map(|m| m.saturating_sub(failed));
            let outcomes = self.run_block(&jobs, allowed);
            // A case left out by the time limit before the cut: the time limit
            // stopped the campaign first.
            let mut timed_out = false;
            for (&(i, a), o) in jobs.iter().zip(&outcomes) {
                if self.limits.max_failures.is_some_and(|m| failed >= m) {
                    if !timed_out {
                        self.stop.store(2, Ordering::Relaxed);
                    }
                    break;
                }
                let o = o.as_ref().map_err(|e| FalsifyError::Agent {
                    agent: self.setups[a].agent.name.clone(),
                    message: format!("case {i}: {e}"),
                })?;
                match o {
                    Some(o) => {
                        failed += u64::from(o.violation.is_some());
                        summaries[a].add(i, o);
                    }
                    None => timed_out = true,
                }
            }
            k0 = k1;
        }
        Ok(())
    }

    /// Runs `jobs` (case, agent) and returns their outcomes in job order;
    /// `allowed` is how many more failures the failure limit allows (none
    /// when there is no limit). A job past the cut may be left out
    /// (`Ok(None)`).
    fn run_block(&self, jobs: &[(u64, usize)], allowed: Option<u64>) -> Vec<JobOutcome> {
        let cut = Cut {
            allowed,
            failing: Mutex::new(Vec::new()),
        };
        let setups = self.setups;
        let key = |a: usize| {
            (
                std::mem::discriminant(&setups[a].agent.dynamics),
                setups[a].settings.sample_period.is_some(),
            )
        };
        let mut groups: Vec<(_, Vec<usize>)> = Vec::new();
        for (idx, &(_, a)) in jobs.iter().enumerate() {
            let k = key(a);
            match groups.iter_mut().find(|(g, _)| *g == k) {
                Some((_, members)) => members.push(idx),
                None => groups.push((k, vec![idx])),
            }
        }
        let mut out: Vec<JobOutcome> = (0..jobs.len()).map(|_| Ok(None)).collect();
        for (_, members) in &groups {
            let cursor = AtomicUsize::new(0);
            let pools = rayon::current_num_threads()
                .min(members.len().div_ceil(LANES))
                .max(1);
            let parts: Vec<Vec<(usize, JobOutcome)>> = (0..pools)
                .into_par_iter()
                .with_max_len(1)
                .map(|_| self.pool(jobs, members, &cursor, &cut))
                .collect();
            for (idx, o) in parts.into_iter().flatten() {
                out[idx] = o;
            }
        }
        out
    }

    /// One lane pool working off `members` (indices into `jobs`) from the
    /// shared `cursor`.
    fn pool(
        &self,
        jobs: &[(u64, usize)],
        members: &[usize],
        cursor: &AtomicUsize,
        cut: &Cut,
    ) -> Vec<(usize, JobOutcome)> {
        let results = RefCell::new(Vec::new());
        simulate_lanes(
            || loop {
                let &idx = members.get(cursor.fetch_add(1, Ordering::Relaxed))?;
                if !self.may_start() {
                    return None;
                }
                if cut.passed(idx) {
                    // Jobs are taken in order: every later one is past it too.
                    return None;
                }
                let (i, a) = jobs[idx];
                let s = &self.setups[a];
                let made = generate_case(s, self.cfg, i).and_then(|input| {
                    let plant = s.plant(&input.gains).map_err(|e| e.to_string())?;
                    Ok((input, plant))
                });
                let (input, plant) = match made {
                    Ok(m) => m,
                    Err(e) => {
                        results.borrow_mut().push((idx, Err(e)));
                        continue;
                    }
                };
                let ctrl = &self.ctrls[a];
                let dist =
                    ProgramDisturbance::new(&input.program, s.agent.disturbance, s.state_dim())
                        .until(self.limits.deadline);
                let job = LaneJob {
                    ctrl,
                    plant,
                    x0: ctrl.state_from_errors(0.0, &input.e0),
                    dist,
                    settings: &s.settings,
                };
                return Some((idx, job));
            },
            |idx, r| {
                results
                    .borrow_mut()
                    .push((idx, Ok(self.outcome(idx, &r, cut))))
            },
        );
        results.into_inner()
    }
}

/// What a block knows of the failure limit's cut while it runs.
struct Cut {
    /// Failures still allowed before the cut (`None`: no limit).
    allowed: Option<u64>,
    /// The jobs (indices into the block) found failing so far.
    failing: Mutex<Vec<usize>>,
}

impl Cut {
    /// Job `idx` failed.
    fn failed(&self, idx: usize) {
        if self.allowed.is_some() {
            self.failing
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(idx);
        }
    }

    /// Whether job `idx` is past the cut for sure: the failing jobs known
    /// before it already reach the limit (the jobs still running can only
    /// add failures, so the cut can only come earlier).
    fn passed(&self, idx: usize) -> bool {
        self.allowed.is_some_and(|allowed| {
            let failing = self.failing.lock().unwrap_or_else(|e| e.into_inner());
            failing.iter().filter(|&&f| f < idx).count() as u64 >= allowed
        })
    }
}
