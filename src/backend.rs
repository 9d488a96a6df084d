//! Backend selection, one layer above the engines: which [`Engine`] a command runs on
//! ([`Backend`], [`select`]), and the [`Fallback`] engine of `--backend auto` that hands the work
//! to a second engine when the first fails at run time, reporting the switch to a callback.

use crate::design::{Design, Problem};
use crate::engine::{Assessment, EafValue, Engine, Precision, ReferenceEngine};
use crate::error::EngineError;
use crate::fast::FastEngine;
use crate::gpu::{GpuEngine, GpuOptions};
use crate::kinematics::Pose;
use crate::montecarlo::McReport;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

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

/// The run-time switch of a [`Fallback`]: its primary engine failed and the work continues on
/// the secondary one.
#[derive(Debug, Clone)]
pub struct FallbackEvent {
    /// Name of the engine that failed.
    pub failed: &'static str,
    /// Why it failed.
    pub error: EngineError,
    /// Name of the engine that takes over.
    pub continuing: &'static str,
    /// What that engine runs on.
    pub continuing_device: String,
}

impl fmt::Display for FallbackEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the {} engine failed ({}); continuing on the {} engine ({})",
            self.failed, self.error, self.continuing, self.continuing_device
        )
    }
}

/// Where a [`Fallback`] reports its switch (once per engine).
pub type FallbackReport = Box<dyn Fn(&FallbackEvent) + Send + Sync>;

/// Choose the engine for `backend`; `on_fallback` receives the run-time switch of `auto`'s
/// [`Fallback`] if its GPU fails later.
pub fn select(
    backend: Backend,
    precision: Precision,
    on_fallback: FallbackReport,
) -> Result<Selection, EngineError> {
    let cpu = || -> Box<dyn Engine> { Box::new(FastEngine::new()) };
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
                engine: Box::new(Fallback::new(engine, cpu(), on_fallback)),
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
    let opts = GpuOptions {
        precision,
        allow_software,
        ..Default::default()
    };
    Ok(Box::new(GpuEngine::new(&opts)?))
}

/// An engine that hands its work to a second engine once the first fails at run time (a lost
/// device, an allocation failure), telling its [`FallbackReport`] once. `--backend auto` wraps
/// the GPU engine in it with the fast CPU path behind.
pub struct Fallback {
    primary: Box<dyn Engine>,
    secondary: Box<dyn Engine>,
    on_fallback: FallbackReport,
    failed: AtomicBool,
}

impl Fallback {
    /// `primary` first, `secondary` after a failure, which is reported to `on_fallback`.
    pub fn new(
        primary: Box<dyn Engine>,
        secondary: Box<dyn Engine>,
        on_fallback: FallbackReport,
    ) -> Fallback {
        Fallback {
            primary,
            secondary,
            on_fallback,
            failed: AtomicBool::new(false),
        }
    }

    /// Whether the primary engine has failed.
    pub fn has_failed(&self) -> bool {
        self.failed.load(Ordering::Relaxed)
    }

    fn call<T>(&self, f: impl Fn(&dyn Engine) -> Result<T, EngineError>) -> Result<T, EngineError> {
        if !self.has_failed() {
            match f(self.primary.as_ref()) {
                Ok(v) => return Ok(v),
                // Bad input fails on every engine: report it, don't switch.
                Err(e @ (EngineError::Input(_) | EngineError::Analysis(_))) => return Err(e),
                Err(error) => {
                    (self.on_fallback)(&FallbackEvent {
                        failed: self.primary.name(),
                        error,
                        continuing: self.secondary.name(),
                        continuing_device: self.secondary.device(),
                    });
                    self.failed.store(true, Ordering::Relaxed);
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
    fn assess_levels(
        &self,
        base: &Problem,
        table: &crate::engine::LevelTable,
        range: std::ops::Range<u64>,
    ) -> Result<Vec<Assessment>, EngineError> {
        self.call(|e| e.assess_levels(base, table, range.clone()))
    }
    fn summarise_levels(
        &self,
        base: &Problem,
        table: &crate::engine::LevelTable,
        range: std::ops::Range<u64>,
        top_k: usize,
    ) -> Result<crate::engine::LevelSummary, EngineError> {
        self.call(|e| e.summarise_levels(base, table, range.clone(), top_k))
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
    fn montecarlo_exact(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        scale: f64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<crate::exact::ExactReport, EngineError> {
        self.call(|e| e.montecarlo_exact(problem, trials, seed, scale, progress))
    }
    fn volumes(
        &self,
        designs: &[Design],
        spec: &crate::room::VolumeSpec,
        accuracy: &crate::position_error::PositionAccuracy,
    ) -> Result<Vec<crate::room::ColumnVolume>, EngineError> {
        self.call(|e| e.volumes(designs, spec, accuracy))
    }
    fn position_statuses(
        &self,
        design: &Design,
        angles: &crate::math::Vec3,
        grid: &crate::engine::PositionGrid,
    ) -> Result<Vec<crate::accuracy::PoseStatus>, EngineError> {
        self.call(|e| e.position_statuses(design, angles, grid))
    }
    fn accurate_positions(
        &self,
        design: &Design,
        angles: &crate::math::Vec3,
        grid: &crate::engine::PositionGrid,
        accuracy: &crate::position_error::PositionAccuracy,
        max_error_um: f64,
    ) -> Result<Vec<(crate::accuracy::PoseStatus, bool)>, EngineError> {
        self.call(|e| e.accurate_positions(design, angles, grid, accuracy, max_error_um))
    }
}
