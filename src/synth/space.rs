//! UNTRUSTED free-space queries for the synthesizer: "is this box, grown by a
//! radius, inside the arena and clear of every obstacle?".
//!
//! Two strengths of answer:
//! - [`World::box_free_fast`] is *conservative*: `true` means free, `false`
//!   means "maybe blocked". Convex hulls are approximated from outside by a
//!   k-DOP (support values in a fixed set of directions), so no LP is solved.
//!   The A* occupancy grid uses it for every cell.
//! - [`World::box_free`] falls back to the exact hull-versus-box LP of
//!   [`crate::geometry`] when the k-DOP cannot decide. Corridor boxes use it.
//!
//! Inflation is per dimension (a box grown by `ρ` is `[lo − ρ, hi + ρ]`), which
//! is how the obligations inflate a tube by the body radius (docs/design.md §3.3).
//! Touching counts as blocked. Nothing here is a proof; the certifier re-checks
//! the finished tube with the interval kernel.

use crate::geometry;
use crate::scenario::{Aabb, Scenario, Shape};

/// An obstacle prepared for fast queries.
#[derive(Debug, Clone)]
struct Prepared {
    /// Index in the scenario's obstacle list.
    index: usize,
    /// Closed interval on which the obstacle exists.
    active: [f64; 2],
    shape: Shape,
    /// Bounding box (for the broad phase).
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// For convex hulls: the support value `max_p u·p` for every k-DOP
    /// direction, and the centroid.
    support: Vec<f64>,
    centroid: Vec<f64>,
}

/// The static environment of a scenario: arena and obstacles.
#[derive(Debug, Clone)]
pub struct World {
    /// Dimension (2 or 3).
    pub dim: usize,
    /// The arena `X`.
    pub arena: Aabb,
    /// The scenario's clearance `c ≥ 0`, added to every inflation.
    pub clearance: f64,
    obstacles: Vec<Prepared>,
    directions: Vec<Vec<f64>>,
}

