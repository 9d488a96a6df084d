//! One conformance suite, written once over `&dyn Engine` (`tests/common/conformance.rs`), run
//! on every engine: the f64 reference engine (SVD) against the determinant path, each fast-CPU
//! kernel build this CPU can run, and the GPU engine in f32 and f64 (lavapipe in CI; without an
//! adapter the GPU instances skip, or fail under HSM_GPU_REQUIRE=1).

mod common;

use common::conformance::*;
use common::*;
use hsm_gpu::engine::{Engine, ReferenceEngine};
use hsm_gpu::fast::{FastEngine, Kernel};
use std::sync::OnceLock;

/// Sizes of one instance's workload.
struct Sizes {
    pairs: usize,
    grid: (usize, usize),
    designs: usize,
    mc_trials: u64,
}

macro_rules! suite {
    ($name:ident, $engine:expr, $tol:expr, $sizes:expr) => {
        mod $name {
            use super::*;

            #[test]
            fn eaf_pairs_match_the_reference() {
                let Some(e) = $engine else { return };
                check_pairs(e, $sizes.pairs, &$tol);
            }

            #[test]
            fn eaf_grid_matches_the_reference() {
                let Some(e) = $engine else { return };
                check_grid(e, $sizes.grid.0, $sizes.grid.1, &$tol);
            }

            #[test]
            fn geaf_and_feasibility_match_the_reference() {
                let Some(e) = $engine else { return };
                check_assess(e, $sizes.designs, &$tol);
            }

            #[test]
            fn sweep_map_cells_match_the_reference() {
                let Some(e) = $engine else { return };
                check_sweep_map(e, &$tol);
            }

            #[test]
            fn montecarlo_matches_the_cpu_and_the_analytic_value() {
                let Some(e) = $engine else { return };
                check_montecarlo(e, $sizes.mc_trials);
            }
        }
    };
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
};
const FAST: Sizes = Sizes {
    pairs: 200_000,
    grid: (64, 500),
    designs: 2_000,
    mc_trials: 20_000,
};
const GPU_F32: Sizes = Sizes {
    pairs: 1_000_000,
    grid: (64, 500),
    designs: 3_000,
    mc_trials: 100_000,
};
const GPU_F64: Sizes = Sizes {
    pairs: 100_000,
    grid: (64, 500),
    designs: 1_000,
    mc_trials: 20_000,
};

suite!(
    reference,
    Some(&ReferenceEngine as &dyn Engine),
    EXACT_TOL,
    REFERENCE
);
suite!(fast_portable, fast(Kernel::Portable), EXACT_TOL, FAST);
suite!(fast_avx2, fast(Kernel::Avx2), EXACT_TOL, FAST);
suite!(fast_avx512, fast(Kernel::Avx512), EXACT_TOL, FAST);
suite!(
    gpu_f32,
    gpu_f32().map(|e| e as &dyn Engine),
    F32_TOL,
    GPU_F32
);
suite!(
    gpu_f64,
    gpu_f64().map(|e| e as &dyn Engine),
    F64_TOL,
    GPU_F64
);
