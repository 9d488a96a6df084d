//! `hsm-gpu optimise`: minimise GEAF from a start design.

use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_engines::fast::FastEngine;
use hsm_jobs::optimise::{active, optimise, LogRow, Objective, OptimiseOptions, OptimiseResult};
use hsm_jobs::report::optimise::{optimise_objective, RunError};
use hsm_model::design::{Design, Problem, Var};
use std::path::PathBuf;

#[derive(Clone, Copy, clap::ValueEnum, Debug, PartialEq, Eq)]
pub enum ObjectiveArg {
    Geaf,
    ToleranceCost,
}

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
    /// What to minimise: geaf (the paper's objective), or tolerance-cost (the cost of the
    /// cheapest tolerances that meet --target, as `hsm-gpu tolerance` allocates them).
    #[arg(long, value_enum, default_value = "geaf")]
    objective: ObjectiveArg,
    /// With --objective tolerance-cost: the 3 sigma targets x,y,z,theta_x,theta_y,theta_z (um and
    /// deg).
    #[arg(long, required_if_eq("objective", "tolerance-cost"))]
    target: Option<String>,
    /// With --objective tolerance-cost: rss or worst (as in `hsm-gpu tolerance`).
    #[arg(long, value_enum, default_value = "rss")]
    mode: super::tolerance::ModeArg,
    /// The constraint `volume`: the collision-free workspace volume at R = I must be at least
    /// this (m^3).
    #[arg(long)]
    min_volume: Option<f64>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

pub use hsm_jobs::report::optimise::MAX_MIN_VOLUME_M3;

pub use hsm_jobs::report::design_json;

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
    let pb = super::progress::Progress::spinner("optimise");
    // The f64 polish after an f32 search runs on the fast CPU engine.
    let polish = FastEngine::new();
    let what = match opts.objective {
        Objective::Geaf => "GEAF",
        Objective::ToleranceCost { .. } => "tolerance cost",
    };
    let r = optimise(start, sel.engine.as_ref(), &polish, opts, |row| {
        pb.message(format!(
            "run {} generation {} evaluations {} best {what} {:.5e} sigma {:.2e}",
            row.run, row.generation, row.evaluations, row.best_geaf, row.sigma
        ));
    })?;
    pb.finish();
    Ok((r, sel))
}

pub fn run(a: &OptimiseArgs) -> Result<()> {
    let start = match &a.design {
        Some(p) => load_problem(p)?,
        None => Problem::new(Design::paper_initial()),
    };
    start.design_within_bounds()?;
    if let Some(out) = &a.out {
        // Before the search: a path that cannot be written fails now, not after it.
        hsm_model::io::AtomicFile::create(out)
            .map(drop)
            .map_err(|e| bad(format!("--out {}: cannot write there ({e})", out.display())))?;
    }
    if a.max_evals == 0 {
        return Err(bad("--max-evals: must be at least 1"));
    }
    let objective = match (a.objective, &a.target) {
        (ObjectiveArg::Geaf, None) => Objective::Geaf,
        (ObjectiveArg::Geaf, Some(_)) => {
            return Err(bad("--target: only with --objective tolerance-cost"))
        }
        (ObjectiveArg::ToleranceCost, t) => Objective::ToleranceCost {
            target: super::tolerance::parse_target(t.as_deref().unwrap_or_default())?,
            mode: a.mode.into(),
        },
    };
    if let Some(v) = a.min_volume {
        if !(v.is_finite() && v > 0.0 && v <= MAX_MIN_VOLUME_M3) {
            return Err(bad(format!(
                "--min-volume: must be a positive volume in m^3, at most {MAX_MIN_VOLUME_M3:e}, got {v}"
            )));
        }
    }
    let opts = OptimiseOptions {
        objective,
        seed: a.seed,
        max_evals: a.max_evals,
        restarts: a.restarts,
        min_volume_m3: a.min_volume,
        ..OptimiseOptions::default()
    };
    let (run, sel) = optimise_objective(&start, &opts, |p, o| run_optimiser(p, &a.engine, o))
        .map_err(|e| match e {
            RunError::Search(e) => e,
            RunError::Allocation(e) => {
                anyhow::Error::new(e).context("allocating tolerances at the GEAF optimum")
            }
        })?;
    let (r, versus_geaf) = (&run.result, &run.geaf_optimum);
    if let Some(out) = &a.out {
        let text = format!(
            "# Optimised by hsm-gpu optimise (seed {}): GEAF {:e}\n{}",
            a.seed,
            r.geaf,
            r.best.to_toml()
        );
        hsm_model::io::write_atomic(out, text.as_bytes())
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
        print_json(&run.json(&start, &objective, a.min_volume, engine_json(&sel)))
    } else {
        match r.tolerance_cost {
            Some(c) => outln!(
                "best design (tolerance cost {c:.6}, GEAF {:.6e}, feasible):",
                r.geaf
            ),
            None => outln!("best design (GEAF {:.6e}, feasible):", r.geaf),
        }
        for v in Var::ALL {
            outln!(
                "  {:<6} {:>12.4} {}",
                v.name(),
                r.best.design.get(v),
                v.unit()
            );
        }
        if let (Some(v), Some(min)) = (r.volume_m3, a.min_volume) {
            outln!("collision-free workspace volume {v:.4} m^3 (at least {min} m^3)");
        }
        outln!(
            "{} evaluations in {:.2} s ({} restart(s), stopped: {})",
            r.evaluations,
            r.seconds,
            r.restarts,
            r.stop
        );
        outln!(
            "active constraints: {}",
            if act.is_empty() {
                "none".to_string()
            } else {
                act.join(", ")
            }
        );
        if let (Some((g, cost)), Some(c)) = (&versus_geaf, r.tolerance_cost) {
            outln!(
                "the GEAF optimum (GEAF {:.6e}) needs tolerances costing {cost:.6}: this design's are {:.1}% cheaper",
                g.geaf,
                100.0 * (1.0 - c / cost)
            );
        }
        if let Some(out) = &a.out {
            outln!("written to {}", out.display());
        }
        Ok(())
    }
}
