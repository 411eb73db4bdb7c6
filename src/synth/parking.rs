//! UNTRUSTED. An order of planning in which no agent is walled off from its
//! target by the agents planned before it, once they have parked.
//!
//! In prioritized planning an agent plans around the tubes of the agents
//! before it, and each of them ends parked at its target for the rest of the
//! horizon. In a dense team the parked agents form walls: an agent whose
//! target lies behind them has no route at all, however long it waits, and
//! the search proves it by exhausting the space-time lattice (the most
//! expensive answer it gives). Which agents park first is the order.
//!
//! [`peel`] builds the order from its end: the last agent is one whose
//! target is reachable from its start (on a coarse lattice of the static
//! free space) with every *other* agent parked at its target; it is removed,
//! and the one before it is chosen the same way among the rest, and so on.
//! Among the candidates the latest in the given order is taken, so an order
//! in which nobody is walled off is returned unchanged. When every remaining
//! agent is walled off (its route must then get in before the wall closes,
//! which the search may still find), the latest one is taken. The lattice,
//! the parked footprints (max-norm, as the route search's swept boxes) and
//! the bounded number of reachability tests make it a heuristic: nothing
//! depends on it but the order, and every plan is checked as always.

use std::collections::VecDeque;

use super::space::World;
use super::{choose_point, route};
use crate::scenario::Scenario;

/// Most lattice nodes per dimension.
const MAX_CELLS_2D: usize = 200;
/// Most lattice nodes per dimension in 3-D.
const MAX_CELLS_3D: usize = 40;

/// The coarse lattice of the static free space and the parked footprints.
struct Lattice {
    dim: usize,
    n: [usize; 3],
    cell: [f64; 3],
    lo: [f64; 3],
    free: Vec<bool>,
    /// Per node: how many parked agents' footprints cover it.
    parked: Vec<u32>,
}

impl Lattice {
    fn new(world: &World, body: f64) -> Lattice {
        let dim = world.dim;
        let size = world.arena.size();
        let cap = if dim == 2 { MAX_CELLS_2D } else { MAX_CELLS_3D };
        let mut n = [1usize; 3];
        let mut cell = [1.0f64; 3];
        let mut lo = [0.0f64; 3];
        for k in 0..dim {
            cell[k] = (size[k] / cap as f64).max(0.2 * body).max(1e-9);
            n[k] = ((size[k] / cell[k]).floor() as usize).clamp(1, cap);
            cell[k] = size[k] / n[k] as f64;
            lo[k] = world.arena.lo[k] + 0.5 * cell[k];
        }
        let total: usize = n[..dim].iter().product();
        let mut l = Lattice {
            dim,
            n,
            cell,
            lo,
            free: vec![false; total],
            parked: vec![0; total],
        };
        let mut p = [0.0; 3];
        for id in 0..total {
            l.centre(id, &mut p);
            l.free[id] = world.box_free_fast(&p[..dim], &p[..dim], body);
        }
        l
    }

