//! Adversaries as proptest strategies (docs/design.md §3.5), and the disturbances
//! they drive.
//!
//! A generated case is a [`CaseInput`]: the initial state as normalised
//! errors `e0 ∈ (−1, 1)` per controlled component (so it lies in `int R(0)`;
//! a quarter of the cases start *just inside* a face or a corner, at
//! `1 − 10^-k`, `k ∈ [1, 7]`), the unknown model parameters (single-integrator
//! gains, the bounds themselves included), and a disturbance **program**: a
//! list of pieces, each held for a duration, of one of three [`Mode`]s:
//!
//! - `Constant(f)`: `w = w̄·f`, `f ∈ [−1, 1]ⁿ` (the `random` adversary is a
//!   sequence of these with random switching times: piecewise constant);
//! - `PushOut`: `w_k = w̄·sign(e_k)` — toward the nearest wall (feedback);
//! - `Chatter { signs, period }`: `w = ±w̄·signs`, the sign flipping every
//!   `period` (the sample period when there is one).
//!
//! `all` mixes the three pure adversaries with programs whose pieces switch
//! between modes. Every `|w|_∞ ≤ w̄` by construction. proptest shrinks e0
//! toward the centre, drops pieces and simplifies modes.

use std::cell::Cell;

use proptest::collection::vec;
use proptest::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::sim::{push_out, HeldSpan, Periods};
use crate::control::{Disturbance, State, MAX_STATE_DIM};

/// Which adversary generates the disturbances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum AdversaryKind {
    /// Piecewise-constant disturbances with random switching times.
    Random,
    /// `w = w̄·sign(e)`: always toward the nearest wall.
    PushOut,
    /// Sign flips every sample period.
    Chatter,
    /// All of the above and programs mixing them.
    All,
}

impl AdversaryKind {
    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            AdversaryKind::Random => "random",
            AdversaryKind::PushOut => "push-out",
            AdversaryKind::Chatter => "chatter",
            AdversaryKind::All => "all",
        }
    }
}

/// One kind of disturbance piece.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", deny_unknown_fields)]
pub enum Mode {
    /// `w = w̄·f` with `f ∈ [−1, 1]` per component.
    Constant(#[serde(deserialize_with = "components")] Vec<f64>),
    /// `w_k = w̄·sign(e_k)` (`+w̄` at `e_k = 0`).
    PushOut,
    /// `w = w̄·signs·(−1)^j` on the `j`-th period of the piece.
    Chatter {
        /// `±1` per component.
        #[serde(deserialize_with = "components")]
        signs: Vec<f64>,
        /// Flip period (s), `> 0`.
        period: f64,
    },
}

/// A per-component list of a case or a counterexample (one entry per
/// controlled component), read with at most [`MAX_STATE_DIM`] entries: a
/// hostile file's list costs the limit, not its length, and is refused with
/// its count.
pub(crate) fn components<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    crate::input::bounded_vec(d, MAX_STATE_DIM, |n| {
        format!("{n} entries exceed the limit {MAX_STATE_DIM} (one per controlled component)")
    })
}

/// A piece of a disturbance program.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Piece {
    /// How long it lasts (s); the last piece lasts to the horizon.
    pub duration: f64,
    /// What it does.
    pub mode: Mode,
}

/// One generated case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseInput {
    /// Initial normalised errors, one per controlled component, in `(−1, 1)`.
    #[serde(deserialize_with = "components")]
    pub e0: Vec<f64>,
    /// Single-integrator gains (empty for the other models).
    #[serde(deserialize_with = "components")]
    pub gains: Vec<f64>,
    /// The disturbance program.
    pub program: Vec<Piece>,
}

/// What a case may range over for one agent.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSpace {
    /// Controlled components (tube dimensions + heading).
    pub n: usize,
    /// Tube (position) dimensions.
    pub pos_dim: usize,
    /// The horizon (s).
    pub horizon: f64,
    /// The simulation step (s): the shortest switching time considered.
    pub step: f64,
    /// The sample period, if the loop is sampled.
    pub sample_period: Option<f64>,
    /// Single-integrator gain bounds, if that is the model.
    pub gain_bounds: Option<(f64, f64)>,
    /// The adversary.
    pub adversary: AdversaryKind,
}

fn coordinate() -> BoxedStrategy<f64> {
    prop_oneof![
        3 => -0.999f64..=0.999,
        1 => near_wall(),
    ]
    .boxed()
}

