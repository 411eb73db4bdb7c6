//! Words and numbers for user output: counted nouns ("1 obstacle", "2
//! obstacles") and the one way a number is written in a message for people
//! ([`number`], [`decimals`]): plain where that is short, scientific where
//! plain would run to hundreds of digits (`1e-300`, not 300 zeros; `1e308`,
//! not 309 digits).

/// Plain notation holds these magnitudes; others are written scientific.
const PLAIN: std::ops::Range<f64> = 1e-4..1e15;

/// `x` in the shortest digits that read back as the same double, plain
/// (`0.25`, `41.5`) for `1e-4 ≤ |x| < 1e15` and zero, scientific otherwise
/// (`1e-300`, `1.7976931348623157e308`); `inf`, `-inf`, `NaN` as Rust
/// writes them. At most 24 characters.
pub fn number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() || PLAIN.contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `x` with `places` decimals as `{:.N}` writes it, where that is short and
/// keeps a significant digit: scientific with `places` decimals in the
/// mantissa when `|x| ≥ 1e15` or `0 < |x| < 10^-places` (`1.0000e308`,
/// `1.2346e-9`, where `{:.4}` would give 309 digits or `0.0000`).
pub fn decimals(x: f64, places: usize) -> String {
    let small = 10f64.powi(-(places.min(300) as i32));
    if x.is_finite() && x != 0.0 && (x.abs() >= PLAIN.end || x.abs() < small) {
        format!("{x:.places$e}")
    } else {
        format!("{x:.places$}")
    }
}

/// `n word` with the plural `words` unless `n == 1` (regular plurals only).
pub fn count(n: impl Into<u64>, word: &str) -> String {
    let n = n.into();
    format!("{n} {}", noun(n, word))
}

/// `word`, or `words` unless `n == 1`.
pub fn noun(n: u64, word: &str) -> String {
    if n == 1 {
        word.to_string()
    } else {
        format!("{word}s")
    }
}

#[cfg(test)]
mod tests {
    use super::{decimals, number};

    #[test]
    fn numbers_are_short_at_every_magnitude() {
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(41.5), "41.5");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(1e-300), "1e-300");
        assert_eq!(number(-1.25e-300), "-1.25e-300");
        assert_eq!(number(f64::MAX), "1.7976931348623157e308");
        assert_eq!(number(1e15), "1e15");
        assert_eq!(number(f64::INFINITY), "inf");
        for x in [
            f64::MIN_POSITIVE,
            5e-324,
            -f64::MAX,
            1e300,
            123456.789,
            1e-5,
        ] {
            let t = number(x);
            assert!(t.len() <= 24, "{t}");
            assert_eq!(t.parse::<f64>().unwrap(), x, "{t} reads back");
        }
        assert_eq!(decimals(0.123456, 4), "0.1235");
        assert_eq!(decimals(0.0, 4), "0.0000");
        assert_eq!(decimals(1e308, 4), "1.0000e308");
        assert_eq!(decimals(-1.23456e-9, 4), "-1.2346e-9");
        assert_eq!(decimals(12.5, 1), "12.5");
        assert!(decimals(f64::MAX, 6).len() < 20);
    }

    #[test]
    fn singular_and_plural() {
        assert_eq!(super::count(1u32, "obstacle"), "1 obstacle");
        assert_eq!(super::count(0u32, "obstacle"), "0 obstacles");
        assert_eq!(super::count(2u64, "agent"), "2 agents");
    }
}
