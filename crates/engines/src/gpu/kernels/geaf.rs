//! Driver of `geaf_census` (`shaders/geaf.wgsl`): one workgroup per design reduces its region
//! poses (relative to the design's centre height) to a census and its smallest link
//! clearances; when the region is split over several pose chunks, the chunk censuses are
//! merged per design in chunk order as [`GeafResult`]s (the accumulator every engine's census
//! goes through) and the clearances as a [`RegionLinkClearance`] (pose indices offset by the
//! chunk).
//!
//! Poses whose singularity verdict the device leaves open (`layout::STATUS_UNDECIDED`, rare)
//! arrive in a list of (design, pose) and are evaluated here in f64 by the reference
//! determinant path and recorded into their design's census; a design whose entries did not
//! fit the list is recomputed entirely on the host.

use super::super::buffers::{bytes_of_n, PendingRead};
use super::super::context::GpuContext;
use super::super::layout::gen_bands;
use super::super::layout::{
    GeafParams, MAX_WORKGROUPS_PER_DIM, UNDECIDED_MIN_CAPACITY, UNDECIDED_PER_POSE,
};
use super::super::pipelines::Pipelines;
use super::Variant;
use crate::engine::Precision;
use hsm_model::accuracy::{eaf, EafMethod, GeafResult};
use hsm_model::collision::{region_link_clearance, Clearance, RegionLinkClearance};
use hsm_model::design::RegionSpec;
use hsm_model::error::EngineError;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::math::Vec3;
use hsm_model::region::{region_pose_of_half, Region};
use rayon::prelude::*;
use std::mem::size_of;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What the device measured for one design over one pose chunk, in host terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::gpu) struct DeviceCensus {
    /// Sum of EAF over the counted poses that are not singular.
    pub sum: f64,
    pub stroke_excess: f64,
    pub unreachable: usize,
    pub out_of_stroke: usize,
    pub singular: usize,
    /// Poses left to the host (in none of the counts above).
    pub undecided: usize,
    /// Smallest link-to-rail distance and (pose in the chunk, link chain, rail chain); None
    /// when no pose of the chunk is reachable.
    pub link_rail: f64,
    pub link_rail_at: Option<(usize, usize, usize)>,
    /// Smallest link-to-link distance and (pose in the chunk, first, second chain).
    pub link_link: f64,
    pub link_link_at: Option<(usize, usize, usize)>,
}

/// Host evaluations of the undecided poses (counted over the engine's life; tests read it to
/// see that the host path ran).
static HOST_RESOLVED: AtomicUsize = AtomicUsize::new(0);
/// Designs whose census was recomputed on the host because the undecided list overflowed.
static HOST_RECOMPUTED: AtomicUsize = AtomicUsize::new(0);

/// Designs whose link verdict was taken from f64 clearances on the host.
static HOST_LINKS: AtomicUsize = AtomicUsize::new(0);

/// (undecided census poses evaluated on the host, designs recomputed on the host after an
/// overflow, designs whose link clearances were measured on the host) so far in this process.
pub(in crate::gpu) fn host_counts() -> (usize, usize, usize) {
    (
        HOST_RESOLVED.load(Ordering::Relaxed),
        HOST_RECOMPUTED.load(Ordering::Relaxed),
        HOST_LINKS.load(Ordering::Relaxed),
    )
}

/// The link clearances a design's link verdict is taken from: the device's, or, where the
/// smaller is within the device's band of `limit` (the static band of [`gen_bands`] times
/// `size` = r_a + lambda_max, the size of the machine), the f64 host's over the reference's
/// region ([`region_link_clearance`]) of the design's `geometry` (built only then), so that
/// the verdict is the host's.
pub(in crate::gpu) fn decided_links(
    device: RegionLinkClearance,
    limit: f64,
    precision: Precision,
    size: f64,
    geometry: impl FnOnce() -> Geometry,
    spec: &RegionSpec,
) -> RegionLinkClearance {
    let d = device.link_rail.distance.min(device.link_link.distance);
    if (d - limit).abs() > gen_bands(precision).1 * size {
        return device;
    }
    HOST_LINKS.fetch_add(1, Ordering::Relaxed);
    let g = geometry();
    Region::new(&g, spec).map_or(device, |r| region_link_clearance(&g, &r))
}

