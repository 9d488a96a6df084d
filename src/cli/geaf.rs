//! `hsm-gpu geaf`: GEAF and the constraint report of one design or a table of designs.

use super::table_out::{check_stdout_format, TableOut, CHUNK};
use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_jobs::report::geaf::{assess_table, geaf, violation_strings};
use hsm_model::design::Problem;
use hsm_model::table::DesignTable;
use hsm_model::task::TaskReport;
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

/// The task's line of the human report.
fn task_line(r: Option<&TaskReport>) -> String {
    let Some(r) = r else {
        return "not evaluated (the design has no region)".into();
    };
    let acc = r.accuracy.map_or(String::new(), |a| {
        format!(
            "; largest 3 sigma {} {:.4} {} of {} allowed",
            a.component, a.value, a.unit, a.limit
        )
    });
    match &r.worst {
        None => format!("all {} task poses pass{acc}", r.poses),
        Some(w) => {
            let p = w.pose;
            format!(
                "{} of {} task poses fail; worst: pose {} ({:.3}, {:.3}, {:.3} mm, {:.3}, {:.3}, \
                 {:.3} deg) {}{}, margin {:.4} {}{acc}",
                r.failing,
                r.poses,
                w.index,
                p[0],
                p[1],
                p[2],
                p[3],
                p[4],
                p[5],
                w.reason,
                w.component.map_or(String::new(), |c| format!(" ({c})")),
                w.margin,
                w.unit
            )
        }
    }
}

pub fn run(a: &GeafArgs) -> Result<()> {
    if a.designs.is_none() && a.out.is_some() {
        return Err(bad(
            "--out writes the table of --designs; the result of one --design is printed on \
             stdout (drop --out, or put the design in a table and give --designs)",
        ));
    }
    if let Some(out) = &a.out {
        check_stdout_format(out, a.json)?;
    }
    match (&a.design, &a.designs) {
        (Some(path), None) => {
            let p = load_problem(path)?;
            let sel = a.engine.select()?;
            let report = geaf(sel.engine.as_ref(), &p)?;
            let (r, z) = (&report.assessment, report.z_limits);
            let task = report.task.flatten();
            if a.json {
                print_json(&report.json(&p, engine_json(&sel)))
            } else {
                match r.geaf_value() {
                    Some(g) => outln!(
                        "GEAF      {g:.6e}  (mean EAF over {} region poses)",
                        r.geaf.poses
                    ),
                    None => {
                        outln!("GEAF      undefined (some region pose unreachable or singular)")
                    }
                }
                if let Some((z0, z1)) = z {
                    outln!("z limits  {z0:.3} .. {z1:.3} mm");
                }
                if p.task.is_some() {
                    outln!("task      {}", task_line(task.as_ref()));
                }
                if r.feasible() {
                    outln!("feasible  yes");
                } else {
                    outln!("feasible  no");
                    for v in &r.violations {
                        outln!("  - {v}");
                    }
                }
                Ok(())
            }
        }
        (base, Some(path)) => {
            let base = match base {
                Some(b) => load_problem(b)?,
                None => Problem::new(hsm_model::design::Design::paper_initial()),
            };
            let out = a.out.as_ref().expect("clap requires --out");
            let mut table = DesignTable::open(path, &base.design)?;
            let sel = a.engine.select()?;
            // The input's own result columns (a table a command wrote) give way to the new ones.
            let keep = table.input_columns();
            let mut header: Vec<String> = keep.iter().map(|&k| table.header()[k].clone()).collect();
            header.extend(["feasible", "geaf", "violations"].map(String::from));
            let mut sink = TableOut::create(out, &header)?;
            let (mut rows, mut designs) = (Vec::new(), Vec::new());
            let (mut count, mut feasible, mut invalid) = (0usize, 0usize, 0usize);
            while table.next_chunk(CHUNK, &mut rows, &mut designs)? > 0 {
                let by_row = assess_table(sel.engine.as_ref(), &base, &designs)?;
                let inputs: Vec<csv::StringRecord> = rows
                    .iter()
                    .map(|r| keep.iter().map(|&k| &r[k]).collect())
                    .collect();
                sink.rows(&inputs, |k| match &by_row[k] {
                    Ok(res) => vec![
                        res.feasible().to_string(),
                        res.geaf_value()
                            .map(|g| format!("{g:e}"))
                            .unwrap_or_default(),
                        violation_strings(res).join(";"),
                    ],
                    Err(e) => {
                        vec![
                            "false".into(),
                            String::new(),
                            format!("invalid design: {e}"),
                        ]
                    }
                })?;
                count += designs.len();
                invalid += by_row.iter().filter(|r| r.is_err()).count();
                feasible += by_row
                    .iter()
                    .filter(|r| r.as_ref().is_ok_and(|r| r.feasible()))
                    .count();
            }
            sink.finish()?;
            if a.json {
                print_json(&serde_json::json!({
                    "designs": count, "feasible": feasible,
                    "invalid": invalid, "out": out, "engine": engine_json(&sel)
                }))
            } else {
                eprintln!(
                    "{} designs ({} feasible, {} invalid) written to {}",
                    count,
                    feasible,
                    invalid,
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
