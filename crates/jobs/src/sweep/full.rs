//! The full-grid job: all six variables at N levels (N^6 designs) in chunks of bounded memory,
//! keeping the best designs and per-level marginal statistics; its result type, options, file
//! names and fingerprint.

use super::args::{check_full_levels, DEFAULT_CHUNK};
use super::checkpoint::{checkpoint_file, resume_point, write_checkpoint, Start};
use super::error::{input, io_err, SweepError};
use super::files::{write_file, write_json};
use super::fingerprint::{fingerprint, EngineTag};
use super::full_state::FullState;
use super::grid::{decode_index, full_design, full_levels, full_table};
use super::shard::Shard;
use super::tables::{marginals_csv, top_csv};
use hsm_engines::engine::Engine;
use hsm_model::constraints::ConstraintKind;
use hsm_model::design::{Design, DesignValues, Problem, Var};
use hsm_model::error::EngineError;
use hsm_model::exact_sum::ExactSum;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// One of the best designs of a full sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopDesign {
    /// Index in the N^6 grid (h most significant, alpha least).
    pub index: u64,
    /// Level of each variable (h, beta, psi, l, r_b, alpha).
    pub levels: [usize; 6],
    /// The design (file units).
    pub design: DesignValues,
    pub geaf: f64,
}

/// Statistics of one level of one variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelStats {
    pub level: usize,
    /// The variable's value at this level (file units).
    pub value: f64,
    /// Designs evaluated with the variable at this level.
    pub evaluated: u64,
    /// ... of which feasible.
    pub feasible: u64,
    /// Least GEAF over the feasible ones (null when none).
    pub min_geaf: Option<f64>,
    /// Mean GEAF over the feasible ones (null when none): the exact sum over `feasible`, and
    /// never below `min_geaf` ([`level_mean`]).
    pub mean_geaf: Option<f64>,
    /// The exact sum of their GEAF, `HEXpE` = HEX x 2^E (for merging shards bit-exactly). On
    /// the GPU it is the exact sum of the device's per-tile level sums (each rounded once, in
    /// the device's precision): the same for a given engine and chunk, whatever the sharding.
    pub sum_geaf_exact: String,
}

/// The marginal statistics of one variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VarMarginal {
    pub var: String,
    pub unit: String,
    pub levels: Vec<LevelStats>,
}

/// The output (and checkpoint) of a full sweep or of one shard of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FullResult {
    pub format: String,
    /// Hash of everything the result depends on except the shard.
    pub fingerprint: String,
    /// Levels per variable.
    pub grid: usize,
    /// Best designs kept.
    pub top_k: usize,
    /// Designs per chunk.
    pub chunk: u64,
    pub base: DesignValues,
    pub engine: EngineTag,
    pub shard: Shard,
    /// N^6.
    pub designs_total: u64,
    /// Chunks of the whole grid.
    pub chunks_total: u64,
    /// Chunks of this shard.
    pub shard_chunks: u64,
    /// Chunks of this shard done (the first ones, in order).
    pub chunks_done: u64,
    pub complete: bool,
    pub evaluated: u64,
    pub feasible: u64,
    /// Designs violating each constraint.
    pub violations: BTreeMap<String, u64>,
    /// The best feasible designs, least GEAF first (ties: lowest index).
    pub best: Vec<TopDesign>,
    pub marginals: Vec<VarMarginal>,
}

/// Parameters of a full sweep.
#[derive(Debug, Clone)]
pub struct FullOptions {
    /// Levels per variable.
    pub grid: usize,
    /// Best designs to keep.
    pub top: usize,
    /// Designs per chunk (one engine call each).
    pub chunk: u64,
    pub shard: Shard,
    /// Continue from a checkpoint (or a complete result) in the folder.
    pub resume: bool,
    /// Stop (with a checkpoint) after this many chunks of this run.
    pub max_chunks: Option<u64>,
    /// Write a checkpoint at least this often.
    pub checkpoint_every: Duration,
}

impl FullOptions {
    /// Defaults for `grid` levels: top 20, [`DEFAULT_CHUNK`], whole grid, checkpoint every 30 s.
    pub fn new(grid: usize) -> FullOptions {
        FullOptions {
            grid,
            top: 20,
            chunk: DEFAULT_CHUNK as u64,
            shard: Shard::WHOLE,
            resume: false,
            max_chunks: None,
            checkpoint_every: Duration::from_secs(30),
        }
    }
}

