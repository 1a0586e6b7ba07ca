//! House rules of `src/`, checked on the source text:
//! - the top-level modules form the layers of [`LAYERS`], and code refers only to
//!   modules of lower layers: a reference up or sideways (to a module of the same
//!   layer) fails, named by file and line, so no cycle of any length can form;
//! - inside every module, its child modules refer to each other without a cycle
//!   (`graph::file::open` → `validate` → `open` fails);
//! - no file has more than [`MAX_LINES`] lines before its test module: a
//!   longer file holds more than one capability.
//!
//! References are `crate::` paths (also in `use crate::{a, b}` groups) and
//! `super::` paths, outside comments, string literals and `#[cfg(test)]` items. A
//! path that names an item re-exported by a parent (`super::Graph`) is not traced to
//! the child that defines it. `sonnplan_ipc`, the wire contract, is a crate of its
//! own below all of these: `graph` and `service` may use its constants.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Most lines a file of `src/` may have before its `#[cfg(test)]` module.
const MAX_LINES: usize = 600;

/// The top-level modules of `src/`, lowest layer first. A module may refer to the
/// modules of the layers before its own, never to its own layer's or a later one's.
/// `progress` (the progress bar) and `testing` (the counting allocator of tests) are
/// leaves that `data`, `sonn` and tests use.
const LAYERS: &[&[&str]] = &[
    &["robot", "graph", "progress", "testing"],
    &["scene"],
    &["data"],
    &["sonn"],
    &["plan"],
    &["metrics", "plot"],
    &["service"],
    &["client", "study"],
    &["cli"],
];

/// A source file with comments and string/char literals blanked (newlines
/// kept, so positions map to lines).
fn code_only(src: &str) -> Vec<u8> {
    let b = src.as_bytes();
    let mut out = b.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut i = 0;
    while i < b.len() {
        let start = i;
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                blank(&mut out, start, i);
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let mut depth = 0;
                while i < b.len() {
                    if b[i..].starts_with(b"/*") {
                        depth += 1;
                        i += 2;
                    } else if b[i..].starts_with(b"*/") {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
                blank(&mut out, start, i);
            }
            b'r' if (i == 0 || !ident(b[i - 1]))
                && matches!(b.get(i + 1), Some(b'"') | Some(b'#')) =>
            {
                let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
                if b.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let mut close = vec![b'"'];
                close.extend(std::iter::repeat_n(b'#', hashes));
                i += 2 + hashes;
                while i < b.len() && !b[i..].starts_with(&close) {
                    i += 1;
                }
                i = (i + close.len()).min(b.len());
                blank(&mut out, start, i);
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(b.len());
                blank(&mut out, start, i);
            }
            // A char literal (`'x'`, `'\n'`, `'{'`); a lifetime has no closing quote.
            b'\'' if b.get(i + 1) == Some(&b'\\') => {
                i += 3;
                while i < b.len() && b[i] != b'\'' {
                    i += 1;
                }
                i = (i + 1).min(b.len());
                blank(&mut out, start, i);
            }
            b'\'' if b.get(i + 2) == Some(&b'\'') => {
                i += 3;
                blank(&mut out, start, i);
            }
            _ => i += 1,
        }
    }
    out
}

/// Blanks every item marked `#[cfg(test)]` (up to its `;` or its matching
/// `}`); returns the line of the first test module (1-based), if any.
fn strip_test_items(code: &mut [u8]) -> Option<usize> {
    const ATTR: &[u8] = b"#[cfg(test)]";
    let mut first_mod = None;
    let mut i = 0;
    while let Some(k) = find(code, ATTR, i) {
        let mut j = k + ATTR.len();
        // Further attributes of the same item.
        loop {
            while j < code.len() && code[j].is_ascii_whitespace() {
                j += 1;
            }
            if !code[j..].starts_with(b"#[") {
                break;
            }
            while j < code.len() && code[j] != b']' {
                j += 1;
            }
            j += 1;
        }
        if code[j..].starts_with(b"mod ") || code[j..].starts_with(b"pub mod ") {
            first_mod.get_or_insert(line_of(code, k));
        }
        // The item ends at a `;` outside any brackets or at its closing `}`.
        let (mut braces, mut parens) = (0usize, 0usize);
        while j < code.len() {
            match code[j] {
                b'(' | b'[' => parens += 1,
                b')' | b']' => parens = parens.saturating_sub(1),
                b'{' => braces += 1,
                b'}' => {
                    braces = braces.saturating_sub(1);
                    if braces == 0 {
                        j += 1;
                        break;
                    }
                }
                b';' if braces == 0 && parens == 0 => {
                    j += 1;
                    break;
                }
                _ => {}
            }
            j += 1;
        }
        let end = j.min(code.len());
        for c in &mut code[k..end] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
        i = j;
    }
    first_mod
}

