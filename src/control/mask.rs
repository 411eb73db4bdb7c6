//! UNTRUSTED. Lane masks (issue 26): per lane all ones (true) or all zeros
//! (false), 64 bits wide like the `f64` they select, so that the stepping
//! in lanes ([`super::run::LaneRuns`]) and the kernel's exit test
//! ([`super::lanes`]) are loops across lanes of compares, `and`s and
//! blends, which vectorise, instead of a branch per lane. (`[bool; M]`
//! masks do not: every select widened its bytes lane by lane.)
//!
//! A select takes the bits of one operand, so it changes no value.

/// A mask of `M` lanes.
pub(crate) type Mask<const M: usize> = [u64; M];

/// `b` as a lane of a mask.
#[inline(always)]
pub(crate) fn of(b: bool) -> u64 {
    u64::from(b).wrapping_neg()
}

/// `yes` where the lane `m` is set, else `no` (their bits).
#[inline(always)]
pub(crate) fn pick(m: u64, yes: f64, no: f64) -> f64 {
    f64::from_bits((yes.to_bits() & m) | (no.to_bits() & !m))
}

/// `v` into the lanes `m` of `into`.
#[inline(always)]
pub(crate) fn select_into<const M: usize>(m: &Mask<M>, v: &[f64; M], into: &mut [f64; M]) {
    for j in 0..M {
        into[j] = pick(m[j], v[j], into[j]);
    }
}

/// Some lane is set.
#[inline(always)]
pub(crate) fn any<const M: usize>(m: &Mask<M>) -> bool {
    m.iter().fold(0, |acc, &v| acc | v) != 0
}

/// The lanes set in `m` as booleans.
#[inline(always)]
pub(crate) fn set(m: u64) -> bool {
    m != 0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pick_takes_the_bits_of_one_operand() {
        let values = [0.0, -0.0, 1.5, f64::NAN, -f64::NAN, f64::INFINITY, 5e-324];
        for &a in &values {
            for &b in &values {
                assert_eq!(pick(of(true), a, b).to_bits(), a.to_bits());
                assert_eq!(pick(of(false), a, b).to_bits(), b.to_bits());
            }
        }
        let mut into = [1.0, 2.0, 3.0];
        select_into(
            &[of(true), of(false), of(true)],
            &[-1.0, -2.0, -3.0],
            &mut into,
        );
        assert_eq!(into, [-1.0, 2.0, -3.0]);
        assert!(any(&[0, 0, of(true)]) && !any(&[0u64; 3]));
        assert!(set(of(true)) && !set(of(false)));
    }
}
