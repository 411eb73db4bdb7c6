//! Closed-loop simulation: RK4 substeps, optional zero-order hold and input
//! saturation, disturbance from an adversary (docs/design.md §3.4).
//!
//! ## Loop
//! - **continuous evaluation** (`sample_period = None`): the law is part of
//!   the vector field and is evaluated at every RK4 stage;
//! - **sampled** (`sample_period = Some(h)`): the law is evaluated at
//!   `t = k·h` and held until the next sample; substeps end on sample times.
//!
//! In both cases `|u_k|` is clipped to `input_bound` when one is given — the
//! *plant's* input saturates; the law itself is never clipped. The
//! [`Disturbance`] is asked for `w` at the start of each substep (given the
//! normalised errors there, so feedback adversaries such as push-out work) and
//! held over the substep; substeps end on the times it declares as switches,
//! on tube breakpoints and on sample times, so no substep straddles a jump.
//!
//! A case **fails** when `|e| ≥ 1` in some component at the end of a substep
//! (or at a sample, or, with continuous evaluation, at an RK4 stage).
//!
//! ## Why integration error is not reported as a controller failure
//! Near the centre of a tube of width `w` the law acts like a linear feedback
//! of rate `λ₀ = 16 κ g / w²` (g the largest input gain); closer to a wall the
//! rate grows like `16 κ g (1 + e ε) / (w² (1 − e²)²)` ([`super::stt_stiffness`]).
//! An explicit method on such a stiff loop would oscillate and "leave" the tube
//! numerically although the exact solution does not. Three measures prevent
//! that:
//! 1. with continuous evaluation each substep is at most `stiffness / λ(x)`
//!    with `λ(x)` the local rate at the current state (saturated components
//!    add no stiffness), so RK4 (stable for `|λh| ≤ 2.78`) stays in its stable,
//!    contracting region even next to a wall;
//! 2. the base step ([`SimSettings::choose`]) is `min(stiffness/λ₀, sample
//!    period)`, and each substep is at most a sixteenth of the tube segment
//!    it is in (the **local rule**; substeps also end on segment
//!    boundaries), so the tube's own motion (degree ≤ a few per segment) is
//!    resolved — and a very short segment (10⁻¹² s) costs its own sixteen
//!    substeps, not a tiny step over the whole horizon;
//! 3. a substep that ends outside the tube (or whose stage leaves it) is
//!    **retried with half the step** down to `min_step`; only a substep that
//!    leaves at the smallest step is a violation. A true exit (saturation,
//!    a too-long hold) survives halving, a numerical one does not — and the
//!    reported time is located to within `min_step`.
//!
//! The tests below compare runs at the default step with runs at half of it
//! (margins agree to ~1e-6) and start just inside corners, where the input is
//! ~1e10, without a false violation.
//!
//! ## Cost
//! With continuous evaluation a substep evaluates the law four times (the
//! first stage is the previous substep's end) and the bands twice (`t + h/2`
//! is shared by two stages, `t + h` by the last stage and the end check);
//! both use the fast forms of [`super::fast`]. [`super::simulate_reference`] runs
//! the same stepping with the scalar reference law, as the baseline of
//! `examples/falsify_bench.rs` and the oracle of the tests.
//!
//! ## One stepping, one or many runs
//! The rules above live in one place, [`super::run::Run`]: a run as a state machine
//! that hands out one RK4 attempt at a time and takes its outcome. The
//! attempt's arithmetic is [`super::lanes`]' kernel, for one run
//! ([`super::simulate`]) or for several runs side by side in SIMD lanes
//! ([`super::lanes::simulate_lanes`], what campaigns use); a run gives the
//! same bits either way.

use super::dynamics::Plant;
use super::{State, TubeController, MAX_STATE_DIM};
use crate::tube::Tube;

/// The adversary's side of the loop.
pub trait Disturbance {
    /// `w` over the substep starting at `t`, given the normalised errors at
    /// `t`. Must satisfy `|w|_∞ ≤ w̄` for the agent's bound.
    fn at(&mut self, t: f64, e: &[f64; MAX_STATE_DIM]) -> State;
    /// The first time strictly after `t` at which `w` may jump (`+∞` if never).
    fn next_switch(&self, t: f64) -> f64;
    /// Whether the run should end now, unfinished (a campaign's time limit;
    /// asked every [`INTERRUPT_EVERY`] substeps). Never, by default.
    fn interrupted(&self) -> bool {
        false
    }
    /// The span the disturbance is held on now, if it keeps one: over it,
    /// [`Disturbance::at`] answers [`HeldSpan::value`] and changes nothing,
    /// and [`Disturbance::next_switch`] answers [`HeldSpan::next`]. The
    /// stepping in lanes ([`super::run::LaneRuns`]) steps a run there
    /// without asking; `None` (the default) has every substep ask.
    fn held_span(&self) -> Option<HeldSpan> {
        None
    }
}

