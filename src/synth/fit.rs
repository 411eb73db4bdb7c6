//! UNTRUSTED corridor to tube: the step of [`super::synthesize`] that fits
//! a tube to a corridor of free boxes — time allocated along the corridor
//! ([`allocate`] up to a deadline, [`allocate_at`] at a speed, [`subdivide`]),
//! the QP's context ([`Ctx`]: margins, start and target conditions, the
//! solve with its retries) and the assembly of the solution into segments
//! with exact joins and a hold in the target ([`assemble`]), measured for the
//! report ([`measure`]).

// Index loops over dimensions and coefficients read like the formulas they
// implement; iterator chains would hide which index is which.
#![allow(clippy::needless_range_loop)]

use std::time::Duration;

use super::corridor::{self, Cell};
use super::{choose_point, qp, timed, verify, Cause, Report, Request, Settings, StartSpec, World};
use crate::scenario::{Aabb, Scenario};
use crate::tube::Segment;

/// What every corridor-to-tube step needs: the request and the margins,
/// the start and target conditions.
pub(super) struct Ctx<'a> {
    pub(super) world: &'a World,
    pub(super) scenario: &'a Scenario,
    pub(super) req: &'a Request<'a>,
    pub(super) settings: &'a Settings,
    pub(super) prefer_rest: bool,
    pub(super) delta: f64,
    pub(super) body: f64,
    pub(super) limit: Option<f64>,
    pub(super) qp_speed: Option<f64>,
    pub(super) start_con: qp::StartCon,
    /// The grown start box under an exact start (the first corridor box
    /// contains it).
    pub(super) seed: Option<Cell>,
    /// A start point with room for the minimum width.
    pub(super) p_s: Vec<f64>,
    /// A target point with room for the minimum width.
    pub(super) p_t: Vec<f64>,
}

impl<'a> Ctx<'a> {
    pub(super) fn new(
        world: &'a World,
        scenario: &'a Scenario,
        req: &'a Request<'a>,
        settings: &'a Settings,
        prefer_rest: bool,
    ) -> Result<Ctx<'a>, Cause> {
        let agent = req.agent;
        let d = world.dim;
        let deadline = agent.deadline;
        let t_move = deadline - req.t_start;
        if t_move.is_nan() || t_move <= 0.0 {
            return Err(Cause::NoTime {
                t_start: req.t_start,
                deadline,
            });
        }
        let delta = settings.margin * world.scale();
        let body = agent.radius + world.clearance + delta;
        let limit = verify::speed_limit(scenario, agent);
        if let Some(v) = limit {
            if v <= 0.0 {
                return Err(Cause::InputTooWeak { available: v });
            }
        }
        let qp_speed = limit.map(|v| v * (1.0 - 1e-3));

