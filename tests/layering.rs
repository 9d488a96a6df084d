//! The library's layering, checked. The crates are the layers, bottom to top: `hsm-model` <
//! `hsm-engines` (the engines, then their backend selection) < `hsm-jobs` < `hsm-plot` < the
//! `hsm-gpu` facade and binary; the compiler enforces that a crate uses only the crates it
//! depends on, and this test that each depends only on lower ones. Within a crate, every
//! `crate::` reference goes to a module of the same or a lower layer (the engines' `backend`
//! sits above `engine`, `fast` and `gpu`), and no modules import each other in a circle. A new
//! module must be placed in [`LAYERS`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates by layer, bottom first, with their top-level modules by sub-layer.
const LAYERS: &[(&str, &[&[&str]])] = &[
    (
        "model",
        &[&[
            "math",
            "pair",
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
        ]],
    ),
    ("engines", &[&["engine", "fast", "gpu"], &["backend"]]),
    (
        "jobs",
        &[
            &["optimise", "sweep", "bench", "workspace", "pareto"],
            &["report"],
        ],
    ),
    (
        "plot",
        &[&[
            "colour",
            "convergence",
            "designs",
            "front",
            "legend",
            "map",
            "overview",
            "style",
            "text",
            "tolerance",
            "workspace",
            "calibration",
        ]],
    ),
];

/// (crate layer, sub-layer) of `module` in crate `krate`.
fn layer_of(krate: &str, module: &str) -> Option<(usize, usize)> {
    let c = LAYERS.iter().position(|(name, _)| *name == krate)?;
    let s = LAYERS[c].1.iter().position(|mods| mods.contains(&module))?;
    Some((c, s))
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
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

/// The top-level module a file of a crate's `src/` belongs to (None: lib.rs).
fn module_of(src: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel.components().next()?.as_os_str().to_str()?.to_string();
    let name = first.strip_suffix(".rs").unwrap_or(&first).to_string();
    (name != "lib").then_some(name)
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

/// Per crate, each top-level module's `crate::` references.
fn import_graph() -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let mut out = BTreeMap::new();
    for (krate, _) in LAYERS {
        let src = root().join("crates").join(krate).join("src");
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
        out.insert(krate.to_string(), graph);
    }
    out
}

/// The `hsm-*` crates a crate's manifest names under `[dependencies]`.
fn crate_dependencies(manifest: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(manifest).unwrap();
    let mut out = BTreeSet::new();
    let mut in_deps = false;
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_deps = line == "[dependencies]";
        } else if in_deps {
            if let Some(rest) = line.strip_prefix("hsm-") {
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                out.insert(name);
            }
        }
    }
    out
}

#[test]
fn every_crate_depends_only_on_lower_layers() {
    let mut bad = Vec::new();
    for (at, (krate, _)) in LAYERS.iter().enumerate() {
        let manifest = root().join("crates").join(krate).join("Cargo.toml");
        for dep in crate_dependencies(&manifest) {
            match LAYERS.iter().position(|(name, _)| *name == dep) {
                Some(below) if below < at => {}
                _ => bad.push(format!("hsm-{krate} depends on hsm-{dep}")),
            }
        }
    }
    // The model crate builds without the GPU, plotting and command-line stacks.
    let model = std::fs::read_to_string(root().join("crates/model/Cargo.toml")).unwrap();
    for heavy in ["wgpu", "plotters", "clap"] {
        if model.contains(heavy) {
            bad.push(format!("hsm-model names {heavy}"));
        }
    }
    assert!(
        bad.is_empty(),
        "dependencies against the layers:\n{}",
        bad.join("\n")
    );
}

#[test]
fn every_module_has_a_layer() {
    let mut missing = Vec::new();
    for (krate, graph) in import_graph() {
        for m in graph.keys() {
            if layer_of(&krate, m).is_none() {
                missing.push(format!("{krate}::{m}"));
            }
        }
    }
    assert!(missing.is_empty(), "modules without a layer: {missing:?}");
}

#[test]
fn no_module_imports_a_higher_layer() {
    let mut bad = Vec::new();
    for (krate, graph) in import_graph() {
        for (m, refs) in graph {
            let Some(lm) = layer_of(&krate, &m) else {
                continue;
            };
            for r in refs {
                if let Some(lr) = layer_of(&krate, &r) {
                    if lr > lm {
                        bad.push(format!("{krate}: {m} {lm:?} imports {r} {lr:?}"));
                    }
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
    for (krate, graph) in import_graph() {
        let mut done = BTreeSet::new();
        for m in graph.keys() {
            if let Some(c) = visit(m, &graph, &mut Vec::new(), &mut done) {
                panic!("import circle in hsm-{krate}: {}", c.join(" -> "));
            }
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