impl<D: Disturbance + ?Sized> Disturbance for &mut D {
    fn at(&mut self, t: f64, e: &[f64; MAX_STATE_DIM]) -> State {
        (**self).at(t, e)
    }
    fn next_switch(&self, t: f64) -> f64 {
        (**self).next_switch(t)
    }
    fn interrupted(&self) -> bool {
        (**self).interrupted()
    }
    fn held_span(&self) -> Option<HeldSpan> {
        (**self).held_span()
    }
}

/// Times `lo ≤ t < hi` over which a disturbance is held
/// ([`Disturbance::held_span`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldSpan {
    /// Start (inclusive).
    pub lo: f64,
    /// End (exclusive).
    pub hi: f64,
    /// The value, unless `push_out`.
    pub w: State,
    /// `Some((w̄, n))`: the value is [`push_out`]`(w̄, n, e)`.
    pub push_out: Option<(f64, usize)>,
    /// `next_switch` there.
    pub next: f64,
    /// The spans that follow it, when they are periods of one chatter piece
    /// ([`HeldSpan::following`]).
    pub periods: Option<Periods>,
}

/// The periods of a chatter piece, as a held span's continuation: the
/// span of period `j` is `[max(piece.0, start + j·period), min(piece.1,
/// start + (j+1)·period))` (the sums as written, `j` exact in `f64`), its
/// value `w[j mod 2]`, and its next switch its end. The disturbance
/// promises that it answers so at every time of each such span up to
/// period `last` (not every program can: the sums of a tiny period round).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periods {
    /// The piece's start (period 0 starts there).
    pub start: f64,
    /// The chatter period.
    pub period: f64,
    /// The piece's span `[start, end)`.
    pub piece: (f64, f64),
    /// The value on even and odd periods.
    pub w: [State; 2],
    /// The period of the span this continues.
    pub j: u64,
    /// The last period the continuation may reach.
    pub last: u64,
}

impl HeldSpan {
    /// The span of the next period of the same chatter piece, if the
    /// disturbance answers so there ([`Periods`]); `None` if the span is
    /// not a chatter period or the piece ends with it.
    #[inline(always)]
    pub fn following(&self) -> Option<HeldSpan> {
        let p = self.periods?;
        let j = p.j + 1;
        if j > p.last {
            return None;
        }
        let lo = p.piece.0.max(p.start + j as f64 * p.period);
        let hi = p.piece.1.min(p.start + (j + 1) as f64 * p.period);
        Some(HeldSpan {
            lo,
            hi,
            w: p.w[(j % 2) as usize],
            push_out: None,
            next: hi,
            periods: Some(Periods { j, ..p }),
        })
    }

    /// `w` given the normalised errors `e`.
    #[inline(always)]
    pub fn value(&self, e: &[f64; MAX_STATE_DIM]) -> State {
        match self.push_out {
            Some((wbar, n)) => push_out(wbar, n, e),
            None => self.w,
        }
    }
}

/// `w_k = w̄·sign(e_k)` on the first `n` components (`+w̄` at 0, `−w̄` at
/// NaN), 0 on the others: the push-out adversary.
#[inline(always)]
pub fn push_out(wbar: f64, n: usize, e: &[f64; MAX_STATE_DIM]) -> State {
    let mut w = State::zeros();
    for k in 0..n {
        w[k] = if e[k] >= 0.0 { wbar } else { -wbar };
    }
    w
}

/// How often (in substeps) a run asks [`Disturbance::interrupted`].
pub const INTERRUPT_EVERY: u64 = 4096;

/// No disturbance.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoDisturbance;

