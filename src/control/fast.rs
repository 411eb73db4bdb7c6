//! UNTRUSTED. The simulator's inner loop: the bands of a tube segment and the
//! control law, evaluated cheaply (docs/design.md §3.4; issue 15).
//!
//! The simulator evaluates the law at every RK4 stage, four times per
//! substep, so these two evaluations are its whole cost:
//!
//! - **bands** ([`FastSegment`]): each segment's centre `(γ_U + γ_L)/2` and
//!   half width `(γ_U − γ_L)/2` are converted once, when the controller is
//!   built, from Bernstein form to Taylor coefficients about the segment's
//!   midpoint, `p(τ) = Σ c_j (τ − ½)^j`, stored per coefficient for all
//!   components at once. One band evaluation is then `d` multiply-adds per
//!   component (Horner) instead of a de Casteljau pass, and it is done twice
//!   per substep (the stage times `t + h/2`, shared by two stages, and
//!   `t + h`, shared by the last stage and the next substep's first). The
//!   coefficients come from de Casteljau's triangle at `τ = ½` (averages,
//!   then forward differences, `c_k = C(n,k) Δ^k w^{(n−k)}_0`): the
//!   midpoint basis on `|τ − ½| ≤ ½` keeps the rounding of the conversion
//!   within about `2^d` ulps of the coefficients' magnitude, and the half
//!   width is converted from the difference of the bounds, so its error
//!   scales with the width, not with the position. Segments of degree above
//!   [`FAST_DEGREE`] are evaluated with [`crate::tube::Tube::eval_into`].
//! - **the law** ([`law`]): `ε = ln((1+e)/(1−e)) = 2·atanh e` per component
//!   ([`eps_n`]), branch-free within a lane and inlined, so the three
//!   components of a 3-D stage run in parallel and, in the lanes, at the
//!   kernel's full vector width. For `|e| <` [`SERIES_LIMIT`] (nearly every
//!   evaluation: the law keeps `|e|` small) it is fdlibm's series `2e +
//!   e·R(e²)` taken in `e` itself, with no reduction, quotient or
//!   division: within 0.7 ulp of the exact `ε`. Above, it is fdlibm's
//!   table-free logarithm ([`ln`], `ln_n`: within 1 ulp) of `(1+e)²·inv_d`
//!   with `inv_d = 1/((1+e)(1−e))`, which the law needs anyway: relative
//!   error below `4·2⁻⁵³`, so `ε` is within `4.5·10⁻¹⁶ + 1 ulp` of `ln(1+e)
//!   − ln(1−e)` (of the same rounded `1 ± e`), absolutely. So on all of
//!   `(−1, 1)` `ε` is within `4.5·10⁻¹⁶ + 1 ulp` of the exact value, and
//!   `ε(0)` is exactly 0. Each lane chooses by its own `e`, so a lane's bits
//!   do not depend on its neighbours. (Before issue 26 item 4 `ε` was the
//!   difference of two logarithms; sessions 12 to 15 took one 128-entry
//!   table logarithm of the quotient, within `2·10⁻¹⁶ + 1 ulp`, whose
//!   lookups were scalar loads inside the vector kernel; session 16 replaced
//!   both by the above.) `1/r` is computed once per band and `1/(1 − e²)`
//!   once per stage, so a stage has one division per component (two for a
//!   component at or above the series limit).
//!
//! The reference for both is the scalar evaluation in [`super`]
//! ([`super::TubeController::evaluate`], `libm` logarithm, divisions,
//! Bernstein bands); the tests here compare them on random tubes and states.

use super::{ControlEval, State, TubeExit, MAX_STATE_DIM};
use crate::tube::{Segment, Tube};

/// Largest segment degree evaluated in Taylor form (the synthesizer writes
/// degree 5).
pub const FAST_DEGREE: usize = 8;

/// The centre and half widths of every controlled component at one time,
/// with the reciprocals of the half widths.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Bands {
    /// Centres `(γ_U + γ_L)/2` (unused components 0).
    pub c: [f64; MAX_STATE_DIM],
    /// Half widths `(γ_U − γ_L)/2` (unused components 1).
    pub r: [f64; MAX_STATE_DIM],
    /// `1/r` (unused components 0, so their error is 0).
    pub inv_r: [f64; MAX_STATE_DIM],
}

/// One segment in the simulator's form (see the module docs).
#[derive(Debug, Clone, Copy)]
pub struct FastSegment {
    /// Start (s).
    pub t0: f64,
    /// End (s).
    pub t1: f64,
    pub(super) inv_len: f64,
    /// `None`: degree above [`FAST_DEGREE`], evaluated through the tube.
    pub(super) degree: Option<usize>,
    /// `centre[j][k]`: coefficient of `(τ − ½)^j` of component `k`.
    pub(super) centre: [[f64; MAX_STATE_DIM]; FAST_DEGREE + 1],
    /// Same for the half width.
    pub(super) half: [[f64; MAX_STATE_DIM]; FAST_DEGREE + 1],
}