    fn coords(&self, mut id: usize) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..self.dim {
            c[k] = id % self.n[k];
            id /= self.n[k];
        }
        c
    }

    fn id(&self, c: &[usize; 3]) -> usize {
        let mut id = 0;
        for k in (0..self.dim).rev() {
            id = id * self.n[k] + c[k];
        }
        id
    }

    fn centre(&self, id: usize, out: &mut [f64; 3]) {
        let c = self.coords(id);
        for k in 0..self.dim {
            out[k] = self.lo[k] + c[k] as f64 * self.cell[k];
        }
    }

    fn nearest(&self, p: &[f64]) -> usize {
        let mut c = [0usize; 3];
        for k in 0..self.dim {
            let x = ((p[k] - self.lo[k]) / self.cell[k]).round();
            c[k] = (x.max(0.0) as usize).min(self.n[k] - 1);
        }
        self.id(&c)
    }

    /// The nodes within max-norm distance `reach` of `p`.
    fn around(&self, p: &[f64], reach: f64, out: &mut Vec<usize>) {
        out.clear();
        let mut lo = [0usize; 3];
        let mut hi = [0usize; 3];
        for k in 0..self.dim {
            let a = ((p[k] - reach - self.lo[k]) / self.cell[k]).ceil().max(0.0) as usize;
            let b = ((p[k] + reach - self.lo[k]) / self.cell[k]).floor();
            if b < 0.0 || a >= self.n[k] {
                return;
            }
            lo[k] = a;
            hi[k] = (b as usize).min(self.n[k] - 1);
            if lo[k] > hi[k] {
                return;
            }
        }
        let mut c = lo;
        loop {
            out.push(self.id(&c));
            let mut k = 0;
            while k < self.dim {
                c[k] += 1;
                if c[k] <= hi[k] {
                    break;
                }
                c[k] = lo[k];
                k += 1;
            }
            if k == self.dim {
                return;
            }
        }
    }

    /// Calls `f` on every lattice neighbour of `u` (the 3^dim - 1 nodes
    /// around it, and `u` itself).
    fn neighbours(&self, u: usize, mut f: impl FnMut(usize)) {
        let c = self.coords(u);
        let mut d = [0i64; 3];
        let span = 3usize.pow(self.dim as u32);
        for m in 0..span {
            let mut x = m;
            for dk in d.iter_mut().take(self.dim) {
                *dk = (x % 3) as i64 - 1;
                x /= 3;
            }
            let mut v = [0usize; 3];
            let mut inside = true;
            for k in 0..self.dim {
                let y = c[k] as i64 + d[k];
                if y < 0 || y >= self.n[k] as i64 {
                    inside = false;
                    break;
                }
                v[k] = y as usize;
            }
            if inside {
                f(self.id(&v));
            }
        }
    }

    /// Whether node `w` is open to a mover: free and under no parked
    /// footprint.
    fn open(&self, w: usize) -> bool {
        self.free[w] && self.parked[w] == 0
    }

    /// Whether `to` is reachable from `from` through free nodes no parked
    /// footprint covers (the two ends always count as free); `seen` is
    /// scratch, `mark` a value it does not hold yet.
    fn reachable(&self, from: usize, to: usize, seen: &mut [u32], mark: u32) -> bool {
        let mut queue = VecDeque::new();
        seen[from] = mark;
        queue.push_back(from);
        while let Some(u) = queue.pop_front() {
            if u == to {
                return true;
            }
            self.neighbours(u, |w| {
                if seen[w] != mark && (w == to || self.open(w)) {
                    seen[w] = mark;
                    queue.push_back(w);
                }
            });
        }
        false
    }

    /// The connected components of the open nodes: a label per node,
    /// [`CLOSED`] for the others.
    fn components(&self) -> Vec<u32> {
        let mut label = vec![CLOSED; self.free.len()];
        let mut next = 0u32;
        let mut queue = VecDeque::new();
        for root in 0..self.free.len() {
            if label[root] != CLOSED || !self.open(root) {
                continue;
            }
            label[root] = next;
            queue.push_back(root);
            while let Some(u) = queue.pop_front() {
                self.neighbours(u, |w| {
                    if label[w] == CLOSED && self.open(w) {
                        label[w] = next;
                        queue.push_back(w);
                    }
                });
            }
            next += 1;
        }
        label
    }
}

/// The label of a node that is not open ([`Lattice::components`]).
const CLOSED: u32 = u32::MAX;

/// The lattice with every agent of `order` parked at its target, each
/// agent's start and target node, and the nodes each parked body covers
/// (for a mover of the smallest body and half-width).
struct Parked {
    lattice: Lattice,
    starts: Vec<usize>,
    targets: Vec<usize>,
    foot: Vec<Vec<usize>>,
}

