//! `hsm-gpu bench`: throughput of every available engine on one fixed, seeded workload.

use super::{print_json, warn_on_fallback, BackendArg, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_gpu::backend::{self, Backend};
use hsm_gpu::bench::{measure, random_designs, EngineFigures, DESIGNS, SEED};
use hsm_gpu::design::Problem;
use hsm_gpu::engine::{Engine, Precision, ReferenceEngine};

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Designs in the workload (each over its 243 region poses).
    #[arg(long, default_value_t = DESIGNS)]
    designs: usize,
    /// Designs given to the (slow) reference engine.
    #[arg(long, default_value_t = 200)]
    reference_designs: usize,
    /// Monte Carlo trials per engine (0: skip).
    #[arg(long, default_value_t = 20_000)]
    mc_trials: u64,
    /// Timed repetitions (best is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Engines: auto runs every available one; otherwise that engine and the reference.
    #[command(flatten)]
    engine: EngineArgs,
}

pub fn run(a: &BenchArgs) -> Result<()> {
    if a.designs == 0 {
        return Err(super::bad("--designs must be at least 1"));
    }
    if a.mc_trials < 2 {
        return Err(super::bad(format!(
            "--mc-trials must be at least 2, got {}",
            a.mc_trials
        )));
    }
    let base = Problem::new(hsm_gpu::design::Design::paper_initial());
    let designs = random_designs(&base, a.designs, SEED);
    let mut engines: Vec<Box<dyn Engine>> = Vec::new();
    let mut notes = Vec::new();
    let want = |b: BackendArg| a.engine.backend == BackendArg::Auto || a.engine.backend == b;
    if want(BackendArg::Cpu) {
        engines.push(backend::select(Backend::Cpu, Precision::F64, warn_on_fallback())?.engine);
    }
    if want(BackendArg::Gpu) {
        for p in [Precision::F32, Precision::F64] {
            match backend::select(Backend::Gpu, p, warn_on_fallback()) {
                Ok(s) => engines.push(s.engine),
                Err(e) => notes.push(format!("gpu {p:?}: {e}")),
            }
        }
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    let reference = ReferenceEngine;
    let nref = a.reference_designs.clamp(1, designs.len());
    eprintln!(
        "bench: reference on {nref} designs x {} poses",
        base.region.pose_count()
    );
    let r = measure(
        &reference,
        &base,
        &designs[..nref],
        1,
        a.mc_trials.min(2000),
    )?;
    let mut figures: Vec<EngineFigures> = vec![r];
    for e in &engines {
        eprintln!(
            "bench: {} on {} ({} designs)",
            e.name(),
            e.device(),
            designs.len()
        );
        let mut f = measure(e.as_ref(), &base, &designs, a.repeats, a.mc_trials)?;
        f.speedup_vs_reference = Some(f.eaf_per_second / figures[0].eaf_per_second);
        figures.push(f);
    }
    figures[0].speedup_vs_reference = Some(1.0);
    if a.json {
        print_json(&serde_json::json!({
            "workload": {"designs": designs.len(), "poses_per_design": base.region.pose_count(), "seed": SEED},
            "engines": figures,
            "notes": notes,
        }))
    } else {
        println!(
            "{:<10} {:<5} {:>10} {:>14} {:>10} {:>18}  device",
            "engine", "prec", "designs", "EAF/s", "speed-up", "MC trial-poses/s"
        );
        for f in &figures {
            println!(
                "{:<10} {:<5} {:>10} {:>14.4e} {:>9.1}x {:>18}  {}",
                f.name,
                format!("{:?}", f.precision).to_lowercase(),
                f.designs,
                f.eaf_per_second,
                f.speedup_vs_reference.unwrap_or(f64::NAN),
                f.mc_trial_poses_per_second
                    .map_or("-".into(), |m| format!("{m:.4e}")),
                f.device
            );
        }
        Ok(())
    }
}
