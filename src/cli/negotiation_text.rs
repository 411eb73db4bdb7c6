//! What `plan` and `plan --from` print of a negotiation: its progress
//! line and its log as a table.

use crate::negotiate;
use crate::plan::{Negotiation, NegotiationStatus};
use crate::words::decimals;

/// Shows how far negotiation got (agents placed, conflicts left).
pub(crate) fn stand(progress: &crate::progress::Progress, p: &negotiate::Progress) {
    let note = format!(
        "{} left ({})",
        crate::words::count(p.conflicts as u64, "conflict"),
        p.stage
    );
    progress.stand(p.placed as u64, p.agents as u64, &note);
}

/// The negotiation log as a table like the paper's "Tube Parameterization"
/// table: one row per hub turn.
pub(crate) fn negotiation_table(n: &Negotiation) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "negotiation ({} order): {}\n",
        n.order,
        match n.status {
            NegotiationStatus::Resolved => "resolved",
            NegotiationStatus::Failed => "failed",
            NegotiationStatus::Unresolved => "unresolved",
        }
    ));
    out.push_str(&format!(
        "  {:>4}  {:<14} {:<34} {:<24} {:<16} {:<22} {}\n",
        "iter",
        "hub",
        "tubes uploaded",
        "collision case",
        "updated tube",
        "[t_lo, t_hi] s",
        "action"
    ));
    for r in &n.rounds {
        let uploaded: Vec<String> = r
            .uploaded
            .iter()
            .map(|v| format!("{}@v{}", v.agent, v.version))
            .collect();
        let mut uploaded = uploaded.join(",");
        if uploaded.len() > 34 {
            uploaded.truncate(31);
            uploaded.push_str("...");
        }
        let (case, window) = match &r.collision {
            Some(c) => (
                format!("R_{} meets {}", r.hub, c.with.join(",")),
                format!("[{}, {}]", decimals(c.t_lo, 3), decimals(c.t_hi, 3)),
            ),
            None => ("-".to_string(), "-".to_string()),
        };
        let t_f = match (r.action.as_deref(), r.t_freeze) {
            (Some("freeze"), Some(t)) => format!("freeze at t_f = {}", decimals(t, 3)),
            (Some(a), _) => a.to_string(),
            (None, _) => "-".to_string(),
        };
        out.push_str(&format!(
            "  {:>4}  {:<14} {:<34} {:<24} {:<16} {:<22} {}\n",
            r.iteration,
            r.hub,
            uploaded,
            case,
            format!("{}@v{}", r.updated.agent, r.updated.version),
            window,
            t_f
        ));
    }
    out
}
