//! Escaping text for the medium it is written to. Every writer that puts
//! names, paths or messages from an input file into another format escapes
//! them here, so that a hostile name cannot break out of the format.
//!
//! - [`xml_escape`]: XML attributes and element content (the JUnit reports
//!   of `check`, `falsify` and `verify`).

/// Escapes text for XML attributes and element content (the JUnit reports
/// of every command): the five predefined entities, tab / newline /
/// carriage return as character references (so attribute values keep
/// them), and characters XML 1.0 cannot carry at all as U+FFFD.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c if (c as u32) < 0x20 || matches!(c, '\u{fffe}' | '\u{ffff}') => out.push('\u{fffd}'),
            c => out.push(c),
        }
    }
    out
}
