//! Driver of `workspace_points` (`shaders/workspace.wgsl`): the constant-orientation workspace's
//! census of one design at one orientation over a [`PositionGrid`], generated on the device.
//!
//! The host rotates the platform joints once (R B'_i), folds the grid's origin into one offset
//! per chain (d_i at index (0, 0, 0), in f64) and uploads that compact design; the device
//! generates every point from its invocation index (one point each) and returns [`WS_BITS`]
//! per point (the status, and the accuracy bit where a limit is given), packed [`WS_PER_WORD`]
//! to a word in workgroup memory.
//! Chunks of whole words stay under the adapter's binding and dispatch limits.
//!
//! The device decides only what the margins of [`super::super::layout::WorkspaceMargins`] make certain; the rest
//! (rare: points near a reach, stroke or singularity boundary, or with a 3 sigma error within
//! a band around the limit) is decided here in f64, the status by the reference determinant
//! path (as for the EAF kernels' undecided samples), the accuracy by
//! [`PositionAccuracy::within`] (as the engine's default does), so the census equals the f64
//! one.

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{
    f32_layout, f64_layout, WsParams, WS_ACCURACY_OPEN, WS_ACCURATE, WS_BITS, WS_OPEN, WS_PER_WORD,
    WS_STATUS_MASK, WS_WG,
};
use super::super::pipelines::Pipelines;
use super::{V32, V64};
use crate::engine::PositionGrid;
use bytemuck::{Pod, Zeroable};
use hsm_model::accuracy::{eaf, EafMethod, PoseStatus};
use hsm_model::design::Design;
use hsm_model::error::EngineError;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{Frame, Pose};
use hsm_model::math::{rotation_xyz, Mat3, Vec3, CHAINS};
use hsm_model::position_error::PositionAccuracy;
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Points whose status the host decided (counted over the process).
static HOST_POINTS: AtomicUsize = AtomicUsize::new(0);
/// Inside points whose accuracy verdict the host decided (counted over the process).
static HOST_ACCURACY: AtomicUsize = AtomicUsize::new(0);

/// (points, accuracy verdicts) decided on the host so far in this process.
pub(in crate::gpu) fn host_counts() -> (usize, usize) {
    (
        HOST_POINTS.load(Ordering::Relaxed),
        HOST_ACCURACY.load(Ordering::Relaxed),
    )
}

/// The compact design of one precision.
pub(in crate::gpu) trait WsVariant {
    type Design: Pod;
    fn design(
        g: &Geometry,
        rotation: &Mat3,
        grid: &PositionGrid,
        accuracy: Option<(&PositionAccuracy, f64)>,
    ) -> Self::Design;
}

macro_rules! ws_variant {
    ($v:ty, $m:ident) => {
        impl WsVariant for $v {
            type Design = $m::GpuWorkspaceDesign;
            fn design(
                g: &Geometry,
                rotation: &Mat3,
                grid: &PositionGrid,
                accuracy: Option<(&PositionAccuracy, f64)>,
            ) -> Self::Design {
                type R = $m::Real;
                let mut d = $m::GpuWorkspaceDesign::zeroed();
                let origin = Vec3::from_fn(|k, _| grid.coordinate(k, 0));
                for i in 0..CHAINS {
                    let rb = rotation * g.bp[i];
                    let offset = origin + rb - g.a0[i];
                    for k in 0..3 {
                        d.offset[3 * i + k] = offset[k] as R;
                        d.a[3 * i + k] = g.a[i][k] as R;
                        d.rb[3 * i + k] = rb[k] as R;
                    }
                    d.l[i] = g.l[i] as R;
                }
                for k in 0..9 {
                    d.rt[k] = rotation[(k % 3, k / 3)] as R;
                }
                for k in 0..3 {
                    d.step[k] = grid.step[k] as R;
                }
                d.lambda_max = g.lambda_max as R;
                d.platform_length = super::super::layout::platform_length(g) as R;
                if let Some((model, limit)) = accuracy {
                    for (s, v) in d.variances.iter_mut().zip(model.variances()) {
                        *s = *v as R;
                    }
                    d.max_error_um = limit as R;
                }
                d
            }
        }
    };
}
ws_variant!(V32, f32_layout);
ws_variant!(V64, f64_layout);

