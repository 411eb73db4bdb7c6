//! UNTRUSTED: other agents' tubes as moving obstacles for the space-time
//! search ([`super::sipp`]).
//! (About 840 lines, a quarter of them unit tests: the swept boxes, the
//! hierarchy over them and the exact Euclidean test are one index.)
//!
//! Every segment of every other tube is cut in time into pieces short enough
//! that the agent moves about a given step per piece; each piece's
//! coefficient hull (restricted by de Casteljau subdivision) contains
//! `R_j(t)` over the piece (hull property), and grown by the other agent's
//! radius it is one *swept box* — a box in space over a time slab. Boxes
//! held over a time window (reserved space, timed obstacles) join them. The
//! swept boxes go into a bounding-volume hierarchy (parry's [`Bvh`], over the
//! first two space coordinates and time; the third space coordinate, in 3-D,
//! is filtered exactly), which answers "which swept boxes meet this box
//! during this time window?" — the safe intervals of a lattice node, a
//! move's clearance, and the broad phase of negotiation's pairwise queries.
//!
//! parry's types stay inside this module.

use std::collections::HashMap;

use parry3d_f64::bounding_volume::Aabb as PAabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};

use super::index::TubeIndex;
use crate::scenario::Aabb;
use crate::tube::{Segment, Tube};

/// One swept box: `R_j(t)` grown by `r_j` lies in `[lo, hi]` for `t ∈ t`
/// (coordinates past the dimension are 0).
#[derive(Debug, Clone, Copy)]
struct Swept {
    lo: [f64; 3],
    hi: [f64; 3],
    t: [f64; 2],
    /// Index of the tube it comes from (`u32::MAX` for held boxes).
    owner: u32,
    /// The radius it is grown by (0 for held boxes).
    r: f64,
}

/// Other agents' tubes as time-varying obstacles (swept boxes in a BVH).
pub struct Moving {
    dim: usize,
    boxes: Vec<Swept>,
    bvh: Bvh,
    /// Clearance from tube pieces in the Euclidean norm ([`Moving::euclidean`]).
    euclid: bool,
    /// The tubes' boxes in a persistent index ([`SweptIndex::moving`]);
    /// `boxes` then holds the held boxes only.
    shared: Option<Shared>,
}

impl std::fmt::Debug for Moving {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Moving")
            .field("dim", &self.dim)
            .field("swept_boxes", &self.len())
            .finish()
    }
}

/// De Casteljau in `f64`: the Bernstein coefficients of `c` restricted to
/// `[0, tau]`.
pub(super) fn left(c: &[f64], tau: f64) -> Vec<f64> {
    let mut w = c.to_vec();
    let mut out = vec![w[0]];
    for r in 1..w.len() {
        for j in 0..w.len() - r {
            w[j] = (1.0 - tau) * w[j] + tau * w[j + 1];
        }
        out.push(w[0]);
    }
    out
}

/// De Casteljau: the Bernstein coefficients of `c` restricted to `[a, b] ⊆
/// [0, 1]` (in `f64`; the hull is widened by a relative `1e-12` afterwards).
fn restrict(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    let right = |c: &[f64], tau: f64| -> Vec<f64> {
        let mut w: Vec<f64> = c.iter().rev().copied().collect();
        w = left(&w, 1.0 - tau);
        w.reverse();
        w
    };
    if b < 1.0 {
        let l = left(c, b);
        if a <= 0.0 {
            return l;
        }
        right(&l, a / b)
    } else if a > 0.0 {
        right(c, a)
    } else {
        c.to_vec()
    }
}

