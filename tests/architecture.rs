//! The layers of `docs/architecture.md`, enforced.
//!
//! Reads every `src/**/*.rs` (except the binary's `main.rs`, which only calls
//! `cli`), follows every `crate::…` path — grouped imports
//! `use crate::{a, b::c}` included — and every `super::` chain that leaves a
//! top-level module, builds the graph of top-level modules (`src/X.rs` or
//! `src/X/`) and fails on
//! (a) any cycle,
//! (b) a trusted module importing an untrusted one,
//! (c) a module importing one its layer may not (only strictly lower layers),
//! with the layer table read from `docs/architecture.md` itself, so the page
//! and the test cannot disagree. Comments (doc links included) and string
//! literals are not imports. It also prints the line count of the trusted set.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Trust {
    /// The kernel and what it reads: never imports an untrusted module.
    Trusted,
    /// The validated input model (shapes, scenario): data the trusted path
    /// reads; it may be imported by trusted modules.
    Input,
    /// Producers, presentation, orchestration.
    Untrusted,
}

#[derive(Debug, Clone)]
struct Row {
    layer: u32,
    trust: Trust,
}

type Table = BTreeMap<String, Row>;
/// `from → to → the file and path that make the edge`.
type Graph = BTreeMap<String, BTreeMap<String, String>>;

/// The table between `<!-- layers:begin -->` and `<!-- layers:end -->`:
/// rows `| layer | `module` | trust | role |`.
fn parse_table(doc: &str) -> Table {
    let begin = doc
        .find("<!-- layers:begin -->")
        .expect("layers:begin marker");
    let end = doc.find("<!-- layers:end -->").expect("layers:end marker");
    let mut t = Table::new();
    for line in doc[begin..end].lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 5 {
            continue;
        }
        let Ok(layer) = cells[1].parse::<u32>() else {
            continue;
        };
        let trust = match cells[3] {
            "trusted" => Trust::Trusted,
            "input" => Trust::Input,
            "untrusted" => Trust::Untrusted,
            other => panic!("unknown trust {other:?} in {line}"),
        };
        for m in cells[2].split(',') {
            let m = m.trim().trim_matches('`').to_string();
            assert!(
                t.insert(m.clone(), Row { layer, trust }).is_none(),
                "{m} listed twice"
            );
        }
    }
    assert!(!t.is_empty(), "empty layer table");
    t
}

/// The source with comments, string and char literals blanked out.
fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if c[i] == 'r'
            && (c.get(i + 1) == Some(&'"') || c.get(i + 1) == Some(&'#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= c.len() {
                    break;
                }
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            i = j;
            out.push_str("\"\"");
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c[i] == '\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a).
            if c.get(i + 1) == Some(&'\\') {
                let mut j = i + 2;
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
                out.push_str("' '");
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                out.push_str("' '");
            } else {
                out.push('\'');
                i += 1;
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    Colons,
    Open,
    Close,
    Comma,
    Other,
}

fn tokens(code: &str) -> Vec<Tok> {
    let c: Vec<char> = code.chars().collect();
    let mut t = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_alphabetic() || ch == '_' {
            let s = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            t.push(Tok::Ident(c[s..i].iter().collect()));
            continue;
        }
        if ch == ':' && c.get(i + 1) == Some(&':') {
            t.push(Tok::Colons);
            i += 2;
            continue;
        }
        match ch {
            '{' => t.push(Tok::Open),
            '}' => t.push(Tok::Close),
            ',' => t.push(Tok::Comma),
            c if c.is_whitespace() => {}
            _ => t.push(Tok::Other),
        }
        i += 1;
    }
    t
}

/// The first segments of the paths of a group `{a, b::c, self, d::{e}}`
/// starting just after its `{`; returns them and the index after `}`.
fn group_heads(t: &[Tok], mut i: usize) -> (Vec<String>, usize) {
    let mut heads = Vec::new();
    let mut expect_head = true;
    let mut depth = 0;
    while i < t.len() {
        match &t[i] {
            Tok::Open => depth += 1,
            Tok::Close if depth == 0 => return (heads, i + 1),
            Tok::Close => depth -= 1,
            Tok::Comma if depth == 0 => expect_head = true,
            Tok::Ident(s) if expect_head && depth == 0 => {
                heads.push(s.clone());
                expect_head = false;
            }
            _ => {}
        }
        i += 1;
    }
    (heads, i)
}

