//! `hsm-gpu pareto`: the front of GEAF against the collision-free workspace volume.

use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hsm_jobs::pareto::{pareto, Method, ParetoOptions, ParetoResult};
use hsm_jobs::report::pareto::{check_max_error, check_search};
use hsm_model::design::{Design, Problem, Var};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, ValueEnum, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// A CMA-ES run to the least GEAF, then NSGA-II seeded with its designs.
    Hybrid,
    /// Epsilon-constraint CMA-ES runs over volume levels, warm-started from their neighbours.
    EpsCmaes,
    /// NSGA-II (the comparison).
    Nsga2,
}

#[derive(Args, Debug)]
pub struct ParetoArgs {
    /// Start design (TOML); its bounds, region, limits and budget define the problem. Default:
    /// the paper's initial design.
    #[arg(long)]
    design: Option<PathBuf>,
    /// 3 sigma limits x,y,z (um): the room is then the accuracy-constrained volume V_T.
    #[arg(long)]
    max_error: Option<String>,
    /// Volume levels of the search (the front's resolution).
    #[arg(long, default_value_t = 40)]
    points: usize,
    /// Designs evaluated.
    #[arg(long, default_value_t = 10_000)]
    evals: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Search method.
    #[arg(long, value_enum, default_value = "hybrid")]
    method: MethodArg,
    /// Columns per side of the search's volumes (the check uses 4 times as many).
    #[arg(long, default_value_t = hsm_model::room::columns::DEFAULT_COLUMNS)]
    columns: usize,
    /// Write front.csv, front.json and front.png here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// Parse `x,y,z` limits (um).
pub fn parse_max_error(s: &str) -> Result<[f64; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(bad(format!(
            "--max-error needs 3 comma-separated numbers x,y,z (um), got {}",
            parts.len()
        )));
    }
    let mut v = [0.0f64; 3];
    for (k, p) in parts.iter().enumerate() {
        let name = ["x", "y", "z"][k];
        v[k] = p
            .parse()
            .map_err(|_| bad(format!("--max-error: {name} = `{p}` is not a number")))?;
        check_max_error(name, v[k]).map_err(|e| bad(format!("--max-error: {e}")))?;
    }
    Ok(v)
}

pub use hsm_jobs::report::pareto::{result_json, PaperComparison};

/// The figure's markers: the paper's two designs and the front's GEAF end.
fn markers<'a>(cmp: &PaperComparison, r: &'a ParetoResult) -> Vec<hsm_plot::FrontMarker<'a>> {
    let mut m = vec![
        hsm_plot::FrontMarker {
            label: "paper initial",
            geaf: cmp.initial_geaf,
            room_m3: cmp.initial_room_m3,
        },
        hsm_plot::FrontMarker {
            label: "paper optimum",
            geaf: cmp.paper_geaf,
            room_m3: cmp.paper_room_m3,
        },
    ];
    if let Some(d) = r.front.first() {
        m.push(hsm_plot::FrontMarker {
            label: "GEAF optimum",
            geaf: d.geaf,
            room_m3: d.room_m3(),
        });
    }
    m
}

/// front.csv: the design table, GEAF and the volumes, one row per front design.
fn write_front_csv(path: &Path, r: &ParetoResult) -> Result<()> {
    let mut header: Vec<String> = Var::ALL.iter().map(|v| v.name().to_string()).collect();
    header.extend(
        [
            "r_a",
            "lambda_max",
            "geaf",
            "volume_m3",
            "volume_accurate_m3",
        ]
        .map(String::from),
    );
    let rows: Vec<Vec<String>> = r
        .front
        .iter()
        .map(|d| {
            let mut row: Vec<String> = Var::ALL
                .iter()
                .map(|&v| d.design.get(v).to_string())
                .collect();
            row.push(d.design.r_a.to_string());
            row.push(d.design.lambda_max.to_string());
            row.push(format!("{:e}", d.geaf));
            row.push(d.volume_m3.to_string());
            row.push(
                d.volume_accurate_m3
                    .map_or(String::new(), |v| v.to_string()),
            );
            row
        })
        .collect();
    super::write_csv(path, &header, &rows)
}

/// Run the search on `engine` with a progress line on stderr.
pub fn run_search(
    start: &Problem,
    engine: &dyn hsm_engines::engine::Engine,
    opts: &ParetoOptions,
) -> Result<ParetoResult> {
    let pb = super::progress::Progress::spinner("pareto");
    let r = pareto(start, engine, opts, |h| {
        pb.message(format!(
            "evaluations {} front {} hypervolume {:.4}",
            h.evaluations, h.front, h.hypervolume
        ));
    })?;
    pb.finish();
    Ok(r)
}

