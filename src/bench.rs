//! The fixed, seeded benchmark workload of `hsm-gpu bench` and `benches/`: GEAF of random
//! designs drawn across the bounds, each over its own 243 region poses, on every engine.

use crate::design::{Design, Problem, Var};
use crate::engine::Engine;
use crate::error::EngineError;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Serialize;
use std::time::Instant;

/// Seed of the benchmark workload.
pub const SEED: u64 = 20_011;
/// Designs in the full workload.
pub const DESIGNS: usize = 10_000;

/// `n` designs uniform in the bounds of `base` (R_A and stroke from `base`), seeded.
pub fn random_designs(base: &Problem, n: usize, seed: u64) -> Vec<Design> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut d = base.design;
            for v in Var::ALL {
                let [lo, hi] = base.bounds.of(v);
                d.set(v, rng.random_range(lo..=hi));
            }
            d
        })
        .collect()
}

/// One engine's figures.
#[derive(Debug, Clone, Serialize)]
pub struct EngineFigures {
    pub name: String,
    pub device: String,
    pub precision: crate::engine::Precision,
    /// Designs assessed and EAF evaluations made.
    pub designs: usize,
    pub evaluations: usize,
    pub seconds: f64,
    pub eaf_per_second: f64,
    /// Against the reference engine's EAF/s (when it ran).
    pub speedup_vs_reference: Option<f64>,
    /// Monte Carlo trial-poses per second (trials x region poses / time).
    pub mc_trial_poses_per_second: Option<f64>,
    pub mc_trials: u64,
}

/// Time `engine` on the first `designs` designs of the workload, best of `repeats`, and its
/// Monte Carlo on the paper's initial design with `mc_trials` trials (0: skip).
pub fn measure(
    engine: &dyn Engine,
    base: &Problem,
    designs: &[Design],
    repeats: usize,
    mc_trials: u64,
) -> Result<EngineFigures, EngineError> {
    let poses = base.region.pose_count();
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        let out = engine.assess(base, designs)?;
        let s = t.elapsed().as_secs_f64();
        std::hint::black_box(out);
        best = best.min(s);
    }
    let evaluations = designs.len() * poses;
    let mc = if mc_trials > 0 {
        let t = Instant::now();
        engine.montecarlo(base, mc_trials, SEED, &|_| {})?;
        Some((mc_trials as f64 * poses as f64) / t.elapsed().as_secs_f64())
    } else {
        None
    };
    Ok(EngineFigures {
        name: engine.name().to_string(),
        device: engine.device(),
        precision: engine.precision(),
        designs: designs.len(),
        evaluations,
        seconds: best,
        eaf_per_second: evaluations as f64 / best,
        speedup_vs_reference: None,
        mc_trial_poses_per_second: mc,
        mc_trials,
    })
}
