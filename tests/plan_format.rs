//! The plan format (`tubecert-plan/v1`, docs/formats.md §2): a plan written and read
//! back is bit-identical; every structural rule is enforced with its field
//! path; `validate_against` ties a plan to its scenario; no JSON input makes
//! the loader panic.

#[path = "support/json_gen.rs"]
mod json_gen;

use proptest::prelude::*;
use serde_json::{json, Value};
use tubecert::plan::{
    Collision, Failure, Negotiation, NegotiationStatus, PlanError, Round, TubeVersion, PLAN_FORMAT,
};
use tubecert::poly::MAX_DEGREE;
use tubecert::scenario::{self, Syntax};
use tubecert::{Plan, Scenario, Segment, Tube};

/// Awkward values: signed zero, subnormals, the extremes, inexact sums.
const AWKWARD: [f64; 14] = [
    -0.0,
    0.0,
    5e-324,
    -5e-324,
    1e-310,
    f64::MIN_POSITIVE,
    1e-300,
    0.1 + 0.2,
    1.0 / 3.0,
    std::f64::consts::PI,
    f64::MAX,
    f64::MIN,
    123456789.12345679,
    -2.5e-8,
];

fn seg(t0: f64, t1: f64, lower: Vec<Vec<f64>>, upper: Vec<Vec<f64>>) -> Segment {
    Segment::new(t0, t1, lower, upper).expect("valid segment")
}

fn negotiation() -> Negotiation {
    let v = |agent: &str, version| TubeVersion {
        agent: agent.to_string(),
        version,
    };
    Negotiation {
        status: NegotiationStatus::Failed,
        order: "sequential".to_string(),
        rounds: vec![
            Round {
                iteration: 1,
                hub: "robot-1".to_string(),
                uploaded: vec![v("robot-2", 0)],
                collision: Some(Collision {
                    with: vec!["robot-2".to_string()],
                    t_lo: 0.1 + 0.2,
                    t_hi: 1e-300,
                }),
                updated: v("robot-1", 1),
                t_freeze: Some(-0.0),
                action: None,
            },
            Round {
                iteration: 2,
                hub: "robot-2".to_string(),
                uploaded: vec![v("robot-1", 1)],
                collision: None,
                updated: v("robot-2", 0),
                t_freeze: None,
                action: None,
            },
        ],
        failure: Some(Failure {
            agents: vec!["robot-1".to_string(), "robot-2".to_string()],
            window: [5e-324, 199.99999999999997],
            cause: "stalemate".to_string(),
        }),
        repair: None,
    }
}

/// Two 2-D tubes over [0, 200], with every awkward value as a coefficient.
fn awkward_plan() -> Plan {
    let t1 = 0.1 + 0.2;
    let t2 = 1.0000000000000002;
    let a = Tube::new(
        "robot-1",
        vec![
            seg(
                0.0,
                t1,
                vec![AWKWARD[..7].to_vec(), vec![-0.0]],
                vec![AWKWARD[7..].to_vec(), vec![1.0, 2.0]],
            ),
            seg(
                t1,
                t2,
                vec![vec![5e-324], vec![1e-300; MAX_DEGREE + 1]],
                vec![vec![f64::MAX], vec![0.1 + 0.2]],
            ),
            seg(
                t2,
                200.0,
                vec![vec![0.0], vec![0.0]],
                vec![vec![1.0], vec![1.0]],
            ),
        ],
    )
    .unwrap();
    let b = Tube::new(
        "robot-2",
        vec![seg(
            0.0,
            200.0,
            vec![vec![-1e-310], vec![3.0]],
            vec![vec![1.0], vec![4.0]],
        )],
    )
    .unwrap();
    Plan::new(
        "paper-robots-2d",
        Some("ab".repeat(32)),
        vec![a, b],
        Some(negotiation()),
    )
    .unwrap()
}

