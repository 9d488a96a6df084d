//! Driver of `design_gen` (`shaders/design_gen.wgsl`): the designs of a [`LevelTable`] built on
//! the device, so the host sends O(levels) data, not O(designs), and builds no geometry.
//!
//! The host prepares each level of each free variable in f64 (its value, the sines and cosines
//! the geometry needs, since SPIR-V has no f64 trigonometry, and its bound verdict: a bound
//! depends on its variable alone). Per chunk of designs one pass generates the geometry, the
//! region centre height, the platform length and the static constraints into device buffers,
//! and the census (`geaf_census`, through [`super::geaf::census`]) runs on those buffers in the
//! same submission; only the census and the static verdicts come back.
//!
//! Verdicts stay the f64 host's: a static measure within the device's band of its limit, or a
//! level outside its bounds, has the design's static constraints computed on the host in f64
//! ([`static_violations`]); a design whose reach (has it a region?) is within the band is
//! assessed by the host-built path. Elsewhere the violations carry the device's values.

use super::super::buffers::bytes_of_n;
use super::super::context::GpuContext;
use super::super::layout::{
    GenParams, GEN_ARCH, GEN_BETWEEN, GEN_GAP, GEN_HAS_REGION, GEN_PAIR, GEN_REGION_UNSURE,
    GEN_STATIC_HOST, GEN_WG, MAX_WORKGROUPS_PER_DIM,
};
use super::super::pipelines::Pipelines;
use super::geaf::{census, decided_links, make_designs, CensusDesigns};
use super::Variant;
use crate::engine::{Assessment, Indexing, LevelTable};
use hsm_model::constraints::{static_violations, Measure, Quantity, Violation};
use hsm_model::design::{Design, Problem, Var};
use hsm_model::error::EngineError;
use hsm_model::geometry::{pair_and_side, Geometry};
use hsm_model::math::{Real, CHAINS};
use hsm_model::region::centre_height;
use rayon::prelude::*;
use std::marker::PhantomData;
use std::mem::size_of;
use std::ops::Range;

/// One level of one free variable as the generator takes it (f64, host terms).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(in crate::gpu) struct LevelValues {
    pub value: f64,
    pub c: f64,
    pub s: f64,
    pub extra: f64,
    pub bound_fail: bool,
    pub phi_c: [f64; CHAINS],
    pub phi_s: [f64; CHAINS],
}

/// What every design of a table shares (f64, host terms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::gpu) struct ConstValues {
    pub r_a: f64,
    pub lambda_max: f64,
    pub joint_spacing: f64,
    pub actuator_width: f64,
    pub height_fraction: f64,
    /// The link clearance limit (mm).
    pub link_limit: f64,
    pub theta_c: [f64; 3],
    pub theta_s: [f64; 3],
}

/// A design as the device generated it, in f64 host terms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceDesign {
    pub geometry: Geometry,
    /// Region centre height (0 without a region).
    pub centre_z: f64,
    pub platform_length: f64,
    /// Whether the census measures it.
    pub region: bool,
}

/// The static constraints of a generated design as the device measured them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceStatics {
    pub r0: f64,
    pub pair: f64,
    pub between: f64,
    pub gap: f64,
    /// The closest neighbouring rails (chains 0 to 5).
    pub gap_rails: [usize; 2],
    /// `layout::GEN_*` flags.
    pub flags: u32,
}

impl DeviceStatics {
    /// The static violations by the device's verdicts and values, in [`static_violations`]'s
    /// order (no bound is violated: those designs are the host's); `r_b` is the design's.
    fn violations(&self, r_b: f64, p: &Problem) -> Vec<Violation> {
        let mut v = Vec::new();
        if self.flags & GEN_ARCH != 0 {
            v.push(Violation::ArchitectureSingularity { r0: self.r0, r_b });
        }
        let min = p.limits.joint_spacing;
        if self.flags & GEN_PAIR != 0 {
            v.push(Violation::JointSpacing {
                chord: "pair",
                length: self.pair,
                min,
            });
        }
        if self.flags & GEN_BETWEEN != 0 {
            v.push(Violation::JointSpacing {
                chord: "between_pairs",
                length: self.between,
                min,
            });
        }
        if self.flags & GEN_GAP != 0 {
            v.push(Violation::ActuatorSpacing {
                rails: [self.gap_rails[0] + 1, self.gap_rails[1] + 1],
                gap: self.gap,
                min: p.limits.actuator_width,
            });
        }
        v
    }
}

/// Whether `value` of `var` holds both its bounds (the rule of [`Measure::holds`]).
fn within_bounds(p: &Problem, var: Var, value: Real) -> bool {
    let [lo, hi] = p.bounds.of(var);
    [
        (Quantity::BoundLow(var), lo),
        (Quantity::BoundHigh(var), hi),
    ]
    .into_iter()
    .all(|(quantity, limit)| {
        Measure {
            quantity,
            value,
            limit,
            unit: var.unit(),
            tolerance: 0.0,
            chains: None,
        }
        .holds()
    })
}

