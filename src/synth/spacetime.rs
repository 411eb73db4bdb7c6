//! UNTRUSTED space-time planning: a tube that waits, detours or passes behind
//! other agents whose tubes are already fixed.
//!
//! **Moving obstacles** ([`Moving`]). Every segment of every other tube is cut
//! in time into pieces short enough that the agent moves about a tube width
//! per piece; each piece's coefficient hull (restricted by de Casteljau
//! subdivision) contains `R_j(t)` over the piece (hull property), and grown by
//! the other agent's radius it is one *swept box* — a box in space over a time
//! slab. The swept boxes go into a bounding-volume hierarchy (parry's
//! [`Bvh`], over the first two space coordinates and time; the third space
//! coordinate, in 3-D, is filtered exactly), which answers "which swept boxes
//! meet this box during this time window?".
//!
//! **Search** ([`search`]): safe-interval path planning (SIPP, Phillips and
//! Likhachev 2011) on the synthesizer's lattice ([`super::path`]). A node's
//! *safe intervals* are the maximal time intervals during which its cube
//! (half the tube width plus margins), grown by the agent's radius and the
//! clearance, misses every swept box. A state is (node, safe interval), its
//! cost the earliest arrival time; a move to a neighbour at the nominal speed
//! departs as early as possible (waiting at the node, within its safe
//! interval) such that the move's box — the bounding box of both nodes grown
//! by the cube — misses every swept box over the move's time, and arrives in a
//! safe interval of the neighbour. The goal is the target point in a safe
//! interval that lasts to the horizon (the agent stays there). Weighted A*
//! ([`SPACETIME_HEURISTIC_WEIGHT`]) with the straight-line time to go as
//! heuristic; a budget of expansions bounds the work. A search whose target has no safe interval lasting to the horizon,
//! or whose last one opens after the latest arrival, fails before expanding
//! anything (the answer the exhausted search would give).
//!
//! **Result**: the waits and moves become a time-indexed corridor
//! (`(box, [t0, t1])` pairs), consecutive steps merged greedily while the
//! merged box stays clear of obstacles and of every swept box over the merged
//! window; [`synthesize_spacetime`] hands it to the QP
//! ([`super::synthesize_through`]) with the arrival cube held over
//! `[deadline, H]`. Every box is clear of the others over its interval, so the
//! tube is clear of them — up to floating point, which is why negotiation
//! re-checks the pair with the certifier's query and `check` decides.
//!
//! parry's types stay inside this module.

use std::collections::{BinaryHeap, HashMap};
use std::time::Instant;

use parry3d_f64::bounding_volume::Aabb as PAabb;
use parry3d_f64::math::Vector;
use parry3d_f64::partitioning::{Bvh, BvhBuildStrategy};

use super::corridor::Cell;
use super::path::{self, Grid, Open};
use super::space::World;
use super::{Cause, Ctx, Report, Request, Scenario, Settings};
use crate::scenario::Aabb;
use crate::tube::{Segment, Tube};

/// Weight of the heuristic in the space-time search's `f = arrival + w · h`
/// (weighted A*: the first route found arrives within `w` times the
/// earliest arrival on the lattice). With `w` near 1 a route that must wait
/// for another agent expands every state that could still arrive earlier,
/// which in 3-D is most of the lattice (34k states, 0.35 s for one drone of
/// `paper-drones-3d` at `w = 1.2`; 1 state at `w = 3`). Chosen with
/// `examples/negotiate_bench` over the generated teams, circles and shipped
/// scenarios: every instance resolves at 1.2, 2, 3 and 4, the sums of
/// arrival times differ by under 1 %, and 3 is the fastest on the shipped
/// scenarios.
pub(crate) const SPACETIME_HEURISTIC_WEIGHT: f64 = 3.0;

