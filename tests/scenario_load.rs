//! The scenario loader and validator through the library API: one model and
//! one canonical hash whichever syntax a file uses, `[defaults]` merging, all
//! issues of a file collected, size limits, integer/float handling, and
//! property tests that no input — arbitrary bytes, arbitrary JSON documents,
//! random mutations of a valid scenario — makes the loaders panic.

#[path = "support/json_gen.rs"]
mod json_gen;

use proptest::prelude::*;
use serde_json::{json, Value};
use tubecert::scenario::validate::{
    HULL_TEST_OVERHEAD, MAX_AGENTS, MAX_HULL_POINTS, MAX_HULL_WORK, MAX_ISSUES, MAX_NAME_LEN,
    MAX_OBSTACLES,
};
use tubecert::scenario::{
    self, Controller, Dynamics, Issue, ScenarioError, Shape, Syntax, MAX_SCENARIO_BYTES,
    MAX_TOML_BYTES,
};
use tubecert::{Plan, Scenario};

/// Every feature of the format: all three obstacle shapes, all three models,
/// optional settings, per-agent overrides.
const KITCHEN_SINK: &str = include_str!("fixtures/scenario_load-kitchen-sink.toml");

fn toml_ok(text: &str) -> Scenario {
    scenario::from_str(text, Syntax::Toml)
        .unwrap_or_else(|e| panic!("valid TOML scenario rejected:\n{e}"))
}

fn json_ok(value: &Value) -> Scenario {
    let text = serde_json::to_string_pretty(value).expect("serialisable");
    scenario::from_str(&text, Syntax::Json)
        .unwrap_or_else(|e| panic!("valid JSON scenario rejected:\n{e}\n{text}"))
}

/// The TOML text as a JSON document (same fields, same values).
fn toml_to_json(text: &str) -> Value {
    let value: toml::Value = toml::from_str(text).expect("TOML");
    serde_json::to_value(value).expect("TOML values are JSON values")
}

fn issues(text: &str, syntax: Syntax) -> Vec<Issue> {
    match scenario::from_str(text, syntax) {
        Ok(_) => panic!("invalid scenario accepted:\n{text}"),
        Err(e) => e.issues(),
    }
}

fn shipped(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name);
    std::fs::read_to_string(path).expect("shipped scenario")
}

// --- one model, one hash ------------------------------------------------------

#[test]
fn toml_and_json_give_the_same_scenario_and_hash() {
    for text in [
        KITCHEN_SINK.to_string(),
        shipped("paper-robots-2d.toml"),
        shipped("paper-drones-3d.toml"),
        shipped("example1-four-agents.toml"),
        shipped("head-on-swap.toml"),
    ] {
        let from_toml = toml_ok(&text);
        let from_json = json_ok(&toml_to_json(&text));
        assert_eq!(from_toml, from_json);
        assert_eq!(from_toml.canonical_sha256(), from_json.canonical_sha256());
        assert_eq!(from_toml.canonical_sha256().len(), 64);
    }
}

#[test]
fn defaults_written_out_per_agent_hash_the_same() {
    let with_defaults = toml_ok(KITCHEN_SINK);
    let mut doc = toml_to_json(KITCHEN_SINK);
    let defaults = doc.as_object_mut().unwrap().remove("defaults").unwrap();
    for agent in doc["agents"].as_array_mut().unwrap() {
        for (k, v) in defaults.as_object().unwrap() {
            agent
                .as_object_mut()
                .unwrap()
                .entry(k.clone())
                .or_insert(v.clone());
        }
    }
    let explicit = json_ok(&doc);
    assert_eq!(explicit, with_defaults);
    assert_eq!(
        explicit.canonical_sha256(),
        with_defaults.canonical_sha256()
    );
}

#[test]
fn normalised_form_is_a_valid_scenario_with_the_same_hash() {
    let s = toml_ok(KITCHEN_SINK);
    let again = json_ok(&s.to_json_value());
    assert_eq!(again, s);
    assert_eq!(again.canonical_sha256(), s.canonical_sha256());
    assert_eq!(again.canonical_json(), s.canonical_json());
}

#[test]
fn layout_key_order_and_integer_literals_do_not_change_the_hash() {
    let base = toml_ok(KITCHEN_SINK);
    // Integer literals where floats are expected read as the same f64.
    let ints = KITCHEN_SINK
        .replace("horizon = 80.0", "horizon = 80")
        .replace("deadline = 80.0", "deadline = 8e1")
        .replace("lo = [0.0, 0.0]", "lo = [0, -0.0]")
        .replace("controller = { gain = 2.0 }", "controller = {gain=2}");
    assert_eq!(toml_ok(&ints).canonical_sha256(), base.canonical_sha256());
    // JSON with keys in reverse order and no whitespace.
    fn reversed(v: &Value) -> Value {
        match v {
            Value::Object(m) => {
                let mut out = serde_json::Map::new();
                let mut keys: Vec<&String> = m.keys().collect();
                keys.sort();
                for k in keys.into_iter().rev() {
                    out.insert(k.clone(), reversed(&m[k]));
                }
                Value::Object(out)
            }
            Value::Array(a) => Value::Array(a.iter().map(reversed).collect()),
            other => other.clone(),
        }
    }
    let text = serde_json::to_string(&reversed(&toml_to_json(KITCHEN_SINK))).unwrap();
    let s = scenario::from_str(&text, Syntax::Json).expect("valid");
    assert_eq!(s.canonical_sha256(), base.canonical_sha256());
}

