//! `hsm-gpu optimise`: minimise GEAF from a start design.

use super::{engine_json, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_gpu::design::{Design, DesignValues, Problem, Var};
use hsm_gpu::fast::FastEngine;
use hsm_gpu::optimise::{active, optimise, LogRow, OptimiseOptions, OptimiseResult};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct OptimiseArgs {
    /// Start design (TOML); its bounds, region and limits define the problem. Default: the
    /// paper's initial design.
    #[arg(long)]
    design: Option<PathBuf>,
    /// Seed of the optimiser.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the best design here (a design file usable by every command).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write the convergence log (CSV: run, generation, evaluations, popsize, sigma, best_geaf).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Write a PNG plot of best GEAF against evaluations.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Largest number of designs assessed.
    #[arg(long, default_value_t = 40_000)]
    max_evals: usize,
    /// IPOP restarts after the first run (population doubled each time).
    #[arg(long, default_value_t = 1)]
    restarts: usize,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// The design as a JSON table in file units (the keys of a design file).
pub fn design_json(d: &Design) -> serde_json::Value {
    serde_json::to_value(DesignValues::from(d)).expect("plain numbers serialise")
}

/// Write the log CSV.
pub fn write_log(path: &std::path::Path, log: &[LogRow]) -> Result<()> {
    let header: Vec<String> = [
        "run",
        "generation",
        "evaluations",
        "popsize",
        "sigma",
        "best_geaf",
    ]
    .map(String::from)
    .to_vec();
    let rows: Vec<Vec<String>> = log
        .iter()
        .map(|r| {
            vec![
                r.run.to_string(),
                r.generation.to_string(),
                r.evaluations.to_string(),
                r.popsize.to_string(),
                format!("{:e}", r.sigma),
                if r.best_geaf.is_finite() {
                    format!("{:e}", r.best_geaf)
                } else {
                    String::new()
                },
            ]
        })
        .collect();
    super::write_csv(path, &header, &rows)
}

/// Run the optimiser with a progress line on stderr.
pub fn run_optimiser(
    start: &Problem,
    a: &EngineArgs,
    opts: &OptimiseOptions,
) -> Result<(OptimiseResult, super::Selection)> {
    let sel = a.select()?;
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
            .expect("valid template"),
    );
    // The f64 polish after an f32 search runs on the fast CPU engine.
    let polish = FastEngine::new();
    let r = optimise(start, sel.engine.as_ref(), &polish, opts, |row| {
        pb.set_message(format!(
            "run {} generation {} evaluations {} best GEAF {:.5e} sigma {:.2e}",
            row.run, row.generation, row.evaluations, row.best_geaf, row.sigma
        ));
        pb.tick();
    })?;
    pb.finish_and_clear();
    Ok((r, sel))
}

pub fn run(a: &OptimiseArgs) -> Result<()> {
    let start = match &a.design {
        Some(p) => load_problem(p)?,
        None => Problem::new(Design::paper_initial()),
    };
    let opts = OptimiseOptions {
        seed: a.seed,
        max_evals: a.max_evals,
        restarts: a.restarts,
        ..OptimiseOptions::default()
    };
    let (r, sel) = run_optimiser(&start, &a.engine, &opts)?;
    if let Some(out) = &a.out {
        let text = format!(
            "# Optimised by hsm-gpu optimise (seed {}): GEAF {:e}\n{}",
            a.seed,
            r.geaf,
            r.best.to_toml()
        );
        hsm_gpu::io::write_atomic(out, text.as_bytes())
            .with_context(|| format!("writing {}", out.display()))?;
    }
    if let Some(log) = &a.log {
        write_log(log, &r.log).with_context(|| format!("writing {}", log.display()))?;
    }
    if let Some(plot) = &a.plot {
        super::plot_convergence(plot, &r.log)?;
    }
    let act = active(&r.margins);
    if a.json {
        print_json(&serde_json::json!({
            "best": design_json(&r.best.design),
            "geaf": r.geaf,
            "feasible": r.feasible,
            "evaluations": r.evaluations,
            "seconds": r.seconds,
            "stop": r.stop,
            "restarts": r.restarts,
            "active_constraints": act,
            "margins": r.margins,
            "start_geaf": hsm_gpu::engine::assess_reference(&start, hsm_gpu::accuracy::EafMethod::Svd).geaf_value(),
            "engine": engine_json(&sel),
        }))
    } else {
        println!("best design (GEAF {:.6e}, feasible):", r.geaf);
        for v in Var::ALL {
            println!(
                "  {:<6} {:>12.4} {}",
                v.name(),
                r.best.design.get(v),
                v.unit()
            );
        }
        println!(
            "{} evaluations in {:.2} s ({} restart(s), stopped: {})",
            r.evaluations, r.seconds, r.restarts, r.stop
        );
        println!(
            "active constraints: {}",
            if act.is_empty() {
                "none".to_string()
            } else {
                act.join(", ")
            }
        );
        if let Some(out) = &a.out {
            println!("written to {}", out.display());
        }
        Ok(())
    }
}
