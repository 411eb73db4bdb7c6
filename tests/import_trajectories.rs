//! `tubecert import` of timestamped trajectories (CSV and JSON): planted
//! closest approaches on both sides of the threshold, the exact containment
//! of the trajectory ± tolerance in the written tube, and every bad input
//! named by its line (or field path).
//!
//! The planted answer: two robots in opposite lanes, `west` on
//! `y = 5 − g/2` from `x = 1` to `9` over `[0, 8]`, `east` on `y = 5 + g/2`
//! from `9` to `1`, closest at `t = 4` at distance `g`. With radii `r` and
//! tolerance `TOL` the tube boxes at `t` are apart in `y` by `g − 2·TOL` and
//! in `x` by `|8 − 2t| − 2·TOL`, so the pair is refuted iff
//! `g − 2·TOL ≤ 2r`, at a time where `(|8 − 2t| − 2TOL)₊² + (g − 2TOL)₊² ≤ (2r)²`.

mod import_common;

use import_common::{refused, root, temp_dir, tubecert};
use num_rational::BigRational;
use proptest::prelude::*;
use tubecert::check::{self, Overall, Settings, Verdict};
use tubecert::import::linear::{self, Tolerances, Track};
use tubecert::import::trajectory::{self, Options};
use tubecert::scenario::{self, Scenario, Syntax};

/// The lanes scenario with radius `r` (and the 3-D variant for `dim = 3`).
fn lanes(r: f64, dim: usize) -> Scenario {
    let text = std::fs::read_to_string(root().join("scenarios/import/lanes-2d.toml"))
        .unwrap()
        .replace("radius = 0.1", &format!("radius = {r:?}"))
        .replace("min_width = 0.05", "min_width = 0.01");
    let text = if dim == 3 {
        text.replace("dimension = 2", "dimension = 3")
            .replace("lo = [0.0, 0.0]", "lo = [0.0, 0.0, 0.0]")
            .replace("hi = [10.0, 10.0]", "hi = [10.0, 10.0, 10.0]")
            .replace(", 4.5]", ", 4.5, 4.0]")
            .replace(", 5.0] }", ", 5.0, 6.0] }")
            .replace(", 5.0], hi", ", 5.0, 4.0], hi")
            .replace(", 5.5] }", ", 5.5, 6.0] }")
    } else {
        text
    };
    scenario::from_str(&text, Syntax::Toml).unwrap_or_else(|e| panic!("{e}"))
}

/// The lanes trajectories with gap `g`, sampled every `step` seconds.
fn lanes_csv(g: f64, step: f64) -> String {
    let mut out = String::from("agent,t,x,y\n");
    let n = (8.0 / step).round() as usize;
    for k in 0..=n {
        let t = k as f64 * step;
        out += &format!("west,{t:?},{:?},{:?}\n", 1.0 + t, 5.0 - g / 2.0);
        out += &format!("east,{t:?},{:?},{:?}\n", 9.0 - t, 5.0 + g / 2.0);
    }
    out
}

fn opts(tol: f64) -> Options {
    Options {
        tolerances: Tolerances {
            global: Some(tol),
            ..Tolerances::default()
        },
        ignore_extra_columns: false,
    }
}

fn import_csv(text: &str, s: &Scenario, o: &Options) -> Result<tubecert::import::Imported, String> {
    trajectory::read_csv(text.as_bytes(), s, o).map_err(|e| e.to_string())
}

/// The lanes at 0.35 m, sampled every 0.5 s, imported with tolerance 0.05.
fn lanes_plan(s: &Scenario) -> tubecert::Plan {
    import_csv(&lanes_csv(0.35, 0.5), s, &opts(0.05))
        .unwrap()
        .plan
}

