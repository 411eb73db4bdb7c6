//! The fleet charts of the report, as SVG text (plotters' SVG backend, as in
//! [`super::plot`]): the closest approach over time
//! ([`super::closest::Approach`]) and each agent's arrival against its
//! lower bound ([`crate::quality::Quality`]). Both stay the same size
//! whatever the team: one line per chart plus at most five named pairs, one
//! dot per agent.

use plotters::prelude::*;

use super::closest::Approach;
use super::format::sig;
use super::plot::colour;
use crate::quality::Quality;

fn pe<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A chart of `x` by `y` on `root` with its caption and axis names, the
/// mesh drawn (tick labels by the report's number formatter).
type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn frame<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_desc, y_desc): (&str, &str),
    labels: usize,
) -> Result<Chart<'a, 'b>, String> {
    root.fill(&WHITE).map_err(pe)?;
    let mut chart = ChartBuilder::on(root)
        .caption(caption, ("sans-serif", 15))
        .margin_left(12)
        .margin_right(28)
        .margin_top(8)
        .margin_bottom(8)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .light_line_style(WHITE)
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(labels)
        .y_labels(6)
        .x_label_formatter(&|v| sig(*v))
        .y_label_formatter(&|v| sig(*v))
        .draw()
        .map_err(pe)?;
    Ok(chart)
}

/// The legend, in the given corner.
fn legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .position(position)
        .draw()
        .map_err(pe)
}

/// `[lo, hi]` padded by 6 % (widened if empty).
fn pad(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) || lo > hi {
        return (0.0, 1.0);
    }
    let w = if hi > lo { hi - lo } else { lo.abs().max(1.0) };
    (lo - 0.06 * w, hi + 0.06 * w)
}

/// The closest approach over time: per slab the fleet's smallest margin
/// (black steps) and the margins of the tightest pairs (coloured), against
/// the required clearance (margin 0, red).
pub(crate) fn approach_svg(a: &Approach) -> Result<String, String> {
    let h = *a.times.last().unwrap_or(&1.0);
    let finite = |v: &f64| v.is_finite();
    let values = a.fleet.iter().chain(a.series.iter().flatten());
    let lo = values.clone().copied().filter(finite).fold(0.0, f64::min);
    let hi = values.copied().filter(finite).fold(0.0, f64::max);
    let (y0, y1) = pad(lo, hi);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (760, 360)).into_drawing_area();
        let mut chart = frame(
            &root,
            "closest approach: margin over the required clearance (lower bound)",
            (0.0..h, y0..y1),
            ("t [s]", "margin [m]"),
            8,
        )?;
        let steps = |v: &[f64]| -> Vec<(f64, f64)> {
            v.iter()
                .enumerate()
                .filter(|(_, m)| m.is_finite())
                .flat_map(|(s, &m)| [(a.times[s], m), (a.times[s + 1], m)])
                .collect()
        };
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (h, 0.0)], RED.stroke_width(1)))
            .map_err(pe)?
            .label("required clearance")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(1)));
        for (k, (series, pair)) in a.series.iter().zip(&a.tightest).enumerate() {
            let col = colour(k * 3 + 1);
            chart
                .draw_series(LineSeries::new(steps(series), col.mix(0.8).stroke_width(1)))
                .map_err(pe)?
                .label(format!("{} – {}", pair.a, pair.b))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], col.stroke_width(2))
                });
        }
        chart
            .draw_series(LineSeries::new(steps(&a.fleet), BLACK.stroke_width(2)))
            .map_err(pe)?
            .label("fleet minimum")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        root.present().map_err(pe)?;
    }
    Ok(buf)
}

/// Each agent's arrival (upper bound) against its lower bound: one dot per
/// agent, the line `arrival = lower bound` (no plan can beat it) and the
/// agents' common deadline range.
pub(crate) fn arrival_svg(q: &Quality) -> Result<String, String> {
    let pts: Vec<(f64, f64)> = q
        .agents
        .iter()
        .filter_map(|a| Some((a.lower_bound?, a.arrival?)))
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let top = pts
        .iter()
        .map(|p| p.0.max(p.1))
        .fold(0.0, f64::max)
        .max(1e-9);
    let (_, m) = pad(0.0, top);
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (520, 440)).into_drawing_area();
        let mut chart = frame(
            &root,
            "arrival against its lower bound, per agent",
            (0.0..m, 0.0..m),
            ("lower bound [s]", "arrival [s]"),
            6,
        )?;
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(LineSeries::new([(0.0, 0.0), (m, m)], grey.stroke_width(1)))
            .map_err(pe)?
            .label("arrival = lower bound")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], grey.stroke_width(1))
            });
        let blue = RGBColor(31, 78, 153);
        let r = if pts.len() > 100 { 2 } else { 3 };
        chart
            .draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, r, blue.mix(0.6).filled())),
            )
            .map_err(pe)?
            .label("agent")
            .legend(move |(x, y)| Circle::new((x + 8, y), 3, blue.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(pe)?;
    }
    Ok(buf)
}