/// The poses of the mirror half of `spec`'s region ([`hsm_model::region::MIRROR_HALF`]) relative to
/// the region centre (centre at the origin), each with the number of region poses it stands
/// for: the shader adds the design's centre height, as [`hsm_model::region::Region::new`] does, and
/// counts each pose that many times. The centre's poses (1 each) come first.
pub(in crate::gpu) fn relative_region(spec: &RegionSpec) -> Vec<(Pose, usize)> {
    hsm_model::region::mirror_half_poses(Vec3::zeros(), spec)
}

/// How many of the `npc` poses of the chunk from half pose `p0` on stand for themselves (the
/// first ones; the others each stand for two): `GeafParams::single_poses`.
pub(in crate::gpu) fn single_poses(rel: &[(Pose, usize)], p0: usize, npc: usize) -> usize {
    rel[p0..p0 + npc]
        .iter()
        .take_while(|(_, w)| *w == 1)
        .count()
}

/// Region pose `rel` of a design centred at height `z` (the reference's f64 pose).
fn absolute(rel: &Pose, z: f64) -> Pose {
    let mut p = *rel;
    p.position.z += z;
    p
}

/// Keep the smaller clearance (strictly smaller replaces: chunks come in pose order, so ties
/// keep the smaller pose index).
fn keep(
    best: &mut Clearance,
    best_pose: &mut usize,
    distance: f64,
    at: Option<(usize, usize, usize)>,
    p0: usize,
) {
    if let Some((pose, first, second)) = at {
        if distance < best.distance {
            *best = Clearance {
                distance,
                first,
                second,
            };
            *best_pose = p0 + pose;
        }
    }
}

/// Where the census's designs come from: uploaded from the host ([`run`]) or generated on the
/// device (`super::generate`).
pub(in crate::gpu) trait CensusDesigns: Sync {
    /// Designs.
    fn len(&self) -> usize;
    /// Most designs per dispatch the source allows (beyond the census's own limits).
    fn max_chunk(&self) -> usize;
    /// Encode into `enc` what puts designs [d0, d0 + n) into a buffer of [`Variant::Design`]
    /// and return it (bound as the census's `designs`), whether a pass was encoded, and the
    /// buffers to read back with the census (`first`: the first pose chunk).
    #[allow(clippy::type_complexity)]
    fn encode(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        d0: usize,
        n: usize,
        first: bool,
    ) -> Result<(wgpu::Buffer, bool, Vec<(wgpu::Buffer, u64)>), EngineError>;
    /// The bytes of the extra reads of the chunk at `d0`.
    fn take(&mut self, d0: usize, bytes: &[Vec<u8>]) -> Result<(), EngineError>;
    /// The f64 geometry and centre height of design `i` (the host's evaluation of undecided
    /// poses); only asked for designs the census measured.
    fn host(&self, i: usize) -> (Geometry, f64);
    /// Whether the designs are ones with many undecided poses (those a reduction left to the
    /// host): the undecided list then has room for every pose, so that no design is recomputed
    /// entirely on the host for want of it.
    fn dense_undecided(&self) -> bool {
        false
    }
}

/// Designs built on the host: (geometry, centre height) uploaded per chunk.
struct HostDesigns<'a, V: Variant> {
    ctx: &'a GpuContext,
    items: &'a [(Geometry, f64)],
    gd: Vec<V::Design>,
}

impl<V: Variant> CensusDesigns for HostDesigns<'_, V> {
    fn len(&self) -> usize {
        self.items.len()
    }
    fn max_chunk(&self) -> usize {
        usize::MAX
    }
    fn encode(
        &mut self,
        _enc: &mut wgpu::CommandEncoder,
        d0: usize,
        n: usize,
        _first: bool,
    ) -> Result<(wgpu::Buffer, bool, Vec<(wgpu::Buffer, u64)>), EngineError> {
        let b = self
            .ctx
            .upload("designs", bytemuck::cast_slice(&self.gd[d0..d0 + n]))?;
        Ok((b, false, Vec::new()))
    }
    fn take(&mut self, _d0: usize, _bytes: &[Vec<u8>]) -> Result<(), EngineError> {
        Ok(())
    }
    fn host(&self, i: usize) -> (Geometry, f64) {
        self.items[i]
    }
}

