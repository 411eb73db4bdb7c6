//! The figures of the report, as SVG text made with `plotters`' SVG backend.
//!
//! Plotters is built without its font features: text becomes SVG `<text>`
//! elements that the browser lays out, so no system font library is needed
//! at build time. Every figure is sampled (a bounded number of boxes and
//! curve points), so a report for hundreds of agents stays small.

use std::collections::HashMap;

use plotters::prelude::*;

use super::format::sig as short;
use super::names::Agents;
use super::view::NamedBox;
use crate::plan::Plan;
use crate::scenario::{Agent, Scenario, Shape};
use crate::tube::Tube;

/// Points per γ curve in the tube figures.
const CURVE_POINTS: usize = 240;

/// Times marked on an agent's figures.
#[derive(Default, Clone, Debug)]
pub(crate) struct AgentMarks {
    /// Collision intervals `[t_lo, t_hi]` found by negotiation.
    pub collisions: Vec<(f64, f64)>,
    /// Freeze windows `[t_f, t_hi]` of the agent's own turns as hub.
    pub freezes: Vec<(f64, f64)>,
    /// Instants of counterexamples involving the agent.
    pub events: Vec<f64>,
}

/// A state trajectory (or single states) drawn over an agent's tube.
pub(crate) struct Overlay {
    /// `(t, x)` points; one point is drawn as a dot.
    pub points: Vec<(f64, Vec<f64>)>,
}

/// A close-up of the arena: the instant drawn and the ranges of the two
/// projected axes.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Zoom {
    /// The instant whose boxes are drawn.
    pub t: f64,
    /// Range of the first projected axis.
    pub x: (f64, f64),
    /// Range of the second.
    pub y: (f64, f64),
}

impl Zoom {
    /// The part of the rectangle `[p, q]` inside the view, if any.
    fn clip(&self, p: (f64, f64), q: (f64, f64)) -> Option<[(f64, f64); 2]> {
        let lo = (p.0.max(self.x.0), p.1.max(self.y.0));
        let hi = (q.0.min(self.x.1), q.1.min(self.y.1));
        (lo.0 <= hi.0 && lo.1 <= hi.1).then_some([lo, hi])
    }

    /// The point moved into the view.
    fn clamp(&self, p: (f64, f64)) -> (f64, f64) {
        (p.0.clamp(self.x.0, self.x.1), p.1.clamp(self.y.0, self.y.1))
    }

    /// Whether the point lies in the view.
    fn shows(&self, p: (f64, f64)) -> bool {
        self.clamp(p) == p
    }
}

