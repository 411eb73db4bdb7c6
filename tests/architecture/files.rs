//! The file-level analysis of the architecture test: how a path names a
//! file, the trusted reach and its size, circles between the files of a
//! module, and where the impls of trusted types may live.
//!
//! # How a path names a file
//! A path is made absolute where it is written: `crate::a::b` from the crate
//! root; `super::` from the enclosing module (an inline `mod x { … }`
//! counts as a module); `self::` from the module itself; a path whose head is
//! a child module (`mod x;` or inline) or a name a `use` of the same file
//! brought in (`use crate::check::{self, …}` makes `check::…` absolute) is
//! followed through; any other head is another crate (std, serde, …), not
//! followed — dependencies are not counted.
//!
//! An absolute path names the file of the deepest module it walks through,
//! segment by segment from the crate root: a segment that is a module with a
//! file (`a/b.rs`, `a/b/mod.rs`) or an inline module descends; a segment that
//! the module defines as an item stops at the module's file; a segment that
//! a `use` of the module brought in (a re-export `pub use x::Y`, or a
//! private import a child reaches with `super::Y`) continues from that
//! `use`'s own path, so `crate::check::verify_witness` names
//! `check/witness.rs`, not `check/mod.rs`; a name a glob (`pub use m::*`)
//! brings in continues in `m` when `m` defines it; anything else stops at
//! the module's file.
//!
//! # What a file reaches
//! Every private `use` leaf and every path of its code outside `use` (unit
//! tests left out: `#[cfg(test)]` items are removed first). A re-export
//! (`pub use`, any visibility) is not a use of its own: it counts only if
//! its name also appears in the file's code; a path through it is followed
//! to where it points (above), so an auditor is sent to the file that
//! defines the item, and the re-exporting file is not read for it. A `mod
//! x;` declaration is not a use either: it only places `x` in the module
//! tree. What could let a file that nothing reaches change what a reached
//! file does — an `impl` block, whose methods are called without naming the
//! file that holds them — is checked separately ([`impl_violations`]).
//! Attributes `#[path]` (which would move a module away from where this
//! reading looks) are refused.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use super::source::{self, Facts};

/// One source file below `src/`.
#[derive(Debug, Clone)]
pub struct File {
    /// Its module path: `check/claims.rs` → `[check, claims]`.
    pub module: Vec<String>,
    /// Code lines: no blank lines, no comments, no `#[cfg(test)]` items.
    pub lines: usize,
    /// What it declares, imports and names.
    pub facts: Facts,
}

/// The crate's files, by path below `src/` (`check/mod.rs`).
#[derive(Debug, Clone)]
pub struct Crate {
    /// The files.
    pub files: BTreeMap<String, File>,
    /// Module path → the file holding it (inline modules: their file).
    modules: BTreeMap<Vec<String>, String>,
}