/// The hull `(min, max)` of the Bernstein coefficients of `c` restricted to
/// `[a, b]`: the same arithmetic as [`restrict`], in a stack buffer for up
/// to 24 coefficients (the swept boxes of a negotiation are built from
/// thousands of pieces).
pub(super) fn restricted_hull(c: &[f64], a: f64, b: f64) -> (f64, f64) {
    const N: usize = 24;
    let n = c.len();
    if n > N {
        let r = restrict(c, a, b);
        return hull_of(&r);
    }
    // left(c, tau) of `restrict`: the coefficients on [0, tau]
    fn left(c: &[f64], tau: f64, out: &mut [f64]) {
        let n = c.len();
        let mut w = [0.0f64; N];
        w[..n].copy_from_slice(c);
        out[0] = w[0];
        for r in 1..n {
            for j in 0..n - r {
                w[j] = (1.0 - tau) * w[j] + tau * w[j + 1];
            }
            out[r] = w[0];
        }
    }
    // right(c, tau): the coefficients on [tau, 1]
    fn right(c: &[f64], tau: f64, out: &mut [f64]) {
        let n = c.len();
        let mut rev = [0.0f64; N];
        for (k, x) in c.iter().rev().enumerate() {
            rev[k] = *x;
        }
        let mut l = [0.0f64; N];
        left(&rev[..n], 1.0 - tau, &mut l[..n]);
        for k in 0..n {
            out[k] = l[n - 1 - k];
        }
    }
    let mut out = [0.0f64; N];
    if b < 1.0 {
        let mut l = [0.0f64; N];
        left(c, b, &mut l[..n]);
        if a <= 0.0 {
            return hull_of(&l[..n]);
        }
        right(&l[..n], a / b, &mut out[..n]);
    } else if a > 0.0 {
        right(c, a, &mut out[..n]);
    } else {
        return hull_of(c);
    }
    hull_of(&out[..n])
}

/// The smallest of the coefficients `c` (`+∞` for none).
pub(super) fn lowest(c: &[f64]) -> f64 {
    c.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The largest of the coefficients `c` (`−∞` for none).
pub(super) fn highest(c: &[f64]) -> f64 {
    c.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn hull_of(c: &[f64]) -> (f64, f64) {
    (lowest(c), highest(c))
}

/// The swept boxes of tubes already cut, by tube content, radius and piece
/// length (a negotiation replans one agent at a time around the same
/// others, whose pieces would otherwise be restricted again on every move).
/// Keys are a hash of every coefficient and breakpoint: a collision could
/// only mislead this untrusted producer, whose tubes the checker decides.
#[derive(Debug, Default)]
pub struct SweptCache {
    map: std::sync::Mutex<HashMap<SweptKey, std::sync::Arc<Vec<Swept>>>>,
}

/// (hash of the tube, radius bits, piece length bits).
type SweptKey = (u64, u64, u64);

impl SweptCache {
    fn boxes(&self, tube: &Tube, r: f64, step: f64) -> std::sync::Arc<Vec<Swept>> {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for s in tube.segments() {
            s.t0().to_bits().hash(&mut h);
            s.t1().to_bits().hash(&mut h);
            for k in 0..s.dim() {
                for c in [s.lower_coeffs(k), s.upper_coeffs(k)] {
                    c.len().hash(&mut h);
                    for x in c {
                        x.to_bits().hash(&mut h);
                    }
                }
            }
        }
        let key = (h.finish(), r.to_bits(), step.to_bits());
        let mut map = self.map.lock().unwrap_or_else(|e| e.into_inner());
        map.entry(key)
            .or_insert_with(|| {
                let mut out = Vec::new();
                for s in tube.segments() {
                    add_segment(&mut out, s, r, step, u32::MAX);
                }
                std::sync::Arc::new(out)
            })
            .clone()
    }
}

/// One persistent index of swept boxes: tubes cut with one piece length,
/// by agent ([`SweptIndex`]).
struct Instance {
    dim: usize,
    step: u64,
    index: TubeIndex<Swept>,
}

/// Instances not in use, shared with the [`Moving`]s that hold one.
type Pool = std::sync::Arc<std::sync::Mutex<Vec<Instance>>>;

/// Persistent indices of the swept boxes of agents' tubes, for a
/// negotiation that asks many route searches about a slowly changing set of
/// placed tubes ([`SweptIndex::moving`]): each search takes the instance
/// that already holds most of its tubes, replaces the boxes of the tubes
/// that changed (compared bit for bit), and gives it back when its
/// [`Moving`] is dropped. Several searches at once (a portfolio's passes on
/// several threads) each take their own instance, so an instance tends to
/// follow one pass. The answers are those of [`Moving::with_boxes_cached`]
/// on the same tubes: the same boxes, found through another tree.
#[derive(Default)]
pub struct SweptIndex {
    pool: Pool,
    cache: SweptCache,
}

impl std::fmt::Debug for SweptIndex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SweptIndex").finish_non_exhaustive()
    }
}

