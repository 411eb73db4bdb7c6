//! UNTRUSTED time-indexed corridor constraints `R(t) ⊆ B for t ∈ [a, b]`
//! ([`super::Request::timed`]), turned into QP data.
//!
//! The segment times get breakpoints at `a` and `b` (an existing breakpoint
//! closer than a millionth of the span is moved there instead, so no sliver
//! segment appears). Then, by the hull property, keeping every segment that
//! lies inside `[a, b]` in `B` keeps the tube in `B` over `[a, b]`: their
//! corridor boxes are intersected with `B`. An instant (`a = b`) pins the
//! control points that meet at the breakpoint `a` (`R(a)` is exactly that
//! box: Bernstein end points interpolate). A constraint that reaches past
//! the deadline (the last breakpoint) keeps the arrival box — which the stay
//! segment holds to the horizon — in `B`, by intersecting the target box.
//!
//! Waypoint windows ("be in `W` over `[from, to]`") and the space-time move of
//! negotiation both use this; [`verify`] re-checks the finished segments.

use super::corridor::Cell;
use super::moving::{highest, lowest};
use crate::scenario::Aabb;
use crate::tube::Segment;

/// Boxes and times with the constraints applied.
#[derive(Debug, Clone)]
pub struct Applied {
    /// One box per segment (not yet shrunk by the margin).
    pub boxes: Vec<Cell>,
    /// Breakpoints, `boxes.len() + 1` of them.
    pub times: Vec<f64>,
    /// The target box, intersected with the constraints that reach past the
    /// last breakpoint.
    pub target: Cell,
    /// Pinned control points `(segment, index, box)`; the index is `0` or
    /// the degree.
    pub pinned: Vec<(usize, usize, Cell)>,
}

fn cell(b: &Aabb) -> Cell {
    Cell {
        lo: b.lo.clone(),
        hi: b.hi.clone(),
    }
}

/// Applies `constraints` to the corridor `boxes` over `times`; `degree` is
/// the Bernstein degree of the segments (the index of their last control
/// point). With no constraints the input comes back unchanged.
pub fn apply(
    mut boxes: Vec<Cell>,
    mut times: Vec<f64>,
    target: &Cell,
    constraints: &[(Aabb, [f64; 2])],
    degree: usize,
) -> Applied {
    let mut target = target.clone();
    let mut pinned = Vec::new();
    if constraints.is_empty() || times.len() < 2 {
        return Applied {
            boxes,
            times,
            target,
            pinned,
        };
    }
    let (t0, t1) = (times[0], *times.last().expect("two breakpoints"));
    let snap = 1e-6 * (t1 - t0);
    // Breakpoints at every a and b inside (t0, t1).
    for (_, w) in constraints {
        for t in [w[0], w[1]] {
            if !(t > t0 && t < t1) {
                continue;
            }
            let i = times.partition_point(|&x| x < t);
            if times[i] == t {
                continue;
            }
            // times[i - 1] < t < times[i]
            if i - 1 > 0 && t - times[i - 1] < snap {
                times[i - 1] = t;
            } else if i < times.len() - 1 && times[i] - t < snap {
                times[i] = t;
            } else {
                times.insert(i, t);
                let b = boxes[i - 1].clone();
                boxes.insert(i, b);
            }
        }
    }
    for (b, w) in constraints {
        let (a, e) = (w[0].max(t0), w[1]);
        if e < t0 || a > e {
            continue;
        }
        let bc = cell(b);
        if a == e && a < t1 {
            // An instant at a breakpoint (or at the start time).
            let i = times.partition_point(|&x| x < a);
            if i < times.len() && times[i] == a {
                if i < boxes.len() {
                    pinned.push((i, 0, bc.clone()));
                }
                if i > 0 {
                    pinned.push((i - 1, degree, bc.clone()));
                }
            }
            continue;
        }
        for s in 0..boxes.len() {
            if times[s] >= a && times[s + 1] <= e {
                boxes[s] = boxes[s].intersect(&bc);
            }
        }
        if e >= t1 {
            target = target.intersect(&bc);
            if a >= t1 {
                pinned.push((boxes.len() - 1, degree, bc));
            }
        }
    }
    Applied {
        boxes,
        times,
        target,
        pinned,
    }
}

