//! UNTRUSTED. Many simulations at once, one per SIMD lane (issue 26).
//!
//! One run of the closed loop is a dependency chain: each RK4 stage needs
//! the previous one, and each substep the one before it. A campaign,
//! though, has many independent runs. [`simulate_lanes`] advances up to
//! [`LANES`] of them together: each keeps its own stepping state
//! ([`super::run::Run`]: time, step, segment, disturbance, sample times,
//! halving), and the arithmetic of one RK4 attempt — the three stage
//! evaluations of the law, the plant's right-hand side, the end state and
//! the law there — is done for all of them in structure-of-arrays form
//! ([`StepLanes`], `v[k][j]` = component `k` of lane `j`). The loops run
//! across lanes, so the compiler vectorises them and the lanes' dependency
//! chains overlap: two lanes per SSE2 register on the baseline x86-64
//! target the crate is built for, four with AVX2 and eight with AVX-512,
//! the kernel being chosen at run time ([`Kernel`]). The bands (Horner's
//! scheme and `1/r`) are evaluated in the lanes, and so is a continuous
//! run's common-case substep ([`LaneRuns`]: the step rule, the event cut,
//! the stage times, the first stage, the accept and the largest errors), so
//! the kernel ([`run_lanes`]) steps its lanes attempt after attempt and
//! returns only when a lane needs its [`Run`] (a new segment or disturbance
//! span, a failing stage and its halving, a sample, the horizon, a budget or
//! interrupt check). That lane's run takes its state back, takes that
//! substep as it would alone, and gives the state back; the other lanes'
//! attempts wait in the lanes.
//!
//! **Every lane gets the same bits as the run alone.** The lane kernel does,
//! per lane, exactly the IEEE operations of the scalar step in the same
//! order (Rust never contracts `a * b + c` into a fused multiply-add; the
//! law's `ε` of [`super::fast`] is elementwise, each lane choosing its
//! series or logarithm by its own `e`, and so is the omni
//! robot's `sin_cos`, [`super::trig::sin_cos_n`], vectorised across the
//! lanes, at a substep's first stage, and the other three stages' by angle
//! addition from it, [`super::trig::Heading::near`], each lane choosing
//! the full `sin_cos` by its own heading change), and [`super::simulate`] *is* the
//! one-lane case of the same kernel and the same [`super::run::Run`]. So a
//! campaign's reports and certificates do not depend on which runs shared a
//! batch, on the number of lanes or on the thread count
//! (`tests/simulator_bits.rs` compares batched with scalar runs bit for
//! bit, and the scalar runs with digests recorded before the lanes
//! existed, recorded again once when session 15 changed the arithmetic).
//!
//! **One kernel per plant model.** The kernel's loop is compiled once for
//! each model's right-hand side ([`Rhs`]: the single integrator, the omni
//! robot, the linear plant), so its four evaluations per attempt do not
//! branch on the model and each model's loop allocates its registers for
//! its own arithmetic. A stage takes the part of `ẋ` that needs only its
//! state (the omni robot's rotation) before its law, which does not wait
//! for it. Neither changes an operation.
//!
//! A lane's run fails at the first of its stages (or its end) that leaves
//! the tube, as alone; the kernel still computes that lane's later stages
//! (with meaningless values that are then ignored), since the other lanes
//! need them. A lane whose run ends takes the next run from the caller's
//! queue; once the queue is empty and half the lanes are idle, the runs
//! left go on in half as many lanes (8, 4, 2, 1).

use super::dynamics::Plant;
use super::fast::{first_exit, lane, law_lanes, BandLanes, GainLanes, KeptLanes, Lanes3};
use super::run::{LaneRuns, Now, Run, StepLanes, StepResult};
use super::sim::{Disturbance, SimResult, SimSettings};
use super::trig::Heading;
use super::{State, TubeController, TubeExit, MAX_STATE_DIM};

/// The most runs advanced together by [`simulate_lanes`]: one AVX-512
/// register per row. How many a CPU runs is [`Kernel::lanes`].
pub const LANES: usize = 8;

/// The instruction set the lane kernel is compiled for, chosen at run time
/// ([`Kernel::detect`], through `pulp`'s safe dispatch: the crate itself
/// has no `unsafe`). The crate is built for baseline x86-64 (SSE2, two
/// `f64` per register), where wider rows spill; on a CPU with AVX2 or
/// AVX-512 the same kernel, inlined into a function compiled for those
/// instructions, runs 4 or 8 lanes. The bits are the same on every kernel:
/// no fused multiply-add is formed (Rust never contracts `a * b + c`),
/// division and square root are IEEE on every width, and `sin_cos` is
/// [`super::trig`]'s, elementwise IEEE arithmetic (`tests/simulator_bits.rs`
/// runs every kernel the CPU has against the golden digests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kernel {
    /// Baseline target, 2 lanes.
    Baseline,
    /// AVX2 and FMA (x86-64-v3), 4 lanes.
    Avx2,
    /// AVX-512 (x86-64-v4), 8 lanes.
    Avx512,
}

static ARCH: std::sync::LazyLock<pulp::Arch> = std::sync::LazyLock::new(pulp::Arch::new);