/// `±(1 − 10^-k)`, `k ∈ [1, 7]`: just inside a wall.
fn near_wall() -> BoxedStrategy<f64> {
    (any::<bool>(), 1.0f64..=7.0)
        .prop_map(|(neg, k)| {
            let v = 1.0 - 10f64.powf(-k);
            if neg {
                -v
            } else {
                v
            }
        })
        .boxed()
}

fn initial_errors(n: usize) -> BoxedStrategy<Vec<f64>> {
    prop_oneof![
        3 => vec(coordinate(), n),
        1 => vec(near_wall(), n),
    ]
    .boxed()
}

fn gains(space: &CaseSpace) -> BoxedStrategy<Vec<f64>> {
    match space.gain_bounds {
        None => Just(Vec::new()).boxed(),
        Some((lo, hi)) if lo == hi => Just(vec![lo; space.pos_dim]).boxed(),
        Some((lo, hi)) => vec(
            prop_oneof![1 => Just(lo), 1 => Just(hi), 2 => lo..=hi],
            space.pos_dim,
        )
        .boxed(),
    }
}

fn fraction() -> BoxedStrategy<f64> {
    prop_oneof![2 => Just(1.0), 2 => Just(-1.0), 1 => -1.0f64..=1.0].boxed()
}

fn sign() -> BoxedStrategy<f64> {
    prop_oneof![Just(1.0), Just(-1.0)].boxed()
}

/// A duration, log-uniform between `10·step` and the horizon.
fn duration(space: &CaseSpace) -> BoxedStrategy<f64> {
    let lo = (10.0 * space.step).min(space.horizon).log10();
    let hi = space.horizon.log10();
    if hi <= lo {
        return Just(space.horizon).boxed();
    }
    (lo..=hi).prop_map(|u| 10f64.powf(u)).boxed()
}

fn constant(n: usize) -> BoxedStrategy<Mode> {
    vec(fraction(), n).prop_map(Mode::Constant).boxed()
}

fn chatter(space: &CaseSpace) -> BoxedStrategy<Mode> {
    let period: BoxedStrategy<f64> = match space.sample_period {
        Some(h) => (1u32..=4).prop_map(move |m| m as f64 * h).boxed(),
        None => {
            let lo = space.step.log10();
            let hi = (100.0 * space.step).min(space.horizon).log10().max(lo);
            (lo..=hi).prop_map(|u| 10f64.powf(u)).boxed()
        }
    };
    (vec(sign(), space.n), period)
        .prop_map(|(signs, period)| Mode::Chatter { signs, period })
        .boxed()
}

fn program(space: &CaseSpace) -> BoxedStrategy<Vec<Piece>> {
    let whole = space.horizon;
    let random = vec((duration(space), constant(space.n)), 1..=24)
        .prop_map(|ps| {
            ps.into_iter()
                .map(|(duration, mode)| Piece { duration, mode })
                .collect()
        })
        .boxed();
    let push = Just(vec![Piece {
        duration: whole,
        mode: Mode::PushOut,
    }])
    .boxed();
    let chat = chatter(space)
        .prop_map(move |mode| {
            vec![Piece {
                duration: whole,
                mode,
            }]
        })
        .boxed();
    match space.adversary {
        AdversaryKind::Random => random,
        AdversaryKind::PushOut => push,
        AdversaryKind::Chatter => chat,
        AdversaryKind::All => {
            let any_mode = prop_oneof![constant(space.n), Just(Mode::PushOut), chatter(space)];
            let mixed = vec((duration(space), any_mode), 1..=12)
                .prop_map(|ps| {
                    ps.into_iter()
                        .map(|(duration, mode)| Piece { duration, mode })
                        .collect()
                })
                .boxed();
            prop_oneof![push, random, chat, mixed].boxed()
        }
    }
}

/// The strategy of one agent's cases.
pub fn case_strategy(space: &CaseSpace) -> BoxedStrategy<CaseInput> {
    (initial_errors(space.n), gains(space), program(space))
        .prop_map(|(e0, gains, program)| CaseInput { e0, gains, program })
        .boxed()
}

/// A disturbance program played in closed loop.
#[derive(Debug, Clone)]
pub struct ProgramDisturbance {
    starts: Vec<f64>,
    modes: Vec<Mode>,
    wbar: f64,
    n: usize,
    /// A run past this instant is ended unfinished (`falsify --time-limit`).
    deadline: Option<std::time::Instant>,
    /// `starts` is sorted (then [`ProgramDisturbance::started`] may start
    /// from `cursor`; a hostile replay file's may not be).
    sorted: bool,
    /// The last [`ProgramDisturbance::started`] count: runs ask for
    /// non-decreasing times, so it usually still holds.
    cursor: Cell<usize>,
    /// The last chatter period found: piece, index `j` and its span
    /// `[start + j·p, start + (j+1)·p)` as [`chatter_index`] computes it.
    flip: Cell<(usize, u64, f64, f64)>,
    /// The last [`Held`] span found (sorted programs only).
    held: Cell<Held>,
}