/// Most idle instances kept (searches with other piece lengths, or more
/// threads than this at once, build theirs afresh).
const MAX_IDLE: usize = 8;

/// How many of a list's tubes choose the instance.
const SAMPLE: usize = 16;

impl SweptIndex {
    /// [`Moving::with_boxes_cached`] for `tubes` given with their agents'
    /// indices (`(agent, tube, radius)`, agents distinct): the owners it
    /// reports are positions in `tubes`, as there.
    pub fn moving(
        &self,
        dim: usize,
        tubes: &[(usize, &Tube, f64)],
        step: f64,
        held: &[(Aabb, [f64; 2])],
    ) -> Moving {
        let top = tubes.iter().map(|x| x.0 + 1).max().unwrap_or(0);
        let mut slot = vec![u32::MAX; top];
        for (k, (agent, _, _)) in tubes.iter().enumerate() {
            if slot[*agent] != u32::MAX {
                // An agent twice: the plain path keeps both.
                let list: Vec<(&Tube, f64)> = tubes.iter().map(|x| (x.1, x.2)).collect();
                return Moving::with_boxes_cached(dim, &list, step, held, Some(&self.cache));
            }
            slot[*agent] = k as u32;
        }
        let step_bits = step.to_bits();
        let mut inst = {
            let mut pool = self.pool.lock().unwrap_or_else(|e| e.into_inner());
            let best = pool
                .iter()
                .enumerate()
                .filter(|(_, x)| x.dim == dim && x.step == step_bits)
                .max_by_key(|(k, x)| {
                    // A sample of the list picks the instance (the choice
                    // changes only the work; every tube is compared below).
                    let every = (tubes.len() / SAMPLE).max(1);
                    let held = tubes
                        .iter()
                        .step_by(every)
                        .filter(|(a, t, r)| x.index.holds(*a, t, r.to_bits()))
                        .count();
                    (held, std::cmp::Reverse(*k))
                })
                .map(|(k, _)| k);
            match best {
                Some(k) => pool.swap_remove(k),
                None => Instance {
                    dim,
                    step: step_bits,
                    index: TubeIndex::new(),
                },
            }
        };
        for (agent, tube, r) in tubes {
            if !inst.index.holds(*agent, tube, r.to_bits()) {
                let boxes = self.cache.boxes(tube, *r, step);
                let items = boxes.iter().map(|b| {
                    let mut b = *b;
                    b.owner = *agent as u32;
                    (b, to_p(&b.lo, &b.hi, b.t))
                });
                inst.index.put(*agent, tube, r.to_bits(), items);
            }
        }
        let count = tubes.iter().map(|x| inst.index.count(x.0)).sum();
        let mut m = Moving::with_boxes(dim, &[], step, held);
        m.shared = Some(Shared {
            inst: Some(inst),
            pool: self.pool.clone(),
            slot,
            count,
        });
        m
    }
}

/// A [`Moving`]'s use of a [`SweptIndex`] instance (given back on drop).
struct Shared {
    inst: Option<Instance>,
    pool: Pool,
    /// Position in the [`SweptIndex::moving`] list by agent (`u32::MAX`:
    /// not in it).
    slot: Vec<u32>,
    /// The listed agents' boxes.
    count: usize,
}

impl Drop for Shared {
    fn drop(&mut self) {
        if let Some(inst) = self.inst.take() {
            let mut pool = self.pool.lock().unwrap_or_else(|e| e.into_inner());
            if pool.len() < MAX_IDLE {
                pool.push(inst);
            }
        }
    }
}

fn to_p(lo: &[f64], hi: &[f64], t: [f64; 2]) -> PAabb {
    PAabb::new(
        Vector::new(lo[0], lo[1], t[0]),
        Vector::new(hi[0], hi[1], t[1]),
    )
}