impl Disturbance for NoDisturbance {
    fn at(&mut self, _t: f64, _e: &[f64; MAX_STATE_DIM]) -> State {
        State::zeros()
    }
    fn next_switch(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
}

/// A constant disturbance.
#[derive(Debug, Clone, Copy)]
pub struct ConstantDisturbance(pub State);

impl Disturbance for ConstantDisturbance {
    fn at(&mut self, _t: f64, _e: &[f64; MAX_STATE_DIM]) -> State {
        self.0
    }
    fn next_switch(&self, _t: f64) -> f64 {
        f64::INFINITY
    }
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Largest substep (s).
    pub step: f64,
    /// Continuous evaluation: each substep is at most `stiffness / λ(x)`.
    pub stiffness: f64,
    /// Smallest substep the halving retry goes down to (s).
    pub min_step: f64,
    /// Zero-order-hold period (s); `None` = continuous evaluation.
    pub sample_period: Option<f64>,
    /// Plant input saturation `|u_k| ≤ ū`; `None` = unbounded.
    pub input_bound: Option<f64>,
    /// Substep budget; a run that needs more ends as *stalled* (neither a
    /// pass nor a violation).
    pub max_substeps: u64,
    /// Reporting only: [`SimResult::max_abs_e_settled`] looks at `t ≥` this
    /// (s), after the start transient. The default is `1000/λ₀` (at most a
    /// tenth of the horizon): even from
    /// `e = 1 − 10⁻⁷`, `ε` decays at least like `e^{−λ₀' t}` (`λ₀'` with the
    /// smallest gain), so by then the start's closeness to a wall is gone and
    /// what remains is the disturbance's and the tube motion's effect.
    pub settle_time: f64,
}

/// The largest substep budget [`SimSettings::choose`] gives a run (a run
/// that would need more is reported as stalled, not run for hours).
pub const MAX_SUBSTEPS: u64 = 1_000_000_000;

/// How far a failing substep is halved, relative to its first attempt.
pub const HALVING_DEPTH: f64 = 1.0 / (1u64 << 40) as f64;

/// Default `stiffness` (RK4 is stable up to `|λh| ≈ 2.78`).
pub const DEFAULT_STIFFNESS: f64 = 1.0;

impl SimSettings {
    /// The default settings for a controller and plant (see the module docs):
    /// `step = min(stiffness/λ₀, sample period)` with
    /// `λ₀ = 16 κ g_max / w_min²`, `w_min` the smallest band width (sampled);
    /// each substep is further limited to a sixteenth of the segment it is
    /// in (the local rule, applied by [`super::simulate`]), and the substep budget
    /// is [`substep_budget`].
    pub fn choose(
        ctrl: &TubeController,
        plant: &Plant,
        sample_period: Option<f64>,
        input_bound: Option<f64>,
    ) -> SimSettings {
        let w_min = min_width(ctrl);
        let lambda0 = 16.0 * ctrl.kappa() * plant.input_gain_bound() / (w_min * w_min)
            + plant.drift_stiffness(0.0);
        let mut step = DEFAULT_STIFFNESS / lambda0;
        if let Some(h) = sample_period {
            step = step.min(h);
        }
        let horizon = ctrl.tube().horizon();
        SimSettings {
            step,
            stiffness: DEFAULT_STIFFNESS,
            min_step: 1e-18,
            sample_period,
            input_bound,
            max_substeps: substep_budget(ctrl.tube(), step),
            settle_time: (1000.0 / lambda0).min(0.1 * horizon),
        }
    }
}

/// Substeps per segment at least: a substep is at most `1/16` of the
/// segment it is in, so the tube's own motion (degree ≤ a few per segment)
/// is resolved.
pub const SEGMENT_SUBSTEPS: f64 = 16.0;

/// The substep budget of a run with largest substep `step`: 64 times the
/// nominal count `Σ_segments ⌈len / min(step, len/16)⌉` (stiffness and
/// halving may shorten substeps), plus 10⁶, at most [`MAX_SUBSTEPS`]. A
/// segment counts 16 substeps however short it is, so a plan with a
/// 10⁻¹² s segment needs no more budget than one without.
pub fn substep_budget(tube: &Tube, step: f64) -> u64 {
    let nominal: f64 = tube
        .segments()
        .iter()
        .map(|s| {
            let len = s.t1() - s.t0();
            (len / step.min(len / SEGMENT_SUBSTEPS)).ceil()
        })
        .sum();
    let budget = 64.0 * nominal + 1_000_000.0;
    if budget >= MAX_SUBSTEPS as f64 || budget.is_nan() {
        MAX_SUBSTEPS
    } else {
        budget as u64
    }
}

/// The smallest band width of the controller's bands, sampled at 33 points
/// per segment (untrusted; it only picks a step).
pub fn min_width(ctrl: &TubeController) -> f64 {
    let mut w = f64::INFINITY;
    let mut lo = [0.0; MAX_STATE_DIM];
    let mut hi = [0.0; MAX_STATE_DIM];
    for s in ctrl.tube().segments() {
        for i in 0..=32 {
            let t = s.t0() + (s.t1() - s.t0()) * (i as f64 / 32.0);
            ctrl.bands(t, &mut lo, &mut hi);
            for k in 0..ctrl.state_dim() {
                w = w.min(hi[k] - lo[k]);
            }
        }
    }
    w
}

/// The state left its tube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// When (end of the failing substep, or the sample / stage time).
    pub t: f64,
    /// Which component.
    pub dim: usize,
    /// Its normalised error (`|e| ≥ 1`, or not finite).
    pub e: f64,
}

