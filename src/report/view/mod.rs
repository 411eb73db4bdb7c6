//! A lenient view of a certificate for presentation.
//!
//! The report reads the documented JSON format (docs/formats.md §3) from the
//! certificate's text without building a tree of it: the top level is a
//! struct of borrowed members (`&RawValue`, slices of the text), the
//! embedded scenario and plan are read from their text with the ordinary
//! strict readers (bounded lists), and the lists (obligations, side
//! conditions, falsification summaries and counterexamples, negotiation
//! turns) are read element by element, each into a small struct, keeping
//! only what the report shows: counts, the first rows of each table
//! ([`crate::report::MAX_TABLE_ROWS`]), the marks of the figures. The parts whose shape
//! belongs to other modules (obligation `detail` and `witness`, side
//! conditions, falsification summaries and counterexamples) are looked up
//! under plausible keys and otherwise shown generically; the few of them
//! the report shows become a [`Value`] each, of at most [`MAX_VALUE_BYTES`]
//! of text (a larger one is shown as its size): details and counterexamples
//! one at a time when shown, the rows a table needs together (side
//! conditions, summaries, settings) within [`VALUE_BUDGET`] in all. So memory stays a small multiple of the file whatever
//! its shape. A missing or unexpected field never makes the report fail: it
//! is shown as absent. Nothing here is verified — that is `tubecert
//! verify`'s job.

use std::collections::HashSet;

use serde_json::value::RawValue;
use serde_json::Value;

mod falsification;
mod negotiation;
mod obligations;
mod raw;
mod side;

use falsification::read_falsification;
pub(crate) use falsification::FalsView;
#[cfg(test)]
pub(crate) use falsification::MAX_MARGINS;
use negotiation::read_negotiation;
pub(crate) use negotiation::{
    NegView, RepairView, UploadedView, MAX_QUIET_ROUNDS, MAX_UPLOADED_LISTED,
};
pub(crate) use obligations::{NamedBox, ObView, Obligations, MAX_KINDS};
use raw::*;
#[cfg(test)]
pub(crate) use raw::{get_str, MAX_EVENTS, MAX_VALUE_BYTES, VALUE_BUDGET};
#[cfg(test)]
pub(crate) use side::bad_status;
use side::read_side_conditions;
pub(crate) use side::SideView;

use crate::plan::Plan;
use crate::scenario::{self, Scenario, Syntax};

/// Everything the report shows, as far as it could be read. Borrows the
/// certificate's text.
pub(crate) struct CertView<'a> {
    pub format: Option<String>,
    pub tool: Option<String>,
    pub issued_at: Option<String>,
    pub verdict: String,
    pub scenario_sha256: Option<String>,
    pub plan_sha256: Option<String>,
    pub scenario: Result<Scenario, String>,
    pub plan: Result<Plan, String>,
    pub negotiation: Option<NegView>,
    pub checker_settings: Option<Value>,
    pub obligations: Obligations<'a>,
    pub side_conditions: SideView,
    pub falsification: Option<FalsView<'a>>,
    pub signature: Option<SigView>,
}

/// `signature {alg, key_id, value}`.
pub(crate) struct SigView {
    pub alg: Option<String>,
    pub key_id: Option<String>,
    pub value: Option<String>,
}

// ---- Values (small parts only) ----

impl<'a> CertView<'a> {
    /// Reads what it can from checked JSON text (`json::check_strict`);
    /// fails only if it is not a JSON object or declares a format that is
    /// not a tubecert certificate.
    pub fn read(text: &'a str) -> Result<CertView<'a>, String> {
        let not_object = || "a certificate is a JSON object".to_string();
        if !text.trim_start().starts_with('{') {
            return Err(not_object());
        }
        let top: Top<'a> = serde_json::from_str(text).map_err(|_| not_object())?;
        let format = raw_str(top.format);
        if let Some(f) = &format {
            if !f.starts_with("tubecert-certificate/") {
                return Err(format!("format {f:?} is not a tubecert certificate"));
            }
        }
        let tool = top.tool.map(|t| {
            let t: NameVersion = members_or_default(Some(t));
            format!(
                "{} {}",
                raw_str(t.name).unwrap_or_else(|| "?".into()),
                raw_str(t.version).unwrap_or_default()
            )
            .trim()
            .to_string()
        });
        let scenario_s: Section = members_or_default(top.scenario);
        let plan_s: Section = members_or_default(top.plan);
        let scenario = match scenario_s.content {
            Some(c) => scenario::from_str(c.get(), Syntax::Json).map_err(|e| e.to_string()),
            None => Err("the certificate has no scenario.content".into()),
        };
        let plan = read_plan(plan_s.content);
        let plan_agents: HashSet<&str> = match &plan {
            Ok(p) => p.tubes.iter().map(|t| t.agent()).collect(),
            Err(_) => HashSet::new(),
        };
        let mut budget = Budget::default();
        let negotiation = plan_s
            .content
            .and_then(members::<PlanContent>)
            .and_then(|c| c.negotiation)
            .filter(|n| is_object(n))
            .map(|n| read_negotiation(n, &plan_agents, &mut budget));
        let checker_settings = top
            .checker
            .and_then(members::<Checker>)
            .and_then(|c| c.settings)
            .map(|s| budget.keep_raw(s));
        let mut obligations = Obligations::default();
        if let Some(list) = top.obligations {
            each(list, |x| obligations.add(x, &plan_agents));
        }
        let side_conditions = read_side_conditions(top.side_conditions, &mut budget);
        let falsification = top
            .falsification
            .filter(|f| is_object(f))
            .map(|f| read_falsification(f, &plan_agents, &mut budget));
        let signature = top.signature.and_then(members::<Sig>).map(|s| SigView {
            alg: raw_str(s.alg),
            key_id: raw_str(s.key_id),
            value: raw_str(s.value),
        });
        Ok(CertView {
            format,
            tool,
            issued_at: raw_str(top.issued_at),
            verdict: raw_str(top.verdict).unwrap_or_else(|| "unknown".into()),
            scenario_sha256: raw_str(scenario_s.sha256),
            plan_sha256: raw_str(plan_s.sha256),
            scenario,
            plan,
            negotiation,
            checker_settings,
            obligations,
            side_conditions,
            falsification,
            signature,
        })
    }

    /// Number of obligations with this verdict (`certified`, `refuted` or
    /// `inconclusive`).
    pub fn count(&self, verdict: &str) -> usize {
        let o = &self.obligations;
        match verdict {
            "certified" => o.certified_count,
            "refuted" => o.refuted_count,
            "inconclusive" => o.inconclusive_count,
            _ => 0,
        }
    }
}

/// The plan's tubes, strictly; the negotiation log is skipped (its shape is
/// still evolving, and the report reads it leniently on its own, see
/// [`read_negotiation`]), so a long log costs no typed copy.
fn read_plan(content: Option<&RawValue>) -> Result<Plan, String> {
    let content = content.ok_or_else(|| "the certificate has no plan.content".to_string())?;
    Plan::from_json_str_without_log(content.get()).map_err(|e| e.to_string())
}
