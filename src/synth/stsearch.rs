//! UNTRUSTED. Space-time A* of one agent on a [`Graph`] of synchronous
//! steps, around the fixed timed paths of other agents (the re-planning
//! step of [`super::lns`]).
//!
//! **States and moves.** A state is `(node, step)`; a move waits or follows
//! one edge, and is refused when it meets ([`Graph::meets`]) the move of a
//! fixed agent over the same step. Every move costs one step, so the cost
//! of a state is its step and the first time a state is generated is as
//! cheap as any other.
//!
//! **The end.** The path ends on the agent's goal at step `k` and rests
//! there to the horizon `T`; so `k` must come after the last step at which
//! a fixed agent's move meets that rest (`rest_from`). The fixed paths rest
//! on their own goals to `T` too, so nobody found here crosses a goal that
//! its owner rests on, nor ends where a fixed agent still passes.
//!
//! **Optimality.** The heuristic `max(distance to the goal, rest_from −
//! step)` is admissible and consistent (both terms are: the distance is a
//! breadth-first distance, and the second falls by exactly one a step), so
//! the first goal state taken from the queue with `step ≥ rest_from` is the
//! earliest arrival around the fixed paths, within `T` steps and the
//! expansion cap. Ties go to the later step (deeper first), then the lower
//! node id: the search is deterministic.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::pibt::Graph;

/// Agent `a`'s earliest path from `start` to `goal` (`horizon + 1` nodes,
/// resting on `goal` from its arrival) around the paths of the agents `b`
/// with `fixed[b]` (each `horizon + 1` nodes); `None` when there is none
/// within `horizon` steps and `max_expansions` expansions.
#[allow(clippy::too_many_arguments)]
pub fn earliest<G: Graph>(
    g: &G,
    a: usize,
    start: usize,
    goal: usize,
    paths: &[Vec<usize>],
    fixed: &[bool],
    horizon: usize,
    max_expansions: usize,
) -> Option<Vec<usize>> {
    let near = Near::new(g, a, paths, fixed, horizon);
    let blocked = |t: usize, m: (usize, usize)| {
        near.any(t, m.0, |b| g.meets(a, m, b, (paths[b][t], paths[b][t + 1])))
    };
    let rest_from = (0..horizon)
        .rev()
        .find(|&t| blocked(t, (goal, goal)))
        .map_or(0, |t| t + 1);
    let h = |u: usize, t: usize| -> Option<usize> {
        let d = g.distance(a, u);
        (d != u32::MAX).then(|| (d as usize).max(rest_from.saturating_sub(t)))
    };
    let f0 = h(start, 0)?;
    if f0 > horizon {
        return None;
    }
    // (node, step) → the node before it (`NONE`: not reached).
    let width = horizon + 1;
    let mut parent = vec![NONE; g.nodes() * width];
    parent[start * width] = start as u32;
    let mut open = BinaryHeap::new();
    open.push(Reverse((f0, horizon, start)));
    let mut expanded = 0;
    while let Some(Reverse((_, back, u))) = open.pop() {
        let t = horizon - back;
        if u == goal && t >= rest_from {
            return Some(unwind(&parent, width, u, t));
        }
        expanded += 1;
        if expanded > max_expansions || t == horizon {
            if expanded > max_expansions {
                return None;
            }
            continue;
        }
        let moves = std::iter::once(u).chain(g.neighbours(a, u).iter().copied());
        for v in moves {
            if parent[v * width + t + 1] != NONE {
                continue;
            }
            let Some(hv) = h(v, t + 1) else { continue };
            if t + 1 + hv > horizon || blocked(t, (u, v)) {
                continue;
            }
            parent[v * width + t + 1] = u as u32;
            open.push(Reverse((t + 1 + hv, horizon - (t + 1), v)));
        }
    }
    None
}

/// Not reached.
const NONE: u32 = u32::MAX;

/// The path ending at `(u, t)`, rested on `u` to the horizon (`width − 1`).
fn unwind(parent: &[u32], width: usize, u: usize, t: usize) -> Vec<usize> {
    let mut path = vec![u; width];
    let (mut node, mut k) = (u, t);
    while k > 0 {
        let p = parent[node * width + k] as usize;
        k -= 1;
        path[k] = p;
        node = p;
    }
    path
}

/// The fixed agents by step, bucketed by cells of the graph's reach (all
/// of them in one cell when the graph has no geometry).
struct Near {
    /// Per node: its cell's grid coordinates.
    cell: Vec<[usize; 3]>,
    /// Cells per coordinate.
    counts: [usize; 3],
    /// Per step: the agents of cell `c` are `items[t][first[t][c]..first[t][c + 1]]`.
    first: Vec<Vec<u32>>,
    items: Vec<Vec<u32>>,
}

