//! Throughput of the fast engine on the bench workload (10,000 random designs x 243 poses):
//! `cargo run --release --example fast_throughput [designs] [threads] [reference_designs]`.

use hsm_engines::engine::ReferenceEngine;
use hsm_engines::fast::FastEngine;
use hsm_jobs::bench::{measure, random_designs, DESIGNS, SEED};
use hsm_model::design::{Design, Problem};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("numbers"))
        .collect();
    let n = args.first().copied().unwrap_or(DESIGNS);
    let threads = args.get(1).copied().unwrap_or(2);
    let n_ref = args.get(2).copied().unwrap_or(0);
    let base = Problem::new(Design::paper_initial());
    let designs = random_designs(&base, n, SEED);
    let fast = FastEngine::with_threads(threads).expect("thread pool");
    let f = measure(&fast, &base, &designs, 7, 0).expect("fast");
    println!(
        "fast ({threads} threads): {} designs, best {:.4} s, {:.2} M EAF/s",
        n,
        f.seconds,
        f.eaf_per_second / 1e6
    );
    if n_ref > 0 {
        let r = measure(&ReferenceEngine, &base, &designs[..n_ref], 1, 0).expect("reference");
        println!(
            "reference: {} designs, {:.3} s, {:.3} M EAF/s; fast/reference = {:.1}x",
            n_ref,
            r.seconds,
            r.eaf_per_second / 1e6,
            f.eaf_per_second / r.eaf_per_second
        );
    }
}
