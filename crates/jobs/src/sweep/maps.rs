//! The map sweep job: every map of a set of variable pairs, written as CSV, JSON and (through a
//! [`MapRenderer`]) PNG into a folder, with `summary.json` and an overview image; maps already
//! complete with a matching fingerprint are kept on resume.

use super::args::check_map_levels;
use super::error::{input, io_err, SweepError};
use super::files::{read_json, write_file, write_json};
use super::fingerprint::EngineTag;
use super::map::{compute_map, map_fingerprint, map_stem, MapResult, MapSummary};
use super::render::MapRenderer;
use hsm_engines::engine::Engine;
use hsm_model::design::{DesignValues, Problem, Var};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Options of [`run_maps`].
#[derive(Debug, Clone)]
pub struct MapsOptions {
    /// Levels per axis.
    pub grid: usize,
    /// The maps (x, y).
    pub pairs: Vec<(Var, Var)>,
    /// Designs per engine call.
    pub chunk: usize,
    /// Skip maps already complete in the folder with a matching fingerprint.
    pub resume: bool,
}

/// `summary.json` of a map sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapsSummary {
    pub format: String,
    pub grid: usize,
    pub base: DesignValues,
    pub engine: EngineTag,
    /// The overview image, when plots were drawn.
    pub overview: Option<String>,
    pub maps: Vec<MapSummary>,
}

/// What [`run_maps`] did.
#[derive(Debug, Clone)]
pub struct MapsReport {
    pub summary: MapsSummary,
    /// Maps computed by this run.
    pub computed: usize,
    /// Maps found complete (resume) and skipped.
    pub skipped: usize,
    /// Designs evaluated by this run.
    pub designs: u64,
    /// Region poses per design.
    pub poses: usize,
}

/// Name of the summary file.
pub const SUMMARY_FILE: &str = "summary.json";
/// Name of the overview image.
pub const OVERVIEW_FILE: &str = "overview.png";

/// Total cells of a map sweep (for a progress bar).
pub fn maps_cells(opts: &MapsOptions) -> u64 {
    (opts.grid * opts.grid * opts.pairs.len()) as u64
}

fn load_complete_map(
    dir: &Path,
    x: Var,
    y: Var,
    fp: &str,
    plots: bool,
) -> Option<(MapResult, MapSummary)> {
    let stem = map_stem(x, y);
    let meta: MapSummary = read_json(&dir.join(format!("{stem}.json"))).ok()?;
    if meta.fingerprint != fp || (plots && meta.png.is_none()) {
        return None;
    }
    if plots && !dir.join(format!("{stem}.png")).is_file() {
        return None;
    }
    let csv = dir.join(&meta.csv);
    let text = std::fs::read_to_string(&csv).ok()?;
    let map = MapResult::from_csv(&text, &csv.display().to_string()).ok()?;
    (map.x == x && map.y == y && map.n() == meta.grid).then_some((map, meta))
}

/// Run a map sweep into `dir`: per map `<x>-<y>.csv`, `<x>-<y>.png` and `<x>-<y>.json` (its
/// summary, written last: the completion mark), then `summary.json` and `overview.png`. The
/// images are drawn by `renderer`; with one that does not draw ([`super::NoPlots`]), CSV and
/// JSON only.
pub fn run_maps(
    engine: &dyn Engine,
    base: &Problem,
    dir: &Path,
    opts: &MapsOptions,
    renderer: &dyn MapRenderer,
    progress: &dyn Fn(u64),
) -> Result<MapsReport, SweepError> {
    let plots = renderer.draws();
    check_map_levels(opts.grid)?;
    if opts.pairs.is_empty() {
        return Err(input("no maps to draw"));
    }
    std::fs::create_dir_all(dir).map_err(|e| io_err(dir, e))?;
    let tag = EngineTag::of(engine);
    let n = opts.grid;
    let mut maps = Vec::with_capacity(opts.pairs.len());
    let mut summaries = Vec::with_capacity(opts.pairs.len());
    let (mut computed, mut skipped) = (0, 0);
    for &(x, y) in &opts.pairs {
        let fp = map_fingerprint(base, n, x, y, &tag);
        if opts.resume {
            if let Some((map, meta)) = load_complete_map(dir, x, y, &fp, plots) {
                progress((n * n) as u64);
                maps.push(map);
                summaries.push(meta);
                skipped += 1;
                continue;
            }
        }
        let map = compute_map(engine, base, x, y, n, opts.chunk, progress)?;
        let stem = map_stem(x, y);
        write_file(&dir.join(format!("{stem}.csv")), map.to_csv().as_bytes())?;
        if plots {
            renderer.map_png(&dir.join(format!("{stem}.png")), &map, base)?;
        }
        let meta = map.summary(base, fp, plots);
        write_json(&dir.join(format!("{stem}.json")), &meta)?;
        maps.push(map);
        summaries.push(meta);
        computed += 1;
    }
    if plots {
        renderer.overview_png(&dir.join(OVERVIEW_FILE), &maps, base)?;
    }
    let summary = MapsSummary {
        format: "hsm-gpu sweep maps 1".into(),
        grid: n,
        base: DesignValues::from(&base.design),
        engine: tag,
        overview: plots.then(|| OVERVIEW_FILE.to_string()),
        maps: summaries,
    };
    write_json(&dir.join(SUMMARY_FILE), &summary)?;
    Ok(MapsReport {
        summary,
        computed,
        skipped,
        designs: (computed * n * n) as u64,
        poses: base.region.pose_count(),
    })
}
