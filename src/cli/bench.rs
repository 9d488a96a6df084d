//! `hsm-gpu bench`: throughput of every available engine on one fixed, seeded workload.

use super::{print_json, warn_on_fallback, BackendArg, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_engines::backend::{self, Backend};
use hsm_engines::engine::{Engine, Precision, ReferenceEngine};
use hsm_engines::gpu::{GpuEngine, GpuOptions};
use hsm_jobs::bench::{
    agreement_within, measure, measure_timed, random_designs, EngineFigures, DESIGNS,
    F32_UNIT_ROUNDOFF, F64_UNIT_ROUNDOFF, SEED,
};
use hsm_model::design::Problem;
use hsm_model::error::EngineError;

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
    /// Timed repetitions (best and median are reported; above 1, an untimed warm-up first).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Also check every GPU engine against the fast CPU engine on the same designs (relative
    /// GEAF error, verdict mismatches) and each Monte Carlo against the analytic 3 sigma; exit
    /// 1 when a check fails.
    #[arg(long)]
    check: bool,
    /// --check: largest relative GEAF error accepted (f32; f64 engines are held to 1e-9). A
    /// design beyond it passes where its error is within 10 u times the EAF-weighted mean
    /// condition number of its region poses (u: the precision's unit roundoff): rounding at
    /// poses near a singularity, not a fault.
    #[arg(long, default_value_t = 1e-3)]
    geaf_tolerance: f64,
    /// --check: largest share of designs whose verdict may differ (f32; f64: none).
    #[arg(long, default_value_t = 1e-3)]
    verdict_tolerance: f64,
    /// --check: largest |3 sigma MC / analytic - 1| accepted.
    #[arg(long, default_value_t = 0.1)]
    mc_tolerance: f64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Engines: auto runs every available one; otherwise that engine and the reference.
    #[command(flatten)]
    engine: EngineArgs,
}

/// An engine to time and how to read its device kernel time.
struct Timed {
    engine: Box<dyn Engine>,
    gpu: Option<std::sync::Arc<GpuEngine>>,
}

