//! The benchmarks' command lines: `--flag VALUE` pairs and bare switches.
//! Benchmark tooling, included with `#[path]`.

#![allow(dead_code)]

/// `args` (the program name left out) as `(flag, value)` pairs in order: a
/// flag named in `switches` takes no value (its value is empty), any other
/// takes the next argument (empty when the line ends there).
pub fn flags(args: &[String], switches: &[&str]) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = if switches.contains(&flag.as_str()) {
            String::new()
        } else {
            it.next().cloned().unwrap_or_default()
        };
        out.push((flag.clone(), value));
    }
    out
}

/// A comma-separated list.
pub fn list(value: &str) -> Vec<String> {
    value.split(',').map(String::from).collect()
}
