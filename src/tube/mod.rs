//! TRUSTED. Spatiotemporal tubes: contiguous segments of per-dimension
//! Bernstein bounds (docs/design.md §3.1).
//!
//! `R(t) = Π_k [γ_L^k(t), γ_U^k(t)]` for `t ∈ [0, H]`, stored as segments
//! `[t_0 = 0, t_1], …, [t_{m−1}, H]`. On each segment each bound is a polynomial
//! in Bernstein form in `τ = (t − t0)/(t1 − t0)`. Coefficients are stored as the
//! `f64` values of the plan file; the checker turns them into exact point
//! [`Interval`]s. Two views:
//!
//! - [`Tube::eval`] in plain `f64`, for the controller and the producers
//!   (untrusted, fast);
//! - [`Segment::lower`] / [`Segment::upper`] as [`Bernstein`] with interval
//!   coefficients, and [`Segment::tau`], for the checker's enclosures.
//!
//! A [`Tube`] is structurally valid by construction (see its invariant); whether
//! it is *well formed* in the sense of the `wellformed` obligation (exact C⁰
//! joins, minimum width) is for `check` to prove.

use crate::interval::Interval;
use crate::poly::{self, Bernstein, MAX_DEGREE};

mod float;

/// The most segments one tube may have (bounds the work of a hostile plan).
pub const MAX_SEGMENTS: usize = 100_000;

/// One time segment `[t0, t1]` of a tube.
///
/// Invariant: `t0 < t1`, both finite; `lower.len() == upper.len() ≥ 1`
/// (dimensions); every coefficient list has `1 ..= MAX_DEGREE + 1` finite
/// entries.
#[derive(Clone, PartialEq, Debug)]
pub struct Segment {
    t0: f64,
    t1: f64,
    lower: Vec<Vec<f64>>,
    upper: Vec<Vec<f64>>,
}

/// Why a tube or segment is not structurally valid. `path` is relative to the
/// tube (`segments[3].lower[1][0]`); callers prefix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TubeError {
    /// Where, relative to the tube.
    pub path: String,
    /// What rule was broken.
    pub message: String,
}

fn err(path: impl Into<String>, message: impl Into<String>) -> TubeError {
    TubeError {
        path: path.into(),
        message: message.into(),
    }
}

impl Segment {
    /// A segment, checking its invariant. `path` prefixes error paths.
    pub fn new(
        t0: f64,
        t1: f64,
        lower: Vec<Vec<f64>>,
        upper: Vec<Vec<f64>>,
    ) -> Result<Segment, TubeError> {
        if !t0.is_finite() {
            return Err(err("t0", "must be a finite number"));
        }
        if !t1.is_finite() {
            return Err(err("t1", "must be a finite number"));
        }
        if t0 >= t1 {
            return Err(err(
                "t1",
                format!("must be greater than t0 = {t0}, found {t1}"),
            ));
        }
        if lower.is_empty() {
            return Err(err("lower", "needs one coefficient list per dimension"));
        }
        if lower.len() != upper.len() {
            return Err(err(
                "upper",
                format!(
                    "has {} dimensions but lower has {}",
                    upper.len(),
                    lower.len()
                ),
            ));
        }
        for (side, polys) in [("lower", &lower), ("upper", &upper)] {
            for (k, c) in polys.iter().enumerate() {
                if c.is_empty() {
                    return Err(err(
                        format!("{side}[{k}]"),
                        "needs at least one coefficient",
                    ));
                }
                if c.len() > MAX_DEGREE + 1 {
                    return Err(err(
                        format!("{side}[{k}]"),
                        format!("degree {} exceeds the limit {MAX_DEGREE}", c.len() - 1),
                    ));
                }
                if let Some(j) = c.iter().position(|x| !x.is_finite()) {
                    return Err(err(format!("{side}[{k}][{j}]"), "must be a finite number"));
                }
            }
        }
        Ok(Segment {
            t0,
            t1,
            lower,
            upper,
        })
    }

