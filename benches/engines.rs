//! `cargo bench --bench engines`: `Engine::assess` on designs of the benchmark workload
//! (GEAF over each design's 243 region poses, with its constraints) for the reference engine
//! and the fast CPU engine (2 threads, best kernel build, and the portable build), reported
//! as region poses (EAF evaluations) per second.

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

criterion_group!(benches, assess);
criterion_main!(benches);
