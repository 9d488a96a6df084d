//! The constraint `task` (docs/model.md, "Task space and the accuracy-room front"): the
//! poses of a design file's `[task]` ([`crate::design::TaskSpace`]) and their verdicts.
//!
//! ## The poses
//! The task centre is the region centre (docs/model.md, EAF and GEAF: on the axis at
//! `height_fraction` of
//! the way from z_min to z_max, so it moves with the design) raised by `offset_z`. Around it,
//! in this order ([`task_points`]):
//! * the lattice of `grid` values per axis over the shape's bounding box, both ends included
//!   (an axis of zero extent has the one value 0), x fastest, then y, then z: for a box every
//!   lattice point; for a cylinder the points with x^2 + y^2 <= r^2 (up to 1e-9 r), so its top
//!   and bottom discs at the lattice spacing s = 2 r / (grid - 1) are included;
//! * for a cylinder, its side: at every lattice height the circle of radius r sampled at
//!   ceil(pi (grid - 1)) equally spaced angles from +x counter-clockwise (an arc spacing of at
//!   most s), without the points already on the lattice. The box's surface needs no extra
//!   points: its faces at spacing s are lattice points.
//!
//! So the boundary of the shape, where a design fails first, is always tested. At each point
//! every orientation (theta, psi, phi) with each angle at `levels` evenly spaced values over
//! [-tilt, tilt] (phi fastest; one orientation, R = I, when tilt = 0); pose k is point
//! k / orientations at orientation k % orientations.
//!
//! ## The verdicts
//! A task pose passes when it is in the workspace (the engine's status: reachable, in stroke,
//! not singular, the central region's verdicts), keeps the link clearance of `[limits]
//! link_clearance` (every link against the other chains' rails and links, exact segment
//! distances, [`crate::collision::link_clearance`]) and, with `max_error`, has every analytic
//! 3 sigma (E S E^T under `[budget]`, as [`crate::montecarlo::analytic_three_sigma`]) at most its
//! limit. A failing pose has one reason, the first it fails in that order
//! ([`TaskReason`]); the worst failing pose is the one of the most severe reason, then the
//! least margin, then the lowest index. Statuses come from an engine (the caller's closure:
//! every engine's own `eaf_pairs`); the rest is f64 host code, the same for every engine.

use crate::accuracy::PoseStatus;
use crate::collision::link_clearance;
use crate::constraints::{TaskReason, Violation};
use crate::design::ErrorBudget;
use crate::design::{circle_points, Design, Problem, TaskShape, TaskSpace, MAX_ERROR_COMPONENTS};
use crate::error_model::{plucker_matrix, scaled_condition_number, KAPPA_SINGULAR, SINGULAR_COS};
use crate::geometry::Geometry;
use crate::kinematics::IkSolution;
use crate::kinematics::{inverse, Pose};
use crate::math::{Real, Vec3, CHAINS};
use crate::montecarlo::to_report_units;
use crate::position_error::PositionAccuracy;
use crate::region::centre_height;
use rayon::prelude::*;
use serde::Serialize;

/// Task poses evaluated per batch of designs (their poses, statuses and designs held at once:
/// about 130 bytes each, so some 35 MB).
pub const POSES_PER_BATCH: usize = 1 << 18;

/// The lattice values of one axis of half-width `h`: `grid` values over [-h, h], ends included,
/// or the one value 0 when h = 0.
fn axis(h: Real, grid: usize) -> Vec<Real> {
    if h == 0.0 {
        return vec![0.0];
    }
    (0..grid)
        .map(|i| -h + 2.0 * h * i as Real / (grid - 1) as Real)
        .collect()
}

/// The task positions relative to the task centre, in the order of the module docs.
pub fn task_points(task: &TaskSpace) -> Vec<Vec3> {
    let [hx, hy, hz] = task.shape.half_extent();
    let (xs, ys, zs) = (
        axis(hx, task.grid),
        axis(hy, task.grid),
        axis(hz, task.grid),
    );
    let radius = match task.shape {
        TaskShape::Cylinder { radius, .. } => Some(radius),
        TaskShape::Box { .. } => None,
    };
    let inside = |x: Real, y: Real| match radius {
        None => true,
        Some(r) => x * x + y * y <= r * r * (1.0 + 2e-9),
    };
    let mut disc = Vec::new();
    for &y in &ys {
        for &x in &xs {
            if inside(x, y) {
                disc.push((x, y));
            }
        }
    }
    let mut out: Vec<Vec3> = zs
        .iter()
        .flat_map(|&z| disc.iter().map(move |&(x, y)| Vec3::new(x, y, z)))
        .collect();
    if let Some(r) = radius.filter(|r| *r > 0.0) {
        let n = circle_points(task.grid);
        let side: Vec<(Real, Real)> = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as Real / n as Real;
                (r * a.cos(), r * a.sin())
            })
            .filter(|&(x, y)| {
                !disc
                    .iter()
                    .any(|&(u, v)| (u - x).abs() <= 1e-9 * r && (v - y).abs() <= 1e-9 * r)
            })
            .collect();
        for &z in &zs {
            out.extend(side.iter().map(|&(x, y)| Vec3::new(x, y, z)));
        }
    }
    out
}

