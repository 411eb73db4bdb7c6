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
struct Grid {
    dim: usize,
    n: Vec<usize>,
    cell: Vec<f64>,
    lo: Vec<f64>,
    free: Vec<bool>,
}

impl Grid {
    fn new(world: &World, spacing: f64, rho: f64) -> Grid {
        let dim = world.dim;
        let cap = if dim == 2 { MAX_NODES_2D } else { MAX_NODES_3D };
        let size = world.arena.size();
        let n: Vec<usize> = size
            .iter()
            .map(|s| ((s / spacing).ceil() as usize).clamp(1, cap))
            .collect();
        let cell: Vec<f64> = (0..dim).map(|k| size[k] / n[k] as f64).collect();
        // Test half-width: every point within ρ of a move's bounding box is
        // within this of some node of the block the move spans.
        let half = (0..dim).map(|k| 0.5 * cell[k]).fold(rho, f64::max);
        let total: usize = n.iter().product();
        let mut g = Grid {
            dim,
            n,
            cell,
            lo: world.arena.lo.clone(),
            free: vec![true; total],
        };
        // Arena walls: per dimension, the node indices whose test cube fits.
        let fits: Vec<Vec<bool>> = (0..dim)
            .map(|k| {
                (0..g.n[k])
                    .map(|i| {
                        let c = g.lo[k] + (i as f64 + 0.5) * g.cell[k];
                        c - half >= world.arena.lo[k] && c + half <= world.arena.hi[k]
                    })
                    .collect()
            })
            .collect();
        for id in 0..total {
            let c = g.coords(id);
            g.free[id] = (0..dim).all(|k| fits[k][c[k]]);
        }
        // Obstacles: only the nodes near each one's bounding box.
        for o in 0..world.obstacle_count() {
            let (olo, ohi) = world.obstacle_bounds(o);
            let mut range = [(0usize, 0usize); 3];
            let mut empty = false;
            for k in 0..dim {
                let a = ((olo[k] - half - g.lo[k]) / g.cell[k] - 0.5)
                    .floor()
                    .max(0.0) as usize;
                let b = (((ohi[k] + half - g.lo[k]) / g.cell[k] - 0.5)
                    .ceil()
                    .max(0.0) as usize)
                    .min(g.n[k] - 1);
                empty |= a > b;
                range[k] = (a, b);
            }
            if empty {
                continue;
            }
            let mut c = [range[0].0, range[1].0, range[2].0];
            loop {
                let ci: Vec<i64> = (0..dim).map(|k| c[k] as i64).collect();
                let id = g.id(&ci).expect("index within the grid");
                if g.free[id] {
                    let p = g.centre(id);
                    g.free[id] = world.misses_obstacle_fast(o, &p, &p, half);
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

    fn coords(&self, mut id: usize) -> [usize; 3] {
        let mut c = [0; 3];
        for k in 0..self.dim {
            c[k] = id % self.n[k];
            id /= self.n[k];
        }
        c
    }

    fn id(&self, c: &[i64]) -> Option<usize> {
        let mut id = 0;
        for k in (0..self.dim).rev() {
            if c[k] < 0 || c[k] >= self.n[k] as i64 {
                return None;
            }
            id = id * self.n[k] + c[k] as usize;
        }
        Some(id)
    }

    fn centre(&self, id: usize) -> Vec<f64> {
        let c = self.coords(id);
        (0..self.dim)
            .map(|k| self.lo[k] + (c[k] as f64 + 0.5) * self.cell[k])
            .collect()
    }

    /// Lattice coordinates of the node nearest below `p` (may be off the grid).
    fn floor(&self, p: &[f64]) -> [i64; 3] {
        let mut c = [0; 3];
        for k in 0..self.dim {
            c[k] = ((p[k] - self.lo[k]) / self.cell[k] - 0.5).floor() as i64;
        }
        c
    }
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

#[derive(PartialEq)]
struct Open {
    f: f64,
    id: usize,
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

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Bounding box of two points.
fn bbox2(a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    (
        a.iter().zip(b).map(|(x, y)| x.min(*y)).collect(),
        a.iter().zip(b).map(|(x, y)| x.max(*y)).collect(),
    )
}

/// Lattice spacing for a search at tube half-width `half`: fine enough to
/// see passages about as wide as the tube and the smallest obstacle, coarse
/// enough to stay within the node budget (enforced by [`Grid::new`]).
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
    let grid = Grid::new(world, spacing(world, half), rho);
    let dim = grid.dim;
    // Connect the end points to free lattice nodes near them (within one
    // cell beyond the enclosing cell), testing each link exactly.
    let near = |p: &[f64]| -> Vec<usize> {
        let f = grid.floor(p);
        let mut out = Vec::new();
        let r = |k: usize| if k < dim { -1..=2 } else { 0..=0 };
        for x in r(0) {
            for y in r(1) {
                for z in r(2) {
                    let c = [f[0] + x, f[1] + y, f[2] + z];
                    if let Some(id) = grid.id(&c[..dim]) {
                        if grid.free[id] && free_link(p, &grid.centre(id)) {
                            out.push(id);
                        }
                    }
                }
            }
        }
        out
    };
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
    let h = |id: usize| dist(&grid.centre(id), to);
    for &s in &sources {
        let g0 = dist(from, &grid.centre(s));
        if g0 < g[s] {
            g[s] = g0;
            heap.push(Open {
                f: g0 + h(s),
                id: s,
            });
        }
    }
    let offs = offsets(dim);
    let step: Vec<f64> = offs
        .iter()
        .map(|o| {
            (0..dim)
                .map(|k| (o[k] as f64 * grid.cell[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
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
        let c = grid.coords(id);
        'moves: for (o, len) in offs.iter().zip(&step) {
            let nc = [c[0] as i64 + o[0], c[1] as i64 + o[1], c[2] as i64 + o[2]];
            let Some(nid) = grid.id(&nc[..dim]) else {
                continue;
            };
            if closed[nid] || !grid.free[nid] {
                continue;
            }
            // No corner cutting: every cell of the block spanned by the move.
            let nz: Vec<usize> = (0..dim).filter(|&k| o[k] != 0).collect();
            if nz.len() > 1 {
                for mask in 1..(1u32 << nz.len()) - 1 {
                    let mut bc = [c[0] as i64, c[1] as i64, c[2] as i64];
                    for (b, &k) in nz.iter().enumerate() {
                        if mask & (1 << b) != 0 {
                            bc[k] += o[k];
                        }
                    }
                    match grid.id(&bc[..dim]) {
                        Some(b) if grid.free[b] => {}
                        _ => continue 'moves,
                    }
                }
            }
            let ng = g[id] + len;
            if ng < g[nid] {
                g[nid] = ng;
                parent[nid] = id;
                heap.push(Open {
                    f: ng + h(nid),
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
    use crate::scenario::{from_str, Syntax};

    /// A wall across the arena at x ∈ [4, 5] with a gap at y ∈ [gap, gap + 1].
    fn walled(gap: f64) -> World {
        let text = format!(
            r#"
format = "tubecert-scenario/v1"
name = "w"
dimension = 2
[arena]
lo = [0.0, 0.0]
hi = [10.0, 10.0]
[[obstacles]]
name = "low"
box = {{ lo = [4.0, 0.0], hi = [5.0, {gap}] }}
[[obstacles]]
name = "high"
box = {{ lo = [4.0, {top}], hi = [5.0, 10.0] }}
[defaults]
deadline = 10.0
min_width = 0.1
max_width = 0.4
dynamics = {{ model = "single_integrator" }}
[[agents]]
name = "a"
start = {{ lo = [0.5, 0.5], hi = [1.0, 1.0] }}
target = {{ lo = [9.0, 0.5], hi = [9.5, 1.0] }}
"#,
            top = gap + 1.0
        );
        World::new(&from_str(&text, Syntax::Toml).unwrap())
    }

    #[test]
    fn path_goes_through_the_gap_and_every_link_is_free() {
        let w = walled(7.0);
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
        let w = walled(7.0);
        assert!(find(&w, &[1.0, 1.0], &[9.0, 1.0], 0.55, 0.6).is_none());
    }

    #[test]
    fn open_arena_is_a_straight_line() {
        let w = walled(7.0);
        let p = find(&w, &[1.0, 1.0], &[3.0, 3.0], 0.2, 0.25).unwrap();
        assert_eq!(p.len(), 2);
    }
}