/// The result file of a full sweep (or shard) in its folder.
pub fn full_file(shard: Shard) -> String {
    if shard.is_whole() {
        "full.json".into()
    } else {
        format!("full-shard-{}-of-{}.json", shard.index, shard.count)
    }
}

/// The fingerprint of a full sweep (all shards share it).
pub fn full_fingerprint(
    base: &Problem,
    grid: usize,
    top: usize,
    chunk: u64,
    e: &EngineTag,
) -> String {
    fingerprint(&format!(
        "hsm-gpu sweep full v1\n{}\ngrid={grid}\ntop={top}\nchunk={chunk}\nengine={}/{}\n",
        base.to_toml(),
        e.name,
        e.precision
    ))
}

/// The fixed parts of a result: everything but the accumulated state.
#[derive(Debug, Clone)]
pub(super) struct FullHeader {
    pub(super) fingerprint: String,
    pub(super) grid: usize,
    pub(super) top_k: usize,
    pub(super) chunk: u64,
    /// The base design (its r_a and lambda_max are kept in every design).
    pub(super) base: Design,
    /// The level values of each variable.
    pub(super) levels: [Vec<f64>; 6],
    pub(super) engine: EngineTag,
    pub(super) designs_total: u64,
    pub(super) chunks_total: u64,
}

impl FullHeader {
    pub(super) fn result(&self, s: &FullState, shard: Shard, done: u64) -> FullResult {
        let lv = &self.levels;
        let s = &s.summary;
        let best = s
            .best()
            .into_iter()
            .map(|(geaf, index)| TopDesign {
                index,
                levels: decode_index(index, self.grid),
                design: DesignValues::from(&full_design(&self.base, lv, index)),
                geaf,
            })
            .collect();
        let marginals = Var::ALL
            .iter()
            .enumerate()
            .map(|(v, var)| VarMarginal {
                var: var.name().into(),
                unit: var.unit().into(),
                levels: s.levels[v]
                    .iter()
                    .enumerate()
                    .map(|(l, a)| LevelStats {
                        level: l,
                        value: lv[v][l],
                        evaluated: a.evaluated,
                        feasible: a.feasible,
                        min_geaf: (a.feasible > 0).then_some(a.min),
                        mean_geaf: (a.feasible > 0).then(|| level_mean(&a.sum, a.feasible, a.min)),
                        sum_geaf_exact: a.sum.to_hex(),
                    })
                    .collect(),
            })
            .collect();
        let shard_chunks = shard.chunks(self.chunks_total);
        FullResult {
            format: "hsm-gpu sweep full 1".into(),
            fingerprint: self.fingerprint.clone(),
            grid: self.grid,
            top_k: self.top_k,
            chunk: self.chunk,
            base: DesignValues::from(&self.base),
            engine: self.engine.clone(),
            shard,
            designs_total: self.designs_total,
            chunks_total: self.chunks_total,
            shard_chunks,
            chunks_done: done,
            complete: done == shard_chunks,
            evaluated: s.evaluated,
            feasible: s.feasible,
            violations: ConstraintKind::ALL
                .iter()
                .zip(&s.violations)
                .filter(|(_, &c)| c > 0)
                .map(|(k, &c)| (k.name().to_string(), c))
                .collect(),
            best,
            marginals,
        }
    }
}

/// The mean of a level: its sum over its `feasible` designs, raised to their least GEAF `min`
/// where the rounding of device partial sums puts it below (it never does for an exact sum of
/// the designs' values: that sum is at least `feasible` x `min`).
pub fn level_mean(sum: &ExactSum, feasible: u64, min: f64) -> f64 {
    (sum.to_f64() / feasible as f64).max(min)
}

/// Designs of this shard (for a progress bar).
pub fn full_shard_designs(opts: &FullOptions) -> Result<u64, SweepError> {
    let total = check_full_levels(opts.grid)?;
    let chunk = opts.chunk.max(1);
    let chunks = total.div_ceil(chunk);
    let mine = opts.shard.chunks(chunks);
    let mut designs = mine * chunk;
    // the last chunk of the grid may be short
    if mine > 0 && opts.shard.chunk(mine - 1) == chunks - 1 {
        designs -= chunks * chunk - total;
    }
    Ok(designs)
}

