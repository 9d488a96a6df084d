//! Driver of the Philox test kernel `philox_blocks` (`shaders/philox_test.wgsl`): the raw
//! Philox4x32-10 blocks of consecutive (trial, draw block) counters, to check bit-identity of
//! the shader's generator with [`hsm_model::philox`].

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{PhiloxParams, DRAW_BLOCKS, PHILOX_WG};
use super::super::pipelines::Pipelines;
use bytemuck::Zeroable;
use hsm_model::error::EngineError;

/// One Philox block: four words.
type Block = [u32; 4];

/// `count` blocks from trial `first_trial`, draw block 0: block i is trial
/// first_trial + i / [`DRAW_BLOCKS`], draw block i % DRAW_BLOCKS.
pub(in crate::gpu) fn blocks(
    ctx: &GpuContext,
    pipes: &Pipelines,
    seed: u64,
    first_trial: u64,
    count: usize,
) -> Result<Vec<Block>, EngineError> {
    let pipe = &pipes.philox;
    let per = ctx.items_per_binding(bytes_of_n::<Block>(1)) as usize;
    let per = per - per % DRAW_BLOCKS as usize;
    let mut out = Vec::with_capacity(count);
    let mut i0 = 0usize;
    while i0 < count {
        let n = per.min(count - i0);
        let trial = first_trial + (i0 / DRAW_BLOCKS as usize) as u64;
        let params = PhiloxParams {
            seed_lo: seed as u32,
            seed_hi: (seed >> 32) as u32,
            trial_lo: trial as u32,
            trial_hi: (trial >> 32) as u32,
            count: n as u32,
            ..Zeroable::zeroed()
        };
        let pbuf = ctx.uniform("philox params", &params)?;
        let words_bytes = bytes_of_n::<Block>(n);
        let words = ctx.storage("philox words", words_bytes)?;
        let bg = pipe.bind_group(
            &ctx.device,
            &[
                (&pbuf, bytes_of_n::<PhiloxParams>(1)),
                (&words, words_bytes),
            ],
        );
        let mut enc = ctx.encoder();
        ctx.pass(
            &mut enc,
            &pipe.pipeline,
            &bg,
            (n as u64).div_ceil(PHILOX_WG as u64),
            true,
            true,
        )?;
        let bytes = ctx.read_back(enc, &[(&words, words_bytes)])?;
        out.extend(bytemuck::pod_collect_to_vec::<u8, Block>(&bytes[0]));
        i0 += n;
    }
    Ok(out)
}
