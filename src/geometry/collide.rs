//! UNTRUSTED shape–shape queries backed by parry (`parry3d-f64`): convex hull
//! construction with degeneracy handling, box-versus-shape intersection and
//! distance by GJK, and separating normals from GJK's closest points.
//!
//! Nothing here is a proof. Validation uses these answers to reject scenarios
//! that break the paper's Assumption 2, synthesis to grow corridors, and the
//! checker takes [`separating_normal`] as a *proposal* that it re-proves in
//! interval arithmetic (as it does with the Clarabel hyperplanes).
//!
//! **Dimension 2 embedded in 3.** Scenarios have dimension 2 or 3; every query
//! here runs in parry's 3-D types. A planar point `(x, y)` becomes `(x, y, 0)`
//! and a planar box `[lo, hi]` the prism `[lo, hi] × [−1, 1]`. This is exact
//! for the questions asked: a planar set `A` (hull or disc, embedded at
//! `z = 0`) meets a planar box `B` iff `A × {0}` meets `B × [−1, 1]` (a
//! common point `(x, y, z)` has `(x, y) ∈ A ∩ B`, and a point of `A ∩ B`
//! lifts to `z = 0`); their distance is the planar distance (moving a point of
//! the prism to `z = 0` only shortens it); and the closest points, hence the
//! separating direction, lie in `z = 0` (its `z` component, zero up to
//! rounding, is dropped). The planar hull is parry's own 2-D hull: parry's
//! 3-D hull detects the flat input and hulls it in its plane.
//!
//! **Degenerate hulls are handled, not rejected.** A `convex` obstacle of one
//! point is a point; collinear points are a segment (a thin wall); coplanar
//! points in space are a flat polygon (a plate); duplicates are removed.
//! [`Hull::new`] never panics and never shrinks the set: parry's vertex
//! choice is re-checked (every dropped input point must lie within a relative
//! `1e-9` of the kept vertices' hull, by GJK), and if parry fails or drops a
//! true extreme point, the points it missed are kept. GJK itself needs no
//! faces — only the support map of the kept vertices — so queries are exact
//! for every degenerate case.
//!
//! parry's math types stay inside this module; its interface is `&[f64]`.

use parry3d_f64::math::{Pose, Vector};
use parry3d_f64::query::gjk::{self, CsoPoint, GJKResult, VoronoiSimplex};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{Cuboid, SupportMap};

use super::{Aabb, Points, Shape};

/// Relative tolerance under which two sets count as touching (the cautious
/// side: touching counts as meeting) and a dropped hull point as covered.
const TOUCH: f64 = 1e-9;

/// A point set's support map (the GJK view of its convex hull).
struct Cloud<'a>(&'a [Vector]);

impl SupportMap for Cloud<'_> {
    fn local_support_point(&self, dir: Vector) -> Vector {
        parry3d_f64::utils::point_cloud_support_point(dir, self.0)
    }
}

fn lift(p: &[f64]) -> Vector {
    Vector::new(p[0], p[1], p.get(2).copied().unwrap_or(0.0))
}

/// The closed box `[lo, hi]` as a centred cuboid and its pose (a planar box
/// becomes the prism `× [−1, 1]`).
fn cuboid(lo: &[f64], hi: &[f64]) -> (Cuboid, Pose) {
    let half = |k: usize| {
        lo.get(k)
            .zip(hi.get(k))
            .map_or(1.0, |(a, b)| (0.5 * b - 0.5 * a).max(0.0))
    };
    let mid = |k: usize| {
        lo.get(k)
            .zip(hi.get(k))
            .map_or(0.0, |(a, b)| 0.5 * a + 0.5 * b)
    };
    (
        Cuboid::new(Vector::new(half(0), half(1), half(2))),
        Pose::from_translation(Vector::new(mid(0), mid(1), mid(2))),
    )
}

/// Length scale of a query (for the relative [`TOUCH`] tolerance).
fn scale(points: &[Vector], lo: &[f64], hi: &[f64]) -> f64 {
    let p = points
        .iter()
        .map(|v| v.abs().max_element())
        .fold(0.0, f64::max);
    let b = lo.iter().chain(hi).map(|x| x.abs()).fold(0.0, f64::max);
    1.0 + p.max(b)
}

