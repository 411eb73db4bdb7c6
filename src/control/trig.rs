//! UNTRUSTED. The omni robot's rotation `R(θ)`: a `sin_cos` of our own,
//! elementwise IEEE arithmetic only, so that the simulator's lanes compute it
//! in SIMD registers and a lane gets the bits of the scalar run on every
//! CPU (docs/design.md §3.4; issue 26 item 4).
//!
//! [`sin_cos_n`] takes `N` arguments at once (the lanes of a stage; `N = 1`
//! is [`sin_cos`], what the scalar first stage calls), with no branch on
//! a single lane's value for `|x| < 2²⁰`:
//!
//! 1. **Reduction by π/2 (Cody-Waite, three parts).** `n = rint(x·2/π)` by
//!    the `1.5·2⁵²` trick (its low bits are `n mod 4`, the quadrant). `π/2`
//!    is split as fdlibm's `P1 + P2 + P3 + P3t`, the first three of at most
//!    31 significant bits, so `n·P1`, `n·P2` and `n·P3` are exact for
//!    `|n| ≤ 2²⁰`. `x − n·P1` is exact (Sterbenz). The next two
//!    subtractions are error-free sums (Knuth's TwoSum: exact whatever the
//!    magnitudes, so no cancellation test is needed), and the rounding
//!    errors are gathered with `−n·P3t` into a tail. `y₀ + y₁` is then
//!    `x − n·π/2` with π/2 carried to about 151 bits, which fdlibm's
//!    analysis shows enough for every double below `2²⁰·π/2` (the third
//!    round of its `__rem_pio2`): even the doubles closest to a multiple
//!    of π/2 keep far more than the 53 correct bits the kernels need.
//!    fdlibm takes the second and third rounds only when the first
//!    cancels; here they are always taken, as error-free sums, so the lanes
//!    need no test.
//! 2. **The kernels on `[−π/4, π/4]`**: fdlibm's `__kernel_sin(y₀, y₁)`
//!    (odd minimax polynomial of degree 13, `|error| < 2⁻⁵⁸·|y|` before the
//!    last addition) and `__kernel_cos(y₀, y₁)` (even, degree 14, with
//!    `1 − y²/2` split so the last addition rounds once). Each result is the
//!    exact value rounded once plus an error below `2⁻⁵⁸` relative: within
//!    1 ulp of the true sine and cosine (fdlibm's bound; the unit test
//!    checks 1 ulp against glibc).
//! 3. **The quadrant, branch-free**: `(s, c)`, `(c, −s)`, `(−s, −c)`,
//!    `(−c, s)` for `n mod 4 = 0, 1, 2, 3`, by bit masks (a swap when `n`
//!    is odd, a sign flip by XOR).
//! 4. **Quadrant 0, shortened.** When every argument has `n = 0` (|x| up
//!    to about π/4: a heading inside its band, where campaigns spend their
//!    time), the reduction gives `y₀ = x + 0` (`−0` becomes `+0`) and
//!    `y₁ = +0` exactly, and the select is the identity. The kernels are
//!    then taken at `(x + 0, 0)` directly: the same bits, without the
//!    reduction's chain of dependent sums at each of a substep's four
//!    stages. The one test is on all lanes at once, so a lane's bits do
//!    not depend on its neighbours.
//!
//! Arguments with `|x| ≥ 2²⁰`, `±∞` and NaN (a run whose heading has
//! already left every band) take the slow path: the `libm` crate's
//! `sincos` (fdlibm's Payne-Hanek reduction in integer arithmetic, no fused
//! multiply-add, so it too is the same bits on every CPU), per lane. `±∞`
//! and NaN give NaN.
//!
//! **The stages' headings by angle addition** ([`Heading::near`]). A
//! substep's first stage takes [`sin_cos_n`] at the state's heading `θ`;
//! its other three stages are at headings `θ_s = θ + k·hh` that moved by
//! a small `δ` (a campaign's `|δ|` is mostly `2⁻¹⁵…2⁻¹²`). With
//! `δ = θ_s − θ` (rounded; exact when `θ`'s exponent is at least `δ`'s,
//! by Dekker's Fast2Sum, so that `θ + δ = θ_s`) and `z = δ²`,
//!
//! - `sin δ ≈ σ = δ + z·δ·(S1 + z·(S2 + z·S3))` and
//!   `cos δ − 1 ≈ m = z·(C1 + z·(C2 + z·C3))`, the Taylor coefficients
//!   rounded to doubles ([`NEAR_LIMIT`] `= 2⁻⁶`: the first omitted terms are
//!   below `2⁻⁶⁶·|δ|` and `2⁻⁶³`);
//! - `sin θ_s = s + (s·m + c·σ)`, `cos θ_s = c + (c·m − s·σ)`, with `(s, c)`
//!   the first stage's values.
//!
//! **Error bound**, `u = 2⁻⁵³`, for `|δ| < 2⁻⁶`: the computed values `S`,
//! `C` satisfy `|S − sin θ_s| ≤ u·(3·|sin θ_s| + 9·|δ|)` and
//! `|C − cos θ_s| ≤ u·(3·|cos θ_s| + 9·|δ|)` (plus `2⁻¹⁰⁷⁰` for subnormal
//! values). Sketch, for the sine: `s` and `c` are within 1 ulp
//! (`≤ 2u·|sin θ|`, `≤ 2u·|cos θ|`); `|σ − sin δ| ≤ 1.01·u·|δ|` (its
//! last addition rounds, the correction `|z·δ·p| ≤ |δ|·2⁻¹⁴` carries a
//! few `u` of itself, truncation `2⁻⁶⁶·|δ|`) and `|m − (cos δ − 1)| ≤
//! 6.2u·δ²` (three roundings, truncation `δ²·z³/8! ≤ 3.2u·δ²`); the inner
//! sum is then within `u·(3.01 + 1 + 1)·|δ| + 9.2u·δ² ≤ 5.2u·|δ|`
//! of `sin θ·(cos δ − 1) + cos θ·sin δ` (the inputs' errors, the two
//! products' and the sum's roundings); the last addition rounds by
//! `≤ u·|sin θ_s|`; a rounded `δ` moves the target by `≤ u·|δ|`; and
//! `|sin θ| ≤ |sin θ_s| + |δ|`. In all `3u·|sin θ_s| + 8.2u·|δ|`. Where
//! `θ_s` is near a zero of the sine, cancellation leaves the bound absolute,
//! `≈ 9u·|δ|` (the rotation's entries enter `ẋ` as absolute errors; the
//! plant's own product `c·u₀ − s·u₁` rounds by `u·|u|`). The unit tests
//! check the bound against the `libm` crate's `sin` and `cos` of `θ_s`
//! (within 1 ulp themselves) on random and edge arguments; the largest
//! error they see is printed.
//!
//! A lane whose `|δ|` is at or above the limit, or NaN (a NaN or infinite
//! heading), takes [`sin_cos_n`] at `θ_s`; the choice is each lane's own,
//! and a row of lanes all below it skips `sin_cos_n`.
//!
//! No fused multiply-add is formed (Rust never contracts `a * b + c`), so
//! the bits do not depend on the instruction set the lanes are compiled
//! for.

