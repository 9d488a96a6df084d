//! `hsm-gpu montecarlo`: Monte Carlo error propagation beside the exact covariance.

use super::progress::Progress;
use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_gpu::montecarlo::McReport;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct McArgs {
    /// Design file (TOML); its [budget] table sets the error sizes (um).
    #[arg(long)]
    design: PathBuf,
    /// Number of trials.
    #[arg(long, default_value_t = 5000)]
    trials: u64,
    /// Seed of the Philox4x32-10 stream.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

pub const LABELS: [&str; 6] = [
    "x um",
    "y um",
    "z um",
    "theta_x deg",
    "theta_y deg",
    "theta_z deg",
];

/// Print a report as a table.
pub fn print_report(r: &McReport) {
    println!(
        "{:<12} {:>14} {:>14} {:>8}",
        "3 sigma", "Monte Carlo", "analytic", "ratio"
    );
    for (j, label) in LABELS.iter().enumerate() {
        println!(
            "{:<12} {:>14.6} {:>14.6} {:>8.4}",
            label,
            r.three_sigma_mc[j],
            r.three_sigma_analytic[j],
            r.three_sigma_mc[j] / r.three_sigma_analytic[j]
        );
    }
}

pub fn run(a: &McArgs) -> Result<()> {
    let p = load_problem(&a.design)?;
    p.check_montecarlo_memory()?;
    if a.trials < 2 {
        return Err(bad(format!(
            "--trials must be at least 2, got {}",
            a.trials
        )));
    }
    let sel = a.engine.select()?;
    let pb = Progress::bar(a.trials, "trials");
    // An analysis error (a region pose where the model is undefined) is bad input, exit 2.
    let report = sel
        .engine
        .montecarlo(&p, a.trials, a.seed, &|done| pb.set_position(done))?;
    pb.finish();
    if a.json {
        let mut v = serde_json::to_value(&report)?;
        v["engine"] = engine_json(&sel);
        v["units"] = serde_json::json!("x, y, z in um; theta_x, theta_y, theta_z in deg");
        print_json(&v)
    } else {
        println!(
            "{} trials, seed {}: max over region poses of 3 sigma",
            report.trials, report.seed
        );
        print_report(&report);
        Ok(())
    }
}