        let grow_limit = (2.0 * agent.max_width).max(0.1 * world.scale());
        // Start and target centres with room for the minimum width.
        let half0 = 0.5 * agent.min_width + 2.0 * delta;
        let (p_s, seed, start_con) = match &req.start {
            StartSpec::Within(s) => {
                let p = choose_point(world, s, half0, body).ok_or(Cause::StartTooSmall {
                    min_width: agent.min_width,
                    radius: agent.radius + world.clearance,
                })?;
                let con = Cell {
                    lo: s.lo.clone(),
                    hi: s.hi.clone(),
                }
                .shrink(delta);
                (p, None, qp::StartCon::Within(con))
            }
            StartSpec::Exactly(b) => {
                let seed = Cell {
                    lo: b.lo.clone(),
                    hi: b.hi.clone(),
                };
                let half: Vec<f64> = b.size().iter().map(|x| 0.5 * x).collect();
                // The path starts where the minimum width has room inside B grown
                // into the free space around it (the corridor's first box
                // contains that growth, so the next box overlaps it there).
                let grown = if world.box_free(&seed.lo, &seed.hi, body) {
                    corridor::grow(world, seed.clone(), half0, grow_limit, body)
                } else {
                    seed.clone()
                };
                let room = grown.aabb();
                let p = choose_point(world, &room, half0, body).unwrap_or_else(|| b.center());
                let seed = grown;
                (
                    p,
                    Some(seed),
                    qp::StartCon::Exactly {
                        centre: b.center(),
                        half,
                    },
                )
            }
        };
        let target = &agent.target;
        let p_t = choose_point(world, target, half0, body).ok_or(Cause::TargetTooSmall {
            min_width: agent.min_width,
            radius: agent.radius + world.clearance,
        })?;
        if let Some(v) = limit {
            // Necessary: the walls must cross the gap between the sets in time.
            let start_box = match &req.start {
                StartSpec::Within(s) | StartSpec::Exactly(s) => s,
            };
            let gap = (0..d)
                .map(|k| {
                    (target.lo[k] - start_box.hi[k])
                        .max(start_box.lo[k] - target.hi[k])
                        .max(0.0)
                })
                .fold(0.0, f64::max);
            if gap > v * t_move {
                return Err(Cause::DeadlineTooShort {
                    distance: gap,
                    time: t_move,
                    available: v,
                });
            }
        }
        Ok(Ctx {
            world,
            scenario,
            req,
            settings,
            prefer_rest,
            delta,
            body,
            limit,
            qp_speed,
            start_con,
            seed,
            p_s,
            p_t,
        })
    }

    /// The QP stage: boxes (not yet shrunk) and segment times from
    /// `t_start` to the deadline, then the post-processing and the
    /// self-check. `Err` carries the cause to report if no width works.
    pub(super) fn solve(
        &self,
        boxes: &[Cell],
        base_times: &[f64],
        width: f64,
        path_length: f64,
    ) -> Result<(Vec<Segment>, u32), Cause> {
        let req = self.req;
        let agent = req.agent;
        let (d, delta) = (self.world.dim, self.delta);
        let deadline = agent.deadline;
        let t_move = deadline - req.t_start;
        // With a speed limit, a QP that fails is retried with every segment
        // split in two and then four (derivative control points then bound
        // the true speed more tightly), and finally, if the start at rest was
        // only preferred, with a moving start. Only after the last attempt
        // does one more solve without the speed limit tell a deadline that
        // is too short from a solver failure.
        let mut attempts = vec![(req.rest_at_start || self.prefer_rest, 1)];
        if self.qp_speed.is_some() {
            attempts.extend([(attempts[0].0, 2), (attempts[0].0, 4)]);
            if self.prefer_rest && !req.rest_at_start {
                attempts.push((false, 4));
            }
        }
        let target_cell = Cell {
            lo: agent.target.lo.clone(),
            hi: agent.target.hi.clone(),
        };
        let mut solved = None;
        let mut last = None;
        for &(rest, split) in &attempts {
            let times = subdivide(base_times, split);
            let split_boxes: Vec<Cell> = boxes
                .iter()
                .flat_map(|b| std::iter::repeat_n(b.clone(), split))
                .collect();
            let timed = timed::apply(
                split_boxes,
                times,
                &target_cell,
                &req.timed,
                settings_degree(self.settings),
            );
            let durations: Vec<f64> = timed.times.windows(2).map(|w| w[1] - w[0]).collect();
            if durations.iter().any(|&x| x.is_nan() || x <= 0.0) {
                return Err(Cause::NoTime {
                    t_start: req.t_start,
                    deadline,
                });
            }
            let problem = qp::Problem {
                dim: d,
                degree: settings_degree(self.settings),
                boxes: timed.boxes.iter().map(|b| b.shrink(delta)).collect(),
                durations,
                start: self.start_con.clone(),
                rest_at_start: rest,
                target: timed.target.shrink(delta),
                half_min: 0.5 * agent.min_width + 0.5 * delta,
                // With min_width = max_width the margin goes above the maximum
                // (a synthesis bound), unless the maximum is an obligation
                // (`check_max_width`): then the widths stay below it by a
                // quarter margin wherever the minimum leaves room.
                half_max: if agent.check_max_width {
                    (0.5 * agent.max_width - 0.25 * delta).max(0.5 * agent.min_width + 0.5 * delta)
                } else {
                    (0.5 * agent.max_width).max(0.5 * agent.min_width + delta)
                },
                speed: self.qp_speed,
                pinned: timed
                    .pinned
                    .iter()
                    .map(|(s, j, c)| (*s, *j, c.shrink(delta)))
                    .collect(),
            };
            match qp::solve(&problem) {
                Ok(c) => {
                    solved = Some((problem, c, timed.times, timed.target));
                    break;
                }
                Err(status) => last = Some((problem, status)),
            }
        }
        let Some((problem, coeffs, times, target)) = solved else {
            let Some((problem, status)) = last else {
                return Err(Cause::NoPath {
                    widest: agent.max_width,
                    narrowest: agent.min_width,
                });
            };
            let speed_only = self.qp_speed.is_some()
                && qp::solve(&qp::Problem {
                    speed: None,
                    ..problem
                })
                .is_ok();
            return Err(if speed_only {
                Cause::DeadlineTooShort {
                    distance: path_length,
                    time: t_move,
                    available: self.limit.unwrap_or(0.0),
                }
            } else {
                Cause::Solver {
                    status: format!("{status:?}"),
                    width,
                }
            });
        };
        let segments = assemble(
            &problem,
            &coeffs,
            &times,
            &req.start,
            &Aabb {
                lo: target.lo,
                hi: target.hi,
            },
            self.scenario.horizon,
            delta,
        )
        .map_err(Cause::SelfCheck)?;
        verify::segments_in(self.world, self.scenario, agent, &segments, delta / 8.0)
            .map_err(Cause::SelfCheck)?;
        timed::verify(&segments, &req.timed).map_err(Cause::SelfCheck)?;
        Ok((segments, coeffs.iterations))
    }
}

