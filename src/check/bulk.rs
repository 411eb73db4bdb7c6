//! TRUSTED. Pairs certified in bulk: the `pairs/broad` obligation and its
//! sweep witness (argument in `proofs/broad.md`).
//!
//! Every segment of every tube is cut into `2^k` pieces of equal parameter
//! length (the smallest `k ≤` [`MAX_PIECE_DEPTH`] with `len / 2^k ≤
//! max_piece`). Each piece gets a space-time box: an outward-rounded
//! enclosure of its time interval, and the hull of the Bernstein
//! coefficients of both tube bounds on the piece (computed by de Casteljau
//! bisection in interval arithmetic), inflated by `r + c/2`. The box contains
//! `R(t) ⊕ (r + c/2)` for every `t` of the piece.
//!
//! The **candidate pairs** are the agent pairs with two pieces whose boxes
//! meet (closed intervals in time and in every space dimension).
//! [`sweep`] enumerates exactly that set, without ever looking at the
//! other pairs: time buckets, then per bucket a sort-and-sweep on one space
//! axis. Every pair *not* a candidate is disjoint over `[0, H]`: at each
//! instant both agents are in pieces whose boxes contain them, those pieces
//! share the instant, so the boxes are strictly apart in some dimension.
//!
//! The witness `{"by": "sweep", "max_piece", "pieces", "candidates",
//! "pairs"}` fixes the piece length; `verify` recomputes the pieces from the
//! embedded plan, re-runs [`sweep`] (it is deterministic: it returns a
//! set, sorted), checks the counts, and requires one `pair/<a>/<b>` record
//! per candidate, each re-checked on its own. Cost `O(P log P + X)` for `P`
//! pieces and `X` piece pairs overlapping on the sweep axis within a bucket.
//!
#![doc = include_str!("../../proofs/broad.md")]

use rayon::prelude::*;

use crate::interval::Interval;
use crate::tube::{Segment, Tube};

/// Deepest bisection of a segment (at most `2^10` pieces per segment).
pub const MAX_PIECE_DEPTH: u32 = 10;

/// Default largest piece duration (seconds), chosen by measurement
/// (`examples/check_bench.rs`).
pub const DEFAULT_MAX_PIECE: f64 = 2.0;

/// Pieces per segment the sweep may cut a plan into, on average: with
/// [`MIN_PIECE_LIMIT`] this keeps the sweep's memory linear in the plan's
/// size ([`piece_limit`]). The 10,000-agent benchmark uses 16
/// (`examples/check_bench.rs`: 25 s segments in pieces of at most 2 s, and
/// its planted collisions' short segments); 32 leaves it room.
pub const PIECES_PER_SEGMENT: u64 = 32;

/// The piece limit of every plan, however few its segments: 2^16 pieces.
pub const MIN_PIECE_LIMIT: u64 = 1 << 16;

/// The most pieces a sweep may cut a plan of `segments` segments into:
/// `segments ×` [`PIECES_PER_SEGMENT`], at least [`MIN_PIECE_LIMIT`]. A
/// sweep over the limit is refused before any piece is built
/// ([`piece_count`]); the checker lengthens its pieces to stay within it
/// ([`fitting_max_piece`]).
pub fn piece_limit(segments: u64) -> u64 {
    segments
        .saturating_mul(PIECES_PER_SEGMENT)
        .max(MIN_PIECE_LIMIT)
}

/// The pieces of at most `max_piece` seconds the tubes are cut into
/// (`2^depth` per segment, [`piece_depth`]), counted without building one.
pub fn piece_count(tubes: &[&Tube], max_piece: f64) -> u64 {
    tubes
        .iter()
        .flat_map(|t| t.segments())
        .map(|s| 1u64 << piece_depth(s.t1() - s.t0(), max_piece))
        .fold(0, u64::saturating_add)
}

/// The piece length the checker sweeps with: `max_piece`, doubled until the
/// pieces fit the plan's [`piece_limit`] (a function of the plan alone, so
/// deterministic). A plan of long segments gets longer pieces, hence more
/// candidate pairs, each decided by its own obligation's search.
pub fn fitting_max_piece(tubes: &[&Tube], max_piece: f64) -> f64 {
    let segments = tubes.iter().map(|t| t.segments().len() as u64).sum();
    let limit = piece_limit(segments);
    let mut m = max_piece;
    // at a piece length beyond every segment's, the count is `segments`
    while piece_count(tubes, m) > limit && (m * 2.0).is_finite() {
        m *= 2.0;
    }
    m
}

