//! UNTRUSTED. The pairwise queries of a negotiation: which pairs to ask (a
//! broad phase over every tube's segment boxes) and the certifier's answers,
//! kept per pair of tube versions.
//!
//! A hub asks the certifier's pairwise query only for the agents a broad
//! phase cannot rule out: a parry BVH over every tube's segment boxes (time
//! interval × coefficient hull, grown by `r + c/2` and padded outward by a
//! relative `1e-12`), kept in a persistent index whose boxes are replaced
//! when a tube changes. A pair left out has every pair of time-overlapping
//! segment boxes apart, so the certifier's own broad phase (`check::broad`,
//! the same boxes without the pad) certifies it disjoint too: the query
//! would have answered "no window", and leaving it out changes no decision,
//! only the work.

use super::Services;
use crate::scenario::Scenario;
use crate::tube::Tube;

/// Answers of the pairwise query by (agent, agent, version, version).
type PairMemo = std::collections::HashMap<(usize, usize, u32, u32), Vec<(f64, f64)>>;

/// The pairwise queries of one negotiation: which pairs to ask (the broad
/// phase, [`Services::broad_phase`]) and the answers kept per tube version.
pub(crate) struct Pairs<'s> {
    scenario: &'s Scenario,
    services: &'s Services<'s>,
    /// The paper's method: sequential, every query asked afresh (as
    /// published); otherwise answers are kept by version and fresh ones are
    /// asked in parallel, the yes/no query first.
    paper: bool,
    memo: PairMemo,
    /// The broad phase's BVH and the versions it was built for.
    broad: Option<(crate::synth::moving::Moving, Vec<u32>)>,
    /// Every tube's segment boxes, kept while the tube is unchanged.
    swept: crate::synth::moving::SweptIndex,
}

impl<'s> Pairs<'s> {
    pub(crate) fn new(scenario: &'s Scenario, services: &'s Services<'s>, paper: bool) -> Self {
        Pairs {
            scenario,
            services,
            paper,
            memo: PairMemo::new(),
            broad: None,
            swept: Default::default(),
        }
    }

    /// The agents of `others` (not `i`) that the broad phase cannot rule out
    /// for agent `i` (all of them without a broad phase).
    fn candidates(
        &mut self,
        tubes: &[Tube],
        versions: &[u32],
        i: usize,
        others: &[usize],
    ) -> Vec<usize> {
        let others = others.iter().copied().filter(|&j| j != i);
        let Some(clearance) = self.services.broad_phase else {
            return others.collect();
        };
        let half = |j: usize| self.scenario.agents[j].radius + 0.5 * clearance;
        if self.broad.as_ref().is_none_or(|(_, v)| v != versions) {
            // The old view goes back to the index first, which then
            // replaces only the changed tubes' boxes.
            self.broad = None;
            let list: Vec<(usize, &Tube, f64)> = tubes
                .iter()
                .enumerate()
                .map(|(j, t)| (j, t, half(j)))
                .collect();
            let moving = self.swept.moving(self.scenario.dimension, &list, 0.0, &[]);
            self.broad = Some((moving, versions.to_vec()));
        }
        let (moving, _) = self.broad.as_ref().expect("built above");
        let near = moving.owners_meeting(&tubes[i], half(i));
        others.filter(|j| near.binary_search(j).is_ok()).collect()
    }

    /// Conflict windows of agent `i`'s tube with each agent of `others`
    /// (non-empty ones only, in the order of `others`): everything outside
    /// them is certified disjoint by the certifier's query (or apart in the
    /// broad phase).
    pub(crate) fn windows(
        &mut self,
        tubes: &[Tube],
        versions: &[u32],
        i: usize,
        others: &[usize],
    ) -> Vec<(usize, Vec<(f64, f64)>)> {
        use rayon::prelude::*;
        let candidates = self.candidates(tubes, versions, i, others);
        let (scenario, services) = (self.scenario, self.services);
        let r = |j: usize| scenario.agents[j].radius;
        let whole = [0.0, scenario.horizon];
        let query = |j: usize| (services.conflicts)(&tubes[i], r(i), &tubes[j], r(j), whole);
        if self.paper {
            return candidates
                .into_iter()
                .map(|j| (j, query(j)))
                .filter(|(_, w)| !w.is_empty())
                .collect();
        }
        // A pair whose two tubes have not changed since it was asked (in
        // either order: outside its windows the pair is certified disjoint,
        // whichever tube came first) keeps its answer.
        let key = |j: usize| {
            let (a, b) = (i.min(j), i.max(j));
            (a, b, versions[a], versions[b])
        };
        let fresh: Vec<(usize, Vec<(f64, f64)>)> = candidates
            .par_iter()
            .filter(|&&j| !self.memo.contains_key(&key(j)))
            .map(|&j| {
                if (services.disjoint)(&tubes[i], r(i), &tubes[j], r(j), whole) {
                    (j, Vec::new())
                } else {
                    (j, query(j))
                }
            })
            .collect();
        for (j, w) in fresh {
            self.memo.insert(key(j), w);
        }
        candidates
            .into_iter()
            .map(|j| (j, self.memo[&key(j)].clone()))
            .filter(|(_, w)| !w.is_empty())
            .collect()
    }
}
