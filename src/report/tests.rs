//! Unit tests of the report, by section of the page (about 800 lines: they
//! share the sample certificates and the balance and self-containment
//! checks; the CLI and the signed certificates are tested in
//! tests/report_cli.rs).

use serde_json::{json, Value};

use super::figures::{agent_marks, close_up, violation_window};
use super::limits::MAX_REFUTED_FIGURES;
use super::sample::{certificate, Sample};
use super::*;

/// The standing of a verified certificate with the verdict `cert` claims:
/// the samples are unsigned, and these tests are about presentation (the
/// standing itself is tested on signed certificates in tests/report_cli.rs).
pub(super) fn as_claimed(cert: &str) -> Verification {
    let verdict = serde_json::from_str::<Value>(cert)
        .ok()
        .and_then(|v| v.get("verdict").and_then(Value::as_str).map(str::to_string));
    let standing = match verdict.as_deref() {
        Some("certified") => Standing::Certified,
        Some("refuted") => Standing::Refuted,
        Some("falsified") => Standing::Falsified,
        Some("conditions-fail") => Standing::ConditionsFail,
        Some("inconclusive") => Standing::Inconclusive,
        _ => return Verification::not_verified("a sample without a verdict"),
    };
    Verification {
        standing,
        reason: None,
        code: None,
        key_id: Some("sha256:sample".into()),
        witnesses: Some("every obligation re-checked from its witness".into()),
        policy: Some("no policy given".into()),
    }
}

/// [`super::render_html`] of a certificate built as a value, given as its
/// text (the report reads text).
fn render_html(cert: &Value) -> Result<String, ReportError> {
    let text = cert.to_string();
    super::render_html(&text, &as_claimed(&text))
}

/// [`super::render_markdown`] of a certificate built as a value.
fn render_markdown(cert: &Value, options: &MarkdownOptions) -> Result<MarkdownReport, ReportError> {
    let text = cert.to_string();
    super::render_markdown(&text, &as_claimed(&text), options)
}

const SECTIONS: [&str; 9] = [
    "Summary",
    "Arena",
    "Tubes over time",
    "Negotiation",
    "Obligations",
    "Side conditions",
    "Falsification",
    "Checker settings",
    "Signature and re-verification",
];

/// Checks that every tag we (and plotters) emit is closed in order.
fn assert_balanced(html: &str) {
    const VOID: [&str; 6] = ["meta", "br", "hr", "img", "input", "link"];
    let mut stack: Vec<String> = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        let end = rest.find('>').expect("every tag is closed by >");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if tag.starts_with('!') || tag.starts_with('?') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .unwrap_or_else(|| panic!("</{name}> closes nothing"));
            assert_eq!(open, name.trim(), "</{name}> closes <{open}>");
            continue;
        }
        let name: String = tag
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric())
            .collect();
        assert!(!name.is_empty(), "bad tag <{tag}>");
        if tag.ends_with('/') || VOID.contains(&name.as_str()) {
            continue;
        }
        stack.push(name);
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
}

fn assert_self_contained(html: &str) {
    for bad in ["<script", "src=", "http://", "https://", "@import", "url("] {
        assert!(!html.contains(bad), "the report contains {bad:?}");
    }
}

/// The report is self-contained and its tags balance.
fn assert_well_formed(html: &str) {
    assert_self_contained(html);
    assert_balanced(html);
}

/// Every one of `parts` is in the report.
fn assert_has(html: &str, parts: &[&str]) {
    for wanted in parts {
        assert!(html.contains(wanted), "the report lacks {wanted:?}");
    }
}

/// Where `marker` first stands in `html` (the test fails if nowhere).
fn at(html: &str, marker: &str) -> usize {
    html.find(marker)
        .unwrap_or_else(|| panic!("no {marker:?} in the report"))
}

/// The part of `html` from the first `from` up to the first `to` after it.
fn part<'a>(html: &'a str, from: &str, to: &str) -> &'a str {
    let rest = &html[at(html, from)..];
    &rest[..at(rest, to)]
}

fn svg_count(html: &str) -> usize {
    html.matches("<svg").count()
}

#[test]
fn balance_checker_rejects_misnested_tags() {
    assert!(std::panic::catch_unwind(|| assert_balanced("<div><p></div></p>")).is_err());
    assert!(std::panic::catch_unwind(|| assert_balanced("<div>")).is_err());
    assert_balanced("<div><br><rect/></div>");
}

