//! GitHub annotations (`::error file=…,line=…,col=…,title=…::message`) at
//! the real place in the scenario file, for `gate --github`.
//!
//! What a test case is about is an [`Anchor`]; [`locate`] finds its line
//! and column (1-based, in characters) in the scenario's text:
//! - a validation issue's field path (`agents[2].target.hi[1]`): the value
//!   at that path, or, for a field an agent takes from `[defaults]`, the
//!   default's value, else the nearest enclosing value that exists;
//! - a parse error: the line and column its message names;
//! - an agent or obstacle (refuted obligations, falsified agents, side
//!   conditions): the value of its `name`.
//!
//! TOML is read with the `toml` crate's spanned tree, JSON by borrowed
//! members (`&RawValue`, whose text is a slice of the file): both only for
//! a file that loaded (or failed validation) within the reader's limits,
//! and TOML only up to [`MAX_SPANNED_TOML`] bytes — beyond, an agent or
//! obstacle is found by its `name = "…"` line. Nothing found: line 1.

use std::collections::HashMap;

use serde_json::value::RawValue;

use crate::scenario::{line_column, Issue, Scenario, Syntax};

/// Largest TOML text read as a spanned tree for annotations (the tree of a
/// file costs some 50 times its size; scenarios are a few KB).
pub const MAX_SPANNED_TOML: usize = 1024 * 1024;

/// What a test case is about, for the annotation's place.
#[derive(Debug, Clone, PartialEq)]
pub enum Anchor {
    /// The file as a whole.
    File,
    /// An agent, by name.
    Agent(String),
    /// An obstacle, by name.
    Obstacle(String),
    /// A field path of a validation issue (`agents[2].target.hi[1]`).
    Field(String),
    /// A line and column given by a parse error.
    At(usize, usize),
}

impl Anchor {
    /// The anchor of a scenario issue: its field path, else the line and
    /// column its message names, else the file.
    pub fn of_issue(issue: &Issue) -> Anchor {
        if !issue.path.is_empty() {
            return Anchor::Field(issue.path.clone());
        }
        position_in(&issue.rule).map_or(Anchor::File, |(l, c)| Anchor::At(l, c))
    }
}

/// `line L, column C` (or `line L column C`) in a message.
fn position_in(message: &str) -> Option<(usize, usize)> {
    let at = message.find("line ")?;
    let rest = &message[at + 5..];
    let digits = |s: &str| -> Option<(usize, usize)> {
        let n = s.bytes().take_while(u8::is_ascii_digit).count();
        Some((s[..n].parse().ok()?, n))
    };
    let (line, n) = digits(rest)?;
    let rest = rest[n..].trim_start_matches(',').trim_start();
    let rest = rest.strip_prefix("column ")?;
    let (column, _) = digits(rest)?;
    (line > 0 && column > 0).then_some((line, column))
}

/// One step of a field path.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
}

/// `agents[2].target.hi[1]` → `agents`, `2`, `target`, `hi`, `1`.
fn steps(path: &str) -> Vec<Step> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            out.push(Step::Key(key.to_string()));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let Some(end) = r.find(']') else { break };
            match r[..end].parse() {
                Ok(i) => out.push(Step::Index(i)),
                Err(_) => return out,
            }
            rest = &r[end + 1..];
        }
    }
    out
}

/// The byte offset of the value at `path` in a JSON text, and how many
/// steps of the path were found (the deepest value that exists).
fn json_offset(text: &str, path: &[Step]) -> (usize, usize) {
    let base = text.as_ptr() as usize;
    let mut cur: &str = text;
    let mut best = text.len() - text.trim_start().len();
    for (found, step) in path.iter().enumerate() {
        let next: Option<&str> = match step {
            Step::Key(k) => serde_json::from_str::<HashMap<String, &RawValue>>(cur)
                .ok()
                .and_then(|m| m.get(k).map(|v| v.get())),
            Step::Index(i) => serde_json::from_str::<Vec<&RawValue>>(cur)
                .ok()
                .and_then(|a| a.get(*i).map(|v| v.get())),
        };
        match next {
            Some(v) => {
                cur = v;
                best = v.as_ptr() as usize - base;
            }
            None => return (best, found),
        }
    }
    (best, path.len())
}

