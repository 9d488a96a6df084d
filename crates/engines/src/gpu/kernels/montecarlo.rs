//! Driver of the Monte Carlo kernels (`shaders/montecarlo.wgsl`, always f32): per chunk of
//! region poses and per chunk of trials, `mc_draw` draws the error vectors of the trials,
//! `mc_rows` propagates them through E and reduces each block of [`MC_BLOCK`] trials to a
//! partial, `mc_group` sums the blocks of each group of [`MC_GROUP`] blocks (the groups of a
//! chunk in parallel) and `mc_merge` folds the chunk's complete groups into the running
//! per-pose accumulator in group order; the accumulator is read back once per pose chunk. The
//! four passes share one bind group (one layout for the kernel).
//!
//! Every sum is one fixed sequence of compensated additions: blocks in order within a group
//! (a group cut by a chunk boundary goes on from the accumulator's carry), groups in order.
//! So the result does not depend on the chunk size, and a chunk of B blocks has a serial
//! depth of MC_GROUP + B / MC_GROUP additions instead of B (64 + 64 for the default 4096
//! blocks). Chunks are double-buffered: chunk k is submitted before chunk k - 1 is waited for.

use super::super::buffers::{bytes_of_n, PendingRead};
use super::super::context::GpuContext;
use super::super::layout::{
    McParams, E_ENTRIES, MAX_WORKGROUPS_PER_DIM, MC_ACC_STRIDE, MC_BLOCK, MC_DRAW_WG,
    MC_EPS_BLOCK_BYTES, MC_GROUP, MC_GROUP_WG, MC_MAX_ABS, MC_MERGE_WG, MC_PARTIAL_STRIDE,
    MC_ROWS_WG, MC_SUM, MC_SUM_SQ,
};
use super::super::options::DEFAULT_MC_TRIALS_PER_CHUNK;
use super::super::pipelines::Pipelines;
use bytemuck::Zeroable;
use hsm_model::design::{ErrorBudget, Problem};
use hsm_model::error::EngineError;
use hsm_model::math::{Mat6x48, ERROR_SOURCES, POSE_COMPONENTS};
use hsm_model::montecarlo::McSums;

/// Staging roles of the two submissions in flight.
const STAGING: [&str; 2] = ["mc staging a", "mc staging b"];

/// The uniform parameters of a chunk: trials [first, first + block n_blocks) of `trials` (the
/// linear and the exact Monte Carlo's).
pub(super) fn params(
    first: u64,
    trials: u64,
    n_poses: usize,
    n_blocks: u64,
    seed: u64,
    b: &ErrorBudget,
) -> McParams {
    McParams {
        first_lo: first as u32,
        first_hi: (first >> 32) as u32,
        trials_lo: trials as u32,
        trials_hi: (trials >> 32) as u32,
        n_poses: n_poses as u32,
        n_blocks: n_blocks as u32,
        seed_lo: seed as u32,
        seed_hi: (seed >> 32) as u32,
        actuator: b.actuator as f32,
        link: b.link as f32,
        platform_joint: b.platform_joint as f32,
        base_joint: b.base_joint as f32,
        rail_alignment: b.rail_alignment as f32,
        ..Zeroable::zeroed()
    }
}

/// E of every pose as f32, row-major per pose ([pose][row][column], [`E_ENTRIES`] per pose).
fn pack_e(es: &[Mat6x48]) -> Vec<f32> {
    let mut e32 = Vec::with_capacity(es.len() * E_ENTRIES);
    for e in es {
        for j in 0..POSE_COMPONENTS {
            for k in 0..ERROR_SOURCES {
                e32.push(e[(j, k)] as f32);
            }
        }
    }
    e32
}

