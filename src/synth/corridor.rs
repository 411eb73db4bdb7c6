//! UNTRUSTED corridor growth: a chain of overlapping free axis-aligned boxes
//! that covers a path.
//!
//! Greedy: starting at a path point, take the bounding box of as many
//! following points as possible, grown by the halo (half the tube width plus
//! margins), while it stays free; then push each face outwards as far as it
//! stays free (up to a limit). The next box starts at the last path point
//! whose halo cube lies in the current box, so consecutive boxes overlap in at
//! least that cube: a tube of the planned width can pass from one to the next.
//! "Free" means: grown by the body radius (plus clearance and margin) the box
//! is inside the arena and misses every obstacle.

use super::space::World;

/// A closed box `[lo, hi]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl Cell {
    fn contains(&self, other: &Cell) -> bool {
        (0..self.lo.len()).all(|k| self.lo[k] <= other.lo[k] && other.hi[k] <= self.hi[k])
    }

    /// The smallest box containing both.
    pub fn hull(&self, other: &Cell) -> Cell {
        Cell {
            lo: self
                .lo
                .iter()
                .zip(&other.lo)
                .map(|(a, b)| a.min(*b))
                .collect(),
            hi: self
                .hi
                .iter()
                .zip(&other.hi)
                .map(|(a, b)| a.max(*b))
                .collect(),
        }
    }

    /// The cube of half-width `h` around `p`.
    pub fn cube(p: &[f64], h: f64) -> Cell {
        Cell {
            lo: p.iter().map(|x| x - h).collect(),
            hi: p.iter().map(|x| x + h).collect(),
        }
    }

    /// The box shrunk by `d` on every side (may become empty: `lo > hi`).
    pub fn shrink(&self, d: f64) -> Cell {
        Cell {
            lo: self.lo.iter().map(|x| x + d).collect(),
            hi: self.hi.iter().map(|x| x - d).collect(),
        }
    }

    /// Intersection (may be empty: `lo > hi`).
    pub fn intersect(&self, other: &Cell) -> Cell {
        Cell {
            lo: self
                .lo
                .iter()
                .zip(&other.lo)
                .map(|(a, b)| a.max(*b))
                .collect(),
            hi: self
                .hi
                .iter()
                .zip(&other.hi)
                .map(|(a, b)| a.min(*b))
                .collect(),
        }
    }
}

/// The corridor: boxes in order, and the path length each one carries.
#[derive(Debug, Clone)]
pub struct Corridor {
    /// Overlapping free boxes.
    pub boxes: Vec<Cell>,
    /// Path length inside each box (for the time allocation).
    pub lengths: Vec<f64>,
}

/// Builds the corridor along `path` with halo `halo` (half the tube width
/// plus margins) and body inflation `body` (radius + clearance + margin).
/// `seed`, if given, must lie in the first box (a frozen start box; the path
/// must start inside it).
/// `None` when some piece of the path has no free box.
pub fn build(
    world: &World,
    path: &[Vec<f64>],
    halo: f64,
    body: f64,
    grow_limit: f64,
    seed: Option<&Cell>,
) -> Option<Corridor> {
    let free = |c: &Cell| world.box_free(&c.lo, &c.hi, body);
    let last = path.len() - 1;
    let span = |i: usize, j: usize| -> Cell {
        let mut c = Cell::cube(&path[i], halo);
        for p in &path[i + 1..=j] {
            c = c.hull(&Cell::cube(p, halo));
        }
        c
    };
    let mut boxes = Vec::new();
    let mut lengths = Vec::new();
    let mut i = 0;
    loop {
        let with_seed = |c: Cell| match (i, seed) {
            (0, Some(s)) => c.hull(s),
            _ => c,
        };
        let first = with_seed(span(i, i));
        if !free(&first) {
            return None;
        }
        let mut j = i;
        while j < last && free(&with_seed(span(i, j + 1))) {
            j += 1;
        }
        if j == i && !(i == 0 && seed.is_some()) && i < last {
            return None;
        }
        let grown = grow(world, with_seed(span(i, j)), halo * 0.5, grow_limit, body);
        while j < last && grown.contains(&Cell::cube(&path[j + 1], halo)) {
            j += 1;
        }
        lengths.push(super::path::length(&path[i..=j]));
        boxes.push(grown);
        if j == last {
            break;
        }
        i = j;
        if boxes.len() > 4 * path.len() + 4 {
            return None; // cannot happen: every box but a seeded first one advances
        }
    }
    Some(Corridor { boxes, lengths })
}

/// Pushes each face of a free box outwards while it stays free: doubling
/// steps from `step` up to `limit`, then a few bisections.
pub fn grow(world: &World, mut c: Cell, step: f64, limit: f64, body: f64) -> Cell {
    let free = |c: &Cell| world.box_free(&c.lo, &c.hi, body);
    let d = c.lo.len();
    for k in 0..d {
        for upper in [false, true] {
            let moved = |c: &Cell, a: f64| {
                let mut n = c.clone();
                if upper {
                    n.hi[k] += a;
                } else {
                    n.lo[k] -= a;
                }
                n
            };
            let mut good = 0.0;
            let mut bad = None;
            let mut a = step;
            while a <= limit {
                if free(&moved(&c, a)) {
                    good = a;
                    a *= 2.0;
                } else {
                    bad = Some(a);
                    break;
                }
            }
            if let Some(mut hi) = bad {
                for _ in 0..3 {
                    let mid = 0.5 * (good + hi);
                    if free(&moved(&c, mid)) {
                        good = mid;
                    } else {
                        hi = mid;
                    }
                }
            }
            if good > 0.0 {
                c = moved(&c, good);
            }
        }
    }
    c
}