/// The status of `design` at every point of `grid` at `angles` (R = Rx Ry Rz) and, with
/// `accuracy` = (model, limit in um), whether each inside point's largest 3 sigma position
/// error is within the limit (false without one).
pub(in crate::gpu) fn run<V: WsVariant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    design: &Design,
    angles: &Vec3,
    grid: &PositionGrid,
    accuracy: Option<(&PositionAccuracy, f64)>,
) -> Result<Vec<(PoseStatus, bool)>, EngineError> {
    let total = grid.len();
    let mut out = vec![(PoseStatus::Unreachable, false); total];
    if total == 0 {
        return Ok(out);
    }
    let per_word = WS_PER_WORD as usize;
    if total > (u32::MAX - WS_PER_WORD) as usize || grid.n[0] > u32::MAX as usize {
        return Err(EngineError::Input(format!(
            "the GPU workspace kernel indexes points in 32 bits: {total} points are too many"
        )));
    }
    let g = Geometry::from_design(design);
    let rotation = rotation_xyz(angles.x, angles.y, angles.z);
    let wd = V::design(&g, &rotation, grid, accuracy);
    // Whole words per chunk: the output binding and one 2-D dispatch.
    let words_total = total.div_ceil(per_word);
    // A workgroup writes the WS_WG / WS_PER_WORD words of its WS_WG points.
    let group_words = (WS_WG / WS_PER_WORD) as usize;
    let words_per_chunk =
        ((ctx.limits.binding / 4).min(u32::MAX as u64 / WS_PER_WORD as u64) as usize / group_words)
            .max(1)
            * group_words;
    let pipe = &pipes.workspace;
    // Grid indices the device left open (status) and open on accuracy only.
    let mut open: Vec<usize> = Vec::new();
    let mut accuracy_open: Vec<usize> = Vec::new();
    ctx.op(|| {
        let dbuf = ctx.upload("workspace design", bytemuck::bytes_of(&wd))?;
        for w0 in (0..words_total).step_by(words_per_chunk) {
            let words = words_per_chunk.min(words_total - w0);
            let first = w0 * per_word;
            let count = (words * per_word).min(total - first);
            let params = WsParams {
                first: first as u32,
                count: count as u32,
                nx: grid.n[0] as u32,
                ny: grid.n[1] as u32,
                accuracy: accuracy.is_some() as u32,
                ..Zeroable::zeroed()
            };
            let pbuf = ctx.uniform("workspace params", &params)?;
            let word_bytes = bytes_of_n::<u32>(words);
            let cbuf = ctx.storage("workspace codes", word_bytes)?;
            let bg = pipe.bind_group(
                &ctx.device,
                &[
                    (&pbuf, bytes_of_n::<WsParams>(1)),
                    (&dbuf, std::mem::size_of::<V::Design>() as u64),
                    (&cbuf, word_bytes),
                ],
            );
            let mut enc = ctx.encoder();
            ctx.pass(
                &mut enc,
                &pipe.pipeline,
                &bg,
                (count as u64).div_ceil(WS_WG as u64),
                true,
                true,
            )?;
            let bytes = ctx.read_back(enc, &[(&cbuf, word_bytes)])?;
            let packed: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[0]);
            let mask = (1u32 << WS_BITS) - 1;
            for j in 0..count {
                let at = first + j;
                let code = (packed[j / per_word] >> (WS_BITS * (j % per_word) as u32)) & mask;
                if code == WS_OPEN {
                    open.push(at);
                    continue;
                }
                let status = PoseStatus::from_code(code & WS_STATUS_MASK).ok_or_else(|| {
                    EngineError::Device(format!("workspace kernel returned code {code}"))
                })?;
                if code & WS_ACCURACY_OPEN != 0 {
                    accuracy_open.push(at);
                }
                out[at] = (status, code & WS_ACCURATE != 0);
            }
        }
        Ok(())
    })?;
    HOST_POINTS.fetch_add(open.len(), Ordering::Relaxed);
    HOST_ACCURACY.fetch_add(accuracy_open.len(), Ordering::Relaxed);
    let within = |at: usize| {
        accuracy.is_some_and(|(model, limit)| {
            let frame = Frame {
                position: grid.point(at),
                rotation,
            };
            model.within(&g, &frame, limit)
        })
    };
    let decided: Vec<(usize, (PoseStatus, bool))> = open
        .par_iter()
        .map(|&at| {
            let pose = Pose {
                position: grid.point(at),
                angles: *angles,
            };
            let sample = eaf(&g, &pose, EafMethod::Determinant);
            let status = sample.status.at_position(sample.in_stroke);
            (at, (status, status == PoseStatus::Ok && within(at)))
        })
        .chain(
            accuracy_open
                .par_iter()
                .map(|&at| (at, (PoseStatus::Ok, within(at)))),
        )
        .collect();
    for (at, v) in decided {
        out[at] = v;
    }
    Ok(out)
}