fn pair_verdict(s: &Scenario, csv: &str, tol: f64) -> Verdict {
    let imported = import_csv(csv, s, &opts(tol)).unwrap();
    let report = check::check(s, &imported.plan, &Settings::default()).unwrap();
    for r in &report.results {
        if r.obligation.id != "pair/west/east" && r.obligation.id != "pairs/broad" {
            assert!(
                r.verdict.is_certified(),
                "{}: {:?}",
                r.obligation.id,
                r.verdict
            );
        }
    }
    match report
        .results
        .iter()
        .find(|r| r.obligation.id == "pair/west/east")
    {
        Some(r) => r.verdict.clone(),
        // not even a candidate of the sweep: certified in bulk
        None => {
            assert_eq!(report.overall(), Overall::Certified);
            report
                .results
                .iter()
                .find(|r| r.obligation.id == "pairs/broad")
                .unwrap()
                .verdict
                .clone()
        }
    }
}

#[test]
fn lanes_are_certified_above_the_threshold_and_refuted_below_at_the_closest_approach() {
    for (r, tol) in [(0.1, 0.05), (0.2, 0.01), (0.05, 0.006)] {
        let s = lanes(r, 2);
        let threshold = 2.0 * r + 2.0 * tol;
        for step in [0.5, 0.3] {
            let above = pair_verdict(&s, &lanes_csv(threshold + 1e-3, step), tol);
            assert!(
                above.is_certified(),
                "r {r} tol {tol} step {step}: {above:?}"
            );
            let below = threshold - 1e-3;
            match pair_verdict(&s, &lanes_csv(below, step), tol) {
                Verdict::Refuted(ce) => {
                    // the contact window of the tube boxes, in closed form
                    let gy = (below - 2.0 * tol).max(0.0);
                    let half = ((2.0 * r).powi(2) - gy * gy).sqrt() + 2.0 * tol;
                    let (lo, hi) = (4.0 - half / 2.0, 4.0 + half / 2.0);
                    assert!(
                        lo - 1e-9 <= ce.time && ce.time <= hi + 1e-9,
                        "r {r} tol {tol}: contact at {} outside [{lo}, {hi}]",
                        ce.time
                    );
                }
                other => panic!("r {r} tol {tol} step {step}: {other:?}"),
            }
        }
    }
}

#[test]
fn the_shipped_lanes_files_get_their_verdicts() {
    let s = scenario::load(&root().join("scenarios/import/lanes-2d.toml")).unwrap();
    let dir = root().join("scenarios/import");
    let contact = trajectory::load_csv(&dir.join("lanes-2d-contact.csv"), &s, &opts(0.05)).unwrap();
    let r = check::check(&s, &contact.plan, &Settings::default()).unwrap();
    assert_eq!(r.overall(), Overall::Refuted);
    let json =
        trajectory::load_json(&dir.join("lanes-2d-contact.json"), &s, &Options::default()).unwrap();
    assert_eq!(
        json.plan, contact.plan,
        "the JSON layout is the same trajectories"
    );
    let clear = trajectory::load_csv(&dir.join("lanes-2d-clear.csv"), &s, &opts(0.05)).unwrap();
    let r = check::check(&s, &clear.plan, &Settings::default()).unwrap();
    assert_eq!(r.overall(), Overall::Certified);
}