impl Kernel {
    /// The widest kernel this CPU runs.
    pub fn detect() -> Kernel {
        match *ARCH {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            pulp::Arch::V4(_) => Kernel::Avx512,
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            pulp::Arch::V3(_) => Kernel::Avx2,
            _ => Kernel::Baseline,
        }
    }

    /// Every kernel this CPU runs, narrowest first.
    pub fn available() -> Vec<Kernel> {
        [Kernel::Baseline, Kernel::Avx2, Kernel::Avx512]
            .into_iter()
            .filter(|k| k.arch().is_some())
            .collect()
    }

    /// Runs per batch.
    pub fn lanes(self) -> usize {
        match self {
            Kernel::Baseline => 2,
            Kernel::Avx2 => 4,
            Kernel::Avx512 => 8,
        }
    }

    /// `pulp`'s token for the kernel, if this CPU has its instructions.
    fn arch(self) -> Option<pulp::Arch> {
        #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
        {
            match self {
                Kernel::Baseline => Some(pulp::Arch::Scalar),
                Kernel::Avx2 => pulp::x86::V3::try_new().map(pulp::Arch::V3),
                Kernel::Avx512 => pulp::x86::V4::try_new().map(pulp::Arch::V4),
            }
        }
        #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
        {
            (self == Kernel::Baseline).then_some(*ARCH)
        }
    }
}

const D: usize = MAX_STATE_DIM;

/// The plant's parameters in `M` lanes (all lanes of one model).
#[derive(Debug, Clone, Copy)]
pub enum PlantLanes<const M: usize> {
    /// Single-integrator gains.
    SingleIntegrator {
        /// `g[k][j]`.
        g: Lanes3<M>,
    },
    /// The omni robot (no parameters).
    Omni,
    /// `A` and `B`: `a[i][c][j]` is `A(i, c)` of lane `j`.
    Linear {
        /// `A`.
        a: [Lanes3<M>; D],
        /// `B`.
        b: [Lanes3<M>; D],
    },
}

impl<const M: usize> PlantLanes<M> {
    /// Lanes for plants of `p`'s model (parameters zero until set).
    pub fn of_model(p: &Plant) -> PlantLanes<M> {
        let z = [[0.0; M]; D];
        match p {
            Plant::SingleIntegrator { .. } => PlantLanes::SingleIntegrator { g: z },
            Plant::Omni => PlantLanes::Omni,
            Plant::Linear { .. } => PlantLanes::Linear {
                a: [z; D],
                b: [z; D],
            },
        }
    }

    /// Puts `p`'s parameters into lane `j` (a plant of another model is
    /// ignored: the caller keeps lanes of one model).
    #[inline(always)]
    pub fn set(&mut self, j: usize, p: &Plant) {
        match (self, p) {
            (PlantLanes::SingleIntegrator { g }, Plant::SingleIntegrator { gains }) => {
                for k in 0..D {
                    g[k][j] = gains[k];
                }
            }
            (PlantLanes::Linear { a, b }, Plant::Linear { a: am, b: bm }) => {
                for i in 0..D {
                    for c in 0..D {
                        a[i][c][j] = am[(i, c)];
                        b[i][c][j] = bm[(i, c)];
                    }
                }
            }
            _ => {}
        }
    }
}

/// A plant model's right-hand side `ẋ = f(x, u, w)` in `M` lanes, with the
/// operations of [`Plant::rhs`] in its order (nalgebra's matrix-vector
/// product sums the columns left to right), except the omni robot's
/// rotation at a substep's later stages (below). One type per model, so
/// that the kernel is compiled once per model ([`run_lanes_inlined`]): no
/// branch on the model at its four evaluations per attempt, and each
/// model's loop allocates its registers for its own arithmetic alone.
trait Rhs<const M: usize> {
    /// What a substep's first stage leaves its later stages: the omni
    /// robot's headings with their sines and cosines, nothing for the
    /// other models.
    type First;
    /// What `ẋ` at a stage needs of its state alone: the omni robot's
    /// `(sin θ, cos θ)`, nothing for the other models. Taken before the
    /// stage's law, which does not wait for it.
    type Turn;
    /// What the first stage at `x` leaves.
    fn leave(&self, x: &Lanes3<M>) -> Self::First;
    /// [`Rhs::Turn`] at the first stage, `first` being what it leaves.
    fn turn_first(&self, first: &Self::First) -> Self::Turn;
    /// [`Rhs::Turn`] at a later stage's state `x` of the substep whose
    /// first stage left `first`.
    fn turn(&self, first: &Self::First, x: &Lanes3<M>) -> Self::Turn;
    /// `ẋ` at the stage state `x` with its `turn`.
    fn apply(&self, turn: &Self::Turn, x: &Lanes3<M>, u: &Lanes3<M>, w: &Lanes3<M>) -> Lanes3<M>;
}

/// A model whose `ẋ` needs nothing of a stage's state before its law (all
/// but the omni robot): [`Rhs`] with nothing to leave or turn.
trait PlainRhs<const M: usize> {
    fn rhs(&self, x: &Lanes3<M>, u: &Lanes3<M>, w: &Lanes3<M>) -> Lanes3<M>;
}

