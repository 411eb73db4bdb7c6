//! UNTRUSTED. Running a block of a campaign's cases, [`LANES`] at a time
//! per thread (issue 26).
//!
//! The campaign ([`super::run_setups_limited`]) issues cases in blocks,
//! case-major. Here a block's jobs are grouped by what the lanes of
//! [`simulate_lanes`] share — the model and whether the loop is sampled —
//! in block order, and each group is worked off by one lane pool per
//! thread, every pool taking the group's next job from a shared cursor when
//! one of its lanes is free. Cases of one agent can cost 15× those of
//! another (a narrower tube means a shorter step); taking jobs one at a
//! time keeps the threads busy to the end of the group.
//!
//! A job is generated ([`super::generate_case`]) when a lane takes it, so
//! the stops of [`super::Limits`] are checked as before: no case starts
//! after the time limit or once the failure limit is reached, a case ended
//! by the time limit is not counted. Each run gives the bits it gives alone
//! ([`crate::control::lanes`]), and outcomes are returned by job, so the
//! report does not depend on the lanes, the threads or the order in which
//! runs end.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, AtomicU8, AtomicUsize, Ordering};

use rayon::prelude::*;

use super::adversary::ProgramDisturbance;
use super::{generate_case, AgentSetup, CampaignConfig, CaseOutcome, Limits};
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

    /// Whether a new case may start (updating `stop`).
    fn may_start(&self) -> bool {
        let limits = self.limits;
        if limits
            .deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
        {
            self.stop_for(1);
        }
        if limits
            .max_failures
            .is_some_and(|m| limits.failures.load(Ordering::Relaxed) >= m)
        {
            self.stop_for(2);
        }
        self.stop.load(Ordering::Relaxed) == 0
    }

    /// The outcome of a finished run.
    fn outcome(&self, r: &SimResult) -> Option<CaseOutcome> {
        if r.interrupted {
            // Ended by the time limit: not a case that ran.
            self.stop_for(1);
            return None;
        }
        if r.violation.is_some() {
            self.limits.failures.fetch_add(1, Ordering::Relaxed);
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

    /// Runs `jobs` (case, agent) and returns their outcomes in job order.
    pub(super) fn run_block(&self, jobs: &[(u64, usize)]) -> Vec<JobOutcome> {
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
                .map(|_| self.pool(jobs, members, &cursor))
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
    ) -> Vec<(usize, JobOutcome)> {
        let results = RefCell::new(Vec::new());
        simulate_lanes(
            || loop {
                let &idx = members.get(cursor.fetch_add(1, Ordering::Relaxed))?;
                if !self.may_start() {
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
            |idx, r| results.borrow_mut().push((idx, Ok(self.outcome(&r)))),
        );
        results.into_inner()
    }
}