fn pe<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The colour of the `i`-th agent: hues spread by the golden angle.
pub(crate) fn colour(i: usize) -> RGBColor {
    let h = (i as f64 * 0.618_033_988_75).fract() * 6.0;
    let (s, v) = (0.75, if i.is_multiple_of(2) { 0.80 } else { 0.62 });
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    let to = |u: f64| ((u + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(to(r), to(g), to(b))
}

/// `#rrggbb` of [`colour`].
pub(crate) fn colour_hex(i: usize) -> String {
    let RGBColor(r, g, b) = colour(i);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// `[lo, hi]` padded by 4 % (and widened if empty).
fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let w = hi - lo;
    let pad = if w > 0.0 {
        0.04 * w
    } else {
        0.5_f64.max(lo.abs() * 0.05)
    };
    (lo - pad, hi + pad)
}

/// The convex hull (monotone chain) of 2-D points, counter-clockwise.
fn hull_2d(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.retain(|p| p.0.is_finite() && p.1.is_finite());
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = h.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

const AXIS: [&str; 3] = ["x", "y", "z"];

fn axis_name(k: usize) -> String {
    AXIS.get(k)
        .map(|s| s.to_string())
        .unwrap_or_else(|| format!("x{k}"))
}

/// Centre points of each tube's trail in the arena figure.
const TRAIL_POINTS: usize = 64;

/// A text label of the arena figure, placed only where it fits.
struct Label {
    text: String,
    /// The point it names (data coordinates).
    at: (f64, f64),
    colour: RGBColor,
    /// Font size (px).
    size: u32,
    /// Placement order: 0 first (refuted boxes), then close-up names,
    /// start and target sets and freezes, obstacles.
    priority: u8,
}

impl Label {
    fn new(text: String, at: (f64, f64), colour: RGBColor, size: u32, priority: u8) -> Label {
        Label {
            text,
            at,
            colour,
            size,
            priority,
        }
    }

    /// Width and height in pixels, generously estimated for a sans-serif
    /// font (0.62 em a character, 1.25 em a line).
    fn extent(&self) -> (i32, i32) {
        let chars = self.text.chars().count() as f64;
        let em = self.size as f64;
        (
            (0.62 * em * chars).ceil() as i32 + 2,
            (1.25 * em).ceil() as i32,
        )
    }
}

/// The first free rectangle `(x0, y0, x1, y1)` for a label of size `(w, h)`
/// next to `anchor` (right, left, above, below, then diagonals), inside
/// `area` and clear of every placed rectangle by `gap` px; `None` if none
/// fits.
fn place(
    anchor: (i32, i32),
    (w, h): (i32, i32),
    area: (i32, i32, i32, i32),
    placed: &[(i32, i32, i32, i32)],
    gap: i32,
) -> Option<(i32, i32, i32, i32)> {
    let (x, y) = anchor;
    let candidates = [
        (x + 3, y - h / 2),
        (x - w - 3, y - h / 2),
        (x - w / 2, y - h - 3),
        (x - w / 2, y + 3),
        (x + 3, y + 3),
        (x + 3, y - h - 3),
        (x - w - 3, y + 3),
        (x - w - 3, y - h - 3),
    ];
    candidates.into_iter().find_map(|(x0, y0)| {
        let r = (x0, y0, x0 + w, y0 + h);
        let inside = r.0 >= area.0 && r.1 >= area.1 && r.2 <= area.2 && r.3 <= area.3;
        let clear = placed
            .iter()
            .all(|p| r.2 + gap <= p.0 || p.2 + gap <= r.0 || r.3 + gap <= p.1 || p.3 + gap <= r.1);
        (inside && clear).then_some(r)
    })
}

/// The arena projected on dimensions `(a, b)`: obstacles, start and target
/// sets, every tube swept as boxes at `samples` times up to its deadline,
/// the frozen boxes of negotiation, and the boxes of refuted obligations.
/// With a `zoom`, only its view is drawn, every tube as its box at the
/// zoom's instant (a close-up of a violation).
pub(crate) fn arena_svg(
    scenario: &Scenario,
    plan: &Plan,
    (a, b): (usize, usize),
    marks: &HashMap<String, AgentMarks>,
    refuted: &[(f64, NamedBox)],
    samples: usize,
    zoom: Option<&Zoom>,
) -> Result<String, String> {
    let ((x0, x1), (y0, y1)) = match zoom {
        Some(z) => (z.x, z.y),
        None => (
            padded(scenario.arena.lo[a], scenario.arena.hi[a]),
            padded(scenario.arena.lo[b], scenario.arena.hi[b]),
        ),
    };
    let view = zoom.cloned().unwrap_or(Zoom {
        t: f64::NAN,
        x: (x0, x1),
        y: (y0, y1),
    });
    let plot_w = if plan.tubes.len() > 24 && zoom.is_none() {
        900.0
    } else {
        620.0
    };
    let plot_h = (plot_w * (y1 - y0) / (x1 - x0)).clamp(220.0, 760.0);
    let size = (plot_w as u32 + 100, plot_h as u32 + 90);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let caption = match zoom {
            Some(z) => format!(
                "close-up at t = {}, {}-{} projection",
                short(z.t),
                axis_name(a),
                axis_name(b)
            ),
            None => format!("arena, {}-{} projection", axis_name(a), axis_name(b)),
        };
        let mut chart = ChartBuilder::on(&root)
            .caption(caption, ("sans-serif", 16))
            .margin_left(10)
            .margin_top(10)
            .margin_bottom(10)
            .margin_right(30)
            .x_label_area_size(42)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc(format!("{} [m]", axis_name(a)))
            .y_desc(format!("{} [m]", axis_name(b)))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| short(*v))
            .y_label_formatter(&|v| short(*v))
            .draw()
            .map_err(pe)?;
        let mut labels: Vec<Label> = Vec::new();
        // Rectangles are clipped to the view (plotters does not clip).
        let clip = |lo: &[f64], hi: &[f64]| view.clip((lo[a], lo[b]), (hi[a], hi[b]));
        let rect = |lo: &[f64], hi: &[f64]| [(lo[a], lo[b]), (hi[a], hi[b])];
        // The arena itself.
        chart
            .draw_series(
                clip(&scenario.arena.lo, &scenario.arena.hi)
                    .map(|r| Rectangle::new(r, BLACK.stroke_width(1))),
            )
            .map_err(pe)?;
        // Obstacles.
        let grey = RGBColor(110, 110, 110);
        for o in &scenario.obstacles {
            let style = grey.mix(0.55).filled();
            match &o.shape {
                Shape::Box(bx) => {
                    chart
                        .draw_series(clip(&bx.lo, &bx.hi).map(|r| Rectangle::new(r, style)))
                        .map_err(pe)?;
                }
                Shape::Ball { center, radius } => {
                    let pts: Vec<(f64, f64)> = (0..48)
                        .map(|j| {
                            let th = j as f64 * std::f64::consts::TAU / 48.0;
                            view.clamp((
                                center[a] + radius * th.cos(),
                                center[b] + radius * th.sin(),
                            ))
                        })
                        .collect();
                    chart
                        .draw_series(std::iter::once(Polygon::new(pts, style)))
                        .map_err(pe)?;
                }
                Shape::Convex { points } => {
                    let h = hull_2d(points.iter().map(|p| view.clamp((p[a], p[b]))).collect());
                    if h.len() >= 3 {
                        chart
                            .draw_series(std::iter::once(Polygon::new(h, style)))
                            .map_err(pe)?;
                    } else if h.len() == 2 {
                        chart
                            .draw_series(std::iter::once(PathElement::new(h, grey.stroke_width(2))))
                            .map_err(pe)?;
                    }
                }
            }
            let c = o.shape.bounding_box().center();
            if view.shows((c[a], c[b])) {
                labels.push(Label::new(o.name.clone(), (c[a], c[b]), BLACK, 11, 3));
            }
        }
        // Small teams: every tube as swept boxes; large ones: a faint trail
        // of the centre, so that each agent can still be followed.
        let boxes_drawn = plan.tubes.len() <= 24;
        let agents = Agents::of(scenario);
        for (i, tube) in plan.tubes.iter().enumerate() {
            let col = colour(i);
            let agent = agents.get(tube.agent());
            let until = agent
                .map(|g| g.deadline)
                .unwrap_or(plan.horizon)
                .min(plan.horizon);
            if let Some(z) = zoom {
                // The close-up: the box at the instant, outlined and named.
                let (lo, hi) = tube.eval(z.t.clamp(0.0, plan.horizon));
                if let Some(r) = clip(&lo, &hi) {
                    chart
                        .draw_series([
                            Rectangle::new(r, col.mix(0.25).filled()),
                            Rectangle::new(r, col.stroke_width(2)),
                        ])
                        .map_err(pe)?;
                    labels.push(Label::new(tube.agent().to_string(), r[0], col, 11, 1));
                }
                continue;
            }
            let n = samples.max(2);
            if boxes_drawn {
                let boxes = (0..n).map(|j| {
                    let t = until * j as f64 / (n - 1) as f64;
                    let (lo, hi) = tube.eval(t);
                    Rectangle::new([(lo[a], lo[b]), (hi[a], hi[b])], col.mix(0.13).filled())
                });
                chart.draw_series(boxes).map_err(pe)?;
            }
            let trail: Vec<(f64, f64)> = (0..TRAIL_POINTS)
                .map(|j| {
                    let t = until * j as f64 / (TRAIL_POINTS - 1) as f64;
                    let (lo, hi) = tube.eval(t);
                    (0.5 * (lo[a] + hi[a]), 0.5 * (lo[b] + hi[b]))
                })
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            let trail_style = if boxes_drawn {
                col.mix(0.7).stroke_width(1)
            } else {
                col.mix(0.45).stroke_width(1)
            };
            chart
                .draw_series(std::iter::once(PathElement::new(trail, trail_style)))
                .map_err(pe)?;
            if let Some(g) = agent {
                chart
                    .draw_series([
                        Rectangle::new(rect(&g.start.lo, &g.start.hi), col.mix(0.35).filled()),
                        Rectangle::new(rect(&g.start.lo, &g.start.hi), col.stroke_width(1)),
                        Rectangle::new(rect(&g.target.lo, &g.target.hi), col.stroke_width(2)),
                    ])
                    .map_err(pe)?;
                let c = g.start.center();
                let t = g.target.center();
                if boxes_drawn {
                    labels.push(Label::new(
                        format!("S {}", g.name),
                        (c[a], c[b]),
                        col,
                        10,
                        2,
                    ));
                    labels.push(Label::new(
                        format!("T {}", g.name),
                        (t[a], t[b]),
                        col,
                        10,
                        2,
                    ));
                } else {
                    // A large team: each agent named once, at its start.
                    labels.push(Label::new(g.name.clone(), (c[a], c[b]), col, 10, 2));
                }
            }
            // Frozen boxes R(t_f) of the agent's turns as hub.
            if let Some(m) = marks.get(tube.agent()) {
                for &(tf, _) in &m.freezes {
                    let (lo, hi) = tube.eval(tf);
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            rect(&lo, &hi),
                            BLACK.stroke_width(2),
                        )))
                        .map_err(pe)?;
                    labels.push(Label::new(
                        format!("freeze t_f = {}", short(tf)),
                        (hi[a], hi[b]),
                        BLACK,
                        10,
                        2,
                    ));
                }
            }
        }
        // Boxes of refuted obligations, in red on top.
        for (t, bx) in refuted {
            if bx.lo.len() <= a.max(b) || bx.hi.len() <= a.max(b) {
                continue;
            }
            let Some(r) = clip(&bx.lo, &bx.hi) else {
                continue;
            };
            chart
                .draw_series([
                    Rectangle::new(r, RED.mix(0.25).filled()),
                    Rectangle::new(r, RED.stroke_width(2)),
                ])
                .map_err(pe)?;
            labels.push(Label::new(
                format!("{} @ t = {}", bx.of, short(*t)),
                r[1],
                RED,
                11,
                0,
            ));
        }
        // Labels where they fit: most important first, each at the first
        // free spot around its anchor inside the plotting area.
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let area = (xr.start, yr.start, xr.end, yr.end);
        let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
        labels.sort_by_key(|l| l.priority);
        let total = labels.len();
        let mut shown = 0;
        for l in &labels {
            let anchor = chart.backend_coord(&l.at);
            let gap = if boxes_drawn { 2 } else { 5 };
            if let Some(r) = place(anchor, l.extent(), area, &placed, gap) {
                root.draw(&Text::new(
                    l.text.clone(),
                    (r.0, r.1),
                    ("sans-serif", l.size).into_font().color(&l.colour),
                ))
                .map_err(pe)?;
                placed.push(r);
                shown += 1;
            }
        }
        if shown < total {
            root.draw(&Text::new(
                format!("labels shown where they fit: {shown} of {total}"),
                (area.0, area.3 + 24),
                ("sans-serif", 10).into_font().color(&RGBColor(90, 90, 90)),
            ))
            .map_err(pe)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(buf)
}

