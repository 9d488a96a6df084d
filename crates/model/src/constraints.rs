//! The design constraints of docs/model.md: workspace, architecture singularity, joint spacing and
//! bounds. Each is a [`ConstraintKind`]; each side of one is formulated once, as a [`Measure`]
//! (value, limit, signed margin), from which both the [`Violation`]s of an assessment and the
//! optimiser's [`Margin`]s derive. A violation is named and has a scalar measure of how far a
//! design is from feasible.

use crate::accuracy::GeafResult;
use crate::collision::{actuator_spacing, region_link_clearance, Clearance, RegionLinkClearance};
use crate::design::{Design, Problem, Var};
use crate::geometry::Geometry;
use crate::kinematics::inverse;
use crate::math::Real;
use crate::region::Region;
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
    /// Neighbouring rails at least `actuator_width` apart (rails that cross are 0 apart).
    ActuatorSpacing,
    /// At every region pose each link at least `link_clearance` from the other chains' rails
    /// and links.
    LinkInterference,
    /// Every pose of the design file's `[task]` in the workspace, clear of link interference
    /// and, with `max_error`, accurate enough ([`crate::task`]).
    Task,
}

impl ConstraintKind {
    /// Number of constraint kinds (bounds counted per variable).
    pub const COUNT: usize = 12;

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
        ConstraintKind::ActuatorSpacing,
        ConstraintKind::LinkInterference,
        ConstraintKind::Task,
    ];

    /// Stable code: the index in [`ConstraintKind::ALL`].
    pub fn code(self) -> usize {
        match self {
            ConstraintKind::Workspace => 0,
            ConstraintKind::ArchitectureSingularity => 1,
            ConstraintKind::JointSpacing => 2,
            ConstraintKind::Bound(v) => 3 + v.index(),
            ConstraintKind::ActuatorSpacing => 9,
            ConstraintKind::LinkInterference => 10,
            ConstraintKind::Task => 11,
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
            ConstraintKind::ActuatorSpacing => "actuator_spacing",
            ConstraintKind::LinkInterference => "link_interference",
            ConstraintKind::Task => "task",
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
            ConstraintKind::ActuatorSpacing => "actuator spacing",
            ConstraintKind::LinkInterference => "link interference",
            ConstraintKind::Task => "task space",
        }
    }
}

/// Why a task pose fails, in the order a machine meets the conditions (and the order of
/// severity in which the worst failing pose is chosen): reach, stroke, singularity, link
/// interference, accuracy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskReason {
    /// Some loop equation has no real root. Margin: l minus the largest distance of a platform
    /// joint from its rail's line (mm, negative: how far the joint is beyond the link's reach).
    Unreachable,
    /// A slider outside [0, lambda_max]. Margin: minus the largest travel beyond the stroke (mm).
    OutOfStroke,
    /// In stroke but singular. Margin: log10(KAPPA_SINGULAR / kappa) of the length-scaled G's
    /// condition number (decades, <= 0).
    Singular,
    /// A link closer than `link_clearance` to another chain's rail or link. Margin: clearance
    /// minus the limit (mm).
    LinkInterference,
    /// A 3 sigma above `max_error`. Margin: the limit minus the 3 sigma of the component most
    /// beyond its limit (relative to the limit), in its unit (um or deg).
    Accuracy,
}

impl TaskReason {
    /// Every reason in order of severity.
    pub const ALL: [TaskReason; 5] = [
        TaskReason::Unreachable,
        TaskReason::OutOfStroke,
        TaskReason::Singular,
        TaskReason::LinkInterference,
        TaskReason::Accuracy,
    ];

    /// Name as written in reports.
    pub fn name(self) -> &'static str {
        match self {
            TaskReason::Unreachable => "unreachable",
            TaskReason::OutOfStroke => "out_of_stroke",
            TaskReason::Singular => "singular",
            TaskReason::LinkInterference => "link_interference",
            TaskReason::Accuracy => "accuracy",
        }
    }
}

