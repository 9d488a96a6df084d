//! The engine interface: the [`Engine`] trait and the values it returns ([`EafValue`],
//! [`Assessment`], [`Precision`]), the compact description of a batch of designs
//! ([`LevelTable`], `levels.rs`) and what a full sweep keeps of one ([`LevelSummary`],
//! `summary.rs`), with the f64 [`ReferenceEngine`] beside it (`reference.rs`).
//!
//! The throughput engines ([`crate::fast`], [`crate::gpu`]) implement the trait from their own
//! modules; choosing between them, and falling back at run time, is [`crate::backend`]'s job,
//! one layer up. This module imports neither.

mod levels;
mod reference;
mod summary;

pub use levels::{Indexing, LevelTable};
pub use reference::{assess_reference, ReferenceEngine};
pub use summary::{LevelStat, LevelSummary};

use hsm_model::accuracy::{GeafResult, PoseStatus};
use hsm_model::collision::RegionLinkClearance;
use hsm_model::constraints::{
    link_interference_violation, total_violation, workspace_violation, Violation,
};
use hsm_model::design::{Design, Problem};
use hsm_model::error::EngineError;
use hsm_model::exact::ExactReport;
use hsm_model::kinematics::Pose;
use hsm_model::math::{Real, Vec3};
use hsm_model::montecarlo::McReport;
use hsm_model::position_error::PositionAccuracy;
use hsm_model::room::{ColumnVolume, VolumeSpec};
use hsm_model::task::TaskReport;
use serde::Serialize;

/// EAF and status of one (design, pose) sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EafValue {
    pub status: PoseStatus,
    /// +infinity when unreachable or singular.
    pub eaf: Real,
}

/// GEAF and constraint verdict of one design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assessment {
    pub geaf: GeafResult,
    /// Violated constraints; empty when feasible.
    pub violations: Vec<Violation>,
}

impl Assessment {
    /// Whether every constraint holds.
    pub fn feasible(&self) -> bool {
        self.violations.is_empty()
    }

    /// Sum of the violation amounts (0 when feasible).
    pub fn violation_amount(&self) -> Real {
        total_violation(&self.violations)
    }

    /// GEAF as a number when finite.
    pub fn geaf_value(&self) -> Option<Real> {
        self.geaf.geaf.is_finite().then_some(self.geaf.geaf)
    }

    /// Build from a GEAF census (None: no region), the static constraints, the link clearances
    /// of the region (`links`, asked for only when needed) and the link clearance limit (mm).
    /// Violations in the order: workspace, the static ones, link interference.
    ///
    /// The link-interference rule is measured only for a design that satisfies every other
    /// constraint: 45 segment distances at each of the 243 region poses cost about ten times
    /// the rest of the census, and a design that fails another constraint is infeasible
    /// whatever its links do (its report lists the constraints found before). The rule is the
    /// same for every engine, so their verdicts and reports stay comparable; the optimiser's
    /// margins ([`hsm_model::constraints::margins`]) always measure the clearances.
    pub fn from_parts(
        region: Option<GeafResult>,
        mut statics: Vec<Violation>,
        links: impl FnOnce() -> Option<RegionLinkClearance>,
        link_clearance: Real,
    ) -> Assessment {
        let (geaf, first) = match region {
            None => (GeafResult::empty().finish(), Some(Violation::NoRegion)),
            Some(r) => (r, workspace_violation(&r)),
        };
        let last = (region.is_some() && first.is_none() && statics.is_empty())
            .then(links)
            .flatten()
            .and_then(|l| link_interference_violation(&l, link_clearance));
        if let Some(w) = first {
            statics.insert(0, w);
        }
        statics.extend(last);
        Assessment {
            geaf,
            violations: statics,
        }
    }
}

/// A regular grid of platform-centre positions (the constant-orientation workspace's cell
/// centres, or a block of them): point (ix, iy, iz), 0 <= i_k < `n[k]`, lies at
/// `lo[k] + ((first[k] + i_k) as Real + 0.5) * step[k]` on axis k; points are listed x fastest,
/// index `(iz * n[1] + iy) * n[0] + ix`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionGrid {
    pub lo: [Real; 3],
    pub step: [Real; 3],
    /// Index of this block's first point in the whole grid, per axis.
    pub first: [usize; 3],
    /// Points per axis.
    pub n: [usize; 3],
}

impl PositionGrid {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.n.iter().product()
    }

    /// Whether the grid has no point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Coordinate `i` (local index) on axis `k`.
    #[inline]
    pub fn coordinate(&self, k: usize, i: usize) -> Real {
        self.lo[k] + ((self.first[k] + i) as Real + 0.5) * self.step[k]
    }

    /// The point of (local) index `at`.
    pub fn point(&self, at: usize) -> Vec3 {
        let [nx, ny, _] = self.n;
        let idx = [at % nx, (at / nx) % ny, at / (nx * ny)];
        Vec3::from_fn(|k, _| self.coordinate(k, idx[k]))
    }
}