/// The byte offset of the value at `path` in a spanned TOML tree, and how
/// many steps were found.
fn toml_offset(doc: &toml::de::DeTable, path: &[Step]) -> (usize, usize) {
    let mut best = 0;
    let mut cur: Option<&toml::Spanned<toml::de::DeValue>> = None;
    for (found, step) in path.iter().enumerate() {
        let next = match (cur, step) {
            (None, Step::Key(k)) => doc.get(k.as_str()),
            (None, Step::Index(_)) => None,
            (Some(v), Step::Key(k)) => v.get_ref().get(k.as_str()),
            (Some(v), Step::Index(i)) => v.get_ref().get(*i),
        };
        match next {
            Some(v) => {
                best = v.span().start;
                cur = Some(v);
            }
            None => return (best, found),
        }
    }
    (best, path.len())
}

/// The place of a path: the deepest value found; for an agent's field that
/// the agent's own table lacks, the `defaults` field if that is there.
fn offset(text: &str, syntax: Syntax, path: &[Step]) -> Option<usize> {
    let find = |p: &[Step]| -> Option<(usize, usize)> {
        match syntax {
            Syntax::Json => Some(json_offset(text, p)),
            Syntax::Toml if text.len() <= MAX_SPANNED_TOML => toml::de::DeTable::parse(text)
                .ok()
                .map(|doc| toml_offset(doc.get_ref(), p)),
            Syntax::Toml => None,
        }
    };
    let (at, found) = find(path)?;
    let is_agent_field =
        matches!(path, [Step::Key(a), Step::Index(_), Step::Key(_), ..] if a == "agents");
    if is_agent_field && found == 2 {
        let mut defaults = vec![Step::Key("defaults".into())];
        defaults.extend_from_slice(&path[2..]);
        if let Some((d, n)) = find(&defaults) {
            if n >= 2 {
                return Some(d);
            }
        }
    }
    Some(at)
}

/// The 1-based line of the `name = "…"` (TOML) or `"name": "…"` (JSON)
/// line naming `name`, preferring one inside the `section`
/// (`agents` / `obstacles`); the text search for files too large for a
/// tree.
fn name_line(text: &str, section: &str, name: &str) -> Option<usize> {
    let quoted = serde_json::to_string(name).ok()?;
    let names_it = |line: &str| {
        let l = line.trim_start().trim_start_matches('{').trim_start();
        let rest = l
            .strip_prefix("name")
            .or_else(|| l.strip_prefix("\"name\""))
            .map(str::trim_start);
        match rest.and_then(|r| r.strip_prefix('=').or_else(|| r.strip_prefix(':'))) {
            Some(r) => r.trim_start().starts_with(&quoted),
            None => false,
        }
    };
    let mut current = "";
    let mut fallback = None;
    for (i, line) in text.lines().enumerate() {
        for s in ["agents", "obstacles"] {
            if line.contains(&format!("[[{s}]]")) || line.contains(&format!("\"{s}\"")) {
                current = s;
            }
        }
        if names_it(line) {
            if current == section {
                return Some(i + 1);
            }
            fallback.get_or_insert(i + 1);
        }
    }
    fallback
}

/// The line and column of `anchor` in the scenario `text` (see the module
/// documentation); `scenario`, when it loaded, gives agents' and
/// obstacles' indices.
pub fn locate(
    text: &str,
    syntax: Syntax,
    scenario: Option<&Scenario>,
    anchor: &Anchor,
) -> (usize, usize) {
    let by_path = |path: &str| -> Option<(usize, usize)> {
        let steps = steps(path);
        if steps.is_empty() {
            return None;
        }
        offset(text, syntax, &steps).map(|at| line_column(text, at))
    };
    let named = |section: &str, name: &str, index: Option<usize>| -> Option<(usize, usize)> {
        index
            .and_then(|i| by_path(&format!("{section}[{i}].name")))
            .or_else(|| name_line(text, section, name).map(|l| (l, 1)))
    };
    let found = match anchor {
        Anchor::File => None,
        Anchor::At(l, c) => Some((*l, *c)),
        Anchor::Field(path) => by_path(path),
        Anchor::Agent(name) => named(
            "agents",
            name,
            scenario.and_then(|s| s.agents.iter().position(|a| &a.name == name)),
        ),
        Anchor::Obstacle(name) => named(
            "obstacles",
            name,
            scenario.and_then(|s| s.obstacles.iter().position(|o| &o.name == name)),
        ),
    };
    found.unwrap_or((1, 1))
}

