//! The full grid's checkpoint: where it is written, and where a resumed run starts (a complete
//! result already there, the state of a checkpoint, or the beginning).

use super::error::{input, SweepError};
use super::files::{read_json, write_json};
use super::full::{full_file, FullResult};
use super::full_state::FullState;
use super::result_check::check_result;
use super::shard::Shard;
use std::path::Path;

/// The checkpoint file of a full sweep (or shard).
pub fn checkpoint_file(shard: Shard) -> String {
    full_file(shard).replace(".json", ".checkpoint.json")
}

/// Write a checkpoint (an incomplete result).
pub(super) fn write_checkpoint(path: &Path, r: &FullResult) -> Result<(), SweepError> {
    write_json(path, r)
}

/// Where a resumed run of a full sweep (or shard) starts.
pub(super) enum Start {
    /// The complete result with these parameters is already there.
    Complete(FullResult),
    /// From a checkpoint: its state, chunks done and designs evaluated.
    Checkpoint {
        state: FullState,
        done: u64,
        evaluated: u64,
    },
    /// From the beginning.
    Fresh,
}

/// Where a resumed run starts, given its result file `out`, its checkpoint `ckpt` and the
/// parameters' fingerprint: an unreadable or foreign result file is ignored (it will be
/// rewritten), a checkpoint of other parameters is an error.
pub(super) fn resume_point(
    out: &Path,
    ckpt: &Path,
    fingerprint: &str,
    shard: Shard,
) -> Result<Start, SweepError> {
    let matches = |r: &FullResult| r.fingerprint == fingerprint && r.shard == shard;
    if out.is_file() {
        if let Ok(r) = read_json::<FullResult>(out) {
            if matches(&r) && r.complete {
                check_result(&r).map_err(|e| input(format!("{}: {e}", out.display())))?;
                return Ok(Start::Complete(r));
            }
        }
    }
    if ckpt.is_file() {
        let r: FullResult = read_json(ckpt)?;
        if !matches(&r) {
            return Err(input(format!(
                "{}: the checkpoint is for other parameters (fingerprint {}, shard {}); \
                 run without --resume to start again",
                ckpt.display(),
                r.fingerprint,
                r.shard
            )));
        }
        check_result(&r).map_err(|e| input(format!("{}: {e}", ckpt.display())))?;
        if r.complete {
            return Err(input(format!(
                "{}: a checkpoint must be incomplete, this one says all {} chunks are done",
                ckpt.display(),
                r.chunks_done
            )));
        }
        let state =
            FullState::from_result(&r).map_err(|e| input(format!("{}: {e}", ckpt.display())))?;
        return Ok(Start::Checkpoint {
            state,
            done: r.chunks_done,
            evaluated: r.evaluated,
        });
    }
    Ok(Start::Fresh)
}
