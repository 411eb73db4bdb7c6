//! Single-agent obligations: `obstacle` (box, ball, convex hull), `arena`,
//! `start`, `reach-stay`, `wellformed`. One builder per shape, one test per
//! perturbation.

mod common;

use common::*;
use tubecert::check::Verdict;

/// a0 moves along x from 0 to 10 over [0, 100] with y ∈ [0, 1]; the
/// obstacle TOML is given.
fn passing(obstacle: &str, radius: f64, clearance: f64) -> (tubecert::Scenario, tubecert::Plan) {
    let s = scenario(1, 2, 100.0, radius, clearance, obstacle);
    let a = sweeping_x("a0", 1.0);
    let p = plan(&s, vec![a]);
    (s, p)
}

fn obstacle_box(y_lo: f64) -> String {
    format!("[[obstacles]]\nname = \"o\"\nbox = {{ lo = [5.0, {y_lo:?}], hi = [6.0, 3.0] }}\n")
}

#[test]
fn box_obstacle_separated() {
    let (s, p) = passing(&obstacle_box(1.5), 0.0, 0.0);
    assert!(verdict(&s, &p, "obstacle/a0/o").is_certified());
}

#[test]
fn box_obstacle_touching() {
    let (s, p) = passing(&obstacle_box(1.0), 0.0, 0.0);
    let t = refuted_at(&verdict(&s, &p, "obstacle/a0/o"));
    assert!((40.0..=60.0).contains(&t), "{t}");
}

#[test]
fn box_obstacle_radius_and_clearance() {
    let (s, p) = passing(&obstacle_box(1.5), 0.3, 0.3);
    assert!(matches!(
        verdict(&s, &p, "obstacle/a0/o"),
        Verdict::Refuted(_)
    ));
    let (s, p) = passing(&obstacle_box(1.5), 0.3, 0.1);
    assert!(verdict(&s, &p, "obstacle/a0/o").is_certified());
}

fn ball(cy: f64, r: f64) -> String {
    format!("[[obstacles]]\nname = \"b\"\nball = {{ center = [5.5, {cy:?}], radius = {r:?} }}\n")
}

#[test]
fn ball_obstacle_separated() {
    let (s, p) = passing(&ball(2.0, 0.9), 0.0, 0.0);
    assert!(verdict(&s, &p, "obstacle/a0/b").is_certified());
}

#[test]
fn ball_obstacle_colliding() {
    let (s, p) = passing(&ball(2.0, 1.1), 0.0, 0.0);
    let t = refuted_at(&verdict(&s, &p, "obstacle/a0/b"));
    assert!((44.0..=56.0).contains(&t), "{t}");
}

#[test]
fn ball_obstacle_corner_is_euclidean() {
    // ball centred diagonally off the start corner (1, 1) of the tube at t = 0:
    // the box [0,1]^2 at t = 0 is sqrt(2)·0.5 ≈ 0.707 from (1.5, 1.5)...
    // the tube moves away in x, so only t ≈ 0 matters
    let (s, p) = passing(
        "[[obstacles]]\nname = \"b\"\nball = { center = [-0.5, 1.5], radius = 0.7 }\n",
        0.0,
        0.0,
    );
    assert!(verdict(&s, &p, "obstacle/a0/b").is_certified());
    let (s, p) = passing(
        "[[obstacles]]\nname = \"b\"\nball = { center = [-0.5, 1.5], radius = 0.72 }\n",
        0.0,
        0.0,
    );
    assert!(matches!(
        verdict(&s, &p, "obstacle/a0/b"),
        Verdict::Refuted(_)
    ));
}

fn hull(offset: f64) -> String {
    // triangle below the line x + y = 5 + offset... placed above the tube's path
    format!(
        "[[obstacles]]\nname = \"h\"\nconvex = {{ points = [[5.0, {a:?}], [8.0, {a:?}], [5.0, {b:?}]] }}\n",
        a = 1.0 + offset,
        b = 4.0
    )
}

#[test]
fn convex_obstacle_separated_by_a_kernel_checked_hyperplane() {
    let (s, p) = passing(&hull(0.2), 0.0, 0.0);
    let v = verdict(&s, &p, "obstacle/a0/h");
    assert!(v.is_certified(), "{v:?}");
}

#[test]
fn convex_obstacle_colliding() {
    let (s, p) = passing(&hull(-0.2), 0.0, 0.0);
    let t = refuted_at(&verdict(&s, &p, "obstacle/a0/h"));
    assert!((40.0..=80.0).contains(&t), "{t}");
}