/// Arithmetic precision of an engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    #[default]
    F32,
    F64,
}

/// One way of computing the model.
pub trait Engine: Send + Sync {
    /// Short name: "reference", "cpu" or "gpu".
    fn name(&self) -> &'static str;
    /// What it runs on (CPU model and threads, or the GPU adapter).
    fn device(&self) -> String;
    /// Arithmetic precision.
    fn precision(&self) -> Precision;
    /// EAF of the pairs (`designs[i]`, `poses[i]`); the slices have equal length.
    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError>;
    /// EAF over designs x poses, design-major (index d * poses.len() + p).
    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError>;
    /// GEAF over each design's own region, and its constraints; region, bounds and limits are
    /// those of `base`.
    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError>;
    /// [`Engine::assess`] of the designs `range` of `table` (flat indices, [`LevelTable::design`]):
    /// a batch described by the base design and per-variable level tables, so that an engine
    /// that builds the designs itself (the GPU, on the device) needs O(levels) data, not
    /// O(designs). The default builds the designs on the host and calls [`Engine::assess`]:
    /// the same assessments, in index order.
    fn assess_levels(
        &self,
        base: &Problem,
        table: &LevelTable,
        range: std::ops::Range<u64>,
    ) -> Result<Vec<Assessment>, EngineError> {
        let designs = table.designs(range)?;
        self.assess(base, &designs)
    }
    /// The statistics of designs `range` of `table` that a full sweep keeps
    /// ([`LevelSummary`]: counts, designs per violated constraint, per-level statistics and the
    /// best `top_k`). The default assesses every design ([`Engine::assess_levels`]) and folds
    /// them on the host; the GPU reduces them on the device.
    fn summarise_levels(
        &self,
        base: &Problem,
        table: &LevelTable,
        range: std::ops::Range<u64>,
        top_k: usize,
    ) -> Result<LevelSummary, EngineError> {
        summarise_assessed(self, base, table, range, top_k)
    }
    /// Monte Carlo of one problem; `progress` receives the trials done so far.
    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError>;
    /// The status of `design` at every point of `grid` at one orientation (`angles`, rad; R =
    /// Rx Ry Rz), in the grid's order: the constant-orientation workspace's census (docs/model.md,
    /// Workspace), in the workspace's order of verdicts ([`PoseStatus::at_position`]: a
    /// singular pose out of stroke is out of stroke). This default takes the statuses of
    /// [`Engine::eaf_grid`] at those poses and the stroke verdict of the f64 inverse
    /// kinematics at its singular ones; the throughput engines override it with a kernel that
    /// rotates the platform joints once, skips the EAF, and decides singularity only where
    /// every slider is within stroke.
    fn position_statuses(
        &self,
        design: &Design,
        angles: &Vec3,
        grid: &PositionGrid,
    ) -> Result<Vec<PoseStatus>, EngineError> {
        let poses: Vec<Pose> = (0..grid.len())
            .map(|k| Pose {
                position: grid.point(k),
                angles: *angles,
            })
            .collect();
        let geometry = hsm_model::geometry::Geometry::from_design(design);
        Ok(self
            .eaf_grid(std::slice::from_ref(design), &poses)?
            .iter()
            .zip(&poses)
            .map(|(v, pose)| v.status.at_position_of(&geometry, &pose.into()))
            .collect())
    }
    /// [`Engine::position_statuses`] with, at every inside (ok) point, whether the largest 3
    /// sigma position error of `accuracy` is at most `max_error_um` (um): the census of the
    /// accuracy-constrained workspace, in the grid's order (false at every point not ok). The
    /// default decides in f64 on the host ([`PositionAccuracy::within`] at R = Rx Ry Rz of
    /// `angles`); the GPU engine forms the covariance on the device and re-decides in f64 the
    /// points its f32 error cannot tell from the limit, so the verdicts are the same.
    fn accurate_positions(
        &self,
        design: &Design,
        angles: &Vec3,
        grid: &PositionGrid,
        accuracy: &PositionAccuracy,
        max_error_um: Real,
    ) -> Result<Vec<(PoseStatus, bool)>, EngineError> {
        use rayon::prelude::*;
        let statuses = self.position_statuses(design, angles, grid)?;
        let geometry = hsm_model::geometry::Geometry::from_design(design);
        let rotation = hsm_model::math::rotation_xyz(angles.x, angles.y, angles.z);
        Ok(statuses
            .par_iter()
            .enumerate()
            .with_min_len(1024)
            .map(|(k, &s)| {
                let frame = hsm_model::kinematics::Frame {
                    position: grid.point(k),
                    rotation,
                };
                let ok = s == PoseStatus::Ok;
                (s, ok && accuracy.within(&geometry, &frame, max_error_um))
            })
            .collect())
    }
    /// The room of each design at R = I by columns ([`hsm_model::room::columns`]): the volumes of
    /// docs/model.md's accuracy-room front (reachable and in stroke; free of link interference at
    /// `spec`'s clearance; with a limit, within it by `accuracy`, the design file's budget), in
    /// the designs' order. The default is the f64 column kernel on the host, a design per
    /// rayon task on the calling pool.
    fn volumes(
        &self,
        designs: &[Design],
        spec: &VolumeSpec,
        accuracy: &PositionAccuracy,
    ) -> Result<Vec<ColumnVolume>, EngineError> {
        Ok(hsm_model::room::columns::volumes(designs, spec, accuracy))
    }
    /// Exact-kinematics Monte Carlo (docs/model.md) of one problem with every error multiplied by
    /// `scale`: dX_exact of the perturbed machine beside E d_eps from the same draws. The
    /// default is the f64 reference path ([`hsm_model::exact::montecarlo::run`]) on the calling
    /// thread pool.
    fn montecarlo_exact(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        scale: Real,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<ExactReport, EngineError> {
        Ok(hsm_model::exact::montecarlo::run(
            problem, trials, seed, scale, progress,
        )?)
    }
}

/// An engine that hands every call to another engine: [`forward_engine!`] writes the whole
/// [`Engine`] impl from these two methods, so that a wrapper cannot forget a method (which the
/// trait's default would then run the host's way instead of the inner engine's own).
pub(crate) trait Forward {
    /// The engine that answers [`Engine::name`], [`Engine::device`], [`Engine::precision`].
    fn current(&self) -> &dyn Engine;
    /// Run one call on the inner engine (or engines).
    fn via<T>(&self, f: impl Fn(&dyn Engine) -> Result<T, EngineError>) -> Result<T, EngineError>;
}

/// `impl Engine for $ty` by [`Forward`]: every method of the trait, once, for every wrapper.
macro_rules! forward_engine {
    ([$g:ident: $bound:path] $ty:ty) => {
        $crate::engine::forward_engine!(@impl [<$g: $bound>] $ty);
    };
    ($ty:ty) => {
        $crate::engine::forward_engine!(@impl [] $ty);
    };
    (@impl [$($generics:tt)*] $ty:ty) => {
        impl $($generics)* $crate::engine::Engine for $ty {
            fn name(&self) -> &'static str {
                $crate::engine::Forward::current(self).name()
            }
            fn device(&self) -> String {
                $crate::engine::Forward::current(self).device()
            }
            fn precision(&self) -> $crate::engine::Precision {
                $crate::engine::Forward::current(self).precision()
            }
            fn eaf_pairs(
                &self,
                designs: &[hsm_model::design::Design],
                poses: &[hsm_model::kinematics::Pose],
            ) -> Result<Vec<$crate::engine::EafValue>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.eaf_pairs(designs, poses))
            }
            fn eaf_grid(
                &self,
                designs: &[hsm_model::design::Design],
                poses: &[hsm_model::kinematics::Pose],
            ) -> Result<Vec<$crate::engine::EafValue>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.eaf_grid(designs, poses))
            }
            fn assess(
                &self,
                base: &hsm_model::design::Problem,
                designs: &[hsm_model::design::Design],
            ) -> Result<Vec<$crate::engine::Assessment>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.assess(base, designs))
            }
            fn assess_levels(
                &self,
                base: &hsm_model::design::Problem,
                table: &$crate::engine::LevelTable,
                range: std::ops::Range<u64>,
            ) -> Result<Vec<$crate::engine::Assessment>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.assess_levels(base, table, range.clone()))
            }
            fn summarise_levels(
                &self,
                base: &hsm_model::design::Problem,
                table: &$crate::engine::LevelTable,
                range: std::ops::Range<u64>,
                top_k: usize,
            ) -> Result<$crate::engine::LevelSummary, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| {
                    e.summarise_levels(base, table, range.clone(), top_k)
                })
            }
            fn montecarlo(
                &self,
                problem: &hsm_model::design::Problem,
                trials: u64,
                seed: u64,
                progress: &(dyn Fn(u64) + Sync),
            ) -> Result<hsm_model::montecarlo::McReport, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.montecarlo(problem, trials, seed, progress))
            }
            fn position_statuses(
                &self,
                design: &hsm_model::design::Design,
                angles: &hsm_model::math::Vec3,
                grid: &$crate::engine::PositionGrid,
            ) -> Result<Vec<hsm_model::accuracy::PoseStatus>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.position_statuses(design, angles, grid))
            }
            fn accurate_positions(
                &self,
                design: &hsm_model::design::Design,
                angles: &hsm_model::math::Vec3,
                grid: &$crate::engine::PositionGrid,
                accuracy: &hsm_model::position_error::PositionAccuracy,
                max_error_um: f64,
            ) -> Result<Vec<(hsm_model::accuracy::PoseStatus, bool)>, hsm_model::error::EngineError>
            {
                $crate::engine::Forward::via(self, |e| {
                    e.accurate_positions(design, angles, grid, accuracy, max_error_um)
                })
            }
            fn volumes(
                &self,
                designs: &[hsm_model::design::Design],
                spec: &hsm_model::room::VolumeSpec,
                accuracy: &hsm_model::position_error::PositionAccuracy,
            ) -> Result<Vec<hsm_model::room::ColumnVolume>, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| e.volumes(designs, spec, accuracy))
            }
            fn montecarlo_exact(
                &self,
                problem: &hsm_model::design::Problem,
                trials: u64,
                seed: u64,
                scale: f64,
                progress: &(dyn Fn(u64) + Sync),
            ) -> Result<hsm_model::exact::ExactReport, hsm_model::error::EngineError> {
                $crate::engine::Forward::via(self, |e| {
                    e.montecarlo_exact(problem, trials, seed, scale, progress)
                })
            }
        }
    };
}
pub(crate) use forward_engine;