/// A span `[lo, hi)` of times over which a sorted program is in one piece
/// and, in a chatter piece, in one period (`lo ≤ t < hi` is the test
/// [`ProgramDisturbance::started`] and [`ProgramDisturbance::chatter`] make
/// on both): `at` and `next_switch` answer the same there, so they are
/// answered from it. `w` is the value, unless `push` (a push-out piece,
/// whose value depends on the errors); `next` is `next_switch`'s answer;
/// `periods`, in a chatter piece, the spans that follow
/// ([`HeldSpan::following`]).
#[derive(Debug, Clone, Copy)]
struct Held {
    lo: f64,
    hi: f64,
    w: State,
    push: bool,
    next: f64,
    periods: Option<Periods>,
}

impl Held {
    /// `w` and `next` at one time only (`lo ≤ t < hi` is false for every
    /// `t`).
    fn once(w: State, next: f64) -> Held {
        Held {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            w,
            push: false,
            next,
            periods: None,
        }
    }
}

impl ProgramDisturbance {
    /// Plays `program` with bound `w̄` on `n` components.
    pub fn new(program: &[Piece], wbar: f64, n: usize) -> ProgramDisturbance {
        let mut starts = Vec::with_capacity(program.len());
        let mut t = 0.0;
        for p in program {
            starts.push(t);
            t += p.duration;
        }
        let starts_sorted = starts.windows(2).all(|w| w[0] <= w[1]);
        ProgramDisturbance {
            starts,
            modes: program.iter().map(|p| p.mode.clone()).collect(),
            wbar,
            n,
            deadline: None,
            sorted: starts_sorted,
            cursor: Cell::new(0),
            flip: Cell::new((usize::MAX, 0, f64::NAN, f64::NAN)),
            held: Cell::new(Held::once(State::zeros(), f64::NAN)),
        }
    }

    /// The same disturbance, whose runs end unfinished past `deadline`
    /// ([`Disturbance::interrupted`]).
    pub fn until(mut self, deadline: Option<std::time::Instant>) -> ProgramDisturbance {
        self.deadline = deadline;
        self
    }

    #[inline]
    fn piece(&self, t: f64) -> Option<usize> {
        self.started(t).checked_sub(1)
    }

    /// How many pieces have started by `t`:
    /// `starts.partition_point(|&s| s <= t)`, trying the last count and the
    /// next one first when `starts` is sorted (the count is then the one
    /// index at which `s <= t` turns false, whichever way it is found).
    #[inline]
    fn started(&self, t: f64) -> usize {
        let starts = &self.starts;
        let holds =
            |i: usize| (i == 0 || starts[i - 1] <= t) && (i == starts.len() || t < starts[i]);
        let c = self.cursor.get();
        if self.sorted && c <= starts.len() {
            if holds(c) {
                return c;
            }
            if c < starts.len() && holds(c + 1) {
                self.cursor.set(c + 1);
                return c + 1;
            }
        }
        let i = starts.partition_point(|&s| s <= t);
        self.cursor.set(i);
        i
    }

    /// [`chatter_index`] of piece `piece` (period `period`) at `t`, from the
    /// last one found while `t` stays in its span: the index is the one `j`
    /// with `start + j·p ≤ t < start + (j+1)·p` (both sides computed as
    /// there, and increasing in `j`), so the answer is the same.
    #[inline]
    fn chatter(&self, piece: usize, period: f64, t: f64) -> u64 {
        let (p, j, lo, hi) = self.flip.get();
        if p == piece && lo <= t && t < hi {
            return j;
        }
        let s = self.starts[piece];
        let j = chatter_index(s, period, t);
        self.flip
            .set((piece, j, s + j as f64 * period, s + (j + 1) as f64 * period));
        j
    }

    /// `w` at `t` in piece `i` (`None`: before the first piece).
    fn value(&self, i: Option<usize>, t: f64, e: &[f64; MAX_STATE_DIM]) -> State {
        let mut w = State::zeros();
        let Some(i) = i else { return w };
        match &self.modes[i] {
            Mode::Constant(f) => {
                for k in 0..self.n.min(f.len()) {
                    w[k] = self.wbar * f[k].clamp(-1.0, 1.0);
                }
            }
            Mode::PushOut => w = self.push_out(e),
            Mode::Chatter { signs, period } => {
                w = self.chatter_value(signs, self.chatter(i, *period, t));
            }
        }
        w
    }