/// The module path of a file below `src/`: `check/claims.rs` → `[check,
/// claims]`, `check/mod.rs` → `[check]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// Top-level module names that `source` (at module path `path`) reaches.
/// `roots` maps names re-exported at the crate root (`pub use a::B;` in
/// `lib.rs`) to their module.
fn references(
    path: &[String],
    source: &str,
    modules: &BTreeSet<String>,
    roots: &BTreeMap<String, String>,
) -> Vec<(String, String)> {
    let t = tokens(&code_only(source));
    let mut found = Vec::new();
    // Inline `mod name { … }` blocks, with the brace depth they opened at.
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let resolve = |head: &str, found: &mut Vec<(String, String)>, how: String| {
        if modules.contains(head) {
            found.push((head.to_string(), how));
        } else if let Some(m) = roots.get(head) {
            found.push((m.clone(), how));
        }
    };
    let mut i = 0;
    while i < t.len() {
        match &t[i] {
            Tok::Open => depth += 1,
            Tok::Close => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            Tok::Ident(k) if k == "mod" => {
                if let (Some(Tok::Ident(name)), Some(Tok::Open)) = (t.get(i + 1), t.get(i + 2)) {
                    inline.push((name.clone(), depth));
                    depth += 1;
                    i += 3;
                    continue;
                }
            }
            Tok::Ident(k) if k == "crate" && t.get(i + 1) == Some(&Tok::Colons) => {
                let preceded_by_colons = i > 0 && t[i - 1] == Tok::Colons;
                if !preceded_by_colons {
                    match t.get(i + 2) {
                        Some(Tok::Ident(h)) => resolve(h, &mut found, format!("crate::{h}")),
                        Some(Tok::Open) => {
                            let (heads, _) = group_heads(&t, i + 3);
                            for h in heads {
                                resolve(&h, &mut found, format!("crate::{{{h}, …}}"));
                            }
                        }
                        _ => {}
                    }
                }
            }
            Tok::Ident(k) if k == "super" && !(i > 0 && t[i - 1] == Tok::Colons) => {
                let mut here: Vec<String> = path.to_vec();
                here.extend(inline.iter().map(|(n, _)| n.clone()));
                let mut j = i;
                let mut ups = 0;
                while matches!(&t.get(j), Some(Tok::Ident(s)) if s == "super")
                    && t.get(j + 1) == Some(&Tok::Colons)
                {
                    ups += 1;
                    j += 2;
                }
                if ups > 0 && ups <= here.len() {
                    here.truncate(here.len() - ups);
                    if here.is_empty() {
                        let how = "super::".repeat(ups);
                        match t.get(j) {
                            Some(Tok::Ident(h)) => resolve(h, &mut found, format!("{how}{h}")),
                            Some(Tok::Open) => {
                                for h in group_heads(&t, j + 1).0 {
                                    resolve(&h, &mut found, format!("{how}{{{h}, …}}"));
                                }
                            }
                            _ => {}
                        }
                    }
                }
                i = j.max(i + 1);
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// Builds the graph of top-level modules from `(path below src, source)`.
fn graph(
    files: &[(PathBuf, String)],
    modules: &BTreeSet<String>,
    roots: &BTreeMap<String, String>,
) -> Graph {
    let mut g = Graph::new();
    for (rel, src) in files {
        let path = module_path(rel);
        let Some(top) = path.first() else { continue };
        for (to, how) in references(&path, src, modules, roots) {
            if &to != top {
                g.entry(top.clone())
                    .or_default()
                    .entry(to)
                    .or_insert_with(|| format!("{} ({how})", rel.display()));
            }
        }
    }
    g
}

/// One cycle of the graph if there is one, as a list of modules.
fn find_cycle(g: &Graph) -> Option<Vec<String>> {
    fn dfs(
        n: &str,
        g: &Graph,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in g.get(n).into_iter().flat_map(|e| e.keys()) {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).expect("on the stack");
                    let mut c = stack[at..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = dfs(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = dfs(n, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// Every violation of the rules, one line each.
fn violations(g: &Graph, table: &Table) -> Vec<String> {
    let mut v = Vec::new();
    if let Some(c) = find_cycle(g) {
        v.push(format!("import cycle: {}", c.join(" -> ")));
    }
    for (from, edges) in g {
        let Some(f) = table.get(from) else {
            v.push(format!("module {from} is not in the layer table"));
            continue;
        };
        for (to, why) in edges {
            let Some(t) = table.get(to) else {
                v.push(format!("module {to} is not in the layer table"));
                continue;
            };
            if f.trust == Trust::Trusted && t.trust == Trust::Untrusted {
                v.push(format!("trusted {from} imports untrusted {to}: {why}"));
            }
            if t.layer >= f.layer {
                v.push(format!(
                    "{from} (layer {}) imports {to} (layer {}), not below it: {why}",
                    f.layer, t.layer
                ));
            }
        }
    }
    v
}

fn rust_files(dir: &Path, base: &Path, out: &mut Vec<(PathBuf, String)>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src reads")
        .flatten()
        .collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, base, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p.strip_prefix(base).expect("below src").to_path_buf();
            out.push((rel, std::fs::read_to_string(&p).expect("source reads")));
        }
    }
}

/// Modules declared in `lib.rs` and the names it re-exports at the root.
fn crate_root(lib: &str) -> (BTreeSet<String>, BTreeMap<String, String>) {
    let t = tokens(&code_only(lib));
    let mut modules = BTreeSet::new();
    let mut roots = BTreeMap::new();
    for (i, tok) in t.iter().enumerate() {
        if let (Tok::Ident(k), Some(Tok::Ident(name))) = (tok, t.get(i + 1)) {
            if k == "mod" {
                modules.insert(name.clone());
            }
            if k == "use" {
                if let Some(Tok::Colons) = t.get(i + 2) {
                    match t.get(i + 3) {
                        Some(Tok::Ident(item)) => {
                            roots.insert(item.clone(), name.clone());
                        }
                        Some(Tok::Open) => {
                            for h in group_heads(&t, i + 4).0 {
                                roots.insert(h, name.clone());
                            }
                        }
                        _ => {}
                    }
                }
            }
        }
    }
    modules.remove("tubecert");
    (modules, roots)
}

fn real_graph() -> (Graph, Vec<(PathBuf, String)>) {
    let src = Path::new(ROOT).join("src");
    let mut files = Vec::new();
    rust_files(&src, &src, &mut files);
    files.retain(|(p, _)| p != Path::new("main.rs"));
    let lib = std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs");
    let (modules, roots) = crate_root(&lib);
    (graph(&files, &modules, &roots), files)
}

fn real_table() -> Table {
    parse_table(
        &std::fs::read_to_string(Path::new(ROOT).join("docs/architecture.md"))
            .expect("docs/architecture.md"),
    )
}

#[test]
fn the_module_graph_keeps_the_documented_layers() {
    let (g, files) = real_graph();
    let table = real_table();
    for (from, edges) in &g {
        let to: Vec<&str> = edges.keys().map(String::as_str).collect();
        println!("{from} -> {}", to.join(", "));
    }
    // Every top-level module is in the table, and the table names no module
    // that does not exist.
    let src = Path::new(ROOT).join("src");
    let (modules, _) = crate_root(&std::fs::read_to_string(src.join("lib.rs")).unwrap());
    for m in &modules {
        assert!(
            table.contains_key(m),
            "module {m} is missing from docs/architecture.md"
        );
    }
    for m in table.keys() {
        assert!(
            modules.contains(m),
            "docs/architecture.md lists {m}, which lib.rs does not declare"
        );
    }
    // The library must not name itself (`tubecert::…`) outside the binary:
    // such paths would bypass this analysis.
    for (rel, s) in &files {
        let t = tokens(&code_only(s));
        let selfref = t
            .windows(2)
            .any(|w| w[0] == Tok::Ident("tubecert".into()) && w[1] == Tok::Colons);
        assert!(
            !selfref,
            "{} uses a tubecert:: path inside the library",
            rel.display()
        );
    }
    let v = violations(&g, &table);
    assert!(v.is_empty(), "architecture violations:\n{}", v.join("\n"));

    // The trusted set and its size.
    let mut total = 0;
    for (m, row) in &table {
        if row.trust != Trust::Trusted {
            continue;
        }
        let lines: usize = files
            .iter()
            .filter(|(p, _)| module_path(p).first() == Some(m))
            .map(|(_, s)| s.lines().count())
            .sum();
        println!("trusted {m}: {lines} lines");
        total += lines;
    }
    println!("trusted set: {total} lines (with their unit tests)");
    assert!(total > 0);
}

fn synthetic(files: &[(&str, &str)]) -> Graph {
    let files: Vec<(PathBuf, String)> = files
        .iter()
        .map(|(p, s)| (PathBuf::from(p), s.to_string()))
        .collect();
    let modules: BTreeSet<String> = ["a", "b", "c", "d"].iter().map(|s| s.to_string()).collect();
    let roots = BTreeMap::from([("Thing".to_string(), "d".to_string())]);
    graph(&files, &modules, &roots)
}

fn synthetic_table() -> Table {
    parse_table(
        "<!-- layers:begin -->\n| layer | module | trust | role |\n|---|---|---|---|\n\
         | 0 | `a` | trusted | x |\n| 1 | `b`, `c` | input | x |\n| 2 | `d` | untrusted | x |\n\
         <!-- layers:end -->",
    )
}

#[test]
fn a_cycle_through_grouped_imports_and_super_chains_is_detected() {
    let g = synthetic(&[
        ("a.rs", "use crate::{self as x, b::Y};\n"),
        // `super::super` from b/inner.rs leaves `b` and names `c`.
        ("b/inner.rs", "fn f() { super::super::c::go(); }\n"),
        ("b/mod.rs", "mod inner;\nmod t { use super::*; }\n"),
        ("c.rs", "pub use crate::{d::{Z, W}};\n"),
        ("d.rs", "// crate::b in a comment is no import\nconst S: &str = \"crate::b\";\nuse crate::a::Q;\n"),
    ]);
    assert_eq!(g["a"].keys().collect::<Vec<_>>(), ["b"]);
    assert_eq!(g["b"].keys().collect::<Vec<_>>(), ["c"]);
    assert_eq!(g["c"].keys().collect::<Vec<_>>(), ["d"]);
    assert_eq!(
        g["d"].keys().collect::<Vec<_>>(),
        ["a"],
        "comments and strings are not imports"
    );
    let c = find_cycle(&g).expect("a -> b -> c -> d -> a is a cycle");
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 5);
    let v = violations(&g, &synthetic_table());
    assert!(v.iter().any(|s| s.starts_with("import cycle")), "{v:?}");
    assert!(
        v.iter().any(|s| s.starts_with("a (layer 0) imports b")),
        "{v:?}"
    );
}

#[test]
fn a_trusted_module_importing_an_untrusted_one_is_detected() {
    // `super::` inside an inline module of a top-level file, and a name
    // re-exported at the crate root, both count.
    let g = synthetic(&[
        (
            "a.rs",
            "mod tests { use super::super::d::Thing; }\nfn f() -> crate::Thing { todo!() }\n",
        ),
        ("b.rs", "use super::c::X;\n"),
    ]);
    assert_eq!(g["a"].keys().collect::<Vec<_>>(), ["d"]);
    assert!(find_cycle(&g).is_none());
    let v = violations(&g, &synthetic_table());
    assert!(
        v.iter()
            .any(|s| s.starts_with("trusted a imports untrusted d")),
        "{v:?}"
    );
    // b -> c: same layer, not below.
    assert!(
        v.iter()
            .any(|s| s.starts_with("b (layer 1) imports c (layer 1)")),
        "{v:?}"
    );
}

#[test]
fn a_clean_stack_passes() {
    let g = synthetic(&[
        ("d.rs", "use crate::{a, b::X, c::{Y}};\n"),
        (
            "c.rs",
            "use crate::a::Z; fn f(c: char) -> bool { c == '\"' || c == '{' }\n",
        ),
        ("b.rs", "let r = r#\"crate::d\"#;\nuse crate::a::W;\n"),
    ]);
    assert_eq!(g["d"].len(), 3);
    assert!(violations(&g, &synthetic_table()).is_empty());
}