fn q(x: f64) -> BigRational {
    BigRational::from_float(x).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Every coefficient bounds the exact `p ∓ TOL` (rationals), segments
    /// break exactly at the sample times, joins are exact, and the last
    /// position is held to the horizon: the tube contains the linear
    /// interpolation ± TOL at every instant.
    #[test]
    fn the_tube_contains_the_interpolation_exactly(
        steps in proptest::collection::vec((1e-3f64..2.0, -3.0f64..3.0, -3.0f64..3.0), 1..12),
        tol in 0.0f64..0.3,
        hold in proptest::bool::ANY,
    ) {
        let (mut t, mut x, mut y) = (0.0, 1.0, 4.75);
        let mut track = Track { agent: "west".into(), times: vec![0.0], lo: vec![x, y], hi: vec![x, y], tolerance: tol };
        for (dt, dx, dy) in steps {
            t += dt;
            x = (x + dx).clamp(0.5, 9.5);
            y = (y + dy).clamp(0.5, 9.5);
            track.times.push(t);
            track.lo.extend([x, y]);
            track.hi.extend([x, y]);
        }
        let horizon = if hold { t + 1.0 } else { t };
        let (tube, _) = linear::tube(&track, 2, horizon).unwrap();
        let segs = tube.segments();
        let n = track.times.len();
        prop_assert_eq!(segs.len(), n - 1 + usize::from(hold));
        for (i, g) in segs.iter().enumerate() {
            prop_assert_eq!(g.t0(), track.times[i]);
            let end = if i + 1 < n { i + 1 } else { i };
            prop_assert_eq!(g.t1(), if i + 1 < n { track.times[i + 1] } else { horizon });
            for k in 0..2 {
                let (lower, upper) = (g.lower_coeffs(k), g.upper_coeffs(k));
                for (j, sample) in [i, end].into_iter().enumerate().take(lower.len()) {
                    let p = q(track.lo[2 * sample + k]);
                    prop_assert!(q(lower[j]) <= &p - q(tol));
                    prop_assert!(q(upper[j]) >= &p + q(tol));
                }
            }
            if i > 0 {
                let prev = &segs[i - 1];
                for k in 0..2 {
                    prop_assert_eq!(prev.lower_coeffs(k).last(), g.lower_coeffs(k).first());
                    prop_assert_eq!(prev.upper_coeffs(k).last(), g.upper_coeffs(k).first());
                }
            }
        }
    }
}

#[test]
fn csv_layout_variants_read_the_same_plan() {
    let s = lanes(0.1, 2);
    let base = lanes_plan(&s);
    let text = lanes_csv(0.35, 0.5);
    // rows grouped by agent instead of interleaved, CRLF, a BOM, quotes,
    // spaces, columns in another order, blank lines
    let mut west: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("west"))
        .collect();
    let east: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("east"))
        .collect();
    west.extend(east);
    let grouped = format!("agent,t,x,y\n{}\n", west.join("\n"));
    assert_eq!(import_csv(&grouped, &s, &opts(0.05)).unwrap().plan, base);
    let crlf = format!(
        "\u{feff}{}",
        text.replace('\n', "\r\n\r\n")
            .replacen("west", "\"west\"", 3)
    );
    assert_eq!(import_csv(&crlf, &s, &opts(0.05)).unwrap().plan, base);
    let reordered: String = text
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{} , {},{},{}\n", f[3], f[1], f[0], f[2])
        })
        .collect();
    assert_eq!(import_csv(&reordered, &s, &opts(0.05)).unwrap().plan, base);
    // an extra column is ignored only when asked
    let yaw: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                format!("{l},yaw\n")
            } else {
                format!("{l},0.5\n")
            }
        })
        .collect();
    let e = import_csv(&yaw, &s, &opts(0.05)).unwrap_err();
    assert!(e.starts_with("line 1: column 5 \"yaw\""), "{e}");
    assert!(e.contains("--ignore-extra-columns"), "{e}");
    let o = Options {
        ignore_extra_columns: true,
        ..opts(0.05)
    };
    assert_eq!(import_csv(&yaw, &s, &o).unwrap().plan, base);
}

#[test]
fn waits_merge_and_the_last_position_is_held() {
    let s = lanes(0.1, 2);
    let csv =
        "agent,t,x,y\nwest,0,1,4.75\nwest,1,1,4.75\nwest,2,1,4.75\nwest,3,2,4.75\neast,0,9,5.25\n";
    let p = import_csv(csv, &s, &opts(0.05)).unwrap().plan;
    let west = p.tube("west").unwrap().segments();
    // [0, 2] wait (one segment), [2, 3] move, [3, 10] hold
    let spans: Vec<(f64, f64)> = west.iter().map(|g| (g.t0(), g.t1())).collect();
    assert_eq!(spans, [(0.0, 2.0), (2.0, 3.0), (3.0, 10.0)]);
    assert_eq!(west[2].lower_coeffs(0).len(), 1, "the hold is constant");
    let east = p.tube("east").unwrap().segments();
    assert_eq!(east.len(), 1);
    assert_eq!((east[0].t0(), east[0].t1()), (0.0, 10.0));
}