/// GJK between the hull of `points` and the box `[lo, hi]`: `None` when
/// they meet (or GJK did not converge: the cautious side), else the closest
/// points `(on the hull, on the box)` and their distance.
fn closest(points: &[Vector], lo: &[f64], hi: &[f64]) -> Option<(Vector, Vector, f64)> {
    if points.is_empty() {
        return Some((Vector::ZERO, Vector::ZERO, f64::INFINITY));
    }
    let (cub, pose) = cuboid(lo, hi);
    let cloud = Cloud(points);
    let dir = (pose.translation - points[0])
        .try_normalize()
        .unwrap_or(Vector::X);
    let mut simplex = VoronoiSimplex::new();
    simplex.reset(CsoPoint::from_shapes(&pose, &cloud, &cub, dir));
    match gjk::closest_points(&pose, &cloud, &cub, f64::MAX, true, &mut simplex) {
        GJKResult::ClosestPoints(p1, p2, _) => {
            let d = (p1 - p2).length();
            (d.is_finite() && d > TOUCH * scale(points, lo, hi)).then_some((p1, p2, d))
        }
        _ => None,
    }
}

/// The convex hull of a `convex` obstacle's points, reduced to (a superset
/// of) its vertices by parry, with degenerate inputs handled (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Dimension of the input points (2 or 3).
    dim: usize,
    /// The kept points, lifted to 3-D (a subset of the input points).
    verts: Vec<Vector>,
}

impl Hull {
    /// Builds the hull of `points` (all of the same dimension, 2 or 3,
    /// finite; an empty set gives an empty hull that meets nothing).
    /// Never panics.
    pub fn new(points: &Points) -> Hull {
        let dim = points.first().map_or(3, <[f64]>::len);
        let mut pts: Vec<Vector> = points
            .iter()
            .filter(|p| p.len() == dim && (2..=3).contains(&dim))
            .map(lift)
            .collect();
        pts.sort_by(|a, b| {
            (a.x, a.y, a.z)
                .partial_cmp(&(b.x, b.y, b.z))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        pts.dedup();
        let verts = reduce(pts);
        Hull { dim, verts }
    }

    /// Number of kept points (the hull's vertices, unless parry's answer had
    /// to be completed).
    pub fn vertex_count(&self) -> usize {
        self.verts.len()
    }

    /// The kept points in the input's dimension.
    pub fn vertices(&self) -> Vec<Vec<f64>> {
        self.verts
            .iter()
            .map(|v| v.to_array()[..self.dim].to_vec())
            .collect()
    }

    /// The hull meets the closed box `[lo, hi]` (touching, up to a relative
    /// `1e-9`, counts as meeting).
    pub fn meets_box(&self, lo: &[f64], hi: &[f64]) -> bool {
        !self.verts.is_empty() && closest(&self.verts, lo, hi).is_none()
    }

    /// Euclidean distance from the hull to the box (0 when they meet).
    pub fn distance_to_box(&self, lo: &[f64], hi: &[f64]) -> f64 {
        closest(&self.verts, lo, hi).map_or(0.0, |(_, _, d)| d)
    }
}

/// The kept points of the hull of `pts` (distinct, 3-D): parry's vertices,
/// completed by every input point they do not cover.
fn reduce(pts: Vec<Vector>) -> Vec<Vector> {
    if pts.len() <= 3 {
        return pts;
    }
    // Normalise into [−1, 1]³ (halves first: no overflow near f64::MAX), so
    // parry's tolerances are relative to the obstacle.
    let lo = pts
        .iter()
        .fold(Vector::splat(f64::INFINITY), |a, p| a.min(*p));
    let hi = pts
        .iter()
        .fold(Vector::splat(f64::NEG_INFINITY), |a, p| a.max(*p));
    let mid = lo * 0.5 + hi * 0.5;
    let s = pts
        .iter()
        .map(|p| (*p * 0.5 - mid * 0.5).abs().max_element())
        .fold(0.0, f64::max);
    if !(s > 0.0 && s.is_finite()) {
        return pts;
    }
    let norm: Vec<Vector> = pts.iter().map(|p| (*p * 0.5 - mid * 0.5) / s).collect();
    let hull = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&norm));
    let Ok(Ok((hv, _))) = hull else {
        return pts;
    };
    let mut keep = vec![false; pts.len()];
    for v in &hv {
        // parry returns copies of its input points
        match norm.binary_search_by(|q| {
            (q.x, q.y, q.z)
                .partial_cmp(&(v.x, v.y, v.z))
                .unwrap_or(std::cmp::Ordering::Equal)
        }) {
            Ok(i) => keep[i] = true,
            Err(_) => return pts,
        }
    }
    let kept: Vec<Vector> = (0..norm.len())
        .filter(|&i| keep[i])
        .map(|i| norm[i])
        .collect();
    if kept.is_empty() {
        return pts;
    }
    // Every dropped point must lie in the kept hull (GJK, point versus cloud).
    let cloud = Cloud(&kept);
    let point = parry3d_f64::shape::Ball::new(0.0);
    let mut missed = Vec::new();
    for (i, q) in norm.iter().enumerate() {
        if keep[i] {
            continue;
        }
        let pose = Pose::from_translation(*q);
        let mut simplex = VoronoiSimplex::new();
        simplex.reset(CsoPoint::from_shapes(&pose, &cloud, &point, Vector::X));
        if let GJKResult::ClosestPoints(p1, p2, _) =
            gjk::closest_points(&pose, &cloud, &point, f64::MAX, true, &mut simplex)
        {
            if (p1 - p2).length() > TOUCH {
                missed.push(i);
            }
        }
    }
    for i in missed {
        keep[i] = true;
    }
    (0..pts.len())
        .filter(|&i| keep[i])
        .map(|i| pts[i])
        .collect()
}

