//! The regressions directory: counterexamples kept to be re-run first by
//! every campaign, as `proptest-regressions/` keeps failing seeds.
//!
//! ## Layout
//! ```text
//! regressions/                      (--regressions DIR; default ./regressions)
//!   <scenario name>/                (characters other than A–Z a–z 0–9 - _ . as _)
//!     <agent>-<key>.json            (a tubecert-counterexample/v1 file)
//! ```
//! `<key>` is the first 12 hex digits of the SHA-256 of the canonical JSON of
//! the case `{agent, initial_errors, gains, program}`, so the same case has
//! one file whichever plan it was found on, and a case found again on
//! another plan replaces its file with the run on the new plan (the case is
//! kept; only the recorded trace and hashes change). Commit the directory:
//! the next campaign on the scenario re-runs every file in it first.
//!
//! ## Re-running
//! A regression is re-run as a case of its agent on the **current** tube:
//! the recorded initial errors, gains and disturbance program (not the
//! recorded trace, which belongs to the tube it was found on), with the
//! current simulation settings. It is
//! - `passed` if the agent stays in its tube, `failed` if it leaves it
//!   (the campaign is falsified, exit 1, and the failing run is saved on
//!   this plan);
//! - `skipped`, with the reason, if the scenario has no such agent or the
//!   case does not fit it (another number of components, gains outside the
//!   model's range, a program the campaign could not draw);
//! - `unfinished` if the time limit ended it or its substep budget ran out.
//!
//! Files are read in name order, one at a time, at most [`MAX_REGRESSIONS`]
//! per scenario and each as any counterexample file (strict JSON, at most
//! 64 MiB); only the case is kept once read. A file that does not read is
//! bad input (exit 2, named).

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use super::adversary::{CaseInput, Mode};
use super::counterexample::{Counterexample, Origin};
use super::report::{FailureSummary, RegressionRecord, RegressionStatus};
use super::{finite, AgentSetup, FalsifyError};
use crate::scenario::Scenario;

/// The default regressions directory (relative to the working directory).
pub const DEFAULT_DIR: &str = "regressions";

/// Most regression files re-run for one scenario.
pub const MAX_REGRESSIONS: usize = 256;

/// The reason of a regression ended by the time limit.
pub const TIME_LIMIT_REASON: &str = "ended by the time limit";

/// Most pieces in a regression's disturbance program.
pub const MAX_PROGRAM_PIECES: usize = 4096;

/// A regression file, read.
#[derive(Debug, Clone, PartialEq)]
pub struct Regression {
    /// Its file name.
    pub file: String,
    /// SHA-256 of its bytes.
    pub sha256: String,
    /// The agent.
    pub agent: String,
    /// Where it came from.
    pub origin: Origin,
    /// The case.
    pub input: CaseInput,
}

/// `s` as a file or directory name: ASCII letters, digits, `-`, `_` and
/// `.` kept, anything else `_`; never empty, `.` or `..`.
pub fn clean_name(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.chars().all(|c| c == '.') {
        out.replace('.', "_") + "_"
    } else {
        out
    }
}

/// The directory of `scenario`'s regressions under `root`.
pub fn scenario_dir(root: &Path, scenario: &str) -> PathBuf {
    root.join(clean_name(scenario))
}

/// The key of a case (see the module documentation).
pub fn case_key(agent: &str, input: &CaseInput) -> String {
    #[derive(Serialize)]
    struct Key<'a> {
        agent: &'a str,
        initial_errors: &'a [f64],
        gains: &'a [f64],
        program: &'a [super::adversary::Piece],
    }
    let value = serde_json::to_value(Key {
        agent,
        initial_errors: &input.e0,
        gains: &input.gains,
        program: &input.program,
    })
    .expect("a case serialises");
    super::json_sha256(&value)[..12].to_string()
}

/// The file a counterexample is kept in under `root`.
pub fn file_of(root: &Path, cx: &Counterexample) -> PathBuf {
    scenario_dir(root, &cx.scenario).join(format!(
        "{}-{}.json",
        clean_name(&cx.agent),
        case_key(&cx.agent, &cx.input())
    ))
}

