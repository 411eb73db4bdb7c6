//! UNTRUSTED. Large neighbourhood search (after MAPF-LNS, Li et al. 2021)
//! over a complete set of timed paths on a [`Graph`]: the lateness of a
//! PIBT plan ([`super::pibt::run`]) repaired a few agents at a time
//! (proofs/negotiation.md, "Crowded teams on a lattice").
//!
//! **Objective** ([`Cost`]): lexicographic, first the summed lateness
//! `Σ max(0, arrival − deadline)` in steps, then the sum of arrivals. An
//! agent's arrival is the step from which it rests on its goal to the
//! horizon; an agent off its goal at the horizon counts the horizon plus its
//! distance to the goal, plus one.
//!
//! **An iteration.** Choose an agent (a late one while there are any, else
//! one arriving later than its distance allows) and a neighbourhood around
//! it, in turn: the agents whose moves meet its shortest path (its path
//! alone, resting on the goal from then on), the agents that meet its rest
//! on the goal after it could have arrived, and other late agents. Remove
//! their paths and re-plan them one at a time, each by space-time A*
//! ([`super::stsearch::earliest`]) around every path still in place (the
//! agents outside the neighbourhood and those of it already re-planned),
//! first in order of deadline and then in a random order. Keep the new
//! paths when the objective is no worse, else restore the old ones.
//!
//! **Why every plan it returns is conflict-free.** The paths are
//! conflict-free to begin with; a re-planned path meets none of the paths in
//! place when it is found, and the paths re-planned after it are found
//! around it; a failed re-plan restores the old paths whole. Nothing here is
//! believed: the tubes flown from the paths are self-checked, every pair is
//! re-checked with the certifier's query, and `check` decides.
//!
//! **Why it stops.** At most `iterations` iterations of at most two
//! re-plans of a neighbourhood, each search capped at `expansions`
//! expansions; it also stops at `stop_at`, when the caller cancels it
//! (another plan was found), once nobody is late and `polish` further
//! iterations have passed, and when it has stalled ([`Limits::stall`]:
//! the caller restarts it from another initial plan). It is deterministic: a seeded
//! generator and fixed orders, no threads (the time stop aside).

use std::time::Instant;

use super::gen::SplitMix64;
use super::pibt::Graph;
use super::roulette::Roulette;
use super::stsearch;

/// The bounds of a search ([`improve`]).
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Stop at this instant.
    pub stop_at: Option<Instant>,
    /// Most iterations.
    pub iterations: usize,
    /// Iterations after the last late agent arrived in time.
    pub polish: usize,
    /// Most expansions of one space-time search.
    pub expansions: usize,
    /// Stop while someone is late once the summed lateness has not fallen
    /// for this many iterations (the search has *stalled*; 0: never): the
    /// caller restarts from another initial plan ([`super::crowd`]).
    pub stall: usize,
}

/// A shorter polish that may apply ([`improve`]): once nobody is late,
/// at most `polish` iterations and searches of at most `cells` summed
/// (node, step) cells ([`Stats::cells`], a count, not a time), when
/// `applies` says so. `applies` is asked once the polish reaches either
/// bound, and then answers the same; it may wait until that is known (a
/// crowded team's lattice plan that is only compared with a complete plan,
/// [`super::crowd`]).
#[derive(Clone, Copy)]
pub struct Cut<'a> {
    /// The polish's iterations when the cut applies.
    pub polish: usize,
    /// The polish's summed search cells when the cut applies.
    pub cells: u64,
    /// Whether it applies.
    pub applies: &'a (dyn Fn() -> bool + Sync),
}

/// The objective, compared lexicographically (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub struct Cost {
    /// Summed lateness in steps.
    pub late: u64,
    /// Summed arrivals in steps.
    pub arrivals: u64,
}