fn settings_degree(s: &Settings) -> usize {
    s.degree.max(3)
}

/// Widths `max, …, min`, geometrically spaced.
pub(super) fn width_levels(min: f64, max: f64, levels: usize) -> Vec<f64> {
    if levels <= 1 || max <= min * (1.0 + 1e-9) {
        return vec![min];
    }
    let r = (min / max).powf(1.0 / (levels - 1) as f64);
    let mut out: Vec<f64> = (0..levels - 1).map(|i| max * r.powi(i as i32)).collect();
    out.push(min);
    out
}

/// Segment times from `t0` at speed `v`: box `k` gets its max-norm path
/// length over `v` plus `turn` (time to turn in), and the first and last
/// boxes two more `turn`s (to start and stop).
pub(super) fn allocate_at(max_lengths: &[f64], t0: f64, v: f64, turn: f64) -> Vec<f64> {
    let n = max_lengths.len();
    let mut times = vec![t0];
    let mut acc = t0;
    for (k, l) in max_lengths.iter().enumerate() {
        let ends = usize::from(k == 0) + usize::from(k + 1 == n);
        acc += l / v + turn * (1.0 + 2.0 * ends as f64);
        times.push(acc);
    }
    times
}

/// Segment times from `t0` to exactly `t1`, in proportion to the path length
/// per box plus a pad (so a box that carries little path still gets time to
/// turn in).
pub(super) fn allocate(lengths: &[f64], t0: f64, t1: f64, pad_len: f64) -> Vec<f64> {
    let total: f64 = lengths.iter().sum();
    let pad = pad_len.max(0.05 * total).max(1e-9);
    let weights: Vec<f64> = lengths.iter().map(|l| l + pad).collect();
    let wsum: f64 = weights.iter().sum();
    let mut times = vec![t0];
    let mut acc = 0.0;
    for w in &weights[..weights.len() - 1] {
        acc += w;
        times.push(t0 + (t1 - t0) * acc / wsum);
    }
    times.push(t1);
    times
}

