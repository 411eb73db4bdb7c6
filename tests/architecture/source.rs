//! Reading Rust source for the architecture test: comments and literals
//! blanked with the lines kept, `#[cfg(test)]` items removed, tokens, and per
//! file the facts its rules need — module declarations, `use` trees, paths,
//! the items a file defines and its `impl` blocks.
//!
//! This is a reader of the crate's own source, not a Rust parser: it knows
//! the forms the crate writes (checked by the synthetic tests beside it) and
//! errs on the side of finding more references, never fewer.

use std::collections::BTreeSet;

/// The source with comments removed and string and char literals blanked,
/// line breaks kept. A string literal becomes `"~"` with one `~` on each
/// further line it spans (its lines are code); a comment keeps only its line
/// breaks; a char literal becomes `' '`.
pub fn code_only(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let mut out = String::with_capacity(src.len());
    let ident = |i: usize| i < c.len() && (c[i].is_alphanumeric() || c[i] == '_');
    let mut i = 0;
    // Pushes the line breaks of c[from..to], a `~` after each one if `mark`.
    let breaks = |out: &mut String, from: usize, to: usize, mark: bool| {
        for &ch in &c[from..to.min(c.len())] {
            if ch == '\n' {
                out.push('\n');
                if mark {
                    out.push('~');
                }
            }
        }
    };
    while i < c.len() {
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            let (start, mut depth) = (i, 0);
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
            breaks(&mut out, start, i, false);
        } else if c[i] == 'r'
            && matches!(c.get(i + 1), Some('"' | '#'))
            && (i == 0 || !ident(i - 1) || (c[i - 1] == 'b' && (i < 2 || !ident(i - 2))))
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
            while j < c.len() {
                if c[j] == '"' && (0..hashes).all(|h| c.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"~\"");
            breaks(&mut out, i, j, true);
            i = j;
        } else if c[i] == '"' {
            let start = i;
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"~\"");
            breaks(&mut out, start, i, true);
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

/// `code` without its `#[cfg(test)]` items (unit-test modules, test-only
/// imports and functions), their lines kept blank.
pub fn without_tests(code: &str) -> String {
    const ATTR: &str = "#[cfg(test)]";
    let mut out = code.to_string();
    while let Some(start) = out.find(ATTR) {
        let b = out.as_bytes();
        let (mut i, mut depth, mut end) = (start + ATTR.len(), 0i32, out.len());
        while i < b.len() {
            match b[i] {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b';' if depth == 0 => {
                    end = i + 1;
                    break;
                }
                b'{' if depth == 0 => {
                    let mut braces = 0;
                    while i < b.len() {
                        match b[i] {
                            b'{' => braces += 1,
                            b'}' => {
                                braces -= 1;
                                if braces == 0 {
                                    break;
                                }
                            }
                            _ => {}
                        }
                        i += 1;
                    }
                    end = (i + 1).min(b.len());
                    break;
                }
                _ => {}
            }
            i += 1;
        }
        let lines = "\n".repeat(out[start..end].matches('\n').count());
        out.replace_range(start..end, &lines);
    }
    out
}

/// Lines with code: not blank once comments and tests are gone.
pub fn code_lines(src: &str) -> usize {
    without_tests(&code_only(src))
        .lines()
        .filter(|l| !l.trim().is_empty())
        .count()
}

/// A token of blanked code.
#[derive(Debug, Clone, PartialEq)]
pub enum Tok {
    /// A name or keyword.
    Ident(String),
    /// `::`.
    Colons,
    /// `{`.
    Open,
    /// `}`.
    Close,
    /// `,`.
    Comma,
    /// Any other character; `->` and `=>` are `'→'` and `'⇒'`.
    Other(char),
}

/// The tokens of blanked code.
pub fn tokens(code: &str) -> Vec<Tok> {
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
        let next = c.get(i + 1).copied();
        let two = match (ch, next) {
            (':', Some(':')) => Some(Tok::Colons),
            ('-', Some('>')) => Some(Tok::Other('→')),
            ('=', Some('>')) => Some(Tok::Other('⇒')),
            _ => None,
        };
        if let Some(tok) = two {
            t.push(tok);
            i += 2;
            continue;
        }
        match ch {
            '{' => t.push(Tok::Open),
            '}' => t.push(Tok::Close),
            ',' => t.push(Tok::Comma),
            c if c.is_whitespace() => {}
            c => t.push(Tok::Other(c)),
        }
        i += 1;
    }
    t
}

