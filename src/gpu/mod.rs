//! The GPU engine: the model of MODEL.md in WGSL compute shaders (`shaders/`), run through wgpu.
//!
//! One [`GpuEngine`] holds the device, queue, pipelines and a pool of buffers that grow and are
//! reused across calls. Work is cut into chunks under the adapter's real limits (storage binding
//! size, buffer size, 65535 workgroups per dimension, dispatched in 2-D), so any batch size
//! works; [`GpuOptions::max_binding_bytes`] forces small chunks (tests).
//!
//! * EAF over a grid or pairs: inverse kinematics, workspace flags and the determinant shortcut
//!   per sample, EAF and status read back.
//! * GEAF: one workgroup per design over its region poses, reduced on the device to a census
//!   (sum, unreachable, out of stroke, singular, stroke excess); the static constraints are
//!   evaluated on the host with [`static_violations`] and combined by
//!   [`Assessment::from_parts`], exactly as the reference does.
//! * Monte Carlo: the 48 errors of each trial are drawn with Philox4x32-10 in the shader (the
//!   stream of [`crate::philox`]), propagated through E (f64 on the host, f32 on the device) at
//!   every region pose and reduced on the device per block of [`layout::MC_BLOCK`] trials, then
//!   folded into per-pose sums in block order: the result does not depend on the chunk size.
//!
//! Precision: f32 by default; [`Precision::F64`] needs the adapter's `SHADER_F64` feature
//! (trigonometry is always done on the host, as SPIR-V has no f64 sin/cos). The Monte Carlo
//! kernel is always f32.

pub mod layout;

use crate::accuracy::{GeafResult, PoseStatus};
use crate::constraints::static_violations;
use crate::design::{Design, Problem, RegionSpec};
use crate::engine::{check_pairs, Assessment, EafValue, Engine, Precision};
use crate::error::{AnalysisError, EngineError};
use crate::geometry::Geometry;
use crate::kinematics::Pose;
use crate::math::{Mat6x48, Vec3};
use crate::montecarlo::{region_error_matrices, report_from_sums, McReport, McSums};
use crate::region::centre_height;
use bytemuck::{Pod, Zeroable};
use layout::{
    EafParams, GeafParams, McParams, PhiloxParams, EAF_WG, E_ENTRIES, MAX_WORKGROUPS_PER_DIM,
    MC_ACC_STRIDE, MC_BLOCK, MC_DRAW_WG, MC_MERGE_WG, MC_PARTIAL_STRIDE, MC_ROWS_WG, PHILOX_WG,
};
use rayon::prelude::*;
use serde::Serialize;
use std::num::NonZeroU64;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

/// How to create a [`GpuEngine`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct GpuOptions {
    /// Arithmetic precision of the EAF and GEAF kernels.
    pub precision: Precision,
    /// Accept a software adapter (DeviceType::Cpu, e.g. Mesa lavapipe). `--backend auto` wants
    /// hardware only; `--backend gpu` and the tests accept software.
    pub allow_software: bool,
    /// Cap on the bytes of any one storage binding (below the adapter's own limit), to force
    /// small chunks. `None`: the adapter's limits.
    pub max_binding_bytes: Option<u64>,
    /// Trials per Monte Carlo chunk (rounded up to a multiple of [`layout::MC_BLOCK`]). `None`:
    /// as many as the limits allow, at most 2^18.
    pub mc_trials_per_chunk: Option<u64>,
    /// Measure kernel time with timestamp queries when the adapter has `TIMESTAMP_QUERY`.
    pub timestamps: bool,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            precision: Precision::F32,
            allow_software: false,
            max_binding_bytes: None,
            mc_trials_per_chunk: None,
            timestamps: true,
        }
    }
}

/// What the engine runs on.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct AdapterDescription {
    pub name: String,
    /// "vulkan", "metal", "dx12", "gl", ...
    pub backend: String,
    pub driver: String,
    pub driver_info: String,
    /// "DiscreteGpu", "IntegratedGpu", "VirtualGpu", "Cpu" or "Other".
    pub device_type: String,
    /// Whether it is a software rasteriser (DeviceType::Cpu).
    pub software: bool,
}

impl std::fmt::Display for AdapterDescription {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}, {}", self.name, self.backend, self.device_type)?;
        if !self.driver.is_empty() {
            write!(f, ", driver {}", self.driver)?;
            if !self.driver_info.is_empty() {
                write!(f, " {}", self.driver_info)?;
            }
        }
        write!(f, ")")
    }
}

fn describe(info: &wgpu::AdapterInfo) -> AdapterDescription {
    AdapterDescription {
        name: info.name.clone(),
        backend: info.backend.to_string(),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
        device_type: format!("{:?}", info.device_type),
        software: info.device_type == wgpu::DeviceType::Cpu,
    }
}

/// The adapters wgpu can see (for diagnostics and `--backend auto` decisions).
pub fn list_adapters() -> Vec<AdapterDescription> {
    catch_unwind(|| {
        let instance = new_instance();
        pollster::block_on(instance.enumerate_adapters(backends()))
            .iter()
            .map(|a| describe(&a.get_info()))
            .collect()
    })
    .unwrap_or_default()
}