/// Every f64 of a plan, in a fixed order, as bits.
fn bits(p: &Plan) -> Vec<u64> {
    let mut out = vec![p.horizon.to_bits()];
    for t in &p.tubes {
        for s in t.segments() {
            out.push(s.t0().to_bits());
            out.push(s.t1().to_bits());
            for c in s.lower_all().iter().chain(s.upper_all()) {
                out.push(c.len() as u64);
                out.extend(c.iter().map(|x| x.to_bits()));
            }
        }
    }
    if let Some(n) = &p.negotiation {
        for r in &n.rounds {
            if let Some(c) = &r.collision {
                out.extend([c.t_lo.to_bits(), c.t_hi.to_bits()]);
            }
            out.extend(r.t_freeze.map(f64::to_bits));
        }
        out.extend(n.failure.iter().flat_map(|f| f.window.map(f64::to_bits)));
    }
    out
}

fn read(text: &str) -> Plan {
    Plan::from_json_str(text).unwrap_or_else(|e| panic!("valid plan rejected: {e}\n{text}"))
}

// --- round trip -----------------------------------------------------------------

#[test]
fn written_and_read_back_is_bit_identical() {
    let plan = awkward_plan();
    let text = plan.to_json_string();
    let back = read(&text);
    assert_eq!(bits(&back), bits(&plan));
    assert_eq!(back.negotiation, plan.negotiation);
    assert_eq!(back.scenario, plan.scenario);
    assert_eq!(back.scenario_sha256, plan.scenario_sha256);
    assert_eq!(
        back.tubes.iter().map(|t| t.agent()).collect::<Vec<_>>(),
        ["robot-1", "robot-2"]
    );
    // Writing again gives the same bytes.
    assert_eq!(back.to_json_string(), text);
    // -0.0 keeps its sign in the file.
    assert!(text.contains("-0.0"), "{text}");
    assert_eq!(
        back.tubes[0].segments()[0].lower_coeffs(1)[0].to_bits(),
        (-0.0f64).to_bits()
    );
    // From the JSON value too (the path used for plans embedded in certificates).
    let from_value = Plan::from_json_value(plan.to_json_value()).unwrap();
    assert_eq!(bits(&from_value), bits(&plan));
}

#[test]
fn save_and_load_through_a_file() {
    let plan = awkward_plan();
    let path = std::env::temp_dir().join(format!("tubecert-plan-{}.json", std::process::id()));
    plan.save(&path).unwrap();
    let back = Plan::load(&path);
    std::fs::remove_file(&path).unwrap();
    assert_eq!(bits(&back.unwrap()), bits(&plan));
}

#[test]
fn optional_parts_may_be_absent() {
    let tube = Tube::new(
        "solo",
        vec![seg(0.0, 3.0, vec![vec![0.0]], vec![vec![1.0]])],
    )
    .unwrap();
    let plan = Plan::new("s", None, vec![tube], None).unwrap();
    let value = plan.to_json_value();
    assert_eq!(value.get("scenario_sha256"), None);
    assert_eq!(value.get("negotiation"), None);
    let back = read(&plan.to_json_string());
    assert_eq!(back, plan);
    assert_eq!(back.horizon, 3.0);
}

/// `Plan::canonical_sha256s` (streamed, a tube at a time) against the
/// canonical JSON of the plan's `Value` tree and of each tube's.
fn assert_streamed_hashes(plan: &Plan) {
    let tree = plan.to_json_value();
    let sha = |v: &Value| {
        tubecert::canonical::sha256_hex(&tubecert::canonical::to_canonical_bytes(v).unwrap())
    };
    let tubes: Vec<String> = tree["tubes"].as_array().unwrap().iter().map(sha).collect();
    assert_eq!(plan.canonical_sha256s().unwrap(), (sha(&tree), tubes));
}