    /// `w` in period `j` of a chatter piece of `signs`.
    fn chatter_value(&self, signs: &[f64], j: u64) -> State {
        let mut w = State::zeros();
        let s = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
        for k in 0..self.n.min(signs.len()) {
            w[k] = self.wbar * s * signs[k].clamp(-1.0, 1.0);
        }
        w
    }

    /// The periods of chatter piece `piece` after period `j`, as far as
    /// [`chatter_index`] is sure to answer the period whose span holds a
    /// time (see [`Periods`]).
    fn periods(&self, piece: usize, signs: &[f64], period: f64, j: u64) -> Option<Periods> {
        let start = self.starts[piece];
        let end = self.starts.get(piece + 1).copied().unwrap_or(f64::INFINITY);
        // Up to period `last`, `|start|/p + last ≤ 2⁴⁰`: the sums
        // `start + j·p` and the quotient `(t − start)/p` are then within
        // 2⁻¹¹ periods of their exact values, so for a `t` of period `j`'s
        // span [`chatter_index`]'s quotient is `j` or `j ± 1`, its fix-up
        // loops end by their tests, and it answers `j`.
        const FAR: f64 = (1u64 << 40) as f64;
        let room = FAR - start.abs() / period;
        if !(period > 0.0 && period.is_finite() && start.is_finite() && room >= 1.0) {
            return None;
        }
        Some(Periods {
            start,
            period,
            piece: (start, end),
            w: [self.chatter_value(signs, 0), self.chatter_value(signs, 1)],
            j,
            last: room as u64,
        })
    }

    /// `w_k = w̄·sign(e_k)` (`+w̄` at 0).
    #[inline]
    fn push_out(&self, e: &[f64; MAX_STATE_DIM]) -> State {
        push_out(self.wbar, self.n, e)
    }

    /// `next_switch` at `t`, computed.
    fn switch_after(&self, t: f64) -> f64 {
        let i = self.started(t);
        let next_piece = self.starts.get(i).copied().unwrap_or(f64::INFINITY);
        let flip = match i.checked_sub(1).map(|j| (j, &self.modes[j])) {
            Some((j, Mode::Chatter { period, .. })) => {
                let s = self.starts[j];
                s + (self.chatter(j, *period, t) + 1) as f64 * period
            }
            _ => f64::INFINITY,
        };
        next_piece.min(flip)
    }

    /// The [`Held`] span at `t`: the last one if it holds `t`, else
    /// [`ProgramDisturbance::find_held`]'s.
    #[inline]
    fn held_at(&self, t: f64, e: &[f64; MAX_STATE_DIM]) -> Held {
        let last = self.held.get();
        if last.lo <= t && t < last.hi {
            return last;
        }
        self.find_held(t, e)
    }

    /// The [`Held`] span holding `t`, kept when the program is sorted and
    /// `t` lies in a span of its pieces and periods (else one holding only
    /// `t`, and nothing is kept).
    #[inline(never)]
    fn find_held(&self, t: f64, e: &[f64; MAX_STATE_DIM]) -> Held {
        let i = self.piece(t);
        let w = self.value(i, t, e);
        let next = self.switch_after(t);
        if !self.sorted {
            return Held::once(w, next);
        }
        // The piece's span: `started(t)` is the count `c` exactly there.
        let c = i.map_or(0, |i| i + 1);
        let mut lo = i.map_or(f64::NEG_INFINITY, |i| self.starts[i]);
        let mut hi = self.starts.get(c).copied().unwrap_or(f64::INFINITY);
        let mut push = false;
        let mut periods = None;
        match i.map(|i| (i, &self.modes[i])) {
            Some((_, Mode::PushOut)) => push = true,
            Some((i, Mode::Chatter { signs, period })) => {
                // `value` and `switch_after` have just found `t`'s period.
                let (_, j, flo, fhi) = self.flip.get();
                if !(flo <= t && t < fhi) {
                    return Held::once(w, next);
                }
                lo = lo.max(flo);
                hi = hi.min(fhi);
                periods = self.periods(i, signs, *period, j);
            }
            _ => {}
        }
        if !(lo <= t && t < hi) {
            return Held::once(w, next);
        }
        let held = Held {
            lo,
            hi,
            w,
            push,
            next,
            periods,
        };
        self.held.set(held);
        held
    }
}

