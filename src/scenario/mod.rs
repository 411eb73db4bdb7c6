//! Scenarios: the model, the TOML/JSON loader and the validator (docs/formats.md §1).
//!
//! A scenario file (`tubecert-scenario/v1`) is read into [`raw`] structs that
//! reject unknown fields, `[defaults]` are merged into each agent (a table such
//! as `dynamics` is replaced whole, not merged key by key), and [`validate`]
//! applies every rule of docs/formats.md §1, collecting all violations with their
//! field paths. The result is a [`Scenario`] with every setting explicit; its
//! canonical SHA-256 ([`Scenario::canonical_sha256`]) is the same whichever
//! syntax the file used.
//!
//! Users: every subcommand that takes a scenario; certificates embed the
//! normalised form.
//!
//! Reading is bounded (issue 12): JSON is checked strictly without a tree
//! and read straight into [`raw`] ([`crate::json::read_strict`]); TOML is
//! first scanned token by token ([`toml_scan`], which documents why a scan
//! and its limits) and only then read by the `toml` crate: a valid file one
//! `[[agents]]` or `[[obstacles]]` table at a time (`parse_toml_pieces`),
//! anything else whole, for its error. Lists with a limit stop at it while
//! read, in both syntaxes; a hull's points are fixed-size rows
//! ([`raw::RawPoints`]), and the normalised form is hashed as serialised
//! ([`crate::canonical::write_canonical`]).
//!
//! # Temporal fields (optional; absent from the normalised form when not given)
//!
//! - agent `windows = [{ box = {lo, hi}, from, to }, …]`: `R(t) ⊆ box` on
//!   the closed `[from, to]` (an instant if equal); ordered by time without
//!   overlap, inside the arena, ending by the deadline, not meeting an
//!   obstacle active during the window, and reachable from the previous task
//!   under the input bound (see [`validate`]). Per agent only, not in
//!   `[defaults]`. Obligations `window/<agent>/<k>`.
//! - agent (or `[defaults]`) `check_max_width = true`: the obligation
//!   `max-width/<agent>`.
//! - `min_width` / `max_width` may be left out: with `m` the smallest side of
//!   the start, target and window boxes, `max_width = max(m, min_width)` and
//!   `min_width = min(m, max_width) / 2`; the normalised form states them.
//! - obstacle `active = [t0, t1]`, `0 ≤ t0 ≤ t1 ≤ H`: present only then
//!   (default the whole horizon; `[0, H]` normalises to absent).
//!
//! The whole description, with the obligations, is `docs/temporal.md`.

mod model;
pub mod raw;
pub mod toml_scan;
pub mod validate;

use std::fmt;
use std::path::Path;

pub use model::*;

/// JSON Schema of the scenario format (`tubecert schema scenario`).
pub const SCHEMA: &str = include_str!("scenario.schema.json");

/// Largest scenario file accepted, in bytes (a hostile file stops here).
pub const MAX_SCENARIO_BYTES: usize = 16 * 1024 * 1024;

/// One broken rule: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Field path, e.g. `agents[2].target.hi[1]` (empty for the whole file).
    pub path: String,
    /// The rule, in words.
    pub rule: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.rule)
        } else {
            write!(f, "{}: {}", self.path, self.rule)
        }
    }
}

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    // Callers name the file: the message does not repeat it.
    #[error("cannot read: {source}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Larger than [`MAX_SCENARIO_BYTES`]. The message gives no size: a
    /// file is read only up to the limit (`/dev/zero` has no size).
    #[error("larger than the limit of {MAX_SCENARIO_BYTES} bytes")]
    TooLarge {
        /// Its size (for a file read from disk, the limit + 1: at least).
        size: u64,
    },
    /// Not a TOML/JSON document of the scenario's shape (syntax, types, unknown
    /// or missing fields).
    #[error("{0}")]
    Parse(Issue),
    /// Parsed, but breaks validation rules (every violation listed).
    #[error("{}", .0.iter().map(|i| i.to_string()).collect::<Vec<_>>().join("\n"))]
    Invalid(Vec<Issue>),
}

impl ScenarioError {
    /// Every issue (one for I/O and parse errors).
    pub fn issues(&self) -> Vec<Issue> {
        match self {
            ScenarioError::Invalid(v) => v.clone(),
            ScenarioError::Parse(i) => vec![i.clone()],
            other => vec![Issue {
                path: String::new(),
                rule: other.to_string(),
            }],
        }
    }
}