#[test]
fn per_agent_tolerances_win_over_the_global_one() {
    let s = lanes(0.1, 2);
    let csv = lanes_csv(0.35, 0.5);
    let tols = Tolerances::parse(&["0.05".into(), "east=0.2".into()]).unwrap();
    let p = import_csv(
        &csv,
        &s,
        &Options {
            tolerances: tols,
            ignore_extra_columns: false,
        },
    )
    .unwrap()
    .plan;
    let width = |a: &str| {
        let g = &p.tube(a).unwrap().segments()[0];
        g.upper_coeffs(1)[0] - g.lower_coeffs(1)[0]
    };
    assert!((width("west") - 0.1).abs() < 1e-12);
    assert!((width("east") - 0.4).abs() < 1e-12);
    for bad in [
        vec!["x".to_string()],
        vec!["-1".into()],
        vec!["nan".into()],
        vec!["0.1".into(), "0.2".into()],
        vec!["a=1".into(), "a=2".into()],
    ] {
        assert!(Tolerances::parse(&bad).is_err(), "{bad:?}");
    }
    let e = import_csv(
        &csv,
        &s,
        &Options {
            tolerances: Tolerances::parse(&["ghost=0.1".into(), "0.1".into()]).unwrap(),
            ignore_extra_columns: false,
        },
    )
    .unwrap_err();
    assert!(e.contains("ghost"), "{e}");
    let e = import_csv(&csv, &s, &Options::default()).unwrap_err();
    assert!(
        e.contains("no tracking tolerance for agent \"west\""),
        "{e}"
    );
}

/// The cases of `tests/fixtures/import_trajectories-bad-csv.txt`: each
/// file's text and the start of the error it must be refused with.
fn bad_csv_cases() -> Vec<(String, &'static str)> {
    let doc = include_str!("fixtures/import_trajectories-bad-csv.txt");
    let mut cases: Vec<(String, &str)> = Vec::new();
    for line in doc.lines().filter(|l| !l.starts_with('#')) {
        match line.strip_prefix("== ") {
            Some(want) => cases.push((String::new(), want)),
            None => {
                let (text, _) = cases.last_mut().expect("a case opens with `== ERROR`");
                text.push_str(line);
                text.push('\n');
            }
        }
    }
    cases
}

/// Every bad input of the CSV layout, and the line its error names.
#[test]
fn bad_csv_files_are_refused_naming_the_line() {
    let s = lanes(0.1, 2);
    let cases = bad_csv_cases();
    assert_eq!(cases.len(), 21, "the fixture's cases");
    for (text, want) in cases {
        let e = import_csv(&text, &s, &opts(0.05)).unwrap_err();
        assert!(
            e.starts_with(want),
            "want {want:?}\n got {e:?}\n for {text:?}"
        );
    }
    // 3-D: a row without z
    let s3 = lanes(0.1, 3);
    let e = import_csv(
        "agent,t,x,y,z\nwest,0,1,4.75,5\neast,0,9,5.25,5\nwest,1,2,4.75\n",
        &s3,
        &opts(0.05),
    )
    .unwrap_err();
    assert!(e.starts_with("line 4: 4 fields, the header has 5 (agent,t,x,y,z) (a missing coordinate: mixed dimensions?)"), "{e}");
    let e = import_csv("agent,t,x,y\nwest,0,1,4.75\n", &s3, &opts(0.05)).unwrap_err();
    assert!(e.starts_with("line 1: no column \"z\""), "{e}");
    assert!(import_csv(
        "agent,t,x,y,z\nwest,0,1,4.75,5\neast,0,9,5.25,5\nwest,1,2,4.75,5\n",
        &s3,
        &opts(0.05)
    )
    .is_ok());
}