fn is(t: Option<&Tok>, word: &str) -> bool {
    matches!(t, Some(Tok::Ident(s)) if s == word)
}

fn ch(t: Option<&Tok>, c: char) -> bool {
    t == Some(&Tok::Other(c))
}

/// One name a `use` brings in: `use a::b::{c as d, e::*}` has the leaves
/// `a::b::c` (named `d`) and `a::b::e::*` (a glob, no name).
#[derive(Debug, Clone, PartialEq)]
pub struct Use {
    /// The module path (below `crate`) of the module the `use` is in.
    pub scope: Vec<String>,
    /// The path as written (`super`, `self` and `crate` heads kept); a
    /// leaf `self` names the module itself and is dropped.
    pub path: Vec<String>,
    /// The local name; `None` for a glob.
    pub name: Option<String>,
    /// `pub use` (any visibility): a re-export.
    pub public: bool,
}

/// An `impl` block.
#[derive(Debug, Clone, PartialEq)]
pub struct Impl {
    /// The trait's path as written (`fmt::Display`), for a trait impl.
    pub trait_path: Option<Vec<String>>,
    /// The implementing type's path as written, generics left out.
    pub self_type: Vec<String>,
    /// The implementing type is a generic parameter of the impl (a blanket
    /// impl, `impl<T> Trait for T`).
    pub blanket: bool,
    /// The functions the block defines.
    pub fns: Vec<String>,
    /// The names its body reaches as `Self::name`.
    pub self_paths: BTreeSet<String>,
}

/// What one file declares, imports and names.
#[derive(Debug, Clone, Default)]
pub struct Facts {
    /// Child modules with a file (`mod x;`).
    pub children: BTreeSet<String>,
    /// Inline modules (`mod x { … }`, not tests), as paths below the file's.
    pub inline: BTreeSet<Vec<String>>,
    /// Every `use` leaf.
    pub uses: Vec<Use>,
    /// Every path outside `use` whose head may be a module of the crate
    /// (`crate`, `super`, `self`, or a name followed by `::`), with the
    /// module path it is written in.
    pub paths: Vec<(Vec<String>, Vec<String>)>,
    /// Items the file defines at module level (any inline module included).
    pub items: BTreeSet<String>,
    /// Of those, the types and traits (`struct`, `enum`, `union`, `type`,
    /// `trait`).
    pub types: BTreeSet<String>,
    /// Of those, the traits.
    pub traits: BTreeSet<String>,
    /// The `impl` blocks.
    pub impls: Vec<Impl>,
    /// Every name used outside `use` declarations.
    pub idents: BTreeSet<String>,
    /// Every method called (`.name(`, `.name::<`).
    pub method_calls: BTreeSet<String>,
    /// `#[path = …]` module attributes (the test refuses them: they would
    /// move a module away from where this reading looks).
    pub path_attributes: usize,
}

/// The facts of a file at module path `module` (its source as written).
pub fn facts(module: &[String], src: &str) -> Facts {
    let code = without_tests(&code_only(src));
    let t = tokens(&code);
    let mut f = Facts::default();
    scan_paths(module, &t, &mut f);
    for w in t.windows(3) {
        if let (Tok::Other('.'), Tok::Ident(name)) = (&w[0], &w[1]) {
            if matches!(w[2], Tok::Other('(') | Tok::Colons) {
                f.method_calls.insert(name.clone());
            }
        }
    }
    items(&t, 0, t.len(), &[], &mut f);
    for w in t.windows(3) {
        if w[0] == Tok::Other('#') && w[1] == Tok::Other('[') && w[2] == Tok::Ident("path".into()) {
            f.path_attributes += 1;
        }
    }
    f
}

