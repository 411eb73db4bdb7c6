//! A scan of a TOML scenario's tokens that bounds what the `toml` crate
//! will cost, before the crate is given any of it (issue 12).
//!
//! The `toml` crate keeps every token of the text it is given, and an event
//! for it, in vectors (some 50 bytes a token), then builds a spanned tree
//! (some 150 bytes a number, 200 an inline table, a few KB a `[[table]]`):
//! a 16 MiB file of `x = [0,0,0,…]` cost 1.3 GB, one of commas 824 MB. So
//! the crate is given one piece of the file at a time
//! (`super::toml_read`), and this scan, which walks the lexer's tokens
//! (`toml_parser`, the crate's own lexer) in memory that does not grow with
//! the file, records the pieces ([`Layout`]) and refuses, with the line and
//! column:
//! - a piece heavier than [`MAX_TOML_PIECE_WEIGHT`] or of more tokens than
//!   [`MAX_TOML_PIECE_TOKENS`] (blank space, line breaks and comments
//!   included). A piece is one `[[agents]]` or `[[obstacles]]` table with
//!   the tables under it, or the rest of the document (its top-level part),
//!   or, for a layout not read in pieces ([`Layout::irregular`], such as an
//!   inline `agents = [...]`), the whole document. Values are weighted by
//!   their cost in the tree: a scalar or array 1, an inline table 2, a table
//!   header 16, a dot of a dotted key 8;
//! - a document heavier than [`MAX_TOML_WEIGHT`] (`gen` output at the agent
//!   and obstacle limits, 10,000 each in 3-D, weighs half of that), with the
//!   advice to write it as JSON, whose reader builds no tree at all
//!   (`crate::json::read_strict`);
//! - an array of more than [`MAX_TOML_ITEMS`] items (the longest list of
//!   the format: agents and obstacles; no valid scenario has a longer one);
//! - arrays, inline tables and dotted keys nested deeper than
//!   [`MAX_TOML_DEPTH`] (as a syntax error, like the parser's own limit);
//! - a top-level key that is not a scenario field (serde's own message, the
//!   one the typed reading would give after the tree);
//! - more `[[agents]]` or `[[obstacles]]` tables than the format's limits
//!   (the validator's message, with the full count).
//!
//! Syntax is the `toml` parser's business: the scan only counts, so a
//! malformed file it passes is reported by the parser as before (region by
//! region, `super::toml_read`). On a valid document the counts are exact (a
//! scalar is a run of atom, dot and string tokens; keys are told from
//! values by the `=` and `,` of their table). The measured peaks are in
//! `.ci/resources.py`: every hostile shape ends in the scan at about
//! 1.3× the file, and `gen` at the limits, read in pieces, peaks at 30 MB.

use super::{line_column, parse_issue, ScenarioError};
use toml_parser::lexer::TokenKind;

/// Most items of one TOML array (inline or of tables), the format's longest
/// list ([`super::validate::MAX_AGENTS`], [`super::validate::MAX_OBSTACLES`]).
pub const MAX_TOML_ITEMS: usize = 10_000;

/// Deepest nesting of arrays and inline tables the scan follows (a scenario
/// needs 3; above the `toml` parser's own limit, whose message is kept for
/// depths between the two).
pub const MAX_TOML_DEPTH: usize = 128;

/// Largest weight of a TOML scenario's values (see the module docs): about
/// 300 MB of the `toml` crate's tree at most, twice the weight of `gen`
/// output at the agent and obstacle limits (10,000 each, 3-D: 740,000).
pub const MAX_TOML_WEIGHT: usize = 1_500_000;

