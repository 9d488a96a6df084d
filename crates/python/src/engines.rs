//! The engine of `backend=` and `precision=`, chosen as the command line chooses it
//! (`hsm_gpu::engines::backend::select`), once per process and choice: a GPU adapter is opened once.

use crate::errors::{bad, to_py_err};
use hsm_gpu::engines::backend::{self, Backend, Selection};
use hsm_gpu::engines::engine::Precision;
use pyo3::PyResult;
use std::sync::{Arc, Mutex};

/// The `backend=` and `precision=` arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EngineChoice {
    backend: Backend,
    precision: Precision,
}

impl EngineChoice {
    /// Parse `backend` (auto, gpu, cpu, reference) and `precision` (f32, f64).
    pub fn parse(backend: &str, precision: &str) -> PyResult<EngineChoice> {
        let backend = match backend {
            "auto" => Backend::Auto,
            "gpu" => Backend::Gpu,
            "cpu" => Backend::Cpu,
            "reference" => Backend::Reference,
            b => {
                return Err(bad(format!(
                    "backend: expected auto, gpu, cpu or reference, got `{b}`"
                )))
            }
        };
        let precision = match precision {
            "f32" => Precision::F32,
            "f64" => Precision::F64,
            p => return Err(bad(format!("precision: expected f32 or f64, got `{p}`"))),
        };
        Ok(EngineChoice { backend, precision })
    }
}

static CHOSEN: Mutex<Vec<(EngineChoice, Arc<Selection>)>> = Mutex::new(Vec::new());

/// The engine of `choice`, chosen on first use. A GPU that fails later hands the work to the
/// CPU and says so on stderr, as the command line does.
pub fn select(choice: EngineChoice) -> PyResult<Arc<Selection>> {
    let mut chosen = CHOSEN.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, s)) = chosen.iter().find(|(c, _)| *c == choice) {
        return Ok(s.clone());
    }
    let s = backend::select(
        choice.backend,
        choice.precision,
        Box::new(|event| eprintln!("warning: {event}")),
    )
    .map_err(to_py_err)?;
    let s = Arc::new(s);
    chosen.push((choice, s.clone()));
    Ok(s)
}
