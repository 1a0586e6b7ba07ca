//! House rules of `src/`, checked on the source text:
//! - no two top-level modules refer to each other (`crate::a` in `b` and
//!   `crate::b` in `a`): the modules form layers, and a cycle means a type or
//!   an algorithm sits in the wrong one;
//! - no file has more than [`MAX_LINES`] lines before its test module: a
//!   longer file holds more than one capability.
//!
//! References are `crate::<module>` paths (also in `use crate::{a, b}`
//! groups, and `super::` chains that climb to the crate root) outside
//! comments, string literals and `#[cfg(test)]` items.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most lines a file of `src/` may have before its `#[cfg(test)]` module.
const MAX_LINES: usize = 700;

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

/// The crate-root names a file's code refers to, with the line of each use.
/// `depth`: how many modules deep the file is (`src/plan/mod.rs` 1,
/// `src/plan/labels.rs` 2), so that `super::` chains reaching the root count.
fn root_refs(code: &[u8], depth: usize) -> Vec<(String, usize)> {
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut refs = Vec::new();
    let mut i = 0;
    while i < code.len() {
        let at_word = i == 0 || !ident(code[i - 1]);
        let mut j = i;
        let mut supers = 0;
        if at_word && code[i..].starts_with(b"crate::") {
            j += b"crate::".len();
        } else if at_word && code[i..].starts_with(b"super::") {
            while code[j..].starts_with(b"super::") {
                supers += 1;
                j += b"super::".len();
            }
            if supers < depth {
                i = j;
                continue;
            }
        } else {
            i += 1;
            continue;
        }
        let line = line_of(code, i);
        if code.get(j) == Some(&b'{') {
            // `crate::{a::x, b}`: the first name of each top-level element.
            let mut k = j + 1;
            let mut nest = 0;
            let mut expect_name = true;
            while k < code.len() {
                match code[k] {
                    b'{' => nest += 1,
                    b'}' if nest == 0 => break,
                    b'}' => nest -= 1,
                    b',' if nest == 0 => expect_name = true,
                    c if expect_name && ident(c) => {
                        let (name, end) = ident_at(code, k);
                        refs.push((name, line));
                        expect_name = false;
                        k = end;
                        continue;
                    }
                    _ => {}
                }
                k += 1;
            }
            i = k;
        } else {
            let (name, end) = ident_at(code, j);
            refs.push((name, line));
            i = end;
        }
    }
    refs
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

/// How many modules deep `rel` (relative to `src/`) is: `plan/mod.rs` 1,
/// `plan/labels.rs` 2, `graph/file/write.rs` 3.
fn module_depth(rel: &Path) -> usize {
    let parts = rel.components().count();
    if rel.file_name().is_some_and(|n| n == "mod.rs") {
        parts - 1
    } else {
        parts
    }
}

#[test]
fn house_no_module_cycles_and_no_overlong_files() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    // The top-level modules: directories and files of `src/` beside the crate roots.
    let mut top: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() || p.extension().is_some_and(|x| x == "rs"))
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .filter(|n| n != "lib" && n != "main")
        .collect();
    top.sort();
    assert!(top.len() > 5, "found only {top:?} in {}", src.display());

    // (from, to) → the places `from` refers to `to`.
    let mut deps: BTreeMap<(String, String), Vec<String>> = BTreeMap::new();
    let mut long = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let text = std::fs::read_to_string(f).unwrap();
        let mut code = code_only(&text);
        let test_mod = strip_test_items(&mut code);
        let lines = match test_mod {
            Some(l) => l - 1,
            None => text.lines().count(),
        };
        if lines > MAX_LINES {
            long.push(format!("src/{}: {lines} lines", rel.display()));
        }
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" {
            continue;
        }
        for (name, line) in root_refs(&code, module_depth(rel)) {
            if name != module && top.contains(&name) {
                deps.entry((module.clone(), name))
                    .or_default()
                    .push(format!("src/{}:{line}", rel.display()));
            }
        }
    }

    let mut cycles = Vec::new();
    for ((a, b), here) in &deps {
        if a < b {
            if let Some(back) = deps.get(&(b.clone(), a.clone())) {
                cycles.push(format!(
                    "{a} <-> {b}\n  {a} -> {b}: {}\n  {b} -> {a}: {}",
                    here.join(", "),
                    back.join(", ")
                ));
            }
        }
    }
    let mut report = String::new();
    if !cycles.is_empty() {
        report += &format!(
            "top-level modules that refer to each other:\n{}\n",
            cycles.join("\n")
        );
    }
    if !long.is_empty() {
        report += &format!(
            "files over {MAX_LINES} lines before their tests:\n  {}\n",
            long.join("\n  ")
        );
    }
    assert!(report.is_empty(), "{report}");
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
    let names: Vec<String> = root_refs(&code, 2).into_iter().map(|r| r.0).collect();
    assert_eq!(names, ["b", "c", "d", "h"]);
    // Three modules deep, `super::super` stays below the crate root.
    let names: Vec<String> = root_refs(&code, 3).into_iter().map(|r| r.0).collect();
    assert_eq!(names, ["b", "c", "h"]);
}