#[test]
fn certified_2d_report_has_every_section_and_one_figure_per_plot() {
    let html = render_html(&certificate(Sample::Certified2d)).expect("renders");
    for s in SECTIONS {
        assert!(html.contains(&format!("{s}</h2>")), "missing section {s}");
    }
    // One arena projection, the closest approach (no arrival chart: the
    // sample has no input bound, so no lower bound) and one tube figure per
    // agent.
    assert_eq!(svg_count(&html), 1 + 1 + 3);
    assert!(html.contains("id=\"fig-arena-xy\""));
    assert!(!html.contains("id=\"fig-arena-xz\""));
    for a in ["robot-1", "robot-2", "robot-3"] {
        assert!(
            html.contains(&format!("id=\"fig-tube-{a}\"")),
            "no tube figure for {a}"
        );
    }
    assert!(
        !html.contains("class=\"banner\""),
        "a certified report has no counterexample banner"
    );
    assert_has(
        &html,
        &["verdict v-certified", "data-standing=\"certified\""],
    );
    assert_well_formed(&html);
}

#[test]
fn negotiation_table_shows_the_freeze() {
    let html = render_html(&certificate(Sample::Certified2d)).expect("renders");
    // robot-2 froze at t_f = 30 against robot-1 over [38, 44] and became v1.
    assert!(html.contains("<td>robot-2</td><td>robot-1 v0, robot-3 v0</td><td>with robot-1</td><td>robot-2 v1</td><td>[38, 44]</td><td>30</td>"), "{}", &html[html.find("id=\"negotiation\"").unwrap()..][..1500]);
    // The freeze window is labelled in the arena.
    assert!(html.contains("freeze t_f = 30"));
}

#[test]
fn three_d_report_has_xy_and_xz_projections() {
    let html = render_html(&certificate(Sample::Certified3d)).expect("renders");
    assert_has(&html, &["id=\"fig-arena-xy\"", "id=\"fig-arena-xz\""]);
    assert_eq!(
        svg_count(&html),
        2 + 1 + 3,
        "projections, closest approach, tubes"
    );
    // Three panels (x, y, z) per tube figure: the z axis label appears.
    let tube = part(&html, "id=\"fig-tube-drone-1\"", "</figure>");
    assert_eq!(tube.matches(">\nγ_L\n</text>").count(), 1, "one legend");
    assert!(tube.contains(">\nz [m]\n</text>"), "a z panel");
    assert_well_formed(&html);
}

#[test]
fn refuted_certificate_opens_with_the_counterexample() {
    let html = render_html(&certificate(Sample::Refuted2d)).expect("renders");
    let (banner, summary) = (at(&html, "class=\"banner\""), at(&html, "id=\"summary\""));
    assert!(banner < summary, "the banner comes before the summary");
    let b = part(&html, "class=\"banner\"", "</div>");
    assert!(
        b.contains("<code>pair/robot-1/robot-2</code> is refuted</b> at t = <b>40</b>"),
        "{b}"
    );
    // The boxes of both agents at t = 40: robot-1 centred at (5, 5), half width 0.3.
    assert!(
        b.contains("<td>robot-1</td><td>[4.7, 4.7]</td><td>[5.3, 5.3]</td>"),
        "{b}"
    );
    assert!(
        b.contains("Falsified: agent robot-2</b> left its tube at t = <b>62</b> s (margin -0.02)"),
        "{b}"
    );
    assert!(html.contains("verdict v-refuted"));
    // Arena + the refuted pair's close-up + the closest approach + 3 tubes +
    // the falsification counterexample against its tube.
    assert_eq!(svg_count(&html), 1 + 1 + 1 + 3 + 1);
    assert_has(
        &html,
        &[
            "id=\"fig-cex-1\"",
            "id=\"fig-refuted-1\"",
            "Negotiation failed:",
        ],
    );
    // The inconclusive obstacle shows its window.
    assert!(html.contains("obstacle/robot-3/B1"));
    assert_well_formed(&html);
}

