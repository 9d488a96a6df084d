//! The README's command-line examples, run as written: every `console` block of README.md is a
//! trycmd case (`$ hsm-gpu ...` lines and their expected stdout and stderr; `[..]` and `...`
//! stand for timings and machine-dependent text), run with the built binary against the sample
//! tables and design files in `data/`.
//!
//! The cases run in a temporary folder holding a link to `data/`, so the files the examples
//! write (`eaf.csv`, `maps/`, ...) land there. `TRYCMD=overwrite cargo test --release --test
//! readme` writes the actual output into README.md's blocks (then restore the `[..]`s).

use std::path::Path;

#[test]
fn readme_examples() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path().join("README.md");
    std::fs::copy(root.join("README.md"), &case).unwrap();
    // trycmd runs the case `X.md` in the folder `X.in` when it exists.
    let cwd = dir.path().join("README.in");
    std::fs::create_dir(&cwd).unwrap();
    std::os::unix::fs::symlink(root.join("data"), cwd.join("data")).unwrap();
    trycmd::TestCases::new()
        .default_bin_name("hsm-gpu")
        .register_bin("hsm-gpu", Path::new(env!("CARGO_BIN_EXE_hsm-gpu")))
        .case(&case)
        .run();
    if std::env::var("TRYCMD").as_deref() == Ok("overwrite") {
        std::fs::copy(&case, root.join("README.md")).unwrap();
    }
}