/// The region census and link clearances of each (geometry, centre height) on the device.
pub(in crate::gpu) fn run<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    items: &[(Geometry, f64)],
    spec: &RegionSpec,
) -> Result<Vec<(GeafResult, RegionLinkClearance)>, EngineError> {
    let gd: Vec<V::Design> = items.par_iter().map(|(g, z)| V::design(g, *z)).collect();
    let mut src = HostDesigns::<V> { ctx, items, gd };
    census::<V>(ctx, pipes, &mut src, spec)
}

/// The output buffers of one census pass.
pub(in crate::gpu) struct CensusOut {
    pub census: wgpu::Buffer,
    pub census_bytes: u64,
    /// The undecided list's counter and entries.
    pub count: wgpu::Buffer,
    pub list: wgpu::Buffer,
    pub list_bytes: u64,
}

/// Encode the census of `designs` (buffer, count) over `poses` (buffer, count, how many of the
/// first stand for themselves: [`single_poses`]) into `enc`, with an undecided list of
/// `capacity` entries (`first`: the pass opens the timed span).
pub(in crate::gpu) fn encode_census<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    enc: &mut wgpu::CommandEncoder,
    designs: (&wgpu::Buffer, usize),
    poses: (&wgpu::Buffer, usize, usize),
    capacity: u64,
    first: bool,
) -> Result<CensusOut, EngineError> {
    let (dbuf, ndc) = designs;
    let (posebuf, npc, single) = poses;
    let params = GeafParams {
        n_designs: ndc as u32,
        n_poses: npc as u32,
        undecided_capacity: capacity as u32,
        single_poses: single as u32,
    };
    let pbuf = ctx.uniform("geaf params", &params)?;
    let census_bytes = bytes_of_n::<V::Census>(ndc);
    let cbuf = ctx.storage("census", census_bytes)?;
    let count_bytes = bytes_of_n::<u32>(1);
    let nbuf = ctx.upload("undecided count", bytemuck::bytes_of(&0u32))?;
    let list_bytes = capacity * bytes_of_n::<[u32; 2]>(1);
    let lbuf = ctx.storage("undecided", list_bytes)?;
    let pipe = &pipes.geaf;
    let bg = pipe.bind_group(
        &ctx.device,
        &[
            (&pbuf, bytes_of_n::<GeafParams>(1)),
            (dbuf, bytes_of_n::<V::Design>(ndc)),
            (posebuf, bytes_of_n::<V::Pose>(npc)),
            (&cbuf, census_bytes),
            (&nbuf, count_bytes),
            (&lbuf, list_bytes),
        ],
    );
    ctx.pass(enc, &pipe.pipeline, &bg, ndc as u64, first, true)?;
    Ok(CensusOut {
        census: cbuf,
        census_bytes,
        count: nbuf,
        list: lbuf,
        list_bytes,
    })
}

/// Staging roles of the two read-backs in flight.
const STAGING: [&str; 2] = ["staging a", "staging b"];

/// The census being merged, per design.
struct Merged {
    acc: Vec<GeafResult>,
    links: Vec<RegionLinkClearance>,
    /// Designs that lost undecided entries to the list's capacity.
    overflowed: Vec<bool>,
}

