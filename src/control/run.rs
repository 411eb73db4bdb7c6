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
//! ([`LaneRuns`]): the kernel's loop begins and accepts it by the rules
//! `Run` uses, in the same order, and hands the lane back ([`Run::fetch`],
//! [`Run::store`]) for anything else. The rules are written once for `M`
//! lanes, `Run` being their one-lane case: the step rule (`StepRule::step`,
//! with the plant's drift-stiffness form hoisted out of the lanes, since a
//! batch shares one model) and the largest errors (`Peaks::note`); the
//! event cut, the floor and the attempt's end (`event_time`, `floored`,
//! `attempt_end`) are per-lane functions the lane loops call, and the held
//! span's value uses [`super::sim::push_out`]'s sign rule as a select. What
//! the common case reads and writes is a structure of arrays with lane
//! masks ([`super::mask`]), so those loops vectorise. The first stage of a
//! continuous attempt is always the kernel's.

use super::dynamics::{DriftForm, Plant};
use super::fast::{lane, KeptLanes, Lanes3};
use super::mask::{self, Mask};
use super::poly_lanes::PolyLanes;
use super::sim::{
    push_out_sign, Disturbance, HeldSpan, SimResult, SimSettings, Violation, HALVING_DEPTH,
    INTERRUPT_EVERY, SEGMENT_SUBSTEPS,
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

/// What a run's step rule reads besides the law at its state, in `M` lanes
/// (one lane per run; [`Run`] keeps its own as the one-lane case): the
/// input-gain bound, the controlled components, the input bound, the
/// settings' stiffness and least step, and the plant's drift stiffness,
/// whose form the lanes of a batch share (one model per batch).
#[derive(Debug, Clone, Copy)]
struct StepRule<const M: usize> {
    g: [f64; M],
    /// Component `k` is controlled (`k < n`).
    controlled: [Mask<M>; MAX_STATE_DIM],
    /// The input is bounded (by `bound`).
    bounded: Mask<M>,
    bound: [f64; M],
    stiffness: [f64; M],
    min_step: [f64; M],
    /// The drift stiffness is `drift · u_max` (the omni robot), else
    /// `drift` ([`DriftForm`]).
    coupled: bool,
    drift: [f64; M],
}

impl<const M: usize> Default for StepRule<M> {
    fn default() -> StepRule<M> {
        StepRule {
            g: [0.0; M],
            controlled: [[0; M]; MAX_STATE_DIM],
            bounded: [0; M],
            bound: [f64::INFINITY; M],
            stiffness: [0.0; M],
            min_step: [0.0; M],
            coupled: false,
            drift: [0.0; M],
        }
    }
}

impl StepRule<1> {
    /// A run's rule.
    fn of_run(n: usize, g: f64, plant: &Plant, s: &SimSettings) -> StepRule<1> {
        let (coupled, drift) = match plant.drift_form() {
            DriftForm::Coupled(c) => (true, c),
            DriftForm::Constant(c) => (false, c),
        };
        StepRule {
            g: [g],
            controlled: std::array::from_fn(|k| [mask::of(k < n)]),
            bounded: [mask::of(s.input_bound.is_some())],
            bound: [s.input_bound.unwrap_or(f64::INFINITY)],
            stiffness: [s.stiffness],
            min_step: [s.min_step],
            coupled,
            drift: [drift],
        }
    }
}

impl<const M: usize> StepRule<M> {
    /// Lane `j` becomes `r`'s (of the batch's model).
    #[inline]
    fn set_lane(&mut self, j: usize, r: &StepRule<1>) {
        self.g[j] = r.g[0];
        for k in 0..MAX_STATE_DIM {
            self.controlled[k][j] = r.controlled[k][0];
        }
        self.bounded[j] = r.bounded[0];
        self.bound[j] = r.bound[0];
        self.stiffness[j] = r.stiffness[0];
        self.min_step[j] = r.min_step[0];
        self.coupled = r.coupled;
        self.drift[j] = r.drift[0];
    }

    /// A continuous run's step rule at its state (the law's input `u` and
    /// stiffness `|du/dx|` there) in every lane: the local rule `local`,
    /// shortened to `stiffness / λ` where the local rate `λ` (see module
    /// docs) asks for it. Loops across the lanes, with the scalar rule's
    /// operations per lane in its order: over the controlled components,
    /// `λ` is the largest `g·|du_k/dx_k|` of the unsaturated ones and
    /// `u_max` the largest `|u_k|` (capped at the bound), both by `>` from
    /// 0 (so never NaN), and `λ` gets the drift stiffness at `u_max` added.
    #[inline(always)]
    fn step(&self, u: &Lanes3<M>, stiff: &Lanes3<M>, local: &[f64; M]) -> [f64; M] {
        let mut lam = [0.0f64; M];
        let mut umax = [0.0f64; M];
        for k in 0..MAX_STATE_DIM {
            let controlled = &self.controlled[k];
            for j in 0..M {
                let au = u[k][j].abs();
                let saturated = self.bounded[j] & mask::of(au >= self.bound[j]);
                let gs = self.g[j] * stiff[k][j];
                let larger = controlled[j] & !saturated & mask::of(gs > lam[j]);
                lam[j] = mask::pick(larger, gs, lam[j]);
                let uk = mask::pick(self.bounded[j], au.min(self.bound[j]), au);
                umax[j] = mask::pick(controlled[j] & mask::of(uk > umax[j]), uk, umax[j]);
            }
        }
        let mut fits = [0u64; M];
        for j in 0..M {
            let d = if self.coupled {
                self.drift[j] * umax[j]
            } else {
                self.drift[j]
            };
            lam[j] += d;
            fits[j] = mask::of(lam[j] * local[j] <= self.stiffness[j]);
        }
        // As `local.min(stiffness / lam)`, with `local` where the rate does
        // not ask for less: when no lane's does, a predicted branch, so the
        // next stage times (and their bands) do not wait for the division.
        if !fits.iter().any(|f| !mask::set(*f)) {
            return *local;
        }
        let mut h = *local;
        for j in 0..M {
            let short = local[j].min(self.stiffness[j] / lam[j]);
            h[j] = mask::pick(fits[j], local[j], short);
        }
        h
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

/// The largest errors of `M` runs so far, as [`SimResult`] reports them.
#[derive(Debug, Clone, Copy)]
struct Peaks<const M: usize> {
    max_abs_e: [f64; M],
    t_max_abs_e: [f64; M],
    max_abs_e_settled: [f64; M],
    t_max_abs_e_settled: [f64; M],
}

impl<const M: usize> Default for Peaks<M> {
    fn default() -> Peaks<M> {
        Peaks {
            max_abs_e: [0.0; M],
            t_max_abs_e: [0.0; M],
            max_abs_e_settled: [0.0; M],
            t_max_abs_e_settled: [0.0; M],
        }
    }
}

impl<const M: usize> Peaks<M> {
    /// In the lanes `at`: `m` (the largest error at `t`) into the largest
    /// errors, over the run and after `settle`.
    #[inline(always)]
    fn note(&mut self, at: &Mask<M>, t: &[f64; M], m: &[f64; M], settle: &[f64; M]) {
        for j in 0..M {
            let (tj, mj) = (t[j], m[j]);
            let over = at[j] & mask::of(mj > self.max_abs_e[j]);
            self.max_abs_e[j] = mask::pick(over, mj, self.max_abs_e[j]);
            self.t_max_abs_e[j] = mask::pick(over, tj, self.t_max_abs_e[j]);
            let after = mask::of(tj >= settle[j]);
            let over = at[j] & after & mask::of(mj > self.max_abs_e_settled[j]);
            self.max_abs_e_settled[j] = mask::pick(over, mj, self.max_abs_e_settled[j]);
            self.t_max_abs_e_settled[j] = mask::pick(over, tj, self.t_max_abs_e_settled[j]);
        }
    }

    /// Lane `j`.
    fn lane(&self, j: usize) -> Peaks<1> {
        Peaks {
            max_abs_e: [self.max_abs_e[j]],
            t_max_abs_e: [self.t_max_abs_e[j]],
            max_abs_e_settled: [self.max_abs_e_settled[j]],
            t_max_abs_e_settled: [self.t_max_abs_e_settled[j]],
        }
    }

    /// Lane `j` becomes `p`.
    fn set_lane(&mut self, j: usize, p: &Peaks<1>) {
        self.max_abs_e[j] = p.max_abs_e[0];
        self.t_max_abs_e[j] = p.t_max_abs_e[0];
        self.max_abs_e_settled[j] = p.max_abs_e_settled[0];
        self.t_max_abs_e_settled[j] = p.t_max_abs_e_settled[0];
    }
}

/// The disturbances' held spans ([`HeldSpan`]) in `M` lanes: times
/// `lo ≤ t < hi`, the next switch, and the value: on the components
/// `push`, [`push_out_sign`]`(wbar, e_k)`, on the others `w` (a span
/// without push-out pushes none; one with it has `w = 0`).
#[derive(Debug, Clone, Copy)]
struct SpanLanes<const M: usize> {
    lo: [f64; M],
    hi: [f64; M],
    next: [f64; M],
    w: Lanes3<M>,
    wbar: [f64; M],
    push: [Mask<M>; MAX_STATE_DIM],
}

impl<const M: usize> Default for SpanLanes<M> {
    /// No time is in any lane's span.
    fn default() -> SpanLanes<M> {
        SpanLanes {
            lo: [f64::INFINITY; M],
            hi: [f64::NEG_INFINITY; M],
            next: [f64::NAN; M],
            w: [[0.0; M]; MAX_STATE_DIM],
            wbar: [0.0; M],
            push: [[0; M]; MAX_STATE_DIM],
        }
    }
}

impl<const M: usize> SpanLanes<M> {
    /// Lane `j` holds `span` (none: no time is in it).
    fn set_lane(&mut self, j: usize, span: Option<HeldSpan>) {
        let Some(sp) = span else {
            self.lo[j] = f64::INFINITY;
            self.hi[j] = f64::NEG_INFINITY;
            self.next[j] = f64::NAN;
            return;
        };
        self.lo[j] = sp.lo;
        self.hi[j] = sp.hi;
        self.next[j] = sp.next;
        let (wbar, n, w) = match sp.push_out {
            Some((wbar, n)) => (wbar, n, State::zeros()),
            None => (0.0, 0, sp.w),
        };
        self.wbar[j] = wbar;
        for k in 0..MAX_STATE_DIM {
            self.push[k][j] = mask::of(k < n);
            self.w[k][j] = w[k];
        }
    }

    /// [`HeldSpan::value`] at the errors `e`, written into the lanes
    /// `at` of `into`.
    #[inline(always)]
    fn value_into(&self, e: &Lanes3<M>, at: &Mask<M>, into: &mut Lanes3<M>) {
        for k in 0..MAX_STATE_DIM {
            for j in 0..M {
                let push = push_out_sign(self.wbar[j], e[k][j]);
                let v = mask::pick(self.push[k][j], push, self.w[k][j]);
                into[k][j] = mask::pick(at[j], v, into[k][j]);
            }
        }
    }
}

/// The runs of [`super::lanes`]' columns, kept in the lanes between the
/// kernel's attempts (issue 26): a continuous run's common-case substep —
/// same segment window, disturbance in its held span, no check of the
/// horizon, the budget or an interrupt due, attempt accepted — is begun
/// ([`LaneRuns::begin`]) and concluded ([`LaneRuns::accept`]) here, inside
/// the kernel's loop, by the same rules as [`Run::begin`],
/// [`Run::next_attempt`] and [`Run::conclude`] in their order, so many
/// substeps go by per kernel call. Anything else (a new segment or span, a
/// failing stage, a retry, a sample, the end) hands the lane back to its
/// [`Run`] ([`Run::fetch`]), which takes that substep as alone and gives
/// the lane its state back ([`Run::store`]).
///
/// Everything the common case reads and writes is a structure of arrays
/// (`[f64; M]`, counters `[u64; M]`, lane masks [`Mask`]), and `begin` and
/// `accept` are loops across the lanes of compares and selects, which
/// vectorise: every lane computes every step, and the masks say which
/// lanes' results are kept.
#[derive(Debug, Clone)]
pub(crate) struct LaneRuns<const M: usize> {
    /// A run is in the lane.
    active: Mask<M>,
    /// The lane holds a later state than its [`Run`] (substeps accepted in
    /// the lanes since [`Run::store`]).
    fresh: Mask<M>,
    /// The attempt in the lanes was begun by [`LaneRuns::begin`] (so its
    /// [`Run`] has not begun it).
    in_lanes: Mask<M>,
    /// The attempt in the lanes is a retry (its outcome is the scalar
    /// [`Run::conclude`]'s to take).
    retry: Mask<M>,
    /// The band polynomials in the lanes are the segment's, and it is
    /// evaluated from them.
    bands_here: Mask<M>,
    t: [f64; M],
    rk4_steps: [u64; M],
    /// Attempts before [`Run::begin`] checks the budget or an interrupt
    /// (the lane is handed back there).
    left: [u64; M],
    substeps: [u64; M],
    peaks: Peaks<M>,
    rule: StepRule<M>,
    horizon: [f64; M],
    settle: [f64; M],
    /// The segment's window, end and local rule ([`Run`]'s).
    lo: [f64; M],
    hi: [f64; M],
    seg_end: [f64; M],
    local: [f64; M],
    /// The disturbance's held span (empty if it keeps none).
    span: SpanLanes<M>,
    /// The law at each lane's state (its next first stage).
    pub(crate) now: KeptLanes<M>,
}

impl<const M: usize> Default for LaneRuns<M> {
    fn default() -> LaneRuns<M> {
        let z = [[0.0; M]; MAX_STATE_DIM];
        LaneRuns {
            active: [0; M],
            fresh: [0; M],
            in_lanes: [0; M],
            retry: [0; M],
            bands_here: [0; M],
            t: [0.0; M],
            rk4_steps: [0; M],
            left: [0; M],
            substeps: [0; M],
            peaks: Peaks::default(),
            rule: StepRule::default(),
            horizon: [0.0; M],
            settle: [0.0; M],
            lo: [f64::NAN; M],
            hi: [f64::NAN; M],
            seg_end: [f64::NAN; M],
            local: [0.0; M],
            span: SpanLanes::default(),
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
    /// The lanes holding a run.
    #[inline(always)]
    pub(crate) fn active(&self) -> &Mask<M> {
        &self.active
    }

    /// The number of lanes holding a run.
    pub(crate) fn count(&self) -> usize {
        self.active.iter().filter(|a| mask::set(**a)).count()
    }

    /// Lane `j`'s state is later than its run's ([`Run::fetch`] takes it).
    #[inline(always)]
    pub(crate) fn fresh(&self, j: usize) -> bool {
        mask::set(self.fresh[j])
    }

    /// Lane `j` holds no run.
    pub(crate) fn set_idle(&mut self, j: usize) {
        self.active[j] = 0;
        self.fresh[j] = 0;
        self.in_lanes[j] = 0;
        self.retry[j] = 0;
    }

    /// Concludes here the attempts of the lanes `ok` (active, no failing
    /// stage) that are no retry, as [`Run::conclude`] takes an accepted
    /// attempt: their state becomes `xn` and the law `law` there. Returns
    /// those lanes (a retry's outcome is its run's to take).
    #[inline(always)]
    pub(crate) fn accept(
        &mut self,
        ok: &Mask<M>,
        a: &mut StepLanes<M>,
        xn: &Lanes3<M>,
        law: &KeptLanes<M>,
    ) -> Mask<M> {
        let mut at = [0u64; M];
        for j in 0..M {
            at[j] = ok[j] & !self.retry[j];
        }
        let t = a.t_new;
        mask::select_into(&at, &t, &mut self.t);
        for j in 0..M {
            // `at` is 0 or 2⁶⁴ − 1: subtracting it adds 1 where set.
            self.substeps[j] = self.substeps[j].wrapping_sub(at[j]);
            self.fresh[j] |= at[j];
            self.in_lanes[j] &= !at[j];
        }
        self.peaks.note(&at, &t, &law.max_abs_e, &self.settle);
        for k in 0..MAX_STATE_DIM {
            mask::select_into(&at, &xn[k], &mut a.x[k]);
            mask::select_into(&at, &law.e[k], &mut self.now.e[k]);
            mask::select_into(&at, &law.stiffness[k], &mut self.now.stiffness[k]);
            mask::select_into(&at, &law.u[k], &mut self.now.u[k]);
        }
        mask::select_into(&at, &law.max_abs_e, &mut self.now.max_abs_e);
        at
    }

    /// Begins the next substep of the lanes `want` and writes its attempt
    /// into `a` where it is the common case (see the type's docs), by
    /// [`Run::begin`]'s and [`Run::next_attempt`]'s rules. Returns the
    /// lanes begun (nothing is written into the others).
    #[inline(always)]
    pub(crate) fn begin(&mut self, want: &Mask<M>, a: &mut StepLanes<M>) -> Mask<M> {
        let h = self
            .rule
            .step(&self.now.u, &self.now.stiffness, &self.local);
        let mut at = [0u64; M];
        let (mut h_eff, mut t_mid, mut t_new) = ([0.0; M], [0.0; M], [0.0; M]);
        for j in 0..M {
            let t = self.t[j];
            let (lo, hi) = (self.lo[j], self.hi[j]);
            let common = want[j]
                & self.bands_here[j]
                & mask::of(t < self.horizon[j])
                & mask::of(self.left[j] != 0)
                & mask::of(self.span.lo[j] <= t)
                & mask::of(t < self.span.hi[j])
                & mask::of(lo <= t)
                & mask::of(t < hi);
            let t_event = event_time(self.horizon[j], self.span.next[j], self.seg_end[j], t);
            let (h, _) = floored(h[j], t, self.rule.min_step[j]);
            t_new[j] = attempt_end(t, h, t_event);
            h_eff[j] = t_new[j] - t;
            t_mid[j] = t + 0.5 * h_eff[j];
            let inside = mask::of(lo <= t_new[j])
                & mask::of(t_new[j] < hi)
                & mask::of(lo <= t_mid[j])
                & mask::of(t_mid[j] < hi);
            at[j] = common & inside;
        }
        self.span.value_into(&self.now.e, &at, &mut a.w);
        mask::select_into(&at, &h_eff, &mut a.h);
        mask::select_into(&at, &t_mid, &mut a.t_mid);
        mask::select_into(&at, &t_new, &mut a.t_new);
        mask::select_into(&at, &t_mid, &mut a.mid.t);
        mask::select_into(&at, &t_new, &mut a.end.t);
        for j in 0..M {
            // A set lane is 2⁶⁴ − 1: one attempt more, one fewer left.
            self.rk4_steps[j] = self.rk4_steps[j].wrapping_sub(at[j]);
            self.left[j] = self.left[j].wrapping_add(at[j]);
            self.in_lanes[j] |= at[j];
        }
        at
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
    /// The step rule's constants (the one-lane case of [`LaneRuns`]').
    rule: StepRule<1>,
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
    peaks: Peaks<1>,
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
        let rule = StepRule::of_run(ctrl.state_dim(), plant.input_gain_bound(), &plant, s);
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
            rule,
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
                t_max_abs_e_settled: [s.settle_time.min(horizon)],
                ..Peaks::default()
            },
        };
        match start {
            Ok(ev) => {
                run.now = ev.into();
                run.peaks.max_abs_e = [ev.max_abs_e];
                if s.settle_time <= 0.0 {
                    run.peaks.max_abs_e_settled = [ev.max_abs_e];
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
            let column = |v: &[f64; MAX_STATE_DIM]| v.map(|c| [c]);
            let u = column(&[self.now.u[0], self.now.u[1], self.now.u[2]]);
            self.rule.step(&u, &column(&self.now.stiffness), &[local])[0]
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
        runs.rule.set_lane(j, &self.rule);
        runs.horizon[j] = self.horizon;
        runs.settle[j] = self.s.settle_time;
    }

    /// Gives lane `j` of `runs` this run's state, after
    /// [`Run::next_attempt`] wrote its attempt into the lanes.
    #[inline]
    pub(crate) fn store<const M: usize>(&self, runs: &mut LaneRuns<M>, j: usize) {
        runs.active[j] = mask::of(true);
        runs.fresh[j] = 0;
        runs.in_lanes[j] = 0;
        runs.retry[j] = mask::of(self.last_fail.is_some());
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
        if self.last_fail.is_some() {
            // A retry is handed back whatever its outcome.
            return;
        }
        runs.bands_here[j] = mask::of(self.bands_here);
        runs.t[j] = self.t;
        let steps = self.res.rk4_steps;
        // `begin` checks the budget at `max_substeps` and an interrupt at
        // the next count `≡ INTERRUPT_EVERY − 1`.
        let interrupt_at = steps.saturating_add(INTERRUPT_EVERY - 1 - steps % INTERRUPT_EVERY);
        runs.rk4_steps[j] = steps;
        runs.left[j] = self.s.max_substeps.min(interrupt_at).saturating_sub(steps);
        runs.substeps[j] = self.res.substeps;
        runs.peaks.set_lane(j, &self.peaks);
        (runs.lo[j], runs.hi[j]) = self.window;
        runs.seg_end[j] = self.local_end;
        runs.local[j] = self.local;
        runs.span.set_lane(j, self.dist.held_span());
    }

    /// Takes lane `j`'s state back from the lanes (`runs` and the state in
    /// `a`), the substeps accepted there included; an attempt
    /// [`LaneRuns::begin`] wrote is dropped, so the run begins that substep
    /// itself.
    #[inline]
    pub(crate) fn fetch<const M: usize>(&mut self, runs: &LaneRuns<M>, a: &StepLanes<M>, j: usize) {
        self.t = runs.t[j];
        self.x = State::new(a.x[0][j], a.x[1][j], a.x[2][j]);
        self.now = Now::of_lane(&runs.now, j);
        self.res.rk4_steps = runs.rk4_steps[j] - u64::from(mask::set(runs.in_lanes[j]));
        self.res.substeps = runs.substeps[j];
        self.peaks = runs.peaks.lane(j);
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
                let settle = [self.s.settle_time];
                self.peaks
                    .note(&[mask::of(true)], &[t], &[ev.max_abs_e], &settle);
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
        self.res.max_abs_e = p.max_abs_e[0];
        self.res.t_max_abs_e = p.t_max_abs_e[0];
        self.res.max_abs_e_settled = p.max_abs_e_settled[0];
        self.res.t_max_abs_e_settled = p.t_max_abs_e_settled[0];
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

/// Distance from `|t|` to the next larger `f64`: `|t|.next_up() − |t|`,
/// written as the bits' successor so that it vectorises: the same value for
/// every finite `t` (the next bit pattern of a finite `|t|` is its
/// `next_up`), and a NaN, as there, for ±∞ and NaN (which `floored`'s
/// `max` drops).
#[inline(always)]
fn ulp(t: f64) -> f64 {
    let a = t.abs();
    f64::from_bits(a.to_bits() + 1) - a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*).
    struct Gen(u64);

    impl Gen {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
        }

        /// A value of the kinds the step rule meets, specials included.
        fn value(&mut self) -> f64 {
            match self.next() % 8 {
                0 => [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1.0]
                    [self.next() as usize % 6],
                1 => f64::from_bits(self.next()),
                _ => (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 8.0 - 4.0,
            }
        }
    }

    #[test]
    fn ulp_by_the_bits_is_next_up_minus_the_value() {
        let mut g = Gen(0x9e37_79b9_7f4a_7c15);
        let specials = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            f64::MAX,
            -f64::MAX,
            1.0,
            3.5e9,
        ];
        let randoms = (0..20_000).map(|_| f64::from_bits(g.next()));
        for t in specials.into_iter().chain(randoms) {
            let want = t.abs().next_up() - t.abs();
            let got = ulp(t);
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "ulp({t:e}) = {got:e}, next_up gives {want:e}"
            );
        }
        assert!(ulp(f64::INFINITY).is_nan() && ulp(f64::NAN).is_nan());
        assert_eq!(ulp(1.0), f64::EPSILON);
    }

    #[test]
    fn the_step_rule_shortens_the_local_rule_to_the_stiffness_over_the_rate() {
        // g = 2; component 0 free (g·stiffness = 2), component 1 saturated
        // (|u| ≥ 1), component 2 not controlled: λ = 2 + √2·u_max with
        // u_max = min(|u_1|, 1) = 1 for the omni robot.
        let s = SimSettings {
            step: 0.1,
            stiffness: 0.5,
            min_step: 1e-12,
            sample_period: None,
            input_bound: Some(1.0),
            max_substeps: 100,
            settle_time: 0.0,
        };
        let rule = StepRule::of_run(2, 2.0, &Plant::Omni, &s);
        let (u, stiff) = ([[0.5], [-2.0], [9.0]], [[1.0], [3.0], [5.0]]);
        let lam = 2.0 + std::f64::consts::SQRT_2;
        assert_eq!(rule.step(&u, &stiff, &[0.1]), [0.1]);
        assert_eq!(rule.step(&u, &stiff, &[0.2]), [0.5 / lam]);
        // Unbounded, the second component counts: λ = 6 + √2·2.
        let free = StepRule::of_run(
            2,
            2.0,
            &Plant::Omni,
            &SimSettings {
                input_bound: None,
                ..s
            },
        );
        let lam = 6.0 + std::f64::consts::SQRT_2 * 2.0;
        assert_eq!(free.step(&u, &stiff, &[0.1]), [0.5 / lam]);
        // A single integrator adds no drift; NaN rates are never taken.
        let si = Plant::SingleIntegrator {
            gains: State::new(1.0, 1.0, 1.0),
        };
        let rule = StepRule::of_run(3, 2.0, &si, &s);
        let nan = [[f64::NAN]; MAX_STATE_DIM];
        assert_eq!(rule.step(&u, &nan, &[0.1]), [0.1]);
    }

    /// The step rule as the scalar loop wrote it before the lanes (session
    /// 15's `local_stiffness` and `continuous_step`): the oracle.
    fn scalar_rule(
        u: &[f64; 3],
        stiff: &[f64; 3],
        n: usize,
        g: f64,
        p: &Plant,
        s: &SimSettings,
        local: f64,
    ) -> f64 {
        let (mut lam, mut umax) = (0.0f64, 0.0f64);
        for k in 0..n {
            let saturated = s.input_bound.is_some_and(|b| u[k].abs() >= b);
            if !saturated && g * stiff[k] > lam {
                lam = g * stiff[k];
            }
            let uk = s.input_bound.map_or(u[k].abs(), |b| u[k].abs().min(b));
            if uk > umax {
                umax = uk;
            }
        }
        let lam = lam + p.drift_stiffness(umax);
        if lam * local <= s.stiffness {
            local
        } else {
            local.min(s.stiffness / lam)
        }
    }

    #[test]
    fn the_step_rule_in_lanes_gives_each_lane_the_scalar_rules_bits() {
        const M: usize = 4;
        let mut g = Gen(0x1234_5678_9abc_def1);
        let linear = Plant::Linear {
            a: nalgebra::Matrix3::new(0.5, -1.0, 0.0, 0.25, 0.0, 2.0, 0.0, 0.0, -3.0),
            b: nalgebra::Matrix3::identity(),
        };
        let si = Plant::SingleIntegrator {
            gains: State::new(1.0, 2.0, 0.5),
        };
        for plant in [Plant::Omni, si, linear] {
            for _ in 0..2_000 {
                let mut lanes = StepRule::<M>::default();
                let mut rules = Vec::new();
                let (mut u, mut stiff, mut local) = ([[0.0; M]; 3], [[0.0; M]; 3], [0.0; M]);
                for j in 0..M {
                    let s = SimSettings {
                        step: 0.1,
                        stiffness: g.value().abs(),
                        min_step: 1e-12,
                        sample_period: None,
                        input_bound: (g.next() % 2 == 0).then(|| g.value().abs()),
                        max_substeps: 100,
                        settle_time: 0.0,
                    };
                    let n = 1 + g.next() as usize % 3;
                    let gain = g.value().abs();
                    let r = StepRule::of_run(n, gain, &plant, &s);
                    lanes.set_lane(j, &r);
                    rules.push((r, n, gain, s));
                    for k in 0..3 {
                        u[k][j] = g.value();
                        stiff[k][j] = g.value().abs();
                    }
                    local[j] = g.value().abs();
                }
                let got = lanes.step(&u, &stiff, &local);
                for (j, (r, n, gain, s)) in rules.iter().enumerate() {
                    let col = |v: &Lanes3<M>| [[v[0][j]], [v[1][j]], [v[2][j]]];
                    let one = r.step(&col(&u), &col(&stiff), &[local[j]])[0];
                    let row = |v: &Lanes3<M>| [v[0][j], v[1][j], v[2][j]];
                    let want = scalar_rule(&row(&u), &row(&stiff), *n, *gain, &plant, s, local[j]);
                    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
                    assert!(
                        same(got[j], want) && same(one, want),
                        "lane {j}: {} and {one} against {want}",
                        got[j]
                    );
                }
            }
        }
    }
}