#[test]
fn any_change_of_content_changes_the_hash() {
    let base = toml_ok(KITCHEN_SINK).canonical_sha256();
    for (old, new) in [
        ("deadline = 80.0", "deadline = 79.99999999999999"),
        ("name = \"a\"", "name = \"A\""),
        (
            "description = \"every feature of the format\"",
            "description = \"every feature of the format \"",
        ),
        ("priority = 3", "priority = 4"),
        ("radius = 1.0", "radius = 1.0000000000000002"),
        ("sample_period = 0.01", ""),
        ("clearance = 0.05", "clearance = 0.0"),
    ] {
        assert_eq!(KITCHEN_SINK.matches(old).count(), 1, "{old}");
        let changed = toml_ok(&KITCHEN_SINK.replacen(old, new, 1));
        assert_ne!(changed.canonical_sha256(), base, "{old} -> {new}");
    }
    // The horizon defaults to the largest deadline: writing it out changes nothing.
    let implicit = toml_ok(&KITCHEN_SINK.replacen("horizon = 80.0\n", "", 1));
    assert_eq!(implicit.horizon, 80.0);
    assert_eq!(implicit.canonical_sha256(), base);
}

// --- defaults -------------------------------------------------------------------

#[test]
fn defaults_are_merged_and_agent_values_override() {
    let s = toml_ok(KITCHEN_SINK);
    assert_eq!(s.horizon, 80.0);
    assert_eq!(s.clearance, 0.05);
    let [a, b, c] = &s.agents[..] else {
        panic!("three agents")
    };

    // a: everything from [defaults]; deadline written as the integer 60.
    assert_eq!((a.deadline, a.radius, a.disturbance), (60.0, 0.1, 0.02));
    assert_eq!((a.min_width, a.max_width), (0.1, 0.5));
    assert_eq!(
        a.dynamics,
        Dynamics::SingleIntegrator {
            gain_min: 0.8,
            gain_max: 1.2
        }
    );
    assert_eq!(a.controller, Controller { gain: 2.0 });
    assert_eq!(
        (a.sample_period, a.input_bound, a.priority),
        (Some(0.01), None, 3)
    );

    // b: its own deadline, radius, input bound; its dynamics table replaces the
    // default one whole (no gain_min/gain_max carried over).
    assert_eq!((b.deadline, b.radius, b.disturbance), (80.0, 0.2, 0.02));
    assert_eq!(
        b.dynamics,
        Dynamics::Omni {
            heading_band: [-0.3, 0.4]
        }
    );
    assert_eq!(
        (b.sample_period, b.input_bound, b.priority),
        (Some(0.01), Some(1.5), 0)
    );

    // c: linear dynamics and its own controller; priority -2^53 is allowed.
    assert!(matches!(&c.dynamics, Dynamics::Linear { b, .. } if b[0] == [1.0, 0.5]));
    assert_eq!(c.controller, Controller { gain: 0.5 });
    assert_eq!(c.priority, -(1i64 << 53));

    assert!(matches!(&s.obstacles[1].shape, Shape::Ball { radius, .. } if *radius == 1.0));
    assert!(matches!(&s.obstacles[2].shape, Shape::Convex { points } if points.len() == 3));
}

#[test]
fn settings_absent_everywhere_take_their_documented_defaults() {
    let text = include_str!("fixtures/scenario_load-bare.toml");
    let s = toml_ok(text);
    let a = &s.agents[0];
    assert_eq!(s.horizon, 5.0);
    assert_eq!(s.clearance, 0.0);
    assert_eq!(s.description, "");
    assert!(s.obstacles.is_empty());
    assert_eq!((a.radius, a.disturbance, a.priority), (0.0, 0.0, 0));
    assert_eq!((a.sample_period, a.input_bound), (None, None));
    assert_eq!(a.controller, Controller { gain: 1.0 });
    assert_eq!(
        a.dynamics,
        Dynamics::SingleIntegrator {
            gain_min: 1.0,
            gain_max: 1.0
        }
    );
    // JSON `null` for an optional setting is the same as leaving it out.
    let mut doc = toml_to_json(text);
    doc["horizon"] = Value::Null;
    doc["agents"][0]["priority"] = Value::Null;
    assert_eq!(json_ok(&doc), s);
}

#[test]
fn omni_heading_band_defaults_and_convex_near_miss_is_valid() {
    // Agent a's start box [1, 2]² overlaps the triangle's bounding box
    // [0.1, 1.8]² but lies beyond its hypotenuse x + y = 1.9: valid.
    let text = KITCHEN_SINK
        .replace(
            "convex = { points = [[14.0, 1.0], [16.0, 1.0], [15.0, 3.0]] }",
            "convex = { points = [[0.1, 0.1], [1.8, 0.1], [0.1, 1.8]] }",
        )
        .replace(", heading_band = [-0.3, 0.4]", "");
    let s = toml_ok(&text);
    assert_eq!(
        s.agents[1].dynamics,
        Dynamics::Omni {
            heading_band: [-0.5, 0.5]
        }
    );
    // [0.5, 1]² is inside the triangle without containing a vertex.
    let inside = text.replace(
        "start = { lo = [1.0, 1.0], hi = [2.0, 2.0] }",
        "start = { lo = [0.5, 0.5], hi = [1.0, 1.0] }",
    );
    let found = issues(&inside, Syntax::Toml);
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].path, "agents[0].start");
    assert!(found[0].rule.contains("intersects obstacle \"hull\""));
}