/// Uses, paths, inline modules, child modules and names, in one pass with
/// the stack of inline modules.
fn scan_paths(module: &[String], t: &[Tok], f: &mut Facts) {
    let mut nest = Nesting::default();
    let scope = |nest: &Nesting| {
        let mut s = module.to_vec();
        s.extend(nest.inline());
        s
    };
    let mut i = 0;
    while i < t.len() {
        match nest.step(t, i) {
            Step::Brace => {
                i += 1;
                continue;
            }
            Step::Module => {
                f.inline.insert(nest.inline().collect());
                i += 3;
                continue;
            }
            Step::Other => {}
        }
        match &t[i] {
            Tok::Ident(k) if k == "mod" => {
                if let (Some(Tok::Ident(name)), Some(Tok::Other(';'))) =
                    (t.get(i + 1), t.get(i + 2))
                {
                    if nest.is_top() {
                        f.children.insert(name.clone());
                    }
                    i += 3;
                    continue;
                }
            }
            Tok::Ident(k) if k == "use" && !(i > 0 && t[i - 1] == Tok::Colons) => {
                let public = visibility_before(t, i);
                let end = (i..t.len())
                    .find(|&j| t[j] == Tok::Other(';'))
                    .unwrap_or(t.len());
                let here = scope(&nest);
                use_tree(&t[i + 1..end], &mut Vec::new(), &mut |path, name| {
                    f.uses.push(Use {
                        scope: here.clone(),
                        path,
                        name,
                        public,
                    })
                });
                i = end + 1;
                continue;
            }
            Tok::Ident(h)
                if t.get(i + 1) == Some(&Tok::Colons) && !(i > 0 && t[i - 1] == Tok::Colons) =>
            {
                let mut segs = vec![h.clone()];
                let mut j = i + 1;
                while t.get(j) == Some(&Tok::Colons) {
                    match t.get(j + 1) {
                        Some(Tok::Ident(s)) => {
                            segs.push(s.clone());
                            j += 2;
                        }
                        _ => break,
                    }
                }
                f.idents.extend(segs.iter().cloned());
                f.paths.push((scope(&nest), segs));
                i = j;
                continue;
            }
            Tok::Ident(s) => {
                f.idents.insert(s.clone());
            }
            _ => {}
        }
        i += 1;
    }
}

/// The brace depth at a token, and the inline `mod name { … }` blocks open
/// there, followed one token at a time by [`Nesting::step`].
#[derive(Default)]
pub struct Nesting {
    /// The inline modules open, each with the depth it opened at.
    open: Vec<(String, usize)>,
    depth: usize,
}

/// What [`Nesting::step`] found at a token.
#[derive(Debug, PartialEq)]
pub enum Step {
    /// `{` or `}`.
    Brace,
    /// `mod name {` (three tokens): the module is open now.
    Module,
    /// Anything else: nothing changed.
    Other,
}

impl Nesting {
    /// Follows the token `t[i]`.
    pub fn step(&mut self, t: &[Tok], i: usize) -> Step {
        match &t[i] {
            Tok::Open => self.depth += 1,
            Tok::Close => {
                self.depth = self.depth.saturating_sub(1);
                if self.open.last().is_some_and(|(_, d)| *d == self.depth) {
                    self.open.pop();
                }
            }
            Tok::Ident(k) if k == "mod" => match (t.get(i + 1), t.get(i + 2)) {
                (Some(Tok::Ident(name)), Some(Tok::Open)) => {
                    self.open.push((name.clone(), self.depth));
                    self.depth += 1;
                    return Step::Module;
                }
                _ => return Step::Other,
            },
            _ => return Step::Other,
        }
        Step::Brace
    }

    /// The names of the inline modules open, outermost first.
    pub fn inline(&self) -> impl Iterator<Item = String> + '_ {
        self.open.iter().map(|(n, _)| n.clone())
    }

    /// Is no inline module open?
    pub fn is_top(&self) -> bool {
        self.open.is_empty()
    }
}

/// Is the token before index `i` the end of a visibility (`pub`,
/// `pub(crate)`, `pub(super)`, `pub(in …)`)?
fn visibility_before(t: &[Tok], i: usize) -> bool {
    if i > 0 && is(t.get(i - 1), "pub") {
        return true;
    }
    if i > 0 && ch(t.get(i - 1), ')') {
        let open = (0..i - 1).rev().find(|&j| ch(t.get(j), '('));
        return open.is_some_and(|j| j > 0 && is(t.get(j - 1), "pub"));
    }
    false
}