#[test]
fn bad_json_trajectories_are_refused_naming_the_field() {
    let s = lanes(0.1, 2);
    let doc = |trajs: &str| {
        format!("{{\"format\": \"tubecert-trajectories/v1\", \"tolerance\": 0.05, \"trajectories\": [{trajs}]}}")
    };
    let west = "{\"agent\": \"west\", \"samples\": [[0, 1, 4.75], [1, 2, 4.75]]}";
    let east = "{\"agent\": \"east\", \"samples\": [[0, 9, 5.25]]}";
    let cases = [
        (doc(&format!("{west}, {east}, {east}")), "trajectories[2].agent: agent \"east\" already has trajectories[1]"),
        (doc(&format!("{west}, {{\"agent\": \"ghost\", \"samples\": [[0, 1, 1]]}}")), "trajectories[1].agent: unknown agent \"ghost\""),
        (doc(west), "no samples for agent \"east\""),
        (doc(&format!("{west}, {{\"agent\": \"east\", \"samples\": [[0, 9, 5.25], [1, 8, 5.25, 1, 1]]}}")), "trajectories[1].samples[1]: 5 numbers"),
        (doc(&format!("{west}, {{\"agent\": \"east\", \"samples\": [[0, 9, 5.25], [1, 8, 5.25, 1]]}}")), "trajectories[1].samples[1]: 3 coordinates, the scenario has dimension 2 (mixed dimensions)"),
        (doc(&format!("{west}, {{\"agent\": \"east\", \"samples\": [[0, 9, 5.25], [0, 8, 5.25]]}}")), "trajectories[1].samples[1]: time t = 0 s of agent \"east\" duplicates its previous sample at t = 0 s (trajectories[1].samples[0])"),
        (doc(&format!("{west}, {{\"agent\": \"east\", \"samples\": []}}")), "trajectories[1].samples: no samples"),
        (doc(&format!("{west}, {{\"agent\": \"east\", \"tolerance\": -1, \"samples\": [[0, 9, 5.25]]}}")), "trajectories[1].tolerance: must be a finite number >= 0"),
        (doc(&format!("{west}, {east}")).replace("trajectories/v1", "trajectories/v2"), "format: unsupported format"),
        (doc(&format!("{west}, {east}")).replace("\"tolerance\": 0.05", "\"tolerance\": 0.05, \"colour\": 1"), "colour: unknown field `colour`"),
    ];
    for (text, want) in cases {
        let e = trajectory::parse_json(&text)
            .and_then(|raw| trajectory::convert_json(&raw, &s, &Options::default()))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(want), "want {want:?}\n got {e:?}");
    }
    let raw = trajectory::parse_json(&doc(&format!("{west}, {east}"))).unwrap();
    assert!(trajectory::convert_json(&raw, &s, &Options::default()).is_ok());
}

