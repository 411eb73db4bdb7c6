//! UNTRUSTED: the tube QP of docs/design.md §4 step 5, solved with Clarabel.
//!
//! Unknowns, per corridor segment `s` and dimension `k`: the Bernstein
//! coefficients of the centre `c(τ)` and the half-width `h(τ)` (degree `n`).
//! All constraints are linear in them:
//! - containment: `lo_s + … ≤ c_j − h_j` and `c_j + h_j ≤ hi_s` for every
//!   control point (⇒ `R(t)` stays in the box, by the hull property);
//! - width: `w_min/2 ≤ h_j ≤ w_max/2`;
//! - joins: `C⁰`, `C¹` and (degree ≥ 5) `C²` in real time;
//! - start: `R(t_start)` inside the start box, or exactly equal to it;
//! - target: the last control point inside the target box, at rest
//!   (velocity, and for `C²` acceleration, zero) so the tube can stay;
//! - wall speed: every derivative control point of `c ± h` at most `v` in
//!   magnitude (⇒ `|dγ/dt| ≤ v` by the hull property).
//!
//! Objective: `∫ |c''|² + |h''|²` (Bernstein Gram matrix, exact) plus a pull of
//! `h` towards the largest width, which keeps the tube as wide as the corridor
//! allows. Only [`SolverStatus::Solved`] counts; every other status is
//! returned as a failure for the caller to retry or report.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::corridor::Cell;

/// How the tube starts.
#[derive(Debug, Clone)]
pub enum StartCon {
    /// `R(t_start)` inside this box (already shrunk by the margin).
    Within(Cell),
    /// `R(t_start)` equal to this box (centre and half-widths).
    Exactly {
        /// Centre per dimension.
        centre: Vec<f64>,
        /// Half-width per dimension.
        half: Vec<f64>,
    },
}

/// One QP instance.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Dimension.
    pub dim: usize,
    /// Bernstein degree `n ≥ 3`.
    pub degree: usize,
    /// Corridor boxes, already shrunk by the margin.
    pub boxes: Vec<Cell>,
    /// Segment durations (seconds).
    pub durations: Vec<f64>,
    /// Start condition.
    pub start: StartCon,
    /// Zero velocity (and acceleration) at the start.
    pub rest_at_start: bool,
    /// Target box (already shrunk by the margin).
    pub target: Cell,
    /// Smallest half-width.
    pub half_min: f64,
    /// Largest half-width.
    pub half_max: f64,
    /// Wall-speed limit for every derivative control point, if any.
    pub speed: Option<f64>,
    /// Extra containment of single control points: `(s, j, B)` keeps
    /// `[c_j − h_j, c_j + h_j]` of segment `s` inside `B` (already shrunk by
    /// the margin). At `j = 0` or `j = n` that is the tube's box at the
    /// segment's end time exactly (an instant of a time-indexed constraint).
    pub pinned: Vec<(usize, usize, Cell)>,
}

/// The solved coefficients: `c[s][k]` and `h[s][k]`, `degree + 1` each.
#[derive(Debug, Clone)]
pub struct Coefficients {
    /// Centre.
    pub c: Vec<Vec<Vec<f64>>>,
    /// Half-width.
    pub h: Vec<Vec<Vec<f64>>>,
    /// Interior-point iterations used.
    pub iterations: u32,
}

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// `∫₀¹ B_i^m B_j^m dτ`.
fn gram(m: usize) -> Vec<Vec<f64>> {
    (0..=m)
        .map(|i| {
            (0..=m)
                .map(|j| binom(m, i) * binom(m, j) / (binom(2 * m, i + j) * (2 * m + 1) as f64))
                .collect()
        })
        .collect()
}

