//! The figures of the report, as SVG text made with `plotters`' SVG backend.
//!
//! Plotters is built without its font features: text becomes SVG `<text>`
//! elements that the browser lays out, so no system font library is needed
//! at build time. Every figure is sampled (a bounded number of boxes and
//! curve points), so a report for hundreds of agents stays small.

use std::collections::HashMap;

use plotters::prelude::*;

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
    let plot_w = 620.0;
    let plot_h = (plot_w * (y1 - y0) / (x1 - x0)).clamp(220.0, 760.0);
    let size = (plot_w as u32 + 80, plot_h as u32 + 70);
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
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(44)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .x_desc(axis_name(a))
            .y_desc(axis_name(b))
            .draw()
            .map_err(pe)?;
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
            if scenario.obstacles.len() <= 40 && view.shows((c[a], c[b])) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        o.name.clone(),
                        (c[a], c[b]),
                        ("sans-serif", 11).into_font().color(&BLACK),
                    )))
                    .map_err(pe)?;
            }
        }
        let labels = plan.tubes.len() <= 24;
        for (i, tube) in plan.tubes.iter().enumerate() {
            let col = colour(i);
            let agent = scenario.agent(tube.agent());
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
                    if labels {
                        chart
                            .draw_series(std::iter::once(Text::new(
                                tube.agent().to_string(),
                                r[0],
                                ("sans-serif", 11).into_font().color(&col),
                            )))
                            .map_err(pe)?;
                    }
                }
                continue;
            }
            let n = samples.max(2);
            let boxes = (0..n).map(|j| {
                let t = until * j as f64 / (n - 1) as f64;
                let (lo, hi) = tube.eval(t);
                Rectangle::new([(lo[a], lo[b]), (hi[a], hi[b])], col.mix(0.13).filled())
            });
            chart.draw_series(boxes).map_err(pe)?;
            if let Some(g) = agent {
                chart
                    .draw_series([
                        Rectangle::new(rect(&g.start.lo, &g.start.hi), col.mix(0.35).filled()),
                        Rectangle::new(rect(&g.start.lo, &g.start.hi), col.stroke_width(1)),
                        Rectangle::new(rect(&g.target.lo, &g.target.hi), col.stroke_width(2)),
                    ])
                    .map_err(pe)?;
                if labels {
                    let c = g.start.center();
                    let t = g.target.center();
                    chart
                        .draw_series([
                            Text::new(
                                format!("S {}", g.name),
                                (c[a], c[b]),
                                ("sans-serif", 10).into_font().color(&col),
                            ),
                            Text::new(
                                format!("T {}", g.name),
                                (t[a], t[b]),
                                ("sans-serif", 10).into_font().color(&col),
                            ),
                        ])
                        .map_err(pe)?;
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
                    if labels {
                        chart
                            .draw_series(std::iter::once(Text::new(
                                format!("freeze t_f={}", short(tf)),
                                (hi[a], hi[b]),
                                ("sans-serif", 10).into_font().color(&BLACK),
                            )))
                            .map_err(pe)?;
                    }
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
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{} @ t={}", bx.of, short(*t)),
                    r[1],
                    ("sans-serif", 11).into_font().color(&RED),
                )))
                .map_err(pe)?;
        }
        root.present().map_err(pe)?;
    }
    Ok(buf)
}

/// `x` with at most 4 significant decimals, for labels.
pub(crate) fn short(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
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
    let size = (760u32, panel_h * d as u32 + 30);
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
            let mut chart = ChartBuilder::on(area)
                .margin(6)
                .x_label_area_size(if k + 1 == d { 28 } else { 18 })
                .y_label_area_size(52)
                .build_cartesian_2d(w0..w1, y0..y1)
                .map_err(pe)?;
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_desc(if k + 1 == d { "t [s]" } else { "" })
                .y_desc(axis_name(k))
                .draw()
                .map_err(pe)?;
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
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.0, s.1[k])),
                    col.stroke_width(2),
                ))
                .map_err(pe)?
                .label("γ_L")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2))
                });
            let dark = RGBColor(col.0 / 2, col.1 / 2, col.2 / 2);
            chart
                .draw_series(LineSeries::new(
                    samples.iter().map(|s| (s.0, s.2[k])),
                    dark.stroke_width(2),
                ))
                .map_err(pe)?
                .label("γ_U")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], dark.stroke_width(2))
                });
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

    #[test]
    fn short_numbers() {
        assert_eq!(short(12.5), "12.5");
        assert_eq!(short(3.0), "3");
        assert_eq!(short(-0.00001), "0");
    }
}