impl<const M: usize, P: PlainRhs<M>> Rhs<M> for P {
    type First = ();
    type Turn = ();

    #[inline(always)]
    fn leave(&self, _x: &Lanes3<M>) {}

    #[inline(always)]
    fn turn_first(&self, _first: &()) {}

    #[inline(always)]
    fn turn(&self, _first: &(), _x: &Lanes3<M>) {}

    #[inline(always)]
    fn apply(&self, _turn: &(), x: &Lanes3<M>, u: &Lanes3<M>, w: &Lanes3<M>) -> Lanes3<M> {
        self.rhs(x, u, w)
    }
}

/// [`PlantLanes::SingleIntegrator`]'s gains.
struct SingleRhs<'p, const M: usize>(&'p Lanes3<M>);

impl<const M: usize> PlainRhs<M> for SingleRhs<'_, M> {
    #[inline(always)]
    fn rhs(&self, _x: &Lanes3<M>, u: &Lanes3<M>, w: &Lanes3<M>) -> Lanes3<M> {
        let g = self.0;
        let mut out = [[0.0; M]; D];
        for k in 0..D {
            for j in 0..M {
                out[k][j] = g[k][j] * u[k][j] + w[k][j];
            }
        }
        out
    }
}

/// [`PlantLanes::Omni`]: the rotation by `sin_cos_n` of the heading `x[2]`
/// at a substep's first stage, and at its later stages `x[2] = θ + δ` by
/// angle addition from the first stage's ([`Heading::near`]; a lane with
/// `|δ| ≥ 2⁻⁶` or NaN takes `sin_cos_n` by its own `δ`).
struct OmniRhs;

impl<const M: usize> Rhs<M> for OmniRhs {
    type First = Heading<M>;
    type Turn = ([f64; M], [f64; M]);

    #[inline(always)]
    fn leave(&self, x: &Lanes3<M>) -> Heading<M> {
        Heading::of(&x[2])
    }

    #[inline(always)]
    fn turn_first(&self, first: &Heading<M>) -> ([f64; M], [f64; M]) {
        (first.sin, first.cos)
    }

    #[inline(always)]
    fn turn(&self, first: &Heading<M>, x: &Lanes3<M>) -> ([f64; M], [f64; M]) {
        first.near(&x[2])
    }

    #[inline(always)]
    fn apply(
        &self,
        (s, c): &([f64; M], [f64; M]),
        _x: &Lanes3<M>,
        u: &Lanes3<M>,
        w: &Lanes3<M>,
    ) -> Lanes3<M> {
        let mut out = [[0.0; M]; D];
        for j in 0..M {
            out[0][j] = c[j] * u[0][j] - s[j] * u[1][j] + w[0][j];
            out[1][j] = s[j] * u[0][j] + c[j] * u[1][j] + w[1][j];
            out[2][j] = u[2][j] + w[2][j];
        }
        out
    }
}

/// [`PlantLanes::Linear`]'s `A` and `B`.
struct LinearRhs<'p, const M: usize>(&'p [Lanes3<M>; D], &'p [Lanes3<M>; D]);

impl<const M: usize> PlainRhs<M> for LinearRhs<'_, M> {
    #[inline(always)]
    fn rhs(&self, x: &Lanes3<M>, u: &Lanes3<M>, w: &Lanes3<M>) -> Lanes3<M> {
        let (a, b) = (self.0, self.1);
        let mut out = [[0.0; M]; D];
        for i in 0..D {
            for j in 0..M {
                let ax = a[i][0][j] * x[0][j] + a[i][1][j] * x[1][j] + a[i][2][j] * x[2][j];
                let bu = b[i][0][j] * u[0][j] + b[i][1][j] * u[1][j] + b[i][2][j] * u[2][j];
                out[i][j] = ax + bu + w[i][j];
            }
        }
        out
    }
}

/// The outcome of one attempt in `M` lanes: the end state, and of the law
/// there what a run keeps (the kernel is not inlined into the loop, so what
/// it returns is written out).
#[derive(Debug, Clone, Copy)]
pub struct StepOut<const M: usize> {
    /// End state.
    pub xn: Lanes3<M>,
    /// The law at the end state.
    pub law: KeptLanes<M>,
    /// Where and how a lane left its tube (its first failing stage).
    pub fail: [Option<(f64, TubeExit)>; M],
}

impl<const M: usize> StepOut<M> {
    /// Lane `j`'s outcome, as [`super::run::Run::conclude`] takes it.
    #[inline(always)]
    pub(crate) fn get(&self, j: usize) -> StepResult {
        match self.fail[j] {
            Some(f) => Err(f),
            None => Ok((
                State::new(self.xn[0][j], self.xn[1][j], self.xn[2][j]),
                Now::of_lane(&self.law, j),
            )),
        }
    }
}

