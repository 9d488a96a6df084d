//! Which adapter the engine runs on: the wgpu instance, the description of an adapter, the list
//! of adapters wgpu sees, and the choice of one (hardware before software, an f64-capable one
//! when f64 is asked for, native backends before GL) with the features to request from it.

use super::GpuOptions;
use crate::engine::Precision;
use hsm_model::error::EngineError;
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
    quiet_headless_wayland_probe();
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends();
    wgpu::Instance::new(desc)
}

/// Keep Mesa's device-select layer from printing `error: XDG_RUNTIME_DIR is invalid or not set`
/// on a headless machine.
///
/// wgpu's Vulkan instance always enables the platform's surface extensions (wgpu 30 has no
/// instance option to leave them out), and Mesa's implicit layer `VK_LAYER_MESA_device_select`,
/// seeing `VK_KHR_wayland_surface`, calls `wl_display_connect(NULL)` in
/// `vkEnumeratePhysicalDevices` to order the GPUs by the compositor's. Without
/// `XDG_RUNTIME_DIR` libwayland cannot form a socket path and logs that error on stderr before
/// failing; the layer then goes on as without a compositor. When the connection cannot succeed
/// anyway (no absolute `XDG_RUNTIME_DIR`, no `WAYLAND_SOCKET`, no absolute `WAYLAND_DISPLAY`),
/// this points `XDG_RUNTIME_DIR` at a private empty directory, as Qt does
/// (`$TMPDIR/runtime-<uid>`, mode 0700, owned by this user): the connection then fails
/// quietly with the same result, and the layer's other choices (`MESA_VK_DEVICE_SELECT`,
/// `DRI_PRIME`, the boot VGA) are untouched. Only this process's environment changes, once,
/// before its first Vulkan call (every instance is made after this), and never when the user
/// set the variable. Disabling the layer (`NODEVICE_SELECT=1`) would also silence it, but
/// would change the adapter order on multi-GPU machines.
fn quiet_headless_wayland_probe() {
    #[cfg(all(unix, not(target_os = "macos"), not(target_os = "android")))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            let absolute = |name: &str| {
                std::env::var_os(name).is_some_and(|v| std::path::Path::new(&v).is_absolute())
            };
            if absolute("XDG_RUNTIME_DIR")
                || std::env::var_os("WAYLAND_SOCKET").is_some()
                || absolute("WAYLAND_DISPLAY")
            {
                return;
            }
            if let Some(dir) = private_runtime_dir() {
                // Before any Vulkan call of this process (the Once blocks every other caller
                // of `new_instance` until it is done), so no driver thread reads the
                // environment meanwhile.
                std::env::set_var("XDG_RUNTIME_DIR", dir);
            }
        });
    }
}

/// `$TMPDIR/runtime-<uid>`: created with mode 0700, or reused when it is a real directory
/// (not a link) owned by this user with mode 0700; `None` otherwise.
#[cfg(all(unix, not(target_os = "macos"), not(target_os = "android")))]
fn private_runtime_dir() -> Option<std::path::PathBuf> {
    use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
    // The effective uid owns /proc/self.
    let uid = std::fs::metadata("/proc/self").ok()?.uid();
    let dir = std::env::temp_dir().join(format!("runtime-{uid}"));
    if std::fs::DirBuilder::new().mode(0o700).create(&dir).is_err() {
        let m = std::fs::symlink_metadata(&dir).ok()?;
        if !m.is_dir() || m.uid() != uid || m.permissions().mode() & 0o777 != 0o700 {
            return None;
        }
    }
    Some(dir)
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
            "no Vulkan, Metal or DX12 adapter".into(),
        ));
    }
    let mut seen: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
    seen.dedup();
    let mut candidates: Vec<wgpu::Adapter> = all
        .into_iter()
        .filter(|a| options.allow_software || a.get_info().device_type != wgpu::DeviceType::Cpu)
        .collect();
    if candidates.is_empty() {
        return Err(EngineError::NoAdapter(format!(
            "software adapter only: {}; --backend gpu uses it",
            seen.join(", ")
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
