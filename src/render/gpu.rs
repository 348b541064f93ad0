//! The GPU: instance, adapter choice and device, for a window surface or headless rendering.

use thiserror::Error;

/// Errors from setting up or using the GPU.
#[derive(Debug, Error)]
pub enum RenderError {
    /// No adapter at all (no GPU and no software Vulkan).
    #[error("no GPU adapter found; on Linux without a GPU install mesa-vulkan-drivers")]
    NoAdapter,
    /// `WGPU_ADAPTER_NAME` named an adapter that is not there.
    #[error("no GPU adapter matches WGPU_ADAPTER_NAME='{wanted}'; available: {available}")]
    NoMatchingAdapter {
        /// The requested name.
        wanted: String,
        /// The adapters found.
        available: String,
    },
    /// The adapter would not give a device.
    #[error("the GPU adapter '{adapter}' refused a device: {message}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        message: String,
    },
    /// Reading the rendered image back failed.
    #[error("reading the rendered image back failed: {0}")]
    Readback(String),
    /// An image could not be read or written.
    #[error("{0}")]
    Image(String),
}

/// An instance, the chosen adapter, and its device and queue.
#[derive(Debug)]
pub struct Gpu {
    /// The wgpu instance (backends from `WGPU_BACKEND`).
    pub instance: wgpu::Instance,
    /// The chosen adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

fn rank(kind: wgpu::DeviceType) -> u8 {
    match kind {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// Pick an adapter: the one `WGPU_ADAPTER_NAME` names if set, else a real GPU before a
/// virtual one before a CPU one (lavapipe), among those that can draw to `surface`.
pub async fn choose_adapter(
    instance: &wgpu::Instance,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<wgpu::Adapter, RenderError> {
    let mut adapters: Vec<wgpu::Adapter> = instance
        .enumerate_adapters(wgpu::Backends::all())
        .await
        .into_iter()
        .filter(|a| surface.is_none_or(|s| a.is_surface_supported(s)))
        .collect();
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let lower = wanted.to_lowercase();
        let available = adapters
            .iter()
            .map(|a| a.get_info().name)
            .collect::<Vec<_>>()
            .join(", ");
        return adapters
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&lower))
            .ok_or(RenderError::NoMatchingAdapter { wanted, available });
    }
    adapters.sort_by_key(|a| rank(a.get_info().device_type));
    adapters.into_iter().next().ok_or(RenderError::NoAdapter)
}

impl Gpu {
    /// A GPU for `adapter`, with default limits lowered to what the adapter offers.
    pub async fn from_adapter(
        instance: wgpu::Instance,
        adapter: wgpu::Adapter,
    ) -> Result<Gpu, RenderError> {
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("drape"),
                required_features: wgpu::Features::empty(),
                required_limits: wgpu::Limits::downlevel_defaults()
                    .using_resolution(adapter.limits()),
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            })
            .await
            .map_err(|e| RenderError::Device {
                adapter: adapter.get_info().name,
                message: e.to_string(),
            })?;
        // A wgpu validation error is a bug or an unsupported adapter: log it rather than
        // panic, so the window stays up and the error can be reported.
        device.on_uncaptured_error(std::sync::Arc::new(|e| log::error!("GPU error: {e}")));
        Ok(Gpu {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// A GPU for rendering without a window.
    pub fn headless() -> Result<Gpu, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(choose_adapter(&instance, None))?;
        pollster::block_on(Gpu::from_adapter(instance, adapter))
    }

    /// Whether textures can have views of another format (an sRGB texture seen as linear,
    /// for egui). GL adapters often cannot.
    pub fn supports_view_formats(&self) -> bool {
        self.adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VIEW_FORMATS)
    }

    /// The adapter's name and kind, for logs and the UI.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.device_type, info.backend)
    }

    /// Samples per pixel: 4 where `format` and the depth format support it, else 1. CPU
    /// adapters (lavapipe) default to 1, since 4x MSAA costs them about 2.8x the frame time;
    /// `DRAPE_MSAA=1` or `DRAPE_MSAA=4` overrides.
    pub fn sample_count(&self, format: wgpu::TextureFormat) -> u32 {
        let ok = |f: wgpu::TextureFormat| {
            self.adapter
                .get_texture_format_features(f)
                .flags
                .sample_count_supported(4)
        };
        let wanted = match std::env::var("DRAPE_MSAA").as_deref() {
            Ok("1") => 1,
            Ok("4") => 4,
            _ if self.adapter.get_info().device_type == wgpu::DeviceType::Cpu => 1,
            _ => 4,
        };
        if wanted == 4 && ok(format) && ok(super::DEPTH_FORMAT) {
            4
        } else {
            1
        }
    }
}