fn backends() -> wgpu::Backends {
    wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY)
}

fn new_instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends();
    wgpu::Instance::new(desc)
}

struct Pipelines {
    eaf_grid: wgpu::ComputePipeline,
    eaf_pairs: wgpu::ComputePipeline,
    geaf: wgpu::ComputePipeline,
    mc_draw: wgpu::ComputePipeline,
    mc_rows: wgpu::ComputePipeline,
    mc_merge: wgpu::ComputePipeline,
    philox: wgpu::ComputePipeline,
}

struct Timer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    period_ns: f64,
}

/// Pooled buffers by role, grown on demand.
#[derive(Default)]
struct Pool {
    buffers: Vec<(&'static str, wgpu::Buffer)>,
}

/// The smallest binding cap [`GpuOptions::max_binding_bytes`] can force: one Monte Carlo block
/// of error vectors (the largest unit that cannot be split).
pub const MIN_BINDING_BYTES: u64 = (MC_BLOCK as u64) * 48 * 4 + 4096;

/// The GPU engine (name "gpu"). Create once and reuse: the device, pipelines and buffers live
/// as long as the engine. Calls are serialised internally.
pub struct GpuEngine {
    options: GpuOptions,
    adapter: AdapterDescription,
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipes: Pipelines,
    timer: Option<Timer>,
    /// Effective largest storage binding (bytes).
    binding_limit: u64,
    /// Largest buffer (bytes).
    max_buffer: u64,
    serial: Mutex<()>,
    pool: Mutex<Pool>,
    uncaptured: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    last_kernel_ns: Mutex<Option<f64>>,
}

fn device_err(what: &str, e: impl std::fmt::Display) -> EngineError {
    EngineError::Device(format!("{what}: {e}"))
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

fn type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    }
}

fn backend_rank(b: wgpu::Backend) -> u32 {
    match b {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    }
}

/// One block of the 2-D dispatch covering `groups` workgroups.
fn dispatch_dims(groups: u64) -> Result<(u32, u32), EngineError> {
    let max = MAX_WORKGROUPS_PER_DIM as u64;
    let x = groups.clamp(1, max);
    let y = groups.div_ceil(x).max(1);
    if y > max {
        return Err(EngineError::Input(format!(
            "{groups} workgroups exceed one 2-D dispatch"
        )));
    }
    Ok((x as u32, y as u32))
}

/// Per-precision host types (the structs of [`layout`]).
trait Variant {
    type Design: Pod + Send + Sync;
    type Pose: Pod + Send + Sync;
    type Census: Pod;
    type Real: Pod;
    fn design(g: &Geometry, centre_z: f64) -> Self::Design;
    fn pose(p: &Pose) -> Self::Pose;
    fn census(c: &Self::Census) -> (f64, f64, usize, usize, usize);
    fn real(x: Self::Real) -> f64;
}

struct V32;
struct V64;

macro_rules! variant {
    ($v:ty, $m:ident) => {
        impl Variant for $v {
            type Design = layout::$m::GpuDesign;
            type Pose = layout::$m::GpuPose;
            type Census = layout::$m::GpuCensus;
            type Real = layout::$m::Real;
            fn design(g: &Geometry, centre_z: f64) -> Self::Design {
                layout::$m::GpuDesign::new(g, centre_z)
            }
            fn pose(p: &Pose) -> Self::Pose {
                layout::$m::GpuPose::new(p)
            }
            fn census(c: &Self::Census) -> (f64, f64, usize, usize, usize) {
                (
                    c.sum as f64,
                    c.stroke_excess as f64,
                    c.unreachable as usize,
                    c.out_of_stroke as usize,
                    c.singular as usize,
                )
            }
            fn real(x: Self::Real) -> f64 {
                x as f64
            }
        }
    };
}
variant!(V32, f32_layout);
variant!(V64, f64_layout);

/// The region poses of `spec` relative to the region centre (centre at the origin): the
/// shader adds the design's centre height, as [`crate::region::Region::new`] does.
fn relative_region(spec: &RegionSpec) -> Vec<Pose> {
    crate::region::poses_around(Vec3::zeros(), spec).collect()
}

fn status_of(code: u32) -> Result<PoseStatus, EngineError> {
    PoseStatus::from_code(code)
        .ok_or_else(|| EngineError::Device(format!("kernel returned an unknown status {code}")))
}

fn value(code: u32, eaf: f64) -> Result<EafValue, EngineError> {
    let status = status_of(code)?;
    let eaf = match status {
        PoseStatus::Unreachable | PoseStatus::Singular => f64::INFINITY,
        _ if eaf.is_finite() => eaf,
        _ => f64::INFINITY,
    };
    Ok(EafValue { status, eaf })
}