/// The task orientations (theta, psi, phi; rad), phi fastest.
pub fn task_orientations(task: &TaskSpace) -> Vec<[Real; 3]> {
    let levels = task.angle_levels();
    let n = levels.len();
    (0..n * n * n)
        .map(|k| [levels[k / (n * n)], levels[(k / n) % n], levels[k % n]])
        .collect()
}

/// The task centre of a design: its region centre raised by `offset_z` (None: the design has
/// no region, or the problem no task).
pub fn task_centre(p: &Problem, g: &Geometry) -> Option<Vec3> {
    let task = p.task.as_ref()?;
    let z = g.z_limits()?;
    Some(Vec3::new(
        0.0,
        0.0,
        centre_height(z, &p.region) + task.offset_z,
    ))
}

/// Number of task poses of a problem (0 without a task).
pub fn task_pose_count(p: &Problem) -> usize {
    p.task
        .as_ref()
        .map_or(0, |t| task_points(t).len() * t.orientation_count())
}

/// The task poses of a design, in task order (None: no region, or no task).
pub fn task_poses(p: &Problem, g: &Geometry) -> Option<Vec<Pose>> {
    let task = p.task.as_ref()?;
    let c = task_centre(p, g)?;
    let orientations = task_orientations(task);
    Some(
        task_points(task)
            .into_iter()
            .flat_map(|q| {
                let at = c + q;
                orientations
                    .iter()
                    .map(move |&[t, s, f]| Pose::new(at.x, at.y, at.z, t, s, f))
            })
            .collect(),
    )
}

/// A failing task pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskFailure {
    /// Index in the task's pose order.
    pub index: usize,
    /// x, y, z (mm), theta, psi, phi (deg).
    pub pose: [Real; 6],
    pub reason: TaskReason,
    /// Signed margin (< 0) in `unit` ([`TaskReason`] says what it measures).
    pub margin: Real,
    pub unit: &'static str,
    /// The limit of the margin (link clearance or `max_error` component; 0 otherwise).
    pub limit: Real,
    /// The `max_error` component, for an accuracy failure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub component: Option<&'static str>,
}

impl TaskFailure {
    /// The order of badness: severity of the reason, then the margin, then the index.
    fn worse_than(&self, o: &TaskFailure) -> bool {
        (self.reason, self.margin, self.index) < (o.reason, o.margin, o.index)
    }
}

/// The failing poses of each reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TaskCounts {
    pub unreachable: usize,
    pub out_of_stroke: usize,
    pub singular: usize,
    pub link_interference: usize,
    pub accuracy: usize,
}

impl TaskCounts {
    fn add(&mut self, r: TaskReason) {
        *match r {
            TaskReason::Unreachable => &mut self.unreachable,
            TaskReason::OutOfStroke => &mut self.out_of_stroke,
            TaskReason::Singular => &mut self.singular,
            TaskReason::LinkInterference => &mut self.link_interference,
            TaskReason::Accuracy => &mut self.accuracy,
        } += 1;
    }

    fn merge(mut self, o: TaskCounts) -> TaskCounts {
        self.unreachable += o.unreachable;
        self.out_of_stroke += o.out_of_stroke;
        self.singular += o.singular;
        self.link_interference += o.link_interference;
        self.accuracy += o.accuracy;
        self
    }
}

/// The largest 3 sigma relative to its `max_error` limit over the task's inside poses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskAccuracy {
    /// The component ("x", ..., "theta_z").
    pub component: &'static str,
    pub unit: &'static str,
    /// Its 3 sigma (um or deg) ...
    pub value: Real,
    /// ... and limit.
    pub limit: Real,
}

