//! Errors of the renderer.

/// What went wrong while setting up the GPU or drawing a frame.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No wgpu adapter (GPU or software rasterizer) is available.
    #[error(
        "no GPU adapter found: install mesa-vulkan-drivers (lavapipe, a CPU Vulkan driver: \
         `apt-get install mesa-vulkan-drivers libvulkan1`) or a GPU driver; WGPU_BACKEND=vulkan|gl \
         picks a backend, WGPU_ADAPTER_NAME an adapter ({0})"
    )]
    NoAdapter(String),
    /// The adapter refused to open a device.
    #[error("could not open the GPU device: {0}")]
    Device(#[from] wgpu::RequestDeviceError),
    /// The requested image size cannot be rendered.
    #[error("invalid image size {width}×{height}: {reason}")]
    InvalidSize {
        /// Requested width (pixels).
        width: u32,
        /// Requested height (pixels).
        height: u32,
        /// Why it was refused.
        reason: String,
    },
    /// The snapshot has no drawable geometry.
    #[error("the snapshot cannot be drawn: {0}")]
    Snapshot(String),
    /// Copying the frame back from the GPU failed.
    #[error("reading the frame back from the GPU failed: {0}")]
    Readback(String),
}
