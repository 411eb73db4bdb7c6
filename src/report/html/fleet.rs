//! The fleet sections: the arena, the closest approach, arrival times and
//! the tubes over time.

use std::fmt::Write as _;

use super::markup::{esc, figure, nothing_shown, open_section};
use crate::report::figures::Figures;
use crate::report::format::sig as short;
use crate::report::limits::MAX_TABLE_ROWS;
use crate::report::plot::colour_hex;
use crate::report::view::CertView;

pub(crate) fn arena(o: &mut String, view: &CertView, figs: &Figures) {
    o.push_str("<section id=\"arena\">\n<h2>Arena</h2>\n");
    o.push_str("<p>Obstacles in grey, start sets filled, target sets outlined, each tube as boxes swept at sampled times in its agent's colour with the trail of its centre (large teams: the trail only); frozen boxes <i>R(t_f)</i> of negotiation outlined in black; boxes of refuted obligations in red.</p>\n");
    for f in &figs.arena {
        figure(o, f);
    }
    if let Ok(p) = &view.plan {
        if p.tubes.len() <= 40 {
            o.push_str("<p>");
            for (i, t) in p.tubes.iter().enumerate() {
                let _ = write!(
                    o,
                    "<span class=\"swatch\" style=\"background:{}\"></span>{} &nbsp; ",
                    colour_hex(i),
                    esc(t.agent())
                );
            }
            o.push_str("</p>\n");
        }
    }
    for n in &figs.notes {
        let _ = writeln!(o, "<p class=\"note\">{}</p>", esc(n));
    }
    o.push_str("</section>\n");
}

/// The closest approach: the chart and the tightest pairs, with links to
/// their tube figures.
pub(crate) fn closest(o: &mut String, figs: &Figures) {
    open_section(o, "closest", "Closest approach");
    let Some((fig, a)) = &figs.approach else {
        return nothing_shown(o, "Not computed (fewer than two tubes).");
    };
    let _ = writeln!(
        o,
        "<p>Computed by this report from the embedded plan with the interval kernel (the witnesses record separating axes, not distances): over each of {} equal time slabs, each tube is enclosed in a box (Bernstein bounds restricted to the slab), and the margin of two agents is the distance between their boxes less both radii and the clearance, rounded down. It is a <b>lower bound</b> on the room the bodies keep beyond the required clearance for every instant of the slab; the pair obligations prove it is at least 0. The tightest pairs are refined by bisection; a value below 0 would mean \"not shown positive at this resolution\", never a collision.</p>",
        a.times.len() - 1
    );
    figure(o, fig);
    if !a.tightest.is_empty() {
        o.push_str("<h3>Tightest pairs</h3>\n<table><tr><th>#</th><th>pair</th><th>margin (lower bound)</th><th>when</th><th>close-ups</th></tr>");
        for (i, p) in a.tightest.iter().enumerate() {
            let link = |x: &str| {
                format!(
                    "<a href=\"#fig-tube-{}\">{}</a>",
                    esc(&crate::report::figures::slug(x)),
                    esc(x)
                )
            };
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{} – {}</td><td>{}</td><td>t ∈ [{}, {}] s</td><td>{}, {}</td></tr>",
                i + 1,
                esc(&p.a),
                esc(&p.b),
                esc(&crate::report::format::quantity(p.margin, "m")),
                short(p.when.0),
                short(p.when.1),
                link(&p.a),
                link(&p.b)
            );
        }
        o.push_str("</table>\n");
    }
    o.push_str("</section>\n");
}

/// Arrival times against their lower bounds ([`crate::quality`]).
pub(crate) fn arrivals(o: &mut String, figs: &Figures) {
    use crate::report::format::{opt, sig};
    open_section(o, "arrival", "Arrival times");
    let Some((fig, q)) = &figs.quality else {
        return nothing_shown(o, "Not computed (no readable plan).");
    };
    o.push_str("<p>Plan quality, not safety (computed by this report, <code>tubecert::quality</code>): an agent's <b>arrival</b> is an upper bound, proved with the interval kernel, of the first time after which its tube stays in its target; its <b>lower bound</b> is the max-norm distance between the centres of its start and target sets over the fastest wall speed its input bound allows (none without an input bound).</p>\n<table>");
    let ratio = |r: Option<f64>| r.map_or("—".to_string(), sig);
    let _ = write!(
        o,
        "<tr><th>sum of arrivals (SoA)</th><td>{}</td><th>sum of lower bounds</th><td>{}</td><th>SoA / lower bound</th><td>{}</td></tr>",
        opt(q.sum_of_arrivals, "s"),
        opt(q.lower_bound_sum, "s"),
        ratio(q.soa_over_lb)
    );
    let _ = write!(
        o,
        "<tr><th>makespan</th><td>{}</td><th>largest lower bound</th><td>{}</td><th>makespan / lower bound</th><td>{}</td></tr>",
        opt(q.makespan, "s"),
        opt(q.lower_bound_max, "s"),
        ratio(q.makespan_over_lb)
    );
    o.push_str("</table>\n");
    if let Some(f) = fig {
        figure(o, f);
    }
    // The agents furthest above their bound first.
    let mut rows: Vec<&crate::quality::AgentQuality> = q.agents.iter().collect();
    let excess = |a: &crate::quality::AgentQuality| match (a.arrival, a.lower_bound) {
        (Some(t), Some(l)) => t - l,
        (None, _) => f64::INFINITY,
        _ => f64::NEG_INFINITY,
    };
    rows.sort_by(|x, y| excess(y).total_cmp(&excess(x)));
    let table = |o: &mut String, rows: &[&crate::quality::AgentQuality]| {
        o.push_str("<table><tr><th>agent</th><th>arrival</th><th>lower bound</th><th>arrival − bound</th><th>deadline</th></tr>");
        for a in rows {
            let e = excess(a);
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(&a.agent),
                a.arrival
                    .map_or("not in its target at the horizon".into(), |t| {
                        crate::report::format::quantity(t, "s")
                    }),
                opt(a.lower_bound, "s"),
                if e.is_finite() {
                    crate::report::format::quantity(e, "s")
                } else {
                    "—".into()
                },
                crate::report::format::quantity(a.deadline, "s")
            );
        }
        o.push_str("</table>\n");
    };
    let first = rows.len().min(10);
    table(o, &rows[..first]);
    if rows.len() > first {
        let _ = write!(o, "<details><summary>all {} agents</summary>", rows.len());
        table(o, &rows[..rows.len().min(MAX_TABLE_ROWS)]);
        if rows.len() > MAX_TABLE_ROWS {
            let _ = write!(
                o,
                "<p class=\"note\">… and {} more agents.</p>",
                rows.len() - MAX_TABLE_ROWS
            );
        }
        o.push_str("</details>\n");
    }
    o.push_str("</section>\n");
}

pub(crate) fn tubes(o: &mut String, figs: &Figures) {
    o.push_str("<section id=\"tubes\">\n<h2>Tubes over time</h2>\n");
    o.push_str("<p>Per agent and dimension: γ_L and γ_U over time; collision intervals [t_lo, t_hi] shaded red, freeze windows [t_f, t_hi] shaded blue, the target set after the deadline green, counterexample instants as red lines.</p>\n");
    if figs.tubes.is_empty() {
        o.push_str("<p class=\"note\">No tube figures (see the notes under Arena).</p>\n");
    }
    for f in &figs.tubes {
        figure(o, f);
    }
    o.push_str("</section>\n");
}