impl fmt::Display for TaskReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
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
    /// Two neighbouring rails closer than `actuator_width` (0 when they cross).
    ActuatorSpacing {
        /// The two rails' chains, 1 to 6.
        rails: [usize; 2],
        /// Their segment-to-segment distance (mm).
        gap: Real,
        min: Real,
    },
    /// A link closer than `link_clearance` to another chain's rail or link at a region pose.
    LinkInterference {
        /// The link's chain, 1 to 6.
        link: usize,
        /// "rail" or "link": what it comes too close to.
        other: &'static str,
        /// That rail's or link's chain, 1 to 6.
        other_chain: usize,
        /// The region pose (index in the region's pose order) where the distance is smallest.
        pose: usize,
        /// The smallest distance (mm).
        clearance: Real,
        min: Real,
    },
    /// Some poses of the design file's `[task]` fail ([`crate::task`]).
    Task {
        /// Task poses tested.
        poses: usize,
        /// Of which failing.
        failing: usize,
        /// The worst failing pose ([`TaskReason`] order, then the least margin): its index in
        /// the task's pose order ...
        pose_index: usize,
        /// ... the pose itself: x, y, z (mm), theta, psi, phi (deg) ...
        pose: [Real; 6],
        /// ... why it fails ...
        reason: TaskReason,
        /// ... and by how much (signed, < 0; in `unit`, see [`TaskReason`]).
        margin: Real,
        unit: &'static str,
        /// The limit the margin is taken against (the link clearance, or the `max_error`
        /// component; 0 for the workspace reasons).
        limit: Real,
        /// The `max_error` component ("x", ..., "theta_z") of an accuracy failure.
        #[serde(skip_serializing_if = "Option::is_none")]
        component: Option<&'static str>,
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
            Violation::ActuatorSpacing { .. } => ConstraintKind::ActuatorSpacing,
            Violation::LinkInterference { .. } => ConstraintKind::LinkInterference,
            Violation::Task { .. } => ConstraintKind::Task,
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
            Violation::ActuatorSpacing { gap, min, .. } => (min - gap) / min.max(1.0),
            Violation::LinkInterference { clearance, min, .. } => (min - clearance) / min.max(1.0),
            Violation::Task {
                poses,
                failing,
                reason,
                margin,
                limit,
                ..
            } => {
                // The share of failing poses, and the worst pose's shortfall on a scale of its
                // own: 100 mm for reach and stroke (as the workspace's stroke excess), a decade
                // for singularity, the limit for the clearance and the accuracy.
                let n = (*poses).max(1) as Real;
                let shortfall = (-margin).max(0.0);
                let scaled = match reason {
                    TaskReason::Unreachable | TaskReason::OutOfStroke => shortfall / 100.0,
                    TaskReason::Singular => shortfall,
                    TaskReason::LinkInterference | TaskReason::Accuracy => {
                        shortfall / limit.abs().max(1e-12)
                    }
                };
                2.0 * *failing as Real / n + scaled.min(1e3) + 1e-3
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
                "architecture singularity: R_0 = {r0:.3} mm < R_B = {r_b:.3} mm (R_0: the rail \
                 ends' distance from the z axis, docs/model.md, Geometry)"
            ),
            Violation::JointSpacing { chord, length, min } => {
                write!(f, "joint spacing: {chord} chord {length:.3} mm < {min} mm")
            }
            Violation::Bound { var, value, lo, hi } => {
                write!(f, "bound: {var} = {value} outside [{lo}, {hi}]")
            }
            Violation::ActuatorSpacing { rails, gap, min } => write!(
                f,
                "actuator spacing: rails {} and {} are {gap:.3} mm apart < {min} mm{}",
                rails[0],
                rails[1],
                if *gap == 0.0 { " (they cross)" } else { "" }
            ),
            Violation::LinkInterference {
                link,
                other,
                other_chain,
                pose,
                clearance,
                min,
            } => write!(
                f,
                "link interference: link {link} passes {clearance:.3} mm from {other} \
                 {other_chain} at region pose {pose} < {min} mm"
            ),
            Violation::Task {
                poses,
                failing,
                pose_index,
                pose,
                reason,
                margin,
                unit,
                component,
                ..
            } => write!(
                f,
                "task: {failing} of {poses} task poses fail, the worst pose {pose_index} at \
                 ({:.3}, {:.3}, {:.3} mm, {:.3}, {:.3}, {:.3} deg) {reason}{} with margin {margin:.4} {unit}",
                pose[0],
                pose[1],
                pose[2],
                pose[3],
                pose[4],
                pose[5],
                component.map_or(String::new(), |c| format!(" ({c})"))
            ),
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

/// What one [`Measure`] measures: one side of one constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A free variable against its lower bound (file units).
    BoundLow(Var),
    /// A free variable against its upper bound (file units).
    BoundHigh(Var),
    /// R_0 against R_B (the architecture singularity).
    PlatformRadius,
    /// The chord within a pair of spherical joints against `joint_spacing`.
    PairChord,
    /// The chord between neighbouring pairs against `joint_spacing`.
    BetweenPairsChord,
    /// The smallest slider position over the region against 0.
    StrokeLow,
    /// The largest slider position over the region against `lambda_max`.
    StrokeHigh,
    /// The smallest distance between neighbouring rails against `actuator_width`.
    RailGap,
    /// The smallest distance of a link from another chain's rail over the region against
    /// `link_clearance`.
    LinkRailClearance,
    /// The smallest distance between two links over the region against `link_clearance`.
    LinkLinkClearance,
}

