//! Text bound for a terminal or a log: one sanitizer for every string that
//! came from a file (names, paths, messages), so that a crafted name cannot
//! move the cursor, recolour, clear or overwrite a line (e.g. print a fake
//! "verified" over a REJECTED line).
//!
//! [`sanitize`] replaces every control character — C0 (including `\r`,
//! `\n`, `\t` and ESC), DEL, C1, and the Unicode bidirectional overrides and
//! isolates (U+202A–U+202E, U+2066–U+2069), which reorder what is displayed —
//! by its `\u{…}` escape. Everything else is kept. [`truncate`] caps a
//! string at a number of characters, marking the cut.

use std::borrow::Cow;

/// Whether `c` must not reach a terminal raw.
pub fn is_unsafe(c: char) -> bool {
    c.is_control() || matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}')
}

/// `s` with every unsafe character ([`is_unsafe`]) written as `\u{XX}`.
pub fn sanitize(s: &str) -> String {
    sanitize_cow(s).into_owned()
}

/// As [`sanitize`], borrowing when nothing needs to change.
pub fn sanitize_cow(s: &str) -> Cow<'_, str> {
    if !s.chars().any(is_unsafe) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if is_unsafe(c) {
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
