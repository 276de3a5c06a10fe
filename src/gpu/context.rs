//! `GpuContext`: adapter choice and the one instance/adapter/device/queue of the process.

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

/// Which adapter to use (`--adapter`, `LIFT_ADAPTER`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum AdapterChoice {
    /// A hardware GPU when there is one (discrete before integrated), else the software adapter.
    #[default]
    Auto,
    /// A hardware GPU; an error when there is none.
    Gpu,
    /// The software adapter (Mesa lavapipe on Linux), even when a GPU exists.
    Cpu,
}

impl FromStr for AdapterChoice {
    type Err = GpuError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(Self::Auto),
            "gpu" => Ok(Self::Gpu),
            "cpu" => Ok(Self::Cpu),
            other => Err(GpuError::BadAdapterChoice(other.to_string())),
        }
    }
}

impl fmt::Display for AdapterChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Auto => "auto",
            Self::Gpu => "gpu",
            Self::Cpu => "cpu",
        })
    }
}

impl AdapterChoice {
    /// The choice named by the `LIFT_ADAPTER` environment variable, `auto` when it is unset.
    pub fn from_env() -> Result<Self, GpuError> {
        match std::env::var("LIFT_ADAPTER") {
            Ok(v) if !v.trim().is_empty() => v.parse().map_err(|_| GpuError::BadAdapterEnv(v)),
            _ => Ok(Self::Auto),
        }
    }
}

/// Errors of device creation and GPU I/O.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error("adapter choice: unknown value `{0}` (expected auto, gpu or cpu)")]
    BadAdapterChoice(String),
    #[error("LIFT_ADAPTER: unknown value `{0}` (expected auto, gpu or cpu)")]
    BadAdapterEnv(String),
    #[error("no hardware GPU adapter was found (adapters seen: {0}); choose the `cpu` or `auto` adapter")]
    NoHardwareAdapter(String),
    #[error(
        "no software (CPU) adapter was found (adapters seen: {0}); on Debian install Mesa's Vulkan driver: apt-get install mesa-vulkan-drivers"
    )]
    NoSoftwareAdapter(String),
    #[error(
        "no wgpu adapter at all was found; on Debian install Mesa's Vulkan driver (apt-get install mesa-vulkan-drivers) for the software adapter"
    )]
    NoAdapter,
    #[error("adapter `{adapter}` refused to create a device: {source}")]
    RequestDevice { adapter: String, source: wgpu::RequestDeviceError },
    #[error("adapter `{adapter}` lacks what lift needs: {what}")]
    Unsupported { adapter: String, what: String },
    #[error("GPU buffer `{label}`: {what}")]
    Buffer { label: String, what: String },
    #[error("reading back GPU buffer `{label}` failed: {what}")]
    Readback { label: String, what: String },
    #[error("shader `{file}`: {what}")]
    Shader { file: String, what: String },
    #[error("burn device: {0}")]
    Burn(String),
    #[error("{what}: {why}")]
    Tuning { what: &'static str, why: String },
    #[error("the GPU device failed: {0}")]
    DeviceLost(String),
}

/// What `lift info` shows of an adapter.
#[derive(Clone, Debug, Serialize)]
pub struct AdapterSummary {
    pub name: String,
    pub backend: String,
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    pub vendor: u32,
    pub device: u32,
    /// Whether this is a software (CPU) adapter.
    pub software: bool,
}

impl AdapterSummary {
    pub fn from_info(info: &wgpu::AdapterInfo) -> Self {
        Self {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend).to_lowercase(),
            device_type: device_type_name(info.device_type).to_string(),
            driver: info.driver.clone(),
            driver_info: info.driver_info.clone(),
            vendor: info.vendor,
            device: info.device,
            software: info.device_type == wgpu::DeviceType::Cpu,
        }
    }
}

