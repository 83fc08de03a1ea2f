//! The layer order of docs/ARCHITECTURE.md, enforced: every `crate::…` and
//! `super::…` path in src/ is resolved to the module (file) it names, and
//! the test fails on an import from a layer above, and on an import cycle
//! between sibling modules (two files, or a file and a folder, with the same
//! parent): two that import each other, or a longer cycle. A module may
//! always use its parent's and its children's items.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// The layers, lowest first: a module may use its own layer and those below.
const LAYERS: &[(&str, &[&str])] = &[
    ("foundation", &["error", "fsutil", "signals"]),
    ("kinematics", &["kinematics"]),
    ("models", &["calibration", "design", "analysis", "iso286"]),
    ("study", &["study"]),
    ("preset", &["preset"]),
    ("mc", &["mc"]),
    ("results", &["checks", "optimize", "compare", "state"]),
    ("report", &["report"]),
    ("front ends", &["cli", "commands", "tui", "bench"]),
];

/// Two modules that may import each other: a kernel and its SIMD dispatch
/// (the trial kernel and the chunk statistics are compiled per instruction
/// set by `mc::simd`).
/// Each entry must still be a cycle: a stale entry fails the test, so the
/// list only shrinks.
const ALLOWED_PAIRS: &[(&str, &str)] = &[("mc::kernel", "mc::simd"), ("mc::simd", "mc::stats")];

/// Parents under which longer cycles (three modules or more) are still
/// allowed: inside `mc`, through the kernel's SIMD dispatch (`mc::simd` ↔
/// `mc::kernel`, `mc::stats`); stale entries fail too.
const ALLOWED_LONG_CYCLES_UNDER: &[&str] = &["mc"];

/// A module path, `mc::map::run`; the crate root is empty.
type Module = Vec<String>;

fn name(m: &[String]) -> String {
    if m.is_empty() {
        "crate".into()
    } else {
        m.join("::")
    }
}

/// Every module file of src/ but the binary: its path and module path.
fn modules(src: &Path) -> BTreeMap<Module, PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let mut entries: Vec<_> = fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .map(|e| e.expect("a directory entry").path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    walk(src, &mut files);
    files
        .into_iter()
        .filter(|f| f.file_name().is_some_and(|n| n != "main.rs"))
        .map(|f| {
            let rel = f.strip_prefix(src).expect("under src/").with_extension("");
            let mut m: Module = rel
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            if m.last().is_some_and(|l| l == "mod" || l == "lib") {
                m.pop();
            }
            (m, f)
        })
        .collect()
}

/// The text of a source file without its comments (line and block) and
/// without the contents of string and char literals, so that neither a doc
/// link nor a message is taken for an import.
fn code_of(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let mut depth = 0;
                while i < b.len() {
                    if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                        depth += 1;
                        i += 2;
                    } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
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
            }
            b'r' if matches!(b.get(i + 1), Some(b'"' | b'#'))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                // a raw string r"…" or r#"…"#
                let mut j = i + 1;
                let mut hashes = 0;
                while b.get(j) == Some(&b'#') {
                    hashes += 1;
                    j += 1;
                }
                if b.get(j) != Some(&b'"') {
                    out.push('r');
                    i += 1;
                    continue;
                }
                j += 1;
                let close: Vec<u8> = std::iter::once(b'"')
                    .chain(std::iter::repeat_n(b'#', hashes))
                    .collect();
                while j < b.len() && !b[j..].starts_with(&close) {
                    j += 1;
                }
                i = j + close.len();
                out.push_str("\"\"");
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            b'\'' => {
                // a char literal ('x', '\n', '\u{..}') or a lifetime ('a)
                let end = if b.get(i + 1) == Some(&b'\\') {
                    b[i + 3..]
                        .iter()
                        .position(|&c| c == b'\'')
                        .map(|p| i + 4 + p)
                } else {
                    text[i + 1..]
                        .chars()
                        .next()
                        .map(|c| i + 1 + c.len_utf8())
                        .filter(|&e| b.get(e) == Some(&b'\''))
                        .map(|e| e + 1)
                };
                match end {
                    Some(e) => {
                        out.push_str("' '");
                        i = e;
                    }
                    None => {
                        out.push('\'');
                        i += 1;
                    }
                }
            }
            _ => {
                // whole UTF-8 characters
                let c = text[i..].chars().next().expect("a character");
                out.push(c);
                i += c.len_utf8();
            }
        }
    }
    out
}

/// A cursor over a file's code (comments and literals removed).
struct Code {
    chars: Vec<char>,
}

impl Code {
    fn ident_at(&self, i: usize) -> Option<(String, usize)> {
        let c = &self.chars;
        let boundary = i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_');
        let mut j = i;
        while j < c.len() && (c[j].is_alphanumeric() || c[j] == '_') {
            j += 1;
        }
        (boundary && j > i && !c[i].is_ascii_digit()).then(|| (c[i..j].iter().collect(), j))
    }

    fn skip_ws(&self, mut i: usize) -> usize {
        while i < self.chars.len() && self.chars[i].is_whitespace() {
            i += 1;
        }
        i
    }

