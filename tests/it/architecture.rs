//! The boundaries of the workspace, checked from the sources and `cargo tree`: the core
//! crate has no path to a graphics, window or plotting crate; the renderer reads nothing of
//! the core but its snapshot types; the modules of every crate form no import cycle.
//! (docs/architecture.md draws the graph these tests hold.)

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The `.rs` files under `dir`, recursively, with their text.
fn sources(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        for entry in entries {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&path)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                out.push((path, text));
            }
        }
    }
    out
}

/// The code of a line without its comment (`//`, `///`, `//!`).
fn code(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

/// The names that follow `prefix` (e.g. `crate::`) in code, e.g. `solver` of
/// `crate::solver::DtMode`.
fn paths_after<'a>(text: &'a str, prefix: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = code(line);
        let mut rest = line;
        while let Some(i) = rest.find(prefix) {
            let before = rest[..i].chars().next_back();
            rest = &rest[i + prefix.len()..];
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            let name: &str = rest
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()
                .unwrap_or("");
            if !name.is_empty() {
                out.push(name);
            }
        }
    }
    out
}

/// Top-level module → the top-level modules it names through `crate::` (or `super::` at the
/// top level), for the crate whose
/// sources are under `src` (`lib.rs` and `main.rs` are the roots and left out).
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (path, text) in sources(src) {
        let rel = path.strip_prefix(src).expect("under src");
        let first = rel
            .components()
            .next()
            .expect("a file")
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if first == "lib" || first == "main" {
            continue;
        }
        // In `foo.rs` and `foo/mod.rs`, `super::` is the crate root.
        let top_file = rel.components().count() == 1
            || rel.ends_with("mod.rs") && rel.components().count() == 2;
        let mut names = paths_after(&text, "crate::");
        if top_file {
            names.extend(paths_after(&text, "super::"));
        }
        let deps = graph.entry(first.clone()).or_default();
        for m in names {
            if m != first {
                deps.insert(m.to_string());
            }
        }
    }
    graph
}

/// A cycle of `graph` as its modules in order, if there is one.
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(node) {
            Some(2) => return None,
            Some(1) => {
                let start = stack.iter().position(|n| n == node).unwrap_or(0);
                let mut cycle = stack[start..].to_vec();
                cycle.push(node.to_string());
                return Some(cycle);
            }
            _ => {}
        }
        state.insert(node.to_string(), 1);
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(c) = visit(next, graph, state, stack) {
                return Some(c);
            }
        }
        stack.pop();
        state.insert(node.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for node in graph.keys() {
        let mut stack = Vec::new();
        if let Some(c) = visit(node, graph, &mut state, &mut stack) {
            return Some(c);
        }
    }
    None
}

#[test]
fn the_modules_of_every_crate_form_no_import_cycle() {
    for src in ["crates/hockle-core/src", "crates/hockle-render/src", "src"] {
        let graph = module_graph(&repo().join(src));
        assert!(graph.len() >= 3, "{src}: modules found {graph:?}");
        if let Some(cycle) = find_cycle(&graph) {
            panic!("{src}: import cycle {}", cycle.join(" → "));
        }
    }
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    assert_eq!(find_cycle(&g), None);
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(
        find_cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}

#[test]
fn the_renderer_reads_only_the_snapshot_types_of_the_core() {
    let mut seen = 0;
    for (path, text) in sources(&repo().join("crates/hockle-render/src")) {
        for m in paths_after(&text, "hockle_core::") {
            seen += 1;
            assert_eq!(
                m,
                "snapshot",
                "{} uses hockle_core::{m}: the renderer may read snapshots only",
                path.display()
            );
        }
    }
    assert!(seen > 0, "the renderer reads the core's snapshots");
}

/// The packages `cargo tree` lists for `package` with the given edge kinds (e.g.
/// `normal,build`): everything a build of that package compiles.
fn tree(package: &str, edges: &str) -> BTreeSet<String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(repo())
        .args(["tree", "--offline", "-p", package, "-e", edges])
        .args(["--prefix", "none", "--format", "{p}"])
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split(' ').next())
        .filter(|n| !n.is_empty())
        .map(str::to_string)
        .collect()
}

#[test]
fn the_core_has_no_path_to_a_graphics_window_or_plotting_crate() {
    let core = tree("hockle-core", "normal,build");
    assert!(core.contains("nalgebra"), "{core:?}");
    let render = tree("hockle-render", "normal,build");
    assert!(
        render.contains("wgpu"),
        "the check sees the renderer's wgpu"
    );
    for banned in [
        "wgpu",
        "winit",
        "image",
        "plotters",
        "glam",
        "hockle-render",
    ] {
        assert!(!core.contains(banned), "hockle-core reaches {banned}");
    }
    if let Some(egui) = core.iter().find(|p| p.starts_with("egui")) {
        panic!("hockle-core reaches {egui}");
    }
}