/// What a search did ([`improve`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Stats {
    /// Iterations run.
    pub iterations: usize,
    /// Iterations whose new paths were kept.
    pub kept: usize,
    /// Iterations whose new paths lowered the objective.
    pub improved: usize,
    /// The iteration after which nobody was late (`None`: never).
    pub on_time_at: Option<usize>,
    /// The longest run of iterations without the summed lateness falling
    /// while someone was late.
    pub late_gap: usize,
    /// Stopped by [`Limits::stall`].
    pub stalled: bool,
    /// The space-time searches' summed sizes once nobody was late: for
    /// each search, the graph's nodes times the steps to the horizon plus
    /// one (the cells its parent table spans; the polish's work).
    pub cells: u64,
}

/// The step from which agent `a` rests on `goal` to the end of `path` (see
/// the module doc for an agent off its goal at the end).
pub fn arrival<G: Graph>(g: &G, a: usize, path: &[usize], goal: usize) -> usize {
    match path.iter().rposition(|&u| u != goal) {
        None => 0,
        Some(k) if k + 1 < path.len() => k + 1,
        Some(_) => {
            let last = *path.last().expect("non-empty");
            path.len() + g.distance(a, last).min(1 << 20) as usize
        }
    }
}

/// Agent `a`'s share of the objective.
fn cost_of<G: Graph>(g: &G, a: usize, path: &[usize], goal: usize, deadline: usize) -> Cost {
    let k = arrival(g, a, path, goal);
    Cost {
        late: k.saturating_sub(deadline) as u64,
        arrivals: k as u64,
    }
}

/// The whole plan's objective.
pub fn cost<G: Graph>(g: &G, paths: &[Vec<usize>], goals: &[usize], deadlines: &[usize]) -> Cost {
    let mut c = Cost::default();
    for a in 0..paths.len() {
        let x = cost_of(g, a, &paths[a], goals[a], deadlines[a]);
        c.late += x.late;
        c.arrivals += x.arrivals;
    }
    c
}

