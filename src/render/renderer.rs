//! Draws the scene (sky, ground, the flag's shadow, pole, flag, overlays) into any colour
//! target: the window's surface or an offscreen texture.

use super::gpu::Gpu;
use super::mesh::{self, ClothVertex, SolidMesh, SolidVertex};
use super::DEPTH_FORMAT;
use crate::model::{FrameOptions, LegendLayout, SceneView, ViewMode};
use crate::sim::cloth::POLE_LENGTH;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

/// The scene shader, from `shaders/scene.wgsl`.
const SHADER: &str = include_str!("../../shaders/scene.wgsl");

/// Direction toward the sun.
pub fn light_direction() -> Vec3 {
    Vec3::new(0.45, 0.85, 0.35).normalize()
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    inv_view_proj: [[f32; 4]; 4],
    shadow: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    params: [f32; 4],
    viewport: [f32; 4],
    mode: [u32; 4],
    legend: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    colour: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

fn upload_solid(device: &wgpu::Device, m: &SolidMesh, label: &str) -> GpuMesh {
    GpuMesh {
        vertices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&m.vertices),
            usage: wgpu::BufferUsages::VERTEX,
        }),
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&m.indices),
            usage: wgpu::BufferUsages::INDEX,
        }),
        count: m.indices.len() as u32,
    }
}

/// Cloth buffers for one mesh size: vertices rewritten every frame, indices built once.
struct ClothBuffers {
    nx: usize,
    ny: usize,
    vertices: wgpu::Buffer,
    triangles: wgpu::Buffer,
    triangle_count: u32,
    lines: wgpu::Buffer,
    line_count: u32,
}

/// The scene renderer: pipelines, static meshes and the cloth's buffers.
pub struct Renderer {
    format: wgpu::TextureFormat,
    sample_count: u32,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    texture_layout: wgpu::BindGroupLayout,
    texture_group: wgpu::BindGroup,
    sampler: wgpu::Sampler,
    sky: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    cloth_pipeline: wgpu::RenderPipeline,
    shadow: wgpu::RenderPipeline,
    lines: wgpu::RenderPipeline,
    solid: wgpu::RenderPipeline,
    legend: wgpu::RenderPipeline,
    cylinder: GpuMesh,
    sphere: GpuMesh,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    pole_instances: u32,
    marker_instances: u32,
    cloth: Option<ClothBuffers>,
    vertex_scratch: Vec<ClothVertex>,
    normal_scratch: Vec<Vec3>,
    instance_scratch: Vec<Instance>,
    legend_visible: bool,
    wireframe: bool,
}

const CLOTH_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32];
const SOLID_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4
];

fn cloth_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<ClothVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &CLOTH_ATTRIBUTES,
    }
}

