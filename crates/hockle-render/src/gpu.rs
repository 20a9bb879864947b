//! GPU instance, adapter, device and queue for offscreen rendering.

use super::RenderError;

/// A wgpu device and queue with the adapter they came from.
#[derive(Clone, Debug)]
pub struct GpuContext {
    /// The adapter in use.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// Opens an adapter without any window or display. Honours `WGPU_BACKEND`,
    /// `WGPU_ADAPTER_NAME` and `WGPU_POWER_PREF`.
    ///
    /// # Errors
    /// [`RenderError::NoAdapter`] (naming the package to install) when none exists.
    pub fn new_headless() -> Result<Self, RenderError> {
        pollster::block_on(Self::new_headless_async())
    }

    async fn new_headless_async() -> Result<Self, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pick_adapter(&instance).await?;
        Self::from_adapter(adapter).await
    }

    /// Opens a device on `adapter` with downlevel limits raised to the adapter's texture size.
    ///
    /// # Errors
    /// [`RenderError::Device`] when the device cannot be created.
    pub async fn from_adapter(adapter: wgpu::Adapter) -> Result<Self, RenderError> {
        let limits = wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits());
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("hockle device"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                ..Default::default()
            })
            .await?;
        Ok(GpuContext {
            adapter,
            device,
            queue,
        })
    }

    /// A one-line description of the adapter ("llvmpipe (…) Vulkan Cpu").
    pub fn adapter_summary(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
    }
}

async fn pick_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter, RenderError> {
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let wanted = wanted.to_lowercase();
        let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        return adapters
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&wanted))
            .ok_or_else(|| {
                RenderError::NoAdapter(format!(
                    "WGPU_ADAPTER_NAME={wanted} matches none of {names:?}"
                ))
            });
    }
    instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            compatible_surface: None,
            ..Default::default()
        })
        .await
        .map_err(|e| RenderError::NoAdapter(e.to_string()))
}
