//! The Rust side of the Python overhead bench (`bench/eaf_overhead.py`): the EAF of the paper's
//! initial design at 1e5 poses through the same library calls the Python `eaf` makes (each row
//! checked and turned into a pose, then `report::eaf::eaf_batch`), timed the same way (median
//! and least of RUNS runs after 2 warm-up runs).
//! `cargo bench -p hsm-gpu-python --bench eaf_overhead [-- cpu|auto|reference [RUNS]]`.

use hsm_gpu::engines::backend::{select, Backend};
use hsm_gpu::engines::engine::Precision;
use hsm_gpu::model::design::Problem;
use hsm_gpu::model::kinematics::Pose;
use hsm_gpu::report::eaf::{eaf_batch, pose_from_row};
use std::time::Instant;

const POSES: usize = 100_000;

/// The bench's poses (the same formula as the Python script's): around the region, a few
/// unreachable.
fn rows() -> Vec<[f64; 6]> {
    (0..POSES)
        .map(|i| {
            let t = i as f64;
            [
                200.0 * (0.37 * t).sin(),
                200.0 * (0.73 * t).cos(),
                950.0 + 150.0 * (0.11 * t).sin(),
                8.0 * (0.13 * t).sin(),
                8.0 * (0.17 * t).sin(),
                8.0 * (0.19 * t).sin(),
            ]
        })
        .collect()
}

fn main() {
    let backend = match std::env::args().nth(1).as_deref() {
        Some("auto") => Backend::Auto,
        Some("reference") => Backend::Reference,
        Some("gpu") => Backend::Gpu,
        _ => Backend::Cpu,
    };
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/paper_initial.toml");
    let p = Problem::load(std::path::Path::new(root)).expect("the paper's design file");
    let sel = select(backend, Precision::F32, Box::new(|_| {})).expect("an engine");
    let runs: usize = std::env::args()
        .nth(2)
        .and_then(|r| r.parse().ok())
        .unwrap_or(15);
    let rows = rows();
    let mut times = Vec::new();
    let mut finite = 0;
    for run in 0..runs + 2 {
        let t0 = Instant::now();
        let poses: Vec<Pose> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| pose_from_row(*r, "poses", i))
            .collect::<Result<_, _>>()
            .expect("valid poses");
        let c = eaf_batch(sel.engine.as_ref(), &p.design, &poses).expect("the batch");
        let dt = t0.elapsed().as_secs_f64();
        finite = c.eaf.iter().filter(|e| e.is_finite()).count();
        if run >= 2 {
            times.push(dt);
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "rust   eaf, {POSES} poses, {} engine on {}: median {:.2} ms, least {:.2} ms over {} runs ({finite} finite)",
        sel.engine.name(),
        sel.engine.device(),
        1e3 * times[times.len() / 2],
        1e3 * times[0],
        times.len()
    );
}