/// Upper triangle of `D2ᵀ G D2` for degree `n` (second differences), the
/// Hessian of `∫ (Σ Δ²x_j B_j^{n−2})² dτ` up to a factor 2.
fn second_difference_hessian(n: usize) -> Vec<Vec<f64>> {
    let m = n - 2;
    let g = gram(m);
    let d2 = |i: usize, j: usize| -> f64 {
        if j == i || j == i + 2 {
            1.0
        } else if j == i + 1 {
            -2.0
        } else {
            0.0
        }
    };
    let mut h = vec![vec![0.0; n + 1]; n + 1];
    for a in 0..=n {
        for b in 0..=n {
            let mut s = 0.0;
            for i in 0..=m {
                for j in 0..=m {
                    s += d2(i, a) * g[i][j] * d2(j, b);
                }
            }
            h[a][b] = s;
        }
    }
    h
}

struct Rows {
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
}

impl Rows {
    fn new() -> Rows {
        Rows {
            rows: Vec::new(),
            cols: Vec::new(),
            vals: Vec::new(),
            b: Vec::new(),
        }
    }
    fn push(&mut self, terms: &[(usize, f64)], rhs: f64) {
        let r = self.b.len();
        for &(c, v) in terms {
            if v != 0.0 {
                self.rows.push(r);
                self.cols.push(c);
                self.vals.push(v);
            }
        }
        self.b.push(rhs);
    }
}

