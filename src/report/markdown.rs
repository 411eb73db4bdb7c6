//! The Markdown summary for pull-request comments: verdict, counts, failing
//! obligations, worst margins, hashes, and links to the figures.

use std::fmt::Write as _;

use super::figures::{Figures, ReportError};
use super::format::{num, or_dash, shorten, sig as short};
use super::verification::{Standing, Verification};
use super::view::{CertView, RepairView};

/// Failing obligations listed in the summary (the rest is counted).
const MAX_MD_FAILING: usize = 15;

/// Agents listed under worst margins.
const MAX_MD_MARGINS: usize = 5;

/// Where the Markdown summary's figure links point.
#[derive(Debug, Clone, Default)]
pub struct MarkdownOptions {
    /// File-name stem of the figure files (with `figure_base_url`):
    /// `<stem>-<figure id>.svg` (e.g. `REPORT-arena-xy.svg`). Empty means
    /// `report`.
    pub figure_stem: String,
    /// If set, figures are linked as anchors of the HTML report at this
    /// absolute address (`<html_link>#fig-arena-xy`) and no figure files are
    /// returned.
    pub html_link: Option<String>,
    /// If set, figures are shown as images from this absolute base address
    /// (`<base>/<stem>-arena-xy.svg`), and the figure files are returned to
    /// be published there. Without it (or `html_link`) the Markdown links no
    /// figure: it points to the HTML report instead.
    pub figure_base_url: Option<String>,
}

/// A figure file that the Markdown links to.
#[derive(Debug, Clone)]
pub struct FigureFile {
    /// File name (no directory), to be written next to the Markdown file.
    pub file_name: String,
    /// The standalone SVG document.
    pub svg: String,
}

/// The Markdown text and the figure files it links.
#[derive(Debug, Clone)]
pub struct MarkdownReport {
    /// The Markdown.
    pub text: String,
    /// Figure files (empty when linking to an HTML report).
    pub figures: Vec<FigureFile>,
}

fn md_escape(s: &str) -> String {
    super::md_text::text(s)
}

fn md_code(s: &str) -> String {
    super::md_text::code(s)
}

/// A sentence as Markdown: text escaped, commands as code spans (they are
/// this program's own constants, without backticks).
fn line_md(line: &super::claims_text::Line) -> String {
    use super::claims_text::Span;
    line.iter()
        .map(|s| match s {
            Span::Text(t) => md_escape(t),
            Span::Code(c) => format!("`{c}`"),
        })
        .collect()
}

fn icon(s: Standing) -> &'static str {
    match s {
        Standing::Certified => "✅",
        Standing::Refuted | Standing::Falsified => "❌",
        Standing::Inconclusive | Standing::ConditionsFail => "⚠️",
        Standing::NotVerified => "⛔",
    }
}

/// The verification banner: a heading with the verifier's standing and a
/// quote saying what it means.
fn standing_md(o: &mut String, view: &CertView, v: &Verification, name: &str) {
    let _ = writeln!(
        o,
        "## {} {} · tubecert: {}\n",
        icon(v.standing),
        md_escape(&v.headline()),
        md_escape(name)
    );
    let _ = write!(
        o,
        "> **{}** {}",
        v.standing.headline(),
        v.standing.meaning()
    );
    if v.is_verified() {
        let _ = writeln!(
            o,
            " Signed by {} (a key given to the verifier); witnesses: {}; policy: {}.\n",
            md_code(v.key_id.as_deref().unwrap_or("—")),
            md_escape(v.witnesses.as_deref().unwrap_or("—")),
            md_escape(v.policy.as_deref().unwrap_or("—"))
        );
    } else {
        let _ = writeln!(
            o,
            " The file claims the verdict **{}**; verify it with `tubecert verify CERT.json --pubkey PUB.pem` before relying on anything below.\n",
            md_escape(&view.verdict)
        );
    }
}

