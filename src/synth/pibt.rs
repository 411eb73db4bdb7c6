//! UNTRUSTED. Priority inheritance with backtracking (PIBT, after Okumura
//! et al.) on a graph whose conflicts are geometric: synchronous steps in
//! which every agent stays or moves along one edge, for crowded teams whose
//! agents must move interleaved (proofs/negotiation.md, "Crowded teams on a
//! lattice").
//!
//! **A step.** The agents decide in order of priority (highest first). An
//! agent tries its candidates (its node and its neighbours, nearest to its
//! goal first); a candidate is refused when the move meets a decided
//! agent's move, or the stay or the tentative move of an agent on the
//! current chain of pushes (its ancestors). The undecided agents whose stay
//! the move would meet are pushed: each decides in turn, inheriting the
//! priority; when one of them cannot move out of the way, the candidate is
//! given up (that agent now stays) and the next is tried. With no candidate
//! left the agent stays.
//!
//! **Why a step is conflict-free.** Invariant: the stay of every undecided
//! agent meets no decided move. It holds at the start of a step (the
//! configuration is conflict-free), and a decision keeps it: a move is only
//! taken once every undecided agent whose stay it meets has been pushed and
//! has decided a move that does not meet it, and the pushed agents' moves
//! respect their ancestors' stays. So an agent that ends up staying meets no
//! decided move, and every pair of decided moves was tested against each
//! other (the later one against the earlier). Nothing here is believed: the
//! moves become tubes that the pair re-check and `check` decide on.
//!
//! **Priorities.** An agent away from its goal gains 1 a step; at its goal
//! its priority falls back to its tie-break in `(0, 1)`, so agents that have
//! arrived are pushed off their goals by the ones still travelling and come
//! back. PIBT alone is not complete; the run stops when every agent is at
//! its goal, or after `max_steps`.

/// The graph and its geometry, as seen by the planner.
pub trait Graph {
    /// The nodes agent `a` may move to from `u` in one step (not `u`).
    fn neighbours(&self, a: usize, u: usize) -> &[usize];
    /// Steps from `u` to agent `a`'s goal (`u32::MAX`: unreachable).
    fn distance(&self, a: usize, u: usize) -> u32;
    /// Agents `a` and `b` moving `a.0 → a.1` and `b.0 → b.1` over the same
    /// step come too close (a stay is a move `u → u`).
    fn meets(&self, a: usize, am: (usize, usize), b: usize, bm: (usize, usize)) -> bool;
    /// Number of nodes (the ids are `0..nodes()`).
    fn nodes(&self) -> usize;
    /// Node `u`'s point, when the graph has geometry: two agents whose
    /// moves start at points farther apart than [`Graph::reach`] in some
    /// coordinate never meet over that step.
    fn place(&self, _u: usize) -> Option<&[f64]> {
        None
    }
    /// See [`Graph::place`].
    fn reach(&self) -> f64 {
        f64::INFINITY
    }
}

/// Every agent's node after each step: `paths[a][k]` is agent `a`'s node at
/// step `k` (`paths[a][0]` its start), all of the same length; `None` when
/// not every agent is at its goal after `max_steps` steps.
pub fn plan<G: Graph>(
    g: &G,
    starts: &[usize],
    goals: &[usize],
    max_steps: usize,
) -> Option<Vec<Vec<usize>>> {
    let paths = run(g, starts, goals, max_steps, 0);
    let done = (0..goals.len()).all(|a| paths[a].last() == Some(&goals[a]));
    done.then_some(paths)
}

/// Every agent's node after each step, as [`plan`], whether or not every
/// agent is at its goal at the end: the run stops when everyone is, or
/// after `max_steps` steps. Every step is conflict-free either way. `salt`
/// draws the tie-breaks (the agents' base priorities and the order of equal
/// candidates): 0 is [`plan`]'s; another salt is another run of the same
/// rules (the restarts of the lattice plan, [`super::crowd`]).
pub fn run<G: Graph>(
    g: &G,
    starts: &[usize],
    goals: &[usize],
    max_steps: usize,
    salt: u64,
) -> Vec<Vec<usize>> {
    let n = starts.len();
    let salt = salt << 40;
    let tie: Vec<f64> = (0..n).map(|a| tie_break(a as u64 ^ salt)).collect();
    let mut priority: Vec<f64> = tie.clone();
    let mut paths: Vec<Vec<usize>> = starts.iter().map(|&s| vec![s]).collect();
    let mut cur = starts.to_vec();
    for step in 0..max_steps {
        if cur == goals {
            return paths;
        }
        for a in 0..n {
            priority[a] = if cur[a] == goals[a] {
                tie[a]
            } else {
                priority[a] + 1.0
            };
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| priority[b].total_cmp(&priority[a]).then(a.cmp(&b)));
        let mut st = Step {
            g,
            cur: &cur,
            next: vec![None; n],
            tentative: vec![None; n],
            chain: Vec::new(),
            salt: step as u64 ^ salt,
        };
        for &a in &order {
            if st.next[a].is_none() {
                st.decide(a);
            }
        }
        let next: Vec<usize> = st
            .next
            .iter()
            .map(|v| v.expect("every agent decided"))
            .collect();
        cur = next;
        for a in 0..n {
            paths[a].push(cur[a]);
        }
    }
    paths
}

