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
//! both use the fast forms of [`super::fast`]. [`simulate_reference`] runs
//! the same stepping with the scalar reference law, as the baseline of
//! `examples/falsify_bench.rs` and the oracle of the tests.
//!
//! ## One stepping, one or many runs
//! The rules above live in one place, [`Run`]: a run as a state machine
//! that hands out one RK4 attempt at a time and takes its outcome. The
//! attempt's arithmetic is [`super::lanes`]' kernel, for one run
//! ([`super::simulate`]) or for several runs side by side in SIMD lanes
//! ([`super::lanes::simulate_lanes`], what campaigns use); a run gives the
//! same bits either way.

use super::dynamics::Plant;
use super::fast::{BandLanes, Lanes3};
use super::{Bands, ControlEval, State, TubeController, TubeExit, MAX_STATE_DIM};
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

#[inline]
fn saturate(mut u: State, n: usize, bound: Option<f64>) -> State {
    if let Some(b) = bound {
        for k in 0..n {
            u[k] = u[k].clamp(-b, b);
        }
    }
    u
}

/// The local rate of the loop at a controller evaluation (see module docs).
#[inline]
fn local_stiffness(ev: &ControlEval, n: usize, g: f64, plant: &Plant, bound: Option<f64>) -> f64 {
    let mut lam = 0.0f64;
    let mut umax = 0.0f64;
    for k in 0..n {
        let saturated = bound.is_some_and(|b| ev.u[k].abs() >= b);
        // `lam` and `umax` stay non-NaN: `x > NaN` is false.
        if !saturated && g * ev.stiffness[k] > lam {
            lam = g * ev.stiffness[k];
        }
        let uk = bound.map_or(ev.u[k].abs(), |b| ev.u[k].abs().min(b));
        if uk > umax {
            umax = uk;
        }
    }
    lam + plant.drift_stiffness(umax)
}

/// [`super::simulate`] with the law evaluated by the scalar reference formulas
/// ([`TubeController::law_reference`]: divisions and libm's `ln` at every
/// stage, the scheme before issue 15) instead of the fast ones
/// ([`super::fast`]). Same stepping. Used as the baseline of
/// `falsify_bench` and as the oracle of the tests; campaigns use
/// [`super::simulate`].
pub fn simulate_reference<D: Disturbance>(
    ctrl: &TubeController,
    plant: &Plant,
    x0: State,
    dist: &mut D,
    s: &SimSettings,
) -> SimResult {
    let mut run = Run::new(ctrl, plant.clone(), x0, dist, s, false);
    let mut a = StepLanes::<1>::default();
    while run.next_attempt(&mut a, 0) {
        let r = reference_step(&run, &a);
        run.conclude(r);
    }
    run.finish()
}

/// The inputs of one RK4 attempt in `M` lanes (structure of arrays);
/// written by [`Run::next_attempt`], computed by the kernel of
/// [`super::lanes`].
#[derive(Debug, Clone, Copy)]
pub struct StepLanes<const M: usize> {
    /// State at the start of the substep.
    pub x: Lanes3<M>,
    /// First stage `ẋ(t, x)`.
    pub k1: Lanes3<M>,
    /// Disturbance over the substep.
    pub w: Lanes3<M>,
    /// Held input (sampled runs).
    pub held: Lanes3<M>,
    /// Bands at `t + h/2` (continuous runs).
    pub mid: BandLanes<M>,
    /// Bands at `t + h`.
    pub end: BandLanes<M>,
    /// Step `h`.
    pub h: [f64; M],
    /// `t + h/2`.
    pub t_mid: [f64; M],
    /// `t + h`.
    pub t_new: [f64; M],
    /// Controller gain κ.
    pub kappa: [f64; M],
    /// Input bound (`+∞` when unbounded).
    pub bound: [f64; M],
    /// Controlled components.
    pub n: [usize; M],
}

impl<const M: usize> Default for StepLanes<M> {
    /// The zero state at the centre of unit bands (for idle lanes).
    fn default() -> StepLanes<M> {
        let z = [[0.0; M]; MAX_STATE_DIM];
        StepLanes {
            x: z,
            k1: z,
            w: z,
            held: z,
            mid: BandLanes::default(),
            end: BandLanes::default(),
            h: [0.0; M],
            t_mid: [0.0; M],
            t_new: [0.0; M],
            kappa: [1.0; M],
            bound: [f64::INFINITY; M],
            n: [0; M],
        }
    }
}

