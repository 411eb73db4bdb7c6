//! UNTRUSTED path search: A* on a lattice over the arena (2-D and 3-D).
//!
//! The lattice spacing adapts to the arena, the smallest obstacle and the
//! tube width being tried, within a node budget. A node is free when the
//! cube of half-width `max(ρ, spacing/2)` around it is free (conservative
//! test), `ρ` being half the tube width + body radius + clearance + margin.
//! Moves go to all `3^d − 1` neighbours without cutting corners: a diagonal
//! move needs every node of the block it spans free. Then the bounding box of
//! the two nodes, grown by `ρ`, is free as well — each of its points is
//! within `max(ρ, spacing/2)` (per dimension) of some node of the block. The
//! corridor builder relies on that.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use super::space::World;

/// Most lattice nodes per dimension in the plane.
const MAX_NODES_2D: usize = 200;
/// Most lattice nodes per dimension in space.
const MAX_NODES_3D: usize = 48;

/// A lattice over the arena with an occupancy map for one clearance.
/// Nodes sit at `origin + i·cell` per dimension; the origin is chosen so that
/// the anchor (the path's start) is a node, which lets a start in a slot
/// barely wider than the tube leave along the slot.
pub(super) struct Grid {
    pub(super) dim: usize,
    pub(super) n: [usize; 3],
    pub(super) cell: [f64; 3],
    pub(super) origin: [f64; 3],
    pub(super) free: Vec<bool>,
}

impl Grid {
    pub(super) fn new(world: &World, spacing: f64, rho: f64, anchor: &[f64]) -> Grid {
        let dim = world.dim;
        let cap = if dim == 2 { MAX_NODES_2D } else { MAX_NODES_3D };
        let size = world.arena.size();
        let (alo, ahi) = (&world.arena.lo, &world.arena.hi);
        let mut n = [1usize; 3];
        let mut cell = [1.0f64; 3];
        let mut origin = [0.0f64; 3];
        for k in 0..dim {
            cell[k] = spacing.max(size[k] / cap as f64);
            let a = anchor[k].clamp(alo[k], ahi[k]);
            let below = ((a - alo[k]) / cell[k]).floor();
            origin[k] = a - below * cell[k];
            n[k] = (((ahi[k] - origin[k]) / cell[k]).floor() as usize + 1).clamp(1, cap + 1);
        }
        // Test half-width: every point within ρ of a move's bounding box is
        // within this of some node of the block the move spans.
        let half = (0..dim).map(|k| 0.5 * cell[k]).fold(rho, f64::max);
        let total: usize = n[..dim].iter().product();
        let mut g = Grid {
            dim,
            n,
            cell,
            origin,
            free: vec![true; total],
        };
        // Arena walls: per dimension, the node indices whose test cube fits.
        let fits: Vec<Vec<bool>> = (0..dim)
            .map(|k| {
                (0..g.n[k])
                    .map(|i| {
                        let c = g.origin[k] + i as f64 * g.cell[k];
                        c - half >= alo[k] && c + half <= ahi[k]
                    })
                    .collect()
            })
            .collect();
        for id in 0..total {
            let c = g.coords(id);
            g.free[id] = (0..dim).all(|k| fits[k][c[k]]);
        }
        // Obstacles: only the nodes near each one's bounding box.
        let mut p = [0.0f64; 3];
        for o in 0..world.obstacle_count() {
            let (olo, ohi) = world.obstacle_bounds(o);
            let mut range = [(0usize, 0usize); 3];
            let mut empty = false;
            for k in 0..dim {
                let a = ((olo[k] - half - g.origin[k]) / g.cell[k]).floor().max(0.0) as usize;
                let b = (((ohi[k] + half - g.origin[k]) / g.cell[k]).ceil().max(0.0) as usize)
                    .min(g.n[k] - 1);
                empty |= a > b;
                range[k] = (a, b);
            }
            if empty {
                continue;
            }
            let mut c = [range[0].0, range[1].0, range[2].0];
            loop {
                let id = g.index(&c);
                if g.free[id] {
                    g.centre_into(id, &mut p);
                    g.free[id] = world.misses_obstacle_fast(o, &p[..dim], &p[..dim], half);
                }
                let mut k = 0;
                while k < dim {
                    c[k] += 1;
                    if c[k] <= range[k].1 {
                        break;
                    }
                    c[k] = range[k].0;
                    k += 1;
                }
                if k == dim {
                    break;
                }
            }
        }
        g
    }

    pub(super) fn coords(&self, mut id: usize) -> [usize; 3] {
        let mut c = [0; 3];
        for k in 0..self.dim {
            c[k] = id % self.n[k];
            id /= self.n[k];
        }
        c
    }

    pub(super) fn index(&self, c: &[usize; 3]) -> usize {
        let mut id = 0;
        for k in (0..self.dim).rev() {
            id = id * self.n[k] + c[k];
        }
        id
    }

    pub(super) fn id(&self, c: &[i64]) -> Option<usize> {
        let mut id = 0;
        for k in (0..self.dim).rev() {
            if c[k] < 0 || c[k] >= self.n[k] as i64 {
                return None;
            }
            id = id * self.n[k] + c[k] as usize;
        }
        Some(id)
    }