/// Solves the QP. `Err(status)` for every outcome but `Solved`.
pub fn solve(p: &Problem) -> Result<Coefficients, SolverStatus> {
    let n = p.degree;
    let n1 = n + 1;
    let d = p.dim;
    let segs = p.boxes.len();
    let nf = n as f64;
    let total: f64 = p.durations.iter().sum();
    // Normalised durations keep the matrix entries O(1) whatever the deadline.
    let len: Vec<f64> = p.durations.iter().map(|t| t / total).collect();
    let idx = |s: usize, k: usize, w: usize, j: usize| ((s * d + k) * 2 + w) * n1 + j;
    let nvar = segs * d * 2 * n1;
    let c2 = n >= 5;

    let mut eq = Rows::new();
    let mut ineq = Rows::new();
    for k in 0..d {
        for w in 0..2 {
            for s in 0..segs.saturating_sub(1) {
                let (a, b) = (len[s], len[s + 1]);
                // C⁰, C¹ and C² in (normalised) time.
                eq.push(&[(idx(s, k, w, n), 1.0), (idx(s + 1, k, w, 0), -1.0)], 0.0);
                eq.push(
                    &[
                        (idx(s, k, w, n), nf / a),
                        (idx(s, k, w, n - 1), -nf / a),
                        (idx(s + 1, k, w, 1), -nf / b),
                        (idx(s + 1, k, w, 0), nf / b),
                    ],
                    0.0,
                );
                if c2 {
                    let (ka, kb) = (1.0 / (a * a), 1.0 / (b * b));
                    eq.push(
                        &[
                            (idx(s, k, w, n), ka),
                            (idx(s, k, w, n - 1), -2.0 * ka),
                            (idx(s, k, w, n - 2), ka),
                            (idx(s + 1, k, w, 2), -kb),
                            (idx(s + 1, k, w, 1), 2.0 * kb),
                            (idx(s + 1, k, w, 0), -kb),
                        ],
                        0.0,
                    );
                }
            }
            // At rest on arrival: the last control points coincide.
            let ls = segs - 1;
            let rest = if c2 { 2 } else { 1 };
            for r in 0..rest {
                eq.push(
                    &[
                        (idx(ls, k, w, n - r), 1.0),
                        (idx(ls, k, w, n - r - 1), -1.0),
                    ],
                    0.0,
                );
            }
            if p.rest_at_start {
                for r in 0..rest {
                    eq.push(&[(idx(0, k, w, r + 1), 1.0), (idx(0, k, w, r), -1.0)], 0.0);
                }
            }
        }
        if let StartCon::Exactly { centre, half } = &p.start {
            eq.push(&[(idx(0, k, 0, 0), 1.0)], centre[k]);
            eq.push(&[(idx(0, k, 1, 0), 1.0)], half[k]);
        }
    }

    // Inequalities A x ≤ b.
    let contain = |rows: &mut Rows, s: usize, k: usize, j: usize, cell: &Cell| {
        // lo ≤ c − h  ⇔  −c + h ≤ −lo;   c + h ≤ hi.
        rows.push(
            &[(idx(s, k, 0, j), -1.0), (idx(s, k, 1, j), 1.0)],
            -cell.lo[k],
        );
        rows.push(
            &[(idx(s, k, 0, j), 1.0), (idx(s, k, 1, j), 1.0)],
            cell.hi[k],
        );
    };
    // Under an exact start, segment 0 may use the start box itself (which
    // can touch the corridor box that the margin shrank) and its widths.
    let mut box0 = p.boxes[0].clone();
    let mut hmin0 = vec![p.half_min; d];
    let mut hmax0 = vec![p.half_max; d];
    if let StartCon::Exactly { centre, half } = &p.start {
        let b = Cell {
            lo: (0..d).map(|k| centre[k] - half[k]).collect(),
            hi: (0..d).map(|k| centre[k] + half[k]).collect(),
        };
        box0 = box0.hull(&b);
        for k in 0..d {
            hmin0[k] = hmin0[k].min(half[k]);
            hmax0[k] = hmax0[k].max(half[k]);
        }
    }
    for s in 0..segs {
        for k in 0..d {
            let (cell, hmin, hmax) = if s == 0 {
                (&box0, hmin0[k], hmax0[k])
            } else {
                (&p.boxes[s], p.half_min, p.half_max)
            };
            for j in 0..n1 {
                contain(&mut ineq, s, k, j, cell);
                ineq.push(&[(idx(s, k, 1, j), -1.0)], -hmin);
                ineq.push(&[(idx(s, k, 1, j), 1.0)], hmax);
            }
            if let Some(v) = p.speed {
                // dγ/dt control points: n (x_{j+1} − x_j) / T_s, x = c ± h.
                let f = nf / p.durations[s];
                for j in 0..n {
                    for sigma in [-1.0, 1.0] {
                        for sign in [-1.0, 1.0] {
                            ineq.push(
                                &[
                                    (idx(s, k, 0, j + 1), sign * f),
                                    (idx(s, k, 0, j), -sign * f),
                                    (idx(s, k, 1, j + 1), sign * sigma * f),
                                    (idx(s, k, 1, j), -sign * sigma * f),
                                ],
                                v,
                            );
                        }
                    }
                }
            }
        }
    }
    for k in 0..d {
        if let StartCon::Within(cell) = &p.start {
            contain(&mut ineq, 0, k, 0, cell);
        }
        contain(&mut ineq, segs - 1, k, n, &p.target);
        for (s, j, cell) in &p.pinned {
            if *s < segs && *j < n1 {
                contain(&mut ineq, *s, k, *j, cell);
            }
        }
    }

    // Objective: Σ_s (1/T_s³) ∫ |x''|² over c and h, plus μ Σ (h − h_max)².
    let hess = second_difference_hessian(n);
    let scale = (nf * (nf - 1.0)).powi(2);
    let mu = 1.0 / (p.half_max * p.half_max);
    let (mut pr, mut pc, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut q = vec![0.0; nvar];
    let geom_scale = {
        let mut s: f64 = 0.0;
        for b in &p.boxes {
            for k in 0..d {
                s = s.max(b.hi[k] - b.lo[k]);
            }
        }
        s.max(p.half_max)
    };
    let smooth = 1e-3 / (geom_scale * geom_scale);
    for s in 0..segs {
        let wgt = 2.0 * smooth * scale / len[s].powi(3);
        for k in 0..d {
            for w in 0..2 {
                for a in 0..n1 {
                    for b in a..n1 {
                        if hess[a][b] != 0.0 {
                            pr.push(idx(s, k, w, a));
                            pc.push(idx(s, k, w, b));
                            pv.push(wgt * hess[a][b]);
                        }
                    }
                }
            }
            for j in 0..n1 {
                let i = idx(s, k, 1, j);
                pr.push(i);
                pc.push(i);
                pv.push(2.0 * mu / n1 as f64);
                q[i] -= 2.0 * mu * p.half_max / n1 as f64;
            }
        }
    }
    let pm = CscMatrix::new_from_triplets(nvar, nvar, pr, pc, pv);

    let m_eq = eq.b.len();
    let mut rows = eq.rows;
    let mut cols = eq.cols;
    let mut vals = eq.vals;
    let mut b = eq.b;
    rows.extend(ineq.rows.iter().map(|r| r + m_eq));
    cols.extend(ineq.cols);
    vals.extend(ineq.vals);
    b.extend(ineq.b.iter());
    let m = b.len();
    let am = CscMatrix::new_from_triplets(m, nvar, rows, cols, vals);
    let cones = [
        SupportedConeT::ZeroConeT(m_eq),
        SupportedConeT::NonnegativeConeT(m - m_eq),
    ];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .build()
        .expect("constant settings are valid");
    let mut solver = DefaultSolver::new(&pm, &q, &am, &b, &cones, settings)
        .map_err(|_| SolverStatus::NumericalError)?;
    solver.solve();
    let sol = &solver.solution;
    if sol.status != SolverStatus::Solved || sol.x.iter().any(|x| !x.is_finite()) {
        return Err(sol.status);
    }
    let x = &sol.x;
    let get = |w: usize| -> Vec<Vec<Vec<f64>>> {
        (0..segs)
            .map(|s| {
                (0..d)
                    .map(|k| (0..n1).map(|j| x[idx(s, k, w, j)]).collect())
                    .collect()
            })
            .collect()
    };
    Ok(Coefficients {
        c: get(0),
        h: get(1),
        iterations: sol.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gram_of_degree_one_is_the_mass_matrix() {
        let g = gram(1);
        assert!((g[0][0] - 1.0 / 3.0).abs() < 1e-15 && (g[0][1] - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn second_difference_hessian_measures_curvature() {
        // x(τ) = τ² has x'' = 2, ∫ x''² = 4; as a quintic its Bernstein
        // coefficients are j(j−1)/20, and the Hessian gives ∫(Σ Δ²x B)² with
        // Δ²x_j = 2/20, times (n(n−1))² = 400.
        let h = second_difference_hessian(5);
        let x: Vec<f64> = (0..6).map(|j| (j * (j.max(1) - 1)) as f64 / 20.0).collect();
        let mut v = 0.0;
        for a in 0..6 {
            for b in 0..6 {
                v += x[a] * h[a][b] * x[b];
            }
        }
        assert!((v * 400.0 - 4.0).abs() < 1e-12, "{v}");
    }

    fn unit_problem(speed: Option<f64>) -> Problem {
        let cell = |lo: [f64; 2], hi: [f64; 2]| Cell {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        };
        Problem {
            dim: 2,
            degree: 5,
            boxes: vec![cell([0.0, 0.0], [6.0, 1.0]), cell([5.0, 0.0], [6.0, 6.0])],
            durations: vec![5.0, 5.0],
            start: StartCon::Within(cell([0.0, 0.0], [1.0, 1.0])),
            rest_at_start: false,
            target: cell([5.0, 5.0], [6.0, 6.0]),
            half_min: 0.05,
            half_max: 0.2,
            speed,
            pinned: Vec::new(),
        }
    }

    #[test]
    fn l_shaped_corridor_is_solved_inside_its_boxes() {
        let p = unit_problem(Some(3.0));
        let sol = solve(&p).expect("feasible");
        for (s, b) in p.boxes.iter().enumerate() {
            for k in 0..2 {
                for j in 0..6 {
                    let (c, h) = (sol.c[s][k][j], sol.h[s][k][j]);
                    assert!(c - h >= b.lo[k] - 1e-7 && c + h <= b.hi[k] + 1e-7);
                    assert!((0.05 - 1e-7..=0.2 + 1e-7).contains(&h));
                }
            }
        }
        assert!((sol.c[0][0][5] - sol.c[1][0][0]).abs() < 1e-7);
        assert!(
            sol.c[1][1][5] + sol.h[1][1][5] <= 6.0 + 1e-7
                && sol.c[1][1][5] - sol.h[1][1][5] >= 5.0 - 1e-7
        );
    }

    #[test]
    fn impossible_speed_is_not_solved() {
        assert!(solve(&unit_problem(Some(0.1))).is_err());
    }
}
