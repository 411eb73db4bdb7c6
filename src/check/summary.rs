//! UNTRUSTED. Summaries of a check for the commands' output and exit codes:
//! the overall outcome of a report ([`CheckReport::overall`]) and the worst
//! side condition ([`worst`]). They only read the kernel's verdicts; no
//! trusted file names this one.

use serde::Serialize;

use super::model::Verdict;
use super::report::CheckReport;
use super::side::{SideConditions, Status};

/// Overall outcome: refuted if any obligation is, else inconclusive if any
/// is, else certified.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Overall {
    /// Every obligation certified.
    Certified,
    /// At least one refuted.
    Refuted,
    /// None refuted, at least one inconclusive.
    Inconclusive,
}

impl CheckReport {
    /// The overall outcome.
    pub fn overall(&self) -> Overall {
        if self
            .results
            .iter()
            .any(|r| matches!(r.verdict, Verdict::Refuted(_)))
        {
            Overall::Refuted
        } else if self
            .results
            .iter()
            .any(|r| matches!(r.verdict, Verdict::Inconclusive(_)))
        {
            Overall::Inconclusive
        } else {
            Overall::Certified
        }
    }
}

/// The worst status of all side conditions: fails, then undecided, then
/// holds.
pub fn worst(all: &[SideConditions]) -> Status {
    all.iter()
        .flat_map(|s| {
            [
                s.input.as_ref().map(|i| i.status),
                s.sampling.as_ref().map(|h| h.status),
            ]
        })
        .flatten()
        .fold(Status::Holds, |w, s| match (w, s) {
            (Status::Fails, _) | (_, Status::Fails) => Status::Fails,
            (Status::Undecided, _) | (_, Status::Undecided) => Status::Undecided,
            _ => Status::Holds,
        })
}
