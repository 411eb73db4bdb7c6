//! The rules of one agent, its settings merged with `[defaults]`: boxes,
//! deadline, radius, disturbance, widths (given or derived), the sample
//! period and input bound, the priority, the controller, the dynamics
//! (`B + Bᵀ` positive definite for the linear model), and its timed windows.

use std::f64::consts::FRAC_PI_2;

use super::checks::Ctx;
use super::gains::min_eigenvalue_sym;
use super::limits::{MAX_PRIORITY, MAX_WINDOWS};
use super::model::{Aabb, Agent, Controller, Dynamics, TimedWindow};
use super::raw::{RawAgent, RawAgentFields, RawDynamics, RawMatrix};

/// Where a merged agent field came from, for error paths.
fn source(agent_has: bool, i: usize, field: &str) -> String {
    if agent_has {
        format!("agents[{i}].{field}")
    } else {
        format!("defaults.{field}")
    }
}

/// The agent `ra` (index `i`), with its settings `m` merged with the defaults:
/// `None` if a rule is broken (the issues are in `cx`).
pub(super) fn agent(
    cx: &mut Ctx,
    i: usize,
    ra: &RawAgent,
    m: &RawAgentFields,
    dim: usize,
    horizon: f64,
) -> Option<Agent> {
    let p = format!("agents[{i}]");
    let start = cx.aabb(&format!("{p}.start"), &ra.start, dim);
    let target = cx.aabb(&format!("{p}.target"), &ra.target, dim);
    let mut ok = start.is_some() && target.is_some();

    let mut required = |cx: &mut Ctx, v: Option<f64>, field: &str| -> f64 {
        match v {
            Some(x) => x,
            None => {
                cx.fail(
                    format!("{p}.{field}"),
                    format!("missing: set `{field}` on the agent or in [defaults]"),
                );
                ok = false;
                f64::NAN
            }
        }
    };
    let deadline = required(cx, m.deadline, "deadline");
    let windows = windows(cx, &p, ra, dim, horizon, m.deadline);
    ok &= windows.is_some();
    let windows = windows.unwrap_or_default();
    let (min_width, max_width) = match width_defaults(&start, &target, &windows, m) {
        Ok(w) => w,
        Err(rule) => {
            cx.fail(format!("{p}.min_width"), rule);
            ok = false;
            (f64::NAN, f64::NAN)
        }
    };
    let radius = m.radius.unwrap_or(0.0);
    let disturbance = m.disturbance.unwrap_or(0.0);

    let src = |has: bool, f: &str| source(has, i, f);
    if m.deadline.is_some() {
        let path = src(ra.deadline.is_some(), "deadline");
        if cx.positive(&path, deadline) && horizon.is_finite() && deadline > horizon {
            cx.fail(
                path,
                format!("deadline {deadline} exceeds the horizon {horizon}"),
            );
            ok = false;
        }
    }
    ok &= cx.non_negative(&src(ra.radius.is_some(), "radius"), radius);
    ok &= cx.non_negative(&src(ra.disturbance.is_some(), "disturbance"), disturbance);
    if m.min_width.is_some() {
        ok &= cx.positive(&src(ra.min_width.is_some(), "min_width"), min_width);
    }
    if m.max_width.is_some() && m.min_width.is_none() {
        ok &= cx.positive(&src(ra.max_width.is_some(), "max_width"), max_width);
    }
    if m.max_width.is_some() && m.min_width.is_some() {
        let path = src(ra.max_width.is_some(), "max_width");
        if cx.positive(&path, max_width) && max_width < min_width {
            cx.fail(
                path,
                format!("max_width {max_width} is smaller than min_width {min_width}"),
            );
            ok = false;
        }
    }
    if let Some(h) = m.sample_period {
        ok &= cx.positive(&src(ra.sample_period.is_some(), "sample_period"), h);
    }
    if let Some(u) = m.input_bound {
        ok &= cx.positive(&src(ra.input_bound.is_some(), "input_bound"), u);
    }
    let priority = m.priority.unwrap_or(0);
    // `unsigned_abs`: `i64::MIN.abs()` overflows (and wraps to a negative
    // number in release builds, which would pass the test).
    if priority.unsigned_abs() > MAX_PRIORITY.unsigned_abs() {
        cx.fail(
            src(ra.priority.is_some(), "priority"),
            format!("magnitude must be at most 2^53 (exact as a JSON number), found {priority}"),
        );
        ok = false;
    }
    let controller = match &m.controller {
        Some(c) => {
            ok &= cx.positive(
                &format!("{}.gain", src(ra.controller.is_some(), "controller")),
                c.gain,
            );
            Controller { gain: c.gain }
        }
        None => Controller { gain: 1.0 },
    };
    let dynamics = match &m.dynamics {
        Some(d) => dynamics(cx, &src(ra.dynamics.is_some(), "dynamics"), d, dim),
        None => {
            cx.fail(
                format!("{p}.dynamics"),
                "missing: set `dynamics` on the agent or in [defaults]",
            );
            None
        }
    };
    if !ok {
        return None;
    }
    Some(Agent {
        name: ra.name.clone(),
        start: start?,
        target: target?,
        deadline,
        radius,
        disturbance,
        min_width,
        max_width,
        check_max_width: m.check_max_width.unwrap_or(false),
        windows,
        dynamics: dynamics?,
        controller,
        sample_period: m.sample_period,
        input_bound: m.input_bound,
        priority,
    })
}

