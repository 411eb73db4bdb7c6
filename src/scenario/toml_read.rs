//! Reading a scanned TOML scenario with the `toml` crate, one piece at a
//! time (issue 12).
//!
//! The `toml` crate reads a document in two passes: the parser's pass over
//! its tokens (syntax: every error of it is found first), then the tree
//! (values decoded, keys and tables joined: duplicate keys, bad numbers);
//! its first error is reported. Both passes cost some 50 bytes a token and
//! 150 a value, so the crate is never given more than one piece of the file
//! ([`toml_scan`] bounds each piece, [`toml_scan::MAX_TOML_PIECE_WEIGHT`] and
//! [`toml_scan::MAX_TOML_PIECE_TOKENS`]): an `[[agents]]` or `[[obstacles]]`
//! table with the tables under it, or the rest of the document (its
//! top-level part), or the whole of a small document whose layout is not
//! read in pieces ([`toml_scan::Layout::irregular`]).
//!
//! What is read is what the whole document's reading gives, structs or
//! first error (a property test compares them on random edits):
//! - syntax: the parser's pass is run region by region, a region being the
//!   text from one table header to the next ([`first_syntax_error`]). A
//!   header at the start of a line outside any value (as the scan records
//!   it) is where the parser starts a statement afresh, and the lexer is the
//!   same at a token boundary, so up to the first error the parser does in a
//!   region what it does there in the whole document;
//! - the tree: a piece's first error is where the whole document's tree
//!   meets it, and the crate reports it at the key or value it is building
//!   then, so of the pieces' errors the first in the file is the whole
//!   document's;
//! - the typed reading: see [`parse_toml_pieces`].

use super::error::{
    field_path, friendly, line_column, one_line, parse_issue, Issue, ScenarioError,
};
use super::{raw, toml_scan};