fn find(hay: &[u8], needle: &[u8], from: usize) -> Option<usize> {
    hay.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| p + from)
}

fn line_of(code: &[u8], pos: usize) -> usize {
    code[..pos].iter().filter(|&&c| c == b'\n').count() + 1
}

fn ident_at(code: &[u8], mut i: usize) -> (String, usize) {
    while i < code.len() && code[i].is_ascii_whitespace() {
        i += 1;
    }
    let s = i;
    while i < code.len() && (code[i].is_ascii_alphanumeric() || code[i] == b'_') {
        i += 1;
    }
    (String::from_utf8_lossy(&code[s..i]).into_owned(), i)
}

/// Reads the path segments from `i` on (`a::b::c`), stopping before a `{`;
/// returns them and where they end.
fn segments_at(code: &[u8], mut i: usize) -> (Vec<String>, usize) {
    let mut segs = Vec::new();
    loop {
        let (name, end) = ident_at(code, i);
        if name.is_empty() {
            return (segs, i);
        }
        segs.push(name);
        i = end;
        if code[i..].starts_with(b"::") {
            i += 2;
            if code.get(i) == Some(&b'{') {
                return (segs, i);
            }
        } else {
            return (segs, i);
        }
    }
}

/// The module paths a file's code refers to, made absolute from the crate root, with
/// the line of each: `crate::a::b` is `[a, b]`, `super::x` in module `[p, q]` is
/// `[p, x]`; a `{..}` group gives one path per element (its leading segments).
fn paths(code: &[u8], module: &[String]) -> Vec<(Vec<String>, usize)> {
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < code.len() {
        let at_word = i == 0 || !ident(code[i - 1]);
        let mut j = i;
        let base: Vec<String> = if at_word && code[i..].starts_with(b"crate::") {
            j += b"crate::".len();
            Vec::new()
        } else if at_word && code[i..].starts_with(b"super::") {
            let mut up = 0;
            while code[j..].starts_with(b"super::") {
                up += 1;
                j += b"super::".len();
            }
            if up > module.len() {
                i = j;
                continue;
            }
            module[..module.len() - up].to_vec()
        } else {
            i += 1;
            continue;
        };
        let line = line_of(code, i);
        let (mut prefix, end) = segments_at(code, j);
        prefix.splice(0..0, base);
        if code.get(end) == Some(&b'{') {
            // One path per top-level element of the group.
            let mut k = end + 1;
            let mut nest = 0;
            let mut expect = true;
            while k < code.len() {
                match code[k] {
                    b'{' => nest += 1,
                    b'}' if nest == 0 => break,
                    b'}' => nest -= 1,
                    b',' if nest == 0 => expect = true,
                    c if expect && nest == 0 && ident(c) => {
                        let (segs, e) = segments_at(code, k);
                        let mut p = prefix.clone();
                        p.extend(segs.into_iter().filter(|s| s != "self"));
                        out.push((p, line));
                        expect = false;
                        k = e;
                        continue;
                    }
                    _ => {}
                }
                k += 1;
            }
            i = k;
        } else {
            out.push((prefix, line));
            i = end;
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file relative to `src/`: `plan/mod.rs` is `[plan]`,
/// `graph/file/open.rs` `[graph, file, open]`.
fn module_path(rel: &Path) -> Vec<String> {
    let mut m: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let last = m.pop().unwrap();
    if last != "mod.rs" {
        m.push(last.trim_end_matches(".rs").to_string());
    }
    m
}

/// What is wrong with the tree of sources under `src`, one line a finding.
fn house_findings(src: &Path) -> Vec<String> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let layer_of = |m: &str| LAYERS.iter().position(|l| l.contains(&m));
    let mut modules: BTreeSet<Vec<String>> = BTreeSet::new();
    let mut refs = Vec::new();
    let mut findings = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let text = std::fs::read_to_string(f).unwrap();
        let mut code = code_only(&text);
        let test_mod = strip_test_items(&mut code);
        let lines = match test_mod {
            Some(l) => l - 1,
            None => text.lines().count(),
        };
        if lines > MAX_LINES {
            findings.push(format!(
                "src/{}: {lines} lines before its tests (at most {MAX_LINES})",
                rel.display()
            ));
        }
        let module = module_path(rel);
        if module.len() == 1 && (module[0] == "lib" || module[0] == "main") {
            continue;
        }
        if layer_of(&module[0]).is_none() {
            findings.push(format!(
                "src/{}: module `{}` is in no layer of LAYERS",
                rel.display(),
                module[0]
            ));
        }
        for (p, line) in paths(&code, &module) {
            refs.push((module.clone(), p, format!("src/{}:{line}", rel.display())));
        }
        modules.insert(module);
    }
    // (parent, from child, to child) → where.
    let mut edges: BTreeMap<(Vec<String>, String, String), Vec<String>> = BTreeMap::new();
    for (from, to, at) in refs {
        let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
        if common >= from.len() || common >= to.len() {
            continue; // a module's own items, an ancestor's or a descendant's
        }
        let parent = from[..common].to_vec();
        let mut target = parent.clone();
        target.push(to[common].clone());
        if !modules.contains(&target) {
            continue; // an item, not a module
        }
        if parent.is_empty() {
            let (a, b) = (&from[0], &to[0]);
            if let (Some(la), Some(lb)) = (layer_of(a), layer_of(b)) {
                if lb >= la {
                    let way = if lb == la { "sideways" } else { "up" };
                    findings.push(format!("{at}: `{a}` refers {way} to `{b}`"));
                }
            }
        }
        edges
            .entry((parent, from[common].clone(), to[common].clone()))
            .or_default()
            .push(at);
    }
    findings.extend(cycles(&edges));
    findings
}

/// Cycles among the children of each module, one finding a cycle with the places
/// of its references.
fn cycles(edges: &BTreeMap<(Vec<String>, String, String), Vec<String>>) -> Vec<String> {
    let mut by_parent: BTreeMap<&Vec<String>, BTreeMap<&str, Vec<&str>>> = BTreeMap::new();
    for (p, a, b) in edges.keys() {
        by_parent
            .entry(p)
            .or_default()
            .entry(a.as_str())
            .or_default()
            .push(b.as_str());
    }
    let mut found = Vec::new();
    for (parent, graph) in &by_parent {
        // Depth-first search; a back edge closes a cycle, reported once per start node.
        let mut done: BTreeSet<&str> = BTreeSet::new();
        for &start in graph.keys() {
            if done.contains(start) {
                continue;
            }
            let mut stack: Vec<(&str, usize)> = vec![(start, 0)];
            let mut on_path: Vec<&str> = vec![start];
            while let Some((node, next)) = stack.pop() {
                let succ = graph.get(node).map(Vec::as_slice).unwrap_or(&[]);
                if next == succ.len() {
                    on_path.pop();
                    done.insert(node);
                    continue;
                }
                stack.push((node, next + 1));
                let to = succ[next];
                if let Some(k) = on_path.iter().position(|&n| n == to) {
                    let cyc: Vec<&str> = on_path[k..].to_vec();
                    let places: Vec<String> = cyc
                        .iter()
                        .zip(cyc.iter().cycle().skip(1))
                        .map(|(a, b)| {
                            let at = &edges[&((*parent).clone(), a.to_string(), b.to_string())];
                            format!("{a} -> {b}: {}", at.join(", "))
                        })
                        .collect();
                    let name = if parent.is_empty() {
                        "crate".to_string()
                    } else {
                        parent.join("::")
                    };
                    found.push(format!(
                        "cycle in `{name}`: {} -> {}\n  {}",
                        cyc.join(" -> "),
                        to,
                        places.join("\n  ")
                    ));
                } else if !done.contains(to) {
                    on_path.push(to);
                    stack.push((to, 0));
                }
            }
        }
    }
    found.sort();
    found.dedup();
    found
}

#[test]
fn house_layers_hold_no_cycles_and_no_overlong_files() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let findings = house_findings(&src);
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

/// A tree written under the test's scratch directory.
fn tree(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&root);
    for (p, text) in files {
        let f = root.join(p);
        std::fs::create_dir_all(f.parent().unwrap()).unwrap();
        std::fs::write(f, text).unwrap();
    }
    root
}

