//! UNTRUSTED. Each lane's band polynomials, loaded once per segment and
//! evaluated in the lanes (issue 26).
//!
//! A substep evaluates the bands twice (at `t + h/2` and at `t + h`), and a
//! segment lasts at least [`super::sim::SEGMENT_SUBSTEPS`] substeps. So
//! [`PolyLanes::set`] copies a segment's Taylor coefficients
//! ([`FastSegment`]) into a lane only when the lane's segment changes, and
//! otherwise writes the time alone; [`PolyLanes::eval`] then runs Horner's
//! scheme for every lane at once, in the kernel's instruction set.
//!
//! **The same bits as [`centres_and_halves`].** Each lane gets exactly the
//! scalar operations, in their order: the clamped local time, then
//! `c ← c·x + a_i` from the lane's own degree down (a lane of lower degree
//! than another in the batch takes its top coefficient when the loop
//! reaches its degree, and the steps above it are discarded by a select).
//! Segments of degree above [`FAST_DEGREE`] are evaluated by the scalar
//! path at every attempt and stored as a polynomial of degree 0.

use super::fast::{centres_and_halves, BandLanes, FastSegment, Lanes3, FAST_DEGREE};
use super::MAX_STATE_DIM;
use crate::tube::Tube;

const D: usize = MAX_STATE_DIM;

/// The band polynomials of each lane's segment and the time to evaluate
/// them at (structure of arrays, `[i][k][j]`: coefficient `i` of component
/// `k` in lane `j`).
#[derive(Debug, Clone, Copy)]
pub struct PolyLanes<const L: usize> {
    /// The segment each lane holds, by address (0: none, or one of degree
    /// above [`FAST_DEGREE`], whose values are written at every attempt).
    /// The controllers outlive every batch, so an address names one segment.
    held: [usize; L],
    t0: [f64; L],
    inv_len: [f64; L],
    degree: [usize; L],
    centre: [Lanes3<L>; FAST_DEGREE + 1],
    half: [Lanes3<L>; FAST_DEGREE + 1],
    /// The time of the bands.
    pub t: [f64; L],
}

impl<const L: usize> Default for PolyLanes<L> {
    /// Constant bands in which the zero state is the centre (idle lanes).
    fn default() -> PolyLanes<L> {
        let mut half = [[[0.0; L]; D]; FAST_DEGREE + 1];
        half[0] = [[1.0; L]; D];
        PolyLanes {
            held: [0; L],
            t0: [0.0; L],
            inv_len: [0.0; L],
            degree: [0; L],
            centre: [[[0.0; L]; D]; FAST_DEGREE + 1],
            half,
            t: [0.0; L],
        }
    }
}

impl<const L: usize> PolyLanes<L> {
    /// Lane `j` evaluates segment `s` at `t` (`tube` and `heading` as
    /// [`centres_and_halves`] takes them, for segments of high degree).
    #[inline(always)]
    pub fn set(
        &mut self,
        j: usize,
        s: &FastSegment,
        t: f64,
        tube: &Tube,
        heading: Option<(f64, f64)>,
    ) {
        self.t[j] = t;
        let Some(deg) = s.degree else {
            let b = centres_and_halves(s, t, tube, heading);
            self.held[j] = 0;
            self.degree[j] = 0;
            for k in 0..D {
                self.centre[0][k][j] = b.c[k];
                self.half[0][k][j] = b.r[k];
            }
            return;
        };
        let id = std::ptr::from_ref(s) as usize;
        if self.held[j] == id {
            return;
        }
        self.held[j] = id;
        self.t0[j] = s.t0;
        self.inv_len[j] = s.inv_len;
        self.degree[j] = deg;
        for i in 0..=deg {
            for k in 0..D {
                self.centre[i][k][j] = s.centre[i][k];
                self.half[i][k][j] = s.half[i][k];
            }
        }
    }

    /// The centres and half widths of every lane at its time (`inv_r` left
    /// 0: see [`BandLanes::with_inverse`]).
    #[inline(always)]
    pub fn eval(&self) -> BandLanes<L> {
        // The local time, clamped, about the midpoint (as the scalar path).
        let x: [f64; L] = std::array::from_fn(|j| {
            ((self.t[j] - self.t0[j]) * self.inv_len[j]).clamp(0.0, 1.0) - 0.5
        });
        let top = self.degree.iter().copied().max().unwrap_or(0);
        // One row at a time through one function: evaluated together, the
        // two rows' loop kept the half widths in permuted halves of the
        // registers (12 shuffles per step).
        BandLanes {
            c: horner(&self.centre, &self.degree, top, &x),
            r: horner(&self.half, &self.degree, top, &x),
            inv_r: [[0.0; L]; D],
        }
    }

