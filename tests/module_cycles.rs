//! No import circle in the tree: within each crate, no module reaches itself through the modules it
//! names (`crate::a::b`, `super::x`, `self::y`, `use a::{b, c}` included). Unit-test modules and
//! `tests.rs` files are left out: a test may use what it tests.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The source folders of the workspace's crates.
const CRATES: [&str; 9] = [
    "mmm/src",
    "converters/src",
    "fit/src",
    "robots/src",
    "handover/src",
    "batch/src",
    "view/src",
    "python/src",
    "src",
];

type Module = Vec<String>;

fn rust_files(dir: &Path, found: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            rust_files(&path, found);
        } else if path.extension().is_some_and(|e| e == "rs")
            && path.file_name().is_some_and(|n| n != "tests.rs")
        {
            found.push(path);
        }
    }
}

/// `a/b.rs` and `a/b/mod.rs` are `["a", "b"]`; `lib.rs` and `main.rs` the crate root `[]`.
fn module_of(root: &Path, file: &Path) -> Module {
    let relative = file.strip_prefix(root).expect("below its root");
    let mut parts: Module = relative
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

/// The code of a file without comment lines and without its unit-test module.
fn code_of(text: &str) -> String {
    let cut = text.find("#[cfg(test)]\nmod tests").unwrap_or(text.len());
    text[..cut]
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Every path of `code` that starts with `crate`, `super` or `self`, braces expanded.
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let chars: Vec<char> = code.chars().collect();
    let mut paths = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let starts_word = i == 0 || !is_ident(chars[i - 1]);
        let rest: String = chars[i..chars.len().min(i + 7)].iter().collect();
        let keyword = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|k| rest.starts_with(k));
        match keyword {
            Some(_) if starts_word => i = path_at(&chars, i, Vec::new(), &mut paths),
            _ => i += 1,
        }
    }
    paths
}

/// Reads the path starting at `i` (after the segments in `prefix`), pushing every full path it
/// spells into `paths`; returns the index after it.
fn path_at(
    chars: &[char],
    mut i: usize,
    mut prefix: Vec<String>,
    paths: &mut Vec<Vec<String>>,
) -> usize {
    loop {
        let start = i;
        while i < chars.len() && is_ident(chars[i]) {
            i += 1;
        }
        if i > start {
            prefix.push(chars[start..i].iter().collect());
        }
        let double_colon = chars.get(i) == Some(&':') && chars.get(i + 1) == Some(&':');
        if !double_colon {
            paths.push(prefix);
            return i;
        }
        i += 2;
        if chars.get(i) == Some(&'{') {
            i += 1;
            while i < chars.len() && chars[i] != '}' {
                if chars[i] == ',' || chars[i].is_whitespace() {
                    i += 1;
                    continue;
                }
                let before = i;
                i = path_at(chars, i, prefix.clone(), paths);
                // Skip `as name` and anything the parser does not read.
                while i < chars.len() && chars[i] != ',' && chars[i] != '}' {
                    i += 1;
                }
                if i == before {
                    i += 1;
                }
            }
            return i + 1;
        }
    }
}

/// The module a path names: the longest known module its segments lead to from `from`.
fn target_of(from: &Module, path: &[String], modules: &BTreeSet<Module>) -> Option<Module> {
    let mut base: Module = match path.first().map(String::as_str) {
        Some("crate") => Vec::new(),
        Some("self") => from.clone(),
        Some("super") => from.clone(),
        _ => return None,
    };
    let mut rest = &path[1..];
    if path[0] == "super" {
        base.pop();
        while rest.first().map(String::as_str) == Some("super") {
            base.pop();
            rest = &rest[1..];
        }
    }
    let mut candidate = base;
    candidate.extend(rest.iter().cloned());
    (1..=candidate.len())
        .rev()
        .map(|k| candidate[..k].to_vec())
        .find(|m| modules.contains(m))
}

fn graph_of(root: &Path) -> BTreeMap<Module, BTreeSet<Module>> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
    let sources: Vec<(Module, String)> = files
        .iter()
        .map(|f| {
            (
                module_of(root, f),
                code_of(&std::fs::read_to_string(f).expect("readable")),
            )
        })
        .collect();
    let modules: BTreeSet<Module> = sources.iter().map(|(m, _)| m.clone()).collect();
    let mut graph = BTreeMap::new();
    for (module, code) in &sources {
        let edges: BTreeSet<Module> = paths_in(code)
            .iter()
            .filter_map(|p| target_of(module, p, &modules))
            // A module may name itself and its ancestors (their items are in scope anyway).
            .filter(|t| !module.starts_with(t))
            .collect();
        graph.insert(module.clone(), edges);
    }
    graph
}

/// A cycle through `start`, if the graph has one (depth-first, the path kept).
fn cycle_from(
    graph: &BTreeMap<Module, BTreeSet<Module>>,
    node: &Module,
    path: &mut Vec<Module>,
    done: &mut BTreeSet<Module>,
) -> Option<Vec<Module>> {
    if let Some(at) = path.iter().position(|m| m == node) {
        return Some(path[at..].to_vec());
    }
    if done.contains(node) {
        return None;
    }
    path.push(node.clone());
    for next in graph.get(node).into_iter().flatten() {
        if let Some(cycle) = cycle_from(graph, next, path, done) {
            return Some(cycle);
        }
    }
    path.pop();
    done.insert(node.clone());
    None
}

#[test]
fn no_module_imports_a_module_that_imports_it_back() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut edges = 0;
    for dir in CRATES {
        let graph = graph_of(&workspace.join(dir));
        edges += graph.values().map(BTreeSet::len).sum::<usize>();
        let mut done = BTreeSet::new();
        for node in graph.keys() {
            if let Some(cycle) = cycle_from(&graph, node, &mut Vec::new(), &mut done) {
                let names: Vec<String> = cycle.iter().map(|m| m.join("::")).collect();
                panic!("{dir}: import circle {}", names.join(" → "));
            }
        }
    }
    // The walk found the tree (a wrong root would pass with no edges at all).
    assert!(edges > 100, "only {edges} imports between modules found");
}

#[test]
fn paths_are_read_with_their_braces() {
    let code = "use super::{a, b::{c, d as e}};\nlet x = crate::f::g(1);\n// crate::h\n";
    let paths: Vec<String> = paths_in(&code_of(code))
        .iter()
        .map(|p| p.join("::"))
        .collect();
    assert_eq!(
        paths,
        ["super::a", "super::b::c", "super::b::d", "crate::f::g"]
    );
}
