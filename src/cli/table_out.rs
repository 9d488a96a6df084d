//! Streaming the output table of `eaf --poses` and `geaf --designs`: the input table is read,
//! evaluated and written in chunks of [`CHUNK`] rows, so memory does not grow with the table.
//! The file is written through a temporary file renamed into place at the end
//! ([`hsm_model::io::AtomicFile`]: removed on an error or an interrupt), or to stdout for `-`.

use super::bad;
use anyhow::{Context, Result};
use hsm_model::io::AtomicFile;
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Rows read, evaluated and written at a time.
pub const CHUNK: usize = 1 << 16;

/// Rows formatted by one worker at a time.
const BLOCK: usize = 2048;

/// `--out -` prints the table on stdout, so `--json` (one JSON object on stdout) cannot go with
/// it: stdout holds one format. Checked before any work.
pub fn check_stdout_format(out: &Path, json: bool) -> Result<()> {
    if json && out == Path::new("-") {
        return Err(bad(
            "--out - prints the table on stdout, and --json prints a JSON object there: give \
             one (write the table to a file with --out FILE.csv to have both)",
        ));
    }
    Ok(())
}

enum Sink {
    File(AtomicFile),
    Stdout(std::io::BufWriter<std::io::Stdout>),
}

/// The output table being written.
pub struct TableOut {
    path: PathBuf,
    sink: Sink,
}

impl TableOut {
    /// Start the table at `path` (`-` for stdout) with its header row.
    pub fn create(path: &Path, header: &[String]) -> Result<TableOut> {
        let sink = if path == Path::new("-") {
            Sink::Stdout(std::io::BufWriter::with_capacity(
                1 << 20,
                std::io::stdout(),
            ))
        } else {
            Sink::File(
                AtomicFile::create(path).with_context(|| format!("writing {}", path.display()))?,
            )
        };
        let mut t = TableOut {
            path: path.to_path_buf(),
            sink,
        };
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(header)?;
        let bytes = w.into_inner().map_err(|e| e.into_error())?;
        t.write(&bytes)?;
        Ok(t)
    }

    fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let r = match &mut self.sink {
            Sink::File(f) => f.write_all(bytes),
            Sink::Stdout(s) => s.write_all(bytes),
        };
        r.with_context(|| format!("writing {}", self.path.display()))
    }

    /// Append rows: each input record followed by the fields `extra` gives for its index in
    /// `records`. Formatted in parallel, written in order.
    pub fn rows<F>(&mut self, records: &[csv::StringRecord], extra: F) -> Result<()>
    where
        F: Fn(usize) -> Vec<String> + Sync,
    {
        let blocks: Vec<Vec<u8>> = records
            .par_chunks(BLOCK)
            .enumerate()
            .map(|(b, recs)| -> Result<Vec<u8>> {
                let mut w = csv::Writer::from_writer(Vec::with_capacity(recs.len() * 128));
                for (k, rec) in recs.iter().enumerate() {
                    let more = extra(b * BLOCK + k);
                    w.write_record(rec.iter().chain(more.iter().map(String::as_str)))?;
                }
                Ok(w.into_inner().map_err(|e| e.into_error())?)
            })
            .collect::<Result<_>>()?;
        for b in &blocks {
            self.write(b)?;
        }
        Ok(())
    }

    /// Finish the table: rename the file into place, or flush stdout.
    pub fn finish(self) -> Result<()> {
        let path = self.path;
        match self.sink {
            Sink::File(f) => f.commit(),
            Sink::Stdout(mut s) => s.flush(),
        }
        .with_context(|| format!("writing {}", path.display()))
    }
}