/// The task verdict of one design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskReport {
    /// Task poses tested.
    pub poses: usize,
    /// Of which failing.
    pub failing: usize,
    /// Failing poses by reason.
    pub by_reason: TaskCounts,
    /// The worst failing pose.
    pub worst: Option<TaskFailure>,
    /// The smallest and largest slider position over the reachable task poses (mm; +inf and
    /// -inf when none).
    #[serde(skip)]
    pub lambda_range: (Real, Real),
    /// The smallest link clearance over the inside task poses (mm; +inf when none measured).
    #[serde(skip)]
    pub clearance: Real,
    /// With `max_error`: the component nearest to (or most beyond) its limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accuracy: Option<TaskAccuracy>,
}

impl TaskReport {
    /// Whether every task pose passes.
    pub fn passes(&self) -> bool {
        self.failing == 0
    }

    /// The violation, when some task pose fails.
    pub fn violation(&self) -> Option<Violation> {
        let w = self.worst?;
        Some(Violation::Task {
            poses: self.poses,
            failing: self.failing,
            pose_index: w.index,
            pose: w.pose,
            reason: w.reason,
            margin: w.margin,
            unit: w.unit,
            limit: w.limit,
            component: w.component,
        })
    }
}

/// What one pose contributes to a [`TaskReport`].
#[derive(Debug, Clone, Copy)]
struct Partial {
    poses: usize,
    failing: usize,
    counts: TaskCounts,
    worst: Option<TaskFailure>,
    lambda: (Real, Real),
    clearance: Real,
    /// (ratio value / limit, component index, value).
    accuracy: Option<(Real, usize, Real)>,
}

impl Partial {
    const EMPTY: Partial = Partial {
        poses: 0,
        failing: 0,
        counts: TaskCounts {
            unreachable: 0,
            out_of_stroke: 0,
            singular: 0,
            link_interference: 0,
            accuracy: 0,
        },
        worst: None,
        lambda: (Real::INFINITY, Real::NEG_INFINITY),
        clearance: Real::INFINITY,
        accuracy: None,
    };

    fn fail(&mut self, f: TaskFailure) {
        self.failing += 1;
        self.counts.add(f.reason);
        if self.worst.is_none_or(|w| f.worse_than(&w)) {
            self.worst = Some(f);
        }
    }

    fn merge(self, o: Partial) -> Partial {
        let worst = match (self.worst, o.worst) {
            (Some(a), Some(b)) => Some(if b.worse_than(&a) { b } else { a }),
            (a, b) => a.or(b),
        };
        let accuracy = match (self.accuracy, o.accuracy) {
            (Some(a), Some(b)) => Some(if (b.0, b.1) > (a.0, a.1) { b } else { a }),
            (a, b) => a.or(b),
        };
        Partial {
            poses: self.poses + o.poses,
            failing: self.failing + o.failing,
            counts: self.counts.merge(o.counts),
            worst,
            lambda: (self.lambda.0.min(o.lambda.0), self.lambda.1.max(o.lambda.1)),
            clearance: self.clearance.min(o.clearance),
            accuracy,
        }
    }
}

/// The pose as reported: x, y, z (mm), theta, psi, phi (deg).
fn pose_values(p: &Pose) -> [Real; 6] {
    [
        p.position.x,
        p.position.y,
        p.position.z,
        p.angles.x.to_degrees(),
        p.angles.y.to_degrees(),
        p.angles.z.to_degrees(),
    ]
}

/// The reach margin of a pose: l minus the largest distance of a platform joint from its
/// rail's line (mm; < 0 where some chain cannot reach).
pub fn reach_margin(g: &Geometry, p: &Pose) -> Real {
    let r = p.rotation();
    (0..CHAINS)
        .map(|i| {
            let d = p.position + r * g.bp[i] - g.a0[i];
            let along = g.a[i].dot(&d);
            g.l[i] - (d.norm_squared() - along * along).max(0.0).sqrt()
        })
        .fold(Real::INFINITY, Real::min)
}