/// The syntax of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Syntax {
    /// TOML.
    Toml,
    /// JSON.
    Json,
}

impl Syntax {
    /// By file extension (`.json` → JSON, anything else TOML unless the text
    /// starts with `{`).
    pub fn guess(path: &Path, text: &str) -> Syntax {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Syntax::Json,
            Some(e) if e.eq_ignore_ascii_case("toml") => Syntax::Toml,
            _ if text.trim_start().starts_with('{') => Syntax::Json,
            _ => Syntax::Toml,
        }
    }
}

/// Reads, parses and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let bytes = read_limited(path)?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        ScenarioError::Parse(Issue {
            path: String::new(),
            rule: format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.valid_up_to()
            ),
        })
    })?;
    from_str(text, Syntax::guess(path, text))
}

/// Reads a file of at most [`MAX_SCENARIO_BYTES`].
fn read_limited(path: &Path) -> Result<Vec<u8>, ScenarioError> {
    match crate::input::read_bytes(path, MAX_SCENARIO_BYTES as u64) {
        Ok(b) => Ok(b),
        Err(crate::input::ReadError::Io { source, .. }) => Err(ScenarioError::Io {
            path: path.display().to_string(),
            source,
        }),
        // Only the bytes read are known: the cap was passed.
        Err(_) => Err(ScenarioError::TooLarge {
            size: MAX_SCENARIO_BYTES as u64 + 1,
        }),
    }
}

/// Parses and validates scenario text.
pub fn from_str(text: &str, syntax: Syntax) -> Result<Scenario, ScenarioError> {
    let raw = parse(text, syntax)?;
    validate::validate(raw).map_err(ScenarioError::Invalid)
}

fn parse_issue(path: String, rule: String) -> ScenarioError {
    ScenarioError::Parse(Issue { path, rule })
}

/// Parses scenario text into the raw (unvalidated) structs.
pub fn parse(text: &str, syntax: Syntax) -> Result<raw::RawScenario, ScenarioError> {
    if text.len() > MAX_SCENARIO_BYTES {
        return Err(ScenarioError::TooLarge {
            size: text.len() as u64,
        });
    }
    if text.trim().is_empty() {
        return Err(parse_issue(
            String::new(),
            "empty file: expected a scenario".into(),
        ));
    }
    match syntax {
        Syntax::Toml => {
            // Bounds the document tree before the `toml` crate builds it.
            let layout = toml_scan::scan(text)?;
            match parse_toml_pieces(text, &layout) {
                Some(read) => read,
                // A syntax error, or not laid out in pieces: the whole
                // document's reading, and its errors, as before.
                None => parse_toml_tree(text),
            }
        }
        Syntax::Json => {
            // Checked strictly without a tree, then read straight from the text.
            crate::json::read_strict(text).map_err(|e| match e {
                crate::json::ReadError::Strict(e) => {
                    parse_issue(String::new(), printable(&format!("JSON error: {e}")))
                }
                // Without serde_json's position: the same words as TOML's
                // (the field path says where).
                crate::json::ReadError::Typed(e) => parse_issue(
                    field_path(e.path()),
                    friendly(&crate::json::message_without_position(e.inner())),
                ),
            })
        }
    }
}