/// Turns the QP solution into segments that are safe by a margin: clamp
/// into the boxes shrunk by `δ/2`, copy shared end points, pin an exact
/// start box, append the stay segment.
fn assemble(
    p: &qp::Problem,
    sol: &qp::Coefficients,
    times: &[f64],
    start: &StartSpec,
    target: &Aabb,
    horizon: f64,
    delta: f64,
) -> Result<Vec<Segment>, String> {
    let segs = p.boxes.len();
    let n = p.degree;
    let d = p.dim;
    // p.boxes are shrunk by δ; the clamp boxes by δ/2.
    let relax = |c: &Cell| c.shrink(-0.5 * delta);
    let tgt = Cell {
        lo: target.lo.clone(),
        hi: target.hi.clone(),
    }
    .shrink(0.5 * delta);
    let mut lower = vec![vec![vec![0.0; n + 1]; d]; segs];
    let mut upper = lower.clone();
    let exact = match start {
        StartSpec::Exactly(b) => Some(Cell {
            lo: b.lo.clone(),
            hi: b.hi.clone(),
        }),
        StartSpec::Within(_) => None,
    };
    for s in 0..segs {
        let b = match (&exact, s) {
            (Some(e), 0) => relax(&p.boxes[0]).hull(e),
            _ => relax(&p.boxes[s]),
        };
        for k in 0..d {
            for j in 0..=n {
                let (c, h) = (sol.c[s][k][j], sol.h[s][k][j]);
                let mut lo = (c - h).max(b.lo[k]);
                let mut hi = (c + h).min(b.hi[k]);
                if s == 0 && j == 0 {
                    if let StartSpec::Within(st) = start {
                        lo = lo.max(st.lo[k] + 0.5 * delta);
                        hi = hi.min(st.hi[k] - 0.5 * delta);
                    }
                }
                if s == segs - 1 && j == n {
                    lo = lo.max(tgt.lo[k]);
                    hi = hi.min(tgt.hi[k]);
                }
                for (ps, pj, cell) in &p.pinned {
                    if (*ps, *pj) == (s, j) {
                        lo = lo.max(cell.lo[k] - 0.5 * delta);
                        hi = hi.min(cell.hi[k] + 0.5 * delta);
                    }
                }
                lower[s][k][j] = lo;
                upper[s][k][j] = hi;
            }
        }
    }
    for s in 1..segs {
        for k in 0..d {
            lower[s][k][0] = lower[s - 1][k][n];
            upper[s][k][0] = upper[s - 1][k][n];
        }
    }
    if let StartSpec::Exactly(b) = start {
        // The start, and the points the rest condition ties to it, are B
        // exactly (so the join with the frozen segment is exact and C¹).
        let tied = match (p.rest_at_start, n >= 5) {
            (false, _) => 0,
            (true, true) => 2,
            (true, false) => 1,
        };
        for k in 0..d {
            for j in 0..=tied {
                lower[0][k][j] = b.lo[k];
                upper[0][k][j] = b.hi[k];
            }
        }
    }
    let mut out = Vec::with_capacity(segs + 1);
    for s in 0..segs {
        out.push(
            Segment::new(times[s], times[s + 1], lower[s].clone(), upper[s].clone())
                .map_err(|e| e.to_string())?,
        );
    }
    let t_p = times[segs];
    if horizon > t_p {
        let lo: Vec<Vec<f64>> = (0..d).map(|k| vec![lower[segs - 1][k][n]]).collect();
        let hi: Vec<Vec<f64>> = (0..d).map(|k| vec![upper[segs - 1][k][n]]).collect();
        out.push(Segment::new(t_p, horizon, lo, hi).map_err(|e| e.to_string())?);
    }
    Ok(out)
}

/// The figures of a finished tube (timings and search figures left zero).
pub(super) fn measure(segments: &[Segment], speed_limit: Option<f64>) -> Report {
    let mut wall_speed: f64 = 0.0;
    let mut min_width = f64::INFINITY;
    for s in segments {
        let len = s.t1() - s.t0();
        for k in 0..s.dim() {
            let (l, u) = (s.lower_coeffs(k), s.upper_coeffs(k));
            for c in [l, u] {
                for dc in crate::poly::derivative_f64(c) {
                    wall_speed = wall_speed.max(dc.abs() / len);
                }
            }
            for (a, b) in l.iter().zip(u) {
                min_width = min_width.min(b - a);
            }
        }
    }
    let slope = |c: &[f64], len: f64, end: bool| -> f64 {
        let n = c.len() - 1;
        match (n, end) {
            (0, _) => 0.0,
            (_, true) => n as f64 * (c[n] - c[n - 1]) / len,
            (_, false) => n as f64 * (c[1] - c[0]) / len,
        }
    };
    let mut c1_gap: f64 = 0.0;
    for w in segments.windows(2) {
        let (la, lb) = (w[0].t1() - w[0].t0(), w[1].t1() - w[1].t0());
        for k in 0..w[0].dim() {
            for (a, b) in [
                (w[0].lower_coeffs(k), w[1].lower_coeffs(k)),
                (w[0].upper_coeffs(k), w[1].upper_coeffs(k)),
            ] {
                c1_gap = c1_gap.max((slope(a, la, true) - slope(b, lb, false)).abs());
            }
        }
    }
    Report {
        segments: segments.len(),
        boxes: 0,
        c1_gap,
        wall_speed,
        speed_limit,
        min_width,
        path_width: 0.0,
        path_length: 0.0,
        qp_iterations: 0,
        search_time: Duration::ZERO,
        qp_time: Duration::ZERO,
        elapsed: Duration::ZERO,
    }
}

/// Splits every interval of `times` into `parts` equal pieces, keeping the
/// original break points exactly.
fn subdivide(times: &[f64], parts: usize) -> Vec<f64> {
    let mut out = vec![times[0]];
    for w in times.windows(2) {
        for i in 1..parts {
            out.push(w[0] + (w[1] - w[0]) * i as f64 / parts as f64);
        }
        out.push(w[1]);
    }
    out
}