#[test]
fn streamed_hashes_are_those_of_the_tree() {
    // with and without the optional members, and with no tube
    assert_streamed_hashes(&awkward_plan());
    let mut p = awkward_plan();
    p.negotiation = None;
    p.scenario_sha256 = None;
    assert_streamed_hashes(&p);
    p.tubes.truncate(1);
    assert_streamed_hashes(&p);
    p.tubes.clear();
    assert_streamed_hashes(&p);
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => any::<f64>().prop_filter("finite", |x| x.is_finite()),
        1 => prop::sample::select(AWKWARD.to_vec()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_plans_round_trip_bit_identically(
        dim in 1usize..4,
        steps in prop::collection::vec(finite().prop_map(f64::abs).prop_filter("positive", |x| *x > 0.0), 1..5),
        coeffs in prop::collection::vec(prop::collection::vec(finite(), 1..MAX_DEGREE + 2), 32),
    ) {
        // Breakpoints: running sums of positive steps (strictly increasing
        // unless a step is absorbed by rounding; skip those).
        let mut times = vec![0.0];
        for s in steps {
            let next = times[times.len() - 1] + s;
            if next.is_finite() && next > times[times.len() - 1] {
                times.push(next);
            }
        }
        prop_assume!(times.len() >= 2);
        let mut pick = coeffs.iter().cycle();
        let segments: Vec<Segment> = times
            .windows(2)
            .map(|w| {
                let lower = (0..dim).map(|_| pick.next().unwrap().clone()).collect();
                let upper = (0..dim).map(|_| pick.next().unwrap().clone()).collect();
                seg(w[0], w[1], lower, upper)
            })
            .collect();
        let plan = Plan::new("p", None, vec![Tube::new("a", segments).unwrap()], None).unwrap();
        let text = plan.to_json_string();
        let back = Plan::from_json_str(&text).unwrap();
        prop_assert_eq!(bits(&back), bits(&plan));
        prop_assert_eq!(back.to_json_string(), text);
        assert_streamed_hashes(&plan);
    }
}

// --- structural rules -------------------------------------------------------------

/// A valid plan document: two 2-D tubes over [0, 200].
fn doc() -> Value {
    json!({
        "format": "tubecert-plan/v1",
        "scenario": "two",
        "horizon": 200.0,
        "tubes": [
            { "agent": "a", "segments": [
                { "t0": 0.0, "t1": 40.0, "lower": [[1.0, 1.5], [1.0]], "upper": [[2.0, 2.5], [2.0]] },
                { "t0": 40.0, "t1": 200.0, "lower": [[1.5], [1.0]], "upper": [[2.5], [2.0]] } ] },
            { "agent": "b", "segments": [
                { "t0": 0.0, "t1": 200.0, "lower": [[8.0], [1.0]], "upper": [[9.0], [2.0]] } ] }
        ],
        "negotiation": { "status": "resolved", "order": "sequential", "rounds": [
            { "iteration": 1, "hub": "a", "uploaded": [{ "agent": "b", "version": 0 }],
              "updated": { "agent": "a", "version": 0 } } ] }
    })
}

/// The issue of a rejected document.
fn rejection(text: &str) -> (String, String) {
    match Plan::from_json_str(text) {
        Ok(_) => panic!("invalid plan accepted:\n{text}"),
        Err(PlanError::Invalid(i)) => (i.path, i.rule),
        Err(e) => panic!("unexpected error {e}"),
    }
}

fn rejected_with(v: Value, path: &str, rule: &str) {
    let text = serde_json::to_string_pretty(&v).unwrap();
    let (p, r) = rejection(&text);
    assert_eq!(p, path, "{r}\n{text}");
    assert!(r.contains(rule), "{p}: {r:?} lacks {rule:?}");
}

#[test]
fn the_reference_document_is_valid() {
    let plan = read(&doc().to_string());
    assert_eq!(plan.tubes.len(), 2);
    assert_eq!(plan.tube("a").unwrap().breakpoints(), [0.0, 40.0, 200.0]);
    assert_eq!(
        plan.negotiation.unwrap().status,
        NegotiationStatus::Resolved
    );
}

#[test]
fn segments_must_be_contiguous_from_zero_to_the_horizon() {
    let mut v = doc();
    v["tubes"][0]["segments"][1]["t0"] = json!(40f64.next_up());
    rejected_with(v, "tubes[0].segments[1].t0", "segments must be contiguous");

    let mut v = doc();
    v["tubes"][1]["segments"][0]["t0"] = json!(1e-300);
    rejected_with(
        v,
        "tubes[1].segments[0].t0",
        "the first segment must start at 0",
    );

    let mut v = doc();
    v["tubes"][0]["segments"][1]["t1"] = json!(199.99999999999997);
    rejected_with(
        v,
        "tubes[0].segments[1].t1",
        "the last segment must end at the horizon 200",
    );

    let mut v = doc();
    v["horizon"] = json!(100.0);
    rejected_with(v, "tubes[0].segments[1].t1", "must end at the horizon 100");

    // Overlapping segments are not contiguous either.
    let mut v = doc();
    v["tubes"][0]["segments"][1]["t0"] = json!(30.0);
    rejected_with(v, "tubes[0].segments[1].t0", "contiguous");

    let mut v = doc();
    v["tubes"][1]["segments"] = json!([]);
    rejected_with(v, "tubes[1].segments", "at least one segment");

    let mut v = doc();
    v["tubes"] = json!([]);
    rejected_with(v, "tubes", "at least one tube");
}

#[test]
fn segment_rules() {
    let mut v = doc();
    v["tubes"][0]["segments"][0]["t1"] = json!(0.0);
    v["tubes"][0]["segments"][1]["t0"] = json!(0.0);
    rejected_with(v, "tubes[0].segments[0].t1", "must be greater than t0");

    let mut v = doc();
    v["tubes"][1]["segments"][0]["t0"] = json!(200.0);
    rejected_with(v, "tubes[1].segments[0].t1", "must be greater than t0");

    let mut v = doc();
    v["tubes"][0]["segments"][0]["lower"][1] = json!([]);
    rejected_with(
        v,
        "tubes[0].segments[0].lower[1]",
        "needs at least one coefficient",
    );

    let mut v = doc();
    v["tubes"][0]["segments"][0]["upper"][0] = json!([]);
    rejected_with(
        v,
        "tubes[0].segments[0].upper[0]",
        "needs at least one coefficient",
    );

    let mut v = doc();
    v["tubes"][0]["segments"][0]["lower"] = json!([]);
    v["tubes"][0]["segments"][0]["upper"] = json!([]);
    rejected_with(
        v,
        "tubes[0].segments[0].lower",
        "one coefficient list per dimension",
    );

    // Degree MAX_DEGREE is allowed, one more is not.
    let mut v = doc();
    v["tubes"][1]["segments"][0]["upper"][1] = json!(vec![2.0; MAX_DEGREE + 1]);
    assert_eq!(
        read(&v.to_string()).tubes[1].segments()[0].max_degree(),
        MAX_DEGREE
    );
    v["tubes"][1]["segments"][0]["upper"][1] = json!(vec![2.0; MAX_DEGREE + 2]);
    rejected_with(
        v,
        "tubes[1].segments[0].upper[1]",
        &format!("degree {} exceeds the limit {MAX_DEGREE}", MAX_DEGREE + 1),
    );
}

#[test]
fn dimensions_must_agree() {
    // Within a segment: upper has 3 dimensions, lower 2.
    let mut v = doc();
    v["tubes"][1]["segments"][0]["upper"] = json!([[9.0], [2.0], [3.0]]);
    rejected_with(
        v,
        "tubes[1].segments[0].upper",
        "has 3 dimensions but lower has 2",
    );

    // Between segments of a tube.
    let mut v = doc();
    v["tubes"][0]["segments"][1]["lower"] = json!([[1.5], [1.0], [0.0]]);
    v["tubes"][0]["segments"][1]["upper"] = json!([[2.5], [2.0], [1.0]]);
    rejected_with(
        v,
        "tubes[0].segments[1]",
        "has 3 dimensions, segment 0 has 2",
    );

    // Between tubes.
    let mut v = doc();
    v["tubes"][1]["segments"][0]["lower"] = json!([[8.0]]);
    v["tubes"][1]["segments"][0]["upper"] = json!([[9.0]]);
    rejected_with(v, "tubes[1]", "has dimension 1, tubes[0] has 2");
}

#[test]
fn header_rules() {
    let mut v = doc();
    v["format"] = json!("tubecert-plan/v2");
    rejected_with(v, "format", "unsupported format \"tubecert-plan/v2\"");

    let mut v = doc();
    v["tubes"][1]["agent"] = json!("a");
    rejected_with(v, "tubes[1].agent", "duplicate tube for agent \"a\"");

    for h in [json!(0.0), json!(-200.0), json!(-0.0)] {
        let mut v = doc();
        v["horizon"] = h;
        rejected_with(v, "horizon", "must be a positive finite number");
    }

    let mut v = doc();
    v["scenario_sha256"] = json!("AB".repeat(32));
    rejected_with(v, "scenario_sha256", "64 lower-case hex digits");
    let mut v = doc();
    v["scenario_sha256"] = json!("ab".repeat(31));
    rejected_with(v, "scenario_sha256", "64 lower-case hex digits");
}

#[test]
fn unknown_missing_and_mistyped_fields_name_their_path() {
    type Edit = fn(&mut Value);
    let cases: Vec<(Edit, &str, &str)> = vec![
        (
            |v| v["colour"] = json!(1),
            "colour",
            "unknown field `colour`",
        ),
        (
            |v| v["tubes"][1]["color"] = json!(1),
            "tubes[1].color",
            "unknown field `color`",
        ),
        (
            |v| v["tubes"][0]["segments"][1]["t2"] = json!(1),
            "tubes[0].segments[1].t2",
            "unknown field `t2`",
        ),
        (
            |v| v["negotiation"]["extra"] = json!(1),
            "negotiation.extra",
            "unknown field `extra`",
        ),
        (
            |v| v["negotiation"]["rounds"][0]["note"] = json!(1),
            "negotiation.rounds[0].note",
            "unknown field `note`",
        ),
        (
            |v| v["negotiation"]["rounds"][0]["updated"]["v"] = json!(1),
            "negotiation.rounds[0].updated.v",
            "unknown field `v`",
        ),
        (
            |v| drop(v.as_object_mut().unwrap().remove("horizon")),
            "",
            "missing field `horizon`",
        ),
        (
            |v| {
                drop(
                    v["tubes"][0]["segments"][0]
                        .as_object_mut()
                        .unwrap()
                        .remove("upper"),
                )
            },
            "tubes[0].segments[0]",
            "missing field `upper`",
        ),
        (
            |v| v["tubes"][0]["segments"][0]["t0"] = json!("0"),
            "tubes[0].segments[0].t0",
            "expected a number",
        ),
        (
            |v| v["tubes"][1]["segments"][0]["lower"][0][0] = Value::Null,
            "tubes[1].segments[0].lower[0][0]",
            "expected a number",
        ),
        (
            |v| v["tubes"][1]["agent"] = json!(7),
            "tubes[1].agent",
            "invalid type: integer `7`",
        ),
        (
            |v| v["negotiation"]["status"] = json!("maybe"),
            "negotiation.status",
            "unknown variant `maybe`",
        ),
        (
            |v| v["negotiation"]["rounds"][0]["iteration"] = json!(-1),
            "negotiation.rounds[0].iteration",
            "invalid value",
        ),
        (|v| v["tubes"] = json!({}), "tubes", "expected an array"),
    ];
    for (edit, path, rule) in cases {
        let mut v = doc();
        edit(&mut v);
        rejected_with(v, path, rule);
    }
}

#[test]
fn syntax_rejections() {
    let text = serde_json::to_string_pretty(&doc()).unwrap();
    for (bad, rule) in [
        (
            text.replacen(
                "\"horizon\": 200.0",
                "\"horizon\": 200.0, \"horizon\": 100.0",
                1,
            ),
            "duplicate key \"horizon\"",
        ),
        (
            text.replacen("\"t0\": 40.0", "\"t0\": 40.0, \"t0\": 40.0", 1),
            "duplicate key \"t0\"",
        ),
        (
            text.replacen("\"horizon\": 200.0", "\"horizon\": NaN", 1),
            "JSON syntax error",
        ),
        (
            text.replacen("\"horizon\": 200.0", "\"horizon\": 1e400", 1),
            "JSON syntax error",
        ),
        (
            text.replacen("\"horizon\": 200.0", "\"horizon\": Infinity", 1),
            "JSON syntax error",
        ),
        (text.clone() + "{}", "JSON syntax error"),
        (String::new(), "JSON syntax error"),
        ("[".repeat(100_000), "nesting"),
    ] {
        assert_ne!(bad, text);
        let (path, r) = rejection(&bad);
        assert!(r.contains(rule), "{path}: {r:?} lacks {rule:?}");
    }
}

#[test]
fn programmatic_plans_are_checked_too() {
    let t = |agent: &str, h: f64, dim: usize| {
        Tube::new(
            agent,
            vec![seg(0.0, h, vec![vec![0.0]; dim], vec![vec![1.0]; dim])],
        )
        .unwrap()
    };
    let err = |r: Result<Plan, PlanError>| match r {
        Err(PlanError::Invalid(i)) => (i.path, i.rule),
        other => panic!("{other:?}"),
    };
    assert_eq!(err(Plan::new("s", None, vec![], None)).0, "tubes");
    assert_eq!(
        err(Plan::new(
            "s",
            None,
            vec![t("a", 1.0, 2), t("b", 2.0, 2)],
            None
        ))
        .0,
        "tubes[1].segments[0].t1"
    );
    assert_eq!(
        err(Plan::new(
            "s",
            None,
            vec![t("a", 1.0, 2), t("b", 1.0, 3)],
            None
        ))
        .0,
        "tubes[1]"
    );
    assert_eq!(
        err(Plan::new(
            "s",
            None,
            vec![t("a", 1.0, 2), t("a", 1.0, 2)],
            None
        ))
        .0,
        "tubes[1].agent"
    );
    assert_eq!(
        err(Plan::new("s", Some("x".into()), vec![t("a", 1.0, 2)], None)).0,
        "scenario_sha256"
    );
    // A negotiation log with a NaN could not be written as JSON.
    let mut n = negotiation();
    n.rounds[0].t_freeze = Some(f64::NAN);
    let (path, rule) = err(Plan::new("s", None, vec![t("a", 1.0, 2)], Some(n)));
    assert_eq!(path, "negotiation.rounds[0].t_freeze");
    assert!(rule.contains("finite"));
    let mut n = negotiation();
    n.failure.as_mut().unwrap().window[1] = f64::INFINITY;
    assert_eq!(
        err(Plan::new("s", None, vec![t("a", 1.0, 2)], Some(n))).0,
        "negotiation.failure.window[1]"
    );
    // Segments reject non-finite values and bad times directly.
    assert_eq!(
        Segment::new(0.0, f64::INFINITY, vec![vec![0.0]], vec![vec![1.0]])
            .unwrap_err()
            .path,
        "t1"
    );
    assert_eq!(
        Segment::new(f64::NAN, 1.0, vec![vec![0.0]], vec![vec![1.0]])
            .unwrap_err()
            .path,
        "t0"
    );
    assert_eq!(
        Segment::new(
            0.0,
            1.0,
            vec![vec![0.0]],
            vec![vec![1.0, f64::NEG_INFINITY]]
        )
        .unwrap_err()
        .path,
        "upper[0][1]"
    );
}

// --- against the scenario -------------------------------------------------------------

const SCENARIO: &str = include_str!("fixtures/plan_format-two.toml");

fn scenario() -> Scenario {
    scenario::from_str(SCENARIO, Syntax::Toml).expect("valid scenario")
}

fn against(v: Value) -> Result<(), (String, String)> {
    let plan = read(&v.to_string());
    plan.validate_against(&scenario()).map_err(|e| match e {
        PlanError::Invalid(i) => (i.path, i.rule),
        other => panic!("{other}"),
    })
}

#[test]
fn a_matching_plan_is_accepted() {
    assert_eq!(against(doc()), Ok(()));
    let mut v = doc();
    v["scenario_sha256"] = json!(scenario().canonical_sha256());
    assert_eq!(against(v.clone()), Ok(()));
    // Tube order need not follow the scenario's agent order.
    let tubes = v["tubes"].as_array_mut().unwrap();
    tubes.swap(0, 1);
    assert_eq!(against(v), Ok(()));
}

#[test]
fn mismatches_with_the_scenario_are_rejected() {
    let check = |v: Value, path: &str, rule: &str| {
        let (p, r) = against(v).expect_err("mismatch accepted");
        assert_eq!(p, path, "{r}");
        assert!(r.contains(rule), "{p}: {r:?} lacks {rule:?}");
    };

    let mut v = doc();
    v["tubes"].as_array_mut().unwrap().pop();
    check(v, "tubes", "no tube for agent \"b\"");

    let mut v = doc();
    v["tubes"][1]["agent"] = json!("c");
    check(v, "tubes[1].agent", "no agent \"c\" in the scenario");

    let mut v = doc();
    for t in v["tubes"].as_array_mut().unwrap() {
        for s in t["segments"].as_array_mut().unwrap() {
            s["lower"].as_array_mut().unwrap().push(json!([0.0]));
            s["upper"].as_array_mut().unwrap().push(json!([1.0]));
        }
    }
    check(
        v,
        "tubes[0]",
        "has dimension 3, the scenario has dimension 2",
    );

    let mut v = doc();
    v["horizon"] = json!(150.0);
    v["tubes"][0]["segments"][1]["t1"] = json!(150.0);
    v["tubes"][1]["segments"][0]["t1"] = json!(150.0);
    check(
        v,
        "horizon",
        "plan horizon 150 differs from the scenario horizon 200",
    );

    // The hash of a scenario that differs only in one agent's deadline.
    let other = scenario::from_str(
        &SCENARIO.replace("deadline = 150", "deadline = 151"),
        Syntax::Toml,
    )
    .unwrap();
    assert_ne!(other.canonical_sha256(), scenario().canonical_sha256());
    let mut v = doc();
    v["scenario_sha256"] = json!(other.canonical_sha256());
    check(v, "scenario_sha256", "plan was made for another scenario");
}

// --- never panic ----------------------------------------------------------------------

fn any_json() -> impl Strategy<Value = Value> {
    let numbers = prop::sample::select(vec![
        json!(0.0),
        json!(-0.0),
        json!(40.0),
        json!(200.0),
        json!(1e308),
        json!(u64::MAX),
    ]);
    let strings = prop::sample::select(vec![
        "a",
        "b",
        PLAN_FORMAT,
        "resolved",
        "failed",
        "sequential",
    ])
    .prop_map(|s| json!(s));
    let key = prop::sample::select(
        concat!(
            "format scenario scenario_sha256 horizon tubes agent segments t0 t1 lower upper ",
            "negotiation status order rounds iteration hub uploaded collision updated ",
            "t_freeze failure with t_lo t_hi version agents window cause x ",
        )
        .split_whitespace()
        .collect::<Vec<_>>(),
    )
    .prop_map(str::to_string);
    json_gen::any_json(
        vec![numbers.boxed(), strings.boxed()],
        key.boxed(),
        json_gen::Growth {
            depth: 6,
            size: 64,
            members: 8,
        },
    )
}

/// Replaces the `at`-th node (pre-order, modulo the count) by `new`, or
/// deletes it when `new` is `None`.
fn mutate(doc: &mut Value, at: usize, new: Option<Value>) {
    fn nodes(v: &Value) -> usize {
        1 + match v {
            Value::Array(a) => a.iter().map(nodes).sum(),
            Value::Object(o) => o.values().map(nodes).sum(),
            _ => 0,
        }
    }
    fn walk(v: &mut Value, at: &mut usize, new: &Option<Value>) -> bool {
        if *at == 0 {
            *at = usize::MAX;
            match new {
                Some(x) => *v = x.clone(),
                None => return true,
            }
            return false;
        }
        *at -= 1;
        match v {
            Value::Array(a) => {
                for i in 0..a.len() {
                    if walk(&mut a[i], at, new) {
                        a.remove(i);
                        return false;
                    }
                    if *at == usize::MAX {
                        return false;
                    }
                }
            }
            Value::Object(o) => {
                let keys: Vec<String> = o.keys().cloned().collect();
                for k in keys {
                    if walk(o.get_mut(&k).unwrap(), at, new) {
                        o.remove(&k);
                        return false;
                    }
                    if *at == usize::MAX {
                        return false;
                    }
                }
            }
            _ => {}
        }
        false
    }
    let mut at = at % nodes(doc);
    if walk(doc, &mut at, &new) {
        *doc = Value::Null;
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_json_never_panics_the_plan_loader(v in any_json()) {
        let text = serde_json::to_string(&v).unwrap();
        if let Ok(plan) = Plan::from_json_str(&text) {
            // Whatever is accepted round-trips and can be checked against a scenario.
            prop_assert_eq!(bits(&Plan::from_json_str(&plan.to_json_string()).unwrap()), bits(&plan));
            let _ = plan.validate_against(&scenario());
        }
        let _ = Plan::from_json_value(v);
    }

    #[test]
    fn mutated_plans_never_panic(edits in prop::collection::vec((any::<usize>(), prop::option::weighted(0.8, any_json())), 1..4)) {
        let mut v = doc();
        for (at, new) in edits {
            mutate(&mut v, at, new);
        }
        let text = serde_json::to_string(&v).unwrap();
        if let Ok(plan) = Plan::from_json_str(&text) {
            let back = Plan::from_json_str(&plan.to_json_string()).unwrap();
            prop_assert_eq!(bits(&back), bits(&plan));
            let _ = plan.validate_against(&scenario());
        }
    }
}

/// Lists with a limit stop at it while read (issue 12: a hostile plan costs
/// the limit's memory, not its size's), with the same words as the checks
/// after reading, and the hostile rest is only counted.
#[test]
fn lists_stop_at_their_limits_while_read() {
    let mut v = doc();
    v["tubes"][0]["segments"][0]["lower"] = json!(vec![vec![1.0]; 4]);
    rejected_with(
        v,
        "tubes[0].segments[0].lower",
        "4 dimensions exceed the limit 3",
    );
    let mut v = doc();
    v["tubes"][0]["segments"][0]["upper"][0] = json!(vec![2.0; 5000]);
    rejected_with(
        v,
        "tubes[0].segments[0].upper[0]",
        &format!("degree 4999 exceeds the limit {MAX_DEGREE}"),
    );
    let mut v = doc();
    let one = v["tubes"][1]["segments"][0].clone();
    v["tubes"][1]["segments"] = json!(vec![one; tubecert::tube::MAX_SEGMENTS + 1]);
    rejected_with(v, "tubes[1].segments", "too many segments");
    let mut v = doc();
    let one = v["tubes"][1].clone();
    let max = tubecert::scenario::validate::MAX_AGENTS;
    v["tubes"] = json!(vec![one; max + 1]);
    rejected_with(v, "tubes", "more tubes than the agent limit");
    // Typed errors keep serde_json's position (the plan has one syntax).
    let mut v = doc();
    v["horizon"] = json!("long");
    let (path, rule) = rejection(&v.to_string());
    assert_eq!(path, "horizon");
    assert!(rule.contains("at line 1 column"), "{rule}");
}
