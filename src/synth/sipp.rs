//! UNTRUSTED safe-interval path planning (SIPP, Phillips and Likhachev 2011)
//! on the synthesizer's lattice ([`super::path`]), around moving obstacles
//! ([`super::moving::Moving`]).
//!
//! A node's *safe intervals* are the maximal time intervals during which its
//! cube (half the tube width plus margins), grown by the agent's radius and
//! the clearance, misses every swept box. A state is (node, safe interval),
//! its cost the earliest arrival time; a move to a neighbour departs as
//! early as possible (waiting at the node, within its safe interval) such
//! that the move's box — the bounding box of both nodes grown by the cube —
//! misses every swept box over the move's time, and arrives in a safe
//! interval of the neighbour. The goal is the target point in a safe
//! interval that lasts to the horizon (the agent stays there). A budget of
//! expansions bounds the work. A search whose target has no safe interval
//! lasting to the horizon, or whose last one opens after the latest arrival,
//! fails before expanding anything (the answer the exhausted search would
//! give).
//!
//! **Speeds and optimality** ([`Pace`]). For earliest arrival
//! ([`Pace::Wall`]) a move takes its max-norm length over the speed — the
//! wall-speed condition bounds each coordinate's speed, so a diagonal move
//! of the lattice takes as long as a straight one — and the heuristic is the
//! max-norm distance to go over the speed: admissible and consistent, so
//! with weight 1 the search returns the earliest arrival on the lattice
//! (given its moves: departures are pushed past a blocking box at most six
//! times), and with weight `w` one within `w` times it. Ties in `f` go to
//! the state that has come further (the larger arrival), which keeps a
//! route that waits from expanding every state that could arrive as early.
//! For the tube QP of [`super::spacetime`] ([`Pace::Nominal`]) moves take
//! their Euclidean length over a nominal speed and the search is weighted A*
//! with `w = 3` ([`NOMINAL_WEIGHT`]), as before earliest arrival existed.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use super::corridor::Cell;
use super::moving::Moving;
use super::path::{self, Grid};
use super::space::World;

/// Weight of the heuristic in the nominal-pace search's `f = arrival + w ·
/// h` (weighted A*: the first route found arrives within `w` times the
/// earliest arrival on the lattice). With `w` near 1 a route that must wait
/// for another agent expands every state that could still arrive earlier,
/// which in 3-D is most of the lattice (34k states, 0.35 s for one drone of
/// `paper-drones-3d` at `w = 1.2`; 1 state at `w = 3`). Chosen with
/// `examples/negotiate_bench` over the generated teams, circles and shipped
/// scenarios: every instance resolves at 1.2, 2, 3 and 4, the sums of
/// arrival times differ by under 1 %, and 3 is the fastest on the shipped
/// scenarios.
pub const NOMINAL_WEIGHT: f64 = 3.0;

/// How the search times its moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// Euclidean length over the speed, weighted A* with [`NOMINAL_WEIGHT`],
    /// and the last wait at the target leaves the QP half a percent of the
    /// time to settle (the space-time move of [`super::spacetime`]).
    Nominal,
    /// Max-norm length over the speed (the wall-speed limit), heuristic
    /// weight `weight ≥ 1`, ties to the larger arrival; the route may arrive
    /// at the deadline itself.
    Wall {
        /// Heuristic weight (1 = earliest arrival on the lattice).
        weight: f64,
    },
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
    /// How moves are timed and the heuristic weighted.
    pub pace: Pace,
    /// Give up at this instant (a time budget).
    pub stop_at: Option<std::time::Instant>,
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
    /// The time budget ran out.
    #[error("the time limit was reached")]
    Stopped,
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

/// One visited point of a route: the centre `at`, reached at `arrival`,
/// left at `departure` (the tube waits in between; the last point is the
/// target, `departure = arrival`).
#[derive(Debug, Clone, PartialEq)]
pub struct Visit {
    /// Position of the centre.
    pub at: Vec<f64>,
    /// Arrival time.
    pub arrival: f64,
    /// Departure time (`≥ arrival`).
    pub departure: f64,
}

/// An open entry of the search's queue: priority `f`, then the larger
/// arrival `g` (0 for [`Pace::Nominal`], whose ties go by state only), then
/// the state.
#[derive(PartialEq)]
struct Open {
    f: f64,
    g: f64,
    e: f64,
    id: usize,
}
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on f; larger g first; then the smaller Euclidean
        // distance to go (the straightest of the routes that arrive as
        // early); then by state so the search is deterministic.
        o.f.total_cmp(&self.f)
            .then(self.g.total_cmp(&o.g))
            .then(o.e.total_cmp(&self.e))
            .then(o.id.cmp(&self.id))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

struct State {
    node: usize,
    interval: (f64, f64),
    arrival: f64,
    departure_from_parent: f64,
    parent: usize,
}

