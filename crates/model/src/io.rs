//! File output that never leaves a half-written file: write a temporary file beside the
//! target (`.NAME.tmpPID`), then rename it into place. Every live temporary file is registered,
//! so that an interrupted process removes them ([`remove_temporaries`], called by the command
//! line's signal handler), and a resumed run can remove those a killed one left behind
//! ([`remove_stale_temporaries`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The temporary files this process has open, and whether it was interrupted (then no new one
/// is created). Files are created while the lock is held, so none appears after
/// [`remove_temporaries`].
struct Registry {
    interrupted: bool,
    live: Vec<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    interrupted: false,
    live: Vec::new(),
});

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Remove every temporary file this process has open and refuse new ones (for a signal
/// handler, just before the process exits). Returns how many were removed.
pub fn remove_temporaries() -> usize {
    let mut r = registry();
    r.interrupted = true;
    let mut removed = 0;
    for p in r.live.drain(..) {
        removed += std::fs::remove_file(&p).is_ok() as usize;
    }
    removed
}

/// Whether `name` is a temporary file name of [`AtomicFile`]: `.NAME.tmpPID`.
pub fn is_temporary_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.') else {
        return false;
    };
    match rest.rfind(".tmp") {
        Some(k) => {
            let pid = &rest[k + 4..];
            k > 0 && !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit())
        }
        None => false,
    }
}

/// Remove the temporary files in `dir` whose name starts with `.PREFIX` (every temporary file
/// for an empty prefix), left by an interrupted or killed run. The caller must hold the
/// folder (no live run may be writing there). Returns the files removed.
pub fn remove_stale_temporaries(dir: &Path, prefix: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(removed),
        Err(e) => return Err(e),
    };
    for entry in entries {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if is_temporary_name(&name) && name[1..].starts_with(prefix) && entry.file_type()?.is_file()
        {
            std::fs::remove_file(entry.path())?;
            removed.push(entry.path());
        }
    }
    Ok(removed)
}

/// A file written through a registered temporary file and renamed into place by
/// [`AtomicFile::commit`]; dropped without a commit, the temporary file is removed.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `path`.
    pub fn create(path: &Path) -> std::io::Result<AtomicFile> {
        let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
        let dir = dir.unwrap_or_else(|| Path::new("."));
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
        let file = {
            let mut r = registry();
            if r.interrupted {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::Interrupted,
                    "interrupted",
                ));
            }
            let f = File::create(&tmp)?;
            r.live.push(tmp.clone());
            f
        };
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// Flush, sync and rename the file into place.
    pub fn commit(mut self) -> std::io::Result<()> {
        let w = self.file.take().expect("not yet committed");
        let written = w
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all());
        if let Err(e) = written {
            let _ = std::fs::remove_file(&self.tmp);
            self.unregister();
            return Err(e);
        }
        let renamed = std::fs::rename(&self.tmp, &self.path);
        if renamed.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        self.unregister();
        renamed
    }

    fn unregister(&self) {
        let mut r = registry();
        if let Some(k) = r.live.iter().position(|p| *p == self.tmp) {
            r.live.swap_remove(k);
        }
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.as_mut().expect("not yet committed").write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.file
            .as_mut()
            .expect("not yet committed")
            .write_all(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.as_mut().expect("not yet committed").flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
            self.unregister();
        }
    }
}

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes)?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names() {
        assert!(is_temporary_name(".beta-r_b.csv.tmp1234"));
        assert!(is_temporary_name(".e.csv.tmp7"));
        assert!(!is_temporary_name("e.csv.tmp7"));
        assert!(!is_temporary_name(".e.csv.tmp"));
        assert!(!is_temporary_name(".e.csv.tmpx1"));
        assert!(!is_temporary_name(".tmp12"));
        assert!(!is_temporary_name(".hsm-gpu.lock"));
    }

    #[test]
    fn dropped_file_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("a.csv");
        {
            let mut f = AtomicFile::create(&target).unwrap();
            f.write_all(b"half").unwrap();
        }
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
        write_atomic(&target, b"whole").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"whole");
        std::fs::write(dir.path().join(".a.csv.tmp99"), b"stale").unwrap();
        std::fs::write(dir.path().join(".b.csv.tmp98"), b"stale").unwrap();
        let gone = remove_stale_temporaries(dir.path(), "a.csv").unwrap();
        assert_eq!(gone.len(), 1);
        let gone = remove_stale_temporaries(dir.path(), "").unwrap();
        assert_eq!(gone.len(), 1);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
