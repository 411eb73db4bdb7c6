//! The validator's record of a file's issues ([`Ctx`]), and its checks of
//! single values: finite, positive and non-negative numbers, vectors of the
//! scenario's dimension, boxes, names. Every check names the field path.

use std::collections::HashSet;

use super::error::Issue;
use super::limits::{MAX_ISSUES, MAX_NAME_LEN};
use super::model::Aabb;
use super::raw::{RawBox, RawVector};

/// The issues of one file, each listed once, at most [`MAX_ISSUES`] of them.
pub(super) struct Ctx {
    pub(super) issues: Vec<Issue>,
    seen: HashSet<(String, String)>,
    /// Issues not listed because [`MAX_ISSUES`] were listed already.
    pub(super) suppressed: usize,
    /// More issues exist than were counted (a search that stops early:
    /// the overlapping start or target sets of a hostile file).
    pub(super) uncounted: bool,
}

impl Ctx {
    pub(super) fn new() -> Ctx {
        Ctx {
            issues: Vec::new(),
            seen: HashSet::new(),
            suppressed: 0,
            uncounted: false,
        }
    }

    pub(super) fn fail(&mut self, path: impl Into<String>, rule: impl Into<String>) {
        let issue = Issue {
            path: path.into(),
            rule: rule.into(),
        };
        // One bad value in [defaults] is reported once, not once per agent.
        if self
            .seen
            .contains(&(issue.path.clone(), issue.rule.clone()))
        {
            return;
        }
        if self.issues.len() >= MAX_ISSUES {
            self.suppressed += 1;
            return;
        }
        self.seen.insert((issue.path.clone(), issue.rule.clone()));
        self.issues.push(issue);
    }

    /// The issues, with a last one counting those not listed.
    pub(super) fn finish(mut self) -> Vec<Issue> {
        if self.suppressed > 0 || self.uncounted {
            let at_least = if self.uncounted { "at least " } else { "" };
            self.issues.push(Issue {
                path: String::new(),
                rule: format!(
                    "... and {at_least}{} more issues (only the first {MAX_ISSUES} are listed)",
                    self.suppressed + usize::from(self.uncounted)
                ),
            });
        }
        self.issues
    }

    /// `ok`; when it is false, the issue at `path` that `x` must `what`.
    fn require(&mut self, path: &str, ok: bool, what: &str, x: f64) -> bool {
        if !ok {
            self.fail(path, format!("must {what}, found {x}"));
        }
        ok
    }

    pub(super) fn finite(&mut self, path: &str, x: f64) -> bool {
        self.require(path, x.is_finite(), "be a finite number", x)
    }

    pub(super) fn positive(&mut self, path: &str, x: f64) -> bool {
        self.finite(path, x) && self.require(path, x > 0.0, "be positive", x)
    }

    pub(super) fn non_negative(&mut self, path: &str, x: f64) -> bool {
        self.finite(path, x) && self.require(path, x >= 0.0, "not be negative", x)
    }

    pub(super) fn vector(&mut self, path: &str, v: &[f64], dim: usize) -> bool {
        if v.len() != dim {
            return self.wrong_dimension(path, v.len(), dim);
        }
        let mut ok = true;
        for (k, &x) in v.iter().enumerate() {
            ok &= self.finite(&format!("{path}[{k}]"), x);
        }
        ok
    }

    /// A vector of `n` entries where `dim` are needed (always `false`).
    pub(super) fn wrong_dimension(&mut self, path: &str, n: usize, dim: usize) -> bool {
        self.fail(
            path,
            format!("wrong dimension: has {n} entries, the scenario has dimension {dim}"),
        );
        false
    }

    /// A point as written, of `dim` finite entries.
    pub(super) fn point(&mut self, path: &str, v: &RawVector, dim: usize) -> bool {
        if v.len() != dim {
            return self.wrong_dimension(path, v.len(), dim);
        }
        self.vector(path, v.kept(), dim)
    }

    pub(super) fn aabb(&mut self, path: &str, b: &RawBox, dim: usize) -> Option<Aabb> {
        let ok_lo = self.point(&format!("{path}.lo"), &b.lo, dim);
        let ok_hi = self.point(&format!("{path}.hi"), &b.hi, dim);
        let (lo, hi) = (b.lo.kept(), b.hi.kept());
        if !(ok_lo && ok_hi) {
            return None;
        }
        let mut ok = true;
        for k in 0..dim {
            if lo[k] > hi[k] {
                self.fail(
                    format!("{path}.hi[{k}]"),
                    format!(
                        "lo > hi: lo[{k}] = {} is greater than hi[{k}] = {}",
                        lo[k], hi[k]
                    ),
                );
                ok = false;
            }
        }
        ok.then(|| Aabb {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
        })
    }

    /// The name of the `what` (agent, obstacle) at `p`: valid, and not that
    /// of an earlier one of its list (`repeated`).
    pub(super) fn name(&mut self, p: &str, what: &str, name: &str, repeated: bool) {
        let path = format!("{p}.name");
        if !super::normal::valid_name(name) {
            self.fail(
                &path,
                format!(
                    "invalid name {name:?}: use 1 to {MAX_NAME_LEN} characters from A-Z a-z 0-9 _ - ., starting with a letter or digit"
                ),
            );
        }
        if repeated {
            self.fail(path, format!("duplicate {what} name {name:?}"));
        }
    }
}

/// The indices of the names that an earlier one repeats.
pub(super) fn repeated<'a>(names: impl Iterator<Item = &'a str>) -> HashSet<usize> {
    let mut seen = HashSet::new();
    (names.enumerate())
        .filter(|&(_, name)| !seen.insert(name))
        .map(|(i, _)| i)
        .collect()
}