    /// After `::` at `i` (spaces allowed), where the next segment starts.
    fn sep_at(&self, i: usize) -> Option<usize> {
        let i = self.skip_ws(i);
        (self.chars.get(i) == Some(&':') && self.chars.get(i + 1) == Some(&':'))
            .then(|| self.skip_ws(i + 2))
    }

    /// A path continuing after `prefix` at `i`: idents and `::`, a `{…}`
    /// tree, `self` or `*`. Pushes each full path; returns where it ends.
    fn tree(&self, i: usize, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
        let i = self.skip_ws(i);
        match self.chars.get(i) {
            Some('{') => {
                let mut j = i + 1;
                loop {
                    j = self.skip_ws(j);
                    match self.chars.get(j) {
                        Some('}') | None => return j + 1,
                        Some(',') => j += 1,
                        _ => {
                            let next = self.tree(j, prefix.clone(), out);
                            j = if next == j { j + 1 } else { next };
                        }
                    }
                }
            }
            Some('*') => {
                out.push(prefix);
                i + 1
            }
            _ => match self.ident_at(i) {
                Some((id, j)) if id == "self" => {
                    out.push(prefix);
                    j
                }
                Some((id, j)) => {
                    let mut p = prefix;
                    p.push(id);
                    match self.sep_at(j) {
                        Some(k) => self.tree(k, p, out),
                        None => {
                            out.push(p);
                            j
                        }
                    }
                }
                None => i,
            },
        }
    }
}

/// The paths a file's code names from `crate::` or `super::`, each as the
/// absolute path of the item (`use` trees with braces expanded); `here` is
/// the file's module. Inline `mod name { … }` blocks are followed, so a
/// `super` inside one means the file's module.
fn paths(code: &str, here: &[String]) -> Vec<Vec<String>> {
    let code = Code {
        chars: code.chars().collect(),
    };
    let c = &code.chars;
    let mut out = Vec::new();
    // the inline modules open at this point, with the depth they opened at
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    while i < c.len() {
        match c[i] {
            '{' => {
                depth += 1;
                i += 1;
                continue;
            }
            '}' => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                i += 1;
                continue;
            }
            _ => {}
        }
        let Some((id, j)) = code.ident_at(i) else {
            i += 1;
            continue;
        };
        let module: Vec<String> = here
            .iter()
            .cloned()
            .chain(inline.iter().map(|(n, _)| n.clone()))
            .collect();
        match id.as_str() {
            "mod" => {
                let k = code.skip_ws(j);
                if let Some((name, e)) = code.ident_at(k) {
                    let e2 = code.skip_ws(e);
                    if c.get(e2) == Some(&'{') {
                        inline.push((name, depth));
                        depth += 1;
                        i = e2 + 1;
                        continue;
                    }
                }
                i = j;
            }
            "crate" | "super" => {
                let Some(mut k) = code.sep_at(j) else {
                    i = j;
                    continue;
                };
                let mut base = if id == "crate" { Vec::new() } else { module };
                if id == "super" {
                    base.pop();
                }
                while let Some((_, e)) = code.ident_at(k).filter(|(s, _)| s == "super") {
                    base.pop();
                    match code.sep_at(e) {
                        Some(n) => k = n,
                        None => break,
                    }
                }
                i = code.tree(k, base, &mut out);
            }
            _ => i = j,
        }
    }
    out
}

/// The longest prefix of `path` that is a module file.
fn resolve(path: &[String], modules: &BTreeMap<Module, PathBuf>) -> Module {
    (0..=path.len())
        .rev()
        .map(|n| path[..n].to_vec())
        .find(|p| modules.contains_key(p))
        .unwrap_or_default()
}

/// Every import edge between modules, with the file it was found in.
fn edges() -> BTreeSet<(Module, Module)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules = modules(&src);
    let mut edges = BTreeSet::new();
    for (m, file) in &modules {
        let text = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for p in paths(&code_of(&text), m) {
            let target = resolve(&p, &modules);
            if &target != m {
                edges.insert((m.clone(), target));
            }
        }
    }
    edges
}

fn layer_of(m: &[String]) -> Option<(usize, &'static str)> {
    let top = m.first()?;
    LAYERS
        .iter()
        .enumerate()
        .find(|(_, (_, mods))| mods.contains(&top.as_str()))
        .map(|(i, (n, _))| (i, *n))
}

#[test]
fn every_top_level_module_has_a_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let missing: BTreeSet<String> = modules(&src)
        .keys()
        .filter(|m| !m.is_empty() && layer_of(m).is_none())
        .map(|m| m[0].clone())
        .collect();
    assert!(
        missing.is_empty(),
        "modules without a layer in tests/it/architecture.rs and docs/ARCHITECTURE.md: {missing:?}"
    );
}

