//! UNTRUSTED. The lattice of a crowded team: a square (cubic) lattice of the
//! free space whose spacing keeps two agents on neighbouring nodes apart
//! with their tube widths, each agent's start and target point joined to it,
//! and the geometric test of two synchronous moves ([`super::pibt::Graph`]).
//!
//! **Nodes.** Lattice points `lo + ρ + i·s` per coordinate (centred in the
//! arena), kept when the cube of the route's halo around them, grown by the
//! body radius, clearance and margin, is clear (as the route search keeps
//! its cubes, [`super::sipp`]); the largest halo and body of the team are
//! used for everyone. Each agent has two private nodes, its start and its
//! target point ([`super::route_tube`]'s choice), joined to the lattice
//! nodes within max-norm distance `s` (and to each other when that close)
//! by links whose bounding box, grown the same way, is clear. Every edge has
//! max-norm length at most `s`, so one step of `s / speed` is enough for
//! every move at the wall-speed limit.
//!
//! **When two moves meet.** Over a step both centres move on straight lines
//! at constant velocity, so their difference `p(t)` is linear in `t`. The
//! tubes are the cubes of half-widths `h_a`, `h_b` around the centres, and
//! the Euclidean distance between the two cubes is `‖(|p(t)| − h_a − h_b)₊‖`,
//! a convex function of `t` (a norm, monotone on the positive orthant, of
//! convex coordinates). The moves *meet* when its minimum over the step
//! (golden-section search) is below `r_a + r_b + c + slack`, the slack
//! leaving room for the certifier's rounding. The spacing `s = 2 r̄ + c +
//! 2 h̄ + 2·slack` keeps two agents resting on neighbouring nodes apart; an
//! agent following another straight along a line keeps the spacing
//! throughout; following round a corner brings the centres to `s/√2` and
//! meets, and so do a swap and two agents entering one node. Nothing here is
//! believed: the tubes are self-checked, each pair is re-checked with the
//! certifier's query, and `check` decides.

use std::collections::{HashMap, VecDeque};

use super::meets::{MoveTable, Shape};
use super::space::World;
use crate::scenario::Agent;

/// Most lattice nodes built (larger teams' rooms fall back to the route
/// search).
pub const MAX_NODES: usize = 200_000;

/// One agent's geometry on the lattice ([`Member::new`]).
#[derive(Debug, Clone)]
pub struct Member {
    start: Vec<f64>,
    target: Vec<f64>,
    half: f64,
    radius: f64,
    halo: f64,
    body: f64,
}

impl Member {
    /// `agent` as the route search flies it ([`super::route_tube`]): the
    /// narrowest tube (half-width a little over half the minimum width),
    /// its start and target points chosen as the route's (`route::end_point`:
    /// with the halo's clearance, so that a set against a wall is joined to
    /// the lattice too), the cube of the route's halo grown by the radius,
    /// clearance and margin `delta` (m) kept clear of the obstacles.
    pub fn of(world: &World, agent: &Agent, delta: f64) -> Result<Member, String> {
        let half = 0.5 * agent.min_width + 0.25 * delta;
        let body = agent.radius + world.clearance + delta;
        let fit = half + delta;
        let halo = half + 2.0 * delta;
        let point = |set, what| {
            super::route::end_point(world, set, fit, halo, body)
                .ok_or_else(|| format!("{}: no {what} point", agent.name))
        };
        Ok(Member {
            start: point(&agent.start, "start")?,
            target: point(&agent.target, "target")?,
            half,
            radius: agent.radius,
            halo,
            body,
        })
    }

    /// The tube half-width around the centre.
    pub fn half(&self) -> f64 {
        self.half
    }
}

/// The lattice with every agent's private nodes (see the module doc).
pub struct Lattice {
    dim: usize,
    /// Node positions: the lattice nodes first, then per agent its start
    /// (`L + 2a`) and its target (`L + 2a + 1`).
    pos: Vec<Vec<f64>>,
    /// Number of lattice nodes `L`.
    shared: usize,
    /// Lattice adjacency (lattice nodes only).
    adj: Vec<Vec<usize>>,
    /// Per agent: adjacency of its private nodes, and of the lattice nodes
    /// joined to them (the shared list plus the private node).
    own: Vec<HashMap<usize, Vec<usize>>>,
    /// Per agent: steps to its target (`u32::MAX` unreachable).
    dist: Vec<Vec<u32>>,
    members: Vec<Member>,
    clearance: f64,
    slack: f64,
    spacing: f64,
    /// See [`super::pibt::Graph::reach`].
    reach: f64,
    /// Grid point of each lattice node.
    grid: Vec<[i32; 3]>,
    /// The test tabled between lattice nodes (`None`: too many geometries).
    table: Option<MoveTable>,
}