/// Safe-interval search from `q.from` at `q.t_start` to `q.to`: the points
/// the centre visits, from the start to the target. `Err` when no route
/// exists on the lattice within the deadline and the budget (the reason in
/// words).
pub fn route(q: &Query) -> Result<Vec<Visit>, NoRoute> {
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
    let (wall, weight) = match q.pace {
        Pace::Nominal => (false, NOMINAL_WEIGHT),
        Pace::Wall { weight } => (true, weight.max(1.0)),
    };
    let length = |a: &[f64], b: &[f64]| {
        if wall {
            path::dist_max(a, b)
        } else {
            path::dist(a, b)
        }
    };
    let h = |p: &[f64]| length(p, &q.to) / q.speed;
    // The last wait at the target must leave the QP some time to settle.
    let latest = if wall {
        q.deadline
    } else {
        q.deadline - 0.005 * (q.deadline - q.t_start)
    };
    // At the wall pace, f is rounded to a microsecond so that equal
    // arrivals reached by different sums of moves tie, and ties go to the
    // state that has come further, then to the straighter route.
    let order_key = |f: f64, g: f64, p: &[f64]| -> (f64, f64, f64) {
        if wall {
            ((f * 1e6).round() / 1e6, g, path::dist(p, &q.to))
        } else {
            (f, 0.0, 0.0)
        }
    };

    let mut states: Vec<State> = Vec::new();
    // Per state: expanded. Per (node, safe interval start): the best state.
    let mut closed: Vec<bool> = Vec::new();
    let mut best: HashMap<(usize, u64), usize, FastHash> = HashMap::default();
    let mut heap = BinaryHeap::new();
    // The goal is the target in a safe interval that lasts to the horizon,
    // entered by `latest`: without one, no search can succeed (the same
    // answer the exhausted search would give, without the search).
    safe(&mut intervals, goal_id);
    let goal_opens = match intervals[goal_id].as_deref().unwrap_or_default().last() {
        Some(iv) if iv.1 >= q.horizon => {
            if iv.0 > latest {
                return Err(NoRoute::Late(latest));
            }
            iv.0
        }
        _ => return Err(NoRoute::TargetHeld),
    };
    // At the wall pace no route arrives before the target's last safe
    // interval opens, so `max(arrival + h, goal_opens)` is admissible too:
    // a route that must wait for the target then goes straight to it (ties
    // to the larger arrival) instead of expanding every state that could
    // arrive earlier.
    let floor = if wall { goal_opens } else { f64::NEG_INFINITY };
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
    let (f, g, e) = order_key(
        (q.t_start + weight * h(&q.from)).max(floor),
        q.t_start,
        &q.from,
    );
    heap.push(Open { f, g, e, id: 0 });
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
        if expansions % 512 == 0 && q.stop_at.is_some_and(|t| std::time::Instant::now() >= t) {
            return Err(NoRoute::Stopped);
        }
        let pu3 = pos3(node);
        let pu = &pu3[..dim];
        neighbours(node, &mut next);
        for &nid in &next {
            let pv3 = pos3(nid);
            let pv = &pv3[..dim];
            let dt = (length(pu, pv) / q.speed).max(1e-9);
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
                    let (f, g, e) = order_key((arr + weight * h(pv)).max(floor), arr, pv);
                    heap.push(Open { f, g, e, id: new });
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
    let mut out: Vec<Visit> = Vec::with_capacity(chain.len());
    for (k, &s) in chain.iter().enumerate() {
        let st = &states[s];
        let departure = match chain.get(k + 1) {
            Some(&n) => states[n].departure_from_parent,
            None => st.arrival,
        };
        out.push(Visit {
            at: pos(st.node),
            arrival: st.arrival,
            departure,
        });
    }
    Ok(out)
}

/// [`route`] as a time-indexed corridor: the tube waits in the cube of each
/// visited point and moves in the bounding box of two consecutive cubes;
/// the steps cover `[t_start, deadline]` without gaps (the last wait, at the
/// target, runs to the deadline).
pub fn search(q: &Query) -> Result<Vec<Step>, NoRoute> {
    let visits = route(q)?;
    let cube = |p: &[f64]| Cell::cube(p, q.halo);
    let mut steps: Vec<Step> = Vec::new();
    let mut push = |c: Cell, a: f64, b: f64| {
        if b > a {
            steps.push((c, [a, b]));
        }
    };
    for w in visits.windows(2) {
        let (s, n) = (&w[0], &w[1]);
        push(cube(&s.at), s.arrival, s.departure);
        let (blo, bhi) = path::bbox2(&s.at, &n.at);
        push(
            Cell {
                lo: blo.iter().map(|x| x - q.halo).collect(),
                hi: bhi.iter().map(|x| x + q.halo).collect(),
            },
            s.departure,
            n.arrival,
        );
    }
    let last = visits.last().expect("a route has its start");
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
        return Err(NoRoute::Late(q.deadline));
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
