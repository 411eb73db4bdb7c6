//! The TOML scenario reader (`scenario::toml_read`): what it reads is what
//! the `toml` crate's whole-document reading gives (the same structs, and an
//! error where it has one), on every bundled scenario and on random edits;
//! its errors name the line and column or the field; its limits (the size
//! cap, nesting, lists) and TOML's rules of definition hold.

use proptest::prelude::*;
use tubecert::scenario::raw::RawScenario;
use tubecert::scenario::{self, Issue, ScenarioError, Syntax, MAX_TOML_BYTES};

/// The reader's structs, or its error.
fn ours(text: &str) -> Result<String, String> {
    scenario::parse(text, Syntax::Toml)
        .map(|raw| format!("{raw:?}"))
        .map_err(|e| e.to_string())
}

/// The `toml` crate's reading of the whole document into the same structs.
fn whole(text: &str) -> Result<String, String> {
    toml::from_str::<RawScenario>(text)
        .map(|raw| format!("{raw:?}"))
        .map_err(|e| e.to_string())
}

/// The same structs, or both an error. (Where the reader is stricter than
/// TOML: an inline table's keys plain, each table written in one place.)
fn agree(text: &str) {
    let (a, b) = (ours(text), whole(text));
    match (&a, &b) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "{text}"),
        (Err(_), Err(_)) => {}
        (Err(e), Ok(_)) if e.contains("in one place") || e.contains("dotted key in an inline") => {}
        _ => panic!("reader {a:?}\nwhole document {b:?}\n{text}"),
    }
}

fn issue(text: &str) -> Issue {
    match scenario::parse(text, Syntax::Toml) {
        Err(ScenarioError::Parse(i)) => i,
        other => panic!("{other:?}\n{text}"),
    }
}

const HEAD: &str = "format = \"tubecert-scenario/v1\"\nname = \"s\"\ndimension = 2\n";

/// A scenario of every table kind, one line a statement.
const LINES: &str = "format = \"tubecert-scenario/v1\"\nname = \"p\"\ndimension = 2\n\
    [arena]\nlo = [0, 0]\nhi = [10, 10]\n[[obstacles]]\nname = \"o1\"\n\
    box = { lo = [4, 4], hi = [5, 5] }\n[[obstacles]]\nname = \"o2\"\n\
    [obstacles.convex]\npoints = [[6, 6], [7, 6], [6, 7]]\n[defaults]\ndeadline = 10\n\
    [defaults.dynamics]\nmodel = \"single_integrator\"\n[[agents]]\nname = \"a\"\n\
    start = { lo = [1, 1], hi = [2, 2] }\ntarget.lo = [8, 8]\ntarget.hi = [9, 9]\n\
    [agents.controller]\ngain = 1\n[[agents.windows]]\nbox = { lo = [1, 1], hi = [3, 3] }\n\
    from = 1\nto = 2\n[[agents]]\nname = \"b\"\nstart = { lo = [3, 1], hi = [3.5, 2] }\n\
    target = { lo = [8, 1], hi = [9, 2] }\nradius = 0.1\n";

#[test]
fn bundled_scenarios_read_as_the_whole_document_reads_them() {
    let mut dirs = vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")];
    let mut read = 0;
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "toml") {
                let text = std::fs::read_to_string(&path).unwrap();
                agree(&text);
                read += usize::from(ours(&text).is_ok());
            }
        }
    }
    assert!(read >= 20, "{read} bundled TOML scenarios read");
    agree(LINES);
    assert!(ours(LINES).is_ok());
}

