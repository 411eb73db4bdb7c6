//! UNTRUSTED. The paper's spatiotemporal-tube controller, simulation models
//! and an RK4 simulator (docs/design.md §3.4).
//!
//! Per state dimension `k`, with `γ_L, γ_U` the tube bounds at time `t`:
//!
//! ```text
//! e  = (x − (γ_U + γ_L)/2) / ((γ_U − γ_L)/2)      in (−1, 1) inside the tube
//! ε  = ln((1+e)/(1−e))                            (= 2·atanh e)
//! ξ  = 4 / ((1 − e²)(γ_U − γ_L))
//! u  = −κ · ξ · ε
//! ```
//!
//! The law ([`stt_input`], [`TubeController`]) is evaluated from the tube
//! alone: it never sees the model. `|e| ≥ 1` (or a tube of non-positive width,
//! or a non-finite state) is a [`TubeExit`] — reported, never clipped and never
//! turned into a NaN input.
//!
//! The models of [`dynamics`] are what the *simulator* uses; the unknown
//! parameters (single-integrator gains) are drawn by the falsifier within
//! their declared bounds. [`sim`] integrates the closed loop with RK4 substeps
//! (see its docs for how the substep is chosen so integration error is not
//! mistaken for a controller failure).
//!
//! Users: `falsify` (campaigns and replays), benchmarks, property tests. The
//! certificate never relies on a simulation; it only reports the campaign.
//!
//! All state vectors are [`State`] = `Vector3<f64>` (static size): positions
//! are 2-D or 3-D, the omni robot is `(x1, x2, θ)`; unused components are 0.

pub mod dynamics;
pub mod sim;

#[doc = include_str!("../../proofs/controller.md")]
pub mod invariance {}

use nalgebra::Vector3;

use crate::tube::Tube;

pub use dynamics::Plant;
pub use sim::{simulate, Disturbance, SimResult, SimSettings, Violation};

/// Largest state dimension handled (positions in 3-D, or 2-D plus heading).
pub const MAX_STATE_DIM: usize = 3;

/// A state, input or disturbance vector (unused components are 0).
pub type State = Vector3<f64>;

/// `|e| < 1`; false for NaN.
#[inline]
fn strictly_inside(e: f64) -> bool {
    e.abs() < 1.0
}

/// `w > 0`; false for NaN.
#[inline]
fn is_positive(w: f64) -> bool {
    w > 0.0
}

/// The normalised error `e = (x − centre)/(half width)` of `x` in `[lo, hi]`.
/// Not finite when `hi == lo`.
#[inline]
pub fn normalized_error(x: f64, lo: f64, hi: f64) -> f64 {
    (x - 0.5 * (hi + lo)) / (0.5 * (hi - lo))
}

/// The control law in one dimension: `u = −κ ξ ε` for the normalised error
/// `e` in a band of width `width`. `None` when `|e| ≥ 1`, `e` is NaN, or the
/// width is not positive: the state is not inside the tube and the law is
/// undefined there.
#[inline]
pub fn stt_input(kappa: f64, e: f64, width: f64) -> Option<f64> {
    if !strictly_inside(e) || !is_positive(width) {
        return None;
    }
    // ε = ln((1+e)/(1−e)) = ln(1 + 2e/(1−e)); ln_1p keeps it accurate near 0.
    let eps = (2.0 * e / (1.0 - e)).ln_1p();
    // 1 − e² factored so it keeps its relative accuracy for e near ±1.
    let xi = 4.0 / ((1.0 - e) * (1.0 + e) * width);
    Some(-kappa * xi * eps)
}

/// `|du/dx|` of the law at `e` (the local stiffness it adds to the loop),
/// `16 κ (1 + e ε) / (w² (1 − e²)²)`. Used by the simulator to pick substeps.
#[inline]
pub fn stt_stiffness(kappa: f64, e: f64, width: f64) -> f64 {
    stiffness_with_eps(kappa, e, 2.0 * e.atanh(), width)
}

/// [`stt_stiffness`] with `ε` already known.
#[inline]
pub(crate) fn stiffness_with_eps(kappa: f64, e: f64, eps: f64, width: f64) -> f64 {
    let one_m = (1.0 - e) * (1.0 + e);
    16.0 * kappa * (1.0 + e * eps) / (width * width * one_m * one_m)
}

/// A constant band, e.g. the omni robot's heading band `[θ_lo, θ_hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound (`> lo`).
    pub hi: f64,
}

/// The state left its tube (or its band): dimension and normalised error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeExit {
    /// State dimension (for omni, 2 is the heading).
    pub dim: usize,
    /// The normalised error there (`|e| ≥ 1`, or NaN/∞ for a degenerate tube
    /// or a non-finite state).
    pub e: f64,
}