/// γ_L and γ_U of one tube over `[0, H]`, one panel per dimension, with the
/// collision intervals (red) and freeze windows (blue) shaded, the target
/// interval (green) after the deadline, counterexample instants as red
/// lines, and an optional state trajectory. With a `window` `[t0, t1]`
/// only that time range is drawn, and the value axes fit what is in it (a
/// close-up of a violation).
pub(crate) fn tube_svg(
    tube: &Tube,
    agent: Option<&Agent>,
    col: RGBColor,
    marks: &AgentMarks,
    overlay: Option<&Overlay>,
    window: Option<(f64, f64)>,
) -> Result<String, String> {
    let d = tube.dim();
    let h = tube.horizon();
    let (w0, w1) = window
        .filter(|(t0, t1)| t0.is_finite() && t1.is_finite() && t0 < t1)
        .map_or((0.0, h), |(t0, t1)| (t0.max(0.0), t1.min(h)));
    let (w0, w1) = if w0 < w1 { (w0, w1) } else { (0.0, h) };
    let zoomed = (w0, w1) != (0.0, h);
    let inside = |t: f64| t.is_finite() && (w0..=w1).contains(&t);
    let panel_h = 170u32;
    let size = (760u32, panel_h * d as u32 + 50);
    // Sample times: uniform plus every breakpoint, so kinks are drawn.
    let mut times: Vec<f64> = (0..CURVE_POINTS)
        .map(|j| w0 + (w1 - w0) * j as f64 / (CURVE_POINTS - 1) as f64)
        .collect();
    times.extend(tube.breakpoints());
    for m in marks.freezes.iter().chain(&marks.collisions) {
        times.extend([m.0, m.1]);
    }
    times.retain(|&t| inside(t));
    times.sort_by(f64::total_cmp);
    times.dedup();
    let samples: Vec<(f64, Vec<f64>, Vec<f64>)> = times
        .iter()
        .map(|&t| {
            let (lo, hi) = tube.eval(t);
            (t, lo, hi)
        })
        .collect();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(pe)?;
        let (title, body) = root.split_vertically(26);
        title
            .draw(&Text::new(
                if zoomed {
                    format!(
                        "tube of {} (γ_L, γ_U), close-up on t ∈ [{}, {}]",
                        tube.agent(),
                        short(w0),
                        short(w1)
                    )
                } else {
                    format!("tube of {} (γ_L, γ_U over time)", tube.agent())
                },
                (10, 6),
                ("sans-serif", 15).into_font(),
            ))
            .map_err(pe)?;
        let panels = body.split_evenly((d, 1));
        for (k, area) in panels.iter().enumerate() {
            let mut lo = samples.iter().map(|s| s.1[k]).fold(f64::INFINITY, f64::min);
            let mut hi = samples
                .iter()
                .map(|s| s.2[k])
                .fold(f64::NEG_INFINITY, f64::max);
            if let Some(g) = agent.filter(|_| !zoomed) {
                lo = lo.min(g.target.lo[k]).min(g.start.lo[k]);
                hi = hi.max(g.target.hi[k]).max(g.start.hi[k]);
            }
            if let Some(o) = overlay {
                for (_, x) in o.points.iter().filter(|(t, _)| inside(*t)) {
                    if let Some(v) = x.get(k).filter(|v| v.is_finite()) {
                        lo = lo.min(*v);
                        hi = hi.max(*v);
                    }
                }
            }
            let (y0, y1) = padded(lo, hi);
            let last = k + 1 == d;
            let mut chart = ChartBuilder::on(area)
                .margin_left(6)
                .margin_top(6)
                .margin_bottom(4)
                .margin_right(26)
                .x_label_area_size(if last { 40 } else { 22 })
                .y_label_area_size(60)
                .build_cartesian_2d(w0..w1, y0..y1)
                .map_err(pe)?;
            let mut mesh = chart.configure_mesh();
            mesh.light_line_style(WHITE)
                .y_desc(format!("{} [m]", axis_name(k)))
                .x_labels(8)
                .y_labels(5)
                .x_label_formatter(&|v| short(*v))
                .y_label_formatter(&|v| short(*v));
            if last {
                mesh.x_desc("t [s]");
            }
            mesh.draw().map_err(pe)?;
            let band = |(t0, t1): (f64, f64), c: RGBColor| {
                Rectangle::new([(t0.max(w0), y0), (t1.min(w1), y1)], c.mix(0.16).filled())
            };
            let shown = |&&(t0, t1): &&(f64, f64)| t0 <= w1 && t1 >= w0;
            chart
                .draw_series(marks.collisions.iter().filter(shown).map(|&w| band(w, RED)))
                .map_err(pe)?;
            chart
                .draw_series(marks.freezes.iter().filter(shown).map(|&w| band(w, BLUE)))
                .map_err(pe)?;
            if let Some(g) = agent.filter(|g| g.deadline.min(h) < w1) {
                let green = RGBColor(0, 150, 60);
                let (lo_k, hi_k) = (g.target.lo[k].clamp(y0, y1), g.target.hi[k].clamp(y0, y1));
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(g.deadline.min(h).max(w0), lo_k), (w1, hi_k)],
                        green.mix(0.15).filled(),
                    )))
                    .map_err(pe)?;
            }
            // The lower bound in the agent's colour, the upper one darker.
            let dark = RGBColor(col.0 / 2, col.1 / 2, col.2 / 2);
            for (label, colour, upper) in [("γ_L", col, false), ("γ_U", dark, true)] {
                let bound = |s: &(f64, Vec<f64>, Vec<f64>)| if upper { s.2[k] } else { s.1[k] };
                chart
                    .draw_series(LineSeries::new(
                        samples.iter().map(|s| (s.0, bound(s))),
                        colour.stroke_width(2),
                    ))
                    .map_err(pe)?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                    });
            }
            for &t in marks.events.iter().filter(|&&t| inside(t)) {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(t, y0), (t, y1)],
                        RED.stroke_width(2),
                    )))
                    .map_err(pe)?;
            }
            if let Some(o) = overlay {
                let pts: Vec<(f64, f64)> = o
                    .points
                    .iter()
                    .filter(|(t, _)| inside(*t))
                    .filter_map(|(t, x)| x.get(k).map(|v| (*t, *v)))
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                if pts.len() > 1 {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), BLACK.stroke_width(1)))
                        .map_err(pe)?
                        .label("state")
                        .legend(|(x, y)| {
                            PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(1))
                        });
                }
                chart
                    .draw_series(
                        pts.iter()
                            .take(400)
                            .map(|&p| Circle::new(p, 3, BLACK.filled())),
                    )
                    .map_err(pe)?;
            }
            if k == 0 {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(pe)?;
            }
        }
        root.present().map_err(pe)?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_an_inner_point() {
        let h = hull_2d(vec![
            (0.0, 0.0),
            (1.0, 0.0),
            (1.0, 1.0),
            (0.0, 1.0),
            (0.5, 0.5),
        ]);
        assert_eq!(h.len(), 4);
        assert!(!h.contains(&(0.5, 0.5)));
    }

    #[test]
    fn colours_differ_for_neighbours() {
        assert_ne!(colour_hex(0), colour_hex(1));
        assert_ne!(colour_hex(1), colour_hex(2));
        assert_eq!(colour_hex(3).len(), 7);
    }
}
