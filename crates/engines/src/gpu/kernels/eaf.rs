//! Driver of `eaf_grid` / `eaf_pairs` (`shaders/eaf.wgsl`): EAF and status per sample over a
//! designs x poses grid (design-major) or (design, pose) pairs, chunked so that designs,
//! poses and outputs each fit one binding and the sample count one dispatch. Samples whose
//! singularity verdict the device leaves open (`layout::STATUS_UNDECIDED`, rare) are evaluated
//! here in f64 by the reference determinant path.

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{EafParams, EAF_WG, STATUS_UNDECIDED};
use super::super::pipelines::Pipelines;
use super::Variant;
use crate::engine::EafValue;
use bytemuck::Zeroable;
use hsm_model::accuracy::{eaf, EafMethod, PoseStatus};
use hsm_model::design::Design;
use hsm_model::error::EngineError;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use rayon::prelude::*;
use std::mem::size_of;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Samples evaluated on the host because the device left their verdict open (counted over the
/// process; tests read it to see that the host path ran).
static HOST_RESOLVED: AtomicUsize = AtomicUsize::new(0);

/// Undecided samples evaluated on the host so far in this process.
pub(in crate::gpu) fn host_resolved() -> usize {
    HOST_RESOLVED.load(Ordering::Relaxed)
}

fn status_of(code: u32) -> Result<PoseStatus, EngineError> {
    PoseStatus::from_code(code)
        .ok_or_else(|| EngineError::Device(format!("kernel returned an unknown status {code}")))
}

/// The engine's value of one sample from the kernel's status code and EAF.
fn value(code: u32, eaf: f64) -> Result<EafValue, EngineError> {
    let status = status_of(code)?;
    let eaf = match status {
        PoseStatus::Unreachable | PoseStatus::Singular => f64::INFINITY,
        _ if eaf.is_finite() => eaf,
        _ => f64::INFINITY,
    };
    Ok(EafValue { status, eaf })
}

/// EAF of every (design, pose) of the grid (`grid`) or of the pairs (`!grid`, equal lengths).
pub(in crate::gpu) fn run<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    designs: &[Design],
    poses: &[Pose],
    grid: bool,
) -> Result<Vec<EafValue>, EngineError> {
    let real = size_of::<V::Real>() as u64;
    let dsize = size_of::<V::Design>() as u64;
    let psize = size_of::<V::Pose>() as u64;
    let status_size = size_of::<u32>() as u64;
    let lim = ctx.limits.binding;
    let u32_max = u32::MAX as u64 - EAF_WG as u64;
    let total = if grid {
        designs.len() * poses.len()
    } else {
        designs.len()
    };
    let mut out = vec![
        EafValue {
            status: PoseStatus::Unreachable,
            eaf: f64::INFINITY
        };
        total
    ];
    if total == 0 {
        return Ok(out);
    }
    let per_sample = lim / real.max(status_size);
    let gd: Vec<V::Design> = designs
        .par_iter()
        .map(|d| V::design(&Geometry::from_design(d), 0.0))
        .collect();
    let gp: Vec<V::Pose> = poses.par_iter().map(V::pose).collect();
    // (first design, first pose, designs, poses per design) per chunk.
    let mut chunks: Vec<(usize, usize, usize, usize)> = Vec::new();
    if grid {
        let np = (poses.len() as u64)
            .min(lim / psize)
            .min(per_sample)
            .min(u32_max) as usize;
        let nd = ((lim / dsize)
            .min(per_sample / np as u64)
            .min(u32_max / np as u64))
        .max(1) as usize;
        for p0 in (0..poses.len()).step_by(np) {
            for d0 in (0..designs.len()).step_by(nd) {
                chunks.push((d0, p0, nd.min(designs.len() - d0), np.min(poses.len() - p0)));
            }
        }
    } else {
        let n = (lim / dsize).min(lim / psize).min(per_sample).min(u32_max) as usize;
        for i0 in (0..designs.len()).step_by(n) {
            chunks.push((i0, i0, n.min(designs.len() - i0), 0));
        }
    }
    let pipe = if grid {
        &pipes.eaf_grid
    } else {
        &pipes.eaf_pairs
    };
    // Output indices of the samples the device left undecided.
    let mut undecided: Vec<usize> = Vec::new();
    ctx.op(|| {
        let mut uploaded_poses: Option<usize> = None;
        for &(d0, p0, nd, npc) in &chunks {
            let count = if grid { nd * npc } else { nd };
            let params = EafParams {
                count: count as u32,
                n_poses: npc as u32,
                ..Zeroable::zeroed()
            };
            let pbuf = ctx.uniform("eaf params", &params)?;
            let dbuf = ctx.upload("designs", bytemuck::cast_slice(&gd[d0..d0 + nd]))?;
            let (pose_lo, pose_n) = if grid { (p0, npc) } else { (d0, nd) };
            let pbytes = (pose_n as u64) * psize;
            let posebuf = if grid && uploaded_poses == Some(p0) {
                ctx.storage("poses", pbytes)?
            } else {
                uploaded_poses = Some(p0);
                ctx.upload(
                    "poses",
                    bytemuck::cast_slice(&gp[pose_lo..pose_lo + pose_n]),
                )?
            };
            let eaf_bytes = count as u64 * real;
            let status_bytes = count as u64 * status_size;
            let ebuf = ctx.storage("out eaf", eaf_bytes)?;
            let sbuf = ctx.storage("out status", status_bytes)?;
            let bg = pipe.bind_group(
                &ctx.device,
                &[
                    (&pbuf, bytes_of_n::<EafParams>(1)),
                    (&dbuf, nd as u64 * dsize),
                    (&posebuf, pbytes),
                    (&ebuf, eaf_bytes),
                    (&sbuf, status_bytes),
                ],
            );
            let mut enc = ctx.encoder();
            ctx.pass(
                &mut enc,
                &pipe.pipeline,
                &bg,
                (count as u64).div_ceil(EAF_WG as u64),
                true,
                true,
            )?;
            let bytes = ctx.read_back(enc, &[(&ebuf, eaf_bytes), (&sbuf, status_bytes)])?;
            let eafs: Vec<V::Real> = bytemuck::pod_collect_to_vec(&bytes[0]);
            let codes: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[1]);
            for j in 0..count {
                let at = if grid {
                    let (dl, pl) = (j / npc, j % npc);
                    (d0 + dl) * poses.len() + p0 + pl
                } else {
                    d0 + j
                };
                if codes[j] == STATUS_UNDECIDED {
                    undecided.push(at);
                    continue;
                }
                out[at] = value(codes[j], V::real(eafs[j]))?;
            }
        }
        Ok(())
    })?;
    HOST_RESOLVED.fetch_add(undecided.len(), Ordering::Relaxed);
    let n_poses = poses.len();
    let resolved: Vec<(usize, EafValue)> = undecided
        .par_iter()
        .map(|&at| {
            let (d, p) = if grid {
                (&designs[at / n_poses], &poses[at % n_poses])
            } else {
                (&designs[at], &poses[at])
            };
            let s = eaf(&Geometry::from_design(d), p, EafMethod::Determinant);
            (
                at,
                EafValue {
                    status: s.status,
                    eaf: s.eaf,
                },
            )
        })
        .collect();
    for (at, v) in resolved {
        out[at] = v;
    }
    Ok(out)
}