#[test]
fn the_cli_imports_a_csv_and_check_refutes_it_with_the_contact_time() {
    let dir = temp_dir("traj");
    let out = dir.join("plan.json");
    let o = out.to_str().unwrap();
    // import FILE --scenario lanes-2d.toml, then `flags`, then -o PLAN.
    let import = |file: &str, flags: &[&str]| -> Vec<String> {
        let base = ["import", file, "--scenario", "lanes-2d.toml"];
        let args = [&base[..], flags, &["-o", o]].concat();
        args.into_iter().map(String::from).collect()
    };
    let (code, stdout, stderr) =
        tubecert(&import("lanes-2d-contact.csv", &["--tolerance", "0.05"]));
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("2 tubes, 34 samples"), "{stdout}");
    let (code, stdout, _) = tubecert(&["check", "lanes-2d.toml", o]);
    assert_eq!(code, 1, "{stdout}");
    assert!(
        stdout.contains("REFUTED pair/west/east: at t = 3."),
        "{stdout}"
    );
    // bad input: exit 2, the file and the line named
    let (code, _, stderr) = tubecert(&import("lanes-2d-contact.csv", &[]));
    assert_eq!(code, 2);
    assert!(
        stderr.contains("lanes-2d-contact.csv: no tracking tolerance"),
        "{stderr}"
    );
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "agent,t,x,y\nwest,0,1,4.75\nwest,0,1,4.75\n").unwrap();
    let (code, _, stderr) = tubecert(&import(bad.to_str().unwrap(), &["--tolerance", "0.05"]));
    assert_eq!(code, 2);
    assert!(
        stderr.contains("bad.csv: line 3: time t = 0 s of agent \"west\" duplicates"),
        "{stderr}"
    );
    refused(&[
        "import",
        "lanes-2d-contact.csv",
        "--tolerance",
        "0.05",
        "-o",
        o,
    ]);
    refused(&import(
        "lanes-2d-contact.csv",
        &["--tolerance", "0.05", "--cell", "1"],
    ));
    refused(&import(
        "lanes-2d-contact.json",
        &["--ignore-extra-columns"],
    ));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_imported_plan_is_written_one_segment_a_line_and_reads_back_the_same() {
    let s = lanes(0.1, 2);
    let plan = lanes_plan(&s);
    let mut bytes = Vec::new();
    let n = tubecert::import::write_json(&plan, &mut bytes).unwrap();
    assert_eq!(n, bytes.len() as u64);
    let text = String::from_utf8(bytes).unwrap();
    assert_eq!(tubecert::Plan::from_json_str(&text).unwrap(), plan);
    // one line per segment, plus the lines around them
    let segments: usize = plan.tubes.iter().map(|t| t.segments().len()).sum();
    assert!(
        text.lines()
            .filter(|l| l.trim_start().starts_with("{\"lower\":"))
            .count()
            == segments
    );
    assert!(
        text.lines().count() < segments + 30,
        "{}",
        text.lines().count()
    );
}

#[test]
fn check_reads_larger_plans_for_scenarios_of_many_agents() {
    use tubecert::plan::{max_plan_bytes, MAX_PLAN_BYTES, MAX_PLAN_BYTES_CAP};
    assert_eq!(max_plan_bytes(3), MAX_PLAN_BYTES);
    assert_eq!(max_plan_bytes(1000), 1000 << 20);
    assert_eq!(max_plan_bytes(10_000), MAX_PLAN_BYTES_CAP);
    let s = lanes(0.1, 2);
    let plan = lanes_plan(&s);
    // a valid plan padded past 64 MiB with trailing blank space
    let dir = temp_dir("big-plan");
    let path = dir.join("p.json");
    let mut text = plan.to_json_string();
    text.push_str(&" ".repeat(MAX_PLAN_BYTES));
    std::fs::write(&path, &text).unwrap();
    let e = tubecert::Plan::load(&path).unwrap_err().to_string();
    assert!(e.contains("larger than the limit of 67108864 bytes"), "{e}");
    assert!(tubecert::Plan::load_for(&path, 2).is_err());
    assert_eq!(tubecert::Plan::load_for(&path, 100).unwrap(), plan);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_input_format_is_found_from_the_name_and_the_content() {
    use std::path::Path;
    use tubecert::import::InputFormat as F;
    let detect = |name: &str, head: &str| F::detect(Path::new(name), head.as_bytes()).unwrap();
    assert_eq!(detect("log.csv", "robot,time\n"), F::Csv);
    assert_eq!(detect("log.txt", "\u{feff}t,\"agent\",x,y\n"), F::Csv);
    assert_eq!(detect("result.txt", "agents=2\nmap_file=m.map\n"), F::Grid);
    assert_eq!(detect("out", "0:(1,1),(2,1),\n"), F::Grid);
    assert_eq!(
        detect("p.json", "{\"format\": \"tubecert-grid-paths/v1\"}"),
        F::GridPaths
    );
    assert_eq!(
        detect("t", " {\"format\": \"tubecert-trajectories/v1\"}"),
        F::Trajectories
    );
    assert_eq!(
        detect("m.json", "{\"format\": \"tubecert-import/v1\"}"),
        F::Monomial
    );
    let e = F::detect(Path::new("x.json"), b"{\"tubes\": []}")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("format: no known format tag"), "{e}");
}