/// The tube controller of one agent: the law applied per dimension to the
/// agent's tube (positions) and, for the omni robot, to a constant heading
/// band. Holds no model.
#[derive(Debug, Clone)]
pub struct TubeController<'a> {
    tube: &'a Tube,
    kappa: f64,
    heading: Option<Band>,
    fast: Vec<FastSegment>,
}

/// Largest segment degree evaluated in monomial form by the simulator.
const FAST_DEGREE: usize = 8;

/// A segment's centre `(γ_U + γ_L)/2` and half width `(γ_U − γ_L)/2` per
/// dimension as polynomials in `τ` (monomial form, converted from the
/// Bernstein coefficients in `f64`), for the simulator's inner loop: `d`
/// fused multiply-adds per value instead of a de Casteljau pass (`d(d+1)/2`
/// interpolations). Only for segments of degree ≤ [`FAST_DEGREE`] (the
/// synthesizer writes degree 5), where the conversion's rounding stays far
/// below the widths involved; others are evaluated through
/// [`Tube::eval_into`]. Untrusted, like the whole simulator.
#[derive(Debug, Clone, Copy)]
struct FastSegment {
    t0: f64,
    t1: f64,
    inv_len: f64,
    /// `None`: evaluate with [`Tube::eval_into`].
    degree: Option<usize>,
    centre: [[f64; FAST_DEGREE + 1]; MAX_STATE_DIM],
    half: [[f64; FAST_DEGREE + 1]; MAX_STATE_DIM],
}

/// Monomial coefficients `a_k = C(n,k) Σ_i (−1)^(k−i) C(k,i) b_i` of
/// Bernstein coefficients `b` of degree `n ≤ d` (padded with zeros to `d`).
fn monomial(b: &[f64], d: usize) -> [f64; FAST_DEGREE + 1] {
    let n = b.len() - 1;
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    };
    let mut a = [0.0; FAST_DEGREE + 1];
    for (k, ak) in a.iter_mut().enumerate().take(n.min(d) + 1) {
        let mut sum = 0.0;
        for (i, &bi) in b.iter().enumerate().take(k + 1) {
            let sign = if (k - i) % 2 == 0 { 1.0 } else { -1.0 };
            sum += sign * binom(k, i) * bi;
        }
        *ak = binom(n, k) * sum;
    }
    a
}

#[inline]
fn horner(c: &[f64; FAST_DEGREE + 1], d: usize, tau: f64) -> f64 {
    let mut v = c[d];
    for j in (0..d).rev() {
        v = v * tau + c[j];
    }
    v
}

fn fast_segments(tube: &Tube) -> Vec<FastSegment> {
    tube.segments()
        .iter()
        .map(|s| {
            let d = s.max_degree();
            let degree = (d <= FAST_DEGREE).then_some(d);
            let mut centre = [[0.0; FAST_DEGREE + 1]; MAX_STATE_DIM];
            let mut half = [[0.0; FAST_DEGREE + 1]; MAX_STATE_DIM];
            if degree.is_some() {
                for k in 0..s.dim().min(MAX_STATE_DIM) {
                    let lo = monomial(s.lower_coeffs(k), d);
                    let hi = monomial(s.upper_coeffs(k), d);
                    for j in 0..=d {
                        centre[k][j] = 0.5 * (hi[j] + lo[j]);
                        half[k][j] = 0.5 * (hi[j] - lo[j]);
                    }
                }
            }
            FastSegment {
                t0: s.t0(),
                t1: s.t1(),
                inv_len: 1.0 / (s.t1() - s.t0()),
                degree,
                centre,
                half,
            }
        })
        .collect()
}

/// The centre and half widths of the bands at one time, kept between
/// controller evaluations ([`TubeController::evaluate_cached`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct BandCache {
    valid: bool,
    t: f64,
    c: [f64; MAX_STATE_DIM],
    r: [f64; MAX_STATE_DIM],
}

/// What the controller computes at one instant: per dimension the normalised
/// error, the band width and the input.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ControlEval {
    /// Normalised errors (`|e| < 1` when the evaluation succeeded).
    pub e: [f64; MAX_STATE_DIM],
    /// Band widths `γ_U − γ_L`.
    pub width: [f64; MAX_STATE_DIM],
    /// `ε = ln((1+e)/(1−e))` per component.
    pub eps: [f64; MAX_STATE_DIM],
    /// `max_k |e_k|`.
    pub max_abs_e: f64,
    /// The law's input (before any saturation).
    pub u: State,
}

