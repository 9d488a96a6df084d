//! Backend selection, one layer above the engines: which [`Engine`] a command runs on
//! ([`Backend`], [`select`]), and the [`Fallback`] engine of `--backend auto` that hands the work
//! to a second engine when the first fails at run time, reporting the switch to a callback.

use crate::engine::{forward_engine, Engine, Forward, Precision, ReferenceEngine};
use crate::fast::FastEngine;
#[cfg(feature = "gpu")]
use crate::gpu::{GpuEngine, GpuOptions};
use hsm_model::error::EngineError;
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
                fallback: Some(fallback_note(&e)),
            }),
        },
    }
}

/// Why `auto` runs on the CPU, in one short line: no adapter at all, or only a software one
/// (which `--backend gpu` would take).
fn fallback_note(e: &EngineError) -> String {
    let why = match e {
        EngineError::NoAdapter(text) if text.contains("software adapter") => {
            "no hardware GPU (only a software adapter, which --backend gpu takes)"
        }
        EngineError::NoAdapter(_) => "no GPU adapter",
        _ => "the GPU could not be opened",
    };
    format!("{why}; running on the fast CPU path")
}

#[cfg(feature = "gpu")]
fn gpu_engine(precision: Precision, allow_software: bool) -> Result<Box<dyn Engine>, EngineError> {
    let opts = GpuOptions {
        precision,
        allow_software,
        ..Default::default()
    };
    Ok(Box::new(GpuEngine::new(&opts)?))
}

/// Without the `gpu` feature there is no GPU engine to choose.
#[cfg(not(feature = "gpu"))]
fn gpu_engine(_: Precision, _: bool) -> Result<Box<dyn Engine>, EngineError> {
    Err(EngineError::NoAdapter(
        "this build has no GPU engine (hsm-engines without its `gpu` feature)".into(),
    ))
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
}

/// Every call to the primary until it fails, then to the secondary.
impl Forward for Fallback {
    fn current(&self) -> &dyn Engine {
        if self.has_failed() {
            self.secondary.as_ref()
        } else {
            self.primary.as_ref()
        }
    }

    fn via<T>(&self, f: impl Fn(&dyn Engine) -> Result<T, EngineError>) -> Result<T, EngineError> {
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
}

forward_engine!(Fallback);
