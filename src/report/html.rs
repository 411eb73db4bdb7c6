//! The HTML page: inline CSS, inline SVG, no scripts, no external assets.

use std::fmt::Write as _;

use serde_json::Value;

use super::format::sig as short;
use super::plot::colour_hex;
use super::verification::{Standing, Verification};
use super::view::{
    CertView, ObView, UploadedView, MAX_KINDS, MAX_QUIET_ROUNDS, MAX_UPLOADED_LISTED,
};
use super::{Figure, Figures, MAX_TABLE_ROWS};

const CSS: &str = "
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;margin:0 auto;max-width:1180px;padding:0 18px 40px;color:#1d1d1f;line-height:1.4}
h1{font-size:1.6em;margin:18px 0 6px}h2{border-bottom:2px solid #ddd;padding-bottom:3px;margin-top:34px}
table{border-collapse:collapse;margin:8px 0;font-size:.9em}th,td{border:1px solid #ccc;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#f1f1f4}table.kv{font-size:.95em;margin:0}table.kv td,table.kv th{border-color:#e2e2e2;padding:1px 5px}
code,pre{font-family:ui-monospace,Menlo,Consolas,monospace;font-size:.88em}pre{background:#f6f6f8;border:1px solid #ddd;padding:8px;overflow-x:auto;white-space:pre-wrap;word-break:break-all}
.verdict{display:inline-block;padding:2px 10px;border-radius:4px;font-weight:bold;color:#fff}
.v-certified{background:#1a7f37}.v-refuted,.v-falsified{background:#c62828}.v-inconclusive,.v-unknown{background:#b26a00}
td.v-certified,td.v-refuted,td.v-falsified,td.v-inconclusive,td.v-unknown{color:#fff;font-weight:bold}
.banner{background:#fdecea;border:3px solid #c62828;border-radius:6px;padding:10px 16px;margin:14px 0}
.banner h2{color:#c62828;border:none;margin:4px 0}
.standing{border-radius:6px;padding:10px 16px;margin:14px 0;border:3px solid}.standing h2{border:none;margin:2px 0;font-size:1.35em}
.standing p{margin:4px 0}.standing table{font-size:.92em}
.s-certified{background:#e8f5ec;border-color:#1a7f37}.s-certified h2{color:#1a7f37}
.s-refuted,.s-falsified{background:#fdecea;border-color:#c62828}.s-refuted h2,.s-falsified h2{color:#c62828}
.s-inconclusive{background:#fff4e5;border-color:#b26a00}.s-inconclusive h2{color:#8a5200}
.s-conditions-fail{background:#f3e8fd;border-color:#7b1fa2}.s-conditions-fail h2{color:#7b1fa2}
.s-not-verified{background:repeating-linear-gradient(135deg,#fdecea 0 18px,#f9d6d2 18px 36px);border-color:#b00020;border-width:4px}.s-not-verified h2{color:#b00020}
.standing,.nv-strip,.banner,.warn{overflow-wrap:anywhere}
.nv-strip{background:#b00020;color:#fff;font-weight:bold;padding:3px 10px;border-radius:3px;margin:4px 0 8px}
.note{color:#555;font-style:italic}.warn{background:#fff4e5;border-left:4px solid #b26a00;padding:6px 10px}
figure{margin:12px 0}figcaption{font-size:.9em;color:#444}figure svg{max-width:100%;height:auto;border:1px solid #eee}
.swatch{display:inline-block;width:12px;height:12px;border-radius:2px;margin-right:4px;vertical-align:middle}
nav a{margin-right:12px}details{margin:6px 0}summary{cursor:pointer;color:#1f4e99}
";

/// HTML-escapes text.
pub(crate) fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            // Control characters and bidi overrides never reach the page
            // (the one sanitizer of `crate::term`, as `\u{…}` text).
            c if crate::term::is_unsafe(c) && c != '\n' => {
                o.push_str(&crate::term::sanitize(&c.to_string()))
            }
            c => o.push(c),
        }
    }
    o
}

fn num(x: Option<f64>) -> String {
    x.map(short).unwrap_or_else(|| "—".into())
}

fn verdict_class(v: &str) -> &'static str {
    match v {
        "certified" => "v-certified",
        "refuted" => "v-refuted",
        "falsified" => "v-falsified",
        "inconclusive" => "v-inconclusive",
        _ => "v-unknown",
    }
}

fn badge(v: &str) -> String {
    format!(
        "<span class=\"verdict {}\">{}</span>",
        verdict_class(v),
        esc(v)
    )
}

fn fmt_vec(v: &[f64]) -> String {
    let inner: Vec<String> = v.iter().map(|x| short(*x)).collect();
    format!("[{}]", inner.join(", "))
}

/// A JSON value for a table cell: scalars as text, small arrays inline,
/// objects as nested key/value tables (bounded in depth and length).
pub(crate) fn value_html(v: &Value, depth: usize) -> String {
    match v {
        Value::Null => "—".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => esc(&short(x)),
            _ => n.to_string(),
        },
        Value::String(s) => esc(s),
        Value::Array(a) => {
            let scalars = a.iter().all(|x| !x.is_array() && !x.is_object());
            if a.is_empty() {
                "[]".into()
            } else if scalars {
                let shown: Vec<String> = a
                    .iter()
                    .take(12)
                    .map(|x| value_html(x, depth + 1))
                    .collect();
                let more = if a.len() > 12 {
                    format!(", … ({} entries)", a.len())
                } else {
                    String::new()
                };
                format!("[{}{more}]", shown.join(", "))
            } else if depth >= 2 {
                format!("{} entries", a.len())
            } else {
                let mut o = format!(
                    "<details><summary>{} entries</summary><ol start=\"0\">",
                    a.len()
                );
                for x in a.iter().take(20) {
                    let _ = write!(o, "<li>{}</li>", value_html(x, depth + 1));
                }
                if a.len() > 20 {
                    let _ = write!(o, "<li>… {} more</li>", a.len() - 20);
                }
                o.push_str("</ol></details>");
                o
            }
        }
        Value::Object(m) => {
            if m.is_empty() {
                return "{}".into();
            }
            if depth >= 3 {
                let mut s = v.to_string();
                if s.len() > 200 {
                    s.truncate(
                        s.char_indices()
                            .take_while(|(i, _)| *i < 200)
                            .last()
                            .map(|(i, _)| i)
                            .unwrap_or(0),
                    );
                    s.push('…');
                }
                return format!("<code>{}</code>", esc(&s));
            }
            let mut o = String::from("<table class=\"kv\">");
            for (k, x) in m.iter().take(40) {
                let _ = write!(
                    o,
                    "<tr><th>{}</th><td>{}</td></tr>",
                    esc(k),
                    value_html(x, depth + 1)
                );
            }
            if m.len() > 40 {
                let _ = write!(
                    o,
                    "<tr><td colspan=\"2\">… {} more keys</td></tr>",
                    m.len() - 40
                );
            }
            o.push_str("</table>");
            o
        }
    }
}

/// A table of objects: one column per key (in order of first appearance).
fn object_table(rows: &[&Value]) -> String {
    object_table_with(rows, &[], 16)
}

/// Per-agent falsification summaries: the telling columns first.
const SUMMARY_COLUMNS: [&str; 9] = [
    "agent",
    "cases",
    "failures",
    "worst_margin",
    "worst_margin_time",
    "worst_settled_margin",
    "first_failure",
    "stalled",
    "model",
];

/// A table of objects with the `preferred` keys first, at most `max_cols`
/// columns (a note counts the keys left out).
fn object_table_with(rows: &[&Value], preferred: &[&str], max_cols: usize) -> String {
    let mut keys: Vec<String> = Vec::new();
    let mut all: Vec<String> = Vec::new();
    for p in preferred {
        if rows.iter().any(|r| r.get(*p).is_some()) {
            all.push(p.to_string());
        }
    }
    for r in rows {
        if let Some(m) = r.as_object() {
            for k in m.keys() {
                if !all.contains(k) {
                    all.push(k.clone());
                }
            }
        }
    }
    let left_out = all.len().saturating_sub(max_cols);
    keys.extend(all.into_iter().take(max_cols));
    let mut o = String::from("<table><tr>");
    if keys.is_empty() {
        o.push_str("<th>value</th></tr>");
        for r in rows {
            let _ = write!(o, "<tr><td>{}</td></tr>", value_html(r, 0));
        }
    } else {
        for k in &keys {
            let _ = write!(o, "<th>{}</th>", esc(k));
        }
        o.push_str("</tr>");
        for r in rows {
            o.push_str("<tr>");
            for k in &keys {
                let _ = write!(
                    o,
                    "<td>{}</td>",
                    r.get(k)
                        .map(|x| value_html(x, 1))
                        .unwrap_or_else(|| "—".into())
                );
            }
            o.push_str("</tr>");
        }
    }
    o.push_str("</table>");
    if left_out > 0 {
        let _ = write!(o, "<p class=\"note\">{left_out} more fields not shown.</p>");
    }
    o
}

fn figure(o: &mut String, f: &Figure) {
    // Inline SVG in HTML needs no namespace declaration; dropping it keeps
    // the page free of any URL.
    let svg = f
        .svg
        .replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    let _ = writeln!(
        o,
        "<figure id=\"fig-{}\">{}<figcaption>{}</figcaption></figure>",
        esc(&f.id),
        svg,
        esc(&f.title)
    );
}

fn cex_cell(ob: &ObView) -> String {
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
fn obligation_rows(o: &mut String, rows: &[ObView], total: usize) {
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

fn banner(o: &mut String, view: &CertView) {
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
                c.margin
                    .map(super::format::sig)
                    .unwrap_or_else(|| "—".into())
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

/// The whole page.
pub(crate) fn render(view: &CertView, figs: &Figures, verification: &Verification) -> String {
    let mut o = String::with_capacity(1 << 16);
    let name = view
        .scenario
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_else(|_| "certificate".into());
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>tubecert report: {}</title>\n<style>{CSS}</style>\n</head>\n<body>\n",
        esc(&name)
    );
    let shown_verdict = if verification.is_verified() {
        badge(&view.verdict)
    } else {
        format!(
            "<span class=\"verdict v-unknown\">NOT VERIFIED (claims {})</span>",
            esc(&view.verdict)
        )
    };
    let _ = write!(
        o,
        "<h1>tubecert certificate report: {} {shown_verdict}</h1>",
        esc(&name),
    );
    standing(&mut o, view, verification);
    o.push_str("<nav><a href=\"#summary\">Summary</a><a href=\"#arena\">Arena</a><a href=\"#closest\">Closest approach</a><a href=\"#arrival\">Arrival times</a><a href=\"#tubes\">Tubes</a><a href=\"#negotiation\">Negotiation</a><a href=\"#obligations\">Obligations</a><a href=\"#side-conditions\">Side conditions</a><a href=\"#falsification\">Falsification</a><a href=\"#checker\">Checker</a><a href=\"#signature\">Signature</a></nav>\n");
    banner(&mut o, view);
    summary(&mut o, view);
    claims(&mut o, view);
    arena(&mut o, view, figs);
    closest(&mut o, figs);
    arrivals(&mut o, figs);
    tubes(&mut o, figs);
    negotiation(&mut o, view);
    obligations(&mut o, view);
    side_conditions(&mut o, view);
    falsification(&mut o, view, figs);
    o.push_str("<section id=\"checker\">\n<h2>Checker settings</h2>\n");
    match view.checker_settings.as_ref() {
        Some(Value::Object(m)) => {
            o.push_str("<table><tr><th>limit</th><th>setting</th><th>value</th></tr>");
            for (k, v) in m {
                let (words, unit) = super::claims_text::LIMITS
                    .iter()
                    .find(|(key, _, _)| key == k)
                    .map_or(("", ""), |(_, w, u)| (*w, *u));
                let value = match v.as_f64() {
                    Some(x) => super::format::quantity(x, unit),
                    None => value_html(v, 1),
                };
                let _ = write!(
                    o,
                    "<tr><td>{}</td><td><code>{}</code></td><td>{}</td></tr>",
                    esc(words),
                    esc(k),
                    esc(&value)
                );
            }
            o.push_str("</table>");
        }
        Some(other) => o.push_str(&value_html(other, 0)),
        None => o.push_str("<p class=\"note\">Not recorded.</p>"),
    }
    o.push_str("\n</section>\n");
    signature(&mut o, view, verification);
    if !verification.is_verified() {
        // The reason under every heading, so no part of the page (nor a
        // screenshot of it) reads as a verified report.
        // (the reason cut to 200 characters: the banner has all of it)
        let strip = format!(
            "<p class=\"nv-strip\">{}</p>\n",
            esc(&crate::term::truncate(&verification.headline(), 200))
        );
        o = o.replace("</h2>\n", &format!("</h2>\n{strip}"));
    }
    o.push_str("</body>\n</html>\n");
    o
}

/// The verification banner: the verifier's standing, never the file's
/// claim ([`Verification`]).
fn standing(o: &mut String, view: &CertView, v: &Verification) {
    let name = v.standing.name();
    let _ = write!(
        o,
        "<div class=\"standing s-{name}\" id=\"verification\" data-standing=\"{name}\">\n<h2>{}</h2>\n<p>{}</p>\n",
        esc(&v.headline()),
        esc(v.standing.meaning())
    );
    if v.standing == Standing::NotVerified {
        let _ = writeln!(
            o,
            "<p>The file claims the verdict <b>{}</b>. Verify it with <code>tubecert verify CERT.json --pubkey PUB.pem</code> before relying on anything below.</p>",
            esc(&view.verdict)
        );
    } else {
        o.push_str("<table>");
        let row = |o: &mut String, k: &str, x: Option<&str>| {
            let _ = write!(o, "<tr><th>{k}</th><td>{}</td></tr>", esc(x.unwrap_or("—")));
        };
        row(o, "signed by (a given key)", v.key_id.as_deref());
        row(o, "witnesses", v.witnesses.as_deref());
        row(o, "policy", v.policy.as_deref());
        row(o, "scenario sha256", view.scenario_sha256.as_deref());
        o.push_str("</table>\n");
    }
    o.push_str("</div>\n");
}

/// "What this certificate proves" and "What was tested"
/// ([`super::claims_text`]), every sentence escaped.
fn claims(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"proves\">\n<h2>What this certificate proves</h2>\n<ul>");
    for line in super::claims_text::proves(view) {
        let _ = write!(o, "<li>{}</li>", line_html(&line));
    }
    o.push_str("</ul>\n</section>\n<section id=\"tested\">\n<h2>What was tested</h2>\n<ul>");
    for line in super::claims_text::tested(view) {
        let _ = write!(o, "<li>{}</li>", line_html(&line));
    }
    o.push_str("</ul>\n</section>\n");
}

/// A sentence as HTML: text escaped, commands in `<code>`.
fn line_html(line: &super::claims_text::Line) -> String {
    use super::claims_text::Span;
    line.iter()
        .map(|s| match s {
            Span::Text(t) => esc(t),
            Span::Code(c) => format!("<code>{}</code>", esc(c)),
        })
        .collect()
}

fn summary(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"summary\">\n<h2>Summary</h2>\n<table>");
    let row = |o: &mut String, k: &str, v: String| {
        let _ = write!(o, "<tr><th>{k}</th><td>{v}</td></tr>");
    };
    row(o, "verdict", badge(&view.verdict));
    row(o, "format", esc(view.format.as_deref().unwrap_or("—")));
    row(o, "issued by", esc(view.tool.as_deref().unwrap_or("—")));
    row(
        o,
        "issued at",
        esc(view.issued_at.as_deref().unwrap_or("—")),
    );
    match &view.scenario {
        Ok(s) => {
            row(
                o,
                "scenario",
                format!("{} — {}", esc(&s.name), esc(&s.description)),
            );
            row(
                o,
                "team",
                format!(
                    "{}, {}, dimension {}, horizon {} s",
                    crate::words::count(s.agents.len() as u64, "agent"),
                    crate::words::count(s.obstacles.len() as u64, "obstacle"),
                    s.dimension,
                    short(s.horizon)
                ),
            );
        }
        Err(e) => row(
            o,
            "scenario",
            format!("<span class=\"warn\">could not be read: {}</span>", esc(e)),
        ),
    }
    if let Err(e) = &view.plan {
        row(
            o,
            "plan",
            format!("<span class=\"warn\">could not be read: {}</span>", esc(e)),
        );
    }
    row(
        o,
        "obligations",
        format!(
            "{} total: {} certified, {} refuted, {} inconclusive",
            view.obligations.total,
            view.count("certified"),
            view.count("refuted"),
            view.count("inconclusive")
        ),
    );
    if let Some(f) = &view.falsification {
        row(
            o,
            "falsification",
            format!(
                "{} cases, {} failed, seed {}",
                f.cases.map(|c| c.to_string()).unwrap_or_else(|| "—".into()),
                f.failed
                    .map(|c| c.to_string())
                    .unwrap_or_else(|| "—".into()),
                esc(f.seed.as_deref().unwrap_or("—"))
            ),
        );
    }
    if let Some(n) = &view.negotiation {
        row(
            o,
            "negotiation",
            format!(
                "{}, {} rounds",
                esc(n.status.as_deref().unwrap_or("—")),
                n.rounds_total
            ),
        );
    }
    o.push_str("</table>\n</section>\n");
}

fn arena(o: &mut String, view: &CertView, figs: &Figures) {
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
fn closest(o: &mut String, figs: &Figures) {
    o.push_str("<section id=\"closest\">\n<h2>Closest approach</h2>\n");
    let Some((fig, a)) = &figs.approach else {
        o.push_str("<p class=\"note\">Not computed (fewer than two tubes).</p>\n</section>\n");
        return;
    };
    o.push_str("<p>Computed by this report from the embedded plan with the interval kernel (the witnesses record separating axes, not distances): over each of 160 time slabs, each tube is enclosed in a box (Bernstein bounds restricted to the slab), and the margin of two agents is the distance between their boxes less both radii and the clearance, rounded down. It is a <b>lower bound</b> on the room the bodies keep beyond the required clearance for every instant of the slab; the pair obligations prove it is at least 0. The tightest pairs are refined by bisection; a value below 0 would mean \"not shown positive at this resolution\", never a collision.</p>\n");
    figure(o, fig);
    if !a.tightest.is_empty() {
        o.push_str("<h3>Tightest pairs</h3>\n<table><tr><th>#</th><th>pair</th><th>margin (lower bound)</th><th>when</th><th>close-ups</th></tr>");
        for (i, p) in a.tightest.iter().enumerate() {
            let link = |x: &str| {
                format!(
                    "<a href=\"#fig-tube-{}\">{}</a>",
                    esc(&super::slug(x)),
                    esc(x)
                )
            };
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{} – {}</td><td>{}</td><td>t ∈ [{}, {}] s</td><td>{}, {}</td></tr>",
                i + 1,
                esc(&p.a),
                esc(&p.b),
                esc(&super::format::quantity(p.margin, "m")),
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
fn arrivals(o: &mut String, figs: &Figures) {
    use super::format::{opt, sig};
    o.push_str("<section id=\"arrival\">\n<h2>Arrival times</h2>\n");
    let Some((fig, q)) = &figs.quality else {
        o.push_str("<p class=\"note\">Not computed (no readable plan).</p>\n</section>\n");
        return;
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
                        super::format::quantity(t, "s")
                    }),
                opt(a.lower_bound, "s"),
                if e.is_finite() {
                    super::format::quantity(e, "s")
                } else {
                    "—".into()
                },
                super::format::quantity(a.deadline, "s")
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

fn tubes(o: &mut String, figs: &Figures) {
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

fn versions(list: &UploadedView) -> String {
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

fn negotiation(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"negotiation\">\n<h2>Negotiation</h2>\n");
    let Some(n) = &view.negotiation else {
        o.push_str("<p class=\"note\">The plan has no negotiation log.</p>\n</section>\n");
        return;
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
                r.iteration.map(|i| i.to_string()).unwrap_or_else(|| "—".into()),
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

fn obligations(o: &mut String, view: &CertView) {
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

fn side_conditions(o: &mut String, view: &CertView) {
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

fn falsification(o: &mut String, view: &CertView, figs: &Figures) {
    o.push_str("<section id=\"falsification\">\n<h2>Falsification</h2>\n");
    let Some(f) = &view.falsification else {
        o.push_str("<p class=\"note\">No falsification campaign recorded.</p>\n</section>\n");
        return;
    };
    let _ = writeln!(
        o,
        "<p>Seed <code>{}</code>, {} cases, {} failed.</p>",
        esc(f.seed.as_deref().unwrap_or("—")),
        f.cases.map(|c| c.to_string()).unwrap_or_else(|| "—".into()),
        f.failed
            .map(|c| c.to_string())
            .unwrap_or_else(|| "—".into())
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
                c.margin
                    .map(super::format::sig)
                    .unwrap_or_else(|| "—".into())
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

fn signature(o: &mut String, view: &CertView, v: &Verification) {
    o.push_str("<section id=\"signature\">\n<h2>Signature and re-verification</h2>\n<table>");
    let s = view.signature.as_ref();
    let row = |o: &mut String, k: &str, v: Option<&str>| {
        let _ = write!(
            o,
            "<tr><th>{k}</th><td><code>{}</code></td></tr>",
            esc(v.unwrap_or("—"))
        );
    };
    row(o, "algorithm", s.and_then(|s| s.alg.as_deref()));
    row(o, "key id", s.and_then(|s| s.key_id.as_deref()));
    row(o, "signature (base64)", s.and_then(|s| s.value.as_deref()));
    row(o, "scenario sha256", view.scenario_sha256.as_deref());
    row(o, "plan sha256", view.plan_sha256.as_deref());
    o.push_str("</table>\n");
    if s.is_none() {
        o.push_str("<p class=\"warn\">This certificate is <b>not signed</b>.</p>\n");
    }
    if v.is_verified() {
        o.push_str("<p>This report was rendered after <code>tubecert verify</code>'s checks passed with the public key given to <code>tubecert report</code> (see the banner at the top). To re-check it yourself:</p>\n");
    } else {
        o.push_str("<p class=\"warn\">This certificate was <b>not verified</b>. The key id above is only what the file claims: trust the public key you were given, not the one the certificate names.</p>\n");
    }
    o.push_str("<p>With tubecert (signature, hashes and every witness):</p>\n");
    o.push_str("<pre>tubecert verify CERT.json --pubkey PUB.pem</pre>\n");
    o.push_str("<p>With openssl (signature only): write the RFC 8785 canonical body, decode the signature, verify it.</p>\n");
    let value = s
        .and_then(|s| s.value.as_deref())
        .unwrap_or("SIGNATURE_VALUE");
    let _ = write!(
        o,
        "<pre>tubecert verify CERT.json --pubkey PUB.pem --dump-canonical body.json\necho '{}' | base64 -d &gt; sig.bin\nopenssl pkeyutl -verify -pubin -inkey PUB.pem -rawin -in body.json -sigfile sig.bin</pre>\n",
        esc(value)
    );
    o.push_str("</section>\n");
}