impl Quantity {
    /// The constraint this is a side of.
    pub fn kind(self) -> ConstraintKind {
        match self {
            Quantity::BoundLow(v) | Quantity::BoundHigh(v) => ConstraintKind::Bound(v),
            Quantity::PlatformRadius => ConstraintKind::ArchitectureSingularity,
            Quantity::PairChord | Quantity::BetweenPairsChord => ConstraintKind::JointSpacing,
            Quantity::StrokeLow | Quantity::StrokeHigh => ConstraintKind::Workspace,
            Quantity::RailGap => ConstraintKind::ActuatorSpacing,
            Quantity::LinkRailClearance | Quantity::LinkLinkClearance => {
                ConstraintKind::LinkInterference
            }
        }
    }

    /// Whether the value must stay at or below the limit (else at or above).
    pub fn is_upper_limit(self) -> bool {
        matches!(self, Quantity::BoundHigh(_) | Quantity::StrokeHigh)
    }
}

/// Bounds are met up to this much rounding (file units).
const BOUND_SLACK: Real = 1e-9;

/// One side of a constraint measured at a design: the single formulation from which both the
/// [`Violation`]s ([`static_violations`]) and the optimiser's [`Margin`]s derive.
#[derive(Debug, Clone, PartialEq)]
pub struct Measure {
    pub quantity: Quantity,
    /// The measured value, in `unit`.
    pub value: Real,
    /// The limit it is held against, in `unit`.
    pub limit: Real,
    pub unit: &'static str,
    /// A margin below this counts as active (binding) in the optimiser's report.
    pub tolerance: Real,
    /// The chains (0 to 5) of the closest pair, for the collision rules.
    pub chains: Option<[usize; 2]>,
}

impl Measure {
    /// The constraint this measures.
    pub fn kind(&self) -> ConstraintKind {
        self.quantity.kind()
    }

    /// Signed distance to the limit in `unit`: >= 0 when satisfied.
    pub fn margin(&self) -> Real {
        if self.quantity.is_upper_limit() {
            self.limit - self.value
        } else {
            self.value - self.limit
        }
    }

    /// Whether the constraint side holds. Bounds allow `BOUND_SLACK` of rounding and fail on
    /// NaN; the other constraints fail only on a definite shortfall.
    pub fn holds(&self) -> bool {
        match self.quantity {
            Quantity::BoundLow(_) => self.value >= self.limit - BOUND_SLACK,
            Quantity::BoundHigh(_) => self.value <= self.limit + BOUND_SLACK,
            q if q.is_upper_limit() => !(self.value > self.limit),
            _ => !(self.value < self.limit),
        }
    }