#[test]
fn large_team_report_summarises_and_stays_small() {
    let cert = certificate(Sample::Large(300));
    let n_obligations = cert["obligations"].as_array().map(Vec::len).unwrap_or(0);
    assert_eq!(n_obligations, 300 * 4 + 300 * 299 / 2);
    let html = render_html(&cert).expect("renders");
    assert!(html.len() < 3_000_000, "report is {} bytes", html.len());
    assert_eq!(
        svg_count(&html),
        1 + 1 + MAX_TUBE_FIGURES,
        "arena, closest approach, tubes"
    );
    assert!(html.contains(&format!(
        "Tubes over time are drawn for {MAX_TUBE_FIGURES} of 300 agents"
    )));
    assert!(html.contains(&format!("{} certified obligations", n_obligations)));
    assert!(html.contains(&format!(
        "… and {} more rows not listed.",
        n_obligations - MAX_TABLE_ROWS
    )));
    // Quiet negotiation turns are counted, not listed; the uploaded lists are summarised.
    assert_has(
        &html,
        &["turns without a collision are not listed", "299 tubes"],
    );
    assert_well_formed(&html);
}

#[test]
fn markdown_summary_shows_figures_from_a_base_url() {
    let opts = MarkdownOptions {
        figure_stem: "REPORT".into(),
        html_link: None,
        figure_base_url: Some("https://example.org/artifacts/".into()),
    };
    let md = render_markdown(&certificate(Sample::Refuted2d), &opts).expect("renders");
    let t = &md.text;
    assert!(
        t.starts_with("## ❌ VERIFIED: REFUTED · tubecert: sample-robots-2d"),
        "{t}"
    );
    assert!(t.contains("| 24 | 22 | 1 | 1 |"), "{t}");
    assert!(t.contains("| pair/robot-1/robot-2 | refuted | 40 |"), "{t}");
    // Margins with four significant digits (never rounded to 0).
    assert!(
        t.contains("agent robot-2 left its tube at t = 62 s (margin -0.02)"),
        "{t}"
    );
    assert!(t.contains("### What this certificate proves"), "{t}");
    assert!(t.contains("### What was tested"), "{t}");
    assert!(
        t.contains("a witness that `tubecert verify` re-checks"),
        "the command is a code span, not escaped backticks: {t}"
    );
    assert!(t.contains("evidence only"), "{t}");
    assert!(
        t.contains("| robot-2 | -0.02 | 1 |"),
        "worst margin first: {t}"
    );
    let cert = certificate(Sample::Refuted2d);
    let sha = cert["plan"]["sha256"].as_str().expect("sha");
    assert!(t.contains(sha));
    let names: Vec<&str> = md.figures.iter().map(|f| f.file_name.as_str()).collect();
    assert_eq!(
        names,
        [
            "REPORT-arena-xy.svg",
            "REPORT-refuted-1.svg",
            "REPORT-closest.svg",
            "REPORT-cex-1.svg"
        ]
    );
    for n in names {
        assert!(
            t.contains(&format!("](https://example.org/artifacts/{n})")),
            "{n} is shown from the base address"
        );
    }
    assert!(md.figures[0].svg.starts_with("<svg"));
    assert!(
        // The closest approach and the plan-quality tables (issue 28: the
        // tables carry the content) made it longer than the 60 lines of old.
        t.lines().count() < 80,
        "short enough for a comment: {} lines\n{t}",
        t.lines().count()
    );
}

#[test]
fn markdown_summary_can_link_the_html_report() {
    let opts = MarkdownOptions {
        figure_stem: String::new(),
        html_link: Some("https://ci.example/report.html".into()),
        figure_base_url: None,
    };
    let md = render_markdown(&certificate(Sample::Certified3d), &opts).expect("renders");
    assert!(md.figures.is_empty());
    assert!(md
        .text
        .contains("](https://ci.example/report.html#fig-arena-xy)"));
    assert!(md
        .text
        .contains("](https://ci.example/report.html#fig-arena-xz)"));
    assert!(md.text.contains("VERIFIED: CERTIFIED"));
    assert!(!md.text.contains("### Failing obligations"));
}

#[test]
fn markdown_without_an_address_links_no_figure() {
    let md = render_markdown(&certificate(Sample::Refuted2d), &MarkdownOptions::default())
        .expect("renders");
    assert!(md.figures.is_empty());
    assert!(!md.text.contains("]("), "no link: {}", md.text);
    assert!(md.text.contains("are in the HTML report"), "{}", md.text);
}