/// `2/π` (the constants are fdlibm's, by their bits).
const INV_PIO2: f64 = f64::from_bits(0x3fe4_5f30_6dc9_c883);
/// `1.5·2⁵²`: `x·2/π + TO_INT` rounds `x·2/π` to an integer in its low bits.
const TO_INT: f64 = 6_755_399_441_055_744.0;
/// `π/2 = P1 + P2 + P3 + P3T` (fdlibm's `pio2_1`, `pio2_2`, `pio2_3`,
/// `pio2_3t`; the first three have their low bits zero).
const PIO2_1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000);
const PIO2_2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000);
const PIO2_3: f64 = f64::from_bits(0x3ba3_198a_2e00_0000);
const PIO2_3T: f64 = f64::from_bits(0x397b_839a_2520_49c1);
/// Below this `|x|` the reduction's products are exact (fast path).
const FAST_LIMIT: f64 = 1_048_576.0;

/// fdlibm's kernel coefficients by their bits: row `i` holds `S(i+1)` of
/// `__kernel_sin` and `C(i+1)` of `__kernel_cos`.
const KERNEL: [[u64; 2]; 6] = [
    [0xbfc5_5555_5555_5549, 0x3fa5_5555_5555_554c],
    [0x3f81_1111_1110_f8a6, 0xbf56_c16c_16c1_5177],
    [0xbf2a_01a0_19c1_61d5, 0x3efa_01a0_19cb_1590],
    [0x3ec7_1de3_57b1_fe7d, 0xbe92_7e4f_809c_52ad],
    [0xbe5a_e5e6_8a2b_9ceb, 0x3e21_ee9e_bdb4_b1c4],
    [0x3de5_d93a_5acf_d57c, 0xbda8_fae9_be88_38d4],
];