// --- all issues collected -----------------------------------------------------------

#[test]
fn every_issue_of_a_file_is_reported() {
    let text = KITCHEN_SINK
        .replacen(
            "target = { lo = [18.0, 8.0], hi = [19.0, 9.0] }",
            "target = { lo = [18.0, 8.0], hi = [19.0, nan] }",
            1,
        )
        .replacen("radius = 0.2", "radius = -0.2", 1)
        .replacen("name = \"hull\"", "name = \"box\"", 1);
    let found = issues(&text, Syntax::Toml);
    let got: Vec<(&str, &str)> = found
        .iter()
        .map(|i| (i.path.as_str(), i.rule.as_str()))
        .collect();
    assert_eq!(got.len(), 3, "{got:#?}");
    assert_eq!(got[0].0, "obstacles[2].name");
    assert!(got[0].1.contains("duplicate obstacle name \"box\""));
    assert_eq!(got[1].0, "agents[0].target.hi[1]");
    assert!(got[1].1.contains("finite"));
    assert_eq!(got[2].0, "agents[1].radius");
    assert!(got[2].1.contains("must not be negative"));
    // The error's Display lists them one per line.
    let shown = scenario::from_str(&text, Syntax::Toml)
        .unwrap_err()
        .to_string();
    assert_eq!(shown.lines().count(), 3, "{shown}");
}

#[test]
fn a_bad_default_is_reported_once_not_per_agent() {
    let found = issues(
        &KITCHEN_SINK.replacen("disturbance = 0.02", "disturbance = -0.02", 1),
        Syntax::Toml,
    );
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!(found[0].path, "defaults.disturbance");
}

#[test]
fn parse_errors_name_the_field() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "name = \"a\"",
            "name = \"a\"\ncolour = \"red\"",
            "agents[0].colour",
        ),
        (
            "name = \"ball\"",
            "name = \"ball\"\nheight = 1",
            "obstacles[1].height",
        ),
        (
            "sample_period = 0.01",
            "sample_period = \"fast\"",
            "defaults.sample_period",
        ),
        ("priority = 3", "priority = 3.0", "agents[0].priority"),
        (
            "gain_min = 0.8",
            "gain_min = true",
            "defaults.dynamics.gain_min",
        ),
        (
            "lo = [1.0, 4.0]",
            "lo = [1.0, \"4\"]",
            "agents[2].start.lo[1]",
        ),
    ];
    for &(old, new, path) in cases {
        assert_eq!(KITCHEN_SINK.matches(old).count(), 1, "{old}");
        let text = KITCHEN_SINK.replacen(old, new, 1);
        for (syntax, text) in [
            (Syntax::Toml, text.clone()),
            (
                Syntax::Json,
                serde_json::to_string(&toml_to_json(&text)).unwrap(),
            ),
        ] {
            let found = issues(&text, syntax);
            assert_eq!(found.len(), 1, "{syntax:?} {new}: {found:?}");
            assert_eq!(found[0].path, path, "{syntax:?} {new}: {found:?}");
        }
    }
}

#[test]
fn keys_with_control_characters_cannot_forge_report_lines() {
    let key = "a\nscenarios/x.toml: valid \u{1b}[31m";
    let mut doc = toml_to_json(KITCHEN_SINK);
    doc["agents"][0][key] = json!(1);
    let toml_text = KITCHEN_SINK.replacen(
        "priority = 3",
        &format!("priority = 3\n{} = 1", serde_json::to_string(key).unwrap()),
        1,
    );
    let mut plan =
        json!({"format": "tubecert-plan/v1", "scenario": "s", "horizon": 1.0, "tubes": []});
    plan[key] = json!(0);
    for e in [
        scenario::from_str(&doc.to_string(), Syntax::Json)
            .unwrap_err()
            .to_string(),
        scenario::from_str(&toml_text, Syntax::Toml)
            .unwrap_err()
            .to_string(),
        Plan::from_json_str(&plan.to_string())
            .unwrap_err()
            .to_string(),
    ] {
        assert!(!e.chars().any(char::is_control), "{e:?}");
        assert!(e.contains("a\\nscenarios/x.toml: valid \\u{1b}[31m"), "{e}");
    }
}

#[test]
fn integer_fields_reject_floats_in_both_syntaxes() {
    for (old, new) in [
        ("dimension = 2", "dimension = 2.0"),
        ("priority = 3", "priority = 3.5"),
    ] {
        let text = KITCHEN_SINK.replacen(old, new, 1);
        let t = issues(&text, Syntax::Toml);
        let j = issues(
            &serde_json::to_string(&toml_to_json(&text)).unwrap(),
            Syntax::Json,
        );
        assert_eq!(t, j);
        assert!(t[0].rule.contains("invalid type: floating point"), "{t:?}");
        assert!(t[0].rule.contains("integer"), "{t:?}");
    }
    // 2^53 is the largest priority magnitude; beyond 64 bits is a type error.
    let p = |v: &str| KITCHEN_SINK.replacen("priority = 3", &format!("priority = {v}"), 1);
    assert_eq!(toml_ok(&p("9007199254740992")).agents[0].priority, 1 << 53);
    for v in [
        "9007199254740993",
        "-9007199254740993",
        "9223372036854775807",
        "-9223372036854775808",
    ] {
        let found = issues(&p(v), Syntax::Toml);
        assert_eq!(found[0].path, "agents[0].priority");
        assert!(found[0].rule.contains("at most 2^53"), "{v}: {found:?}");
    }
    let json = serde_json::to_string(&toml_to_json(KITCHEN_SINK))
        .unwrap()
        .replace("\"priority\":3", "\"priority\":18446744073709551615");
    let found = issues(&json, Syntax::Json);
    assert_eq!(found[0].path, "agents[0].priority");
    let huge = issues(&p("99999999999999999999"), Syntax::Toml);
    assert_eq!(huge[0].path, "agents[0].priority", "{huge:?}");
}

