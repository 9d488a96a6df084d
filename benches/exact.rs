//! `cargo bench --bench exact`: the exact-kinematics Monte Carlo of the paper's optimum at
//! Table 2's budget (2048 trials x 243 region poses, seed 1) on the fast CPU engine (all cores),
//! and on the GPU engine where an adapter exists (lavapipe counts); throughput in trial-poses
//! per second (criterion's elements).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hsm_engines::engine::Engine;
use hsm_engines::fast::FastEngine;
use hsm_engines::gpu::{GpuEngine, GpuOptions};
use hsm_model::design::{Design, Problem};
use std::hint::black_box;
use std::time::Duration;

const TRIALS: u64 = 2048;

fn exact(c: &mut Criterion) {
    let p = Problem::new(Design::paper_optimum());
    let poses = p.region.pose_count() as u64;
    let mut group = c.benchmark_group("exact");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(TRIALS * poses));
    let fast = FastEngine::new();
    group.bench_function("fast_cpu", |b| {
        b.iter(|| black_box(fast.montecarlo_exact(&p, TRIALS, 1, 1.0, &|_| {}).unwrap()))
    });
    let options = GpuOptions {
        allow_software: true,
        ..GpuOptions::default()
    };
    match GpuEngine::new(&options) {
        Ok(gpu) => {
            eprintln!("gpu: {}", gpu.device());
            group.bench_function("gpu_f32", |b| {
                b.iter(|| black_box(gpu.montecarlo_exact(&p, TRIALS, 1, 1.0, &|_| {}).unwrap()))
            });
        }
        Err(e) => eprintln!("gpu skipped: {e}"),
    }
    group.finish();
}

criterion_group!(benches, exact);
criterion_main!(benches);