/// Keeps `cx` in the regressions directory `root` (created if needed) and
/// returns its path. A file with the same bytes is left as it is; another
/// file of the same case is replaced (the run on this plan). The file is
/// claimed among the command's `outputs` first ([`crate::output`]).
pub fn save(
    root: &Path,
    cx: &Counterexample,
    outputs: &mut crate::output::Outputs,
) -> Result<PathBuf, crate::output::OutputError> {
    let path = file_of(root, cx);
    let text = cx.to_json_string();
    if std::fs::read(&path).is_ok_and(|old| old == text.as_bytes()) {
        return Ok(path);
    }
    crate::output::create_dir(root)?;
    crate::output::create_dir(&scenario_dir(root, &cx.scenario))?;
    outputs.claim("a regression (counterexample)", &path)?;
    crate::output::write(&path, text)?;
    Ok(path)
}

/// Reads the regressions of `scenario` under `root`, in file-name order
/// (none if its directory does not exist).
pub fn load(root: &Path, scenario: &Scenario) -> Result<Vec<Regression>, FalsifyError> {
    let dir = scenario_dir(root, &scenario.name);
    let bad = |m: String| FalsifyError::Counterexample(m);
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(bad(format!("regressions {}: {e}", dir.display()))),
    };
    let mut names = Vec::new();
    for e in entries {
        let e = e.map_err(|e| bad(format!("regressions {}: {e}", dir.display())))?;
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".json") && !name.starts_with('.') && e.path().is_file() {
            names.push(name);
            if names.len() > MAX_REGRESSIONS {
                return Err(bad(format!(
                    "regressions {}: more than {MAX_REGRESSIONS} files",
                    dir.display()
                )));
            }
        }
    }
    names.sort();
    let mut out = Vec::with_capacity(names.len());
    for file in names {
        let path = dir.join(&file);
        let bytes = crate::input::read_bytes(&path, crate::json::MAX_JSON_BYTES as u64)
            .map_err(|e| bad(format!("regression {e}")))?;
        let text = std::str::from_utf8(&bytes)
            .map_err(|_| bad(format!("regression {}: not UTF-8", path.display())))?;
        let cx = Counterexample::from_json_str(text)
            .map_err(|e| bad(format!("regression {}: {e}", path.display())))?;
        out.push(Regression {
            sha256: crate::canonical::sha256_hex(&bytes),
            agent: cx.agent.clone(),
            origin: Origin {
                seed: cx.seed,
                case: cx.case,
                adversary: cx.adversary,
            },
            input: cx.input(),
            file,
        });
    }
    Ok(out)
}

/// Why `input` is not a case of the agent `s` could run, if it is not.
fn misfit(s: &AgentSetup, input: &CaseInput) -> Option<String> {
    let n = s.state_dim();
    if input.e0.len() != n {
        return Some(format!(
            "{} initial errors, the agent has {n} controlled components",
            input.e0.len()
        ));
    }
    if input.e0.iter().any(|e| !(e.is_finite() && e.abs() < 1.0)) {
        return Some("an initial error outside (-1, 1)".into());
    }
    match s.space(super::adversary::AdversaryKind::All).gain_bounds {
        Some((lo, hi))
            if input.gains.len() != s.tube.dim()
                || input.gains.iter().any(|g| !(*g >= lo && *g <= hi)) =>
        {
            return Some(format!(
                "gains {:?} outside the model's range [{lo}, {hi}] per dimension",
                input.gains
            ));
        }
        None if !input.gains.is_empty() => {
            return Some("gains for a model without drawn gains".into())
        }
        _ => {}
    }
    if input.program.len() > MAX_PROGRAM_PIECES {
        return Some(format!(
            "a program of {} pieces (at most {MAX_PROGRAM_PIECES})",
            input.program.len()
        ));
    }
    for (i, p) in input.program.iter().enumerate() {
        let fits = p.duration.is_finite()
            && p.duration >= 0.0
            && match &p.mode {
                Mode::Constant(f) => f.len() == n && f.iter().all(|x| x.abs() <= 1.0),
                Mode::PushOut => true,
                Mode::Chatter { signs, period } => {
                    signs.len() == n
                        && signs.iter().all(|x| x.abs() <= 1.0)
                        && period.is_finite()
                        && *period > 0.0
                }
            };
        if !fits {
            return Some(format!("program piece {i} does not fit the agent"));
        }
    }
    s.plant(&input.gains).err().map(|e| e.to_string())
}

