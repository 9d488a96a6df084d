//! Writing and reading the sweep's files: atomic writes, pretty JSON with a final newline.

use super::error::{input, io_err, SweepError};
use hsm_model::io::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::Path;

pub(super) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), SweepError> {
    write_atomic(path, bytes).map_err(|e| io_err(path, e))
}

pub(super) fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<(), SweepError> {
    let mut text = serde_json::to_string_pretty(v).map_err(|source| SweepError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    text.push('\n');
    write_file(path, text.as_bytes())
}

pub(super) fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, SweepError> {
    // Bytes, not text: a file that is not UTF-8 is bad input like any other malformed one.
    let bytes = std::fs::read(path).map_err(|e| io_err(path, e))?;
    serde_json::from_slice(&bytes).map_err(|e| input(format!("{}: {e}", path.display())))
}
