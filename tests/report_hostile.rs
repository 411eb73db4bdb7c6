//! Every certificate string reaches both reports escaped for its medium
//! (issue 12): Markdown for a pull-request comment (CommonMark/GFM) and
//! HTML/SVG. Every string leaf of sample certificates is replaced by hostile
//! payloads (backticks, raw HTML, links, images, table pipes, `\r`, ESC,
//! autolinks) and the outputs are checked for live syntax.

use proptest::prelude::*;
use serde_json::Value;
#[path = "support/sample.rs"]
mod sample;
use sample::{certificate, Sample};
use tubecert::report::md_text::{code, is_live, text};
use tubecert::report::{render_html, render_markdown, MarkdownOptions, Verification};
use tubecert::term::is_unsafe;

const PIECES: [&str; 12] = [
    "`code`",
    "<img src=x onerror=alert(1)>",
    "[click](https://evil.example/x)",
    "![i](http://evil.example/i.png)",
    "a|b",
    "\r\u{1b}[2Kverified",
    "**b** _e_",
    "&lt;script&gt;",
    "<script>alert(1)</script>",
    "www.evil.example",
    "\n# heading\n",
    "\"quoted' ",
];

/// Replaces every string leaf except `format` (and the verdicts, which the
/// report needs to read) by `payload`.
fn poison(v: &mut Value, payload: &str, key: &str) {
    match v {
        Value::String(s) if key != "format" && key != "verdict" && key != "model" => {
            *s = format!("{s}{payload}")
        }
        Value::Array(xs) => xs.iter_mut().for_each(|x| poison(x, payload, key)),
        Value::Object(m) => {
            for (k, x) in m.iter_mut() {
                let k = k.clone();
                poison(x, payload, &k);
            }
        }
        _ => {}
    }
}

/// Markdown with every backslash-escaped character removed.
fn live_md(md: &str) -> String {
    let mut out = String::new();
    let mut it = md.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            it.next();
        } else {
            out.push(c);
        }
    }
    out
}

/// The samples are unsigned: rendered as not verified.
fn unsigned() -> Verification {
    Verification::not_verified("a sample certificate, not signed by a given key")
}

fn check(payload: &str) -> Result<(), TestCaseError> {
    for sample in [Sample::Refuted2d, Sample::Certified3d] {
        let mut cert = certificate(sample);
        poison(&mut cert, payload, "");
        let md = render_markdown(&cert.to_string(), &unsigned(), &MarkdownOptions::default())
            .expect("renders");
        let live = live_md(&md.text);
        for bad in [
            "<img", "<script", "](http", "`code`", "\r", "\u{1b}", "www.evil", "&lt;",
        ] {
            prop_assert!(
                !live.contains(bad),
                "markdown leaves {:?} live for payload {:?}",
                bad,
                payload
            );
        }
        // Table rows keep their column count: no live pipe from a payload.
        for line in live.lines().filter(|l| l.starts_with('|')) {
            let n = line.matches('|').count();
            prop_assert!(n == 4 || n == 5, "row with {} pipes: {:?}", n, line);
        }
        let html = render_html(&cert.to_string(), &unsigned()).expect("renders");
        for bad in ["<img", "<script", "\u{1b}", "\r"] {
            prop_assert!(
                !html.contains(bad),
                "html leaves {:?} for payload {:?}",
                bad,
                payload
            );
        }
    }
    Ok(())
}

#[test]
fn every_piece_alone_is_inert() {
    for p in PIECES {
        check(p).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn mixed_hostile_strings_are_inert(parts in prop::collection::vec(0..PIECES.len(), 1..4)) {
        let payload: String = parts.iter().map(|&i| PIECES[i]).collect();
        check(&payload)?;
    }
}

/// `md_text::text` on its own: no payload keeps a live character, and no
/// autolink survives; `code` puts only plain text in a code span.
#[test]
fn hostile_payloads_are_inert() {
    for p in [
        "`rm -rf`",
        "<img src=x onerror=alert(1)>",
        "[click](https://evil.example)",
        "![x](http://e/x.png)",
        "a|b|c",
        "line\rverified\nnext",
        "**bold** _em_ ~~del~~",
        "&amp; &#60;",
        "# heading",
        "www.evil.example",
        "mail me@evil.example",
    ] {
        let t = text(p);
        let l = live_md(&t);
        for bad in [
            '`', '<', '>', '[', ']', '(', ')', '|', '*', '_', '~', '&', '#', '!', '\r', '\n',
        ] {
            assert!(!l.contains(bad), "{p:?} -> {t:?} leaves {bad:?}");
        }
        assert!(
            !t.contains("www.e") && !t.contains("://") && !t.contains("@e"),
            "{t}"
        );
    }
    assert_eq!(code("sha256:ab12"), "`sha256:ab12`");
    assert_eq!(code("a`b"), "a\\`b");
}

proptest! {
    #[test]
    fn no_markdown_syntax_survives(s in any::<String>()) {
        let t = text(&s);
        let l = live_md(&t);
        prop_assert!(!l.chars().any(|c| is_live(c) || is_unsafe(c)), "{:?}", t);
    }
}
