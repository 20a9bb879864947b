//! Offscreen render targets (4× MSAA colour and depth, resolved to one sample) and the
//! readback of a texture into an image, with rows padded to 256 bytes for the copy.

use super::RenderError;
use super::gpu::GpuContext;

/// Colour format of every target: 8-bit sRGB, so readback bytes are display-ready.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Depth format.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// MSAA sample count.
pub const SAMPLE_COUNT: u32 = 4;

/// The textures one frame is drawn into.
#[derive(Debug)]
pub struct RenderTarget {
    /// Size in pixels (width, height).
    pub size: (u32, u32),
    /// Multisampled colour view (drawn into).
    pub msaa_view: wgpu::TextureView,
    /// Multisampled depth view.
    pub depth_view: wgpu::TextureView,
    /// The single-sampled resolved colour texture (read back or shown by the viewer).
    pub resolved: wgpu::Texture,
    /// View of `resolved`.
    pub resolved_view: wgpu::TextureView,
    /// View of `resolved` that reads the stored sRGB bytes without decoding them
    /// (`Rgba8Unorm`), for egui, which blends in gamma space; the decoding view where the
    /// device cannot reinterpret formats.
    pub display_view: wgpu::TextureView,
}

impl RenderTarget {
    /// Creates the textures for `size`.
    ///
    /// # Errors
    /// [`RenderError::InvalidSize`] for a zero or over-limit size.
    pub fn new(gpu: &GpuContext, size: (u32, u32)) -> Result<Self, RenderError> {
        let max = gpu.device.limits().max_texture_dimension_2d;
        if size.0 == 0 || size.1 == 0 || size.0 > max || size.1 > max {
            return Err(RenderError::InvalidSize {
                width: size.0,
                height: size.1,
                reason: format!("each side must be between 1 and {max} pixels"),
            });
        }
        let extent = wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        };
        let reinterpret = gpu
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::VIEW_FORMATS);
        let display_formats: &[wgpu::TextureFormat] = if reinterpret {
            &[wgpu::TextureFormat::Rgba8Unorm]
        } else {
            &[]
        };
        let make = |label, format, samples, usage, view_formats| {
            gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: extent,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats,
            })
        };
        let msaa = make(
            "msaa colour",
            COLOR_FORMAT,
            SAMPLE_COUNT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            &[],
        );
        let depth = make(
            "depth",
            DEPTH_FORMAT,
            SAMPLE_COUNT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            &[],
        );
        let resolved = make(
            "resolved colour",
            COLOR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
            display_formats,
        );
        let display_view = resolved.create_view(&wgpu::TextureViewDescriptor {
            label: Some("resolved colour, sRGB bytes undecoded"),
            format: display_formats.first().copied(),
            ..Default::default()
        });
        Ok(RenderTarget {
            size,
            msaa_view: msaa.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            resolved_view: resolved.create_view(&Default::default()),
            display_view,
            resolved,
        })
    }
}

/// Bytes per row of a `width`-pixel RGBA8 row padded to `COPY_BYTES_PER_ROW_ALIGNMENT`.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let unpadded = width * 4;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

/// Copies an RGBA8 `texture` of `size` back to the CPU (blocking until the GPU is done).
///
/// # Errors
/// [`RenderError::Readback`] when mapping the buffer fails.
pub fn read_texture(
    gpu: &GpuContext,
    texture: &wgpu::Texture,
    size: (u32, u32),
) -> Result<image::RgbaImage, RenderError> {
    let (width, height) = size;
    let padded = padded_bytes_per_row(width);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = gpu
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("readback"),
        });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    gpu.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        // The receiver waits below; a send error only means it gave up.
        let _ = tx.send(r);
    });
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut pixels = Vec::with_capacity((width * height * 4) as usize);
    {
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        for row in data.chunks_exact(padded as usize).take(height as usize) {
            pixels.extend_from_slice(&row[..(width * 4) as usize]);
        }
    }
    buffer.unmap();
    image::RgbaImage::from_raw(width, height, pixels)
        .ok_or_else(|| RenderError::Readback("pixel buffer has the wrong length".into()))
}