impl Parked {
    fn new(
        world: &World,
        scenario: &Scenario,
        order: &[usize],
        margin: f64,
        crowded: bool,
    ) -> Parked {
        let agents = &scenario.agents;
        let delta = margin * world.scale();
        let half = |i: usize| {
            let w = if crowded {
                agents[i].min_width
            } else {
                route::widths(&agents[i])[0]
            };
            0.5 * w + 0.25 * delta
        };
        // The smallest mover: body (radius and clearance) and half-width.
        let smallest_body = order
            .iter()
            .map(|&i| agents[i].radius + world.clearance + delta)
            .fold(f64::INFINITY, f64::min);
        let smallest_half = order.iter().map(|&i| half(i)).fold(f64::INFINITY, f64::min);
        let mut lattice = Lattice::new(world, smallest_body + smallest_half);
        // Each agent's start and target points (as the route chooses them).
        let point = |i: usize, set: &crate::scenario::Aabb| {
            let body = agents[i].radius + world.clearance + delta;
            choose_point(world, set, half(i) + delta, body).unwrap_or_else(|| set.center())
        };
        let starts: Vec<Vec<f64>> = (0..agents.len())
            .map(|i| point(i, &agents[i].start))
            .collect();
        let targets: Vec<Vec<f64>> = (0..agents.len())
            .map(|i| point(i, &agents[i].target))
            .collect();
        let mut foot: Vec<Vec<usize>> = vec![Vec::new(); agents.len()];
        let mut scratch = Vec::new();
        for &i in order {
            let reach = half(i) + agents[i].radius + smallest_body + smallest_half;
            lattice.around(&targets[i], reach, &mut scratch);
            if crowded {
                // The route search of a crowded team keeps clear in the
                // Euclidean norm: drop the nodes only the max norm covers.
                let apart = half(i) + smallest_half;
                let m = agents[i].radius + smallest_body;
                let mut c = [0.0; 3];
                scratch.retain(|&id| {
                    lattice.centre(id, &mut c);
                    let sum: f64 = (0..world.dim)
                        .map(|k| ((c[k] - targets[i][k]).abs() - apart).max(0.0).powi(2))
                        .sum();
                    sum < m * m
                });
            }
            foot[i] = scratch.clone();
            for &c in &foot[i] {
                lattice.parked[c] += 1;
            }
        }
        Parked {
            starts: starts.iter().map(|p| lattice.nearest(p)).collect(),
            targets: targets.iter().map(|p| lattice.nearest(p)).collect(),
            lattice,
            foot,
        }
    }

    fn unpark(&mut self, i: usize) {
        self.foot[i]
            .iter()
            .for_each(|&c| self.lattice.parked[c] -= 1);
    }

    fn repark(&mut self, i: usize) {
        self.foot[i]
            .iter()
            .for_each(|&c| self.lattice.parked[c] += 1);
    }

    /// Whether agent `a` reaches its target with the parked agents in the
    /// way: its own footprint does not wall it off; another's on its start
    /// does (the other must park after it has left).
    fn reaches(&mut self, a: usize, seen: &mut [u32], mark: u32) -> bool {
        let (s, t) = (self.starts[a], self.targets[a]);
        self.unpark(a);
        let ok = self.lattice.parked[s] == 0 && self.lattice.reachable(s, t, seen, mark);
        self.repark(a);
        ok
    }
}

/// Reachability with every agent parked, answered for one agent at a time
/// without a flood each: the open nodes' components are labelled once, and
/// agent `a`'s question (its own footprint lifted, [`Parked::reaches`]) is a
/// search over the components and the few nodes only `a`'s footprint
/// closes. It gives the flood's answer exactly: a path through open nodes
/// and lifted nodes visits whole components, and leaves a component only
/// to a lifted node or the target.
struct Walls {
    parked: Parked,
    label: Vec<u32>,
    /// Per node: the last agent (+1) whose footprint lifted it.
    lifted: Vec<u32>,
    /// Per node and per component: the last query (+1) that reached it.
    seen: Vec<u32>,
    seen_label: Vec<u32>,
}

impl Walls {
    fn new(world: &World, scenario: &Scenario, margin: f64) -> Walls {
        let all: Vec<usize> = (0..scenario.agents.len()).collect();
        let parked = Parked::new(world, scenario, &all, margin, false);
        let label = parked.lattice.components();
        let nodes = label.len();
        let count = label
            .iter()
            .filter(|&&l| l != CLOSED)
            .max()
            .map_or(0, |&l| l as usize + 1);
        Walls {
            parked,
            label,
            lifted: vec![0; nodes],
            seen: vec![0; nodes],
            seen_label: vec![0; count],
        }
    }