#[test]
fn house_checker_fails_on_a_planted_upward_reference_and_a_cycle() {
    let src = tree(
        "house-planted",
        &[
            ("lib.rs", "pub mod robot;\npub mod scene;\npub mod plan;\n"),
            ("robot/mod.rs", "mod a;\nmod b;\n"),
            // Line 2 points up: robot is below plan.
            (
                "robot/a.rs",
                "use super::b::X;\nuse crate::plan::Planner;\n",
            ),
            ("robot/b.rs", "pub struct X;\nuse super::a;\n"),
            (
                "scene/mod.rs",
                "use crate::robot::X;\nuse crate::scene::Y;\n",
            ),
            (
                "plan/mod.rs",
                "use crate::{robot, scene::Y};\npub struct Planner;\n",
            ),
        ],
    );
    let f = house_findings(&src);
    assert!(
        f.contains(&"src/robot/a.rs:2: `robot` refers up to `plan`".to_string()),
        "{f:#?}"
    );
    assert!(
        f.iter()
            .any(|l| l.starts_with("cycle in `robot`: a -> b -> a")
                && l.contains("a -> b: src/robot/a.rs:1")
                && l.contains("b -> a: src/robot/b.rs:2")),
        "{f:#?}"
    );
    // With plan's own (downward) use of robot, the upward reference closes a cycle.
    assert!(
        f.iter()
            .any(|l| l.starts_with("cycle in `crate`: plan -> robot -> plan")),
        "{f:#?}"
    );
    // scene -> robot and plan -> scene point down: nothing else is found.
    assert_eq!(f.len(), 3, "{f:#?}");

    let sideways = tree(
        "house-sideways",
        &[
            ("robot/mod.rs", "use crate::graph::Csr;\n"),
            ("graph/mod.rs", "pub struct Csr;\n"),
        ],
    );
    assert_eq!(
        house_findings(&sideways),
        ["src/robot/mod.rs:1: `robot` refers sideways to `graph`"]
    );
}