/// Column `c` of [`KERNEL`] as numbers.
#[inline(always)]
fn coefficients(c: usize) -> [f64; 6] {
    KERNEL.map(|row| f64::from_bits(row[c]))
}

/// `|x| < 2²⁰` (false for NaN): the fast path's arguments.
#[inline(always)]
fn in_fast_range(x: f64) -> bool {
    x.abs() < FAST_LIMIT
}

/// `a + b = s + err` exactly (Knuth's TwoSum, any magnitudes).
#[inline(always)]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `sin(y₀ + y₁)` for `|y₀ + y₁| ≤ π/4` (fdlibm `__kernel_sin`, `iy = 1`).
#[inline(always)]
fn kernel_sin(x: f64, y: f64) -> f64 {
    let [s1, s2, s3, s4, s5, s6] = coefficients(0);
    let z = x * x;
    let w = z * z;
    let r = s2 + z * (s3 + z * s4) + z * w * (s5 + z * s6);
    let v = z * x;
    x - ((z * (0.5 * y - v * r) - y) - v * s1)
}

/// `cos(y₀ + y₁)` for `|y₀ + y₁| ≤ π/4` (fdlibm `__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let [c1, c2, c3, c4, c5, c6] = coefficients(1);
    let z = x * x;
    let w = z * z;
    let r = z * (c1 + z * (c2 + z * c3)) + w * w * (c4 + z * (c5 + z * c6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// `(sin x_j, cos x_j)` for every `j` (see the module docs): the same bits
/// for an argument whichever lane it is in and whatever `N` is.
#[inline(always)]
pub fn sin_cos_n<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut sin = [0.0f64; N];
    let mut cos = [0.0f64; N];
    let mut big = [0.0f64; N];
    let mut n = [0.0f64; N];
    let mut slow = false;
    let mut turned = false;
    for j in 0..N {
        slow |= !in_fast_range(x[j]);
        big[j] = x[j] * INV_PIO2 + TO_INT;
        n[j] = big[j] - TO_INT;
        turned |= n[j] != 0.0;
    }
    if !turned {
        // Every lane in quadrant 0 (|x| ≲ π/4, a heading in its band;
        // NaN has n = NaN and is `turned`): the reduction gives y₀ = x + 0,
        // y₁ = +0 and the quadrant select the identity exactly, so
        // skipping both gives the same bits (module docs, item 4).
        for j in 0..N {
            let y0 = x[j] + 0.0;
            sin[j] = kernel_sin(y0, 0.0);
            cos[j] = kernel_cos(y0, 0.0);
        }
        return (sin, cos);
    }
    for j in 0..N {
        let (xj, n) = (x[j], n[j]);
        // Three-part reduction: x − n·P1 is exact, the rest error-free.
        let r1 = xj - n * PIO2_1;
        let (r2, e2) = two_sum(r1, -(n * PIO2_2));
        let (r3, e3) = two_sum(r2, -(n * PIO2_3));
        let tail = (e2 + e3) - n * PIO2_3T;
        let (y0, y1) = two_sum(r3, tail);
        let s = kernel_sin(y0, y1);
        let c = kernel_cos(y0, y1);
        // Quadrant n mod 4 (the low bits of `big`, also for n < 0).
        let q = big[j].to_bits();
        let swap = 0u64.wrapping_sub(q & 1);
        let (sb, cb) = (s.to_bits(), c.to_bits());
        let so = (sb & !swap) | (cb & swap);
        let co = (cb & !swap) | (sb & swap);
        sin[j] = f64::from_bits(so ^ ((q & 2) << 62));
        cos[j] = f64::from_bits(co ^ ((q.wrapping_add(1) & 2) << 62));
    }
    if slow {
        for j in 0..N {
            if !in_fast_range(x[j]) {
                (sin[j], cos[j]) = libm::sincos(x[j]);
            }
        }
    }
    (sin, cos)
}

/// Below this `|δ|` a stage heading `θ + δ` takes the angle addition
/// ([`Heading::near`]): `2⁻⁶`, where the polynomials' truncation is below
/// `2⁻⁶⁶·|δ|` (sine) and `2⁻⁶³` (cosine); see the module docs.
pub const NEAR_LIMIT: f64 = 1.0 / 64.0;

/// `|δ| <` [`NEAR_LIMIT`] (false for NaN): the angle addition's
/// arguments.
#[inline(always)]
fn is_near(d: f64) -> bool {
    d.abs() < NEAR_LIMIT
}

/// Taylor coefficients of `sin δ = δ + δ³·(S1 + δ²·(S2 + δ²·S3))` and
/// `cos δ − 1 = δ²·(C1 + δ²·(C2 + δ²·C3))`, rounded to doubles.
const NEAR_SIN: [f64; 3] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0];
const NEAR_COS: [f64; 3] = [-0.5, 1.0 / 24.0, -1.0 / 720.0];