/// The id of the bulk obligation.
pub const ID: &str = "pairs/broad";

/// What the piece sweep found.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The largest piece duration used.
    pub max_piece: f64,
    /// Pieces over all agents.
    pub pieces: u64,
    /// The candidate pairs `(a, b)`, `a < b`, sorted.
    pub candidates: Vec<(u32, u32)>,
}

/// Space dimensions stored per piece (the scenario has 2 or 3; unused
/// dimensions are `[0, 0]` for every piece, so they always overlap).
const D: usize = 3;

/// One piece's inflated space-time box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceBox {
    /// Agent index (scenario order).
    pub agent: u32,
    /// Encloses the piece's time interval.
    pub t: [f64; 2],
    /// Lower corner (outer bound).
    pub lo: [f64; D],
    /// Upper corner (outer bound).
    pub hi: [f64; D],
}

/// Bisection depth of a segment of duration `len`: the smallest `k` with
/// `len / 2^k ≤ max_piece`, at most [`MAX_PIECE_DEPTH`]. Deterministic
/// (halving is exact).
pub fn piece_depth(len: f64, max_piece: f64) -> u32 {
    let mut k = 0;
    let mut l = len;
    // NaN never compares: a NaN piece length gives the deepest split
    use std::cmp::Ordering::{Equal, Less};
    while k < MAX_PIECE_DEPTH && !matches!(l.partial_cmp(&max_piece), Some(Less | Equal)) {
        l *= 0.5;
        k += 1;
    }
    k
}

const N: usize = crate::poly::MAX_DEGREE + 1;

/// Coefficients held on the stack by a bisection that fits in [`SMALL`]
/// (degree ≤ 7, the planners' and the benchmarks' tubes); larger degrees
/// take arrays of [`N`]. Only the work differs: the same operations, the
/// same bits.
const SMALL: usize = 8;

/// De Casteljau at `τ = 1/2` in interval arithmetic: `left` and `right`
/// receive the coefficients of the two halves (enclosures of the exact ones:
/// each entry is an interval sum halved, rounded outward). `right` is the
/// work array: after level `l` its entry `n − 1 − l` is final (later levels
/// only update lower entries).
fn bisect<const M: usize>(c: &[Interval], left: &mut [Interval; M], right: &mut [Interval; M]) {
    let half = Interval::point(0.5);
    let n = c.len();
    let w = &mut right[..n];
    w.copy_from_slice(c);
    left[0] = w[0];
    for (level, l) in left[..n].iter_mut().enumerate().skip(1) {
        for i in 0..n - level {
            w[i] = (w[i] + w[i + 1]) * half;
        }
        *l = w[0];
    }
}

/// Calls `emit(j, lo, hi)` for the dyadic pieces `j` in `want` of the
/// `2^depth` pieces of the polynomial with coefficients `c`, in time order,
/// with the hull of the piece's coefficients (allocation-free: the
/// recursion keeps its halves on the stack). A subtree with no wanted piece
/// is not descended; a wanted piece gets the same bisections, so the same
/// bits, whatever `want` is.
fn leaves<const M: usize>(
    c: &[Interval],
    depth: u32,
    j: usize,
    want: &std::ops::Range<usize>,
    emit: &mut impl FnMut(usize, f64, f64),
) {
    if (j + 1) << depth <= want.start || j << depth >= want.end {
        return;
    }
    if depth == 0 {
        let (l, h) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| {
                (l.min(x.lo()), h.max(x.hi()))
            });
        emit(j, l, h);
        return;
    }
    let mut left = [Interval::ZERO; M];
    let mut right = [Interval::ZERO; M];
    bisect(c, &mut left, &mut right);
    let n = c.len();
    leaves::<M>(&left[..n], depth - 1, 2 * j, want, emit);
    leaves::<M>(&right[..n], depth - 1, 2 * j + 1, want, emit);
}

/// Writes the inflated boxes of the `2^depth` pieces of `seg` into `out`
/// (exactly that long), in time order. Per dimension the box is the hull of the coefficients of both
/// `γ_L` and `γ_U` on the piece, minus/plus `ρ` (outward rounded).
#[cfg(test)]
fn segment_pieces(agent: u32, seg: &Segment, rho: Interval, max_piece: f64, out: &mut [PieceBox]) {
    segment_pieces_in(agent, seg, rho, max_piece, 0..out.len(), out);
}

