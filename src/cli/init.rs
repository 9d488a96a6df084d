//! `hsm-gpu init FILE`: a commented design file to start from, with every table and its
//! defaults (formatted from the model's own defaults, so the file always says what a file
//! without the table means). An existing file is never overwritten.

use super::bad;
use anyhow::{Context, Result};
use clap::Args;
use hsm_model::design::{
    DesignValues, Problem, Var, DEFAULT_TASK_GRID, DEFAULT_TASK_LEVELS, MAX_TASK_POSES,
};
use hsm_model::error_groups::ErrorGroup;
use hsm_model::paper;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct InitArgs {
    /// The design file to write (TOML); refused if it exists.
    file: PathBuf,
}

/// A number as TOML writes it (always with a decimal point or an exponent).
fn n(v: f64) -> String {
    format!("{v:?}")
}

/// `[lo, hi]`.
fn pair(v: [f64; 2]) -> String {
    format!("[{}, {}]", n(v[0]), n(v[1]))
}

/// `key = value` with its comment, the comments aligned.
fn line(w: &mut String, key: &str, value: &str, comment: &str) {
    let kv = format!("{key} = {value}");
    if comment.is_empty() {
        let _ = writeln!(w, "{kv}");
    } else {
        let _ = writeln!(w, "{kv:<23} # {comment}");
    }
}

