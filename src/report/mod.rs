//! The auditor report: a certificate presented as one self-contained HTML
//! file with inline SVG figures ([`render_html`]), or as a Markdown summary
//! short enough for a pull-request comment ([`render_markdown`]). Used by
//! `tubecert report` and `tubecert demo`.
//!
//! The report is a **consumer of the documented certificate format**
//! (docs/formats.md §3, `tubecert-certificate/v2`, and v1). It takes the
//! certificate's text, checks it as strict JSON (`json::check_strict`: size,
//! depth, duplicate keys) and reads it without a tree of the whole (the
//! `view` module: borrowed members, lists element by element, so memory
//! stays a small multiple of the file); the embedded scenario and plan are
//! read with their own strict readers, and the parts whose shape belongs to the checker and the
//! falsifier (obligation `detail` and `witness`, side conditions, per-agent
//! summaries, counterexamples) are shown generically — tables of their keys
//! and values — with the well-known parts (a counterexample's `time` and
//! `boxes`, a witness's `slabs`, a summary's worst margin, a trace's states)
//! picked out under plausible keys. A missing field is shown as absent,
//! never an error.
//!
//! **Verify, then render.** The report itself verifies nothing: its caller
//! (`tubecert report`, `tubecert demo`) runs the trusted verification first
//! and passes what it said as a [`Verification`]; the page opens with that
//! standing (certified, refuted, falsified, inconclusive, conditions-fail,
//! each its own banner), and a certificate that did not verify is shown, if
//! at all, under a red "NOT VERIFIED: reason" banner repeated under every
//! heading. The page also prints the commands that re-check it:
//! `tubecert verify CERT.json --pubkey PUB.pem`, or the `openssl` route on
//! the canonical body.
//!
//! ## HTML
//! One file, no external assets, no JavaScript (collapsible parts use
//! `<details>`; styling is inline CSS). The verification banner
//! (`#verification`, `data-standing` = [`Standing::name`]) comes first; then
//! sections, each an `<h2>` with an id:
//! `summary`, `proves`, `tested`, `arena` (obstacles, start and target sets,
//! each tube as boxes swept at sampled times in its own colour with the
//! trail of its centre — past 24 agents the trail only — frozen boxes of
//! negotiation, boxes of refuted obligations in red, labels only where they
//! fit; for 3-D the x-y and x-z projections), `closest` (the closest
//! approach over time and the tightest pairs, module `closest`), `arrival`
//! (arrival times against their lower bounds, [`crate::quality`]), `tubes` (per agent and dimension γ_L, γ_U over time with
//! collision intervals in red and freeze windows `[t_f, t_hi]` in blue),
//! `negotiation`, `obligations`, `side-conditions`, `falsification`,
//! `checker`, `signature`. A refuted or falsified certificate opens with a
//! red banner giving the counterexample (obligation, time, boxes; or agent,
//! time, margin).
//!
//! Large teams stay readable: tables list the failing and inconclusive rows
//! and count the certified ones (the rest collapsed, at most
//! [`MAX_TABLE_ROWS`] rows each), per-agent figures are drawn for at most
//! [`MAX_TUBE_FIGURES`] agents (failing ones first, with a note), and the
//! arena figure samples fewer boxes per agent as the team grows.
//!
//! ## Markdown
//! [`render_markdown`] returns the text (for a pull-request comment or
//! `$GITHUB_STEP_SUMMARY`: tables and sentences carry the content) and the
//! figure files it shows. Figures are never linked by a relative name, which
//! is broken where the Markdown is read: with
//! [`MarkdownOptions::figure_base_url`] they are images at that absolute
//! address (the SVG files are returned, to be published there), with
//! [`MarkdownOptions::html_link`] links to the anchors of the HTML report at
//! that address (`URL#fig-arena-xy`), and otherwise a sentence points to the
//! HTML report.

mod charts;
mod claims_text;
mod closest;
mod figures;
mod format;
mod html;
mod limits;
mod markdown;
pub mod md_text;
mod names;
mod plot;
pub mod verification;
mod view;

pub use crate::text::xml_escape;

pub use limits::{MAX_TABLE_ROWS, MAX_TUBE_FIGURES};
pub(crate) use markdown::render_markdown_checked;
pub use markdown::{render_markdown, MarkdownOptions, MarkdownReport};
pub use verification::{Standing, Verification};

use figures::Figures;
pub use figures::ReportError;
use view::CertView;

/// Renders the certificate (its JSON text) as one self-contained HTML page,
/// under the banner of what `verification` said about it.
pub fn render_html(cert: &str, verification: &Verification) -> Result<String, ReportError> {
    crate::json::check_strict(cert)?;
    render_html_checked(cert, verification)
}

/// [`render_html`] of text already checked by `json::check_strict`.
pub(crate) fn render_html_checked(
    cert: &str,
    verification: &Verification,
) -> Result<String, ReportError> {
    let view = CertView::read(cert).map_err(ReportError::NotACertificate)?;
    let figures = Figures::build(&view)?;
    Ok(html::render(&view, &figures, verification))
}

#[cfg(test)]
#[path = "../../tests/support/sample.rs"]
mod sample;
#[cfg(test)]
mod tests;