#[test]
fn layouts_of_tables_and_keys_read_the_same() {
    let agent = |n: &str| {
        format!(
            "[[agents]]\nname = \"{n}\"\nstart = {{ lo = [1, 1], hi = [2, 2] }}\n\
             target.lo = [8, 8]\ntarget.hi = [9, 9]\n"
        )
    };
    let sub = "[agents.dynamics]\nmodel = \"linear\"\na = [[0, 1], [1, 0]]\n\
               [[agents.windows]]\nbox = { lo = [1, 1], hi = [2, 2] }\nfrom = 1\nto = 2\n\
               [[ agents . windows ]]\nbox = { lo = [1, 1], hi = [2, 2] }\nfrom = 3\nto = 4\n";
    let obstacle = "[[obstacles]]\nname = \"o\"\nconvex = { points = [[1, 2], [3, 4]] }\n\
                    [obstacles.ball]\ncenter = [1, 1]\nradius = 1\n";
    for text in [
        format!("{HEAD}[arena]\nlo = [0, 0]\nhi = [9, 9]\n{obstacle}[defaults]\nradius = 0.1\n{}{sub}{}", agent("a"), agent("b")),
        format!("{HEAD}arena = {{ lo = [0, 0], hi = [9, 9] }}\n{obstacle}[defaults.dynamics]\nmodel = 'omni'\n[\"defaults\"]\nradius = 1_000\n{}{}{sub}", agent("a"), agent("b")),
        format!("{HEAD}{}[arena]\nlo = [0, 0]\nhi = [9, 9]\n", agent("x").replace("[[agents]]", "[[\"agents\"]]")).replace('\n', "\r\n"),
        format!("{HEAD}arena = {{ lo = [0, 0], hi = [1, 1] }}\n{}", agent("solo")),
        format!("{HEAD}arena.lo = [0, 0] # c\narena.hi = [0x10, 0o17]\nagents = [{{ name = 'a', start = {{ lo = [1, 1], hi = [2, 2] }},\n target = {{ lo = [3, 3], hi = [4, 4], }} }}]\n"),
        format!("{HEAD}arena = {{ lo = [0, 0], hi = [9, 9] }}\n{}[[agents.windows]]\nfrom = 1\nto = 2\n[agents.windows.box]\nlo = [1, 1]\nhi = [2, 2]\n", agent("a")),
    ] {
        assert!(ours(&text).is_ok(), "{:?}\n{text}", ours(&text));
        agree(&text);
    }
}

#[test]
fn syntax_errors_have_their_line_and_column_and_come_first() {
    for (text, line, column) in [
        ("format = \"x\nname = 1\n", 1, 12),
        ("format = 'a'\nname = = 1\n", 2, 8),
        ("format = 'a'\n\n[arena\nlo = 1\n", 3, 7),
        ("x = [1, 2,, 3]\n", 1, 11),
        ("x = { a = 1 b = 2 }\n", 1, 13),
        ("x = 1.2.3\n", 1, 8),
        ("x = 1\ry = 2\n", 1, 7),
        ("# bad \u{7} comment\n", 1, 7),
        ("a = 1 2\n", 1, 7),
        ("a = 1 # c\nb = [1,\n 2 # c\n 3]\n", 4, 2),
    ] {
        let found = issue(text).to_string();
        let want = format!("TOML syntax error at line {line}, column {column}: ");
        assert!(found.starts_with(&want), "{text:?}: {found}");
        assert!(whole(text).is_err(), "{text:?}");
    }
    // A syntax error at the end comes before a field error at the start.
    let text = format!("junk = 1\n{HEAD}x = = 1\n");
    assert!(issue(&text).rule.starts_with("TOML syntax error at line 5"));
    // Nesting deeper than the limit, in values and in keys.
    for text in [
        format!("x = {}", "[".repeat(1000)),
        format!("x = {}1{}", "{a=".repeat(1000), "}".repeat(1000)),
        format!("{} = 1", vec!["a"; 1000].join(".")),
        format!("[{}]", vec!["a"; 1000].join(".")),
    ] {
        let found = issue(&text).rule;
        assert!(found.contains("nested deeper than 64 levels"), "{found}");
    }
}