/// The generator's entry of `var` at `value` (file units; None: the base's value), computed
/// from the design the table builds, as [`Geometry::from_design`] and
/// [`hsm_model::constraints::joint_chords`] compute them.
fn level_values(p: &Problem, base: &Design, var: Var, value: Option<Real>) -> LevelValues {
    let mut d = *base;
    if let Some(x) = value {
        d.set(var, x);
    }
    let mut l = LevelValues {
        bound_fail: !within_bounds(p, var, d.get(var)),
        ..LevelValues::default()
    };
    match var {
        Var::H => {
            l.value = d.h;
            l.extra = (d.r_a * d.r_a - d.h * d.h / 4.0).sqrt();
        }
        Var::Beta => {
            l.value = d.beta;
            (l.s, l.c) = d.beta.sin_cos();
        }
        Var::Psi => {
            l.value = d.psi;
            (l.s, l.c) = (d.psi / 2.0).sin_cos();
            l.extra = (((120.0 as Real).to_radians() - d.psi) / 2.0).sin();
            for i in 0..CHAINS {
                let (k, s) = pair_and_side(i);
                let theta = (120.0 as Real).to_radians() * k as Real;
                let phi = theta + s * d.psi / 2.0;
                l.phi_c[i] = phi.cos();
                l.phi_s[i] = phi.sin();
            }
        }
        Var::L => l.value = d.l,
        Var::RB => l.value = d.r_b,
        Var::Alpha => {
            l.value = d.alpha;
            (l.s, l.c) = d.alpha.sin_cos();
        }
    }
    l
}

/// A storage buffer holding `data`, owned by the caller (outside the engine's buffer pool).
fn owned_storage(ctx: &GpuContext, label: &'static str, data: &[u8]) -> wgpu::Buffer {
    use wgpu::util::DeviceExt;
    ctx.device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: data,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        })
}

fn consts(p: &Problem, base: &Design) -> ConstValues {
    let theta = |k: usize| ((120.0 as Real).to_radians() * k as Real).sin_cos();
    ConstValues {
        r_a: base.r_a,
        lambda_max: base.lambda_max,
        joint_spacing: p.limits.joint_spacing,
        actuator_width: p.limits.actuator_width,
        height_fraction: p.region.height_fraction,
        link_limit: p.limits.link_clearance,
        theta_c: [0, 1, 2].map(|k| theta(k).1),
        theta_s: [0, 1, 2].map(|k| theta(k).0),
    }
}

/// `a[v / 4][v % 4]` of the uniform's per-variable tables.
fn packed(values: [u32; 6]) -> [[u32; 4]; 2] {
    let mut out = [[0u32; 4]; 2];
    for (v, x) in values.into_iter().enumerate() {
        out[v / 4][v % 4] = x;
    }
    out
}

/// Whether the device can generate `range` of `table`: list indices and level counts in u32.
pub(in crate::gpu) fn supported(table: &LevelTable, range: &Range<u64>) -> bool {
    let small = table.levels.iter().all(|l| l.len() < u32::MAX as usize);
    small && (table.indexing != Indexing::List || range.end <= u32::MAX as u64)
}

/// The generating source of the census: the table on the device, one generator pass per
/// chunk before the census pass; the static verdicts read back with the census.
pub(super) struct Generated<'a, V: Variant> {
    ctx: &'a GpuContext,
    pipes: &'a Pipelines,
    p: &'a Problem,
    table: &'a LevelTable,
    first: u64,
    n: usize,
    pub(super) consts: wgpu::Buffer,
    levels: wgpu::Buffer,
    levels_bytes: u64,
    offset: [u32; 6],
    count: [u32; 6],
    axis: [u32; 6],
    n_axes: u32,
    statics: Vec<DeviceStatics>,
    designs: Option<Vec<DeviceDesign>>,
    /// [`CensusDesigns::dense_undecided`].
    dense: bool,
    _v: PhantomData<fn() -> V>,
}