/// [`segment_pieces`] for the pieces `want` only (`out` is exactly that
/// long): the same boxes, computed without the others.
fn segment_pieces_in(
    agent: u32,
    seg: &Segment,
    rho: Interval,
    max_piece: f64,
    want: std::ops::Range<usize>,
    out: &mut [PieceBox],
) {
    let len = seg.t1() - seg.t0();
    let depth = piece_depth(len, max_piece);
    let count = 1usize << depth;
    for (j, p) in want.clone().zip(out.iter_mut()) {
        *p = PieceBox {
            agent,
            t: piece_time(seg, count, j),
            lo: [0.0; D],
            hi: [0.0; D],
        };
    }
    let mut coeffs = [Interval::ZERO; N];
    for k in 0..seg.dim().min(D) {
        for (side, c) in [seg.lower_coeffs(k), seg.upper_coeffs(k)]
            .into_iter()
            .enumerate()
        {
            for (x, &v) in coeffs.iter_mut().zip(c) {
                *x = Interval::point(v);
            }
            let mut emit = |j: usize, l: f64, h: f64| {
                let p = &mut out[j - want.start];
                if side == 0 {
                    p.lo[k] = l;
                    p.hi[k] = h;
                } else {
                    p.lo[k] = p.lo[k].min(l);
                    p.hi[k] = p.hi[k].max(h);
                }
            };
            let c = &coeffs[..c.len()];
            if c.len() <= SMALL {
                leaves::<SMALL>(c, depth, 0, &want, &mut emit);
            } else {
                leaves::<N>(c, depth, 0, &want, &mut emit);
            }
        }
        for p in out.iter_mut() {
            // an overflowed hull end is already infinite: nothing to inflate
            if let Some(l) = Interval::try_point(p.lo[k]) {
                p.lo[k] = (l - rho).lo();
            }
            if let Some(h) = Interval::try_point(p.hi[k]) {
                p.hi[k] = (h + rho).hi();
            }
        }
    }
}

#[cfg(test)]
/// Every piece box of every tube (agent order, then time order); `rho[i]` is
/// agent `i`'s inflation `r + c/2`. Refused, before any piece is built, when
/// the pieces would be more than the plan's [`piece_limit`], or when their
/// memory cannot be had (a named error, never an abort).
pub fn piece_boxes(
    tubes: &[&Tube],
    rho: &[Interval],
    max_piece: f64,
) -> Result<Vec<PieceBox>, String> {
    let segments = tubes.iter().map(|t| t.segments().len() as u64).sum();
    let (count, limit) = (piece_count(tubes, max_piece), piece_limit(segments));
    if count > limit {
        return Err(format!(
            "pieces of at most {max_piece} s cut the plan's {segments} segments into {count} pieces, \
             above the sweep's limit of {limit} ({PIECES_PER_SEGMENT} per segment, at least {MIN_PIECE_LIMIT})"
        ));
    }
    let empty = PieceBox {
        agent: 0,
        t: [0.0; 2],
        lo: [0.0; D],
        hi: [0.0; D],
    };
    let mut all = Vec::new();
    all.try_reserve_exact(count as usize)
        .map_err(|_| format!("no memory for the sweep's {count} pieces"))?;
    all.resize(count as usize, empty);
    // each segment's pieces in their own part of `all`, in parallel
    let mut parts: Vec<(u32, &Segment, &mut [PieceBox])> = Vec::new();
    let mut rest = &mut all[..];
    for (i, t) in tubes.iter().enumerate() {
        for s in t.segments() {
            let n = 1usize << piece_depth(s.t1() - s.t0(), max_piece);
            let (part, tail) = std::mem::take(&mut rest).split_at_mut(n);
            parts.push((i as u32, s, part));
            rest = tail;
        }
    }
    parts
        .into_par_iter()
        .for_each(|(i, s, part)| segment_pieces(i, s, rho[i as usize], max_piece, part));
    Ok(all)
}

/// Closed boxes meet in time and in every space dimension.
#[inline]
fn meet(a: &PieceBox, b: &PieceBox) -> bool {
    a.t[0] <= b.t[1] && b.t[0] <= a.t[1] && (0..D).all(|k| a.lo[k] <= b.hi[k] && b.lo[k] <= a.hi[k])
}