/// `min_width` and `max_width`, each as given or derived from `m`, the
/// smallest side of the start, target and window boxes: `max_width =
/// max(m, min_width)` and `min_width = min(m, max_width) / 2`. `Err` if a
/// default is needed and `m` is not positive (a box of zero extent).
fn width_defaults(
    start: &Option<Aabb>,
    target: &Option<Aabb>,
    windows: &[TimedWindow],
    m: &RawAgentFields,
) -> Result<(f64, f64), String> {
    if let (Some(lo), Some(hi)) = (m.min_width, m.max_width) {
        return Ok((lo, hi));
    }
    let (Some(start), Some(target)) = (start, target) else {
        // reported at the boxes; no default to derive
        return Ok((f64::NAN, f64::NAN));
    };
    let mut smallest = f64::INFINITY;
    let mut which = String::new();
    let named = [("start set", start), ("target set", target)]
        .into_iter()
        .map(|(n, b)| (n.to_string(), b))
        .chain(
            windows
                .iter()
                .enumerate()
                .map(|(k, w)| (format!("window {k}"), &w.set)),
        );
    for (name, b) in named {
        for (k, side) in b.size().into_iter().enumerate() {
            if side < smallest {
                smallest = side;
                which = format!("{name}, dimension {k}");
            }
        }
    }
    if !(smallest > 0.0 && smallest.is_finite()) {
        return Err(format!(
            "missing, and no default can be derived: the smallest side of the start, target and \
             window boxes is {smallest} ({which}); set `min_width` and `max_width`"
        ));
    }
    let max_width = m.max_width.unwrap_or(match m.min_width {
        Some(lo) => smallest.max(lo),
        None => smallest,
    });
    let min_width = m.min_width.unwrap_or(0.5 * smallest.min(max_width));
    Ok((min_width, max_width))
}

/// The agent's `windows`: boxes, `0 ≤ from ≤ to ≤ min(deadline, H)`, ordered
/// by time without overlap (`from_k ≥ to_{k-1}`). `None` if any is invalid.
fn windows(
    cx: &mut Ctx,
    p: &str,
    ra: &RawAgent,
    dim: usize,
    horizon: f64,
    deadline: Option<f64>,
) -> Option<Vec<TimedWindow>> {
    let Some(raw) = &ra.windows else {
        return Some(Vec::new());
    };
    if raw.len() > MAX_WINDOWS {
        cx.fail(
            format!("{p}.windows"),
            format!("{} windows exceed the limit {MAX_WINDOWS}", raw.len()),
        );
        return None;
    }
    let mut out = Vec::with_capacity(raw.len());
    let mut ok = true;
    // the last window that parsed: its index and end
    let mut last: Option<(usize, f64)> = None;
    for (k, w) in raw.iter().enumerate() {
        let wp = format!("{p}.windows[{k}]");
        let set = cx.aabb(&format!("{wp}.box"), &w.box_, dim);
        let times = cx.non_negative(&format!("{wp}.from"), w.from)
            & cx.non_negative(&format!("{wp}.to"), w.to);
        if !(set.is_some() && times) {
            ok = false;
            continue;
        }
        if w.from > w.to {
            cx.fail(
                format!("{wp}.to"),
                format!(
                    "from {} is after to {} (an instant has from = to)",
                    w.from, w.to
                ),
            );
            ok = false;
        }
        if horizon.is_finite() && w.to > horizon {
            cx.fail(
                format!("{wp}.to"),
                format!("window ends at {} after the horizon {horizon}", w.to),
            );
            ok = false;
        } else if let Some(d) = deadline.filter(|d| d.is_finite() && w.to > *d) {
            cx.fail(
                format!("{wp}.to"),
                format!(
                    "window ends at {} after the deadline {d}: the target is the last task \
                     (reach-stay covers [deadline, horizon])",
                    w.to
                ),
            );
            ok = false;
        }
        if let Some((j, prev)) = last {
            if w.from < prev {
                cx.fail(
                    format!("{wp}.from"),
                    format!(
                        "windows must be ordered by time without overlap: windows[{k}] starts at {} \
                         before windows[{j}] ends at {prev}",
                        w.from
                    ),
                );
                ok = false;
            }
        }
        last = Some((k, w.to));
        out.push(TimedWindow {
            set: set.expect("checked"),
            from: w.from,
            to: w.to,
        });
    }
    ok.then_some(out)
}

