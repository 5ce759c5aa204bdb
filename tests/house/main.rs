//! The house rules, checked on the source as text: every import points down the layer order
//! that ARCHITECTURE.md states (an upward `use crate::…` fails with its file and line), no two
//! files import each other in a circle, every file in `src/` begins with a module doc that says
//! what it owns, and none is longer than 900 lines.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const MAX_LINES: usize = 900;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The layers of ARCHITECTURE.md's "Layers" section, bottom first: the first backquoted name
/// of each numbered line.
fn layers() -> Vec<String> {
    let text = std::fs::read_to_string(root().join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let section = text
        .split("\n## ")
        .find(|s| s.starts_with("Layers"))
        .expect("ARCHITECTURE.md has a `## Layers` section");
    let layers: Vec<String> = section
        .lines()
        .filter(|l| {
            l.trim_start()
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit())
        })
        .filter_map(|l| l.split('`').nth(1).map(str::to_string))
        .collect();
    assert!(layers.len() > 5, "too few layers parsed: {layers:?}");
    layers
}

/// The module path of a file under `src/` (`robot::urdf`, `sim::rapier`); the binary's files
/// are the layer `bin`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let relative = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    if parts.first().is_some_and(|p| p == "bin") {
        return vec!["bin".to_string()];
    }
    parts
}

/// The code of a line: without its `//` comment (string literals holding `//` are rare in
/// imports, and a doc or comment line is dropped whole).
fn code_of(line: &str) -> &str {
    let trimmed = line.trim_start();
    if trimmed.starts_with("//") {
        return "";
    }
    match line.find("//") {
        Some(i) if !line[..i].contains('"') => &line[..i],
        _ => line,
    }
}

/// The crate paths a file names (`crate::a::b…`, the items of `crate::{a::b, c}` and, resolved,
/// `super::…`), with the line each is on. `pub use` lines of a `mod.rs` or `lib.rs` re-export
/// the folder's own files and are its facade, not a dependency. Test modules (`#[cfg(test)]`
/// to the end) are skipped.
fn imports(src: &Path, file: &Path) -> Vec<(usize, Vec<String>)> {
    let text = std::fs::read_to_string(file).expect("source");
    let module = module_of(src, file);
    let is_facade = file
        .file_name()
        .is_some_and(|n| n == "mod.rs" || n == "lib.rs");
    let crate_prefix = if module == ["bin"] {
        "teleassist::"
    } else {
        "crate::"
    };
    // The code, comments and facade re-exports blanked, one entry per line.
    let mut code: Vec<String> = Vec::new();
    let mut in_pub_use = false;
    for raw in text.lines() {
        if raw.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let line = code_of(raw);
        let trimmed = line.trim_start();
        let re_export = ["pub use ", "pub(crate) use ", "pub(super) use "]
            .iter()
            .any(|p| trimmed.starts_with(p));
        if (is_facade && re_export) || in_pub_use {
            in_pub_use = !trimmed.contains(';');
            code.push(String::new());
            continue;
        }
        code.push(line.to_string());
    }
    let joined = code.join("\n");
    let line_at = |offset: usize| joined[..offset].matches('\n').count() + 1;
    let mut found = Vec::new();
    let mut search = 0;
    while let Some(i) = joined[search..].find(crate_prefix) {
        let start = search + i;
        search = start + crate_prefix.len();
        let before = joined[..start].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let after = &joined[search..];
        if let Some(group) = after.strip_prefix('{') {
            // `crate::{a::b, c::{d, e}}`: the first segment of each top-level item.
            let mut depth = 0;
            let mut item = String::new();
            let mut consumed = 0;
            for c in group.chars() {
                consumed += c.len_utf8();
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        push_item(&mut found, line_at(search + consumed), &item);
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 {
                    item.push(c);
                }
            }
            push_item(&mut found, line_at(search + consumed), &item);
            continue;
        }
        let path: Vec<String> = after
            .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .next()
            .unwrap_or("")
            .split("::")
            .filter(|s| !s.is_empty())
            .map(str::to_string)
            .collect();
        if !path.is_empty() {
            found.push((line_at(start), path));
        }
    }
    for (index, line) in code.iter().enumerate() {
        let trimmed = line.trim_start();
        let Some(after) = [
            "use super::",
            "pub(crate) use super::",
            "pub(super) use super::",
        ]
        .iter()
        .find_map(|p| trimmed.strip_prefix(p)) else {
            continue;
        };
        let mut base = module.clone();
        // A file `a/b.rs` is module a::b: its `super` is `a`. A `mod.rs` is the folder.
        base.pop();
        let mut after = after;
        while let Some(rest) = after.strip_prefix("super::") {
            base.pop();
            after = rest;
        }
        let first = after
            .split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("");
        let mut path = base;
        if !first.is_empty() {
            path.push(first.to_string());
        }
        found.push((index + 1, path));
    }
    found
}

