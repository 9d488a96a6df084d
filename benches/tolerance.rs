//! `cargo bench --bench tolerance`: one cost-optimal tolerance allocation of the paper's optimum
//! (5 groups, 243 region poses, 6 components, target 20 um / 0.002 deg), RSS and worst case:
//! the whole `allocation_cost` (region error matrices, sensitivities, pruning, Clarabel) and the
//! conic program alone on precomputed sensitivities.

use criterion::{criterion_group, criterion_main, Criterion};
use hsm_model::design::{Design, Problem};
use hsm_model::montecarlo::region_error_matrices;
use hsm_model::tolerance::allocation::AllocationSpec;
use hsm_model::tolerance::{allocate, allocation_cost, Mode, Sensitivities, Target};
use std::hint::black_box;
use std::time::Duration;

fn allocation(c: &mut Criterion) {
    let p = Problem::new(Design::paper_optimum());
    let target = Target::new([20.0, 20.0, 20.0, 0.002, 0.002, 0.002]).unwrap();
    let mut group = c.benchmark_group("tolerance");
    group
        .sample_size(30)
        .measurement_time(Duration::from_secs(4));
    for mode in [Mode::Rss, Mode::Worst] {
        group.bench_function(format!("allocation_cost/{}", mode.name()), |b| {
            b.iter(|| black_box(allocation_cost(black_box(&p), &target, mode).unwrap()))
        });
        let es = region_error_matrices(&p).unwrap();
        let sens = Sensitivities::from_error_matrices(&es, false);
        let spec = AllocationSpec::of_problem(&p, &sens, target, mode);
        group.bench_function(format!("solve/{}", mode.name()), |b| {
            b.iter(|| black_box(allocate(&sens, black_box(&spec)).unwrap()))
        });
        let unpruned = AllocationSpec {
            prune: false,
            ..spec.clone()
        };
        group.bench_function(format!("solve unpruned/{}", mode.name()), |b| {
            b.iter(|| black_box(allocate(&sens, black_box(&unpruned)).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, allocation);
criterion_main!(benches);
