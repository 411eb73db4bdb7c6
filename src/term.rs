//! Text bound for a terminal or a log: one sanitizer for every string that
//! came from a file (names, paths, messages), so that a crafted name cannot
//! move the cursor, recolour, clear or overwrite a line (e.g. print a fake
//! "verified" over a REJECTED line).
//!
//! [`sanitize`] replaces every control character — C0 (including `\r`,
//! `\n`, `\t` and ESC), DEL, C1, and the Unicode bidirectional overrides and
//! isolates (U+202A–U+202E, U+2066–U+2069), which reorder what is displayed —
//! by its `\u{…}` escape. Everything else is kept. [`sanitize_lines`] does
//! the same but keeps line feeds and tabs, for multi-line text (human
//! summaries, JUnit details). [`truncate`] caps a string at a number of
//! characters, marking the cut.
//!
//! Every line for people that the CLI prints goes through [`outln!`],
//! [`out!`] or [`errln!`] (`println!`, `print!` and `eprintln!` with
//! [`sanitize_lines`] applied to the whole text), and the JUnit writer and
//! GitHub annotations use the same functions: no name, path or message from
//! a file reaches a terminal, a CI log or a CI report raw. Machine outputs
//! (`--format json`, a scenario printed by `gen`) are printed as they are.

use std::borrow::Cow;

/// Whether `c` must not reach a terminal raw.
pub fn is_unsafe(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// Whether `c` must not reach a terminal raw within multi-line text: an
/// unsafe character ([`is_unsafe`]) other than a line feed or a tab.
pub fn is_unsafe_in_lines(c: char) -> bool {
    is_unsafe(c) && !matches!(c, '\n' | '\t')
}

/// `s` with every unsafe character ([`is_unsafe`]) written as `\u{XX}`.
pub fn sanitize(s: &str) -> String {
    sanitize_cow(s).into_owned()
}

/// As [`sanitize`], borrowing when nothing needs to change.
pub fn sanitize_cow(s: &str) -> Cow<'_, str> {
    escape_where(s, is_unsafe)
}

/// As [`sanitize`], but line feeds and tabs are kept: for text of several
/// lines.
pub fn sanitize_lines(s: &str) -> Cow<'_, str> {
    escape_where(s, is_unsafe_in_lines)
}

fn escape_where(s: &str, unsafe_: impl Fn(char) -> bool) -> Cow<'_, str> {
    if !s.chars().any(&unsafe_) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if unsafe_(c) {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

/// At most `max` characters of `s`; a longer string is cut and ends in
/// `… (N more characters)`.
pub fn truncate(s: &str, max: usize) -> String {
    match s.char_indices().nth(max) {
        None => s.to_string(),
        Some((cut, _)) => {
            let more = s[cut..].chars().count();
            format!("{}… ({more} more characters)", &s[..cut])
        }
    }
}

/// `println!` for people: the text through [`sanitize_lines`].
macro_rules! outln {
    ($($arg:tt)*) => {
        ::std::println!("{}", $crate::term::sanitize_lines(&::std::format!($($arg)*)))
    };
}
pub(crate) use outln;

/// `print!` for people: the text through [`sanitize_lines`].
macro_rules! out {
    ($($arg:tt)*) => {
        ::std::print!("{}", $crate::term::sanitize_lines(&::std::format!($($arg)*)))
    };
}
pub(crate) use out;

/// `eprintln!` for people: the text through [`sanitize_lines`].
macro_rules! errln {
    ($($arg:tt)*) => {
        ::std::eprintln!("{}", $crate::term::sanitize_lines(&::std::format!($($arg)*)))
    };
}
pub(crate) use errln;

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn control_characters_are_escaped() {
        assert_eq!(
            sanitize("a\rverified\x1b[2K\u{202e}b"),
            "a\\u{d}verified\\u{1b}[2K\\u{202e}b"
        );
        assert_eq!(sanitize("robot-1 ünïcode"), "robot-1 ünïcode");
        assert_eq!(sanitize("\u{9b}31m\u{7f}"), "\\u{9b}31m\\u{7f}");
    }

    #[test]
    fn lines_keep_line_feeds_and_tabs_only() {
        assert_eq!(
            sanitize_lines("a\n\tb\r\u{2066}c\u{202e}\n"),
            "a\n\tb\\u{d}\\u{2066}c\\u{202e}\n"
        );
    }

    #[test]
    fn truncation_counts_characters() {
        assert_eq!(truncate("abc", 3), "abc");
        assert_eq!(truncate("abcdé", 2), "ab… (3 more characters)");
    }

    proptest! {
        #[test]
        fn sanitized_text_has_no_unsafe_character(s in any::<String>()) {
            let t = sanitize(&s);
            prop_assert!(!t.chars().any(is_unsafe));
            if !s.chars().any(is_unsafe) {
                prop_assert_eq!(t, s);
            }
        }
    }
}
