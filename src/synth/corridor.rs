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
use crate::scenario::Aabb;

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

    /// Per coordinate, `lo_of` of the two lower corners and `hi_of` of the
    /// two upper corners.
    fn combine(
        &self,
        other: &Cell,
        lo_of: fn(f64, f64) -> f64,
        hi_of: fn(f64, f64) -> f64,
    ) -> Cell {
        let zip = |a: &[f64], b: &[f64], f: fn(f64, f64) -> f64| {
            a.iter().zip(b).map(|(x, y)| f(*x, *y)).collect()
        };
        Cell {
            lo: zip(&self.lo, &other.lo, lo_of),
            hi: zip(&self.hi, &other.hi, hi_of),
        }
    }

    /// The smallest box containing both.
    pub fn hull(&self, other: &Cell) -> Cell {
        self.combine(other, f64::min, f64::max)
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
        self.combine(other, f64::max, f64::min)
    }

    /// The same box as a scenario [`Aabb`].
    pub fn aabb(&self) -> Aabb {
        Aabb {
            lo: self.lo.clone(),
            hi: self.hi.clone(),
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
    /// The same in the max norm (the one the wall-speed limit bounds).
    pub max_lengths: Vec<f64>,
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
    let mut max_lengths = Vec::new();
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
        max_lengths.push(
            path[i..=j]
                .windows(2)
                .map(|w| super::path::dist_max(&w[0], &w[1]))
                .sum(),
        );
        boxes.push(grown);
        if j == last {
            break;
        }
        i = j;
        if boxes.len() > 4 * path.len() + 4 {
            return None; // cannot happen: every box but a seeded first one advances
        }
    }
    Some(Corridor {
        boxes,
        lengths,
        max_lengths,
    })
}

/// Pushes each face of a free box outwards while it stays free: doubling
/// steps from `step` up to `limit`, then a few bisections.
///
/// Before a face moves, parry's distance query bounds how far the grown box
/// is from every obstacle ([`World::obstacle_distance`]): a push shorter than
/// that adds only points within that distance of the box, so it is free if
/// it stays in the arena, and its obstacle tests are skipped. The answers,
/// hence the boxes, are those of the tests themselves.
pub fn grow(world: &World, c: Cell, step: f64, limit: f64, body: f64) -> Cell {
    grow_with(world, c, step, limit, body, true)
}

fn grow_with(
    world: &World,
    mut c: Cell,
    step: f64,
    limit: f64,
    body: f64,
    use_distance: bool,
) -> Cell {
    let d = c.lo.len();
    for k in 0..d {
        for upper in [false, true] {
            let near = if use_distance {
                world.obstacle_distance(&c.lo, &c.hi, body)
            } else {
                0.0
            };
            let free = |n: &Cell, a: f64| {
                if a < near {
                    world.in_arena(&n.lo, &n.hi, body)
                } else {
                    world.box_free(&n.lo, &n.hi, body)
                }
            };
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
                if free(&moved(&c, a), a) {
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
                    if free(&moved(&c, mid), mid) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{from_str, Syntax};

    /// The distance skip changes no grown box: random boxes in an arena of
    /// boxes, balls and hulls grow to the same cells with and without it.
    #[test]
    fn distance_skip_grows_the_same_boxes() {
        for dim in [2usize, 3] {
            let v = |x: &[f64]| {
                format!(
                    "[{}]",
                    x[..dim]
                        .iter()
                        .map(|a| a.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            let text = format!(
                r#"
format = "tubecert-scenario/v1"
name = "g"
dimension = {dim}
[arena]
lo = {lo}
hi = {hi}
[[obstacles]]
name = "box"
box = {{ lo = {b0}, hi = {b1} }}
[[obstacles]]
name = "ball"
ball = {{ center = {c}, radius = 0.8 }}
[[obstacles]]
name = "hull"
convex = {{ points = [{p0}, {p1}, {p2}, {p3}] }}
[defaults]
deadline = 10.0
min_width = 0.1
max_width = 0.4
dynamics = {{ model = "single_integrator" }}
[[agents]]
name = "a"
start = {{ lo = {s0}, hi = {s1} }}
target = {{ lo = {t0}, hi = {t1} }}
"#,
                lo = v(&[0.0; 3]),
                hi = v(&[10.0; 3]),
                b0 = v(&[2.0, 6.0, 2.0]),
                b1 = v(&[3.0, 8.0, 4.0]),
                c = v(&[7.0, 7.0, 7.0]),
                p0 = v(&[5.0, 2.0, 5.0]),
                p1 = v(&[7.0, 2.5, 5.5]),
                p2 = v(&[6.0, 4.0, 6.0]),
                p3 = v(&[6.0, 3.0, 7.5]),
                s0 = v(&[0.5; 3]),
                s1 = v(&[1.0; 3]),
                t0 = v(&[9.0; 3]),
                t1 = v(&[9.5; 3]),
            );
            let s = from_str(&text, Syntax::Toml).expect("valid scenario");
            let world = World::new(&s);
            let mut rng = crate::synth::gen::SplitMix64::new(0x2545_f491_4f6c_dd1d);
            let mut next = || rng.unit();
            let mut grown = 0;
            for _ in 0..300 {
                let p: Vec<f64> = (0..dim).map(|_| 0.5 + 9.0 * next()).collect();
                let cell = Cell::cube(&p, 0.05 + 0.2 * next());
                let body = 0.1 * next();
                if !world.box_free(&cell.lo, &cell.hi, body) {
                    continue;
                }
                let fast = grow_with(&world, cell.clone(), 0.05, 4.0, body, true);
                let slow = grow_with(&world, cell.clone(), 0.05, 4.0, body, false);
                assert_eq!(fast, slow, "dim {dim}, start {cell:?}, body {body}");
                assert!(world.box_free(&fast.lo, &fast.hi, body));
                grown += usize::from(fast != cell);
            }
            assert!(grown > 100, "dim {dim}: only {grown} boxes grew");
        }
    }
}