    /// [`Parked::reaches`] for agent `a`, every other agent parked.
    fn reaches(&mut self, a: usize) -> bool {
        let mark = a as u32 + 1;
        let p = &self.parked;
        let l = &p.lattice;
        let (s, t) = (p.starts[a], p.targets[a]);
        let own = |c: usize| p.foot[a].contains(&c);
        if l.parked[s] - u32::from(own(s)) != 0 {
            return false;
        }
        if s == t {
            return true;
        }
        // The nodes only a's footprint closes, and which of them touch
        // each component.
        let mut by_label: std::collections::HashMap<u32, Vec<usize>> = Default::default();
        for &c in &p.foot[a] {
            if l.free[c] && l.parked[c] == 1 {
                self.lifted[c] = mark;
            }
        }
        for &c in &p.foot[a] {
            if self.lifted[c] == mark {
                l.neighbours(c, |w| {
                    if self.label[w] != CLOSED {
                        by_label.entry(self.label[w]).or_default().push(c);
                    }
                });
            }
        }
        // The components next to the target.
        let mut at_target = Vec::new();
        l.neighbours(t, |w| {
            if self.label[w] != CLOSED {
                at_target.push(self.label[w]);
            }
        });
        let mut queue = VecDeque::new();
        self.seen[s] = mark;
        queue.push_back(s);
        while let Some(u) = queue.pop_front() {
            let mut found = false;
            let mut reached = Vec::new();
            l.neighbours(u, |w| {
                if w == t {
                    found = true;
                } else if self.label[w] != CLOSED {
                    if self.seen_label[self.label[w] as usize] != mark {
                        self.seen_label[self.label[w] as usize] = mark;
                        reached.push(self.label[w]);
                    }
                } else if self.lifted[w] == mark && self.seen[w] != mark {
                    self.seen[w] = mark;
                    queue.push_back(w);
                }
            });
            if found || reached.iter().any(|c| at_target.contains(c)) {
                return true;
            }
            for c in reached {
                for &w in by_label.get(&c).into_iter().flatten() {
                    if self.seen[w] != mark {
                        self.seen[w] = mark;
                        queue.push_back(w);
                    }
                }
            }
        }
        false
    }
}

/// How many agents are walled off from their targets, as far as the coarse
/// lattice of [`peel`] tells, with every other agent parked at its target.
pub fn walled_off(world: &World, scenario: &Scenario, margin: f64) -> usize {
    if scenario.agents.len() < 2 {
        return 0;
    }
    let mut w = Walls::new(world, scenario, margin);
    (0..scenario.agents.len())
        .filter(|&a| !w.reaches(a))
        .count()
}

/// Whether the team is *crowded*: some agent is [`walled_off`] (its route
/// search then tries the narrowest tube first and tests clearance in the
/// Euclidean norm, [`crate::synth::RouteSpec`]). Stops at the first
/// walled-off agent. [`peel`] changes no order of a team that is not
/// crowded: with every other agent parked each one reaches its target, and
/// fewer parked agents only open the lattice.
pub fn crowded(world: &World, scenario: &Scenario, margin: f64) -> bool {
    crowding(world, scenario, margin).crowded
}

/// How crowded a team is, on the coarse lattice of [`peel`] with every
/// agent parked at its target ([`crowding`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crowding {
    /// Some agent is walled off ([`crowded`]).
    pub crowded: bool,
    /// The share of the lattice's free nodes that some parked footprint
    /// covers: the team's footprint against the free space (0 for fewer
    /// than two agents).
    pub covered: f64,
}

impl Crowding {
    /// The team is *dense* ([`DENSE`]): its parked footprints cover at
    /// least that share of the free space.
    pub fn dense(&self) -> bool {
        self.covered >= DENSE
    }
}

/// The share of the free space ([`Crowding::covered`]) from which a team is
/// dense: planned prioritized, such a team's later agents weave round many
/// parked and moving ones (proofs/negotiation.md, "Which plan is taken").
pub const DENSE: f64 = 0.1;

/// [`crowded`] and [`Crowding::covered`], from one lattice.
pub fn crowding(world: &World, scenario: &Scenario, margin: f64) -> Crowding {
    if scenario.agents.len() < 2 {
        return Crowding {
            crowded: false,
            covered: 0.0,
        };
    }
    let mut w = Walls::new(world, scenario, margin);
    let l = &w.parked.lattice;
    let free = l.free.iter().filter(|&&f| f).count();
    let under = (l.free.iter().zip(&l.parked))
        .filter(|&(&f, &p)| f && p > 0)
        .count();
    let covered = under as f64 / free.max(1) as f64;
    let crowded = (0..scenario.agents.len()).any(|a| !w.reaches(a));
    Crowding { crowded, covered }
}