/// `|u_k| ≤ ū` per lane: `f64::clamp(−ū, ū)`'s two comparisons (`ū = +∞`
/// leaves every value, NaN included, as it is). Unused components are not
/// skipped as the scalar `saturate` does: their input is ±0 or NaN, which
/// the clamp leaves alone.
#[inline(always)]
fn saturate<const M: usize>(u: &Lanes3<M>, bound: &[f64; M]) -> Lanes3<M> {
    let mut out = *u;
    for row in &mut out {
        for (v, &b) in row.iter_mut().zip(bound) {
            if *v < -b {
                *v = -b;
            }
            if *v > b {
                *v = b;
            }
        }
    }
    out
}

/// All ones in lane `j` where `cond(j)`, else zero: a lane mask that
/// compiles to a vector compare (a `[bool; M]` is widened lane by lane).
#[inline(always)]
fn lane_mask<const M: usize>(cond: impl Fn(usize) -> bool) -> [u64; M] {
    let mut out = [0u64; M];
    for (j, m) in out.iter_mut().enumerate() {
        *m = u64::from(cond(j)).wrapping_neg();
    }
    out
}

/// The lanes whose bands `r` have a positive width in every component
/// (false for NaN): [`note_exits`]' width test, taken once per attempt and
/// band rather than at every stage.
#[inline(always)]
fn widths_positive<const M: usize>(r: &Lanes3<M>) -> [u64; M] {
    let mut ok = [!0u64; M];
    for row in r {
        let pos = lane_mask::<M>(|j| row[j] > 0.0);
        for (o, p) in ok.iter_mut().zip(pos) {
            *o &= p;
        }
    }
    ok
}

/// Records each lane's first exit: the first of its controlled components
/// not strictly inside at a stage at `tt` (the bands' half widths `r`;
/// `wide` is [`widths_positive`] of them, or of them and the attempt's
/// other bands).
#[inline(always)]
fn note_exits<const M: usize>(
    n: &[usize; M],
    (r, wide): (&Lanes3<M>, &[u64; M]),
    e: &Lanes3<M>,
    tt: &[f64; M],
    fail: &mut [Option<(f64, TubeExit)>; M],
) {
    // The common case, every component of every lane inside and every
    // band of positive width, as vector compares and one test (unused
    // components have e = ±0 and r = 1, so they pass unless a lane's values
    // are already meaningless); otherwise each lane is looked at as the
    // scalar law does, so the first failing stage and component are the
    // same. `wide` may cover more bands than `r`: a lane it fails takes
    // the exact look.
    let mut ok = *wide;
    for row in e {
        let inside = lane_mask::<M>(|j| row[j].abs() < 1.0);
        for (o, i) in ok.iter_mut().zip(inside) {
            *o &= i;
        }
    }
    if ok.iter().all(|&m| m != 0) {
        return;
    }
    for j in 0..M {
        if fail[j].is_none() {
            if let Some(exit) = first_exit(n[j], &lane(r, j), &lane(e, j)) {
                fail[j] = Some((tt[j], exit));
            }
        }
    }
}

/// `f(c, j)` for component `c` of every lane `j` (the loops the kernel's
/// arithmetic runs in, across lanes, so that they vectorise).
#[inline(always)]
fn per_lane<const M: usize>(f: impl Fn(usize, usize) -> f64) -> Lanes3<M> {
    // Plain loops rather than `array::from_fn`, which is not always inlined.
    let mut out = [[0.0; M]; D];
    for (c, row) in out.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = f(c, j);
        }
    }
    out
}

/// Where a continuous-evaluation stage is taken: the state `x + k·hh` at
/// time `tt`, in the bands `b`, with normalised errors `base + k·coef` (see
/// `sim::rk4` of the scalar loop: the first term and the factor do not
/// depend on the previous stage).
struct StageAt<'a, const M: usize> {
    b: &'a BandLanes<M>,
    /// [`widths_positive`] of the attempt's bands.
    wide: &'a [u64; M],
    base: Lanes3<M>,
    coef: Lanes3<M>,
    hh: &'a [f64; M],
    tt: &'a [f64; M],
}

/// One continuous-evaluation stage from the previous one, `k`: the law at
/// `at`, saturation, and the plant.
#[inline(always)]
fn stage<const M: usize, P: Rhs<M>>(
    a: &StepLanes<M>,
    (g, plant, first): (&GainLanes<M>, &P, &P::First),
    at: &StageAt<'_, M>,
    k: &Lanes3<M>,
    fail: &mut [Option<(f64, TubeExit)>; M],
    bounded: bool,
) -> Lanes3<M> {
    let xx = per_lane(|c, j| a.x[c][j] + k[c][j] * at.hh[j]);
    // The plant's part that needs only the state (the omni robot's
    // rotation) before the law, which does not wait for it.
    let turn = plant.turn(first, &xx);
    let e = per_lane(|c, j| at.base[c][j] + k[c][j] * at.coef[c][j]);
    note_exits(&a.n, (&at.b.r, at.wide), &e, at.tt, fail);
    let u = law_lanes(g, at.b, &e).kept.u;
    if bounded {
        plant.apply(&turn, &xx, &saturate(&u, &a.bound), &a.w)
    } else {
        plant.apply(&turn, &xx, &u, &a.w)
    }
}