/// The headings `θ_j` of `N` lanes with their sines and cosines (what a
/// substep's first stage computes, for the other stages to start from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heading<const N: usize> {
    /// `θ_j`.
    pub theta: [f64; N],
    /// `sin θ_j`.
    pub sin: [f64; N],
    /// `cos θ_j`.
    pub cos: [f64; N],
}

impl<const N: usize> Default for Heading<N> {
    fn default() -> Self {
        Heading {
            theta: [0.0; N],
            sin: [0.0; N],
            cos: [1.0; N],
        }
    }
}

impl<const N: usize> Heading<N> {
    /// The headings `theta` by [`sin_cos_n`].
    #[inline(always)]
    pub fn of(theta: &[f64; N]) -> Heading<N> {
        let (sin, cos) = sin_cos_n(theta);
        Heading {
            theta: *theta,
            sin,
            cos,
        }
    }

    /// `(sin t_j, cos t_j)` of headings `t` near `self`'s, by angle
    /// addition from `self`'s sines and cosines with `δ_j = t_j − θ_j` (see
    /// the module docs for the error bound): each lane whose `|δ_j|` is at
    /// or above [`NEAR_LIMIT`] (or NaN) takes [`sin_cos_n`] instead, by its
    /// own `δ_j`, so a lane's bits do not depend on its neighbours.
    #[inline(always)]
    pub fn near(&self, t: &[f64; N]) -> ([f64; N], [f64; N]) {
        let [s1, s2, s3] = NEAR_SIN;
        let [c1, c2, c3] = NEAR_COS;
        let mut sin = [0.0f64; N];
        let mut cos = [0.0f64; N];
        let mut delta = [0.0f64; N];
        let mut far = false;
        for j in 0..N {
            delta[j] = t[j] - self.theta[j];
            far |= !is_near(delta[j]);
        }
        for j in 0..N {
            let d = delta[j];
            let z = d * d;
            let sd = d + z * d * (s1 + z * (s2 + z * s3));
            let cm = z * (c1 + z * (c2 + z * c3));
            let (s, c) = (self.sin[j], self.cos[j]);
            sin[j] = s + (s * cm + c * sd);
            cos[j] = c + (c * cm - s * sd);
        }
        if far {
            let (fs, fc) = sin_cos_n(t);
            for j in 0..N {
                if !is_near(delta[j]) {
                    (sin[j], cos[j]) = (fs[j], fc[j]);
                }
            }
        }
        (sin, cos)
    }
}

