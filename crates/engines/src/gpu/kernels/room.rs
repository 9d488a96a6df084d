//! Driver of `room_columns` (`shaders/room.wgsl`): the column volume of a population of
//! designs at R = I ([`hsm_model::room::columns`]) in one dispatch per chunk, one invocation per
//! column. The host builds each design's geometry and box in f64, the device returns each
//! column's reachable, in-stroke length and its length free of link interference, and the
//! host sums them in f64 (the mirror's rows twice, as the host kernel does).
//!
//! The accuracy-constrained volume is not on the device: with a limit, or with more than
//! [`ROOM_MAX_COLUMNS`] columns per side, [`super::super::GpuEngine`] takes the host kernel.

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{f32_layout, f64_layout, RoomParams, ROOM_MAX_COLUMNS, ROOM_WG};
use super::super::pipelines::Pipelines;
use super::{V32, V64};
use bytemuck::{Pod, Zeroable};
use hsm_model::design::Design;
use hsm_model::error::EngineError;
use hsm_model::room::columns::{ColumnModel, ColumnVolume, VolumeSpec, MIN_COLUMNS};

/// The device design of one precision.
pub(in crate::gpu) trait RoomVariant {
    type Design: Pod;
    type Real: Pod + Into<f64>;
    fn design(m: &ColumnModel, n: usize, clearance: f64) -> Self::Design;
}

macro_rules! room_variant {
    ($v:ty, $m:ident) => {
        impl RoomVariant for $v {
            type Design = $m::GpuRoomDesign;
            type Real = $m::Real;
            fn design(m: &ColumnModel, n: usize, clearance: f64) -> Self::Design {
                type R = $m::Real;
                let mut d = $m::GpuRoomDesign::zeroed();
                let g = m.geometry();
                for i in 0..hsm_model::math::CHAINS {
                    for k in 0..3 {
                        d.a0[3 * i + k] = g.a0[i][k] as R;
                        d.a[3 * i + k] = g.a[i][k] as R;
                        d.bp[3 * i + k] = g.bp[i][k] as R;
                    }
                    d.l[i] = g.l[i] as R;
                }
                let (lo, hi) = m.bounds();
                for k in 0..3 {
                    d.lo[k] = lo[k] as R;
                    d.h[k] = ((hi[k] - lo[k]) / n as f64) as R;
                }
                d.lambda_max = g.lambda_max as R;
                d.clearance = clearance as R;
                d
            }
        }
    };
}
room_variant!(V32, f32_layout);
room_variant!(V64, f64_layout);

/// Whether the device takes this spec.
pub(in crate::gpu) fn on_device(spec: &VolumeSpec) -> bool {
    spec.max_error_um.is_none() && spec.columns <= ROOM_MAX_COLUMNS
}

/// The column volumes of `designs` (without an accuracy limit).
pub(in crate::gpu) fn run<V: RoomVariant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    designs: &[Design],
    spec: &VolumeSpec,
) -> Result<Vec<ColumnVolume>, EngineError> {
    let n = spec.columns.clamp(MIN_COLUMNS, ROOM_MAX_COLUMNS);
    let models: Vec<ColumnModel> = designs.iter().map(ColumnModel::new).collect();
    let mut out = vec![ColumnVolume::default(); designs.len()];
    // Every nominal design is its own mirror: half the rows (and the middle one of odd n).
    let rows = n.div_ceil(2);
    let per = n * rows;
    let live: Vec<usize> = (0..models.len())
        .filter(|&k| !models[k].is_empty())
        .collect();
    if live.is_empty() {
        return Ok(out);
    }
    let dev: Vec<V::Design> = live
        .iter()
        .map(|&k| V::design(&models[k], n, spec.link_clearance))
        .collect();
    let real = std::mem::size_of::<V::Real>() as u64;
    // Whole designs per chunk, under the output binding's limit and 32-bit indices.
    let per_chunk = ((ctx.limits.binding / (2 * real * per as u64)) as usize)
        .min(u32::MAX as usize / per)
        .max(1);
    let pipe = &pipes.room;
    ctx.op(|| {
        let dbuf = ctx.upload("room designs", bytemuck::cast_slice(&dev))?;
        for d0 in (0..dev.len()).step_by(per_chunk) {
            let count_designs = per_chunk.min(dev.len() - d0);
            let count = count_designs * per;
            let params = RoomParams {
                first: (d0 * per) as u32,
                count: count as u32,
                n: n as u32,
                rows: rows as u32,
            };
            let pbuf = ctx.uniform("room params", &params)?;
            let out_bytes = 2 * real * count as u64;
            let obuf = ctx.storage("room lengths", out_bytes)?;
            let bg = pipe.bind_group(
                &ctx.device,
                &[
                    (&pbuf, bytes_of_n::<RoomParams>(1)),
                    (&dbuf, std::mem::size_of_val(dev.as_slice()) as u64),
                    (&obuf, out_bytes),
                ],
            );
            let mut enc = ctx.encoder();
            ctx.pass(
                &mut enc,
                &pipe.pipeline,
                &bg,
                (count as u64).div_ceil(ROOM_WG as u64),
                true,
                true,
            )?;
            let bytes = ctx.read_back(enc, &[(&obuf, out_bytes)])?;
            let lengths: Vec<V::Real> = bytemuck::pod_collect_to_vec(&bytes[0]);
            for j in 0..count_designs {
                let k = live[d0 + j];
                let (lo, hi) = models[k].bounds();
                let area = (hi[0] - lo[0]) * (hi[1] - lo[1]) / (n * n) as f64;
                let (mut v, mut free) = (0.0, 0.0);
                for c in 0..per {
                    let iy = c / n;
                    let w = if 2 * iy + 1 != n { 2.0 } else { 1.0 };
                    let at = 2 * (j * per + c);
                    v += w * lengths[at].into();
                    free += w * lengths[at + 1].into();
                }
                out[k] = ColumnVolume {
                    volume_mm3: v * area,
                    volume_collision_free_mm3: free * area,
                    volume_accurate_mm3: None,
                };
            }
        }
        Ok(())
    })?;
    Ok(out)
}