impl Moving {
    /// Swept boxes of `tubes` (each with its body radius), cut so that each
    /// piece moves by at most about `step` in every coordinate.
    pub fn new(dim: usize, tubes: &[(&Tube, f64)], step: f64) -> Moving {
        Moving::with_boxes(dim, tubes, step, &[])
    }

    /// [`Moving::new`] plus boxes held over time windows (reserved space:
    /// another agent's start set early on, its target after its deadline).
    pub fn with_boxes(
        dim: usize,
        tubes: &[(&Tube, f64)],
        step: f64,
        held: &[(Aabb, [f64; 2])],
    ) -> Moving {
        Moving::with_boxes_cached(dim, tubes, step, held, None)
    }

    /// [`Moving::with_boxes`], taking each tube's pieces from `cache` when
    /// they were cut before (the same boxes).
    pub fn with_boxes_cached(
        dim: usize,
        tubes: &[(&Tube, f64)],
        step: f64,
        held: &[(Aabb, [f64; 2])],
        cache: Option<&SweptCache>,
    ) -> Moving {
        let mut boxes = Vec::new();
        for (owner, (tube, r)) in tubes.iter().enumerate() {
            let first = boxes.len();
            match cache {
                Some(c) => boxes.extend(c.boxes(tube, *r, step).iter().copied()),
                None => {
                    for s in tube.segments() {
                        add_segment(&mut boxes, s, *r, step, u32::MAX);
                    }
                }
            }
            for b in &mut boxes[first..] {
                b.owner = owner as u32;
            }
        }
        for (b, t) in held {
            if t[1] >= t[0] {
                let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
                lo[..dim].copy_from_slice(&b.lo[..dim]);
                hi[..dim].copy_from_slice(&b.hi[..dim]);
                boxes.push(Swept {
                    lo,
                    hi,
                    t: *t,
                    owner: u32::MAX,
                    r: 0.0,
                });
            }
        }
        let leaves: Vec<PAabb> = boxes.iter().map(|b| to_p(&b.lo, &b.hi, b.t)).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        Moving {
            dim,
            boxes,
            bvh,
            euclid: false,
            shared: None,
        }
    }

    /// With `on`, [`Moving::safe_intervals`] and [`Moving::blocked_until`]
    /// test a query box `[lo, hi]` grown by `ρ` against a tube's piece in
    /// the Euclidean norm, as the checker's pair rule does: they meet when
    /// the Euclidean distance between `[lo, hi]` and the piece's coefficient
    /// hull (the swept box less the owner's radius `r`) is at most `ρ + r`.
    /// The hull holds the tube over the piece's time, so a box clear of it
    /// in this sense keeps every point of the query box more than `ρ + r`
    /// from the tube. Off (the default), the grown boxes are tested in the
    /// max norm, up to `(√2 − 1)(ρ + r)` stricter across a corner. Held
    /// boxes are always tested in the max norm.
    pub fn euclidean(mut self, on: bool) -> Moving {
        self.euclid = on;
        self
    }

    /// Number of swept boxes.
    pub fn len(&self) -> usize {
        self.boxes.len() + self.shared.as_ref().map_or(0, |s| s.count)
    }

    /// No swept boxes at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Calls `f` on every swept box that meets `[lo − ρ, hi + ρ]` during
    /// `window` (closed: touching counts).
    fn for_each_meeting(
        &self,
        lo: &[f64],
        hi: &[f64],
        rho: f64,
        window: [f64; 2],
        exact: bool,
        mut f: impl FnMut(&Swept),
    ) {
        let d = self.dim;
        let (mut glo, mut ghi) = ([0.0f64; 3], [0.0f64; 3]);
        for k in 0..d {
            glo[k] = lo[k] - rho;
            ghi[k] = hi[k] + rho;
        }
        let q = to_p(&glo, &ghi, window);
        let mut visit = |b: &Swept| {
            let meets = b.t[0] <= window[1]
                && b.t[1] >= window[0]
                && (0..d).all(|k| b.lo[k] <= ghi[k] && glo[k] <= b.hi[k]);
            if meets && (!exact || b.owner == u32::MAX || euclid_meets(b, lo, hi, rho, d)) {
                f(b);
            }
        };
        for i in self.bvh.intersect_aabb(&q) {
            visit(&self.boxes[i as usize]);
        }
        if let Some(sh) = &self.shared {
            let inst = sh.inst.as_ref().expect("held until drop");
            inst.index.for_each(&q, |b| {
                // Only the listed agents' boxes, owned by their position.
                if let Some(&k) = sh.slot.get(b.owner as usize) {
                    if k != u32::MAX {
                        visit(&Swept { owner: k, ..*b });
                    }
                }
            });
        }
    }