/// The module path of a file below `src/`: `check/claims.rs` → `[check,
/// claims]`, `check/mod.rs` → `[check]`, `lib.rs` → `[]`.
pub fn module_of(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel.split('/').map(str::to_string).collect();
    let last = parts.pop().unwrap_or_default();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// How deep a chain of `use`s is followed (a cycle of imports would be a
/// compile error; this only bounds the walk).
const FOLLOW: usize = 16;

impl Crate {
    /// The crate of `(path below src/, source)` pairs.
    pub fn new(sources: &[(String, String)]) -> Crate {
        let mut files = BTreeMap::new();
        let mut modules = BTreeMap::new();
        for (rel, src) in sources {
            let module = module_of(rel);
            let facts = source::facts(&module, src);
            for inline in &facts.inline {
                let mut m = module.clone();
                m.extend(inline.iter().cloned());
                modules.insert(m, rel.clone());
            }
            modules.insert(module.clone(), rel.clone());
            let lines = source::code_lines(src);
            files.insert(
                rel.clone(),
                File {
                    module,
                    lines,
                    facts,
                },
            );
        }
        Crate { files, modules }
    }

    /// The crate in `src` (the binary's `main.rs` left out: it only calls
    /// `cli`).
    pub fn read(src: &Path) -> Crate {
        Crate::new(&sources(src))
    }

    /// The path `path`, written in module `scope` of `file`, from the crate
    /// root; `None` if it names another crate.
    fn absolute(
        &self,
        file: &File,
        scope: &[String],
        path: &[String],
        follow: usize,
    ) -> Option<Vec<String>> {
        let head = path.first()?;
        match head.as_str() {
            "crate" => Some(path[1..].to_vec()),
            "self" => Some([scope, &path[1..]].concat()),
            "super" => {
                let ups = path.iter().take_while(|s| *s == "super").count();
                let base = scope.len().checked_sub(ups)?;
                Some([&scope[..base], &path[ups..]].concat())
            }
            "Self" => None,
            _ => {
                let child = [scope, &path[..1]].concat();
                if self.modules.contains_key(&child) {
                    return Some([scope, path].concat());
                }
                if follow == 0 {
                    return None;
                }
                // a name brought in by a `use` of this module (else of the file)
                let named = |u: &&source::Use| u.name.as_deref() == Some(head.as_str());
                let leaf = file
                    .facts
                    .uses
                    .iter()
                    .filter(named)
                    .find(|u| u.scope == scope)
                    .or_else(|| file.facts.uses.iter().find(named))?;
                if leaf.path.first() == Some(head) && leaf.path.len() == 1 {
                    return None; // `use serde;`: another crate
                }
                let base = self.absolute(file, &leaf.scope, &leaf.path, follow - 1)?;
                Some([&base[..], &path[1..]].concat())
            }
        }
    }

    /// Does module `module` define or import the name `s`?
    fn defines(&self, module: &[String], s: &str) -> bool {
        let child = [module, &[s.to_string()]].concat();
        if self.modules.contains_key(&child) {
            return true;
        }
        let Some(rel) = self.modules.get(module) else {
            return false;
        };
        let f = &self.files[rel];
        f.facts.items.contains(s)
            || f.facts
                .uses
                .iter()
                .any(|u| u.scope == module && u.name.as_deref() == Some(s))
    }

    /// The files an absolute path names (one, or more through globs).
    pub fn resolve(&self, path: &[String]) -> BTreeSet<String> {
        self.resolve_from(path, FOLLOW)
    }

    fn resolve_from(&self, path: &[String], follow: usize) -> BTreeSet<String> {
        let mut module: Vec<String> = Vec::new();
        for (i, s) in path.iter().enumerate() {
            let Some(rel) = self.modules.get(&module) else {
                break;
            };
            let mut next = module.clone();
            next.push(s.clone());
            if self.modules.contains_key(&next) {
                module = next;
                continue;
            }
            let f = &self.files[rel];
            if f.facts.items.contains(s) || follow == 0 {
                return BTreeSet::from([rel.clone()]);
            }
            let mut out = BTreeSet::new();
            for u in f.facts.uses.iter().filter(|u| u.scope == module) {
                let Some(abs) = self.absolute(f, &u.scope, &u.path, follow - 1) else {
                    continue;
                };
                match &u.name {
                    Some(n) if n == s => {
                        out.extend(
                            self.resolve_from(&[&abs[..], &path[i + 1..]].concat(), follow - 1),
                        );
                    }
                    None if self.defines(&abs, s) => {
                        out.extend(self.resolve_from(&[&abs[..], &path[i..]].concat(), follow - 1));
                    }
                    _ => {}
                }
            }
            if out.is_empty() {
                out.insert(rel.clone());
            }
            return out;
        }
        self.modules.get(&module).into_iter().cloned().collect()
    }

    /// The files `rel` reaches, each with the first path that reaches it.
    pub fn references(&self, rel: &str) -> BTreeMap<String, String> {
        let f = &self.files[rel];
        let mut out = BTreeMap::new();
        let mut add = |scope: &[String], path: &[String]| {
            if let Some(abs) = self.absolute(f, scope, path, FOLLOW) {
                for target in self.resolve(&abs) {
                    if target != rel {
                        out.entry(target).or_insert_with(|| path.join("::"));
                    }
                }
            }
        };
        for u in &f.facts.uses {
            let used_here = match (&u.name, u.public) {
                (_, false) => true,
                (Some(n), true) => f.facts.idents.contains(n),
                (None, true) => false,
            };
            if used_here {
                add(&u.scope, &u.path);
            }
        }
        for (scope, path) in &f.facts.paths {
            add(scope, path);
        }
        out
    }

    /// Every file reached from `roots` (themselves included).
    pub fn reach(&self, roots: &[&str]) -> BTreeSet<String> {
        let mut seen: BTreeSet<String> = BTreeSet::new();
        let mut todo: Vec<String> = roots.iter().map(|r| r.to_string()).collect();
        while let Some(rel) = todo.pop() {
            if !self.files.contains_key(&rel) || !seen.insert(rel.clone()) {
                continue;
            }
            todo.extend(self.references(&rel).into_keys());
        }
        seen
    }

    /// Circles between the files of one directory (its `mod.rs` or `lib.rs`
    /// left out: the file that declares a module's files is its interface,
    /// and the files it declares may use what it defines). Each circle is
    /// its files, sorted.
    pub fn circles(&self) -> Vec<Vec<String>> {
        let dir = |rel: &str| rel.rsplit_once('/').map(|(d, _)| d.to_string());
        let is_root = |rel: &str| rel.ends_with("mod.rs") || rel == "lib.rs";
        let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for rel in self.files.keys().filter(|r| !is_root(r)) {
            let Some(d) = dir(rel) else { continue };
            let edges = self
                .references(rel)
                .into_keys()
                .filter(|t| !is_root(t) && dir(t).as_deref() == Some(d.as_str()))
                .collect();
            graph.insert(rel.clone(), edges);
        }
        strongly_connected(&graph)
            .into_iter()
            .filter(|c| c.len() > 1)
            .collect()
    }
}

/// `(path below src/, source)` of every `.rs` file in `src`, sorted by
/// path, the binary's `main.rs` left out (it only calls `cli`).
pub fn sources(src: &Path) -> Vec<(String, String)> {
    let mut out = Vec::new();
    collect(src, src, &mut out);
    out.retain(|(rel, _)| rel != "main.rs");
    out
}

fn collect(dir: &Path, base: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .expect("src reads")
        .flatten()
        .collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            collect(&p, base, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            let rel = p.strip_prefix(base).expect("below src");
            let rel = rel.to_string_lossy().replace('\\', "/");
            out.push((rel, std::fs::read_to_string(&p).expect("source reads")));
        }
    }
}