/// The leaves of a use tree (`t` is what stands between `use` and `;`).
fn use_tree(
    t: &[Tok],
    prefix: &mut Vec<String>,
    leaf: &mut dyn FnMut(Vec<String>, Option<String>),
) {
    let mut i = 0;
    let base = prefix.len();
    let mut segs: Vec<String> = Vec::new();
    while i < t.len() {
        match &t[i] {
            Tok::Colons => {}
            Tok::Other('*') => {
                let mut p = prefix.clone();
                p.append(&mut segs);
                leaf(p, None);
            }
            Tok::Ident(s) if s == "as" => {
                let name = match t.get(i + 1) {
                    Some(Tok::Ident(n)) => n.clone(),
                    _ => String::new(),
                };
                let mut p = prefix.clone();
                p.append(&mut segs);
                finish(p, Some(name), leaf);
                i += 1;
            }
            Tok::Ident(s) => segs.push(s.clone()),
            Tok::Open => {
                // a group: each comma-separated part with this prefix
                let mut depth = 0;
                let mut start = i + 1;
                let mut j = i + 1;
                let mut p = prefix.clone();
                p.append(&mut segs);
                while j < t.len() {
                    match &t[j] {
                        Tok::Open => depth += 1,
                        Tok::Close if depth == 0 => break,
                        Tok::Close => depth -= 1,
                        Tok::Comma if depth == 0 => {
                            use_tree(&t[start..j], &mut p.clone(), leaf);
                            start = j + 1;
                        }
                        _ => {}
                    }
                    j += 1;
                }
                use_tree(&t[start..j.min(t.len())], &mut p.clone(), leaf);
                i = j;
            }
            _ => {}
        }
        i += 1;
    }
    if !segs.is_empty() {
        let mut p = prefix.clone();
        p.extend(segs);
        finish(p, None, leaf);
    }
    prefix.truncate(base);
}

/// A leaf path: its local name is the rename, else its last segment (`self`
/// names the module before it).
fn finish(
    mut path: Vec<String>,
    rename: Option<String>,
    leaf: &mut dyn FnMut(Vec<String>, Option<String>),
) {
    if path.last().is_some_and(|s| s == "self") {
        path.pop();
    }
    let Some(last) = path.last().cloned() else {
        return;
    };
    leaf(path, Some(rename.unwrap_or(last)));
}

/// The end (exclusive) of the item starting at `i`: after the first `;` at
/// bracket depth 0, or after the `}` matching the first `{` at that depth.
fn item_end(t: &[Tok], mut i: usize, end: usize) -> usize {
    let mut depth = 0i32;
    while i < end {
        match &t[i] {
            Tok::Other('(' | '[') => depth += 1,
            Tok::Other(')' | ']') => depth -= 1,
            Tok::Other(';') if depth == 0 => return i + 1,
            Tok::Open if depth == 0 => return matching(t, i, end) + 1,
            _ => {}
        }
        i += 1;
    }
    end
}

/// The index of the `}` matching the `{` at `open`.
fn matching(t: &[Tok], open: usize, end: usize) -> usize {
    let mut braces = 0;
    for (j, tok) in t.iter().enumerate().take(end).skip(open) {
        match tok {
            Tok::Open => braces += 1,
            Tok::Close => {
                braces -= 1;
                if braces == 0 {
                    return j;
                }
            }
            _ => {}
        }
    }
    end.saturating_sub(1)
}

