//! The design constraints of MODEL.md: workspace, architecture singularity, joint spacing and
//! bounds, each violation named, with a scalar measure of how far a design is from feasible.

use crate::accuracy::GeafResult;
use crate::design::{Design, Problem, Var};
use crate::geometry::Geometry;
use crate::math::Real;
use serde::Serialize;
use std::fmt;

/// One violated constraint.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "constraint", rename_all = "snake_case")]
pub enum Violation {
    /// The links cannot reach the centred level pose at one end of the stroke: no region.
    NoRegion,
    /// Some region poses are not in the workspace.
    Workspace {
        poses: usize,
        unreachable: usize,
        out_of_stroke: usize,
        singular: usize,
        /// Largest slider travel beyond the stroke (mm).
        stroke_excess: Real,
    },
    /// R_0 < R_B.
    ArchitectureSingularity { r0: Real, r_b: Real },
    /// A chord between neighbouring spherical joints is below the limit.
    JointSpacing {
        /// "pair" (2 R_B sin(psi/2)) or "between_pairs" (2 R_B sin((120 deg - psi)/2)).
        chord: &'static str,
        length: Real,
        min: Real,
    },
    /// A free variable outside its bounds (file units).
    Bound {
        var: &'static str,
        value: Real,
        lo: Real,
        hi: Real,
    },
}

impl Violation {
    /// Short name of the constraint (used in tables).
    pub fn name(&self) -> String {
        match self {
            Violation::NoRegion | Violation::Workspace { .. } => "workspace".into(),
            Violation::ArchitectureSingularity { .. } => "architecture_singularity".into(),
            Violation::JointSpacing { .. } => "joint_spacing".into(),
            Violation::Bound { var, .. } => format!("bound_{var}"),
        }
    }

    /// A non-negative, dimensionless measure of the violation (for optimisers).
    pub fn amount(&self) -> Real {
        match self {
            Violation::NoRegion => 10.0,
            Violation::Workspace {
                poses,
                unreachable,
                singular,
                stroke_excess,
                ..
            } => {
                let n = (*poses).max(1) as Real;
                2.0 * (*unreachable + *singular) as Real / n + stroke_excess / 100.0 + 1e-3
            }
            Violation::ArchitectureSingularity { r0, r_b } => (r_b - r0) / r_b.abs().max(1.0),
            Violation::JointSpacing { length, min, .. } => (min - length) / min.max(1.0),
            Violation::Bound { value, lo, hi, .. } => {
                let w = (hi - lo).abs().max(1e-12);
                ((lo - value).max(value - hi)) / w
            }
        }
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Violation::NoRegion => write!(
                f,
                "workspace: the links cannot reach the centred level pose at both stroke ends"
            ),
            Violation::Workspace {
                poses,
                unreachable,
                out_of_stroke,
                singular,
                stroke_excess,
            } => {
                write!(f, "workspace: of {poses} region poses")?;
                if *unreachable > 0 {
                    write!(f, " {unreachable} unreachable")?;
                }
                if *out_of_stroke > 0 {
                    write!(
                        f,
                        " {out_of_stroke} out of stroke (by up to {stroke_excess:.3} mm)"
                    )?;
                }
                if *singular > 0 {
                    write!(f, " {singular} singular")?;
                }
                Ok(())
            }
            Violation::ArchitectureSingularity { r0, r_b } => write!(
                f,
                "architecture singularity: R_0 = {r0:.3} mm < R_B = {r_b:.3} mm"
            ),
            Violation::JointSpacing { chord, length, min } => {
                write!(f, "joint spacing: {chord} chord {length:.3} mm < {min} mm")
            }
            Violation::Bound { var, value, lo, hi } => {
                write!(f, "bound: {var} = {value} outside [{lo}, {hi}]")
            }
        }
    }
}

/// The chords between neighbouring spherical joints: within a pair, 2 R_B sin(psi/2), and
/// between pairs, 2 R_B sin((120 deg - psi)/2) (mm).
pub fn joint_chords(d: &Design) -> (Real, Real) {
    (
        2.0 * d.r_b * (d.psi / 2.0).sin(),
        2.0 * d.r_b * (((120.0 as Real).to_radians() - d.psi) / 2.0).sin(),
    )
}

/// The constraints that do not need the region poses (bounds, R_0 >= R_B, spacing).
pub fn static_violations(p: &Problem, g: &Geometry) -> Vec<Violation> {
    let mut v = Vec::new();
    let d = &p.design;
    for var in Var::ALL {
        let [lo, hi] = p.bounds.of(var);
        let value = d.get(var);
        if !(value >= lo - 1e-9 && value <= hi + 1e-9) {
            v.push(Violation::Bound {
                var: var.name(),
                value,
                lo,
                hi,
            });
        }
    }
    let r0 = g.r0();
    if r0 < d.r_b {
        v.push(Violation::ArchitectureSingularity { r0, r_b: d.r_b });
    }
    let min = p.limits.joint_spacing;
    let (pair, between) = joint_chords(d);
    if pair < min {
        v.push(Violation::JointSpacing {
            chord: "pair",
            length: pair,
            min,
        });
    }
    if between < min {
        v.push(Violation::JointSpacing {
            chord: "between_pairs",
            length: between,
            min,
        });
    }
    v
}

/// The workspace violation of a GEAF census, if any.
pub fn workspace_violation(r: &GeafResult) -> Option<Violation> {
    (!r.all_in_workspace() || r.singular > 0).then_some(Violation::Workspace {
        poses: r.poses,
        unreachable: r.unreachable,
        out_of_stroke: r.out_of_stroke,
        singular: r.singular,
        stroke_excess: r.stroke_excess,
    })
}

/// Sum of the violation amounts (0 for a feasible design).
pub fn total_violation(v: &[Violation]) -> Real {
    v.iter().map(Violation::amount).sum()
}