/// Monte Carlo sums of `trials` trials over the poses with error matrices `es`, in chunks of
/// `chunk_trials` trials ([`super::super::GpuOptions::mc_trials_per_chunk`]).
#[allow(clippy::too_many_arguments)]
pub(in crate::gpu) fn run(
    ctx: &GpuContext,
    pipes: &Pipelines,
    chunk_trials: Option<u64>,
    es: &[Mat6x48],
    problem: &Problem,
    trials: u64,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<McSums, EngineError> {
    let lim = ctx.limits.binding;
    let n = es.len();
    let mut sums = McSums::new(n);
    sums.trials = trials;
    if n == 0 {
        return Ok(sums);
    }
    let e32 = pack_e(es);
    let e_bytes = bytes_of_n::<f32>(E_ENTRIES);
    let acc_bytes = bytes_of_n::<f32>(MC_ACC_STRIDE as usize);
    // A block's partial and, at a group's first block, the group's compensation.
    let part_bytes = 2 * bytes_of_n::<f32>(MC_PARTIAL_STRIDE as usize);
    let pc = ((lim / e_bytes).min(lim / acc_bytes).min(lim / part_bytes) as usize)
        .min(MAX_WORKGROUPS_PER_DIM as usize * MC_ROWS_WG as usize / POSE_COMPONENTS)
        .min(n)
        .max(1);
    let blocks_total = trials.div_ceil(MC_BLOCK as u64);
    let chunk_trials = chunk_trials
        .unwrap_or(DEFAULT_MC_TRIALS_PER_CHUNK)
        .max(1)
        .next_multiple_of(MC_BLOCK as u64);
    let pose_chunks = n.div_ceil(pc) as u64;
    for (ci, p0) in (0..n).step_by(pc).enumerate() {
        let pcn = pc.min(n - p0);
        let nb_max = (lim / (pcn as u64 * part_bytes))
            .min(MAX_WORKGROUPS_PER_DIM as u64)
            .min(chunk_trials / MC_BLOCK as u64)
            .min(lim / MC_EPS_BLOCK_BYTES)
            .max(1);
        let ebuf = ctx.upload(
            "mc e",
            bytemuck::cast_slice(&e32[p0 * E_ENTRIES..(p0 + pcn) * E_ENTRIES]),
        )?;
        let acc_total = pcn as u64 * acc_bytes;
        let abuf = ctx.storage("mc acc", acc_total)?;
        let mut enc = ctx.encoder();
        enc.clear_buffer(&abuf, 0, Some(acc_total));
        ctx.queue.submit([enc.finish()]);
        let groups_y = (POSE_COMPONENTS as u64 * pcn as u64).div_ceil(MC_ROWS_WG as u64) as u32;
        let mut b0 = 0u64;
        // Double-buffered: chunk k is submitted before chunk k - 1 is waited for, so the device
        // always has the next chunk queued (the buffers are reused in queue order).
        let mut pending: Option<(PendingRead, u64)> = None;
        let mut chunk = 0usize;
        while b0 < blocks_total {
            let nb = nb_max.min(blocks_total - b0);
            let first = b0 * MC_BLOCK as u64;
            let mut p = params(first, trials, pcn, nb, seed, &problem.budget);
            p.last_chunk = u32::from(b0 + nb == blocks_total);
            let pbuf = ctx.uniform("mc params", &p)?;
            let part_total = nb * pcn as u64 * part_bytes;
            let eps_total = nb * MC_EPS_BLOCK_BYTES;
            let part = ctx.storage("mc partials", part_total)?;
            let epsbuf = ctx.storage("mc eps", eps_total)?;
            let bg = pipes.mc_rows.bind_group(
                &ctx.device,
                &[
                    (&pbuf, bytes_of_n::<McParams>(1)),
                    (&ebuf, pcn as u64 * e_bytes),
                    (&part, part_total),
                    (&abuf, acc_total),
                    (&epsbuf, eps_total),
                ],
            );
            let mut enc = ctx.encoder();
            let draw_groups = (nb * MC_BLOCK as u64).div_ceil(MC_DRAW_WG as u64);
            ctx.pass(
                &mut enc,
                &pipes.mc_draw.pipeline,
                &bg,
                draw_groups,
                true,
                false,
            )?;
            ctx.pass_xy(
                &mut enc,
                &pipes.mc_rows.pipeline,
                &bg,
                nb as u32,
                groups_y,
                false,
                false,
            );
            // Groups the chunk touches (it may begin and end inside one).
            let groups = ((b0 % MC_GROUP as u64) + nb).div_ceil(MC_GROUP as u64);
            ctx.pass(
                &mut enc,
                &pipes.mc_group.pipeline,
                &bg,
                (groups * pcn as u64 * MC_PARTIAL_STRIDE as u64).div_ceil(MC_GROUP_WG as u64),
                false,
                false,
            )?;
            ctx.pass(
                &mut enc,
                &pipes.mc_merge.pipeline,
                &bg,
                (pcn as u64 * MC_PARTIAL_STRIDE as u64).div_ceil(MC_MERGE_WG as u64),
                false,
                true,
            )?;
            let run = ctx.submit_only(enc, STAGING[chunk % 2])?;
            chunk += 1;
            b0 += nb;
            if let Some((r, done)) = pending.replace((run, b0)) {
                ctx.finish_read(r)?;
                let done = (done * MC_BLOCK as u64).min(trials);
                progress((ci as u64 * trials + done) / pose_chunks);
            }
        }
        if let Some((r, done)) = pending.take() {
            ctx.finish_read(r)?;
            let done = (done * MC_BLOCK as u64).min(trials);
            progress((ci as u64 * trials + done) / pose_chunks);
        }
        let bytes = ctx.read_back(ctx.encoder(), &[(&abuf, acc_total)])?;
        let a: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[0]);
        for p in 0..pcn {
            let base = p * MC_ACC_STRIDE as usize;
            // Accumulator value plus its compensation.
            let at = |q: u32| {
                let o = base + q as usize;
                a[o] as f64 + a[o + MC_PARTIAL_STRIDE as usize] as f64
            };
            for j in 0..POSE_COMPONENTS {
                let j32 = j as u32;
                sums.sum[p0 + p][j] = at(MC_SUM + j32);
                sums.sum_sq[p0 + p][j] = at(MC_SUM_SQ + j32);
                sums.max_abs[p0 + p][j] = a[base + (MC_MAX_ABS + j32) as usize] as f64;
            }
        }
    }
    Ok(sums)
}

