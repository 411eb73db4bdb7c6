//! `tubecert import` of MovingAI benchmarks and grid MAPF solutions: the
//! scenario made from a map, the execution model (straight between cell
//! centres, one step per `C/V` seconds), planted continuous-time contacts
//! on both sides of their threshold, and every bad input named by its line.
//!
//! The planted answer (`scenarios/import/corner.*`): in an L-shaped
//! corridor, `agent-0` moves right from cell (2, 1) to (3, 1) while
//! `agent-1` leaves (3, 1) downwards to (3, 2) — a valid grid move (it
//! follows into a vacated cell). Between the steps, at fraction `s`, the
//! tube boxes are apart by `(1 − s)·C − 2·TOL` in `x` and `s·C − 2·TOL` in
//! `y`, closest at `s = ½`: at distance `(C − 4·TOL)/√2`. The bodies meet
//! iff `2R ≥ (C − 4·TOL)/√2`.

mod import_common;

use import_common::{dir, refused, temp_dir, tubecert};
use proptest::prelude::*;
use tubecert::check::{self, Overall, Settings, Verdict};
use tubecert::import::grid::{self, Model};
use tubecert::import::linear::Tolerances;
use tubecert::import::movingai::{self, Params};
use tubecert::scenario::Scenario;

fn params(k: usize, cell: f64, radius: f64, speed: f64) -> Params {
    Params {
        agents: k,
        cell,
        radius,
        speed,
        deadline: None,
    }
}

/// `scenarios/import/corner.map` and `corner.scen` read with `p`.
fn load_corner(p: &Params) -> Result<movingai::Converted, tubecert::import::ImportError> {
    movingai::load(&dir().join("corner.map"), &dir().join("corner.scen"), p)
}

fn corner(radius: f64) -> Scenario {
    load_corner(&params(3, 1.0, radius, 1.0)).unwrap().scenario
}

fn tol(t: f64) -> Tolerances {
    Tolerances {
        global: Some(t),
        ..Tolerances::default()
    }
}

fn solution(s: &Scenario, text: &str, t: f64) -> Result<tubecert::import::Imported, String> {
    grid::read_text(text.as_bytes(), s, Model::new(1.0, 1.0).unwrap(), &tol(t))
        .map_err(|e| e.to_string())
}

fn corner_text() -> String {
    std::fs::read_to_string(dir().join("corner-solution.txt")).unwrap()
}

fn pair(s: &Scenario, text: &str, t: f64) -> (Overall, Option<Verdict>) {
    let p = solution(s, text, t).unwrap().plan;
    let r = check::check(s, &p, &Settings::default()).unwrap();
    for x in &r.results {
        if !x.obligation.id.starts_with("pair") {
            assert!(
                x.verdict.is_certified(),
                "{}: {:?}",
                x.obligation.id,
                x.verdict
            );
        }
    }
    let v = r
        .results
        .iter()
        .find(|x| x.obligation.id.starts_with("pair/"))
        .map(|x| x.verdict.clone());
    (r.overall(), v)
}