/// The closest approach's tightest pairs and the plan-quality figures, as
/// tables.
fn fleet_md(o: &mut String, figs: &Figures) {
    use super::format::{opt, quantity, sig};
    if let Some((_, a)) = &figs.approach {
        if !a.tightest.is_empty() {
            let _ = writeln!(
                o,
                "### Closest approach\n\nMargin over the required clearance, a lower bound computed by the report from the plan with the interval kernel.\n\n| pair | margin | when |\n|---|---|---|"
            );
            for p in a.tightest.iter().take(MAX_MD_MARGINS) {
                let _ = writeln!(
                    o,
                    "| {} – {} | {} | {}–{} s |",
                    md_escape(&p.a),
                    md_escape(&p.b),
                    quantity(p.margin, "m"),
                    sig(p.when.0),
                    sig(p.when.1)
                );
            }
            o.push('\n');
        }
    }
    if let Some((_, q)) = &figs.quality {
        let ratio = |r: Option<f64>| r.map_or("—".to_string(), sig);
        let _ = writeln!(
            o,
            "### Arrival times\n\n| sum of arrivals | lower bound | ratio | makespan | lower bound | ratio |\n|---|---|---|---|---|---|\n| {} | {} | {} | {} | {} | {} |\n",
            opt(q.sum_of_arrivals, "s"),
            opt(q.lower_bound_sum, "s"),
            ratio(q.soa_over_lb),
            opt(q.makespan, "s"),
            opt(q.lower_bound_max, "s"),
            ratio(q.makespan_over_lb)
        );
    }
}

/// Renders the Markdown summary of a certificate.
pub fn render_markdown(
    cert: &str,
    verification: &Verification,
    options: &MarkdownOptions,
) -> Result<MarkdownReport, ReportError> {
    crate::json::check_strict(cert)?;
    render_markdown_checked(cert, verification, options)
}

