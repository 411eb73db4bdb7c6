//! Measuring the benchmarks' own process: CPU time and peak resident
//! memory (Linux `/proc`). Benchmark tooling, included with `#[path]`.

#![allow(dead_code)]

/// CPU time of the whole process (all threads) in seconds, from
/// `/proc/self/stat` (user + system, clock ticks of 10 ms); 0 elsewhere.
/// The machine is shared: CPU time tells what the run costs when wall time
/// is inflated by other load.
pub fn process_cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    // fields 14 and 15 of stat (utime, stime) are 11 and 12 after the name
    (ticks(11) + ticks(12)) / 100.0
}

/// Peak resident memory (VmHWM) in MB since the start or the last
/// [`reset_peak`].
pub fn peak_mb() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<f64>().ok())
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Resets VmHWM to the current resident memory (Linux ≥ 4.0).
pub fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// The fastest of `reps` runs (at least one), by `secs`.
pub fn best_of<T>(reps: usize, mut run: impl FnMut() -> T, secs: impl Fn(&T) -> f64) -> T {
    let mut best = run();
    for _ in 1..reps {
        let r = run();
        if secs(&r) < secs(&best) {
            best = r;
        }
    }
    best
}