    /// The name of the side as the optimiser reports it ("bound h >= 150", "R_0 >= R_B", ...).
    pub fn name(&self) -> String {
        let limit = self.limit;
        match self.quantity {
            Quantity::BoundLow(v) => format!("bound {} >= {limit}", v.name()),
            Quantity::BoundHigh(v) => format!("bound {} <= {limit}", v.name()),
            Quantity::PlatformRadius => "R_0 >= R_B".into(),
            Quantity::PairChord => format!("pair chord >= {limit}"),
            Quantity::BetweenPairsChord => format!("between-pairs chord >= {limit}"),
            Quantity::StrokeLow => "workspace lambda >= 0".into(),
            Quantity::StrokeHigh => "workspace lambda <= lambda_max".into(),
            Quantity::RailGap => format!("rail gap >= {limit}"),
            Quantity::LinkRailClearance => format!("link-rail clearance >= {limit}"),
            Quantity::LinkLinkClearance => format!("link-link clearance >= {limit}"),
        }
    }
}

/// A length measure against a limit (mm; active within 0.5 mm).
fn mm(quantity: Quantity, value: Real, limit: Real) -> Measure {
    Measure {
        quantity,
        value,
        limit,
        unit: "mm",
        tolerance: 0.5,
        chains: None,
    }
}

/// The constraints that do not need the region poses, measured: both bounds of every free
/// variable (in [`Var::ALL`] order), R_0 >= R_B, then the pair and between-pairs chords.
pub fn static_measures(p: &Problem, g: &Geometry) -> Vec<Measure> {
    let mut out = Vec::with_capacity(STATIC_MEASURES);
    static_measures_into(p, g, &mut out);
    out
}

/// How many measures [`static_measures`] gives.
pub const STATIC_MEASURES: usize = 2 * Var::ALL.len() + 4;

/// [`static_measures`] into `out` (cleared first), so that a caller that assesses many
/// designs reuses one buffer instead of allocating one per design.
pub fn static_measures_into(p: &Problem, g: &Geometry, out: &mut Vec<Measure>) {
    let d = &p.design;
    out.clear();
    for var in Var::ALL {
        let [lo, hi] = p.bounds.of(var);
        let value = d.get(var);
        let tolerance = 1e-3 * (hi - lo);
        for (quantity, limit) in [
            (Quantity::BoundLow(var), lo),
            (Quantity::BoundHigh(var), hi),
        ] {
            out.push(Measure {
                quantity,
                value,
                limit,
                unit: var.unit(),
                tolerance,
                chains: None,
            });
        }
    }
    out.push(mm(Quantity::PlatformRadius, g.r0(), d.r_b));
    let min = p.limits.joint_spacing;
    let (pair, between) = joint_chords(d);
    out.push(mm(Quantity::PairChord, pair, min));
    out.push(mm(Quantity::BetweenPairsChord, between, min));
    let gap = actuator_spacing(g);
    out.push(Measure {
        chains: Some([gap.first, gap.second]),
        ..mm(Quantity::RailGap, gap.distance, p.limits.actuator_width)
    });
}

/// The stroke sides of the workspace constraint, measured over the region poses that have an
/// inverse kinematics: the smallest slider position against 0 and the largest against
/// `lambda_max`. Empty when the design has no region. (The workspace *violation* comes from the
/// GEAF census, [`workspace_violation`], which also counts unreachable and singular poses.)
pub fn workspace_measures(p: &Problem, g: &Geometry) -> Vec<Measure> {
    let Some(r) = Region::new(g, &p.region) else {
        return Vec::new();
    };
    let mut low = Real::INFINITY;
    let mut high = Real::NEG_INFINITY;
    for pose in &r.poses {
        if let Ok(s) = inverse(g, pose) {
            for l in s.lambda {
                low = low.min(l);
                high = high.max(l);
            }
        }
    }
    let links = region_link_clearance(g, &r);
    let clearance = |quantity, c: Clearance| Measure {
        chains: Some([c.first, c.second]),
        ..mm(quantity, c.distance, p.limits.link_clearance)
    };
    vec![
        mm(Quantity::StrokeLow, low, 0.0),
        mm(Quantity::StrokeHigh, high, p.design.lambda_max),
        clearance(Quantity::LinkRailClearance, links.link_rail),
        clearance(Quantity::LinkLinkClearance, links.link_link),
    ]
}

/// The constraints that do not need the region poses (bounds, R_0 >= R_B, spacing), as
/// violations derived from [`static_measures`]: a bound (two sides) is reported once per
/// variable, the other constraints once per side that fails.
pub fn static_violations(p: &Problem, g: &Geometry) -> Vec<Violation> {
    static_violations_with(p, g, &mut Vec::with_capacity(STATIC_MEASURES))
}