/// The text of the file: the paper's initial design and every table at its default.
pub fn template() -> String {
    let d = paper::INITIAL;
    let p = Problem::new(d.to_design());
    let mut s = String::new();
    let w = &mut s;
    // Writing to a String cannot fail.
    let _ = writeln!(
        w,
        "# A HexaSlide (6-PUS) design file, written by `hsm-gpu init`. Lengths in mm, angles in\n\
         # degrees, error sizes in um. Every table below is optional: a table left out, or a key\n\
         # left out of a table, takes the default written here. Unknown keys are an error.\n\
         # The model behind each key is in docs/model.md, the limits of each number in\n\
         # docs/formats.md.\n\
         \n\
         # The design: the paper's initial design (Ryu & Cha, Table 1); replace it with yours.\n\
         # r_a and lambda_max are fixed by the designer; optimise moves the other six."
    );
    let comments = [
        "mm, radius of the circle through the rail start points",
        "mm, actuator stroke (slider travel along its rail)",
        "mm, chord between the two rail starts of a pair",
        "deg, rail inclination above the base plane",
        "deg, angle at the platform centre between the two joints of a pair",
        "mm, link length",
        "mm, radius of the circle through the platform joints",
        "deg, splay of the rails of a pair about the vertical",
    ];
    for ((name, v), c) in DesignValues::FIELDS.iter().zip(d.to_array()).zip(comments) {
        line(w, name, &n(v), c);
    }

    let r = p.region;
    let _ = writeln!(
        w,
        "\n# The central region over which GEAF is averaged: the centre and the 8 vertices of a\n\
         # box, each at levels^3 orientations over [-angle, angle] (9 x 27 = 243 poses).\n\
         [region]"
    );
    line(w, "half_x", &n(r.half_x), "mm, half-width of the box in x");
    line(w, "half_y", &n(r.half_y), "mm");
    line(w, "half_z", &n(r.half_z), "mm");
    line(
        w,
        "angle",
        &n(r.angle),
        "deg, largest |theta|, |psi|, |phi|",
    );
    line(
        w,
        "levels",
        &r.levels.to_string(),
        "orientation levels per axis (1 to 64)",
    );
    line(
        w,
        "height_fraction",
        &n(r.height_fraction),
        "centre height: this fraction of the way from z_min to z_max",
    );

    let _ = writeln!(
        w,
        "\n# The error budget (the paper's Table 2), um: half-widths of uniform errors\n\
         # (actuator, link), radii of uniform balls (the joints and the rail alignment).\n\
         [budget]"
    );
    let b = p.budget;
    for (name, v, c) in [
        (
            "actuator",
            b.actuator,
            "half-width of the slider position error",
        ),
        ("link", b.link, "half-width of the link length error"),
        (
            "platform_joint",
            b.platform_joint,
            "radius, platform joint position",
        ),
        ("base_joint", b.base_joint, "radius, rail start position"),
        (
            "rail_alignment",
            b.rail_alignment,
            "radius, rail direction times travel",
        ),
    ] {
        line(w, name, &n(v), c);
    }

    let _ = writeln!(
        w,
        "\n# Bounds [lo, hi] of the six free variables: optimise, sweep and pareto search inside.\n\
         [bounds]"
    );
    for v in Var::ALL {
        line(w, v.name(), &pair(p.bounds.of(v)), v.unit());
    }

    let l = p.limits;
    let _ = writeln!(w, "\n# Limits of the constraints (mm).\n[limits]");
    line(
        w,
        "joint_spacing",
        &n(l.joint_spacing),
        "smallest chord between neighbouring platform joints",
    );
    line(
        w,
        "actuator_width",
        &n(l.actuator_width),
        "smallest distance between neighbouring rails",
    );
    line(
        w,
        "link_clearance",
        &n(l.link_clearance),
        "smallest distance of a link from other rails and links",
    );

    let _ = writeln!(
        w,
        "\n# Cost coefficients c_g of the tolerance cost sum c_g / t_g (hsm-gpu tolerance).\n\
         [cost]"
    );
    for g in ErrorGroup::ALL {
        line(w, g.name(), &n(p.cost.of(g)), "");
    }

    let _ = writeln!(
        w,
        "\n# Process limits [lo, hi] (um) of a group's tolerance (hsm-gpu tolerance), by group name\n\
         # as in [cost]; a group left out is free.\n\
         [tolerance_limits]"
    );
    let mut any = false;
    for g in ErrorGroup::ALL {
        if let Some(v) = p.tolerance_limits.get(g) {
            line(w, g.name(), &pair(v), "");
            any = true;
        }
    }
    if !any {
        let _ = writeln!(w, "# link = [2.0, 50.0]");
    }

    let _ = write!(
        w,
        "\n# The task space (the constraint `task`): poses the machine must serve, around the\n\
         # region centre. Remove the leading '# ' to use it (at most {MAX_TASK_POSES} task poses).\n\
         # [task]\n\
         # shape = \"cylinder\"    # or \"box\" with half_x, half_y, half_z (mm)\n\
         # radius = 150.0        # mm\n\
         # height = 200.0        # mm\n\
         # offset_z = 0.0        # mm above the region centre\n\
         # tilt = 0.0            # deg: every |theta|, |psi|, |phi| <= tilt (0: R = I only)\n\
         # levels = {DEFAULT_TASK_LEVELS}            # orientation levels per angle (1 to 9)\n\
         # grid = {DEFAULT_TASK_GRID}              # lattice points per axis (2 to 64)\n\
         # max_error = [35.0, 35.0, 25.0, 0.003, 0.003, 0.003]   # 3 sigma x, y, z um; theta_x, theta_y, theta_z deg\n"
    );
    s
}

pub fn run(a: &InitArgs) -> Result<()> {
    let text = template();
    // Refuse to overwrite; create_new decides atomically.
    let mut f = match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&a.file)
    {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            return Err(bad(format!(
                "{} exists: init never overwrites a file (choose another name, or remove it)",
                a.file.display()
            )));
        }
        Err(e) => {
            return Err(e).with_context(|| format!("writing {}", a.file.display()));
        }
    };
    f.write_all(text.as_bytes())
        .with_context(|| format!("writing {}", a.file.display()))?;
    outln!(
        "wrote {}: the paper's initial design and every table at its default",
        a.file.display()
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_the_default_problem() {
        let p = Problem::from_toml_str(&template(), "init").unwrap();
        assert_eq!(p, Problem::new(paper::INITIAL.to_design()));
    }
}