/// The outcome of one simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// Accepted RK4 substeps (rejected halving attempts not counted).
    pub substeps: u64,
    /// RK4 steps computed, including rejected attempts.
    pub rk4_steps: u64,
    /// Largest `|e|` over all substep ends before any violation.
    pub max_abs_e: f64,
    /// When it occurred.
    pub t_max_abs_e: f64,
    /// Largest `|e|` over substep ends at `t ≥ settle_time` (0 if none).
    pub max_abs_e_settled: f64,
    /// When it occurred.
    pub t_max_abs_e_settled: f64,
    /// The first violation, if any.
    pub violation: Option<Violation>,
    /// The substep budget ran out before the horizon (inconclusive).
    pub stalled: bool,
    /// The run was ended unfinished ([`Disturbance::interrupted`]): it
    /// decides nothing and is not a case that ran.
    pub interrupted: bool,
    /// Time reached.
    pub t_end: f64,
    /// State reached.
    pub state: State,
}

impl SimResult {
    /// `1 − max |e|`; for a violation `1 − |e|` at the violation (`≤ 0`;
    /// `−f64::MAX` when `e` is not finite).
    pub fn margin(&self) -> f64 {
        let m = match &self.violation {
            Some(v) => 1.0 - v.e.abs(),
            None => 1.0 - self.max_abs_e,
        };
        if m.is_finite() {
            m
        } else {
            -f64::MAX
        }
    }

    /// Time of [`SimResult::margin`].
    pub fn margin_time(&self) -> f64 {
        self.violation.map_or(self.t_max_abs_e, |v| v.t)
    }

    /// `1 − max |e|` over `t ≥ settle_time` ([`SimResult::margin`] for a
    /// violation).
    pub fn settled_margin(&self) -> f64 {
        match self.violation {
            Some(_) => self.margin(),
            None => 1.0 - self.max_abs_e_settled,
        }
    }