#[test]
fn missing_parts_are_shown_as_absent() {
    let html =
        render_html(&json!({"format": "tubecert-certificate/v1", "verdict": "inconclusive"}))
            .expect("renders");
    for s in SECTIONS {
        assert!(html.contains(&format!("{s}</h2>")), "missing section {s}");
    }
    assert_has(&html, &["could not be read", "not signed"]);
    assert_eq!(svg_count(&html), 0);
    assert_balanced(&html);
    let md = render_markdown(
        &json!({"verdict": "certified"}),
        &MarkdownOptions::default(),
    )
    .expect("renders");
    assert!(md.text.contains("**not signed**"));
}

#[test]
fn plan_with_an_unknown_negotiation_field_still_draws_the_tubes() {
    let mut cert = certificate(Sample::Certified2d);
    cert["plan"]["content"]["negotiation"]["rounds"][0]["future_field"] = json!(1);
    let html = render_html(&cert).expect("renders");
    assert_eq!(svg_count(&html), 1 + 1 + 3);
    assert!(
        html.contains("[38, 44]"),
        "the lenient log reader still lists the collision"
    );
}

#[test]
fn a_repaired_plan_shows_who_was_kept_and_who_was_planned_again() {
    let mut cert = certificate(Sample::Certified2d);
    let html = render_html(&cert).expect("renders");
    assert!(!html.contains("id=\"repair\""), "no repair, no repair line");
    cert["plan"]["content"]["negotiation"]["repair"] = json!({
        "from_sha256": "ab".repeat(32),
        "kept": ["robot-1", "robot-3"], "replanned": ["robot-2"], "widened": [],
    });
    let html = render_html(&cert).expect("renders");
    assert!(
        html.contains(
            "kept byte for byte (2: robot-1, robot-3); agents planned again (1: robot-2)."
        ),
        "{}",
        &html[html.find("id=\"negotiation\"").unwrap()..][..600]
    );
    let md = render_markdown(&cert, &MarkdownOptions::default()).expect("renders");
    assert!(md.text.contains("- kept byte for byte: 2 (robot-1, robot-3)\n- planned again: 1 (robot-2)\n- of them in the way, not asked for: none"), "{}", md.text);
}

#[test]
fn non_certificates_are_rejected() {
    assert!(matches!(
        render_html(&json!([1, 2])),
        Err(ReportError::NotACertificate(_))
    ));
    assert!(matches!(
        render_html(&json!({"format": "tubecert-plan/v1"})),
        Err(ReportError::NotACertificate(_))
    ));
}

#[test]
fn text_from_the_certificate_is_escaped() {
    let mut cert = certificate(Sample::Certified2d);
    cert["obligations"][0]["verdict"] = json!("inconclusive");
    cert["obligations"][0]["detail"] = json!({"note": "<script>alert(1)</script>"});
    cert["side_conditions"] = json!([{"agent": "<b>x</b>", "status": "violated"}]);
    let html = render_html(&cert).expect("renders");
    assert_has(
        &html,
        &[
            "&lt;script&gt;alert(1)&lt;/script&gt;",
            "&lt;b&gt;x&lt;/b&gt;",
        ],
    );
    assert_well_formed(&html);
}

#[test]
fn witness_sizes_count_slabs() {
    let html = render_html(&certificate(Sample::Certified2d)).expect("renders");
    assert_has(&html, &["<td>slabs (2)</td>", "<td>broad-phase (1)</td>"]);
}

#[test]
fn falsification_counterexample_without_trace_shows_its_values() {
    let mut cert = certificate(Sample::Refuted2d);
    let cex = &mut cert["falsification"]["counterexamples"][0];
    cex.as_object_mut().expect("object").remove("trace");
    cex["violation"] = json!({"t": 61.5, "dim": 1});
    let html = render_html(&cert).expect("renders");
    // Initial and final state drawn as two points against the tube.
    assert_has(&html, &["id=\"fig-cex-1\"", "<th>violation</th>"]);
    assert_balanced(&html);
}

#[test]
fn side_condition_with_a_bad_status_is_detected() {
    use super::view::bad_status;
    assert!(bad_status(&json!({"input": {"status": "violated"}})));
    assert!(!bad_status(
        &json!({"input": {"status": "ok"}, "sampling": null})
    ));
    assert!(bad_status(&json!([{"holds": false}])));
    let _: Value = json!(null);
}

