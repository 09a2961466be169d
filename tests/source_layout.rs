//! The source tree's shape, checked on every test run (issue 22): no import circle between the
//! files of a crate, no non-test `.rs` file over 700 lines, no function in `src/` over 100
//! lines. Rerun alone with `cargo test --release --test source_layout`.
//!
//! An import is a path that starts with `crate::` or `super::` (in a `use` or in code), to the
//! module file it names; a module's own children (`mod x;`, reached as `x::...`) are below it,
//! so a child may take from its parent with `super::`. The part of a file from its first
//! `#[cfg(test)]` on is test code and not read.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 700;
const MAX_FUNCTION_LINES: usize = 100;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every crate's `src` folder in the workspace (the root crate, `modelDescription`, `python`,
/// each `fmu/*`).
fn crate_sources() -> Vec<PathBuf> {
    let mut dirs = vec![root().join("src"), root().join("modelDescription/src"), root().join("python/src")];
    let mut fmus: Vec<PathBuf> =
        std::fs::read_dir(root().join("fmu")).unwrap().flatten().map(|e| e.path().join("src")).collect();
    fmus.sort();
    dirs.extend(fmus.into_iter().filter(|d| d.is_dir()));
    dirs
}

/// The `.rs` files below `dir`, without test modules (`tests.rs`, `tests/`).
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if path.file_stem().is_some_and(|n| n == "tests") {
            continue;
        }
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The text before the first `#[cfg(test)]`, without `//` comments.
fn non_test_code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    code.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The module path of a file in a crate's `src`: `master/importer.rs` is `[master, importer]`,
/// `master/mod.rs` `[master]`, `lib.rs` `[]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
        parts.pop();
    }
    parts
}

/// The paths after each `crate::` or `super::` in `code`, with `{a, b::c}` groups expanded,
/// as absolute module paths (the prefix resolved against `module`).
fn imported_paths(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let bytes = code.as_bytes();
    let mut paths = Vec::new();
    for prefix in ["crate::", "super::"] {
        let mut from = 0;
        while let Some(at) = code[from..].find(prefix).map(|i| i + from) {
            from = at + prefix.len();
            let word_start = at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
            if !word_start || (at >= 2 && &code[at - 2..at] == "::") {
                continue;
            }
            let base: Vec<String> =
                if prefix == "crate::" { Vec::new() } else { module[..module.len().saturating_sub(1)].to_vec() };
            expand(&code[from..], base, &mut paths);
        }
    }
    paths
}

/// Reads one path (or group) from the start of `rest`, appending the expanded paths to `out`.
fn expand(rest: &str, mut base: Vec<String>, out: &mut Vec<Vec<String>>) {
    let mut rest = rest.trim_start();
    loop {
        if let Some(group) = rest.strip_prefix('{') {
            let mut depth = 1;
            let end = group
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '{' => 1,
                        '}' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .map_or(group.len(), |(i, _)| i);
            let mut item_start = 0;
            let mut level = 0;
            for (i, c) in group[..end].char_indices().chain([(end, ',')]) {
                match c {
                    '{' => level += 1,
                    '}' => level -= 1,
                    ',' if level == 0 => {
                        expand(&group[item_start..i], base.clone(), out);
                        item_start = i + 1;
                    }
                    _ => {}
                }
            }
            return;
        }
        let len = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
        if len == 0 {
            out.push(base);
            return;
        }
        let word = &rest[..len];
        if word == "super" {
            base.pop();
        } else if word != "self" {
            base.push(word.to_string());
        }
        rest = &rest[len..];
        match rest.strip_prefix("::") {
            Some(more) => rest = more.trim_start(),
            None => {
                out.push(base);
                return;
            }
        }
    }
}

/// For each file of the crate at `src`, the other files of the crate it imports from.
fn import_graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeMap<Vec<String>, PathBuf> = files.iter().map(|f| (module_of(src, f), f.clone())).collect();
    let mut graph = BTreeMap::new();
    for (module, file) in &modules {
        let mut targets = BTreeSet::new();
        for path in imported_paths(&non_test_code(file), module) {
            // The longest prefix of the path that is a module file of this crate.
            let target = (0..=path.len()).rev().find_map(|n| modules.get(&path[..n]));
            if let Some(t) = target.filter(|t| *t != file) {
                targets.insert(t.clone());
            }
        }
        graph.insert(file.clone(), targets);
    }
    graph
}