/// Taylor coefficients about `τ = ½` of the Bernstein polynomial `b`
/// (degree `n = b.len() − 1 ≤ FAST_DEGREE`), zero-padded.
pub fn midpoint_taylor(b: &[f64]) -> [f64; FAST_DEGREE + 1] {
    let n = b.len() - 1;
    debug_assert!(n <= FAST_DEGREE);
    // tri[j] = the first point of de Casteljau level j at τ = ½; we need
    // every level's points, so keep the current level and, at level n − k,
    // take the k-th forward difference of its k + 1 points.
    let mut level = [0.0f64; FAST_DEGREE + 1];
    level[..=n].copy_from_slice(b);
    let mut out = [0.0f64; FAST_DEGREE + 1];
    let binom = |n: usize, k: usize| -> f64 {
        (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
    };
    for j in 0..=n {
        // `level[..=n−j]` holds de Casteljau level j; it has n − j + 1
        // points and gives the coefficient of degree k = n − j.
        let k = n - j;
        let mut d = [0.0f64; FAST_DEGREE + 1];
        d[..=k].copy_from_slice(&level[..=k]);
        for round in 0..k {
            for i in 0..k - round {
                d[i] = d[i + 1] - d[i];
            }
        }
        out[k] = binom(n, k) * d[0];
        for i in 0..k {
            level[i] = 0.5 * (level[i] + level[i + 1]);
        }
    }
    out
}

impl FastSegment {
    /// The segment with an optional constant band for component `dim`
    /// (the omni robot's heading).
    pub fn new(s: &Segment, heading: Option<(f64, f64)>) -> FastSegment {
        let d = s.max_degree();
        let degree = (d <= FAST_DEGREE).then_some(d);
        let mut centre = [[0.0; MAX_STATE_DIM]; FAST_DEGREE + 1];
        let mut half = [[0.0; MAX_STATE_DIM]; FAST_DEGREE + 1];
        let dim = s.dim().min(MAX_STATE_DIM);
        if degree.is_some() {
            for k in 0..dim {
                let (lo, hi) = (s.lower_coeffs(k), s.upper_coeffs(k));
                let (c, h) = if lo.len() == hi.len() {
                    let sum: Vec<f64> = lo.iter().zip(hi).map(|(l, u)| 0.5 * (u + l)).collect();
                    let dif: Vec<f64> = lo.iter().zip(hi).map(|(l, u)| 0.5 * (u - l)).collect();
                    (midpoint_taylor(&sum), midpoint_taylor(&dif))
                } else {
                    let (l, u) = (midpoint_taylor(lo), midpoint_taylor(hi));
                    let mut c = [0.0; FAST_DEGREE + 1];
                    let mut h = [0.0; FAST_DEGREE + 1];
                    for j in 0..=FAST_DEGREE {
                        c[j] = 0.5 * (u[j] + l[j]);
                        h[j] = 0.5 * (u[j] - l[j]);
                    }
                    (c, h)
                };
                for j in 0..=d {
                    centre[j][k] = c[j];
                    half[j][k] = h[j];
                }
            }
        }
        if let Some((lo, hi)) = heading {
            if dim < MAX_STATE_DIM {
                centre[0][dim] = 0.5 * (hi + lo);
                half[0][dim] = 0.5 * (hi - lo);
            }
        }
        // Unused components: centre 0, half width 1 (their bands are never
        // read as exits; `inv_r` is zeroed in `bands`).
        let used = dim + usize::from(heading.is_some());
        for h in half[0].iter_mut().skip(used) {
            *h = 1.0;
        }
        FastSegment {
            t0: s.t0(),
            t1: s.t1(),
            inv_len: 1.0 / (s.t1() - s.t0()),
            degree,
            centre,
            half,
        }
    }
}

/// The segments of `tube` in the simulator's form.
pub fn fast_segments(tube: &Tube, heading: Option<(f64, f64)>) -> Vec<FastSegment> {
    tube.segments()
        .iter()
        .map(|s| FastSegment::new(s, heading))
        .collect()
}

/// The index of the segment holding `t` (the later one at a breakpoint,
/// clamped to the first and last), trying `hint` and its successor first.
#[inline]
pub fn segment_at(segs: &[FastSegment], t: f64, hint: usize) -> usize {
    let last = segs.len() - 1;
    let h = hint.min(last);
    let holds = |i: usize| (i == 0 || segs[i].t0 <= t) && (i == last || t < segs[i].t1);
    if holds(h) {
        h
    } else if h < last && holds(h + 1) {
        h + 1
    } else {
        segs.partition_point(|s| s.t1 <= t).min(last)
    }
}

/// The times `[lo, hi)` at which [`segment_at`] with hint `seg` answers
/// `seg` at its first test (`lo = −∞` for the first segment, `hi = +∞` for
/// the last), so that a caller that keeps them may skip the lookup there:
/// `lo ≤ t < hi` implies that test.
pub fn segment_window(segs: &[FastSegment], seg: usize) -> (f64, f64) {
    let last = segs.len() - 1;
    let lo = if seg == 0 {
        f64::NEG_INFINITY
    } else {
        segs[seg].t0
    };
    let hi = if seg >= last {
        f64::INFINITY
    } else {
        segs[seg].t1
    };
    (lo, hi)
}

/// The bands of segment `seg` at `t` (`n` controlled components; `tube`
/// evaluates segments of degree above [`FAST_DEGREE`]).
#[inline(always)]
pub fn bands(
    segs: &[FastSegment],
    seg: usize,
    t: f64,
    n: usize,
    tube: &Tube,
    heading: Option<(f64, f64)>,
) -> Bands {
    let mut b = centres_and_halves(&segs[seg], t, tube, heading);
    for k in 0..MAX_STATE_DIM {
        b.inv_r[k] = inverse(k, n, b.r[k]);
    }
    b
}

/// `1/r` of component `k` when it is one of the `n` controlled ones, else 0.
#[inline(always)]
fn inverse(k: usize, n: usize, r: f64) -> f64 {
    if k < n {
        1.0 / r
    } else {
        0.0
    }
}

/// [`bands`] without `inv_r` (left 0): the lanes divide all at once
/// ([`BandLanes::with_inverse`]).
#[inline(always)]
pub fn centres_and_halves(
    s: &FastSegment,
    t: f64,
    tube: &Tube,
    heading: Option<(f64, f64)>,
) -> Bands {
    let mut b = Bands::default();
    match s.degree {
        Some(deg) => {
            let x = ((t - s.t0) * s.inv_len).clamp(0.0, 1.0) - 0.5;
            let mut c = s.centre[deg];
            let mut r = s.half[deg];
            for j in (0..deg).rev() {
                for k in 0..MAX_STATE_DIM {
                    c[k] = c[k] * x + s.centre[j][k];
                    r[k] = r[k] * x + s.half[j][k];
                }
            }
            b.c = c;
            b.r = r;
        }
        None => {
            let d = tube.dim();
            let mut lo = [0.0; MAX_STATE_DIM];
            let mut hi = [0.0; MAX_STATE_DIM];
            tube.eval_into(t, &mut lo[..d], &mut hi[..d]);
            b.r = [1.0; MAX_STATE_DIM];
            for k in 0..d {
                b.c[k] = 0.5 * (hi[k] + lo[k]);
                b.r[k] = 0.5 * (hi[k] - lo[k]);
            }
            if let Some((lo, hi)) = heading {
                b.c[d] = 0.5 * (hi + lo);
                b.r[d] = 0.5 * (hi - lo);
            }
        }
    }
    b
}

/// `ln 2 = LN2_HI + LN2_LO`, split so that `k · LN2_HI` is exact for
/// `|k| < 2¹¹` (fdlibm's `ln2_hi`, `ln2_lo`, by their bits).
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// The bit pattern whose high word is fdlibm's `0x3fe6a09e` (just below
/// `√2/2`): arguments are reduced to `z ∈ [0.7071, 1.4142)`.
const OFF: u64 = 0x3fe6_a09e_0000_0000;
/// fdlibm's `Lg1` to `Lg7` by their bits: `R(s²) = Lg1·s² + … + Lg7·s¹⁴`
/// approximates `(ln((1+s)/(1−s)) − 2s)/s` on `|s| ≤ 0.1716` within
/// `2^−58.45` (Remez).
const LG: [u64; 7] = [
    0x3fe5_5555_5555_5593,
    0x3fd9_9999_9997_fa04,
    0x3fd2_4924_9422_9359,
    0x3fcc_71c5_1d8e_78af,
    0x3fc7_4664_96cb_03de,
    0x3fc3_9a09_d078_c69f,
    0x3fc2_f112_df3e_5244,
];

/// `ln y_j` for positive normal finite `y_j` (others give unspecified
/// values, never a panic), `N` at a time so that the steps vectorise.
/// Branch-free and table-free (fdlibm's `__ieee754_log` in the form of
/// musl's, whose last line has no branch): `y = 2^k z` with `z ∈ [√2/2,
/// √2)` by integer arithmetic on the bits, `f = z − 1` (exact), `s =
/// f/(2+f)` (`|s| ≤ 0.1716`), and `ln z = f − hfsq + s·(hfsq + R(s²))` with
/// `hfsq = f²/2` and fdlibm's minimax `R` (error below `2^−58.45`).
/// fdlibm's analysis bounds the result's error below 1 ulp. Every lane
/// does the same IEEE operations, so a value gives the same bits in every
/// lane and for every `N`; `ln 1` is exactly 0.
#[inline(always)]
fn ln_n<const N: usize>(y: &[f64; N]) -> [f64; N] {
    let mut out = [0.0f64; N];
    for j in 0..N {
        let bits = y[j].to_bits();
        let tmp = bits.wrapping_sub(OFF);
        let z = f64::from_bits(bits.wrapping_sub(tmp & (0xfff << 52)));
        // k = tmp >> 52 (arithmetic) as f64, without an integer
        // conversion: k + 2048 fits 12 bits, and 2⁵² + m is exact.
        let kb = tmp.wrapping_add(2048 << 52) >> 52;
        let k = f64::from_bits(0x4330_0000_0000_0000 | kb) - (4_503_599_627_370_496.0 + 2048.0);
        let f = z - 1.0;
        let hfsq = 0.5 * f * f;
        let s = f / (2.0 + f);
        out[j] = s * (hfsq + log_r(s)) + k * LN2_LO - hfsq + f + k * LN2_HI;
    }
    out
}

/// fdlibm's `R(s²)` (see [`LG`]), in fdlibm's order of operations.
#[inline(always)]
fn log_r(s: f64) -> f64 {
    let lg = LG.map(f64::from_bits);
    let s2 = s * s;
    let s4 = s2 * s2;
    let t1 = s4 * (lg[1] + s4 * (lg[3] + s4 * lg[5]));
    let t2 = s2 * (lg[0] + s4 * (lg[2] + s4 * (lg[4] + s4 * lg[6])));
    t2 + t1
}

/// Below this `|e|` the law's `ε` is fdlibm's series in `e` itself
/// ([`eps_n`]): the largest `|s|` of fdlibm's minimax `R` is 0.1716.
pub const SERIES_LIMIT: f64 = 0.171_5;

/// `ε_j = ln((1+e_j)/(1−e_j))` for the law, `N` lanes at a time, given
/// `inv_d_j = 1/((1+e_j)(1−e_j))` (see [`law_lanes`]).
///
/// `ε = 2·atanh(e)`, and `ln((1+s)/(1−s)) = 2s + s·R(s²)` is exactly what
/// fdlibm's logarithm evaluates after its reduction (`s = f/(2+f)`). So for
/// `|e| < SERIES_LIMIT` the series is taken in `e` itself, `ε = 2e +
/// e·R(e²)`: no reduction, no division, no rounded quotient (the quotient
/// `q = (1+e)²·inv_d` is formed only for a row that needs the logarithm). `R`'s error
/// (below `2^−58.45`) and its rounding (eight operations on positive
/// terms, and the product with `e`) are below `2⁻⁵⁵·|ε|`, so with the last
/// addition's half ulp this `ε` is within 0.7 ulp of the exact
/// `ln((1+e)/(1−e))`. Other lanes take `ln_n`
/// of `q`: within `4.5·10⁻¹⁶ + 1 ulp`. The choice is each lane's own (a
/// select), and a row whose lanes are all below the limit (nearly every row
/// in a campaign: the law keeps `|e|` small) skips `ln_n` altogether, so
/// a lane's bits do not depend on its neighbours.
#[inline(always)]
pub fn eps_n<const N: usize>(e: &[f64; N], inv_d: &[f64; N]) -> [f64; N] {
    let series: [f64; N] = std::array::from_fn(|j| 2.0 * e[j] + e[j] * log_r(e[j]));
    // `!(|e| < limit)` is true for NaN: such a lane takes `ln_n`.
    let small: [bool; N] = std::array::from_fn(|j| e[j].abs() < SERIES_LIMIT);
    if small.iter().all(|&b| b) {
        return series;
    }
    let q: [f64; N] = std::array::from_fn(|j| {
        let a = 1.0 + e[j];
        a * a * inv_d[j]
    });
    let general = ln_n(&q);
    std::array::from_fn(|j| if small[j] { series[j] } else { general[j] })
}

/// `ln y` (see `ln_n`); for tests and callers outside the loop.
pub fn ln(y: f64) -> f64 {
    ln_n(&[y])[0]
}

/// The law at state `x` in `bands` with gain `kappa` and `n` controlled
/// components (see the module docs); `Err` names the first component that
/// is not strictly inside its band (or whose band has no positive width).
#[inline(always)]
pub fn law(kappa: f64, n: usize, b: &Bands, x: &State) -> Result<ControlEval, TubeExit> {
    let mut e = [0.0f64; MAX_STATE_DIM];
    for k in 0..MAX_STATE_DIM {
        e[k] = (x[k] - b.c[k]) * b.inv_r[k];
    }
    law_at_errors(kappa, n, b, &e)
}

/// [`law`] given the normalised errors `e` of the state (unused components
/// must be 0): the one-lane case of [`law_lanes`].
#[inline(always)]
pub fn law_at_errors(
    kappa: f64,
    n: usize,
    b: &Bands,
    e: &[f64; MAX_STATE_DIM],
) -> Result<ControlEval, TubeExit> {
    if let Some(exit) = first_exit(n, &b.r, e) {
        return Err(exit);
    }
    let lanes = BandLanes::<1>::from(b);
    let el = one_lane(e);
    Ok(law_lanes(&GainLanes::new(&[kappa]), &lanes, &el).eval(0))
}

/// The first of the `n` controlled components that is not strictly inside
/// its band (`|e| < 1`) or whose band has no positive width (`r > 0`).
/// Written so that NaN fails: both comparisons are false for it.
#[inline(always)]
pub fn first_exit(
    n: usize,
    r: &[f64; MAX_STATE_DIM],
    e: &[f64; MAX_STATE_DIM],
) -> Option<TubeExit> {
    for (k, (&ek, &rk)) in e.iter().zip(r).enumerate().take(n) {
        if !(ek.abs() < 1.0 && rk > 0.0) {
            return Some(TubeExit { dim: k, e: ek });
        }
    }
    None
}

/// Structure of arrays: `v[k][j]` is component `k` of lane `j`.
pub type Lanes3<const L: usize> = [[f64; L]; MAX_STATE_DIM];

/// Lane `j` of `v`.
#[inline(always)]
pub fn lane<const L: usize>(v: &Lanes3<L>, j: usize) -> [f64; MAX_STATE_DIM] {
    let mut out = [0.0; MAX_STATE_DIM];
    for (o, row) in out.iter_mut().zip(v) {
        *o = row[j];
    }
    out
}

/// The first `M ≤ W` entries of `v`.
#[inline(always)]
pub fn cut<T: Copy, const W: usize, const M: usize>(v: &[T; W]) -> [T; M] {
    std::array::from_fn(|j| v[j])
}

/// The first `M ≤ W` lanes of `v`.
#[inline(always)]
pub fn cut3<const W: usize, const M: usize>(v: &Lanes3<W>) -> Lanes3<M> {
    std::array::from_fn(|k| cut(&v[k]))
}

/// `v` as one lane.
#[inline(always)]
fn one_lane(v: &[f64; MAX_STATE_DIM]) -> Lanes3<1> {
    let mut out = [[0.0; 1]; MAX_STATE_DIM];
    for (o, x) in out.iter_mut().zip(v) {
        o[0] = *x;
    }
    out
}

/// [`Bands`] of `L` lanes (structure of arrays).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandLanes<const L: usize> {
    /// Centres.
    pub c: Lanes3<L>,
    /// Half widths.
    pub r: Lanes3<L>,
    /// `1/r` (0 for unused components).
    pub inv_r: Lanes3<L>,
}