impl Lattice {
    /// Builds the lattice of `world` for `members` (`margin`: the
    /// synthesis margin in metres), of spacing `s / refine` (`refine ≥ 1`;
    /// see the module doc). `None` when it would have more than
    /// [`MAX_NODES`] nodes, or an agent's target is not reachable from its
    /// start on it.
    pub fn new(world: &World, members: Vec<Member>, margin: f64, refine: usize) -> Option<Lattice> {
        let d = world.dim;
        let n = members.len();
        let fold = |f: fn(&Member) -> f64| members.iter().map(f).fold(0.0, f64::max);
        let (r, h) = (fold(|m| m.radius), fold(|m| m.half));
        let (halo, body) = (fold(|m| m.halo), fold(|m| m.body));
        let c = world.clearance;
        let slack = 0.02 * (2.0 * r + c) + 4.0 * margin;
        let s = (2.0 * r + c + 2.0 * h + 2.0 * slack) / refine.max(1) as f64;
        let rho = halo + body;
        let size = world.arena.size();
        let mut counts = Vec::with_capacity(d);
        let mut first = Vec::with_capacity(d);
        for k in 0..d {
            let room = size[k] - 2.0 * rho;
            if room < 0.0 {
                return None;
            }
            let m = (room / s).floor() as usize + 1;
            counts.push(m);
            first.push(world.arena.lo[k] + rho + 0.5 * (room - (m - 1) as f64 * s));
        }
        let total = counts
            .iter()
            .try_fold(1usize, |acc, &m| acc.checked_mul(m))?;
        if total > MAX_NODES {
            return None;
        }
        let cube_free = |p: &[f64], half: f64, body: f64| {
            let lo: Vec<f64> = p.iter().map(|x| x - half).collect();
            let hi: Vec<f64> = p.iter().map(|x| x + half).collect();
            world.box_free(&lo, &hi, body)
        };
        let link_free = |a: &[f64], b: &[f64], half: f64, body: f64| {
            let lo: Vec<f64> = (0..d).map(|k| a[k].min(b[k]) - half).collect();
            let hi: Vec<f64> = (0..d).map(|k| a[k].max(b[k]) + half).collect();
            world.box_free(&lo, &hi, body)
        };
        // Grid index → node id, for the free lattice points.
        let mut id = vec![usize::MAX; total];
        let mut pos: Vec<Vec<f64>> = Vec::new();
        let mut cell: Vec<Vec<usize>> = Vec::new();
        for g in 0..total {
            let ix = unflatten(g, &counts);
            let p: Vec<f64> = (0..d).map(|k| first[k] + ix[k] as f64 * s).collect();
            if cube_free(&p, halo, body) {
                id[g] = pos.len();
                pos.push(p);
                cell.push(ix);
            }
        }
        let shared = pos.len();
        let offsets = offsets(d);
        let mut adj = vec![Vec::new(); shared];
        for u in 0..shared {
            for off in &offsets {
                let Some(g) = shift(&cell[u], off, &counts) else {
                    continue;
                };
                let v = id[g];
                if v != usize::MAX && link_free(&pos[u], &pos[v], halo, body) {
                    adj[u].push(v);
                }
            }
        }
        // Private nodes, joined to the lattice nodes within `s`.
        let mut own: Vec<HashMap<usize, Vec<usize>>> = vec![HashMap::new(); n];
        for (a, m) in members.iter().enumerate() {
            let (sa, ta) = (shared + 2 * a, shared + 2 * a + 1);
            pos.push(m.start.clone());
            pos.push(m.target.clone());
            for (node, p) in [(sa, &m.start), (ta, &m.target)] {
                let near = corners(p, &first, s, &counts);
                let mut list = Vec::new();
                for g in near {
                    let v = id[g];
                    if v != usize::MAX && link_free(p, &pos[v], m.halo, m.body) {
                        list.push(v);
                        own[a].entry(v).or_insert_with(|| adj[v].clone()).push(node);
                    }
                }
                own[a].insert(node, list);
            }
            let close = (0..d).all(|k| (m.start[k] - m.target[k]).abs() <= s);
            if close && link_free(&m.start, &m.target, m.halo, m.body) {
                own[a].get_mut(&sa).expect("start node").push(ta);
                own[a].get_mut(&ta).expect("target node").push(sa);
            }
        }
        let reach = 1.01 * (2.0 * h + 2.0 * r + c + slack + 2.0 * s);
        let shapes: Vec<Shape> = members
            .iter()
            .map(|m| Shape {
                radius: m.radius,
                half: m.half,
            })
            .collect();
        let table = MoveTable::new(d, s, reach, c + slack, &shapes);
        let grid = cell
            .iter()
            .map(|ix| {
                let mut g = [0i32; 3];
                for (k, &i) in ix.iter().enumerate() {
                    g[k] = i as i32;
                }
                g
            })
            .collect();
        let mut lat = Lattice {
            dim: d,
            pos,
            shared,
            adj,
            own,
            dist: Vec::new(),
            members,
            clearance: c,
            slack,
            spacing: s,
            reach,
            grid,
            table,
        };
        lat.dist = (0..n).map(|a| lat.distances_to(a)).collect();
        (0..n)
            .all(|a| lat.dist[a][lat.start(a)] != u32::MAX)
            .then_some(lat)
    }