/// `(sin x, cos x)`: the one-lane [`sin_cos_n`], the same bits (what the
/// scalar first stage of a substep calls).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let (s, c) = sin_cos_n(&[x]);
    (s[0], c[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance between `a` and `b` in ulps of the larger magnitude.
    fn ulps(a: f64, b: f64) -> f64 {
        let m = a.abs().max(b.abs());
        let ulp = if m == 0.0 {
            f64::from_bits(1)
        } else {
            m.next_up() - m
        };
        (a - b).abs() / ulp
    }

    fn check(x: f64) {
        let (s, c) = sin_cos(x);
        let (ws, wc) = x.sin_cos();
        assert!(ulps(s, ws) <= 1.0, "sin({x:e}) = {s:e}, libm {ws:e}");
        assert!(ulps(c, wc) <= 1.0, "cos({x:e}) = {c:e}, libm {wc:e}");
    }

    /// SplitMix64, so failures reproduce.
    fn rng(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    #[test]
    fn within_one_ulp_of_libm_over_a_wide_range() {
        let mut st = 5u64;
        for i in 0..400_000 {
            let u = (rng(&mut st) >> 11) as f64 / (1u64 << 53) as f64;
            let x = match i % 4 {
                // The heading's range, where campaigns spend their time.
                0 => 4.0 * u - 2.0,
                1 => 200.0 * u - 100.0,
                // Every magnitude from 2⁻³⁰ to 2⁴⁰, both signs.
                2 => (if u < 0.5 { -1.0 } else { 1.0 }) * 2f64.powf(70.0 * (2.0 * u % 1.0) - 30.0),
                // Random bit patterns (finite ones below 2¹⁰⁰).
                _ => {
                    let v = f64::from_bits(rng(&mut st));
                    if v.is_finite() && v.abs() < 1e30 {
                        v
                    } else {
                        u
                    }
                }
            };
            check(x);
        }
    }

    #[test]
    fn within_one_ulp_at_the_reductions_edges() {
        // Next to multiples of π/4 (quadrant boundaries and the kernels'
        // interval ends), up to the fast path's limit and past it.
        for k in (-2000i64..=2000).chain([1 << 18, 1 << 19, 1_334_000, -1_334_000]) {
            let m = k as f64 * std::f64::consts::FRAC_PI_4;
            let mut x = m;
            for _ in 0..8 {
                check(x);
                check(-x);
                x = x.next_up();
            }
            let mut x = m;
            for _ in 0..8 {
                check(x);
                x = x.next_down();
            }
        }
        // Around the fast path's limit, tiny and subnormal.
        for x in [
            5.0 * std::f64::consts::FRAC_PI_2,
            1_048_575.999_999_999_9,
            1_048_576.0,
            1_048_576.000_000_000_2,
            1e-300,
            f64::from_bits(1),
            0.0,
            1e6,
            1e22,
            f64::MAX,
        ] {
            check(x);
            check(-x);
        }
        // sin(−0) is +0 here (the error-free sums do not keep the sign of
        // a zero), equal to libm's −0 as a value.
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0), (0.0, 1.0));
    }

    #[test]
    fn the_quadrant_zero_shortcut_gives_the_reductions_bits() {
        // `sin_cos_n` skips the reduction when every lane has n = 0; a lane
        // with n ≠ 0 next to it (2.0) makes it take the reduction.
        let mut st = 3u64;
        let mut xs: Vec<f64> = (0..20_000)
            .map(|_| 1.6 * ((rng(&mut st) >> 11) as f64 / (1u64 << 53) as f64) - 0.8)
            .collect();
        xs.extend([0.0, -0.0, 1e-300, -1e-300, 0.785, -0.785]);
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        for x in xs {
            let one = bits(sin_cos(x));
            let (s, c) = sin_cos_n(&[x]);
            assert_eq!(bits((s[0], c[0])), one, "{x}");
            let (s, c) = sin_cos_n(&[x, 2.0]);
            assert_eq!(bits((s[0], c[0])), one, "{x}");
        }
    }

    #[test]
    fn nan_and_infinities_give_nan() {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan(), "{x}");
        }
    }

    #[test]
    fn every_lane_gets_the_one_lane_bits() {
        let mut st = 9u64;
        let xs: Vec<f64> = (0..4096)
            .map(|i| {
                let u = (rng(&mut st) >> 11) as f64 / (1u64 << 53) as f64;
                match i % 5 {
                    0 => f64::NAN,
                    1 => 3e6 * (u - 0.5),
                    _ => 8.0 * (u - 0.5),
                }
            })
            .collect();
        for chunk in xs.chunks_exact(8) {
            let x: [f64; 8] = chunk.try_into().unwrap();
            let (s, c) = sin_cos_n(&x);
            let (s4, c4) = sin_cos_n(&[x[4], x[5], x[6], x[7]]);
            for j in 0..8 {
                let (s1, c1) = sin_cos(x[j]);
                assert_eq!(s[j].to_bits(), s1.to_bits());
                assert_eq!(c[j].to_bits(), c1.to_bits());
                if j >= 4 {
                    assert_eq!(
                        (s4[j - 4].to_bits(), c4[j - 4].to_bits()),
                        (s1.to_bits(), c1.to_bits())
                    );
                }
            }
        }
    }

    /// `(sin, cos)` of stage heading `ts` from the first stage at `theta`,
    /// one lane.
    fn near1(theta: f64, ts: f64) -> (f64, f64) {
        let (s, c) = Heading::of(&[theta]).near(&[ts]);
        (s[0], c[0])
    }

    /// The error of `near1(theta, ts)` against the `libm` crate's values at
    /// `ts`, in units of the module docs' bound `u·(3|v| + 9|δ|)`, with
    /// libm's own error (1 ulp) allowed on top; panics beyond 1.
    fn near_error(theta: f64, ts: f64) -> f64 {
        let u = f64::EPSILON / 2.0;
        let d = (ts - theta).abs();
        let (s, c) = near1(theta, ts);
        let mut worst = 0.0f64;
        for (got, want) in [(s, libm::sin(ts)), (c, libm::cos(ts))] {
            let libm_ulp = want.abs().next_up() - want.abs();
            let bound = u * (3.0 * want.abs() + 9.0 * d) + f64::from_bits(1 << 52) / 4.0;
            let err = (got - want).abs();
            assert!(
                err <= bound + libm_ulp,
                "θ = {theta:e}, θ_s = {ts:e}: {got:e} against libm {want:e}, error {err:e} > {bound:e} + {libm_ulp:e}"
            );
            worst = worst.max((err - libm_ulp).max(0.0) / bound);
        }
        worst
    }

    #[test]
    fn stage_headings_by_angle_addition_are_within_their_bound() {
        let mut st = 17u64;
        let mut unif = || (rng(&mut st) >> 11) as f64 / (1u64 << 53) as f64;
        let mut worst = 0.0f64;
        for i in 0..400_000 {
            let (a, b, c) = (unif(), unif(), unif());
            let theta = match i % 4 {
                // The heading's range, and well beyond it.
                0 => 4.0 * a - 2.0,
                1 => 400.0 * a - 200.0,
                // Tiny headings (where θ_s's exponent may exceed θ's).
                2 => (a - 0.5) * 2f64.powf(-40.0 * b),
                // Next to multiples of π/2, where a sine or cosine is 0.
                _ => (200.0 * a - 100.0).round() * std::f64::consts::FRAC_PI_2 + (b - 0.5) * 1e-3,
            };
            // δ = k·hh of every magnitude up to the limit, both signs.
            let delta = (c - 0.5) * 2.0 * NEAR_LIMIT * 2f64.powf(-30.0 * unif());
            let ts = theta + delta;
            worst = worst.max(near_error(theta, ts));
        }
        // Edges: δ just below the limit, ±0, headings at 0 and near 2²⁰.
        let below = NEAR_LIMIT.next_down();
        for theta in [
            0.0,
            -0.0,
            1e-300,
            0.785,
            -std::f64::consts::FRAC_PI_2,
            3.0,
            1_048_575.5,
            2e6,
        ] {
            for ts in [theta + below, theta - below, theta, theta + 1e-300, -theta] {
                if (ts - theta).abs() < NEAR_LIMIT {
                    worst = worst.max(near_error(theta, ts));
                }
            }
        }
        println!("largest error: {worst:.3} of the bound");
        assert!(worst <= 1.0);
    }

    #[test]
    fn headings_at_or_beyond_the_limit_take_sin_cos_with_its_bits() {
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        for theta in [0.0, 0.3, -2.0, 1e5] {
            for d in [NEAR_LIMIT, -NEAR_LIMIT, 0.5, -3.0, 1e9] {
                let ts = theta + d;
                assert!((ts - theta).abs() >= NEAR_LIMIT);
                assert_eq!(bits(near1(theta, ts)), bits(sin_cos(ts)), "{theta} {ts}");
            }
        }
        // A NaN first heading (δ is NaN) takes `sin_cos` at the stage's.
        assert_eq!(bits(near1(f64::NAN, 0.1)), bits(sin_cos(0.1)));
        // A NaN or infinite stage heading gives NaN.
        for (theta, ts) in [
            (f64::NAN, f64::NAN),
            (0.1, f64::NAN),
            (f64::INFINITY, f64::INFINITY),
            (0.1, f64::NEG_INFINITY),
        ] {
            let (s, c) = near1(theta, ts);
            assert!(s.is_nan() && c.is_nan(), "{theta} {ts}");
        }
    }

    #[test]
    fn every_lane_gets_the_one_lane_bits_on_either_path() {
        let mut st = 23u64;
        let mut unif = || (rng(&mut st) >> 11) as f64 / (1u64 << 53) as f64;
        for _ in 0..4096 {
            let mut theta = [0.0f64; 8];
            let mut ts = [0.0f64; 8];
            for j in 0..8 {
                theta[j] = 6.0 * (unif() - 0.5);
                let r = unif();
                ts[j] = theta[j]
                    + if r < 0.1 {
                        f64::NAN
                    } else if r < 0.3 {
                        4.0 * NEAR_LIMIT * (unif() - 0.5)
                    } else {
                        2e-3 * (unif() - 0.5)
                    };
            }
            let (s, c) = Heading::of(&theta).near(&ts);
            let t4: [f64; 4] = theta[4..].try_into().unwrap();
            let s4: [f64; 4] = ts[4..].try_into().unwrap();
            let (s4, c4) = Heading::of(&t4).near(&s4);
            for j in 0..8 {
                let (s1, c1) = near1(theta[j], ts[j]);
                assert_eq!(
                    (s[j].to_bits(), c[j].to_bits()),
                    (s1.to_bits(), c1.to_bits())
                );
                if j >= 4 {
                    assert_eq!(
                        (s4[j - 4].to_bits(), c4[j - 4].to_bits()),
                        (s1.to_bits(), c1.to_bits())
                    );
                }
            }
        }
    }
}