/// An obstacle shape prepared for repeated box queries (hulls built once).
#[derive(Debug, Clone, PartialEq)]
pub enum Collider {
    /// An axis-aligned box.
    Box(Aabb),
    /// A closed ball.
    Ball {
        /// Centre.
        center: Vec<f64>,
        /// Radius.
        radius: f64,
    },
    /// A convex hull (possibly degenerate).
    Hull(Hull),
}

impl Collider {
    /// Prepares `shape` (builds the hull of a `convex` obstacle).
    pub fn new(shape: &Shape) -> Collider {
        match shape {
            Shape::Box(b) => Collider::Box(b.clone()),
            Shape::Ball { center, radius } => Collider::Ball {
                center: center.clone(),
                radius: *radius,
            },
            Shape::Convex { points } => Collider::Hull(Hull::new(points)),
        }
    }

    /// The shape meets the closed box `[lo, hi]` (touching counts).
    pub fn meets_box(&self, lo: &[f64], hi: &[f64]) -> bool {
        match self {
            Collider::Box(o) => (0..lo.len()).all(|k| lo[k] <= o.hi[k] && o.lo[k] <= hi[k]),
            Collider::Ball { .. } => self.distance_to_box(lo, hi) <= 0.0,
            Collider::Hull(h) => h.meets_box(lo, hi),
        }
    }

    /// Euclidean distance from the shape to the box `[lo, hi]` (0 when they
    /// meet).
    pub fn distance_to_box(&self, lo: &[f64], hi: &[f64]) -> f64 {
        match self {
            Collider::Box(o) => (0..lo.len())
                .map(|k| (o.lo[k] - hi[k]).max(lo[k] - o.hi[k]).max(0.0).powi(2))
                .sum::<f64>()
                .sqrt(),
            Collider::Ball { center, radius } => {
                let (cub, pose) = cuboid(lo, hi);
                let c = lift(center) - pose.translation;
                (cub.distance_to_local_point(c, true) - radius).max(0.0)
            }
            Collider::Hull(h) => h.distance_to_box(lo, hi),
        }
    }

    /// The box `b` grown by `r` in every direction meets the shape.
    pub fn meets_grown_box(&self, b: &Aabb, r: f64) -> bool {
        let lo: Vec<f64> = b.lo.iter().map(|x| x - r).collect();
        let hi: Vec<f64> = b.hi.iter().map(|x| x + r).collect();
        self.meets_box(&lo, &hi)
    }
}

/// The box `b` grown by `r` in every direction intersects `shape` (touching
/// counts as intersecting). Builds the shape's hull each call: prepare a
/// [`Collider`] for repeated queries.
pub fn box_meets_shape(b: &Aabb, r: f64, shape: &Shape) -> bool {
    Collider::new(shape).meets_grown_box(b, r)
}