/// A shared engine is an engine, so a caller can keep an `Arc` of a concrete engine (to read,
/// say, a GPU's kernel time) and still hand it out as `dyn Engine`.
impl<E: Engine> Forward for std::sync::Arc<E> {
    fn current(&self) -> &dyn Engine {
        &**self
    }
    fn via<T>(&self, f: impl Fn(&dyn Engine) -> Result<T, EngineError>) -> Result<T, EngineError> {
        f(&**self)
    }
}
forward_engine!([E: Engine] std::sync::Arc<E>);

/// [`Engine::summarise_levels`] by assessing every design and folding on the host (the
/// trait's default, and the GPU's where its reduction does not apply).
pub fn summarise_assessed<E: Engine + ?Sized>(
    e: &E,
    base: &Problem,
    table: &LevelTable,
    range: std::ops::Range<u64>,
    top_k: usize,
) -> Result<LevelSummary, EngineError> {
    let a = e.assess_levels(base, table, range.clone())?;
    LevelSummary::of_assessments(table, range, top_k, &a)
}

/// The `[task]` reports of `designs` under `base` by `e`'s own statuses ([`Engine::eaf_pairs`]),
/// the rest in f64 on the host ([`hsm_model::task::evaluate`]); None for a design without a region
/// and for every design when `base` has no task.
pub fn task_reports<E: Engine + ?Sized>(
    e: &E,
    base: &Problem,
    designs: &[Design],
) -> Result<Vec<Option<TaskReport>>, EngineError> {
    hsm_model::task::evaluate(base, designs, |ds, ps| {
        Ok(e.eaf_pairs(ds, ps)?.into_iter().map(|v| v.status).collect())
    })
}