pub fn options(a: &ParetoArgs) -> Result<ParetoOptions> {
    check_search(a.evals, a.points, a.columns)
        .map_err(|(option, why)| bad(format!("--{option}: {why}")))?;
    Ok(ParetoOptions {
        method: match a.method {
            MethodArg::Hybrid => Method::Hybrid,
            MethodArg::EpsCmaes => Method::EpsilonCmaes,
            MethodArg::Nsga2 => Method::Nsga2,
        },
        evals: a.evals,
        points: a.points,
        seed: a.seed,
        max_error_um: a.max_error.as_deref().map(parse_max_error).transpose()?,
        columns: a.columns,
        check_columns: 4 * a.columns,
    })
}

pub fn run(a: &ParetoArgs) -> Result<()> {
    let start = match &a.design {
        Some(p) => load_problem(p)?,
        None => Problem::new(Design::paper_initial()),
    };
    start.design_within_bounds()?;
    let opts = options(a)?;
    let _lock = a
        .out
        .as_deref()
        .map(|dir| super::claim_out_folder(dir, "pareto", "front.csv, front.json, front.png"))
        .transpose()?;
    let sel = a.engine.select()?;
    let r = run_search(&start, sel.engine.as_ref(), &opts)?;
    let cmp = PaperComparison::of(&start, &r, opts.max_error_um);
    let json = result_json(&r, &cmp, Some(engine_json(&sel)));
    if let Some(dir) = &a.out {
        write_front_csv(&dir.join("front.csv"), &r)?;
        hsm_model::io::write_atomic(
            &dir.join("front.json"),
            serde_json::to_string_pretty(&json)?.as_bytes(),
        )
        .with_context(|| format!("writing {}", dir.join("front.json").display()))?;
        plot_front(
            &dir.join("front.png"),
            &r,
            &cmp,
            opts.max_error_um.is_some(),
        )?;
    }
    if a.json {
        return print_json(&json);
    }
    print_text(&r, &cmp, a.out.as_deref())?;
    Ok(())
}

/// front.png.
pub fn plot_front(
    path: &Path,
    r: &ParetoResult,
    cmp: &PaperComparison,
    accurate: bool,
) -> Result<()> {
    let room = if accurate { "V_T" } else { "V" };
    hsm_plot::front_png(path, r, &markers(cmp, r), room)
        .with_context(|| format!("writing {}", path.display()))
}

fn print_text(r: &ParetoResult, cmp: &PaperComparison, out: Option<&Path>) -> anyhow::Result<()> {
    outln!(
        "accuracy-room front ({}): {} designs, checked by the reference engine ({} rejected)",
        r.method.name(),
        r.front.len(),
        r.rejected
    );
    outln!(
        "{:>12} {:>10} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "GEAF",
        "V (m^3)",
        "h",
        "beta",
        "psi",
        "l",
        "r_b",
        "alpha"
    );
    // At most about 20 rows: every k-th design and the last.
    let k = r.front.len().div_ceil(20).max(1);
    for (i, d) in r.front.iter().enumerate() {
        if i % k != 0 && i + 1 != r.front.len() {
            continue;
        }
        let v = d.design.free_vector();
        outln!(
            "{:>12.4e} {:>10.4} {:>8.1} {:>8.2} {:>8.2} {:>8.1} {:>8.1} {:>8.2}",
            d.geaf,
            d.room_m3(),
            v[0],
            v[1],
            v[2],
            v[3],
            v[4],
            v[5]
        );
    }
    outln!(
        "hypervolume {:.4} (decades x m^3, reference point log10 GEAF = {}, V = {})",
        r.hypervolume,
        r.reference_point[0],
        r.reference_point[1]
    );
    match &cmp.best {
        Some(b) => outln!(
            "paper optimum: GEAF {:.4e} at {:.4} m^3; the front's best with at least that room: \
             GEAF {:.4e} at {:.4} m^3 ({:.3}x the paper's GEAF)",
            cmp.paper_geaf,
            cmp.paper_room_m3,
            b.geaf,
            b.room_m3(),
            b.geaf / cmp.paper_geaf
        ),
        None => outln!(
            "paper optimum: GEAF {:.4e} at {:.4} m^3; no front design has that much room",
            cmp.paper_geaf,
            cmp.paper_room_m3
        ),
    }
    outln!(
        "{} evaluations in {:.1} s (volumes on {} columns per side, checked on {})",
        r.evaluations,
        r.seconds,
        r.columns,
        r.check_columns
    );
    if let Some(dir) = out {
        for f in ["front.csv", "front.json", "front.png"] {
            outln!("wrote {}", dir.join(f).display());
        }
    }
    Ok(())
}