    /// Start time.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// End time.
    pub fn t1(&self) -> f64 {
        self.t1
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Raw Bernstein coefficients of the lower bound of dimension `k`.
    pub fn lower_coeffs(&self, k: usize) -> &[f64] {
        &self.lower[k]
    }

    /// Raw Bernstein coefficients of the upper bound of dimension `k`.
    pub fn upper_coeffs(&self, k: usize) -> &[f64] {
        &self.upper[k]
    }

    /// All lower-bound coefficient lists (one per dimension).
    pub fn lower_all(&self) -> &[Vec<f64>] {
        &self.lower
    }

    /// All upper-bound coefficient lists (one per dimension).
    pub fn upper_all(&self) -> &[Vec<f64>] {
        &self.upper
    }

    /// γ_L of dimension `k` with exact point-interval coefficients.
    pub fn lower(&self, k: usize) -> Bernstein {
        Bernstein::from_f64(&self.lower[k]).expect("segment invariant: finite, non-empty")
    }

    /// γ_U of dimension `k` with exact point-interval coefficients.
    pub fn upper(&self, k: usize) -> Bernstein {
        Bernstein::from_f64(&self.upper[k]).expect("segment invariant: finite, non-empty")
    }

    /// Encloses the parameter `τ = (t − t0)/(t1 − t0)` of the time `t`.
    pub fn tau(&self, t: f64) -> Interval {
        let num = Interval::point(t) - Interval::point(self.t0);
        let len = Interval::point(self.t1) - Interval::point(self.t0);
        // len > 0 because t0 < t1; the outward-rounded lower bound of t1 − t0
        // is still ≥ 0 and is > 0 unless t1 − t0 is below the subnormal ulp,
        // in which case we fall back to the whole real line.
        num.checked_div(len).unwrap_or(Interval::ENTIRE)
    }

    /// Encloses `t1 − t0` (for scaling τ-derivatives to time derivatives).
    pub fn length(&self) -> Interval {
        Interval::point(self.t1) - Interval::point(self.t0)
    }

    /// The parameter of `t` in plain `f64` (untrusted).
    pub fn tau_f64(&self, t: f64) -> f64 {
        ((t - self.t0) / (self.t1 - self.t0)).clamp(0.0, 1.0)
    }
}

/// An agent's tube over `[0, H]`.
///
/// Invariant: at least one segment; the first starts at exactly 0; each
/// segment starts exactly where the previous one ends (`t1 == next.t0`, bit for
/// bit); all segments have the same dimension; at most [`MAX_SEGMENTS`].
#[derive(Clone, PartialEq, Debug)]
pub struct Tube {
    agent: String,
    segments: Vec<Segment>,
}

impl Tube {
    /// A tube, checking its invariant. Error paths are relative to the tube.
    pub fn new(agent: impl Into<String>, segments: Vec<Segment>) -> Result<Tube, TubeError> {
        if segments.is_empty() {
            return Err(err("segments", "a tube needs at least one segment"));
        }
        if segments.len() > MAX_SEGMENTS {
            return Err(err(
                "segments",
                format!(
                    "{} segments exceed the limit {MAX_SEGMENTS}",
                    segments.len()
                ),
            ));
        }
        if segments[0].t0 != 0.0 {
            return Err(err(
                "segments[0].t0",
                format!(
                    "the first segment must start at 0, found {}",
                    segments[0].t0
                ),
            ));
        }
        let dim = segments[0].dim();
        for (i, w) in segments.windows(2).enumerate() {
            if w[1].t0 != w[0].t1 {
                return Err(err(
                    format!("segments[{}].t0", i + 1),
                    format!(
                        "segments must be contiguous: previous segment ends at {}, this one starts at {}",
                        w[0].t1, w[1].t0
                    ),
                ));
            }
        }
        if let Some(i) = segments.iter().position(|s| s.dim() != dim) {
            return Err(err(
                format!("segments[{i}]"),
                format!("has {} dimensions, segment 0 has {dim}", segments[i].dim()),
            ));
        }
        Ok(Tube {
            agent: agent.into(),
            segments,
        })
    }

    /// The agent this tube belongs to.
    pub fn agent(&self) -> &str {
        &self.agent
    }

    /// The segments, in time order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.segments[0].dim()
    }