// --- size limits ------------------------------------------------------------------

/// A valid TOML scenario with `n` agents on a grid of disjoint boxes.
fn many_agents(n: usize) -> String {
    let side = (n as f64).sqrt().ceil() as usize;
    let mut text = format!(
        "format = \"tubecert-scenario/v1\"\nname = \"many\"\ndimension = 2\n\
         arena = {{ lo = [0, 0], hi = [{0}, {0}] }}\n\
         [defaults]\ndeadline = 10\nmin_width = 0.1\nmax_width = 0.2\n\
         dynamics = {{ model = \"single_integrator\" }}\n",
        4 * side
    );
    for i in 0..n {
        let (x, y) = (4 * (i % side), 4 * (i / side));
        text.push_str(&format!(
            "[[agents]]\nname = \"a{i}\"\nstart = {{ lo = [{x}, {y}], hi = [{}, {}] }}\n\
             target = {{ lo = [{}, {}], hi = [{}, {}] }}\n",
            x + 1,
            y + 1,
            x + 2,
            y + 2,
            x + 3,
            y + 3
        ));
    }
    text
}

#[test]
fn agent_limit() {
    // as compact JSON: a TOML file of this many agents is over the TOML cap
    let json = |n: usize| serde_json::to_string(&toml_to_json(&many_agents(n))).expect("JSON");
    let at_limit = scenario::from_str(&json(MAX_AGENTS), Syntax::Json).expect("valid");
    assert_eq!(at_limit.agents.len(), MAX_AGENTS);
    let found = issues(&json(MAX_AGENTS + 1), Syntax::Json);
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].path, "agents");
    assert!(found[0].rule.contains(&format!(
        "{} agents exceed the limit {MAX_AGENTS}",
        MAX_AGENTS + 1
    )));
}

#[test]
fn obstacle_and_hull_point_limits() {
    let obstacles: String = (0..=MAX_OBSTACLES)
        .map(|i| {
            format!(
                "[[obstacles]]\nname = \"o{i}\"\nball = {{ center = [15, 15], radius = 0.1 }}\n"
            )
        })
        .collect();
    let found = issues(&(many_agents(2) + &obstacles), Syntax::Toml);
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].path, "obstacles");
    assert!(found[0].rule.contains("exceed the limit"));

    let points = |n: usize| vec![[15.0, 15.0]; n];
    let hull = |n: usize| {
        format!(
            "[[obstacles]]\nname = \"h\"\nconvex = {{ points = {} }}\n",
            serde_json::to_string(&points(n)).unwrap()
        )
    };
    toml_ok(&(many_agents(2) + &hull(MAX_HULL_POINTS)));
    let found = issues(&(many_agents(2) + &hull(MAX_HULL_POINTS + 1)), Syntax::Toml);
    assert_eq!(found[0].path, "obstacles[0].convex.points");
}

#[test]
fn issue_list_is_capped_for_hostile_files() {
    // 300 agents with the same start set: 44,850 overlapping pairs.
    let text = many_agents(300).replace(
        "start = { lo = [",
        "start = { lo = [0, 0], hi = [1, 1] } # [",
    );
    let found = issues(&text, Syntax::Toml);
    assert_eq!(found.len(), MAX_ISSUES + 1, "{:?}", &found[..3]);
    assert!(found[..MAX_ISSUES]
        .iter()
        .all(|i| i.rule.contains("start sets must be disjoint")));
    let last = &found[MAX_ISSUES];
    assert!(last.rule.contains("more issues"), "{last:?}");
}

#[test]
fn hull_tests_have_a_work_limit() {
    // `hulls` copies of a 1000-point circle of radius 40 around (50, 50), and
    // 14 agents whose sets lie in its bounding box's corners, outside the
    // circle: every set/hull pair needs a GJK test over the hull's 1000
    // vertices.
    let scenario = |hulls: usize| {
        let circle: Vec<[f64; 2]> = (0..MAX_HULL_POINTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / MAX_HULL_POINTS as f64;
                [50.0 + 40.0 * a.cos(), 50.0 + 40.0 * a.sin()]
            })
            .collect();
        let points = serde_json::to_string(&circle).unwrap();
        let mut text = String::from(
            "format = \"tubecert-scenario/v1\"\nname = \"hulls\"\ndimension = 2\n\
             arena = { lo = [0, 0], hi = [100, 100] }\n[defaults]\ndeadline = 10\n\
             min_width = 0.1\nmax_width = 0.2\ndynamics = { model = \"single_integrator\" }\n",
        );
        for i in 0..14 {
            let x = 10 + 2 * i;
            text += &format!(
                "[[agents]]\nname = \"a{i}\"\nstart = {{ lo = [{x}, 10], hi = [{}, 11] }}\n\
                 target = {{ lo = [{x}, 89], hi = [{}, 90] }}\n",
                x + 1,
                x + 1
            );
        }
        for j in 0..hulls {
            text += &format!("[[obstacles]]\nname = \"h{j}\"\nconvex = {{ points = {points} }}\n");
        }
        text
    };
    // Within the limit, every pair is decided (whatever GJK answers: a run
    // that does not converge counts as meeting, the cautious side).
    // 28 tests of 1050 units each fit in the budget, 8 × 28 do not.
    const { assert!(28 * (MAX_HULL_POINTS + HULL_TEST_OVERHEAD) <= MAX_HULL_WORK) };
    const { assert!(8 * 28 * (MAX_HULL_POINTS + HULL_TEST_OVERHEAD) > MAX_HULL_WORK) };
    if let Err(e) = scenario::from_str(&scenario(1), Syntax::Toml) {
        assert!(e.issues().iter().all(|i| i.path != "obstacles"), "{e}");
    }
    let found = issues(&scenario(8), Syntax::Toml);
    let limit: Vec<&Issue> = found.iter().filter(|i| i.path == "obstacles").collect();
    assert_eq!(limit.len(), 1, "{found:?}");
    assert!(
        limit[0].rule.contains("too complex to validate"),
        "{found:?}"
    );
}

