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
//! mistaken for a controller failure); [`fast`] is its inner loop (bands and
//! law evaluated cheaply, checked against the reference evaluation here).
//!
//! Users: `falsify` (campaigns and replays), benchmarks, property tests. The
//! certificate never relies on a simulation; it only reports the campaign.
//!
//! All state vectors are [`State`] = `Vector3<f64>` (static size): positions
//! are 2-D or 3-D, the omni robot is `(x1, x2, θ)`; unused components are 0.

pub mod dynamics;
pub mod fast;
pub mod lanes;
mod poly_lanes;
mod run;
pub mod sim;
pub mod trig;

#[doc = include_str!("../../proofs/controller.md")]
pub mod invariance {}

use nalgebra::Vector3;

use crate::tube::Tube;

pub use dynamics::Plant;
pub use fast::Bands;
use fast::FastSegment;
pub use lanes::{simulate, simulate_lanes, simulate_lanes_on, Kernel, LaneJob, LANES};
pub use run::simulate_reference;
pub use sim::{Disturbance, HeldSpan, Periods, SimResult, SimSettings, Violation};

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
    /// Controlled components (tube dimensions + heading).
    n: usize,
    fast: Vec<FastSegment>,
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
    /// `|du/dx|` per component ([`stt_stiffness`]), for the simulator's
    /// step choice.
    pub stiffness: [f64; MAX_STATE_DIM],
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
            n,
            fast: fast::fast_segments(tube, heading.map(|b| (b.lo, b.hi))),
        }
    }

    /// The index of the tube segment whose bands hold at `t` (the later one
    /// at a breakpoint, as [`Tube::segment_index`]), trying `hint` and the
    /// segment after it first.
    #[inline]
    pub fn segment_at(&self, t: f64, hint: usize) -> usize {
        fast::segment_at(&self.fast, t, hint)
    }

    /// Where [`TubeController::segment_at`] with hint `seg` answers `seg`
    /// at once (see [`fast::segment_window`]).
    #[inline]
    pub(crate) fn segment_window(&self, seg: usize) -> (f64, f64) {
        fast::segment_window(&self.fast, seg)
    }

    /// The lanes evaluate segment `seg`'s bands from its coefficients
    /// (its degree is at most [`fast::FAST_DEGREE`]; see
    /// [`poly_lanes::PolyLanes`]).
    #[inline]
    pub(crate) fn segment_in_lanes(&self, seg: usize) -> bool {
        self.fast[seg].degree.is_some()
    }

    /// `[t0, t1]` of segment `seg`.
    #[inline]
    pub fn segment_span(&self, seg: usize) -> (f64, f64) {
        let s = &self.fast[seg];
        (s.t0, s.t1)
    }

    /// Lane `j` of `into` evaluates the bands of segment `seg` at `t`
    /// (its coefficients are copied only when the lane's segment changes).
    #[inline(always)]
    pub(crate) fn load_bands<const L: usize>(
        &self,
        into: &mut poly_lanes::PolyLanes<L>,
        j: usize,
        seg: usize,
        t: f64,
    ) {
        into.set(
            j,
            &self.fast[seg],
            t,
            self.tube,
            self.heading.map(|b| (b.lo, b.hi)),
        );
    }

    /// The bands of every controlled component at `t`, evaluated on segment
    /// `seg` (which must be [`TubeController::segment_at`]`(t, _)`) in the
    /// simulator's fast form ([`fast`]).
    #[inline(always)]
    pub fn bands_at(&self, seg: usize, t: f64) -> Bands {
        fast::bands(
            &self.fast,
            seg,
            t,
            self.state_dim(),
            self.tube,
            self.heading.map(|b| (b.lo, b.hi)),
        )
    }

    /// The bands at `t` from the tube's Bernstein form (the reference for
    /// [`TubeController::bands_at`]).
    pub fn reference_bands(&self, t: f64) -> Bands {
        let mut lo = [0.0; MAX_STATE_DIM];
        let mut hi = [0.0; MAX_STATE_DIM];
        self.bands(t, &mut lo, &mut hi);
        let mut b = Bands {
            r: [1.0; MAX_STATE_DIM],
            ..Bands::default()
        };
        for k in 0..self.state_dim() {
            b.c[k] = 0.5 * (hi[k] + lo[k]);
            b.r[k] = 0.5 * (hi[k] - lo[k]);
            b.inv_r[k] = 1.0 / b.r[k];
        }
        b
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
    #[inline(always)]
    pub fn state_dim(&self) -> usize {
        self.n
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
    pub fn errors(&self, t: f64, x: &State) -> Result<([f64; MAX_STATE_DIM], f64), TubeExit> {
        self.evaluate(t, x).map(|ev| (ev.e, ev.max_abs_e))
    }

    /// Evaluates the law at `(t, x)` with the reference scheme: bands from
    /// the tube's Bernstein form, then [`TubeController::law_reference`].
    /// `Err` when some component is not strictly inside its band.
    pub fn evaluate(&self, t: f64, x: &State) -> Result<ControlEval, TubeExit> {
        self.law_reference(&self.reference_bands(t), x)
    }

    /// The law at `x` in `bands` with the simulator's fast scheme
    /// ([`fast::law`]).
    #[inline(always)]
    pub fn law(&self, bands: &Bands, x: &State) -> Result<ControlEval, TubeExit> {
        fast::law(self.kappa, self.state_dim(), bands, x)
    }

    /// [`TubeController::law`] given the normalised errors `e` of the state
    /// (unused components 0), e.g. formed as `(x − c)/r + k·(h/r)` at an RK4
    /// stage.
    #[inline(always)]
    pub fn law_at_errors(
        &self,
        bands: &Bands,
        e: &[f64; MAX_STATE_DIM],
    ) -> Result<ControlEval, TubeExit> {
        fast::law_at_errors(self.kappa, self.state_dim(), bands, e)
    }

    /// The law at `x` in `bands`, scalar reference formulas: `e = (x − c)/r`,
    /// `ε = ln((1+e)/(1−e))` with libm's `ln`, `ξ = 4/((1 − e²) w)`, one
    /// division each (the simulator's scheme before issue 15; kept as the
    /// baseline of `falsify_bench` and as the oracle of the tests).
    #[inline]
    pub fn law_reference(&self, bands: &Bands, x: &State) -> Result<ControlEval, TubeExit> {
        let (c, r) = (&bands.c, &bands.r);
        let mut out = ControlEval::default();
        for k in 0..self.state_dim() {
            let w = 2.0 * r[k];
            let e = (x[k] - c[k]) / r[k];
            if !strictly_inside(e) || !is_positive(w) {
                return Err(TubeExit { dim: k, e });
            }
            let one_m = 1.0 - e;
            let eps = ((1.0 + e) / one_m).ln();
            let xi = 4.0 / (one_m * (1.0 + e) * w);
            out.e[k] = e;
            out.width[k] = w;
            out.eps[k] = eps;
            out.stiffness[k] = stiffness_with_eps(self.kappa, e, eps, w);
            out.u[k] = -self.kappa * xi * eps;
            out.max_abs_e = out.max_abs_e.max(e.abs());
        }
        Ok(out)
    }

    /// The state with normalised errors `e` at time `t` (for building initial
    /// states inside the tube).
    pub fn state_from_errors(&self, t: f64, e: &[f64]) -> State {
        let b = self.bands_at(self.segment_at(t, 0), t);
        let mut x = State::zeros();
        for k in 0..self.state_dim().min(e.len()) {
            x[k] = b.c[k] + e[k] * b.r[k];
        }
        x
    }
}

/// The unit tests' tube of one segment on `[0, t1]`.
#[cfg(test)]
pub(crate) fn one_segment(name: &str, t1: f64, lower: Vec<Vec<f64>>, upper: Vec<Vec<f64>>) -> Tube {
    let seg = crate::tube::Segment::new(0.0, t1, lower, upper).unwrap();
    Tube::new(name, vec![seg]).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::tube::Segment;

    fn band_tube(lo: f64, hi: f64) -> Tube {
        one_segment("a", 1.0, vec![vec![lo]], vec![vec![hi]])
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
    fn fast_and_reference_evaluation_agree_and_match_the_closed_form() {
        let tube = band_tube(-1.0, 3.0);
        let c = TubeController::new(&tube, 1.5, None);
        for i in 0..2000 {
            let t = (i / 4) as f64 * 0.0005;
            let e_want = -0.999 + 1.998 * ((i * 7919) % 2000) as f64 / 2000.0;
            let x = c.state_from_errors(t, &[e_want, 0.0, 0.0]);
            let plain = c.evaluate(t, &x).unwrap();
            let fast = c.law(&c.bands_at(c.segment_at(t, 0), t), &x).unwrap();
            // the reference formula ε = ln(1 + e) − ln(1 − e) (both
            // arguments exact for |e| ≥ 1/2, where ε is ill-conditioned),
            // and u = stt_input (the ln_1p form)
            for ev in [plain, fast] {
                let e = ev.e[0];
                assert!((e - e_want).abs() < 1e-12, "{e} vs {e_want}");
                let reference = (1.0 + e).ln() - (1.0 - e).ln();
                let d = (ev.eps[0] - reference).abs();
                assert!(d <= 1e-14, "e = {e}: eps {} vs {reference}", ev.eps[0]);
                let u = stt_input(1.5, e, ev.width[0]).unwrap();
                assert!((ev.u[0] - u).abs() <= 1e-12 * (1.0 + u.abs()), "e = {e}");
                let st = stt_stiffness(1.5, e, ev.width[0]);
                assert!((ev.stiffness[0] - st).abs() <= 1e-12 * st, "e = {e}");
            }
            assert!((plain.u[0] - fast.u[0]).abs() <= 1e-12 * (1.0 + plain.u[0].abs()));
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
            let b = ctl.bands_at(ctl.segment_at(t, 0), t);
            let (c, r) = (b.c, b.r);
            for k in 0..2 {
                assert!((c[k] - 0.5 * (lo[k] + hi[k])).abs() < 1e-12, "t {t} k {k}");
                assert!((r[k] - 0.5 * (hi[k] - lo[k])).abs() < 1e-12, "t {t} k {k}");
            }
            let x = State::new(0.3 * lo[0] + 0.7 * hi[0], 0.5 * (lo[1] + hi[1]) + 0.01, 0.0);
            let ev = ctl.law(&b, &x).unwrap();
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
        let tube = one_segment(
            "r",
            1.0,
            vec![vec![0.0], vec![0.0]],
            vec![vec![1.0], vec![1.0]],
        );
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
