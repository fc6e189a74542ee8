//! The shape of `src/` as its imports draw it: no import circle between files, and no file
//! importing the module file (`mod.rs`) of a folder it sits in. Both are read from the
//! source text (`use` lines that are not re-exports, and `crate::` / `super::` / `self::`
//! paths in code), the way a reader follows them; test modules are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The module path of a file under `src/` (`sweep/run.rs` -> ["sweep", "run"]).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            rs_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text with comments and the insides of string and char literals blanked (so a
/// `use` or a `crate::` in a message is not read as an import).
fn strip_literals(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == '/' && b.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == '*' && b.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if c == 'r' && (next == Some('"') || next == Some('#')) && !ident_before(&b, i) {
            // A raw string: r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == '"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&'#')) {
                    j += 1 + hashes;
                    break;
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == '"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != '"' {
                j += if b[j] == '\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            i = j + 1;
        } else if c == '\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a).
            let close = if next == Some('\\') {
                (i + 2..b.len().min(i + 12)).find(|&j| b[j] == '\'')
            } else if b.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match close {
                Some(j) => {
                    out.push_str("' '");
                    i = j + 1;
                }
                None => {
                    out.push(c);
                    i += 1;
                }
            }
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

fn ident_before(b: &[char], i: usize) -> bool {
    i > 0 && (b[i - 1].is_alphanumeric() || b[i - 1] == '_')
}

/// The code without comments, literals and `#[cfg(test)] mod name { ... }` blocks.
fn code_of(text: &str) -> String {
    let kept = strip_literals(text);
    let mut out = String::with_capacity(kept.len());
    let mut rest = kept.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let after = &rest[i + "#[cfg(test)]".len()..];
        let trimmed = after.trim_start();
        let is_inline_mod = (trimmed.starts_with("mod ") || trimmed.starts_with("pub mod "))
            && trimmed
                .find(['{', ';'])
                .is_some_and(|j| trimmed.as_bytes()[j] == b'{');
        if !is_inline_mod {
            rest = after;
            continue;
        }
        let Some(open) = after.find('{') else {
            rest = after;
            continue;
        };
        let mut depth = 0usize;
        let mut end = after.len();
        for (j, ch) in after[open..].char_indices() {
            match ch {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + j + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

/// Expands `a::{b, c::{d, e}}` into `a::b`, `a::c::d`, `a::c::e` (whitespace removed).
fn expand(body: &str, out: &mut Vec<String>) {
    let Some(open) = body.find('{') else {
        let path = body.split(" as ").next().unwrap_or(body);
        out.push(path.replace(char::is_whitespace, ""));
        return;
    };
    let prefix = body[..open].trim_end_matches("::");
    let inner = &body[open + 1..body.rfind('}').unwrap_or(body.len())];
    let mut depth = 0;
    let mut start = 0;
    let mut parts = Vec::new();
    for (i, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    for p in parts {
        let p = p.trim();
        if p.is_empty() {
            continue;
        }
        if p == "self" {
            out.push(prefix.to_string());
        } else {
            expand(&format!("{prefix}::{p}"), out);
        }
    }
}

/// Every path the file names through `crate`, `super` or `self`.
fn paths_in(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest_code = String::with_capacity(code.len());
    let mut rest = code;
    // `use ...;` statements; `pub use` (a re-export) hands names on and is no import.
    while let Some(i) = find_word(rest, "use") {
        let before = &rest[..i];
        rest_code.push_str(before);
        let Some(semi) = rest[i..].find(';') else {
            break;
        };
        let stmt = &rest[i + 3..i + semi];
        let line_start = before.rfind('\n').map_or(0, |j| j + 1);
        let reexport = before[line_start..].trim_start().starts_with("pub");
        if !reexport {
            expand(stmt.trim(), &mut out);
        }
        rest = &rest[i + semi + 1..];
    }
    rest_code.push_str(rest);
    let bytes = rest_code.as_bytes();
    for root in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(j) = rest_code[from..].find(root) {
            let at = from + j;
            from = at + root.len();
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let end = rest_code[at..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == ':'))
                .map_or(rest_code.len(), |k| at + k);
            out.push(rest_code[at..end].trim_end_matches(':').to_string());
        }
    }
    out
}

fn find_word(s: &str, word: &str) -> Option<usize> {
    let b = s.as_bytes();
    let mut from = 0;
    while let Some(j) = s[from..].find(word) {
        let at = from + j;
        let before_ok = at == 0 || !(b[at - 1].is_ascii_alphanumeric() || b[at - 1] == b'_');
        let after = at + word.len();
        let after_ok = after < b.len() && b[after].is_ascii_whitespace();
        if before_ok && after_ok {
            return Some(at);
        }
        from = after;
    }
    None
}

fn child(here: &[String], name: &str) -> Vec<String> {
    let mut m = here.to_vec();
    m.push(name.to_string());
    m
}

/// Files declared `#[cfg(test)] mod name;`: test code, left out like inline test modules.
fn test_only_files(texts: &[(PathBuf, String)]) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    for (rel, text) in texts {
        let dir = if rel
            .file_name()
            .is_some_and(|n| n == "mod.rs" || n == "lib.rs")
        {
            rel.parent().unwrap_or(Path::new("")).to_path_buf()
        } else {
            rel.with_extension("")
        };
        let here = rel.parent().unwrap_or(Path::new(""));
        let mut rest = text.as_str();
        while let Some(i) = rest.find("#[cfg(test)]") {
            rest = &rest[i + "#[cfg(test)]".len()..];
            let mut t = rest.trim_start();
            // Further attributes; `#[path = "x.rs"]` names the file (beside this one).
            let mut path_attr = None;
            while let Some(attr) = t.strip_prefix("#[") {
                let end = attr.find(']').unwrap_or(attr.len());
                if let Some(v) = attr[..end].strip_prefix("path") {
                    let v = v.trim_start().trim_start_matches('=').trim();
                    path_attr = Some(v.trim_matches('"').to_string());
                }
                t = attr[(end + 1).min(attr.len())..].trim_start();
            }
            let t = t.strip_prefix("pub ").unwrap_or(t);
            if let Some(decl) = t.strip_prefix("mod ") {
                if let Some(name) = decl.split(';').next().filter(|n| !n.contains('{')) {
                    let name = name.trim();
                    match &path_attr {
                        Some(p) => {
                            out.insert(here.join(p));
                        }
                        None => {
                            out.insert(dir.join(format!("{name}.rs")));
                            out.insert(dir.join(name).join("mod.rs"));
                        }
                    }
                }
            }
        }
    }
    out
}

struct Tree {
    /// Module path -> file (relative to `src/`).
    files: BTreeMap<Vec<String>, PathBuf>,
    /// File -> (file it imports -> the names that tie them).
    edges: BTreeMap<PathBuf, BTreeMap<PathBuf, BTreeSet<String>>>,
}

impl Tree {
    fn read(src: &Path) -> Tree {
        let mut all = Vec::new();
        rs_files(src, &mut all);
        let mut files = BTreeMap::new();
        let mut texts = Vec::new();
        for p in all {
            let rel = p.strip_prefix(src).unwrap_or(&p).to_path_buf();
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            files.insert(module_of(&rel), rel.clone());
            texts.push((rel, text));
        }
        let mut tree = Tree {
            files,
            edges: BTreeMap::new(),
        };
        let test_only = test_only_files(&texts);
        for (rel, text) in texts {
            if test_only.contains(&rel) {
                continue;
            }
            let here = module_of(&rel);
            for path in paths_in(&code_of(&text)) {
                let mut segs: Vec<&str> = path.split("::").collect();
                let mut module: Vec<String> = match segs.first() {
                    Some(&"crate") => {
                        segs.remove(0);
                        Vec::new()
                    }
                    Some(&"self") | Some(&"super") => here.clone(),
                    // `use child::X` names a child module of this one.
                    Some(&first) if tree.files.contains_key(&child(&here, first)) => here.clone(),
                    _ => continue,
                };
                // `self` in a file `a/b.rs` is module a::b; `super` is a.
                while let Some(&s) = segs.first() {
                    match s {
                        "self" => {
                            segs.remove(0);
                        }
                        "super" => {
                            segs.remove(0);
                            module.pop();
                        }
                        _ => break,
                    }
                }
                module.extend(segs.iter().map(|s| s.to_string()));
                let Some((target, name)) = tree.file_of(&module) else {
                    continue;
                };
                if target != rel {
                    tree.edges
                        .entry(rel.clone())
                        .or_default()
                        .entry(target)
                        .or_default()
                        .insert(name);
                }
            }
        }
        tree
    }

    /// The file holding the longest prefix of `module`, and the first name after it.
    fn file_of(&self, module: &[String]) -> Option<(PathBuf, String)> {
        (1..=module.len()).rev().find_map(|k| {
            self.files.get(&module[..k]).map(|f| {
                let name = module.get(k).cloned().unwrap_or_else(|| "(module)".into());
                (f.clone(), name)
            })
        })
    }

    /// Strongly connected groups of more than one file (Tarjan's algorithm).
    fn circles(&self) -> Vec<Vec<PathBuf>> {
        struct State<'a> {
            tree: &'a Tree,
            index: BTreeMap<&'a PathBuf, usize>,
            low: BTreeMap<&'a PathBuf, usize>,
            stack: Vec<&'a PathBuf>,
            on: BTreeSet<&'a PathBuf>,
            next: usize,
            out: Vec<Vec<PathBuf>>,
        }
        fn visit<'a>(s: &mut State<'a>, v: &'a PathBuf) {
            s.index.insert(v, s.next);
            s.low.insert(v, s.next);
            s.next += 1;
            s.stack.push(v);
            s.on.insert(v);
            if let Some(targets) = s.tree.edges.get(v) {
                for w in targets.keys() {
                    if !s.index.contains_key(w) {
                        visit(s, w);
                        let lw = s.low[w];
                        let lv = s.low.get_mut(v).expect("visited");
                        *lv = (*lv).min(lw);
                    } else if s.on.contains(w) {
                        let iw = s.index[w];
                        let lv = s.low.get_mut(v).expect("visited");
                        *lv = (*lv).min(iw);
                    }
                }
            }
            if s.low[v] == s.index[v] {
                let mut group = Vec::new();
                while let Some(w) = s.stack.pop() {
                    s.on.remove(w);
                    group.push(w.clone());
                    if w == v {
                        break;
                    }
                }
                if group.len() > 1 {
                    group.sort();
                    s.out.push(group);
                }
            }
        }
        let mut s = State {
            tree: self,
            index: BTreeMap::new(),
            low: BTreeMap::new(),
            stack: Vec::new(),
            on: BTreeSet::new(),
            next: 0,
            out: Vec::new(),
        };
        let nodes: Vec<&PathBuf> = self.files.values().collect();
        for v in nodes {
            if !s.index.contains_key(v) {
                visit(&mut s, v);
            }
        }
        s.out
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_import_circle_between_files() {
    let tree = Tree::read(&src());
    let circles = tree.circles();
    let mut text = String::new();
    for c in &circles {
        text.push_str(&format!("circle of {} files:\n", c.len()));
        for a in c {
            for (b, names) in tree.edges.get(a).into_iter().flatten() {
                if c.contains(b) {
                    let names: Vec<&str> = names.iter().map(String::as_str).collect();
                    text.push_str(&format!(
                        "  {} -> {}: {}\n",
                        a.display(),
                        b.display(),
                        names.join(", ")
                    ));
                }
            }
        }
    }
    assert!(circles.is_empty(), "import circles in src/:\n{text}");
}

/// The layer order written in `docs/architecture.md` (its first `text` block: layers
/// joined by `->`, modules of one layer by `,`), as module -> layer index.
fn layer_order() -> BTreeMap<String, usize> {
    let doc = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md");
    let text = std::fs::read_to_string(&doc).unwrap_or_default();
    let block: String = text
        .split("```text")
        .nth(1)
        .and_then(|b| b.split("```").next())
        .unwrap_or_default()
        .replace(['(', ')'], " ");
    let mut out = BTreeMap::new();
    for (k, layer) in block.split("->").enumerate() {
        for m in layer.split(',') {
            let m = m.trim().split("::").next().unwrap_or_default().trim();
            if !m.is_empty() {
                out.insert(m.to_string(), k);
            }
        }
    }
    out
}

/// The top-level module a file belongs to (`sweep/run.rs` -> `sweep`), `None` for the
/// crate root.
fn top_module(file: &Path) -> Option<String> {
    module_of(file).first().cloned()
}

/// The layers' imports among themselves, checked against an order.
fn layer_violations(tree: &Tree, order: &BTreeMap<String, usize>) -> Vec<String> {
    let mut out = Vec::new();
    for (a, targets) in &tree.edges {
        let Some(ma) = top_module(a) else { continue };
        let Some(&la) = order.get(&ma) else {
            out.push(format!(
                "{}: module `{ma}` is not in the layer order",
                a.display()
            ));
            continue;
        };
        for (b, names) in targets {
            let Some(mb) = top_module(b) else { continue };
            if mb == ma {
                continue;
            }
            match order.get(&mb) {
                Some(&lb) if lb <= la => {}
                _ => {
                    let names: Vec<&str> = names.iter().map(String::as_str).collect();
                    out.push(format!(
                        "{} ({ma}) -> {} ({mb}): {}",
                        a.display(),
                        b.display(),
                        names.join(", ")
                    ));
                }
            }
        }
    }
    out
}

#[test]
fn every_import_between_layers_follows_the_documented_order() {
    let order = layer_order();
    assert!(
        order.len() > 10,
        "docs/architecture.md has no layer order in its first text block: {order:?}"
    );
    let bad = layer_violations(&Tree::read(&src()), &order);
    assert!(
        bad.is_empty(),
        "imports against the layer order of docs/architecture.md (a layer imports only \
         layers to its left, or modules of its own layer):\n{}",
        bad.join("\n")
    );
}

/// The checker itself finds a circle, a child's import of its parent and an import
/// against the layer order when there is one.
#[test]
fn the_checker_sees_a_circle_a_climb_and_a_layer_inversion() {
    let dir = tempfile::tempdir().expect("temp dir");
    let src = dir.path();
    std::fs::create_dir_all(src.join("a")).expect("mkdir");
    std::fs::write(src.join("lib.rs"), "pub mod a;\npub mod b;\n").expect("write");
    std::fs::write(
        src.join("a/mod.rs"),
        "//! a\npub mod c;\npub struct T;\nuse crate::b::U;\n",
    )
    .expect("write");
    std::fs::write(
        src.join("a/c.rs"),
        "use super::T;\n#[cfg(test)]\nmod tests { use crate::b::U; }\n",
    )
    .expect("write");
    std::fs::write(
        src.join("b.rs"),
        "pub struct U;\nfn f() -> crate::a::T { crate::a::T }\n",
    )
    .expect("write");
    let tree = Tree::read(src);
    let circles = tree.circles();
    assert_eq!(
        circles,
        vec![vec![PathBuf::from("a/mod.rs"), PathBuf::from("b.rs")]]
    );
    let climbs: Vec<_> = tree
        .edges
        .get(Path::new("a/c.rs"))
        .map(|t| t.keys().cloned().collect())
        .unwrap_or_default();
    assert_eq!(climbs, vec![PathBuf::from("a/mod.rs")]);
    // With b below a, a/mod.rs's import of b is in order and b's of a is not.
    let order: BTreeMap<String, usize> = [("b".to_string(), 0), ("a".to_string(), 1)].into();
    let bad = layer_violations(&tree, &order);
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert!(bad[0].starts_with("b.rs (b) -> a/mod.rs (a)"), "{bad:?}");
}

/// Every vector intrinsic of the CPU kernels is inlined into its target-featured entry.
/// An intrinsic left as a function of its own (where LLVM declines to inline a closure
/// around it, e.g. one passed to `array::map`) runs as a call per use, compiled without
/// the kernel's features: an f32 AVX-512 build once ran 20x slower so, with every other
/// test passing. `nm` lists the binary's functions; none may be an AVX, AVX2, AVX-512 or
/// FMA intrinsic. (A debug build inlines nothing, so the check is for release builds.)
#[cfg(target_arch = "x86_64")]
#[test]
#[cfg_attr(debug_assertions, ignore = "a debug build inlines no intrinsic")]
fn no_vector_intrinsic_is_left_out_of_line_in_the_binary() {
    let bin = env!("CARGO_BIN_EXE_elevib");
    let o = std::process::Command::new("nm")
        .arg("-C")
        .arg(bin)
        .output()
        .expect("nm (binutils) runs: .ci/run installs it");
    assert!(o.status.success(), "nm -C {bin} failed");
    let symbols = String::from_utf8_lossy(&o.stdout);
    let out_of_line: Vec<&str> = symbols
        .lines()
        .filter(|l| l.contains("core_arch::x86::avx") || l.contains("core_arch::x86::fma::"))
        .collect();
    assert!(
        out_of_line.is_empty(),
        "vector intrinsics compiled as functions of their own (each use a call, without the \
         kernel's target features): {out_of_line:#?}"
    );
}