impl GpuEngine {
    /// Create the engine: pick an adapter (hardware first; software only when
    /// `allow_software`), create the device with the adapter's limits and compile the
    /// pipelines. Errors: [`EngineError::NoAdapter`], [`EngineError::Unsupported`] (f64 without
    /// `SHADER_F64`), [`EngineError::Device`].
    pub fn new(options: &GpuOptions) -> Result<GpuEngine, EngineError> {
        match catch_unwind(AssertUnwindSafe(|| Self::create(options))) {
            Ok(r) => r,
            Err(p) => Err(EngineError::Device(format!(
                "wgpu panicked while creating the device: {}",
                panic_message(p)
            ))),
        }
    }

    fn create(options: &GpuOptions) -> Result<GpuEngine, EngineError> {
        let instance = new_instance();
        let all = pollster::block_on(instance.enumerate_adapters(backends()));
        if all.is_empty() {
            return Err(EngineError::NoAdapter(
                "wgpu found no adapter (no Vulkan, Metal or DX12 driver?)".into(),
            ));
        }
        let seen: Vec<String> = all
            .iter()
            .map(|a| describe(&a.get_info()).to_string())
            .collect();
        let mut candidates: Vec<wgpu::Adapter> = all
            .into_iter()
            .filter(|a| options.allow_software || a.get_info().device_type != wgpu::DeviceType::Cpu)
            .collect();
        if candidates.is_empty() {
            return Err(EngineError::NoAdapter(format!(
                "only software adapters found ({}); allow them with --backend gpu",
                seen.join("; ")
            )));
        }
        let wants_f64 = options.precision == Precision::F64;
        candidates.sort_by_key(|a| {
            let info = a.get_info();
            let f64_missing = wants_f64 && !a.features().contains(wgpu::Features::SHADER_F64);
            (
                f64_missing as u32,
                type_rank(info.device_type),
                backend_rank(info.backend),
            )
        });
        let adapter = candidates.swap_remove(0);
        let info = adapter.get_info();
        let description = describe(&info);
        let mut features = wgpu::Features::empty();
        if wants_f64 {
            if !adapter.features().contains(wgpu::Features::SHADER_F64) {
                return Err(EngineError::Unsupported {
                    engine: "gpu".into(),
                    what: format!(
                        "f64 precision on {description}: the adapter lacks the SHADER_F64 feature"
                    ),
                });
            }
            features |= wgpu::Features::SHADER_F64;
        }
        let timestamps =
            options.timestamps && adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        if timestamps {
            features |= wgpu::Features::TIMESTAMP_QUERY;
        }
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("hsm-gpu"),
            required_features: features,
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| device_err(&format!("cannot open {description}"), e))?;

        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = lost_sink.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });

        let precision = options.precision;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = |k: layout::Kernel| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(k.entry_points()[0]),
                source: wgpu::ShaderSource::Wgsl(k.source(precision).into()),
            })
        };
        let pipe = |m: &wgpu::ShaderModule, entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: m,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let eaf = module(layout::Kernel::Eaf);
        let geaf = module(layout::Kernel::Geaf);
        let mc = module(layout::Kernel::MonteCarlo);
        let philox = module(layout::Kernel::Philox);
        let pipes = Pipelines {
            eaf_grid: pipe(&eaf, "eaf_grid"),
            eaf_pairs: pipe(&eaf, "eaf_pairs"),
            geaf: pipe(&geaf, "geaf_census"),
            mc_draw: pipe(&mc, "mc_draw"),
            mc_rows: pipe(&mc, "mc_rows"),
            mc_merge: pipe(&mc, "mc_merge"),
            philox: pipe(&philox, "philox_blocks"),
        };
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(device_err("cannot build the compute pipelines", e));
        }
        let timer = timestamps.then(|| Timer {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("kernel time"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period() as f64,
        });
        let max_buffer = limits.max_buffer_size;
        let mut binding_limit = (limits.max_storage_buffer_binding_size as u64).min(max_buffer);
        if let Some(cap) = options.max_binding_bytes {
            binding_limit = binding_limit.min(cap.max(MIN_BINDING_BYTES));
        }
        // Keep bindings a multiple of 256 bytes (any element size divides into it cleanly).
        binding_limit -= binding_limit % 256;
        Ok(GpuEngine {
            options: options.clone(),
            adapter: description,
            device,
            queue,
            pipes,
            timer,
            binding_limit,
            max_buffer,
            serial: Mutex::new(()),
            pool: Mutex::new(Pool::default()),
            uncaptured,
            lost,
            last_kernel_ns: Mutex::new(None),
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterDescription {
        &self.adapter
    }

    /// The options the engine was created with.
    pub fn options(&self) -> &GpuOptions {
        &self.options
    }

    /// The largest storage binding the engine uses per chunk (bytes).
    pub fn binding_limit(&self) -> u64 {
        self.binding_limit
    }

    /// Device time of the kernels of the last call (seconds), where the adapter has
    /// timestamp queries.
    pub fn last_kernel_seconds(&self) -> Option<f64> {
        self.last_kernel_ns
            .lock()
            .ok()
            .and_then(|t| *t)
            .map(|ns| ns * 1e-9)
    }

    /// Philox4x32-10 blocks computed by the shader (the test of bit-identity with
    /// [`crate::philox`]): block i is counter (trial, draw block) with
    /// trial = first_trial + i / [`layout::DRAW_BLOCKS`], draw block i % DRAW_BLOCKS.
    pub fn philox_blocks(
        &self,
        seed: u64,
        first_trial: u64,
        count: usize,
    ) -> Result<Vec<[u32; 4]>, EngineError> {
        self.op(|| {
            let per = (self.binding_limit / 16) as usize;
            let per = per - per % layout::DRAW_BLOCKS as usize;
            let mut out = Vec::with_capacity(count);
            let mut i0 = 0usize;
            while i0 < count {
                let n = per.min(count - i0);
                let trial = first_trial + (i0 / layout::DRAW_BLOCKS as usize) as u64;
                let params = PhiloxParams {
                    seed_lo: seed as u32,
                    seed_hi: (seed >> 32) as u32,
                    trial_lo: trial as u32,
                    trial_hi: (trial >> 32) as u32,
                    count: n as u32,
                    ..Zeroable::zeroed()
                };
                let pbuf = self.uniform("philox params", bytemuck::bytes_of(&params))?;
                let words = self.storage("philox words", n as u64 * 16)?;
                let bg = self.bind_group(
                    &self.pipes.philox,
                    &[(0, &pbuf, 32), (1, &words, n as u64 * 16)],
                );
                let mut enc = self.encoder();
                self.pass(
                    &mut enc,
                    &self.pipes.philox,
                    &bg,
                    (n as u64).div_ceil(PHILOX_WG as u64),
                    true,
                    true,
                )?;
                let bytes = self.finish_and_read(enc, &[(&words, n as u64 * 16)])?;
                out.extend(bytemuck::pod_collect_to_vec::<u8, [u32; 4]>(&bytes[0]));
                i0 += n;
            }
            Ok(out)
        })
    }

    /// Monte Carlo sums on the device: E of every region pose (f64 host, f32 device) and the
    /// per-pose sums over `trials` trials.
    pub fn montecarlo_sums(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<(Vec<Mat6x48>, McSums), EngineError> {
        if trials < 2 {
            return Err(AnalysisError::Input {
                field: "trials".into(),
                reason: format!("must be at least 2, got {trials}"),
            }
            .into());
        }
        let es = region_error_matrices(problem)?;
        let sums = self.op(|| self.mc_run(&es, problem, trials, seed, progress))?;
        Ok((es, sums))
    }

    // ---- plumbing ----

    /// Run one engine operation: serialised, inside error scopes, panics and device loss
    /// turned into errors.
    fn op<T>(&self, f: impl FnOnce() -> Result<T, EngineError>) -> Result<T, EngineError> {
        let _serial = self
            .serial
            .lock()
            .map_err(|_| EngineError::Device("engine state poisoned by an earlier panic".into()))?;
        self.check_health()?;
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let internal = self.device.push_error_scope(wgpu::ErrorFilter::Internal);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        if let Ok(mut t) = self.last_kernel_ns.lock() {
            *t = None;
        }
        let r = catch_unwind(AssertUnwindSafe(f));
        let ev = pollster::block_on(validation.pop());
        let ei = pollster::block_on(internal.pop());
        let eo = pollster::block_on(oom.pop());
        let r = match r {
            Ok(r) => r,
            Err(p) => Err(EngineError::Device(format!(
                "wgpu panicked: {}",
                panic_message(p)
            ))),
        };
        self.check_health()?;
        if let Some(e) = eo {
            return Err(device_err("out of GPU memory", e));
        }
        if let Some(e) = ev.or(ei) {
            return Err(device_err("GPU error", e));
        }
        r
    }

    fn check_health(&self) -> Result<(), EngineError> {
        if let Some(l) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(EngineError::Device(format!("device lost: {l}")));
        }
        if let Ok(mut u) = self.uncaptured.lock() {
            if !u.is_empty() {
                let msg = u.join("; ");
                u.clear();
                return Err(EngineError::Device(msg));
            }
        }
        Ok(())
    }

    /// A pooled buffer of at least `size` bytes for `role`.
    fn buffer(
        &self,
        role: &'static str,
        size: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer, EngineError> {
        let size = size.max(16).next_multiple_of(16);
        if size > self.max_buffer {
            return Err(EngineError::Device(format!(
                "{role}: {size} bytes exceed the adapter's largest buffer ({} bytes)",
                self.max_buffer
            )));
        }
        {
            let mut pool = self
                .pool
                .lock()
                .map_err(|_| EngineError::Device("buffer pool poisoned".into()))?;
            if let Some((_, b)) = pool
                .buffers
                .iter()
                .find(|(r, b)| *r == role && b.size() >= size)
            {
                return Ok(b.clone());
            }
            pool.buffers.retain(|(r, _)| *r != role);
            let alloc = size.next_power_of_two().min(self.max_buffer).max(size);
            let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
            let vscope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
            let b = self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(role),
                size: alloc,
                usage,
                mapped_at_creation: false,
            });
            let ev = pollster::block_on(vscope.pop());
            let eo = pollster::block_on(scope.pop());
            if let Some(e) = eo.or(ev) {
                return Err(device_err(
                    &format!("cannot allocate {alloc} bytes for {role}"),
                    e,
                ));
            }
            pool.buffers.push((role, b.clone()));
            Ok(b)
        }
    }

    fn storage(&self, role: &'static str, size: u64) -> Result<wgpu::Buffer, EngineError> {
        self.buffer(
            role,
            size,
            wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
        )
    }

    fn upload(&self, role: &'static str, data: &[u8]) -> Result<wgpu::Buffer, EngineError> {
        let b = self.storage(role, data.len() as u64)?;
        self.queue.write_buffer(&b, 0, data);
        Ok(b)
    }

    fn uniform(&self, role: &'static str, data: &[u8]) -> Result<wgpu::Buffer, EngineError> {
        let b = self.buffer(
            role,
            data.len() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        self.queue.write_buffer(&b, 0, data);
        Ok(b)
    }

    fn bind_group(
        &self,
        pipe: &wgpu::ComputePipeline,
        entries: &[(u32, &wgpu::Buffer, u64)],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = entries
            .iter()
            .map(|(binding, buffer, size)| wgpu::BindGroupEntry {
                binding: *binding,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer,
                    offset: 0,
                    size: NonZeroU64::new((*size).max(4)),
                }),
            })
            .collect();
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipe.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    fn encoder(&self) -> wgpu::CommandEncoder {
        self.device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None })
    }

    /// Encode one compute pass of `groups` workgroups (2-D). `first`/`last` place the
    /// beginning/end timestamps.
    fn pass(
        &self,
        enc: &mut wgpu::CommandEncoder,
        pipe: &wgpu::ComputePipeline,
        bg: &wgpu::BindGroup,
        groups: u64,
        first: bool,
        last: bool,
    ) -> Result<(), EngineError> {
        let (x, y) = dispatch_dims(groups)?;
        self.pass_xy(enc, pipe, bg, x, y, first, last);
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn pass_xy(
        &self,
        enc: &mut wgpu::CommandEncoder,
        pipe: &wgpu::ComputePipeline,
        bg: &wgpu::BindGroup,
        x: u32,
        y: u32,
        first: bool,
        last: bool,
    ) {
        let timestamp_writes = self.timer.as_ref().and_then(|t| {
            (first || last).then_some(wgpu::ComputePassTimestampWrites {
                query_set: &t.set,
                beginning_of_pass_write_index: first.then_some(0),
                end_of_pass_write_index: last.then_some(1),
            })
        });
        let mut cp = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: None,
            timestamp_writes,
        });
        cp.set_pipeline(pipe);
        cp.set_bind_group(0, bg, &[]);
        cp.dispatch_workgroups(x, y, 1);
    }

    /// Submit `enc` with copies of `reads` (buffer, bytes) into the staging buffer, wait, and
    /// return their bytes. Adds the kernel time to the last-call total.
    fn finish_and_read(
        &self,
        mut enc: wgpu::CommandEncoder,
        reads: &[(&wgpu::Buffer, u64)],
    ) -> Result<Vec<Vec<u8>>, EngineError> {
        let mut offsets = Vec::with_capacity(reads.len() + 1);
        let mut total = 0u64;
        for (_, size) in reads {
            offsets.push(total);
            total += size.next_multiple_of(256);
        }
        let ts_offset = total;
        if self.timer.is_some() {
            total += 256;
        }
        let staging = self.buffer(
            "staging",
            total,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        )?;
        for ((buf, size), off) in reads.iter().zip(&offsets) {
            if *size > 0 {
                enc.copy_buffer_to_buffer(buf, 0, &staging, *off, *size);
            }
        }
        if let Some(t) = &self.timer {
            enc.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
            enc.copy_buffer_to_buffer(&t.resolve, 0, &staging, ts_offset, 16);
        }
        self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        let slice = staging.slice(0..total.max(16));
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        match rx.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(device_err("cannot read results back", e)),
            Err(_) => {
                return Err(EngineError::Device(
                    "results were not mapped after the queue finished".into(),
                ))
            }
        }
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| device_err("cannot read results back", e))?;
            let mut out: Vec<Vec<u8>> = reads
                .iter()
                .zip(&offsets)
                .map(|((_, size), off)| view[*off as usize..(*off + *size) as usize].to_vec())
                .collect();
            if self.timer.is_some() {
                out.push(view[ts_offset as usize..ts_offset as usize + 16].to_vec());
            }
            out
        };
        staging.unmap();
        let mut out = out;
        if let Some(t) = &self.timer {
            let ts: Vec<u64> = bytemuck::pod_collect_to_vec(&out.pop().unwrap_or_default());
            if ts.len() == 2 && ts[1] >= ts[0] {
                let ns = (ts[1] - ts[0]) as f64 * t.period_ns;
                if let Ok(mut l) = self.last_kernel_ns.lock() {
                    *l = Some(l.unwrap_or(0.0) + ns);
                }
            }
        }
        Ok(out)
    }

    fn submit_and_wait(&self, enc: wgpu::CommandEncoder) -> Result<(), EngineError> {
        self.finish_and_read(enc, &[]).map(|_| ())
    }

    fn wait(&self) -> Result<(), EngineError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| device_err("waiting for the GPU", e))?;
        self.check_health()
    }

    // ---- kernels ----

    fn eaf_impl<V: Variant>(
        &self,
        designs: &[Design],
        poses: &[Pose],
        grid: bool,
    ) -> Result<Vec<EafValue>, EngineError> {
        let real = std::mem::size_of::<V::Real>() as u64;
        let dsize = std::mem::size_of::<V::Design>() as u64;
        let psize = std::mem::size_of::<V::Pose>() as u64;
        let lim = self.binding_limit;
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
        let per_sample = lim / real.max(4);
        let gd: Vec<V::Design> = designs
            .par_iter()
            .map(|d| V::design(&Geometry::from_design(d), 0.0))
            .collect();
        let gp: Vec<V::Pose> = poses.par_iter().map(V::pose).collect();
        // (design range, pose range, output offset, output stride) per chunk.
        let mut chunks: Vec<(usize, usize, usize, usize)> = Vec::new();
        let np = if grid {
            (poses.len() as u64)
                .min(lim / psize)
                .min(per_sample)
                .min(u32_max) as usize
        } else {
            0
        };
        if grid {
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
        self.op(|| {
            let mut uploaded_poses: Option<usize> = None;
            for &(d0, p0, nd, npc) in &chunks {
                let count = if grid { nd * npc } else { nd };
                let params = EafParams {
                    count: count as u32,
                    n_poses: npc as u32,
                    ..Zeroable::zeroed()
                };
                let pbuf = self.uniform("eaf params", bytemuck::bytes_of(&params))?;
                let dbuf = self.upload("designs", bytemuck::cast_slice(&gd[d0..d0 + nd]))?;
                let (pose_lo, pose_n) = if grid { (p0, npc) } else { (d0, nd) };
                let pbytes = (pose_n as u64) * psize;
                let posebuf = if grid && uploaded_poses == Some(p0) {
                    self.storage("poses", pbytes)?
                } else {
                    uploaded_poses = Some(p0);
                    self.upload(
                        "poses",
                        bytemuck::cast_slice(&gp[pose_lo..pose_lo + pose_n]),
                    )?
                };
                let ebuf = self.storage("out eaf", count as u64 * real)?;
                let sbuf = self.storage("out status", count as u64 * 4)?;
                let pipe = if grid {
                    &self.pipes.eaf_grid
                } else {
                    &self.pipes.eaf_pairs
                };
                let bg = self.bind_group(
                    pipe,
                    &[
                        (0, &pbuf, 16),
                        (1, &dbuf, nd as u64 * dsize),
                        (2, &posebuf, pbytes),
                        (3, &ebuf, count as u64 * real),
                        (4, &sbuf, count as u64 * 4),
                    ],
                );
                let mut enc = self.encoder();
                self.pass(
                    &mut enc,
                    pipe,
                    &bg,
                    (count as u64).div_ceil(EAF_WG as u64),
                    true,
                    true,
                )?;
                let bytes = self.finish_and_read(
                    enc,
                    &[(&ebuf, count as u64 * real), (&sbuf, count as u64 * 4)],
                )?;
                let eafs: Vec<V::Real> = bytemuck::pod_collect_to_vec(&bytes[0]);
                let codes: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[1]);
                for j in 0..count {
                    let v = value(codes[j], V::real(eafs[j]))?;
                    let at = if grid {
                        let (dl, pl) = (j / npc, j % npc);
                        (d0 + dl) * poses.len() + p0 + pl
                    } else {
                        d0 + j
                    };
                    out[at] = v;
                }
            }
            Ok(())
        })?;
        Ok(out)
    }

    /// The region census of each (geometry, centre height) on the device.
    fn census_impl<V: Variant>(
        &self,
        items: &[(Geometry, f64)],
        spec: &RegionSpec,
    ) -> Result<Vec<GeafResult>, EngineError> {
        let rel = relative_region(spec);
        let gp: Vec<V::Pose> = rel.iter().map(V::pose).collect();
        let gd: Vec<V::Design> = items.par_iter().map(|(g, z)| V::design(g, *z)).collect();
        let lim = self.binding_limit;
        let dsize = std::mem::size_of::<V::Design>() as u64;
        let psize = std::mem::size_of::<V::Pose>() as u64;
        let csize = std::mem::size_of::<V::Census>() as u64;
        let np = ((lim / psize) as usize).min(rel.len()).max(1);
        let nd = ((lim / dsize).min(lim / csize) as usize)
            .min((MAX_WORKGROUPS_PER_DIM as usize) * (MAX_WORKGROUPS_PER_DIM as usize))
            .max(1);
        let mut acc: Vec<GeafResult> = vec![GeafResult::empty(); items.len()];
        if items.is_empty() || rel.is_empty() {
            return Ok(acc.into_iter().map(|a| a.finish()).collect());
        }
        self.op(|| {
            for p0 in (0..rel.len()).step_by(np) {
                let npc = np.min(rel.len() - p0);
                let posebuf = self.upload("region", bytemuck::cast_slice(&gp[p0..p0 + npc]))?;
                for d0 in (0..items.len()).step_by(nd) {
                    let ndc = nd.min(items.len() - d0);
                    let params = GeafParams {
                        n_designs: ndc as u32,
                        n_poses: npc as u32,
                        ..Zeroable::zeroed()
                    };
                    let pbuf = self.uniform("geaf params", bytemuck::bytes_of(&params))?;
                    let dbuf = self.upload("designs", bytemuck::cast_slice(&gd[d0..d0 + ndc]))?;
                    let cbuf = self.storage("census", ndc as u64 * csize)?;
                    let bg = self.bind_group(
                        &self.pipes.geaf,
                        &[
                            (0, &pbuf, 16),
                            (1, &dbuf, ndc as u64 * dsize),
                            (2, &posebuf, npc as u64 * psize),
                            (3, &cbuf, ndc as u64 * csize),
                        ],
                    );
                    let mut enc = self.encoder();
                    self.pass(&mut enc, &self.pipes.geaf, &bg, ndc as u64, true, true)?;
                    let bytes = self.finish_and_read(enc, &[(&cbuf, ndc as u64 * csize)])?;
                    let cs: Vec<V::Census> = bytemuck::pod_collect_to_vec(&bytes[0]);
                    for (j, c) in cs.iter().enumerate() {
                        let (sum, excess, unreachable, oos, singular) = V::census(c);
                        let a = &mut acc[d0 + j];
                        a.poses += npc;
                        a.geaf += sum;
                        a.unreachable += unreachable;
                        a.out_of_stroke += oos;
                        a.singular += singular;
                        a.stroke_excess = a.stroke_excess.max(excess);
                    }
                }
            }
            Ok(())
        })?;
        Ok(acc.into_iter().map(|a| a.finish()).collect())
    }

    fn mc_run(
        &self,
        es: &[Mat6x48],
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McSums, EngineError> {
        let lim = self.binding_limit;
        let n = es.len();
        let mut sums = McSums::new(n);
        sums.trials = trials;
        if n == 0 {
            return Ok(sums);
        }
        let mut e32 = Vec::with_capacity(n * E_ENTRIES);
        for e in es {
            for j in 0..6 {
                for k in 0..48 {
                    e32.push(e[(j, k)] as f32);
                }
            }
        }
        let e_bytes = (E_ENTRIES * 4) as u64;
        let acc_bytes = MC_ACC_STRIDE as u64 * 4;
        let part_bytes = MC_PARTIAL_STRIDE as u64 * 4;
        let eps_block_bytes = (MC_BLOCK * 48 * 4) as u64;
        let pc = ((lim / e_bytes).min(lim / acc_bytes).min(lim / part_bytes) as usize)
            .min(MAX_WORKGROUPS_PER_DIM as usize * MC_ROWS_WG as usize / 6)
            .min(n)
            .max(1);
        let blocks_total = trials.div_ceil(MC_BLOCK as u64);
        let chunk_trials = self
            .options
            .mc_trials_per_chunk
            .unwrap_or(1 << 18)
            .max(1)
            .next_multiple_of(MC_BLOCK as u64);
        let b = &problem.budget;
        let pose_chunks = n.div_ceil(pc) as u64;
        for (ci, p0) in (0..n).step_by(pc).enumerate() {
            let pcn = pc.min(n - p0);
            let nb_max = (lim / (pcn as u64 * part_bytes))
                .min(MAX_WORKGROUPS_PER_DIM as u64)
                .min(chunk_trials / MC_BLOCK as u64)
                .min(lim / eps_block_bytes)
                .max(1);
            let ebuf = self.upload(
                "mc e",
                bytemuck::cast_slice(&e32[p0 * E_ENTRIES..(p0 + pcn) * E_ENTRIES]),
            )?;
            let abuf = self.storage("mc acc", pcn as u64 * acc_bytes)?;
            let mut enc = self.encoder();
            enc.clear_buffer(&abuf, 0, Some(pcn as u64 * acc_bytes));
            self.queue.submit([enc.finish()]);
            let groups_y = (6 * pcn as u64).div_ceil(MC_ROWS_WG as u64) as u32;
            let mut b0 = 0u64;
            while b0 < blocks_total {
                let nb = nb_max.min(blocks_total - b0);
                let first = b0 * MC_BLOCK as u64;
                let params = McParams {
                    first_lo: first as u32,
                    first_hi: (first >> 32) as u32,
                    trials_lo: trials as u32,
                    trials_hi: (trials >> 32) as u32,
                    n_poses: pcn as u32,
                    n_blocks: nb as u32,
                    seed_lo: seed as u32,
                    seed_hi: (seed >> 32) as u32,
                    actuator: b.actuator as f32,
                    link: b.link as f32,
                    platform_joint: b.platform_joint as f32,
                    base_joint: b.base_joint as f32,
                    rail_alignment: b.rail_alignment as f32,
                    ..Zeroable::zeroed()
                };
                let pbuf = self.uniform("mc params", bytemuck::bytes_of(&params))?;
                let part = self.storage("mc partials", nb * pcn as u64 * part_bytes)?;
                let epsbuf = self.storage("mc eps", nb * eps_block_bytes)?;
                let bg_draw = self.bind_group(
                    &self.pipes.mc_draw,
                    &[(0, &pbuf, 64), (4, &epsbuf, nb * eps_block_bytes)],
                );
                let bg_rows = self.bind_group(
                    &self.pipes.mc_rows,
                    &[
                        (0, &pbuf, 64),
                        (1, &ebuf, pcn as u64 * e_bytes),
                        (2, &part, nb * pcn as u64 * part_bytes),
                        (4, &epsbuf, nb * eps_block_bytes),
                    ],
                );
                let bg_merge = self.bind_group(
                    &self.pipes.mc_merge,
                    &[
                        (0, &pbuf, 64),
                        (2, &part, nb * pcn as u64 * part_bytes),
                        (3, &abuf, pcn as u64 * acc_bytes),
                    ],
                );
                let mut enc = self.encoder();
                let draw_groups = (nb * MC_BLOCK as u64).div_ceil(MC_DRAW_WG as u64);
                self.pass(
                    &mut enc,
                    &self.pipes.mc_draw,
                    &bg_draw,
                    draw_groups,
                    true,
                    false,
                )?;
                self.pass_xy(
                    &mut enc,
                    &self.pipes.mc_rows,
                    &bg_rows,
                    nb as u32,
                    groups_y,
                    false,
                    false,
                );
                self.pass(
                    &mut enc,
                    &self.pipes.mc_merge,
                    &bg_merge,
                    (pcn as u64 * MC_PARTIAL_STRIDE as u64).div_ceil(MC_MERGE_WG as u64),
                    false,
                    true,
                )?;
                self.submit_and_wait(enc)?;
                b0 += nb;
                let done = (b0 * MC_BLOCK as u64).min(trials);
                progress((ci as u64 * trials + done) / pose_chunks);
            }
            let bytes = self.finish_and_read(self.encoder(), &[(&abuf, pcn as u64 * acc_bytes)])?;
            let a: Vec<f32> = bytemuck::pod_collect_to_vec(&bytes[0]);
            for p in 0..pcn {
                let at = |q: usize| {
                    let o = p * MC_ACC_STRIDE as usize + q;
                    a[o] as f64 + a[o + MC_PARTIAL_STRIDE as usize] as f64
                };
                for j in 0..6 {
                    sums.sum[p0 + p][j] = at(j);
                    sums.sum_sq[p0 + p][j] = at(6 + j);
                    sums.max_abs[p0 + p][j] = a[p * MC_ACC_STRIDE as usize + 12 + j] as f64;
                }
            }
        }
        Ok(sums)
    }
}

