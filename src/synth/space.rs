//! UNTRUSTED free-space queries for the synthesizer: "is this box, grown by a
//! radius, inside the arena and clear of every obstacle?".
//!
//! Every obstacle is prepared once as a [`geometry::Collider`]: boxes by
//! interval overlap, balls by parry's point-to-cuboid distance, convex hulls
//! by parry (hull built once, GJK against each query box; degenerate hulls —
//! points, segments, plates — included). After the bounding-box broad phase
//! the answer is exact up to floating point, so [`World::box_free_fast`]
//! (the A* occupancy grid, every cell) and [`World::box_free`] (corridor
//! boxes) give the same answer; both names are kept for their callers.
//!
//! Inflation is per dimension (a box grown by `ρ` is `[lo − ρ, hi + ρ]`), which
//! is how the obligations inflate a tube by the body radius (docs/design.md §3.3).
//! Touching counts as blocked. Nothing here is a proof; the certifier re-checks
//! the finished tube with the interval kernel.

use crate::geometry;
use crate::scenario::{Aabb, Scenario};

/// An obstacle prepared for fast queries.
#[derive(Debug, Clone)]
struct Prepared {
    /// Index in the scenario's obstacle list.
    index: usize,
    /// Closed interval on which the obstacle exists.
    active: [f64; 2],
    /// The shape, prepared for GJK queries.
    shape: geometry::Collider,
    /// Bounding box (for the broad phase).
    lo: Vec<f64>,
    hi: Vec<f64>,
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
}

impl World {
    /// Prepares the arena and obstacles of a validated scenario.
    pub fn new(scenario: &Scenario) -> World {
        let dim = scenario.dimension;
        let obstacles = scenario
            .obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                let bb = o.shape.bounding_box();
                Prepared {
                    index,
                    active: o.active_window(scenario.horizon),
                    shape: geometry::Collider::new(&o.shape),
                    lo: bb.lo,
                    hi: bb.hi,
                }
            })
            .collect();
        World {
            dim,
            arena: scenario.arena.clone(),
            clearance: scenario.clearance,
            obstacles,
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

    /// `true` ⇒ the box grown by `rho` is inside the arena and misses every
    /// obstacle (the grid's name for [`World::box_free`]).
    pub fn box_free_fast(&self, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        self.box_free(lo, hi, rho)
    }

    /// The box grown by `rho` is inside the arena and misses every obstacle
    /// (exact up to floating point; touching counts as blocked).
    pub fn box_free(&self, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        self.in_arena(lo, hi, rho) && self.obstacles.iter().all(|o| misses(o, lo, hi, rho))
    }

    /// A lower bound of the Euclidean distance from the box grown by `rho`
    /// to the nearest obstacle (0 when it meets one; infinite without
    /// obstacles): parry's GJK distance for balls and hulls, the exact gap
    /// for boxes, each shrunk by a relative `1e-6` for the rounding of the
    /// two queries. Any box within that distance of the grown box misses
    /// every obstacle too ([`super::corridor::grow`] skips its tests there).
    pub fn obstacle_distance(&self, lo: &[f64], hi: &[f64], rho: f64) -> f64 {
        let glo: Vec<f64> = lo.iter().map(|x| x - rho).collect();
        let ghi: Vec<f64> = hi.iter().map(|x| x + rho).collect();
        let mut best = f64::INFINITY;
        for o in &self.obstacles {
            // the bounding boxes' gap is a lower bound of the shape's: skip
            // shapes that cannot be nearer than the nearest so far
            let bound = (0..self.dim)
                .map(|k| (o.lo[k] - ghi[k]).max(glo[k] - o.hi[k]).max(0.0).powi(2))
                .sum::<f64>()
                .sqrt();
            if bound >= best {
                continue;
            }
            best = best.min(o.shape.distance_to_box(&glo, &ghi));
            if best <= 0.0 {
                return 0.0;
            }
        }
        best * (1.0 - 1e-6)
    }

    /// Number of obstacles (in this world; see [`World::during`]).
    pub fn obstacle_count(&self) -> usize {
        self.obstacles.len()
    }

    /// Bounding box `(lo, hi)` of obstacle `i`.
    pub fn obstacle_bounds(&self, i: usize) -> (&[f64], &[f64]) {
        (&self.obstacles[i].lo, &self.obstacles[i].hi)
    }

    /// One obstacle: `true` ⇒ the box grown by `rho` misses
    /// obstacle `i` of this world (`0..obstacle_count()`).
    pub fn misses_obstacle_fast(&self, i: usize, lo: &[f64], hi: &[f64], rho: f64) -> bool {
        misses(&self.obstacles[i], lo, hi, rho)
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
        o.is_some_and(|o| misses(o, lo, hi, rho))
    }
}

/// The box `[lo, hi]` grown by `rho` misses the obstacle (bounding boxes
/// first, then the prepared shape).
fn misses(o: &Prepared, lo: &[f64], hi: &[f64], rho: f64) -> bool {
    let d = lo.len();
    if (0..d).any(|k| lo[k] - rho > o.hi[k] || hi[k] + rho < o.lo[k]) {
        return true;
    }
    if let geometry::Collider::Box(_) = o.shape {
        return false;
    }
    let glo: Vec<f64> = lo.iter().map(|x| x - rho).collect();
    let ghi: Vec<f64> = hi.iter().map(|x| x + rho).collect();
    !o.shape.meets_box(&glo, &ghi)
}

#[cfg(test)]
mod tests {
    use super::*;

    impl World {
        /// The world of a scenario in TOML (a fixture of the unit tests).
        pub(crate) fn of_toml(text: &str) -> World {
            let scenario = crate::scenario::from_str(text, crate::scenario::Syntax::Toml);
            World::new(&scenario.expect("a valid scenario"))
        }
    }

    /// A triangle with its hypotenuse on x + y = 10 and a ball at (8, 8).
    fn world() -> World {
        World::of_toml(include_str!(
            "../../tests/fixtures/synth_space-triangle-ball.toml"
        ))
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