impl<const L: usize> Default for BandLanes<L> {
    /// Bands in which the zero state is the centre (for idle lanes).
    fn default() -> BandLanes<L> {
        BandLanes {
            c: [[0.0; L]; MAX_STATE_DIM],
            r: [[1.0; L]; MAX_STATE_DIM],
            inv_r: [[0.0; L]; MAX_STATE_DIM],
        }
    }
}

impl<const L: usize> BandLanes<L> {
    /// Puts `b`'s centres and half widths into lane `j` (not `inv_r`: see
    /// [`BandLanes::with_inverse`]).
    #[inline(always)]
    pub fn set(&mut self, j: usize, b: &Bands) {
        for k in 0..MAX_STATE_DIM {
            self.c[k][j] = b.c[k];
            self.r[k][j] = b.r[k];
        }
    }

    /// The bands with `inv_r` of every lane computed from `r` as
    /// [`bands`] does (`1/r` for the lane's `n[j]` controlled components,
    /// else 0): one division across the lanes instead of one per lane.
    #[inline(always)]
    pub fn with_inverse(&self, n: &[usize; L]) -> BandLanes<L> {
        let mut out = *self;
        for (k, (inv, r)) in out.inv_r.iter_mut().zip(&self.r).enumerate() {
            for ((v, &nj), &rj) in inv.iter_mut().zip(n).zip(r) {
                *v = inverse(k, nj, rj);
            }
        }
        out
    }

