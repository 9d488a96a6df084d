//! Driver of the exact-kinematics Monte Carlo kernels (`shaders/exact.wgsl`, always f32): per
//! chunk of trials, `exact_draw` draws the error vectors (the stream of `mc_draw`) and
//! `exact_solve` runs, per (block of [`EXACT_BLOCK`] trials, region pose), the f32 Newton in the
//! difference formulation and writes a block partial; the partials are read back and folded in
//! f64 in block order, so the result does not depend on the chunk size. Chunks are
//! double-buffered: chunk k is submitted before chunk k - 1 is read back.

use super::super::buffers::{bytes_of_n, PendingRead};
use super::super::context::GpuContext;
use super::super::layout::{
    ExactParams, ExactPose, EXACT_BLOCK, EXACT_DRAW_WG, EXACT_HIST, EXACT_PARTIAL_STRIDE,
    EXACT_SOLVE_WG, EX_FAILED, EX_HIST, EX_MAX_DIFF, EX_MAX_LIN, EX_SAMPLES, EX_SUM_CROSS,
    EX_SUM_DIFF, EX_SUM_LIN, EX_SUM_SQ_DIFF, EX_SUM_SQ_LIN, MAX_WORKGROUPS_PER_DIM,
};
use super::super::options::DEFAULT_MC_TRIALS_PER_CHUNK;
use super::super::pipelines::Pipelines;
use super::montecarlo::params;
use hsm_model::design::ErrorBudget;
use hsm_model::error::EngineError;
use hsm_model::exact::{ExactSums, NominalPose};
use hsm_model::math::{ERROR_SOURCES, POSE_COMPONENTS};

/// Staging roles of the two read-backs in flight.
const STAGING: [&str; 2] = ["exact staging a", "exact staging b"];

/// Fold the partial of one (block, pose) into the sums (f64).
fn fold(sums: &mut ExactSums, p: usize, part: &[f32]) {
    let at = |o: u32, j: usize| part[o as usize + j] as f64;
    let samples = part[EX_SAMPLES as usize] as u64;
    sums.samples[p] += samples;
    sums.failed += part[EX_FAILED as usize] as u64;
    for j in 0..POSE_COMPONENTS {
        sums.sum_lin[p][j] += at(EX_SUM_LIN, j);
        sums.sum_sq_lin[p][j] += at(EX_SUM_SQ_LIN, j);
        sums.max_abs_lin[p][j] = sums.max_abs_lin[p][j].max(at(EX_MAX_LIN, j));
        sums.sum_diff[p][j] += at(EX_SUM_DIFF, j);
        sums.sum_sq_diff[p][j] += at(EX_SUM_SQ_DIFF, j);
        sums.sum_cross[p][j] += at(EX_SUM_CROSS, j);
        sums.max_abs_diff[p][j] = sums.max_abs_diff[p][j].max(at(EX_MAX_DIFF, j));
    }
    if sums.iterations.len() < EXACT_HIST as usize {
        sums.iterations.resize(EXACT_HIST as usize, 0);
    }
    for k in 0..EXACT_HIST as usize {
        sums.iterations[k] += at(EX_HIST, k) as u64;
    }
}

/// Exact Monte Carlo sums of `trials` trials over the region poses `noms` at the (scaled)
/// `budget`, in chunks of at most `chunk_trials` trials.
#[allow(clippy::too_many_arguments)]
pub(in crate::gpu) fn run(
    ctx: &GpuContext,
    pipes: &Pipelines,
    chunk_trials: Option<u64>,
    noms: &[NominalPose],
    budget: &ErrorBudget,
    trials: u64,
    seed: u64,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<ExactSums, EngineError> {
    let n = noms.len();
    let mut sums = ExactSums::new(n);
    sums.trials = trials;
    if n == 0 {
        return Ok(sums);
    }
    let lim = ctx.limits.binding;
    let poses: Vec<ExactPose> = noms.iter().map(ExactPose::new).collect();
    let pbuf = ctx.upload("exact poses", bytemuck::cast_slice(&poses))?;
    let poses_bytes = bytes_of_n::<ExactPose>(n);
    let part_block = bytes_of_n::<f32>(EXACT_PARTIAL_STRIDE as usize * n);
    let eps_block = bytes_of_n::<f32>(EXACT_BLOCK as usize * ERROR_SOURCES);
    let blocks_total = trials.div_ceil(EXACT_BLOCK as u64);
    let nb_max = (lim / part_block)
        .min(lim / eps_block)
        .min(
            chunk_trials
                .unwrap_or(DEFAULT_MC_TRIALS_PER_CHUNK)
                .max(1)
                .div_ceil(EXACT_BLOCK as u64),
        )
        .min(MAX_WORKGROUPS_PER_DIM as u64)
        .max(1);
    let stride = EXACT_PARTIAL_STRIDE as usize;
    let absorb = |sums: &mut ExactSums, bytes: &[Vec<u8>]| {
        let v: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[0]);
        for (i, chunk) in v.chunks_exact(stride).enumerate() {
            fold(sums, i % n, chunk);
        }
    };
    // Double-buffered: chunk k is submitted before chunk k - 1 is read back and folded (in
    // chunk order, so the sums do not change).
    let mut pending: Option<(PendingRead, u64)> = None;
    let mut b0 = 0u64;
    let mut ci = 0usize;
    while b0 < blocks_total {
        let nb = nb_max.min(blocks_total - b0);
        let p = params(b0 * EXACT_BLOCK as u64, trials, n, nb, seed, budget);
        let ubuf = ctx.uniform("exact params", &p)?;
        let eps_total = nb * eps_block;
        let part_total = nb * part_block;
        let epsbuf = ctx.storage("exact eps", eps_total)?;
        let part = ctx.storage("exact partials", part_total)?;
        let bg = pipes.exact_solve.bind_group(
            &ctx.device,
            &[
                (&ubuf, bytes_of_n::<ExactParams>(1)),
                (&pbuf, poses_bytes),
                (&epsbuf, eps_total),
                (&part, part_total),
            ],
        );
        let mut enc = ctx.encoder();
        let draw_groups = (nb * EXACT_BLOCK as u64).div_ceil(EXACT_DRAW_WG as u64);
        ctx.pass(
            &mut enc,
            &pipes.exact_draw.pipeline,
            &bg,
            draw_groups,
            true,
            false,
        )?;
        let solve_groups = (nb * n as u64).div_ceil(EXACT_SOLVE_WG as u64);
        ctx.pass(
            &mut enc,
            &pipes.exact_solve.pipeline,
            &bg,
            solve_groups,
            false,
            true,
        )?;
        let read = ctx.submit_read(enc, &[(&part, part_total)], STAGING[ci % 2])?;
        ci += 1;
        b0 += nb;
        if let Some((r, done)) = pending.replace((read, b0)) {
            absorb(&mut sums, &ctx.finish_read(r)?);
            progress((done * EXACT_BLOCK as u64).min(trials));
        }
    }
    if let Some((r, done)) = pending.take() {
        absorb(&mut sums, &ctx.finish_read(r)?);
        progress((done * EXACT_BLOCK as u64).min(trials));
    }
    Ok(sums)
}
