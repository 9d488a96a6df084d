//! Which adapter the engine runs on: the wgpu instance, the description of an adapter, the list
//! of adapters wgpu sees, and the choice of one (hardware before software, an f64-capable one
//! when f64 is asked for, native backends before GL) with the features to request from it.

use super::GpuOptions;
use crate::engine::Precision;
use crate::error::EngineError;
use serde::Serialize;
use std::panic::catch_unwind;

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

/// The adapter chosen for a [`GpuOptions`] and the features to request from it.
pub(super) struct ChosenAdapter {
    /// Kept alive until the device is open.
    pub _instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub description: AdapterDescription,
    pub features: wgpu::Features,
    /// Whether `features` has TIMESTAMP_QUERY (asked for and available).
    pub timestamps: bool,
}

/// Pick an adapter: hardware first, software only when `allow_software`. Errors:
/// [`EngineError::NoAdapter`], [`EngineError::Unsupported`] (f64 without `SHADER_F64`).
pub(super) fn choose(options: &GpuOptions) -> Result<ChosenAdapter, EngineError> {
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
    let description = describe(&adapter.get_info());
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
    Ok(ChosenAdapter {
        _instance: instance,
        adapter,
        description,
        features,
        timestamps,
    })
}
