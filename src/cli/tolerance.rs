//! `hsm-gpu tolerance`: the error groups' contributions to each pose component and, with
//! `--target`, the cost-optimal tolerances (crate::tolerance), checked by Monte Carlo.

// The tables print column k of several arrays at once.
#![allow(clippy::needless_range_loop)]

use super::{bad, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hsm_jobs::report::tolerance::{monte_carlo_check, report_json, Analysis};
use hsm_model::design::Problem;
use hsm_model::error_groups::ErrorGroup;
use hsm_model::tolerance::sensitivity::budget_from;
use hsm_model::tolerance::tradeoff::TradeoffPoint;
use hsm_model::tolerance::{
    Allocation, Contributions, Mode, Target, ToleranceError, COMPONENTS, COMPONENT_UNITS,
};
use serde_json::Value;
use std::path::PathBuf;

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq, Eq)]
pub enum ModeArg {
    Rss,
    Worst,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::Rss => Mode::Rss,
            ModeArg::Worst => Mode::Worst,
        }
    }
}

#[derive(Args, Debug)]
pub struct ToleranceArgs {
    /// Design file (TOML); [budget], [cost] and [tolerance_limits] are used.
    #[arg(long)]
    design: PathBuf,
    /// Targets x,y,z,theta_x,theta_y,theta_z (3 sigma; um and deg): allocate tolerances.
    #[arg(long)]
    target: Option<String>,
    /// rss: 3 sqrt(sum of variances) <= target; worst: the worst-case stack <= target.
    #[arg(long, value_enum, default_value = "rss")]
    mode: ModeArg,
    /// One tolerance per chain and group (30) instead of per group (5).
    #[arg(long)]
    per_chain: bool,
    /// Folder for contributions.png, tradeoff.png and allocated.toml.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Monte Carlo trials that check the allocation (0: no check).
    #[arg(long, default_value_t = 5000)]
    trials: u64,
    /// Seed of the Monte Carlo check.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// Parse `x,y,z,theta_x,theta_y,theta_z`.
pub fn parse_target(s: &str) -> Result<Target> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(bad(format!(
            "--target needs 6 comma-separated numbers x,y,z,theta_x,theta_y,theta_z (um, deg), got {}",
            parts.len()
        )));
    }
    let mut v = [0.0; 6];
    for (k, p) in parts.iter().enumerate() {
        v[k] = p.parse().map_err(|_| {
            bad(format!(
                "--target: {} = `{}` is not a number",
                COMPONENTS[k],
                hsm_model::error::cut(p, 40)
            ))
        })?;
    }
    Target::new(v).map_err(bad)
}

/// Bad input (exit 2) for errors the user can fix; runtime failure otherwise.
fn classify(e: ToleranceError) -> anyhow::Error {
    match e {
        ToleranceError::Solver { .. } => anyhow::anyhow!(e),
        e => bad(e),
    }
}

fn print_contributions(c: &Contributions, per_chain: bool) -> anyhow::Result<()> {
    outln!("variance shares, %, at each component's worst region pose (region mean in brackets)");
    out!("{:<16}", "group");
    for k in 0..6 {
        out!(" {:>17}", COMPONENTS[k]);
    }
    outln!();
    for g in ErrorGroup::ALL {
        out!("{:<16}", g.name());
        for k in 0..6 {
            let w = Contributions::per_group(&c.at_worst[k], &c.sources)[g.index()];
            let m = Contributions::per_group(&c.mean[k], &c.sources)[g.index()];
            out!(" {:>8.2} ({:>6.2})", 100.0 * w, 100.0 * m);
        }
        outln!();
    }
    out!("{:<16}", "3 sigma");
    for k in 0..6 {
        out!(" {:>13.6} {:<3}", c.three_sigma[k], COMPONENT_UNITS[k]);
    }
    outln!();
    out!("{:<16}", "worst pose");
    for k in 0..6 {
        out!(" {:>17}", c.worst_pose[k]);
    }
    outln!();
    if per_chain {
        outln!("per chain (shares at the worst pose, %):");
        for (s, src) in c.sources.iter().enumerate() {
            out!("  {:<18}", src.label());
            for k in 0..6 {
                out!(" {:>8.3}", 100.0 * c.at_worst[k][s]);
            }
            outln!();
        }
    }
    Ok(())
}

