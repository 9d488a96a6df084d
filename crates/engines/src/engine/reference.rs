//! The f64 reference engine: clear and general, it builds E and takes its SVD, one thread. It
//! is the judge the throughput engines are tested against, and the final check of the optimiser.

use super::{check_pairs, Assessment, EafValue, Engine, Precision};
use hsm_model::accuracy::{self, EafMethod};
use hsm_model::collision::region_link_clearance;
use hsm_model::constraints::static_violations;
use hsm_model::design::{Design, Problem};
use hsm_model::error::EngineError;
use hsm_model::exact::ExactReport;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::montecarlo::McReport;
use hsm_model::region::Region;

/// Assessment of one problem by the reference path with the given EAF method; with a
/// `[task]`, its poses' statuses by the same method ([`hsm_model::task`]).
pub fn assess_reference(p: &Problem, method: EafMethod) -> Assessment {
    let g = Geometry::from_design(&p.design);
    let statics = static_violations(p, &g);
    let region = Region::new(&g, &p.region);
    let census = region.as_ref().map(|r| accuracy::geaf(&g, r, method));
    let mut a = Assessment::from_parts(
        census,
        statics,
        || region.as_ref().map(|r| region_link_clearance(&g, r)),
        p.limits.link_clearance,
    );
    if p.task.is_some() && a.violations.is_empty() {
        let statuses = |_: &[Design], poses: &[Pose]| {
            Ok::<_, std::convert::Infallible>(
                poses
                    .iter()
                    .map(|q| accuracy::eaf(&g, q, method).status)
                    .collect(),
            )
        };
        let report = match hsm_model::task::evaluate(p, &[p.design], statuses) {
            Ok(r) => r,
            Err(never) => match never {},
        };
        a.violations
            .extend(report.into_iter().flatten().filter_map(|r| r.violation()));
    }
    a
}

/// The f64 reference engine: clear and general, builds E and takes its SVD. Single-threaded.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReferenceEngine;

fn value(s: accuracy::EafSample) -> EafValue {
    EafValue {
        status: s.status,
        eaf: s.eaf,
    }
}

impl Engine for ReferenceEngine {
    fn name(&self) -> &'static str {
        "reference"
    }
    fn device(&self) -> String {
        "CPU, 1 thread (f64, nalgebra SVD)".into()
    }
    fn precision(&self) -> Precision {
        Precision::F64
    }
    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        check_pairs(designs, poses)?;
        Ok(designs
            .iter()
            .zip(poses)
            .map(|(d, p)| value(accuracy::eaf_svd(&Geometry::from_design(d), p)))
            .collect())
    }
    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        let mut out = Vec::with_capacity(designs.len() * poses.len());
        for d in designs {
            let g = Geometry::from_design(d);
            out.extend(poses.iter().map(|p| value(accuracy::eaf_svd(&g, p))));
        }
        Ok(out)
    }
    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        Ok(designs
            .iter()
            .map(|d| assess_reference(&base.with_design(*d), EafMethod::Svd))
            .collect())
    }
    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        // One thread, like the rest of the reference path (the result does not depend on it).
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| EngineError::Device(format!("cannot start a thread: {e}")))?;
        Ok(pool.install(|| hsm_model::montecarlo::run(problem, trials, seed, progress))?)
    }
    fn montecarlo_exact(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        scale: f64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<ExactReport, EngineError> {
        // Plain f64 Newton, one thread.
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| EngineError::Device(format!("cannot start a thread: {e}")))?;
        Ok(pool.install(|| {
            hsm_model::exact::montecarlo::run(problem, trials, seed, scale, progress)
        })?)
    }
}