impl Renderer {
    /// A renderer drawing into targets of `format` with `sample_count` samples, the flag
    /// textured with `flag`.
    pub fn new(
        gpu: &Gpu,
        format: wgpu::TextureFormat,
        sample_count: u32,
        flag: &image::RgbaImage,
    ) -> Renderer {
        let device = &gpu.device;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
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
        let texture_group = Self::texture_group(gpu, &texture_layout, &sampler, flag);
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("scene"),
            bind_group_layouts: &[Some(&globals_layout), Some(&texture_layout)],
            immediate_size: 0,
        });

        let multisample = wgpu::MultisampleState {
            count: sample_count,
            mask: !0,
            alpha_to_coverage_enabled: false,
        };
        let depth = |write: bool, compare: wgpu::CompareFunction| wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: wgpu::StencilState::default(),
            bias: wgpu::DepthBiasState::default(),
        };
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let pipeline = |label: &str,
                        vs: &str,
                        fs: &str,
                        buffers: &[Option<wgpu::VertexBufferLayout>],
                        topology: wgpu::PrimitiveTopology,
                        depth_stencil: wgpu::DepthStencilState,
                        blend: Option<wgpu::BlendState>| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth_stencil),
                multisample,
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        use wgpu::CompareFunction as C;
        use wgpu::PrimitiveTopology as T;
        let sky = pipeline(
            "sky",
            "vs_sky",
            "fs_sky",
            &[],
            T::TriangleList,
            depth(false, C::LessEqual),
            None,
        );
        let ground = pipeline(
            "ground",
            "vs_ground",
            "fs_ground",
            &[],
            T::TriangleList,
            depth(true, C::Less),
            None,
        );
        let cloth_pipeline = pipeline(
            "cloth",
            "vs_cloth",
            "fs_cloth",
            &[Some(cloth_layout())],
            T::TriangleList,
            depth(true, C::Less),
            None,
        );
        // The shadow marks each pixel once (stencil), so overlapping folds do not darken twice.
        let mut shadow_depth = depth(false, C::LessEqual);
        let once = wgpu::StencilFaceState {
            compare: C::Equal,
            fail_op: wgpu::StencilOperation::Keep,
            depth_fail_op: wgpu::StencilOperation::Keep,
            pass_op: wgpu::StencilOperation::IncrementClamp,
        };
        shadow_depth.stencil = wgpu::StencilState {
            front: once,
            back: once,
            read_mask: 0xff,
            write_mask: 0xff,
        };
        let shadow = pipeline(
            "shadow",
            "vs_shadow",
            "fs_shadow",
            &[Some(cloth_layout())],
            T::TriangleList,
            shadow_depth,
            blend,
        );
        let lines = pipeline(
            "lines",
            "vs_lines",
            "fs_lines",
            &[Some(cloth_layout())],
            T::LineList,
            depth(false, C::LessEqual),
            blend,
        );
        let solid_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<SolidVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &SOLID_ATTRIBUTES,
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &INSTANCE_ATTRIBUTES,
            }),
        ];
        let solid = pipeline(
            "solid",
            "vs_solid",
            "fs_solid",
            &solid_layouts,
            T::TriangleList,
            depth(true, C::Less),
            None,
        );
        let legend = pipeline(
            "legend",
            "vs_legend",
            "fs_legend",
            &[],
            T::TriangleList,
            depth(false, C::Always),
            None,
        );
        let instance_capacity = 64;
        Renderer {
            format,
            sample_count,
            globals,
            globals_group,
            texture_layout,
            texture_group,
            sampler,
            sky,
            ground,
            cloth_pipeline,
            shadow,
            lines,
            solid,
            legend,
            cylinder: upload_solid(device, &mesh::cylinder(24), "cylinder"),
            sphere: upload_solid(device, &mesh::sphere(12), "sphere"),
            instances: Self::instance_buffer(device, instance_capacity),
            instance_capacity,
            pole_instances: 0,
            marker_instances: 0,
            cloth: None,
            vertex_scratch: Vec::new(),
            normal_scratch: Vec::new(),
            instance_scratch: Vec::new(),
            legend_visible: false,
            wireframe: false,
        }
    }

    /// The colour format this renderer draws into.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    /// Samples per pixel of the targets this renderer draws into.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("instances"),
            size: (capacity * std::mem::size_of::<Instance>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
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

    /// Use `image` as the flag's texture from now on.
    pub fn set_texture(&mut self, gpu: &Gpu, image: &image::RgbaImage) {
        self.texture_group = Self::texture_group(gpu, &self.texture_layout, &self.sampler, image);
    }

    /// Upload this frame's cloth, pole and uniforms for a `width × height` target. The scene
    /// need not be the solver's own state (the viewer draws one interpolated between the
    /// last two solver steps).
    pub fn prepare(
        &mut self,
        gpu: &Gpu,
        scene: &SceneView<'_>,
        options: &FrameOptions,
        width: u32,
        height: u32,
    ) {
        let grid = scene.grid;
        let device = &gpu.device;
        let needs_buffers = self
            .cloth
            .as_ref()
            .is_none_or(|c| c.nx != grid.nx || c.ny != grid.ny);
        if needs_buffers {
            let triangles: Vec<u32> = grid.triangles.iter().flatten().copied().collect();
            let lines = mesh::grid_lines(grid);
            self.cloth = Some(ClothBuffers {
                nx: grid.nx,
                ny: grid.ny,
                vertices: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("cloth vertices"),
                    size: (grid.len() * std::mem::size_of::<ClothVertex>()) as u64,
                    usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                triangles: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("cloth triangles"),
                    contents: bytemuck::cast_slice(&triangles),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                triangle_count: triangles.len() as u32,
                lines: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("cloth lines"),
                    contents: bytemuck::cast_slice(&lines),
                    usage: wgpu::BufferUsages::INDEX,
                }),
                line_count: lines.len() as u32,
            });
        }
        mesh::cloth_vertices(
            grid,
            scene.positions,
            &mut self.vertex_scratch,
            &mut self.normal_scratch,
        );
        if let Some(c) = &self.cloth {
            gpu.queue
                .write_buffer(&c.vertices, 0, bytemuck::cast_slice(&self.vertex_scratch));
        }

        // Pole, finial and the markers of S.
        let capsule = scene.pole;
        let r = capsule.radius;
        self.instance_scratch.clear();
        self.instance_scratch.push(Instance {
            model: (Mat4::from_translation(capsule.foot)
                * Mat4::from_scale(Vec3::new(r, POLE_LENGTH, r)))
            .to_cols_array_2d(),
            colour: [0.55, 0.42, 0.30, 1.0],
        });
        self.instance_scratch.push(Instance {
            model: (Mat4::from_translation(capsule.foot + Vec3::Y * (POLE_LENGTH + r * 1.6))
                * Mat4::from_scale(Vec3::splat(r * 2.4)))
            .to_cols_array_2d(),
            colour: [0.93, 0.76, 0.25, 1.0],
        });
        self.pole_instances = 1;
        if options.show_attachments {
            for &s in &grid.attached {
                self.instance_scratch.push(Instance {
                    model: (Mat4::from_translation(scene.positions[s as usize])
                        * Mat4::from_scale(Vec3::splat(r * 1.9)))
                    .to_cols_array_2d(),
                    colour: [0.95, 0.45, 0.10, 1.0],
                });
            }
        }
        self.marker_instances = self.instance_scratch.len() as u32 - 1;
        if self.instance_scratch.len() > self.instance_capacity {
            self.instance_capacity = self.instance_scratch.len().next_power_of_two();
            self.instances = Self::instance_buffer(device, self.instance_capacity);
        }
        gpu.queue.write_buffer(
            &self.instances,
            0,
            bytemuck::cast_slice(&self.instance_scratch),
        );

        let aspect = width as f32 / height.max(1) as f32;
        let view_proj = options.camera.view_proj(aspect);
        let l = light_direction();
        let h = scene.ground_height + 0.002;
        let shadow = Mat4::from_cols(
            Vec4::X,
            Vec4::new(-l.x / l.y, 0.0, -l.z / l.y, 0.0),
            Vec4::Z,
            Vec4::new(l.x / l.y * h, h, l.z / l.y * h, 1.0),
        );
        self.legend_visible = options.view == ViewMode::Strain;
        let legend = LegendLayout::for_viewport(width as f32, height as f32);
        self.wireframe = options.wireframe;
        let globals = Globals {
            view_proj: view_proj.to_cols_array_2d(),
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            shadow: shadow.to_cols_array_2d(),
            eye: options.camera.eye().extend(1.0).to_array(),
            light_dir: l.extend(0.0).to_array(),
            params: [scene.tau_c, scene.ground_height, 0.0, 0.0],
            viewport: [width as f32, height as f32, 0.0, 0.0],
            mode: [view_code(options.view), 0, 0, 0],
            legend: [legend.x, legend.y, legend.width, legend.height],
        };
        gpu.queue
            .write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
    }

    /// Record the scene into `encoder`: `color` (multisampled when `resolve` is given) and
    /// `depth` (of [`DEPTH_FORMAT`]), cleared first. Call [`Renderer::prepare`] before.
    pub fn render(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
    ) {
        self.render_viewport(encoder, color, resolve, depth, None);
    }

    /// As [`Renderer::render`], drawing the scene into the pixel rectangle `[x, y, w, h]` of
    /// the target only (the window leaves room for the side panel); `None` is the whole target.
    pub fn render_viewport(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
        viewport: Option<[f32; 4]>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0),
                    store: wgpu::StoreOp::Discard,
                }),
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if let Some([x, y, w, h]) = viewport {
            pass.set_viewport(x, y, w, h, 0.0, 1.0);
        }
        pass.set_bind_group(0, &self.globals_group, &[]);
        pass.set_bind_group(1, &self.texture_group, &[]);
        // Opaque geometry front to back (cloth, pole, ground), then what blends over it, and
        // the sky last behind everything: hidden pixels are never shaded, which matters on a
        // CPU rasteriser.
        if let Some(c) = &self.cloth {
            pass.set_pipeline(&self.cloth_pipeline);
            pass.set_vertex_buffer(0, c.vertices.slice(..));
            pass.set_index_buffer(c.triangles.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..c.triangle_count, 0, 0..1);
        }
        pass.set_pipeline(&self.solid);
        pass.set_vertex_buffer(1, self.instances.slice(..));
        pass.set_vertex_buffer(0, self.cylinder.vertices.slice(..));
        pass.set_index_buffer(self.cylinder.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.cylinder.count, 0, 0..self.pole_instances);
        pass.set_vertex_buffer(0, self.sphere.vertices.slice(..));
        pass.set_index_buffer(self.sphere.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(
            0..self.sphere.count,
            0,
            self.pole_instances..self.pole_instances + self.marker_instances,
        );
        pass.set_pipeline(&self.ground);
        pass.draw(0..6, 0..1);
        if let Some(c) = &self.cloth {
            pass.set_pipeline(&self.shadow);
            pass.set_stencil_reference(0);
            pass.set_vertex_buffer(0, c.vertices.slice(..));
            pass.set_index_buffer(c.triangles.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..c.triangle_count, 0, 0..1);
            if self.wireframe {
                pass.set_pipeline(&self.lines);
                pass.set_index_buffer(c.lines.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..c.line_count, 0, 0..1);
            }
        }
        pass.set_pipeline(&self.sky);
        pass.draw(0..3, 0..1);
        if self.legend_visible {
            pass.set_pipeline(&self.legend);
            pass.draw(0..6, 0..1);
        }
    }
}

/// The view mode as the shader's `mode.x` reads it.
fn view_code(view: ViewMode) -> u32 {
    match view {
        ViewMode::Shaded => 0,
        ViewMode::Strain => 1,
        ViewMode::Mask => 2,
    }
}
