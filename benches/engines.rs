//! `cargo bench --bench engines`: `Engine::assess` on designs of the benchmark workload
//! (GEAF over each design's 243 region poses, with its constraints) for the reference engine
//! and the fast CPU engine (2 threads, best kernel build, and the portable build), reported
//! as region poses (EAF evaluations) per second; Monte Carlo trial-poses per second on the CPU
//! and, where there is an adapter, the GPU engine.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hsm_gpu::bench::{random_designs, SEED};
use hsm_gpu::design::{Design, Problem};
use hsm_gpu::engine::{Engine, ReferenceEngine};
use hsm_gpu::fast::{FastEngine, Kernel};
use std::hint::black_box;
use std::time::Duration;

fn assess(c: &mut Criterion) {
    let base = Problem::new(Design::paper_initial());
    let poses = base.region.pose_count() as u64;
    let mut group = c.benchmark_group("assess");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5));

    let few = random_designs(&base, 20, SEED);
    group.throughput(Throughput::Elements(few.len() as u64 * poses));
    group.bench_function("reference/20 designs", |b| {
        b.iter(|| black_box(ReferenceEngine.assess(&base, black_box(&few)).unwrap()))
    });

    let designs = random_designs(&base, 1000, SEED);
    group.throughput(Throughput::Elements(designs.len() as u64 * poses));
    let mut kernels = vec![Kernel::detect()];
    if kernels[0] != Kernel::Portable {
        kernels.push(Kernel::Portable);
    }
    for threads in [1, 2] {
        for &kernel in &kernels {
            let fast = FastEngine::with_threads(threads)
                .unwrap()
                .with_kernel(kernel)
                .unwrap();
            let name = format!("fast/{threads} threads/{}/1000 designs", kernel.name());
            group.bench_function(name, |b| {
                b.iter(|| black_box(fast.assess(&base, black_box(&designs)).unwrap()))
            });
        }
    }
    group.finish();
}

/// Monte Carlo on the paper's initial design, as trial-poses per second.
fn montecarlo(c: &mut Criterion) {
    let p = Problem::new(Design::paper_initial());
    let poses = p.region.pose_count() as u64;
    let trials = 4096;
    let mut group = c.benchmark_group("montecarlo");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(trials * poses));
    let fast = FastEngine::new();
    group.bench_function("cpu/4096 trials", |b| {
        b.iter(|| black_box(fast.montecarlo(&p, trials, 1, &|_| {}).unwrap()))
    });
    if let Ok(gpu) = hsm_gpu::gpu::GpuEngine::new(&hsm_gpu::gpu::GpuOptions {
        allow_software: true,
        ..Default::default()
    }) {
        let name = format!("gpu/{}/4096 trials", gpu.adapter().name);
        group.bench_function(name, |b| {
            b.iter(|| black_box(gpu.montecarlo(&p, trials, 1, &|_| {}).unwrap()))
        });
    }
    group.finish();
}

/// GEAF on the GPU (any adapter, lavapipe included), when there is one.
fn assess_gpu(c: &mut Criterion) {
    let base = Problem::new(Design::paper_initial());
    let poses = base.region.pose_count() as u64;
    let Ok(gpu) = hsm_gpu::gpu::GpuEngine::new(&hsm_gpu::gpu::GpuOptions {
        allow_software: true,
        ..Default::default()
    }) else {
        eprintln!("assess_gpu: skipped, no GPU adapter");
        return;
    };
    let designs = random_designs(&base, 2000, SEED);
    let mut group = c.benchmark_group("assess_gpu");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(designs.len() as u64 * poses));
    let name = format!("gpu/{}/2000 designs", gpu.adapter().name);
    group.bench_function(name, |b| {
        b.iter(|| black_box(gpu.assess(&base, black_box(&designs)).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, assess, montecarlo, assess_gpu);
criterion_main!(benches);
