//! Driver of `full_reduce` (`shaders/reduce.wgsl`): a chunk of a full sweep's grid generated,
//! measured and reduced on the device, so that the host reads back per-tile aggregates, not
//! per-design records ([`crate::engine::Engine::summarise_levels`]).
//!
//! Per sub-chunk one submission runs `design_gen`, `geaf_census` and `full_reduce`; the host
//! reads back, per tile of [`RED_WG`] designs, the designs it must assess itself (a mask), the
//! counts per violated constraint, per level entry (evaluated, feasible, least EAF sum and its
//! compensated sum) and the tile's best designs. Submissions are double-buffered as the
//! census's are.
//!
//! What equals the per-design path ([`super::generate::assess`]) bit for bit: every count, the
//! per-level minima and the best designs (the GEAF of each is its EAF sum divided by the pose
//! count in f64 on the host, as `GeafResult::finish` does; the division is monotone, so the
//! least sum gives the least GEAF). The host's designs are assessed by that path on a list of
//! them, whose generated designs are the grid's bit for bit. What differs: a level's sum of
//! GEAF is the exact sum of the tiles' compensated sums, each rounded once in the device's
//! precision and divided by the pose count, not of the designs' GEAF values.

use super::super::buffers::{bytes_of_n, PendingRead};
use super::super::context::GpuContext;
use super::super::layout::{
    GenParams, ReduceParams, MAX_WORKGROUPS_PER_DIM, RED_EMPTY, RED_FEASIBLE, RED_LEVELS, RED_MASK,
    RED_MASK_WORDS, RED_VIOLATIONS, RED_WG, UNDECIDED_MIN_CAPACITY,
};
use super::super::pipelines::Pipelines;
use super::geaf::{encode_census, relative_region, single_poses, CensusDesigns};
use super::generate::{assess, Generated, HostBuilt};
use super::Variant;
use crate::engine::{Indexing, LevelSummary, LevelTable};
use hsm_model::design::Problem;
use hsm_model::error::EngineError;
use std::mem::size_of;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Tiles reduced, and designs of them left to the host, so far in this process (tests read
/// them to see that the device path ran).
static TILES: AtomicUsize = AtomicUsize::new(0);
static HOST_DESIGNS: AtomicUsize = AtomicUsize::new(0);

/// (tiles reduced on the device, designs of them assessed on the host) so far.
pub(in crate::gpu) fn counts() -> (usize, usize) {
    (
        TILES.load(Ordering::Relaxed),
        HOST_DESIGNS.load(Ordering::Relaxed),
    )
}

/// Staging roles of the two read-backs in flight.
const STAGING: [&str; 2] = ["reduce staging a", "reduce staging b"];

/// The summary of designs `range` of grid `table` reduced on the device, with the best `top_k`
/// designs; None where the reduction does not apply (a list table, or a region the census must
/// split over pose chunks): the caller then folds assessments.
pub(in crate::gpu) fn summarise<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    p: &Problem,
    table: &LevelTable,
    range: Range<u64>,
    top_k: usize,
    host_built: &HostBuilt,
) -> Result<Option<LevelSummary>, EngineError> {
    if !matches!(table.indexing, Indexing::Grid(_)) {
        return Ok(None);
    }
    let rel = relative_region(&p.region);
    let lim = ctx.limits.binding;
    let psize = size_of::<V::Pose>() as u64;
    if rel.is_empty() || (lim / psize) < rel.len() as u64 {
        return Ok(None);
    }
    let mut src = Generated::<V>::new(ctx, pipes, p, table, &range, false)?;
    // The region's poses (the sums count the mirror half's with their weights); the device
    // walks the half's.
    let n_poses = p.region.pose_count();
    let n_half = rel.len();
    let counts: [usize; 6] = std::array::from_fn(|v| table.levels[v].len().max(1));
    let n_stats: usize = counts.iter().sum();
    let top = top_k.min(RED_WG as usize);
    let stride_c = RED_LEVELS as usize + 2 * n_stats + top;
    let stride_s = 3 * n_stats + top;
    let tile_c = bytes_of_n::<u32>(stride_c);
    let tile_s = bytes_of_n::<V::Real>(stride_s);
    let tiles_max = (lim / tile_c).min(lim / tile_s);
    if tiles_max == 0 {
        return Ok(None);
    }
    let dsize = size_of::<V::Design>() as u64;
    let csize = size_of::<V::Census>() as u64;
    // Whole tiles per sub-chunk (the last may be short).
    let nd = ((lim / dsize).min(lim / csize) as usize)
        .min(src.max_chunk())
        .min(tiles_max as usize * RED_WG as usize)
        .min(MAX_WORKGROUPS_PER_DIM as usize * MAX_WORKGROUPS_PER_DIM as usize)
        / RED_WG as usize
        * RED_WG as usize;
    if nd == 0 {
        return Ok(None);
    }
    let gp: Vec<V::Pose> = rel.iter().map(|(p, _)| V::pose(p)).collect();
    let n = src.len();
    let mut summary = LevelSummary::new(table, top_k);
    let mut host: Vec<u64> = Vec::new();
    let params = ReduceParams {
        n_poses: n_poses as u32,
        top: top as u32,
        n_stats: n_stats as u32,
        pad0: 0,
    };
    let poses = n_poses as f64;
    let first = range.start;
    let mut absorb = |d0: usize, ndc: usize, bytes: &[Vec<u8>]| {
        let c: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[0]);
        let s: Vec<V::Real> = bytemuck::pod_collect_to_vec(&bytes[1]);
        TILES.fetch_add(ndc.div_ceil(RED_WG as usize), Ordering::Relaxed);
        for t in 0..ndc.div_ceil(RED_WG as usize) {
            let c = &c[t * stride_c..(t + 1) * stride_c];
            let s = &s[t * stride_s..(t + 1) * stride_s];
            let k0 = first + (d0 + t * RED_WG as usize) as u64;
            let in_tile = (ndc - t * RED_WG as usize).min(RED_WG as usize);
            let mut left = 0u64;
            for w in 0..RED_MASK_WORDS as usize {
                let mut m = c[RED_MASK as usize + w];
                left += u64::from(m.count_ones());
                while m != 0 {
                    let b = m.trailing_zeros() as u64;
                    host.push(k0 + 32 * w as u64 + b);
                    m &= m - 1;
                }
            }
            summary.evaluated += in_tile as u64 - left;
            summary.feasible += u64::from(c[RED_FEASIBLE as usize]);
            for (code, count) in summary.violations.iter_mut().enumerate() {
                *count += u64::from(c[RED_VIOLATIONS as usize + code]);
            }
            // Level entry j is level l of variable v, the variables' levels in order.
            let entries = (0..6).flat_map(|v| (0..counts[v]).map(move |l| (v, l)));
            for (j, (v, l)) in entries.enumerate() {
                let st = &mut summary.levels[v][l];
                let feasible = c[RED_LEVELS as usize + 2 * j + 1];
                st.evaluated += u64::from(c[RED_LEVELS as usize + 2 * j]);
                if feasible > 0 {
                    st.feasible += u64::from(feasible);
                    st.min = st.min.min(V::real(s[3 * j]) / poses);
                    // hi + lo: exact in f64 for f32 parts; the compensated sum for f64.
                    let part = (V::real(s[3 * j + 1]) + V::real(s[3 * j + 2])) / poses;
                    summary.add_level_sum(v, l, part.max(0.0));
                }
            }
            let top_c = RED_LEVELS as usize + 2 * n_stats;
            for r in 0..top {
                let i = c[top_c + r];
                if i == RED_EMPTY {
                    break;
                }
                summary.push_best(V::real(s[3 * n_stats + r]) / poses, k0 + u64::from(i));
            }
        }
    };
    ctx.op(|| {
        let posebuf = ctx.upload("region", bytemuck::cast_slice(&gp))?;
        let mut pending: Option<(PendingRead, usize, usize)> = None;
        for (ci, d0) in (0..n).step_by(nd).enumerate() {
            let ndc = nd.min(n - d0);
            let mut enc = ctx.encoder();
            let gen = src.encode_pass(&mut enc, d0, ndc)?;
            let out = encode_census::<V>(
                ctx,
                pipes,
                &mut enc,
                (&gen.designs, ndc),
                (&posebuf, n_half, single_poses(&rel, 0, n_half)),
                UNDECIDED_MIN_CAPACITY,
                false,
            )?;
            let tiles = ndc.div_ceil(RED_WG as usize) as u64;
            let rbuf = ctx.uniform("reduce params", &params)?;
            let cb = tiles * tile_c;
            let sb = tiles * tile_s;
            let tc = ctx.storage("tile counts", cb)?;
            let ts = ctx.storage("tile sums", sb)?;
            let pipe = &pipes.full_reduce;
            let bg = pipe.bind_group(
                &ctx.device,
                &[
                    (&gen.params, bytes_of_n::<GenParams>(1)),
                    (&rbuf, bytes_of_n::<ReduceParams>(1)),
                    (&src.consts, bytes_of_n::<V::Consts>(1)),
                    (&out.census, out.census_bytes),
                    (&gen.statics, bytes_of_n::<V::Statics>(ndc)),
                    (&tc, cb),
                    (&ts, sb),
                ],
            );
            ctx.pass(&mut enc, &pipe.pipeline, &bg, tiles, false, true)?;
            let read = ctx.submit_read(enc, &[(&tc, cb), (&ts, sb)], STAGING[ci % 2])?;
            if let Some((r, d0, ndc)) = pending.replace((read, d0, ndc)) {
                absorb(d0, ndc, &ctx.finish_read(r)?);
            }
        }
        if let Some((r, d0, ndc)) = pending.take() {
            absorb(d0, ndc, &ctx.finish_read(r)?);
        }
        Ok(())
    })?;
    // The designs left to the host: the per-design path on a list of them.
    HOST_DESIGNS.fetch_add(host.len(), Ordering::Relaxed);
    if !host.is_empty() {
        // The grid's own level values (so the generator builds the grid's designs).
        let at: Vec<[usize; 6]> = host.iter().map(|&k| table.level_indices(k)).collect();
        let list = LevelTable {
            base: table.base,
            levels: std::array::from_fn(|v| {
                let l = &table.levels[v];
                if l.is_empty() {
                    Vec::new()
                } else {
                    at.iter().map(|a| l[a[v]]).collect()
                }
            }),
            indexing: Indexing::List,
        };
        let a = assess::<V>(ctx, pipes, p, &list, 0..host.len() as u64, host_built, true)?;
        for ((&k, at), a) in host.iter().zip(at).zip(&a) {
            summary.add(k, at, a);
        }
    }
    Ok(Some(summary))
}
