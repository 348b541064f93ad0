//! The flag's texture: uploaded (shrunk to the adapter's limit if need be), sampled with
//! clamped edges, and bound as the shader's group 1.

use super::gpu::Gpu;

/// The flag's texture, its sampler and their bind group.
pub struct FlagTexture {
    /// The bind group's layout, for the pipeline layout.
    pub layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    /// The bound texture and sampler.
    pub group: wgpu::BindGroup,
}

impl FlagTexture {
    /// `flag` uploaded and bound.
    pub fn new(gpu: &Gpu, flag: &image::RgbaImage) -> FlagTexture {
        let device = &gpu.device;
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("flag texture"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("flag"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let group = texture_group(gpu, &texture_layout, &sampler, flag);
        FlagTexture {
            layout: texture_layout,
            sampler,
            group,
        }
    }

    /// Bind `image` instead, from now on.
    pub fn set(&mut self, gpu: &Gpu, image: &image::RgbaImage) {
        self.group = texture_group(gpu, &self.layout, &self.sampler, image);
    }
}

fn texture_group(
    gpu: &Gpu,
    layout: &wgpu::BindGroupLayout,
    sampler: &wgpu::Sampler,
    image: &image::RgbaImage,
) -> wgpu::BindGroup {
    let max = gpu.device.limits().max_texture_dimension_2d;
    let resized;
    let image = if image.width() > max || image.height() > max {
        resized = image::imageops::resize(
            image,
            image.width().min(max),
            image.height().min(max),
            image::imageops::FilterType::Triangle,
        );
        &resized
    } else {
        image
    };
    let size = wgpu::Extent3d {
        width: image.width().max(1),
        height: image.height().max(1),
        depth_or_array_layers: 1,
    };
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("flag"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        image.as_raw(),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * size.width),
            rows_per_image: Some(size.height),
        },
        size,
    );
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("flag texture"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(sampler),
            },
        ],
    })
}