    /// The spacing of the lattice (`s / refine`).
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// Number of lattice nodes (without the private ones).
    pub fn lattice_nodes(&self) -> usize {
        self.shared
    }

    /// Agent `a`'s start node.
    pub fn start(&self, a: usize) -> usize {
        self.shared + 2 * a
    }

    /// Agent `a`'s target node.
    pub fn target(&self, a: usize) -> usize {
        self.shared + 2 * a + 1
    }

    /// Agent `a`'s geometry.
    pub fn member(&self, a: usize) -> &Member {
        &self.members[a]
    }

    /// Position of node `u`.
    pub fn at(&self, u: usize) -> &[f64] {
        &self.pos[u]
    }

    /// Breadth-first steps to agent `a`'s target over the nodes it may use.
    fn distances_to(&self, a: usize) -> Vec<u32> {
        let mut d = vec![u32::MAX; self.pos.len()];
        let goal = self.target(a);
        d[goal] = 0;
        let mut queue = VecDeque::from([goal]);
        while let Some(u) = queue.pop_front() {
            for &v in self.links(a, u) {
                if d[v] == u32::MAX {
                    d[v] = d[u] + 1;
                    queue.push_back(v);
                }
            }
        }
        d
    }

    /// The nodes agent `a` may reach from `u` in one step (links are
    /// symmetric).
    fn links(&self, a: usize, u: usize) -> &[usize] {
        if let Some(list) = self.own[a].get(&u) {
            return list;
        }
        if u < self.shared {
            &self.adj[u]
        } else {
            &[]
        }
    }

    /// The least Euclidean distance between the two agents' tube cubes over
    /// a step of the moves `am` and `bm`, below `need` or not
    /// ([`super::meets::cubes_meet`]).
    fn too_close(&self, a: usize, am: (usize, usize), b: usize, bm: (usize, usize)) -> bool {
        let (ma, mb) = (&self.members[a], &self.members[b]);
        let need = ma.radius + mb.radius + self.clearance + self.slack;
        let hh = ma.half + mb.half;
        let mut p0 = [0.0; 3];
        let mut p1 = [0.0; 3];
        for k in 0..self.dim {
            p0[k] = self.pos[bm.0][k] - self.pos[am.0][k];
            p1[k] = self.pos[bm.1][k] - self.pos[am.1][k];
        }
        super::meets::cubes_meet(self.dim, &p0, &p1, hh, need)
    }
}

impl super::pibt::Graph for Lattice {
    fn neighbours(&self, a: usize, u: usize) -> &[usize] {
        self.links(a, u)
    }

    fn distance(&self, a: usize, u: usize) -> u32 {
        self.dist[a][u]
    }