/// `order` rearranged so that, as far as a coarse lattice tells, no agent's
/// target is walled off by the agents before it parked at theirs (see the
/// module doc). Returns `order` itself when nobody is walled off. With
/// `crowded` ([`walled_off`]) the footprints are those the crowded route
/// search keeps clear of: tubes of the minimum width, in the Euclidean norm.
pub fn peel(
    world: &World,
    scenario: &Scenario,
    order: &[usize],
    margin: f64,
    crowded: bool,
) -> Vec<usize> {
    let n = order.len();
    if n < 2 {
        return order.to_vec();
    }
    let mut p = Parked::new(world, scenario, order, margin, crowded);
    let mut seen = vec![0u32; p.lattice.free.len()];
    let mut mark = 0u32;
    let mut left: Vec<usize> = order.to_vec();
    let mut tail: Vec<usize> = Vec::with_capacity(n);
    // Bounded work: after this many tests the rest keep their order.
    let mut tests_left = 16 * n + 64;
    let mut changed = false;
    while !left.is_empty() {
        let mut pick = left.len() - 1;
        for k in (0..left.len()).rev() {
            if tests_left == 0 {
                break;
            }
            tests_left -= 1;
            mark += 1;
            if p.reaches(left[k], &mut seen, mark) {
                pick = k;
                break;
            }
        }
        if pick != left.len() - 1 {
            changed = true;
        }
        let a = left.remove(pick);
        p.unpark(a);
        tail.push(a);
    }
    if !changed {
        return order.to_vec();
    }
    tail.reverse();
    tail
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{from_str, Syntax};

    /// A scenario of agents of r = 0.25 m in the arena `[0, hi]`, with
    /// `body` (obstacles and agents) appended.
    fn scenario(name: &str, hi: [f64; 2], body: &str) -> Scenario {
        let text = format!(
            r#"format = "tubecert-scenario/v1"
name = "{name}"
dimension = 2
[arena]
lo = [0.0, 0.0]
hi = [{:?}, {:?}]
[defaults]
radius = 0.25
deadline = 60.0
min_width = 0.1
max_width = 0.4
input_bound = 1.0
dynamics = {{ model = "single_integrator", gain_min = 0.8, gain_max = 1.2 }}
{body}"#,
            hi[0], hi[1]
        );
        from_str(&text, Syntax::Toml).expect("valid scenario")
    }

    /// A TOML `[[agents]]` entry whose start and target are squares of
    /// 0.5 m with the given lower corners.
    fn agent_entry(name: &str, start: [f64; 2], target: [f64; 2]) -> String {
        let square = |lo: [f64; 2]| format!("{{ lo = {lo:?}, hi = {:?} }}", lo.map(|x| x + 0.5));
        format!(
            "[[agents]]\nname = \"{name}\"\nstart = {}\ntarget = {}\n",
            square(start),
            square(target)
        )
    }

    /// A corridor 1.2 m wide (a parked agent of r = 0.25 closes it) with
    /// agent `deep` going to its far end and, with `mouth`, agent `mouth` to
    /// its middle; `extra` adds an agent in a room of its own, walled off by
    /// nobody.
    fn corridor_of(mouth: bool, extra: bool) -> Scenario {
        let mut body = String::from(
            r#"[[obstacles]]
name = "wall"
box = { lo = [2.0, 1.2], hi = [12.0, 4.0] }
"#,
        );
        if mouth {
            body.push_str(&agent_entry("mouth", [0.3, 2.0], [5.75, 0.35]));
        }
        body.push_str(&agent_entry("deep", [0.3, 3.0], [11.0, 0.35]));
        if extra {
            body.push_str(&agent_entry("aside", [1.2, 3.0], [1.2, 2.0]));
        }
        scenario("corridor", [12.0, 4.0], &body)
    }

    /// The corridor with agent `mouth` ([`corridor_of`]).
    fn corridor(extra: bool) -> Scenario {
        corridor_of(true, extra)
    }

    /// A team's parked footprints cover more of the free space the larger
    /// its bodies: generated 2-D teams of r = 0.25 m are dense though
    /// nobody is walled off in them (the CLI's thread test plans the
    /// first), the same teams of the default r = 0.05 m are not, nor is a
    /// team of one.
    #[test]
    fn dense_teams_are_told_by_the_share_their_parked_footprints_cover() {
        use crate::synth::gen::{self, GenParams};
        let margin = crate::synth::Settings::default().margin;
        for (n, seed) in [(30, 5), (40, 8), (70, 3)] {
            let covered = |radius: f64| {
                let p = GenParams {
                    radius,
                    ..GenParams::new(n, 2, 10, seed)
                };
                let s = gen::generate(&p).unwrap().1;
                crowding(&World::new(&s), &s, margin)
            };
            let (wide, narrow) = (covered(0.25), covered(0.05));
            assert!(wide.dense() && !wide.crowded, "{n}/{seed}: {wide:?}");
            assert!(!narrow.dense() && !narrow.crowded, "{n}/{seed}: {narrow:?}");
            assert!(wide.covered > 2.0 * narrow.covered, "{wide:?} {narrow:?}");
        }
        let one = gen::generate(&gen::GenParams::new(1, 2, 3, 1)).unwrap().1;
        assert_eq!(crowding(&World::new(&one), &one, margin).covered, 0.0);
    }

    /// The component search of [`Walls`] gives the flood's answer for every
    /// agent, on teams that are crowded and teams that are not, in 2-D and
    /// 3-D.
    #[test]
    fn the_component_search_answers_as_the_flood() {
        use crate::synth::gen::{self, shapes, GenParams};
        let room = |n: usize, seed: u64| GenParams {
            radius: 0.25,
            ..GenParams::new(n, 2, 5, seed)
        };
        let teams = [
            shapes::room(&room(50, 0), 10.0).unwrap().1,
            shapes::room(&room(20, 7), 10.0).unwrap().1,
            gen::generate(&GenParams::new(30, 2, 6, 3)).unwrap().1,
            gen::generate(&GenParams::new(20, 3, 4, 5)).unwrap().1,
            corridor(true),
        ];
        let mut walled = 0;
        for s in &teams {
            let world = World::new(s);
            let mut w = Walls::new(&world, s, 1e-6);
            let all: Vec<usize> = (0..s.agents.len()).collect();
            let mut p = Parked::new(&world, s, &all, 1e-6, false);
            let mut seen = vec![0u32; p.lattice.free.len()];
            for a in 0..s.agents.len() {
                let flood = p.reaches(a, &mut seen, a as u32 + 1);
                assert_eq!(w.reaches(a), flood, "{} agent {a}", s.name);
                walled += usize::from(!flood);
            }
            let count = walled_off(&world, s, 1e-6);
            assert_eq!(crowded(&world, s, 1e-6), count > 0, "{}", s.name);
        }
        // Both answers occur.
        assert!(walled > 0);
    }

    #[test]
    fn an_agent_walled_off_by_one_parked_before_it_goes_first() {
        let s = corridor(false);
        let w = World::new(&s);
        // "mouth" parked in the corridor walls "deep" off: deep goes first.
        assert_eq!(peel(&w, &s, &[0, 1], 1e-6, false), vec![1, 0]);
        // Already in a good order: unchanged.
        assert_eq!(peel(&w, &s, &[1, 0], 1e-6, false), vec![1, 0]);
    }

    #[test]
    fn walled_off_counts_the_agents_the_others_parked_wall_off() {
        // "mouth" parked in the corridor walls "deep" off, nobody else is.
        let s = corridor(true);
        assert_eq!(walled_off(&World::new(&s), &s, 1e-6), 1);
        // Without "mouth" nobody is walled off.
        let open = corridor_of(false, true);
        assert_eq!(walled_off(&World::new(&open), &open, 1e-6), 0);
    }

    #[test]
    fn an_order_in_which_nobody_is_walled_off_is_kept() {
        let s = corridor(true);
        let w = World::new(&s);
        assert_eq!(peel(&w, &s, &[1, 0, 2], 1e-6, false), vec![1, 0, 2]);
        assert_eq!(peel(&w, &s, &[2, 1, 0], 1e-6, false), vec![2, 1, 0]);
        // Only the walled-off pair is reordered; "aside" keeps its place
        // as far as it can (it is the latest that nobody walls off).
        let o = peel(&w, &s, &[0, 1, 2], 1e-6, false);
        let deep = o.iter().position(|&i| i == 1).unwrap();
        let mouth = o.iter().position(|&i| i == 0).unwrap();
        assert!(deep < mouth, "{o:?}");
        assert_eq!(o[2], 2, "{o:?}");
    }

    #[test]
    fn a_target_on_another_agents_start_parks_after_that_agent_left() {
        // "b" parks on "a"'s start: a must go first.
        let s = scenario(
            "on-start",
            [10.0, 10.0],
            r#"[[agents]]
name = "a"
start = { lo = [4.0, 4.0], hi = [4.5, 4.5] }
target = { lo = [8.0, 8.0], hi = [8.5, 8.5] }
[[agents]]
name = "b"
start = { lo = [1.0, 1.0], hi = [1.5, 1.5] }
target = { lo = [4.1, 4.1], hi = [4.6, 4.6] }
"#,
        );
        let w = World::new(&s);
        assert_eq!(peel(&w, &s, &[1, 0], 1e-6, false), vec![0, 1]);
        assert_eq!(peel(&w, &s, &[0, 1], 1e-6, false), vec![0, 1]);
    }
}