    /// Time of [`SimResult::settled_margin`].
    pub fn settled_margin_time(&self) -> f64 {
        self.violation.map_or(self.t_max_abs_e_settled, |v| v.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{one_segment, simulate, simulate_reference, Band};
    use crate::tube::{Segment, Tube};

    /// A 1-D tube moving from [0, 0.4] to [2, 2.4] over [0, 10] (cubic).
    fn moving_tube() -> Tube {
        one_segment(
            "a",
            10.0,
            vec![vec![0.0, 0.0, 2.0, 2.0]],
            vec![vec![0.4, 0.4, 2.4, 2.4]],
        )
    }

    fn si(g: f64) -> Plant {
        Plant::SingleIntegrator {
            gains: State::new(g, 0.0, 0.0),
        }
    }

    #[test]
    fn continuous_loop_stays_inside_against_a_constant_push() {
        let tube = moving_tube();
        let c = TubeController::new(&tube, 1.0, None);
        let p = si(0.8);
        let s = SimSettings::choose(&c, &p, None, None);
        let x0 = c.state_from_errors(0.0, &[0.9]);
        let r = simulate(
            &c,
            &p,
            x0,
            &mut ConstantDisturbance(State::new(0.05, 0.0, 0.0)),
            &s,
        );
        assert_eq!(r.violation, None);
        assert!(!r.stalled);
        assert_eq!(r.t_end, 10.0);
        assert!(
            (r.max_abs_e - 0.9).abs() < 1e-12,
            "the start is the worst point: {}",
            r.max_abs_e
        );
        // The end state sits near the centre, pushed slightly outward.
        let (e, _) = c.errors(10.0, &r.state).unwrap();
        assert!(e[0] > 0.0 && e[0] < 0.05, "{}", e[0]);
    }

    #[test]
    fn halving_the_default_step_does_not_change_the_result() {
        let tube = moving_tube();
        let c = TubeController::new(&tube, 1.0, None);
        for (g, e0, w) in [(0.8, 0.5, 0.05), (1.2, -0.99, -0.05), (1.0, 0.0, 0.02)] {
            let p = si(g);
            let s = SimSettings::choose(&c, &p, None, None);
            let half = SimSettings {
                step: 0.5 * s.step,
                stiffness: 0.5 * s.stiffness,
                ..s
            };
            let x0 = c.state_from_errors(0.0, &[e0]);
            let d = State::new(w, 0.0, 0.0);
            let a = simulate(&c, &p, x0, &mut ConstantDisturbance(d), &s);
            let b = simulate(&c, &p, x0, &mut ConstantDisturbance(d), &half);
            assert_eq!((a.violation, b.violation), (None, None));
            assert!(b.substeps > a.substeps);
            assert!(
                (a.state[0] - b.state[0]).abs() < 1e-6,
                "{} vs {}",
                a.state[0],
                b.state[0]
            );
            assert!((a.max_abs_e - b.max_abs_e).abs() < 1e-6);
        }
    }

    #[test]
    fn starting_just_inside_a_corner_is_not_a_false_violation() {
        let tube = one_segment(
            "b",
            5.0,
            vec![vec![0.0, 1.0], vec![0.0, 0.0]],
            vec![vec![0.4, 1.4], vec![0.3, 0.3]],
        );
        let c = TubeController::new(&tube, 1.0, None);
        let p = Plant::SingleIntegrator {
            gains: State::new(1.2, 0.8, 0.0),
        };
        let s = SimSettings::choose(&c, &p, None, None);
        for delta in [1e-3, 1e-6, 1e-7] {
            let x0 = c.state_from_errors(0.0, &[1.0 - delta, -(1.0 - delta)]);
            let w = State::new(0.05, -0.05, 0.0);
            let r = simulate(&c, &p, x0, &mut ConstantDisturbance(w), &s);
            assert_eq!(r.violation, None, "delta {delta}");
            assert!(!r.stalled);
        }
    }

    #[test]
    fn too_long_a_hold_leaves_the_tube_and_halving_keeps_the_violation() {
        let tube = moving_tube();
        let c = TubeController::new(&tube, 1.0, None);
        let p = si(1.0);
        // Hint: h < w²/(8 g κ) = 0.02; take 10 times that.
        let s = SimSettings::choose(&c, &p, Some(0.2), None);
        let x0 = c.state_from_errors(0.0, &[0.1]);
        let a = simulate(&c, &p, x0, &mut NoDisturbance, &s);
        let v = a.violation.expect("an unstable hold must leave the tube");
        let b = simulate(
            &c,
            &p,
            x0,
            &mut NoDisturbance,
            &SimSettings {
                step: 0.5 * s.step,
                ..s
            },
        );
        let vb = b.violation.expect("still leaves at half the step");
        assert!((v.t - vb.t).abs() < 1e-9, "{} vs {}", v.t, vb.t);
        assert!(a.margin() <= 0.0);
    }

    #[test]
    fn saturation_below_the_wall_speed_leaves_the_tube() {
        let tube = moving_tube();
        let c = TubeController::new(&tube, 1.0, None);
        let p = si(1.0);
        // The tube moves at up to 0.3 m/s; the input may only reach 0.1.
        let s = SimSettings::choose(&c, &p, None, Some(0.1));
        let r = simulate(
            &c,
            &p,
            c.state_from_errors(0.0, &[0.0]),
            &mut NoDisturbance,
            &s,
        );
        let v = r.violation.expect("saturated input cannot keep up");
        assert_eq!(v.dim, 0);
        assert!(v.e <= -1.0 && v.t > 0.0 && v.t < 10.0);
        // Unsaturated, the same run stays inside.
        let ok = simulate(
            &c,
            &p,
            c.state_from_errors(0.0, &[0.0]),
            &mut NoDisturbance,
            &SimSettings {
                input_bound: None,
                ..s
            },
        );
        assert_eq!(ok.violation, None);
    }

    /// A 1-D tube moving over [0, 5] and resting over [5, 10]; with
    /// `tiny`, the rest starts with a 10⁻¹² s segment.
    fn resting_tube(tiny: bool) -> Tube {
        let rest = |t0: f64, t1: f64| Segment::new(t0, t1, vec![vec![1.0]], vec![vec![1.4]]);
        let mut segs =
            vec![Segment::new(0.0, 5.0, vec![vec![0.0, 1.0]], vec![vec![0.4, 1.4]]).unwrap()];
        if tiny {
            segs.push(rest(5.0, 5.0 + 1e-12).unwrap());
            segs.push(rest(5.0 + 1e-12, 10.0).unwrap());
        } else {
            segs.push(rest(5.0, 10.0).unwrap());
        }
        Tube::new("a", segs).unwrap()
    }

    #[test]
    fn a_picosecond_segment_costs_a_handful_of_substeps() {
        // Issue 12: the step was min(…, shortest segment / 16) for the whole
        // run, so one 1e-12 s segment made 1e14 substeps (stalled at the
        // budget after hours). Now only the substeps inside it are short.
        let (whole, tiny) = (resting_tube(false), resting_tube(true));
        for hold in [None, Some(1e-3)] {
            let (cw, ct) = (
                TubeController::new(&whole, 1.0, None),
                TubeController::new(&tiny, 1.0, None),
            );
            let p = si(1.0);
            let (sw, st) = (
                SimSettings::choose(&cw, &p, hold, None),
                SimSettings::choose(&ct, &p, hold, None),
            );
            assert_eq!(
                sw.step, st.step,
                "the short segment does not shrink the step"
            );
            assert!(st.max_substeps <= sw.max_substeps + 64 * 17, "{st:?}");
            let x0 = cw.state_from_errors(0.0, &[0.5]);
            let d = State::new(0.03, 0.0, 0.0);
            let a = simulate(&cw, &p, x0, &mut ConstantDisturbance(d), &sw);
            // The same budget as the run without the short segment.
            let b = simulate(&ct, &p, x0, &mut ConstantDisturbance(d), &st);
            assert!(!a.stalled && !b.stalled, "hold {hold:?}");
            assert_eq!((a.violation, b.violation), (None, None));
            assert_eq!((a.t_end, b.t_end), (10.0, 10.0));
            // Sixteen substeps in the short segment, and at most a couple
            // more for landing on its two ends.
            assert!(
                b.substeps <= a.substeps + 16 + 2 && b.substeps >= a.substeps + 16,
                "hold {hold:?}: {} vs {} substeps",
                b.substeps,
                a.substeps
            );
            assert!((a.state[0] - b.state[0]).abs() < 1e-9);
        }
    }

    #[test]
    fn fast_and_reference_evaluation_give_the_same_runs() {
        let tube = moving_tube();
        let c = TubeController::new(&tube, 1.0, None);
        for (g, e0, w, hold) in [
            (0.8, 0.5, 0.05, None),
            (1.2, -0.99, -0.05, None),
            (1.0, 1.0 - 1e-7, 0.04, None),
            (1.0, 0.3, 0.05, Some(0.01)),
        ] {
            let p = si(g);
            let s = SimSettings::choose(&c, &p, hold, None);
            let x0 = c.state_from_errors(0.0, &[e0]);
            let d = State::new(w, 0.0, 0.0);
            let a = simulate(&c, &p, x0, &mut ConstantDisturbance(d), &s);
            let b = simulate_reference(&c, &p, x0, &mut ConstantDisturbance(d), &s);
            assert_eq!((a.violation, b.violation), (None, None));
            let close = |u: f64, v: f64| (u - v).abs() <= 1e-9 * (1.0 + v.abs());
            assert!(
                close(a.state[0], b.state[0]),
                "{} vs {}",
                a.state[0],
                b.state[0]
            );
            assert!(close(a.max_abs_e, b.max_abs_e));
            assert!(a.substeps.abs_diff(b.substeps) <= a.substeps / 1000 + 2);
        }
    }

    #[test]
    fn omni_heading_stays_in_its_band() {
        let tube = one_segment(
            "r",
            20.0,
            vec![vec![0.0, 1.0], vec![0.0, 1.0]],
            vec![vec![0.4, 1.4], vec![0.4, 1.4]],
        );
        let c = TubeController::new(&tube, 1.0, Some(Band { lo: -0.5, hi: 0.5 }));
        let p = Plant::Omni;
        let s = SimSettings::choose(&c, &p, None, None);
        let x0 = c.state_from_errors(0.0, &[0.9, -0.9, 0.95]);
        let r = simulate(
            &c,
            &p,
            x0,
            &mut ConstantDisturbance(State::new(0.05, 0.05, -0.05)),
            &s,
        );
        assert_eq!(r.violation, None);
        assert!(r.state[2].abs() < 0.5);
    }
}