/// Improves `paths` (every agent's node at each step, all of one length,
/// conflict-free) towards no lateness and then earlier arrivals; returns the
/// final objective and what the search did (see the module doc). `seed`
/// seeds the search's generator (0: the first run's). With a `cut` that
/// applies ([`Cut`]), the polish stops at the cut's bounds.
#[allow(clippy::too_many_arguments)]
pub fn improve<G: Graph>(
    g: &G,
    goals: &[usize],
    deadlines: &[usize],
    paths: &mut [Vec<usize>],
    limits: &Limits,
    seed: u64,
    cancel: &dyn Fn() -> bool,
    cut: Option<Cut>,
) -> (Cost, Stats) {
    let n = paths.len();
    let mut stats = Stats::default();
    if n == 0 {
        return (Cost::default(), stats);
    }
    let horizon = paths[0].len() - 1;
    let mut search = Search {
        g,
        goals,
        deadlines,
        horizon,
        expansions: limits.expansions,
        rng: SplitMix64::new((0x1a75_0000 + n as u64) ^ (seed << 32)),
        searches: std::cell::Cell::new(0),
    };
    let mut costs: Vec<Cost> = (0..n)
        .map(|a| cost_of(g, a, &paths[a], goals[a], deadlines[a]))
        .collect();
    let mut total = sum(&costs);
    let mut on_time_since: Option<usize> = (total.late == 0).then_some(0);
    // The polish's alternatives: a neighbourhood kind by a size.
    let mut roulette = Roulette::new(POLISH_KINDS.len() * POLISH_SIZES.len(), 0.1, 0.05);
    let mut stale = 0usize;
    // The last iteration at which the summed lateness fell.
    let mut late_fell = 0usize;
    for it in 0.. {
        stats.iterations = it;
        if limits.stop_at.is_some_and(|t| Instant::now() >= t) || cancel() {
            break;
        }
        stats.cells = search.searches.get() * (g.nodes() as u64 * (horizon as u64 + 1));
        let cut_at = |k: usize| {
            cut.is_some_and(|c| (it - k >= c.polish || stats.cells >= c.cells) && (c.applies)())
        };
        match on_time_since {
            Some(k) if it - k >= limits.polish || cut_at(k) => break,
            None if it >= limits.iterations => break,
            None if limits.stall > 0 && it - late_fell >= limits.stall => {
                stats.stalled = true;
                break;
            }
            _ => {}
        }
        let Some(a) = search.pick(paths, &costs) else {
            break;
        };
        // While anyone is late: the three kinds and sizes in turn, grown
        // when nothing improved for a while; then the adaptive choice.
        let (arm, kind, size) = if on_time_since.is_none() {
            let grow = 1 + (stale / STALE).min(3);
            if stale >= STALE && it % 2 == 0 {
                // Stuck: the chain of agents in the way.
                (None, 4, 8 * grow)
            } else {
                (None, it % 3, [4, 8, 12][it % 3] * grow)
            }
        } else {
            let arm = roulette.draw(&mut search.rng);
            let (k, z) = (arm / POLISH_SIZES.len(), arm % POLISH_SIZES.len());
            (Some(arm), POLISH_KINDS[k], POLISH_SIZES[z])
        };
        let hood = search.neighbourhood(a, kind, size, paths, &costs);
        let before: Cost = sum_of(&costs, &hood);
        let saved: Vec<Vec<usize>> = hood.iter().map(|&b| paths[b].clone()).collect();
        let mut gain = 0u64;
        let mut kept = false;
        let attempts: &[usize] = if kind == 4 { &[2, 0, 1] } else { &[0, 1] };
        for &attempt in attempts {
            let order = search.order(&hood, attempt, &costs);
            if search.replan(&order, paths) {
                let after = hood
                    .iter()
                    .map(|&b| cost_of(g, b, &paths[b], goals[b], deadlines[b]))
                    .collect::<Vec<_>>();
                let new = add(&after);
                if new <= before {
                    stats.improved += usize::from(new < before);
                    gain = before.arrivals.saturating_sub(new.arrivals);
                    stale = if new < before { 0 } else { stale + 1 };
                    for (&b, c) in hood.iter().zip(after) {
                        costs[b] = c;
                    }
                    kept = true;
                    break;
                }
            }
            for (&b, p) in hood.iter().zip(&saved) {
                paths[b].clone_from(p);
            }
        }
        if !kept {
            stale += 1;
        }
        if let Some(arm) = arm {
            roulette.reward(arm, gain as f64);
        }
        stats.iterations = it + 1;
        if kept {
            stats.kept += 1;
            let late = total.late;
            total = sum(&costs);
            if total.late < late {
                late_fell = it + 1;
            }
            if total.late == 0 && on_time_since.is_none() {
                on_time_since = Some(it);
                search.searches.set(0);
            }
        }
        if on_time_since.is_none() {
            stats.late_gap = stats.late_gap.max(it + 1 - late_fell);
        }
    }
    stats.on_time_at = on_time_since;
    (total, stats)
}

/// The polish's neighbourhood kinds ([`Search::neighbourhood`]) and sizes.
const POLISH_KINDS: [usize; 3] = [0, 1, 3];
const POLISH_SIZES: [usize; 3] = [4, 8, 16];

/// Iterations without an improvement after which a late phase's
/// neighbourhoods grow (by one more base size per `STALE`, up to four).
const STALE: usize = 100;

fn add(costs: &[Cost]) -> Cost {
    costs.iter().fold(Cost::default(), |acc, c| Cost {
        late: acc.late + c.late,
        arrivals: acc.arrivals + c.arrivals,
    })
}

fn sum(costs: &[Cost]) -> Cost {
    add(costs)
}

fn sum_of(costs: &[Cost], hood: &[usize]) -> Cost {
    let picked: Vec<Cost> = hood.iter().map(|&b| costs[b]).collect();
    add(&picked)
}

/// Steps either side of a wait that an intersection neighbourhood looks at.
const WINDOW: usize = 8;

/// The search's fixed parts and its generator.
struct Search<'a, G: Graph> {
    g: &'a G,
    goals: &'a [usize],
    deadlines: &'a [usize],
    horizon: usize,
    expansions: usize,
    rng: SplitMix64,
    /// Space-time searches run once nobody was late.
    searches: std::cell::Cell<u64>,
}