/// What a run's attempt hands the kernel and gets back: the end state and
/// the law there, or where and how the state left its tube.
pub(crate) type StepResult = Result<(State, ControlEval), (f64, TubeExit)>;

/// One simulation as a state machine, advanced one RK4 attempt at a time,
/// so that the arithmetic of an attempt (the stages, the law) can be done
/// for several runs at once ([`super::lanes`]) while each run keeps its own
/// time, step, segment, disturbance and halving (the rules of the module
/// docs). [`Run::next_attempt`] writes the next attempt into a lane of a
/// [`StepLanes`]; [`Run::conclude`] takes its outcome.
pub(crate) struct Run<'c, D> {
    ctrl: &'c TubeController<'c>,
    plant: Plant,
    dist: D,
    s: &'c SimSettings,
    n: usize,
    horizon: f64,
    sampled: bool,
    g: f64,
    res: SimResult,
    /// Ended: failed, reached the horizon, stalled or interrupted.
    over: bool,
    t: f64,
    x: State,
    seg: usize,
    /// The controller at the current state: with continuous evaluation it
    /// is also the first RK4 stage of the next substep.
    now: ControlEval,
    held: State,
    sample_k: u64,
    next_sample: f64,
    /// A substep has begun and not yet been accepted or failed.
    in_substep: bool,
    /// The disturbance, held over the substep.
    w: State,
    k1: State,
    h: f64,
    floor: f64,
    t_event: f64,
    last_fail: Option<(f64, TubeExit)>,
    /// The attempt in progress: its end and length.
    t_new: f64,
    h_eff: f64,
}