/// [`static_violations`] with `measures` as the buffer of its measures
/// ([`static_measures_into`]), reused from design to design by the fast engine.
pub fn static_violations_with(
    p: &Problem,
    g: &Geometry,
    measures: &mut Vec<Measure>,
) -> Vec<Violation> {
    static_measures_into(p, g, measures);
    let mut v = Vec::new();
    for sides in measures.chunk_by(|a, b| a.kind() == b.kind()) {
        if let ConstraintKind::Bound(var) = sides[0].kind() {
            if !sides.iter().all(Measure::holds) {
                v.push(Violation::Bound {
                    var: var.name(),
                    value: sides[0].value,
                    lo: sides[0].limit,
                    hi: sides[1].limit,
                });
            }
            continue;
        }
        for m in sides.iter().filter(|m| !m.holds()) {
            v.push(match m.quantity {
                Quantity::PlatformRadius => Violation::ArchitectureSingularity {
                    r0: m.value,
                    r_b: m.limit,
                },
                Quantity::PairChord => Violation::JointSpacing {
                    chord: "pair",
                    length: m.value,
                    min: m.limit,
                },
                Quantity::BetweenPairsChord => Violation::JointSpacing {
                    chord: "between_pairs",
                    length: m.value,
                    min: m.limit,
                },
                Quantity::RailGap => {
                    let [a, b] = m.chains.expect("a rail gap names its rails");
                    Violation::ActuatorSpacing {
                        rails: [a + 1, b + 1],
                        gap: m.value,
                        min: m.limit,
                    }
                }
                q => unreachable!("{q:?} is not a static constraint"),
            });
        }
    }
    v
}

/// How close a constraint side is to binding at a design, as the optimiser reports it.
#[derive(Debug, Clone, Serialize)]
pub struct Margin {
    pub constraint: String,
    /// Distance to the limit, in `unit` (>= 0 when satisfied).
    pub margin: f64,
    pub unit: &'static str,
    /// Whether the margin is below the activity tolerance.
    pub active: bool,
}

impl From<&Measure> for Margin {
    fn from(m: &Measure) -> Margin {
        let margin = m.margin();
        Margin {
            constraint: m.name(),
            margin,
            unit: m.unit,
            active: margin < m.tolerance,
        }
    }
}

/// Margins of every constraint side at a design (positive: satisfied), and which are active:
/// [`static_measures`] then [`workspace_measures`].
pub fn margins(p: &Problem) -> Vec<Margin> {
    let g = Geometry::from_design(&p.design);
    static_measures(p, &g)
        .iter()
        .chain(&workspace_measures(p, &g))
        .map(Margin::from)
        .collect()
}

/// Names of the active constraints.
pub fn active(margins: &[Margin]) -> Vec<String> {
    margins
        .iter()
        .filter(|m| m.active)
        .map(|m| m.constraint.clone())
        .collect()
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

/// The link interference violation of a region's clearances against `min` (mm), if any: the
/// smaller of the link-to-rail and link-to-link distances, when it is below the limit. Every
/// engine's census goes through here.
pub fn link_interference_violation(c: &RegionLinkClearance, min: Real) -> Option<Violation> {
    let (clearance, other, pose) = if c.link_rail.distance <= c.link_link.distance {
        (c.link_rail, "rail", c.link_rail_pose)
    } else {
        (c.link_link, "link", c.link_link_pose)
    };
    (clearance.distance < min).then_some(Violation::LinkInterference {
        link: clearance.first + 1,
        other,
        other_chain: clearance.second + 1,
        pose,
        clearance: clearance.distance,
        min,
    })
}

/// The violated constraints of `v` as bits: bit [`ConstraintKind::code`] of each.
pub fn violation_bits(v: &[Violation]) -> u16 {
    v.iter().fold(0, |bits, x| bits | 1 << x.kind().code())
}

/// Sum of the violation amounts (0 for a feasible design).
pub fn total_violation(v: &[Violation]) -> Real {
    v.iter().map(Violation::amount).sum()
}