fn device_type_name(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete-gpu",
        wgpu::DeviceType::IntegratedGpu => "integrated-gpu",
        wgpu::DeviceType::VirtualGpu => "virtual-gpu",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

/// Preference rank of a hardware adapter (lower is better); `None` for software adapters.
fn hardware_rank(info: &wgpu::AdapterInfo) -> Option<u32> {
    let type_rank = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => return None,
    };
    Some(type_rank * 8 + backend_rank(info.backend))
}

/// Among equal device types, prefer the native compute APIs over GL.
fn backend_rank(b: wgpu::Backend) -> u32 {
    match b {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        wgpu::Backend::BrowserWebGpu => 1,
        _ => 2,
    }
}

/// The one wgpu instance, adapter, device and queue of the process.
///
/// Created once (by the CLI or a test) and shared, by reference, with the simulator, the tasks and
/// burn (see [`GpuContext::burn_device`]), so every buffer and every tensor lives on one device.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// The adapter chosen and why it was eligible.
    pub summary: AdapterSummary,
    /// Every adapter the instance enumerated, in enumeration order.
    pub adapters_seen: Vec<AdapterSummary>,
    pub choice: AdapterChoice,
    pub(crate) burn: std::sync::OnceLock<burn::tensor::Device>,
    /// The first fault wgpu reported on the device: lost (driver reset, a GPU that went away,
    /// `Device::destroy`) or an error no call captured; every read-back and wait checks it.
    lost: std::sync::Arc<std::sync::OnceLock<String>>,
}

impl fmt::Debug for GpuContext {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("GpuContext").field("adapter", &self.summary).finish()
    }
}

impl GpuContext {
    /// Create the context for `choice`. Blocks until the device exists.
    pub fn new(choice: AdapterChoice) -> Result<Self, GpuError> {
        pollster::block_on(Self::new_async(choice))
    }

    /// Create the context from `LIFT_ADAPTER` (default `auto`).
    pub fn from_env() -> Result<Self, GpuError> {
        Self::new(AdapterChoice::from_env()?)
    }

    /// Every adapter the primary backends (Vulkan, Metal, DX12) enumerate, without creating a device.
    pub fn enumerate() -> Vec<AdapterSummary> {
        let instance = new_instance();
        pollster::block_on(instance.enumerate_adapters(wgpu::Backends::PRIMARY))
            .iter()
            .map(|a| AdapterSummary::from_info(&a.get_info()))
            .collect()
    }

