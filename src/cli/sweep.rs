//! `hsm-gpu sweep` (design-space maps, or the full N^6 grid) and `hsm-gpu merge` (shards of a
//! full sweep).

use super::progress::Progress;
use super::{bad, engine_json, load_problem, print_json, EngineArgs};
use anyhow::{Context, Result};
use clap::Args;
use hsm_jobs::sweep::{
    self, EngineTag, FullOptions, FullResult, MapRenderer, MapsOptions, NoPlots, Shard, SweepError,
    DEFAULT_CHUNK,
};
use hsm_model::design::Var;
use hsm_plot::{ColourScale, PngMapsWith};
use std::path::PathBuf;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Levels per map axis: coarse (64), dense (256) or a number N >= 2 (N x N cells per map).
    /// One of --grid (maps) and --full (the N^6 grid) is required.
    #[arg(long, value_name = "coarse|dense|N", required_unless_present = "full")]
    pub grid: Option<String>,
    /// Base design file (TOML): the fixed variables, region, bounds and limits.
    #[arg(long, value_name = "BASE.toml")]
    pub design: PathBuf,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// The maps: variables whose every pair is mapped (h,beta: one map; h,beta,psi: three) or
    /// explicit pairs (h:beta,l:r_b). Default: all 15 pairs of h,beta,psi,l,r_b,alpha.
    #[arg(long, value_name = "LIST", conflicts_with = "full")]
    pub vars: Option<String>,
    /// Instead of maps: the full grid of N levels on each of the six variables (N^6 designs),
    /// streamed in chunks. One of --grid and --full is required.
    #[arg(long, value_name = "N", conflicts_with = "grid")]
    pub full: Option<usize>,
    /// With --full: how many of the best feasible designs to keep [default: 20].
    #[arg(long, value_name = "K")]
    pub top: Option<usize>,
    /// With --full: run only shard I of N (1 <= I <= N; chunk c goes to shard c mod N + 1);
    /// combine the shards' outputs with `hsm-gpu merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Continue an interrupted sweep in DIR: maps already complete there with the same
    /// parameters are kept; --full continues from its checkpoint.
    #[arg(long)]
    pub resume: bool,
    /// Designs per engine call (and, with --full, per chunk: shards and checkpoints count
    /// chunks, so shards to be merged must use the same value).
    #[arg(long, value_name = "DESIGNS", default_value_t = DEFAULT_CHUNK)]
    pub chunk: usize,
    /// With --full: write a checkpoint at least this often, in seconds [default: 30].
    #[arg(long, value_name = "SECONDS")]
    pub checkpoint_every: Option<u64>,
    /// With --full: stop after this many chunks (with a checkpoint; --resume continues).
    #[arg(long, value_name = "CHUNKS")]
    pub max_chunks: Option<u64>,
    /// Write into a folder that holds the outputs of another run (other base design, grid,
    /// --top, --chunk or engine); without it such a folder is refused.
    #[arg(long)]
    pub force: bool,
    /// Maps: the colour range of the images: shared (one range over every map, so colours
    /// compare across maps) or per-map (each map and overview panel on its own range). Each
    /// image prints the GEAF ratio its range spans.
    #[arg(long, value_enum, default_value = "shared", conflicts_with = "full")]
    pub colour_scale: ColourScaleArg,
    /// Maps: skip the PNG images (CSV and JSON only).
    #[arg(long, conflicts_with = "full")]
    pub no_plots: bool,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// `--colour-scale`.