/// [`render_markdown`] of text already checked by `json::check_strict`.
pub(crate) fn render_markdown_checked(
    cert: &str,
    verification: &Verification,
    options: &MarkdownOptions,
) -> Result<MarkdownReport, ReportError> {
    let view = CertView::read(cert).map_err(ReportError::NotACertificate)?;
    let figs = Figures::build(&view)?;
    let mut o = String::new();
    let name = view
        .scenario
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_else(|_| "certificate".into());
    standing_md(&mut o, &view, verification, &name);
    if let Ok(s) = &view.scenario {
        let _ = writeln!(
            o,
            "{} · {} · dimension {} · horizon {} s · issued {} by {}\n",
            crate::words::count(s.agents.len() as u64, "agent"),
            crate::words::count(s.obstacles.len() as u64, "obstacle"),
            s.dimension,
            short(s.horizon),
            md_escape(view.issued_at.as_deref().unwrap_or("—")),
            md_escape(view.tool.as_deref().unwrap_or("—"))
        );
    }
    let _ = writeln!(
        o,
        "| obligations | certified | refuted | inconclusive |\n|---|---|---|---|"
    );
    let _ = writeln!(
        o,
        "| {} | {} | {} | {} |\n",
        view.obligations.total,
        view.count("certified"),
        view.count("refuted"),
        view.count("inconclusive")
    );
    let _ = writeln!(o, "### What this certificate proves\n");
    for line in super::claims_text::proves(&view) {
        let _ = writeln!(o, "- {}", line_md(&line));
    }
    let _ = writeln!(o, "\n### What was tested\n");
    for line in super::claims_text::tested(&view) {
        let _ = writeln!(o, "- {}", line_md(&line));
    }
    o.push('\n');
    let failing = &view.obligations.failing;
    let failing_total = view.obligations.failing_total;
    if failing_total > 0 {
        let _ = writeln!(
            o,
            "### Failing obligations\n\n| obligation | verdict | t | detail |\n|---|---|---|---|"
        );
        for ob in failing.iter().take(MAX_MD_FAILING) {
            let (t, detail) = match ob.counterexample() {
                Some(c) => {
                    let boxes: Vec<String> = c
                        .boxes
                        .iter()
                        .map(|b| {
                            format!(
                                "{} [{}]–[{}]",
                                b.of,
                                b.lo.iter()
                                    .map(|x| short(*x))
                                    .collect::<Vec<_>>()
                                    .join(", "),
                                b.hi.iter()
                                    .map(|x| short(*x))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            )
                        })
                        .collect();
                    let mut d = c.reason.unwrap_or_default();
                    if !boxes.is_empty() {
                        if !d.is_empty() {
                            d.push_str("; ");
                        }
                        d.push_str(&boxes.join("; ").replace('"', ""));
                    }
                    (num(c.time), d)
                }
                None => {
                    let mut d = ob.detail().to_string();
                    shorten(&mut d, 120);
                    ("—".into(), d)
                }
            };
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} |",
                md_escape(&ob.id),
                md_escape(&ob.verdict),
                md_escape(&t),
                md_escape(&detail)
            );
        }
        if failing_total > MAX_MD_FAILING {
            let _ = writeln!(o, "\n…and {} more.", failing_total - MAX_MD_FAILING);
        }
        o.push('\n');
    }
    if let Some(r) = view.negotiation.as_ref().and_then(|n| n.repair.as_ref()) {
        let names =
            |list| RepairView::words(list, |n, first| format!("{n} ({})", md_escape(first)));
        let _ = writeln!(
            o,
            "### Repair\n\nThe plan repairs a given one (`plan --from`).\n\n- kept byte for byte: {}\n- planned again: {}\n- of them in the way, not asked for: {}\n",
            names(&r.kept),
            names(&r.replanned),
            names(&r.widened)
        );
    }
    if let Some(f) = &view.falsification {
        let _ = writeln!(
            o,
            "### Falsification\n\n{} cases, {} failed (seed {}).\n",
            or_dash(f.cases),
            or_dash(f.failed),
            md_code(f.seed.as_deref().unwrap_or("—"))
        );
        for c in f.counterexamples.iter().take(3) {
            let _ = writeln!(
                o,
                "- ❌ agent {} left its tube at t = {} s (margin {})",
                md_escape(c.agent.as_deref().unwrap_or("?")),
                num(c.time),
                num(c.margin)
            );
        }
        if f.counterexamples_total > 3 {
            let _ = writeln!(
                o,
                "- …and {} more counterexamples (all in the HTML report)",
                f.counterexamples_total - 3
            );
        }
        // The smallest margins, smallest first (as read).
        let margins = &f.margins;
        if !margins.is_empty() {
            let _ = writeln!(o, "\n| agent | worst margin | failures |\n|---|---|---|");
            for (a, m, fl) in margins.iter().take(MAX_MD_MARGINS) {
                let _ = writeln!(
                    o,
                    "| {} | {} | {} |",
                    md_escape(a),
                    super::format::sig(*m),
                    fl
                );
            }
        }
        o.push('\n');
    }
    fleet_md(&mut o, &figs);
    let _ = writeln!(o, "### Hashes\n");
    let _ = writeln!(
        o,
        "- scenario sha256 {}",
        md_code(view.scenario_sha256.as_deref().unwrap_or("—"))
    );
    let _ = writeln!(
        o,
        "- plan sha256 {}",
        md_code(view.plan_sha256.as_deref().unwrap_or("—"))
    );
    match &view.signature {
        Some(s) => {
            let _ = writeln!(
                o,
                "- signature {} by key {}",
                md_escape(s.alg.as_deref().unwrap_or("?")),
                md_code(s.key_id.as_deref().unwrap_or("—"))
            );
        }
        None => {
            let _ = writeln!(o, "- **not signed**");
        }
    }
    let _ = writeln!(
        o,
        "- re-check: `tubecert verify CERT.json --pubkey PUB.pem` (or `openssl pkeyutl -verify` on the body from `--dump-canonical`)"
    );
    // Figures: the arena and the counterexamples (per-agent figures are in
    // the HTML report). Only absolute addresses are linked: a relative link
    // is broken in a pull-request comment or a job summary.
    let stem = if options.figure_stem.is_empty() {
        "report"
    } else {
        options.figure_stem.as_str()
    };
    let mut files = Vec::new();
    let linked: Vec<_> = figs
        .arena
        .iter()
        .chain(figs.approach.iter().map(|(f, _)| f))
        .chain(figs.quality.iter().filter_map(|(f, _)| f.as_ref()))
        .chain(figs.counterexamples.iter())
        .collect();
    let _ = writeln!(o, "\n### Figures\n");
    match (&options.figure_base_url, &options.html_link) {
        (Some(base), _) if !linked.is_empty() => {
            let base = base.trim_end_matches('/');
            for f in linked {
                let file_name = format!("{stem}-{}.svg", f.id);
                let _ = writeln!(o, "![{}]({base}/{file_name})", md_escape(&f.title));
                files.push(FigureFile {
                    file_name,
                    svg: f.svg.clone(),
                });
            }
        }
        (_, Some(url)) if !linked.is_empty() => {
            for f in linked {
                let _ = writeln!(o, "- [{}]({url}#fig-{})", md_escape(&f.title), f.id);
            }
        }
        _ => {
            let _ = writeln!(
                o,
                "The figures (arena, tubes over time, closest approach, counterexamples) are in the HTML report: `tubecert report CERT.json --pubkey PUB.pem -o report.html`, e.g. published as a CI artifact."
            );
        }
    }
    if !verification.is_verified() {
        // Every section says it too, so no excerpt reads as verified.
        o = o.replace("\n### ", "\n### ⛔ NOT VERIFIED · ");
        let _ = writeln!(o, "\n> ⛔ **{}**", md_escape(&verification.headline()));
    }
    Ok(MarkdownReport {
        text: o,
        figures: files,
    })
}