#[test]
fn field_errors_name_the_field() {
    let arena = "arena = { lo = [0, 0], hi = [9, 9] }\n";
    for (text, path, rule) in [
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\nstart = {{ lo = [1, 1], hi = [2, 2] }}\ntarget = {{ lo = [1], hi = [2] }}\n[[agents]]\nname = 'b'\n"),
            "agents[1]", "missing field `start`"),
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\nstart.lo = [1, 1]\ntarget = {{ lo = [1, 1], hi = [2, 2] }}\n"),
            "agents[0].start", "missing field `hi`"),
        (format!("{HEAD}{arena}[[agents]]\n[agents.dynamics]\n"), "agents[0].dynamics", "missing field `model`"),
        (format!("{HEAD}{arena}[[obstacles]]\nname = 'o'\nball.center = [1, 'x']\n"),
            "obstacles[0].ball.center[1]", "invalid type: string \"x\", expected a number"),
        (format!("{HEAD}{arena}[[agents]]\n[[agents.windows]]\nfrom = 1\nto = 2\nbox = {{ lo = [1] }}\n"),
            "agents[0].windows[0].box", "missing field `hi`"),
        (format!("{HEAD}{arena}[[agents]]\nname = 'b'\nradious = 1\n"),
            "agents[0].radious", "unknown field `radious`"),
        (format!("{HEAD}[arena]\nlo = [0, 0]\nhi.x = 1\n"), "arena.hi", "invalid type: map, expected an array"),
        (format!("{HEAD}[[arena]]\n"), "arena[0]", "invalid type: map, expected an array"),
        (format!("{HEAD}{arena}agents = 1\n"), "agents", "invalid type: integer `1`, expected an array"),
        (format!("{HEAD}{arena}[agents.dynamics]\n"), "agents", "invalid type: map, expected an array"),
        (format!("{HEAD}{arena}[[agents]]\nname = 1979-05-27\n"), "agents[0].name", "invalid type: a date-time"),
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\ndeadline = 1e400\n"), "agents[0].deadline", "floating-point number overflowed"),
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\npriority = 340282366920938463463374607431768211456\n"), "agents[0].priority", "integer number overflowed"),
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\nstart = {{ lo = [1, 1], hi = [2, 2], lo = [3] }}\n"), "agents[0].start", "duplicate field `lo`"),
        (format!("{HEAD}{arena}"), "", "missing field `agents`"),
    ] {
        let found = issue(&text);
        assert_eq!(found.path, path, "{text}\n{found}");
        assert!(found.rule.contains(rule), "{text}\n{found}");
        assert!(whole(&text).is_err(), "{text}");
    }
}

#[test]
fn a_key_or_table_is_defined_once_and_each_table_in_one_place() {
    let arena = "arena = { lo = [0, 0], hi = [9, 9] }\n";
    for (text, line) in [
        (format!("{HEAD}name = 't'\n"), 4),
        (format!("{HEAD}[arena]\nlo = [0, 0]\n[arena]\nhi = [1, 1]\n"), 6),
        (format!("{HEAD}{arena}[arena]\n"), 5),
        (format!("{HEAD}arena.lo = [0, 0]\n[arena]\nhi = [1, 1]\n"), 5),
        (format!("{HEAD}{arena}agents = []\n[[agents]]\n"), 6),
        (format!("{HEAD}{arena}[[agents]]\n[agents]\n"), 6),
        (format!("{HEAD}{arena}[[agents]]\nstart = {{ lo = [1, 1], hi = [2, 2] }}\n[agents.start]\n"), 7),
        (format!("{HEAD}{arena}[[agents]]\ndynamics.model = 'omni'\n[agents.dynamics]\n"), 7),
        // Valid TOML, written in two places: refused, with the advice.
        (format!("{HEAD}{arena}[[agents]]\nname = 'a'\n[[obstacles]]\nname = 'o'\n[[agents]]\nname = 'b'\n"), 9),
        (format!("{HEAD}[[agents]]\ntarget.lo = [1, 1]\nname = 'a'\ntarget.hi = [2, 2]\n"), 7),
    ] {
        let found = issue(&text).rule;
        let want = format!("TOML syntax error at line {line}, column ");
        assert!(found.starts_with(&want) && found.contains("duplicate"), "{text}\n{found}");
        assert!(found.contains("in one place"), "{found}");
    }
    // An implicit table may be defined once after the tables under it.
    let text = format!(
        "{HEAD}{arena}agents = []\n[defaults.dynamics]\nmodel = 'omni'\n[defaults]\nradius = 1\n"
    );
    let raw = scenario::parse(&text, Syntax::Toml).unwrap();
    assert_eq!(raw.defaults.unwrap().radius, Some(1.0));
    // Inline tables take plain keys.
    let text = format!("{HEAD}arena = {{ lo.x = 1 }}\n");
    let found = issue(&text).rule;
    assert!(
        found.contains("line 4, column 14: a dotted key in an inline table"),
        "{found}"
    );
}