    /// Lane `j`.
    #[inline(always)]
    pub fn get(&self, j: usize) -> Bands {
        Bands {
            c: lane(&self.c, j),
            r: lane(&self.r, j),
            inv_r: lane(&self.inv_r, j),
        }
    }
}

impl From<&Bands> for BandLanes<1> {
    #[inline(always)]
    fn from(b: &Bands) -> BandLanes<1> {
        BandLanes {
            c: one_lane(&b.c),
            r: one_lane(&b.r),
            inv_r: one_lane(&b.inv_r),
        }
    }
}

/// What a run keeps of the law in `L` lanes (structure of arrays): the
/// fields of [`ControlEval`] that the stepping reads (`super::run::Now` is
/// one lane of it), and what the lane kernel hands back.
#[derive(Debug, Clone, Copy)]
pub struct KeptLanes<const L: usize> {
    /// Normalised errors.
    pub e: Lanes3<L>,
    /// `|du/dx|`.
    pub stiffness: Lanes3<L>,
    /// The input.
    pub u: Lanes3<L>,
    /// `max_k |e_k|`.
    pub max_abs_e: [f64; L],
}

/// The law's factors of each lane's gain κ: `−2κ` (of the input) and `4κ`
/// (of the stiffness), the first products of [`law_lanes`]' formulas,
/// formed once per batch of attempts rather than at every evaluation (the
/// same bits: they are the same roundings of the same operands).
#[derive(Debug, Clone, Copy)]
pub struct GainLanes<const L: usize> {
    /// `−2κ`.
    pub neg_2k: [f64; L],
    /// `4κ`.
    pub four_k: [f64; L],
}

