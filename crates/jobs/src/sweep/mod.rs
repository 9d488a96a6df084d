//! Design-space sweeps.
//!
//! * **Maps**: for a pair of the six free variables, an N x N grid across their bounds with the
//!   other variables at the base design; GEAF, feasibility and the violated constraints of every
//!   cell ([`compute_map`], [`run_maps`]), written as CSV and, through a [`MapRenderer`], PNG per
//!   map with a `summary.json` and an overview image.
//! * **Full grid**: all six variables at N levels each (N^6 designs), evaluated in chunks with
//!   bounded memory, keeping the best K feasible designs and per-variable, per-level marginal
//!   statistics ([`run_full`]). The chunks can be split into shards ([`Shard`]) that run as
//!   independent jobs; [`merge_full`] combines their outputs into the same result as one run.
//!   Sums are kept exactly ([`ExactSum`]), so the merged JSON is bit-identical to that of an
//!   unsharded (or interrupted and resumed) run.
//!
//! Every output file is written atomically ([`hsm_model::io::write_atomic`]). Maps already complete
//! in the output folder with a matching parameter fingerprint are skipped on `resume`; the full
//! grid writes a checkpoint (chunks done and the accumulated state) every so often.
//!
//! The parts, one file each:
//! * [`args`]: parsing and checking of the command-line parameters (grid, variables);
//! * [`shard`]: which chunks of the full grid a shard runs;
//! * [`grid`]: the levels of an axis, and the designs of the full grid by index;
//! * [`fingerprint`]: the hashes that tie outputs to their parameters;
//! * [`cell`]: one design's result, compactly; [`map`]: one map; [`maps`]: the map sweep job;
//! * [`render`]: the trait through which the map sweep draws its images (implemented by
//!   `crate::plot`, so that this job does not depend on the rendering layer);
//! * [`tables`]: the CSV tables (map cells, best designs, marginals);
//! * [`exact_sum`] (re-exported from the crate root): the order-independent exact sum;
//!   `full_state`: the full grid's
//!   accumulated state; [`full`]: the full-grid job; [`checkpoint`]: its checkpoint and resume;
//! * [`merge`]: combining shard results; [`result_check`]: the invariants of a full result or
//!   checkpoint, checked whenever one is read;
//! * [`lock`]: the exclusive lock on an output folder and its run identity;
//! * [`error`], `files`: the error type and the JSON/atomic file helpers.

pub mod args;
pub mod cell;
pub mod checkpoint;
pub mod error;
pub use hsm_model::exact_sum;
mod files;
pub mod fingerprint;
pub mod full;
mod full_state;
pub mod grid;
pub mod lock;
pub mod map;
pub mod maps;
pub mod merge;
pub mod render;
pub mod result_check;
pub mod shard;
pub mod tables;

pub use args::{
    all_pairs, check_full_levels, check_map_levels, parse_grid, parse_var, parse_vars, COARSE,
    DEFAULT_CHUNK, DENSE, MAX_MAP_LEVELS,
};
pub use cell::Cell;
pub use checkpoint::checkpoint_file;
pub use error::SweepError;
pub use exact_sum::ExactSum;
pub use fingerprint::{fnv1a64, maps_folder_fingerprint, EngineTag};
pub use full::{
    full_file, full_fingerprint, full_shard_designs, run_full, FullOptions, FullReport, FullResult,
    LevelStats, TopDesign, VarMarginal,
};
pub use grid::{decode_index, full_design, full_levels, levels};
pub use hsm_model::design::DesignValues;
pub use lock::{claim_identity, lock_folder, FolderLock};
pub use map::{compute_map, map_fingerprint, map_stem, BestCell, MapResult, MapSummary};
pub use maps::{
    maps_cells, run_maps, MapsOptions, MapsReport, MapsSummary, OVERVIEW_FILE, SUMMARY_FILE,
};
pub use merge::{merge_full, merge_results, shard_files};
pub use render::{MapRenderer, NoPlots, RenderError};
pub use shard::Shard;
pub use tables::{marginals_csv, top_csv};