/// `x + (k1 + 2 (k2 + k3) + k4) h/6`, its finiteness, and the law at it in
/// the end bands `end` (`a.end` with `inv_r`; `wide` is [`widths_positive`]
/// of the attempt's bands).
#[inline(always)]
fn end_of_step<const M: usize>(
    a: &StepLanes<M>,
    (g, end, wide): (&GainLanes<M>, &BandLanes<M>, &[u64; M]),
    k2: &Lanes3<M>,
    k3: &Lanes3<M>,
    k4: &Lanes3<M>,
    mut fail: [Option<(f64, TubeExit)>; M],
) -> StepOut<M> {
    let xn = per_lane(|c, j| {
        a.x[c][j] + (a.k1[c][j] + (k2[c][j] + k3[c][j]) * 2.0 + k4[c][j]) * (a.h[j] / 6.0)
    });
    let mut infinite = false;
    for row in &xn {
        for v in row {
            infinite |= !v.is_finite();
        }
    }
    if infinite {
        for j in 0..M {
            if fail[j].is_none() {
                if let Some(dim) = (0..D).find(|&c| !xn[c][j].is_finite()) {
                    let exit = TubeExit { dim, e: f64::NAN };
                    fail[j] = Some((a.t_new[j], exit));
                }
            }
        }
    }
    let e = per_lane(|c, j| (xn[c][j] - end.c[c][j]) * end.inv_r[c][j]);
    note_exits(&a.n, (&end.r, wide), &e, &a.t_new, &mut fail);
    let law = law_lanes(g, end, &e);
    StepOut {
        xn,
        law: law.kept,
        fail,
    }
}

/// One RK4 attempt in `M` lanes with the law at every stage (continuous
/// evaluation), in the bands `mid` and `end` (`a.mid`, `a.end` with
/// `inv_r`).
#[inline(always)]
fn step_continuous<const M: usize, P: Rhs<M>>(
    a: &StepLanes<M>,
    (mid, end): (&BandLanes<M>, &BandLanes<M>),
    gp: (&GainLanes<M>, &P, &P::First),
    bounded: bool,
) -> StepOut<M> {
    let mut fail = [None; M];
    let half = a.h.map(|h| 0.5 * h);
    let mut wide = widths_positive(&mid.r);
    for (w, e) in wide.iter_mut().zip(widths_positive(&end.r)) {
        *w &= e;
    }
    let at_mid = StageAt {
        b: mid,
        wide: &wide,
        base: per_lane(|c, j| (a.x[c][j] - mid.c[c][j]) * mid.inv_r[c][j]),
        coef: per_lane(|c, j| half[j] * mid.inv_r[c][j]),
        hh: &half,
        tt: &a.t_mid,
    };
    let at_end = StageAt {
        b: end,
        wide: &wide,
        base: per_lane(|c, j| (a.x[c][j] - end.c[c][j]) * end.inv_r[c][j]),
        coef: per_lane(|c, j| a.h[j] * end.inv_r[c][j]),
        hh: &a.h,
        tt: &a.t_new,
    };
    // Saturation only where some lane has a bound (`bounded`).
    let k2 = stage(a, gp, &at_mid, &a.k1, &mut fail, bounded);
    let k3 = stage(a, gp, &at_mid, &k2, &mut fail, bounded);
    let k4 = stage(a, gp, &at_end, &k3, &mut fail, bounded);
    end_of_step(a, (gp.0, end, &wide), &k2, &k3, &k4, fail)
}

/// One RK4 attempt in `M` lanes with the input held (sampled loop), ending
/// in the bands `end` (`a.end` with `inv_r`).
#[inline(always)]
fn step_held<const M: usize, P: Rhs<M>>(
    a: &StepLanes<M>,
    end: &BandLanes<M>,
    (g, plant, first): (&GainLanes<M>, &P, &P::First),
) -> StepOut<M> {
    let half = a.h.map(|h| 0.5 * h);
    let k2 = held_stage(a, (plant, first), &a.k1, &half);
    let k3 = held_stage(a, (plant, first), &k2, &half);
    let k4 = held_stage(a, (plant, first), &k3, &a.h);
    end_of_step(
        a,
        (g, end, &widths_positive(&end.r)),
        &k2,
        &k3,
        &k4,
        [None; M],
    )
}

/// One stage of a sampled attempt from the previous one, `k`: the plant at
/// `x + k·hh` with the held input.
#[inline(always)]
fn held_stage<const M: usize, P: Rhs<M>>(
    a: &StepLanes<M>,
    (plant, first): (&P, &P::First),
    k: &Lanes3<M>,
    hh: &[f64; M],
) -> Lanes3<M> {
    let xx = per_lane(|c, j| a.x[c][j] + k[c][j] * hh[j]);
    plant.apply(&plant.turn(first, &xx), &xx, &a.held, &a.w)
}

/// What the kernel hands back for a lane ([`run_lanes`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Hand {
    /// Nothing: the lane's next attempt is in the lanes.
    None,
    /// Its substep was accepted in the lanes; its run begins the next.
    Begin,
    /// Its run concludes the attempt (the outcome is in the [`StepOut`]).
    Conclude,
}