impl<const L: usize> GainLanes<L> {
    /// The factors of the gains `kappa`.
    #[inline(always)]
    pub fn new(kappa: &[f64; L]) -> GainLanes<L> {
        GainLanes {
            neg_2k: kappa.map(|k| -2.0 * k),
            four_k: kappa.map(|k| 4.0 * k),
        }
    }
}

/// What the law computes in `L` lanes: the fields of [`ControlEval`] as
/// structure of arrays.
#[derive(Debug, Clone, Copy)]
pub struct LawLanes<const L: usize> {
    /// What a run keeps.
    pub kept: KeptLanes<L>,
    /// Band widths.
    pub width: Lanes3<L>,
    /// `ε`.
    pub eps: Lanes3<L>,
}

impl<const L: usize> LawLanes<L> {
    /// Lane `j` as a [`ControlEval`].
    #[inline(always)]
    pub fn eval(&self, j: usize) -> ControlEval {
        let kept = &self.kept;
        ControlEval {
            e: lane(&kept.e, j),
            width: lane(&self.width, j),
            eps: lane(&self.eps, j),
            stiffness: lane(&kept.stiffness, j),
            max_abs_e: kept.max_abs_e[j],
            u: State::new(kept.u[0][j], kept.u[1][j], kept.u[2][j]),
        }
    }
}

