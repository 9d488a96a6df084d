//! The design constraints of MODEL.md: workspace, architecture singularity, joint spacing and
//! bounds, each violation named, with a scalar measure of how far a design is from feasible.

use crate::accuracy::GeafResult;
use crate::design::{Design, Problem, Var};
use crate::geometry::Geometry;
use crate::math::Real;
use serde::Serialize;
use std::fmt;

/// The constraints, one variant each: the single place that names and numbers them (tables,
/// sweep cells and their bit masks, map shading and the optimiser's margins all go through it).
/// A new constraint is a new variant here; codes are stable (they are stored in sweep results).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ConstraintKind {
    /// Every region pose in the workspace (reachable, in stroke, not singular).
    Workspace,
    /// R_0 >= R_B.
    ArchitectureSingularity,
    /// Both chords between neighbouring spherical joints >= `joint_spacing`.
    JointSpacing,
    /// A free variable inside its bounds.
    Bound(Var),
}

impl ConstraintKind {
    /// Number of constraint kinds (bounds counted per variable).
    pub const COUNT: usize = 9;

    /// Every kind in code order.
    pub const ALL: [ConstraintKind; ConstraintKind::COUNT] = [
        ConstraintKind::Workspace,
        ConstraintKind::ArchitectureSingularity,
        ConstraintKind::JointSpacing,
        ConstraintKind::Bound(Var::H),
        ConstraintKind::Bound(Var::Beta),
        ConstraintKind::Bound(Var::Psi),
        ConstraintKind::Bound(Var::L),
        ConstraintKind::Bound(Var::RB),
        ConstraintKind::Bound(Var::Alpha),
    ];

    /// Stable code: the index in [`ConstraintKind::ALL`].
    pub fn code(self) -> usize {
        match self {
            ConstraintKind::Workspace => 0,
            ConstraintKind::ArchitectureSingularity => 1,
            ConstraintKind::JointSpacing => 2,
            ConstraintKind::Bound(v) => 3 + v.index(),
        }
    }

    /// Inverse of [`ConstraintKind::code`].
    pub fn from_code(code: usize) -> Option<ConstraintKind> {
        ConstraintKind::ALL.get(code).copied()
    }

    /// Name as written in tables and reports.
    pub const fn name(self) -> &'static str {
        match self {
            ConstraintKind::Workspace => "workspace",
            ConstraintKind::ArchitectureSingularity => "architecture_singularity",
            ConstraintKind::JointSpacing => "joint_spacing",
            ConstraintKind::Bound(Var::H) => "bound_h",
            ConstraintKind::Bound(Var::Beta) => "bound_beta",
            ConstraintKind::Bound(Var::Psi) => "bound_psi",
            ConstraintKind::Bound(Var::L) => "bound_l",
            ConstraintKind::Bound(Var::RB) => "bound_r_b",
            ConstraintKind::Bound(Var::Alpha) => "bound_alpha",
        }
    }

    /// Inverse of [`ConstraintKind::name`].
    pub fn from_name(name: &str) -> Option<ConstraintKind> {
        ConstraintKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Short label for legends.
    pub fn label(self) -> &'static str {
        match self {
            ConstraintKind::Workspace => "workspace",
            ConstraintKind::ArchitectureSingularity => "arch. singularity",
            ConstraintKind::JointSpacing => "joint spacing",
            ConstraintKind::Bound(_) => "bounds",
        }
    }
}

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
    /// The constraint this violates.
    pub fn kind(&self) -> ConstraintKind {
        match self {
            Violation::NoRegion | Violation::Workspace { .. } => ConstraintKind::Workspace,
            Violation::ArchitectureSingularity { .. } => ConstraintKind::ArchitectureSingularity,
            Violation::JointSpacing { .. } => ConstraintKind::JointSpacing,
            Violation::Bound { var, .. } => {
                ConstraintKind::Bound(Var::from_name(var).expect("bound of a known variable"))
            }
        }
    }

    /// Short name of the constraint (used in tables).
    pub fn name(&self) -> String {
        self.kind().name().to_string()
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