/// Write a complete result: its JSON and the two CSV tables beside it.
pub(super) fn write_full_outputs(dir: &Path, r: &FullResult) -> Result<(), SweepError> {
    let stem = full_file(r.shard).trim_end_matches(".json").to_string();
    write_file(&dir.join(format!("{stem}-top.csv")), top_csv(r).as_bytes())?;
    write_file(
        &dir.join(format!("{stem}-marginals.csv")),
        marginals_csv(r).as_bytes(),
    )?;
    write_json(&dir.join(full_file(r.shard)), r)
}

/// What [`run_full`] did.
#[derive(Debug, Clone)]
pub struct FullReport {
    pub result: FullResult,
    /// Designs evaluated by this run.
    pub designs: u64,
    pub poses: usize,
    /// Chunks found done (resume).
    pub resumed_chunks: u64,
}

/// Run a full sweep (or one shard of it) into `dir`. Outputs: `full.json` (or
/// `full-shard-I-of-N.json`) with `-top.csv` and `-marginals.csv` beside it; while running, a
/// checkpoint `*.checkpoint.json`, removed at the end.
pub fn run_full(
    engine: &dyn Engine,
    base: &Problem,
    dir: &Path,
    opts: &FullOptions,
    progress: &dyn Fn(u64),
) -> Result<FullReport, SweepError> {
    let designs_total = check_full_levels(opts.grid)?;
    if opts.chunk == 0 {
        return Err(input("--chunk must be at least 1"));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let tag = EngineTag::of(engine);
    let n = opts.grid;
    let header = FullHeader {
        fingerprint: full_fingerprint(base, n, opts.top, opts.chunk, &tag),
        grid: n,
        top_k: opts.top,
        chunk: opts.chunk,
        base: base.design,
        levels: full_levels(base, n),
        engine: tag,
        designs_total,
        chunks_total: designs_total.div_ceil(opts.chunk),
    };
    let shard = opts.shard;
    let out = dir.join(full_file(shard));
    let ckpt = dir.join(checkpoint_file(shard));
    let start = if opts.resume {
        resume_point(&out, &ckpt, &header.fingerprint, shard)?
    } else {
        Start::Fresh
    };
    let (mut state, mut done) = match start {
        Start::Complete(r) => {
            progress(full_shard_designs(opts)?);
            return Ok(FullReport {
                designs: 0,
                poses: base.region.pose_count(),
                resumed_chunks: r.chunks_done,
                result: r,
            });
        }
        Start::Checkpoint {
            state,
            done,
            evaluated,
        } => {
            progress(evaluated);
            (state, done)
        }
        Start::Fresh => (FullState::new(n, opts.top), 0),
    };
    let resumed = done;
    let lv = &header.levels;
    let shard_chunks = shard.chunks(header.chunks_total);
    let table = full_table(&base.design, lv);
    let mut last_ckpt = Instant::now();
    let mut this_run = 0u64;
    let mut evaluated = 0u64;
    while done < shard_chunks {
        if opts.max_chunks.is_some_and(|m| this_run >= m) {
            break;
        }
        let c = shard.chunk(done);
        let start = c * opts.chunk;
        let end = (start + opts.chunk).min(designs_total);
        let summary = engine.summarise_levels(base, &table, start..end, opts.top)?;
        if summary.evaluated != end - start {
            return Err(SweepError::Engine(EngineError::Device(format!(
                "the {} engine summarised {} of {} designs",
                engine.name(),
                summary.evaluated,
                end - start
            ))));
        }
        state.absorb(&summary);
        evaluated += end - start;
        progress(end - start);
        done += 1;
        this_run += 1;
        if done < shard_chunks && last_ckpt.elapsed() >= opts.checkpoint_every {
            write_checkpoint(&ckpt, &header.result(&state, shard, done))?;
            last_ckpt = Instant::now();
        }
    }
    let result = header.result(&state, shard, done);
    if result.complete {
        write_full_outputs(dir, &result)?;
        if ckpt.exists() {
            std::fs::remove_file(&ckpt).map_err(|e| io_err(&ckpt, e))?;
        }
    } else {
        write_checkpoint(&ckpt, &result)?;
    }
    Ok(FullReport {
        result,
        designs: evaluated,
        poses: base.region.pose_count(),
        resumed_chunks: resumed,
    })
}
