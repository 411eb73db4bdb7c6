//! The rules of one obstacle: a valid unique name, exactly one shape (a box,
//! a ball, or the convex hull of 1 to `MAX_HULL_POINTS` points of the
//! scenario's dimension), and an `active` interval inside the horizon.

use super::checks::{repeated, Ctx};
use super::limits::MAX_HULL_POINTS;
use super::model::{Obstacle, Shape};
use super::raw::RawObstacle;

/// The obstacles that are valid, in order; the issues of the others in `cx`.
/// Each raw obstacle (boxed) is dropped once read into the model.
#[allow(clippy::vec_box)]
pub(super) fn obstacles(
    cx: &mut Ctx,
    raw: Vec<Box<RawObstacle>>,
    dim: usize,
    horizon: f64,
) -> Vec<Obstacle> {
    let mut out = Vec::new();
    let repeated = repeated(raw.iter().map(|o| o.name.as_str()));
    for (i, mut o) in raw.into_iter().enumerate() {
        let p = format!("obstacles[{i}]");
        cx.name(&p, "obstacle", &o.name, repeated.contains(&i));
        let given = [o.box_.is_some(), o.ball.is_some(), o.convex.is_some()]
            .iter()
            .filter(|&&b| b)
            .count();
        if given != 1 {
            cx.fail(
                p.clone(),
                format!("an obstacle needs exactly one of `box`, `ball`, `convex`; found {given}"),
            );
            continue;
        }
        let shape = if let Some(b) = &o.box_ {
            cx.aabb(&format!("{p}.box"), b, dim).map(Shape::Box)
        } else if let Some(b) = &o.ball {
            let ok = cx.point(&format!("{p}.ball.center"), &b.center, dim);
            let ok_r = cx.non_negative(&format!("{p}.ball.radius"), b.radius);
            (ok && ok_r).then(|| Shape::Ball {
                center: b.center.kept().to_vec(),
                radius: b.radius,
            })
        } else {
            let c = o.convex.as_mut().expect("exactly one shape");
            if c.points.is_empty() || c.points.len() > MAX_HULL_POINTS {
                cx.fail(
                    format!("{p}.convex.points"),
                    format!(
                        "needs 1 to {MAX_HULL_POINTS} points, found {}",
                        c.points.len()
                    ),
                );
                None
            } else {
                let mut ok = true;
                for (j, (n, kept)) in c.points.iter().enumerate() {
                    let path = format!("{p}.convex.points[{j}]");
                    ok &= if n == dim {
                        cx.vector(&path, kept, dim)
                    } else {
                        cx.wrong_dimension(&path, n, dim)
                    };
                }
                // Moved, not copied: the rows read are the shape's.
                ok.then(|| c.points.take_rows(dim))
                    .flatten()
                    .map(|points| Shape::Convex { points })
            }
        };
        let active = match &o.active {
            None => Some(None),
            Some(v) => {
                let (n, v) = (v.len(), v.kept());
                let path = format!("{p}.active");
                if n != 2 {
                    cx.fail(
                        &path,
                        format!("needs two entries [t0, t1] (seconds), found {n}"),
                    );
                    None
                } else if cx.finite(&format!("{path}[0]"), v[0])
                    & cx.finite(&format!("{path}[1]"), v[1])
                {
                    if !(0.0 <= v[0] && v[0] <= v[1]) {
                        cx.fail(
                            &path,
                            format!("must satisfy 0 <= t0 <= t1, found [{}, {}]", v[0], v[1]),
                        );
                        None
                    } else if horizon.is_finite() && v[1] > horizon {
                        cx.fail(
                            &path,
                            format!("ends at {} after the horizon {horizon}", v[1]),
                        );
                        None
                    } else if v[0] == 0.0 && v[1] == horizon {
                        // the whole horizon: the same as leaving it out
                        Some(None)
                    } else {
                        Some(Some([v[0], v[1]]))
                    }
                } else {
                    None
                }
            }
        };
        if let (Some(shape), Some(active)) = (shape, active) {
            out.push(Obstacle {
                name: o.name.clone(),
                shape,
                active,
            });
        }
    }
    out
}