impl<'a, V: Variant> Generated<'a, V> {
    pub(super) fn new(
        ctx: &'a GpuContext,
        pipes: &'a Pipelines,
        p: &'a Problem,
        table: &'a LevelTable,
        range: &Range<u64>,
        keep_designs: bool,
    ) -> Result<Self, EngineError> {
        let base = &table.base;
        let mut levels: Vec<V::Level> = Vec::new();
        let mut offset = [0u32; 6];
        let mut count = [0u32; 6];
        for var in Var::ALL {
            let v = var.index();
            offset[v] = levels.len() as u32;
            let l = &table.levels[v];
            if l.is_empty() {
                levels.push(V::level(&level_values(p, base, var, None)));
            } else {
                levels.extend(
                    l.iter()
                        .map(|x| V::level(&level_values(p, base, var, Some(*x)))),
                );
            }
            count[v] = (levels.len() as u32) - offset[v];
        }
        let mut axis = [0u32; 6];
        let mut n_axes = 0;
        if let Indexing::Grid(order) = &table.indexing {
            for (k, var) in order.iter().rev().enumerate() {
                axis[k] = var.index() as u32;
            }
            n_axes = order.len() as u32;
        }
        let levels_bytes = bytes_of_n::<V::Level>(levels.len());
        let n = (range.end - range.start) as usize;
        Ok(Generated {
            ctx,
            pipes,
            p,
            table,
            first: range.start,
            n,
            // Owned by this source, not pooled: it is filled before the census takes the
            // engine's serial lock, and a pooled buffer could be refilled by a concurrent call
            // in between.
            consts: owned_storage(
                ctx,
                "gen consts",
                bytemuck::bytes_of(&V::consts(&consts(p, base))),
            ),
            levels: owned_storage(ctx, "gen levels", bytemuck::cast_slice(&levels)),
            levels_bytes,
            offset,
            count,
            axis,
            n_axes,
            statics: vec![
                DeviceStatics {
                    r0: 0.0,
                    pair: 0.0,
                    between: 0.0,
                    gap: 0.0,
                    gap_rails: [0, 0],
                    flags: GEN_REGION_UNSURE,
                };
                n
            ],
            designs: keep_designs.then(Vec::new),
            dense: false,
            _v: PhantomData,
        })
    }
}

/// The buffers one generator pass fills: the designs, their static verdicts, and the uniform
/// it ran with (the reduction binds the last two).
pub(super) struct GenPass {
    pub(super) designs: wgpu::Buffer,
    pub(super) statics: wgpu::Buffer,
    pub(super) params: wgpu::Buffer,
}

impl<V: Variant> Generated<'_, V> {
    /// Encode the generator pass of designs [d0, d0 + n) into `enc`.
    pub(super) fn encode_pass(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        d0: usize,
        n: usize,
    ) -> Result<GenPass, EngineError> {
        let ctx = self.ctx;
        let k0 = self.first + d0 as u64;
        let list = self.table.indexing == Indexing::List;
        let start = if list {
            [0u32; 6]
        } else {
            self.table.level_indices(k0).map(|x| x as u32)
        };
        let params = GenParams {
            n: n as u32,
            list: list as u32,
            n_axes: self.n_axes,
            first: if list { k0 as u32 } else { 0 },
            offset: packed(self.offset),
            count: packed(self.count),
            start: packed(start),
            axis: packed(self.axis),
        };
        let pbuf = ctx.uniform("gen params", &params)?;
        let dbytes = bytes_of_n::<V::Design>(n);
        let sbytes = bytes_of_n::<V::Statics>(n);
        let dbuf = ctx.storage("gen designs", dbytes)?;
        let sbuf = ctx.storage("gen statics", sbytes)?;
        let pipe = &self.pipes.design_gen;
        let bg = pipe.bind_group(
            &ctx.device,
            &[
                (&pbuf, bytes_of_n::<GenParams>(1)),
                (&self.consts, bytes_of_n::<V::Consts>(1)),
                (&self.levels, self.levels_bytes),
                (&dbuf, dbytes),
                (&sbuf, sbytes),
            ],
        );
        ctx.pass(
            enc,
            &pipe.pipeline,
            &bg,
            (n as u64).div_ceil(GEN_WG as u64),
            true,
            false,
        )?;
        Ok(GenPass {
            designs: dbuf,
            statics: sbuf,
            params: pbuf,
        })
    }
}