#[test]
fn a_table_of_many_keys_keeps_the_rules() {
    // The syntax pass records a table's first 64 keys (a scenario's tables
    // have at most 15): a key defined again among them is refused there,
    // with its line, and a syntax error after any number of keys comes first.
    let keys: String = (0..100).map(|i| format!("k{i} = 1\n")).collect();
    let found = issue(&format!("{HEAD}{keys}name = 'again'\n")).rule;
    assert!(
        found.starts_with("TOML syntax error at line 104, column 1: duplicate key `name`"),
        "{found}"
    );
    let found = issue(&format!("{HEAD}{keys}x = = 1\n")).rule;
    assert!(
        found.starts_with("TOML syntax error at line 104, column 5:"),
        "{found}"
    );
    // Beyond them, the typed reading refuses the keys it does not know.
    let found = issue(&format!("{HEAD}{keys}k70 = 1\n"));
    assert_eq!(found.path, "k0", "{found}");
    assert!(found.rule.starts_with("unknown field `k0`"), "{found}");
}

#[test]
fn lists_stop_at_their_limits_with_the_full_count() {
    // (the agent limit, 100,000 agents, is out of a TOML file's reach at the
    // TOML cap: read as JSON, by the same list reader)
    let agent =
        r#"{"name": "a", "start": {"lo": [1], "hi": [2]}, "target": {"lo": [1], "hi": [2]}}"#;
    let agents = vec![agent; 100_003].join(",");
    let text = format!(
        r#"{{"format": "tubecert-scenario/v1", "name": "s", "dimension": 2, "agents": [{agents}]}}"#
    );
    match scenario::parse(&text, Syntax::Json) {
        Err(ScenarioError::Parse(found)) => assert_eq!(
            found.to_string(),
            "agents: 100003 agents exceed the limit 100000"
        ),
        other => panic!("{other:?}"),
    }
    let windows =
        "[[agents.windows]]\nfrom = 1\nto = 2\nbox = { lo = [1], hi = [1] }\n".repeat(1_002);
    let agent =
        "[[agents]]\nname = 'a'\nstart = { lo = [1], hi = [2] }\ntarget = { lo = [1], hi = [2] }\n";
    let found = issue(&format!("{HEAD}{agent}{windows}"));
    assert_eq!(
        found.to_string(),
        "agents[0].windows: 1002 windows exceed the limit 1000"
    );
    let points = format!("[{}]", vec!["[1, 2]"; 1_005].join(", "));
    let found = issue(&format!(
        "{HEAD}[[obstacles]]\nname = 'o'\nconvex.points = {points}\n"
    ));
    assert_eq!(
        found.to_string(),
        "obstacles[0].convex.points: needs 1 to 1000 points, found 1005"
    );
}