/// Largest weight of one piece of a TOML scenario, the text the `toml`
/// crate is given at a time (`super::toml_read`; some 15 MB of
/// tree): one `[[agents]]` or `[[obstacles]]` table with the tables under
/// it, or the rest of the document (its top-level part), or the whole
/// document if its layout is not read in pieces ([`Layout::irregular`]). No
/// valid agent or obstacle comes near: 1,000 windows written as
/// `[[agents.windows]]` and `[agents.windows.box]` tables in 3-D weigh
/// 66,000, a 1,000-point hull in 3-D 4,000; a heavier table holds more than
/// a limit allows or fields that do not exist. The top-level part of a valid
/// scenario (format, name, arena, defaults) weighs some 100.
pub const MAX_TOML_PIECE_WEIGHT: usize = 100_000;

/// The weight of a dot in a key (`a.b = 1`, `{ a.b = 1 }`, `[a.b]`): the
/// table it may open, some 1.2 KB of the `toml` crate's tree (a 500 KB file
/// of distinct 77-part keys peaked at 279 MB before dots were weighed).
const DOTTED_WEIGHT: usize = 8;

/// Most tokens of one piece (see [`MAX_TOML_PIECE_WEIGHT`]), blank space,
/// line breaks and comments included: the `toml` crate keeps every token
/// of the text it is given, and an event for it, in vectors before its tree
/// (about 50 bytes a token, so at most some 25 MB). The 1,000 windows above
/// are some 70,000 tokens.
pub const MAX_TOML_PIECE_TOKENS: usize = 500_000;

/// The pieces of the document as it is scanned: the table being read and
/// the top-level part, and the whole document's weight and tokens.
#[derive(Default)]
struct Pieces {
    /// The `[[agents]]` or `[[obstacles]]` table being read: its weight,
    /// tokens, where its header starts and what it is (`None`: the
    /// top-level part).
    table: Option<(usize, usize, usize, &'static str)>,
    /// The top-level part's weight and tokens.
    top: (usize, usize),
    /// The whole document's weight and tokens.
    whole: (usize, usize),
}

impl Pieces {
    /// Starts the piece a header opens (`header` is `None` for a header
    /// the layout does not read in pieces), marking the layout irregular for
    /// a table under an agent or obstacle that is not the last table's.
    fn open(&mut self, header: Option<Header>, start: usize, irregular: &mut bool) {
        let current = self.table.map(|(_, _, _, what)| what);
        self.table = match header {
            Some(Header::Agent) => Some((0, 0, start, "agent")),
            Some(Header::Obstacle) => Some((0, 0, start, "obstacle")),
            Some(Header::AgentChild) if current == Some("agent") => self.table,
            Some(Header::ObstacleChild) if current == Some("obstacle") => self.table,
            Some(Header::AgentChild | Header::ObstacleChild) => {
                *irregular = true;
                None
            }
            Some(Header::Root) | None => None,
        };
    }

