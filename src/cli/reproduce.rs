//! `hsm-gpu reproduce`: the paper's Table 1 (GEAF) and Table 3 (Monte Carlo 3 sigma) beside this
//! engine's numbers for the paper's designs.

use super::montecarlo::LABELS;
use super::{engine_json, num, print_json, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_gpu::design::Problem;
use hsm_gpu::paper;

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Monte Carlo trials per design (the paper used 5000).
    #[arg(long, default_value_t = paper::TRIALS)]
    trials: u64,
    /// Seed of the Monte Carlo stream.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

struct Row {
    name: &'static str,
    geaf_paper: f64,
    geaf: Option<f64>,
    feasible: bool,
    table3_paper: Option<[f64; 6]>,
    mc: [f64; 6],
    analytic: [f64; 6],
}

pub fn run(a: &ReproduceArgs) -> Result<()> {
    let sel = a.engine.select()?;
    let mut rows = Vec::new();
    for (name, design) in paper::designs() {
        let p = Problem::new(design);
        let r = sel.engine.assess(&p, &[design])?.remove(0);
        let mc = sel.engine.montecarlo(&p, a.trials, a.seed, &|_| {})?;
        let (geaf_paper, table3_paper) = if name == "initial" {
            (paper::GEAF_INITIAL, paper::TABLE3_INITIAL)
        } else {
            (paper::GEAF_OPTIMUM, paper::TABLE3_OPTIMUM)
        };
        rows.push(Row {
            name,
            geaf_paper,
            geaf: r.geaf_value(),
            feasible: r.feasible(),
            table3_paper,
            mc: mc.three_sigma_mc,
            analytic: mc.three_sigma_analytic,
        });
    }
    let (ini, opt) = (&rows[0], &rows[1]);
    let geaf_reduction = match (ini.geaf, opt.geaf) {
        (Some(a), Some(b)) => Some(a / b),
        _ => None,
    };
    let xy_reduction = [0, 1].map(|j| 1.0 - opt.mc[j] / ini.mc[j]);
    if a.json {
        let mut t1 = serde_json::Map::new();
        let mut t3 = serde_json::Map::new();
        for r in &rows {
            t1.insert(
                r.name.into(),
                serde_json::json!({
                    "geaf_paper": r.geaf_paper,
                    "geaf": r.geaf,
                    "ratio": r.geaf.map(|g| g / r.geaf_paper),
                    "feasible": r.feasible,
                }),
            );
            t3.insert(
                r.name.into(),
                serde_json::json!({
                    "paper": r.table3_paper,
                    "mc": r.mc,
                    "analytic": r.analytic,
                    "ratio": r.table3_paper.map(|p| (0..6).map(|j| num(r.mc[j] / p[j])).collect::<Vec<_>>()),
                }),
            );
        }
        print_json(&serde_json::json!({
            "table1": t1,
            "table3": t3,
            "trials": a.trials,
            "seed": a.seed,
            "units": "table3: x, y, z in um; theta_x, theta_y, theta_z in deg",
            "reduction": {
                "geaf": geaf_reduction, "geaf_paper": paper::GEAF_REDUCTION,
                "xy": xy_reduction, "xy_paper": paper::XY_REDUCTION,
            },
            "engine": engine_json(&sel),
        }))
    } else {
        println!("Table 1: GEAF (mean EAF over the 243 region poses)");
        println!(
            "{:<10} {:>14} {:>14} {:>8} {:>9}",
            "design", "paper", "this engine", "ratio", "feasible"
        );
        for r in &rows {
            println!(
                "{:<10} {:>14.4e} {:>14.4e} {:>8.3} {:>9}",
                r.name,
                r.geaf_paper,
                r.geaf.unwrap_or(f64::NAN),
                r.geaf.map_or(f64::NAN, |g| g / r.geaf_paper),
                if r.feasible { "yes" } else { "no" }
            );
        }
        println!(
            "GEAF reduction initial/optimum: this engine {:.1}x, paper {:.1}x",
            geaf_reduction.unwrap_or(f64::NAN),
            paper::GEAF_REDUCTION
        );
        println!();
        println!(
            "Table 3: 3 sigma, max over region poses ({} Monte Carlo trials, seed {})",
            a.trials, a.seed
        );
        println!(
            "{:<10} {:<12} {:>12} {:>12} {:>12}",
            "design", "component", "paper", "Monte Carlo", "analytic"
        );
        for r in &rows {
            for j in 0..6 {
                println!(
                    "{:<10} {:<12} {:>12} {:>12.5} {:>12.5}",
                    r.name,
                    LABELS[j],
                    r.table3_paper
                        .map_or("n/a".to_string(), |p| format!("{:.5}", p[j])),
                    r.mc[j],
                    r.analytic[j]
                );
            }
        }
        println!(
            "x and y 3 sigma of the optimum vs the initial design: {:.0}% and {:.0}% smaller (paper: about {:.0}%)",
            100.0 * xy_reduction[0],
            100.0 * xy_reduction[1],
            100.0 * paper::XY_REDUCTION
        );
        if rows.iter().any(|r| r.table3_paper.is_none()) {
            println!("(the paper's Table 3 values were not available to this build: column 'paper' is n/a)");
        }
        Ok(())
    }
}
