//! The GPU context: which adapter to use and the device made from it.
//!
//! Choice: the backends of `--backend` or `WGPU_BACKEND` (default: all), the
//! adapters whose name contains `--adapter` or `WGPU_ADAPTER_NAME` (default:
//! any), and among those Vulkan first, then a discrete GPU before an
//! integrated one before a software one. On a machine without a GPU that is
//! Mesa's lavapipe (llvmpipe through Vulkan) rather than llvmpipe through GL.
//! The device takes the adapter's own limits, so big batches fit.

use crate::error::Error;

/// What the user asked for.
#[derive(Clone, Debug, Default)]
pub struct AdapterRequest {
    /// A substring of the adapter's name (case-insensitive); `WGPU_ADAPTER_NAME` if `None`.
    pub name: Option<String>,
    /// Backends by wgpu's names (`vulkan`, `gl`, `metal`, `dx12`, comma-separated);
    /// `WGPU_BACKEND` if `None`.
    pub backends: Option<String>,
}

/// A device ready for the kernels.
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter says about itself.
    pub info: wgpu::AdapterInfo,
    /// The limits the device was created with (the adapter's).
    pub limits: wgpu::Limits,
    /// Set (with the reason) when the device is lost.
    lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
}

/// The instance for `request`'s backends, or for `only` when given.
fn instance(
    request: &AdapterRequest,
    only: Option<wgpu::Backends>,
) -> Result<wgpu::Instance, Error> {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle().with_env();
    if let Some(only) = only {
        desc.backends = only;
    } else if let Some(names) = &request.backends {
        desc.backends = wgpu::Backends::from_comma_list(names);
        if desc.backends.is_empty() {
            return Err(Error::Invalid(format!(
                "no backend called \"{names}\": use vulkan, gl, metal or dx12 (comma-separated)"
            )));
        }
    }
    Ok(wgpu::Instance::new(desc))
}

/// Every adapter wgpu finds for `request`'s backends, best first. Without an
/// explicit backend, an instance of Vulkan alone is tried first, then one of
/// every backend: merely starting the GL backend probes for a Wayland
/// display, which on a headless machine prints "XDG_RUNTIME_DIR is invalid"
/// twice (and is slow), so it is started only when Vulkan finds nothing.
pub fn adapters(request: &AdapterRequest) -> Result<Vec<wgpu::Adapter>, Error> {
    let explicit = request.backends.is_some() || std::env::var("WGPU_BACKEND").is_ok();
    let mut found = Vec::new();
    if !explicit {
        let vulkan = instance(request, Some(wgpu::Backends::VULKAN))?;
        found = pollster::block_on(vulkan.enumerate_adapters(wgpu::Backends::VULKAN));
    }
    if found.is_empty() {
        let instance = instance(request, None)?;
        found = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    }
    let wanted = request
        .name
        .clone()
        .or_else(|| std::env::var("WGPU_ADAPTER_NAME").ok())
        .map(|s| s.to_lowercase());
    if let Some(name) = &wanted {
        found.retain(|a| a.get_info().name.to_lowercase().contains(name.as_str()));
    }
    found.sort_by_key(|a| rank(&a.get_info()));
    Ok(found)
}

/// Lower is better: Vulkan first, then real GPUs before software ones.
fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
        _ => 2,
    };
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    (backend, kind)
}

/// A warning for an adapter far slower than the machine could likely have:
/// a software rasteriser over OpenGL (Mesa's llvmpipe through GL, where
/// the kernels run 5–10 times slower than on llvmpipe through Vulkan,
/// lavapipe), naming the package that gives the fast path.
pub fn slow_adapter_warning(info: &wgpu::AdapterInfo) -> Option<String> {
    let software = info.device_type == wgpu::DeviceType::Cpu
        || info.name.to_lowercase().contains("llvmpipe")
        || info.name.to_lowercase().contains("softpipe");
    (software && info.backend == wgpu::Backend::Gl).then(|| {
        format!(
            "warning: the adapter is {} through OpenGL, a software rasteriser 5–10 times slower \
             than Mesa's software Vulkan driver (lavapipe); install it (Debian/Ubuntu: apt-get install \
             mesa-vulkan-drivers) for the fast path, or name a GPU with --adapter",
            info.name
        )
    })
}

/// Says on stderr which adapter was opened, and warns if it is a slow one
/// ([`slow_adapter_warning`]): every command that opens a device says it
/// the same way, so a machine without lavapipe is noticed in a long run too.
pub fn announce(info: &wgpu::AdapterInfo) {
    eprintln!("adapter: {}", describe(info));
    if let Some(warning) = slow_adapter_warning(info) {
        eprintln!("{warning}");
    }
}

/// One line about an adapter, for logs and `bodygen adapters`.
pub fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} ({:?}, {:?}, driver {} {})",
        info.name, info.backend, info.device_type, info.driver, info.driver_info
    )
}

impl GpuContext {
    /// Opens the best adapter for `request`.
    pub fn new(request: &AdapterRequest) -> Result<GpuContext, Error> {
        let adapter = adapters(request)?.into_iter().next().ok_or_else(|| {
            Error::Gpu(
                "no GPU adapter found: install Mesa's software Vulkan driver (apt-get install mesa-vulkan-drivers) \
                 or a GPU driver, or pick another backend with --backend / WGPU_BACKEND (vulkan, gl) and check \
                 --adapter / WGPU_ADAPTER_NAME; `bodygen adapters` lists what is there"
                    .to_string(),
            )
        })?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("bodygen"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc)).map_err(|e| {
            Error::Gpu(format!("adapter {} refused a device: {e}", describe(&info)))
        })?;
        let lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let flag = std::sync::Arc::clone(&lost);
        device.set_device_lost_callback(move |reason, message| {
            if reason != wgpu::DeviceLostReason::Destroyed
                && let Ok(mut slot) = flag.lock()
            {
                *slot = Some(format!("{reason:?}: {message}"));
            }
        });
        Ok(GpuContext {
            device,
            queue,
            info,
            limits,
            lost,
        })
    }

    /// Runs `f` inside a validation error scope; a validation error, or the
    /// device having been lost, is an error naming `kernel`.
    pub fn checked<T>(&self, kernel: &str, f: impl FnOnce() -> T) -> Result<T, Error> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let validation = pollster::block_on(scope.pop());
        self.alive(kernel)?;
        match validation {
            None => Ok(out),
            Some(e) => Err(Error::Gpu(format!("kernel {kernel}: {e}"))),
        }
    }

    /// An error naming `kernel` if the device has been lost.
    pub fn alive(&self, kernel: &str) -> Result<(), Error> {
        match self.lost.lock().ok().and_then(|l| l.clone()) {
            Some(reason) => Err(Error::Gpu(format!(
                "kernel {kernel}: the GPU device {} was lost ({reason}); results after it are not valid",
                self.info.name
            ))),
            None => Ok(()),
        }
    }
}