/// Steps the lanes' runs, attempt after attempt, until some lane needs its
/// [`Run`] (see [`LaneRuns`]): each active lane's attempt is in `a` on
/// entry, and is again on return unless the lane is handed back. A sampled
/// batch hands every lane back after each attempt. Compiled for the
/// instructions of `arch` (see [`Kernel`]).
#[inline(never)]
fn run_lanes<const M: usize>(arch: pulp::Arch, op: RunOp<'_, M>) -> (StepOut<M>, [Hand; M]) {
    arch.dispatch(op)
}

/// [`run_lanes`]' arguments, as `pulp` takes an operation to compile for
/// each instruction set.
struct RunOp<'a, const M: usize> {
    a: &'a mut StepLanes<M>,
    runs: &'a mut LaneRuns<M>,
    plant: &'a PlantLanes<M>,
    sampled: bool,
}

impl<const M: usize> pulp::WithSimd for RunOp<'_, M> {
    type Output = (StepOut<M>, [Hand; M]);

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> (StepOut<M>, [Hand; M]) {
        run_lanes_inlined(self)
    }
}

/// [`run_lanes`]' body, inlined into each instruction set's instance and
/// there compiled once per plant model ([`Rhs`]).
#[inline(always)]
fn run_lanes_inlined<const M: usize>(op: RunOp<'_, M>) -> (StepOut<M>, [Hand; M]) {
    let RunOp {
        a,
        runs,
        plant,
        sampled,
    } = op;
    match plant {
        PlantLanes::SingleIntegrator { g } => attempts(a, runs, &SingleRhs(g), sampled),
        PlantLanes::Omni => attempts(a, runs, &OmniRhs, sampled),
        PlantLanes::Linear { a: am, b } => attempts(a, runs, &LinearRhs(am, b), sampled),
    }
}

/// [`run_lanes_inlined`] for the plant model `P`.
#[inline(always)]
fn attempts<const M: usize, P: Rhs<M>>(
    a: &mut StepLanes<M>,
    runs: &mut LaneRuns<M>,
    plant: &P,
    sampled: bool,
) -> (StepOut<M>, [Hand; M]) {
    let mut hand = [Hand::None; M];
    // What stays the same over the call (the lanes' runs, gains and input
    // bounds change only outside the kernel), taken once: the gains'
    // factors, the active lanes, and whether some lane has a bound
    // (clamping to ±∞ changes nothing, so skipping it gives the same bits).
    let g = GainLanes::new(&a.kappa);
    let active: [bool; M] = std::array::from_fn(|j| runs.active(j));
    let bounded = a.bound.iter().any(|b| *b != f64::INFINITY);
    loop {
        let out = if sampled {
            // (The first stage's `ẋ` is the run's; what it leaves the
            // other stages is taken again here.)
            let first = plant.leave(&a.x);
            let out = step_inlined(a, (&g, plant, &first), (true, bounded));
            for (j, h) in hand.iter_mut().enumerate() {
                if active[j] {
                    *h = Hand::Conclude;
                }
            }
            return (out, hand);
        } else {
            // The first stage at each lane's state, as the scalar loop's
            // `rhs(x, saturate(u), w)`.
            let first = plant.leave(&a.x);
            let turn = plant.turn_first(&first);
            a.k1 = if bounded {
                plant.apply(&turn, &a.x, &saturate(&runs.now.u, &a.bound), &a.w)
            } else {
                plant.apply(&turn, &a.x, &runs.now.u, &a.w)
            };
            step_inlined(a, (&g, plant, &first), (false, bounded))
        };
        let mut back = false;
        let mut took = [false; M];
        for (j, h) in hand.iter_mut().enumerate() {
            if !active[j] {
                continue;
            }
            if out.fail[j].is_none() && runs.accept(j, a.t_new[j], out.law.max_abs_e[j]) {
                took[j] = true;
            } else {
                *h = Hand::Conclude;
                back = true;
            }
        }
        runs.take_rows(&took, &mut a.x, &out.xn, &out.law);
        let mut any = false;
        for (j, h) in hand.iter_mut().enumerate() {
            if took[j] {
                any = true;
                if !runs.begin(j, a) {
                    *h = Hand::Begin;
                    back = true;
                }
            }
        }
        if back || !any {
            return (out, hand);
        }
    }
}

/// [`run_lanes`]' body for one attempt, all lanes sampled or all
/// continuous.
#[inline(always)]
fn step_inlined<const M: usize, P: Rhs<M>>(
    a: &StepLanes<M>,
    gp: (&GainLanes<M>, &P, &P::First),
    (sampled, bounded): (bool, bool),
) -> StepOut<M> {
    // The bands at the stage times from each lane's segment polynomials
    // ([`Run`] loads them once per segment), and their inverses `1/r`, for
    // all lanes at once.
    let end = a.end.eval().with_inverse(&a.n);
    if sampled {
        step_held(a, &end, gp)
    } else {
        step_continuous(a, (&a.mid.eval().with_inverse(&a.n), &end), gp, bounded)
    }
}

/// Simulates the closed loop from `x0` at `t = 0` to the tube's horizon.
/// The one-lane case of [`simulate_lanes`]: the same stepping
/// ([`Run`], [`LaneRuns`]) and the same kernel, so a run gives the same
/// bits alone or in a lane next to others.
pub fn simulate<D: Disturbance>(
    ctrl: &TubeController,
    plant: &Plant,
    x0: State,
    dist: &mut D,
    s: &SimSettings,
) -> SimResult {
    simulate_one(ctrl, plant.clone(), x0, dist, s)
}