fn print_allocation(
    a: &Allocation,
    p: &Problem,
    mc: Option<&(Value, [f64; 6])>,
) -> anyhow::Result<()> {
    outln!();
    outln!(
        "allocation ({} mode, target {}): minimise sum c_g / t_g",
        a.mode.name(),
        COMPONENTS
            .iter()
            .zip(a.target.0)
            .zip(COMPONENT_UNITS)
            .map(|((c, t), u)| format!("{c} {t} {u}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    outln!(
        "{:<20} {:>12} {:>12} {:>12}",
        "source",
        "tolerance um",
        "budget um",
        "uniform um"
    );
    for (src, t) in a.sources.iter().zip(&a.tolerances) {
        let b = src.tolerance_in(&p.budget);
        outln!(
            "{:<20} {:>12.4} {:>12.4} {:>12.4}",
            src.label(),
            t,
            b,
            b * a.uniform_scale
        );
    }
    outln!(
        "cost {:.6}; the budget scaled by {:.4} meets the target at cost {:.6}{}: reduction {:.1} %",
        a.cost,
        a.uniform_scale,
        a.uniform_cost,
        if a.uniform_within_limits {
            ""
        } else {
            " (outside the tolerance limits)"
        },
        100.0 * a.cost_reduction
    );
    outln!(
        "certificate: duality gap {:.3e} (relative {:.3e}), dual residual {:.2e}; {} undominated (pose, component) constraints, {} iterations",
        a.duality_gap,
        a.duality_gap / a.cost,
        a.dual_residual,
        a.constraints,
        a.iterations
    );
    outln!("active constraints (pose, component, value, multiplier):");
    for c in &a.active {
        outln!(
            "  pose {:>3} {:<8} {:>12.6} {:<3} multiplier {:.6}",
            c.pose,
            COMPONENTS[c.component],
            c.value,
            COMPONENT_UNITS[c.component],
            c.multiplier
        );
    }
    out!("{:<16}", "3 sigma");
    for k in 0..6 {
        out!(" {:>12.6}", a.three_sigma[k]);
    }
    outln!();
    if a.mode == Mode::Worst {
        out!("{:<16}", "worst bound");
        for k in 0..6 {
            out!(" {:>12.6}", a.achieved[k]);
        }
        outln!();
    }
    if let Some((v, measured)) = mc {
        out!("{:<16}", "Monte Carlo");
        for m in measured {
            out!(" {:>12.6}", m);
        }
        outln!();
        outln!(
            "Monte Carlo check ({} trials, {}): {}",
            v["trials"],
            v["engine"].as_str().unwrap_or("cpu"),
            if v["meets_target"].as_bool() == Some(true) {
                "meets the target within its statistical error"
            } else {
                "MISSES the target"
            }
        );
    }
    Ok(())
}

pub fn run(a: &ToleranceArgs) -> Result<()> {
    let p = load_problem(&a.design)?;
    let target = a.target.as_deref().map(parse_target).transpose()?;
    let mode = match a.mode {
        ModeArg::Rss => Mode::Rss,
        ModeArg::Worst => Mode::Worst,
    };
    let an = Analysis::new(&p, a.per_chain).map_err(bad)?;
    let (es, c) = (&an.error_matrices, &an.contributions);
    let name = a.design.display().to_string();
    let _lock = a
        .out
        .as_deref()
        .map(|dir| {
            super::claim_out_folder(dir, "tolerance", "its tables, charts and allocated.toml")
        })
        .transpose()?;
    if let Some(out) = &a.out {
        let path = out.join("contributions.png");
        hsm_plot::tolerance::pareto_png(
            &path,
            c,
            &format!("{name}: error-source contributions to each pose component"),
        )
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    }

    let mut alloc: Option<(Allocation, Vec<TradeoffPoint>)> = None;
    if let Some(target) = target {
        alloc = Some(an.allocate(&p, target, mode).map_err(classify)?);
    }

    // Monte Carlo check of the allocation: per group through the selected engine, per chain on
    // the CPU (the engines take one tolerance per group).
    let mut mc: Option<(Value, [f64; 6])> = None;
    if let (Some((al, _)), true) = (&alloc, a.trials >= 2) {
        mc = Some(monte_carlo_check(
            &p,
            es,
            al,
            a.per_chain,
            a.trials,
            a.seed,
            || a.engine.select(),
        )?);
    }

    if let (Some(out), Some((al, curve))) = (&a.out, &alloc) {
        let path = out.join("tradeoff.png");
        hsm_plot::tolerance::tradeoff_png(
            &path,
            curve,
            &format!(
                "{name}: optimal tolerance cost against the target ({} mode{})",
                al.mode.name(),
                if a.per_chain { ", per chain" } else { "" }
            ),
        )
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
        if !a.per_chain {
            let t: [f64; 5] = std::array::from_fn(|g| al.tolerances[g]);
            let q = Problem {
                budget: budget_from(&t),
                ..p
            };
            let text = format!(
                "# {name} with the cost-optimal tolerances of `hsm-gpu tolerance` ({} mode) as [budget]\n{}",
                al.mode.name(),
                q.to_toml()
            );
            let path = out.join("allocated.toml");
            hsm_model::io::write_atomic(&path, text.as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }

    if a.json {
        let v = report_json(
            &name,
            mode,
            a.per_chain,
            c,
            alloc.as_ref(),
            mc.as_ref().map(|(m, _)| m),
        );
        print_json(&v)
    } else {
        print_contributions(c, a.per_chain)?;
        if let Some((al, _)) = &alloc {
            print_allocation(al, &p, mc.as_ref())?;
        }
        if let Some(out) = &a.out {
            outln!("plots written to {}", out.display());
        }
        Ok(())
    }
}
