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
//! literals are not imports.
//!
//! File by file ([`files`], whose documentation says exactly how a path names
//! a file and what counts as reaching one), it also counts the **trusted
//! core** — the code lines of every file that `cert/verify.rs`, the witness
//! checker it is run with (`cert/obligations.rs`) and `check/mod.rs` reach —
//! prints it, fails above [`TRUSTED_BUDGET`] or when the table in `src/lib.rs`
//! disagrees, checks that no `impl` outside the core can change what the core
//! does, and fails on circles between the files of a module (except those in
//! [`ALLOWED_CIRCLES`], each with its owner).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

#[path = "architecture/files.rs"]
mod files;
#[path = "architecture/source.rs"]
mod source;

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

use source::{code_only, tokens, Nesting, Step, Tok};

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
    // Inline `mod name { … }` blocks.
    let mut nest = Nesting::default();
    let resolve = |head: &str, found: &mut Vec<(String, String)>, how: String| {
        if modules.contains(head) {
            found.push((head.to_string(), how));
        } else if let Some(m) = roots.get(head) {
            found.push((m.clone(), how));
        }
    };
    let mut i = 0;
    while i < t.len() {
        match nest.step(&t, i) {
            Step::Brace => {
                i += 1;
                continue;
            }
            Step::Module => {
                i += 3;
                continue;
            }
            Step::Other => {}
        }
        match &t[i] {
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
                here.extend(nest.inline());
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
    files: &[(String, String)],
    modules: &BTreeSet<String>,
    roots: &BTreeMap<String, String>,
) -> Graph {
    let mut g = Graph::new();
    for (rel, src) in files {
        let path = files::module_of(rel);
        let Some(top) = path.first() else { continue };
        for (to, how) in references(&path, src, modules, roots) {
            if &to != top {
                g.entry(top.clone())
                    .or_default()
                    .entry(to)
                    .or_insert_with(|| format!("{rel} ({how})"));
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

fn real_graph() -> (Graph, Vec<(String, String)>) {
    let src = Path::new(ROOT).join("src");
    let files = files::sources(&src);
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
        assert!(!selfref, "{rel} uses a tubecert:: path inside the library");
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
            .filter(|(p, _)| files::module_of(p).first() == Some(m))
            .map(|(_, s)| s.lines().count())
            .sum();
        println!("trusted {m}: {lines} lines");
        total += lines;
    }
    println!("trusted set: {total} lines (with their unit tests)");
    assert!(total > 0);
}

fn synthetic(files: &[(&str, &str)]) -> Graph {
    let files: Vec<(String, String)> = files
        .iter()
        .map(|(p, s)| (p.to_string(), s.to_string()))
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

// ---------------------------------------------------------------------------
// The trusted core, file by file.

/// Where the trusted core starts: the certificate verifier, the witness
/// checker `tubecert verify` runs it with (a trait object the CLI passes in,
/// so no path of `verify.rs` names it), and the checker.
const TRUSTED_ROOTS: &[&str] = &["cert/verify.rs", "cert/obligations.rs", "check/mod.rs"];

/// The most code lines the trusted core may have (issue 23; lowered as the
/// core shrinks, the target is 6,000). It holds the 320 trusted lines of
/// issue 24 items 1-2 (the whole check's budget and the lazy bulk sweep),
/// paid for by the convex-obstacle advice and the placement rules leaving
/// the core; then the search became a proposal the kernel re-verifies (the
/// prover files of `check`), the producer's side of `cert` left it, and
/// `verify` reads the embedded scenario in normal form (the raw mirror, the
/// defaults merge and the controller-only rules left it); then the checks of
/// what a certificate records beside its proof (campaign, negotiation log,
/// side conditions) became the checker's evidence hook (`cert/evidence.rs`),
/// the side conditions and `check`'s report left with them, and the
/// producers' code left the trusted files (the JSON tree sink, the monomial
/// conversion of `import`, the plain-`f64` tube readings, `to_json_value`).
/// Session 15 raised it by 34 lines: the canonical writer reuses the buffers
/// of closed small objects and scans small objects' keys for duplicates
/// instead of hashing them (`verify` of a 1 GB forged certificate of tiny
/// objects: 43 → 25 user-s).
/// Session 18 raised it by 8 lines for `check`'s speed at 10,000 agents
/// (issue 26 item 3): the sweep's bisection in stack arrays sized to the
/// degree (`check/bulk.rs`, +5), `restrict` sharing its levels at `b`
/// (`poly`, +3); the same bits (docs/performance.md, *Session 18*).
const TRUSTED_BUDGET: usize = 5_883;

/// Circles between the files of a module that their owners have yet to
/// break. Each entry is the circle's files, sorted; the test fails on any
/// other circle, and on an entry that is no longer a circle (remove it).
const ALLOWED_CIRCLES: &[&[&str]] = &[
    // None left: scenario (model, raw, validate) and synth (mission,
    // spacetime) were split without them.
];

fn real_crate() -> files::Crate {
    files::Crate::read(&Path::new(ROOT).join("src"))
}

/// The reach with, for each file, the file and path that first reached it.
fn reach_with_reasons(krate: &files::Crate, roots: &[&str]) -> BTreeMap<String, String> {
    let mut why: BTreeMap<String, String> = BTreeMap::new();
    let mut todo: std::collections::VecDeque<String> =
        roots.iter().map(|r| r.to_string()).collect();
    for r in roots {
        why.insert(r.to_string(), "root".into());
    }
    while let Some(rel) = todo.pop_front() {
        for (target, path) in krate.references(&rel) {
            if !why.contains_key(&target) {
                why.insert(target.clone(), format!("{rel}: {path}"));
                todo.push_back(target);
            }
        }
    }
    why
}

/// The table of `src/lib.rs` for these figures.
fn trusted_table(krate: &files::Crate, reach: &BTreeSet<String>) -> String {
    let mut t = String::from("| module | files | code lines |\n|---|---|---|\n");
    let (mut files, mut lines) = (0, 0);
    for (m, (f, l)) in files::per_module(krate, reach) {
        t.push_str(&format!("| `{m}` | {f} | {} |\n", thousands(l)));
        files += f;
        lines += l;
    }
    t.push_str(&format!(
        "| **total** | **{files}** | **{}** |\n",
        thousands(lines)
    ));
    t
}

fn thousands(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

/// The table between the `trusted-core` markers of `src/lib.rs`, without
/// the `//! ` of its lines.
fn lib_table(lib: &str) -> Option<String> {
    let begin = lib.find("<!-- trusted-core:begin -->")?;
    let end = lib.find("<!-- trusted-core:end -->")?;
    let block = &lib[begin..end];
    let rows: Vec<&str> = block
        .lines()
        .skip(1)
        .map(|l| l.trim_start_matches("//!").trim())
        .filter(|l| l.starts_with('|'))
        .collect();
    Some(rows.join("\n") + "\n")
}

#[test]
fn the_trusted_core_is_counted_and_within_its_budget() {
    let krate = real_crate();
    let why = reach_with_reasons(&krate, TRUSTED_ROOTS);
    let reach: BTreeSet<String> = why.keys().cloned().collect();
    let mut total = 0;
    println!("trusted core (code lines, and what reaches the file):");
    for rel in &reach {
        let lines = krate.files[rel].lines;
        total += lines;
        println!("{lines:6}  {rel}  <- {}", why[rel]);
    }
    println!("trusted core: {total} code lines in {} files", reach.len());
    let table = trusted_table(&krate, &reach);
    let lib = std::fs::read_to_string(Path::new(ROOT).join("src/lib.rs")).expect("lib.rs");
    let recorded = lib_table(&lib).expect("src/lib.rs has the trusted-core markers");
    assert_eq!(
        recorded, table,
        "src/lib.rs does not show the trusted core as it is; the rows between its \
         trusted-core markers should read (each line prefixed by `//! `):\n{table}"
    );
    // the prose, wrapped as it may be
    let prose: Vec<&str> = lib
        .lines()
        .map(|l| l.trim_start_matches("//!").trim())
        .collect();
    let budget = format!("budget of {} code lines", thousands(TRUSTED_BUDGET));
    assert!(
        prose.join(" ").contains(&budget),
        "src/lib.rs should state the budget as {budget:?}"
    );
    assert!(
        total <= TRUSTED_BUDGET,
        "the trusted core has {total} code lines, above its budget of {TRUSTED_BUDGET}"
    );
}

#[test]
fn impls_of_trusted_types_live_in_the_trusted_core() {
    let krate = real_crate();
    let reach = krate.reach(TRUSTED_ROOTS);
    let v = files::impl_violations(&krate, &reach);
    assert!(
        v.is_empty(),
        "impls outside the trusted core:\n{}",
        v.join("\n")
    );
    for (rel, f) in &krate.files {
        assert_eq!(
            f.facts.path_attributes, 0,
            "{rel}: a #[path] attribute moves a module where this test does not look"
        );
    }
}

#[test]
fn no_circles_between_the_files_of_a_module() {
    let circles = real_crate().circles();
    for c in &circles {
        println!("circle: {}", c.join(" <-> "));
    }
    let allowed: Vec<Vec<String>> = ALLOWED_CIRCLES
        .iter()
        .map(|c| c.iter().map(|s| s.to_string()).collect())
        .collect();
    let new: Vec<&Vec<String>> = circles.iter().filter(|c| !allowed.contains(c)).collect();
    assert!(
        new.is_empty(),
        "circles between the files of a module: {new:?}"
    );
    let stale: Vec<&Vec<String>> = allowed.iter().filter(|c| !circles.contains(c)).collect();
    assert!(
        stale.is_empty(),
        "ALLOWED_CIRCLES lists circles that are gone (remove them): {stale:?}"
    );
}

fn synthetic_crate(files: &[(&str, &str)]) -> files::Crate {
    let sources: Vec<(String, String)> = files
        .iter()
        .map(|(p, s)| (p.to_string(), s.to_string()))
        .collect();
    files::Crate::new(&sources)
}

fn names(set: &BTreeSet<String>) -> Vec<&str> {
    set.iter().map(String::as_str).collect()
}

#[test]
fn a_path_names_the_file_that_defines_the_item() {
    let k = synthetic_crate(&[
        ("lib.rs", "pub mod a;\npub mod b;\npub use a::Top;\n"),
        (
            "a/mod.rs",
            "mod inner;\nmod types;\npub use inner::Deep;\npub use types::*;\npub struct Top;\npub fn here() {}\n",
        ),
        ("a/inner.rs", "pub struct Deep;\n"),
        ("a/types.rs", "pub struct Globbed;\n"),
        ("b.rs", "pub mod nested { pub fn f() {} }\n"),
    ]);
    let r = |p: &str| k.resolve(&p.split("::").map(str::to_string).collect::<Vec<_>>());
    assert_eq!(names(&r("a::Deep")), ["a/inner.rs"], "through a re-export");
    assert_eq!(names(&r("a::Globbed")), ["a/types.rs"], "through a glob");
    assert_eq!(names(&r("a::here")), ["a/mod.rs"], "defined there");
    assert_eq!(names(&r("a::inner::Deep")), ["a/inner.rs"]);
    assert_eq!(names(&r("Top")), ["a/mod.rs"], "a crate-root re-export");
    assert_eq!(names(&r("b::nested::f")), ["b.rs"], "an inline module");
    assert_eq!(
        names(&r("a::Unknown")),
        ["a/mod.rs"],
        "otherwise the module"
    );
}

#[test]
fn what_a_file_reaches() {
    let k = synthetic_crate(&[
        ("lib.rs", "pub mod a;\npub mod b;\npub mod c;\npub mod d;\n"),
        (
            // `mod` declarations and an unused re-export reach nothing;
            // a re-export used in the file does.
            "a/mod.rs",
            "pub mod x;\npub mod y;\npub use y::Y;\npub use x::X;\nfn f(_: X) {}\n",
        ),
        ("a/x.rs", "pub struct X;\n"),
        ("a/y.rs", "pub struct Y;\n"),
        (
            // `use … {self}` makes the module's name a path head; strings,
            // comments and tests are not uses.
            "b.rs",
            "use crate::c::{self};\nfn f() { c::go(); let _ = \"crate::d::S\"; }\n\
             // crate::d::S\n#[cfg(test)]\nmod tests { use crate::d::S; }\n",
        ),
        ("c.rs", "pub fn go() { super::a::Y; }\n"),
        ("d.rs", "pub struct S;\n"),
    ]);
    assert_eq!(
        k.references("a/mod.rs").into_keys().collect::<Vec<_>>(),
        ["a/x.rs"]
    );
    assert_eq!(
        k.references("b.rs").into_keys().collect::<Vec<_>>(),
        ["c.rs"]
    );
    assert_eq!(
        k.references("c.rs").into_keys().collect::<Vec<_>>(),
        ["a/y.rs"],
        "super:: through a re-export names the defining file"
    );
    assert_eq!(names(&k.reach(&["b.rs"])), ["a/y.rs", "b.rs", "c.rs"]);
}

#[test]
fn code_lines_leave_out_blank_lines_comments_and_tests() {
    let src = "//! doc\n\n/// item doc\nfn f() {\n    /* a\n       block */\n    let s = \"two\n    lines\";\n}\n\
               #[cfg(test)]\nmod tests {\n    #[test]\n    fn t() {}\n}\n";
    // `fn f() {`, `let s = "two`, `lines";`, `}`
    assert_eq!(source::code_lines(src), 4);
}

#[test]
fn circles_between_sibling_files_are_found() {
    let k = synthetic_crate(&[
        ("lib.rs", "pub mod m;\n"),
        (
            "m/mod.rs",
            "mod p;\nmod q;\nmod r;\nuse p::P;\nuse q::Q;\npub struct T;\n",
        ),
        ("m/p.rs", "use super::q::Q;\nuse super::T;\npub struct P;\n"),
        ("m/q.rs", "use super::r::R;\npub struct Q;\n"),
        ("m/r.rs", "pub struct R;\nfn f() { super::p::P; }\n"),
    ]);
    assert_eq!(
        k.circles(),
        [["m/p.rs", "m/q.rs", "m/r.rs"]],
        "mod.rs (the module's interface) is no part of a circle"
    );
}

#[test]
fn impls_outside_the_reach_that_could_change_it_are_found() {
    let k = synthetic_crate(&[
        ("lib.rs", "pub mod core;\npub mod explain;\n"),
        (
            "core.rs",
            "pub struct Verdict;\npub trait Hook {}\npub fn decide(v: &Verdict) -> bool { v.holds() }\n",
        ),
        (
            "explain.rs",
            "use crate::core::{Hook, Verdict};\n\
             impl std::fmt::Display for Verdict { fn fmt(&self) {} }\n\
             impl Verdict { pub fn words(&self) {} pub fn holds(&self) -> bool { true } }\n\
             impl PartialEq for Verdict { fn eq(&self) {} }\n\
             pub trait Words {}\nimpl Words for Verdict {}\n\
             impl<T> Hook for T {}\n",
        ),
    ]);
    let reach = k.reach(&["core.rs"]);
    let v = files::impl_violations(&k, &reach);
    assert_eq!(v.len(), 3, "{v:?}");
    assert!(
        v[0].contains("defines `holds`, which the trusted reach may call"),
        "{v:?}"
    );
    assert!(v[1].contains("impl PartialEq for Verdict"), "{v:?}");
    assert!(
        v[2].contains("blanket impl of the trusted trait Hook"),
        "{v:?}"
    );
}