#[test]
fn name_length_limit() {
    let ok = "n".repeat(MAX_NAME_LEN);
    toml_ok(&KITCHEN_SINK.replacen("name = \"a\"", &format!("name = \"{ok}\""), 1));
    let long = "n".repeat(MAX_NAME_LEN + 1);
    let found = issues(
        &KITCHEN_SINK.replacen("name = \"a\"", &format!("name = \"{long}\""), 1),
        Syntax::Toml,
    );
    assert_eq!(found[0].path, "agents[0].name");
    for bad in ["", "é", "a b", "_a", ".a", "a/b", "a\u{0}"] {
        let text = KITCHEN_SINK.replacen("name = \"a\"", &format!("name = {}", json!(bad)), 1);
        let found = issues(&text, Syntax::Toml);
        assert_eq!(found[0].path, "agents[0].name", "{bad:?}");
        assert!(found[0].rule.contains("invalid name"), "{bad:?}");
    }
}

#[test]
fn byte_size_limit() {
    // Exactly at the limit of each syntax (TOML is for files written by hand)
    // a valid scenario, padded, is read...
    let toml_base = KITCHEN_SINK.to_string() + "# ";
    let toml_at = toml_base.clone() + &"x".repeat(MAX_TOML_BYTES - toml_base.len() - 1) + "\n";
    assert_eq!(toml_at.len(), MAX_TOML_BYTES);
    toml_ok(&toml_at);
    let json_base = serde_json::to_string(&toml_to_json(KITCHEN_SINK)).unwrap();
    let json_at = json_base.clone() + &" ".repeat(MAX_SCENARIO_BYTES - json_base.len());
    scenario::from_str(&json_at, Syntax::Json).expect("valid JSON at the limit");
    // ...one byte more is refused before parsing, from text and from a file.
    let toml_over = toml_at + " ";
    assert!(matches!(
        scenario::from_str(&toml_over, Syntax::Toml),
        Err(ScenarioError::TomlTooLarge { size }) if size == MAX_TOML_BYTES as u64 + 1
    ));
    let json_over = json_at + " ";
    assert!(matches!(
        scenario::from_str(&json_over, Syntax::Json),
        Err(ScenarioError::TooLarge { size }) if size == MAX_SCENARIO_BYTES as u64 + 1
    ));
    for (ext, text, says) in [
        ("toml", &toml_over, "write a scenario this large as JSON"),
        ("json", &json_over, "larger than the limit"),
    ] {
        let path =
            std::env::temp_dir().join(format!("tubecert-too-large-{}.{ext}", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let result = scenario::load(&path);
        std::fs::remove_file(&path).unwrap();
        match result {
            Err(e @ (ScenarioError::TooLarge { .. } | ScenarioError::TomlTooLarge { .. })) => {
                assert!(e.to_string().contains(says), "{e}")
            }
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let n = 100_000;
    for text in [
        format!("format = {}", "[".repeat(n)),
        format!("format = {}{}", "[".repeat(n), "]".repeat(n)),
        format!("format = {}1{}", "{a=".repeat(n), "}".repeat(n)),
        format!("[{}]", vec!["a"; n].join(".")),
        format!("{} = 1", vec!["a"; n].join(".")),
        format!("[[{}]]", vec!["a"; n].join(".")),
        format!("format = {}", "[{a=".repeat(n / 2)),
    ] {
        let e = scenario::from_str(&text, Syntax::Toml).unwrap_err();
        let shown = e.to_string();
        assert!(
            shown.starts_with("TOML syntax error at line 1"),
            "{}",
            &shown[..shown.len().min(200)]
        );
        // The message does not quote the 100 KB line.
        assert!(shown.len() < 300, "{} bytes", shown.len());
    }
    for text in [
        "[".repeat(n),
        "{\"a\":".repeat(n),
        format!("{}{}", "[".repeat(n), "]".repeat(n)),
    ] {
        let e = scenario::from_str(&text, Syntax::Json).unwrap_err();
        assert!(e.to_string().contains("nesting is deeper than"), "{e}");
        assert!(Plan::from_json_str(&text).is_err());
    }
}

#[test]
fn duplicate_json_keys_are_rejected() {
    let text = serde_json::to_string(&toml_to_json(KITCHEN_SINK)).unwrap();
    let dup = text.replacen(
        "\"clearance\":0.05",
        "\"clearance\":0.05,\"clearance\":-1.0",
        1,
    );
    assert_ne!(dup, text);
    let found = issues(&dup, Syntax::Json);
    assert_eq!(found.len(), 1);
    assert!(
        found[0].rule.contains("duplicate key \"clearance\""),
        "{found:?}"
    );
}

#[test]
fn empty_and_non_utf8_input() {
    for text in ["", "   \n\t", "\n"] {
        for syntax in [Syntax::Toml, Syntax::Json] {
            assert!(issues(text, syntax)[0].rule.contains("empty file"));
        }
    }
    let path = std::env::temp_dir().join(format!("tubecert-garbage-{}.toml", std::process::id()));
    std::fs::write(&path, b"format = \"\xff\xfe\"").unwrap();
    let result = scenario::load(&path);
    std::fs::remove_file(&path).unwrap();
    let found = result.unwrap_err().issues();
    assert!(
        found[0]
            .rule
            .contains("not UTF-8 text (invalid byte at offset 10)"),
        "{found:?}"
    );
}

// --- never panic ----------------------------------------------------------------------

fn any_json() -> impl Strategy<Value = Value> {
    json_gen::any_json(
        vec![
            any::<u64>().prop_map(Value::from).boxed(),
            interesting_number().boxed(),
            "[a-z_]{0,8}".prop_map(Value::String).boxed(),
        ],
        field_name().boxed(),
        json_gen::Growth {
            depth: 5,
            size: 48,
            members: 6,
        },
    )
}

/// Field names of the formats (so generated objects reach deep into the
/// loaders) and some others.
fn field_name() -> impl Strategy<Value = String> {
    prop_oneof![
        prop::sample::select(
            concat!(
                "format name description dimension horizon clearance arena obstacles defaults ",
                "agents lo hi box ball convex center radius points start target deadline ",
                "disturbance min_width max_width dynamics model gain_min gain_max heading_band a ",
                "b controller gain sample_period input_bound priority scenario scenario_sha256 ",
                "tubes agent segments t0 t1 lower upper negotiation ",
            )
            .split_whitespace()
            .collect::<Vec<_>>()
        )
        .prop_map(str::to_string),
        "[a-z]{1,6}",
    ]
}

fn interesting_number() -> impl Strategy<Value = Value> {
    prop::sample::select(vec![
        json!(0),
        json!(-0.0),
        json!(2),
        json!(3),
        json!(-1),
        json!(1e308),
        json!(-1e308),
        json!(f64::MAX),
        json!(f64::MIN_POSITIVE),
        json!(5e-324),
        json!(9007199254740993u64),
        json!(u64::MAX),
        json!(i64::MIN),
        json!(0.1),
        json!(std::f64::consts::FRAC_PI_2),
        json!(-std::f64::consts::FRAC_PI_2),
    ])
}

/// A mutation of a document at the node with pre-order index `at`.
#[derive(Debug, Clone)]
enum Mutation {
    Delete,
    Replace(Value),
    AddField(String, Value),
    Push(Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let value = prop_oneof![3 => interesting_number(), 2 => any_json()];
    prop_oneof![
        2 => Just(Mutation::Delete),
        4 => value.clone().prop_map(Mutation::Replace),
        1 => (field_name(), value.clone()).prop_map(|(k, v)| Mutation::AddField(k, v)),
        1 => value.prop_map(Mutation::Push),
    ]
}

/// Applies `m` at the `at`-th node (pre-order, modulo the node count).
fn mutate(doc: &mut Value, at: usize, m: &Mutation) {
    fn count(v: &Value) -> usize {
        1 + match v {
            Value::Array(a) => a.iter().map(count).sum(),
            Value::Object(o) => o.values().map(count).sum(),
            _ => 0,
        }
    }
    fn walk(v: &mut Value, at: &mut usize, m: &Mutation) -> bool {
        // Returns true when `v` itself is to be deleted.
        if *at == 0 {
            match m {
                Mutation::Delete => return true,
                Mutation::Replace(x) => *v = x.clone(),
                Mutation::AddField(k, x) => {
                    if let Value::Object(o) = v {
                        o.insert(k.clone(), x.clone());
                    } else {
                        *v = x.clone();
                    }
                }
                Mutation::Push(x) => {
                    if let Value::Array(a) = v {
                        a.push(x.clone());
                    } else {
                        *v = Value::Array(vec![v.clone(), x.clone()]);
                    }
                }
            }
            *at = usize::MAX;
            return false;
        }
        *at -= 1;
        match v {
            Value::Array(a) => {
                let mut i = 0;
                while i < a.len() && *at != usize::MAX {
                    if walk(&mut a[i], at, m) {
                        a.remove(i);
                        *at = usize::MAX;
                    }
                    i += 1;
                }
            }
            Value::Object(o) => {
                let keys: Vec<String> = o.keys().cloned().collect();
                for k in keys {
                    if *at == usize::MAX {
                        break;
                    }
                    if walk(o.get_mut(&k).unwrap(), at, m) {
                        o.remove(&k);
                        *at = usize::MAX;
                    }
                }
            }
            _ => {}
        }
        false
    }
    let mut at = at % count(doc);
    if walk(doc, &mut at, m) {
        *doc = Value::Null;
    }
}

/// Loads `text` both ways; whatever is accepted must be a consistent scenario.
fn load_both(json_text: &str, toml_text: Option<&str>) {
    let mut accepted = Vec::new();
    if let Ok(s) = scenario::from_str(json_text, Syntax::Json) {
        accepted.push(s);
    }
    if let Some(t) = toml_text {
        if let Ok(s) = scenario::from_str(t, Syntax::Toml) {
            accepted.push(s);
        }
    }
    for s in accepted {
        // An accepted scenario is normalised, hashable, and its normalised
        // form is accepted again with the same hash.
        let hash = s.canonical_sha256();
        let again = scenario::from_str(
            &serde_json::to_string(&s.to_json_value()).unwrap(),
            Syntax::Json,
        )
        .expect("normalised form is valid");
        assert_eq!(again.canonical_sha256(), hash);
    }
    let _ = Plan::from_json_str(json_text);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = scenario::from_str(&text, Syntax::Toml);
        let _ = scenario::from_str(&text, Syntax::Json);
        let _ = Plan::from_json_str(&text);
    }

    #[test]
    fn arbitrary_text_of_format_tokens_never_panics(
        parts in prop::collection::vec(prop::sample::select(vec![
            "[", "]", "{", "}", "[[", "]]", "=", ",", ".", "\"", "'", "\n", " ", "#", ":", "a", "agents", "lo",
            "nan", "inf", "-inf", "1e400", "-0.0", "2", "1979-05-27", "true", "\"\"\"", "\\u0000", "é",
        ]), 0..64),
    ) {
        let text: String = parts.concat();
        let _ = scenario::from_str(&text, Syntax::Toml);
        let _ = scenario::from_str(&text, Syntax::Json);
        let _ = Plan::from_json_str(&text);
    }

    #[test]
    fn arbitrary_json_documents_never_panic(doc in any_json()) {
        let text = serde_json::to_string(&doc).unwrap();
        let toml_text = toml::to_string(&doc).ok();
        load_both(&text, toml_text.as_deref());
        let _ = Plan::from_json_value(doc);
    }

    #[test]
    fn mutated_scenarios_never_panic(
        muts in prop::collection::vec((any::<usize>(), mutation()), 1..4),
        which in 0usize..3,
    ) {
        let base = [KITCHEN_SINK.to_string(), shipped("paper-drones-3d.toml"), shipped("head-on-swap.toml")];
        let mut doc = toml_to_json(&base[which]);
        for (at, m) in &muts {
            mutate(&mut doc, *at, m);
        }
        let text = serde_json::to_string(&doc).unwrap();
        let toml_text = toml::to_string(&doc).ok();
        load_both(&text, toml_text.as_deref());
    }

    #[test]
    fn edited_toml_text_never_panics(
        edits in prop::collection::vec((any::<usize>(), 0usize..8, prop::sample::select(vec![
            "", "nan", "inf", "-inf", "-0.0", "1e308", "[", "{", "]", "}", "=", "\"", "[[agents]]\n", "\n",
            "model = \"linear\"", "9223372036854775808", "0", "ball", "convex", "#",
        ])), 1..4),
    ) {
        let mut text = KITCHEN_SINK.to_string();
        for (at, len, insert) in edits {
            let mut start = at % (text.len() + 1);
            while !text.is_char_boundary(start) {
                start -= 1;
            }
            let mut end = (start + len).min(text.len());
            while !text.is_char_boundary(end) {
                end -= 1;
            }
            text.replace_range(start..end, insert);
        }
        load_both("", Some(&text));
    }
}

// --- bounded reading of hulls and the streamed hash (issue 12) ----------------

/// Every scenario file under `scenarios/` (recursively) that loads.
fn bundled_valid() -> Vec<(std::path::PathBuf, Scenario)> {
    let mut found = Vec::new();
    let mut dirs = vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).expect("scenarios dir") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "toml" || e == "json") {
                if let Ok(s) = scenario::load(&path) {
                    found.push((path, s));
                }
            }
        }
    }
    found
}

