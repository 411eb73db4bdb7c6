//! The record sections: the counterexample banner, negotiation,
//! obligations, side conditions and falsification.

use std::fmt::Write as _;

use serde_json::Value;

use super::markup::{esc, figure, fmt_vec, nothing_shown, open_section, verdict_class};
use super::tables::{object_table, object_table_with, value_html, SUMMARY_COLUMNS};
use crate::report::figures::Figures;
use crate::report::format::{num, or_dash};
use crate::report::limits::MAX_TABLE_ROWS;
use crate::report::view::{
    CertView, ObView, RepairView, UploadedView, MAX_KINDS, MAX_QUIET_ROUNDS, MAX_UPLOADED_LISTED,
};

pub(crate) fn cex_cell(ob: &ObView) -> String {
    if let Some(c) = ob.counterexample() {
        let mut o = format!("t = {}", num(c.time));
        for b in &c.boxes {
            let _ = write!(
                o,
                "<br>{}: {} – {}",
                esc(&b.of),
                fmt_vec(&b.lo),
                fmt_vec(&b.hi)
            );
        }
        if let Some(r) = &c.reason {
            let _ = write!(o, "<br><i>{}</i>", esc(r));
        }
        o
    } else if ob.verdict == "certified" {
        String::new()
    } else {
        value_html(&ob.detail(), 1)
    }
}

/// The first [`MAX_TABLE_ROWS`] of `rows`, of `total` in all.
pub(crate) fn obligation_rows(o: &mut String, rows: &[ObView], total: usize) {
    o.push_str("<table><tr><th>id</th><th>kind</th><th>agents</th><th>verdict</th><th>witness</th><th>counterexample / detail</th></tr>");
    for ob in rows.iter().take(MAX_TABLE_ROWS) {
        let wit = match (ob.witness_by(), ob.witness_size()) {
            (Some(b), Some(n)) => format!("{} ({n})", esc(&b)),
            (None, Some(n)) => n.to_string(),
            (Some(b), None) => esc(&b),
            (None, None) => "—".into(),
        };
        let _ = write!(
            o,
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td><td>{}</td></tr>",
            esc(&ob.id),
            esc(&ob.kind),
            esc(&ob.agents.join(", ")),
            verdict_class(&ob.verdict),
            esc(&ob.verdict),
            wit,
            cex_cell(ob)
        );
    }
    o.push_str("</table>");
    if total > MAX_TABLE_ROWS {
        let _ = write!(
            o,
            "<p class=\"note\">… and {} more rows not listed.</p>",
            total - MAX_TABLE_ROWS
        );
    }
}

pub(crate) fn banner(o: &mut String, view: &CertView) {
    let refuted = &view.obligations.refuted;
    let refuted_total = view.count("refuted");
    let falsified = view
        .falsification
        .as_ref()
        .map(|f| {
            f.counterexamples_total
                + usize::from(f.counterexamples_total == 0 && f.failed.unwrap_or(0) > 0)
        })
        .unwrap_or(0);
    if refuted_total == 0 && falsified == 0 {
        return;
    }
    o.push_str("<div class=\"banner\" id=\"counterexample\">\n<h2>Counterexample</h2>\n");
    for ob in refuted.iter().take(5) {
        let c = ob.counterexample();
        let _ = write!(
            o,
            "<p><b>Obligation <code>{}</code> is refuted</b> at t = <b>{}</b> s.</p>",
            esc(&ob.id),
            num(c.as_ref().and_then(|c| c.time))
        );
        if let Some(c) = c {
            if let Some(r) = &c.reason {
                let _ = write!(o, "<p>{}</p>", esc(r));
            }
            if !c.boxes.is_empty() {
                o.push_str("<table><tr><th>box of</th><th>lo</th><th>hi</th></tr>");
                for b in &c.boxes {
                    let _ = write!(
                        o,
                        "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                        esc(&b.of),
                        fmt_vec(&b.lo),
                        fmt_vec(&b.hi)
                    );
                }
                o.push_str("</table>");
            }
        }
    }
    if refuted_total > 5 {
        let _ = write!(o, "<p>… and {} more refuted obligations (see <a href=\"#obligations\">Obligations</a>).</p>", refuted_total - 5);
    }
    if let Some(f) = &view.falsification {
        for c in f.counterexamples.iter().take(3) {
            let _ = write!(
                o,
                "<p><b>Falsified: agent {}</b> left its tube at t = <b>{}</b> s (margin {}).",
                esc(c.agent.as_deref().unwrap_or("?")),
                num(c.time),
                num(c.margin)
            );
            if let Some(x) = &c.state {
                let _ = write!(o, " State there: {}.", fmt_vec(x));
            }
            if let Some(x) = &c.initial_state {
                let _ = write!(o, " Initial state: {}.", fmt_vec(x));
            }
            o.push_str("</p>");
        }
        if f.counterexamples_total == 0 && f.failed.unwrap_or(0) > 0 {
            let _ = write!(
                o,
                "<p><b>Falsified:</b> {} case(s) failed; no counterexample is recorded.</p>",
                f.failed.unwrap_or(0)
            );
        }
    }
    o.push_str("</div>\n");
}

