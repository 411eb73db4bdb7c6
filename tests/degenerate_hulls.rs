//! Degenerate `convex` obstacles — a repeated point, collinear points (a thin
//! wall), coplanar points in space (a plate), fewer than `dimension + 1`
//! points, duplicates — are valid obstacles: validation decides their
//! intersections with the start and target sets exactly (parry's hull and
//! GJK, `geometry::collide`), never panics, and names the field; synthesis
//! routes around them and the trusted checker certifies the plan.

use tubecert::check;
use tubecert::negotiate;
use tubecert::pipeline;
use tubecert::scenario::{self, Scenario, Syntax};
use tubecert::synth;

/// A one-agent scenario (two agents in 3-D would not change anything) with
/// the given start box, target box and obstacle points.
fn scenario_text(dim: usize, start: (&str, &str), target: (&str, &str), points: &str) -> String {
    let arena = if dim == 2 {
        "lo = [0.0, 0.0], hi = [10.0, 10.0]"
    } else {
        "lo = [0.0, 0.0, 0.0], hi = [10.0, 10.0, 10.0]"
    };
    format!(
        "format = \"tubecert-scenario/v1\"\nname = \"degenerate\"\ndimension = {dim}\n\
         arena = {{ {arena} }}\n\
         [[obstacles]]\nname = \"thin\"\nconvex = {{ points = {points} }}\n\
         [defaults]\ndeadline = 20.0\nmin_width = 0.1\nmax_width = 0.3\n\
         dynamics = {{ model = \"single_integrator\" }}\n\
         [[agents]]\nname = \"a\"\nstart = {{ lo = {}, hi = {} }}\n\
         target = {{ lo = {}, hi = {} }}\n",
        start.0, start.1, target.0, target.1
    )
}

fn load(text: &str) -> Result<Scenario, Vec<(String, String)>> {
    scenario::from_str(text, Syntax::Toml).map_err(|e| {
        e.issues()
            .into_iter()
            .map(|i| (i.path, i.rule))
            .collect::<Vec<_>>()
    })
}

/// The scenario is rejected with exactly one issue, at `path`, saying the
/// set meets the obstacle.
fn rejected_at(text: &str, path: &str) {
    let issues = load(text).expect_err("a set meets the thin obstacle");
    assert_eq!(issues.len(), 1, "{issues:?}");
    assert_eq!(issues[0].0, path, "{issues:?}");
    assert!(
        issues[0].1.contains("intersects obstacle \"thin\""),
        "{issues:?}"
    );
}

const S2: (&str, &str) = ("[1.0, 1.0]", "[1.4, 1.4]");
const T2: (&str, &str) = ("[8.0, 8.0]", "[8.4, 8.4]");

#[test]
fn planar_point_segment_and_duplicates() {
    // A point repeated three times, inside the target set.
    let p = "[[8.2, 8.2], [8.2, 8.2], [8.2, 8.2]]";
    rejected_at(&scenario_text(2, S2, T2, p), "agents[0].target");
    // The same point just outside it.
    let p = "[[8.5, 8.2], [8.5, 8.2]]";
    load(&scenario_text(2, S2, T2, p)).expect("a point beside the target");
    // Collinear points (a wall along x + y = 3, with a duplicate and points
    // between the ends): its bounding box contains the start set, which
    // lies below the line (x + y <= 2.8).
    let wall = "[[0.0, 3.0], [1.0, 2.0], [1.0, 2.0], [2.0, 1.0], [3.0, 0.0]]";
    load(&scenario_text(2, S2, T2, wall)).expect("start set below the wall");
    // A start set reaching x + y = 3.2 crosses it.
    let s = ("[1.2, 1.2]", "[1.6, 1.6]");
    rejected_at(&scenario_text(2, s, T2, wall), "agents[0].start");
    // Two points only (fewer than dimension + 1).
    let two = "[[0.0, 1.2], [5.0, 1.2]]";
    rejected_at(&scenario_text(2, S2, T2, two), "agents[0].start");
}

const S3: (&str, &str) = ("[1.0, 1.0, 1.0]", "[1.4, 1.4, 1.4]");
const T3: (&str, &str) = ("[8.0, 8.0, 8.0]", "[8.4, 8.4, 8.4]");