#[cfg(test)]
/// Exactly the agent pairs `(a, b)`, `a < b`, with two pieces whose boxes
/// meet ([`meet`]): sorted, without duplicates. The bucketing and the sweep
/// axis only decide the work done, never the answer (`proofs/broad.md`).
pub fn candidates(pieces: &[PieceBox], horizon: f64, buckets: usize) -> Vec<(u32, u32)> {
    let buckets = Buckets::over(0.0, horizon, buckets);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); buckets.count];
    for (idx, p) in pieces.iter().enumerate() {
        for m in &mut members[buckets.of(p.t[0])..=buckets.of(p.t[1])] {
            m.push(idx as u32);
        }
    }
    let mut pairs = bucket_pairs(pieces, &mut members, 0, &buckets);
    pairs.par_sort_unstable();
    pairs.dedup();
    pairs
}

/// `count` buckets of equal width over `[base, top]`: the time buckets of a
/// sweep (over `[0, horizon]`), and the strips of a bucket along a second
/// axis.
struct Buckets {
    count: usize,
    base: f64,
    width: f64,
}

impl Buckets {
    fn over(base: f64, top: f64, buckets: usize) -> Buckets {
        let count = buckets.max(1);
        let span = top - base;
        let width = if span > 0.0 { span / count as f64 } else { 1.0 };
        Buckets { count, base, width }
    }

    /// The bucket of `t`: monotone in `t` (floor of correctly rounded
    /// operations, clamped; `t - 0.0` is `t`).
    fn of(&self, t: f64) -> usize {
        (((t - self.base) / self.width).floor().max(0.0) as usize).min(self.count - 1)
    }
}

/// The meeting pairs found in buckets `first..first + members.len()`
/// (`members[i]` lists the pieces in bucket `first + i`): a meeting pair
/// of pieces is reported in exactly one bucket, that of the later start (an
/// instant both pieces contain), so any split of the buckets into runs
/// finds every pair once. Unsorted across buckets.
fn bucket_pairs(
    pieces: &[PieceBox],
    members: &mut [Vec<u32>],
    first: usize,
    buckets: &Buckets,
) -> Vec<(u32, u32)> {
    members
        .par_iter_mut()
        .enumerate()
        .map(|(i, list)| {
            let b = first + i;
            let mut found = Vec::new();
            if list.len() < 2 {
                return found;
            }
            let (axis, across, strips) = sweep_axes(pieces, list);
            list.sort_unstable_by(|&x, &y| {
                pieces[x as usize].lo[axis].total_cmp(&pieces[y as usize].lo[axis])
            });
            // each piece in every strip it overlaps, in sweep order
            let mut in_strip: Vec<Vec<u32>> = vec![Vec::new(); strips.count];
            for &x in list.iter() {
                let (lo, hi) = (pieces[x as usize].lo[across], pieces[x as usize].hi[across]);
                let first = strips.of(lo);
                for strip in &mut in_strip[first..=strips.of(hi).max(first)] {
                    strip.push(x);
                }
            }
            for (s, list) in in_strip.iter().enumerate() {
                for (i, &x) in list.iter().enumerate() {
                    let p = &pieces[x as usize];
                    for &y in &list[i + 1..] {
                        let q = &pieces[y as usize];
                        if q.lo[axis] > p.hi[axis] {
                            break;
                        }
                        if p.agent != q.agent
                            && meet(p, q)
                            && buckets.of(p.t[0].max(q.t[0])) == b
                            && strips.of(p.lo[across].max(q.lo[across])) == s
                        {
                            found.push((p.agent.min(q.agent), p.agent.max(q.agent)));
                        }
                    }
                }
            }
            found.sort_unstable();
            found.dedup();
            found
        })
        .flatten()
        .collect()
}

/// Most bucket entries (a piece counted once per bucket it touches) whose
/// pieces [`sweep`] holds at once: `max(segments, 2^16)`, so that its
/// memory is linear in the plan's size, whatever the piece count (a single
/// bucket with more entries is swept alone).
pub fn entries_per_run(segments: u64) -> u64 {
    segments.max(MIN_PIECE_LIMIT)
}