/// Proposes the normal `n` of a hyperplane separating the convex hull of
/// `points` (on the side `n·x < h`) from the box `[lo, hi]` (on `n·x > h`).
///
/// UNTRUSTED: a hint for the checker, which verifies it in interval
/// arithmetic. First the axis directions (exact in the kernel's arithmetic),
/// then the direction between GJK's closest points, which is the
/// largest-margin separating direction of the two sets.
pub fn separating_normal(points: &Points, lo: &[f64], hi: &[f64]) -> Option<Vec<f64>> {
    let d = lo.len();
    if points.is_empty() || !(2..=3).contains(&d) || hi.len() != d {
        return None;
    }
    if points.iter().any(|p| p.len() != d) {
        return None;
    }
    let separates = |n: &[f64]| {
        let sup = points
            .iter()
            .map(|p| p.iter().zip(n).map(|(a, b)| a * b).sum::<f64>())
            .fold(f64::NEG_INFINITY, f64::max);
        let inf: f64 = (0..d)
            .map(|k| {
                if n[k] >= 0.0 {
                    n[k] * lo[k]
                } else {
                    n[k] * hi[k]
                }
            })
            .sum();
        inf > sup
    };
    for k in 0..d {
        for sign in [1.0, -1.0] {
            let mut n = vec![0.0; d];
            n[k] = sign;
            if separates(&n) {
                return Some(n);
            }
        }
    }
    let lifted: Vec<Vector> = points.iter().map(lift).collect();
    let (p1, p2, _) = closest(&lifted, lo, hi)?;
    let n = (p2 - p1).to_array()[..d].to_vec();
    separates(&n).then_some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(v: &[Vec<f64>]) -> Points {
        Points::from_rows(v).expect("rows of one length")
    }

    fn tri() -> Vec<Vec<f64>> {
        vec![vec![0.0, 0.0], vec![2.0, 0.0], vec![0.0, 2.0]]
    }

    #[test]
    fn box_beyond_the_hypotenuse_misses_the_triangle() {
        // Bounding boxes overlap, but the box lies past the line x + y = 2.
        let h = Hull::new(&rows(&tri()));
        assert!(!h.meets_box(&[1.2, 1.2], &[1.5, 1.5]));
        assert!((h.distance_to_box(&[1.2, 1.2], &[1.5, 1.5]) - 0.4 / 2f64.sqrt()).abs() < 1e-9);
        let n = separating_normal(&rows(&tri()), &[1.2, 1.2], &[1.5, 1.5]).unwrap();
        assert!((n[0] - n[1]).abs() < 1e-9 && n[0] > 0.0, "{n:?}");
    }

    #[test]
    fn box_inside_or_touching_the_triangle_meets_it() {
        let h = Hull::new(&rows(&tri()));
        assert!(h.meets_box(&[0.2, 0.2], &[0.4, 0.4]));
        // touching the hypotenuse at (1, 1)
        assert!(h.meets_box(&[1.0, 1.0], &[1.5, 1.5]));
        assert!(separating_normal(&rows(&tri()), &[1.0, 1.0], &[1.5, 1.5]).is_none());
        // a box containing the whole triangle
        assert!(h.meets_box(&[-1.0, -1.0], &[3.0, 3.0]));
    }

    #[test]
    fn ball_and_box_distance() {
        let b = Aabb {
            lo: vec![0.0, 0.0],
            hi: vec![1.0, 1.0],
        };
        let near = Shape::Ball {
            center: vec![2.0, 0.5],
            radius: 1.0,
        };
        let far = Shape::Ball {
            center: vec![2.0, 2.0],
            radius: 1.0,
        };
        assert!(box_meets_shape(&b, 0.0, &near));
        assert!(!box_meets_shape(&b, 0.0, &far));
        assert!(box_meets_shape(&b, 0.5, &far));
        let d = Collider::new(&far).distance_to_box(&b.lo, &b.hi);
        assert!((d - (2f64.sqrt() - 1.0)).abs() < 1e-12, "{d}");
    }

    #[test]
    fn interior_and_duplicate_points_are_dropped() {
        let mut pts = tri();
        pts.push(vec![0.5, 0.5]);
        pts.push(vec![2.0, 0.0]);
        pts.push(vec![1.0, 0.0]); // on an edge
        let h = Hull::new(&rows(&pts));
        assert_eq!(h.vertex_count(), 3, "{:?}", h.vertices());
        // a 1000-point circle keeps every point
        let circle: Vec<Vec<f64>> = (0..1000)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 1000.0;
                vec![50.0 + 40.0 * a.cos(), 50.0 + 40.0 * a.sin()]
            })
            .collect();
        assert_eq!(Hull::new(&rows(&circle)).vertex_count(), 1000);
    }

    #[test]
    fn degenerate_hulls_are_points_segments_and_plates() {
        // one point (repeated)
        let p = Hull::new(&rows(&[vec![1.0, 1.0], vec![1.0, 1.0]]));
        assert_eq!(p.vertex_count(), 1);
        assert!(p.meets_box(&[1.0, 0.0], &[2.0, 2.0]));
        assert!(!p.meets_box(&[1.1, 0.0], &[2.0, 2.0]));
        // collinear points in the plane: a segment from (0,0) to (4,4)
        let seg: Vec<Vec<f64>> = (0..5).map(|k| vec![k as f64, k as f64]).collect();
        let s = Hull::new(&rows(&seg));
        assert_eq!(s.vertex_count(), 2, "{:?}", s.vertices());
        assert!(s.meets_box(&[1.9, 1.9], &[2.1, 2.1]));
        assert!(!s.meets_box(&[2.2, 1.0], &[3.0, 1.9]));
        // coplanar points in space: the square plate z = 1
        let plate: Vec<Vec<f64>> = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [1.0, 1.0]]
            .iter()
            .map(|q| vec![q[0], q[1], 1.0])
            .collect();
        let pl = Hull::new(&rows(&plate));
        assert_eq!(pl.vertex_count(), 4, "{:?}", pl.vertices());
        assert!(pl.meets_box(&[0.5, 0.5, 0.9], &[0.6, 0.6, 1.1]));
        assert!(!pl.meets_box(&[0.5, 0.5, 1.1], &[0.6, 0.6, 1.2]));
        let n = separating_normal(&rows(&plate), &[0.5, 0.5, 1.1], &[0.6, 0.6, 1.2]).unwrap();
        assert_eq!(n, vec![0.0, 0.0, 1.0]);
        // collinear in space, and huge coordinates: no panic, nothing lost
        let line: Vec<Vec<f64>> = (0..4)
            .map(|k| vec![k as f64 * 1e300, 0.0, -1e300])
            .collect();
        let l = Hull::new(&rows(&line));
        assert!(l.vertex_count() >= 2);
        assert!(l.meets_box(&[2.9e300, -1.0, -1.1e300], &[3.1e300, 1.0, -0.9e300]));
    }

    #[test]
    fn solid_hull_in_space() {
        // the unit cube's corners plus its centre, in space
        let mut cube: Vec<Vec<f64>> = (0..8)
            .map(|m| (0..3).map(|k| (m >> k & 1) as f64).collect())
            .collect();
        cube.push(vec![0.5, 0.5, 0.5]);
        let h = Hull::new(&rows(&cube));
        assert_eq!(h.vertex_count(), 8);
        assert!(h.meets_box(&[0.4, 0.4, 0.4], &[0.6, 0.6, 0.6]));
        assert!(!h.meets_box(&[1.1, 0.0, 0.0], &[2.0, 1.0, 1.0]));
        // past the cube's corner diagonal plane x + y + z = 3 only via a
        // tetrahedron: hull of (0,0,0), (1,0,0), (0,1,0), (0,0,1)
        let tet = vec![
            vec![0.0, 0.0, 0.0],
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
        ];
        let t = Hull::new(&rows(&tet));
        assert!(!t.meets_box(&[0.4, 0.4, 0.4], &[0.6, 0.6, 0.6]));
        let n = separating_normal(&rows(&tet), &[0.4, 0.4, 0.4], &[0.6, 0.6, 0.6]).unwrap();
        assert!(
            n.iter().all(|x| (x - n[0]).abs() < 1e-9 && *x > 0.0),
            "{n:?}"
        );
    }
}
