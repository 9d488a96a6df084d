//! Driver of `geaf_census` (`shaders/geaf.wgsl`): one workgroup per design reduces its region
//! poses (relative to the design's centre height) to a census; when the region is split over
//! several pose chunks, the chunk censuses are merged per design in chunk order as
//! [`GeafResult`]s, the accumulator every engine's census goes through.

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{GeafParams, MAX_WORKGROUPS_PER_DIM};
use super::super::pipelines::Pipelines;
use super::Variant;
use crate::accuracy::GeafResult;
use crate::design::RegionSpec;
use crate::error::EngineError;
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use crate::math::Vec3;
use bytemuck::Zeroable;
use rayon::prelude::*;
use std::mem::size_of;

/// The region poses of `spec` relative to the region centre (centre at the origin): the
/// shader adds the design's centre height, as [`crate::region::Region::new`] does.
fn relative_region(spec: &RegionSpec) -> Vec<Pose> {
    crate::region::poses_around(Vec3::zeros(), spec).collect()
}

/// A device census of `poses` region poses as an unfinished [`GeafResult`] (`geaf` holds the
/// sum of EAF over the poses that are neither unreachable nor singular, as
/// [`GeafResult::record`] accumulates it before [`GeafResult::finish`]).
///
/// Belongs in `accuracy.rs` as `GeafResult::from_counts` (not this module's file).
pub(in crate::gpu) fn census_from_counts(
    poses: usize,
    sum: f64,
    unreachable: usize,
    out_of_stroke: usize,
    singular: usize,
    stroke_excess: f64,
) -> GeafResult {
    GeafResult {
        geaf: sum,
        poses,
        unreachable,
        out_of_stroke,
        singular,
        stroke_excess,
    }
}

/// Fold the unfinished census `part` of further poses into `acc` (counts and sums add, the
/// stroke excess is the larger), as if its poses had been recorded into `acc` one by one.
///
/// Belongs in `accuracy.rs` as `GeafResult::merge(&mut self, other: &GeafResult)`.
pub(in crate::gpu) fn merge_census(acc: &mut GeafResult, part: &GeafResult) {
    acc.poses += part.poses;
    acc.geaf += part.geaf;
    acc.unreachable += part.unreachable;
    acc.out_of_stroke += part.out_of_stroke;
    acc.singular += part.singular;
    acc.stroke_excess = acc.stroke_excess.max(part.stroke_excess);
}

/// The region census of each (geometry, centre height) on the device.
pub(in crate::gpu) fn run<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    items: &[(Geometry, f64)],
    spec: &RegionSpec,
) -> Result<Vec<GeafResult>, EngineError> {
    let rel = relative_region(spec);
    let gp: Vec<V::Pose> = rel.iter().map(V::pose).collect();
    let gd: Vec<V::Design> = items.par_iter().map(|(g, z)| V::design(g, *z)).collect();
    let lim = ctx.limits.binding;
    let dsize = size_of::<V::Design>() as u64;
    let psize = size_of::<V::Pose>() as u64;
    let csize = size_of::<V::Census>() as u64;
    let np = ((lim / psize) as usize).min(rel.len()).max(1);
    let nd = ((lim / dsize).min(lim / csize) as usize)
        .min((MAX_WORKGROUPS_PER_DIM as usize) * (MAX_WORKGROUPS_PER_DIM as usize))
        .max(1);
    let mut acc: Vec<GeafResult> = vec![GeafResult::empty(); items.len()];
    if items.is_empty() || rel.is_empty() {
        return Ok(acc.into_iter().map(|a| a.finish()).collect());
    }
    let pipe = &pipes.geaf;
    ctx.op(|| {
        for p0 in (0..rel.len()).step_by(np) {
            let npc = np.min(rel.len() - p0);
            let posebuf = ctx.upload("region", bytemuck::cast_slice(&gp[p0..p0 + npc]))?;
            for d0 in (0..items.len()).step_by(nd) {
                let ndc = nd.min(items.len() - d0);
                let params = GeafParams {
                    n_designs: ndc as u32,
                    n_poses: npc as u32,
                    ..Zeroable::zeroed()
                };
                let pbuf = ctx.uniform("geaf params", &params)?;
                let dbuf = ctx.upload("designs", bytemuck::cast_slice(&gd[d0..d0 + ndc]))?;
                let census_bytes = ndc as u64 * csize;
                let cbuf = ctx.storage("census", census_bytes)?;
                let bg = pipe.bind_group(
                    &ctx.device,
                    &[
                        (&pbuf, bytes_of_n::<GeafParams>(1)),
                        (&dbuf, ndc as u64 * dsize),
                        (&posebuf, npc as u64 * psize),
                        (&cbuf, census_bytes),
                    ],
                );
                let mut enc = ctx.encoder();
                ctx.pass(&mut enc, &pipe.pipeline, &bg, ndc as u64, true, true)?;
                let bytes = ctx.read_back(enc, &[(&cbuf, census_bytes)])?;
                let cs: Vec<V::Census> = bytemuck::pod_collect_to_vec(&bytes[0]);
                for (a, c) in acc[d0..d0 + ndc].iter_mut().zip(&cs) {
                    let (sum, excess, unreachable, oos, singular) = V::census(c);
                    let part = census_from_counts(npc, sum, unreachable, oos, singular, excess);
                    merge_census(a, &part);
                }
            }
        }
        Ok(())
    })?;
    Ok(acc.into_iter().map(|a| a.finish()).collect())
}