#[test]
fn toml_is_capped_for_files_written_by_hand() {
    let base = format!("{HEAD}# ");
    let at_cap = base.clone() + &"x".repeat(MAX_TOML_BYTES - base.len() - 1) + "\n";
    assert_eq!(at_cap.len(), MAX_TOML_BYTES);
    let found = issue(&at_cap);
    assert!(found.rule.contains("missing field `arena`"), "{found}");
    let over = at_cap + " ";
    match scenario::parse(&over, Syntax::Toml) {
        Err(e @ ScenarioError::TomlTooLarge { size }) => {
            assert_eq!(size, MAX_TOML_BYTES as u64 + 1);
            assert!(
                e.to_string()
                    .contains("write a scenario this large as JSON"),
                "{e}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Lines a mutation may insert: valid and invalid statements, headers of
/// every kind, syntax errors.
const EXTRA: &[&str] = &[
    "junk = 1",
    "name = 5",
    "start = 3",
    "deadline = 'x'",
    "radius = 2",
    "[defaults]",
    "[arena]",
    "[agents.dynamics]",
    "model = 'omni'",
    "[[agents]]",
    "[[obstacles]]",
    "[obstacles.ball]",
    "center = [1, 1]",
    "x = = 1",
    "[[agents.windows]]",
    "from = 3",
    "agents = []",
    "[agents]",
    "dimension = 3.0",
    "lo = 'x'",
    "# comment",
    "",
    "hi = [1, 2, 3]",
    "format = 2",
    "[[\"agents\"]]",
    "[ obstacles . convex ]",
    "description = [1,",
    "description = \"\"\"",
    "\"\"\"",
    "description = '''",
    "lo = 1.2.3",
    "name = 0x",
    "= 1",
    "]",
    "[",
    "[[agents]",
    "start = {",
    "}",
    "radius = 1979-13-01",
    "lo = 'a",
    "name = \"\\q\"",
    "[arena] lo = 1",
    "hi = [[[[",
    "name = \"a\" \"b\"",
    "target.lo = [1, 1]",
    "arena.hi = [1, 1]",
    "start = { lo = [1, 1], hi = [2, 2], }",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Whatever the layout and whatever is wrong, the reader reads what the
    /// whole document reads: the same structs, or an error.
    #[test]
    fn lines_edited_read_as_the_whole_document_reads_them(
        edits in proptest::collection::vec((0usize..64, 0usize..64, 0u8..4), 0..6)
    ) {
        let mut lines: Vec<String> = LINES.lines().map(str::to_string).collect();
        for (at, what, how) in edits {
            let at = at % (lines.len() + 1);
            match how {
                0 => lines.insert(at, EXTRA[what % EXTRA.len()].to_string()),
                1 if at < lines.len() => {
                    lines.remove(at);
                }
                2 if at < lines.len() => {
                    let line = lines[at].clone();
                    lines.insert(what % (lines.len() + 1), line);
                }
                _ => {
                    let j = what % lines.len();
                    if at < lines.len() {
                        lines.swap(at, j);
                    }
                }
            }
        }
        agree(&(lines.join("\n") + "\n"));
    }

    /// The same, with characters of TOML's syntax put in or taken out
    /// anywhere (inside strings, keys, numbers and headers).
    #[test]
    fn characters_edited_read_as_the_whole_document_reads_them(
        edits in proptest::collection::vec((0usize..4096, 0usize..16, proptest::bool::ANY), 1..4)
    ) {
        const CHARS: &[char] =
            &['[', ']', '{', '}', '=', ',', '.', '"', '\'', '#', '\n', ' ', '\\', 'x', '1', '\r'];
        let mut text: Vec<char> = LINES.chars().collect();
        for (at, what, insert) in edits {
            let at = at % (text.len() + 1);
            if insert {
                text.insert(at, CHARS[what]);
            } else if at < text.len() {
                text.remove(at);
            }
        }
        agree(&text.into_iter().collect::<String>());
    }
}
