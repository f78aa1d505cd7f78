//! Modules import one way: in every crate of the workspace, no top-level module of `src/`
//! reaches another that reaches it back (directly or around a longer loop). A module's
//! references are the `crate::<module>` paths in its non-test code (doc links included),
//! and the `crate::<Name>` paths of names that `lib.rs` re-exports from a module
//! (`pub use errors::ConfigError;` makes `crate::ConfigError` a reference to `errors`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every crate of the workspace: the application, each folder of `crates/` and of `examples/`
/// with a `Cargo.toml` and a `src/`.
fn crates(root: &Path) -> Vec<PathBuf> {
    let mut out = vec![root.to_path_buf()];
    for parent in ["crates", "examples"] {
        let mut dirs: Vec<PathBuf> = std::fs::read_dir(root.join(parent))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.join("Cargo.toml").is_file() && p.join("src").is_dir())
            .collect();
        dirs.sort();
        out.extend(dirs);
    }
    out
}

/// The names `lib.rs` re-exports from its own modules: `pub use errors::{ConfigError, X};`
/// maps `ConfigError` and `X` to `errors`.
fn reexports(lib: &str, modules: &BTreeSet<String>) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for stmt in lib.split(';') {
        let stmt = stmt.trim();
        let Some(rest) = stmt
            .strip_prefix("pub use ")
            .or_else(|| stmt.strip_prefix("use "))
        else {
            continue;
        };
        let rest = rest
            .trim_start_matches("crate::")
            .trim_start_matches("self::");
        let Some((module, names)) = rest.split_once("::") else {
            continue;
        };
        if !modules.contains(module) {
            continue;
        }
        for name in names.trim_matches(|c| c == '{' || c == '}').split(',') {
            let name = name.split(" as ").last().unwrap().trim();
            let name = name.rsplit("::").next().unwrap();
            if !name.is_empty() && name != "*" {
                out.insert(name.to_string(), module.to_string());
            }
        }
    }
    out
}

/// The identifiers a `crate::` path starts with at byte `i` of `code` (after `crate::`):
/// one, or each of a `crate::{a, b::c}` group.
fn crate_paths(code: &str, i: usize) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let rest = &code[i..];
    if let Some(group) = rest.strip_prefix('{') {
        let end = group.find('}').unwrap_or(group.len());
        group[..end].split(',').map(ident).collect()
    } else {
        vec![ident(rest)]
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The top-level modules of `src/` and the other top-level modules each one names.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in &files {
        let rel = file.strip_prefix(src).unwrap();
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
        let text = std::fs::read_to_string(file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let deps = graph.entry(module.clone()).or_default();
        for (i, _) in code.match_indices("crate::") {
            for name in crate_paths(code, i + 7) {
                if name != module {
                    deps.insert(name);
                }
            }
        }
    }
    let names: BTreeSet<String> = graph.keys().cloned().collect();
    let lib = std::fs::read_to_string(src.join("lib.rs"))
        .or_else(|_| std::fs::read_to_string(src.join("main.rs")))
        .unwrap_or_default();
    let through_lib = reexports(&lib, &names);
    for (module, deps) in graph.iter_mut() {
        let resolved: BTreeSet<String> = deps
            .iter()
            .filter_map(|d| {
                if names.contains(d) {
                    Some(d.clone())
                } else {
                    through_lib.get(d).cloned()
                }
            })
            .filter(|d| d != module)
            .collect();
        *deps = resolved;
    }
    graph
}

/// A loop through `start`, if there is one.
fn cycle_through(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    let mut stack = vec![(start.to_string(), vec![start.to_string()])];
    let mut seen = BTreeSet::new();
    while let Some((node, path)) = stack.pop() {
        for next in &graph[&node] {
            if next == start {
                let mut cycle = path.clone();
                cycle.push(next.clone());
                return Some(cycle);
            }
            if seen.insert(next.clone()) {
                let mut p = path.clone();
                p.push(next.clone());
                stack.push((next.clone(), p));
            }
        }
    }
    None
}

#[test]
fn no_crate_has_an_import_cycle_between_its_top_level_modules() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let all = crates(root);
    for listed in [
        "crates/config",
        "crates/sim",
        "crates/experiment",
        "crates/ipc",
        "crates/identify",
    ] {
        assert!(all.contains(&root.join(listed)), "{listed} is checked");
    }
    let mut cycles = Vec::new();
    for krate in &all {
        let graph = module_graph(&krate.join("src"));
        for module in graph.keys() {
            if let Some(cycle) = cycle_through(&graph, module) {
                cycles.push(format!("{}: {}", krate.display(), cycle.join(" -> ")));
                break;
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "modules import each other:\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.insert("a".into(), ["b".to_string()].into());
    g.insert("b".into(), ["c".to_string()].into());
    g.insert("c".into(), ["a".to_string()].into());
    g.insert("d".into(), ["a".to_string()].into());
    assert_eq!(cycle_through(&g, "a").unwrap(), ["a", "b", "c", "a"]);
    assert!(cycle_through(&g, "d").is_none());
}

#[test]
fn a_loop_through_a_lib_reexport_is_seen() {
    let modules: BTreeSet<String> = ["errors", "input"].map(String::from).into();
    let map = reexports(
        "mod errors;\npub use errors::{ConfigError, step_time as st};\n",
        &modules,
    );
    assert_eq!(map["ConfigError"], "errors");
    assert_eq!(map["st"], "errors");
    let code = "use crate::{ConfigError, input::read};";
    let i = code.find("crate::").unwrap() + 7;
    assert_eq!(crate_paths(code, i), ["ConfigError", "input"]);
}
