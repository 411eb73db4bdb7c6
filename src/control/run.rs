//! UNTRUSTED. One simulation's stepping as a state machine ([`Run`]), the
//! inputs of an RK4 attempt in lanes ([`StepLanes`]) and the reference
//! kernel ([`simulate_reference`]).
//!
//! The rules are those of [`super::sim`]'s module docs: the substep's
//! length (base step, local rule, local stiffness), the events it ends on
//! (segment boundaries, disturbance switches, samples, the horizon), the
//! disturbance held over it, and halving on failure. They live here once:
//! [`Run::next_attempt`] writes an attempt into a lane, the kernel of
//! [`super::lanes`] computes it (for one run or for several side by side),
//! and [`Run::conclude`] takes its outcome, so a run gives the same bits
//! alone or in a lane.
//!
//! A continuous run's common-case substep is stepped in the lanes
//! ([`LaneRuns`]): the kernel's loop begins and accepts it with the same
//! functions `Run` uses (`continuous_step`, `event_time`, `floored`,
//! `attempt_end`, `note_peak`, [`HeldSpan::value`]), in the same order,
//! moves on to the disturbance's next chatter period where the held span
//! says what follows ([`HeldSpan::following`]), and hands the lane back
//! ([`Run::fetch`], [`Run::store`]) for anything else. The first stage of a continuous attempt is always the kernel's.

use super::dynamics::Plant;
use super::fast::{lane, KeptLanes, Lanes3};
use super::poly_lanes::PolyLanes;
use super::sim::{
    Disturbance, HeldSpan, SimResult, SimSettings, Violation, HALVING_DEPTH, INTERRUPT_EVERY,
    SEGMENT_SUBSTEPS,
};
use super::{Bands, ControlEval, State, TubeController, TubeExit, MAX_STATE_DIM};

#[inline]
fn saturate(mut u: State, n: usize, bound: Option<f64>) -> State {
    if let Some(b) = bound {
        for k in 0..n {
            u[k] = u[k].clamp(-b, b);
        }
    }
    u
}

/// What a run keeps of the law at its state: the errors (the
/// disturbance's input), the stiffness and the input (the step rule) and the
/// largest error (the result), the fields of [`ControlEval`] it reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Now {
    /// Normalised errors.
    pub(crate) e: [f64; MAX_STATE_DIM],
    /// `|du/dx|` per component.
    pub(crate) stiffness: [f64; MAX_STATE_DIM],
    /// `max_k |e_k|`.
    pub(crate) max_abs_e: f64,
    /// The law's input (before any saturation).
    pub(crate) u: State,
}

impl From<ControlEval> for Now {
    #[inline(always)]
    fn from(ev: ControlEval) -> Now {
        Now {
            e: ev.e,
            stiffness: ev.stiffness,
            max_abs_e: ev.max_abs_e,
            u: ev.u,
        }
    }
}

impl Now {
    /// Lane `j` of the kernel's outcome.
    #[inline(always)]
    pub(crate) fn of_lane<const M: usize>(l: &KeptLanes<M>, j: usize) -> Now {
        Now {
            e: lane(&l.e, j),
            stiffness: lane(&l.stiffness, j),
            max_abs_e: l.max_abs_e[j],
            u: State::new(l.u[0][j], l.u[1][j], l.u[2][j]),
        }
    }
}