/// The analytic 3 sigma of the six pose components (um, deg) at a solved pose that the engine
/// found regular: the diagonal of E S E^T as `montecarlo::analytic_three_sigma` takes it, by
/// [`PositionAccuracy::three_sigma_components`] (no second singularity verdict: the engine's
/// stands). None where J^-1 cannot be inverted or a component is not finite.
fn three_sigma(sol: &IkSolution, pose: &Pose, budget: &ErrorBudget) -> Option<[Real; 6]> {
    let s = PositionAccuracy::new(budget).three_sigma_components(sol, &pose.into())?;
    let out: [Real; 6] = std::array::from_fn(|r| to_report_units(r, s[r]));
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The verdict at one pose whose engine status is `status`.
fn pose_partial(p: &Problem, g: &Geometry, k: usize, pose: &Pose, status: PoseStatus) -> Partial {
    let mut out = Partial {
        poses: 1,
        ..Partial::EMPTY
    };
    let failure = |reason, margin: Real, unit, limit| TaskFailure {
        index: k,
        pose: pose_values(pose),
        reason,
        margin,
        unit,
        limit,
        component: None,
    };
    if status == PoseStatus::Unreachable {
        out.fail(failure(
            TaskReason::Unreachable,
            reach_margin(g, pose).min(0.0),
            "mm",
            0.0,
        ));
        return out;
    }
    // The engine found a solution; the f64 one measures it (an f32 engine's solution at the
    // edge of reach may have none in f64: its verdict stands, with margin 0).
    let Ok(sol) = inverse(g, pose) else {
        let reason = match status {
            PoseStatus::Ok => return out,
            PoseStatus::OutOfStroke => TaskReason::OutOfStroke,
            _ => TaskReason::Singular,
        };
        out.fail(failure(reason, 0.0, "mm", 0.0));
        return out;
    };
    let (lo, hi) = sol
        .lambda
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &l| {
            (a.min(l), b.max(l))
        });
    out.lambda = (lo, hi);
    let excess = (-lo).max(hi - g.lambda_max).max(0.0);
    // A singular pose out of stroke is out of stroke (the workspace's order of verdicts).
    match status.at_position(sol.in_stroke) {
        PoseStatus::OutOfStroke => {
            out.fail(failure(TaskReason::OutOfStroke, -excess, "mm", 0.0));
            return out;
        }
        PoseStatus::Singular => {
            let kappa = scaled_condition_number(&sol, &plucker_matrix(&sol, &pose.position));
            let c_min = sol.c.iter().fold(Real::INFINITY, |m, c| m.min(c.abs()));
            let m = (KAPPA_SINGULAR / kappa)
                .log10()
                .min((c_min / SINGULAR_COS).log10());
            let m = if m.is_nan() {
                -300.0
            } else {
                m.clamp(-300.0, 0.0)
            };
            out.fail(failure(TaskReason::Singular, m, "decades", 0.0));
            return out;
        }
        _ => {}
    }
    let limit = p.limits.link_clearance;
    let mut failed = false;
    if limit > 0.0 {
        let c = link_clearance(g, &sol);
        let d = c.link_rail.distance.min(c.link_link.distance);
        out.clearance = d;
        if d < limit {
            out.fail(failure(
                TaskReason::LinkInterference,
                d - limit,
                "mm",
                limit,
            ));
            failed = true;
        }
    }
    if let Some(max) = p.task.as_ref().and_then(|t| t.max_error) {
        if let Some(s) = three_sigma(&sol, pose, &p.budget) {
            let (ratio, j) =
                (0..6)
                    .map(|j| (s[j] / max[j], j))
                    .fold(
                        (Real::NEG_INFINITY, 0),
                        |a, b| if b.0 > a.0 { b } else { a },
                    );
            out.accuracy = Some((ratio, j, s[j]));
            if ratio > 1.0 && !failed {
                let (name, unit) = MAX_ERROR_COMPONENTS[j];
                out.fail(TaskFailure {
                    component: Some(name),
                    ..failure(TaskReason::Accuracy, max[j] - s[j], unit, max[j])
                });
            }
        }
    }
    out
}

/// The report of one design from its task poses and their engine statuses (same order).
pub fn report(p: &Problem, g: &Geometry, poses: &[Pose], statuses: &[PoseStatus]) -> TaskReport {
    let part = poses
        .par_iter()
        .zip(statuses)
        .enumerate()
        .with_min_len(256)
        .map(|(k, (pose, &s))| pose_partial(p, g, k, pose, s))
        .reduce(|| Partial::EMPTY, Partial::merge);
    let max = p.task.as_ref().and_then(|t| t.max_error);
    TaskReport {
        poses: part.poses,
        failing: part.failing,
        by_reason: part.counts,
        worst: part.worst,
        lambda_range: part.lambda,
        clearance: part.clearance,
        accuracy: part.accuracy.zip(max).map(|((_, j, value), max)| {
            let (component, unit) = MAX_ERROR_COMPONENTS[j];
            TaskAccuracy {
                component,
                unit,
                value,
                limit: max[j],
            }
        }),
    }
}