/// A GitHub workflow command (`::error file=…,line=…,col=…,title=…::message`),
/// with the escapes GitHub defines for data and properties.
pub fn annotation(
    level: &str,
    file: &str,
    (line, column): (usize, usize),
    title: &str,
    message: &str,
) -> String {
    let data = |s: &str| {
        s.replace('%', "%25")
            .replace('\r', "%0D")
            .replace('\n', "%0A")
    };
    let prop = |s: &str| data(s).replace(':', "%3A").replace(',', "%2C");
    // Control and bidirectional characters escaped by the one sanitizer
    // (line feeds kept: GitHub's `%0A` shows them).
    let clean = |s: &str| crate::term::sanitize_lines(s).into_owned();
    format!(
        "::{level} file={},line={line},col={column},title={}::{}",
        prop(&clean(file)),
        prop(&clean(title)),
        data(&clean(message))
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            steps("agents[2].target.hi[1]"),
            vec![
                Step::Key("agents".into()),
                Step::Index(2),
                Step::Key("target".into()),
                Step::Key("hi".into()),
                Step::Index(1)
            ]
        );
        assert_eq!(steps("dimension"), vec![Step::Key("dimension".into())]);
    }

    #[test]
    fn parse_errors_give_their_line_and_column() {
        assert_eq!(
            position_in("TOML syntax error at line 4, column 7: expected `=`"),
            Some((4, 7))
        );
        assert_eq!(
            position_in("JSON error: expected value at line 3 column 12"),
            Some((3, 12))
        );
        assert_eq!(position_in("no place"), None);
    }

    #[test]
    fn fields_are_found_in_toml_and_json() {
        let toml = "name = \"s\"\n[defaults]\ndeadline = 10.0\n[[agents]]\nname = \"a\"\n\
                    target = { lo = [1.0, 2.0], hi = [3.0, 4.0] }\n";
        let t = |p: &str| locate(toml, Syntax::Toml, None, &Anchor::Field(p.into()));
        assert_eq!(t("agents[0].target.hi[1]"), (6, 40));
        assert_eq!(t("agents[0].target"), (6, 10));
        // A field the agent takes from [defaults]: the default's value.
        assert_eq!(t("agents[0].deadline"), (3, 12));
        // Deeper than the file goes: the nearest value that exists.
        assert_eq!(t("agents[0].start.lo[0]"), (4, 1));
        let json = "{\n  \"agents\": [\n    {\"name\": \"a\",\n     \"target\": {\"lo\": [1, 2], \"hi\": [3, 4]}}\n  ]\n}";
        let j = |p: &str| locate(json, Syntax::Json, None, &Anchor::Field(p.into()));
        assert_eq!(j("agents[0].target.hi[1]"), (4, 41));
        assert_eq!(j("agents[0].name"), (3, 14));
        assert_eq!(j("nothing"), (1, 1));
    }

    #[test]
    fn annotations_escape_properties_and_data() {
        assert_eq!(
            annotation("error", "a,b:c.toml", (3, 5), "t", "50%\nnext"),
            "::error file=a%2Cb%3Ac.toml,line=3,col=5,title=t::50%25%0Anext"
        );
    }

    #[test]
    fn agents_and_obstacles_by_name_line() {
        let toml = "name = \"s\"\n[[obstacles]]\nname = \"west\"\n[[agents]]\nname = \"west\"\n";
        assert_eq!(name_line(toml, "agents", "west"), Some(5));
        assert_eq!(name_line(toml, "obstacles", "west"), Some(3));
        assert_eq!(name_line(toml, "agents", "nobody"), None);
    }
}
