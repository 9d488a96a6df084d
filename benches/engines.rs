//! `cargo bench --bench engines`: `Engine::assess` on designs of the benchmark workload
//! (GEAF over each design's 243 region poses, with its constraints) for the reference engine
//! and the fast CPU engine (2 threads, best kernel build, and the portable build), reported
//! as region poses (EAF evaluations) per second; Monte Carlo trial-poses per second on the CPU
//! and, where there is an adapter, the GPU engine.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hsm_engines::engine::{Engine, ReferenceEngine};
use hsm_engines::fast::{FastEngine, Kernel};
use hsm_jobs::bench::{random_designs, SEED};
use hsm_model::design::{Design, Problem};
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
    if let Ok(gpu) = hsm_engines::gpu::GpuEngine::new(&hsm_engines::gpu::GpuOptions {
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
    let Ok(gpu) = hsm_engines::gpu::GpuEngine::new(&hsm_engines::gpu::GpuOptions {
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
    // A full 4^6 grid of the paper's optimum: reduced on the device (`summarise_levels`)
    // against the per-design path folded on the host.
    let opt = Problem::new(Design::paper_optimum());
    let table =
        hsm_jobs::sweep::grid::full_table(&opt.design, &hsm_jobs::sweep::full_levels(&opt, 4));
    let n = table.len();
    group.throughput(Throughput::Elements(n * poses));
    group.bench_function("gpu/full 4^6 reduced on the device", |b| {
        b.iter(|| black_box(gpu.summarise_levels(&opt, &table, 0..n, 20).unwrap()))
    });
    group.bench_function("gpu/full 4^6 per design, folded on the host", |b| {
        b.iter(|| {
            black_box(
                hsm_engines::engine::summarise_assessed(&gpu, &opt, &table, 0..n, 20).unwrap(),
            )
        })
    });
    group.finish();
}

/// The fast engine's parts on one thread: the census kernel alone ([`Assessor::census`]), the
/// link rule alone ([`hsm_engines::fast::region_links_in`] at the rule's limit over the region's mirror half, with its own
/// inverse kinematics, scratch reused) on 200 designs that
/// have a region, and one block of the CPU Monte Carlo: the E product
/// ([`montecarlo::block_sums_stacked`], the reference's) and the fast engine's fused kernel
/// ([`hsm_engines::fast::montecarlo::block_sums`]), draws included.
fn kernels(c: &mut Criterion) {
    use hsm_engines::fast::{
        region_links_in, region_rotations, Assessor, FlatGeometry, LinkScratch,
    };
    use hsm_model::geometry::Geometry;
    use hsm_model::montecarlo;
    use hsm_model::region::{centre_height, mirror_half_points};
    let base = Problem::new(Design::paper_initial());
    let poses = base.region.pose_count() as u64;
    let designs: Vec<Design> = random_designs(&base, 400, SEED)
        .into_iter()
        .filter(|d| Geometry::from_design(d).z_limits().is_some())
        .take(200)
        .collect();
    let mut group = c.benchmark_group("kernels");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements(designs.len() as u64 * poses));
    let mut a = Assessor::new(&base, Kernel::detect());
    group.bench_function(
        format!("census/{}/200 designs", Kernel::detect().name()),
        |b| {
            b.iter(|| {
                for d in &designs {
                    black_box(a.census(d));
                }
            })
        },
    );
    let rotations = region_rotations(&base.region);
    let inputs: Vec<(FlatGeometry, Vec<[f64; 3]>)> = designs
        .iter()
        .map(|d| {
            let g = Geometry::from_design(d);
            let z = g.z_limits().expect("filtered");
            let centre = hsm_model::math::Vec3::new(0.0, 0.0, centre_height(z, &base.region));
            // The points the engine's rule runs on: the region's mirror half.
            let half = mirror_half_points(centre, &base.region).map(|p| [p.x, p.y, p.z]);
            (FlatGeometry::from_geometry(&g), half.to_vec())
        })
        .collect();
    let below = base.limits.link_clearance;
    let mut scratch = LinkScratch::default();
    group.bench_function(
        format!("region_links/{}/200 designs", Kernel::detect().name()),
        |b| {
            b.iter(|| {
                for (g, pts) in &inputs {
                    black_box(region_links_in(
                        Kernel::detect(),
                        g,
                        pts,
                        &rotations,
                        below,
                        None,
                        &mut scratch,
                    ));
                }
            })
        },
    );
    let es = montecarlo::region_error_matrices(&base).expect("the paper's design has a region");
    let stacked = montecarlo::stack(&es);
    group.throughput(Throughput::Elements(
        montecarlo::TRIAL_BLOCK * es.len() as u64,
    ));
    group.bench_function("block_sums/256 trials", |b| {
        b.iter(|| {
            black_box(montecarlo::block_sums_stacked(
                &stacked,
                &base.budget,
                1,
                0,
                montecarlo::TRIAL_BLOCK,
            ))
        })
    });
    let (factors, _) = hsm_engines::fast::montecarlo::region_factors(&base)
        .expect("the paper's design has a region");
    group.bench_function(
        format!("fused block_sums/{}/256 trials", Kernel::detect().name()),
        |b| {
            b.iter(|| {
                black_box(hsm_engines::fast::montecarlo::block_sums(
                    Kernel::detect(),
                    &factors,
                    &base.budget,
                    1,
                    0,
                    montecarlo::TRIAL_BLOCK,
                ))
            })
        },
    );
    group.finish();
}

criterion_group!(benches, assess, montecarlo, assess_gpu, kernels);
criterion_main!(benches);