    /// The tabled test between lattice nodes, the direct one where a move
    /// touches a private node ([`super::meets`]).
    fn meets(&self, a: usize, am: (usize, usize), b: usize, bm: (usize, usize)) -> bool {
        // Starts farther apart than the reach in one coordinate: never.
        let (pa, pb) = (&self.pos[am.0], &self.pos[bm.0]);
        if (0..self.dim).any(|k| (pa[k] - pb[k]).abs() > self.reach) {
            return false;
        }
        let n = self.shared;
        match &self.table {
            Some(t) if am.0 < n && am.1 < n && bm.0 < n && bm.1 < n => {
                let g = &self.grid;
                t.meets(a, &g[am.0], &g[am.1], b, &g[bm.0], &g[bm.1])
            }
            _ => self.too_close(a, am, b, bm),
        }
    }

    fn nodes(&self) -> usize {
        self.pos.len()
    }

    fn place(&self, u: usize) -> Option<&[f64]> {
        Some(&self.pos[u])
    }

    /// Every edge has max-norm length at most the spacing, so over a step
    /// the centres' difference changes by at most twice it per coordinate;
    /// the moves meet only where it comes below `h_a + h_b + r_a + r_b + c
    /// + slack` ([`Lattice::too_close`]). Padded by 1 % for the rounding.
    fn reach(&self) -> f64 {
        self.reach
    }
}

/// Grid index of flat index `g` (first coordinate fastest).
fn unflatten(mut g: usize, counts: &[usize]) -> Vec<usize> {
    counts
        .iter()
        .map(|&m| {
            let i = g % m;
            g /= m;
            i
        })
        .collect()
}

/// Flat index of grid index `ix`.
fn flatten(ix: &[usize], counts: &[usize]) -> usize {
    ix.iter()
        .rev()
        .zip(counts.iter().rev())
        .fold(0, |acc, (&i, &m)| acc * m + i)
}

/// The neighbour offsets: every vector of `{-1, 0, 1}^d` but zero.
fn offsets(d: usize) -> Vec<Vec<i64>> {
    let total = 3usize.pow(d as u32);
    (0..total)
        .map(|mut g| {
            (0..d)
                .map(|_| {
                    let o = (g % 3) as i64 - 1;
                    g /= 3;
                    o
                })
                .collect::<Vec<i64>>()
        })
        .filter(|o| o.iter().any(|&x| x != 0))
        .collect()
}

/// Flat index of `ix + off`, if inside the grid.
fn shift(ix: &[usize], off: &[i64], counts: &[usize]) -> Option<usize> {
    let mut out = Vec::with_capacity(ix.len());
    for k in 0..ix.len() {
        let j = ix[k] as i64 + off[k];
        if j < 0 || j >= counts[k] as i64 {
            return None;
        }
        out.push(j as usize);
    }
    Some(flatten(&out, counts))
}