/// The local rate of the loop at a controller evaluation (see module docs).
#[inline(always)]
fn local_stiffness(ev: &Now, n: usize, g: f64, plant: &Plant, bound: Option<f64>) -> f64 {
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

/// A continuous run's step rule at its state `now`: the local rule `local`,
/// shortened to `stiffness / λ` where the local rate `λ` asks for it.
#[inline(always)]
fn continuous_step(now: &Now, n: usize, g: f64, plant: &Plant, s: &SimSettings, local: f64) -> f64 {
    let lam = local_stiffness(now, n, g, plant, s.input_bound);
    // As `local.min(stiffness / lam)`, but the common case is a
    // predicted branch: the next stage times (and their bands) then
    // do not wait for this evaluation's stiffness.
    if lam * local <= s.stiffness {
        local
    } else {
        local.min(s.stiffness / lam)
    }
}

/// The first event after `t` a substep ends on, of the horizon, the
/// disturbance's next switch and the segment's end `seg_end` (samples
/// aside).
#[inline(always)]
fn event_time(horizon: f64, next_switch: f64, seg_end: f64, t: f64) -> f64 {
    let t_event = horizon.min(next_switch);
    if seg_end > t {
        t_event.min(seg_end)
    } else {
        t_event
    }
}

/// A substep's first step from the rule's `h` at `t`, and the floor its
/// halving stops at. Retries halve down to 2⁻⁴⁰ of this first attempt (and
/// never below `min_step` or the time resolution at `t`): a state resting
/// within rounding distance of a wall that every step would cross is then
/// reported, instead of creeping on in steps too small to move it.
#[inline(always)]
fn floored(h: f64, t: f64, min_step: f64) -> (f64, f64) {
    let least = min_step.max(4.0 * ulp(t));
    let h = h.max(least);
    (h, least.max(h * HALVING_DEPTH))
}

/// The end of an attempt of step `h` from `t`: `t + h`, cut at the event.
#[inline(always)]
fn attempt_end(t: f64, h: f64, t_event: f64) -> f64 {
    if t + h >= t_event {
        t_event
    } else {
        t + h
    }
}

/// `m` (the largest error at `t`) into the result's largest errors, over the
/// run and after `settle`.
#[inline(always)]
fn note_peak(res: &mut Peaks, t: f64, m: f64, settle: f64) {
    if m > res.max_abs_e {
        res.max_abs_e = m;
        res.t_max_abs_e = t;
    }
    if t >= settle && m > res.max_abs_e_settled {
        res.max_abs_e_settled = m;
        res.t_max_abs_e_settled = t;
    }
}

/// The largest errors of a run so far, as [`SimResult`] reports them.
#[derive(Debug, Clone, Copy, Default)]
struct Peaks {
    max_abs_e: f64,
    t_max_abs_e: f64,
    max_abs_e_settled: f64,
    t_max_abs_e_settled: f64,
}

/// One lane's run in [`LaneRuns`]: what its common-case substep reads and
/// writes, and the run's constants.
#[derive(Debug, Clone)]
struct LaneRun {
    /// A run is in the lane.
    active: bool,
    /// The lane holds a later state than its [`Run`] (substeps accepted in
    /// the lanes since [`Run::store`]).
    fresh: bool,
    /// The attempt in the lanes was begun by [`LaneRuns::begin`] (so its
    /// [`Run`] has not begun it).
    in_lanes: bool,
    /// The attempt in the lanes is a retry (its outcome is the scalar
    /// [`Run::conclude`]'s to take).
    retry: bool,
    /// The band polynomials in the lanes are the segment's, and it is
    /// evaluated from them.
    bands_here: bool,
    t: f64,
    rk4_steps: u64,
    substeps: u64,
    peaks: Peaks,
    plant: Plant,
    g: f64,
    n: usize,
    horizon: f64,
    settings: SimSettings,
    /// The segment's window, end and local rule ([`Run`]'s).
    window: (f64, f64),
    seg_end: f64,
    local: f64,
    /// The disturbance's held span (empty if it keeps none), moved on to
    /// the next chatter period ([`HeldSpan::following`]) in the lanes.
    span: HeldSpan,
}

/// A span no time is in.
fn no_span() -> HeldSpan {
    HeldSpan {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
        w: State::zeros(),
        push_out: None,
        next: f64::NAN,
        periods: None,
    }
}

impl Default for LaneRun {
    fn default() -> LaneRun {
        LaneRun {
            active: false,
            fresh: false,
            in_lanes: false,
            retry: false,
            bands_here: false,
            t: 0.0,
            rk4_steps: 0,
            substeps: 0,
            peaks: Peaks::default(),
            plant: Plant::Omni,
            g: 0.0,
            n: 0,
            horizon: 0.0,
            settings: SimSettings {
                step: 0.0,
                stiffness: 0.0,
                min_step: 0.0,
                sample_period: None,
                input_bound: None,
                max_substeps: 0,
                settle_time: 0.0,
            },
            window: (f64::NAN, f64::NAN),
            seg_end: f64::NAN,
            local: 0.0,
            span: no_span(),
        }
    }
}

/// The runs of [`super::lanes`]' columns, kept in the lanes between the
/// kernel's attempts (issue 26): a continuous run's common-case substep —
/// same segment window, disturbance in its held span, no check of the
/// horizon, the budget or an interrupt due, attempt accepted — is begun
/// ([`LaneRuns::begin`]) and concluded ([`LaneRuns::accept`]) here, inside
/// the kernel's loop, by the same functions as [`Run::begin`],
/// [`Run::next_attempt`] and [`Run::conclude`] in their order, so many
/// substeps go by per kernel call. Past the held span, the lane takes the
/// span that follows it, if the disturbance said so ([`HeldSpan::following`]:
/// the next period of a chatter piece, which it answers at those times
/// as `Run::begin` would be answered). Anything else (a new segment or
/// piece, a failing stage, a retry, a sample, the end) hands the lane back to its
/// [`Run`] ([`Run::fetch`]), which takes that substep as alone and gives
/// the lane its state back ([`Run::store`]).
#[derive(Debug, Clone)]
pub(crate) struct LaneRuns<const M: usize> {
    lanes: [LaneRun; M],
    /// The law at each lane's state (its next first stage).
    pub(crate) now: KeptLanes<M>,
}

impl<const M: usize> Default for LaneRuns<M> {
    fn default() -> LaneRuns<M> {
        let z = [[0.0; M]; MAX_STATE_DIM];
        LaneRuns {
            lanes: std::array::from_fn(|_| LaneRun::default()),
            now: KeptLanes {
                e: z,
                stiffness: z,
                u: z,
                max_abs_e: [0.0; M],
            },
        }
    }
}

impl<const M: usize> LaneRuns<M> {
    /// Lane `j` holds a run.
    #[inline(always)]
    pub(crate) fn active(&self, j: usize) -> bool {
        self.lanes[j].active
    }

    /// The number of lanes holding a run.
    pub(crate) fn count(&self) -> usize {
        self.lanes.iter().filter(|l| l.active).count()
    }

    /// Lane `j`'s state is later than its run's ([`Run::fetch`] takes it).
    #[inline(always)]
    pub(crate) fn fresh(&self, j: usize) -> bool {
        self.lanes[j].fresh
    }

    /// Lane `j` holds no run.
    pub(crate) fn set_idle(&mut self, j: usize) {
        let l = &mut self.lanes[j];
        l.active = false;
        l.fresh = false;
        l.in_lanes = false;
        l.retry = false;
    }

    /// Whether lane `j`'s attempt, which did not fail, is concluded here
    /// (false for a retry, whose outcome is its run's): it is then taken as
    /// [`Run::conclude`] takes an accepted attempt that is no retry, at the
    /// attempt's end `t_new` with the largest error `max_abs_e` there. The
    /// lane's state and law become the attempt's in
    /// [`LaneRuns::take_rows`].
    #[inline(always)]
    pub(crate) fn accept(&mut self, j: usize, t_new: f64, max_abs_e: f64) -> bool {
        let l = &mut self.lanes[j];
        if l.retry {
            return false;
        }
        l.t = t_new;
        l.substeps += 1;
        note_peak(&mut l.peaks, t_new, max_abs_e, l.settings.settle_time);
        l.fresh = true;
        l.in_lanes = false;
        true
    }

    /// The lanes `took` (those whose attempt [`LaneRuns::accept`] took)
    /// take its end state `xn` into `x` and the law there `law` as their
    /// law at the state. When every lane took it (the common case) the rows
    /// are copied whole, as vectors; otherwise lane by lane, so that a lane
    /// handed back or idle keeps its own.
    #[inline(always)]
    pub(crate) fn take_rows(
        &mut self,
        took: &[bool; M],
        x: &mut Lanes3<M>,
        xn: &Lanes3<M>,
        law: &KeptLanes<M>,
    ) {
        if took.iter().all(|&t| t) {
            // Field by field: one copy of the whole struct is a call to
            // `memcpy` (LLVM inlines copies of a few vectors only).
            *x = *xn;
            let now = &mut self.now;
            now.e = law.e;
            now.stiffness = law.stiffness;
            now.u = law.u;
            now.max_abs_e = law.max_abs_e;
            return;
        }
        for (j, _) in took.iter().enumerate().filter(|(_, &t)| t) {
            for (k, row) in xn.iter().enumerate() {
                x[k][j] = row[j];
                self.now.e[k][j] = law.e[k][j];
                self.now.stiffness[k][j] = law.stiffness[k][j];
                self.now.u[k][j] = law.u[k][j];
            }
            self.now.max_abs_e[j] = law.max_abs_e[j];
        }
    }

    /// Begins lane `j`'s next substep and writes its attempt into `a` when
    /// it is the common case (see the type's docs), by [`Run::begin`]'s and
    /// [`Run::next_attempt`]'s rules; false (nothing written) otherwise.
    #[inline(always)]
    pub(crate) fn begin(&mut self, j: usize, a: &mut StepLanes<M>) -> bool {
        let l = &mut self.lanes[j];
        let t = l.t;
        if t >= l.span.hi {
            // Past the held span: the disturbance's next chatter period, if
            // it answers so (what `Run::begin` would ask it for).
            if let Some(next) = l.span.following() {
                l.span = next;
            }
        }
        let (lo, hi) = l.window;
        let s = &l.settings;
        let common = l.bands_here
            && t < l.horizon
            && l.rk4_steps < s.max_substeps
            && l.rk4_steps % INTERRUPT_EVERY != INTERRUPT_EVERY - 1
            && l.span.lo <= t
            && t < l.span.hi
            && lo <= t
            && t < hi;
        if !common {
            return false;
        }
        let now = Now::of_lane(&self.now, j);
        let t_event = event_time(l.horizon, l.span.next, l.seg_end, t);
        let h = continuous_step(&now, l.n, l.g, &l.plant, s, l.local);
        let (h, _) = floored(h, t, s.min_step);
        let t_new = attempt_end(t, h, t_event);
        let h_eff = t_new - t;
        let t_mid = t + 0.5 * h_eff;
        if !(lo <= t_new && t_new < hi && lo <= t_mid && t_mid < hi) {
            return false;
        }
        let w = l.span.value(&now.e);
        for k in 0..MAX_STATE_DIM {
            a.w[k][j] = w[k];
        }
        a.h[j] = h_eff;
        a.t_mid[j] = t_mid;
        a.t_new[j] = t_new;
        a.mid.t[j] = t_mid;
        a.end.t[j] = t_new;
        l.rk4_steps += 1;
        l.in_lanes = true;
        true
    }
}

/// [`super::simulate`] with the law evaluated by the scalar reference formulas
/// ([`TubeController::law_reference`]: divisions and libm's `ln` at every
/// stage, the scheme before issue 15) instead of the fast ones
/// ([`super::fast`]). Same stepping. Used as the baseline of
/// `falsify_bench` and as the oracle of the tests; campaigns use
/// [`super::simulate`].
/// (`dist` by value: `&mut` a disturbance is one too.)
pub fn simulate_reference<D: Disturbance>(
    ctrl: &TubeController,
    plant: &Plant,
    x0: State,
    dist: D,
    s: &SimSettings,
) -> SimResult {
    let mut run = Run::new(ctrl, plant.clone(), x0, dist, s, false);
    let mut a = StepLanes::<1>::default();
    run.load_run(&mut a, &mut LaneRuns::default(), 0);
    while run.next_attempt(&mut a, 0) {
        let r = reference_step(&run, &a);
        run.conclude(r);
    }
    run.finish()
}

/// The inputs of one RK4 attempt in `M` lanes (structure of arrays);
/// written by [`Run::next_attempt`] (or, in the common case, by
/// [`LaneRuns::begin`]), computed by the kernel of [`super::lanes`]. `x`
/// is also the lane's state between attempts.
#[derive(Debug, Clone, Copy)]
pub struct StepLanes<const M: usize> {
    /// State at the start of the substep.
    pub x: Lanes3<M>,
    /// First stage `ẋ(t, x)` (a sampled run's is written by its [`Run`]; a
    /// continuous run's is formed by the kernel from the law at the state).
    pub k1: Lanes3<M>,
    /// Disturbance over the substep.
    pub w: Lanes3<M>,
    /// Held input (sampled runs).
    pub held: Lanes3<M>,
    /// Bands at `t + h/2` (continuous runs).
    pub mid: PolyLanes<M>,
    /// Bands at `t + h`.
    pub end: PolyLanes<M>,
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
            mid: PolyLanes::default(),
            end: PolyLanes::default(),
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
pub(crate) type StepResult = Result<(State, Now), (f64, TubeExit)>;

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
    now: Now,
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
    /// The segment whose span and local step rule `local` holds (`usize::MAX`
    /// before the first substep).
    local_seg: usize,
    /// The end `t1` of `local_seg`.
    local_end: f64,
    /// Where `segment_at` answers `local_seg` at once
    /// ([`TubeController::segment_window`]).
    window: (f64, f64),
    /// The local rule there: at most a sixteenth of the segment.
    local: f64,
    /// The attempt's bands are `seg`'s, from its coefficients.
    bands_here: bool,
    /// The largest errors so far (the result's).
    peaks: Peaks,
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
                t_max_abs_e_settled: 0.0,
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
            now: ControlEval::default().into(),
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
            local_seg: usize::MAX,
            local_end: 0.0,
            window: (f64::NAN, f64::NAN),
            local: 0.0,
            bands_here: false,
            peaks: Peaks {
                t_max_abs_e_settled: s.settle_time.min(horizon),
                ..Peaks::default()
            },
        };
        match start {
            Ok(ev) => {
                run.now = ev.into();
                run.peaks.max_abs_e = ev.max_abs_e;
                if s.settle_time <= 0.0 {
                    run.peaks.max_abs_e_settled = ev.max_abs_e;
                }
            }
            Err(exit) => run.fail(0.0, exit),
        }
        run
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
        if self.seg != self.local_seg {
            // The local rule: at most a sixteenth of the segment we are in.
            let (seg_start, seg_end) = self.ctrl.segment_span(self.seg);
            self.local_seg = self.seg;
            self.local_end = seg_end;
            self.window = self.ctrl.segment_window(self.seg);
            self.local = s.step.min((seg_end - seg_start) / SEGMENT_SUBSTEPS);
        }
        let (seg_end, local) = (self.local_end, self.local);
        let mut t_event = event_time(self.horizon, self.dist.next_switch(t), seg_end, t);
        let h = if self.sampled {
            t_event = t_event.min(self.next_sample);
            self.k1 = self.plant.rhs(&self.x, &self.held, &w);
            local
        } else {
            // (The first stage of a continuous run is the kernel's.)
            continuous_step(&self.now, n, self.g, &self.plant, s, local)
        };
        (self.h, self.floor) = floored(h, t, s.min_step);
        self.t_event = t_event;
        self.last_fail = None;
        self.in_substep = true;
        self.w = w;
        true
    }

    /// Writes what stays the same over the run into lane `j` of `into`:
    /// the gain, the input bound and the number of controlled components
    /// (once per run and lane; [`Run::next_attempt`] writes the rest).
    #[inline]
    pub(crate) fn load_run<const M: usize>(
        &self,
        into: &mut StepLanes<M>,
        runs: &mut LaneRuns<M>,
        j: usize,
    ) {
        into.kappa[j] = self.ctrl.kappa();
        into.n[j] = self.n;
        into.bound[j] = self.s.input_bound.unwrap_or(f64::INFINITY);
        let l = &mut runs.lanes[j];
        l.plant = self.plant.clone();
        l.g = self.g;
        l.n = self.n;
        l.horizon = self.horizon;
        l.settings = *self.s;
    }

    /// Gives lane `j` of `runs` this run's state, after
    /// [`Run::next_attempt`] wrote its attempt into the lanes.
    #[inline]
    pub(crate) fn store<const M: usize>(&self, runs: &mut LaneRuns<M>, j: usize) {
        let l = &mut runs.lanes[j];
        l.active = true;
        l.fresh = false;
        l.in_lanes = false;
        l.retry = self.last_fail.is_some();
        if self.sampled {
            // The kernel hands every sampled attempt back and reads nothing
            // else of the lane.
            return;
        }
        // The law at the state: the first stage's (a retry's too, and the
        // lane may be new to this run).
        let now = &mut runs.now;
        for k in 0..MAX_STATE_DIM {
            now.e[k][j] = self.now.e[k];
            now.stiffness[k][j] = self.now.stiffness[k];
            now.u[k][j] = self.now.u[k];
        }
        now.max_abs_e[j] = self.now.max_abs_e;
        if l.retry {
            // A retry is handed back whatever its outcome.
            return;
        }
        l.bands_here = self.bands_here;
        l.t = self.t;
        l.rk4_steps = self.res.rk4_steps;
        l.substeps = self.res.substeps;
        l.peaks = self.peaks;
        l.window = self.window;
        l.seg_end = self.local_end;
        l.local = self.local;
        l.span = self.dist.held_span().unwrap_or_else(no_span);
    }

    /// Takes lane `j`'s state back from the lanes (`runs` and the state in
    /// `a`), the substeps accepted there included; an attempt
    /// [`LaneRuns::begin`] wrote is dropped, so the run begins that substep
    /// itself.
    #[inline]
    pub(crate) fn fetch<const M: usize>(&mut self, runs: &LaneRuns<M>, a: &StepLanes<M>, j: usize) {
        let l = &runs.lanes[j];
        self.t = l.t;
        self.x = State::new(a.x[0][j], a.x[1][j], a.x[2][j]);
        self.now = Now::of_lane(&runs.now, j);
        self.res.rk4_steps = l.rk4_steps - u64::from(l.in_lanes);
        self.res.substeps = l.substeps;
        self.peaks = l.peaks;
        self.in_substep = false;
        self.last_fail = None;
    }

    /// A substep is in progress (begun, not yet concluded).
    #[inline]
    pub(crate) fn in_substep(&self) -> bool {
        self.in_substep
    }

    /// Takes back the attempt [`Run::next_attempt`] wrote (it writes it
    /// again, the same, at its next call).
    pub(crate) fn take_back_attempt(&mut self) {
        debug_assert!(self.in_substep);
        self.res.rk4_steps -= 1;
    }

    /// Writes the run's next RK4 attempt into lane `j` of `into` (beginning
    /// a substep if none is in progress; the lane holds this run's
    /// [`Run::load_run`]); false when the run is over.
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
        let t_new = attempt_end(t, self.h, self.t_event);
        let h_eff = t_new - t;
        self.t_new = t_new;
        self.h_eff = h_eff;
        self.res.rk4_steps += 1;
        // The bands of the stage times: t + h/2 (two stages) and t_new
        // (the last stage and the end of the substep).
        let (ctrl, seg, (lo, hi)) = (self.ctrl, self.seg, self.window);
        let seg_of = |tt: f64| {
            if lo <= tt && tt < hi {
                seg
            } else {
                ctrl.segment_at(tt, seg)
            }
        };
        let end_seg = seg_of(t_new);
        ctrl.load_bands(&mut into.end, j, end_seg, t_new);
        if !self.sampled {
            let t_mid = t + 0.5 * h_eff;
            let mid_seg = seg_of(t_mid);
            ctrl.load_bands(&mut into.mid, j, mid_seg, t_mid);
            into.t_mid[j] = t_mid;
            self.bands_here = end_seg == seg && mid_seg == seg && ctrl.segment_in_lanes(seg);
        }
        for k in 0..MAX_STATE_DIM {
            into.x[k][j] = self.x[k];
            into.w[k][j] = self.w[k];
        }
        if self.sampled {
            // Only the sampled kernel reads the first stage from here (the
            // continuous one forms it) and the held input.
            for k in 0..MAX_STATE_DIM {
                into.k1[k][j] = self.k1[k];
                into.held[k][j] = self.held[k];
            }
        }
        into.h[j] = h_eff;
        into.t_new[j] = t_new;
        true
    }

    /// Takes the outcome of the attempt written by [`Run::next_attempt`].
    #[inline(always)]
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
                self.res.substeps += 1;
                note_peak(&mut self.peaks, t, ev.max_abs_e, self.s.settle_time);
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
        let p = self.peaks;
        self.res.max_abs_e = p.max_abs_e;
        self.res.t_max_abs_e = p.t_max_abs_e;
        self.res.max_abs_e_settled = p.max_abs_e_settled;
        self.res.t_max_abs_e_settled = p.t_max_abs_e_settled;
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
    let (x, w, held) = (col(&a.x), col(&a.w), col(&a.held));
    let (h, t_new) = (a.h[0], a.t_new[0]);
    let (ctrl, plant) = (run.ctrl, &run.plant);
    let (n, bound) = (run.n, run.s.input_bound);
    let end = a.end.eval().get(0);
    let xn = if run.sampled {
        rk4_held(plant, &x, &col(&a.k1), h, &w, &held, t_new)
    } else {
        let mid = a.mid.eval().get(0);
        let k1 = plant.rhs(&x, &saturate(run.now.u, n, bound), &w);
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
    Ok((xn, ev.into()))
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