    /// The tubes (indices into the list [`Moving::new`] was given) with a
    /// swept box that meets a segment box of `tube` grown by `r` (one box per
    /// segment: the coefficient hull over the segment's time interval,
    /// closed, touching counts), in increasing order. With `step = 0` for
    /// the others too, these are the candidate pairs of the certifier's
    /// broad phase: a tube not listed has every segment box apart from
    /// `tube`'s (padded outward by a relative `1e-12`), so the certifier's
    /// own boxes, inside these, are apart as well.
    pub fn owners_meeting(&self, tube: &Tube, r: f64) -> Vec<usize> {
        self.owners_meeting_pieces(tube, r, 0.0)
    }

    /// [`Moving::owners_meeting`] with `tube` cut into pieces that move
    /// about `step` each (`0`: one box per segment), so that a long straight
    /// segment meets only the boxes near it.
    pub fn owners_meeting_pieces(&self, tube: &Tube, r: f64, step: f64) -> Vec<usize> {
        let mut mine = Vec::new();
        for s in tube.segments() {
            add_segment(&mut mine, s, r, step, u32::MAX);
        }
        let mut out: Vec<usize> = Vec::new();
        for b in &mine {
            self.for_each_meeting(&b.lo, &b.hi, 0.0, b.t, false, |s| {
                if s.owner != u32::MAX {
                    out.push(s.owner as usize);
                }
            });
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    /// `None` when `[lo − ρ, hi + ρ]` misses every swept box during
    /// `window`; otherwise the latest end time of a box it meets.
    pub fn blocked_until(&self, lo: &[f64], hi: &[f64], rho: f64, window: [f64; 2]) -> Option<f64> {
        let mut until: Option<f64> = None;
        self.for_each_meeting(lo, hi, rho, window, self.euclid, |b| {
            until = Some(until.map_or(b.t[1], |u| u.max(b.t[1])));
        });
        until
    }

    /// The tubes (indices into the list [`Moving::new`] was given) with a
    /// swept box that meets `[lo − ρ, hi + ρ]` during `window`, in
    /// increasing order (held boxes have no owner).
    pub fn owners_meeting_box(
        &self,
        lo: &[f64],
        hi: &[f64],
        rho: f64,
        window: [f64; 2],
    ) -> Vec<usize> {
        let mut out: Vec<usize> = Vec::new();
        self.for_each_meeting(lo, hi, rho, window, false, |s| {
            if s.owner != u32::MAX {
                out.push(s.owner as usize);
            }
        });
        out.sort_unstable();
        out.dedup();
        out
    }

    /// The maximal sub-intervals of `window` during which `[lo − ρ, hi + ρ]`
    /// misses every swept box (open at the blocked ends in truth; returned
    /// closed, the search keeps a move's box clear on its own).
    pub fn safe_intervals(
        &self,
        lo: &[f64],
        hi: &[f64],
        rho: f64,
        window: [f64; 2],
    ) -> Vec<(f64, f64)> {
        let mut busy: Vec<(f64, f64)> = Vec::new();
        self.for_each_meeting(lo, hi, rho, window, self.euclid, |b| {
            busy.push((b.t[0], b.t[1]))
        });
        busy.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut out = Vec::new();
        let mut t = window[0];
        for (a, b) in busy {
            if a > t {
                out.push((t, a));
            }
            t = t.max(b);
        }
        if t < window[1] {
            out.push((t, window[1]));
        }
        out
    }
}

/// Whether `[lo, hi]` grown by `rho` meets the tube piece of `b` in the
/// Euclidean norm (see [`Moving::euclidean`]): the squared gaps between
/// `[lo, hi]` and the piece's hull `[b.lo + r, b.hi − r]` sum to at most
/// `(rho + r)²`.
fn euclid_meets(b: &Swept, lo: &[f64], hi: &[f64], rho: f64, d: usize) -> bool {
    let mut sum = 0.0;
    for k in 0..d {
        let gap = (lo[k] - (b.hi[k] - b.r)).max((b.lo[k] + b.r) - hi[k]);
        if gap > 0.0 {
            sum += gap * gap;
        }
    }
    let m = rho + b.r;
    sum <= m * m
}

fn add_segment(out: &mut Vec<Swept>, s: &Segment, r: f64, step: f64, owner: u32) {
    let d = s.dim();
    let (t0, t1) = (s.t0(), s.t1());
    let mut extent: f64 = 0.0;
    for k in 0..d {
        for c in [s.lower_coeffs(k), s.upper_coeffs(k)] {
            let (lo, hi) = hull_of(c);
            extent = extent.max(hi - lo);
        }
    }
    let pieces = if step > 0.0 {
        ((extent / step).ceil() as usize).clamp(1, 64)
    } else {
        1
    };
    for p in 0..pieces {
        let (a, b) = (p as f64 / pieces as f64, (p + 1) as f64 / pieces as f64);
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        for k in 0..d.min(3) {
            let (l, _) = restricted_hull(s.lower_coeffs(k), a, b);
            let (_, u) = restricted_hull(s.upper_coeffs(k), a, b);
            let pad = 1e-12 * (1.0 + l.abs().max(u.abs()));
            lo[k] = l - r - pad;
            hi[k] = u + r + pad;
        }
        let ta = if p == 0 { t0 } else { t0 + (t1 - t0) * a };
        let tb = if p + 1 == pieces {
            t1
        } else {
            t0 + (t1 - t0) * b
        };
        out.push(Swept {
            lo,
            hi,
            t: [ta, tb],
            owner,
            r,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restriction_keeps_the_polynomial() {
        // x(τ) = τ (linear, degree 2 Bernstein [0, 0.5, 1]) on [0.25, 0.75].
        let r = restrict(&[0.0, 0.5, 1.0], 0.25, 0.75);
        assert!((r[0] - 0.25).abs() < 1e-15 && (r[2] - 0.75).abs() < 1e-15);
        assert!((r[1] - 0.5).abs() < 1e-15);
    }

    #[test]
    fn restricted_hull_is_the_hull_of_the_restriction_bit_for_bit() {
        let mut rng = crate::synth::gen::SplitMix64::new(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.unit();
        for n in 1..=30 {
            for _ in 0..20 {
                let c: Vec<f64> = (0..n).map(|_| 20.0 * next() - 10.0).collect();
                let (mut a, mut b) = (next(), next());
                if a > b {
                    std::mem::swap(&mut a, &mut b);
                }
                for (a, b) in [(a, b), (0.0, b), (a, 1.0), (0.0, 1.0)] {
                    let r = restrict(&c, a, b);
                    let (lo, hi) = restricted_hull(&c, a, b);
                    assert_eq!(lo.to_bits(), hull_of(&r).0.to_bits(), "n {n} [{a}, {b}]");
                    assert_eq!(hi.to_bits(), hull_of(&r).1.to_bits(), "n {n} [{a}, {b}]");
                }
            }
        }
    }

    #[test]
    fn cached_swept_boxes_are_the_boxes_cut_afresh() {
        let a = line_tube(1.0, 0.0, 10.0);
        let b = line_tube(3.0, 0.0, 10.0);
        let cache = SweptCache::default();
        for _ in 0..2 {
            for (list, step) in [(vec![(&a, 0.1), (&b, 0.2)], 0.5), (vec![(&b, 0.2)], 0.25)] {
                let fresh = Moving::with_boxes(2, &list, step, &[]);
                let cached = Moving::with_boxes_cached(2, &list, step, &[], Some(&cache));
                assert_eq!(fresh.len(), cached.len());
                for (x, y) in fresh.boxes.iter().zip(&cached.boxes) {
                    assert_eq!((x.lo, x.hi, x.t, x.owner), (y.lo, y.hi, y.t, y.owner));
                }
            }
        }
        assert_eq!(
            cache.map.lock().unwrap().len(),
            3,
            "one entry per tube, radius and step"
        );
    }

    /// A random straight tube (2-D) and its radius.
    fn random_tube(rng: &mut crate::synth::gen::SplitMix64) -> (Tube, f64) {
        let mut u = || rng.unit();
        let (x0, y0, x1, y1) = (10.0 * u(), 10.0 * u(), 10.0 * u(), 10.0 * u());
        let (t0, len) = (0.1 + 5.0 * u(), 1.0 + 5.0 * u());
        let w = 0.1 + 0.2 * u();
        // Parked at (x0, y0) until t0, then straight to (x1, y1).
        let wait = Segment::new(
            0.0,
            t0,
            vec![vec![x0 - w], vec![y0 - w]],
            vec![vec![x0 + w], vec![y0 + w]],
        )
        .unwrap();
        let go = Segment::new(
            t0,
            t0 + len,
            vec![vec![x0 - w, x1 - w], vec![y0 - w, y1 - w]],
            vec![vec![x0 + w, x1 + w], vec![y0 + w, y1 + w]],
        )
        .unwrap();
        (Tube::new("r", vec![wait, go]).unwrap(), 0.1 + 0.2 * u())
    }

    /// Placements, replacements and two searches at once: every answer of
    /// a view of the persistent index is the answer of the boxes built
    /// afresh for the same list (owners as positions in the list).
    #[test]
    fn index_views_answer_as_boxes_built_afresh() {
        let mut rng = crate::synth::gen::SplitMix64::new(7);
        let n = 30;
        let mut tubes: Vec<(Tube, f64)> = (0..n).map(|_| random_tube(&mut rng)).collect();
        let index = SweptIndex::default();
        let held = vec![(
            Aabb {
                lo: vec![4.0, 4.0],
                hi: vec![5.0, 5.0],
            },
            [0.0, 2.0],
        )];
        for round in 0..60 {
            // Replace one tube; list a random subset in a random order.
            let j = (rng.unit() * n as f64) as usize % n;
            tubes[j] = random_tube(&mut rng);
            let mut list: Vec<usize> = (0..n).filter(|_| rng.unit() < 0.6).collect();
            for k in (1..list.len()).rev() {
                list.swap(k, (rng.unit() * (k + 1) as f64) as usize % (k + 1));
            }
            let plain: Vec<(&Tube, f64)> =
                list.iter().map(|&a| (&tubes[a].0, tubes[a].1)).collect();
            let ids: Vec<(usize, &Tube, f64)> =
                list.iter().map(|&a| (a, &tubes[a].0, tubes[a].1)).collect();
            let step = if round % 3 == 0 { 0.0 } else { 0.5 };
            let euclid = round % 2 == 0;
            let fresh = Moving::with_boxes(2, &plain, step, &held).euclidean(euclid);
            let view = index.moving(2, &ids, step, &held).euclidean(euclid);
            // A second view at the same time takes an instance of its own.
            let other = index.moving(2, &ids[..ids.len() / 2], step, &[]);
            assert_eq!(fresh.len(), view.len());
            for _ in 0..20 {
                let (x, y, t) = (10.0 * rng.unit(), 10.0 * rng.unit(), 10.0 * rng.unit());
                let (lo, hi) = ([x, y], [x + rng.unit(), y + rng.unit()]);
                let w = [t, t + 3.0 * rng.unit()];
                let rho = 0.3 * rng.unit();
                assert_eq!(
                    fresh.safe_intervals(&lo, &hi, rho, w),
                    view.safe_intervals(&lo, &hi, rho, w),
                    "round {round}"
                );
                assert_eq!(
                    fresh.blocked_until(&lo, &hi, rho, w),
                    view.blocked_until(&lo, &hi, rho, w)
                );
                assert_eq!(
                    fresh.owners_meeting_box(&lo, &hi, rho, w),
                    view.owners_meeting_box(&lo, &hi, rho, w)
                );
            }
            let (probe, r) = random_tube(&mut rng);
            assert_eq!(
                fresh.owners_meeting_pieces(&probe, r, 0.5),
                view.owners_meeting_pieces(&probe, r, 0.5)
            );
            drop(other);
        }
        // Views given back: at most the two instances in use at once.
        assert!(index.pool.lock().unwrap().len() <= 2 * 2);
    }

    fn line_tube(y: f64, t0: f64, t1: f64) -> Tube {
        // A box of half-width 0.2 moving from x = 0 to x = 10 at height y.
        let seg = Segment::new(
            t0,
            t1,
            vec![vec![-0.2, 9.8], vec![y - 0.2, y - 0.2]],
            vec![vec![0.2, 10.2], vec![y + 0.2, y + 0.2]],
        )
        .unwrap();
        Tube::new("other", vec![seg]).unwrap()
    }

    #[test]
    fn the_euclidean_test_opens_the_corner_only() {
        // A parked box [0, 0.2]² of radius 0.2 over [0, 10] s; query cubes
        // of a body 0.3 (meet at a Euclidean distance of 0.5 or less).
        let seg = Segment::new(
            0.0,
            10.0,
            vec![vec![0.0], vec![0.0]],
            vec![vec![0.2], vec![0.2]],
        )
        .unwrap();
        let t = Tube::new("parked", vec![seg]).unwrap();
        let max = Moving::new(2, &[(&t, 0.2)], 0.05);
        let euc = Moving::new(2, &[(&t, 0.2)], 0.05).euclidean(true);
        let w = [0.0, 10.0];
        // Across the corner: 0.4 m off in both coordinates (0.57 m away).
        let (lo, hi) = ([0.6, 0.6], [0.7, 0.7]);
        assert!(max.blocked_until(&lo, &hi, 0.3, w).is_some());
        assert!(euc.blocked_until(&lo, &hi, 0.3, w).is_none());
        assert_eq!(euc.safe_intervals(&lo, &hi, 0.3, w), vec![(0.0, 10.0)]);
        // Along an axis (0.4 m) and nearer the corner (0.42 m): both meet.
        for (lo, hi) in [([0.6, 0.0], [0.7, 0.1]), ([0.5, 0.5], [0.6, 0.6])] {
            assert!(max.blocked_until(&lo, &hi, 0.3, w).is_some());
            assert!(euc.blocked_until(&lo, &hi, 0.3, w).is_some());
            assert!(euc.safe_intervals(&lo, &hi, 0.3, w).is_empty());
        }
        // The candidate pairs stay those of the max norm.
        assert_eq!(
            euc.owners_meeting_box(&[0.6, 0.6], &[0.7, 0.7], 0.3, w),
            vec![0]
        );
    }

    #[test]
    fn swept_boxes_find_the_time_a_passer_by_is_near() {
        let t = line_tube(5.0, 0.0, 10.0);
        let m = Moving::new(2, &[(&t, 0.0)], 0.5);
        assert!(m.len() >= 20);
        // The passer-by is at x = 5 around t = 5 s.
        let iv = m.safe_intervals(&[4.9, 4.9], &[5.1, 5.1], 0.0, [0.0, 10.0]);
        assert_eq!(iv.len(), 2, "{iv:?}");
        assert!(iv[0].1 > 4.0 && iv[0].1 < 5.0, "{iv:?}");
        assert!(iv[1].0 > 5.0 && iv[1].0 < 6.0, "{iv:?}");
        assert!(m
            .blocked_until(&[4.9, 4.9], &[5.1, 5.1], 0.0, [0.0, 1.0])
            .is_none());
        assert!(m
            .blocked_until(&[4.9, 8.0], &[5.1, 8.1], 0.0, [0.0, 10.0])
            .is_none());
    }
}
