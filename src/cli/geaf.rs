//! `hsm-gpu geaf`: GEAF and the constraint report of one design or a table of designs.

use super::{bad, engine_json, load_problem, num, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_gpu::design::Problem;
use hsm_gpu::engine::Assessment;
use hsm_gpu::geometry::Geometry;
use hsm_gpu::table::read_designs;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct GeafArgs {
    /// Design file (TOML); with --designs, the base for r_a, lambda_max, region and limits.
    #[arg(long)]
    design: Option<PathBuf>,
    /// A design table (CSV: h,beta,psi,l,r_b,alpha[,r_a,lambda_max]; mm and degrees).
    #[arg(long, requires = "out")]
    designs: Option<PathBuf>,
    /// Output table for --designs ('-' for stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// The violations of an assessment as strings.
pub fn violation_strings(a: &Assessment) -> Vec<String> {
    a.violations.iter().map(|v| v.to_string()).collect()
}

pub fn run(a: &GeafArgs) -> Result<()> {
    match (&a.design, &a.designs) {
        (Some(path), None) => {
            let p = load_problem(path)?;
            let sel = a.engine.select()?;
            let r = sel.engine.assess(&p, &[p.design])?.remove(0);
            let z = Geometry::from_design(&p.design).z_limits();
            if a.json {
                print_json(&serde_json::json!({
                    "geaf": r.geaf_value(),
                    "feasible": r.feasible(),
                    "violations": violation_strings(&r),
                    "poses": r.geaf.poses,
                    "unreachable": r.geaf.unreachable,
                    "out_of_stroke": r.geaf.out_of_stroke,
                    "singular": r.geaf.singular,
                    "z_limits": z.map(|(a, b)| vec![num(a), num(b)]),
                    "engine": engine_json(&sel),
                }))
            } else {
                match r.geaf_value() {
                    Some(g) => println!(
                        "GEAF      {g:.6e}  (mean EAF over {} region poses)",
                        r.geaf.poses
                    ),
                    None => {
                        println!("GEAF      undefined (some region pose unreachable or singular)")
                    }
                }
                if let Some((z0, z1)) = z {
                    println!("z limits  {z0:.3} .. {z1:.3} mm");
                }
                if r.feasible() {
                    println!("feasible  yes");
                } else {
                    println!("feasible  no");
                    for v in &r.violations {
                        println!("  - {v}");
                    }
                }
                Ok(())
            }
        }
        (base, Some(path)) => {
            let base = match base {
                Some(b) => load_problem(b)?,
                None => Problem::new(hsm_gpu::design::Design::paper_initial()),
            };
            let (table, designs) = read_designs(path, &base.design)?;
            let sel = a.engine.select()?;
            let valid: Vec<usize> = (0..designs.len())
                .filter(|&i| designs[i].validate().is_ok())
                .collect();
            let batch: Vec<_> = valid.iter().map(|&i| designs[i]).collect();
            let results = sel.engine.assess(&base, &batch)?;
            let mut by_row: Vec<Option<Assessment>> = vec![None; designs.len()];
            for (i, r) in valid.iter().zip(results) {
                by_row[*i] = Some(r);
            }
            let mut header = table.header.clone();
            header.extend(["feasible", "geaf", "violations"].map(String::from));
            let mut rows = Vec::new();
            let mut feasible = 0;
            for (k, row) in table.rows.iter().enumerate() {
                let mut r = row.clone();
                match &by_row[k] {
                    Some(res) => {
                        feasible += res.feasible() as usize;
                        r.push(res.feasible().to_string());
                        r.push(
                            res.geaf_value()
                                .map(|g| format!("{g:e}"))
                                .unwrap_or_default(),
                        );
                        r.push(violation_strings(res).join(";"));
                    }
                    None => {
                        let e = designs[k].validate().unwrap_err();
                        r.push("false".into());
                        r.push(String::new());
                        r.push(format!("invalid design: {e}"));
                    }
                }
                rows.push(r);
            }
            let out = a.out.as_ref().expect("clap requires --out");
            super::write_csv(out, &header, &rows)
                .with_context(|| format!("writing {}", out.display()))?;
            if a.json {
                print_json(&serde_json::json!({
                    "designs": designs.len(), "feasible": feasible,
                    "invalid": designs.len() - valid.len(), "out": out, "engine": engine_json(&sel)
                }))
            } else {
                eprintln!(
                    "{} designs ({} feasible, {} invalid) written to {}",
                    designs.len(),
                    feasible,
                    designs.len() - valid.len(),
                    out.display()
                );
                Ok(())
            }
        }
        (None, None) => Err(bad(
            "give --design FILE.toml or --designs TABLE.csv --out OUT.csv",
        )),
    }
}