/// A deterministic tie-break in `(0, 1)` for agent `a`.
fn tie_break(a: u64) -> f64 {
    let mut x = a.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// The decisions of one step.
struct Step<'a, G: Graph> {
    g: &'a G,
    cur: &'a [usize],
    /// Decided next nodes.
    next: Vec<Option<usize>>,
    /// The candidate an agent on the chain is trying.
    tentative: Vec<Option<usize>>,
    /// The chain of pushes: the agents deciding, outermost first.
    chain: Vec<usize>,
    salt: u64,
}

impl<G: Graph> Step<'_, G> {
    /// Agent `a` moving to `v` meets no decided move and none of the
    /// chain's stays and tentative moves.
    fn allowed(&self, a: usize, v: usize) -> bool {
        let am = (self.cur[a], v);
        let decided = self
            .next
            .iter()
            .enumerate()
            .filter_map(|(b, n)| n.map(|n| (b, n)));
        for (b, n) in decided {
            if self.g.meets(a, am, b, (self.cur[b], n)) {
                return false;
            }
        }
        self.chain.iter().filter(|&&b| b != a).all(|&b| {
            let stay = (self.cur[b], self.cur[b]);
            let tried = self.tentative[b].map(|t| (self.cur[b], t));
            !self.g.meets(a, am, b, stay) && tried.is_none_or(|m| !self.g.meets(a, am, b, m))
        })
    }

    /// Agent `a` decides (see the module doc); `false` when it does not
    /// get out of its pusher's way.
    fn decide(&mut self, a: usize) -> bool {
        if let Some(v) = self.try_moves(a, false) {
            self.next[a] = Some(v);
            return true;
        }
        // Out of the pusher's way for the next step at least: a move that
        // meets only the pusher's tentative move (the pusher then does not
        // take that candidate; its stay is respected).
        if let Some(&p) = self.chain.last() {
            let kept = self.tentative[p].take();
            let got = self.try_moves(a, true);
            self.tentative[p] = kept;
            if let Some(v) = got {
                self.next[a] = Some(v);
                return false;
            }
        }
        self.next[a] = Some(self.cur[a]);
        false
    }

    /// The first of agent `a`'s candidates it can take, with every agent
    /// it pushes out of the way decided (`escape`: moves only, no stay).
    fn try_moves(&mut self, a: usize, escape: bool) -> Option<usize> {
        let u = self.cur[a];
        let mut cands: Vec<usize> = self.g.neighbours(a, u).to_vec();
        if !escape {
            cands.push(u);
        }
        let salt = self.salt;
        // Nearest to the goal first; then the fewest undecided agents in
        // the way, those resting on their goals counting most.
        let key = |v: usize| {
            let d = self.g.distance(a, v);
            let am = (u, v);
            let in_way: u32 = (0..self.cur.len())
                .filter(|&b| b != a && v != u && self.next[b].is_none())
                .filter(|&b| self.g.meets(a, am, b, (self.cur[b], self.cur[b])))
                .map(|b| {
                    if self.g.distance(b, self.cur[b]) == 0 {
                        4
                    } else {
                        1
                    }
                })
                .sum();
            (
                d,
                in_way,
                tie_break(salt ^ ((v as u64) << 20) ^ a as u64).to_bits(),
            )
        };
        cands.sort_by_cached_key(|&v| key(v));
        self.chain.push(a);
        let mut got = None;
        for v in cands {
            if self.g.distance(a, v) == u32::MAX || !self.allowed(a, v) {
                continue;
            }
            if v == u {
                got = Some(u);
                break;
            }
            self.tentative[a] = Some(v);
            let am = (u, v);
            let n = self.cur.len();
            let pushed: Vec<usize> = (0..n)
                .filter(|&b| b != a && self.next[b].is_none() && !self.chain.contains(&b))
                .filter(|&b| self.g.meets(a, am, b, (self.cur[b], self.cur[b])))
                .collect();
            let mut ok = true;
            for b in pushed {
                if self.next[b].is_none() {
                    self.decide(b);
                }
                let nb = self.next[b].expect("decided");
                if self.g.meets(a, am, b, (self.cur[b], nb)) {
                    ok = false;
                    break;
                }
            }
            self.tentative[a] = None;
            if ok {
                got = Some(v);
                break;
            }
        }
        self.chain.pop();
        got
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A graph of points on a line or grid where two agents meet when they
    /// share a node or swap along an edge (the classic MAPF conflicts).
    pub(crate) struct Plain {
        pub(crate) adj: Vec<Vec<usize>>,
        pub(crate) dist: Vec<Vec<u32>>,
    }

    impl Plain {
        pub(crate) fn new(adj: Vec<Vec<usize>>, goals: &[usize]) -> Plain {
            let dist = goals
                .iter()
                .map(|&g| {
                    let mut d = vec![u32::MAX; adj.len()];
                    d[g] = 0;
                    let mut q = std::collections::VecDeque::from([g]);
                    while let Some(u) = q.pop_front() {
                        for &v in &adj[u] {
                            if d[v] == u32::MAX {
                                d[v] = d[u] + 1;
                                q.push_back(v);
                            }
                        }
                    }
                    d
                })
                .collect();
            Plain { adj, dist }
        }

        /// The adjacency of a corridor `0 - 1 - … - (n − 1)`.
        pub(crate) fn line(n: usize) -> Vec<Vec<usize>> {
            (0..n)
                .map(|u| {
                    let before = u.checked_sub(1);
                    let after = (u + 1 < n).then_some(u + 1);
                    before.into_iter().chain(after).collect()
                })
                .collect()
        }

        /// [`Plain::line`] of `n` nodes and a bay: node `n`, joined to node
        /// `at` only.
        pub(crate) fn line_with_bay(n: usize, at: usize) -> Vec<Vec<usize>> {
            let mut adj = Plain::line(n);
            adj[at].push(n);
            adj.push(vec![at]);
            adj
        }
    }

    impl Graph for Plain {
        fn neighbours(&self, _: usize, u: usize) -> &[usize] {
            &self.adj[u]
        }
        fn distance(&self, a: usize, u: usize) -> u32 {
            self.dist[a][u]
        }
        fn meets(&self, _: usize, am: (usize, usize), _: usize, bm: (usize, usize)) -> bool {
            am.1 == bm.1 || (am.0 == bm.1 && am.1 == bm.0)
        }
        fn nodes(&self) -> usize {
            self.adj.len()
        }
    }

    fn valid(g: &Plain, paths: &[Vec<usize>]) {
        for k in 1..paths[0].len() {
            for a in 0..paths.len() {
                let am = (paths[a][k - 1], paths[a][k]);
                assert!(am.0 == am.1 || g.adj[am.0].contains(&am.1), "step {k}");
                for b in a + 1..paths.len() {
                    let bm = (paths[b][k - 1], paths[b][k]);
                    assert!(
                        !g.meets(a, am, b, bm),
                        "agents {a} and {b} meet at step {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn two_agents_swap_head_on_through_a_passing_bay() {
        // A corridor 0-1-2-3 with a bay 4 joined to 1 and 2. Agent 0 goes
        // 0 → 3 and agent 1 goes 3 → 0: their shortest ways meet head on
        // in the corridor; pushed, one steps into the bay and lets the
        // other by.
        let adj = vec![vec![1], vec![0, 2, 4], vec![1, 3, 4], vec![2], vec![1, 2]];
        let goals = [3, 0];
        let g = Plain::new(adj, &goals);
        let paths = plan(&g, &[0, 3], &goals, 50).expect("PIBT swaps them");
        valid(&g, &paths);
        assert_eq!(paths[0].last(), Some(&3));
        assert_eq!(paths[1].last(), Some(&0));
        assert!(paths.iter().any(|p| p.contains(&4)), "someone used the bay");
        assert!(paths[0].len() <= 8, "{paths:?}");
    }

    #[test]
    fn a_full_cycle_rotates_and_a_dead_end_swap_is_reported() {
        // A ring of 4 with 3 agents each to the next node: one step.
        let ring = vec![vec![1, 3], vec![0, 2], vec![1, 3], vec![2, 0]];
        let goals = [1, 2, 3];
        let g = Plain::new(ring, &goals);
        let paths = plan(&g, &[0, 1, 2], &goals, 20).unwrap();
        valid(&g, &paths);
        assert_eq!(paths[0].len(), 2, "all move at once: {paths:?}");
        // A bare corridor 0-1-2: two agents cannot swap ends.
        let line = Plain::line(3);
        let goals = [2, 0];
        let g = Plain::new(line, &goals);
        assert!(plan(&g, &[0, 2], &goals, 40).is_none());
    }

    #[test]
    fn a_crowded_grid_of_eight_agents_reaches_a_permutation() {
        // A 3 × 3 grid with 8 agents rotating one place round the ring.
        let id = |x: usize, y: usize| 3 * y + x;
        let mut adj = vec![Vec::new(); 9];
        for y in 0..3 {
            for x in 0..3 {
                if x + 1 < 3 {
                    adj[id(x, y)].push(id(x + 1, y));
                    adj[id(x + 1, y)].push(id(x, y));
                }
                if y + 1 < 3 {
                    adj[id(x, y)].push(id(x, y + 1));
                    adj[id(x, y + 1)].push(id(x, y));
                }
            }
        }
        let ring = [0, 1, 2, 5, 8, 7, 6, 3];
        let starts: Vec<usize> = ring.to_vec();
        let goals: Vec<usize> = (0..8).map(|k| ring[(k + 4) % 8]).collect();
        let g = Plain::new(adj, &goals);
        let paths = plan(&g, &starts, &goals, 200).expect("solved");
        valid(&g, &paths);
        for a in 0..8 {
            assert_eq!(*paths[a].last().unwrap(), goals[a]);
        }
    }
}
