//! `hsm-gpu workspace`: the constant-orientation workspace of a design (volume, z range on the
//! axis, collision-free and accuracy-constrained volumes, status counts) and its sections.

use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_jobs::workspace::{self, WorkspaceError, WorkspaceResult, WorkspaceSpec};
use hsm_plot::workspace::{section_csv, workspace_png};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct WorkspaceArgs {
    /// Design file (TOML); its [budget] sets the error sizes of --max-error.
    #[arg(long)]
    design: PathBuf,
    /// Grid cells per side over the bounding box (N^3 points).
    #[arg(long, default_value_t = workspace::DEFAULT_GRID)]
    grid: usize,
    /// Platform orientation theta,psi,phi (degrees, R = Rx(theta) Ry(psi) Rz(phi)).
    #[arg(long, allow_hyphen_values = true, default_value = "0,0,0")]
    orientation: String,
    /// Also the accuracy-constrained workspace: largest 3 sigma position error <= X (um).
    #[arg(long, allow_hyphen_values = true)]
    max_error: Option<f64>,
    /// Directory for workspace.png and the section tables (section_xy.csv, section_xz.csv).
    #[arg(long)]
    out: Option<PathBuf>,
    /// One JSON object on stdout.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    engine: EngineArgs,
}

/// Parse "theta,psi,phi" (degrees).
fn parse_orientation(text: &str) -> Result<[f64; 3]> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            bad(format!(
                "--orientation `{text}`: expected three numbers theta,psi,phi (degrees)"
            ))
        })?;
    match v[..] {
        [t, p, f] => Ok([t, p, f]),
        _ => Err(bad(format!(
            "--orientation `{text}`: expected three numbers theta,psi,phi (degrees), got {}",
            v.len()
        ))),
    }
}

/// The spec of the arguments, each bad value named by its flag.
fn spec(a: &WorkspaceArgs) -> Result<WorkspaceSpec> {
    let s = WorkspaceSpec {
        grid: a.grid,
        orientation_deg: parse_orientation(&a.orientation)?,
        max_error_um: a.max_error,
        ..Default::default()
    };
    s.validate().map_err(|e| {
        let flag = match e {
            WorkspaceError::Grid(_) => "--grid",
            WorkspaceError::Orientation(_) => "--orientation",
            WorkspaceError::MaxError(_) => "--max-error",
            _ => "design",
        };
        bad(format!("{flag}: {e}"))
    })?;
    Ok(s)
}

fn print_text(r: &WorkspaceResult) -> anyhow::Result<()> {
    let [t, p, f] = r.orientation_deg;
    outln!(
        "constant-orientation workspace at ({t}, {p}, {f}) deg, grid {}^3",
        r.grid
    );
    outln!(
        "box            x {:.1} .. {:.1}, y {:.1} .. {:.1}, z {:.1} .. {:.1} mm",
        r.bounds.lo[0],
        r.bounds.hi[0],
        r.bounds.lo[1],
        r.bounds.hi[1],
        r.bounds.lo[2],
        r.bounds.hi[2]
    );
    outln!(
        "volume         {:.6e} mm^3 ({:.4} m^3), discretisation bound +- {:.3e} mm^3 ({:.2}%)",
        r.volume_mm3,
        r.volume_mm3 * 1e-9,
        r.discretisation_bound_mm3,
        100.0 * r.discretisation_bound_mm3 / r.volume_mm3.max(1e-300)
    );
    if let (Some(v), Some(e)) = (r.volume_half_grid_mm3, r.discretisation_estimate_mm3) {
        outln!(
            "grid N/2       {v:.6e} mm^3: differs by {e:.3e} mm^3 ({:.3}%)",
            100.0 * e / r.volume_mm3.max(1e-300)
        );
    }
    outln!("collision-free {:.6e} mm^3", r.volume_collision_free_mm3);
    if let Some(acc) = &r.accuracy {
        outln!(
            "3 sigma <= {} um: {:.6e} mm^3 ({:.1}% of the workspace), bound +- {:.3e} mm^3",
            acc.max_error_um,
            acc.volume_mm3,
            100.0 * acc.volume_mm3 / r.volume_mm3.max(1e-300),
            acc.discretisation_bound_mm3
        );
    }
    match r.z_range {
        Some([a, b]) => outln!("z on the axis   {a:.4} .. {b:.4} mm"),
        None => outln!("z on the axis   the axis misses the workspace"),
    }
    let c = &r.counts;
    outln!(
        "points         {} (ok {}, out of stroke {}, unreachable {}, singular {}, interfering {})",
        r.points,
        c.ok,
        c.out_of_stroke,
        c.unreachable,
        c.singular,
        c.interfering
    );
    outln!(
        "grid time      {:.3} s ({:.3e} points/s)",
        r.grid_seconds,
        r.points_per_second()
    );
    Ok(())
}

pub fn run(a: &WorkspaceArgs) -> Result<()> {
    let problem = load_problem(&a.design)?;
    let spec = WorkspaceSpec {
        link_clearance: problem.limits.link_clearance,
        ..spec(a)?
    };
    let _lock = a
        .out
        .as_deref()
        .map(|dir| super::claim_out_folder(dir, "workspace", "its sections and summary"))
        .transpose()?;
    let sel = a.engine.select()?;
    let r = workspace::compute(sel.engine.as_ref(), &problem, &spec).map_err(|e| match e {
        WorkspaceError::Engine(e) => anyhow::Error::new(e).context("workspace evaluation failed"),
        e => bad(e),
    })?;
    if let Some(dir) = &a.out {
        let label = a
            .design
            .file_stem()
            .map_or("design".into(), |s| s.to_string_lossy().into_owned());
        workspace_png(&dir.join("workspace.png"), &label, &r)?;
        for (name, s) in [
            ("section_xy.csv", &r.sections[0]),
            ("section_xz.csv", &r.sections[1]),
        ] {
            let path = dir.join(name);
            hsm_model::io::write_atomic(&path, section_csv(s).as_bytes())
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    if a.json {
        print_json(&hsm_jobs::report::workspace::json(&r, engine_json(&sel)))
    } else {
        print_text(&r)?;
        Ok(())
    }
}