fn dynamics(cx: &mut Ctx, p: &str, d: &RawDynamics, dim: usize) -> Option<Dynamics> {
    let allowed: &[&str] = match d.model.as_str() {
        "single_integrator" => &["gain_min", "gain_max"],
        "omni" => &["heading_band"],
        "linear" => &["a", "b"],
        other => {
            cx.fail(
                format!("{p}.model"),
                format!("unknown model {other:?}: expected \"single_integrator\", \"omni\" or \"linear\""),
            );
            return None;
        }
    };
    let present = [
        ("gain_min", d.gain_min.is_some()),
        ("gain_max", d.gain_max.is_some()),
        ("heading_band", d.heading_band.is_some()),
        ("a", d.a.is_some()),
        ("b", d.b.is_some()),
    ];
    let mut ok = true;
    for (field, has) in present {
        if has && !allowed.contains(&field) {
            cx.fail(
                format!("{p}.{field}"),
                format!(
                    "field not allowed for model {:?} (its fields: model, {})",
                    d.model,
                    allowed.join(", ")
                ),
            );
            ok = false;
        }
    }
    let dynamics = match d.model.as_str() {
        "single_integrator" => {
            let gmin = d.gain_min.unwrap_or(1.0);
            let gmax = d.gain_max.unwrap_or(gmin.max(1.0));
            ok &= cx.positive(&format!("{p}.gain_min"), gmin);
            if cx.positive(&format!("{p}.gain_max"), gmax) && gmax < gmin {
                cx.fail(
                    format!("{p}.gain_max"),
                    format!("gain_max {gmax} is smaller than gain_min {gmin}"),
                );
                ok = false;
            }
            Dynamics::SingleIntegrator {
                gain_min: gmin,
                gain_max: gmax,
            }
        }
        "omni" => {
            if dim != 2 {
                cx.fail(
                    format!("{p}.model"),
                    format!("the omni robot is planar: needs dimension 2, found {dim}"),
                );
                ok = false;
            }
            let (n, band) = match &d.heading_band {
                Some(v) => (v.len(), v.kept()),
                None => (2, &[-0.5, 0.5][..]),
            };
            let path = format!("{p}.heading_band");
            if n != 2 {
                cx.fail(&path, format!("needs two entries [lo, hi], found {n}"));
                return None;
            }
            let fin = cx.finite(&format!("{path}[0]"), band[0])
                & cx.finite(&format!("{path}[1]"), band[1]);
            if fin && !(-FRAC_PI_2 < band[0] && band[0] < band[1] && band[1] < FRAC_PI_2) {
                cx.fail(&path, "must satisfy -pi/2 < lo < hi < pi/2 (keeps the rotation's symmetric part positive definite)");
                ok = false;
            }
            ok &= fin;
            Dynamics::Omni {
                heading_band: [band[0], band[1]],
            }
        }
        _ => {
            let mut mat = |name: &str, v: &Option<Box<RawMatrix>>| -> Option<Vec<Vec<f64>>> {
                let path = format!("{p}.{name}");
                let Some(m) = v else {
                    cx.fail(&path, format!("missing: the linear model needs `{name}`"));
                    return None;
                };
                if m.len != dim {
                    cx.fail(
                        &path,
                        format!("wrong dimension: needs {dim} rows, found {}", m.len),
                    );
                    return None;
                }
                let mut good = true;
                for (r, row) in m.rows[..dim].iter().enumerate() {
                    good &= cx.point(&format!("{path}[{r}]"), row, dim);
                }
                good.then(|| m.rows[..dim].iter().map(|r| r.kept().to_vec()).collect())
            };
            let a = mat("a", &d.a);
            let b = mat("b", &d.b);
            let (a, b) = (a?, b?);
            // Scaled by the largest entry so that B + Bᵀ cannot overflow
            // (1e308 + 1e308 = inf would make the eigenvalues NaN); a NaN or
            // an eigen-solver that does not converge counts as "not positive
            // definite".
            let n = dim;
            let scale = b.iter().flatten().fold(0.0_f64, |m, x| m.max(x.abs()));
            let sym: Vec<Vec<f64>> = (0..n)
                .map(|i| (0..n).map(|j| b[i][j] / scale + b[j][i] / scale).collect())
                .collect();
            let positive_definite = scale > 0.0 && min_eigenvalue_sym(&sym) > 0.0;
            if !positive_definite {
                cx.fail(format!("{p}.b"), "B + Bᵀ must be positive definite (the controller needs a sign-definite input matrix)");
                ok = false;
            }
            Dynamics::Linear { a, b }
        }
    };
    ok.then_some(dynamics)
}
