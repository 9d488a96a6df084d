//! One conformance suite, written once over `&dyn Engine` (`tests/common/conformance.rs`), run
//! on every engine: the f64 reference engine (SVD) against the determinant path, each fast-CPU
//! kernel build this CPU can run, and the GPU engine in f32 and f64 (lavapipe in CI).
//!
//! The harness is libtest-mimic's, so that an engine this machine lacks (no GPU adapter, a CPU
//! without AVX-512) shows as `ignored` in the test summary instead of passing silently; under
//! HSM_GPU_REQUIRE=1 a missing GPU adapter fails instead.

mod common;

use common::conformance::*;
use common::*;
use hsm_engines::engine::{Engine, ReferenceEngine};
use hsm_engines::fast::{FastEngine, Kernel};
use libtest_mimic::{Arguments, Trial};
use std::sync::OnceLock;

/// Sizes of one instance's workload.
#[derive(Clone, Copy)]
struct Sizes {
    pairs: usize,
    grid: (usize, usize),
    designs: usize,
    mc_trials: u64,
    exact_trials: u64,
}

/// The fast engine with one kernel build (None, with a note, where this CPU cannot run it).
fn fast(kernel: Kernel) -> Option<&'static dyn Engine> {
    static E: OnceLock<Vec<(Kernel, FastEngine)>> = OnceLock::new();
    let all = E.get_or_init(|| {
        Kernel::available_kernels()
            .into_iter()
            .map(|k| (k, FastEngine::new().with_kernel(k).unwrap()))
            .collect()
    });
    let e = all
        .iter()
        .find(|(k, _)| *k == kernel)
        .map(|(_, e)| e as &dyn Engine);
    if e.is_none() {
        eprintln!("skipped: this CPU cannot run the {} kernel", kernel.name());
    }
    e
}

const REFERENCE: Sizes = Sizes {
    pairs: 5_000,
    grid: (8, 100),
    designs: 40,
    mc_trials: 20_000,
    exact_trials: 16,
};
const FAST: Sizes = Sizes {
    pairs: 200_000,
    grid: (64, 500),
    designs: 2_000,
    mc_trials: 20_000,
    exact_trials: 500,
};
const GPU_F32: Sizes = Sizes {
    pairs: 1_000_000,
    grid: (64, 500),
    designs: 3_000,
    mc_trials: 100_000,
    exact_trials: 500,
};
const GPU_F64: Sizes = Sizes {
    pairs: 100_000,
    grid: (64, 500),
    designs: 1_000,
    mc_trials: 20_000,
    exact_trials: 500,
};

/// The checks of one engine, as trials named `<instance>::<check>`; all ignored when the
/// engine is not available here.
fn trials(
    instance: &str,
    engine: Option<&'static dyn Engine>,
    tol: Tol,
    sizes: Sizes,
) -> Vec<Trial> {
    type Check = fn(&'static dyn Engine, &Tol, Sizes);
    let checks: [(&str, Check); 10] = [
        ("eaf_pairs_match_the_reference", |e, t, s| {
            check_pairs(e, s.pairs, t)
        }),
        ("eaf_grid_matches_the_reference", |e, t, s| {
            check_grid(e, s.grid.0, s.grid.1, t)
        }),
        ("geaf_and_feasibility_match_the_reference", |e, t, s| {
            check_assess(e, s.designs, t)
        }),
        ("level_tables_match_the_reference", |e, t, s| {
            check_assess_levels(e, s.designs, t)
        }),
        ("sweep_map_cells_match_the_reference", |e, t, _| {
            check_sweep_map(e, t)
        }),
        ("workspace_statuses_match_the_reference", |e, t, _| {
            check_workspace(e, t)
        }),
        ("task_verdicts_match_the_reference", |e, t, _| {
            check_task(e, t)
        }),
        ("volumes_match_the_column_kernel", |e, _, _| {
            check_volumes(e)
        }),
        (
            "montecarlo_matches_the_cpu_and_the_analytic_value",
            |e, _, s| check_montecarlo(e, s.mc_trials),
        ),
        ("montecarlo_exact_matches_the_f64_cpu", |e, _, s| {
            // The GPU's exact kernel is f32 at either precision.
            let t = if e.name() == "gpu" {
                EXACT_F32_TOL
            } else {
                EXACT_F64_TOL
            };
            check_montecarlo_exact(e, s.exact_trials, &t)
        }),
    ];
    checks
        .into_iter()
        .map(|(name, check)| {
            Trial::test(format!("{instance}::{name}"), move || {
                check(engine.expect("an available engine"), &tol, sizes);
                Ok(())
            })
            .with_ignored_flag(engine.is_none())
        })
        .collect()
}

fn main() -> std::process::ExitCode {
    let args = Arguments::from_args();
    let mut all = trials("reference", Some(&ReferenceEngine), EXACT_TOL, REFERENCE);
    for (instance, kernel) in [
        ("fast_portable", Kernel::Portable),
        ("fast_avx2", Kernel::Avx2),
        ("fast_avx512", Kernel::Avx512),
    ] {
        all.extend(trials(instance, fast(kernel), EXACT_TOL, FAST));
    }
    all.extend(trials(
        "gpu_f32",
        gpu_f32().map(|e| e as &dyn Engine),
        F32_TOL,
        GPU_F32,
    ));
    all.extend(trials(
        "gpu_f64",
        gpu_f64().map(|e| e as &dyn Engine),
        F64_TOL,
        GPU_F64,
    ));
    libtest_mimic::run(&args, all).exit_code()
}