    pub async fn new_async(choice: AdapterChoice) -> Result<Self, GpuError> {
        let instance = new_instance();
        let adapters = instance.enumerate_adapters(wgpu::Backends::PRIMARY).await;
        let adapters_seen: Vec<AdapterSummary> =
            adapters.iter().map(|a| AdapterSummary::from_info(&a.get_info())).collect();
        let seen = || {
            if adapters_seen.is_empty() {
                "none".to_string()
            } else {
                adapters_seen
                    .iter()
                    .map(|a| format!("{} ({}, {})", a.name, a.backend, a.device_type))
                    .collect::<Vec<_>>()
                    .join("; ")
            }
        };
        let best_hw = adapters
            .iter()
            .filter_map(|a| hardware_rank(&a.get_info()).map(|r| (r, a)))
            .min_by_key(|(r, _)| *r)
            .map(|(_, a)| a.clone());
        let best_sw = adapters
            .iter()
            .filter(|a| a.get_info().device_type == wgpu::DeviceType::Cpu)
            .min_by_key(|a| backend_rank(a.get_info().backend))
            .cloned();
        let adapter = match choice {
            AdapterChoice::Gpu => best_hw.ok_or_else(|| GpuError::NoHardwareAdapter(seen()))?,
            AdapterChoice::Cpu => match best_sw {
                Some(a) => a,
                None => {
                    software_fallback(&instance).await.ok_or_else(|| GpuError::NoSoftwareAdapter(seen()))?
                }
            },
            AdapterChoice::Auto => match best_hw.or(best_sw) {
                Some(a) => a,
                None => software_fallback(&instance).await.ok_or(GpuError::NoAdapter)?,
            },
        };
        let info = adapter.get_info();
        let summary = AdapterSummary::from_info(&info);
        check_compute_support(&adapter, &summary.name)?;
        // The adapter's own features and limits: burn reads capabilities (subgroups, f16, f64,
        // atomics) from the adapter, so the shared device must enable them, and our kernels need
        // the large storage-buffer limits. Mappable primary buffers (a performance trap on
        // discrete GPUs) and experimental features are left out, as burn does itself. Our kernels
        // never *need* SHADER_F64.
        let features = adapter
            .features()
            .difference(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS)
            .difference(wgpu::Features::all_experimental_mask());
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("lift"),
                required_features: features,
                required_limits: adapter.limits(),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|source| GpuError::RequestDevice { adapter: summary.name.clone(), source })?;
        // A lost device is reported once, through the lost callback, and the operations after
        // it fail with validation errors (which may come first). Instead of wgpu's default
        // (a panic inside whichever call noticed), the first report is kept and every
        // read-back and wait returns it as an error, so a run ends through its normal error
        // path with one line. (burn's wgpu runtime installs its own pair, with the same
        // effect for its operations, when it starts on this device.)
        let lost = std::sync::Arc::new(std::sync::OnceLock::<String>::new());
        let reason = lost.clone();
        device.set_device_lost_callback(move |kind, message| {
            let _ = reason.set(format!("lost ({kind:?}): {message}"));
        });
        let reason = lost.clone();
        device.on_uncaptured_error(std::sync::Arc::new(move |error| {
            let _ = reason.set(crate::io::one_line(&error.to_string()));
        }));
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            summary,
            adapters_seen,
            choice,
            burn: std::sync::OnceLock::new(),
            lost,
        })
    }

    /// Whether the chosen adapter is a software (CPU) adapter.
    pub fn is_software(&self) -> bool {
        self.summary.software
    }

    /// The device's limits (as requested: the adapter's).
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Block until all submitted GPU work is done.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        self.check_lost()?;
        let r = self
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::Readback { label: "device".into(), what: e.to_string() });
        self.check_lost()?;
        r
    }

    /// An error once wgpu has reported the device lost or an uncaptured error on it.
    pub fn check_lost(&self) -> Result<(), GpuError> {
        match self.lost.get() {
            Some(reason) => Err(GpuError::DeviceLost(reason.clone())),
            None => Ok(()),
        }
    }

    /// A one-line description: `name (backend, type, driver)`.
    pub fn describe(&self) -> String {
        let s = &self.summary;
        format!("{} ({}, {}, {} {})", s.name, s.backend, s.device_type, s.driver, s.driver_info)
    }
}

fn new_instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    if std::env::var_os("WGPU_BACKEND").is_none() {
        desc.backends = wgpu::Backends::PRIMARY;
    }
    wgpu::Instance::new(desc)
}

async fn software_fallback(instance: &wgpu::Instance) -> Option<wgpu::Adapter> {
    instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::None,
            force_fallback_adapter: true,
            compatible_surface: None,
            apply_limit_buckets: false,
        })
        .await
        .ok()
}

/// The minimum the simulator's kernels need: compute shaders and room for 8 storage buffers.
fn check_compute_support(adapter: &wgpu::Adapter, name: &str) -> Result<(), GpuError> {
    let down = adapter.get_downlevel_capabilities();
    if !down.flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
        return Err(GpuError::Unsupported { adapter: name.into(), what: "compute shaders".into() });
    }
    let limits = adapter.limits();
    if limits.max_storage_buffers_per_shader_stage < 8 {
        return Err(GpuError::Unsupported {
            adapter: name.into(),
            what: format!(
                "8 storage buffers per shader stage (it has {})",
                limits.max_storage_buffers_per_shader_stage
            ),
        });
    }
    Ok(())
}