/// The candidate pairs of the pieces of at most `max_piece` seconds of
/// `tubes` (inflated by `rho`), the same set as `candidates` over
/// `piece_boxes` (the materialised reference, kept for the tests) with
/// [`bucket_count`] buckets, and the piece count, with
/// the pieces generated lazily: the buckets are swept in runs of about
/// [`entries_per_run`] entries, each run from the pieces that touch it
/// (regenerated from their segments, which is deterministic), so memory
/// is linear in the plan's size. Refused above the
/// plan's [`piece_limit`].
pub fn sweep(
    tubes: &[&Tube],
    rho: &[Interval],
    horizon: f64,
    max_piece: f64,
) -> Result<Sweep, String> {
    let segments = tubes.iter().map(|t| t.segments().len() as u64).sum();
    sweep_in_runs(tubes, rho, horizon, max_piece, entries_per_run(segments))
}

/// [`sweep`] with runs of about `cap` entries.
fn sweep_in_runs(
    tubes: &[&Tube],
    rho: &[Interval],
    horizon: f64,
    max_piece: f64,
    cap: u64,
) -> Result<Sweep, String> {
    let segments: Vec<(u32, &Segment)> = tubes
        .iter()
        .enumerate()
        .flat_map(|(i, t)| t.segments().iter().map(move |s| (i as u32, s)))
        .collect();
    let (count, limit) = (
        piece_count(tubes, max_piece),
        piece_limit(segments.len() as u64),
    );
    if count > limit {
        return Err(format!(
            "pieces of at most {max_piece} s cut the plan's {} segments into {count} pieces, \
             above the sweep's limit of {limit} ({PIECES_PER_SEGMENT} per segment, at least {MIN_PIECE_LIMIT})",
            segments.len()
        ));
    }
    let buckets = Buckets::over(
        0.0,
        horizon,
        bucket_count(count as usize, tubes.len(), horizon, max_piece),
    );
    // entries per bucket, from the pieces' time enclosures alone
    let mut entries = vec![0u64; buckets.count + 1];
    for (_, s) in &segments {
        piece_times(s, max_piece, |_, t| {
            entries[buckets.of(t[0])] += 1;
            entries[buckets.of(t[1]) + 1] = entries[buckets.of(t[1]) + 1].wrapping_sub(1);
        });
    }
    let mut runs = Vec::new();
    let (mut start, mut held, mut open) = (0, 0u64, 0u64);
    for (b, e) in entries[..buckets.count].iter().enumerate() {
        open = open.wrapping_add(*e);
        if held > 0 && held.saturating_add(open) > cap {
            runs.push((start, b, held));
            (start, held) = (b, 0);
        }
        held = held.saturating_add(open);
    }
    runs.push((start, buckets.count, held));
    let mut pairs = Vec::new();
    for (b0, b1, held) in runs {
        // the pieces touching buckets b0..b1 (at most their entries), in
        // segment order: the segments' pieces are computed in parallel, in
        // blocks, and appended in segment order
        let mut pieces: Vec<PieceBox> = Vec::new();
        pieces
            .try_reserve_exact(held as usize)
            .map_err(|_| format!("no memory for the sweep's {held} pieces of one run"))?;
        let touching: Vec<(u32, &Segment)> = segments
            .iter()
            .copied()
            .filter(|(_, s)| buckets.of(s.t1()) >= b0 && buckets.of(s.t0()) < b1)
            .collect();
        let blocks: Vec<Vec<PieceBox>> = touching
            .par_chunks(256)
            .map(|block| {
                let (mut kept, mut scratch) = (Vec::new(), Vec::new());
                for &(agent, s) in block {
                    // the pieces of the run: contiguous, as piece times
                    // grow with the index
                    let n = 1usize << piece_depth(s.t1() - s.t0(), max_piece);
                    let inside = |j: &usize| {
                        let t = piece_time(s, n, *j);
                        buckets.of(t[1]) >= b0 && buckets.of(t[0]) < b1
                    };
                    let Some(first) = (0..n).find(inside) else {
                        continue;
                    };
                    let end = (first..n).find(|j| !inside(j)).unwrap_or(n);
                    scratch.resize(end - first, EMPTY);
                    let rho = rho[agent as usize];
                    segment_pieces_in(agent, s, rho, max_piece, first..end, &mut scratch);
                    kept.extend(
                        scratch
                            .iter()
                            .filter(|p| buckets.of(p.t[1]) >= b0 && buckets.of(p.t[0]) < b1),
                    );
                }
                kept
            })
            .collect();
        for block in blocks {
            pieces.extend(block);
        }
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); b1 - b0];
        for (idx, p) in pieces.iter().enumerate() {
            let (lo, hi) = (buckets.of(p.t[0]).max(b0), buckets.of(p.t[1]).min(b1 - 1));
            for m in &mut members[lo - b0..=hi - b0] {
                m.push(idx as u32);
            }
        }
        pairs.extend(bucket_pairs(&pieces, &mut members, b0, &buckets));
        pairs.sort_unstable();
        pairs.dedup();
    }
    Ok(Sweep {
        max_piece,
        pieces: count,
        candidates: pairs,
    })
}

