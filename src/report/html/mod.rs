//! The HTML page: inline CSS, inline SVG, no scripts, no external assets.
//! This file lays out the page (the verification banner, summary, claims,
//! checker settings, signature); the sections are in [`fleet`] (arena,
//! closest approach, arrival times, tubes) and [`records`] (counterexample
//! banner, negotiation, obligations, side conditions, falsification).

mod fleet;
mod markup;
mod records;
mod tables;

use std::fmt::Write as _;

use serde_json::Value;

use crate::report::figures::Figures;
use crate::report::format::{or_dash, sig as short};
use crate::report::verification::{Standing, Verification};
use crate::report::view::CertView;
use fleet::{arena, arrivals, closest, tubes};
use markup::{badge, esc, line_html};
use records::{banner, falsification, negotiation, obligations, side_conditions};
use tables::value_html;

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
                let (words, unit) = crate::report::claims_text::LIMITS
                    .iter()
                    .find(|(key, _, _)| key == k)
                    .map_or(("", ""), |(_, w, u)| (*w, *u));
                let value = match v.as_f64() {
                    Some(x) => crate::report::format::quantity(x, unit),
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
        o = o.replacen(
            "<tr><th>verdict</th>",
            "<tr><th>claimed verdict (not verified)</th>",
            1,
        );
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
/// ([`crate::report::claims_text`]), every sentence escaped.
fn claims(o: &mut String, view: &CertView) {
    o.push_str("<section id=\"proves\">\n<h2>What this certificate proves</h2>\n<ul>");
    for line in crate::report::claims_text::proves(view) {
        let _ = write!(o, "<li>{}</li>", line_html(&line));
    }
    o.push_str("</ul>\n</section>\n<section id=\"tested\">\n<h2>What was tested</h2>\n<ul>");
    for line in crate::report::claims_text::tested(view) {
        let _ = write!(o, "<li>{}</li>", line_html(&line));
    }
    o.push_str("</ul>\n</section>\n");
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
                or_dash(f.cases),
                or_dash(f.failed),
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