/// One swept box: `R_j(t)` grown by `r_j` lies in `[lo, hi]` for `t ∈ t`
/// (coordinates past the dimension are 0).
#[derive(Debug, Clone, Copy)]
struct Swept {
    lo: [f64; 3],
    hi: [f64; 3],
    t: [f64; 2],
    /// Index of the tube it comes from (`u32::MAX` for held boxes).
    owner: u32,
}

/// Other agents' tubes as time-varying obstacles (swept boxes in a BVH).
pub struct Moving {
    dim: usize,
    boxes: Vec<Swept>,
    bvh: Bvh,
}

impl std::fmt::Debug for Moving {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Moving")
            .field("dim", &self.dim)
            .field("swept_boxes", &self.boxes.len())
            .finish()
    }
}

/// De Casteljau: the Bernstein coefficients of `c` restricted to `[a, b] ⊆
/// [0, 1]` (in `f64`; the hull is widened by a relative `1e-12` afterwards).
fn restrict(c: &[f64], a: f64, b: f64) -> Vec<f64> {
    let left = |c: &[f64], tau: f64| -> Vec<f64> {
        let mut w = c.to_vec();
        let mut out = vec![w[0]];
        for r in 1..w.len() {
            for j in 0..w.len() - r {
                w[j] = (1.0 - tau) * w[j] + tau * w[j + 1];
            }
            out.push(w[0]);
        }
        out
    };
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
fn restricted_hull(c: &[f64], a: f64, b: f64) -> (f64, f64) {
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

fn hull_of(c: &[f64]) -> (f64, f64) {
    (
        c.iter().copied().fold(f64::INFINITY, f64::min),
        c.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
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
                });
            }
        }
        let leaves: Vec<PAabb> = boxes.iter().map(|b| to_p(&b.lo, &b.hi, b.t)).collect();
        let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &leaves);
        Moving { dim, boxes, bvh }
    }

    /// Number of swept boxes.
    pub fn len(&self) -> usize {
        self.boxes.len()
    }

    /// No swept boxes at all.
    pub fn is_empty(&self) -> bool {
        self.boxes.is_empty()
    }

    /// Calls `f` on every swept box that meets `[lo − ρ, hi + ρ]` during
    /// `window` (closed: touching counts).
    fn for_each_meeting(
        &self,
        lo: &[f64],
        hi: &[f64],
        rho: f64,
        window: [f64; 2],
        mut f: impl FnMut(&Swept),
    ) {
        let d = self.dim;
        let (mut glo, mut ghi) = ([0.0f64; 3], [0.0f64; 3]);
        for k in 0..d {
            glo[k] = lo[k] - rho;
            ghi[k] = hi[k] + rho;
        }
        let q = to_p(&glo, &ghi, window);
        for i in self.bvh.intersect_aabb(&q) {
            let b = &self.boxes[i as usize];
            let meets = b.t[0] <= window[1]
                && b.t[1] >= window[0]
                && (0..d).all(|k| b.lo[k] <= ghi[k] && glo[k] <= b.hi[k]);
            if meets {
                f(b);
            }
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
        let mut mine = Vec::new();
        for s in tube.segments() {
            add_segment(&mut mine, s, r, 0.0, u32::MAX);
        }
        let mut out: Vec<usize> = Vec::new();
        for b in &mine {
            self.for_each_meeting(&b.lo, &b.hi, 0.0, b.t, |s| {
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
        self.for_each_meeting(lo, hi, rho, window, |b| {
            until = Some(until.map_or(b.t[1], |u| u.max(b.t[1])));
        });
        until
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
        self.for_each_meeting(lo, hi, rho, window, |b| busy.push((b.t[0], b.t[1])));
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

fn add_segment(out: &mut Vec<Swept>, s: &Segment, r: f64, step: f64, owner: u32) {
    let d = s.dim();
    let (t0, t1) = (s.t0(), s.t1());
    let mut extent: f64 = 0.0;
    for k in 0..d {
        for c in [s.lower_coeffs(k), s.upper_coeffs(k)] {
            let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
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
        });
    }
}

/// What the search needs.
#[derive(Debug, Clone)]
pub struct Query<'a> {
    /// Static environment.
    pub world: &'a World,
    /// The other agents.
    pub moving: &'a Moving,
    /// Start point (the tube's centre at `t_start`).
    pub from: Vec<f64>,
    /// Target point.
    pub to: Vec<f64>,
    /// Half-width of the cube the tube occupies around a node.
    pub halo: f64,
    /// The agent's radius + clearance + margin.
    pub body: f64,
    /// Start time.
    pub t_start: f64,
    /// Latest arrival at the target.
    pub deadline: f64,
    /// The scenario horizon (the target must stay free until then).
    pub horizon: f64,
    /// Speed of the search's moves (m/s).
    pub speed: f64,
    /// Most states expanded.
    pub max_expansions: usize,
}

/// Why the search found no route.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NoRoute {
    /// The start cube is not clear at the start time.
    #[error("another agent is at the start at t = {0} s")]
    StartHeld(f64),
    /// No safe interval at the target lasts to the horizon.
    #[error("another agent holds the target until the horizon")]
    TargetHeld,
    /// Every route around the others arrives too late.
    #[error("no route reaches the target by t = {0} s around the other agents")]
    Late(f64),
    /// The budget of expanded states ran out.
    #[error("the search budget of {0} states ran out")]
    Budget(usize),
}

/// A fast hasher for the search's small integer keys (multiply-rotate, as
/// in rustc's FxHash; no protection against hostile keys is needed here).
#[derive(Default, Clone, Copy)]
struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

type FastHash = std::hash::BuildHasherDefault<Fx>;

/// One step of the search's answer: the tube stays in `cell` over `t`.
pub type Step = (Cell, [f64; 2]);

struct State {
    node: usize,
    interval: (f64, f64),
    arrival: f64,
    departure_from_parent: f64,
    parent: usize,
}

/// Safe-interval search from `q.from` at `q.t_start` to `q.to`; the steps
/// (waits and moves) cover `[t_start, deadline]` without gaps. `None` when
/// no route exists on the lattice within the deadline and the budget (the
/// reason in words).
pub fn search(q: &Query) -> Result<Vec<Step>, NoRoute> {
    let world = q.world;
    let rho = q.halo + q.body;
    let grid = Grid::new(world, path::spacing(world, q.halo), rho, &q.from);
    let total = grid.free.len();
    let (start_id, goal_id) = (total, total + 1);
    let dim = world.dim;
    let pos3 = |id: usize| -> [f64; 3] {
        let mut p = [0.0; 3];
        if id == start_id {
            p[..dim].copy_from_slice(&q.from);
        } else if id == goal_id {
            p[..dim].copy_from_slice(&q.to);
        } else {
            grid.centre_into(id, &mut p);
        }
        p
    };
    let pos = |id: usize| -> Vec<f64> { pos3(id)[..dim].to_vec() };
    let cube = |p: &[f64]| Cell::cube(p, q.halo);
    let static_link = |a: &[f64], b: &[f64]| {
        let (lo, hi) = path::bbox2(a, b);
        world.box_free(&lo, &hi, rho)
    };
    let window = [q.t_start, q.horizon];
    // Safe intervals per node, computed on first use.
    let mut intervals: Vec<Option<Vec<(f64, f64)>>> = vec![None; total + 2];
    let safe = |intervals: &mut Vec<Option<Vec<(f64, f64)>>>, id: usize| {
        if intervals[id].is_none() {
            let c = cube(&pos(id));
            intervals[id] = Some(q.moving.safe_intervals(&c.lo, &c.hi, q.body, window));
        }
    };
    let near = |p: &[f64]| grid.near(p, static_link);
    let sources = near(&q.from);
    let mut is_sink = vec![false; total];
    for id in near(&q.to) {
        is_sink[id] = true;
    }
    let direct = static_link(&q.from, &q.to);
    let moves = grid.moves();
    let mut lattice_next: Vec<(usize, f64)> = Vec::new();
    let mut neighbours = |id: usize, out: &mut Vec<usize>| {
        out.clear();
        if id == start_id {
            out.extend(sources.iter().copied());
            if direct {
                out.push(goal_id);
            }
            return;
        }
        if id == goal_id {
            return;
        }
        grid.neighbours(id, &moves, &mut lattice_next);
        out.extend(lattice_next.iter().map(|&(nid, _)| nid));
        if is_sink[id] {
            out.push(goal_id);
        }
    };
    let h = |p: &[f64]| path::dist(p, &q.to) / q.speed;
    // The last wait at the target must leave the QP some time to settle.
    let settle = 0.005 * (q.deadline - q.t_start);
    let latest = q.deadline - settle;

    let mut states: Vec<State> = Vec::new();
    // Per state: expanded. Per (node, safe interval start): the best state.
    let mut closed: Vec<bool> = Vec::new();
    let mut best: HashMap<(usize, u64), usize, FastHash> = HashMap::default();
    let mut heap = BinaryHeap::new();
    // The goal is the target in a safe interval that lasts to the horizon,
    // entered by `latest`: without one, no search can succeed (the same
    // answer the exhausted search would give, without the search).
    safe(&mut intervals, goal_id);
    match intervals[goal_id].as_deref().unwrap_or_default().last() {
        Some(iv) if iv.1 >= q.horizon => {
            if iv.0 > latest {
                return Err(NoRoute::Late(latest));
            }
        }
        _ => return Err(NoRoute::TargetHeld),
    }
    safe(&mut intervals, start_id);
    let start_iv = intervals[start_id].as_deref().unwrap_or_default();
    let Some(first) = start_iv
        .iter()
        .find(|iv| iv.0 <= q.t_start && iv.1 >= q.t_start)
    else {
        return Err(NoRoute::StartHeld(q.t_start));
    };
    states.push(State {
        node: start_id,
        interval: *first,
        arrival: q.t_start,
        departure_from_parent: q.t_start,
        parent: usize::MAX,
    });
    closed.push(false);
    heap.push(Open {
        f: q.t_start + h(&q.from),
        id: 0,
    });
    let mut expansions = 0;
    let mut found = None;
    let mut next: Vec<usize> = Vec::new();
    while let Some(Open { id: sid, .. }) = heap.pop() {
        if closed[sid] {
            continue;
        }
        closed[sid] = true;
        let (node, arrival, iv_end) = {
            let s = &states[sid];
            (s.node, s.arrival, s.interval.1)
        };
        if node == goal_id {
            found = Some(sid);
            break;
        }
        expansions += 1;
        if expansions > q.max_expansions {
            return Err(NoRoute::Budget(q.max_expansions));
        }
        let pu3 = pos3(node);
        let pu = &pu3[..dim];
        neighbours(node, &mut next);
        for &nid in &next {
            let pv3 = pos3(nid);
            let pv = &pv3[..dim];
            let dt = (path::dist(pu, pv) / q.speed).max(1e-9);
            if arrival + dt + h(pv) > latest {
                continue;
            }
            // The move's box: both nodes' bounding box grown by the cube.
            let (mut mlo, mut mhi) = ([0.0f64; 3], [0.0f64; 3]);
            for k in 0..dim {
                mlo[k] = pu[k].min(pv[k]) - q.halo;
                mhi[k] = pu[k].max(pv[k]) + q.halo;
            }
            safe(&mut intervals, nid);
            for &iv in intervals[nid].as_deref().unwrap_or_default() {
                if nid == goal_id && iv.1 < q.horizon {
                    continue;
                }
                if iv.1 < arrival + dt {
                    continue;
                }
                let mut dep = arrival.max(iv.0 - dt).max(arrival);
                let mut ok = false;
                for _ in 0..6 {
                    let arr = dep + dt;
                    // Leaving the node before its safe interval ends is
                    // enough: the move's box covers it from then on.
                    if arr > iv.1 || dep > iv_end || arr > latest || arr < iv.0 {
                        if arr < iv.0 {
                            dep = iv.0 - dt;
                            continue;
                        }
                        break;
                    }
                    match q
                        .moving
                        .blocked_until(&mlo[..dim], &mhi[..dim], q.body, [dep, arr])
                    {
                        None => {
                            ok = true;
                            break;
                        }
                        Some(t) => dep = t.max(dep) + 1e-6 * (q.horizon - q.t_start).max(1e-9),
                    }
                }
                if !ok {
                    continue;
                }
                let arr = dep + dt;
                let key = (nid, iv.0.to_bits());
                let old = best.get(&key).copied();
                let better = old.is_none_or(|o| arr < states[o].arrival);
                if better && !old.is_some_and(|o| closed[o]) {
                    let new = states.len();
                    states.push(State {
                        node: nid,
                        interval: iv,
                        arrival: arr,
                        departure_from_parent: dep,
                        parent: sid,
                    });
                    closed.push(false);
                    best.insert(key, new);
                    heap.push(Open {
                        f: arr + SPACETIME_HEURISTIC_WEIGHT * h(pv),
                        id: new,
                    });
                }
            }
        }
    }
    let Some(goal) = found else {
        safe(&mut intervals, goal_id);
        let held = intervals[goal_id]
            .as_deref()
            .unwrap_or_default()
            .last()
            .is_none_or(|iv| iv.1 < q.horizon);
        return Err(if held {
            NoRoute::TargetHeld
        } else {
            NoRoute::Late(latest)
        });
    };
    let mut chain = vec![goal];
    let mut cur = goal;
    while states[cur].parent != usize::MAX {
        cur = states[cur].parent;
        chain.push(cur);
    }
    chain.reverse();
    let mut steps: Vec<Step> = Vec::new();
    let mut push = |c: Cell, a: f64, b: f64| {
        if b > a {
            steps.push((c, [a, b]));
        }
    };
    for w in chain.windows(2) {
        let (s, n) = (&states[w[0]], &states[w[1]]);
        let (pu, pv) = (pos(s.node), pos(n.node));
        push(cube(&pu), s.arrival, n.departure_from_parent);
        let (blo, bhi) = path::bbox2(&pu, &pv);
        push(
            Cell {
                lo: blo.iter().map(|x| x - q.halo).collect(),
                hi: bhi.iter().map(|x| x + q.halo).collect(),
            },
            n.departure_from_parent,
            n.arrival,
        );
    }
    let last = &states[goal];
    push(cube(&q.to), last.arrival, q.deadline);
    // Close rounding gaps: every step starts where the previous one ended.
    for i in 1..steps.len() {
        steps[i].1[0] = steps[i - 1].1[1];
    }
    steps.retain(|s| s.1[1] > s.1[0]);
    if let Some(s) = steps.last_mut() {
        s.1[1] = q.deadline;
    }
    if let Some(s) = steps.first_mut() {
        s.1[0] = q.t_start;
    }
    if steps.is_empty() {
        return Err(NoRoute::Late(latest));
    }
    Ok(steps)
}

/// Merges consecutive steps while the hull of their boxes stays free of
/// obstacles (grown by `body`) and of every swept box over the merged time;
/// the last step (the wait at the target) is kept on its own.
pub fn merge(world: &World, moving: &Moving, steps: &[Step], body: f64) -> Vec<Step> {
    let mut out: Vec<Step> = Vec::new();
    let n = steps.len();
    for (i, s) in steps.iter().enumerate() {
        if let Some(last) = out.last_mut() {
            if i + 1 < n {
                let hull = last.0.hull(&s.0);
                let w = [last.1[0], s.1[1]];
                if world.box_free(&hull.lo, &hull.hi, body)
                    && moving.blocked_until(&hull.lo, &hull.hi, body, w).is_none()
                {
                    *last = (hull, w);
                    continue;
                }
            }
        }
        out.push(s.clone());
    }
    out
}

/// Synthesizes the agent's tube from `req.t_start` (a start set, or an exact
/// box) around the other agents' tubes in `moving`: space-time search, then
/// the QP through the time-indexed corridor. Tube widths are tried from
/// narrow-but-roomy (1.5 × the minimum) to the minimum.
pub fn synthesize_spacetime(
    world: &World,
    scenario: &Scenario,
    req: &Request,
    moving: &Moving,
    settings: &Settings,
) -> Result<(Vec<Segment>, Report), Cause> {
    if super::mission::is_mission(scenario, req.agent) {
        // Through every window; `moving` holds the timed obstacles.
        return super::mission::synthesize_mission_spacetime(
            world, scenario, req, moving, settings,
        );
    }
    let clock = Instant::now();
    let ctx = Ctx::new(world, scenario, req, settings, false)?;
    let agent = req.agent;
    let span = agent.deadline - req.t_start;
    let straight = path::dist(&ctx.p_s, &ctx.p_t);
    // Nominal speeds of the search's moves: comfortably below the wall-speed
    // limit (the QP must also fit the tube's turns), then faster when every
    // route at the first speed arrives too late.
    let speeds = match ctx.limit {
        Some(v) => [0.4 * v, 0.7 * v],
        None => {
            let s = (4.0 * straight / span).max(1e-3 * world.scale() / span);
            [s, 2.0 * s]
        }
    };
    let mut widths = vec![(1.5 * agent.min_width).min(agent.max_width)];
    // Widths in the messages are rounded to a micrometre.
    let widths_shown = (widths[0] * 1e6).round() / 1e6;
    if widths[0] > agent.min_width {
        widths.push(agent.min_width);
    }
    let mut cause = Cause::NoPath {
        widest: widths_shown,
        narrowest: agent.min_width,
    };
    let attempts: Vec<(f64, f64)> = widths
        .iter()
        .flat_map(|&w| speeds.iter().map(move |&v| (w, v)))
        .collect();
    let mut late = true;
    for (n, &(w, speed)) in attempts.iter().enumerate() {
        if n % 2 == 1 && !late {
            continue;
        }
        let halo = 0.5 * w + 2.0 * ctx.delta;
        let q = Query {
            world,
            moving,
            from: ctx.p_s.clone(),
            to: ctx.p_t.clone(),
            halo,
            body: ctx.body,
            t_start: req.t_start,
            deadline: agent.deadline,
            horizon: scenario.horizon,
            speed,
            max_expansions: 400_000,
        };
        let steps = match search(&q) {
            Ok(s) => s,
            Err(why) => {
                late = matches!(why, NoRoute::Late(_));
                cause = Cause::NoSpaceTimeRoute {
                    width: (w * 1e6).round() / 1e6,
                    reason: why.to_string(),
                };
                continue;
            }
        };
        // A route was found: a QP failure is not about lateness.
        late = false;
        let merged = merge(world, moving, &steps, ctx.body);
        let corridor: Vec<(Aabb, [f64; 2])> = merged
            .iter()
            .map(|(c, t)| {
                (
                    Aabb {
                        lo: c.lo.clone(),
                        hi: c.hi.clone(),
                    },
                    *t,
                )
            })
            .collect();
        // The arrival cube is clear of the others until the horizon: keep
        // the stay segment inside it.
        let goal = Cell::cube(&ctx.p_t, halo);
        let mut timed = req.timed.clone();
        timed.push((
            Aabb {
                lo: goal.lo,
                hi: goal.hi,
            },
            [agent.deadline, scenario.horizon],
        ));
        let req2 = Request {
            timed,
            ..req.clone()
        };
        match super::synthesize_through(world, scenario, &req2, &corridor, settings) {
            Ok((segments, mut report)) => {
                report.path_width = w;
                report.elapsed = clock.elapsed();
                return Ok((segments, report));
            }
            Err(c) => cause = c,
        }
    }
    Err(cause)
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
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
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