/// What re-running one regression gave, with the failing run recorded.
fn rerun(
    scenario: &Scenario,
    hashes: (&str, &str),
    setups: &[AgentSetup],
    g: &Regression,
    deadline: Option<std::time::Instant>,
) -> RegressionRecord {
    let mut record = RegressionRecord {
        file: g.file.clone(),
        sha256: g.sha256.clone(),
        agent: g.agent.clone(),
        status: RegressionStatus::Skipped,
        reason: None,
        margin: None,
        violation: None,
        counterexample_file: None,
        counterexample: None,
    };
    let Some(s) = setups.iter().find(|s| s.agent.name == g.agent) else {
        record.reason = Some("no such agent in the scenario".into());
        return record;
    };
    if let Some(why) = misfit(s, &g.input) {
        record.reason = Some(format!("the case does not fit the agent: {why}"));
        return record;
    }
    let r = match s.run_until(&g.input, deadline) {
        Ok(r) => r,
        Err(e) => {
            record.reason = Some(e);
            return record;
        }
    };
    if r.interrupted || (r.stalled && r.violation.is_none()) {
        record.status = RegressionStatus::Unfinished;
        record.reason = Some(
            if r.interrupted {
                TIME_LIMIT_REASON
            } else {
                "its substep budget ran out"
            }
            .into(),
        );
        return record;
    }
    record.margin = Some(r.margin());
    let Some(v) = r.violation else {
        record.status = RegressionStatus::Passed;
        return record;
    };
    record.status = RegressionStatus::Failed;
    record.violation = Some(FailureSummary {
        case: g.origin.case,
        t: v.t,
        dim: v.dim,
        e: finite(v.e),
    });
    if let Ok((run, trace)) = s.run_recorded(&g.input) {
        record.counterexample = Some(Counterexample::new(
            scenario, hashes.0, hashes.1, s, g.origin, &g.input, &run, trace,
        ));
    }
    record
}

/// Re-runs every regression on the agents `setups` (in parallel, results in
/// file order); `hashes` are the scenario's and the plan's SHA-256.
pub fn run(
    scenario: &Scenario,
    hashes: (&str, &str),
    setups: &[AgentSetup],
    regressions: &[Regression],
    deadline: Option<std::time::Instant>,
) -> Vec<RegressionRecord> {
    regressions
        .par_iter()
        .with_max_len(1)
        .map(|g| rerun(scenario, hashes, setups, g, deadline))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_safe_file_names() {
        assert_eq!(clean_name("head-on-swap"), "head-on-swap");
        assert_eq!(clean_name("a/b c"), "a_b_c");
        assert_eq!(clean_name(".."), "___");
        assert_eq!(clean_name(""), "_");
        assert_eq!(clean_name("é"), "_");
    }

    #[test]
    fn a_case_key_depends_on_the_case_only() {
        let input = CaseInput {
            e0: vec![0.5, -0.25],
            gains: vec![],
            program: vec![super::super::adversary::Piece {
                duration: 1.0,
                mode: Mode::PushOut,
            }],
        };
        let k = case_key("west", &input);
        assert_eq!(k.len(), 12);
        assert_eq!(k, case_key("west", &input.clone()));
        assert_ne!(k, case_key("east", &input));
        let mut other = input.clone();
        other.e0[0] = 0.5000001;
        assert_ne!(k, case_key("west", &other));
    }
}