/// A TOML scenario read one piece at a time (issue 12): each `[[agents]]`
/// or `[[obstacles]]` table with the tables under it is a document of its
/// own, read into its typed struct before the next is parsed, and the rest
/// (the top level, `[arena]`, `[defaults]`, …) is one small document; so the
/// `toml` crate's tree, some 150 bytes a number, exists for one piece at a
/// time rather than for the file. The pieces partition the text at table
/// headers, and a layout whose pieces could mean something else than the
/// whole is not split ([`toml_scan::Layout`]), so a valid file reads as the
/// same structs.
///
/// A typed error is the whole document's: the `toml` crate reads a table's
/// keys in sorted order, so the whole reading meets, first, the agents (in
/// order), then the other top-level fields but `obstacles`, then the
/// obstacles, then the top level's missing fields; the first error in that
/// order is reported, with the agent's or obstacle's index in its path.
/// `None` for a layout not split or a piece that does not parse (a syntax
/// error): the caller then reads the whole document, for its error's line
/// and column.
fn parse_toml_pieces(
    text: &str,
    layout: &toml_scan::Layout,
) -> Option<Result<raw::RawScenario, ScenarioError>> {
    use toml_scan::Header;
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Agents {
        agents: Vec<raw::RawAgent>,
    }
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Obstacles {
        obstacles: Vec<raw::RawObstacle>,
    }
    /// A piece read: `None` if it does not parse, else its value or its
    /// typed error.
    fn read<T: serde::de::DeserializeOwned>(body: &str) -> Option<Result<T, Issue>> {
        let de = toml::Deserializer::parse(body).ok()?;
        Some(serde_path_to_error::deserialize(de).map_err(|e| Issue {
            path: field_path(e.path()),
            rule: friendly(e.inner().message()),
        }))
    }
    /// The one item of a piece's list, or its error at index `k` of the
    /// file's list (`None`: not one item, or an error elsewhere).
    fn one<T>(read: Result<Vec<T>, Issue>, list: &str, k: usize) -> Option<Result<T, Issue>> {
        match read {
            Ok(mut items) if items.len() == 1 => items.pop().map(Ok),
            Ok(_) => None,
            Err(mut issue) => {
                let rest = issue.path.strip_prefix(&format!("{list}[0]"))?;
                issue.path = format!("{list}[{k}]{rest}");
                Some(Err(issue))
            }
        }
    }
    if layout.irregular {
        return None;
    }
    let has = |h| layout.headers.iter().any(|&(_, k)| k == h);
    // Empty lists where the pieces go (the top level has no such key).
    let mut top = String::new();
    if has(Header::Agent) {
        top.push_str("agents = []\n");
    }
    if has(Header::Obstacle) {
        top.push_str("obstacles = []\n");
    }
    let (mut agents, mut obstacles) = (Vec::new(), Vec::new());
    let (mut agent_error, mut obstacle_error) = (None, None);
    let mut piece = (Header::Root, 0usize);
    let ends = layout
        .headers
        .iter()
        .copied()
        .chain(std::iter::once((text.len(), Header::Root)));
    for (at, header) in ends {
        let next = match (piece.0, header) {
            (Header::Agent, Header::AgentChild) | (Header::Obstacle, Header::ObstacleChild) => {
                continue
            }
            // A table under an agent or obstacle that is not the last one.
            (_, Header::AgentChild | Header::ObstacleChild) => return None,
            (Header::Root, Header::Root) if at < text.len() => continue,
            _ => (header, at),
        };
        let body = &text[piece.1..at];
        match piece.0 {
            Header::Agent => {
                // Every piece before the first error was read: its index.
                let k = agents.len();
                match one(read::<Agents>(body)?.map(|a| a.agents), "agents", k)? {
                    Ok(a) => agents.push(a),
                    Err(e) => {
                        agent_error.get_or_insert(e);
                    }
                }
            }
            Header::Obstacle => {
                let k = obstacles.len();
                match one(
                    read::<Obstacles>(body)?.map(|o| o.obstacles),
                    "obstacles",
                    k,
                )? {
                    Ok(o) => obstacles.push(o),
                    Err(e) => {
                        obstacle_error.get_or_insert(e);
                    }
                }
            }
            _ => {
                // Each top-level piece starts at a header or at the start
                // of the file; the newline keeps the previous piece's last
                // line apart if the file's line ends are unusual.
                if !top.is_empty() && !top.ends_with('\n') {
                    top.push('\n');
                }
                top.push_str(body);
            }
        }
        piece = next;
    }
    let top = read::<raw::RawScenario>(&top)?;
    let error = |issue: Issue| Some(Err(ScenarioError::Parse(issue)));
    if let Some(e) = agent_error {
        return error(e);
    }
    if let Err(e) = &top {
        if !e.path.is_empty() {
            return error(e.clone());
        }
    }
    if let Some(e) = obstacle_error {
        return error(e);
    }
    match top {
        Err(e) => error(e),
        Ok(mut raw) if raw.agents.is_empty() && raw.obstacles.is_empty() => {
            raw.agents = agents;
            raw.obstacles = obstacles;
            Some(Ok(raw))
        }
        Ok(_) => None,
    }
}