#[test]
fn falsified_certificate_shows_the_agent_and_margin_in_the_banner() {
    let mut cert = certificate(Sample::Certified2d);
    cert["verdict"] = json!("falsified");
    cert["falsification"]["failed"] = json!(1);
    cert["falsification"]["counterexamples"] =
        json!([{"agent": "robot-3", "violation": {"t": 12.5, "e": 1.03}}]);
    let html = render_html(&cert).expect("renders");
    assert!(at(&html, "class=\"banner\"") < at(&html, "id=\"summary\""));
    assert!(html.contains(
        "Falsified: agent robot-3</b> left its tube at t = <b>12.5</b> s (margin -0.03)"
    ));
    // No state recorded: the figure shows the tube with the instant marked,
    // and the values are listed.
    let fig = part(&html, "id=\"fig-cex-1\"", "</figure>");
    assert!(
        !fig.contains(">\nstate\n</text>"),
        "no state legend without a state"
    );
    assert!(html.contains("<th>violation</th>"));
    assert_balanced(&html);
}

#[test]
fn wrapped_counterexample_detail_is_still_found() {
    let mut cert = certificate(Sample::Refuted2d);
    let obs = cert["obligations"].as_array_mut().expect("array");
    let ob = obs
        .iter_mut()
        .find(|o| o["verdict"] == "refuted")
        .expect("a refuted obligation");
    let detail = ob["detail"].take();
    ob["detail"] = json!({ "refuted": detail });
    let html = render_html(&cert).expect("renders");
    assert!(html.contains("<code>pair/robot-1/robot-2</code> is refuted</b> at t = <b>40</b>"));
}

#[test]
fn falsification_summary_puts_the_telling_columns_first() {
    let html = render_html(&certificate(Sample::Refuted2d)).expect("renders");
    let table = &html[at(&html, "<h3>Worst margins</h3>")..];
    assert!(
        table.contains("<tr><th>agent</th><th>cases</th><th>failures</th><th>worst_margin</th><th>worst_margin_time</th>"),
        "{}",
        &table[..600]
    );
    // robot-2 failed: it comes first.
    let first_row = &table[at(table, "<tr><td>")..];
    assert!(
        first_row.starts_with("<tr><td>robot-2</td>"),
        "{}",
        &first_row[..200]
    );
}

/// The claims sections set commands as `<code>`, never as literal
/// backticks, and every kind present has its own sentence.
#[test]
fn html_claims_set_commands_as_code() {
    let html = render_html(&certificate(Sample::Refuted2d)).expect("renders");
    let start = at(&html, "<section id=\"proves\">");
    let tested = at(&html, "<section id=\"tested\">");
    let end = tested + at(&html[tested..], "</section>");
    let claims = &html[start..end];
    assert!(claims.contains("<code>tubecert verify</code>"), "{claims}");
    assert!(!claims.contains('`'), "no literal backticks: {claims}");
    assert!(!claims.contains("an obligation of this format"), "{claims}");
}

/// Counterexample figures are close-ups: the refuted pair at its instant
/// on a view fitted to its boxes, the falsification counterexample on a
/// time window around the violation.
#[test]
fn counterexample_figures_zoom_onto_the_violation() {
    use super::plot::Zoom;
    let cert = certificate(Sample::Refuted2d);
    let text = cert.to_string();
    let view = view::CertView::read(&text).expect("a certificate");
    let figs = Figures::build(&view).expect("figures");
    let close = figs
        .arena
        .iter()
        .find(|f| f.id == "refuted-1")
        .expect("a close-up of the refuted pair");
    assert!(
        close.title.contains("pair/robot-1/robot-2"),
        "{}",
        close.title
    );
    assert!(close.svg.contains("close-up at t = 40"), "{}", close.title);
    // The view: the boxes' union padded by half its extent (robot-1's box
    // at t = 40 is [4.7, 5.3]²), far smaller than the 10 m arena.
    let scenario = view.scenario.as_ref().expect("scenario");
    let c = view
        .obligations
        .refuted
        .first()
        .and_then(|o| o.counterexample())
        .expect("counterexample");
    let z: Zoom = close_up(scenario, 40.0, &c.boxes, (0, 1)).expect("a view");
    assert!(
        z.x.0 <= 4.7 && z.x.1 >= 5.3 && z.y.0 <= 4.7 && z.y.1 >= 5.3,
        "{z:?}"
    );
    let arena = scenario.arena.hi[0] - scenario.arena.lo[0];
    assert!(z.x.1 - z.x.0 < 0.5 * arena, "zoomed: {z:?}");
    // The falsification counterexample at t = 62 of a 100 s horizon: a
    // window around it, not the whole horizon.
    let cex = figs
        .counterexamples
        .first()
        .expect("a counterexample figure");
    assert!(cex.svg.contains("close-up on t ∈ ["), "{}", &cex.svg[..400]);
    let (t0, t1) = violation_window(62.0, 100.0, &[(0.0, vec![]), (61.0, vec![])]);
    assert!(t0 <= 61.0 && 62.0 < t1 && t1 - t0 < 5.0, "{t0} {t1}");
    // At the end of the horizon the window keeps its width.
    let (t0, t1) = violation_window(100.0, 100.0, &[]);
    assert_eq!((t0, t1), (98.0, 100.0));
    // No box, no close-up.
    assert!(close_up(scenario, 40.0, &[], (0, 1)).is_none());
}

