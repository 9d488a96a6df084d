//! The documentation's command-line examples, run as written: every `console` block of README.md
//! and of each page in `docs/` is a trycmd case (`$ hsm-gpu ...` lines and their expected stdout
//! and stderr; `[..]` and `...` stand for timings and machine-dependent text), run with the
//! built binary against the sample tables and design files in `data/`.
//!
//! Each page runs in a temporary folder of its own holding a link to `data/`, its blocks in
//! order, so the files an example writes (`eaf.csv`, `maps/`, `my_design.toml`, ...) are there
//! for the later ones, as in a fresh clone. `TRYCMD=overwrite cargo test --release --test
//! readme` writes the actual output into the pages' blocks (then restore the `[..]`s).

use std::path::{Path, PathBuf};

/// README.md and every `docs/*.md` that has a `console` block.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut pages = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| std::fs::read_to_string(p).unwrap().contains("```console"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

#[test]
fn documentation_examples() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let pages = pages(root);
    let dir = tempfile::tempdir().unwrap();
    let cases = trycmd::TestCases::new();
    cases
        .default_bin_name("hsm-gpu")
        .register_bin("hsm-gpu", Path::new(env!("CARGO_BIN_EXE_hsm-gpu")));
    let mut copies = Vec::new();
    for page in &pages {
        let stem = page.file_stem().unwrap().to_str().unwrap();
        let name = if page.parent() == Some(root) {
            stem.to_string()
        } else {
            format!("docs-{stem}")
        };
        let case = dir.path().join(format!("{name}.md"));
        std::fs::copy(page, &case).unwrap();
        // trycmd runs the case `X.md` in the folder `X.in` when it exists.
        let cwd = dir.path().join(format!("{name}.in"));
        std::fs::create_dir(&cwd).unwrap();
        std::os::unix::fs::symlink(root.join("data"), cwd.join("data")).unwrap();
        cases.case(&case);
        copies.push((case, page.clone()));
    }
    cases.run();
    if std::env::var("TRYCMD").as_deref() == Ok("overwrite") {
        for (case, page) in copies {
            std::fs::copy(&case, &page).unwrap();
        }
    }
}
