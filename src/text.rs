//! Escaping text for the medium it is written to. Every writer that puts
//! names, paths or messages from an input file into another format escapes
//! them here, so that a hostile name cannot break out of the format.
//!
//! - [`xml_escape`]: XML attributes and element content (the JUnit reports
//!   of `check`, `falsify` and `verify`).

/// XML-escapes text for attributes and element content (JUnit reports of
/// `check`, `falsify` and `verify`): the five predefined entities, and
/// characters XML 1.0 cannot carry at all replaced by U+FFFD.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}