/// The index `j ≥ 0` of the chatter period containing `t` (so that
/// `start + j·p ≤ t < start + (j+1)·p` in floating point).
///
/// The quotient is within a period or two of the answer, so each fix-up
/// loop runs once or twice. The work is bounded for any input (a
/// regression file's period can be tiny, `t` infinite): the index is at
/// most 2⁵³, where `j` is still exact in `f64` and `j + 1` cannot
/// overflow, and each loop stops after 64 steps, where the sums
/// `start + j·p` no longer move at `t`'s resolution.
fn chatter_index(start: f64, period: f64, t: f64) -> u64 {
    /// More fix-up steps than an exact quotient's rounding ever needs.
    const FIXUPS: usize = 64;
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2^53
    let q = ((t - start) / period).floor();
    let mut j = if q.is_nan() {
        0
    } else {
        q.clamp(0.0, EXACT) as u64
    };
    for _ in 0..FIXUPS {
        if !(j > 0 && start + j as f64 * period > t) {
            break;
        }
        j -= 1;
    }
    for _ in 0..FIXUPS {
        if !(j < 1 << 53 && start + (j + 1) as f64 * period <= t) {
            break;
        }
        j += 1;
    }
    j
}

impl Disturbance for ProgramDisturbance {
    #[inline]
    fn at(&mut self, t: f64, e: &[f64; MAX_STATE_DIM]) -> State {
        let held = self.held_at(t, e);
        if held.push {
            self.push_out(e)
        } else {
            held.w
        }
    }

    fn interrupted(&self) -> bool {
        self.deadline
            .is_some_and(|d| std::time::Instant::now() >= d)
    }

    #[inline]
    fn next_switch(&self, t: f64) -> f64 {
        let last = self.held.get();
        if last.lo <= t && t < last.hi {
            last.next
        } else {
            self.switch_after(t)
        }
    }

    /// The last [`Held`] span: `at` and `next_switch` answer from it there.
    fn held_span(&self) -> Option<HeldSpan> {
        let h = self.held.get();
        Some(HeldSpan {
            lo: h.lo,
            hi: h.hi,
            w: h.w,
            push_out: h.push.then_some((self.wbar, self.n)),
            next: h.next,
            periods: h.periods,
        })
    }
}

/// One point of a realised disturbance trace: `w` from `t` until the next
/// point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TracePoint {
    /// From this time (s).
    pub t: f64,
    /// The value, one entry per controlled component.
    #[serde(deserialize_with = "components")]
    pub w: Vec<f64>,
}

/// Records what another disturbance did: a point whenever the value changes
/// or a declared switch time is reached, so that playing the trace back
/// ([`TraceDisturbance`]) gives the simulator the same substep grid and the
/// same violation at the same time (see `property-tests/`).
#[derive(Debug, Clone)]
pub struct Recording<D> {
    inner: D,
    n: usize,
    pending: f64,
    /// The trace so far.
    pub trace: Vec<TracePoint>,
}

impl<D: Disturbance> Recording<D> {
    /// Records `inner` on `n` components.
    pub fn new(inner: D, n: usize) -> Recording<D> {
        Recording {
            inner,
            n,
            pending: f64::NEG_INFINITY,
            trace: Vec::new(),
        }
    }
}

impl<D: Disturbance> Recording<D> {
    /// The trace, ended with the last switch time that was declared but not
    /// reached (the simulator's last substep ended on or before it; playing it
    /// back needs the same event so the last substeps, and the violation time,
    /// come out the same).
    pub fn finish(mut self) -> Vec<TracePoint> {
        if let Some(last) = self.trace.last() {
            if self.pending.is_finite() && self.pending > last.t {
                let w = last.w.clone();
                self.trace.push(TracePoint { t: self.pending, w });
            }
        }
        self.trace
    }
}

impl<D: Disturbance> Disturbance for Recording<D> {
    fn at(&mut self, t: f64, e: &[f64; MAX_STATE_DIM]) -> State {
        let w = self.inner.at(t, e);
        let wv: Vec<f64> = (0..self.n).map(|k| w[k]).collect();
        let changed = self.trace.last().is_none_or(|p| p.w != wv);
        if changed || t >= self.pending {
            self.trace.push(TracePoint { t, w: wv });
        }
        self.pending = self.inner.next_switch(t);
        w
    }

    fn next_switch(&self, t: f64) -> f64 {
        self.inner.next_switch(t)
    }
}

