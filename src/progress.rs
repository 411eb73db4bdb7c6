//! Progress of long work on standard error: the one progress helper of the
//! crate (`falsify`, `certify`, `gate`, `plan`).
//!
//! A [`Progress`] follows one command through its phases (planning,
//! checking, the falsification campaign, …), each with an optional count of
//! work items:
//!
//! - on a terminal it is an [`indicatif`] bar (a spinner for a phase
//!   without a count), redrawn in place and cleared at the end;
//! - elsewhere (CI logs) a line `COMMAND: PHASE: DONE/TOTAL cases (P%),
//!   NOTE, E s elapsed, about L s left` is printed by a ticker thread **at
//!   most once every [`LOG_INTERVAL`]** while the phase runs, so a short run
//!   prints nothing and a long one a line per interval; the command's own
//!   summary says how it ended.
//!
//! Updates are lock-free (`set_done` is an atomic store), so campaign
//! workers report every case. Names in phases (scenario names) are passed
//! through the terminal sanitizer ([`crate::term`]).

use std::io::{IsTerminal as _, Write as _};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Between two progress lines in a log.
pub const LOG_INTERVAL: Duration = Duration::from_secs(5);

/// A command's progress (see the module documentation). Cheap to share by
/// reference between threads.
pub struct Progress {
    inner: Option<Arc<Inner>>,
    ticker: Option<(mpsc::Sender<()>, std::thread::JoinHandle<()>)>,
}

struct Inner {
    command: String,
    bar: Option<ProgressBar>,
    phase: Mutex<Phase>,
    done: AtomicU64,
    /// Failures so far (campaigns), shown in the note.
    failures: AtomicU64,
    counting_failures: AtomicBool,
    /// Where a search stands ([`Progress::stand`]), shown instead of an
    /// estimate of the time left.
    note: Mutex<Option<String>>,
}

struct Phase {
    name: String,
    unit: String,
    total: Option<u64>,
    start: Instant,
}

impl Progress {
    /// Progress for `command`; `enabled: false` (`--quiet`) makes every
    /// call a no-op. A bar when standard error is a terminal, else lines.
    pub fn start(command: &str, enabled: bool) -> Progress {
        Progress::with_target(command, enabled, std::io::stderr().is_terminal())
    }

    fn with_target(command: &str, enabled: bool, terminal: bool) -> Progress {
        if !enabled {
            return Progress {
                inner: None,
                ticker: None,
            };
        }
        let bar = terminal.then(|| {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            b.enable_steady_tick(Duration::from_millis(200));
            b
        });
        let inner = Arc::new(Inner {
            command: crate::term::sanitize(command),
            bar,
            phase: Mutex::new(Phase {
                name: String::new(),
                unit: String::new(),
                total: None,
                start: Instant::now(),
            }),
            done: AtomicU64::new(0),
            failures: AtomicU64::new(0),
            counting_failures: AtomicBool::new(false),
            note: Mutex::new(None),
        });
        let ticker = (!terminal).then(|| {
            let (tx, rx) = mpsc::channel::<()>();
            let me = Arc::clone(&inner);
            let handle = std::thread::spawn(move || {
                // Woken by the interval, or ended by the sender's drop.
                while let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(LOG_INTERVAL) {
                    if let Some(line) = me.line() {
                        let _ = writeln!(std::io::stderr().lock(), "{line}");
                    }
                }
            });
            (tx, handle)
        });
        Progress {
            inner: Some(inner),
            ticker,
        }
    }

    /// Starts a phase: `name` (e.g. `checking head-on-swap`), with `total`
    /// items of `unit` (`case`) if counted.
    pub fn phase(&self, name: &str, total: Option<u64>, unit: &str) {
        let Some(inner) = &self.inner else { return };
        let name = crate::term::sanitize(name);
        inner.done.store(0, Ordering::Relaxed);
        inner.counting_failures.store(false, Ordering::Relaxed);
        inner.failures.store(0, Ordering::Relaxed);
        if let Ok(mut n) = inner.note.lock() {
            *n = None;
        }
        if let Some(bar) = &inner.bar {
            match total {
                Some(n) => {
                    bar.set_style(
                        ProgressStyle::with_template(
                            "{prefix} {bar:30} {pos}/{len} {msg} ({elapsed}, about {eta} left)",
                        )
                        .expect("a valid template"),
                    );
                    bar.set_length(n);
                }
                None => {
                    bar.set_style(
                        ProgressStyle::with_template("{prefix} {spinner} ({elapsed})")
                            .expect("a valid template"),
                    );
                    bar.unset_length();
                }
            }
            bar.set_position(0);
            bar.set_message(String::new());
            bar.set_prefix(format!("{}: {name}", inner.command));
        }
        if let Ok(mut p) = inner.phase.lock() {
            *p = Phase {
                name,
                unit: unit.to_string(),
                total,
                start: Instant::now(),
            };
        }
    }

    /// `done` items of the phase are finished (from any thread).
    pub fn set_done(&self, done: u64) {
        let Some(inner) = &self.inner else { return };
        inner.done.fetch_max(done, Ordering::Relaxed);
        if let Some(bar) = &inner.bar {
            bar.set_position(inner.done.load(Ordering::Relaxed));
        }
    }