/// [`super::simulate`]: one run in one lane.
pub(crate) fn simulate_one<D: Disturbance>(
    ctrl: &TubeController,
    plant: Plant,
    x0: State,
    dist: D,
    s: &SimSettings,
) -> SimResult {
    let mut job = Some((
        (),
        LaneJob {
            ctrl,
            plant,
            x0,
            dist,
            settings: s,
        },
    ));
    let mut result = None;
    lanes_loop::<1, (), D>(*ARCH, &mut || job.take(), &mut |(), r| result = Some(r));
    result.expect("one job, one result")
}

/// A run for [`simulate_lanes`]: what [`super::simulate`] takes.
#[derive(Debug)]
pub struct LaneJob<'c, D> {
    /// The controller.
    pub ctrl: &'c TubeController<'c>,
    /// The plant.
    pub plant: Plant,
    /// The initial state.
    pub x0: State,
    /// The disturbance.
    pub dist: D,
    /// The settings.
    pub settings: &'c SimSettings,
}

/// Runs every job `next` hands out, [`Kernel::lanes`] at a time (the widest kernel this CPU runs) (see the module
/// docs), and gives each result to `done` with the job's id as the run
/// ends (not in the order of the jobs). Each result is the bits
/// [`super::simulate`] gives for the job alone.
///
/// The lanes share the model and the kind of loop (sampled or continuous)
/// of the first job; a later job of another model or kind is run alone, at
/// once (right, but without the lanes' speed: callers group their jobs).
/// `next` is asked for a job only when a lane is free, so it may decide at
/// that moment whether to hand out more (a time limit, a failure limit).
///
/// The environment variable `TUBECERT_LANES` (1, 2, 4 or 8), read here and
/// nowhere else, forces the number of lanes (on the widest kernel): the
/// tests use it to show that a campaign's record and its certificate do not
/// depend on the lanes a CPU has (`tests/campaign_lanes.rs`). It is not a
/// setting: the results are the same bits for every value.
pub fn simulate_lanes<'c, I, D: Disturbance>(
    mut next: impl FnMut() -> Option<(I, LaneJob<'c, D>)>,
    mut done: impl FnMut(I, SimResult),
) {
    let forced = std::env::var("TUBECERT_LANES").ok();
    let (next, done): (Next<'_, 'c, I, D>, Done<'_, I>) = (&mut next, &mut done);
    match forced.as_deref().map(str::trim) {
        Some("1") => lanes_loop::<1, I, D>(*ARCH, next, done),
        Some("2") => lanes_loop::<2, I, D>(*ARCH, next, done),
        Some("4") => lanes_loop::<4, I, D>(*ARCH, next, done),
        Some("8") => lanes_loop::<8, I, D>(*ARCH, next, done),
        _ => on_kernel(Kernel::detect(), next, done),
    }
}

/// [`simulate_lanes`] on `kernel` (the widest one if this CPU lacks its
/// instructions); the results are the same bits on every kernel.
pub fn simulate_lanes_on<'c, I, D: Disturbance>(
    kernel: Kernel,
    mut next: impl FnMut() -> Option<(I, LaneJob<'c, D>)>,
    mut done: impl FnMut(I, SimResult),
) {
    on_kernel(kernel, &mut next, &mut done);
}

/// The job queue of [`simulate_lanes`] (a trait object: the loops of
/// different widths hand it on).
type Next<'q, 'c, I, D> = &'q mut dyn FnMut() -> Option<(I, LaneJob<'c, D>)>;
/// Where [`simulate_lanes`] puts the results.
type Done<'q, I> = &'q mut dyn FnMut(I, SimResult);

/// [`simulate_lanes_on`].
fn on_kernel<'c, 'q, I, D: Disturbance>(
    kernel: Kernel,
    next: Next<'q, 'c, I, D>,
    done: Done<'q, I>,
) {
    let kernel = if kernel.arch().is_some() {
        kernel
    } else {
        Kernel::detect()
    };
    let arch = kernel.arch().unwrap_or(*ARCH);
    match kernel {
        Kernel::Baseline => lanes_loop::<2, I, D>(arch, next, done),
        Kernel::Avx2 => lanes_loop::<4, I, D>(arch, next, done),
        Kernel::Avx512 => lanes_loop::<LANES, I, D>(arch, next, done),
    }
}

/// [`simulate_lanes`] in `W` lanes with the kernel of `arch`.
fn lanes_loop<'c, 'q, const W: usize, I, D: Disturbance>(
    arch: pulp::Arch,
    next: Next<'q, 'c, I, D>,
    done: Done<'q, I>,
) {
    let Some((id, first)) = next() else { return };
    let kind = (
        std::mem::discriminant(&first.plant),
        first.settings.sample_period.is_some(),
    );
    let run = start(first);
    drive::<W, I, D>(arch, kind, vec![(id, run)], Some(next), done);
}

