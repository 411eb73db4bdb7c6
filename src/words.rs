//! Counted nouns for user output: "1 obstacle", "2 obstacles".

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
    #[test]
    fn singular_and_plural() {
        assert_eq!(super::count(1u32, "obstacle"), "1 obstacle");
        assert_eq!(super::count(0u32, "obstacle"), "0 obstacles");
        assert_eq!(super::count(2u64, "agent"), "2 agents");
    }
}