impl<V: Variant> CensusDesigns for Generated<'_, V> {
    fn len(&self) -> usize {
        self.n
    }

    fn max_chunk(&self) -> usize {
        let lim = self.ctx.limits.binding;
        let per = lim / (size_of::<V::Statics>() as u64).max(size_of::<V::Design>() as u64);
        (per as usize)
            .min(MAX_WORKGROUPS_PER_DIM as usize * MAX_WORKGROUPS_PER_DIM as usize)
            .max(1)
    }

    fn encode(
        &mut self,
        enc: &mut wgpu::CommandEncoder,
        d0: usize,
        n: usize,
        first: bool,
    ) -> Result<(wgpu::Buffer, bool, Vec<(wgpu::Buffer, u64)>), EngineError> {
        let pass = self.encode_pass(enc, d0, n)?;
        let mut reads = Vec::new();
        if first {
            reads.push((pass.statics, bytes_of_n::<V::Statics>(n)));
            if self.designs.is_some() {
                reads.push((pass.designs.clone(), bytes_of_n::<V::Design>(n)));
            }
        }
        Ok((pass.designs, true, reads))
    }

    fn take(&mut self, d0: usize, bytes: &[Vec<u8>]) -> Result<(), EngineError> {
        if let Some(b) = bytes.first() {
            let s: Vec<V::Statics> = bytemuck::pod_collect_to_vec(b);
            for (k, x) in s.iter().enumerate() {
                self.statics[d0 + k] = V::statics(x);
            }
        }
        if let (Some(ds), Some(b)) = (&mut self.designs, bytes.get(1)) {
            let d: Vec<V::Design> = bytemuck::pod_collect_to_vec(b);
            ds.extend(d.iter().map(V::design_back));
        }
        Ok(())
    }

    fn dense_undecided(&self) -> bool {
        self.dense
    }

    fn host(&self, i: usize) -> (Geometry, f64) {
        let d = self.table.design(self.first + i as u64);
        let g = Geometry::from_design(&d);
        let z = g
            .z_limits()
            .map_or(0.0, |z| centre_height(z, &self.p.region));
        (g, z)
    }
}

/// The designs `range` of `table` as the device generates them, with their static verdicts
/// (no census): the test of the generator against the host's geometry and constraints.
pub(in crate::gpu) fn generate<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    p: &Problem,
    table: &LevelTable,
    range: Range<u64>,
) -> Result<Vec<(DeviceDesign, DeviceStatics)>, EngineError> {
    let mut src = Generated::<V>::new(ctx, pipes, p, table, &range, true)?;
    let nd = src.max_chunk();
    make_designs(ctx, &mut src, nd)?;
    let designs = src.designs.take().unwrap_or_default();
    Ok(designs.into_iter().zip(src.statics).collect())
}

/// The host-built assessment path ([`crate::engine::Engine::assess`] on listed designs).
pub(in crate::gpu) type HostBuilt<'a> =
    dyn Fn(&[Design]) -> Result<Vec<Assessment>, EngineError> + 'a;

/// The assessments of designs `range` of `table`, generated on the device; `host_built`
/// assesses designs on the host-built path (those whose region the device leaves open);
/// `dense`: [`CensusDesigns::dense_undecided`].
pub(in crate::gpu) fn assess<V: Variant>(
    ctx: &GpuContext,
    pipes: &Pipelines,
    p: &Problem,
    table: &LevelTable,
    range: Range<u64>,
    host_built: &HostBuilt,
    dense: bool,
) -> Result<Vec<Assessment>, EngineError> {
    let mut src = Generated::<V>::new(ctx, pipes, p, table, &range, false)?;
    src.dense = dense;
    let measured = census::<V>(ctx, pipes, &mut src, &p.region)?;
    let first = range.start;
    let statics = &src.statics;
    let rb = Var::RB.index();
    let out: Vec<Option<Assessment>> = (0..src.n)
        .into_par_iter()
        .map(|i| {
            let st = &statics[i];
            if st.flags & GEN_REGION_UNSURE != 0 {
                return None;
            }
            let k = first + i as u64;
            let violations = if st.flags & GEN_STATIC_HOST != 0 {
                let d = table.design(k);
                static_violations(&p.with_design(d), &Geometry::from_design(&d))
            } else if st.flags & (GEN_ARCH | GEN_PAIR | GEN_BETWEEN | GEN_GAP) != 0 {
                let r_b = match table.levels[rb].as_slice() {
                    [] => table.base.r_b,
                    l => l[table.level_indices(k)[rb]],
                };
                st.violations(r_b, p)
            } else {
                Vec::new()
            };
            let region = (st.flags & GEN_HAS_REGION != 0).then_some(&measured[i]);
            let limit = p.limits.link_clearance;
            Some(Assessment::from_parts(
                region.map(|(r, _)| *r),
                violations,
                || {
                    region.map(|(_, l)| {
                        let size = table.base.r_a + table.base.lambda_max;
                        let g = || Geometry::from_design(&table.design(k));
                        decided_links(*l, limit, V::PRECISION, size, g, &p.region)
                    })
                },
                limit,
            ))
        })
        .collect();
    let open: Vec<usize> = (0..out.len()).filter(|&i| out[i].is_none()).collect();
    let mut out = out;
    if !open.is_empty() {
        let designs: Vec<Design> = open
            .iter()
            .map(|&i| table.design(first + i as u64))
            .collect();
        for (i, a) in open.into_iter().zip(host_built(&designs)?) {
            out[i] = Some(a);
        }
    }
    out.into_iter()
        .map(|a| {
            a.ok_or_else(|| {
                EngineError::Device("the host-built path returned too few assessments".into())
            })
        })
        .collect()
}
