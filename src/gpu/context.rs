//! Headless GPU setup: pick an adapter, open a device with what tilelight
//! needs. A host that brings its own device skips this module and checks its
//! device against [`required_features`] and [`required_limits`].
//!
//! Choice of adapter: `TILELIGHT_BACKEND` (vulkan, gl, metal, dx12; a comma
//! list) and `TILELIGHT_ADAPTER` (a case-insensitive substring of the adapter
//! name) narrow the search; the CLI's `--backend` and `--adapter` set the same.
//! Among what is left, discrete GPUs come first, then integrated, virtual,
//! software (CPU) adapters; Vulkan before GL for the same kind.

use crate::error::{Error, Result};

/// How to get a software adapter on a machine without a GPU driver.
pub const INSTALL_HINT: &str = "no GPU adapter found. On a machine without a GPU driver, install Mesa's \
software Vulkan driver (lavapipe): `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu) or \
`dnf install mesa-vulkan-drivers` (Fedora); then `tilelight info` should list \"llvmpipe\". \
TILELIGHT_BACKEND / TILELIGHT_ADAPTER (or --backend / --adapter) narrow the choice.";

/// Features tilelight cannot work without (none: it runs on core WebGPU).
pub fn required_features() -> wgpu::Features {
    wgpu::Features::empty()
}

/// Features tilelight uses when the device has them: GPU timestamps for the
/// per-pass timings, f16 for the f16-arithmetic approximation.
pub fn optional_features() -> wgpu::Features {
    wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
        | wgpu::Features::SHADER_F16
        | wgpu::Features::SHADER_F64
}

/// The limits tilelight needs: WebGPU's downlevel defaults. Every pass stays
/// within their 4 storage buffers per shader stage (the tiled lighting pass uses
/// all four: materials, directional lights, point/spot lights, tile lists) and the
/// G-buffer within their 32 colour-attachment bytes per sample (it uses all 32).
/// Larger storage-buffer limits only raise how many lights fit in one batch.
pub fn required_limits() -> wgpu::Limits {
    wgpu::Limits::downlevel_defaults()
}

/// Checks a device the host made against what tilelight needs.
pub fn check_device(device: &wgpu::Device) -> Result<()> {
    let missing = required_features() - device.features();
    if !missing.is_empty() {
        return Err(Error::Unsupported(format!("features {missing:?}")));
    }
    let mut failures = Vec::new();
    required_limits().check_limits_with_fail_fn(&device.limits(), false, |name, need, have| {
        failures.push(format!("{name}: need {need}, device has {have}"))
    });
    if !failures.is_empty() {
        return Err(Error::Unsupported(format!("limits: {}", failures.join("; "))));
    }
    Ok(())
}

/// wgpu's own count of the device's buffer and texture memory in bytes
/// (`wgpu-hal`'s allocation sizes, the whole device: every renderer on it,
/// the scene's meshes and images, the host's targets). Freed resources leave
/// the count once the device is polled past their last use. `None` unless
/// tilelight is built with its `counters` feature (wgpu's, part of `cli`).
pub fn wgpu_memory(device: &wgpu::Device) -> Option<(u64, u64)> {
    if cfg!(feature = "counters") {
        let c = device.get_internal_counters();
        Some((c.hal.buffer_memory.read().max(0) as u64, c.hal.texture_memory.read().max(0) as u64))
    } else {
        None
    }
}

/// What selects the adapter.
#[derive(Clone, Debug, Default)]
pub struct AdapterRequest {
    /// Comma list of backends (vulkan, gl, metal, dx12); `None` = all, or `TILELIGHT_BACKEND`.
    pub backend: Option<String>,
    /// Substring of the adapter name; `None` = any, or `TILELIGHT_ADAPTER`.
    pub adapter: Option<String>,
}

impl AdapterRequest {
    /// The request from `TILELIGHT_BACKEND` and `TILELIGHT_ADAPTER`.
    pub fn from_env() -> Self {
        AdapterRequest {
            backend: std::env::var("TILELIGHT_BACKEND").ok().filter(|s| !s.is_empty()),
            adapter: std::env::var("TILELIGHT_ADAPTER").ok().filter(|s| !s.is_empty()),
        }
    }

    /// Fills what this request leaves open from the environment.
    pub fn or_env(self) -> Self {
        let env = Self::from_env();
        AdapterRequest { backend: self.backend.or(env.backend), adapter: self.adapter.or(env.adapter) }
    }

