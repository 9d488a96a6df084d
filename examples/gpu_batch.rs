//! A batch of 100,000 poses on the GPU with the CPU fallback: `Backend::Auto` takes a hardware
//! GPU when there is one and the fast CPU path otherwise (saying why); a GPU that fails during
//! the run hands its work to the CPU and the callback hears of it.
//!
//! `cargo run --release --example gpu_batch`

use hsm_gpu::model::region::Region;
use hsm_gpu::{paper_designs, select, Backend, Geometry, Pose, PoseStatus, Precision, Problem};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (_, design) = paper_designs()[1];
    let problem = Problem::new(design);
    let c = Region::new(&Geometry::from_design(&design), &problem.region)
        .ok_or("no central region")?
        .centre;

    // 100,000 poses on a lattice around the region centre: +-150 mm, +-10 degrees.
    let n = 100_000;
    let poses: Vec<Pose> = (0..n)
        .map(|k| {
            let t = k as f64 / n as f64;
            let s = |f: f64| (std::f64::consts::TAU * f * t).sin();
            Pose::from_degrees(
                c.x + 150.0 * s(7.0),
                c.y + 150.0 * s(11.0),
                c.z + 150.0 * s(13.0),
                10.0 * s(17.0),
                10.0 * s(19.0),
                10.0 * s(23.0),
            )
        })
        .collect();

    let sel = select(
        Backend::Auto,
        Precision::F64,
        Box::new(|e| eprintln!("note: {e}")),
    )?;
    if let Some(why) = &sel.fallback {
        eprintln!("note: {why}");
    }
    let engine = sel.engine;
    let t0 = Instant::now();
    let out = engine.eaf_grid(&[design], &poses)?;
    let secs = t0.elapsed().as_secs_f64();

    let ok: Vec<f64> = out
        .iter()
        .filter(|v| v.status == PoseStatus::Ok)
        .map(|v| v.eaf)
        .collect();
    let max = ok.iter().cloned().fold(0.0, f64::max);
    println!(
        "{} poses on {} ({}): {} usable, largest EAF {max:.4e}, {:.3} s ({:.2e} poses/s)",
        n,
        engine.name(),
        engine.device(),
        ok.len(),
        secs,
        n as f64 / secs
    );
    assert_eq!(out.len(), n);
    Ok(())
}