/// The task reports of designs of `base` (None: the design has no region, or `base` no task),
/// with the pose statuses from `statuses` (pairs of designs and poses of equal length, in
/// [`PoseStatus`] as the workspace constraint decides them: every engine's `eaf_pairs`).
/// Designs are taken in batches of about [`POSES_PER_BATCH`] poses, so memory stays bounded
/// whatever the number of designs.
pub fn evaluate<E>(
    base: &Problem,
    designs: &[Design],
    mut statuses: impl FnMut(&[Design], &[Pose]) -> Result<Vec<PoseStatus>, E>,
) -> Result<Vec<Option<TaskReport>>, E> {
    if base.task.is_none() {
        return Ok(vec![None; designs.len()]);
    }
    let per_design = task_pose_count(base).max(1);
    let batch = (POSES_PER_BATCH / per_design).max(1);
    let mut out = Vec::with_capacity(designs.len());
    for chunk in designs.chunks(batch) {
        let prepared: Vec<Option<(Problem, Geometry, Vec<Pose>)>> = chunk
            .par_iter()
            .map(|d| {
                let p = base.with_design(*d);
                let g = Geometry::from_design(d);
                task_poses(&p, &g).map(|poses| (p, g, poses))
            })
            .collect();
        let (pair_designs, pair_poses): (Vec<Design>, Vec<Pose>) = prepared
            .iter()
            .flatten()
            .flat_map(|(p, _, poses)| poses.iter().map(|q| (p.design, *q)))
            .unzip();
        let all = statuses(&pair_designs, &pair_poses)?;
        assert_eq!(all.len(), pair_poses.len(), "one status per task pose");
        let mut at = 0;
        for prep in &prepared {
            out.push(prep.as_ref().map(|(p, g, poses)| {
                let r = report(p, g, poses, &all[at..at + poses.len()]);
                at += poses.len();
                r
            }));
        }
    }
    Ok(out)
}

/// The task report of one problem's own design by the f64 reference path (statuses by
/// `method`; None: no task, or no region): the optimiser's margins and its final check use it.
pub fn reference_report(p: &Problem, method: crate::accuracy::EafMethod) -> Option<TaskReport> {
    let g = Geometry::from_design(&p.design);
    let statuses = |_: &[Design], poses: &[Pose]| {
        Ok::<_, std::convert::Infallible>(
            poses
                .iter()
                .map(|q| crate::accuracy::eaf(&g, q, method).status)
                .collect(),
        )
    };
    match evaluate(p, &[p.design], statuses) {
        Ok(mut r) => r.pop().flatten(),
        Err(never) => match never {},
    }
}

/// The margins of the task constraint's sides in `report` (of a design of `p`), as the
/// optimiser reports them: the smallest and largest slider position over the reachable task
/// poses against 0 and lambda_max (mm), the smallest link clearance over the inside poses
/// against `link_clearance` (mm), with `max_error` the 3 sigma nearest its limit (relative to
/// it; in its unit, active within 1 % of the limit), and where poses fail, the worst one's
/// margin. Active within 0.5 mm for lengths (as the other constraints) and 0.1 decade.
pub fn margins(p: &Problem, report: &TaskReport) -> Vec<crate::constraints::Margin> {
    use crate::constraints::Margin;
    let side = |constraint: String, margin: Real, unit: &'static str, tolerance: Real| Margin {
        constraint,
        margin,
        unit,
        active: margin < tolerance,
    };
    let mut out = Vec::new();
    let (lo, hi) = report.lambda_range;
    if lo.is_finite() {
        out.push(side("task lambda >= 0".into(), lo, "mm", 0.5));
        out.push(side(
            "task lambda <= lambda_max".into(),
            p.design.lambda_max - hi,
            "mm",
            0.5,
        ));
    }
    let limit = p.limits.link_clearance;
    if limit > 0.0 && report.clearance.is_finite() {
        out.push(side(
            format!("task link clearance >= {limit}"),
            report.clearance - limit,
            "mm",
            0.5,
        ));
    }
    if let Some(a) = report.accuracy {
        out.push(side(
            format!("task 3 sigma {} <= {}", a.component, a.limit),
            a.limit - a.value,
            a.unit,
            0.01 * a.limit,
        ));
    }
    if let Some(w) = report.worst {
        let tolerance = if w.unit == "decades" { 0.1 } else { 0.5 };
        out.push(side(
            format!("task worst pose ({})", w.reason),
            w.margin,
            w.unit,
            tolerance,
        ));
    }
    out
}