#[test]
fn plates_and_segments_in_space() {
    // A triangular plate in the plane z = 1.2 (with its centroid and a
    // duplicate): its bounding box contains part of the start set.
    let plate = "[[0.0, 0.0, 1.2], [2.0, 0.0, 1.2], [0.0, 2.0, 1.2], \
                 [0.6, 0.6, 1.2], [2.0, 0.0, 1.2]]";
    rejected_at(&scenario_text(3, S3, T3, plate), "agents[0].start");
    // The same triangle over x + y <= 1.9: the start set's corner (1, 1)
    // lies beyond the hypotenuse.
    let small = "[[0.0, 0.0, 1.2], [1.9, 0.0, 1.2], [0.0, 1.9, 1.2], [0.5, 0.5, 1.2]]";
    load(&scenario_text(3, S3, T3, small)).expect("start set beyond the plate's edge");
    // Slightly above the start set.
    let above = "[[0.0, 0.0, 1.5], [2.0, 0.0, 1.5], [0.0, 2.0, 1.5], [2.0, 2.0, 1.5]]";
    load(&scenario_text(3, S3, T3, above)).expect("plate above the start set");
    // A segment in space (two points) through the target set's interior.
    let seg = "[[7.0, 7.0, 7.0], [9.0, 9.0, 9.0]]";
    rejected_at(&scenario_text(3, S3, T3, seg), "agents[0].target");
    // The same segment shifted off the diagonal, passing beside the target.
    let beside = "[[7.0, 7.5, 7.0], [9.0, 9.5, 9.0]]";
    load(&scenario_text(3, S3, T3, beside)).expect("segment beside the target");
}

#[test]
fn hostile_degenerate_hulls_never_panic() {
    // Huge and tiny coordinates, exact duplicates, nearly collinear points:
    // validation answers (accepts or rejects with a named field) without
    // panicking.
    for points in [
        "[[1e300, 1e300], [1e300, 1e300], [-1e300, -1e300]]",
        "[[1e-300, 1e-300], [2e-300, 2e-300], [3e-300, 3.0000000001e-300]]",
        "[[5.0, 5.0], [5.0, 5.0], [5.0, 5.0], [5.0, 5.0]]",
        "[[0.0, 5.0], [10.0, 5.0], [5.0, 5.000000000001], [5.0, 4.999999999999]]",
    ] {
        let text = scenario_text(2, S2, T2, points);
        let r = std::panic::catch_unwind(|| load(&text));
        let r = r.unwrap_or_else(|_| panic!("validation panicked on {points}"));
        if let Err(issues) = r {
            assert!(
                issues.iter().all(|(p, _)| p.starts_with("agents[0].")),
                "{issues:?}"
            );
        }
    }
}

/// Plans the scenario with the default method and checks it with the
/// trusted checker: every obligation certified.
fn plans_and_certifies(text: &str) {
    let s = load(text).expect("valid scenario");
    let plan = pipeline::plan_scenario(
        &s,
        &synth::Settings::default(),
        &negotiate::Settings::default(),
    )
    .expect("a plan around the thin obstacle");
    let report = check::check(&s, &plan, &check::Settings::default()).expect("checkable");
    assert_eq!(report.overall(), check::Overall::Certified);
}

#[test]
fn tubes_pass_a_wall_and_a_plate_and_are_certified() {
    // A diagonal wall (collinear points) across the straight line from the
    // start to the target, with a gap at either end.
    let wall = "[[2.0, 8.0], [3.5, 6.5], [5.0, 5.0], [6.5, 3.5], [8.0, 2.0]]";
    plans_and_certifies(&scenario_text(2, S2, T2, wall));
    // A square plate (coplanar points) across the diagonal in space.
    let plate = "[[2.0, 2.0, 8.0], [8.0, 8.0, 2.0], [2.0, 8.0, 5.0], [8.0, 2.0, 5.0], \
                 [5.0, 5.0, 5.0]]";
    plans_and_certifies(&scenario_text(3, S3, T3, plate));
}