/// Tarjan's strongly connected components, each sorted.
fn strongly_connected(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(v: &'a str, s: &mut State<'a>) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on.insert(v);
        for w in s.g.get(v).into_iter().flatten() {
            let w = w.as_str();
            if !s.g.contains_key(w) {
                continue;
            }
            if !s.index.contains_key(w) {
                visit(w, s);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).expect("visited");
                *lv = (*lv).min(lw);
            } else if s.on.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).expect("visited");
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            comp.sort();
            s.out.push(comp);
        }
    }
    let mut s = State {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(v, &mut s);
        }
    }
    s.out.sort();
    s.out
}

/// Traits a file outside the reach may implement for a type of the reach:
/// human text only. Trusted code formats such values for people (messages,
/// reports), never to decide.
pub const TEXT_TRAITS: &[&str] = &["Display", "Error"];

/// Every `impl` outside `reach` that could change what the reach does, one
/// line each (a type or trait is the reach's if its path, written in the
/// impl's file, names a file of the reach):
/// - an inherent impl of a type of the reach, with a function the reach
///   may call: a method call `.name(` anywhere in the reach (it does not
///   name the file that holds the method), a path ending in `Type::name`,
///   or `Self::name` inside a reached impl of the type;
/// - a trait impl for a type of the reach, unless the trait is one of
///   [`TEXT_TRAITS`] or is defined outside the reach (trusted code cannot
///   name it, so cannot call it);
/// - a blanket impl (`impl<T> Trait for T`) of a trait of the reach.
pub fn impl_violations(krate: &Crate, reach: &BTreeSet<String>) -> Vec<String> {
    let calls: BTreeSet<&String> = reach
        .iter()
        .flat_map(|r| &krate.files[r].facts.method_calls)
        .collect();
    let paths: Vec<&Vec<String>> = reach
        .iter()
        .flat_map(|r| krate.files[r].facts.paths.iter().map(|(_, p)| p))
        .collect();
    // `Self::name` inside a reached impl of the type
    let self_paths: BTreeSet<(String, &String)> = reach
        .iter()
        .flat_map(|r| &krate.files[r].facts.impls)
        .flat_map(|i| {
            let ty = i.self_type.last().cloned().unwrap_or_default();
            i.self_paths.iter().map(move |n| (ty.clone(), n))
        })
        .collect();
    let called = |ty: &str, name: &String| {
        calls.contains(name)
            || self_paths.contains(&(ty.to_string(), name))
            || paths.iter().any(|p| {
                let n = p.len();
                n >= 2 && p[n - 1] == *name && p[n - 2] == ty
            })
    };
    let mut v = Vec::new();
    for (rel, f) in krate.files.iter().filter(|(r, _)| !reach.contains(*r)) {
        // the files a path written at the top of `f` names (empty: another crate)
        let files_of = |path: &[String]| -> BTreeSet<String> {
            if path.len() == 1 && f.facts.types.contains(&path[0]) {
                return BTreeSet::from([rel.clone()]);
            }
            krate
                .absolute(f, &f.module, path, FOLLOW)
                .map(|abs| krate.resolve(&abs))
                .unwrap_or_default()
        };
        let in_reach = |files: &BTreeSet<String>| files.iter().any(|t| reach.contains(t));
        for imp in &f.facts.impls {
            let ty = imp.self_type.join("::");
            let trusted_type = in_reach(&files_of(&imp.self_type));
            match &imp.trait_path {
                None if trusted_type => {
                    let last = imp.self_type.last().map_or("", String::as_str);
                    for name in imp.fns.iter().filter(|n| called(last, n)) {
                        v.push(format!(
                            "{rel}: `impl {ty}` defines `{name}`, which the trusted reach may call (move the impl into the reach, or rename)"
                        ));
                    }
                }
                None => {}
                Some(t) => {
                    let trait_files = files_of(t);
                    let name = t.join("::");
                    if imp.blanket && in_reach(&trait_files) {
                        v.push(format!("{rel}: a blanket impl of the trusted trait {name}"));
                    } else if trusted_type {
                        let text = trait_files.is_empty()
                            && TEXT_TRAITS.contains(&t.last().map_or("", String::as_str));
                        let unnameable = !trait_files.is_empty() && !in_reach(&trait_files);
                        if !(text || unnameable) {
                            v.push(format!(
                                "{rel}: `impl {name} for {ty}` outside the trusted reach, which uses {ty}"
                            ));
                        }
                    }
                }
            }
        }
    }
    v
}

/// Code lines per top-level module of `files` (`lib.rs` as `lib`): files
/// and lines.
pub fn per_module<'a>(
    krate: &Crate,
    files: impl IntoIterator<Item = &'a String>,
) -> BTreeMap<String, (usize, usize)> {
    let mut out: BTreeMap<String, (usize, usize)> = BTreeMap::new();
    for rel in files {
        let f = &krate.files[rel];
        let m = f.module.first().cloned().unwrap_or_else(|| "lib".into());
        let e = out.entry(m).or_default();
        e.0 += 1;
        e.1 += f.lines;
    }
    out
}