    /// End of the last segment.
    pub fn horizon(&self) -> f64 {
        self.segments[self.segments.len() - 1].t1
    }

    /// Index of the segment containing `t` (the later one at a breakpoint;
    /// clamped to the first or last segment outside `[0, H]`).
    pub fn segment_index(&self, t: f64) -> usize {
        // partition_point: first segment whose t1 > t.
        let i = self.segments.partition_point(|s| s.t1 <= t);
        i.min(self.segments.len() - 1)
    }

    /// `(γ_L(t), γ_U(t))` per dimension in plain `f64` (untrusted; for the
    /// controller, simulators and plots). Clamped to `[0, H]`.
    pub fn eval(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![0.0; self.dim()];
        let mut hi = vec![0.0; self.dim()];
        self.eval_into(t, &mut lo, &mut hi);
        (lo, hi)
    }

    /// [`Tube::eval`] without allocating. `lo` and `hi` must have `dim()` entries.
    pub fn eval_into(&self, t: f64, lo: &mut [f64], hi: &mut [f64]) {
        let s = &self.segments[self.segment_index(t)];
        let tau = s.tau_f64(t);
        for k in 0..s.dim() {
            lo[k] = poly::eval_f64(&s.lower[k], tau);
            hi[k] = poly::eval_f64(&s.upper[k], tau);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(t0: f64, t1: f64, lo: &[f64], hi: &[f64]) -> Segment {
        Segment::new(t0, t1, vec![lo.to_vec()], vec![hi.to_vec()]).unwrap()
    }

    #[test]
    fn contiguous_tube_is_accepted_and_evaluates() {
        let t = Tube::new(
            "a",
            vec![
                seg(0.0, 1.0, &[0.0, 1.0], &[1.0, 2.0]),
                seg(1.0, 3.0, &[1.0], &[2.0]),
            ],
        )
        .unwrap();
        assert_eq!(t.horizon(), 3.0);
        assert_eq!(t.eval(0.5), (vec![0.5], vec![1.5]));
        assert_eq!(t.eval(2.0), (vec![1.0], vec![2.0]));
        assert_eq!(t.segment_index(1.0), 1);
        assert_eq!(t.eval_derivative(0.5), (vec![1.0], vec![1.0]));
    }

    #[test]
    fn gap_between_segments_is_rejected_with_its_path() {
        let e = Tube::new(
            "a",
            vec![seg(0.0, 1.0, &[0.0], &[1.0]), seg(1.5, 2.0, &[0.0], &[1.0])],
        )
        .unwrap_err();
        assert_eq!(e.path, "segments[1].t0");
        assert!(e.message.contains("contiguous"));
    }

    #[test]
    fn late_start_and_bad_segments_are_rejected() {
        assert_eq!(
            Tube::new("a", vec![seg(0.5, 1.0, &[0.0], &[1.0])])
                .unwrap_err()
                .path,
            "segments[0].t0"
        );
        assert_eq!(
            Segment::new(1.0, 1.0, vec![vec![0.0]], vec![vec![1.0]])
                .unwrap_err()
                .path,
            "t1"
        );
        assert_eq!(
            Segment::new(0.0, 1.0, vec![vec![0.0, f64::NAN]], vec![vec![1.0]])
                .unwrap_err()
                .path,
            "lower[0][1]"
        );
        assert_eq!(
            Segment::new(0.0, 1.0, vec![vec![0.0]], vec![vec![1.0], vec![2.0]])
                .unwrap_err()
                .path,
            "upper"
        );
        assert_eq!(
            Segment::new(0.0, 1.0, vec![vec![]], vec![vec![1.0]])
                .unwrap_err()
                .path,
            "lower[0]"
        );
        assert!(Tube::new("a", vec![]).is_err());
    }

    #[test]
    fn tau_enclosure_contains_the_real_parameter() {
        let s = seg(0.1, 0.7, &[0.0], &[1.0]);
        let tau = s.tau(0.4);
        assert!(tau.contains(s.tau_f64(0.4)));
        assert!(tau.width_up() < 1e-14 && (tau.mid() - 0.5).abs() < 1e-14);
    }
}