// ---- The text reader (issue 12: no tree of the whole certificate) ----

/// The witness size and method as the report computed them from a tree
/// before it read text: the reference for the text reader.
fn witness_reference(w: &Value) -> (Option<usize>, Option<String>) {
    let size = match w {
        Value::Null => None,
        Value::Array(a) => Some(a.len()),
        Value::Object(o) => ["slabs", "entries", "pieces", "items"]
            .iter()
            .find_map(|k| o.get(*k).and_then(Value::as_array).map(Vec::len))
            .or_else(|| o.values().find_map(|x| x.as_array().map(Vec::len)))
            .or(Some(1)),
        _ => Some(1),
    };
    let by = view::get_str(w, "by").or_else(|| view::get_str(w, "kind"));
    (size, by)
}

#[test]
fn witness_shape_from_text_matches_the_tree() {
    let shapes = [
        json!(null),
        json!(7),
        json!("slabs"),
        json!([]),
        json!([1, [2, 3], {"a": 1}]),
        json!({}),
        json!({"by": "slabs", "slabs": [[0, 1], [1, 2], [2, 3]]}),
        json!({"kind": "broad-phase", "pairs": [1, 2], "entries": {"x": 1}}),
        json!({"by": 2.5, "zeta": [1], "alpha": [1, 2], "mid": "x"}),
        json!({"by": true, "kind": "k", "items": [], "pieces": [1, 2]}),
        json!({"by": {"nested": 1}, "kind": 12, "z": [[]]}),
        json!({"by": -3, "only": {"slabs": [1, 2, 3]}}),
        json!({"by": null, "kind": null, "entries": null, "b": [1], "a": "x"}),
    ];
    for w in shapes {
        let cert = json!({"obligations": [{"id": "o", "verdict": "certified", "witness": w}]});
        let text = cert.to_string();
        let v = view::CertView::read(&text).expect("a certificate");
        let ob = &v.obligations.certified[0];
        assert_eq!(
            (ob.witness_size(), ob.witness_by()),
            witness_reference(&w),
            "{w}"
        );
    }
}

/// Odd shapes anywhere are shown as absent or generically, never a
/// failure, in both formats.
#[test]
fn odd_shaped_members_are_lenient() {
    let certs = [
        json!({"obligations": {"not": "a list"}, "side_conditions": 5, "tool": null,
               "checker": {"settings": null}, "signature": [1], "falsification": "x"}),
        json!({"obligations": [1, "two", null, [], {"id": 3, "agents": "a", "verdict": 4}],
               "falsification": {"agents": {"a": 1}, "counterexamples": 7, "cases": "many"},
               "scenario": {"content": null}, "plan": {"content": [1]}}),
        json!({"plan": {"content": {"negotiation": {"rounds": {"r": 1}, "failure": 3}}},
               "side_conditions": [null, [], {"input": "x"}, {"input": {"status": 1}}],
               "obligations": [{"verdict": "refuted", "detail": [1, 2], "witness": "w"}]}),
    ];
    for cert in &certs {
        let html = render_html(cert).unwrap_or_else(|e| panic!("{cert}: {e}"));
        for s in SECTIONS {
            assert!(html.contains(&format!("{s}</h2>")), "missing section {s}");
        }
        assert_balanced(&html);
        render_markdown(cert, &MarkdownOptions::default())
            .unwrap_or_else(|e| panic!("{cert}: {e}"));
    }
    // Records that are not objects still count, as verdict "unknown".
    let html = render_html(&certs[1]).expect("renders");
    assert!(
        html.contains("5 total: 0 certified, 0 refuted, 0 inconclusive"),
        "{html}"
    );
}