    /// The first `M ≤ L` lanes.
    #[cfg(test)]
    pub fn narrow<const M: usize>(&self) -> PolyLanes<M> {
        use super::fast::{cut, cut3};
        PolyLanes {
            held: cut(&self.held),
            t0: cut(&self.t0),
            inv_len: cut(&self.inv_len),
            degree: cut(&self.degree),
            centre: std::array::from_fn(|i| cut3(&self.centre[i])),
            half: std::array::from_fn(|i| cut3(&self.half[i])),
            t: cut(&self.t),
        }
    }
}

/// Horner's scheme in every lane, from lane `j`'s own degree `degree[j] ≤
/// top` down: `v ← v·x_j + a_i` (see the module docs).
#[inline(always)]
fn horner<const L: usize>(
    a: &[Lanes3<L>; FAST_DEGREE + 1],
    degree: &[usize; L],
    top: usize,
    x: &[f64; L],
) -> Lanes3<L> {
    let mut v = a[top];
    if degree.iter().all(|&d| d == top) {
        // The common case, every lane of one degree: no select.
        for ai in a[..top].iter().rev() {
            for (vk, ak) in v.iter_mut().zip(ai) {
                for j in 0..L {
                    vk[j] = vk[j] * x[j] + ak[j];
                }
            }
        }
        return v;
    }
    for i in (0..top).rev() {
        // All ones where lane `j` has a coefficient above `i` (a bit
        // select, so that the loop stays branch-free across lanes).
        let below: [u64; L] = std::array::from_fn(|j| u64::from(i < degree[j]).wrapping_neg());
        for (vk, ak) in v.iter_mut().zip(&a[i]) {
            for j in 0..L {
                vk[j] = select(below[j], vk[j] * x[j] + ak[j], ak[j]);
            }
        }
    }
    v
}

/// `a` where `mask` is all ones, `b` where it is zero (bit for bit).
#[inline(always)]
fn select(mask: u64, a: f64, b: f64) -> f64 {
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::fast::fast_segments;
    use crate::tube::Segment;

    /// A tube whose segments have degrees 0 to 10 (those above
    /// [`FAST_DEGREE`] take the scalar path), with uneven coefficients.
    fn mixed_tube() -> Tube {
        let mut segs = Vec::new();
        let mut t = 0.0;
        for d in 0..=10usize {
            let len = 0.3 + 0.1 * d as f64;
            let coef = |k: usize, i: usize| ((d * 7 + k * 3 + i) as f64 * 0.37).sin();
            let lo: Vec<Vec<f64>> = (0..2)
                .map(|k| (0..=d).map(|i| coef(k, i)).collect())
                .collect();
            let hi: Vec<Vec<f64>> = lo
                .iter()
                .map(|l| {
                    l.iter()
                        .enumerate()
                        .map(|(i, v)| v + 0.5 + 0.01 * i as f64)
                        .collect()
                })
                .collect();
            segs.push(Segment::new(t, t + len, lo, hi).unwrap());
            t += len;
        }
        Tube::new("m", segs).unwrap()
    }

    #[test]
    fn lanes_of_mixed_degrees_give_the_scalar_bands_bit_for_bit() {
        let tube = mixed_tube();
        let heading = Some((-0.25, 0.75));
        let segs = fast_segments(&tube, heading);
        let mut lanes = PolyLanes::<4>::default();
        // Every lane visits the segments in its own order (reloads, repeats
        // and breakpoints included), so each batch mixes degrees.
        for round in 0..60usize {
            let mut want = Vec::new();
            for j in 0..4 {
                let seg = (round * (j + 1) + j * 5) % segs.len();
                let s = &segs[seg];
                let t = s.t0 + (s.t1 - s.t0) * ((round + j) % 5) as f64 / 4.0;
                lanes.set(j, s, t, &tube, heading);
                want.push(centres_and_halves(s, t, &tube, heading));
            }
            let got = lanes.eval();
            for (j, b) in want.iter().enumerate() {
                for k in 0..D {
                    assert_eq!(got.c[k][j].to_bits(), b.c[k].to_bits(), "round {round}");
                    assert_eq!(got.r[k][j].to_bits(), b.r[k].to_bits(), "round {round}");
                }
            }
            let one = lanes.narrow::<1>().eval();
            assert_eq!(one.c[0][0].to_bits(), got.c[0][0].to_bits());
        }
    }
}