    /// The phase has had `failures` failing items so far (shown in the line).
    pub fn set_failures(&self, failures: u64) {
        let Some(inner) = &self.inner else { return };
        inner.counting_failures.store(true, Ordering::Relaxed);
        inner.failures.store(failures, Ordering::Relaxed);
        if let Some(bar) = &inner.bar {
            bar.set_message(crate::words::count(failures, "failure"));
        }
    }

    /// Where a search stands: `done` of `total` items, a count that may go
    /// back (agents placed, when a pass restarts), and `note` (e.g. the
    /// conflicts left), shown instead of an estimate of the time left.
    pub fn stand(&self, done: u64, total: u64, note: &str) {
        let Some(inner) = &self.inner else { return };
        inner.done.store(done, Ordering::Relaxed);
        if let Ok(mut p) = inner.phase.lock() {
            p.total = Some(total);
        }
        let Ok(mut n) = inner.note.lock() else { return };
        let first = n.is_none();
        let note = crate::term::sanitize(note);
        if let Some(bar) = &inner.bar {
            if first {
                bar.set_style(
                    ProgressStyle::with_template("{prefix} {bar:30} {pos}/{len} {msg} ({elapsed})")
                        .expect("a valid template"),
                );
            }
            bar.set_length(total);
            bar.set_position(done);
            bar.set_message(note.clone());
        }
        *n = Some(note);
    }

    /// Runs `f` with the bar hidden (for a line printed mid-run).
    pub fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        match self.inner.as_ref().and_then(|i| i.bar.as_ref()) {
            Some(bar) => bar.suspend(f),
            None => f(),
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some((tx, handle)) = self.ticker.take() {
            drop(tx);
            let _ = handle.join();
        }
        if let Some(bar) = self.inner.as_ref().and_then(|i| i.bar.as_ref()) {
            bar.finish_and_clear();
        }
    }
}

impl Inner {
    /// The log line for the phase now, if one is running.
    fn line(&self) -> Option<String> {
        let p = self.phase.lock().ok()?;
        if p.name.is_empty() {
            return None;
        }
        let elapsed = p.start.elapsed().as_secs_f64();
        let mut line = format!("{}: {}", self.command, p.name);
        if let Some(total) = p.total {
            let done = self.done.load(Ordering::Relaxed).min(total);
            line.push_str(&format!(
                ": {done}/{total} {} ({}%)",
                crate::words::noun(total, &p.unit),
                done * 100 / total.max(1)
            ));
            if let Some(note) = self.note.lock().ok().and_then(|n| n.clone()) {
                line.push_str(&format!(", {note}, {elapsed:.1} s elapsed"));
                return Some(line);
            }
            if self.counting_failures.load(Ordering::Relaxed) {
                line.push_str(&format!(
                    ", {}",
                    crate::words::count(self.failures.load(Ordering::Relaxed), "failure")
                ));
            }
            line.push_str(&format!(", {elapsed:.1} s elapsed"));
            if done > 0 {
                let left = elapsed * (total - done) as f64 / done as f64;
                line.push_str(&format!(", about {left:.1} s left"));
            }
        } else {
            line.push_str(&format!(" ({elapsed:.1} s elapsed)"));
        }
        Some(line)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_lines_say_the_phase_its_count_and_failures() {
        let p = Progress::with_target("falsify", true, false);
        let inner = p.inner.as_ref().unwrap().clone();
        assert_eq!(inner.line(), None, "no phase yet");
        p.phase("campaign head-on-swap", Some(200), "case");
        p.set_done(50);
        p.set_failures(1);
        let line = inner.line().unwrap();
        assert!(
            line.starts_with("falsify: campaign head-on-swap: 50/200 cases (25%), 1 failure, "),
            "{line}"
        );
        assert!(line.contains("s left"), "{line}");
        p.phase("checking \u{1b}[2J", None, "");
        let line = inner.line().unwrap();
        assert!(line.starts_with("falsify: checking \\u{1b}[2J ("), "{line}");
        // Updates from another phase never go backwards.
        p.phase("campaign", Some(1), "case");
        p.set_done(1);
        p.set_done(0);
        assert!(inner.line().unwrap().contains(": 1/1 case (100%)"));
    }

    #[test]
    fn a_search_stands_with_a_count_that_goes_back_and_a_note() {
        let p = Progress::with_target("plan", true, false);
        let inner = p.inner.as_ref().unwrap().clone();
        p.phase("planning", Some(10), "agent");
        p.stand(7, 10, "2 conflicts left (portfolio)");
        p.stand(3, 10, "4 conflicts left (portfolio)");
        let line = inner.line().unwrap();
        assert!(
            line.starts_with("plan: planning: 3/10 agents (30%), 4 conflicts left (portfolio), "),
            "{line}"
        );
        assert!(
            line.ends_with(" s elapsed") && !line.contains("left,"),
            "{line}"
        );
        // A new phase drops the note.
        p.phase("writing", Some(1), "plan");
        assert!(!inner.line().unwrap().contains("conflicts"));
    }

    #[test]
    fn a_disabled_progress_does_nothing() {
        let p = Progress::with_target("gate", false, false);
        p.phase("x", Some(3), "case");
        p.set_done(2);
        assert!(p.inner.is_none() && p.ticker.is_none());
        assert_eq!(p.suspend(|| 7), 7);
    }
}