/// Flat indices of the lattice points within max-norm distance `s` of `p`
/// (the corners of its grid cell, clamped to the grid).
fn corners(p: &[f64], first: &[f64], s: f64, counts: &[usize]) -> Vec<usize> {
    let d = p.len();
    let mut ranges: Vec<Vec<usize>> = Vec::with_capacity(d);
    for k in 0..d {
        let x = (p[k] - first[k]) / s;
        let lo = x.floor().max(0.0) as usize;
        let hi = (x.ceil().max(0.0) as usize).min(counts[k] - 1);
        let mut r: Vec<usize> = (lo.min(counts[k] - 1)..=hi).collect();
        r.retain(|&i| (first[k] + i as f64 * s - p[k]).abs() <= s);
        ranges.push(r);
    }
    let mut out = vec![Vec::new()];
    for r in ranges {
        out = out
            .into_iter()
            .flat_map(|pre: Vec<usize>| {
                r.iter().map(move |&i| {
                    let mut v = pre.clone();
                    v.push(i);
                    v
                })
            })
            .collect();
    }
    out.iter().map(|ix| flatten(ix, counts)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(size: f64) -> World {
        use crate::synth::gen::{shapes, GenParams};
        let p = GenParams {
            radius: 0.25,
            ..GenParams::new(2, 2, 0, 1)
        };
        World::new(&shapes::room(&p, size).unwrap().1)
    }

    fn member(start: [f64; 2], target: [f64; 2]) -> Member {
        Member {
            start: start.to_vec(),
            target: target.to_vec(),
            half: 0.05,
            radius: 0.25,
            halo: 0.05,
            body: 0.25,
        }
    }

    #[test]
    fn neighbours_rest_apart_and_a_corner_following_or_a_swap_meets() {
        let w = world(4.0);
        let m = vec![
            member([1.0, 1.0], [3.0, 3.0]),
            member([3.0, 1.0], [1.0, 3.0]),
        ];
        let lat = Lattice::new(&w, m.clone(), 1e-5, 1).unwrap();
        let s = lat.spacing();
        assert!(s > 0.6 && s < 0.65, "spacing {s}");
        // Find a lattice node with its right and upper neighbours.
        let find = |u: usize, dx: f64, dy: f64| {
            (0..lat.lattice_nodes()).find(|&v| {
                let (p, q) = (lat.at(u), lat.at(v));
                (q[0] - p[0] - dx * s).abs() < 1e-9 && (q[1] - p[1] - dy * s).abs() < 1e-9
            })
        };
        let (u, r, up) = (0..lat.lattice_nodes())
            .find_map(|u| Some((u, find(u, 1.0, 0.0)?, find(u, 0.0, 1.0)?)))
            .unwrap();
        let diag = find(u, 1.0, 1.0).unwrap();
        // At rest on neighbouring nodes, and on diagonal ones: apart.
        assert!(!lat.too_close(0, (u, u), 1, (r, r)));
        assert!(!lat.too_close(0, (up, up), 1, (r, r)));
        // Following straight along a line: apart.
        let rr = find(r, 1.0, 0.0).unwrap();
        assert!(!lat.too_close(0, (u, r), 1, (r, rr)));
        // Following round a corner (r leaves up to diag, u enters r): meets.
        assert!(lat.too_close(0, (u, r), 1, (r, diag)));
        // A swap and one node for two: meet.
        assert!(lat.too_close(0, (u, r), 1, (r, u)));
        assert!(lat.too_close(0, (u, r), 1, (diag, r)));
        // Crossing diagonals of one cell: meet.
        assert!(lat.too_close(0, (u, diag), 1, (r, up)));
        // The tabled test answers as the direct one between lattice nodes.
        use super::super::pibt::Graph;
        let some = [u, r, up, diag, rr];
        for &a0 in &some {
            for &b0 in &some {
                for &a1 in lat.adj[a0].iter().chain([&a0]) {
                    for &b1 in lat.adj[b0].iter().chain([&b0]) {
                        let (am, bm) = ((a0, a1), (b0, b1));
                        assert_eq!(lat.meets(0, am, 1, bm), lat.too_close(0, am, 1, bm));
                    }
                }
            }
        }
        assert!(lat.table.is_some());
        // Every agent reaches its target on the lattice.
        for a in 0..2 {
            assert!(lat.dist[a][lat.start(a)] < u32::MAX);
        }
        // At half the spacing the same test keeps agents two nodes apart:
        // neighbours at rest meet, agents two nodes apart do not.
        let fine = Lattice::new(&w, m, 1e-5, 2).unwrap();
        assert!((fine.spacing() - 0.5 * s).abs() < 1e-12);
        let (u, r) = (0..fine.lattice_nodes())
            .find_map(|u| {
                let p = fine.at(u);
                let r = (0..fine.lattice_nodes()).find(|&v| {
                    let q = fine.at(v);
                    (q[0] - p[0] - 2.0 * fine.spacing()).abs() < 1e-9 && (q[1] - p[1]).abs() < 1e-9
                })?;
                Some((u, r))
            })
            .unwrap();
        let mid = (0..fine.lattice_nodes())
            .find(|&v| {
                let (p, q) = (fine.at(u), fine.at(v));
                (q[0] - p[0] - fine.spacing()).abs() < 1e-9 && (q[1] - p[1]).abs() < 1e-9
            })
            .unwrap();
        assert!(fine.too_close(0, (u, u), 1, (mid, mid)));
        assert!(!fine.too_close(0, (u, u), 1, (r, r)));
    }

    #[test]
    fn a_room_too_small_for_the_lattice_gives_none() {
        let w = world(4.0);
        // A target walled in by nothing but the arena is still reachable;
        // a member whose body does not fit the arena leaves no lattice.
        let mut big = member([2.0, 2.0], [2.0, 2.0]);
        big.body = 2.5;
        assert!(Lattice::new(&w, vec![big], 1e-5, 1).is_none());
    }
}