#[test]
fn convex_obstacle_diagonal_gap() {
    // triangle (6,3),(9,3),(9,0.. ) whose hypotenuse passes diagonally above the
    // box's top-right corner: only a tilted plane separates
    let (s, p) = passing("[[obstacles]]\nname = \"h\"\nconvex = { points = [[20.0, 1.2], [20.0, 5.0], [16.0, 5.0]] }\n", 0.0, 0.0);
    assert!(verdict(&s, &p, "obstacle/a0/h").is_certified());
}

#[test]
fn arena_containment_and_escape() {
    let (s, p) = passing("", 0.0, 0.0);
    assert!(verdict(&s, &p, "arena/a0").is_certified());
    let s = scenario(1, 2, 100.0, 0.0, 0.0, "");
    let a = one_segment(
        "a0",
        [0.0, 100.0],
        vec![vec![0.0, 1000.0], vec![0.0]],
        vec![vec![1.0, 1000.5], vec![1.0]],
    );
    let p = plan(&s, vec![a]);
    let t = refuted_at(&verdict(&s, &p, "arena/a0"));
    assert!(t > 99.9, "{t}");
}

#[test]
fn start_and_reach_stay() {
    let s = scenario(1, 2, 100.0, 0.0, 0.0, "");
    // from the start box [-900,-899]x[-990,-989] to the target [-900,-899]x[989,990] by t = 50
    let a = arrive_and_stay(
        "a0",
        50.0,
        100.0,
        vec![vec![-899.9], vec![-989.9, 989.1]],
        vec![vec![-899.1], vec![-989.1, 989.9]],
    );
    let mut s2 = s.clone();
    s2.agents[0].deadline = 50.0;
    let p = plan(&s2, vec![a]);
    assert!(verdict(&s2, &p, "start/a0").is_certified());
    assert!(verdict(&s2, &p, "reach-stay/a0").is_certified());
    assert!(verdict(&s2, &p, "wellformed/a0").is_certified());
    // a deadline before arrival is refuted
    let mut s3 = s2.clone();
    s3.agents[0].deadline = 40.0;
    let t = refuted_at(&verdict(&s3, &p, "reach-stay/a0"));
    assert!((40.0..50.0).contains(&t));
}

#[test]
fn wellformed_rejects_jumps_and_narrow_tubes() {
    let s = scenario(1, 2, 100.0, 0.0, 0.0, "");
    let a = tube(
        "a0",
        vec![
            still(0.0, 50.0, &[0.0, 0.0], &[1.0, 1.0]),
            still(50.0, 100.0, &[0.0, 0.5], &[1.0, 1.0]),
        ],
    );
    let p = plan(&s, vec![a]);
    assert_eq!(refuted_at(&verdict(&s, &p, "wellformed/a0")), 50.0);
    // width dips to 0.005 < min_width 0.01 at t = 70
    let up = parabola(0.0, 100.0, 0.005, 1e-4, 70.0);
    let a = one_segment(
        "a0",
        [0.0, 100.0],
        vec![vec![0.0], vec![0.0]],
        vec![vec![1.0], up],
    );
    let p = plan(&s, vec![a]);
    let t = refuted_at(&verdict(&s, &p, "wellformed/a0"));
    assert!((t - 70.0).abs() < 7.1, "{t}");
}

#[test]
fn hostile_huge_coefficients_do_not_panic() {
    let obstacles = format!("{}{}{}", obstacle_box(1.5), ball(2.0, 0.9), hull(0.2));
    let s = scenario(2, 2, 100.0, 0.1, 0.1, &obstacles);
    let big = f64::MAX;
    let a = one_segment(
        "a0",
        [0.0, 100.0],
        vec![vec![-big, big, -big], vec![big]],
        vec![vec![big, big, big], vec![big]],
    );
    let b = tube(
        "a1",
        vec![
            seg(
                0.0,
                1e-300,
                vec![vec![-big], vec![-big]],
                vec![vec![big], vec![big]],
            ),
            still(1e-300, 100.0, &[-big, -big], &[big, big]),
        ],
    );
    let p = plan(&s, vec![a, b]);
    let settings = tubecert::check::Settings {
        max_slabs: 2000,
        ..Default::default()
    };
    let r = tubecert::check::check(&s, &p, &settings).unwrap();
    // nothing panics; a0 lies at y = f64::MAX, far above every obstacle (true);
    // a1 covers the whole plane, so nothing involving it is certified
    for res in &r.results {
        let id = res.obligation.id.as_str();
        if id.starts_with("obstacle/a0/") {
            assert!(res.verdict.is_certified(), "{id}: {:?}", res.verdict);
        }
        if id.starts_with("pair/") || id.starts_with("obstacle/a1/") || id.starts_with("arena/") {
            assert!(!res.verdict.is_certified(), "{id}");
        }
    }
}
