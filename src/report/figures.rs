//! Every figure of a report, drawn from the lenient view: the arena (and
//! close-ups of refuted obligations), the closest approach, arrival times,
//! the tubes over time of the agents that matter most, and falsification
//! counterexamples against their tubes; and the notes on what was left out.

use std::collections::{HashMap, HashSet};

use super::limits::{ARENA_BOX_BUDGET, MAX_CEX_FIGURES, MAX_REFUTED_FIGURES, MAX_TUBE_FIGURES};
use super::plot::{AgentMarks, Overlay};
use super::view::{CertView, NamedBox};
use super::{charts, closest, format, plot};

/// Why a report could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The input is not a tubecert certificate (not an object, or another format).
    #[error("not a tubecert certificate: {0}")]
    NotACertificate(String),
    /// The input is not one strict JSON document.
    #[error("not strict JSON: {0}")]
    Json(#[from] crate::json::StrictJsonError),
    /// A figure could not be drawn.
    #[error("drawing a figure: {0}")]
    Plot(String),
}

/// One drawn figure.
pub(crate) struct Figure {
    /// Anchor id in the HTML report, also the file name stem in Markdown
    /// (`arena-xy`, `tube-robot-1`, `cex-1`).
    pub id: String,
    /// Caption.
    pub title: String,
    /// The SVG document.
    pub svg: String,
}

/// Every figure of a report, and the notes on what was left out.
pub(crate) struct Figures {
    pub arena: Vec<Figure>,
    /// The closest-approach chart and its figures.
    pub approach: Option<(Figure, closest::Approach)>,
    /// The arrival chart and the plan-quality figures.
    pub quality: Option<(Option<Figure>, crate::quality::Quality)>,
    pub tubes: Vec<Figure>,
    pub counterexamples: Vec<Figure>,
    pub notes: Vec<String>,
}

/// A safe id fragment from a name.
pub(crate) fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// Marks per agent: the final plan's freeze windows from the negotiation
/// log, instants of counterexamples (collision intervals stay empty: they
/// belong to earlier tube versions).
pub(crate) fn agent_marks(view: &CertView) -> HashMap<String, AgentMarks> {
    let mut m: HashMap<String, AgentMarks> = HashMap::new();
    if let Some(n) = &view.negotiation {
        // Only the final plan: the freeze windows of the turns that made
        // each agent's final tube version. Earlier versions' freezes and
        // every collision interval (found on earlier versions) are history,
        // shown in the negotiation table only.
        for (a, f) in &n.final_freezes {
            m.entry(a.clone()).or_default().freezes.extend(f);
        }
    }
    for (a, ts) in &view.obligations.events {
        m.entry(a.clone()).or_default().events.extend(ts);
    }
    if let Some(f) = &view.falsification {
        for (a, ts) in &f.events {
            m.entry(a.clone()).or_default().events.extend(ts);
        }
    }
    m
}

/// The view of a close-up on boxes at instant `t`: their union on the axes
/// `(a, b)`, padded by half its extent (at least 2 % of the arena's), so the
/// gap or overlap fills the figure. `None` without a finite box.
pub(crate) fn close_up(
    scenario: &crate::scenario::Scenario,
    t: f64,
    boxes: &[NamedBox],
    (a, b): (usize, usize),
) -> Option<plot::Zoom> {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = x;
    for bx in boxes {
        let (Some(&xl), Some(&xh), Some(&yl), Some(&yh)) =
            (bx.lo.get(a), bx.hi.get(a), bx.lo.get(b), bx.hi.get(b))
        else {
            continue;
        };
        if [xl, xh, yl, yh].iter().all(|v| v.is_finite()) {
            x = (x.0.min(xl), x.1.max(xh));
            y = (y.0.min(yl), y.1.max(yh));
        }
    }
    if !(t.is_finite() && x.0 <= x.1 && y.0 <= y.1) {
        return None;
    }
    let pad = |(lo, hi): (f64, f64), k: usize| {
        let arena = scenario.arena.hi[k] - scenario.arena.lo[k];
        let p = (0.5 * (hi - lo)).max(0.02 * arena).max(f64::MIN_POSITIVE);
        (lo - p, hi + p)
    };
    Some(plot::Zoom {
        t,
        x: pad(x, a),
        y: pad(y, b),
    })
}