/// The law in `L` lanes at once, lane `j` with gain `kappa[j]` at the
/// normalised errors `e[·][j]` in the bands `b[·][j]` (see the module docs).
/// Each lane gets exactly the operations of the one-lane law, in the same
/// order, so its results are the same bits; the loops run across lanes, so
/// they vectorise and the lanes' dependency chains overlap. Lanes whose
/// state is not inside ([`first_exit`], checked by the caller) get
/// unspecified values, never a panic.
#[inline(always)]
pub fn law_lanes<const L: usize>(g: &GainLanes<L>, b: &BandLanes<L>, e: &Lanes3<L>) -> LawLanes<L> {
    const D: usize = MAX_STATE_DIM;
    // ε = ln((1+e)/(1−e)), one logarithm per component, its argument formed
    // from what the law needs anyway: with a = 1+e, b = 1−e (exact for
    // |e| ≥ ½, else rounded once) and inv_d = 1/(a·b), (1+e)/(1−e) =
    // a·a·inv_d. Four roundings (a·b, the division, a·a, the product) put
    // its relative error below 4·2⁻⁵³, so ε is within 4.5·10⁻¹⁶ + the
    // logarithm's error (1 ulp) of ln a − ln b, absolutely, on
    // the whole of (−1, 1) (see the module docs).
    let mut inv_d = [[0.0f64; L]; D];
    for k in 0..D {
        for j in 0..L {
            // 1 − e² factored so it keeps its relative accuracy near ±1.
            inv_d[k][j] = 1.0 / ((1.0 + e[k][j]) * (1.0 - e[k][j]));
        }
    }
    let mut l = [[0.0f64; L]; D];
    for ((li, di), ei) in l.iter_mut().zip(&inv_d).zip(e) {
        *li = eps_n(ei, di);
    }
    let mut out = LawLanes {
        kept: KeptLanes {
            e: *e,
            stiffness: [[0.0; L]; D],
            u: [[0.0; L]; D],
            max_abs_e: [0.0; L],
        },
        width: [[0.0; L]; D],
        eps: [[0.0; L]; D],
    };
    for k in 0..D {
        for j in 0..L {
            let eps = l[k][j];
            let s = inv_d[k][j] * b.inv_r[k][j];
            out.width[k][j] = 2.0 * b.r[k][j];
            out.eps[k][j] = eps;
            // u = −κ ξ ε, ξ = 4/((1 − e²) w) = 2 · inv_d · inv_r.
            out.kept.u[k][j] = g.neg_2k[j] * s * eps;
            // |du/dx| = 16 κ (1 + e ε) / (w² (1 − e²)²) = 4 κ (1 + e ε) inv_d² inv_r².
            out.kept.stiffness[k][j] = g.four_k[j] * (1.0 + e[k][j] * eps) * s * s;
        }
    }
    // No NaN in a lane that is inside (unused components are 0), so a
    // plain comparison does (`f64::max` would add NaN handling). Components
    // outer, lanes inner: each step is one select across the lanes.
    let m = &mut out.kept.max_abs_e;
    for ek in e {
        for j in 0..L {
            let a = ek[j].abs();
            m[j] = if a > m[j] { a } else { m[j] };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{stt_input, TubeController};

    /// A deterministic generator (SplitMix64) so failures reproduce.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.next()
        }
    }

    /// (Named for the table logarithm of sessions 12 to 15; kept with its
    /// tolerance for the table-free one.)
    #[test]
    fn table_logarithm_is_within_two_ulps_of_libm() {
        let mut rng = Rng(1);
        let mut ys: Vec<f64> = (0..200_000)
            .map(|_| 10f64.powf(rng.range(-17.0, 17.0)))
            .collect();
        ys.extend([1.0, 0.5, 2.0, 1.375, 0.6875, f64::MIN_POSITIVE, 1e300]);
        ys.extend((0..1000).map(|i| 1.0 + (i as f64 - 500.0) * 1e-6));
        for y in ys {
            let (got, want) = (ln(y), y.ln());
            let tol = 2.0 * (want.abs().next_up() - want.abs()) + 2.5e-16;
            assert!((got - want).abs() <= tol, "ln({y:e}): {got:e} vs {want:e}");
        }
    }

    #[test]
    fn logarithm_is_within_one_ulp_of_libm_and_the_same_bits_in_every_lane() {
        // fdlibm's bound is 1 ulp of the true value; glibc's is below 1 ulp
        // too, so this compares at 1 ulp of the result plus the width of
        // the libm result's own rounding (half an ulp).
        let mut rng = Rng(5);
        // Every magnitude of the normal range.
        let mut ys = Vec::with_capacity(240_000);
        for _ in 0..200_000 {
            ys.push(10f64.powf(rng.range(-300.0, 300.0)));
        }
        // Next to 1 (where ε is small), at the reduction's boundaries
        // (√2/2·2^k) and the arguments the law forms near a wall.
        ys.extend((0..20_000).map(|_| 1.0 + rng.range(-1e-3, 1e-3)));
        for k in -60..60 {
            let b = std::f64::consts::FRAC_1_SQRT_2 * 2f64.powi(k);
            ys.extend([b.next_down(), b, b.next_up()]);
            let edge = (OFF as i64 + i64::from(k) * (1 << 52)) as u64;
            ys.extend((0..50).map(|i| f64::from_bits(edge - 25 + i)));
        }
        ys.extend((1..200).map(|i| {
            let e = 1.0 - 10f64.powf(-(i as f64) * 0.07);
            (1.0 + e) / (1.0 - e)
        }));
        let far = ys
            .iter()
            .filter(|y| y.is_normal() && **y > 0.0)
            .find(|&&y| {
                let want = y.ln();
                (ln(y) - want).abs() > 1.5 * (want.abs().next_up() - want.abs())
            });
        assert_eq!(far, None, "more than 1.5 ulp from libm");
        assert_eq!(ln(1.0).to_bits(), 0.0f64.to_bits());
        // Every lane of every width gives the one-lane bits.
        for w in ys.chunks_exact(8).take(20_000) {
            let x: [f64; 8] = std::array::from_fn(|j| w[j]);
            let eight = ln_n(&x);
            let four = ln_n(&[x[3], x[2], x[1], x[0]]);
            for j in 0..8 {
                assert_eq!(eight[j].to_bits(), ln(x[j]).to_bits());
            }
            assert_eq!(four[0].to_bits(), eight[3].to_bits());
        }
    }

    #[test]
    fn eps_is_twice_atanh_on_both_sides_of_the_series_limit_in_any_lanes() {
        let mut rng = Rng(9);
        let mut es: Vec<f64> = (0..100_000).map(|_| rng.range(-1.0, 1.0)).collect();
        es.extend((0..20_000).map(|_| 10f64.powf(rng.range(-300.0, 0.0))));
        for b in [SERIES_LIMIT, -SERIES_LIMIT] {
            let mut v = b;
            for _ in 0..200 {
                es.extend([v, b + (b - v)]);
                v = v.next_up();
            }
        }
        es.extend((1..200).map(|i| 1.0 - 10f64.powf(-(i as f64) * 0.07)));
        es.extend([0.0, -0.0]);
        let eps1 = |e: f64| eps_n(&[e], &[1.0 / ((1.0 + e) * (1.0 - e))])[0];
        for &e in &es {
            let (got, want) = (eps1(e), 2.0 * libm::atanh(e));
            let ulp = want.abs().next_up() - want.abs();
            if e.abs() < SERIES_LIMIT {
                // Within 0.7 ulp of the exact value; musl's atanh (the
                // `libm` crate; `f64::atanh` loses bits next to ±1) within
                // about 1 ulp of it.
                assert!(
                    (got - want).abs() <= 2.0 * ulp,
                    "ε({e:e}): {got:e} vs {want:e}"
                );
            } else {
                // The rounded quotient's 4.5e-16 (plus 1 + 1 ulp).
                assert!(
                    (got - want).abs() <= 4.5e-16 + 2.0 * ulp,
                    "ε({e:e}): {got:e} vs {want:e}"
                );
            }
        }
        assert_eq!(eps1(0.0).to_bits(), 0.0f64.to_bits());
        // Lanes mixing both paths give each lane its one-lane bits.
        let mut mixed = es.clone();
        mixed.sort_by_key(|e| (e.to_bits().wrapping_mul(0x9e37_79b9_7f4a_7c15)) >> 40);
        for w in mixed.chunks_exact(4) {
            let e: [f64; 4] = std::array::from_fn(|j| w[j]);
            let inv_d: [f64; 4] = std::array::from_fn(|j| 1.0 / ((1.0 + e[j]) * (1.0 - e[j])));
            let four = eps_n(&e, &inv_d);
            for j in 0..4 {
                assert_eq!(four[j].to_bits(), eps1(e[j]).to_bits(), "ε({:e})", e[j]);
            }
        }
    }

    #[test]
    fn midpoint_taylor_form_matches_de_casteljau_up_to_degree_eight() {
        let mut rng = Rng(7);
        for d in 0..=FAST_DEGREE {
            for _ in 0..50 {
                let b: Vec<f64> = (0..=d).map(|_| rng.range(-100.0, 100.0)).collect();
                let a = midpoint_taylor(&b);
                let scale = b.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for i in 0..=64 {
                    let tau = i as f64 / 64.0;
                    let want = crate::poly::eval_f64(&b, tau);
                    let x = tau - 0.5;
                    let got = (0..=d).rev().fold(0.0, |v, j| v * x + a[j]);
                    assert!(
                        (want - got).abs() <= 1e-12 * scale,
                        "degree {d}, tau {tau}: {want} vs {got}"
                    );
                }
            }
        }
    }

    fn random_tube(rng: &mut Rng, dim: usize) -> Tube {
        let mut segs = Vec::new();
        let mut t = 0.0;
        for _ in 0..(1 + (rng.next() * 6.0) as usize) {
            let len = 10f64.powf(rng.range(-12.0, 2.0));
            let d = (rng.next() * (FAST_DEGREE as f64 + 2.99)) as usize; // up to 10
            let (mut lo, mut hi) = (Vec::new(), Vec::new());
            for _ in 0..dim {
                let base = rng.range(-1e3, 1e3);
                let l: Vec<f64> = (0..=d).map(|_| base + rng.range(-50.0, 50.0)).collect();
                let u: Vec<f64> = l.iter().map(|v| v + rng.range(1e-3, 10.0)).collect();
                lo.push(l);
                hi.push(u);
            }
            segs.push(Segment::new(t, t + len, lo, hi).unwrap());
            t += len;
        }
        Tube::new("r", segs).unwrap()
    }

    #[test]
    fn a_segment_window_holds_where_the_lookup_answers_that_segment() {
        let mut rng = Rng(11);
        for case in 0..200 {
            let tube = random_tube(&mut rng, 1 + case % 3);
            let segs = fast_segments(&tube, None);
            let h = tube.horizon();
            let mut times = vec![-1.0, -0.0, 0.0, h, 2.0 * h, f64::INFINITY, f64::NAN];
            for s in &segs {
                times.extend([s.t0, s.t1, s.t0.next_up(), s.t1.next_down()]);
                times.extend((0..20).map(|_| rng.range(s.t0, s.t1)));
            }
            for seg in 0..segs.len() {
                let (lo, hi) = segment_window(&segs, seg);
                for &t in &times {
                    let found = segment_at(&segs, t, seg);
                    if lo <= t && t < hi {
                        assert_eq!(found, seg, "case {case}, segment {seg}, t {t}");
                    } else if t.is_finite() {
                        // Outside the window a finite time is another
                        // segment's (the window only leaves out `+∞`, for
                        // the last segment, and NaN).
                        assert_ne!(found, seg, "case {case}, segment {seg}, t {t}");
                    }
                }
            }
        }
    }

    #[test]
    fn fast_bands_match_the_bernstein_reference_on_random_tubes() {
        let mut rng = Rng(42);
        for case in 0..300 {
            let dim = 1 + case % 3;
            let tube = random_tube(&mut rng, dim);
            let segs = fast_segments(&tube, None);
            let mut hint = 0;
            for i in 0..=200 {
                let t = tube.horizon() * (i as f64 / 200.0);
                let seg = segment_at(&segs, t, hint);
                assert_eq!(seg, tube.segment_index(t), "case {case}, t {t}");
                hint = seg;
                let b = bands(&segs, seg, t, dim, &tube, None);
                let (lo, hi) = tube.eval(t);
                let s = &tube.segments()[seg];
                for k in 0..dim {
                    let scale = s
                        .lower_coeffs(k)
                        .iter()
                        .chain(s.upper_coeffs(k))
                        .fold(0.0f64, |m, v| m.max(v.abs()));
                    let (c, r) = (0.5 * (hi[k] + lo[k]), 0.5 * (hi[k] - lo[k]));
                    assert!(
                        (b.c[k] - c).abs() <= 1e-12 * scale,
                        "case {case} t {t} k {k}: centre {} vs {c}",
                        b.c[k]
                    );
                    assert!(
                        (b.r[k] - r).abs() <= 1e-12 * scale,
                        "case {case} t {t} k {k}: half width {} vs {r}",
                        b.r[k]
                    );
                    assert_eq!(b.inv_r[k], 1.0 / b.r[k]);
                }
            }
        }
    }

    #[test]
    fn fast_law_matches_the_reference_law_on_random_states() {
        let mut rng = Rng(3);
        let tube = random_tube(&mut rng, 3);
        let ctl = TubeController::new(&tube, 1.7, None);
        let segs = fast_segments(&tube, None);
        let mut skipped = 0;
        for i in 0..20_000 {
            let t = rng.range(0.0, tube.horizon());
            let b = bands(&segs, segment_at(&segs, t, 0), t, 3, &tube, None);
            // errors spread over (−1, 1), with many just inside a wall
            let e: Vec<f64> = (0..3)
                .map(|_| {
                    let v = if i % 3 == 0 {
                        1.0 - 10f64.powf(rng.range(-13.0, -1.0))
                    } else {
                        rng.range(0.0, 0.999_999)
                    };
                    if rng.next() < 0.5 {
                        -v
                    } else {
                        v
                    }
                })
                .collect();
            let x = State::new(
                b.c[0] + e[0] * b.r[0],
                b.c[1] + e[1] * b.r[1],
                b.c[2] + e[2] * b.r[2],
            );
            // The same bands: this compares the law (the bands have their
            // own test above). With positions ~1e3 and widths ~1e-3, x
            // rounds by up to 1e-10 of the width, so a state meant 1e-13
            // inside may be outside: both must then say so.
            let (fast, reference) = match (law(1.7, 3, &b, &x), ctl.law_reference(&b, &x)) {
                (Ok(f), Ok(r)) => (f, r),
                (Err(f), Err(r)) => {
                    assert_eq!(f.dim, r.dim);
                    skipped += 1;
                    continue;
                }
                (f, r) => panic!("fast {f:?} vs reference {r:?}"),
            };
            for k in 0..3 {
                let ek = fast.e[k];
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
                // e itself: the reference divides by r where the fast path
                // multiplies by 1/r.
                assert!(
                    (ek - reference.e[k]).abs() <= 1e-12 * (1.0 + ek.abs()),
                    "e {ek} vs {}",
                    reference.e[k]
                );
                // The law and the stiffness at the same e, against the
                // reference formulas with ε = ln(1+e) − ln(1−e) in libm
                // (`stt_input`'s `ln_1p(2e/(1−e))` loses up to 1e-9 of ε
                // next to −1, where `2e/(1−e)` rounds; both arguments here
                // are exact for |e| ≥ ½).
                let w = 2.0 * b.r[k];
                let eps_ref = (1.0 + ek).ln() - (1.0 - ek).ln();
                let u = -1.7 * 4.0 / ((1.0 - ek) * (1.0 + ek) * w) * eps_ref;
                assert!(
                    rel(fast.u[k], u) <= 1e-12 || (fast.u[k] - u).abs() < 1e-14 / w,
                    "u at e={ek}: {} vs {u}",
                    fast.u[k]
                );
                if ek.abs() < 0.5 {
                    let u = stt_input(1.7, ek, w).unwrap();
                    assert!(rel(fast.u[k], u) <= 1e-12 || (fast.u[k] - u).abs() < 1e-14 / w);
                }
                let st = crate::control::stiffness_with_eps(1.7, ek, eps_ref, w);
                assert!(rel(fast.stiffness[k], st) <= 1e-12, "stiffness at e={ek}");
                assert!((fast.eps[k] - eps_ref).abs() <= 1e-15 * (1.0 + eps_ref.abs()));
            }
        }
        assert!(skipped < 200, "{skipped} states outside");
    }

    #[test]
    fn outside_or_degenerate_bands_are_exits() {
        let b = Bands {
            c: [0.0, 0.0, 0.0],
            r: [1.0, 0.0, 1.0],
            inv_r: [1.0, f64::INFINITY, 0.0],
        };
        let exit = law(1.0, 2, &b, &State::new(0.5, 0.0, 0.0)).unwrap_err();
        assert_eq!(exit.dim, 1);
        let exit = law(1.0, 1, &b, &State::new(-1.0, 0.0, 0.0)).unwrap_err();
        assert_eq!(exit, TubeExit { dim: 0, e: -1.0 });
        assert!(law(1.0, 1, &b, &State::new(f64::NAN, 0.0, 0.0)).is_err());
        // An unused component never exits and gets no input.
        let unused = Bands {
            inv_r: [1.0, 0.0, 0.0],
            ..b
        };
        let ok = law(1.0, 1, &unused, &State::new(0.25, 3.0, 7.0)).unwrap();
        assert_eq!((ok.u[1], ok.u[2], ok.e[2]), (0.0, 0.0, 0.0));
    }
}