/// The streamed canonical form and hash are the tree's, byte for byte.
fn assert_streamed_is_tree(s: &Scenario, what: &str) {
    let tree = s.canonical_json_from_tree();
    assert_eq!(s.canonical_json(), tree, "{what}");
    assert_eq!(
        s.canonical_sha256(),
        tubecert::canonical::sha256_hex(tree.as_bytes()),
        "{what}"
    );
}

#[test]
fn streamed_canonical_form_is_the_trees_on_bundled_and_generated_scenarios() {
    let bundled = bundled_valid();
    assert!(bundled.len() >= 5, "{bundled:?}");
    for (path, s) in &bundled {
        assert_streamed_is_tree(s, &path.display().to_string());
        // The normalised form read back (as JSON) is the same scenario.
        let again = json_ok(&s.to_json_value());
        assert_eq!(&again, s, "{}", path.display());
    }
    for text in [KITCHEN_SINK.to_string(), shipped("paper-drones-3d.toml")] {
        assert_streamed_is_tree(&toml_ok(&text), "inline");
    }
    let dir = std::env::temp_dir().join(format!("tubecert-gen-hash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (i, args) in [
        [
            "--agents",
            "7",
            "--obstacles",
            "12",
            "--dim",
            "2",
            "--seed",
            "3",
        ],
        [
            "--agents",
            "5",
            "--obstacles",
            "9",
            "--dim",
            "3",
            "--seed",
            "11",
        ],
        [
            "--agents",
            "40",
            "--obstacles",
            "60",
            "--dim",
            "3",
            "--seed",
            "1",
        ],
    ]
    .iter()
    .enumerate()
    {
        let out = dir.join(format!("gen{i}.toml"));
        let status = std::process::Command::new(env!("CARGO_BIN_EXE_tubecert"))
            .arg("gen")
            .args(args)
            .arg("-o")
            .arg(&out)
            .status()
            .expect("gen runs");
        assert!(status.success(), "gen {args:?}");
        let s = scenario::load(&out).expect("generated scenario loads");
        assert_streamed_is_tree(&s, &format!("gen {args:?}"));
        let again = json_ok(&s.to_json_value());
        assert_eq!(again, s);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A scenario whose obstacle `h` has the points `points` (JSON text).
fn hull_scenario(dim: usize, points: &str) -> Value {
    let v = |x: f64| vec![x; dim];
    json!({
        "format": "tubecert-scenario/v1", "name": "hulls", "dimension": dim,
        "arena": { "lo": v(0.0), "hi": v(20.0) },
        "obstacles": [
            { "name": "b", "box": { "lo": v(15.0), "hi": v(16.0) } },
            { "name": "h", "convex": { "points": serde_json::from_str::<Value>(points).unwrap() } },
        ],
        "agents": [{ "name": "a", "start": { "lo": v(1.0), "hi": v(2.0) },
                     "target": { "lo": v(4.0), "hi": v(5.0) }, "deadline": 10,
                     "dynamics": { "model": "single_integrator" }, "controller": { "gain": 1 } }],
    })
}

#[test]
fn hull_points_read_as_rows_keep_every_value_and_message() {
    // Valid hulls in 2-D and 3-D: the points as written, in order.
    for (dim, text) in [
        (2, "[[10, 10], [12.5, 10], [10, 1e1], [11, 1.25e1]]"),
        (
            3,
            "[[10, 10, 10], [12, 10, 10], [10, 12, 10], [10, 10, 12.75]]",
        ),
    ] {
        let doc = hull_scenario(dim, text);
        let want: Vec<Vec<f64>> = serde_json::from_str(text).unwrap();
        let toml_text = toml::to_string(&doc).expect("as TOML");
        for s in [json_ok(&doc), toml_ok(&toml_text)] {
            match &s.obstacles[1].shape {
                Shape::Convex { points } => {
                    assert_eq!(points.dim(), dim);
                    assert_eq!(points.to_rows(), want);
                    assert_eq!(&points[3], want[3].as_slice());
                }
                other => panic!("not a hull: {other:?}"),
            }
            assert_streamed_is_tree(&s, text);
        }
    }
    // Points of the wrong length, uneven ones among them, and longer than
    // any dimension: each named with its number of entries.
    let doc = hull_scenario(2, "[[10, 10], [10], [], [10, 10, 10, 10, 10], [11, 11]]");
    let found = issues(&doc.to_string(), Syntax::Json);
    let rules: Vec<String> = found.iter().map(|i| i.to_string()).collect();
    assert_eq!(
        rules,
        [
            "obstacles[1].convex.points[1]: wrong dimension: has 1 entries, the scenario has dimension 2",
            "obstacles[1].convex.points[2]: wrong dimension: has 0 entries, the scenario has dimension 2",
            "obstacles[1].convex.points[3]: wrong dimension: has 5 entries, the scenario has dimension 2",
        ]
    );
    let toml_found = issues(&toml::to_string(&doc).unwrap(), Syntax::Toml);
    assert_eq!(toml_found, found);
    // All points three long in a 2-D scenario: every one is named.
    let found = issues(
        &hull_scenario(2, "[[1, 1, 1], [2, 2, 2]]").to_string(),
        Syntax::Json,
    );
    assert_eq!(found.len(), 2, "{found:?}");
    assert!(found[1].rule.contains("has 3 entries"));
    // Non-finite coordinates (TOML only) are named to the entry.
    let toml_text = toml::to_string(&hull_scenario(2, "[[10, 10], [11, 11]]"))
        .unwrap()
        .replace("[11, 11]", "[11, nan]")
        .replace("[11.0, 11.0]", "[11.0, nan]");
    let found = issues(&toml_text, Syntax::Toml);
    assert_eq!(
        found[0].path, "obstacles[1].convex.points[1][1]",
        "{found:?}"
    );
    assert!(found[0].rule.contains("finite"));
    // A non-number entry is a parse error with its path, past the third
    // entry as well (every entry is read as a number).
    for (points, path) in [
        (
            r#"[[10, 10], [10, "x"]]"#,
            "obstacles[1].convex.points[1][1]",
        ),
        (
            r#"[[10, 10], [10, 10, 10, "x"]]"#,
            "obstacles[1].convex.points[1][3]",
        ),
        (r#"[[10, 10], 7]"#, "obstacles[1].convex.points[1]"),
    ] {
        let found = issues(&hull_scenario(2, points).to_string(), Syntax::Json);
        assert_eq!(found[0].path, path, "{points}: {found:?}");
    }
    // The point limit, in both syntaxes, with the full count.
    let many = serde_json::to_string(&vec![[10.0, 10.0]; MAX_HULL_POINTS + 7]).unwrap();
    let doc = hull_scenario(2, &many);
    for found in [
        issues(&doc.to_string(), Syntax::Json),
        issues(&toml::to_string(&doc).unwrap(), Syntax::Toml),
    ] {
        assert_eq!(found[0].path, "obstacles[1].convex.points");
        assert_eq!(found[0].rule, "needs 1 to 1000 points, found 1007");
    }
}