impl<'c, D: Disturbance> Run<'c, D> {
    /// A run from `x0` at `t = 0`; the law there by the fast scheme, or by
    /// the reference one when `fast` is false.
    pub(crate) fn new(
        ctrl: &'c TubeController<'c>,
        plant: Plant,
        x0: State,
        dist: D,
        s: &'c SimSettings,
        fast: bool,
    ) -> Run<'c, D> {
        let horizon = ctrl.tube().horizon();
        let g = plant.input_gain_bound();
        let seg = ctrl.segment_at(0.0, 0);
        let b = ctrl.bands_at(seg, 0.0);
        let start = if fast {
            ctrl.law(&b, &x0)
        } else {
            ctrl.law_reference(&b, &x0)
        };
        let mut run = Run {
            ctrl,
            plant,
            dist,
            s,
            n: ctrl.state_dim(),
            horizon,
            sampled: s.sample_period.is_some(),
            g,
            res: SimResult {
                substeps: 0,
                rk4_steps: 0,
                max_abs_e: 0.0,
                t_max_abs_e: 0.0,
                max_abs_e_settled: 0.0,
                t_max_abs_e_settled: s.settle_time.min(horizon),
                violation: None,
                stalled: false,
                interrupted: false,
                t_end: 0.0,
                state: x0,
            },
            over: false,
            t: 0.0,
            x: x0,
            seg,
            now: ControlEval::default(),
            held: State::zeros(),
            sample_k: 0,
            next_sample: 0.0,
            in_substep: false,
            w: State::zeros(),
            k1: State::zeros(),
            h: 0.0,
            floor: 0.0,
            t_event: 0.0,
            last_fail: None,
            t_new: 0.0,
            h_eff: 0.0,
        };
        match start {
            Ok(ev) => {
                run.now = ev;
                run.res.max_abs_e = ev.max_abs_e;
                if s.settle_time <= 0.0 {
                    run.res.max_abs_e_settled = ev.max_abs_e;
                }
            }
            Err(exit) => run.fail(0.0, exit),
        }
        run
    }

    /// The run is sampled (zero-order hold): the kernel holds the input.
    pub(crate) fn sampled(&self) -> bool {
        self.sampled
    }

    /// The plant of this run.
    pub(crate) fn plant(&self) -> &Plant {
        &self.plant
    }

    fn fail(&mut self, t: f64, exit: TubeExit) {
        self.res.violation = Some(Violation {
            t,
            dim: exit.dim,
            e: exit.e,
        });
        self.res.t_end = t;
        self.res.state = self.x;
        self.over = true;
        self.in_substep = false;
    }

    /// Begins the next substep; false when the run is over.
    fn begin(&mut self) -> bool {
        let s = self.s;
        // As the loop's `while t < horizon` (false for NaN).
        let before_horizon = self.t < self.horizon;
        if self.over || !before_horizon {
            self.over = true;
            return false;
        }
        if self.res.rk4_steps >= s.max_substeps {
            self.res.stalled = true;
            self.over = true;
            return false;
        }
        if self.res.rk4_steps % INTERRUPT_EVERY == INTERRUPT_EVERY - 1 && self.dist.interrupted() {
            self.res.interrupted = true;
            self.over = true;
            return false;
        }
        let (t, n) = (self.t, self.n);
        // Zero-order hold: sample at k·h.
        if let Some(hs) = s.sample_period {
            if t >= self.next_sample {
                self.held = saturate(self.now.u, n, s.input_bound);
                while self.next_sample <= t {
                    self.sample_k += 1;
                    self.next_sample = self.sample_k as f64 * hs;
                }
            }
        }
        let w = self.dist.at(t, &self.now.e);
        self.seg = self.ctrl.segment_at(t, self.seg);
        let (seg_start, seg_end) = self.ctrl.segment_span(self.seg);
        let mut t_event = self.horizon.min(self.dist.next_switch(t));
        if seg_end > t {
            t_event = t_event.min(seg_end);
        }
        if self.sampled {
            t_event = t_event.min(self.next_sample);
        }
        // The local rule: at most a sixteenth of the segment we are in.
        let local = s.step.min((seg_end - seg_start) / SEGMENT_SUBSTEPS);
        let (k1, mut h) = if self.sampled {
            (self.plant.rhs(&self.x, &self.held, &w), local)
        } else {
            let lam = local_stiffness(&self.now, n, self.g, &self.plant, s.input_bound);
            let u = saturate(self.now.u, n, s.input_bound);
            // As `local.min(stiffness / lam)`, but the common case is a
            // predicted branch: the next stage times (and their bands) then
            // do not wait for this evaluation's stiffness.
            let hs = if lam * local <= s.stiffness {
                local
            } else {
                local.min(s.stiffness / lam)
            };
            (self.plant.rhs(&self.x, &u, &w), hs)
        };
        // Retries halve down to 2⁻⁴⁰ of this substep's first attempt (and
        // never below `min_step` or the time resolution at `t`): a state
        // resting within rounding distance of a wall that every step would
        // cross is then reported, instead of creeping on in steps too small
        // to move it.
        h = h.max(s.min_step.max(4.0 * ulp(t)));
        self.floor = s.min_step.max(4.0 * ulp(t)).max(h * HALVING_DEPTH);
        self.h = h;
        self.k1 = k1;
        self.t_event = t_event;
        self.last_fail = None;
        self.in_substep = true;
        self.w = w;
        true
    }

    /// Writes the run's next RK4 attempt into lane `j` of `into` (beginning
    /// a substep if none is in progress); false when the run is over.
    #[inline]
    pub(crate) fn next_attempt<const M: usize>(
        &mut self,
        into: &mut StepLanes<M>,
        j: usize,
    ) -> bool {
        if !self.in_substep && !self.begin() {
            return false;
        }
        let t = self.t;
        let t_new = if t + self.h >= self.t_event {
            self.t_event
        } else {
            t + self.h
        };
        let h_eff = t_new - t;
        self.t_new = t_new;
        self.h_eff = h_eff;
        self.res.rk4_steps += 1;
        // The bands of the stage times: t + h/2 (two stages) and t_new
        // (the last stage and the end of the substep).
        let seg_new = self.ctrl.segment_at(t_new, self.seg);
        into.end.set(j, &self.ctrl.bands_at(seg_new, t_new));
        if !self.sampled {
            let t_mid = t + 0.5 * h_eff;
            let mid = self
                .ctrl
                .bands_at(self.ctrl.segment_at(t_mid, self.seg), t_mid);
            into.mid.set(j, &mid);
            into.t_mid[j] = t_mid;
        }
        for k in 0..MAX_STATE_DIM {
            into.x[k][j] = self.x[k];
            into.k1[k][j] = self.k1[k];
            into.w[k][j] = self.w[k];
            into.held[k][j] = self.held[k];
        }
        into.h[j] = h_eff;
        into.t_new[j] = t_new;
        into.kappa[j] = self.ctrl.kappa();
        into.n[j] = self.n;
        into.bound[j] = self.s.input_bound.unwrap_or(f64::INFINITY);
        true
    }

    /// Takes the outcome of the attempt written by [`Run::next_attempt`].
    #[inline]
    pub(crate) fn conclude(&mut self, step: StepResult) {
        match step {
            Ok((xn, _))
                if self
                    .last_fail
                    .is_some_and(|(_, ex)| xn[ex.dim] == self.x[ex.dim]) =>
            {
                // The state sits within rounding of the wall it was
                // crossing: a step short enough to stay inside no longer
                // moves it, while the longer one left. That is the exit.
                let (tv, exit) = self.last_fail.expect("checked by the guard");
                self.fail(tv, exit);
            }
            Ok((xn, ev)) => {
                let t = self.t_new;
                self.t = t;
                self.x = xn;
                self.now = ev;
                self.in_substep = false;
                let res = &mut self.res;
                res.substeps += 1;
                if ev.max_abs_e > res.max_abs_e {
                    res.max_abs_e = ev.max_abs_e;
                    res.t_max_abs_e = t;
                }
                if t >= self.s.settle_time && ev.max_abs_e > res.max_abs_e_settled {
                    res.max_abs_e_settled = ev.max_abs_e;
                    res.t_max_abs_e_settled = t;
                }
            }
            Err((tv, exit)) => {
                if self.h_eff > self.floor {
                    self.last_fail = Some((tv, exit));
                    self.h = 0.5 * self.h_eff;
                } else {
                    self.fail(tv, exit);
                }
            }
        }
    }

    /// The result (the run must be over: [`Run::next_attempt`] said so).
    pub(crate) fn finish(mut self) -> SimResult {
        if self.res.violation.is_none() {
            self.res.t_end = self.t;
            self.res.state = self.x;
        }
        self.res
    }
}