#[test]
fn no_module_imports_from_a_layer_above() {
    let upward: Vec<String> = edges()
        .into_iter()
        .filter_map(|(from, to)| {
            let (lf, nf) = layer_of(&from)?;
            let (lt, nt) = layer_of(&to)?;
            (lt > lf).then(|| format!("{} ({nf}) uses {} ({nt})", name(&from), name(&to)))
        })
        .collect();
    assert!(
        upward.is_empty(),
        "imports from a layer above (docs/ARCHITECTURE.md):\n  {}",
        upward.join("\n  ")
    );
}

/// The import graph between the children of each module: an edge a → b
/// when a file in `a` names an item in `b`, `a` and `b` siblings.
fn sibling_graph() -> BTreeMap<Module, BTreeMap<String, BTreeSet<String>>> {
    let mut graph: BTreeMap<Module, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    for (from, to) in edges() {
        let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
        if common == from.len() || common == to.len() {
            continue; // a parent and its descendant
        }
        graph
            .entry(from[..common].to_vec())
            .or_default()
            .entry(from[common].clone())
            .or_default()
            .insert(to[common].clone());
    }
    graph
}

/// The cycles of a graph, each as its members in order, found once (from
/// its smallest member).
fn cycles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    fn reach(
        g: &BTreeMap<String, BTreeSet<String>>,
        start: &str,
        at: &str,
        path: &mut Vec<String>,
        out: &mut Vec<Vec<String>>,
    ) {
        for next in g.get(at).into_iter().flatten() {
            if next == start {
                out.push(path.clone());
            } else if next.as_str() > start && !path.contains(next) {
                path.push(next.clone());
                reach(g, start, next, path, out);
                path.pop();
            }
        }
    }
    let mut out = Vec::new();
    for start in g.keys() {
        reach(g, start, start, &mut vec![start.clone()], &mut out);
    }
    out
}

/// Every cycle of the sibling graphs: its parent and members in order.
fn all_cycles() -> Vec<(String, Vec<String>)> {
    let mut found = Vec::new();
    for (parent, g) in sibling_graph() {
        for c in cycles(&g) {
            let full = c
                .iter()
                .map(|s| {
                    let mut m = parent.clone();
                    m.push(s.clone());
                    name(&m)
                })
                .collect();
            found.push((name(&parent), full));
        }
    }
    found
}

fn is_pair(c: &[String], (a, b): (&str, &str)) -> bool {
    c.len() == 2 && ((c[0] == a && c[1] == b) || (c[0] == b && c[1] == a))
}

#[test]
fn no_two_modules_import_each_other() {
    let found = all_cycles();
    let bad: Vec<String> = found
        .iter()
        .filter(|(_, c)| c.len() == 2 && !ALLOWED_PAIRS.iter().any(|p| is_pair(c, *p)))
        .map(|(_, c)| format!("{} ↔ {}", c[0], c[1]))
        .collect();
    assert!(
        bad.is_empty(),
        "modules that import each other:\n  {}",
        bad.join("\n  ")
    );
    let stale: Vec<_> = ALLOWED_PAIRS
        .iter()
        .filter(|p| !found.iter().any(|(_, c)| is_pair(c, **p)))
        .collect();
    assert!(
        stale.is_empty(),
        "allowed pairs that no longer import each other (remove them from ALLOWED_PAIRS): {stale:?}"
    );
}

#[test]
fn no_longer_import_cycle_between_siblings() {
    let found = all_cycles();
    let allowed = |parent: &str| ALLOWED_LONG_CYCLES_UNDER.contains(&parent);
    let bad: Vec<String> = found
        .iter()
        .filter(|(parent, c)| c.len() > 2 && !allowed(parent))
        .map(|(_, c)| format!("{} → {}", c.join(" → "), c[0]))
        .collect();
    assert!(bad.is_empty(), "import cycles:\n  {}", bad.join("\n  "));
    let stale: Vec<_> = ALLOWED_LONG_CYCLES_UNDER
        .iter()
        .filter(|p| !found.iter().any(|(parent, c)| c.len() > 2 && parent == *p))
        .collect();
    assert!(
        stale.is_empty(),
        "no longer cycle is left under {stale:?}: remove it from ALLOWED_LONG_CYCLES_UNDER"
    );
}

/// The parser itself: a `use` tree, `super`, a doc link and a string.
#[test]
fn the_import_parser_reads_trees_super_and_skips_comments() {
    let code = code_of(
        "use crate::{a::b::{C, d}, e};\n/// [`crate::x::Y`]\nlet s = \"crate::z\";\nsuper::super::f::g();\n\
         mod tests { use super::h; let c = '{'; }\nsuper::i();\n",
    );
    let here: Module = vec!["m".into(), "n".into(), "o".into()];
    let got = paths(&code, &here);
    let want: Vec<Vec<String>> = vec![
        vec!["a".into(), "b".into(), "C".into()],
        vec!["a".into(), "b".into(), "d".into()],
        vec!["e".into()],
        vec!["m".into(), "f".into(), "g".into()],
        vec!["m".into(), "n".into(), "o".into(), "h".into()],
        vec!["m".into(), "n".into(), "i".into()],
    ];
    assert_eq!(got, want);
}