impl<'a> TubeController<'a> {
    /// A controller for `tube` with gain `κ > 0`; `heading` adds a constant
    /// band for one more state component (the omni robot's θ).
    ///
    /// Panics if the tube has more than `MAX_STATE_DIM` dimensions together
    /// with the heading (callers check the scenario dimension first).
    pub fn new(tube: &'a Tube, kappa: f64, heading: Option<Band>) -> TubeController<'a> {
        let n = tube.dim() + usize::from(heading.is_some());
        assert!(
            n <= MAX_STATE_DIM,
            "state dimension {n} exceeds {MAX_STATE_DIM}"
        );
        TubeController {
            tube,
            kappa,
            heading,
            fast: fast_segments(tube),
        }
    }

    /// Centre and half width of every controlled component at `t`.
    #[inline]
    pub fn centre_half(&self, t: f64, c: &mut [f64; MAX_STATE_DIM], r: &mut [f64; MAX_STATE_DIM]) {
        let d = self.tube.dim();
        let i = self
            .fast
            .partition_point(|s| s.t1 <= t)
            .min(self.fast.len() - 1);
        let s = &self.fast[i];
        if let Some(deg) = s.degree {
            let tau = ((t - s.t0) * s.inv_len).clamp(0.0, 1.0);
            for k in 0..d {
                c[k] = horner(&s.centre[k], deg, tau);
                r[k] = horner(&s.half[k], deg, tau);
            }
        } else {
            let mut lo = [0.0; MAX_STATE_DIM];
            let mut hi = [0.0; MAX_STATE_DIM];
            self.tube.eval_into(t, &mut lo[..d], &mut hi[..d]);
            for k in 0..d {
                c[k] = 0.5 * (hi[k] + lo[k]);
                r[k] = 0.5 * (hi[k] - lo[k]);
            }
        }
        if let Some(b) = self.heading {
            c[d] = 0.5 * (b.hi + b.lo);
            r[d] = 0.5 * (b.hi - b.lo);
        }
    }

    /// The tube.
    pub fn tube(&self) -> &Tube {
        self.tube
    }

    /// κ.
    pub fn kappa(&self) -> f64 {
        self.kappa
    }

    /// The heading band, if any.
    pub fn heading(&self) -> Option<Band> {
        self.heading
    }

    /// Number of controlled state components (tube dimensions + heading).
    pub fn state_dim(&self) -> usize {
        self.tube.dim() + usize::from(self.heading.is_some())
    }

    /// The bands `[lo, hi]` of every controlled component at time `t`.
    #[inline]
    pub fn bands(&self, t: f64, lo: &mut [f64; MAX_STATE_DIM], hi: &mut [f64; MAX_STATE_DIM]) {
        let d = self.tube.dim();
        self.tube.eval_into(t, &mut lo[..d], &mut hi[..d]);
        if let Some(b) = self.heading {
            lo[d] = b.lo;
            hi[d] = b.hi;
        }
    }

    /// Normalised errors of `x` at `t` and the largest `|e|`; `Err` names the
    /// first component outside its band.
    #[inline]
    pub fn errors(&self, t: f64, x: &State) -> Result<([f64; MAX_STATE_DIM], f64), TubeExit> {
        let mut c = [0.0; MAX_STATE_DIM];
        let mut r = [0.0; MAX_STATE_DIM];
        self.centre_half(t, &mut c, &mut r);
        let mut e = [0.0; MAX_STATE_DIM];
        let mut m = 0.0f64;
        for k in 0..self.state_dim() {
            e[k] = (x[k] - c[k]) / r[k];
            if !strictly_inside(e[k]) || !is_positive(r[k]) {
                return Err(TubeExit { dim: k, e: e[k] });
            }
            m = m.max(e[k].abs());
        }
        Ok((e, m))
    }

    /// Evaluates the law at `(t, x)`. `Err` when some component is not
    /// strictly inside its band.
    #[inline]
    pub fn evaluate(&self, t: f64, x: &State) -> Result<ControlEval, TubeExit> {
        self.evaluate_cached(t, x, &mut BandCache::default())
    }

    /// [`TubeController::evaluate`], reusing the centre and half widths of
    /// the last call with the same time `t` (bit for bit): RK4's two middle
    /// stages share their time, and so do its last stage and the next
    /// substep's first. The result is identical to `evaluate`'s.
    #[inline]
    pub fn evaluate_cached(
        &self,
        t: f64,
        x: &State,
        cache: &mut BandCache,
    ) -> Result<ControlEval, TubeExit> {
        if cache.t.to_bits() != t.to_bits() || !cache.valid {
            self.centre_half(t, &mut cache.c, &mut cache.r);
            cache.t = t;
            cache.valid = true;
        }
        let (c, r) = (&cache.c, &cache.r);
        let mut out = ControlEval::default();
        for k in 0..self.state_dim() {
            let w = 2.0 * r[k];
            let e = (x[k] - c[k]) / r[k];
            if !strictly_inside(e) || !is_positive(w) {
                return Err(TubeExit { dim: k, e });
            }
            // As in `stt_input`, keeping ε for the simulator's step choice.
            // `ln` is about twice as fast as `ln_1p`; near e = 0 it loses
            // relative accuracy in ε but its absolute error stays ~1e-16,
            // far below anything the simulation resolves.
            let one_m = 1.0 - e;
            let eps = ((1.0 + e) / one_m).ln();
            let xi = 4.0 / (one_m * (1.0 + e) * w);
            out.e[k] = e;
            out.width[k] = w;
            out.eps[k] = eps;
            out.u[k] = -self.kappa * xi * eps;
            out.max_abs_e = out.max_abs_e.max(e.abs());
        }
        Ok(out)
    }

    /// The state with normalised errors `e` at time `t` (for building initial
    /// states inside the tube).
    pub fn state_from_errors(&self, t: f64, e: &[f64]) -> State {
        let mut c = [0.0; MAX_STATE_DIM];
        let mut r = [0.0; MAX_STATE_DIM];
        self.centre_half(t, &mut c, &mut r);
        let mut x = State::zeros();
        for k in 0..self.state_dim().min(e.len()) {
            x[k] = c[k] + e[k] * r[k];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monomial_form_matches_de_casteljau_up_to_degree_eight() {
        // Deterministic pseudo-random coefficients of the size tubes have.
        let mut x = 0.123_456_789_f64;
        let mut next = || {
            x = (x * 3.987 + 0.311).fract();
            10.0 * x - 2.0
        };
        for d in 0..=FAST_DEGREE {
            let b: Vec<f64> = (0..=d).map(|_| next()).collect();
            let a = monomial(&b, d);
            for i in 0..=50 {
                let tau = i as f64 / 50.0;
                let want = crate::poly::eval_f64(&b, tau);
                let got = horner(&a, d, tau);
                assert!(
                    (want - got).abs() < 1e-11,
                    "degree {d}, tau {tau}: {want} vs {got}"
                );
            }
        }
    }
    use crate::tube::Segment;

    fn band_tube(lo: f64, hi: f64) -> Tube {
        Tube::new(
            "a",
            vec![Segment::new(0.0, 1.0, vec![vec![lo]], vec![vec![hi]]).unwrap()],
        )
        .unwrap()
    }

    #[test]
    fn law_matches_the_closed_form_and_pushes_inward() {
        // e = 0.5, w = 2: ε = ln 3, ξ = 4 / (0.75 · 2), u = −κ ξ ε.
        let u = stt_input(2.0, 0.5, 2.0).unwrap();
        let want = -2.0 * (4.0 / (0.75 * 2.0)) * 3.0f64.ln();
        assert!((u - want).abs() < 1e-12, "{u} vs {want}");
        assert!(stt_input(1.0, -0.3, 1.0).unwrap() > 0.0);
        assert_eq!(stt_input(1.0, 0.0, 1.0).unwrap(), 0.0);
    }

    #[test]
    fn cached_evaluation_is_bit_identical_and_matches_the_reference_law() {
        let tube = band_tube(-1.0, 3.0);
        let c = TubeController::new(&tube, 1.5, None);
        let mut cache = BandCache::default();
        for i in 0..2000 {
            let t = (i / 4) as f64 * 0.0005; // four evaluations per time, as RK4 does
            let e_want = -0.999 + 1.998 * ((i * 7919) % 2000) as f64 / 2000.0;
            let x = c.state_from_errors(t, &[e_want, 0.0, 0.0]);
            let plain = c.evaluate(t, &x).unwrap();
            let cached = c.evaluate_cached(t, &x, &mut cache).unwrap();
            assert_eq!(plain, cached, "t = {t}");
            // the reference formula ε = ln(1 + e) − ln(1 − e) (both
            // arguments exact for |e| ≥ 1/2, where ε is ill-conditioned;
            // libm's atanh goes through log1p(2e/(1−e)) and is less
            // accurate near ±1), and u = stt_input (the ln_1p form)
            let e = plain.e[0];
            let reference = (1.0 + e).ln() - (1.0 - e).ln();
            let d = (plain.eps[0] - reference).abs();
            assert!(d <= 1e-14, "e = {e}: eps {} vs {reference}", plain.eps[0]);
            let u = stt_input(1.5, e, plain.width[0]).unwrap();
            assert!((plain.u[0] - u).abs() <= 1e-12 * (1.0 + u.abs()), "e = {e}");
        }
    }

    #[test]
    fn outside_the_tube_is_an_exit_not_a_nan_or_a_clip() {
        assert_eq!(stt_input(1.0, 1.0, 1.0), None);
        assert_eq!(stt_input(1.0, -1.0000001, 1.0), None);
        assert_eq!(stt_input(1.0, f64::NAN, 1.0), None);
        assert_eq!(stt_input(1.0, 0.0, 0.0), None);
        let tube = band_tube(0.0, 1.0);
        let c = TubeController::new(&tube, 1.0, None);
        let exit = c.evaluate(0.5, &State::new(1.0, 0.0, 0.0)).unwrap_err();
        assert_eq!(exit, TubeExit { dim: 0, e: 1.0 });
        assert!(c.evaluate(0.5, &State::new(f64::NAN, 0.0, 0.0)).is_err());
        // Just inside: a large, finite, inward input.
        let ev = c.evaluate(0.5, &State::new(1.0 - 1e-12, 0.0, 0.0)).unwrap();
        assert!(ev.u[0].is_finite() && ev.u[0] < -1e10);
    }

    #[test]
    fn fast_evaluation_agrees_with_the_tube_and_the_one_dimensional_law() {
        let segs = vec![
            Segment::new(
                0.0,
                2.0,
                vec![vec![0.0, 0.5, 1.5, 2.0], vec![1.0, 1.0]],
                vec![vec![0.4, 1.0, 1.9, 2.4], vec![1.3, 1.6]],
            )
            .unwrap(),
            Segment::new(
                2.0,
                3.0,
                vec![vec![2.0, 2.1, 2.0], vec![1.0]],
                vec![vec![2.4, 2.5, 2.6], vec![1.6]],
            )
            .unwrap(),
            // Degree 4: evaluated through the tube.
            Segment::new(
                3.0,
                4.0,
                vec![vec![2.0, 2.0, 2.0, 2.0, 2.0], vec![1.0]],
                vec![vec![2.6, 2.0, 3.0, 2.0, 2.6], vec![1.6]],
            )
            .unwrap(),
        ];
        let tube = Tube::new("a", segs).unwrap();
        let ctl = TubeController::new(&tube, 1.5, None);
        for i in 0..=80 {
            let t = i as f64 * 0.05;
            let (lo, hi) = tube.eval(t);
            let mut c = [0.0; 3];
            let mut r = [0.0; 3];
            ctl.centre_half(t, &mut c, &mut r);
            for k in 0..2 {
                assert!((c[k] - 0.5 * (lo[k] + hi[k])).abs() < 1e-12, "t {t} k {k}");
                assert!((r[k] - 0.5 * (hi[k] - lo[k])).abs() < 1e-12, "t {t} k {k}");
            }
            let x = State::new(0.3 * lo[0] + 0.7 * hi[0], 0.5 * (lo[1] + hi[1]) + 0.01, 0.0);
            let ev = ctl.evaluate(t, &x).unwrap();
            for k in 0..2 {
                let e = normalized_error(x[k], lo[k], hi[k]);
                let u = stt_input(1.5, e, hi[k] - lo[k]).unwrap();
                assert!(
                    (ev.u[k] - u).abs() <= 1e-9 * u.abs().max(1.0),
                    "t {t}: {} vs {u}",
                    ev.u[k]
                );
            }
        }
    }

    #[test]
    fn heading_band_is_a_controlled_component() {
        let seg = Segment::new(
            0.0,
            1.0,
            vec![vec![0.0], vec![0.0]],
            vec![vec![1.0], vec![1.0]],
        )
        .unwrap();
        let tube = Tube::new("r", vec![seg]).unwrap();
        let c = TubeController::new(&tube, 1.0, Some(Band { lo: -0.5, hi: 0.5 }));
        assert_eq!(c.state_dim(), 3);
        let ev = c.evaluate(0.0, &State::new(0.5, 0.5, 0.25)).unwrap();
        assert_eq!(ev.e[2], 0.5);
        assert!(ev.u[2] < 0.0);
        assert_eq!(
            c.evaluate(0.0, &State::new(0.5, 0.5, 0.5)).unwrap_err().dim,
            2
        );
        let x = c.state_from_errors(0.0, &[0.5, -0.5, 0.0]);
        assert_eq!((x[0], x[1], x[2]), (0.75, 0.25, 0.0));
    }
}