impl Near {
    fn new<G: Graph>(
        g: &G,
        a: usize,
        paths: &[Vec<usize>],
        fixed: &[bool],
        horizon: usize,
    ) -> Near {
        let nodes = g.nodes();
        let reach = g.reach();
        let mut cell = vec![[0usize; 3]; nodes];
        let mut counts = [1usize; 3];
        if reach.is_finite() && nodes > 0 && g.place(0).is_some() {
            let d = g.place(0).map_or(0, |p| p.len().min(3));
            let mut lo = [f64::INFINITY; 3];
            for u in 0..nodes {
                for (k, x) in g.place(u).expect("geometric").iter().enumerate().take(d) {
                    lo[k] = lo[k].min(*x);
                }
            }
            for (u, c) in cell.iter_mut().enumerate() {
                for (k, x) in g.place(u).expect("geometric").iter().enumerate().take(d) {
                    c[k] = ((x - lo[k]) / reach).floor().max(0.0) as usize;
                    counts[k] = counts[k].max(c[k] + 1);
                }
            }
        }
        let total = counts[0] * counts[1] * counts[2];
        let flat = |c: [usize; 3]| c[0] + counts[0] * (c[1] + counts[1] * c[2]);
        let movers: Vec<usize> = (0..paths.len()).filter(|&b| b != a && fixed[b]).collect();
        let mut first = Vec::with_capacity(horizon);
        let mut items = Vec::with_capacity(horizon);
        for t in 0..horizon {
            let mut start = vec![0u32; total + 1];
            for &b in &movers {
                start[flat(cell[paths[b][t]]) + 1] += 1;
            }
            for c in 0..total {
                start[c + 1] += start[c];
            }
            let mut fill = start.clone();
            let mut list = vec![0u32; movers.len()];
            for &b in &movers {
                let c = flat(cell[paths[b][t]]);
                list[fill[c] as usize] = b as u32;
                fill[c] += 1;
            }
            first.push(start);
            items.push(list);
        }
        Near {
            cell,
            counts,
            first,
            items,
        }
    }

    /// Whether `hit` holds for a fixed agent whose move over step `t` may
    /// meet one from node `u` (those in the cells next to `u`'s).
    fn any(&self, t: usize, u: usize, mut hit: impl FnMut(usize) -> bool) -> bool {
        let c = self.cell[u];
        let span = |k: usize| c[k].saturating_sub(1)..(c[k] + 2).min(self.counts[k]);
        let (first, items) = (&self.first[t], &self.items[t]);
        for z in span(2) {
            for y in span(1) {
                let row = self.counts[0] * (y + self.counts[1] * z);
                let (x0, x1) = (row + span(0).start, row + span(0).end);
                let slice = &items[first[x0] as usize..first[x1] as usize];
                if slice.iter().any(|&b| hit(b as usize)) {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::pibt::tests::Plain;

    #[test]
    fn waits_for_a_crossing_agent_and_never_ends_where_one_passes_later() {
        // A corridor 0-1-2-3-4 and a bay 5 off node 2. Agent 1 (fixed)
        // waits two steps on 4, then walks to 0, where agent 0 starts on
        // its way to 4: they cannot pass in the corridor, so agent 0 has to
        // dodge into the bay and let agent 1 by.
        let adj = Plain::line_with_bay(5, 2);
        let g = Plain::new(adj, &[4, 0]);
        let horizon = 12;
        let mut walk = vec![4, 4, 4, 3, 2, 1, 0];
        walk.resize(horizon + 1, 0);
        let paths = vec![vec![0; horizon + 1], walk];
        let p = earliest(&g, 0, 0, 4, &paths, &[false, true], horizon, 10_000)
            .expect("a way round through the bay");
        assert_eq!(p.len(), horizon + 1);
        assert_eq!(p[horizon], 4);
        for t in 0..horizon {
            assert!(!g.meets(0, (p[t], p[t + 1]), 1, (paths[1][t], paths[1][t + 1])));
        }
        assert!(p.contains(&5), "dodged into the bay: {p:?}");
        let arrival = p.iter().rposition(|&u| u != 4).map_or(0, |k| k + 1);
        assert_eq!(arrival, 7, "{p:?}");
        // Without the bay there is no way past.
        let line = Plain::line(5);
        let g = Plain::new(line, &[4, 0]);
        assert!(earliest(&g, 0, 0, 4, &paths, &[false, true], horizon, 10_000).is_none());
    }

    #[test]
    fn the_arrival_waits_until_nobody_crosses_the_goal_again() {
        // A line 0-1-2-3-4-5; agent 1 (fixed) sweeps 5 → 1 along the line
        // by step 4 and stays. Agent 0 starts in a bay 6 off node 3 and
        // wants 3: it may reach 3 only after agent 1 has crossed it.
        let adj = Plain::line_with_bay(6, 3);
        let g = Plain::new(adj, &[3, 1]);
        let horizon = 10;
        let mut sweep = vec![5, 4, 3, 2, 1];
        sweep.resize(horizon + 1, 1);
        let paths = vec![vec![6; horizon + 1], sweep];
        let p = earliest(&g, 0, 6, 3, &paths, &[false, true], horizon, 10_000).unwrap();
        let arrival = p.iter().rposition(|&u| u != 3).map_or(0, |k| k + 1);
        // Agent 1 enters 3 at step 2 and leaves it at step 3: the earliest
        // arrival that it does not meet is step 3 (a rest from step 2 would
        // share the node with it).
        assert_eq!(arrival, 3, "{p:?}");
        for t in 0..horizon {
            assert!(!g.meets(0, (p[t], p[t + 1]), 1, (paths[1][t], paths[1][t + 1])));
        }
    }
}
