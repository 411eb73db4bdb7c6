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

use super::{Aabb, Shape};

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
        let pmax = points
            .iter()
            .map(|p| p[k])
            .fold(f64::NEG_INFINITY, f64::max);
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

/// A small LP in Clarabel's form `A x + s = b`, `s` in the cones: returns the
/// primal solution when the solver reports `Solved`, else `None`.
fn solve_lp(
    n: usize,
    q: Vec<f64>,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
    cones: &[SupportedConeT<f64>],
) -> Option<Vec<f64>> {
    let m = b.len();
    let a = CscMatrix::new_from_triplets(m, n, rows, cols, vals);
    let p = CscMatrix::zeros((n, n));
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .expect("default settings are valid");
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, cones, settings).ok()?;
    solver.solve();
    matches!(solver.solution.status, SolverStatus::Solved).then(|| solver.solution.x.clone())
}

/// Proposes the normal `n` of a hyperplane separating the convex hull of
/// `points` (on the side `n·x < h`) from the box `[lo, hi]` (on `n·x > h`).
///
/// UNTRUSTED: a hint for the checker, which verifies it in interval
/// arithmetic. First the axis directions, then the direction between the
/// centroids; then an LP that maximises the margin `s` with `|n|_∞ ≤ 1`
/// against the box corners.
pub fn separating_normal(points: &[Vec<f64>], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let d = lo.len();
    if points.is_empty() || d == 0 || d > 8 || points.iter().any(|p| p.len() != d) {
        return None;
    }
    let separates = |n: &[f64]| {
        let sup = points
            .iter()
            .map(|p| p.iter().zip(n).map(|(a, b)| a * b).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max);
        let inf: f64 = (0..d)
            .map(|k| {
                if n[k] >= 0.0 {
                    n[k] * lo[k]
                } else {
                    n[k] * hi[k]
                }
            })
            .sum();
        inf > sup
    };
    for k in 0..d {
        for sign in [1.0, -1.0] {
            let mut n = vec![0.0; d];
            n[k] = sign;
            if separates(&n) {
                return Some(n);
            }
        }
    }
    let centroid: Vec<f64> = (0..d)
        .map(|k| points.iter().map(|p| p[k]).sum::<f64>() / points.len() as f64)
        .collect();
    let guess: Vec<f64> = (0..d)
        .map(|k| 0.5 * (lo[k] + hi[k]) - centroid[k])
        .collect();
    if separates(&guess) {
        return Some(guess);
    }
    // variables (n_1..n_d, h, s); minimise −s
    let nv = d + 2;
    let (mut rows, mut cols, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut row = 0;
    let mut push = |coef: Vec<(usize, f64)>, rhs: f64, rows: &mut Vec<usize>, b: &mut Vec<f64>| {
        for (c, v) in coef {
            rows.push(row);
            cols.push(c);
            vals.push(v);
        }
        b.push(rhs);
        row += 1;
    };
    for p in points {
        // n·p − h + s ≤ 0
        let mut c: Vec<(usize, f64)> = (0..d).map(|k| (k, p[k])).collect();
        c.push((d, -1.0));
        c.push((d + 1, 1.0));
        push(c, 0.0, &mut rows, &mut b);
    }
    for mask in 0..(1usize << d) {
        // −n·v + h + s ≤ 0 for every corner v
        let mut c: Vec<(usize, f64)> = (0..d)
            .map(|k| (k, -(if mask >> k & 1 == 1 { hi[k] } else { lo[k] })))
            .collect();
        c.push((d, 1.0));
        c.push((d + 1, 1.0));
        push(c, 0.0, &mut rows, &mut b);
    }
    for k in 0..d {
        push(vec![(k, 1.0)], 1.0, &mut rows, &mut b);
        push(vec![(k, -1.0)], 1.0, &mut rows, &mut b);
    }
    push(vec![(d + 1, 1.0)], 1e6, &mut rows, &mut b);
    let m = b.len();
    let mut q = vec![0.0; nv];
    q[d + 1] = -1.0;
    let x = solve_lp(
        nv,
        q,
        rows,
        cols,
        vals,
        b,
        &[SupportedConeT::NonnegativeConeT(m)],
    )?;
    (x[d + 1] > 0.0).then(|| x[..d].to_vec())
}

/// Proposes convex weights `λ ≥ 0`, `Σλ = 1`, so that `Σ λ_j p_j` lies as
/// deep inside the box `[lo, hi]` as possible (an LP minimising `e` with
/// `|Σλp − c|_k ≤ e·h_k`, `c` the centre, `h` the half-widths).
///
/// UNTRUSTED: the checker encloses the combination in interval arithmetic
/// and decides itself whether it lies in the box.
pub fn hull_weights_in_box(points: &[Vec<f64>], lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let d = lo.len();
    let n = points.len();
    if n == 0 || hi.len() != d || points.iter().any(|p| p.len() != d) {
        return None;
    }
    let c: Vec<f64> = lo.iter().zip(hi).map(|(a, b)| 0.5 * a + 0.5 * b).collect();
    let hw: Vec<f64> = lo
        .iter()
        .zip(hi)
        .map(|(a, b)| (0.5 * (b - a)).max(1e-12))
        .collect();
    // variables (λ_1..λ_n, e); minimise e
    let nv = n + 1;
    let (mut rows, mut cols, mut vals, mut b) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        rows.push(0);
        cols.push(j);
        vals.push(1.0);
    }
    b.push(1.0);
    let mut row = 1;
    for j in 0..n {
        rows.push(row);
        cols.push(j);
        vals.push(-1.0);
        b.push(0.0);
        row += 1;
    }
    for k in 0..d {
        // Σλp_k − e·h_k ≤ c_k and −Σλp_k − e·h_k ≤ −c_k
        for sign in [1.0, -1.0] {
            for (j, p) in points.iter().enumerate() {
                rows.push(row);
                cols.push(j);
                vals.push(sign * p[k]);
            }
            rows.push(row);
            cols.push(n);
            vals.push(-hw[k]);
            b.push(sign * c[k]);
            row += 1;
        }
    }
    let mut q = vec![0.0; nv];
    q[n] = 1.0;
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(n + 2 * d),
    ];
    let x = solve_lp(nv, q, rows, cols, vals, b, &cones)?;
    Some(x[..n].iter().map(|w| w.max(0.0)).collect())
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
