//! Escaping certificate strings for Markdown (CommonMark and GitHub
//! Flavored Markdown), for the pull-request summary.
//!
//! A certificate's strings (scenario, agent and obstacle names, obligation
//! ids, reasons, key ids, dates) are signed, not trusted: a name may carry
//! backticks, `<img>`, links, table pipes or `\r`. [`text`] makes any string
//! inert inline text:
//! - every ASCII punctuation character that can start syntax inside a line
//!   ([`is_live`]) is backslash-escaped (CommonMark §2.4: an escaped
//!   punctuation character is literal), so no emphasis, code span, link,
//!   image, raw HTML, entity, math or table pipe (`\|` also inside GFM
//!   tables) can start; values are never placed at the start of a line;
//! - GFM extended autolinks (`www.`, `http://`, `https://`, `mailto:`,
//!   bare e-mail addresses) are broken by a zero-width space after the `:`
//!   / `.` / `@` that would complete them;
//! - control characters (`\r`, `\n`, tabs, ESC, C1, bidi overrides) become
//!   `\u{…}` text ([`crate::term::sanitize`]), so a value stays on its line
//!   and table row.
//!
//! [`code`] is for values that are meant to be shown as code (hashes, key
//! ids, seeds): only plain `[0-9A-Za-z:]` text is put in a code span;
//! anything else goes through [`text`].

/// ASCII punctuation that can start Markdown syntax inside a line (the
/// values are never placed at the start of a line, where `-`, `+`, `.`
/// and `=` could also matter): these are backslash-escaped.
pub fn is_live(c: char) -> bool {
    c.is_ascii_punctuation()
        && !matches!(
            c,
            '-' | '.' | ',' | ':' | ';' | '/' | '?' | '=' | '\'' | '"' | '%' | '+' | '@'
        )
}

/// `s` as inert inline Markdown text.
pub fn text(s: &str) -> String {
    let clean = crate::term::sanitize(s);
    let mut out = String::with_capacity(clean.len() + 8);
    let chars: Vec<char> = clean.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        if is_live(c) {
            out.push('\\');
        }
        out.push(c);
        // Break GFM autolink triggers: "www.", "://" and "@".
        let breaks = match c {
            '@' => true,
            ':' => chars.get(i + 1) == Some(&'/') && chars.get(i + 2) == Some(&'/'),
            '.' => {
                i >= 3
                    && chars[i - 3..i]
                        .iter()
                        .collect::<String>()
                        .eq_ignore_ascii_case("www")
            }
            _ => false,
        };
        if breaks {
            out.push('\u{200B}');
        }
    }
    out
}

/// `s` as an inline code span if it is plain (`[0-9A-Za-z:]`), else as
/// [`text`].
pub fn code(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == ':') {
        format!("`{s}`")
    } else {
        text(s)
    }
}

/// A margin in scientific notation with 4 significant digits, never
/// rounded to 0 (`1.053e-7`, `-1.9e-5`); exactly 0 is `0`.
pub fn sci(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let s = format!("{x:.3e}");
    // Trim trailing zeros of the mantissa: 1.500e-3 -> 1.5e-3.
    match s.split_once('e') {
        Some((m, e)) if m.contains('.') => {
            let m = m.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{e}")
        }
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn margins_are_never_rounded_to_zero() {
        assert_eq!(sci(1.0534643113402353e-7), "1.053e-7");
        assert_eq!(sci(-1.9e-5), "-1.9e-5");
        assert_eq!(sci(0.9879637633699879), "9.88e-1");
        assert_eq!(sci(0.0), "0");
        assert_ne!(sci(-1e-300), "0");
    }
}