/// k-DOP directions: 16 in the plane, the 26 of `{−1,0,1}³ ∖ 0` in space.
fn directions(dim: usize) -> Vec<Vec<f64>> {
    if dim == 2 {
        (0..16)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 8.0;
                vec![a.cos(), a.sin()]
            })
            .collect()
    } else {
        let mut out = Vec::new();
        for x in -1i32..=1 {
            for y in -1i32..=1 {
                for z in -1i32..=1 {
                    if (x, y, z) != (0, 0, 0) {
                        let n = ((x * x + y * y + z * z) as f64).sqrt();
                        out.push(vec![x as f64 / n, y as f64 / n, z as f64 / n]);
                    }
                }
            }
        }
        out
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl World {
    /// Prepares the arena and obstacles of a validated scenario.
    pub fn new(scenario: &Scenario) -> World {
        let dim = scenario.dimension;
        let directions = directions(dim);
        let obstacles = scenario
            .obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                let bb = o.shape.bounding_box();
                let (support, centroid) = match &o.shape {
                    Shape::Convex { points } => {
                        let support = directions
                            .iter()
                            .map(|u| {
                                points
                                    .iter()
                                    .map(|p| dot(u, p))
                                    .fold(f64::NEG_INFINITY, f64::max)
                            })
                            .collect();
                        let mut c = vec![0.0; dim];
                        for p in points {
                            for k in 0..dim {
                                c[k] += p[k] / points.len() as f64;
                            }
                        }
                        (support, c)
                    }
                    _ => (Vec::new(), Vec::new()),
                };
                Prepared {
                    index,
                    active: o.active_window(scenario.horizon),
                    shape: o.shape.clone(),
                    lo: bb.lo,
                    hi: bb.hi,
                    support,
                    centroid,
                }
            })
            .collect();
        World {
            dim,
            arena: scenario.arena.clone(),
            clearance: scenario.clearance,
            obstacles,
            directions,
        }
    }

    /// The same environment with only the obstacles that exist at some
    /// instant of the closed interval `[t0, t1]` (a timed obstacle blocks
    /// space only while it is active). Queries by obstacle index
    /// ([`World::misses_obstacle_fast`]) keep the scenario's numbering.
    pub fn during(&self, t0: f64, t1: f64) -> World {
        World {
            obstacles: self
                .obstacles
                .iter()
                .filter(|o| o.active[0] <= t1 && t0 <= o.active[1])
                .cloned()
                .collect(),
            ..self.clone()
        }
    }

    /// The same environment with only the obstacles that exist over the
    /// whole of `[0, horizon]` (timed obstacles are then handled as moving
    /// ones, [`World::timed_obstacles`]).
    pub fn permanent(&self, horizon: f64) -> World {
        World {
            obstacles: self
                .obstacles
                .iter()
                .filter(|o| o.active[0] <= 0.0 && o.active[1] >= horizon)
                .cloned()
                .collect(),
            ..self.clone()
        }
    }

    /// The obstacles that exist only part of `[0, horizon]`: bounding box
    /// and active interval (for the space-time search, which treats them as
    /// boxes held over a time window — conservative for balls and hulls).
    pub fn timed_obstacles(&self, horizon: f64) -> Vec<(Aabb, [f64; 2])> {
        self.obstacles
            .iter()
            .filter(|o| !(o.active[0] <= 0.0 && o.active[1] >= horizon))
            .map(|o| {
                (
                    Aabb {
                        lo: o.lo.clone(),
                        hi: o.hi.clone(),
                    },
                    o.active,
                )
            })
            .collect()
    }

    /// Largest extent of the arena (the length scale for margins).
    pub fn scale(&self) -> f64 {
        self.arena.size().into_iter().fold(0.0, f64::max)
    }

    /// The smallest obstacle, measured by the largest extent of its bounding
    /// box (infinite without obstacles); the lattice spacing follows it.
    pub fn smallest_obstacle(&self) -> f64 {
        self.obstacles
            .iter()
            .map(|o| (0..self.dim).map(|k| o.hi[k] - o.lo[k]).fold(0.0, f64::max))
            .fold(f64::INFINITY, f64::min)
    }

    /// `[lo − ρ, hi + ρ] ⊆ X` (closed containment).
    pub fn in_arena(&self, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        (0..self.dim).all(|k| lo[k] - rho >= self.arena.lo[k] && hi[k] + rho <= self.arena.hi[k])
    }

    /// Conservative: `true` ⇒ the box grown by `rho` is inside the arena and
    /// misses every obstacle; `false` may be a false alarm for convex hulls.
    pub fn box_free_fast(&self, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        self.in_arena(lo, hi, rho)
            && self
                .obstacles
                .iter()
                .all(|o| self.misses_fast(o, lo, hi, rho) == Some(true))
    }

    /// The box grown by `rho` is inside the arena and misses every obstacle
    /// (exact up to floating point; the LP decides convex hulls the k-DOP
    /// cannot).
    pub fn box_free(&self, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        self.in_arena(lo, hi, rho)
            && self
                .obstacles
                .iter()
                .all(|o| match self.misses_fast(o, lo, hi, rho) {
                    Some(m) => m,
                    None => {
                        let Shape::Convex { points } = &o.shape else {
                            unreachable!("only hulls are undecided")
                        };
                        let glo: Vec<f64> = lo.iter().map(|x| x - rho).collect();
                        let ghi: Vec<f64> = hi.iter().map(|x| x + rho).collect();
                        !geometry::hull_meets_box(points, &glo, &ghi)
                    }
                })
    }

    /// Number of obstacles (in this world; see [`World::during`]).
    pub fn obstacle_count(&self) -> usize {
        self.obstacles.len()
    }

    /// Bounding box `(lo, hi)` of obstacle `i`.
    pub fn obstacle_bounds(&self, i: usize) -> (&[f64], &[f64]) {
        (&self.obstacles[i].lo, &self.obstacles[i].hi)
    }

    /// Conservative, one obstacle: `true` ⇒ the box grown by `rho` misses
    /// obstacle `i` of this world (`0..obstacle_count()`).
    pub fn misses_obstacle_fast(&self, i: usize, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        self.misses_fast(&self.obstacles[i], lo, hi, rho) == Some(true)
    }

    /// [`World::misses_obstacle_fast`] for the scenario's obstacle number
    /// `index` (`false` when this world does not hold it, see
    /// [`World::during`]).
    pub fn misses_scenario_obstacle_fast(
        &self,
        index: usize,
        lo: &[f64],
        hi: &[f64],
        rho: f64,
    ) -> bool {
        // A full world keeps the scenario's order: look there first.
        let o = match self.obstacles.get(index) {
            Some(o) if o.index == index => Some(o),
            _ => self.obstacles.iter().find(|o| o.index == index),
        };
        o.is_some_and(|o| self.misses_fast(o, lo, hi, rho) == Some(true))
    }

    /// `Some(true)`: certainly misses; `Some(false)`: certainly meets (boxes
    /// and balls); `None`: a hull the k-DOP could not separate.
    fn misses_fast(&self, o: &Prepared, lo: &[f64], hi: &[f64], rho: f64) -> Option<bool> {
        let d = self.dim;
        if (0..d).any(|k| lo[k] - rho > o.hi[k] || hi[k] + rho < o.lo[k]) {
            return Some(true);
        }
        match &o.shape {
            Shape::Box(_) => Some(false),
            Shape::Ball { center, radius } => {
                let glo: Vec<f64> = lo.iter().map(|x| x - rho).collect();
                let ghi: Vec<f64> = hi.iter().map(|x| x + rho).collect();
                Some(geometry::dist2_point_box(center, &glo, &ghi) > radius * radius)
            }
            Shape::Convex { points } => {
                // Box centre b, half-extents e + ρ: min over the box of u·x is
                // u·b − Σ|u_k|(e_k + ρ); if it exceeds max over the hull, a
                // plane separates them.
                let b: Vec<f64> = (0..d).map(|k| 0.5 * (lo[k] + hi[k])).collect();
                let e: Vec<f64> = (0..d).map(|k| 0.5 * (hi[k] - lo[k]) + rho).collect();
                let box_min =
                    |u: &[f64]| dot(u, &b) - (0..d).map(|k| u[k].abs() * e[k]).sum::<f64>();
                for (u, s) in self.directions.iter().zip(&o.support) {
                    if box_min(u) > *s {
                        return Some(true);
                    }
                }
                let u: Vec<f64> = (0..d).map(|k| b[k] - o.centroid[k]).collect();
                let s = points
                    .iter()
                    .map(|p| dot(&u, p))
                    .fold(f64::NEG_INFINITY, f64::max);
                if box_min(&u) > s {
                    return Some(true);
                }
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{from_str, Syntax};

    fn world() -> World {
        let s = from_str(
            r#"
format = "tubecert-scenario/v1"
name = "w"
dimension = 2
[arena]
lo = [0.0, 0.0]
hi = [10.0, 10.0]
[[obstacles]]
name = "tri"
convex = { points = [[4.0, 4.0], [6.0, 4.0], [4.0, 6.0]] }
[[obstacles]]
name = "ball"
ball = { center = [8.0, 8.0], radius = 1.0 }
[defaults]
deadline = 10.0
min_width = 0.1
max_width = 0.4
dynamics = { model = "single_integrator" }
[[agents]]
name = "a"
start = { lo = [0.5, 0.5], hi = [1.0, 1.0] }
target = { lo = [9.0, 0.5], hi = [9.5, 1.0] }
"#,
            Syntax::Toml,
        )
        .unwrap();
        World::new(&s)
    }

    #[test]
    fn box_past_the_hypotenuse_is_free_and_inside_is_not() {
        let w = world();
        assert!(w.box_free(&[5.3, 5.3], &[5.6, 5.6], 0.0));
        assert!(!w.box_free(&[4.2, 4.2], &[4.4, 4.4], 0.0));
        // Grown by 0.5 the same box reaches the hypotenuse x + y = 10.
        assert!(!w.box_free(&[5.3, 5.3], &[5.6, 5.6], 0.5));
    }

    #[test]
    fn fast_test_never_claims_a_blocked_box_free() {
        let w = world();
        for i in 0..40 {
            for j in 0..40 {
                let lo = [i as f64 * 0.25, j as f64 * 0.25];
                let hi = [lo[0] + 0.25, lo[1] + 0.25];
                if w.box_free_fast(&lo, &hi, 0.1) {
                    assert!(w.box_free(&lo, &hi, 0.1), "{lo:?}");
                }
            }
        }
    }

    #[test]
    fn arena_walls_and_balls_block() {
        let w = world();
        assert!(!w.box_free(&[0.05, 5.0], &[0.2, 5.2], 0.1));
        assert!(w.box_free(&[0.15, 5.0], &[0.2, 5.2], 0.1));
        assert!(!w.box_free(&[8.5, 8.5], &[8.6, 8.6], 0.0));
        assert!(w.box_free(&[8.8, 8.8], &[9.0, 9.0], 0.0));
    }
}