/// Absorb the read-back of one chunk (designs [d0, d0 + ndc), poses [p0, p0 + npc)): the
/// source's extra reads, the census, and the undecided poses evaluated on the host.
#[allow(clippy::too_many_arguments)]
fn absorb<V: Variant>(
    src: &mut dyn CensusDesigns,
    rel: &[(Pose, usize)],
    p0: usize,
    npc: usize,
    d0: usize,
    ndc: usize,
    capacity: u64,
    bytes: &[Vec<u8>],
    state: &mut Merged,
) -> Result<(), EngineError> {
    let entry = bytes_of_n::<[u32; 2]>(1);
    src.take(d0, &bytes[3..])?;
    let src = &*src;
    let cs: Vec<V::Census> = bytemuck::pod_collect_to_vec(&bytes[0]);
    let count: u32 = bytemuck::pod_read_unaligned(&bytes[1][..4]);
    let listed = (count as usize).min(capacity as usize);
    let list: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(&bytes[2][..listed * entry as usize]);
    let dcs: Vec<DeviceCensus> = cs.iter().map(V::census).collect();
    // Listed entries per design: a design with fewer than it left undecided lost some to the
    // capacity and is recomputed on the host.
    let mut per_design = vec![0usize; ndc];
    for [di, _] in &list {
        per_design[*di as usize] += 1;
    }
    let resolved: Vec<(usize, usize, hsm_model::accuracy::EafSample)> = list
        .par_iter()
        .filter(|[di, _]| per_design[*di as usize] == dcs[*di as usize].undecided)
        .map(|&[di, p]| {
            let (g, z) = src.host(d0 + di as usize);
            let (rp, times) = &rel[p0 + p as usize];
            let pose = absolute(rp, z);
            (di as usize, *times, eaf(&g, &pose, EafMethod::Determinant))
        })
        .collect();
    HOST_RESOLVED.fetch_add(resolved.len(), Ordering::Relaxed);
    // Region poses the chunk stands for, and those its undecided poses stand for per design.
    let chunk_poses: usize = rel[p0..p0 + npc].iter().map(|(_, w)| w).sum();
    let mut undecided_poses = vec![0usize; ndc];
    for (k, times, _) in &resolved {
        undecided_poses[*k] += times;
    }
    for (k, dc) in dcs.iter().enumerate() {
        let at = d0 + k;
        if per_design[k] != dc.undecided {
            state.overflowed[at] = true;
        }
        let part = GeafResult::from_counts(
            chunk_poses - undecided_poses[k],
            dc.sum,
            dc.unreachable,
            dc.out_of_stroke,
            dc.singular,
            dc.stroke_excess,
        );
        state.acc[at].merge(&part);
        let l = &mut state.links[at];
        keep(
            &mut l.link_rail,
            &mut l.link_rail_pose,
            dc.link_rail,
            dc.link_rail_at,
            p0,
        );
        keep(
            &mut l.link_link,
            &mut l.link_link_pose,
            dc.link_link,
            dc.link_link_at,
            p0,
        );
    }
    // In list order per design (the census of a design does not depend on it up to the
    // rounding of the EAF sum).
    for (k, times, s) in &resolved {
        state.acc[d0 + k].add_times(*times, s, src.host(d0 + k).0.lambda_max);
    }
    Ok(())
}

/// Only `src`'s own passes over all its designs, `nd` per dispatch, with its extra read-backs
/// (a generating source's designs and static verdicts), and no census; under the engine's
/// serial lock.
pub(in crate::gpu) fn make_designs(
    ctx: &GpuContext,
    src: &mut dyn CensusDesigns,
    nd: usize,
) -> Result<(), EngineError> {
    let n_items = src.len();
    ctx.op(|| {
        for d0 in (0..n_items).step_by(nd) {
            let ndc = nd.min(n_items - d0);
            let mut enc = ctx.encoder();
            let (_, _, reads) = src.encode(&mut enc, d0, ndc, true)?;
            let r: Vec<(&wgpu::Buffer, u64)> = reads.iter().map(|(b, n)| (b, *n)).collect();
            let bytes = ctx.read_back(enc, &r)?;
            src.take(d0, &bytes)?;
        }
        Ok(())
    })
}