impl<G: Graph> Search<'_, G> {
    fn below(&mut self, n: usize) -> usize {
        (self.rng.next_u64() % n as u64) as usize
    }

    /// A late agent while there are any, else one arriving after its
    /// distance; `None` when every agent arrives as early as it can.
    fn pick(&mut self, paths: &[Vec<usize>], costs: &[Cost]) -> Option<usize> {
        let late: Vec<usize> = (0..costs.len()).filter(|&a| costs[a].late > 0).collect();
        if !late.is_empty() {
            let k = self.below(late.len());
            return Some(late[k]);
        }
        // Drawn with probability proportional to its delay.
        let delay = |a: usize| {
            costs[a]
                .arrivals
                .saturating_sub(u64::from(self.g.distance(a, paths[a][0])))
        };
        let total: u64 = (0..costs.len()).map(delay).sum();
        if total == 0 {
            return None;
        }
        let mut x = self.rng.next_u64() % total;
        (0..costs.len()).find(|&a| {
            let d = delay(a);
            if x < d {
                return true;
            }
            x -= d;
            false
        })
    }

    /// Agent `a` with up to `size − 1` others (see the module doc; `kind`
    /// 0: those meeting its shortest path, 1: those meeting its rest on the
    /// goal after it could have arrived, 2: other late agents and the
    /// agents meeting its shortest path, 3: those passing near a node where
    /// it waits, around that step).
    fn neighbourhood(
        &mut self,
        a: usize,
        kind: usize,
        size: usize,
        paths: &[Vec<usize>],
        costs: &[Cost],
    ) -> Vec<usize> {
        let n = paths.len();
        if kind == 4 {
            return self.chain(a, size, paths);
        }
        let alone = self.shortest(a, paths[a][0]);
        let mut pool: Vec<usize> = Vec::new();
        let meets_path = |b: usize| self.meets_path(a, &alone, b, paths);
        let meets_rest = |b: usize| self.meets_rest(a, b, paths);
        match kind {
            0 => pool.extend((0..n).filter(|&b| b != a && meets_path(b))),
            1 => pool.extend((0..n).filter(|&b| b != a && meets_rest(b))),
            3 => {
                let (v, t) = self.waiting(a, &paths[a]);
                let window = t.saturating_sub(WINDOW)..(t + WINDOW).min(self.horizon);
                pool.extend((0..n).filter(|&b| {
                    b != a
                        && window
                            .clone()
                            .any(|s| self.g.meets(a, (v, v), b, (paths[b][s], paths[b][s + 1])))
                }));
            }
            _ => {
                pool.extend((0..n).filter(|&b| b != a && costs[b].late > 0));
                pool.extend((0..n).filter(|&b| b != a && costs[b].late == 0 && meets_path(b)));
            }
        }
        // A random choice of the pool, in the pool's order.
        let mut chosen: Vec<usize> = pool;
        while chosen.len() + 1 > size {
            let k = self.below(chosen.len());
            chosen.remove(k);
        }
        let mut hood = vec![a];
        hood.extend(chosen);
        hood
    }

    /// Whether agent `b`'s moves meet agent `a`'s shortest path `alone`.
    fn meets_path(&self, a: usize, alone: &[usize], b: usize, paths: &[Vec<usize>]) -> bool {
        (0..self.horizon).any(|t| {
            self.g.meets(
                a,
                (alone[t], alone[t + 1]),
                b,
                (paths[b][t], paths[b][t + 1]),
            )
        })
    }

    /// Whether agent `b`'s moves meet agent `a`'s rest on its goal after
    /// it could have arrived.
    fn meets_rest(&self, a: usize, b: usize, paths: &[Vec<usize>]) -> bool {
        let goal = self.goals[a];
        let reach = self.g.distance(a, paths[a][0]) as usize;
        (reach.min(self.horizon)..self.horizon).any(|t| {
            self.g
                .meets(a, (goal, goal), b, (paths[b][t], paths[b][t + 1]))
        })
    }

    /// Agent `a` and the chain of agents in the way (kind 4): breadth
    /// first, the agents meeting an agent's rest on its goal or its
    /// shortest path, those of each agent in a random choice, up to
    /// `size` in all; listed blockers last, so that the re-planning order
    /// of the hood reversed plans them first.
    fn chain(&mut self, a: usize, size: usize, paths: &[Vec<usize>]) -> Vec<usize> {
        let n = paths.len();
        let mut hood = vec![a];
        let mut taken = vec![false; n];
        taken[a] = true;
        let mut i = 0;
        while i < hood.len() && hood.len() < size {
            let c = hood[i];
            i += 1;
            let alone = self.shortest(c, paths[c][0]);
            let mut next: Vec<usize> = (0..n)
                .filter(|&b| {
                    !taken[b]
                        && (self.meets_rest(c, b, paths) || self.meets_path(c, &alone, b, paths))
                })
                .collect();
            while hood.len() + next.len() > size {
                let k = self.below(next.len());
                next.remove(k);
            }
            for &b in &next {
                taken[b] = true;
            }
            hood.extend(next);
        }
        hood
    }

    /// A node where agent `a` waits off its goal on `path`, and the step:
    /// one of its waits drawn at random, or a random step before its
    /// arrival when it never waits.
    fn waiting(&mut self, a: usize, path: &[usize]) -> (usize, usize) {
        let end = arrival(self.g, a, path, self.goals[a]).min(self.horizon);
        let waits: Vec<usize> = (0..end)
            .filter(|&t| path[t] == path[t + 1] && path[t] != self.goals[a])
            .collect();
        let t = if waits.is_empty() {
            self.below(end.max(1))
        } else {
            waits[self.below(waits.len())]
        };
        (path[t], t)
    }

    /// Agent `a`'s shortest path from `start` alone, resting on its goal.
    fn shortest(&self, a: usize, start: usize) -> Vec<usize> {
        let mut path = vec![start];
        let mut u = start;
        while path.len() <= self.horizon {
            let d = self.g.distance(a, u);
            if d > 0 && d != u32::MAX {
                if let Some(&v) = self
                    .g
                    .neighbours(a, u)
                    .iter()
                    .filter(|&&v| self.g.distance(a, v) < d)
                    .min()
                {
                    u = v;
                }
            }
            path.push(u);
        }
        path
    }

    /// The re-planning order of attempt `attempt`: by deadline (late first
    /// among equals), or a random permutation.
    fn order(&mut self, hood: &[usize], attempt: usize, costs: &[Cost]) -> Vec<usize> {
        let mut order = hood.to_vec();
        if attempt == 2 {
            order.reverse();
        } else if attempt == 0 {
            order.sort_by_key(|&b| (self.deadlines[b], std::cmp::Reverse(costs[b].late), b));
        } else {
            for i in (1..order.len()).rev() {
                let j = self.below(i + 1);
                order.swap(i, j);
            }
        }
        order
    }

    /// Re-plans the agents of `order`, one at a time, around every path in
    /// place; `false` (paths partly replaced) when one has no path.
    fn replan(&self, order: &[usize], paths: &mut [Vec<usize>]) -> bool {
        let mut fixed = vec![true; paths.len()];
        for &b in order {
            fixed[b] = false;
        }
        for &b in order {
            let start = paths[b][0];
            self.searches.set(self.searches.get() + 1);
            let found = stsearch::earliest(
                self.g,
                b,
                start,
                self.goals[b],
                paths,
                &fixed,
                self.horizon,
                self.expansions,
            );
            match found {
                Some(p) => {
                    paths[b] = p;
                    fixed[b] = true;
                }
                None => return false,
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::pibt::tests::Plain;

    /// [`improve`] with seed 0, never cancelled, not cut.
    fn uncut(
        g: &Plain,
        goals: &[usize],
        deadlines: &[usize],
        paths: &mut [Vec<usize>],
        limits: &Limits,
    ) -> (Cost, Stats) {
        improve(g, goals, deadlines, paths, limits, 0, &|| false, None)
    }

    /// Limits with no clock: only the counts stop the search.
    fn unclocked(iterations: usize, polish: usize, expansions: usize) -> Limits {
        Limits {
            stop_at: None,
            iterations,
            polish,
            expansions,
            stall: 0,
        }
    }

    fn conflict_free(g: &Plain, paths: &[Vec<usize>]) -> bool {
        let horizon = paths[0].len() - 1;
        (0..horizon).all(|t| {
            (0..paths.len()).all(|a| {
                let am = (paths[a][t], paths[a][t + 1]);
                let edge = am.0 == am.1 || g.adj[am.0].contains(&am.1);
                edge && (a + 1..paths.len())
                    .all(|b| !g.meets(a, am, b, (paths[b][t], paths[b][t + 1])))
            })
        })
    }

    /// The corridor 0-1-2-3-4-5 with a bay 6 off node 2, agent 0 going to
    /// 5 and agent 1 to 1, their given paths `p0` and `p1` rested to
    /// `horizon`.
    fn corridor(
        p0: &[usize],
        p1: &[usize],
        horizon: usize,
    ) -> (Plain, [usize; 2], Vec<Vec<usize>>) {
        let goals = [5, 1];
        let g = Plain::new(Plain::line_with_bay(6, 2), &goals);
        let rest = |p: &[usize], u: usize| {
            let mut v = p.to_vec();
            v.resize(horizon + 1, u);
            v
        };
        (g, goals, vec![rest(p0, 5), rest(p1, 1)])
    }

    #[test]
    fn a_late_agent_is_made_on_time_by_re_planning_it_with_its_blocker() {
        // A corridor 0-1-2-3-4-5 with a bay 6 off node 2. Agent 0 goes
        // 0 → 5 by step 6; agent 1 starts in the bay and goes to 1 by step
        // 16. In the given plan agent 1 steps out onto 2 at once and sits
        // there, so agent 0 waits on 1 until agent 1 steps back into the
        // bay and arrives at step 12, 6 steps late. Re-planning the two
        // (agent 1 waits in the bay until agent 0 has passed) makes agent 0
        // arrive at step 5.
        // The given plan: agent 1 sits on 2 (out of the bay) for a while,
        // agent 0 waits at 1 until agent 1 goes back into the bay at step 8.
        let p0 = [0, 0, 1, 1, 1, 1, 1, 1, 1, 2, 3, 4, 5];
        let p1 = [6, 2, 2, 2, 2, 2, 2, 2, 6, 6, 6, 6, 2, 1];
        let (g, goals, mut paths) = corridor(&p0, &p1, 16);
        assert!(conflict_free(&g, &paths), "the given plan is valid");
        let deadlines = [6, 16];
        let before = cost(&g, &paths, &goals, &deadlines);
        assert_eq!(before.late, 12 - 6);
        let limits = unclocked(50, 10, 10_000);
        let (after, _) = uncut(&g, &goals, &deadlines, &mut paths, &limits);
        assert_eq!(after, cost(&g, &paths, &goals, &deadlines));
        assert!(after < before, "{before:?} → {after:?}");
        assert_eq!(after.late, 0, "{paths:?}");
        assert!(conflict_free(&g, &paths), "{paths:?}");
        assert_eq!(arrival(&g, 0, &paths[0], 5), 5, "agent 0 straight through");
    }

    #[test]
    fn the_polish_lowers_the_sum_of_arrivals_once_nobody_is_late() {
        // The corridor 0-1-2-3-4-5 with a bay 6 off node 2. Nobody is
        // late, but agent 0 (0 → 5) dawdles five steps at its start and
        // agent 1 (bay 6 → 1) waits in the bay until agent 0 has passed:
        // the sum of arrivals is 10 + 13. The two cannot both arrive at
        // their distances (5 and 2) since one has to let the other by, so
        // no plan sums below 5 + 2 + 1; the polish must come below 23,
        // keep the plan valid and nobody late.
        let mut p1 = vec![6; 12];
        p1.extend([2, 1]);
        let planted = || corridor(&[0, 0, 0, 0, 0, 0, 1, 2, 3, 4, 5], &p1, 20);
        let (g, goals, mut paths) = planted();
        assert!(conflict_free(&g, &paths), "the given plan is valid");
        let deadlines = [20, 20];
        let before = cost(&g, &paths, &goals, &deadlines);
        assert_eq!(
            before,
            Cost {
                late: 0,
                arrivals: 10 + 13
            }
        );
        let limits = unclocked(10, 50, 10_000);
        let (after, stats) = uncut(&g, &goals, &deadlines, &mut paths, &limits);
        assert_eq!(after, cost(&g, &paths, &goals, &deadlines));
        assert_eq!(after.late, 0);
        assert!(after.arrivals < before.arrivals, "{before:?} → {after:?}");
        assert!(stats.improved > 0, "{stats:?}");
        assert!(conflict_free(&g, &paths), "{paths:?}");
        assert!(after.arrivals >= 8, "{paths:?}");
        // Deterministic: the same plan twice.
        let mut again = planted().2;
        uncut(&g, &goals, &deadlines, &mut again, &limits);
        assert_eq!(again, paths);
        // A cut that applies stops the polish at its iterations, or once its
        // searches span its cells; one that does not apply changes nothing.
        let cut = |polish, cells, applies: &'static (dyn Fn() -> bool + Sync)| {
            let mut p = planted().2;
            let c = Cut {
                polish,
                cells,
                applies,
            };
            let (_, stats) = improve(
                &g,
                &goals,
                &deadlines,
                &mut p,
                &limits,
                0,
                &|| false,
                Some(c),
            );
            assert!(conflict_free(&g, &p), "{p:?}");
            (p, stats)
        };
        assert_eq!(cut(2, u64::MAX, &|| true).1.iterations, 2);
        let (_, one) = cut(50, 1, &|| true);
        assert_eq!(one.iterations, 1, "{one:?}");
        assert!(one.cells >= 1, "{one:?}");
        assert_eq!(cut(2, 1, &|| false).0, paths);
        assert!(stats.iterations > 2, "{stats:?}");
    }

    #[test]
    fn an_impossible_deadline_stays_late_and_the_plan_stays_valid() {
        // A line 0-1-2-3: agent 0 goes 0 → 3 with deadline 1 (it needs 3
        // steps): nothing can make it on time; the search keeps a valid
        // plan and the objective never rises.
        let adj = Plain::line(4);
        let goals = [3];
        let g = Plain::new(adj, &goals);
        let mut paths = vec![vec![0, 0, 0, 1, 2, 3, 3, 3]];
        let deadlines = [1];
        let before = cost(&g, &paths, &goals, &deadlines);
        let limits = unclocked(20, 5, 1_000);
        let (after, _) = uncut(&g, &goals, &deadlines, &mut paths, &limits);
        assert_eq!(before.late, 4);
        assert_eq!(after.late, 2, "arrives at step 3 at best: {paths:?}");
        assert_eq!(paths[0], vec![0, 1, 2, 3, 3, 3, 3, 3]);
    }

    #[test]
    fn a_search_whose_late_sum_stops_falling_stalls_after_the_window() {
        // The line of the test above: the late sum falls from 4 to 2 and
        // can fall no further. With a stall of 5 the search stops 5
        // iterations after its last fall, marked stalled, its plan valid;
        // without one it runs to its iteration bound.
        let g = Plain::new(Plain::line(4), &[3]);
        let given = vec![vec![0, 0, 0, 1, 2, 3, 3, 3]];
        let deadlines = [1];
        let stalled = Limits {
            stall: 5,
            ..unclocked(100, 5, 1_000)
        };
        let mut paths = given.clone();
        let (after, stats) = uncut(&g, &[3], &deadlines, &mut paths, &stalled);
        assert_eq!(after.late, 2);
        assert!(stats.stalled, "{stats:?}");
        assert_eq!(stats.late_gap, 5, "{stats:?}");
        assert!(stats.iterations <= 1 + 5, "{stats:?}");
        assert!(conflict_free(&g, &paths));
        let mut paths = given;
        let (_, stats) = uncut(&g, &[3], &deadlines, &mut paths, &unclocked(100, 5, 1_000));
        assert!(!stats.stalled);
        assert_eq!(stats.iterations, 100);
    }
}
