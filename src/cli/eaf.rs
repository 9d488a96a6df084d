//! `hsm-gpu eaf`: EAF at one pose or at every pose of a table.

use super::table_out::{check_stdout_format, TableOut, CHUNK};
use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::Result;
use clap::Args;
use hsm_jobs::report::eaf::eaf_at;
use hsm_model::accuracy::PoseStatus;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, Pose};
use hsm_model::table::{pose_component_error, PoseTable, POSE_COLUMNS};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct EafArgs {
    /// Design file (TOML; lengths mm, angles degrees).
    #[arg(long)]
    design: PathBuf,
    /// One pose: x,y,z,theta,psi,phi. x, y, z: the platform centre in mm (base frame, z up);
    /// theta, psi, phi: degrees, rotation R = Rx(theta) Ry(psi) Rz(phi). Write --pose=-30,...
    /// when the first value is negative.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "poses")]
    pose: Option<String>,
    /// A pose table (CSV with header x,y,z,theta,psi,phi; mm and degrees as for --pose).
    #[arg(long, requires = "out")]
    poses: Option<PathBuf>,
    /// Output table for --poses ('-' for stdout): the input columns, then
    /// reachable,in_stroke,eaf,lambda1..lambda6 (mm),status.
    #[arg(long)]
    out: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// Parse "x,y,z,theta,psi,phi": six finite numbers within the pose limits; an error names the
/// component at fault.
pub fn parse_pose(text: &str) -> Result<Pose> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 6 {
        return Err(bad(format!(
            "--pose `{text}`: expected six numbers x,y,z,theta,psi,phi (mm, degrees), got {}",
            parts.len()
        )));
    }
    let mut v = [0.0; 6];
    for (k, part) in parts.iter().enumerate() {
        let name = POSE_COLUMNS[k];
        v[k] = part.parse::<f64>().map_err(|_| {
            bad(format!(
                "--pose `{text}`: component {name} `{part}` is not a number (expected \
                 x,y,z,theta,psi,phi in mm and degrees)"
            ))
        })?;
        if let Some(why) = pose_component_error(k, v[k]) {
            return Err(bad(format!("--pose `{text}`: component {name}: {why}")));
        }
    }
    Ok(Pose::from_degrees(v[0], v[1], v[2], v[3], v[4], v[5]))
}

pub fn run(a: &EafArgs) -> Result<()> {
    if a.pose.is_some() && a.out.is_some() {
        return Err(bad(
            "--out writes the table of --poses; the result at one --pose is printed on stdout \
             (drop --out, or put the pose in a table and give --poses)",
        ));
    }
    if let Some(out) = &a.out {
        check_stdout_format(out, a.json)?;
    }
    let problem = load_problem(&a.design)?;
    let g = Geometry::from_design(&problem.design);
    match (&a.pose, &a.poses) {
        (Some(text), None) => {
            let pose = parse_pose(text)?;
            let sel = a.engine.select()?;
            let at = eaf_at(sel.engine.as_ref(), &problem.design, &pose)?;
            let (v, sol) = (at.value, at.solution);
            if a.json {
                print_json(&at.json(engine_json(&sel)))?;
            } else {
                match sol {
                    None => outln!("unreachable: no inverse kinematics at this pose"),
                    Some(s) => {
                        outln!("status    {}", v.status.name());
                        outln!("EAF       {:.6e}", v.eaf);
                        outln!(
                            "lambda    {} mm{}",
                            s.lambda
                                .iter()
                                .map(|l| format!("{l:.4}"))
                                .collect::<Vec<_>>()
                                .join(", "),
                            if s.in_stroke { "" } else { " (out of stroke)" }
                        );
                    }
                }
            }
            // The result is printed either way; a pose where the model is undefined is still
            // an input the design cannot serve: exit 2 with the reason.
            match v.status {
                PoseStatus::Unreachable => Err(bad(format!(
                    "pose {text} is unreachable for this design (no inverse kinematics)"
                ))),
                PoseStatus::Singular => Err(bad(format!(
                    "pose {text} is a singular configuration of this design (EAF infinite)"
                ))),
                PoseStatus::Ok | PoseStatus::OutOfStroke => Ok(()),
            }
        }
        (None, Some(path)) => {
            let out = a.out.as_ref().expect("clap requires --out");
            let mut table = PoseTable::open(path)?;
            let sel = a.engine.select()?;
            let mut header = table.header().to_vec();
            header.extend(["reachable", "in_stroke", "eaf"].map(String::from));
            header.extend((1..=6).map(|i| format!("lambda{i}")));
            header.push("status".into());
            let mut sink = TableOut::create(out, &header)?;
            let (mut rows, mut poses) = (Vec::new(), Vec::new());
            let designs = vec![problem.design; CHUNK];
            let (mut count, mut ok) = (0usize, 0usize);
            while table.next_chunk(CHUNK, &mut rows, &mut poses)? > 0 {
                let values = sel.engine.eaf_pairs(&designs[..poses.len()], &poses)?;
                sink.rows(&rows, |k| {
                    let v = &values[k];
                    let sol = inverse(&g, &poses[k]).ok();
                    let mut r = Vec::with_capacity(10);
                    r.push(v.status.reachable().to_string());
                    r.push(sol.map(|s| s.in_stroke).unwrap_or(false).to_string());
                    r.push(if v.eaf.is_finite() {
                        format!("{:e}", v.eaf)
                    } else {
                        String::new()
                    });
                    for i in 0..6 {
                        r.push(sol.map(|s| format!("{}", s.lambda[i])).unwrap_or_default());
                    }
                    r.push(v.status.name().into());
                    r
                })?;
                count += poses.len();
                ok += values.iter().filter(|v| v.eaf.is_finite()).count();
            }
            sink.finish()?;
            if a.json {
                print_json(&serde_json::json!({
                    "poses": count, "finite": ok, "out": out, "engine": engine_json(&sel)
                }))
            } else {
                eprintln!(
                    "{} poses, {} with a finite EAF, written to {}",
                    count,
                    ok,
                    out.display()
                );
                Ok(())
            }
        }
        _ => Err(bad(
            "give --pose x,y,z,theta,psi,phi or --poses FILE.csv --out OUT.csv",
        )),
    }
}