/// The region census and link clearances of each design of `src` (a design the census does
/// not measure gets an empty census).
pub(in crate::gpu) fn census<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    src: &mut dyn CensusDesigns,
    spec: &RegionSpec,
) -> Result<Vec<(GeafResult, RegionLinkClearance)>, EngineError> {
    let rel = relative_region(spec);
    let gp: Vec<V::Pose> = rel.iter().map(|(p, _)| V::pose(p)).collect();
    let nrot = spec.levels.pow(3);
    let n_items = src.len();
    let lim = ctx.limits.binding;
    let dsize = size_of::<V::Design>() as u64;
    let psize = size_of::<V::Pose>() as u64;
    let csize = size_of::<V::Census>() as u64;
    let entry = bytes_of_n::<[u32; 2]>(1);
    let np = ((lim / psize) as usize).min(rel.len()).max(1);
    let nd = ((lim / dsize).min(lim / csize) as usize)
        .min((MAX_WORKGROUPS_PER_DIM as usize) * (MAX_WORKGROUPS_PER_DIM as usize))
        .min(src.max_chunk())
        .max(1);
    let mut state = Merged {
        acc: vec![GeafResult::empty(); n_items],
        links: vec![RegionLinkClearance::NONE; n_items],
        overflowed: vec![false; n_items],
    };
    let finish = |acc: Vec<GeafResult>, links: Vec<RegionLinkClearance>| {
        acc.into_iter()
            .zip(links)
            .map(|(a, mut l)| {
                l.unreachable = a.unreachable;
                // Half poses as region poses.
                l.link_rail_pose = region_pose_of_half(l.link_rail_pose, nrot);
                l.link_link_pose = region_pose_of_half(l.link_link_pose, nrot);
                (a.finish(), l)
            })
            .collect()
    };
    if n_items == 0 || rel.is_empty() {
        // Nothing to measure, but a generating source still needs its designs made.
        if n_items > 0 {
            make_designs(ctx, src, nd)?;
        }
        return Ok(finish(state.acc, state.links));
    }
    ctx.op(|| {
        for p0 in (0..rel.len()).step_by(np) {
            let npc = np.min(rel.len() - p0);
            let posebuf = ctx.upload("region", bytemuck::cast_slice(&gp[p0..p0 + npc]))?;
            // Double-buffered: chunk k is submitted before chunk k - 1 is read back and
            // absorbed, so the device works while the host resolves and merges.
            let mut pending: Option<(PendingRead, usize, usize, u64)> = None;
            for (ci, d0) in (0..n_items).step_by(nd).enumerate() {
                let ndc = nd.min(n_items - d0);
                let mut enc = ctx.encoder();
                let (dbuf, generated, extra) = src.encode(&mut enc, d0, ndc, p0 == 0)?;
                let per_pose = if src.dense_undecided() {
                    1
                } else {
                    UNDECIDED_PER_POSE
                };
                let capacity = ((ndc * npc) as u64 / per_pose)
                    .max(UNDECIDED_MIN_CAPACITY)
                    .min(lim / entry)
                    .min(u32::MAX as u64);
                let out = encode_census::<V>(
                    ctx,
                    pipes,
                    &mut enc,
                    (&dbuf, ndc),
                    (&posebuf, npc, single_poses(&rel, p0, npc)),
                    capacity,
                    !generated,
                )?;
                let mut reads = vec![
                    (&out.census, out.census_bytes),
                    (&out.count, bytes_of_n::<u32>(1)),
                    (&out.list, out.list_bytes),
                ];
                reads.extend(extra.iter().map(|(b, n)| (b, *n)));
                let read = ctx.submit_read(enc, &reads, STAGING[ci % 2])?;
                if let Some((r, d0, ndc, capacity)) = pending.replace((read, d0, ndc, capacity)) {
                    let bytes = ctx.finish_read(r)?;
                    absorb::<V>(src, &rel, p0, npc, d0, ndc, capacity, &bytes, &mut state)?;
                }
            }
            if let Some((r, d0, ndc, capacity)) = pending.take() {
                let bytes = ctx.finish_read(r)?;
                absorb::<V>(src, &rel, p0, npc, d0, ndc, capacity, &bytes, &mut state)?;
            }
        }
        Ok(())
    })?;
    // Designs that lost undecided entries: the whole census on the host, in f64.
    let Merged {
        mut acc,
        links,
        overflowed,
    } = state;
    let redo: Vec<usize> = (0..n_items).filter(|&i| overflowed[i]).collect();
    HOST_RECOMPUTED.fetch_add(redo.len(), Ordering::Relaxed);
    let redone: Vec<(usize, GeafResult)> = redo
        .par_iter()
        .map(|&i| {
            let (g, z) = src.host(i);
            let mut c = GeafResult::empty();
            for (r, times) in &rel {
                c.add_times(
                    *times,
                    &eaf(&g, &absolute(r, z), EafMethod::Determinant),
                    g.lambda_max,
                );
            }
            (i, c)
        })
        .collect();
    for (i, c) in redone {
        acc[i] = c;
    }
    Ok(finish(acc, links))
}