/// Reads a TOML scenario that [`toml_scan::scan`] passed, with its layout.
pub(super) fn parse_toml(
    text: &str,
    layout: &toml_scan::Layout,
) -> Result<raw::RawScenario, ScenarioError> {
    match parse_toml_pieces(text, layout) {
        Some(read) => read,
        // Not read in pieces: whole, if within the limits of one piece (the
        // scan holds an irregular layout to them).
        None if layout.one_piece => parse_toml_tree(text),
        None => Err(parse_issue(
            String::new(),
            "TOML scenario too large to read as one document, and its tables could not be \
             read one at a time: write it as JSON"
                .into(),
        )),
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
/// order is reported, with the agent's or obstacle's index in its path. A
/// piece that does not parse makes it the whole document's first parse
/// error instead ([`first_parse_error`]). `None` for a layout not split.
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
    /// A piece read: its value or its typed error, or the crate's parse
    /// error.
    fn read<T: serde::de::DeserializeOwned>(
        body: &str,
    ) -> Result<Result<T, Issue>, toml::de::Error> {
        let de = toml::Deserializer::parse(body)?;
        Ok(serde_path_to_error::deserialize(de).map_err(|e| Issue {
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
    // Where each part of `top` comes from: (offset in `top`, offset in `text`).
    let mut origins: Vec<(usize, usize)> = Vec::new();
    let (mut agents, mut obstacles) = (Vec::new(), Vec::new());
    let (mut agent_error, mut obstacle_error) = (None, None);
    // The first parse error of an agent or obstacle piece.
    let mut parse_error: Option<Located> = None;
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
            // A table under an agent or obstacle that is not the last one
            // (the scan marks such a layout irregular).
            (_, Header::AgentChild | Header::ObstacleChild) => return None,
            (Header::Root, Header::Root) if at < text.len() => continue,
            _ => (header, at),
        };
        let body = &text[piece.1..at];
        match piece.0 {
            Header::Agent | Header::Obstacle if parse_error.is_some() => {}
            Header::Agent => match read::<Agents>(body) {
                Err(e) => parse_error = Some(Located::in_piece(piece.1, &e)),
                Ok(read) => {
                    // Every piece before the first error was read: its index.
                    let k = agents.len();
                    match one(read.map(|a| a.agents), "agents", k)? {
                        Ok(a) => agents.push(a),
                        Err(e) => {
                            agent_error.get_or_insert(e);
                        }
                    }
                }
            },
            Header::Obstacle => match read::<Obstacles>(body) {
                Err(e) => parse_error = Some(Located::in_piece(piece.1, &e)),
                Ok(read) => {
                    let k = obstacles.len();
                    match one(read.map(|o| o.obstacles), "obstacles", k)? {
                        Ok(o) => obstacles.push(o),
                        Err(e) => {
                            obstacle_error.get_or_insert(e);
                        }
                    }
                }
            },
            _ => {
                // Each top-level piece starts at a header or at the start
                // of the file; the newline keeps the previous piece's last
                // line apart if the file's line ends are unusual.
                if !top.is_empty() && !top.ends_with('\n') {
                    top.push('\n');
                }
                origins.push((top.len(), piece.1));
                top.push_str(body);
            }
        }
        piece = next;
    }
    let top_read = read::<raw::RawScenario>(&top);
    let top_error = top_read.as_ref().err().map(|e| {
        // The offset in the file of an offset in `top`.
        let at = e.span().map(|s| {
            let k = origins.partition_point(|&(t, _)| t <= s.start).max(1) - 1;
            origins
                .get(k)
                .map_or(0, |&(t, f)| f + s.start.saturating_sub(t))
        });
        Located {
            order: at.unwrap_or(0),
            at,
            message: e.message().to_string(),
        }
    });
    let first = [parse_error, top_error].into_iter().flatten();
    if let Some(first) = first.min_by_key(|e| e.order) {
        return Some(Err(first_parse_error(text, layout, first)));
    }
    let top = top_read.ok()?;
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

/// A piece's parse error, placed in the file.
struct Located {
    /// Where the crate met it: the offset of the key or value it reports,
    /// or of the piece if it reports none.
    order: usize,
    /// The offset it reports.
    at: Option<usize>,
    message: String,
}

impl Located {
    /// The error of the piece that starts at `offset` in the file.
    fn in_piece(offset: usize, e: &toml::de::Error) -> Located {
        let at = e.span().map(|s| offset + s.start);
        Located {
            order: at.unwrap_or(offset),
            at,
            message: e.message().to_string(),
        }
    }
}

/// The whole document's first parse error, given the pieces' first one in
/// the file: a syntax error of any region comes before it (the crate's
/// first pass).
fn first_parse_error(text: &str, layout: &toml_scan::Layout, first: Located) -> ScenarioError {
    let starts = std::iter::once(0).chain(layout.headers.iter().map(|&(at, _)| at));
    let ends = layout
        .headers
        .iter()
        .map(|&(at, _)| at)
        .chain(std::iter::once(text.len()));
    for (start, end) in starts.zip(ends) {
        if let Some((at, message)) = first_syntax_error(&text[start..end]) {
            return syntax_issue(text, at.map(|a| start + a), &message);
        }
    }
    syntax_issue(text, first.at, &first.message)
}

/// The first error of the `toml` crate's first pass over `region` (its
/// parser's, before values are decoded and tables built), with its offset
/// in the region and the crate's message; `None` if the pass finds none.
/// Costs the region's tokens, some 24 bytes each, and no events.
fn first_syntax_error(region: &str) -> Option<(Option<usize>, String)> {
    use toml_parser::parser::{RecursionGuard, ValidateWhitespace};
    /// The `toml` crate's depth limit of its parser (`de::parser::LIMIT`).
    const TOML_CRATE_DEPTH: u32 = 80;
    let source = toml_parser::Source::new(region);
    let tokens = source.lex().into_vec();
    let mut first: Option<toml_parser::ParseError> = None;
    let mut events = ();
    let mut receiver = ValidateWhitespace::new(&mut events, source);
    let mut receiver = RecursionGuard::new(&mut receiver, TOML_CRATE_DEPTH);
    toml_parser::parser::parse_document(&tokens, &mut receiver, &mut first);
    first.map(|e| (e.unexpected().map(|s| s.start()), crate_message(&e)))
}

/// The `toml` crate's message for a parser error (`de::Error::new`): the
/// description, then what was expected.
fn crate_message(e: &toml_parser::ParseError) -> String {
    let mut message = e.description().to_string();
    if let Some(expected) = e.expected() {
        message.push_str(", expected ");
        if expected.is_empty() {
            message.push_str("nothing");
        }
        for (i, expected) in expected.iter().enumerate() {
            if i != 0 {
                message.push_str(", ");
            }
            match expected {
                toml_parser::Expected::Literal(literal) => message.push_str(&match *literal {
                    "\n" => "newline".to_string(),
                    "`" => "'`'".to_string(),
                    s if s.chars().all(|c| c.is_ascii_control()) => {
                        format!("`{}`", s.escape_debug())
                    }
                    s => format!("`{s}`"),
                }),
                toml_parser::Expected::Description(d) => message.push_str(d),
                _ => message.push_str("etc"),
            }
        }
    }
    message
}

/// A parse error of the document at byte `at`: its line and column and the
/// crate's message on one line (not the crate's Display, which quotes the
/// offending source line, which a hostile file can make megabytes long).
fn syntax_issue(text: &str, at: Option<usize>, message: &str) -> ScenarioError {
    let at = at
        .map(|a| line_column(text, a))
        .map_or_else(String::new, |(line, column)| {
            format!(" at line {line}, column {column}")
        });
    parse_issue(
        String::new(),
        format!("TOML syntax error{at}: {}", one_line(message)),
    )
}

/// The `toml` crate's reading of a whole document: its tree, then the
/// typed structs (for a document within the limits of one piece).
pub(super) fn parse_toml_tree(text: &str) -> Result<raw::RawScenario, ScenarioError> {
    let de = toml::Deserializer::parse(text)
        .map_err(|e| syntax_issue(text, e.span().map(|s| s.start), e.message()))?;
    serde_path_to_error::deserialize(de)
        .map_err(|e| parse_issue(field_path(e.path()), friendly(e.inner().message())))
}

#[cfg(test)]
mod tests {
    use super::super::{parse, Syntax};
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
        // Parse errors: read in pieces, the whole document's first error:
        // a syntax error anywhere before a tree error (a duplicate key, a bad
        // number or string), and of those the first in the file, wherever its
        // piece (the top-level part is read last).
        for text in [
            format!("{HEAD}{}name = \"again\"\n", agent("a")),
            format!("{HEAD}{}name = \"again\"\nx = = 1\n", agent("a")),
            format!("{HEAD}{}x = 1.2.3\n[arena]\nlo = 0x\n", agent("a")),
            format!("{HEAD}[arena]\nlo = 0x\n{}x = 1.2.3\n", agent("a")),
            format!("{HEAD}[arena]\nlo = 'a\n{}x = \"\\q\"\n", agent("a")),
            format!(
                "{HEAD}{}{}[arena]\nlo = 1\nlo = 2\n{}name = 1979-13-01\n",
                agent("a"),
                obstacle,
                agent("b")
            ),
            format!("{HEAD}[arena]\nlo = 1\n{obstacle}[arena]\n{}", agent("a")),
            format!("{HEAD}arena = {{ lo = [1, 2], lo = 3 }}\n{}", agent("a")),
            format!(
                "{HEAD}{}start = {{ lo = [1, 1], hi = [2, 2,, ] }}\n",
                agent("a")
            ),
            format!("{HEAD}description = [1,\n{}", agent("a")),
            format!("{HEAD}description = \"\"\"\n{}", agent("a")),
            format!("{HEAD}{}{obstacle}name = [\n", agent("a")),
            format!(
                "{HEAD}{}x = {}1{}\n",
                agent("a"),
                "[".repeat(81),
                "]".repeat(81)
            ),
            format!("{HEAD}{}# bad \u{7} comment\n", agent("a")),
            // A tree error in an early piece, a syntax error in a later one.
            format!("{HEAD}[arena]\nlo = 0x\n{}x = = 1\n", agent("a")),
            format!("{HEAD}{}name = 1.2.3\n[arena]\nlo = = 1\n", agent("a")),
            format!(
                "{HEAD}{}name = 1.2.3\n{obstacle}{}start = [1,,]\n",
                agent("a"),
                agent("b")
            ),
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
            let pieces = parse_toml_pieces(&text, &layout).map(|r| r.err().map(|e| e.to_string()));
            let whole = parse_toml_tree(&text).err().map(|e| e.to_string());
            assert!(whole.is_some(), "{text}");
            assert_eq!(pieces, Some(whole), "{text}");
        }
        // A carriage return without a line feed: its error's place depends on
        // what follows (a header, say), so such a file is not cut in pieces.
        for text in [
            format!("{HEAD}{}x = 1\ry = 2\n", agent("a")),
            format!(
                "{HEAD}[arena]\nlo = [0, 0]\n\r{}[defaults]\nradius = 1\n",
                agent("a")
            ),
            format!("{HEAD}{}\r[[obstacles]]\nname = 'o'\n", agent("a")),
        ] {
            let layout = toml_scan::scan(&text).expect("scan passes");
            assert!(parse_toml_pieces(&text, &layout).is_none(), "{text}");
            let whole = parse_toml_tree(&text).err().map(|e| e.to_string());
            assert!(
                whole
                    .as_deref()
                    .is_some_and(|e| e.contains("carriage return")),
                "{whole:?}"
            );
            assert_eq!(
                parse(&text, Syntax::Toml).err().map(|e| e.to_string()),
                whole
            );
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
        // Syntax errors, and values the tree refuses, that run on.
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
    ];

    /// The reading (in pieces) and the whole document's reading of a text the
    /// scan passes, each as its structs or its error.
    fn both_readings(text: &str) -> Option<(String, String)> {
        let show = |r: Result<raw::RawScenario, ScenarioError>| match r {
            Ok(raw) => format!("{raw:?}"),
            Err(e) => format!("error: {e}"),
        };
        toml_scan::scan(text).ok()?;
        Some((show(parse(text, Syntax::Toml)), show(parse_toml_tree(text))))
    }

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
            if let Some((pieces, whole)) = both_readings(&text) {
                proptest::prop_assert_eq!(pieces, whole, "{}", text);
            }
        }

        /// The same, with characters of TOML's syntax put in or taken out
        /// anywhere (inside strings, keys, numbers and headers).
        #[test]
        fn pieces_read_what_the_whole_reads_after_character_edits(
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
            let text: String = text.into_iter().collect();
            if let Some((pieces, whole)) = both_readings(&text) {
                proptest::prop_assert_eq!(pieces, whole, "{}", text);
            }
        }
    }
}
