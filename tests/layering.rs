//! The library's layering, checked: every `crate::` reference in `src/` (the binary's `cli`
//! aside) goes to a module of the same or a lower layer, and no two modules of one layer import
//! each other, directly or through others. Layers, bottom to top: model < engines < backend
//! selection < jobs < rendering. A new module must be placed in [`LAYERS`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Top-level library modules by layer, bottom first.
const LAYERS: &[(&str, &[&str])] = &[
    (
        "model",
        &[
            "math",
            "exact_sum",
            "error",
            "philox",
            "design",
            "geometry",
            "kinematics",
            "error_model",
            "accuracy",
            "region",
            "collision",
            "constraints",
            "montecarlo",
            "exact",
            "paper",
            "io",
            "table",
            "cmaes",
            "error_groups",
            "tolerance",
            "position_error",
            "room",
            "task",
            "calibration",
        ],
    ),
    ("engines", &["engine", "fast", "gpu"]),
    ("backend", &["backend"]),
    (
        "jobs",
        &["optimise", "sweep", "bench", "workspace", "pareto"],
    ),
    ("rendering", &["plot"]),
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|(_, mods)| mods.contains(&module))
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

/// The top-level module a file of `src/` belongs to (None: lib.rs, main.rs, the binary's cli).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (!matches!(name.as_str(), "lib" | "main" | "cli")).then_some(name)
}

/// The top-level modules named by `crate::NAME` in `text` (comments and doc comments skipped).
fn references(text: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            let tail = &rest[at + "crate::".len()..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            // `use crate::{a, b}` lists several modules.
            if name.is_empty() && tail.starts_with('{') {
                let inner = &tail[1..tail.find('}').unwrap_or(tail.len())];
                for part in inner.split(',') {
                    let n: String = part
                        .trim()
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                        .collect();
                    if !n.is_empty() {
                        out.insert(n);
                    }
                }
            } else if !name.is_empty() {
                out.insert(name);
            }
            rest = tail;
        }
    }
    out
}

fn import_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in files {
        let Some(m) = module_of(&src, &f) else {
            continue;
        };
        let text = std::fs::read_to_string(&f).unwrap();
        let refs = graph.entry(m.clone()).or_default();
        for r in references(&text) {
            if r != m {
                refs.insert(r);
            }
        }
    }
    graph
}

#[test]
fn every_module_has_a_layer() {
    let graph = import_graph();
    let missing: Vec<&String> = graph.keys().filter(|m| layer_of(m).is_none()).collect();
    assert!(missing.is_empty(), "modules without a layer: {missing:?}");
}

#[test]
fn no_module_imports_a_higher_layer() {
    let mut bad = Vec::new();
    for (m, refs) in import_graph() {
        let Some(lm) = layer_of(&m) else { continue };
        for r in refs {
            if let Some(lr) = layer_of(&r) {
                if lr > lm {
                    bad.push(format!(
                        "{m} ({}) imports {r} ({})",
                        LAYERS[lm].0, LAYERS[lr].0
                    ));
                }
            }
        }
    }
    assert!(
        bad.is_empty(),
        "imports that go up a layer:\n{}",
        bad.join("\n")
    );
}

#[test]
fn no_import_circle() {
    let graph = import_graph();
    // Depth-first search for a back edge; report the circle it closes.
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = stack.iter().position(|s| s == m) {
            let mut circle = stack[at..].to_vec();
            circle.push(m.to_string());
            return Some(circle);
        }
        if done.contains(m) {
            return None;
        }
        stack.push(m.to_string());
        for r in graph.get(m).into_iter().flatten() {
            if graph.contains_key(r) {
                if let Some(c) = visit(r, graph, stack, done) {
                    return Some(c);
                }
            }
        }
        stack.pop();
        done.insert(m.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for m in graph.keys() {
        if let Some(c) = visit(m, &graph, &mut Vec::new(), &mut done) {
            panic!("import circle: {}", c.join(" -> "));
        }
    }
}

#[test]
fn the_checker_sees_references() {
    let r = references("use crate::{a, b::c};\nlet x = crate::gpu::X; // crate::plot\n");
    assert_eq!(
        r,
        ["a", "b", "gpu"]
            .into_iter()
            .map(String::from)
            .collect::<BTreeSet<_>>()
    );
}
