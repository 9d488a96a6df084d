//! The engines behind one interface: the f64 reference path (full SVD, the judge), the fast CPU
//! path ([`crate::fast`], rayon and the determinant shortcut) and the GPU path ([`crate::gpu`]).

use crate::accuracy::{self, EafMethod, GeafResult, PoseStatus};
use crate::constraints::{static_violations, total_violation, workspace_violation, Violation};
use crate::design::{Design, Problem};
use crate::error::EngineError;
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use crate::math::Real;
use crate::montecarlo::McReport;
use crate::region::Region;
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

    /// Build from a GEAF census (None: no region) and the static constraints.
    pub fn from_parts(region: Option<GeafResult>, mut statics: Vec<Violation>) -> Assessment {
        let (geaf, first) = match region {
            None => (GeafResult::empty().finish(), Some(Violation::NoRegion)),
            Some(r) => (r, workspace_violation(&r)),
        };
        if let Some(w) = first {
            statics.insert(0, w);
        }
        Assessment {
            geaf,
            violations: statics,
        }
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
    /// Monte Carlo of one problem; `progress` receives the trials done so far.
    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError>;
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

/// Assessment of one problem by the reference path with the given EAF method.
pub fn assess_reference(p: &Problem, method: EafMethod) -> Assessment {
    let g = Geometry::from_design(&p.design);
    let statics = static_violations(p, &g);
    let census = Region::new(&g, &p.region).map(|r| accuracy::geaf(&g, &r, method));
    Assessment::from_parts(census, statics)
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
        Ok(pool.install(|| crate::montecarlo::run(problem, trials, seed, progress))?)
    }
}

/// Which engine a command uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// A hardware GPU if there is one, else the fast CPU path.
    #[default]
    Auto,
    /// A GPU adapter (software adapters such as lavapipe included).
    Gpu,
    /// The fast CPU path.
    Cpu,
    /// The f64 reference path.
    Reference,
}

/// The chosen engine and, when `auto` fell back, why.
pub struct Selection {
    pub engine: Box<dyn Engine>,
    /// Set when the requested engine was not available and another was taken.
    pub fallback: Option<String>,
}

/// Choose the engine for `backend`.
pub fn select(backend: Backend, precision: Precision) -> Result<Selection, EngineError> {
    let cpu = || -> Box<dyn Engine> { Box::new(crate::fast::FastEngine::new()) };
    match backend {
        Backend::Reference => Ok(Selection {
            engine: Box::new(ReferenceEngine),
            fallback: None,
        }),
        Backend::Cpu => Ok(Selection {
            engine: cpu(),
            fallback: None,
        }),
        Backend::Gpu => Ok(Selection {
            engine: gpu_engine(precision, true)?,
            fallback: None,
        }),
        Backend::Auto => match gpu_engine(precision, false) {
            Ok(engine) => Ok(Selection {
                engine: Box::new(Fallback::new(engine, cpu())),
                fallback: None,
            }),
            Err(e) => Ok(Selection {
                engine: cpu(),
                fallback: Some(format!("no hardware GPU ({e}); using the fast CPU path")),
            }),
        },
    }
}

fn gpu_engine(precision: Precision, allow_software: bool) -> Result<Box<dyn Engine>, EngineError> {
    let opts = crate::gpu::GpuOptions {
        precision,
        allow_software,
        ..Default::default()
    };
    Ok(Box::new(crate::gpu::GpuEngine::new(&opts)?))
}

/// An engine that hands its work to a second engine once the first fails at run time (a lost
/// device, an allocation failure), saying so once on stderr. `--backend auto` wraps the GPU
/// engine in it with the fast CPU path behind.
pub struct Fallback {
    primary: Box<dyn Engine>,
    secondary: Box<dyn Engine>,
    failed: std::sync::atomic::AtomicBool,
}

impl Fallback {
    /// `primary` first, `secondary` after a failure.
    pub fn new(primary: Box<dyn Engine>, secondary: Box<dyn Engine>) -> Fallback {
        Fallback {
            primary,
            secondary,
            failed: std::sync::atomic::AtomicBool::new(false),
        }
    }

    /// Whether the primary engine has failed.
    pub fn has_failed(&self) -> bool {
        self.failed.load(std::sync::atomic::Ordering::Relaxed)
    }

    fn call<T>(&self, f: impl Fn(&dyn Engine) -> Result<T, EngineError>) -> Result<T, EngineError> {
        if !self.has_failed() {
            match f(self.primary.as_ref()) {
                Ok(v) => return Ok(v),
                // Bad input fails on every engine: report it, don't switch.
                Err(e @ (EngineError::Input(_) | EngineError::Analysis(_))) => return Err(e),
                Err(e) => {
                    eprintln!(
                        "warning: the {} engine failed ({e}); continuing on the {} engine ({})",
                        self.primary.name(),
                        self.secondary.name(),
                        self.secondary.device()
                    );
                    self.failed
                        .store(true, std::sync::atomic::Ordering::Relaxed);
                }
            }
        }
        f(self.secondary.as_ref())
    }

    fn current(&self) -> &dyn Engine {
        if self.has_failed() {
            self.secondary.as_ref()
        } else {
            self.primary.as_ref()
        }
    }
}

impl Engine for Fallback {
    fn name(&self) -> &'static str {
        self.current().name()
    }
    fn device(&self) -> String {
        self.current().device()
    }
    fn precision(&self) -> Precision {
        self.current().precision()
    }
    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        self.call(|e| e.eaf_pairs(designs, poses))
    }
    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        self.call(|e| e.eaf_grid(designs, poses))
    }
    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        self.call(|e| e.assess(base, designs))
    }
    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        self.call(|e| e.montecarlo(problem, trials, seed, progress))
    }
}