#[test]
fn text_that_is_not_strict_json_is_an_error() {
    for bad in ["", "not json", "{\"a\": 1", "{\"a\":1,\"a\":2}", "[1] [2]"] {
        assert!(
            matches!(
                super::render_html(bad, &as_claimed(bad)),
                Err(ReportError::Json(_))
            ),
            "{bad:?}"
        );
        assert!(
            matches!(
                super::render_markdown(bad, &as_claimed(bad), &MarkdownOptions::default()),
                Err(ReportError::Json(_))
            ),
            "{bad:?}"
        );
    }
    assert!(matches!(
        super::render_html(" [1, 2] ", &as_claimed(" [1, 2] ")),
        Err(ReportError::NotACertificate(_))
    ));
    assert!(matches!(
        super::render_html("\"tubecert-certificate/v2\"", &as_claimed("")),
        Err(ReportError::NotACertificate(_))
    ));
}

/// Counts cover every record while only the listed rows are kept.
#[test]
fn many_obligations_are_counted_and_listed_up_to_the_limit() {
    let mut cert = certificate(Sample::Refuted2d);
    let n = 3 * MAX_TABLE_ROWS;
    let extra: Vec<Value> = (0..n)
        .map(|i| {
            let verdict = ["certified", "inconclusive", "refuted"][i % 3];
            json!({"id": format!("extra/{i}"), "kind": "extra", "agents": ["robot-1"],
                   "verdict": verdict, "detail": {"time": 1.0 + i as f64}})
        })
        .collect();
    let before = cert["obligations"].as_array().expect("list").len();
    cert["obligations"]
        .as_array_mut()
        .expect("list")
        .extend(extra);
    let text = cert.to_string();
    let view = view::CertView::read(&text).expect("a certificate");
    let o = &view.obligations;
    assert_eq!(o.total, before + n);
    assert!(o.failing.len() == MAX_TABLE_ROWS && o.certified.len() <= MAX_TABLE_ROWS);
    assert_eq!(o.failing_total, o.total - view.count("certified"));
    assert!(view.count("refuted") > MAX_REFUTED_FIGURES);
    assert_eq!(o.refuted.len(), MAX_REFUTED_FIGURES);
    // The refuted instants are marks on robot-1's tube: distinct, the first
    // MAX_EVENTS of them (the sample's own at t = 40 first).
    let marks = agent_marks(&view);
    let events = &marks["robot-1"].events;
    assert_eq!(events.len(), view::MAX_EVENTS, "{events:?}");
    assert_eq!(events[0], 40.0);
    assert_eq!(events[1], 1.0 + 2.0, "the first extra refutation (i = 2)");
    let mut distinct = events.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    assert_eq!(distinct.len(), events.len());
    let html = super::render_html(&text, &as_claimed(&text)).expect("renders");
    assert!(html.contains(&format!(
        "<tr><td>extra</td><td>{}</td><td>{}</td><td>{}</td></tr>",
        n / 3,
        n / 3,
        n / 3
    )));
    assert!(html.contains(&format!(
        "… and {} more rows not listed.",
        o.failing_total - MAX_TABLE_ROWS
    )));
    assert!(html.contains(&format!(
        "… and {} more refuted obligations",
        view.count("refuted") - 5
    )));
}

/// A part too large to read as a whole is shown as its size; the kinds
/// past the limit are counted together.
#[test]
fn oversized_parts_and_too_many_kinds_are_summarised() {
    let mut cert = certificate(Sample::Certified2d);
    let big: Vec<Value> = (0..view::MAX_VALUE_BYTES / 2 + 16)
        .map(|_| json!(0))
        .collect();
    cert["side_conditions"] = json!([{"agent": "robot-1", "junk": big}]);
    cert["checker"]["settings"] = json!({"junk": big});
    let kinds: Vec<Value> = (0..view::MAX_KINDS + 7)
        .map(
            |i| json!({"id": format!("k{i}"), "kind": format!("kind-{i}"), "verdict": "certified"}),
        )
        .collect();
    cert["obligations"] = json!(kinds);
    let html = render_html(&cert).expect("renders");
    // The side condition's row, the settings' section and their line under
    // "What this certificate proves".
    assert_eq!(html.matches("bytes of JSON, not shown)").count(), 3);
    assert!(html.contains(&format!(
        "<tr><td>… other kinds (past {})</td><td>7</td><td>0</td><td>0</td></tr>",
        view::MAX_KINDS
    )));
    assert!(html.contains(&format!(
        "obligations of further kinds (past the first {}): 7 of 7 certified",
        view::MAX_KINDS
    )));
    assert_balanced(&html);
}