pub(crate) fn versions(list: &UploadedView) -> String {
    if list.len <= MAX_UPLOADED_LISTED {
        let s: Vec<String> = list
            .first
            .iter()
            .map(|(a, v)| format!("{} v{v}", esc(a)))
            .collect();
        return s.join(", ");
    }
    let changed: Vec<String> = list
        .changed
        .iter()
        .take(MAX_UPLOADED_LISTED)
        .map(|(a, v)| format!("{} v{v}", esc(a)))
        .collect();
    let n_changed = list.changed_total;
    let mut s = format!("{} tubes", list.len);
    if n_changed > 0 {
        let _ = write!(s, "; redefined: {}", changed.join(", "));
        if n_changed > changed.len() {
            let _ = write!(s, ", … ({n_changed} in all)");
        }
    } else {
        s.push_str(", all v0");
    }
    s
}

pub(crate) fn negotiation(o: &mut String, view: &CertView) {
    open_section(o, "negotiation", "Negotiation");
    let Some(n) = &view.negotiation else {
        return nothing_shown(o, "The plan has no negotiation log.");
    };
    let _ = writeln!(
        o,
        "<p>Status: <b>{}</b>; token order: {}; {} hub turns.</p>",
        esc(n.status.as_deref().unwrap_or("—")),
        esc(n.order.as_deref().unwrap_or("—")),
        n.rounds_total
    );
    if let Some(f) = &n.failure {
        let _ = writeln!(
            o,
            "<div class=\"warn\"><b>Negotiation failed:</b> {}</div>",
            value_html(f, 0)
        );
    }
    if let Some(r) = &n.repair {
        let names = |list| RepairView::words(list, |n, first| format!("{n}: {}", esc(first)));
        let _ = writeln!(
            o,
            "<p id=\"repair\">A repair of a given plan (<code>plan --from</code>): tubes kept byte for byte ({}); agents planned again ({}){}.</p>",
            names(&r.kept),
            names(&r.replanned),
            if r.widened.1 == 0 {
                String::new()
            } else {
                format!(", of them in the way and not asked for ({})", names(&r.widened))
            }
        );
    }
    let quiet = n.rounds_total - n.collision_total;
    let (shown, shown_total) = if n.rounds_total > MAX_QUIET_ROUNDS {
        (&n.collision_rounds, n.collision_total)
    } else {
        (&n.first_rounds, n.rounds_total)
    };
    if shown_total > 0 {
        o.push_str("<table><tr><th>iteration</th><th>hub</th><th>tubes uploaded</th><th>collision case</th><th>updated tube</th><th>[t_lo, t_hi]</th><th>t_f</th></tr>");
        for r in shown.iter().take(MAX_TABLE_ROWS) {
            let (case, window) = match &r.collision {
                Some(c) => (
                    format!("with {}", esc(&c.with.join(", "))),
                    format!("[{}, {}]", num(c.t_lo), num(c.t_hi)),
                ),
                None => ("none".to_string(), "—".to_string()),
            };
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                or_dash(r.iteration),
                esc(&r.hub),
                versions(&r.uploaded),
                case,
                r.updated.as_ref().map(|(a, v)| format!("{} v{v}", esc(a))).unwrap_or_else(|| "—".into()),
                window,
                num(r.t_freeze)
            );
        }
        o.push_str("</table>\n");
        if shown_total > MAX_TABLE_ROWS {
            let _ = writeln!(
                o,
                "<p class=\"note\">… and {} more turns with a collision.</p>",
                shown_total - MAX_TABLE_ROWS
            );
        }
    }
    if shown_total < n.rounds_total {
        let _ = writeln!(
            o,
            "<p class=\"note\">{quiet} turns without a collision are not listed.</p>"
        );
    }
    o.push_str("</section>\n");
}