/// Re-checks the constraints on finished segments (hull argument, plain
/// `f64`): every segment overlapping `[a, b]` in more than an instant has its
/// coefficient hull inside `B`; at an instant, the box at that time (end
/// coefficients at a breakpoint) is inside `B`. The first violation, in
/// words.
pub fn verify(segments: &[Segment], constraints: &[(Aabb, [f64; 2])]) -> Result<(), String> {
    for (n, (b, w)) in constraints.iter().enumerate() {
        let (a, e) = (w[0], w[1]);
        for (si, s) in segments.iter().enumerate() {
            let d = s.dim();
            let inside = |lo: f64, hi: f64, k: usize| lo >= b.lo[k] && hi <= b.hi[k];
            if a == e {
                if s.t0() == a || (s.t1() == a && si + 1 == segments.len()) {
                    let end = s.t1() == a && s.t0() != a;
                    let ok = (0..d).all(|k| {
                        let (l, u) = (s.lower_coeffs(k), s.upper_coeffs(k));
                        let j = if end { l.len() - 1 } else { 0 };
                        inside(l[j], u[j], k)
                    });
                    if !ok {
                        return Err(format!(
                            "time-indexed constraint {n}: R({a}) is not inside its box"
                        ));
                    }
                }
                continue;
            }
            let overlap = s.t0().max(a) < s.t1().min(e);
            if !overlap {
                continue;
            }
            let ok =
                (0..d).all(|k| inside(lowest(s.lower_coeffs(k)), highest(s.upper_coeffs(k)), k));
            if !ok {
                return Err(format!(
                    "time-indexed constraint {n}: segment [{}, {}] leaves its box over [{a}, {e}]",
                    s.t0(),
                    s.t1()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(lo: f64, hi: f64) -> Cell {
        Cell {
            lo: vec![lo],
            hi: vec![hi],
        }
    }

    #[test]
    fn breakpoints_are_inserted_and_boxes_cut() {
        let w = c(2.0, 3.0).aabb();
        let a = apply(
            vec![c(0.0, 10.0), c(0.0, 10.0)],
            vec![0.0, 5.0, 10.0],
            &c(9.0, 10.0),
            &[(w.clone(), [2.0, 4.0]), (w, [7.0, 7.0])],
            5,
        );
        assert_eq!(a.times, vec![0.0, 2.0, 4.0, 5.0, 7.0, 10.0]);
        assert_eq!(a.boxes.len(), 5);
        assert_eq!(a.boxes[1], c(2.0, 3.0));
        assert_eq!(a.boxes[0], c(0.0, 10.0));
        assert_eq!(a.boxes[2], c(0.0, 10.0));
        // The instant at 7 pins the end of segment 3 and the start of 4.
        assert_eq!(a.pinned.len(), 2);
        assert!(a.pinned.contains(&(4, 0, c(2.0, 3.0))));
        assert!(a.pinned.contains(&(3, 5, c(2.0, 3.0))));
        assert_eq!(a.target, c(9.0, 10.0));
    }

    #[test]
    fn nothing_to_apply_is_the_identity() {
        let a = apply(vec![c(0.0, 1.0)], vec![0.0, 1.0], &c(0.5, 1.0), &[], 5);
        assert_eq!(a.times, vec![0.0, 1.0]);
        assert_eq!(a.boxes, vec![c(0.0, 1.0)]);
        assert!(a.pinned.is_empty());
    }

    #[test]
    fn a_constraint_past_the_deadline_holds_the_arrival_box() {
        let w = c(8.0, 9.5).aabb();
        let a = apply(
            vec![c(0.0, 10.0)],
            vec![0.0, 10.0],
            &c(9.0, 10.0),
            &[(w, [5.0, 20.0])],
            5,
        );
        assert_eq!(a.times, vec![0.0, 5.0, 10.0]);
        assert_eq!(a.boxes[1], c(8.0, 9.5));
        assert_eq!(a.target, c(9.0, 9.5));
    }
}