/// The falsification tables keep the order of the whole list: the summaries
/// with failures first, then by worst margin, ties in file order.
#[test]
fn falsification_summaries_are_sorted_over_the_whole_list() {
    let mut cert = certificate(Sample::Certified2d);
    let n = 4 * MAX_TABLE_ROWS + 3;
    let agents: Vec<Value> = (0..n)
        .map(|i| {
            json!({"agent": format!("a{i}"), "failures": u64::from(i == n - 1),
                   "worst_margin": ((i * 7919) % 1000) as f64 / 1000.0})
        })
        .collect();
    let reference: Vec<String> = {
        let mut v: Vec<(bool, f64, usize)> = (0..n)
            .map(|i| (i != n - 1, ((i * 7919) % 1000) as f64 / 1000.0, i))
            .collect();
        v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        v.iter().map(|x| format!("a{}", x.2)).collect()
    };
    cert["falsification"]["agents"] = json!(agents);
    let text = cert.to_string();
    let view = view::CertView::read(&text).expect("a certificate");
    let f = view.falsification.as_ref().expect("falsification");
    assert_eq!(f.agents_total, n);
    let got: Vec<String> = f
        .agents
        .iter()
        .map(|a| a["agent"].as_str().expect("name").to_string())
        .collect();
    assert_eq!(got, reference[..MAX_TABLE_ROWS]);
    let smallest: Vec<&str> = f.margins.iter().map(|m| m.0.as_str()).collect();
    let mut by_margin: Vec<(f64, usize)> = (0..n)
        .map(|i| (((i * 7919) % 1000) as f64 / 1000.0, i))
        .collect();
    by_margin.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let expect: Vec<String> = by_margin[..view::MAX_MARGINS]
        .iter()
        .map(|x| format!("a{}", x.1))
        .collect();
    assert_eq!(smallest, expect);
}

/// The report reads the plan's tubes strictly and its log on its own: the
/// plan reader without the log checks everything else.
#[test]
fn plan_without_log_reads_the_tubes_and_skips_any_log() {
    let cert = certificate(Sample::Certified2d);
    let content = &cert["plan"]["content"];
    let full = crate::plan::Plan::from_json_str(&content.to_string()).expect("a plan");
    let mut odd = content.clone();
    odd["negotiation"] = json!({"rounds": "not a list", "future": [1, 2]});
    let skipped = crate::plan::Plan::from_json_str_without_log(&odd.to_string()).expect("read");
    assert!(full.negotiation.is_some() && skipped.negotiation.is_none());
    assert_eq!(full.tubes, skipped.tubes);
    let mut unknown = content.clone();
    unknown["junk"] = json!(1);
    let e = crate::plan::Plan::from_json_str_without_log(&unknown.to_string()).unwrap_err();
    assert!(e.to_string().contains("junk"), "{e}");
    let mut bad = content.clone();
    bad["horizon"] = json!(-1);
    assert!(crate::plan::Plan::from_json_str_without_log(&bad.to_string()).is_err());
}

/// Counterexamples are read as values one at a time, when shown: many large
/// ones are all shown in full, past the budget of kept values.
#[test]
fn many_large_counterexamples_are_all_shown() {
    let mut cert = certificate(Sample::Refuted2d);
    let trace: Vec<Value> = (0..1000)
        .map(|i| json!({"t": i as f64 * 0.01, "x": [1.0 + i as f64, 2.0]}))
        .collect();
    let n = 60;
    let cexes: Vec<Value> = (0..n)
        .map(|i| json!({"agent": "robot-1", "time": 10.0 + i as f64, "trajectory": trace}))
        .collect();
    let total: usize = cexes.iter().map(|c| c.to_string().len()).sum();
    assert!(total > 2 * view::VALUE_BUDGET, "{total}");
    cert["falsification"]["counterexamples"] = json!(cexes);
    let html = render_html(&cert).expect("renders");
    assert!(!html.contains("bytes of JSON, not shown"));
    assert!(html.contains(&format!("<h3>Counterexamples ({n})</h3>")));
    assert!(html.contains(&format!(
        "<h4>Counterexample {n}: agent robot-1, t = {}",
        10 + n - 1
    )));
    assert_eq!(
        html.matches("1000 entries").count(),
        n,
        "each trace summarised"
    );
}