    pub(super) fn centre_into(&self, id: usize, p: &mut [f64; 3]) {
        let c = self.coords(id);
        for k in 0..self.dim {
            p[k] = self.origin[k] + c[k] as f64 * self.cell[k];
        }
    }

    pub(super) fn centre(&self, id: usize) -> Vec<f64> {
        let mut p = [0.0; 3];
        self.centre_into(id, &mut p);
        p[..self.dim].to_vec()
    }

    /// Free lattice nodes near `p` (within one cell beyond the enclosing
    /// cell) that `link(p, node centre)` accepts: how a path's end points
    /// join the lattice.
    pub(super) fn near(&self, p: &[f64], link: impl Fn(&[f64], &[f64]) -> bool) -> Vec<usize> {
        let dim = self.dim;
        let f = self.floor(p);
        let mut out = Vec::new();
        let r = |k: usize| if k < dim { -1..=2 } else { 0..=0 };
        for x in r(0) {
            for y in r(1) {
                for z in r(2) {
                    let c = [f[0] + x, f[1] + y, f[2] + z];
                    if let Some(id) = self.id(&c[..dim]) {
                        if self.free[id] && link(p, &self.centre(id)) {
                            out.push(id);
                        }
                    }
                }
            }
        }
        out
    }

    /// The moves of the lattice: the `3^d − 1` neighbour offsets, their
    /// lengths, and per move the other nodes of the block it spans.
    pub(super) fn moves(&self) -> Moves {
        let dim = self.dim;
        let offs = offsets(dim);
        let len = offs
            .iter()
            .map(|o| {
                (0..dim)
                    .map(|k| (o[k] as f64 * self.cell[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        let blocks = offs
            .iter()
            .map(|o| {
                let nz: Vec<usize> = (0..dim).filter(|&k| o[k] != 0).collect();
                (1..(1u32 << nz.len()).saturating_sub(1))
                    .map(|mask| {
                        let mut b = [0i64; 3];
                        for (bit, &k) in nz.iter().enumerate() {
                            if mask & (1 << bit) != 0 {
                                b[k] = o[k];
                            }
                        }
                        b
                    })
                    .collect()
            })
            .collect();
        Moves { offs, len, blocks }
    }

    /// The free neighbours of node `id` reachable without cutting a corner
    /// (every node of the block the move spans is free), with the move's
    /// length.
    pub(super) fn neighbours(&self, id: usize, moves: &Moves, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let dim = self.dim;
        let c = self.coords(id);
        let c = [c[0] as i64, c[1] as i64, c[2] as i64];
        'moves: for ((o, len), block) in moves.offs.iter().zip(&moves.len).zip(&moves.blocks) {
            let nc = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
            let Some(nid) = self.id(&nc[..dim]) else {
                continue;
            };
            if !self.free[nid] {
                continue;
            }
            for b in block {
                let bc = [c[0] + b[0], c[1] + b[1], c[2] + b[2]];
                match self.id(&bc[..dim]) {
                    Some(bid) if self.free[bid] => {}
                    _ => continue 'moves,
                }
            }
            out.push((nid, *len));
        }
    }

    /// Lattice coordinates of the node at or below `p` (may be off the grid).
    pub(super) fn floor(&self, p: &[f64]) -> [i64; 3] {
        let mut c = [0; 3];
        for k in 0..self.dim {
            c[k] = ((p[k] - self.origin[k]) / self.cell[k]).floor() as i64;
        }
        c
    }
}

/// Weight of the distance-to-go in A*: slightly above 1 expands far fewer
/// nodes, at the price of paths up to that factor longer than the lattice
/// optimum (the corridor smooths them anyway).
pub(super) const HEURISTIC_WEIGHT: f64 = 1.2;

/// The lattice's moves ([`Grid::moves`]).
pub(super) struct Moves {
    offs: Vec<[i64; 3]>,
    len: Vec<f64>,
    blocks: Vec<Vec<[i64; 3]>>,
}

/// Offsets of the `3^d − 1` neighbours.
fn offsets(dim: usize) -> Vec<[i64; 3]> {
    let mut out = Vec::new();
    let r = |k: usize| if k < dim { -1..=1 } else { 0..=0 };
    for x in r(0) {
        for y in r(1) {
            for z in r(2) {
                if (x, y, z) != (0, 0, 0) {
                    out.push([x, y, z]);
                }
            }
        }
    }
    out
}

/// An open entry of an A* queue: priority `f`, node or state `id`.
#[derive(PartialEq)]
pub(super) struct Open {
    pub(super) f: f64,
    pub(super) id: usize,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f; ties broken by node id so the search is deterministic.
        o.f.total_cmp(&self.f).then(o.id.cmp(&self.id))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

pub(super) fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// The max-norm distance of two points.
pub fn dist_max(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Bounding box of two points.
pub(super) fn bbox2(a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (
        a.iter().zip(b).map(|(x, y)| x.min(*y)).collect(),
        a.iter().zip(b).map(|(x, y)| x.max(*y)).collect(),
    )
}

/// Lattice spacing for a search at tube half-width `half`: fine enough to
/// see passages about as wide as the tube and the smallest obstacle, coarse
/// enough to stay within the node budget (enforced when the lattice is built).
pub fn spacing(world: &World, half: f64) -> f64 {
    let size = world.arena.size();
    let min_extent = size.iter().copied().fold(f64::INFINITY, f64::min);
    let smallest = world.smallest_obstacle();
    half.min(min_extent / 8.0).min(0.5 * smallest).max(1e-9)
}

/// A free polyline from `from` to `to` for a tube of half-width `half` and
/// clearance `rho` (half + radius + clearance + margin): every piece's
/// bounding box grown by `rho` is free. `None` when the lattice has no path.
pub fn find(world: &World, from: &[f64], to: &[f64], half: f64, rho: f64) -> Option<Vec<Vec<f64>>> {
    let free_link = |a: &[f64], b: &[f64]| {
        let (lo, hi) = bbox2(a, b);
        world.box_free(&lo, &hi, rho)
    };
    if free_link(from, to) {
        return Some(vec![from.to_vec(), to.to_vec()]);
    }
    let grid = Grid::new(world, spacing(world, half), rho, from);
    let dim = grid.dim;
    // Connect the end points to free lattice nodes near them, testing each
    // link exactly.
    let near = |p: &[f64]| grid.near(p, free_link);
    let sources = near(from);
    let sinks = near(to);
    if sources.is_empty() || sinks.is_empty() {
        return None;
    }
    let total = grid.free.len();
    let mut is_sink = vec![false; total];
    for &s in &sinks {
        is_sink[s] = true;
    }
    let mut g = vec![f64::INFINITY; total];
    let mut parent = vec![usize::MAX; total];
    let mut closed = vec![false; total];
    let mut heap = BinaryHeap::new();
    let h = |id: usize| {
        let mut p = [0.0; 3];
        grid.centre_into(id, &mut p);
        dist(&p[..dim], to)
    };
    for &s in &sources {
        let g0 = dist(from, &grid.centre(s));
        if g0 < g[s] {
            g[s] = g0;
            heap.push(Open {
                f: g0 + HEURISTIC_WEIGHT * h(s),
                id: s,
            });
        }
    }
    let moves = grid.moves();
    let mut next = Vec::new();
    let mut goal = None;
    while let Some(Open { id, .. }) = heap.pop() {
        if closed[id] {
            continue;
        }
        closed[id] = true;
        if is_sink[id] {
            goal = Some(id);
            break;
        }
        grid.neighbours(id, &moves, &mut next);
        for &(nid, len) in &next {
            if closed[nid] {
                continue;
            }
            let ng = g[id] + len;
            if ng < g[nid] {
                g[nid] = ng;
                parent[nid] = id;
                heap.push(Open {
                    f: ng + HEURISTIC_WEIGHT * h(nid),
                    id: nid,
                });
            }
        }
    }
    let goal = goal?;
    let mut nodes = vec![goal];
    let mut cur = goal;
    while parent[cur] != usize::MAX {
        cur = parent[cur];
        nodes.push(cur);
    }
    nodes.reverse();
    let mut path = Vec::with_capacity(nodes.len() + 2);
    path.push(from.to_vec());
    path.extend(nodes.iter().map(|&id| grid.centre(id)));
    path.push(to.to_vec());
    Some(path)
}

/// Length of a polyline.
pub fn length(path: &[Vec<f64>]) -> f64 {
    path.windows(2).map(|w| dist(&w[0], &w[1])).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wall across the arena at x ∈ [4, 5] with a gap at y ∈ [7, 8].
    fn walled() -> World {
        World::of_toml(include_str!("../../tests/fixtures/synth_path-walled.toml"))
    }

    #[test]
    fn path_goes_through_the_gap_and_every_link_is_free() {
        let w = walled();
        let rho = 0.25;
        let p = find(&w, &[1.0, 1.0], &[9.0, 1.0], 0.2, rho).expect("a path through the gap");
        assert!(p
            .iter()
            .any(|q| q[0] > 4.0 && q[0] < 5.0 && q[1] > 7.0 && q[1] < 8.0));
        for l in p.windows(2) {
            let (lo, hi) = bbox2(&l[0], &l[1]);
            assert!(w.box_free(&lo, &hi, rho), "{l:?}");
        }
        assert_eq!(p[0], vec![1.0, 1.0]);
        assert_eq!(p.last().unwrap(), &vec![9.0, 1.0]);
    }

    #[test]
    fn too_wide_for_the_gap_has_no_path() {
        let w = walled();
        assert!(find(&w, &[1.0, 1.0], &[9.0, 1.0], 0.55, 0.6).is_none());
    }

    #[test]
    fn open_arena_is_a_straight_line() {
        let w = walled();
        let p = find(&w, &[1.0, 1.0], &[3.0, 3.0], 0.2, 0.25).unwrap();
        assert_eq!(p.len(), 2);
    }
}