/// A circle in `graph`, as the files along it, if there is one.
fn find_circle(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Option<Vec<PathBuf>> {
    fn visit<'a>(
        node: &'a PathBuf,
        graph: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        done: &mut BTreeSet<&'a PathBuf>,
        stack: &mut Vec<&'a PathBuf>,
    ) -> Option<Vec<PathBuf>> {
        if let Some(i) = stack.iter().position(|n| *n == node) {
            return Some(stack[i..].iter().map(|p| (*p).clone()).chain([node.clone()]).collect());
        }
        if !done.insert(node) {
            return None;
        }
        stack.push(node);
        for next in &graph[node] {
            if let Some(circle) = visit(next, graph, done, stack) {
                return Some(circle);
            }
        }
        stack.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph.keys().find_map(|n| visit(n, graph, &mut done, &mut Vec::new()))
}

fn shown(path: &Path) -> String {
    path.strip_prefix(root()).unwrap_or(path).display().to_string()
}

#[test]
fn no_crate_has_an_import_circle() {
    for src in crate_sources() {
        let graph = import_graph(&src);
        assert!(!graph.is_empty(), "{}: no .rs files", shown(&src));
        if let Some(circle) = find_circle(&graph) {
            let names: Vec<String> = circle.iter().map(|p| shown(p)).collect();
            panic!("import circle: {}", names.join(" -> "));
        }
    }
}

#[test]
fn the_circle_finder_finds_a_circle_and_reads_groups() {
    let module = vec!["master".to_string(), "run".to_string()];
    let paths = imported_paths("use super::{api::Prepared, ssd::{Method, SSD_NAME}};\nx = crate::a::b(1);", &module);
    let expected: Vec<Vec<&str>> = vec![
        vec!["a", "b"],
        vec!["master", "api", "Prepared"],
        vec!["master", "ssd", "Method"],
        vec!["master", "ssd", "SSD_NAME"],
    ];
    let mut got: Vec<Vec<&str>> = paths.iter().map(|p| p.iter().map(String::as_str).collect()).collect();
    got.sort();
    assert_eq!(got, expected);
    let (a, b, c) = (PathBuf::from("a.rs"), PathBuf::from("b.rs"), PathBuf::from("c.rs"));
    let mut graph = BTreeMap::from([
        (a.clone(), BTreeSet::from([b.clone()])),
        (b.clone(), BTreeSet::from([c.clone()])),
        (c.clone(), BTreeSet::new()),
    ]);
    assert_eq!(find_circle(&graph), None);
    graph.get_mut(&c).unwrap().insert(a.clone());
    assert_eq!(find_circle(&graph), Some(vec![a.clone(), b, c, a]));
}

#[test]
fn no_non_test_file_is_over_700_lines() {
    let mut files = Vec::new();
    for src in crate_sources() {
        rust_files(&src, &mut files);
    }
    let long: Vec<String> = files
        .iter()
        .map(|f| (f, non_test_code(f).lines().count()))
        .filter(|&(_, n)| n > MAX_FILE_LINES)
        .map(|(f, n)| format!("{} ({n} lines)", shown(f)))
        .collect();
    assert!(files.len() > 50, "{} files", files.len());
    assert!(long.is_empty(), "over {MAX_FILE_LINES} lines without tests: {long:?}");
}

#[test]
fn no_function_in_src_is_over_100_lines() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut long = Vec::new();
    for file in &files {
        let code = non_test_code(file);
        let lines: Vec<&str> = code.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let indent = &line[..line.len() - line.trim_start().len()];
            let head = line.trim_start();
            let is_fn = head.starts_with("fn ")
                || head.starts_with("pub fn ")
                || head.starts_with("pub(crate) fn ")
                || head.starts_with("pub(super) fn ")
                || head.contains(" extern \"C\" fn ");
            if !is_fn || line.trim_end().ends_with(';') {
                continue;
            }
            // rustfmt closes a body at the function's own indentation.
            let close = format!("{indent}}}");
            let end = lines[i..].iter().position(|l| *l == close).map_or(lines.len() - i, |n| n + 1);
            if end > MAX_FUNCTION_LINES {
                long.push(format!("{}:{} ({end} lines)", shown(file), i + 1));
            }
        }
    }
    assert!(long.is_empty(), "functions over {MAX_FUNCTION_LINES} lines: {long:?}");
}
