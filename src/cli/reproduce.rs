//! `hsm-gpu reproduce`: the whole paper. Table 1 (GEAF and the variables) and Table 3 (Monte
//! Carlo 3 sigma) for the paper's initial design, the paper's optimum and this engine's optimum,
//! the reduction ratios beside the paper's, and a drawing of the three designs.

use super::montecarlo::LABELS;
use super::optimise::{design_json, run_optimiser};
use super::{engine_json, num, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_jobs::optimise::{active, OptimiseOptions};
use hsm_jobs::pareto::ParetoOptions;
use hsm_jobs::workspace;
use hsm_model::design::{Design, Problem, Var};
use hsm_model::paper;
use serde_json::json;
use std::path::PathBuf;

/// Trials of the exact-kinematics line (per design, at Table 2's budget): enough for the
/// linearisation ratio to ~3 % (its relative statistical error is about 1 / sqrt(2 n)).
const EXACT_TRIALS: u64 = 500;

/// Grid of the workspace comparison (cells per side).
const WORKSPACE_GRID: usize = 96;

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// Monte Carlo trials per design (the paper used 5000).
    #[arg(long, default_value_t = paper::TRIALS)]
    trials: u64,
    /// Seed of the Monte Carlo stream and of the optimiser.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Folder for the figures (designs.png, convergence.png, workspace.png, front.png).
    #[arg(
        long = "out",
        visible_alias = "out-dir",
        value_name = "DIR",
        default_value = "out/reproduce"
    )]
    out_dir: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

struct Row {
    name: &'static str,
    design: Design,
    geaf_paper: Option<f64>,
    geaf: Option<f64>,
    feasible: bool,
    table3_paper: Option<[f64; 6]>,
    mc: [f64; 6],
    analytic: [f64; 6],
}