/// The time window of a counterexample close-up around the violation at
/// `t`: a hundredth of the horizon either side, widened to include the last
/// recorded state before it.
pub(crate) fn violation_window(t: f64, horizon: f64, points: &[(f64, Vec<f64>)]) -> (f64, f64) {
    let before = points
        .iter()
        .map(|p| p.0)
        .filter(|&s| s < t)
        .fold(f64::NEG_INFINITY, f64::max);
    let w = (horizon / 100.0).max(if before.is_finite() {
        1.2 * (t - before)
    } else {
        0.0
    });
    let (t0, t1) = ((t - w).max(0.0), (t + w).min(horizon));
    if t1 - t0 < 2.0 * w {
        // At an end of the horizon: keep the window's width.
        ((t1 - 2.0 * w).max(0.0), (t0 + 2.0 * w).min(horizon))
    } else {
        (t0, t1)
    }
}

impl Figures {
    pub(crate) fn build(view: &CertView) -> Result<Figures, ReportError> {
        let mut figs = Figures {
            arena: Vec::new(),
            approach: None,
            quality: None,
            tubes: Vec::new(),
            counterexamples: Vec::new(),
            notes: Vec::new(),
        };
        let (scenario, plan) = match (&view.scenario, &view.plan) {
            (Ok(s), Ok(p)) => (s, p),
            (s, p) => {
                if let Err(e) = s {
                    figs.notes.push(format!(
                        "No figures: the embedded scenario could not be read ({e})."
                    ));
                }
                if let Err(e) = p {
                    figs.notes.push(format!(
                        "No figures: the embedded plan could not be read ({e})."
                    ));
                }
                return Ok(figs);
            }
        };
        let dim = scenario
            .dimension
            .min(plan.tubes.first().map(|t| t.dim()).unwrap_or(0));
        if dim < 2 || plan.tubes.iter().any(|t| t.dim() != scenario.dimension) {
            figs.notes.push(
                "No figures: the plan's dimension does not match the scenario's.".to_string(),
            );
            return Ok(figs);
        }
        let marks = agent_marks(view);
        let refuted = view.obligations.refuted_boxes.clone();
        let samples = (ARENA_BOX_BUDGET / plan.tubes.len().max(1)).clamp(3, 40);
        let projections: &[(usize, usize)] = if dim >= 3 {
            &[(0, 1), (0, 2)]
        } else {
            &[(0, 1)]
        };
        for &(a, b) in projections {
            let svg = plot::arena_svg(scenario, plan, (a, b), &marks, &refuted, samples, None)
                .map_err(ReportError::Plot)?;
            let names = ["x", "y", "z"];
            figs.arena.push(Figure {
                id: format!("arena-{}{}", names[a], names[b]),
                title: format!("Arena, {}-{} projection", names[a], names[b]),
                svg,
            });
        }
        // Close-ups of refuted obligations: each at its instant, zoomed onto
        // its boxes (the first projection).
        let (a, b) = projections[0];
        let refutations = &view.obligations.refuted;
        for (i, o) in refutations.iter().take(MAX_REFUTED_FIGURES).enumerate() {
            let Some(c) = o.counterexample() else {
                continue;
            };
            let Some(zoom) = c.time.and_then(|t| close_up(scenario, t, &c.boxes, (a, b))) else {
                continue;
            };
            let own: Vec<(f64, NamedBox)> = c.boxes.into_iter().map(|bx| (zoom.t, bx)).collect();
            let svg = plot::arena_svg(scenario, plan, (a, b), &marks, &own, samples, Some(&zoom))
                .map_err(ReportError::Plot)?;
            figs.arena.push(Figure {
                id: format!("refuted-{}", i + 1),
                title: format!("Refuted {} at t = {}: close-up", o.id, format::sig(zoom.t)),
                svg,
            });
        }
        let refuted_total = view.count("refuted");
        if refuted_total > MAX_REFUTED_FIGURES {
            figs.notes.push(format!(
                "Close-ups are drawn for {MAX_REFUTED_FIGURES} of {refuted_total} refuted obligations."
            ));
        }
        if plan.tubes.len() > 24 {
            figs.notes.push(format!(
                "{} agents: the arena figure draws each tube as a faint trail of its centre (no swept boxes) and names each agent at its start where the name fits; the closest approach and the tubes over time below follow individual agents.",
                plan.tubes.len()
            ));
        } else if samples < 40 {
            figs.notes.push(format!(
                "The arena figure shows each tube at {samples} sampled times (fewer for larger teams)."
            ));
        }
        // The fleet: closest approach and arrival times.
        if let Some(a) = closest::Approach::of(scenario, plan) {
            let svg = charts::approach_svg(&a).map_err(ReportError::Plot)?;
            figs.approach = Some((
                Figure {
                    id: "closest".into(),
                    title: "Closest approach over time".into(),
                    svg,
                },
                a,
            ));
        }
        let q = crate::quality::Quality::of(scenario, plan);
        let with_both = q
            .agents
            .iter()
            .filter(|a| a.arrival.is_some() && a.lower_bound.is_some())
            .count();
        let chart = if with_both > 0 {
            Some(Figure {
                id: "arrival".into(),
                title: "Arrival against its lower bound".into(),
                svg: charts::arrival_svg(&q).map_err(ReportError::Plot)?,
            })
        } else {
            None
        };
        figs.quality = Some((chart, q));
        // Per-agent figures: agents in trouble first, then those of the
        // tightest pairs, then in plan order.
        let mut order: Vec<String> = Vec::new();
        let tubes: HashMap<&str, usize> = plan
            .tubes
            .iter()
            .enumerate()
            .rev()
            .map(|(i, t)| (t.agent(), i))
            .collect();
        let mut listed: HashSet<String> = HashSet::new();
        let mut push = |a: &str| {
            if tubes.contains_key(a) && !listed.contains(a) {
                listed.insert(a.to_string());
                order.push(a.to_string());
            }
        };
        for a in &view.obligations.failing_agents {
            push(a);
        }
        if let Some(f) = &view.falsification {
            for a in &f.cex_agents {
                push(a);
            }
        }
        if let Some((_, a)) = &figs.approach {
            for p in a.tightest.iter().take(3) {
                push(&p.a);
                push(&p.b);
            }
        }
        for t in &plan.tubes {
            if marks
                .get(t.agent())
                .is_some_and(|m| !m.collisions.is_empty() || !m.freezes.is_empty())
            {
                push(t.agent());
            }
        }
        for t in &plan.tubes {
            push(t.agent());
        }
        let total = order.len();
        order.truncate(MAX_TUBE_FIGURES);
        if total > order.len() {
            figs.notes.push(format!(
                "Tubes over time are drawn for {} of {total} agents (agents of failing obligations, counterexamples and negotiated collisions first).",
                order.len()
            ));
        }
        let index = |a: &str| tubes.get(a).copied().unwrap_or(0);
        for a in &order {
            let tube = plan.tube(a).expect("listed agents have tubes");
            let m = marks.get(a.as_str()).cloned().unwrap_or_default();
            let svg = plot::tube_svg(
                tube,
                scenario.agent(a),
                plot::colour(index(a)),
                &m,
                None,
                None,
            )
            .map_err(ReportError::Plot)?;
            figs.tubes.push(Figure {
                id: format!("tube-{}", slug(a)),
                title: format!("Tube of {a}"),
                svg,
            });
        }
        // Falsification counterexamples: the state against the tube.
        if let Some(f) = &view.falsification {
            for (i, c) in f.counterexamples.iter().enumerate().take(MAX_CEX_FIGURES) {
                let Some(tube) = c.agent.as_deref().and_then(|a| plan.tube(a)) else {
                    continue;
                };
                let mut points = c.trajectory.clone();
                if points.is_empty() {
                    if let Some(x0) = &c.initial_state {
                        points.push((0.0, x0.clone()));
                    }
                    if let (Some(t), Some(x)) = (c.time, &c.state) {
                        points.push((t, x.clone()));
                    }
                }
                let mut m = AgentMarks::default();
                m.events.extend(c.time);
                let window = c.time.map(|t| violation_window(t, tube.horizon(), &points));
                let svg = plot::tube_svg(
                    tube,
                    scenario.agent(tube.agent()),
                    plot::colour(index(tube.agent())),
                    &m,
                    Some(&Overlay { points }),
                    window,
                )
                .map_err(ReportError::Plot)?;
                figs.counterexamples.push(Figure {
                    id: format!("cex-{}", i + 1),
                    title: format!(
                        "Falsification counterexample {} ({}): state and tube over time",
                        i + 1,
                        tube.agent()
                    ),
                    svg,
                });
            }
        }
        Ok(figs)
    }
}