/// One item of a `crate::{…}` group as a path (`a::b` of `a::b::{c, d}`).
fn push_item(found: &mut Vec<(usize, Vec<String>)>, line: usize, item: &str) {
    let path: Vec<String> = item
        .trim()
        .split("::")
        .map(|s| s.trim().to_string())
        .take_while(|s| !s.is_empty() && s.chars().all(|c| c.is_alphanumeric() || c == '_'))
        .collect();
    if !path.is_empty() {
        found.push((line, path));
    }
}

/// The file a module path names, if it is one of ours (`a::b::Item` → `a/b.rs`, else `a.rs`).
fn file_of(src: &Path, path: &[String]) -> Option<PathBuf> {
    for n in (1..=path.len()).rev() {
        let dir = path[..n].iter().fold(src.to_path_buf(), |p, s| p.join(s));
        let as_file = dir.with_extension("rs");
        if as_file.is_file() {
            return Some(as_file);
        }
        let as_folder = dir.join("mod.rs");
        if as_folder.is_file() {
            return Some(as_folder);
        }
    }
    None
}

#[test]
fn imports_point_down_the_layer_order_of_architecture_md() {
    let src = root().join("src");
    let order = layers();
    let rank = |name: &str| order.iter().position(|l| l == name);
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut violations = Vec::new();
    for file in &files {
        let module = module_of(&src, file);
        let Some(own) = module.first() else {
            continue;
        };
        let Some(own_rank) = rank(own) else {
            violations.push(format!(
                "{}: module `{own}` is not in ARCHITECTURE.md's layers",
                file.display()
            ));
            continue;
        };
        for (line, path) in imports(&src, file) {
            let target = &path[0];
            if target == own {
                continue;
            }
            match rank(target) {
                Some(r) if r < own_rank => {}
                Some(_) => violations.push(format!(
                    "{}:{line}: `{own}` imports `{target}`, which is not below it",
                    file.display()
                )),
                None => {}
            }
        }
    }
    assert!(
        violations.is_empty(),
        "imports against the layer order:\n{}",
        violations.join("\n")
    );
}

#[test]
fn no_files_import_each_other_in_a_circle() {
    let src = root().join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut edges: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    for file in &files {
        if module_of(&src, file) == ["bin"] {
            continue;
        }
        let targets = edges.entry(file.clone()).or_default();
        for (_, path) in imports(&src, file) {
            if let Some(target) = file_of(&src, &path).filter(|t| t != file) {
                targets.insert(target);
            }
        }
    }
    // A file on a circle reaches itself.
    let mut circles = Vec::new();
    for start in edges.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<&PathBuf> = edges[start].iter().collect();
        while let Some(next) = stack.pop() {
            if next == start {
                circles.push(start.display().to_string());
                break;
            }
            if seen.insert(next.clone()) {
                stack.extend(edges.get(next).into_iter().flatten());
            }
        }
    }
    assert!(
        circles.is_empty(),
        "files on an import circle:\n{}",
        circles.join("\n")
    );
}

#[test]
fn every_source_file_says_what_it_owns_and_stays_short() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut problems = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("source");
        if !text.starts_with("//!") {
            problems.push(format!(
                "{}: no module doc (`//!`) at the top",
                file.display()
            ));
        }
        let lines = text.lines().count();
        if lines > MAX_LINES {
            problems.push(format!(
                "{}: {lines} lines, more than {MAX_LINES}",
                file.display()
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