impl Engine for GpuEngine {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn device(&self) -> String {
        let p = match self.options.precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        };
        format!("{} [{p}]", self.adapter)
    }

    fn precision(&self) -> Precision {
        self.options.precision
    }

    fn eaf_pairs(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        check_pairs(designs, poses)?;
        match self.options.precision {
            Precision::F32 => self.eaf_impl::<V32>(designs, poses, false),
            Precision::F64 => self.eaf_impl::<V64>(designs, poses, false),
        }
    }

    fn eaf_grid(&self, designs: &[Design], poses: &[Pose]) -> Result<Vec<EafValue>, EngineError> {
        match self.options.precision {
            Precision::F32 => self.eaf_impl::<V32>(designs, poses, true),
            Precision::F64 => self.eaf_impl::<V64>(designs, poses, true),
        }
    }

    fn assess(&self, base: &Problem, designs: &[Design]) -> Result<Vec<Assessment>, EngineError> {
        // Host, f64: geometry, z limits and region centre, static constraints (cheap).
        let prep: Vec<(Geometry, Option<f64>, Vec<crate::constraints::Violation>)> = designs
            .par_iter()
            .map(|d| {
                let g = Geometry::from_design(d);
                let statics = static_violations(&base.with_design(*d), &g);
                let centre = g.z_limits().map(|z| centre_height(z, &base.region));
                (g, centre, statics)
            })
            .collect();
        let items: Vec<(Geometry, f64)> = prep
            .iter()
            .filter_map(|(g, c, _)| c.map(|z| (*g, z)))
            .collect();
        let census = match self.options.precision {
            Precision::F32 => self.census_impl::<V32>(&items, &base.region)?,
            Precision::F64 => self.census_impl::<V64>(&items, &base.region)?,
        };
        let mut census = census.into_iter();
        Ok(prep
            .into_iter()
            .map(|(g, c, statics)| {
                // TEMPORARY (until the shader measures them): link clearances on the host.
                let region = c.and_then(|_| census.next()).map(|r| {
                    let links = crate::collision::region_link_clearance(
                        &g,
                        &crate::region::Region::new(&g, &base.region).expect("a region"),
                    );
                    (r, links)
                });
                Assessment::from_parts(region, statics, base.limits.link_clearance)
            })
            .collect())
    }

    fn montecarlo(
        &self,
        problem: &Problem,
        trials: u64,
        seed: u64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<McReport, EngineError> {
        let (es, sums) = self.montecarlo_sums(problem, trials, seed, progress)?;
        Ok(report_from_sums(problem, &es, &sums, seed))
    }
}