#[test]
fn house_scanner_sees_through_comments_strings_and_tests() {
    let text = r##"
//! crate::a in a doc comment
use crate::{b::X, c};
use super::super::d::Y;
/* crate::e /* nested crate::e */ */
const S: &str = "crate::f";
const R: &str = r#"crate::g"#;
fn h<'a>(x: &'a u8) -> [char; 2] { let _ = crate::h::f(x); ['{', '\''] }
#[cfg(test)]
mod tests {
    use crate::i;
}
"##;
    let mut code = code_only(text);
    let test_line = strip_test_items(&mut code);
    assert_eq!(test_line, Some(9));
    let module: Vec<String> = ["p", "q"].map(String::from).to_vec();
    let firsts: Vec<String> = paths(&code, &module)
        .into_iter()
        .map(|(p, _)| p.join("::"))
        .collect();
    assert_eq!(firsts, ["b::X", "c", "d::Y", "h::f"]);
    // Three modules deep, `super::super` stays below the crate root.
    let module: Vec<String> = ["p", "q", "r"].map(String::from).to_vec();
    let firsts: Vec<String> = paths(&code, &module)
        .into_iter()
        .map(|(p, _)| p.join("::"))
        .collect();
    assert_eq!(firsts, ["b::X", "c", "p::d::Y", "h::f"]);
}
