//! The device context, built once per engine and handed to every kernel driver (as wgpu's
//! `ExampleContext`): device, queue, the limits that chunking obeys, timestamp queries, error
//! capture (scopes, uncaptured errors, device loss, panics) and command encoding.
//!
//! Buffers (the pool, uploads, read-back) are in `buffers.rs`; pipelines and bind groups in
//! `pipelines.rs`.

use super::adapter::ChosenAdapter;
use super::buffers::Pool;
use super::layout::MAX_WORKGROUPS_PER_DIM;
use super::{GpuOptions, MIN_BINDING_BYTES};
use hsm_model::error::EngineError;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

/// Sizes every chunk obeys (bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Limits {
    /// Effective largest storage binding: the adapter's, capped by
    /// [`GpuOptions::max_binding_bytes`], a multiple of 256.
    pub binding: u64,
    /// Largest buffer.
    pub max_buffer: u64,
}

impl Limits {
    fn new(adapter: &wgpu::Limits, options: &GpuOptions) -> Limits {
        let max_buffer = adapter.max_buffer_size;
        let mut binding = adapter.max_storage_buffer_binding_size.min(max_buffer);
        if let Some(cap) = options.max_binding_bytes {
            binding = binding.min(cap.max(MIN_BINDING_BYTES));
        }
        // Keep bindings a multiple of 256 bytes (any element size divides into it cleanly).
        binding -= binding % 256;
        Limits {
            binding,
            max_buffer,
        }
    }
}

/// Timestamp queries at the beginning of the first pass and the end of the last pass of a
/// submission.
pub(super) struct Timer {
    pub set: wgpu::QuerySet,
    pub resolve: wgpu::Buffer,
    pub period_ns: f64,
}

/// Bytes of the two resolved timestamps.
pub(super) const TIMESTAMP_BYTES: u64 = 2 * std::mem::size_of::<u64>() as u64;

/// Device, queue and what every call shares. Calls are serialised by [`GpuContext::op`].
pub(super) struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub limits: Limits,
    pub timer: Option<Timer>,
    pub pool: Mutex<Pool>,
    serial: Mutex<()>,
    uncaptured: Arc<Mutex<Vec<String>>>,
    lost: Arc<Mutex<Option<String>>>,
    last_kernel_ns: Mutex<Option<f64>>,
}

pub(super) fn device_err(what: &str, e: impl std::fmt::Display) -> EngineError {
    EngineError::Device(format!("{what}: {e}"))
}

pub(super) fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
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

impl GpuContext {
    /// Open the device on the chosen adapter with the adapter's own limits, and install the
    /// error and device-loss sinks.
    pub fn new(chosen: &ChosenAdapter, options: &GpuOptions) -> Result<GpuContext, EngineError> {
        let adapter_limits = chosen.adapter.limits();
        let (device, queue) =
            pollster::block_on(chosen.adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("hsm-gpu"),
                required_features: chosen.features,
                required_limits: adapter_limits.clone(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            }))
            .map_err(|e| device_err(&format!("cannot open {}", chosen.description), e))?;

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
        let timer = chosen.timestamps.then(|| Timer {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("kernel time"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamps"),
                size: TIMESTAMP_BYTES,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period() as f64,
        });
        Ok(GpuContext {
            limits: Limits::new(&adapter_limits, options),
            device,
            queue,
            timer,
            pool: Mutex::new(Pool::default()),
            serial: Mutex::new(()),
            uncaptured,
            lost,
            last_kernel_ns: Mutex::new(None),
        })
    }

    /// Device time of the kernels of the last call (ns), where the adapter has timestamps.
    pub fn last_kernel_ns(&self) -> Option<f64> {
        self.last_kernel_ns.lock().ok().and_then(|t| *t)
    }

    /// Add a submission's kernel time to the last call's total.
    pub fn add_kernel_ns(&self, ns: f64) {
        if let Ok(mut l) = self.last_kernel_ns.lock() {
            *l = Some(l.unwrap_or(0.0) + ns);
        }
    }

    /// Run one engine operation: serialised, inside error scopes, panics and device loss
    /// turned into errors.
    pub fn op<T>(&self, f: impl FnOnce() -> Result<T, EngineError>) -> Result<T, EngineError> {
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

    /// Device loss and uncaptured errors so far, as an error.
    pub fn check_health(&self) -> Result<(), EngineError> {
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

    pub fn encoder(&self) -> wgpu::CommandEncoder {
        self.device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None })
    }

    /// Encode one compute pass of `groups` workgroups (2-D). `first`/`last` place the
    /// beginning/end timestamps.
    pub fn pass(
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

    /// Encode one compute pass of `x` by `y` workgroups.
    #[allow(clippy::too_many_arguments)]
    pub fn pass_xy(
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
}
