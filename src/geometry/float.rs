//! UNTRUSTED floating-point geometry that parry does not offer: convex
//! weights of a point of a hull inside a box (barycentric weights over the
//! hull's points, by a small Clarabel LP), proposed to the checker for a
//! collision witness. Intersection, distance, hulls and separating normals
//! are parry's ([`super::collide`]).
//!
//! Nothing here is a proof: the checker encloses the combination in interval
//! arithmetic and decides itself.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::Points;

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

/// Proposes convex weights `λ ≥ 0`, `Σλ = 1`, so that `Σ λ_j p_j` lies as
/// deep inside the box `[lo, hi]` as possible (an LP minimising `e` with
/// `|Σλp − c|_k ≤ e·h_k`, `c` the centre, `h` the half-widths).
///
/// UNTRUSTED: the checker encloses the combination in interval arithmetic
/// and decides itself whether it lies in the box.
pub fn hull_weights_in_box(points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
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

    fn rows(v: &[Vec<f64>]) -> Points {
        Points::from_rows(v).expect("rows of one length")
    }

    #[test]
    fn weights_put_a_combination_inside_the_box() {
        let tri = vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![0.0, 2.0]];
        let w = hull_weights_in_box(&rows(&tri), &[0.2, 0.2], &[0.4, 0.4]).unwrap();
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-6);
        let x: f64 = w.iter().zip(&tri).map(|(l, p)| l * p[0]).sum();
        let y: f64 = w.iter().zip(&tri).map(|(l, p)| l * p[1]).sum();
        assert!(
            (0.2..=0.4).contains(&x) && (0.2..=0.4).contains(&y),
            "{x} {y}"
        );
    }
}