pub fn run(a: &BenchArgs) -> Result<()> {
    if a.designs == 0 {
        return Err(super::bad("--designs must be at least 1"));
    }
    if a.mc_trials == 1 {
        return Err(super::bad(
            "--mc-trials must be 0 (skip the Monte Carlo) or at least 2, got 1",
        ));
    }
    for (flag, v, hi) in [
        ("--geaf-tolerance", a.geaf_tolerance, f64::INFINITY),
        ("--verdict-tolerance", a.verdict_tolerance, 1.0),
        ("--mc-tolerance", a.mc_tolerance, f64::INFINITY),
    ] {
        if !(0.0..=hi).contains(&v) {
            return Err(super::bad(format!(
                "{flag} must be a number in [0, {hi}], got {v}"
            )));
        }
    }
    let base = Problem::new(hsm_model::design::Design::paper_initial());
    let designs = random_designs(&base, a.designs, SEED);
    let mut engines: Vec<Timed> = Vec::new();
    let mut notes = Vec::new();
    let want = |b: BackendArg| a.engine.backend == BackendArg::Auto || a.engine.backend == b;
    // --check compares the GPU engines with the fast CPU one, so it runs too.
    if want(BackendArg::Cpu) || a.check {
        engines.push(Timed {
            engine: backend::select(Backend::Cpu, Precision::F64, warn_on_fallback())?.engine,
            gpu: None,
        });
    }
    if want(BackendArg::Gpu) {
        for p in [Precision::F32, Precision::F64] {
            let opts = GpuOptions {
                precision: p,
                allow_software: true,
                ..Default::default()
            };
            match GpuEngine::new(&opts) {
                Ok(g) => {
                    let g = std::sync::Arc::new(g);
                    engines.push(Timed {
                        engine: Box::new(g.clone()),
                        gpu: Some(g),
                    });
                }
                Err(e) => notes.push(format!("gpu {p:?}: {e}")),
            }
        }
    }
    for n in &notes {
        eprintln!("note: {n}");
    }
    if a.engine.backend == BackendArg::Gpu && !engines.iter().any(|e| e.gpu.is_some()) {
        // `--backend gpu` asked for GPU figures: none is a failure (exit 1), not a CPU-only table.
        return Err(anyhow::Error::new(EngineError::Device(format!(
            "bench --backend gpu: no GPU engine ran ({})",
            notes.join("; ")
        ))));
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
    let mut cpu_out = None;
    let mut checks = Vec::new();
    let mut failures = Vec::new();
    for t in &engines {
        let e = t.engine.as_ref();
        eprintln!(
            "bench: {} on {} ({} designs)",
            e.name(),
            e.device(),
            designs.len()
        );
        let kernel = || t.gpu.as_ref().and_then(|g| g.last_kernel_seconds());
        let (mut f, out) = measure_timed(e, &base, &designs, a.repeats, a.mc_trials, &kernel)?;
        f.speedup_vs_reference = Some(f.eaf_per_second / figures[0].eaf_per_second);
        if a.check {
            if let Some(m) = f
                .mc_vs_analytic
                .filter(|m| m.is_nan() || *m > a.mc_tolerance)
            {
                failures.push(format!(
                    "{} {:?}: Monte Carlo 3 sigma {:.3} % from the analytic value (tolerance {} %)",
                    f.name,
                    f.precision,
                    100.0 * m,
                    100.0 * a.mc_tolerance
                ));
            }
            match (&cpu_out, t.gpu.is_some()) {
                (None, false) => cpu_out = Some(out),
                (Some(cpu), true) => {
                    let (geaf_tol, verdict_tol, u) = match f.precision {
                        Precision::F32 => {
                            (a.geaf_tolerance, a.verdict_tolerance, F32_UNIT_ROUNDOFF)
                        }
                        Precision::F64 => (1e-9, 0.0, F64_UNIT_ROUNDOFF),
                    };
                    let g = agreement_within(&base, &designs, &out, cpu, geaf_tol, u);
                    let allowed = (verdict_tol * g.designs as f64).floor() as usize;
                    // A NaN error counts as beyond the tolerance and never excused.
                    if !g.geaf_agrees()
                        || g.verdict_mismatches > allowed
                        || g.finiteness_mismatches > allowed
                    {
                        failures.push(format!(
                            "{} {:?} vs cpu: {} of {} designs beyond the GEAF tolerance {geaf_tol:e} and not excused by their conditioning (worst {:.3e}; {} excused, largest error {:.3e}), {} verdict and {} finiteness mismatches (allowed {allowed})",
                            f.name, f.precision, g.beyond_tolerance - g.excused_by_conditioning,
                            g.designs, g.max_unexcused_rel_geaf_error, g.excused_by_conditioning,
                            g.max_rel_geaf_error, g.verdict_mismatches, g.finiteness_mismatches
                        ));
                    }
                    checks.push(serde_json::json!({
                        "engine": f.name, "precision": f.precision, "against": "cpu", "agreement": g,
                    }));
                }
                _ => {}
            }
        }
        figures.push(f);
    }
    figures[0].speedup_vs_reference = Some(1.0);
    for m in &failures {
        eprintln!("check failed: {m}");
    }
    if a.json {
        print_json(&serde_json::json!({
            "workload": {"designs": designs.len(), "poses_per_design": base.region.pose_count(), "seed": SEED, "repeats": a.repeats, "mc_trials": a.mc_trials},
            "engines": figures,
            "checks": checks,
            "check_failures": failures,
            "notes": notes,
        }))?;
    } else {
        outln!(
            "{:<10} {:<5} {:>10} {:>14} {:>10} {:>18} {:>10}  device",
            "engine",
            "prec",
            "designs",
            "EAF/s",
            "speed-up",
            "MC trial-poses/s",
            "volumes/s"
        );
        for f in &figures {
            outln!(
                "{:<10} {:<5} {:>10} {:>14.4e} {:>10} {:>18} {:>10}  {}",
                f.name,
                format!("{:?}", f.precision).to_lowercase(),
                f.designs,
                f.eaf_per_second,
                f.speedup_vs_reference
                    .map_or("-".into(), |x| format!("{x:.1}x")),
                f.mc_trial_poses_per_second
                    .map_or("-".into(), |m| format!("{m:.4e}")),
                f.volumes_per_second
                    .map_or("-".into(), |v| format!("{v:.0}")),
                f.device
            );
        }
        for c in &checks {
            outln!("check: {c}");
        }
    }
    if failures.is_empty() {
        Ok(())
    } else {
        Err(anyhow::Error::new(EngineError::Device(format!(
            "bench --check: {} check(s) failed",
            failures.len()
        ))))
    }
}
