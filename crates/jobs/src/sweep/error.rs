//! The error type of the sweep jobs.
//!
//! Errors with a source display only their context (the path): the source's message follows in
//! the chain (`{:#}`), so the CLI prints `PATH: MESSAGE` as one line.

use super::render::RenderError;
use hsm_model::error::EngineError;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// What can go wrong in a sweep.
#[derive(Debug, Error)]
pub enum SweepError {
    /// Bad parameters or input files (the CLI exits with 2).
    #[error("{0}")]
    Input(String),
    /// The output folder is held by another run (the CLI exits with 1).
    #[error("{}: the output folder is in use by {holder}; wait for it to finish or choose another --out", path.display())]
    Locked { path: PathBuf, holder: String },
    /// A file or folder could not be read or written.
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A result could not be serialised.
    #[error("{}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The engine failed.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// An image could not be drawn or written.
    #[error(transparent)]
    Render(#[from] RenderError),
}

pub(super) fn input(msg: impl Into<String>) -> SweepError {
    SweepError::Input(msg.into())
}

pub(super) fn io_err(path: &Path, source: std::io::Error) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}