/// A piece box before it is computed.
const EMPTY: PieceBox = PieceBox {
    agent: 0,
    t: [0.0; 2],
    lo: [0.0; D],
    hi: [0.0; D],
};

/// Calls `each(j, t)` with the time enclosure `t` of each piece `j` of
/// `seg` ([`segment_pieces`]'s, computed the same way), in time order.
fn piece_times(seg: &Segment, max_piece: f64, mut each: impl FnMut(usize, [f64; 2])) {
    let count = 1usize << piece_depth(seg.t1() - seg.t0(), max_piece);
    for j in 0..count {
        each(j, piece_time(seg, count, j));
    }
}

/// The time enclosure of piece `j` of `count` of `seg`: `τ ∈ [j/count,
/// (j+1)/count]` exactly (the ratio is a double), mapped outward.
fn piece_time(seg: &Segment, count: usize, j: usize) -> [f64; 2] {
    let t0 = Interval::point(seg.t0());
    let span = Interval::point(seg.t1()) - t0;
    let at = |i: usize| -> Interval {
        if i == 0 {
            Interval::point(seg.t0())
        } else if i == count {
            Interval::point(seg.t1())
        } else {
            t0 + span * Interval::point(i as f64 / count as f64)
        }
    };
    [at(j).lo(), at(j + 1).hi()]
}

/// The sweep axis and the strip axis: the two with the fewest expected
/// overlaps (smallest total extent relative to the spread of the boxes),
/// and the strips cutting the second, about two mean extents wide and at
/// most `√n` for `n` pieces (work only, never the answer: a 3-D formation's
/// layer overlaps on the sweep axis, and the strips cut it).
fn sweep_axes(pieces: &[PieceBox], list: &[u32]) -> (usize, usize, Buckets) {
    let stats = |k: usize| {
        list.iter().map(|&x| &pieces[x as usize]).fold(
            (f64::INFINITY, f64::NEG_INFINITY, 0.0),
            |(lo, hi, ext): (f64, f64, f64), p| {
                (lo.min(p.lo[k]), hi.max(p.hi[k]), ext + (p.hi[k] - p.lo[k]))
            },
        )
    };
    let score = |(lo, hi, ext): (f64, f64, f64)| ext / (hi - lo).max(0.0);
    let stats: [(f64, f64, f64); D] = std::array::from_fn(stats);
    let mut axes: [usize; D] = std::array::from_fn(|k| k);
    axes.sort_by(|&a, &b| score(stats[a]).total_cmp(&score(stats[b])));
    let (lo, hi, ext) = stats[axes[1]];
    let n = list.len() as f64;
    let count = if (hi - lo).is_finite() {
        n.sqrt().min((hi - lo) * n / (2.0 * ext))
    } else {
        1.0
    };
    (axes[0], axes[1], Buckets::over(lo, hi, count as usize))
}