/// Add the `task` violation to the assessments `out` of `designs` (same order) where the task
/// fails. As with the link rule ([`Assessment::from_parts`]), the task is evaluated only for
/// the designs that satisfy every other constraint: a design that fails one is infeasible
/// whatever its task does, and a task of thousands of poses costs far more than the region's
/// census. Without a task in `base` this returns at once (the engines' hot path is unchanged).
pub fn append_task<E: Engine + ?Sized>(
    e: &E,
    base: &Problem,
    designs: &[Design],
    out: &mut [Assessment],
) -> Result<(), EngineError> {
    if base.task.is_none() {
        return Ok(());
    }
    let open: Vec<usize> = (0..designs.len().min(out.len()))
        .filter(|&i| out[i].violations.is_empty())
        .collect();
    if open.is_empty() {
        return Ok(());
    }
    let sub: Vec<Design> = open.iter().map(|&i| designs[i]).collect();
    for (i, r) in open.into_iter().zip(task_reports(e, base, &sub)?) {
        out[i].violations.extend(r.and_then(|r| r.violation()));
    }
    Ok(())
}

pub(crate) fn check_pairs(designs: &[Design], poses: &[Pose]) -> Result<(), EngineError> {
    if designs.len() != poses.len() {
        return Err(EngineError::Input(format!(
            "eaf_pairs needs as many designs as poses, got {} and {}",
            designs.len(),
            poses.len()
        )));
    }
    Ok(())
}
