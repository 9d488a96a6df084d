//! Merging the shard results of a full sweep into the result of the whole grid, identical to
//! one unsharded run.

use super::error::{input, io_err, SweepError};
use super::files::read_json;
use super::full::{write_full_outputs, FullHeader, FullResult, TopDesign};
use super::full_state::FullState;
use super::result_check::check_result;
use super::shard::Shard;
use hsm_model::design::Design;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The shard result files among `inputs` (files, or folders searched for `full*.json`).
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| io_err(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
                    name.is_some_and(|n| {
                        (n == "full.json" || (n.starts_with("full-shard-") && n.ends_with(".json")))
                            && !n.ends_with(".checkpoint.json")
                    })
                })
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(input(format!(
                    "{}: no full-sweep results (full-shard-I-of-N.json) in this folder",
                    p.display()
                )));
            }
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(input(format!("{}: no such file or folder", p.display())));
        }
    }
    Ok(files)
}

/// Merge shard results into the result of the whole grid (identical to an unsharded run).
pub fn merge_results(parts: &[(String, FullResult)]) -> Result<FullResult, SweepError> {
    let Some((first_name, first)) = parts.first() else {
        return Err(input("merge needs at least one shard result"));
    };
    let count = first.shard.count;
    let mut seen: BTreeMap<u64, &str> = BTreeMap::new();
    let mut state: Option<FullState> = None;
    for (name, r) in parts {
        check_result(r).map_err(|e| input(format!("{name}: {e}")))?;
    }
    for (name, r) in parts {
        if r.format != first.format || r.fingerprint != first.fingerprint {
            return Err(input(format!(
                "{name}: fingerprint {} differs from {first_name}'s {} (different base design, \
                 grid, --top, --chunk or engine)",
                r.fingerprint, first.fingerprint
            )));
        }
        if r.shard.count != count {
            return Err(input(format!(
                "{name}: shard {} does not fit {first_name}'s shard {}",
                r.shard, first.shard
            )));
        }
        if !r.complete {
            return Err(input(format!(
                "{name}: shard {} is not complete ({} of {} chunks); finish it with --resume",
                r.shard, r.chunks_done, r.shard_chunks
            )));
        }
        if let Some(other) = seen.insert(r.shard.index, name) {
            return Err(input(format!(
                "{name}: shard {} is given twice (also {other})",
                r.shard
            )));
        }
        let s = FullState::from_result(r).map_err(|e| input(format!("{name}: {e}")))?;
        match &mut state {
            None => state = Some(s),
            Some(acc) => acc.merge(&s),
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| !seen.contains_key(i))
        .map(|i| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(input(format!(
            "merge: missing shard(s) {}",
            missing.join(", ")
        )));
    }
    let state = state.expect("at least one part");
    let b = &first.base;
    let levels: Vec<Vec<f64>> = first
        .marginals
        .iter()
        .map(|m| m.levels.iter().map(|l| l.value).collect())
        .collect();
    let header = FullHeader {
        fingerprint: first.fingerprint.clone(),
        grid: first.grid,
        top_k: first.top_k,
        chunk: first.chunk,
        base: Design::from_degrees(b.r_a, b.lambda_max, b.h, b.beta, b.psi, b.l, b.r_b, b.alpha),
        levels: std::array::from_fn(|v| levels[v].clone()),
        engine: first.engine.clone(),
        designs_total: first.designs_total,
        chunks_total: first.chunks_total,
    };
    let mut r = header.result(&state, Shard::WHOLE, first.chunks_total);
    // the designs as the shards computed them (from the base problem, exactly)
    let designs: BTreeMap<u64, &TopDesign> = parts
        .iter()
        .flat_map(|(_, p)| p.best.iter().map(|t| (t.index, t)))
        .collect();
    for t in &mut r.best {
        if let Some(src) = designs.get(&t.index) {
            t.design = src.design;
        }
    }
    r.base = first.base;
    Ok(r)
}

/// Merge the shard results found in `inputs` and write the whole grid's outputs into `out`.
pub fn merge_full(inputs: &[PathBuf], out: &Path) -> Result<FullResult, SweepError> {
    let files = shard_files(inputs)?;
    let mut parts = Vec::with_capacity(files.len());
    for f in &files {
        let r: FullResult = read_json(f)?;
        parts.push((f.display().to_string(), r));
    }
    let r = merge_results(&parts)?;
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    write_full_outputs(out, &r)?;
    Ok(r)
}
