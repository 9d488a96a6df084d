//! Claiming a sweep's output folder: an exclusive file lock (fs4: `flock` on Unix,
//! `LockFileEx` on Windows) on `.hsm-gpu.lock` in the folder, held until the run ends, so that
//! two runs never write the same folder at once; and the folder's run identity
//! (`.hsm-gpu-run`, a fingerprint of the base problem, grid and engine), so that a folder of
//! another run is not reused unless forced.
//!
//! The shards of one full sweep may share a folder and run at once: each holds the folder lock
//! shared and its own shard's lock (`.hsm-gpu-shard-I-of-N.lock`) exclusively. The lock files
//! stay in the folder (removing them would race with a waiting run); the lock, not the file,
//! is what counts. The lock file's text names the holder (process id and command).

use super::error::{input, io_err, SweepError};
use super::shard::Shard;
use fs4::fs_std::FileExt;
use std::fs::File;
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// The lock file of a folder.
pub const LOCK_FILE: &str = ".hsm-gpu.lock";
/// The run identity of a folder.
pub const RUN_FILE: &str = ".hsm-gpu-run";

/// Who holds a folder, as written in its lock file.
fn holder_text(what: &str) -> String {
    format!("pid {} ({what})\n", std::process::id())
}

/// A claimed output folder; the locks are released when it is dropped (or the process ends).
#[derive(Debug)]
pub struct FolderLock {
    dir: PathBuf,
    _files: Vec<File>,
}

impl FolderLock {
    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

/// The lock file, opened to be locked. One left by another user that this one may not write
/// is opened read-only: the lock (`flock`) works on it all the same, only the holder's name
/// is not written.
fn open_lock(path: &Path) -> Result<File, SweepError> {
    let rw = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(path);
    match rw {
        Err(e) if e.kind() == std::io::ErrorKind::PermissionDenied && path.exists() => {
            File::open(path).map_err(|e| io_err(path, e))
        }
        other => other.map_err(|e| io_err(path, e)),
    }
}

fn busy(path: &Path, f: &mut File) -> SweepError {
    let mut text = String::new();
    let _ = f.read_to_string(&mut text);
    let text = text.trim();
    SweepError::Locked {
        path: path.to_path_buf(),
        holder: if text.is_empty() {
            "another process".into()
        } else {
            text.to_string()
        },
    }
}

/// Name the holder in the lock file; a lock file opened read-only (another user's) keeps
/// its text.
fn write_holder(path: &Path, f: &mut File, what: &str) -> Result<(), SweepError> {
    match f
        .set_len(0)
        .and_then(|_| f.rewind())
        .and_then(|_| f.write_all(holder_text(what).as_bytes()))
    {
        Err(e)
            if matches!(e.kind(), std::io::ErrorKind::PermissionDenied)
                || e.raw_os_error() == Some(9) =>
        {
            Ok(())
        }
        other => other.map_err(|e| io_err(path, e)),
    }
}

/// Claim `dir` (created if missing) for a run described by `what` (for the lock file): the
/// whole folder exclusively, or with `shard` not the whole grid, the folder shared and the
/// shard exclusively. A folder held by another run is [`SweepError::Locked`] (exit 1).
pub fn lock_folder(dir: &Path, shard: Option<Shard>, what: &str) -> Result<FolderLock, SweepError> {
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let path = dir.join(LOCK_FILE);
    let mut folder = open_lock(&path)?;
    let mut files = Vec::new();
    match shard.filter(|s| !s.is_whole()) {
        None => {
            if !FileExt::try_lock_exclusive(&folder).map_err(|e| io_err(&path, e))? {
                return Err(busy(&path, &mut folder));
            }
            write_holder(&path, &mut folder, what)?;
            files.push(folder);
        }
        Some(s) => {
            if !FileExt::try_lock_shared(&folder).map_err(|e| io_err(&path, e))? {
                return Err(busy(&path, &mut folder));
            }
            let spath = dir.join(format!(".hsm-gpu-shard-{}-of-{}.lock", s.index, s.count));
            let mut own = open_lock(&spath)?;
            if !FileExt::try_lock_exclusive(&own).map_err(|e| io_err(&spath, e))? {
                return Err(busy(&spath, &mut own));
            }
            write_holder(&spath, &mut own, what)?;
            files.push(folder);
            files.push(own);
        }
    }
    Ok(FolderLock {
        dir: dir.to_path_buf(),
        _files: files,
    })
}

/// Check the run identity of a claimed folder against `fingerprint` (of the run about to
/// write there) and record it. A folder of another run is bad input unless `force`; a folder
/// without an identity (new, or from before identities) takes this one.
pub fn claim_identity(lock: &FolderLock, fingerprint: &str, force: bool) -> Result<(), SweepError> {
    let path = lock.dir.join(RUN_FILE);
    match std::fs::read_to_string(&path) {
        Ok(old) if old.trim() == fingerprint => return Ok(()),
        Ok(old) if !force => {
            return Err(input(format!(
                "{}: holds the outputs of another run (fingerprint {}, this run {fingerprint}: \
                 other base design, grid, --top, --chunk or engine); choose another --out, or \
                 give --force to write over it",
                lock.dir.display(),
                old.trim()
            )))
        }
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io_err(&path, e)),
    }
    hsm_model::io::write_atomic(&path, format!("{fingerprint}\n").as_bytes())
        .map_err(|e| io_err(&path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_claim_names_the_holder() {
        let dir = tempfile::tempdir().unwrap();
        let a = lock_folder(dir.path(), None, "test").unwrap();
        let e = lock_folder(dir.path(), None, "test").unwrap_err();
        assert!(matches!(e, SweepError::Locked { .. }), "{e}");
        assert!(
            e.to_string()
                .contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        drop(a);
        let s1 = Shard { index: 1, count: 2 };
        let s2 = Shard { index: 2, count: 2 };
        let a = lock_folder(dir.path(), Some(s1), "test").unwrap();
        let _b = lock_folder(dir.path(), Some(s2), "test").unwrap();
        assert!(lock_folder(dir.path(), Some(s1), "test").is_err());
        assert!(lock_folder(dir.path(), None, "test").is_err());
        claim_identity(&a, "abc", false).unwrap();
        claim_identity(&a, "abc", false).unwrap();
        let e = claim_identity(&a, "def", false).unwrap_err();
        assert!(matches!(e, SweepError::Input(_)), "{e}");
        claim_identity(&a, "def", true).unwrap();
        claim_identity(&a, "def", false).unwrap();
    }
}
