//! Draws the scene (sky, ground, the flag's shadow, pole, flag, overlays) into any colour
//! target: the window's surface or an offscreen texture.

use super::gpu::Gpu;
use super::layout::{self, light_direction};
use super::mesh::{self, ClothVertex, SolidMesh};
use super::pipelines::{Globals, GlobalsBinding, Instance, Pipelines};
use super::textures::FlagTexture;
use crate::model::{FrameOptions, LegendLayout, SceneView, ViewMode};
use glam::Vec3;
use wgpu::util::DeviceExt;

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
    globals: GlobalsBinding,
    texture: FlagTexture,
    pipelines: Pipelines,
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
        let globals = GlobalsBinding::new(device);
        let texture = FlagTexture::new(gpu, flag);
        let pipelines = Pipelines::new(
            device,
            format,
            sample_count,
            [&globals.layout, &texture.layout],
        );
        let instance_capacity = 64;
        Renderer {
            format,
            sample_count,
            globals,
            texture,
            pipelines,
            cylinder: upload_solid(
                device,
                &mesh::cylinder(layout::CYLINDER_SEGMENTS),
                "cylinder",
            ),
            sphere: upload_solid(device, &mesh::sphere(layout::SPHERE_SEGMENTS), "sphere"),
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

    /// Use `image` as the flag's texture from now on.
    pub fn set_texture(&mut self, gpu: &Gpu, image: &image::RgbaImage) {
        self.texture.set(gpu, image);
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
        self.upload_cloth(gpu, scene);
        self.upload_instances(gpu, scene, options);
        let aspect = width as f32 / height.max(1) as f32;
        let view_proj = options.camera.view_proj(aspect);
        let l = light_direction();
        let shadow = layout::shadow_projection(scene.ground_height);
        self.legend_visible = options.view == ViewMode::Strain;
        let legend = LegendLayout::for_viewport(width as f32, height as f32);
        self.wireframe = options.wireframe;
        let globals = Globals {
            view_proj: view_proj.to_cols_array_2d(),
            inv_view_proj: view_proj.inverse().to_cols_array_2d(),
            shadow: shadow.to_cols_array_2d(),
            eye: options.camera.eye().extend(1.0).to_array(),
            light_dir: l.extend(0.0).to_array(),
            params: [
                scene.tau_c,
                scene.ground_height - layout::GROUND_DRAWN_BELOW,
                0.0,
                0.0,
            ],
            viewport: [width as f32, height as f32, 0.0, 0.0],
            mode: [view_code(options.view), 0, 0, 0],
            legend: [legend.x, legend.y, legend.width, legend.height],
        };
        gpu.queue
            .write_buffer(&self.globals.buffer, 0, bytemuck::bytes_of(&globals));
    }

    /// The cloth's vertices, and its index buffers when the mesh size changed.
    fn upload_cloth(&mut self, gpu: &Gpu, scene: &SceneView<'_>) {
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
    }

    /// The pole, its finial and the markers of S, as instances of the unit meshes.
    fn upload_instances(&mut self, gpu: &Gpu, scene: &SceneView<'_>, options: &FrameOptions) {
        let (grid, device) = (scene.grid, &gpu.device);
        let instance = |(model, colour): (glam::Mat4, [f32; 4])| Instance {
            model: model.to_cols_array_2d(),
            colour,
        };
        self.instance_scratch.clear();
        self.instance_scratch
            .extend(layout::pole_parts(&scene.pole).map(instance));
        self.pole_instances = 1;
        if options.show_attachments {
            let r = scene.pole.radius;
            self.instance_scratch.extend(
                grid.attached
                    .iter()
                    .map(|&s| instance(layout::marker(scene.positions[s as usize], r))),
            );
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
        self.render_viewport(encoder, color, resolve, depth, None, true);
    }

    /// As [`Renderer::render`], drawing the scene into the pixel rectangle `[x, y, w, h]` of
    /// the target only (the window leaves room for the side panel); `None` is the whole target.
    /// With `clear` false the rest of the target keeps what is drawn there (the second flag
    /// of a comparison beside the first).
    pub fn render_viewport(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        color: &wgpu::TextureView,
        resolve: Option<&wgpu::TextureView>,
        depth: &wgpu::TextureView,
        viewport: Option<[f32; 4]>,
        clear: bool,
    ) {
        let mut pass = scene_pass(encoder, color, resolve, depth, clear);
        if let Some([x, y, w, h]) = viewport {
            pass.set_viewport(x, y, w, h, 0.0, 1.0);
        }
        pass.set_bind_group(0, &self.globals.group, &[]);
        pass.set_bind_group(1, &self.texture.group, &[]);
        let p = &self.pipelines;
        // Opaque geometry front to back (cloth, pole, ground), then what blends over it, and
        // the sky last behind everything: hidden pixels are never shaded, which matters on a
        // CPU rasteriser.
        if let Some(c) = &self.cloth {
            pass.set_pipeline(&p.cloth);
            pass.set_vertex_buffer(0, c.vertices.slice(..));
            pass.set_index_buffer(c.triangles.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..c.triangle_count, 0, 0..1);
        }
        pass.set_pipeline(&p.solid);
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
        pass.set_pipeline(&p.ground);
        pass.draw(0..6, 0..1);
        if let Some(c) = &self.cloth {
            pass.set_pipeline(&p.shadow);
            pass.set_stencil_reference(0);
            pass.set_vertex_buffer(0, c.vertices.slice(..));
            pass.set_index_buffer(c.triangles.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..c.triangle_count, 0, 0..1);
            if self.wireframe {
                pass.set_pipeline(&p.lines);
                pass.set_index_buffer(c.lines.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..c.line_count, 0, 0..1);
            }
        }
        pass.set_pipeline(&p.sky);
        pass.draw(0..3, 0..1);
        if self.legend_visible {
            pass.set_pipeline(&p.legend);
            pass.draw(0..6, 0..1);
        }
    }
}

/// The scene's render pass on `color` (resolved into `resolve` when multisampled) and
/// `depth`: the colour cleared to black or, with `clear` false, kept; depth and stencil
/// cleared.
fn scene_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    color: &wgpu::TextureView,
    resolve: Option<&wgpu::TextureView>,
    depth: &wgpu::TextureView,
    clear: bool,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("scene"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: resolve,
            ops: wgpu::Operations {
                load: if clear {
                    wgpu::LoadOp::Clear(wgpu::Color::BLACK)
                } else {
                    wgpu::LoadOp::Load
                },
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
    })
}

/// The view mode as the shader's `mode.x` reads it.
fn view_code(view: ViewMode) -> u32 {
    match view {
        ViewMode::Shaded => 0,
        ViewMode::Strain => 1,
        ViewMode::Mask => 2,
    }
}