    fn backends(&self) -> Result<wgpu::Backends> {
        match &self.backend {
            None => Ok(wgpu::Backends::all()),
            Some(s) => {
                let mut b = wgpu::Backends::empty();
                for name in s.split(',') {
                    b |= match name.trim().to_lowercase().as_str() {
                        "vulkan" | "vk" => wgpu::Backends::VULKAN,
                        "gl" | "gles" | "opengl" => wgpu::Backends::GL,
                        "metal" | "mtl" => wgpu::Backends::METAL,
                        "dx12" | "d3d12" => wgpu::Backends::DX12,
                        "all" => wgpu::Backends::all(),
                        other => {
                            return Err(Error::NoAdapter(format!(
                                "unknown backend `{other}` (use vulkan, gl, metal, dx12 or all)"
                            )))
                        }
                    };
                }
                Ok(b)
            }
        }
    }
}

/// An instance, adapter, device and queue made by tilelight (CLI, tests).
pub struct GpuContext {
    /// The instance the adapter came from.
    pub instance: wgpu::Instance,
    /// The chosen adapter (see [`AdapterRequest`]).
    pub adapter: wgpu::Adapter,
    /// A device with [`required_features`], what it can of [`optional_features`], and [`required_limits`].
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    (kind, backend)
}

/// Every adapter the request allows, best first (blocks on the adapter list:
/// not on the web, where [`list_adapters_async`] is the way).
#[cfg(not(target_arch = "wasm32"))]
pub fn list_adapters(request: &AdapterRequest) -> Result<(wgpu::Instance, Vec<wgpu::Adapter>)> {
    pollster::block_on(list_adapters_async(request))
}

/// Every adapter the request allows, best first.
pub async fn list_adapters_async(request: &AdapterRequest) -> Result<(wgpu::Instance, Vec<wgpu::Adapter>)> {
    let backends = request.backends()?;
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let mut adapters = instance.enumerate_adapters(backends).await;
    if let Some(name) = &request.adapter {
        let needle = name.to_lowercase();
        adapters.retain(|a| a.get_info().name.to_lowercase().contains(&needle));
    }
    adapters.sort_by_key(|a| rank(&a.get_info()));
    Ok((instance, adapters))
}

impl GpuContext {
    /// Opens the best adapter the request allows, with the optional features it
    /// has. Blocks until the device is open; on the web (where a page cannot
    /// block) it is an error that points to [`Self::open`].
    pub fn new(request: &AdapterRequest) -> Result<Self> {
        #[cfg(not(target_arch = "wasm32"))]
        {
            pollster::block_on(Self::open(request))
        }
        #[cfg(target_arch = "wasm32")]
        {
            let _ = request;
            Err(Error::Unsupported("GpuContext::new blocks; on the web, await GpuContext::open".into()))
        }
    }

    /// [`Self::new`] without blocking.
    pub async fn open(request: &AdapterRequest) -> Result<Self> {
        let (instance, adapters) = list_adapters_async(request).await?;
        let Some(adapter) = adapters.into_iter().next() else {
            let narrowed = match (&request.backend, &request.adapter) {
                (None, None) => String::new(),
                (b, a) => format!(" (asked for backend {:?}, adapter {:?})", b, a),
            };
            return Err(Error::NoAdapter(format!("{INSTALL_HINT}{narrowed}")));
        };
        let (device, queue) = open_device(&adapter).await?;
        Ok(GpuContext { instance, adapter, device, queue })
    }

    /// A one-line name: `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)`.
    pub fn adapter_name(&self) -> String {
        describe(&self.adapter.get_info())
    }
}

/// A device on `adapter` with tilelight's limits and the optional features it has
/// (what a host that picks its own adapter, as the browser page does, calls).
pub async fn open_device(adapter: &wgpu::Adapter) -> Result<(wgpu::Device, wgpu::Queue)> {
    let features = required_features() | (optional_features() & adapter.features());
    let limits = required_limits().or_better_values_from(&adapter.limits());
    adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("tilelight device"),
            required_features: features,
            required_limits: limits,
            ..Default::default()
        })
        .await
        .map_err(|e| Error::RequestDevice(e.to_string()))
}

/// An adapter in one line, as [`GpuContext::adapter_name`] gives it.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}
