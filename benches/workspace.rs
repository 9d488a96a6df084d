//! `cargo bench --bench workspace`: the constant-orientation workspace grid (paper initial
//! design, R = I) reported as grid points per second: on the fast CPU engine at N = 256 the
//! grid's flags (statuses by `Engine::position_statuses`, the link-interference rule at the
//! inside points: what `hsm-gpu workspace` times as its grid) and the statuses alone; where
//! there is an adapter (lavapipe included) the GPU f32 engine's flags at N = 64; and the
//! column volume of the accuracy-room front (`room/columns/...`), volumes per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hsm_engines::engine::Engine;
use hsm_engines::fast::FastEngine;
use hsm_engines::gpu::{GpuEngine, GpuOptions};
use hsm_jobs::workspace::accuracy::PositionAccuracy;
use hsm_jobs::workspace::bounds::workspace_box;
use hsm_jobs::workspace::grid::PointJob;
use hsm_model::design::{Design, ErrorBudget};
use hsm_model::geometry::Geometry;
use hsm_model::math::{rotation_xyz, Vec3};
use std::hint::black_box;
use std::time::Duration;

/// Grid size on the CPU.
const N: usize = 256;
/// Grid size on the GPU (lavapipe is slow).
const N_GPU: usize = 64;

fn job(engine: &dyn Engine) -> PointJob<'_> {
    let d = Design::paper_initial();
    PointJob {
        engine,
        design: d,
        geometry: Geometry::from_design(&d),
        angles: Vec3::zeros(),
        rotation: rotation_xyz(0.0, 0.0, 0.0),
        accuracy: PositionAccuracy::new(&ErrorBudget::default()),
        max_error_um: None,
        link_clearance: 50.0,
    }
}

fn grid(c: &mut Criterion) {
    let mut group = c.benchmark_group("workspace");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .throughput(Throughput::Elements((N * N * N) as u64));
    let fast = FastEngine::new();
    let j = job(&fast);
    let bounds = workspace_box(&j.geometry, &j.rotation);
    group.bench_function(format!("cpu/{N}^3"), |b| {
        b.iter(|| black_box(j.grid_flags(black_box(&bounds), N).unwrap()))
    });
    group.bench_function(format!("cpu statuses/{N}^3"), |b| {
        b.iter(|| black_box(j.grid_status_flags(black_box(&bounds), N).unwrap()))
    });
    let gpu = GpuEngine::new(&GpuOptions {
        allow_software: true,
        ..Default::default()
    });
    if let Ok(gpu) = gpu {
        let j = job(&gpu);
        group.throughput(Throughput::Elements((N_GPU * N_GPU * N_GPU) as u64));
        group.bench_function(format!("gpu f32/{N_GPU}^3"), |b| {
            b.iter(|| black_box(j.grid_flags(black_box(&bounds), N_GPU).unwrap()))
        });
    }
    group.finish();
}

/// The column volume (`hsm_model::room::columns`) at its default resolution, one design at a
/// time on one thread: the paper's two designs and the GEAF optimum, volumes per second; and
/// where there is an adapter the GPU kernel on a population.
fn columns(c: &mut Criterion) {
    use hsm_model::room::{column_volume, VolumeSpec};
    let mut group = c.benchmark_group("room");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(1));
    let mut geaf_optimum = Design::paper_initial();
    geaf_optimum.h = 400.0;
    geaf_optimum.beta = 70f64.to_radians();
    geaf_optimum.psi = 101.6701f64.to_radians();
    geaf_optimum.l = 820.5636;
    geaf_optimum.r_b = 700.0;
    geaf_optimum.alpha = (-33.2445f64).to_radians();
    let spec = VolumeSpec::default();
    for (name, d) in [
        ("paper_initial", Design::paper_initial()),
        ("paper_optimum", Design::paper_optimum()),
        ("geaf_optimum", geaf_optimum),
    ] {
        group.bench_function(format!("columns/{}/{name}", spec.columns), |b| {
            b.iter(|| black_box(column_volume(black_box(&d), &spec, None)))
        });
    }
    // The device's kernel on a population of 64 copies of the paper's optimum (one dispatch).
    let gpu = GpuEngine::new(&GpuOptions {
        allow_software: true,
        ..Default::default()
    });
    if let Ok(gpu) = gpu {
        let designs = vec![Design::paper_optimum(); 64];
        let pa = PositionAccuracy::new(&ErrorBudget::default());
        group.throughput(Throughput::Elements(designs.len() as u64));
        group.bench_function(
            format!("gpu f32 columns/{}/64 designs", spec.columns),
            |b| b.iter(|| black_box(gpu.volumes(black_box(&designs), &spec, &pa).unwrap())),
        );
    }
    group.finish();
}

criterion_group!(benches, grid, columns);
criterion_main!(benches);
