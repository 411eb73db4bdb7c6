//! UNTRUSTED floating-point geometry for validation and the producers:
//! intersection tests between boxes, balls and convex hulls of points.
//!
//! Nothing here is a proof. The validator uses these tests to reject scenarios
//! that break the paper's Assumption 2 (starts and targets free of obstacles);
//! synthesis uses them to grow corridors. Safety claims are made by `check` with
//! the interval kernel only.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use crate::scenario::{Aabb, Shape};

/// Squared Euclidean distance from point `c` to the closed box `[lo, hi]`.
pub fn dist2_point_box(c: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    c.iter()
        .zip(lo.iter().zip(hi))
        .map(|(&x, (&a, &b))| {
            let d = if x < a {
                a - x
            } else if x > b {
                x - b
            } else {
                0.0
            };
            d * d
        })
        .sum()
}

/// The box `b` grown by `r` in every direction intersects `shape` (touching
/// counts as intersecting).
pub fn box_meets_shape(b: &Aabb, r: f64, shape: &Shape) -> bool {
    let lo: Vec<f64> = b.lo.iter().map(|x| x - r).collect();
    let hi: Vec<f64> = b.hi.iter().map(|x| x + r).collect();
    match shape {
        Shape::Box(o) => (0..lo.len()).all(|k| lo[k] <= o.hi[k] && o.lo[k] <= hi[k]),
        Shape::Ball { center, radius } => dist2_point_box(center, &lo, &hi) <= radius * radius,
        Shape::Convex { points } => hull_meets_box(points, &lo, &hi),
    }
}

/// The convex hull of `points` intersects the closed box `[lo, hi]`.
///
/// First the bounding boxes; then a feasibility LP: is there `λ ≥ 0`,
/// `Σλ = 1`, with `lo ≤ Σ λ_j p_j ≤ hi`? Solver answers other than a clear
/// "solved" or "infeasible" are treated as intersecting (the cautious side for
/// validation and corridor growth).
pub fn hull_meets_box(points: &[Vec<f64>], lo: &[f64], hi: &[f64]) -> bool {
    let d = lo.len();
    let n = points.len();
    if n == 0 {
        return false;
    }
    for k in 0..d {
        let pmin = points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let pmax = points.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        if pmax < lo[k] || pmin > hi[k] {
            return false;
        }
    }
    if points
        .iter()
        .any(|p| (0..d).all(|k| lo[k] <= p[k] && p[k] <= hi[k]))
    {
        return true;
    }
    // Rows: Σλ = 1 (zero cone); −λ ≤ 0; Pλ ≤ hi; −Pλ ≤ −lo (nonnegative cone).
    let mut rows = Vec::new();
    let mut cols = Vec::new();
    let mut vals = Vec::new();
    let mut b = Vec::new();
    for j in 0..n {
        rows.push(0);
        cols.push(j);
        vals.push(1.0);
    }
    b.push(1.0);
    for j in 0..n {
        rows.push(1 + j);
        cols.push(j);
        vals.push(-1.0);
        b.push(0.0);
    }
    for k in 0..d {
        for (j, p) in points.iter().enumerate() {
            rows.push(1 + n + k);
            cols.push(j);
            vals.push(p[k]);
            rows.push(1 + n + d + k);
            cols.push(j);
            vals.push(-p[k]);
        }
    }
    b.extend_from_slice(hi);
    b.extend(lo.iter().map(|x| -x));
    let m = 1 + n + 2 * d;
    let a = CscMatrix::new_from_triplets(m, n, rows, cols, vals);
    let p = CscMatrix::zeros((n, n));
    let q = vec![0.0; n];
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(n + 2 * d),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("default settings are valid");
    let Ok(mut solver) = DefaultSolver::new(&p, &q, &a, &b, &cones, settings) else {
        return true;
    };
    solver.solve();
    !matches!(solver.solution.status, SolverStatus::PrimalInfeasible)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Vec<Vec<f64>> {
        vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![0.0, 2.0]]
    }

    #[test]
    fn box_beyond_the_hypotenuse_misses_the_triangle() {
        // Bounding boxes overlap, but the box lies past the line x + y = 2.
        assert!(!hull_meets_box(&tri(), &[1.2, 1.2], &[1.5, 1.5]));
    }

    #[test]
    fn box_inside_the_triangle_meets_it() {
        assert!(hull_meets_box(&tri(), &[0.2, 0.2], &[0.4, 0.4]));
    }

    #[test]
    fn ball_and_box_distance() {
        let b = Aabb {
            lo: vec![0.0, 0.0],
            hi: vec![1.0, 1.0],
        };
        let near = Shape::Ball {
            center: vec![2.0, 0.5],
            radius: 1.0,
        };
        let far = Shape::Ball {
            center: vec![2.0, 2.0],
            radius: 1.0,
        };
        assert!(box_meets_shape(&b, 0.0, &near));
        assert!(!box_meets_shape(&b, 0.0, &far));
        assert!(box_meets_shape(&b, 0.5, &far));
    }
}