#[test]
fn the_corner_pass_is_refuted_exactly_when_the_bodies_meet_between_cells() {
    for t in [0.05, 0.02] {
        let threshold = (1.0 - 4.0 * t) / (2.0 * std::f64::consts::SQRT_2);
        let (overall, _) = pair(&corner(threshold * 0.99), &corner_text(), t);
        assert_eq!(overall, Overall::Certified, "tol {t}");
        let (overall, v) = pair(&corner(threshold * 1.01), &corner_text(), t);
        assert_eq!(overall, Overall::Refuted, "tol {t}");
        match v {
            // between steps 1 and 2, near their middle
            Some(Verdict::Refuted(ce)) => assert!(1.0 < ce.time && ce.time < 2.0, "{}", ce.time),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn the_shipped_corner_example_goes_through_and_the_scenario_is_reproduced() {
    let made = load_corner(&params(3, 1.0, 0.4, 1.0)).unwrap();
    let shipped = std::fs::read_to_string(dir().join("corner.toml")).unwrap();
    assert_eq!(
        made.toml, shipped,
        "corner.toml is what import --movingai writes"
    );
    let s = made.scenario;
    assert_eq!(
        (s.agents.len(), s.obstacles.len(), s.horizon),
        (3, 6, 4.0 * (3.0 + 3.0))
    );
    let text = solution(&s, &corner_text(), 0.05).unwrap().plan;
    let json = grid::load_json(
        &dir().join("corner-paths.json"),
        &s,
        Model::new(1.0, 1.0).unwrap(),
        &tol(0.05),
    )
    .unwrap()
    .plan;
    assert_eq!(text, json, "the two layouts are the same solution");
    let r = check::check(&s, &text, &Settings::default()).unwrap();
    let refuted: Vec<&str> = r
        .results
        .iter()
        .filter(|x| matches!(x.verdict, Verdict::Refuted(_)))
        .map(|x| x.obligation.id.as_str())
        .collect();
    assert_eq!(refuted, ["pair/agent-0/agent-1"]);
}

#[test]
fn the_execution_model_goes_straight_between_centres_one_step_per_tau() {
    // C = 0.5, V = 2: a step takes 0.25 s
    let s = load_corner(&params(3, 0.5, 0.1, 2.0)).unwrap().scenario;
    let p = grid::read_text(
        corner_text().as_bytes(),
        &s,
        Model::new(0.5, 2.0).unwrap(),
        &tol(0.0),
    )
    .unwrap()
    .plan;
    let a1 = p.tube("agent-1").unwrap();
    let at = |t: f64| {
        let (lo, hi) = a1.eval(t);
        [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0]
    };
    let close =
        |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12;
    assert!(close(at(0.0), [1.25, 0.75]));
    assert!(close(at(0.125), [1.5, 0.75]), "{:?}", at(0.125));
    assert!(close(at(0.25), [1.75, 0.75]));
    assert!(close(at(0.375), [1.75, 1.0]));
    assert!(close(at(0.5), [1.75, 1.25]));
    assert!(close(at(3.0), [1.75, 1.25]), "held after the last step");
    let times: Vec<f64> = a1.segments().iter().map(|g| g.t0()).collect();
    assert_eq!(times, [0.0, 0.25, 0.5]);
}

#[test]
fn a_swap_of_neighbours_and_a_following_move() {
    // a corridor of four free cells
    let map = movingai::parse_map("type octile\nheight 3\nwidth 6\nmap\n@@@@@@\n@....@\n@@@@@@\n")
        .unwrap();
    let scen = movingai::parse_scen(
        "version 1\n0\tm.map\t6\t3\t2\t1\t3\t1\t1\n0\tm.map\t6\t3\t3\t1\t2\t1\t1\n",
        &map,
        2,
    )
    .unwrap();
    let s = movingai::convert(&map, &scen, &params(2, 1.0, 0.3, 1.0), "swap", "a corridor")
        .unwrap()
        .scenario;
    // the swap is an edge conflict: the bodies meet head on
    let (overall, _) = pair(&s, "0:(2,1),(3,1),\n1:(3,1),(2,1),\n", 0.05);
    assert_eq!(overall, Overall::Refuted);
    // following: one cell apart all along, 1 - 2·0.05 > 2·0.3
    let scen = movingai::parse_scen(
        "version 1\n0\tm.map\t6\t3\t2\t1\t3\t1\t1\n0\tm.map\t6\t3\t1\t1\t2\t1\t1\n",
        &map,
        2,
    )
    .unwrap();
    let s = movingai::convert(
        &map,
        &scen,
        &params(2, 1.0, 0.3, 1.0),
        "follow",
        "a corridor",
    )
    .unwrap()
    .scenario;
    let (overall, _) = pair(&s, "0:(2,1),(1,1)\n1:(3,1),(2,1)\n", 0.05);
    assert_eq!(overall, Overall::Certified);
}

#[test]
fn both_solution_text_layouts_read_the_same_plan() {
    let s = corner(0.2);
    let lacam = solution(&s, &corner_text(), 0.05).unwrap().plan;
    // pypibt: timestep lines only; no trailing commas; CRLF; spaces
    let pibt = "0:(1,1),(2,1),(1,4)\r\n1: (2,1), (3,1), (2,4)\r\n\r\n2:(3,1),(3,2),(3,4),\r\n";
    assert_eq!(solution(&s, pibt, 0.05).unwrap().plan, lacam);
}

#[test]
fn bad_solutions_are_refused_naming_the_line() {
    let s = corner(0.2);
    let cases = [
        ("0:(1,1),(2,1),(1,4),\n1:(3,1),(3,1),(1,4),\n", "line 2: agent \"agent-0\" moves from (1, 1) to (3, 1) in one step"),
        ("0:(1,1),(2,1),(1,4),\n1:(2,1),\n", "line 2: 1 cells, the scenario has 3 agents"),
        ("0:(1,1),(2,1),(1,4),\n2:(2,1),(3,1),(1,4),\n", "line 2: timestep 2, expected 1"),
        ("1:(1,1),(2,1),(1,4),\n", "line 1: timestep 1, expected 0"),
        ("0:(2,1),(1,1),(1,4),\n", "line 1: agent \"agent-0\" starts at (2.5, 1.5), outside its start set [1.25, 1.75] x [1.25, 1.75]"),
        ("0:(1,1),(2,1),(1,4),\n1:(1,1),(9,9),(1,4),\n", "line 2: agent \"agent-1\" moves from (2, 1) to (9, 9)"),
        ("0:(1,1),(2,1),(1,4),\n1:(1,1),(2,x),(1,4),\n", "line 2: cell 2 (2,x): coordinates are non-negative integers"),
        ("0:(1,1),(2,1),(1,4),\n1:(1,1)(2,1)\n", "line 2: a comma after cell 1"),
        ("0:(1,1),(2,1),(1,4),\n1:(1,1),(2,-1),(1,4),\n", "line 2: cell 2 (2,-1): coordinates are non-negative integers"),
        ("agents=2\nsolution=\n0:(1,1),(2,1),(1,4),\n", "line 1: agents=2, the scenario has 3 agents"),
        ("solved=0\nsolution=\n", "line 1: the solver reports no solution (solved=0)"),
        ("solution=\n0:(1,1),(2,1),(1,4),\nsoc=4\n", "line 3: expected a timestep line"),
        ("hello\n", "line 1: expected a key=value line or a timestep line"),
        ("agents=3\nsolution=\n", "no timestep lines"),
        ("", "no timestep lines"),
        ("0 (1,1),(2,1)\n", "line 1: a timestep line is k:(x,y),(x,y),..."),
    ];
    for (text, want) in cases {
        let e = solution(&s, text, 0.05).unwrap_err();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    // past the horizon: 24 steps of 1 s fit, 25 do not
    let mut long = String::from("0:(1,1),(2,1),(1,4),\n");
    for k in 1..=25 {
        let cells = if k % 2 == 1 {
            "(2,1),(3,1),(1,4)"
        } else {
            "(1,1),(2,1),(1,4)"
        };
        long += &format!("{k}:{cells}\n");
    }
    let e = solution(&s, &long, 0.05).unwrap_err();
    assert!(
        e.starts_with(
            "line 26: step 25 is reached at t = 25·C/V = 25 s, past the scenario's horizon 24 s"
        ),
        "{e}"
    );
    // a cell whose centre is outside the arena (the map is 5 x 6)
    let e = solution(&s, "0:(1,1),(2,1),(1,4),\n1:(1,1),(2,1),(1,4),\n", 0.05);
    assert!(e.is_ok());
    let wide = "0:(1,1),(2,1),(1,4),\n1:(0,1),(2,1),(1,4),\n2:(0,0),(2,1),(1,4)\n";
    assert!(
        solution(&s, wide, 0.05).is_ok(),
        "blocked cells are for check to refute"
    );
    let e = solution(
        &s,
        "0:(1,1),(2,1),(1,4),\n1:(1,1),(3,1),(1,4),\n2:(1,1),(4,1),(1,4),\n3:(1,1),(5,1),(1,4),\n",
        0.05,
    )
    .unwrap_err();
    assert!(e.starts_with("line 4: agent \"agent-1\" is in cell (5, 1), whose centre (5.5, 1.5) lies outside the arena"), "{e}");
}

#[test]
fn bad_grid_paths_are_refused_naming_the_field() {
    let s = corner(0.2);
    let m = Model::new(1.0, 1.0).unwrap();
    let doc = |p: &str| format!("{{\"format\": \"tubecert-grid-paths/v1\", \"paths\": [{p}]}}");
    let a0 = "{\"agent\": \"agent-0\", \"cells\": [[1, 1], [2, 1]]}";
    let a1 = "{\"agent\": \"agent-1\", \"cells\": [[2, 1], [3, 1]]}";
    let a2 = "{\"agent\": \"agent-2\", \"cells\": [[1, 4]]}";
    let cases = [
        (
            doc(&format!("{a0}, {a1}, {a1}")),
            "paths[2].agent: agent \"agent-1\" already has paths[1]",
        ),
        (
            doc(&format!(
                "{a0}, {{\"agent\": \"ghost\", \"cells\": [[1, 1]]}}"
            )),
            "paths[1].agent: unknown agent \"ghost\"",
        ),
        (doc(a0), "no samples for agent \"agent-1\""),
        (
            doc(&format!(
                "{a0}, {{\"agent\": \"agent-1\", \"cells\": [[2, 1], [4, 1]]}}"
            )),
            "paths[1].cells[1]: agent \"agent-1\" moves from (2, 1) to (4, 1)",
        ),
        (
            doc(&format!(
                "{a0}, {{\"agent\": \"agent-1\", \"cells\": [[2, 1, 0]]}}"
            )),
            "paths[1].cells[0]: 3 numbers: a cell is [x, y]",
        ),
        (
            doc(&format!(
                "{a0}, {{\"agent\": \"agent-1\", \"cells\": [[2, -1]]}}"
            )),
            "paths[1].cells[0][1]: invalid value",
        ),
        (
            doc(&format!("{a0}, {{\"agent\": \"agent-1\", \"cells\": []}}")),
            "paths[1].cells: no cells",
        ),
    ];
    for (text, want) in cases {
        let e = grid::parse_json(&text)
            .and_then(|raw| grid::convert_json(&raw, &s, m, &tol(0.05)))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    let raw = grid::parse_json(&doc(&format!("{a0}, {a1}, {a2}"))).unwrap();
    assert!(grid::convert_json(&raw, &s, m, &tol(0.05)).is_ok());
}

#[test]
fn bad_maps_and_scen_files_are_refused_naming_the_line() {
    let map_cases = [
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n..\n",
            "line 6: row 1 has 2 cells, the width is 3",
        ),
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n",
            "line 6: cell (1, 1) is \"x\"",
        ),
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n",
            "1 rows, the height is 2",
        ),
        (
            "type octile\nheight 1\nwidth 3\nmap\n...\n...\n",
            "line 6: more than 1 rows",
        ),
        (
            "type octile\nheight two\nwidth 3\nmap\n",
            "line 2: height must be a positive integer",
        ),
        (
            "type octile\nwidth 3\nmap\n",
            "the header needs height H, width W and a map line",
        ),
        ("hello\n", "line 1: expected type, height, width or map"),
    ];
    for (text, want) in map_cases {
        let e = movingai::parse_map(text).unwrap_err().to_string();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    let map = movingai::parse_map("type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n").unwrap();
    let line = |sx: usize, sy: usize, gx: usize, gy: usize| {
        format!("0\tm.map\t3\t2\t{sx}\t{sy}\t{gx}\t{gy}\t1\n")
    };
    let scen_cases = [
        (
            line(0, 0, 2, 0),
            1,
            "line 1: a .scen file starts with a version line",
        ),
        (
            format!("version 1\n{}", line(1, 1, 2, 0)),
            1,
            "line 2: the start cell (1, 1) is blocked",
        ),
        (
            format!("version 1\n{}", line(0, 0, 3, 0)),
            1,
            "line 2: the goal cell (3, 0) is outside the map",
        ),
        (
            format!("version 1\n{}{}", line(0, 0, 2, 0), line(0, 0, 2, 1)),
            2,
            "line 3: agent-1 has the start cell (0, 0) of agent-0 (line 2)",
        ),
        (
            format!("version 1\n{}{}", line(0, 0, 2, 0), line(1, 0, 2, 0)),
            2,
            "line 3: agent-1 has the goal cell (2, 0) of agent-0 (line 2)",
        ),
        (
            "version 1\n0\tm.map\t4\t2\t0\t0\t2\t0\t1\n".to_string(),
            1,
            "line 2: the entry is for a 4 x 2 map, the map is 3 x 2",
        ),
        (
            "version 1\n0\tm.map\t3\t2\t0\t0\t2\n".to_string(),
            1,
            "line 2: 7 fields",
        ),
        (
            "version 1\n0\tm.map\t3\t2\t0\t0\t2\t0\tNaN\n".to_string(),
            1,
            "line 2: the optimal length is not a finite number",
        ),
        (
            format!("version 1\n{}", line(0, 0, 2, 0)),
            2,
            "1 entries, --agents asks for 2",
        ),
    ];
    for (text, k, want) in scen_cases {
        let e = movingai::parse_scen(&text, &map, k)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    // errors through load name the file
    let e = load_corner(&params(4, 1.0, 0.2, 1.0))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("corner.scen: 3 entries, --agents asks for 4"),
        "{e}"
    );
    for p in [
        params(0, 1.0, 0.2, 1.0),
        params(3, 0.0, 0.2, 1.0),
        params(3, 1.0, -1.0, 1.0),
        params(3, 1.0, 0.2, f64::NAN),
    ] {
        assert!(load_corner(&p).is_err(), "{p:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// The boxes cover exactly the blocked cells, without overlapping.
    #[test]
    fn rectangles_cover_the_blocked_cells_exactly(
        w in 1usize..14, h in 1usize..14, seed in proptest::collection::vec(proptest::bool::weighted(0.4), 196),
    ) {
        let blocked: Vec<bool> = (0..w * h).map(|i| seed[i % seed.len()] ^ (i % 7 == 3)).collect();
        let map = movingai::Map { width: w, height: h, blocked: blocked.clone() };
        let mut count = vec![0u32; w * h];
        for r in movingai::rectangles(&map) {
            for y in r.y0..=r.y1 {
                for x in r.x0..=r.x1 {
                    count[y * w + x] += 1;
                }
            }
        }
        for i in 0..w * h {
            prop_assert_eq!(count[i], u32::from(blocked[i]));
        }
    }
}

#[test]
fn rectangles_merge_rooms_into_few_boxes() {
    // a walled 10 x 8 room: four walls make four boxes
    let mut rows = vec!["@".repeat(10)];
    for _ in 0..6 {
        rows.push(format!("@{}@", ".".repeat(8)));
    }
    rows.push("@".repeat(10));
    let map = movingai::parse_map(&format!(
        "type octile\nheight 8\nwidth 10\nmap\n{}\n",
        rows.join("\n")
    ))
    .unwrap();
    assert_eq!(movingai::rectangles(&map).len(), 4);
}

/// `import --movingai` of the corner example with radius `r`, into `out`.
fn movingai(r: &str, out: &str) -> (i32, String, String) {
    let args = "import --movingai corner.map corner.scen --agents 3 --cell 1 --speed 1 --radius";
    let mut v: Vec<&str> = args.split(' ').collect();
    v.extend([r, "-o", out]);
    tubecert(&v)
}

#[test]
fn the_cli_goes_map_scen_solution_import_check() {
    let tmp = temp_dir("grid");
    let s = tmp.join("corner.toml");
    let p = tmp.join("plan.json");
    let (s, p) = (s.to_str().unwrap(), p.to_str().unwrap());
    let (code, out, err) = movingai("0.4", s);
    assert_eq!(code, 0, "{out}{err}");
    assert_eq!(
        std::fs::read_to_string(s).unwrap(),
        std::fs::read_to_string(dir().join("corner.toml")).unwrap()
    );
    // import corner-solution.txt --scenario S --cell CELL, then `flags`, -o PLAN.
    let solution = |cell: &str, flags: &[&str]| -> Vec<String> {
        let base = [
            "import",
            "corner-solution.txt",
            "--scenario",
            s,
            "--cell",
            cell,
        ];
        let args = [&base[..], flags, &["-o", p]].concat();
        args.into_iter().map(String::from).collect()
    };
    let (code, out, err) = tubecert(&solution("1", &["--speed", "1", "--tolerance", "0.05"]));
    assert_eq!(code, 0, "{out}{err}");
    let (code, out, _) = tubecert(&["check", s, p]);
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("REFUTED pair/agent-0/agent-1: at t = 1."),
        "{out}"
    );
    // R >= C/2 is warned about
    let (code, _, err) = movingai("0.5", s);
    assert_eq!(code, 0);
    assert!(
        err.contains("warning: radius 0.5 m is at least half the cell"),
        "{err}"
    );
    // import --movingai corner.map SCEN for 2 agents on 1 m cells, `flags`.
    let map = |scen: &str, flags: &[&str]| -> Vec<String> {
        let base = ["import", "--movingai", "corner.map", scen, "--agents", "2"];
        let args = [
            &base[..],
            &["--cell", "1"],
            flags,
            &["--speed", "1", "-o", s],
        ]
        .concat();
        args.into_iter().map(String::from).collect()
    };
    refused(&map("corner.scen", &[]));
    refused(&solution("1", &["--tolerance", "0.05"]));
    refused(&solution("-1", &["--speed", "1", "--tolerance", "0.05"]));
    refused(&map("missing.scen", &["--radius", "0.4"]));
    std::fs::remove_dir_all(&tmp).ok();
}