    /// Adds `weight` and `tokens` to the piece being read and to the whole
    /// document, and refuses a piece over its limits (`at` names the
    /// position `pos`); if the layout is `irregular`, the whole document is
    /// one piece.
    fn add(
        &mut self,
        weight: usize,
        tokens: usize,
        at: &dyn Fn(usize) -> String,
        pos: usize,
        irregular: bool,
    ) -> Result<(), ScenarioError> {
        self.whole.0 += weight;
        self.whole.1 += tokens;
        if self.whole.0 > MAX_TOML_WEIGHT {
            return Err(parse_issue(
                String::new(),
                format!(
                    "TOML scenario too large to read (more values than the limit of \
                     {MAX_TOML_WEIGHT}, at {}): write a scenario this large as JSON, whose \
                     reader needs no document tree",
                    at(pos)
                ),
            ));
        }
        let over = |(w, t): (usize, usize)| {
            if w > MAX_TOML_PIECE_WEIGHT {
                Some(format!(
                    "more values than the limit of {MAX_TOML_PIECE_WEIGHT}"
                ))
            } else if t > MAX_TOML_PIECE_TOKENS {
                Some(format!(
                    "more tokens than the limit of {MAX_TOML_PIECE_TOKENS} (blank space \
                     and comments count)"
                ))
            } else {
                None
            }
        };
        if irregular {
            if let Some(over) = over(self.whole) {
                return Err(parse_issue(
                    String::new(),
                    format!(
                        "TOML scenario too large to read as one document: {over}, at {}; \
                         a scenario this large must write its agents and obstacles as \
                         [[agents]] and [[obstacles]] tables, not inline lists, or be \
                         written as JSON",
                        at(pos)
                    ),
                ));
            }
        }
        if let Some((w, t, start, what)) = &mut self.table {
            *w += weight;
            *t += tokens;
            if let Some(over) = over((*w, *t)) {
                return Err(parse_issue(
                    String::new(),
                    format!(
                        "TOML table too large to read: the {what} whose table starts at {} \
                         has {over} (at {}); no valid {what} comes near",
                        at(*start),
                        at(pos)
                    ),
                ));
            }
        } else {
            self.top.0 += weight;
            self.top.1 += tokens;
            if let Some(over) = over(self.top) {
                return Err(parse_issue(
                    String::new(),
                    format!(
                        "TOML scenario too large to read: its top-level part (all but the \
                         [[agents]] and [[obstacles]] tables) has {over} (at {}); no valid \
                         scenario comes near",
                        at(pos)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The top-level fields of a scenario ([`super::raw::RawScenario`]; a test
/// pins the message against the typed reading's).
pub(super) const TOP_FIELDS: &[&str] = &[
    "format",
    "name",
    "description",
    "dimension",
    "horizon",
    "clearance",
    "arena",
    "obstacles",
    "defaults",
    "agents",
];

/// Where a table header of the document starts, and what it opens (the
/// scan's record of the layout, for `super::toml_read`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Header {
    /// `[[agents]]`.
    Agent,
    /// `[[obstacles]]`.
    Obstacle,
    /// A table under the last agent (`[agents.dynamics]`, `[[agents.windows]]`).
    AgentChild,
    /// A table under the last obstacle.
    ObstacleChild,
    /// Any other table (`[arena]`, `[defaults]`, …).
    Root,
}

/// The document's table headers in order, and whether its layout is one
/// `super::toml_read` reads piece by piece: no top-level key `agents` or
/// `obstacles` outside their `[[…]]` headers, no `[agents]` table, no table
/// under an agent or obstacle that is not the last table's, no escaped key
/// or quoted key with a dot in a header, no top-level key it cannot read,
/// and no carriage return without a line feed.
#[derive(Debug, Default)]
pub(super) struct Layout {
    /// `(byte offset of the header's first `[`, what it opens)`.
    pub(super) headers: Vec<(usize, Header)>,
    /// Something the pieces could read differently from the whole.
    pub(super) irregular: bool,
    /// The whole document is within the limits of one piece (always so if
    /// its layout is irregular: the scan refuses it otherwise).
    pub(super) one_piece: bool,
}

enum Frame {
    Array { items: usize },
    Inline { key_next: bool },
}

/// Scans `text` (see the module docs), and records its layout.
pub(super) fn scan(text: &str) -> Result<Layout, ScenarioError> {
    let mut layout = Layout::default();
    let mut header_start = 0usize;
    let source = toml_parser::Source::new(text);
    let at = |start: usize| {
        let (line, column) = line_column(text, start);
        format!("line {line}, column {column}")
    };
    let mut stack: Vec<Frame> = Vec::new();
    let mut pieces = Pieces::default();
    let mut header_tokens = 0usize;
    let mut in_scalar = false;
    // Statement state, outside any array or inline table.
    let mut line_start = true;
    let mut in_header = 0usize; // 1: `[t]`, 2: `[[t]]`
    let mut header_path = String::new();
    let mut first_key: Option<String> = None;
    let mut key_open = false; // reading the key of a `key = value` statement
    let mut key_depth = 0usize; // dots in the key being read
    let mut at_root = true; // no header yet
    let (mut agents, mut obstacles) = (0usize, 0usize);
    let mut tokens = source.lex().peekable();
    while let Some(token) = tokens.next() {
        let kind = token.kind();
        let span = token.span();
        let raw = &text[span.start()..span.end()];
        // Every token counts to the piece it is read in, as it is read (a
        // header never closed is still counted); a header's tokens count
        // again to the piece it opens, once it is known.
        pieces.add(0, 1, &at, span.start(), layout.irregular)?;
        if in_header > 0 {
            header_tokens += 1;
        }
        // A carriage return not followed by a line feed is an error whose
        // place depends on the next character: not a place to cut the file.
        if kind == TokenKind::Newline && raw != "\n" && raw != "\r\n" {
            layout.irregular = true;
        }
        let scalar_part = matches!(
            kind,
            TokenKind::Atom
                | TokenKind::Dot
                | TokenKind::BasicString
                | TokenKind::LiteralString
                | TokenKind::MlBasicString
                | TokenKind::MlLiteralString
        );
        if in_header > 0 {
            match kind {
                TokenKind::RightSquareBracket => {
                    if in_header == 2 {
                        if let Some(t) = tokens.peek() {
                            if t.kind() == TokenKind::RightSquareBracket {
                                tokens.next();
                            }
                        }
                        // Only the top-level lists have a file-wide limit;
                        // nested ones (`[[agents.windows]]`) are per parent
                        // and weighed with the rest.
                        match header_path.as_str() {
                            "agents" => agents += 1,
                            "obstacles" => obstacles += 1,
                            _ => {}
                        }
                    }
                    let path = header_path.as_str();
                    let header = match path {
                        "agents" if in_header == 2 => Some(Header::Agent),
                        "obstacles" if in_header == 2 => Some(Header::Obstacle),
                        "agents" | "obstacles" => None,
                        _ if path.contains('\u{0}') => None,
                        _ if path.starts_with("agents.") => Some(Header::AgentChild),
                        _ if path.starts_with("obstacles.") => Some(Header::ObstacleChild),
                        _ => Some(Header::Root),
                    };
                    match header {
                        Some(h) => layout.headers.push((header_start, h)),
                        None => layout.irregular = true,
                    }
                    pieces.open(header, header_start, &mut layout.irregular);
                    let tokens = std::mem::take(&mut header_tokens);
                    pieces.add(16, tokens, &at, header_start, layout.irregular)?;
                    if let Some(first) = first_key.take() {
                        unknown_top(&first)?;
                    }
                    in_header = 0;
                    at_root = false;
                }
                TokenKind::Whitespace | TokenKind::Dot => {
                    if kind == TokenKind::Dot {
                        header_path.push('.');
                        key_depth += 1;
                        if key_depth > MAX_TOML_DEPTH {
                            return Err(too_deep(&at(span.start())));
                        }
                        pieces.add(DOTTED_WEIGHT, 0, &at, span.start(), layout.irregular)?;
                    }
                }
                _ => {
                    let key = unquote(kind, raw);
                    if first_key.is_none() && header_path.is_empty() {
                        first_key = key.clone();
                    }
                    // A quoted key with a dot is not a path of two keys.
                    let key = key.filter(|k| kind == TokenKind::Atom || !k.contains('.'));
                    header_path.push_str(key.as_deref().unwrap_or("\u{0}"));
                }
            }
            continue;
        }
        if stack.is_empty() && line_start {
            match kind {
                TokenKind::Whitespace | TokenKind::Comment | TokenKind::Newline => continue,
                TokenKind::LeftSquareBracket => {
                    header_start = span.start();
                    in_header = 1;
                    if let Some(t) = tokens.peek() {
                        if t.kind() == TokenKind::LeftSquareBracket {
                            tokens.next();
                            in_header = 2;
                        }
                    }
                    header_path.clear();
                    first_key = None;
                    key_depth = 0;
                    line_start = false;
                    continue;
                }
                _ => {
                    // The key of a `key = value` statement.
                    line_start = false;
                    key_open = true;
                    key_depth = 0;
                    first_key = if at_root { unquote(kind, raw) } else { None };
                    if at_root
                        && !matches!(first_key.as_deref(), Some(k) if k != "agents" && k != "obstacles")
                    {
                        layout.irregular = true;
                    }
                    continue;
                }
            }
        }
        if key_open {
            if kind == TokenKind::Dot {
                key_depth += 1;
                if key_depth > MAX_TOML_DEPTH {
                    return Err(too_deep(&at(span.start())));
                }
                pieces.add(DOTTED_WEIGHT, 0, &at, span.start(), layout.irregular)?;
            }
            if kind == TokenKind::Equals {
                key_open = false;
                if let Some(first) = first_key.take() {
                    unknown_top(&first)?;
                }
            }
            continue;
        }
        // Inside a value.
        if kind == TokenKind::Newline && stack.is_empty() {
            line_start = true;
            in_scalar = false;
            continue;
        }
        let in_key = matches!(stack.last(), Some(Frame::Inline { key_next: true }));
        if in_key {
            match kind {
                TokenKind::Dot => {
                    pieces.add(DOTTED_WEIGHT, 0, &at, span.start(), layout.irregular)?;
                }
                TokenKind::Equals => {
                    if let Some(Frame::Inline { key_next }) = stack.last_mut() {
                        *key_next = false;
                    }
                }
                TokenKind::RightCurlyBracket => {
                    stack.pop();
                }
                _ => {}
            }
            continue;
        }
        let starts_value = match kind {
            TokenKind::LeftSquareBracket | TokenKind::LeftCurlyBracket => true,
            _ => scalar_part && !in_scalar,
        };
        in_scalar = scalar_part;
        if starts_value {
            let weight = if kind == TokenKind::LeftCurlyBracket {
                2
            } else {
                1
            };
            pieces.add(weight, 0, &at, span.start(), layout.irregular)?;
            if let Some(Frame::Array { items }) = stack.last_mut() {
                *items += 1;
                if *items > MAX_TOML_ITEMS {
                    return Err(too_many(&at(span.start())));
                }
            }
        }
        match kind {
            TokenKind::LeftSquareBracket | TokenKind::LeftCurlyBracket => {
                if stack.len() >= MAX_TOML_DEPTH {
                    return Err(too_deep(&at(span.start())));
                }
                stack.push(if kind == TokenKind::LeftSquareBracket {
                    Frame::Array { items: 0 }
                } else {
                    Frame::Inline { key_next: true }
                });
            }
            TokenKind::RightSquareBracket | TokenKind::RightCurlyBracket => {
                stack.pop();
            }
            TokenKind::Comma => {
                if let Some(Frame::Inline { key_next }) = stack.last_mut() {
                    *key_next = true;
                }
            }
            _ => {}
        }
    }
    use super::validate::{MAX_AGENTS, MAX_OBSTACLES};
    if agents > MAX_AGENTS {
        let rule = format!("{agents} agents exceed the limit {MAX_AGENTS}");
        return Err(parse_issue("agents".into(), rule));
    }
    if obstacles > MAX_OBSTACLES {
        let rule = format!("{obstacles} obstacles exceed the limit {MAX_OBSTACLES}");
        return Err(parse_issue("obstacles".into(), rule));
    }
    layout.one_piece =
        pieces.whole.0 <= MAX_TOML_PIECE_WEIGHT && pieces.whole.1 <= MAX_TOML_PIECE_TOKENS;
    Ok(layout)
}

/// In the words of the parser's own depth error (a syntax error).
fn too_deep(at: &str) -> ScenarioError {
    parse_issue(
        String::new(),
        format!(
            "TOML syntax error at {at}: nested deeper than {MAX_TOML_DEPTH} levels (max recursion \
             depth met)"
        ),
    )
}

fn too_many(at: &str) -> ScenarioError {
    parse_issue(
        String::new(),
        format!(
            "TOML array of more than {MAX_TOML_ITEMS} items at {at} (no list of a scenario \
             is longer)"
        ),
    )
}

/// A key's text: bare, or quoted without escapes (`None` for an escaped
/// key, which the scan leaves to the typed reading).
fn unquote(kind: TokenKind, raw: &str) -> Option<String> {
    match kind {
        TokenKind::Atom => Some(raw.to_string()),
        TokenKind::LiteralString => raw
            .strip_prefix('\'')
            .and_then(|r| r.strip_suffix('\''))
            .map(str::to_string),
        TokenKind::BasicString => raw
            .strip_prefix('"')
            .and_then(|r| r.strip_suffix('"'))
            .filter(|r| !r.contains('\\'))
            .map(str::to_string),
        _ => None,
    }
}

/// Refuses a top-level key that is not a scenario field, in serde's words.
fn unknown_top(key: &str) -> Result<(), ScenarioError> {
    if TOP_FIELDS.contains(&key) {
        return Ok(());
    }
    let e = <serde::de::value::Error as serde::de::Error>::unknown_field(key, TOP_FIELDS);
    Err(parse_issue(
        super::printable(key),
        super::friendly(&e.to_string()),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "format = \"tubecert-scenario/v1\"\nname = \"s\"\ndimension = 2\n\
        arena = { lo = [0.0, 0.0], hi = [10.0, 10.0] }\n\n[[agents]]\nname = \"a\"\n\
        start = { lo = [1.0, 1.0], hi = [2.0, 2.0] }\ntarget = { lo = [8.0, 8.0], hi = [9.0, 9.0] }\n";

    const HEAD_AGENT: &str = "[[agents]]\nname = \"b\"\n";

    fn rule(text: &str) -> String {
        match scan(text) {
            Err(ScenarioError::Parse(i)) => i.to_string(),
            other => panic!("scan gave {other:?}"),
        }
    }

    #[test]
    fn valid_documents_pass() {
        assert!(scan(HEAD).is_ok());
        let tricky = format!(
            "{HEAD}deadline = 1.5e+2 # a comment\nradius = -0.0\n[agents.dynamics]\n\
             model = 'linear'\na = [[1, 0], [0, 1]]\nb = [\n  [1, 0], # row\n  [0, 1],\n]\n\
             [[agents.windows]]\nbox = {{ lo = [1, 1], hi = [2, 2] }}\nfrom = 1\nto = 2\n\
             [[\"obstacles\"]]\nname = \"o\"\nball.center = [5, 5]\nball.radius = 1\n"
        );
        assert!(scan(&tricky).is_ok());
        let items = |n: usize| vec!["0"; n].join(", ");
        // Exactly the limit passes the scan (the typed reading refuses it).
        assert!(scan(&format!("{HEAD}deadline = [{}]\n", items(MAX_TOML_ITEMS))).is_ok());
        let long = format!("{HEAD}deadline = [{}]\n", items(MAX_TOML_ITEMS + 1));
        assert!(
            rule(&long).contains("array of more than 10000 items at line 10, column 30013"),
            "{}",
            rule(&long)
        );
        let tables = format!(
            "{HEAD}deadline = [{}]\n",
            vec!["{a = [1, {b = 2}]}"; 10_001].join(",")
        );
        assert!(rule(&tables).contains("more than 10000 items"));
    }

    #[test]
    fn unknown_top_level_keys_have_the_typed_readings_message() {
        for text in [
            format!("junk = [0, 0, 0]\n{HEAD}"),
            HEAD.to_string(),
            format!("junk.a = 1\n{HEAD}"),
            format!("{HEAD}[junk]\nx = 1\n"),
            format!("{HEAD}[[junk]]\nx = 1\n"),
            format!("'junk' = 1\n{HEAD}"),
        ] {
            let scanned = scan(&text).err().map(|e| e.to_string());
            let typed = super::super::toml_read::parse_toml_tree(&text)
                .err()
                .map(|e| e.to_string());
            if text == HEAD {
                assert_eq!(scanned, None);
            } else {
                assert_eq!(scanned, typed, "{text}");
            }
        }
    }

    #[test]
    fn every_piece_has_a_limit_of_tokens_blank_space_and_comments_included() {
        let under = MAX_TOML_PIECE_TOKENS - 1_000;
        // Under the last agent of HEAD, whose table starts at line 6.
        assert!(scan(&format!("{HEAD}{}", "\n".repeat(under))).is_ok());
        let blank = format!("{HEAD}{}", "\n".repeat(MAX_TOML_PIECE_TOKENS));
        let rule_blank = rule(&blank);
        assert!(
            rule_blank.starts_with(
                "TOML table too large to read: the agent whose table starts at line 6, column 1 \
                 has more tokens than the limit of 500000 (blank space and comments count) (at \
                 line "
            ),
            "{rule_blank}"
        );
        // Comments and runs of blank space count a token each.
        let comments = format!(
            "{HEAD}{}",
            "  # note\n".repeat(MAX_TOML_PIECE_TOKENS / 3 + 1)
        );
        assert!(rule(&comments).contains("more tokens than the limit of 500000"));
        // Before the first table: the top-level part's limit.
        let top = format!("{}{HEAD}", "#\n".repeat(MAX_TOML_PIECE_TOKENS / 2 + 1));
        assert!(
            rule(&top).starts_with(
                "TOML scenario too large to read: its top-level part (all but the [[agents]] and \
                 [[obstacles]] tables) has more tokens than the limit of 500000"
            ),
            "{}",
            rule(&top)
        );
        // Punctuation that no value holds counts too (a syntax error the
        // scan does not see).
        let commas = format!("horizon = [{}]\n{HEAD}", ",".repeat(MAX_TOML_PIECE_TOKENS));
        assert!(rule(&commas).contains("its top-level part"));
        // Each dot of a key may open a table (some 1.2 KB of tree): weighed,
        // in statements, inline tables and headers.
        let deep = vec!["b"; 76].join(".");
        for unit in [
            format!("k{{}}.{deep} = 1\n"),
            format!("k{{}} = {{ {deep} = 1 }}\n"),
            format!("[agents.k{{}}.{deep}]\n"),
        ] {
            let lines: String = (0..200)
                .map(|i| unit.replace("{}", &i.to_string()))
                .collect();
            let dotted = format!("{HEAD}{lines}");
            assert!(
                rule(&dotted).contains("has more values than the limit of 100000"),
                "{unit}: {}",
                rule(&dotted)
            );
        }
        // A header that is never closed counts too (it runs to the end).
        let open_header = format!(
            "{HEAD}[agents.windows{}",
            " x".repeat(MAX_TOML_PIECE_TOKENS)
        );
        assert!(
            rule(&open_header).starts_with("TOML table too large to read: the agent"),
            "{}",
            rule(&open_header)
        );
        let open_top = format!(
            "format = 'x'\n[agents{}",
            " x".repeat(MAX_TOML_PIECE_TOKENS)
        );
        assert!(
            rule(&open_top).contains("its top-level part"),
            "{}",
            rule(&open_top)
        );
        // Counted per piece: twelve agents of 100,000 blank lines each pass.
        let agents = format!("{HEAD_AGENT}{}", "\n".repeat(100_000)).repeat(12);
        assert!(scan(&format!("{HEAD}{agents}")).is_ok());
        // A document read whole (an inline list of agents) is one piece.
        let inline = format!(
            "agents = [{{ name = 'a' }}]\n{}",
            "\n".repeat(MAX_TOML_PIECE_TOKENS)
        );
        assert!(
            rule(&inline).starts_with(
                "TOML scenario too large to read as one document: more tokens than the limit \
                 of 500000"
            ),
            "{}",
            rule(&inline)
        );
        let heavy_inline = format!(
            "agents = [{}]\n",
            vec!["{ name = 'a', start = { lo = [1, 1], hi = [2, 2] } }"; 10_000].join(", ")
        );
        assert!(
            rule(&heavy_inline).contains("more values than the limit of 100000"),
            "{}",
            rule(&heavy_inline)
        );
        assert!(rule(&heavy_inline).contains("[[agents]] and [[obstacles]] tables"));
    }

    #[test]
    fn limits_of_agents_obstacles_depth_and_weight() {
        let agent = "[[agents]]\nname = \"b\"\n";
        let many = format!("{HEAD}{}", agent.repeat(super::super::validate::MAX_AGENTS));
        assert_eq!(rule(&many), "agents: 10001 agents exceed the limit 10000");
        let obstacle = "[[obstacles]]\nname = \"o\"\n";
        let many = format!("{HEAD}{}", obstacle.repeat(10_002));
        assert_eq!(
            rule(&many),
            "obstacles: 10002 obstacles exceed the limit 10000"
        );
        let deep = format!("{HEAD}deadline = {}\n", "[".repeat(100_000));
        assert!(rule(&deep).starts_with("TOML syntax error at line 10"));
        assert!(rule(&deep).contains("nested deeper than 128 levels"));
        let dotted = format!("{}.x = 1\n{HEAD}", vec!["agents"; 200].join("."));
        assert!(rule(&dotted).contains("nested deeper than 128 levels"));
        // Under one agent, this is the table limit's (below); spread over
        // agents, the file's.
        let one_table = format!(
            "{HEAD}{}",
            "[agents.dynamics]\nmodel = [0, 0]\n".repeat(100_000)
        );
        assert!(rule(&one_table).contains("TOML table too large to read: the agent"));
        let heavy = format!(
            "{HEAD}{}",
            "[[agents]]\n[agents.dynamics]\nmodel = [0, 0]\n".repeat(100_000)
        );
        assert!(
            rule(&heavy).contains("TOML scenario too large to read"),
            "{}",
            rule(&heavy)
        );
        assert!(rule(&heavy).contains("as JSON"));
        // One agent or obstacle table (with its sub-tables) has its own
        // limit, far above any valid one.
        let junk = |n: usize| format!("junk = [{}]\n", vec!["0"; n].join(","));
        let heavy_agent = format!("{HEAD}{}", junk(9_000).repeat(12));
        assert_eq!(
            rule(&heavy_agent),
            "TOML table too large to read: the agent whose table starts at line 6, column 1 \
             has more values than the limit of 100000 (at line 21, column 1919); no valid \
             agent comes near"
        );
        let windows = "[[agents.windows]]\nfrom = 1\nto = 2\n[agents.windows.box]\n\
                       lo = [1, 1, 1]\nhi = [2, 2, 2]\n"
            .repeat(1000);
        let hull = format!(
            "[[obstacles]]\nname = 'h'\nconvex.points = [{}]\n",
            vec!["[1, 2, 3]"; 1000].join(", ")
        );
        assert!(scan(&format!("{HEAD}{windows}{hull}{HEAD_AGENT}{windows}")).is_ok());
        let obstacle = format!(
            "[[obstacles]]\nname = 'o'\n{}[obstacles.ball]\n",
            junk(9_000).repeat(12)
        );
        assert!(rule(&format!("{HEAD}{obstacle}"))
            .contains("the obstacle whose table starts at line 10"));
        // Counted per table: twelve agents of the same junk pass the scan.
        let agents = format!("{HEAD_AGENT}{}", junk(9_000)).repeat(12);
        assert!(scan(&format!("{HEAD}{agents}")).is_ok());
    }
}
