//! An offscreen colour + depth target, and reading its pixels back into an image: what
//! `drape render` and the screenshot tests draw into.

use super::gpu::{Gpu, RenderError};
use super::DEPTH_FORMAT;

/// The colour format of offscreen renders (sRGB, so PNGs look as on screen).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Textures of one offscreen size.
pub struct OffscreenTarget {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    readback: Readback,
    linear_view: bool,
}

/// A buffer that a colour texture is copied into and read back from, row padding handled.
pub struct Readback {
    buffer: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
}

impl Readback {
    /// A readback buffer for `width × height` RGBA8 or BGRA8 textures.
    pub fn new(gpu: &Gpu, width: u32, height: u32) -> Readback {
        let padded_row = (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Readback {
            buffer,
            width,
            height,
            padded_row,
        }
    }

    /// Record a copy of `texture` (of this size) into the buffer.
    pub fn copy_from(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Wait for the GPU and return the copied pixels as RGBA (BGRA `format`s are swizzled).
    pub fn read(
        &self,
        gpu: &Gpu,
        format: wgpu::TextureFormat,
    ) -> Result<image::RgbaImage, RenderError> {
        let (tx, rx) = std::sync::mpsc::channel();
        self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let mut pixels = Vec::with_capacity((4 * self.width * self.height) as usize);
        {
            let data = self
                .buffer
                .get_mapped_range(..)
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            for row in data
                .chunks(self.padded_row as usize)
                .take(self.height as usize)
            {
                pixels.extend_from_slice(&row[..(4 * self.width) as usize]);
            }
        }
        self.buffer.unmap();
        if matches!(
            format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        ) {
            for p in pixels.chunks_mut(4) {
                p.swap(0, 2);
            }
        }
        image::RgbaImage::from_raw(self.width, self.height, pixels)
            .ok_or_else(|| RenderError::Readback("image size mismatch".into()))
    }
}

fn texture(
    gpu: &Gpu,
    label: &str,
    width: u32,
    height: u32,
    samples: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl OffscreenTarget {
    /// A target of `width × height` pixels with `samples` samples per pixel.
    pub fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> OffscreenTarget {
        let (width, height) = (width.max(1), height.max(1));
        let linear_view = gpu.supports_view_formats();
        let linear_formats = [OFFSCREEN_FORMAT.remove_srgb_suffix()];
        let resolved = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            // A linear view too, for UI drawn in gamma space (egui) over the scene.
            view_formats: if linear_view { &linear_formats } else { &[] },
        });
        let msaa_view = (samples > 1).then(|| {
            texture(
                gpu,
                "offscreen msaa",
                width,
                height,
                samples,
                OFFSCREEN_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth_view = texture(
            gpu,
            "offscreen depth",
            width,
            height,
            samples,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        OffscreenTarget {
            width,
            height,
            resolved_view: resolved.create_view(&Default::default()),
            resolved,
            msaa_view,
            depth_view,
            readback: Readback::new(gpu, width, height),
            linear_view,
        }
    }

    /// The view to draw into, the resolve target (with MSAA) and the depth view.
    pub fn views(
        &self,
    ) -> (
        &wgpu::TextureView,
        Option<&wgpu::TextureView>,
        &wgpu::TextureView,
    ) {
        match &self.msaa_view {
            Some(msaa) => (msaa, Some(&self.resolved_view), &self.depth_view),
            None => (&self.resolved_view, None, &self.depth_view),
        }
    }

    /// A view of the final colour for UI drawn over the scene, and its format: linear
    /// (non-sRGB), as egui expects, where the adapter allows such a view; else the sRGB one.
    pub fn ui_view(&self) -> (wgpu::TextureView, wgpu::TextureFormat) {
        let format = if self.linear_view {
            OFFSCREEN_FORMAT.remove_srgb_suffix()
        } else {
            OFFSCREEN_FORMAT
        };
        let view = self.resolved.create_view(&wgpu::TextureViewDescriptor {
            format: Some(format),
            ..Default::default()
        });
        (view, format)
    }

    /// Record a copy of the colour into the readback buffer.
    pub fn copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        self.readback.copy_from(encoder, &self.resolved);
    }

    /// Wait for the GPU and return the copied pixels (after [`OffscreenTarget::copy_out`]).
    pub fn read(&self, gpu: &Gpu) -> Result<image::RgbaImage, RenderError> {
        self.readback.read(gpu, OFFSCREEN_FORMAT)
    }
}
