//! The page's markup helpers: escaping, numbers, verdict badges, figures,
//! sentences.

use std::fmt::Write as _;

use crate::report::figures::Figure;
use crate::report::format::sig as short;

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

/// Opens `<section id="ID">` under its heading `title`.
pub(crate) fn open_section(o: &mut String, id: &str, title: &str) {
    let _ = writeln!(o, "<section id=\"{id}\">\n<h2>{title}</h2>");
}

/// Writes why a section has nothing to show, and closes it.
pub(crate) fn nothing_shown(o: &mut String, why: &str) {
    let _ = writeln!(o, "<p class=\"note\">{why}</p>\n</section>");
}

pub(crate) fn verdict_class(v: &str) -> &'static str {
    match v {
        "certified" => "v-certified",
        "refuted" => "v-refuted",
        "falsified" => "v-falsified",
        "inconclusive" => "v-inconclusive",
        _ => "v-unknown",
    }
}

pub(crate) fn badge(v: &str) -> String {
    format!(
        "<span class=\"verdict {}\">{}</span>",
        verdict_class(v),
        esc(v)
    )
}

pub(crate) fn fmt_vec(v: &[f64]) -> String {
    let inner: Vec<String> = v.iter().map(|x| short(*x)).collect();
    format!("[{}]", inner.join(", "))
}

pub(crate) fn figure(o: &mut String, f: &Figure) {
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

/// A sentence as HTML: text escaped, commands in `<code>`.
pub(crate) fn line_html(line: &crate::report::claims_text::Line) -> String {
    use crate::report::claims_text::Span;
    line.iter()
        .map(|s| match s {
            Span::Text(t) => esc(t),
            Span::Code(c) => format!("<code>{}</code>", esc(c)),
        })
        .collect()
}