/// The `toml` crate's reading: its document tree, then the typed structs.
fn parse_toml_tree(text: &str) -> Result<raw::RawScenario, ScenarioError> {
    let de = toml::Deserializer::parse(text).map_err(|e| {
        // The crate's Display quotes the offending source line, which a
        // hostile file can make megabytes long: report the position and
        // the message only.
        let at = e
            .span()
            .map(|s| line_column(text, s.start))
            .map_or_else(String::new, |(line, column)| {
                format!(" at line {line}, column {column}")
            });
        parse_issue(
            String::new(),
            format!("TOML syntax error{at}: {}", one_line(e.message())),
        )
    })?;
    serde_path_to_error::deserialize(de)
        .map_err(|e| parse_issue(field_path(e.path()), friendly(e.inner().message())))
}

/// The path serde reports, with its `.` for the top level made empty and
/// control characters of keys escaped (a key such as `"a\nfile: valid"` must
/// not forge a line of the report, nor a key with ESC drive the terminal).
pub(crate) fn field_path(path: &serde_path_to_error::Path) -> String {
    let p = path.to_string();
    if p == "." {
        String::new()
    } else {
        printable(&p)
    }
}

/// `s` with every control character escaped (`\n`, `\u{1b}`).
fn printable(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A serde message on one line (control characters escaped), with Rust type
/// names replaced by the words of the file formats (`expected f64` →
/// `expected a number`).
pub(crate) fn friendly(message: &str) -> String {
    printable(message)
        .replace("expected f64", "expected a number")
        .replace("expected a string", "expected a string (in quotes)")
        .replace("expected a sequence", "expected an array")
        .replace("expected u32", "expected a non-negative integer")
}

/// 1-based line and column (in characters) of the byte offset `at` of `text`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// Collapses a multi-line parser message into one line, with the control
/// characters that remain (from quoted keys and values) escaped.
fn one_line(s: &str) -> String {
    let joined = s
        .split('\n')
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    printable(&joined)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The raw structs of the piecewise and the whole reading of `text`,
    /// compared field by field (their `Debug` form), and whether pieces
    /// were used.
    fn pieces_match_whole(text: &str) -> bool {
        let layout = toml_scan::scan(text).expect("scan passes");
        let whole = parse_toml_tree(text);
        match parse_toml_pieces(text, &layout) {
            Some(Err(e)) => panic!("pieces refuse a valid file: {e}\n{text}"),
            Some(Ok(raw)) => {
                let whole = whole
                    .unwrap_or_else(|e| panic!("pieces read what the whole refuses: {e}\n{text}"));
                assert_eq!(format!("{raw:?}"), format!("{whole:?}"), "{text}");
                true
            }
            None => false,
        }
    }

    const HEAD: &str = "format = \"tubecert-scenario/v1\"\nname = \"s\" # c\ndimension = 2\n";

    #[test]
    fn every_bundled_toml_scenario_reads_the_same_in_pieces() {
        let mut dirs = vec![std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios")];
        let mut split = 0;
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.extension().is_some_and(|e| e == "toml") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    if toml_scan::scan(&text).is_ok() && parse_toml_tree(&text).is_ok() {
                        split += usize::from(pieces_match_whole(&text));
                    }
                }
            }
        }
        assert!(split >= 8, "{split} bundled scenarios read in pieces");
    }

    #[test]
    fn layouts_read_in_pieces_or_whole_give_the_same_structs_and_errors() {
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
        let regular = [
            // Tables in any order, sub-tables, dotted keys, comments, CRLF.
            format!("{HEAD}[arena]\nlo = [0, 0]\nhi = [9, 9]\n{}{sub}{obstacle}[defaults]\nradius = 0.1\n{}", agent("a"), agent("b")),
            format!("{HEAD}arena = {{ lo = [0, 0], hi = [9, 9] }}\n{obstacle}{}[defaults.dynamics]\nmodel = 'omni'\n[\"defaults\"]\nradius = 1_000\n{}{sub}", agent("a"), agent("b")),
            format!("{HEAD}{}[arena]\nlo = [0, 0]\nhi = [9, 9]\n", agent("x").replace("[[agents]]", "[[\"agents\"]]")).replace('\n', "\r\n"),
            format!("{HEAD}arena = {{ lo = [0, 0], hi = [1, 1] }}\n{}", agent("solo")),
        ];
        for text in &regular {
            assert!(pieces_match_whole(text), "not read in pieces:\n{text}");
        }
        // Layouts the pieces could read otherwise: read whole, as before.
        for text in [
            format!("{HEAD}agents = [{{ name = 'a' }}]\n{obstacle}"),
            format!(
                "{HEAD}{}[defaults]\n[agents.dynamics]\nmodel = 'omni'\n",
                agent("a")
            ),
            format!("{HEAD}agents.x = 1\n{}", agent("a")),
            format!("{HEAD}[agents]\nx = 1\n"),
            format!("{HEAD}[\"agents.x\"]\ny = 1\n{}", agent("a")),
            format!("{HEAD}[agents.\"a\\u0062\"]\ny = 1\n{}", agent("a")),
        ] {
            let layout = toml_scan::scan(&text);
            if let Ok(layout) = layout {
                assert!(parse_toml_pieces(&text, &layout).is_none(), "{text}");
            }
        }
        // Syntax errors: no pieces; the whole document's error.
        for text in [
            format!("{HEAD}{}name = \"again\"\n", agent("a")),
            format!(
                "{HEAD}[arena]\nlo = [0, 0]\n{}[arena]\nhi = [1, 1]\n",
                agent("a")
            ),
            format!("{HEAD}[[agents]\nname = \"a\"\n"),
            format!("{HEAD}{}start = {{ lo = [1, 1] \n", agent("a")),
            format!(
                "{HEAD}{}{sub}[agents.dynamics]\nmodel = 'omni'\n",
                agent("a")
            ),
            // A syntax error after a typed one: the syntax error is first.
            format!("{HEAD}{}junk = 1\n{}x = = 1\n", agent("a"), agent("b")),
        ] {
            let layout = toml_scan::scan(&text).expect("scan passes");
            assert!(parse_toml_pieces(&text, &layout).is_none(), "{text}");
            let e = parse(&text, Syntax::Toml).err().map(|e| e.to_string());
            let whole = parse_toml_tree(&text).err().map(|e| e.to_string());
            assert!(e.is_some(), "{text}");
            assert_eq!(e, whole, "{text}");
        }
        // Typed errors: read in pieces, the whole document's first error
        // (agents, then the other top-level fields, then obstacles, then the
        // top level's missing fields), with the item's index.
        let arena = "arena = { lo = [0, 0], hi = [9, 9] }\n";
        let bad_obstacle = "[[obstacles]]\nname = 3\n";
        for text in [
            format!(
                "{HEAD}{arena}{}{}zzz = [0, 0]\ndeadline = 3\nradius = 'x'\n{}",
                agent("a"),
                agent("b"),
                agent("c")
            ),
            format!(
                "{HEAD}{arena}{}{}{sub}[agents.dynamics.x]\n",
                agent("a"),
                agent("b")
            ),
            format!(
                "{HEAD}{bad_obstacle}{arena}{}[[agents]]\nname = 'z'\n",
                agent("a")
            ),
            format!("{HEAD}{bad_obstacle}[arena]\nlo = 'x'\n{}", agent("a")),
            format!("{HEAD}{bad_obstacle}{}", agent("a")),
            format!("{HEAD}{arena}{obstacle}{}", agent("a")).replace("dimension = 2\n", ""),
            format!("format = 1\n{arena}{obstacle}{bad_obstacle}{}", agent("a")),
            format!("{HEAD}{arena}{obstacle}{bad_obstacle}"),
            format!(
                "{HEAD}{arena}{}[defaults]\nradius = 'r'\n{bad_obstacle}",
                agent("a")
            ),
        ] {
            let layout = toml_scan::scan(&text).expect("scan passes");
            let pieces = parse_toml_pieces(&text, &layout).map(|r| r.err().map(|e| e.to_string()));
            let whole = parse_toml_tree(&text).err().map(|e| e.to_string());
            assert!(whole.is_some(), "{text}");
            assert_eq!(pieces, Some(whole), "{text}");
        }
    }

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

    /// Lines a mutation may insert: valid and invalid statements, headers
    /// of every kind, syntax errors.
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
    ];

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

        /// Whatever the layout and whatever is wrong, the reading in pieces
        /// gives what the whole document's reading gives: the same structs or
        /// the same error.
        #[test]
        fn pieces_read_what_the_whole_reads(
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
            let text = lines.join("\n") + "\n";
            let show = |r: Result<raw::RawScenario, ScenarioError>| match r {
                Ok(raw) => format!("{raw:?}"),
                Err(e) => format!("error: {e}"),
            };
            if toml_scan::scan(&text).is_ok() {
                proptest::prop_assert_eq!(
                    show(parse(&text, Syntax::Toml)),
                    show(parse_toml_tree(&text)),
                    "{}",
                    text
                );
            }
        }
    }
}