/// Plays back a recorded trace (open loop).
#[derive(Debug, Clone)]
pub struct TraceDisturbance {
    trace: Vec<TracePoint>,
}

impl TraceDisturbance {
    /// Plays `trace` (sorted by time).
    pub fn new(trace: Vec<TracePoint>) -> TraceDisturbance {
        TraceDisturbance { trace }
    }
}

impl Disturbance for TraceDisturbance {
    fn at(&mut self, t: f64, _e: &[f64; MAX_STATE_DIM]) -> State {
        let i = self.trace.partition_point(|p| p.t <= t);
        let mut w = State::zeros();
        if let Some(p) = i.checked_sub(1).map(|j| &self.trace[j]) {
            for (k, &v) in p.w.iter().enumerate().take(MAX_STATE_DIM) {
                w[k] = v;
            }
        }
        w
    }

    fn next_switch(&self, t: f64) -> f64 {
        let i = self.trace.partition_point(|p| p.t <= t);
        self.trace.get(i).map_or(f64::INFINITY, |p| p.t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chatter_index_is_exact_and_bounded_on_hostile_periods() {
        // Exact where the periods are representable: start + j·p ≤ t < start + (j+1)·p.
        for (start, p, t) in [
            (0.0, 0.25, 1.0),
            (0.1, 0.1, 0.7),
            (2.0, 1e-3, 2.9995),
            (1.0, 0.5, 0.2),
        ] {
            let j = chatter_index(start, p, t);
            assert!(j == 0 || start + j as f64 * p <= t, "{start} {p} {t}: {j}");
            assert!(start + (j + 1) as f64 * p > t, "{start} {p} {t}: {j}");
        }
        // A period far below t's resolution, an infinite or NaN time: an answer, at once.
        assert_eq!(chatter_index(0.0, 1e-300, 1.0), 1 << 53);
        assert_eq!(chatter_index(0.0, 1e-3, f64::INFINITY), 1 << 53);
        assert_eq!(chatter_index(0.0, 1e-3, f64::NAN), 0);
        let j = chatter_index(1e6, 1e-20, 1e6 + 1e-6);
        assert!(j <= 1 << 53);
    }
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;

    fn space(adversary: AdversaryKind) -> CaseSpace {
        CaseSpace {
            n: 3,
            pos_dim: 3,
            horizon: 100.0,
            step: 1e-3,
            sample_period: None,
            gain_bounds: Some((0.8, 1.2)),
            adversary,
        }
    }

    #[test]
    fn generated_cases_respect_every_bound() {
        let mut runner = TestRunner::deterministic();
        for kind in [
            AdversaryKind::Random,
            AdversaryKind::PushOut,
            AdversaryKind::Chatter,
            AdversaryKind::All,
        ] {
            let s = space(kind);
            let strat = case_strategy(&s);
            let mut near = 0;
            for _ in 0..200 {
                let c = strat.new_tree(&mut runner).unwrap().current();
                assert_eq!(c.e0.len(), 3);
                assert!(c.e0.iter().all(|e| e.abs() < 1.0), "{:?}", c.e0);
                near += usize::from(c.e0.iter().any(|e| e.abs() > 0.999));
                assert!(c.gains.iter().all(|g| (0.8..=1.2).contains(g)));
                assert!(!c.program.is_empty());
                for p in &c.program {
                    assert!(p.duration > 0.0);
                    match (&p.mode, kind) {
                        (Mode::Constant(f), AdversaryKind::Random | AdversaryKind::All) => {
                            assert!(f.iter().all(|x| x.abs() <= 1.0))
                        }
                        (Mode::PushOut, AdversaryKind::PushOut | AdversaryKind::All) => {}
                        (
                            Mode::Chatter { period, .. },
                            AdversaryKind::Chatter | AdversaryKind::All,
                        ) => {
                            assert!(*period >= 1e-3)
                        }
                        (m, k) => panic!("mode {m:?} from adversary {k:?}"),
                    }
                }
            }
            assert!(
                near > 10,
                "{kind:?}: cases just inside a wall are generated ({near})"
            );
        }
    }

    #[test]
    fn push_out_points_toward_the_nearest_wall_and_chatter_flips() {
        let mut d = ProgramDisturbance::new(
            &[Piece {
                duration: 1.0,
                mode: Mode::PushOut,
            }],
            0.1,
            2,
        );
        let w = d.at(0.0, &[0.3, -0.2, 0.0]);
        assert_eq!((w[0], w[1], w[2]), (0.1, -0.1, 0.0));
        let prog = [
            Piece {
                duration: 1.0,
                mode: Mode::Constant(vec![0.5, -1.0]),
            },
            Piece {
                duration: 1.0,
                mode: Mode::Chatter {
                    signs: vec![1.0, -1.0],
                    period: 0.25,
                },
            },
        ];
        let mut d = ProgramDisturbance::new(&prog, 0.2, 2);
        assert_eq!(d.at(0.5, &[0.0; 3]), State::new(0.1, -0.2, 0.0));
        assert_eq!(d.next_switch(0.5), 1.0);
        assert_eq!(d.at(1.0, &[0.0; 3]), State::new(0.2, -0.2, 0.0));
        assert_eq!(d.next_switch(1.0), 1.25);
        assert_eq!(d.at(1.25, &[0.0; 3]), State::new(-0.2, 0.2, 0.0));
        assert_eq!(d.at(1.6, &[0.0; 3]), State::new(0.2, -0.2, 0.0));
        // The last piece lasts forever.
        assert_eq!(d.next_switch(5.0), 5.0 + 0.25 - (5.0f64 - 1.0) % 0.25);
    }

    #[test]
    fn a_recorded_trace_plays_back_the_same_values_and_switches() {
        let prog = [
            Piece {
                duration: 0.3,
                mode: Mode::PushOut,
            },
            Piece {
                duration: 0.3,
                mode: Mode::Constant(vec![1.0]),
            },
        ];
        let mut rec = Recording::new(ProgramDisturbance::new(&prog, 0.1, 1), 1);
        let times = [0.0, 0.1, 0.2, 0.3, 0.4, 0.6];
        let errs = [0.5, -0.5, -0.5, 0.0, 0.0, 0.0];
        let got: Vec<State> = times
            .iter()
            .zip(errs)
            .map(|(&t, e)| rec.at(t, &[e, 0.0, 0.0]))
            .collect();
        let trace = rec.finish();
        let mut play = TraceDisturbance::new(trace.clone());
        for (t, w) in times.iter().zip(&got) {
            assert_eq!(play.at(*t, &[0.0; 3]), *w);
        }
        let ts: Vec<f64> = trace.iter().map(|p| p.t).collect();
        // 0.2 repeats 0.1's value; the last piece lasts forever, so 0.6 is no switch.
        assert_eq!(ts, vec![0.0, 0.1, 0.3]);
        assert_eq!(play.next_switch(0.1), 0.3);
    }

    fn piece(duration: f64, mode: Mode) -> Piece {
        Piece { duration, mode }
    }

    fn chatter(signs: &[f64], period: f64) -> Mode {
        Mode::Chatter {
            signs: signs.to_vec(),
            period,
        }
    }

    /// The kept spans change no answer: one program asked along a run's
    /// times (steps of several lengths, landing on switches, going back,
    /// in and out of zero-length, push-out and chatter pieces) answers as a
    /// fresh copy asked once, which keeps nothing before it answers.
    #[test]
    fn held_spans_answer_as_a_fresh_program() {
        let chatter = |period: f64| chatter(&[1.0, -0.5, 0.25], period);
        let programs = [
            vec![
                piece(0.3, Mode::Constant(vec![0.5, -1.0, 2.0])),
                piece(0.0, Mode::PushOut),
                piece(0.25, chatter(0.07)),
                piece(0.2, Mode::PushOut),
                piece(0.1, chatter(1e-3)),
                piece(0.4, Mode::Constant(vec![-0.25])),
            ],
            // Unsorted (a replay file's may be): nothing is kept.
            vec![
                piece(0.5, chatter(0.1)),
                piece(-0.4, Mode::PushOut),
                piece(0.3, Mode::Constant(vec![1.0, 1.0])),
            ],
            vec![piece(2.0, chatter(0.0301))],
        ];
        let mut times = Vec::new();
        let mut t = 0.0f64;
        let mut k = 0u64;
        while t < 1.5 {
            times.push(t);
            k = k
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            t += [1e-3, 7e-3, 0.05, 0.0][(k >> 62) as usize];
        }
        times.extend([0.3, 0.55, 0.2, 0.75, 0.85, 1.25, 5.0, f64::NAN, -1.0]);
        for (p, prog) in programs.iter().enumerate() {
            let mut kept = ProgramDisturbance::new(prog, 0.2, 3);
            for (i, &t) in times.iter().enumerate() {
                let e = [0.5 - (i % 3) as f64 * 0.5, -0.25, (i % 2) as f64 - 0.5];
                let mut fresh = ProgramDisturbance::new(prog, 0.2, 3);
                let (w, next) = (kept.at(t, &e), kept.next_switch(t));
                let (w0, next0) = (fresh.at(t, &e), fresh.next_switch(t));
                let bits = |w: State| w.map(f64::to_bits);
                assert_eq!(bits(w), bits(w0), "program {p}, w at {t}");
                assert_eq!(
                    next.to_bits(),
                    next0.to_bits(),
                    "program {p}, switch after {t}"
                );
                // next_switch alone, as a run asks it after at.
                let fresh = ProgramDisturbance::new(prog, 0.2, 3);
                assert_eq!(next.to_bits(), fresh.next_switch(t).to_bits(), "{p} {t}");
            }
        }
    }

    /// The spans a held chatter period says follow it
    /// ([`HeldSpan::following`], what the stepping in lanes moves on to
    /// without asking) are the spans, values and switches a fresh copy of
    /// the program answers at their times, up to the piece's end; a period
    /// whose sums round (tiny against its start) promises none.
    #[test]
    fn following_periods_answer_as_a_fresh_program() {
        let chatter = |period: f64| chatter(&[1.0, -0.5, 2.0], period);
        let e = [0.25, -0.5, 0.0];
        let bits = |w: State| w.map(f64::to_bits);
        // (program, time in the chatter piece to start at, periods to walk).
        let cases = [
            (
                vec![piece(0.3, Mode::PushOut), piece(0.25, chatter(0.07))],
                0.31,
                10,
            ),
            (
                vec![piece(0.1, chatter(1e-3)), piece(0.4, Mode::PushOut)],
                0.0,
                200,
            ),
            (
                vec![
                    piece(0.7, Mode::Constant(vec![1.0])),
                    piece(1e9, chatter(0.0301)),
                ],
                0.7,
                500,
            ),
            (
                vec![piece(1.0, Mode::PushOut), piece(1.0, chatter(3e-12))],
                1.0,
                300,
            ),
            (
                vec![
                    piece(0.3, chatter(0.1)),
                    piece(0.0, chatter(0.2)),
                    piece(0.3, chatter(0.1)),
                ],
                0.35,
                10,
            ),
        ];
        for (c, (prog, t0, walk)) in cases.iter().enumerate() {
            let mut kept = ProgramDisturbance::new(prog, 0.2, 3);
            kept.at(*t0, &e);
            let mut span = kept.held_span().expect("a program keeps spans");
            assert!(span.periods.is_some(), "case {c}: a chatter period");
            let mut walked = 0;
            while let Some(next) = span.following() {
                assert_eq!(next.lo.to_bits(), span.hi.to_bits(), "case {c}: contiguous");
                if next.lo >= next.hi {
                    // Only where the piece ends.
                    let end = next.periods.expect("periods").piece.1;
                    assert_eq!(next.hi, end, "case {c}: empty before the piece's end");
                    break;
                }
                for t in [next.lo, 0.5 * (next.lo + next.hi), next.hi.next_down()] {
                    if !(next.lo <= t && t < next.hi) {
                        continue;
                    }
                    let mut fresh = ProgramDisturbance::new(prog, 0.2, 3);
                    let w = fresh.at(t, &e);
                    assert_eq!(bits(w), bits(next.value(&e)), "case {c}: w at {t}");
                    assert_eq!(
                        fresh.next_switch(t).to_bits(),
                        next.next.to_bits(),
                        "{c} {t}"
                    );
                    let f = fresh.held_span().expect("kept");
                    assert_eq!(
                        (f.lo, f.hi, f.w, f.next),
                        (next.lo, next.hi, next.w, next.next)
                    );
                    assert_eq!(f.periods.map(|p| p.j), next.periods.map(|p| p.j), "{c} {t}");
                    // The kept copy, asked along the walk, answers the same.
                    assert_eq!(bits(kept.at(t, &e)), bits(w), "case {c}: kept at {t}");
                }
                span = next;
                walked += 1;
                if walked == *walk {
                    break;
                }
            }
            assert!(walked > 0, "case {c}: walked no period");
        }
        // Periods whose sums round at their start: nothing follows.
        for period in [1e-13, 1e-300] {
            let prog = [piece(1.0, Mode::PushOut), piece(1.0, chatter(period))];
            let mut d = ProgramDisturbance::new(&prog, 0.2, 3);
            d.at(1.0, &e);
            let span = d.held_span().expect("kept");
            assert!(span.following().is_none(), "period {period}");
        }
    }
}