/// A job's run.
fn start<'c, D: Disturbance>(job: LaneJob<'c, D>) -> Run<'c, D> {
    Run::new(job.ctrl, job.plant, job.x0, job.dist, job.settings, true)
}

/// What the runs of one batch share: the plant's model and whether the loop
/// is sampled.
type Kind = (std::mem::Discriminant<Plant>, bool);

/// The runs of [`drive`]'s lanes, column `j` in slot `j`.
struct Batch<'c, 'q, const W: usize, I, D> {
    kind: Kind,
    slots: [Option<(I, Run<'c, D>)>; W],
    a: StepLanes<W>,
    runs: LaneRuns<W>,
    plants: PlantLanes<W>,
    /// `None` once the queue is empty.
    next: Option<Next<'q, 'c, I, D>>,
    done: Done<'q, I>,
}

impl<'c, const W: usize, I, D: Disturbance> Batch<'c, '_, W, I, D> {
    /// Puts `run` into the free column `j`.
    fn place(&mut self, j: usize, id: I, run: Run<'c, D>) {
        run.load_run(&mut self.a, &mut self.runs, j);
        self.plants.set(j, run.plant());
        self.slots[j] = Some((id, run));
    }

    /// Lane `j`'s run takes the lanes' state back and concludes `outcome`
    /// (its attempt's, if the kernel handed it back with one), then
    /// [`Batch::advance`]s.
    fn hand_back(&mut self, j: usize, outcome: Option<StepResult>) {
        if let Some((_, run)) = &mut self.slots[j] {
            if self.runs.fresh(j) {
                run.fetch(&self.runs, &self.a, j);
            }
            if let Some(r) = outcome {
                if !run.in_substep() {
                    // The attempt was begun in the lanes: the run begins
                    // it again, the same, to conclude it.
                    let began = run.next_attempt(&mut self.a, j);
                    debug_assert!(began);
                }
                run.conclude(r);
            }
        }
        self.advance(j);
    }

    /// Writes lane `j`'s next attempt by its run's stepping; a run that is
    /// over is done and the lane takes the next job of the batch's kind
    /// (one of another kind is run alone at once), or is left idle.
    fn advance(&mut self, j: usize) {
        loop {
            if let Some((_, run)) = &mut self.slots[j] {
                if run.next_attempt(&mut self.a, j) {
                    run.store(&mut self.runs, j);
                    return;
                }
                let (id, run) = self.slots[j].take().expect("occupied");
                (self.done)(id, run.finish());
            }
            self.runs.set_idle(j);
            let Some((id, job)) = self.next.as_mut().and_then(|next| next()) else {
                self.next = None;
                return;
            };
            let kind = (
                std::mem::discriminant(&job.plant),
                job.settings.sample_period.is_some(),
            );
            if kind == self.kind {
                self.place(j, id, start(job));
            } else {
                let r = simulate_one(job.ctrl, job.plant, job.x0, job.dist, job.settings);
                (self.done)(id, r);
            }
        }
    }
}

/// Runs `runs` (and the jobs of `next`) in `W` lanes until all are done;
/// once the queue is empty and half the lanes or more are idle, the rest go
/// on in a loop of half the width.
fn drive<'c, 'q, const W: usize, I, D: Disturbance>(
    arch: pulp::Arch,
    kind: Kind,
    runs: Vec<(I, Run<'c, D>)>,
    next: Option<Next<'q, 'c, I, D>>,
    done: Done<'q, I>,
) {
    let Some((_, first)) = runs.first() else {
        return;
    };
    let mut b = Batch::<W, I, D> {
        kind,
        slots: std::array::from_fn(|_| None),
        a: StepLanes::default(),
        runs: LaneRuns::default(),
        plants: PlantLanes::of_model(first.plant()),
        next,
        done,
    };
    for (j, (id, run)) in runs.into_iter().enumerate() {
        b.place(j, id, run);
    }
    for j in 0..W {
        b.advance(j);
    }
    loop {
        let active = b.runs.count();
        if active == 0 {
            return;
        }
        if W > 1 && b.next.is_none() && active <= W / 2 {
            // Narrow: every run takes its state back, and a run whose
            // attempt its own stepping wrote takes that back too.
            let mut left = Vec::new();
            for j in 0..W {
                if let Some((id, mut run)) = b.slots[j].take() {
                    if b.runs.fresh(j) {
                        run.fetch(&b.runs, &b.a, j);
                    } else {
                        run.take_back_attempt();
                    }
                    left.push((id, run));
                }
            }
            match W {
                8 => drive::<4, I, D>(arch, kind, left, None, b.done),
                4 => drive::<2, I, D>(arch, kind, left, None, b.done),
                _ => drive::<1, I, D>(arch, kind, left, None, b.done),
            }
            return;
        }
        let op = RunOp {
            a: &mut b.a,
            runs: &mut b.runs,
            plant: &b.plants,
            sampled: kind.1,
        };
        let (out, hand) = run_lanes(arch, op);
        for (j, h) in hand.into_iter().enumerate() {
            match h {
                Hand::None => {}
                Hand::Begin => b.hand_back(j, None),
                Hand::Conclude => b.hand_back(j, Some(out.get(j))),
            }
        }
    }
}