/// Time buckets for `pieces` pieces of `agents` agents: about one bucket per
/// piece length (work only).
pub fn bucket_count(pieces: usize, agents: usize, horizon: f64, max_piece: f64) -> usize {
    let per_agent = pieces / agents.max(1);
    let by_len = if max_piece > 0.0 && horizon.is_finite() {
        (horizon / max_piece).ceil().min(65_536.0) as usize
    } else {
        1
    };
    by_len.min(per_agent.max(1) * 2).clamp(1, 65_536)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seg(t0: f64, t1: f64, lo: Vec<Vec<f64>>, hi: Vec<Vec<f64>>) -> Segment {
        Segment::new(t0, t1, lo, hi).expect("finite")
    }

    #[test]
    fn small_and_full_arrays_bisect_to_the_same_bits() {
        let c: Vec<Interval> = [1.85, 4.11, -6.5, 8.27, 1e-310, 12.9]
            .iter()
            .map(|&x| Interval::point(x))
            .collect();
        let run = |small: bool| {
            let mut got = Vec::new();
            let mut emit = |j: usize, l: f64, h: f64| got.push((j, l.to_bits(), h.to_bits()));
            if small {
                leaves::<SMALL>(&c, 4, 0, &(3..13), &mut emit);
            } else {
                leaves::<N>(&c, 4, 0, &(3..13), &mut emit);
            }
            got
        };
        let small = run(true);
        assert_eq!(small.len(), 10);
        assert_eq!(small, run(false));
    }

    #[test]
    fn depth_halves_until_short_enough() {
        assert_eq!(piece_depth(25.0, 25.0), 0);
        assert_eq!(piece_depth(25.0, 12.5), 1);
        assert_eq!(piece_depth(25.0, 3.0), 4);
        assert_eq!(piece_depth(25.0, 1e-300), MAX_PIECE_DEPTH);
        assert_eq!(piece_depth(25.0, f64::NAN), MAX_PIECE_DEPTH);
    }

    #[test]
    fn piece_boxes_enclose_the_tube_and_tighten_with_depth() {
        // x from 0 to 10 along a parabola-ish Bernstein curve, width 0.2
        let lo = vec![vec![0.0, 8.0, 10.0], vec![0.0, 0.0, 0.0]];
        let hi = vec![vec![0.2, 8.2, 10.2], vec![0.2, 0.2, 0.2]];
        let tube = Tube::new("a", vec![seg(0.0, 8.0, lo, hi)]).expect("tube");
        let rho = Interval::point(0.5);
        for max_piece in [8.0, 2.0, 0.5] {
            let ps = piece_boxes(&[&tube], &[rho], max_piece).expect("within the limit");
            assert_eq!(ps.len(), 1 << piece_depth(8.0, max_piece));
            for i in 0..=800 {
                let t = i as f64 * 0.01;
                let (l, h) = tube.eval(t);
                let inside = ps.iter().any(|p| {
                    p.t[0] <= t
                        && t <= p.t[1]
                        && (0..2).all(|k| p.lo[k] <= l[k] - 0.5 && h[k] + 0.5 <= p.hi[k])
                });
                assert!(inside, "t = {t} not enclosed at max_piece {max_piece}");
            }
            // pieces cover [0, 8] in order, contiguous
            assert_eq!(ps[0].t[0], 0.0);
            assert_eq!(ps[ps.len() - 1].t[1], 8.0);
            for w in ps.windows(2) {
                assert!(w[1].t[0] <= w[0].t[1]);
            }
        }
        let coarse = piece_boxes(&[&tube], &[rho], 8.0).expect("within the limit")[0];
        let fine = piece_boxes(&[&tube], &[rho], 0.5).expect("within the limit")[0];
        assert!(fine.hi[0] < coarse.hi[0]);
    }

    #[test]
    fn the_sweep_keeps_within_its_piece_limit() {
        // 5,000 still segments of 1,000 s: 2^9 pieces each at the default
        // piece length, 2,560,000 in all, above the limit of 160,000
        let segs: Vec<Segment> = (0..5_000)
            .map(|k| {
                let t0 = 1000.0 * k as f64;
                seg(
                    t0,
                    t0 + 1000.0,
                    vec![vec![0.0], vec![0.0]],
                    vec![vec![1.0], vec![1.0]],
                )
            })
            .collect();
        let tube = Tube::new("a", segs).expect("tube");
        let rho = Interval::point(0.5);
        assert_eq!(piece_limit(5_000), 160_000);
        assert_eq!(piece_limit(3), MIN_PIECE_LIMIT);
        assert_eq!(piece_count(&[&tube], DEFAULT_MAX_PIECE), 5_000 << 9);
        let refused = piece_boxes(&[&tube], &[rho], DEFAULT_MAX_PIECE).unwrap_err();
        assert!(
            refused.contains("2560000 pieces, above the sweep's limit of 160000"),
            "{refused}"
        );
        // the checker's piece length doubles until 2^5 pieces per segment
        let m = fitting_max_piece(&[&tube], DEFAULT_MAX_PIECE);
        assert_eq!(m, DEFAULT_MAX_PIECE * 16.0);
        assert_eq!(piece_count(&[&tube], m), 160_000);
        assert_eq!(
            piece_boxes(&[&tube], &[rho], m).expect("fits").len(),
            160_000
        );
        // a plan within the limit keeps the default
        let short = Tube::new(
            "b",
            vec![seg(
                0.0,
                25.0,
                vec![vec![0.0], vec![0.0]],
                vec![vec![1.0], vec![1.0]],
            )],
        )
        .expect("tube");
        assert_eq!(
            fitting_max_piece(&[&short], DEFAULT_MAX_PIECE),
            DEFAULT_MAX_PIECE
        );
    }

    /// Uniform draws in `[0, 1)` from a 64-bit linear congruential
    /// generator seeded with `seed`.
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn the_lazy_sweep_finds_the_candidates_of_all_pieces_in_any_runs() {
        let mut rnd = uniform(987654321);
        for round in 0..6 {
            let horizon = [10.0, 100.0, 1e4][round % 3];
            let tubes: Vec<Tube> = (0..20)
                .map(|a| {
                    let mut t = 0.0;
                    let mut segs = Vec::new();
                    while t < horizon {
                        let t1 = if rnd() < 0.2 {
                            horizon
                        } else {
                            (t + horizon * 0.3 * rnd()).min(horizon)
                        };
                        let c = [20.0 * rnd(), 20.0 * rnd()];
                        let d = [3.0 * rnd() - 1.5, 3.0 * rnd() - 1.5];
                        let lo = vec![vec![c[0], c[0] + d[0]], vec![c[1], c[1] + d[1]]];
                        let hi = vec![
                            vec![c[0] + 0.5, c[0] + d[0] + 0.5],
                            vec![c[1] + 0.5, c[1] + d[1] + 0.5],
                        ];
                        segs.push(seg(t, t1, lo, hi));
                        t = t1;
                    }
                    Tube::new(format!("a{a}"), segs).expect("tube")
                })
                .collect();
            let refs: Vec<&Tube> = tubes.iter().collect();
            let rho = vec![Interval::point(0.25); refs.len()];
            let m = fitting_max_piece(&refs, DEFAULT_MAX_PIECE * (1 + round) as f64);
            let all = piece_boxes(&refs, &rho, m).expect("within the limit");
            let nb = bucket_count(all.len(), refs.len(), horizon, m);
            let want = candidates(&all, horizon, nb);
            assert!(!want.is_empty(), "round {round}: some pairs meet");
            for cap in [300, 5_000, u64::MAX] {
                let got = sweep_in_runs(&refs, &rho, horizon, m, cap).expect("within the limit");
                assert_eq!(got.candidates, want, "round {round}, runs of {cap}");
                assert_eq!(got.pieces, all.len() as u64);
            }
        }
    }

    /// The quadratic reference: every pair of pieces compared.
    fn brute(pieces: &[PieceBox]) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for p in pieces {
            for q in pieces {
                if p.agent < q.agent && meet(p, q) {
                    out.push((p.agent, q.agent));
                }
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }

    #[test]
    fn candidates_are_exactly_the_meeting_pairs_for_any_bucketing() {
        let mut rnd = uniform(12345);
        for round in 0..40 {
            let n = 30 + round;
            let mut pieces = Vec::new();
            for a in 0..n {
                let mut t = 0.0;
                while t < 10.0 {
                    let t1 = if rnd() < 0.1 {
                        10.0
                    } else {
                        (t + 3.0 * rnd()).min(10.0)
                    };
                    let c = [20.0 * rnd(), 20.0 * rnd(), 5.0 * rnd()];
                    let e = [2.0 * rnd(), 2.0 * rnd(), rnd()];
                    pieces.push(PieceBox {
                        agent: a,
                        t: [t, t1],
                        lo: [c[0] - e[0], c[1] - e[1], c[2] - e[2]],
                        hi: [c[0] + e[0], c[1] + e[1], c[2] + e[2]],
                    });
                    t = t1;
                }
            }
            // touching boxes meet (closed): plant one exact touch
            pieces[0].hi[0] = 100.0;
            pieces[0].lo = [100.0 - 1.0, 50.0, 50.0];
            pieces[0].hi = [100.0, 51.0, 51.0];
            let last = pieces.len() - 1;
            pieces[last].t = [pieces[0].t[1], 10.0];
            pieces[last].lo = [100.0, 51.0, 51.0];
            pieces[last].hi = [101.0, 52.0, 52.0];
            let want = brute(&pieces);
            assert!(want.contains(&(0, n - 1)));
            for nb in [1, 2, 3, 7, 64, 1000] {
                assert_eq!(candidates(&pieces, 10.0, nb), want, "buckets {nb}");
            }
        }
    }
}