/// The error vectors `mc_draw` draws for trials [first, first + count) (f32, in the column
/// order of E), read back from the draw buffer.
pub(in crate::gpu) fn draws(
    ctx: &GpuContext,
    pipes: &Pipelines,
    budget: &ErrorBudget,
    seed: u64,
    first: u64,
    count: usize,
) -> Result<Vec<[f32; ERROR_SOURCES]>, EngineError> {
    let end = first + count as u64;
    let nb_max = (ctx.limits.binding / MC_EPS_BLOCK_BYTES)
        .min(MAX_WORKGROUPS_PER_DIM as u64)
        .max(1);
    let mut out = Vec::with_capacity(count);
    // The passes share the kernel's layout: E, partials and accumulator are bound unused.
    let ebuf = ctx.storage("mc e", bytes_of_n::<f32>(E_ENTRIES))?;
    let part = ctx.storage("mc partials", bytes_of_n::<f32>(MC_PARTIAL_STRIDE as usize))?;
    let abuf = ctx.storage("mc acc", bytes_of_n::<f32>(MC_ACC_STRIDE as usize))?;
    let mut t0 = first;
    while t0 < end {
        let nb = nb_max.min((end - t0).div_ceil(MC_BLOCK as u64));
        let n = (nb * MC_BLOCK as u64).min(end - t0) as usize;
        let p = params(t0, end, 0, nb, seed, budget);
        let pbuf = ctx.uniform("mc params", &p)?;
        let eps_total = nb * MC_EPS_BLOCK_BYTES;
        let epsbuf = ctx.storage("mc eps", eps_total)?;
        let bg = pipes.mc_draw.bind_group(
            &ctx.device,
            &[
                (&pbuf, bytes_of_n::<McParams>(1)),
                (&ebuf, bytes_of_n::<f32>(E_ENTRIES)),
                (&part, bytes_of_n::<f32>(MC_PARTIAL_STRIDE as usize)),
                (&abuf, bytes_of_n::<f32>(MC_ACC_STRIDE as usize)),
                (&epsbuf, eps_total),
            ],
        );
        let mut enc = ctx.encoder();
        let draw_groups = (nb * MC_BLOCK as u64).div_ceil(MC_DRAW_WG as u64);
        ctx.pass(
            &mut enc,
            &pipes.mc_draw.pipeline,
            &bg,
            draw_groups,
            true,
            true,
        )?;
        let bytes = ctx.read_back(enc, &[(&epsbuf, bytes_of_n::<f32>(n * ERROR_SOURCES))])?;
        let v: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[0]);
        out.extend(
            v.chunks_exact(ERROR_SOURCES)
                .map(|c| std::array::from_fn(|k| c[k])),
        );
        t0 += n as u64;
    }
    Ok(out)
}