/// The reference kernel ([`simulate_reference`]): one lane, the law by
/// [`TubeController::law_reference`] at every stage and at the end.
fn reference_step<D>(run: &Run<'_, D>, a: &StepLanes<1>) -> StepResult {
    let col = |v: &[[f64; 1]; MAX_STATE_DIM]| State::new(v[0][0], v[1][0], v[2][0]);
    let (x, k1, w, held) = (col(&a.x), col(&a.k1), col(&a.w), col(&a.held));
    let (h, t_new) = (a.h[0], a.t_new[0]);
    let (ctrl, plant) = (run.ctrl, &run.plant);
    let end = a.end.get(0);
    let xn = if run.sampled {
        rk4_held(plant, &x, &k1, h, &w, &held, t_new)
    } else {
        let mid = a.mid.get(0);
        let (n, bound) = (run.n, run.s.input_bound);
        let stage = |b: &Bands, tt: f64, xx: &State| -> Result<State, (f64, TubeExit)> {
            let ev = ctrl.law_reference(b, xx).map_err(|e| (tt, e))?;
            Ok(plant.rhs(xx, &saturate(ev.u, n, bound), &w))
        };
        let half = 0.5 * h;
        let t_mid = a.t_mid[0];
        stage(&mid, t_mid, &(x + k1 * half)).and_then(|k2| {
            let k3 = stage(&mid, t_mid, &(x + k2 * half))?;
            let k4 = stage(&end, t_new, &(x + k3 * h))?;
            finite(x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), t_new)
        })
    }?;
    let ev = ctrl.law_reference(&end, &xn).map_err(|ex| (t_new, ex))?;
    Ok((xn, ev))
}

/// `Err` at `t_new` naming the first non-finite component of `xn`.
#[inline(always)]
fn finite(xn: State, t_new: f64) -> Result<State, (f64, TubeExit)> {
    for k in 0..MAX_STATE_DIM {
        if !xn[k].is_finite() {
            return Err((
                t_new,
                TubeExit {
                    dim: k,
                    e: f64::NAN,
                },
            ));
        }
    }
    Ok(xn)
}

/// One RK4 step of length `h` with the input held (sampled loop).
#[inline(always)]
fn rk4_held(
    plant: &Plant,
    x: &State,
    k1: &State,
    h: f64,
    w: &State,
    held: &State,
    t_new: f64,
) -> Result<State, (f64, TubeExit)> {
    let half = 0.5 * h;
    let k2 = plant.rhs(&(x + k1 * half), held, w);
    let k3 = plant.rhs(&(x + k2 * half), held, w);
    let k4 = plant.rhs(&(x + k3 * h), held, w);
    finite(x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0), t_new)
}

/// Distance from `t` to the next larger `f64` (for `t ≥ 0`).
fn ulp(t: f64) -> f64 {
    t.abs().next_up() - t.abs()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{one_segment, simulate, Band};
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