/// The items of `t[start..end]` (a file or the body of an inline module).
fn items(t: &[Tok], start: usize, end: usize, inline: &[String], f: &mut Facts) {
    let mut i = start;
    while i < end {
        // attributes
        if ch(t.get(i), '#') {
            let mut j = i + 1;
            if ch(t.get(j), '!') {
                j += 1;
            }
            if ch(t.get(j), '[') {
                let mut depth = 0;
                while j < end {
                    match &t[j] {
                        Tok::Other('[') => depth += 1,
                        Tok::Other(']') => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
                i = j + 1;
                continue;
            }
        }
        let next = item_end(t, i, end);
        // the keyword of the item, after visibility and qualifiers
        let mut k = i;
        while k < next {
            match &t[k] {
                Tok::Ident(s)
                    if matches!(
                        s.as_str(),
                        "pub"
                            | "unsafe"
                            | "async"
                            | "extern"
                            | "default"
                            | "crate"
                            | "super"
                            | "in"
                    ) =>
                {
                    k += 1
                }
                Tok::Other('(' | ')') => k += 1,
                Tok::Other(_) if k > i && ch(t.get(k - 1), '(') => k += 1,
                // `const fn`, `const unsafe fn`
                Tok::Ident(s)
                    if s == "const"
                        && matches!(t.get(k + 1), Some(Tok::Ident(n)) if n == "fn" || n == "unsafe") =>
                {
                    k += 1
                }
                _ => break,
            }
        }
        // `extern "C"` leaves a blanked string (`"~"`) before the keyword
        while ch(t.get(k), '"') || ch(t.get(k), '~') {
            k += 1;
        }
        let name = match t.get(k + 1) {
            Some(Tok::Ident(n)) => Some(n.clone()),
            _ => None,
        };
        if let Some(Tok::Ident(kw)) = t.get(k) {
            match kw.as_str() {
                "fn" | "const" | "static" => {
                    f.items.extend(name);
                }
                "struct" | "enum" | "union" | "type" => {
                    f.items.extend(name.clone());
                    f.types.extend(name);
                }
                "trait" => {
                    f.items.extend(name.clone());
                    f.types.extend(name.clone());
                    f.traits.extend(name);
                }
                "macro_rules" => {
                    if let Some(Tok::Ident(n)) = t.get(k + 2) {
                        f.items.insert(n.clone());
                    }
                }
                "mod" => {
                    f.items.extend(name.clone());
                    if let (Some(n), Some(Tok::Open)) = (name, t.get(k + 2)) {
                        let close = matching(t, k + 2, end);
                        let mut path = inline.to_vec();
                        path.push(n);
                        items(t, k + 3, close, &path, f);
                    }
                }
                "impl" => {
                    if let Some(open) = (k..next).find(|&j| t[j] == Tok::Open) {
                        let close = matching(t, open, end);
                        f.impls
                            .push(impl_block(&t[k + 1..open], &t[open + 1..close]));
                    }
                }
                _ => {}
            }
        }
        i = next.max(i + 1);
    }
}

/// An impl block from its header (between `impl` and `{`) and body.
fn impl_block(head: &[Tok], body: &[Tok]) -> Impl {
    // generic parameters right after `impl`
    let mut generics = BTreeSet::new();
    let mut i = 0;
    if ch(head.first(), '<') {
        let mut depth = 0;
        let mut expect = true;
        while i < head.len() {
            match &head[i] {
                Tok::Other('<') => {
                    depth += 1;
                    if depth == 1 {
                        expect = true;
                    }
                }
                Tok::Other('>') => {
                    depth -= 1;
                    if depth == 0 {
                        i += 1;
                        break;
                    }
                }
                Tok::Comma if depth == 1 => expect = true,
                Tok::Other('\'') if depth == 1 => expect = false,
                Tok::Ident(s) if depth == 1 && expect && s != "const" => {
                    generics.insert(s.clone());
                    expect = false;
                }
                _ => {}
            }
            i += 1;
        }
    }
    let rest = &head[i..];
    // the parts outside angle brackets: trait `for` type `where` …
    let mut depth = 0;
    let mut trait_part: Option<&[Tok]> = None;
    let mut ty_start = 0;
    let mut ty_end = rest.len();
    for (j, tok) in rest.iter().enumerate() {
        match tok {
            Tok::Other('<') => depth += 1,
            Tok::Other('>') => depth -= 1,
            Tok::Ident(s) if depth == 0 && s == "for" && trait_part.is_none() => {
                trait_part = Some(&rest[..j]);
                ty_start = j + 1;
            }
            Tok::Ident(s) if depth == 0 && s == "where" => {
                ty_end = j;
                break;
            }
            _ => {}
        }
    }
    // the last path outside angle brackets
    let path_outside = |part: &[Tok]| {
        let (mut depth, mut after_colons) = (0, false);
        let mut path: Vec<String> = Vec::new();
        for tok in part {
            match tok {
                Tok::Other('<') => depth += 1,
                Tok::Other('>') => depth -= 1,
                Tok::Colons if depth == 0 => after_colons = true,
                Tok::Ident(s) if depth == 0 && !matches!(s.as_str(), "dyn" | "mut" | "for") => {
                    if !after_colons {
                        path.clear();
                    }
                    path.push(s.clone());
                    after_colons = false;
                }
                _ if depth == 0 => after_colons = false,
                _ => {}
            }
        }
        path
    };
    let self_type = path_outside(&rest[ty_start..ty_end]);
    let mut fns = Vec::new();
    let mut braces = 0;
    for (j, tok) in body.iter().enumerate() {
        match tok {
            Tok::Open => braces += 1,
            Tok::Close => braces -= 1,
            Tok::Ident(s) if braces == 0 && s == "fn" => {
                if let Some(Tok::Ident(n)) = body.get(j + 1) {
                    fns.push(n.clone());
                }
            }
            _ => {}
        }
    }
    let self_paths = body
        .windows(3)
        .filter_map(|w| match (&w[0], &w[1], &w[2]) {
            (Tok::Ident(s), Tok::Colons, Tok::Ident(n)) if s == "Self" => Some(n.clone()),
            _ => None,
        })
        .collect();
    Impl {
        self_paths,
        trait_path: trait_part.map(path_outside),
        blanket: self_type.len() == 1 && generics.contains(&self_type[0]),
        self_type,
        fns,
    }
}