#[derive(Clone, Copy, clap::ValueEnum, Debug, PartialEq, Eq)]
pub enum ColourScaleArg {
    Shared,
    PerMap,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Shard results of one `sweep --full --shard I/N` run each: files full-shard-I-of-N.json,
    /// or folders holding them.
    #[arg(required = true, value_name = "SHARD")]
    pub inputs: Vec<PathBuf>,
    /// Output folder: full.json, full-top.csv and full-marginals.csv, as one unsharded run.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// One JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

fn sweep_err(e: SweepError) -> anyhow::Error {
    match e {
        SweepError::Input(_) => bad(e),
        e => anyhow::anyhow!(e),
    }
}

/// Claim the output folder for this run: its lock (a second run there fails, exit 1), its run
/// identity (a folder of another run is refused unless --force, exit 2), and the removal of
/// temporary files an interrupted run left (only this shard's, for a shard).
fn claim_out(
    dir: &std::path::Path,
    shard: Option<Shard>,
    fingerprint: &str,
    force: bool,
) -> Result<sweep::FolderLock> {
    let lock = sweep::lock_folder(dir, shard, "hsm-gpu sweep").map_err(sweep_err)?;
    sweep::claim_identity(&lock, fingerprint, force).map_err(sweep_err)?;
    let prefix = match shard.filter(|s| !s.is_whole()) {
        Some(s) => sweep::full_file(s).trim_end_matches(".json").to_string(),
        None => String::new(),
    };
    let stale = hsm_model::io::remove_stale_temporaries(dir, &prefix)
        .with_context(|| format!("cleaning {}", dir.display()))?;
    if !stale.is_empty() {
        eprintln!(
            "note: removed {} temporary file(s) an interrupted run left in {}",
            stale.len(),
            dir.display()
        );
    }
    Ok(lock)
}

fn rate(eaf: f64, secs: f64) -> serde_json::Value {
    if secs > 0.0 {
        serde_json::json!(eaf / secs)
    } else {
        serde_json::Value::Null
    }
}

pub fn run_sweep(a: &SweepArgs) -> Result<()> {
    if a.chunk == 0 {
        return Err(bad("--chunk must be at least 1"));
    }
    if a.full.is_none() {
        let only_full = [
            ("--top", a.top.is_some()),
            ("--shard", a.shard.is_some()),
            ("--checkpoint-every", a.checkpoint_every.is_some()),
            ("--max-chunks", a.max_chunks.is_some()),
        ];
        if let Some((name, _)) = only_full.iter().find(|(_, given)| *given) {
            return Err(bad(format!(
                "{name} applies to the full grid only: give --full N (or drop {name})"
            )));
        }
    }
    match a.full {
        Some(n) => run_full(a, n),
        None => run_maps(a),
    }
}

fn run_maps(a: &SweepArgs) -> Result<()> {
    let grid = sweep::parse_grid(a.grid.as_deref().unwrap_or("coarse")).map_err(sweep_err)?;
    let pairs = match &a.vars {
        Some(s) => sweep::parse_vars(s).map_err(sweep_err)?,
        None => sweep::all_pairs(&Var::ALL),
    };
    let base = load_problem(&a.design)?;
    let sel = a.engine.select()?;
    let fp = sweep::maps_folder_fingerprint(&base, grid, &EngineTag::of(sel.engine.as_ref()));
    let _lock = claim_out(&a.out, None, &fp, a.force)?;
    let opts = MapsOptions {
        grid,
        pairs,
        chunk: a.chunk,
        resume: a.resume,
    };
    let png = PngMapsWith(match a.colour_scale {
        ColourScaleArg::Shared => ColourScale::Shared,
        ColourScaleArg::PerMap => ColourScale::PerMap,
    });
    let renderer: &dyn MapRenderer = if a.no_plots { &NoPlots } else { &png };
    let pb = Progress::bar(sweep::maps_cells(&opts), "designs");
    let t0 = Instant::now();
    let report = sweep::run_maps(sel.engine.as_ref(), &base, &a.out, &opts, renderer, &|k| {
        pb.inc(k)
    })
    .map_err(sweep_err)?;
    pb.finish();
    let secs = t0.elapsed().as_secs_f64();
    let eaf = (report.designs * report.poses as u64) as f64;
    if a.json {
        print_json(&serde_json::json!({
            "mode": "maps",
            "out": a.out,
            "grid": grid,
            "maps": report.summary.maps.len(),
            "computed": report.computed,
            "skipped": report.skipped,
            "designs": report.designs,
            "eaf": eaf,
            "seconds": secs,
            "eaf_per_second": rate(eaf, secs),
            "summary": report.summary,
            "engine": engine_json(&sel),
        }))
    } else {
        outln!(
            "{:<12} {:>10} {:>26} {:>14}",
            "map",
            "feasible",
            "best cell",
            "best GEAF"
        );
        for m in &report.summary.maps {
            let (cell, g) = match &m.best {
                Some(b) => (
                    format!("{} {:.4}, {} {:.4}", m.x, b.x, m.y, b.y),
                    format!("{:.6e}", b.geaf),
                ),
                None => ("-".into(), "-".into()),
            };
            outln!(
                "{:<12} {:>9.1}% {:>26} {:>14}",
                format!("{}-{}", m.x, m.y),
                100.0 * m.share_feasible,
                cell,
                g
            );
        }
        eprintln!(
            "{} maps of {grid} x {grid} ({} computed, {} kept from an earlier run) in {}; \
             {:.3e} EAF in {secs:.2} s ({:.3e} EAF/s)",
            report.summary.maps.len(),
            report.computed,
            report.skipped,
            a.out.display(),
            eaf,
            if secs > 0.0 { eaf / secs } else { 0.0 }
        );
        Ok(())
    }
}

fn full_json(r: &FullResult) -> serde_json::Value {
    serde_json::json!({
        "grid": r.grid,
        "shard": r.shard,
        "designs_total": r.designs_total,
        "chunks_done": r.chunks_done,
        "shard_chunks": r.shard_chunks,
        "complete": r.complete,
        "evaluated": r.evaluated,
        "feasible": r.feasible,
        "best": r.best.first(),
    })
}

fn print_full(r: &FullResult) -> anyhow::Result<()> {
    outln!(
        "grid {}^6 = {} designs; shard {}: {} of {} chunks done{}",
        r.grid,
        r.designs_total,
        r.shard,
        r.chunks_done,
        r.shard_chunks,
        if r.complete {
            ""
        } else {
            " (incomplete: --resume continues)"
        }
    );
    outln!(
        "evaluated {}, feasible {} ({:.2}%)",
        r.evaluated,
        r.feasible,
        if r.evaluated > 0 {
            100.0 * r.feasible as f64 / r.evaluated as f64
        } else {
            0.0
        }
    );
    for (k, t) in r.best.iter().take(5).enumerate() {
        let d = &t.design;
        outln!(
            "  #{:<2} GEAF {:.6e}  h {:.2} mm, beta {:.2} deg, psi {:.2} deg, l {:.2} mm, r_b {:.2} mm, alpha {:.2} deg",
            k + 1,
            t.geaf,
            d.h,
            d.beta,
            d.psi,
            d.l,
            d.r_b,
            d.alpha
        );
    }
    Ok(())
}

fn run_full(a: &SweepArgs, n: usize) -> Result<()> {
    sweep::check_full_levels(n).map_err(sweep_err)?;
    let shard = match &a.shard {
        Some(s) => Shard::parse(s).map_err(sweep_err)?,
        None => Shard::WHOLE,
    };
    let base = load_problem(&a.design)?;
    let sel = a.engine.select()?;
    let top = a.top.unwrap_or(20);
    let fp = sweep::full_fingerprint(
        &base,
        n,
        top,
        a.chunk as u64,
        &EngineTag::of(sel.engine.as_ref()),
    );
    let _lock = claim_out(&a.out, Some(shard), &fp, a.force)?;
    let opts = FullOptions {
        grid: n,
        top,
        chunk: a.chunk as u64,
        shard,
        resume: a.resume,
        max_chunks: a.max_chunks,
        checkpoint_every: Duration::from_secs(a.checkpoint_every.unwrap_or(30)),
    };
    let pb = Progress::bar(
        sweep::full_shard_designs(&opts).map_err(sweep_err)?,
        "designs",
    );
    let t0 = Instant::now();
    let report = sweep::run_full(sel.engine.as_ref(), &base, &a.out, &opts, &|k| pb.inc(k))
        .map_err(sweep_err)?;
    pb.finish();
    let secs = t0.elapsed().as_secs_f64();
    let eaf = (report.designs * report.poses as u64) as f64;
    let r = &report.result;
    let file = if r.complete {
        sweep::full_file(shard)
    } else {
        sweep::checkpoint_file(shard)
    };
    if a.json {
        let mut v = full_json(r);
        v["mode"] = serde_json::json!("full");
        v["out"] = serde_json::json!(a.out.join(&file));
        v["designs"] = serde_json::json!(report.designs);
        v["resumed_chunks"] = serde_json::json!(report.resumed_chunks);
        v["eaf"] = serde_json::json!(eaf);
        v["seconds"] = serde_json::json!(secs);
        v["eaf_per_second"] = rate(eaf, secs);
        v["engine"] = engine_json(&sel);
        print_json(&v)
    } else {
        print_full(r)?;
        eprintln!(
            "written {}; {} designs evaluated in {secs:.2} s ({:.3e} EAF/s)",
            a.out.join(&file).display(),
            report.designs,
            if secs > 0.0 { eaf / secs } else { 0.0 }
        );
        Ok(())
    }
}

pub fn run_merge(a: &MergeArgs) -> Result<()> {
    let _lock = sweep::lock_folder(&a.out, None, "hsm-gpu merge").map_err(sweep_err)?;
    let r = sweep::merge_full(&a.inputs, &a.out).map_err(sweep_err)?;
    if a.json {
        let mut v = full_json(&r);
        v["out"] = serde_json::json!(a.out.join(sweep::full_file(Shard::WHOLE)));
        print_json(&v)
    } else {
        print_full(&r)?;
        eprintln!(
            "merged into {}",
            a.out.join(sweep::full_file(Shard::WHOLE)).display()
        );
        Ok(())
    }
}