pub(crate) fn obligations(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"obligations\">\n<h2>Obligations</h2>\n");
    let _ = writeln!(
        o,
        "<p>{} obligations: {} certified, {} refuted, {} inconclusive. Witness = how the claim is proved and the number of slabs or entries the witness lists.</p>",
        view.obligations.total,
        view.count("certified"),
        view.count("refuted"),
        view.count("inconclusive")
    );
    // Counts per kind.
    let kinds = &view.obligations.kinds;
    if !kinds.is_empty() {
        o.push_str("<table><tr><th>kind</th><th>certified</th><th>refuted</th><th>inconclusive / other</th></tr>");
        for (k, c) in kinds {
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                esc(k),
                c[0],
                c[1],
                c[2]
            );
        }
        let c = view.obligations.other_kinds;
        if c.iter().sum::<usize>() > 0 {
            let _ = write!(
                o,
                "<tr><td>… other kinds (past {MAX_KINDS})</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                c[0],
                c[1],
                c[2]
            );
        }
        o.push_str("</table>\n");
    }
    let ob = &view.obligations;
    if ob.failing_total > 0 {
        o.push_str("<h3>Refuted and inconclusive</h3>\n");
        obligation_rows(o, &ob.failing, ob.failing_total);
    }
    let certified = view.count("certified");
    if certified > 0 {
        let _ = write!(
            o,
            "\n<details><summary>{} certified obligations</summary>\n",
            certified
        );
        obligation_rows(o, &ob.certified, certified);
        o.push_str("\n</details>\n");
    }
    o.push_str("</section>\n");
}

pub(crate) fn side_conditions(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"side-conditions\">\n<h2>Side conditions</h2>\n");
    o.push_str("<p>Necessary conditions of the controller (wall speed against the input bound, sampled-data hint), as the checker recorded them.</p>\n");
    let sc = &view.side_conditions;
    if sc.total == 0 {
        o.push_str("<p class=\"note\">None recorded.</p>\n");
    } else {
        let all: Vec<&Value> = sc.rows.iter().collect();
        if sc.total <= 30 {
            o.push_str(&object_table(&all));
        } else {
            let _ = writeln!(
                o,
                "<p>{} entries, {} with a status other than ok.</p>",
                sc.total, sc.bad_total
            );
            if sc.bad_total > 0 {
                o.push_str(&object_table(&sc.bad.iter().collect::<Vec<_>>()));
            }
            o.push_str("<details><summary>all entries</summary>");
            o.push_str(&object_table(&all));
            o.push_str("</details>");
        }
        o.push('\n');
    }
    o.push_str("</section>\n");
}

pub(crate) fn falsification(o: &mut String, view: &CertView, figs: &Figures) {
    open_section(o, "falsification", "Falsification");
    let Some(f) = &view.falsification else {
        return nothing_shown(o, "No falsification campaign recorded.");
    };
    let _ = writeln!(
        o,
        "<p>Seed <code>{}</code>, {} cases, {} failed.</p>",
        esc(f.seed.as_deref().unwrap_or("—")),
        or_dash(f.cases),
        or_dash(f.failed)
    );
    if f.agents_total > 0 {
        // Sorted as read: agents with failures first, then by worst margin.
        let sorted: Vec<&Value> = f.agents.iter().collect();
        o.push_str("<h3>Worst margins</h3>\n<p>Per agent, sorted by failures then worst margin 1 − max|e| (smaller is closer to a wall).</p>\n");
        o.push_str(&object_table_with(
            &sorted.iter().take(10).copied().collect::<Vec<_>>(),
            &SUMMARY_COLUMNS,
            SUMMARY_COLUMNS.len(),
        ));
        if f.agents_total > 10 {
            let _ = write!(
                o,
                "\n<details><summary>all {} agents</summary>",
                f.agents_total
            );
            o.push_str(&object_table_with(
                &sorted
                    .iter()
                    .take(MAX_TABLE_ROWS)
                    .copied()
                    .collect::<Vec<_>>(),
                &SUMMARY_COLUMNS,
                16,
            ));
            o.push_str("</details>");
        }
        o.push('\n');
    }
    if f.counterexamples_total > 0 {
        let _ = writeln!(o, "<h3>Counterexamples ({})</h3>", f.counterexamples_total);
        o.push_str("<p>Replay one with <code>tubecert falsify SCENARIO PLAN.json --replay FILE</code> after saving its JSON.</p>\n");
        for (i, c) in f.counterexamples.iter().enumerate().take(MAX_TABLE_ROWS) {
            let _ = write!(
                o,
                "<h4>Counterexample {}: agent {}, t = {}, margin {}</h4>",
                i + 1,
                esc(c.agent.as_deref().unwrap_or("?")),
                num(c.time),
                num(c.margin)
            );
            if let Some(fig) = figs
                .counterexamples
                .iter()
                .find(|fg| fg.id == format!("cex-{}", i + 1))
            {
                figure(o, fig);
            }
            o.push_str(&value_html(&c.value(), 0));
            o.push('\n');
        }
    }
    o.push_str("</section>\n");
}