pub fn run(a: &ReproduceArgs) -> Result<()> {
    // Arguments and the output folder are checked before any work.
    if a.trials < 2 {
        return Err(super::bad(format!(
            "--trials must be at least 2, got {}",
            a.trials
        )));
    }
    if !a.no_figures {
        std::fs::create_dir_all(&a.out_dir)
            .with_context(|| format!("cannot create the --out folder {}", a.out_dir.display()))?;
    }
    let start = Problem::new(Design::paper_initial());
    let (opt, sel) = run_optimiser(
        &start,
        &a.engine,
        &OptimiseOptions {
            seed: a.seed,
            ..OptimiseOptions::default()
        },
    )?;
    let designs = [
        (
            "initial",
            Design::paper_initial(),
            Some(paper::GEAF_INITIAL),
            Some(paper::TABLE3_INITIAL),
        ),
        (
            "paper_optimum",
            Design::paper_optimum(),
            Some(paper::GEAF_OPTIMUM),
            Some(paper::TABLE3_OPTIMUM),
        ),
        ("engine_optimum", opt.best.design, None, None),
    ];
    let mut rows = Vec::new();
    for (name, design, geaf_paper, table3_paper) in designs {
        let p = Problem::new(design);
        let r = sel.engine.assess(&p, &[design])?.remove(0);
        let mc = sel.engine.montecarlo(&p, a.trials, a.seed, &|_| {})?;
        rows.push(Row {
            name,
            design,
            geaf_paper,
            geaf: r.geaf_value(),
            feasible: r.feasible(),
            table3_paper,
            mc: mc.three_sigma_mc,
            analytic: mc.three_sigma_analytic,
        });
    }
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(a / b),
        _ => None,
    };
    let reduction_paper_opt = ratio(rows[0].geaf, rows[1].geaf);
    let reduction_engine_opt = ratio(rows[0].geaf, rows[2].geaf);
    let xy = |k: usize| [0, 1].map(|j| 1.0 - rows[k].mc[j] / rows[0].mc[j]);
    // Does the linear model hold at Table 2's budget? The exact kinematics of both paper designs.
    let exact = [&rows[0], &rows[1]].map(|r| {
        sel.engine
            .montecarlo_exact(&Problem::new(r.design), EXACT_TRIALS, a.seed, 1.0, &|_| {})
    });
    let [exact_initial, exact_optimum] = exact;
    let (exact_initial, exact_optimum) = (exact_initial?, exact_optimum?);
    // The workspaces of the three designs (paper Fig. 6), at R = I on the default grid.
    let mut spaces = Vec::new();
    for r in &rows {
        let p = Problem::new(r.design);
        let spec = workspace::WorkspaceSpec {
            grid: WORKSPACE_GRID,
            ..Default::default()
        };
        spaces.push(workspace::compute(sel.engine.as_ref(), &p, &spec)?);
    }
    // The accuracy-room front of the paper's problem (`hsm-gpu pareto` with its defaults).
    let front_problem = Problem::new(Design::paper_initial());
    let front = super::pareto::run_search(
        &front_problem,
        sel.engine.as_ref(),
        &ParetoOptions {
            seed: a.seed,
            ..ParetoOptions::default()
        },
    )?;
    let front_cmp = super::pareto::PaperComparison::of(&front_problem, &front, None);
    let calibration = super::calibrate::paper_optimum_study(a.seed)?;
    let mut figures = Vec::new();
    if !a.no_figures {
        let p = a.out_dir.join("front.png");
        super::pareto::plot_front(&p, &front, &front_cmp, false)?;
        figures.push(p);
        let w = a.out_dir.join("workspace.png");
        let labelled: Vec<(&str, &workspace::WorkspaceResult)> =
            rows.iter().map(|r| r.name).zip(&spaces).collect();
        hsm_plot::workspace::workspace_comparison_png(&w, &labelled)
            .with_context(|| format!("cannot write {}", w.display()))?;
        figures.push(w);
        let f = a.out_dir.join("designs.png");
        let labelled: Vec<(&str, Design)> = rows.iter().map(|r| (r.name, r.design)).collect();
        super::plot_designs(&f, &labelled)?;
        figures.push(f);
        let c = a.out_dir.join("convergence.png");
        super::plot_convergence(&c, &opt.log)?;
        figures.push(c);
    }
    if a.json {
        let mut t1 = serde_json::Map::new();
        let mut t3 = serde_json::Map::new();
        for r in &rows {
            let key = if r.name == "paper_optimum" {
                "optimum"
            } else {
                r.name
            };
            t1.insert(
                key.into(),
                serde_json::json!({
                    "geaf_paper": r.geaf_paper,
                    "geaf": r.geaf,
                    "ratio": ratio(r.geaf, r.geaf_paper),
                    "feasible": r.feasible,
                    "design": design_json(&r.design),
                }),
            );
            t3.insert(
                key.into(),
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
            "table3_residual": paper::TABLE3_RESIDUAL,
            "reduction": {
                "geaf_paper_optimum": reduction_paper_opt,
                "geaf_engine_optimum": reduction_engine_opt,
                "geaf_paper": paper::GEAF_REDUCTION,
                "xy_paper_optimum": xy(1),
                "xy_engine_optimum": xy(2),
                "xy_paper": paper::XY_REDUCTION,
            },
            "optimiser": {
                "evaluations": opt.evaluations, "seconds": opt.seconds,
                "active_constraints": active(&opt.margins),
            },
            "workspace": rows.iter().zip(&spaces).map(|(r, w)| (r.name.to_string(), json!({
                "volume_mm3": num(w.volume_mm3),
                "volume_collision_free_mm3": num(w.volume_collision_free_mm3),
                "z_range": w.z_range.map(|z| z.map(num)),
                "grid": w.grid,
            }))).collect::<serde_json::Map<_, _>>(),
            "front": {
                "designs": front.front.len(),
                "hypervolume": front.hypervolume,
                "reference_point": front.reference_point,
                "evaluations": front.evaluations,
                "seconds": front.seconds,
                "least_geaf": front.front.first().map(|d| json!({"geaf": d.geaf, "volume_m3": d.volume_m3})),
                "most_room": front.front.last().map(|d| json!({"geaf": d.geaf, "volume_m3": d.volume_m3})),
                "dominates_paper_optimum": front_cmp.json(),
            },
            "figures": figures,
            "calibration": super::calibrate::study_json(&calibration),
            "exact_kinematics": {
                "trials": EXACT_TRIALS,
                "initial": {
                    "relative_gap": exact_initial.relative_gap.map(num),
                    "linearisation_ratio": exact_initial.linearisation_ratio.map(num),
                    "failed": exact_initial.convergence.failed,
                },
                "optimum": {
                    "relative_gap": exact_optimum.relative_gap.map(num),
                    "linearisation_ratio": exact_optimum.linearisation_ratio.map(num),
                    "failed": exact_optimum.convergence.failed,
                },
            },
            "engine": engine_json(&sel),
        }))
    } else {
        outln!("Table 1: designs and GEAF (mean EAF over the 243 region poses)");
        out!("{:<16}", "");
        for r in &rows {
            out!(" {:>15}", r.name);
        }
        outln!();
        for v in Var::ALL {
            out!("{:<16}", format!("{} ({})", v.name(), v.unit()));
            for r in &rows {
                out!(" {:>15.4}", r.design.get(v));
            }
            outln!();
        }
        let line = |label: &str, f: &dyn Fn(&Row) -> String| -> Result<()> {
            out!("{label:<16}");
            for r in &rows {
                out!(" {:>15}", f(r));
            }
            outln!();
            Ok(())
        };
        line("GEAF paper", &|r| {
            r.geaf_paper.map_or("-".into(), |g| format!("{g:.4e}"))
        })?;
        line("GEAF engine", &|r| {
            r.geaf.map_or("undefined".into(), |g| format!("{g:.4e}"))
        })?;
        line("engine/paper", &|r| {
            ratio(r.geaf, r.geaf_paper).map_or("-".into(), |x| format!("{x:.3}"))
        })?;
        line("feasible", &|r| {
            (if r.feasible { "yes" } else { "no" }).into()
        })?;
        outln!(
            "GEAF reduction from the initial design: paper optimum {:.1}x (paper reports {:.1}x), engine optimum {:.1}x",
            reduction_paper_opt.unwrap_or(f64::NAN),
            paper::GEAF_REDUCTION,
            reduction_engine_opt.unwrap_or(f64::NAN)
        );
        outln!(
            "engine optimum: {} evaluations in {:.2} s; active constraints: {}",
            opt.evaluations,
            opt.seconds,
            active(&opt.margins).join(", ")
        );
        outln!();
        outln!(
            "Table 3: 3 sigma, max over region poses ({} Monte Carlo trials, seed {}; exact value in brackets)",
            a.trials, a.seed
        );
        out!("{:<12}", "component");
        for r in &rows {
            out!(" {:>24}", r.name);
            if r.table3_paper.is_some() {
                out!(" {:>10} {:>6}", "paper", "ratio");
            }
        }
        outln!();
        for (j, label) in LABELS.iter().enumerate() {
            out!("{label:<12}");
            for r in &rows {
                out!(" {:>24}", format!("{:.5} [{:.5}]", r.mc[j], r.analytic[j]));
                if let Some(p) = r.table3_paper {
                    out!(" {:>10} {:>6.3}", format!("{:.5}", p[j]), r.mc[j] / p[j]);
                }
            }
            outln!();
        }
        outln!("(ratio: this engine's Monte Carlo / the paper's)");
        let [x1, y1] = xy(1);
        let [x2, y2] = xy(2);
        outln!(
            "x and y 3 sigma vs the initial design: paper optimum {:.0}% / {:.0}% smaller, engine optimum {:.0}% / {:.0}% smaller (paper: about {:.0}%)",
            100.0 * x1,
            100.0 * y1,
            100.0 * x2,
            100.0 * y2,
            100.0 * paper::XY_REDUCTION
        );
        outln!("{}", paper::TABLE3_RESIDUAL);
        outln!(
            "Exact kinematics at Table 2's budget ({EXACT_TRIALS} trials): |dX_exact - E d_eps| / |E d_eps| {:.1e} initial, {:.1e} paper optimum; 3 sigma moves by {:.1e} / {:.1e} (relative; {} / {} Newton failures)",
            exact_initial.max_linearisation_ratio(),
            exact_optimum.max_linearisation_ratio(),
            exact_initial.max_relative_gap(),
            exact_optimum.max_relative_gap(),
            exact_initial.convergence.failed,
            exact_optimum.convergence.failed
        );
        outln!();
        outln!("Workspace at R = I (paper Fig. 6; grid {WORKSPACE_GRID}^3 over a box that contains it)");
        outln!(
            "{:<16} {:>14} {:>20} {:>22}",
            "",
            "volume (m^3)",
            "collision-free (m^3)",
            "z range on axis (mm)"
        );
        for (r, w) in rows.iter().zip(&spaces) {
            let z = w
                .z_range
                .map_or("-".into(), |[lo, hi]| format!("{lo:.1} .. {hi:.1}"));
            outln!(
                "{:<16} {:>14.4} {:>20.4} {:>22}",
                r.name,
                w.volume_mm3 * 1e-9,
                w.volume_collision_free_mm3 * 1e-9,
                z
            );
        }
        outln!();
        if let (Some(lo), Some(hi)) = (front.front.first(), front.front.last()) {
            outln!(
                "Accuracy-room front (hsm-gpu pareto, {} evaluations in {:.1} s): {} designs from GEAF {:.4e} at {:.3} m^3 to {:.4e} at {:.3} m^3; hypervolume {:.3}",
                front.evaluations,
                front.seconds,
                front.front.len(),
                lo.geaf,
                lo.volume_m3,
                hi.geaf,
                hi.volume_m3,
                front.hypervolume
            );
        }
        match &front_cmp.best {
            Some(b) => outln!(
                "paper optimum: GEAF {:.4e} at {:.4} m^3; the front's best with at least that room: GEAF {:.4e} at {:.4} m^3 ({:.3}x the paper's GEAF)",
                front_cmp.paper_geaf, front_cmp.paper_room_m3, b.geaf, b.volume_m3, b.geaf / front_cmp.paper_geaf
            ),
            None => outln!("paper optimum: no front design has its room"),
        }
        outln!("{}", super::calibrate::study_line(&calibration));
        for f in &figures {
            outln!("figure: {}", f.display());
        }
        Ok(())
    }
}
