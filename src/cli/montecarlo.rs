//! `hsm-gpu montecarlo`: Monte Carlo error propagation beside the exact covariance; with
//! `--exact` also through the exact kinematics of the perturbed machine, and with `--scales`
//! the linearity table (one exact run per error scale).

use super::progress::Progress;
use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_jobs::report;
use hsm_model::exact::ExactReport;
use hsm_model::montecarlo::McReport;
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
    /// Also propagate every trial through the exact kinematics of the perturbed machine.
    #[arg(long)]
    exact: bool,
    /// With --exact: multiply every error by this factor.
    #[arg(long, default_value_t = 1.0, requires = "exact")]
    scale: f64,
    /// The linearity table: one exact run per error scale (comma-separated; implies --exact).
    #[arg(long, value_delimiter = ',', num_args = 1.., conflicts_with = "scale")]
    scales: Vec<f64>,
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
pub fn print_report(r: &McReport) -> anyhow::Result<()> {
    outln!(
        "{:<12} {:>14} {:>14} {:>8}",
        "3 sigma",
        "Monte Carlo",
        "analytic",
        "ratio"
    );
    for (j, label) in LABELS.iter().enumerate() {
        outln!(
            "{:<12} {:>14.6} {:>14.6} {:>8.4}",
            label,
            r.three_sigma_mc[j],
            r.three_sigma_analytic[j],
            r.three_sigma_mc[j] / r.three_sigma_analytic[j]
        );
    }
    Ok(())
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
    let [lo, hi] = hsm_model::exact::montecarlo::SCALE_RANGE;
    for s in a.scales.iter().chain([&a.scale]) {
        if !(lo..=hi).contains(s) {
            return Err(bad(format!(
                "--scale/--scales must be in [{lo}, {hi}] (a factor on every error of the budget), got {s}"
            )));
        }
    }
    if !a.scales.is_empty() {
        return run_linearity(a, &p);
    }
    if a.exact {
        return run_exact(a, &p);
    }
    let sel = a.engine.select()?;
    let pb = Progress::bar(a.trials, "trials");
    // An analysis error (a region pose where the model is undefined) is bad input, exit 2.
    let report = sel
        .engine
        .montecarlo(&p, a.trials, a.seed, &|done| pb.set_position(done))?;
    pb.finish();
    if a.json {
        print_json(&report::montecarlo::json(&report, engine_json(&sel)))
    } else {
        outln!(
            "{} trials, seed {}: max over region poses of 3 sigma",
            report.trials,
            report.seed
        );
        print_report(&report)?;
        Ok(())
    }
}

/// `--exact`: the exact-kinematics Monte Carlo at one scale.
fn run_exact(a: &McArgs, p: &hsm_model::Problem) -> Result<()> {
    let sel = a.engine.select()?;
    let pb = Progress::bar(a.trials, "trials");
    let r = sel
        .engine
        .montecarlo_exact(p, a.trials, a.seed, a.scale, &|done| pb.set_position(done))?;
    pb.finish();
    if a.json {
        return print_json(&report::montecarlo::exact_json(&r, engine_json(&sel)));
    }
    outln!(
        "{} trials, seed {}, errors x {}: max over region poses of 3 sigma, linear model and exact kinematics",
        r.linear.trials, r.linear.seed, r.scale
    );
    print_exact_report(&r)?;
    Ok(())
}

/// Print an exact report as a table and its convergence line.
pub fn print_exact_report(r: &ExactReport) -> anyhow::Result<()> {
    outln!(
        "{:<12} {:>14} {:>14} {:>14} {:>11} {:>11} {:>14}",
        "3 sigma",
        "E d_eps (MC)",
        "exact (MC)",
        "analytic",
        "rel. gap",
        "lin. ratio",
        "max |exact-lin|"
    );
    for (j, label) in LABELS.iter().enumerate() {
        outln!(
            "{:<12} {:>14.6} {:>14.6} {:>14.6} {:>11.3e} {:>11.3e} {:>14.4e}",
            label,
            r.linear.three_sigma_mc[j],
            r.three_sigma_exact[j],
            r.linear.three_sigma_analytic[j],
            r.relative_gap[j],
            r.linearisation_ratio[j],
            r.linearisation_error[j]
        );
    }
    outln!("{}", convergence_line(r));
    Ok(())
}

/// One line on the Newton runs.
pub fn convergence_line(r: &ExactReport) -> String {
    let c = &r.convergence;
    format!(
        "Newton: {} of {} trial-poses converged to 1e-9 mm ({} failed), {:.2} iterations on average, at most {}",
        c.converged, c.trial_poses, c.failed, c.iterations_mean, c.iterations_max
    )
}

/// `--scales`: the linearity table.
fn run_linearity(a: &McArgs, p: &hsm_model::Problem) -> Result<()> {
    let sel = a.engine.select()?;
    let n = a.scales.len() as u64;
    let pb = Progress::bar(a.trials * n, "trials");
    let mut reports = Vec::new();
    for (k, s) in a.scales.iter().enumerate() {
        let base = k as u64 * a.trials;
        reports.push(
            sel.engine
                .montecarlo_exact(p, a.trials, a.seed, *s, &|done| {
                    pb.set_position(base + done)
                })?,
        );
    }
    pb.finish();
    if a.json {
        return print_json(&report::montecarlo::linearity_json(
            a.trials,
            a.seed,
            &reports,
            engine_json(&sel),
        ));
    }
    outln!(
        "{} trials, seed {}: the linear model against the exact kinematics as the errors grow",
        a.trials,
        a.seed
    );
    print_linearity_table(&reports)?;
    Ok(())
}

/// The linearity table: per scale, the relative gap of the 3 sigma (largest over components),
/// the linearisation ratio sigma(dX_exact - E d_eps) / sigma(E d_eps) (largest over
/// components and poses), the largest linearisation error of x and theta_x, failures.
pub fn print_linearity_table(reports: &[ExactReport]) -> anyhow::Result<()> {
    outln!(
        "{:>8} {:>14} {:>14} {:>16} {:>18} {:>8} {:>8}",
        "scale",
        "rel. gap 3sig",
        "lin. ratio",
        "max |d x| um",
        "max |d theta_x| deg",
        "iter.",
        "failed"
    );
    for r in reports {
        outln!(
            "{:>8} {:>14.3e} {:>14.3e} {:>16.4e} {:>18.4e} {:>8.2} {:>8}",
            r.scale,
            r.max_relative_gap(),
            r.max_linearisation_ratio(),
            r.linearisation_error[0],
            r.linearisation_error[3],
            r.convergence.iterations_mean,
            r.convergence.failed
        );
    }
    Ok(())
}
