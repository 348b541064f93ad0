//! The scene's render pipelines, one per kind of thing drawn, all from `shaders/scene.wgsl`,
//! and the uniforms and instance data they read.

use super::mesh::{ClothVertex, SolidVertex};
use super::DEPTH_FORMAT;
use bytemuck::{Pod, Zeroable};

/// The scene shader, from `shaders/scene.wgsl`.
const SHADER: &str = include_str!("../../shaders/scene.wgsl");

/// The shader's uniforms (group 0), as `Globals` in `scene.wgsl` lays them out.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct Globals {
    pub view_proj: [[f32; 4]; 4],
    pub inv_view_proj: [[f32; 4]; 4],
    pub shadow: [[f32; 4]; 4],
    pub eye: [f32; 4],
    pub light_dir: [f32; 4],
    pub params: [f32; 4],
    pub viewport: [f32; 4],
    pub mode: [u32; 4],
    pub legend: [f32; 4],
}

/// One solid part: its model matrix and colour.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct Instance {
    pub model: [[f32; 4]; 4],
    pub colour: [f32; 4],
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

/// The uniform buffer and its bind group (group 0).
pub(super) struct GlobalsBinding {
    pub buffer: wgpu::Buffer,
    pub layout: wgpu::BindGroupLayout,
    pub group: wgpu::BindGroup,
}

impl GlobalsBinding {
    pub fn new(device: &wgpu::Device) -> GlobalsBinding {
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
        GlobalsBinding {
            buffer: globals,
            layout: globals_layout,
            group: globals_group,
        }
    }
}

/// Every pipeline of the scene.
pub(super) struct Pipelines {
    pub sky: wgpu::RenderPipeline,
    pub ground: wgpu::RenderPipeline,
    pub cloth: wgpu::RenderPipeline,
    pub shadow: wgpu::RenderPipeline,
    pub lines: wgpu::RenderPipeline,
    pub solid: wgpu::RenderPipeline,
    pub legend: wgpu::RenderPipeline,
}

/// What every pipeline shares: the shader, the layout, the target's format and samples.
struct Builder<'a> {
    device: &'a wgpu::Device,
    shader: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    format: wgpu::TextureFormat,
    multisample: wgpu::MultisampleState,
}

/// How a pipeline tests and writes depth (and, for the shadow, stencil).
fn depth(write: bool, compare: wgpu::CompareFunction) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: wgpu::StencilState::default(),
        bias: wgpu::DepthBiasState::default(),
    }
}

/// The shadow's depth state: each pixel is marked once (stencil), so overlapping folds do
/// not darken twice.
fn shadow_depth() -> wgpu::DepthStencilState {
    let once = wgpu::StencilFaceState {
        compare: wgpu::CompareFunction::Equal,
        fail_op: wgpu::StencilOperation::Keep,
        depth_fail_op: wgpu::StencilOperation::Keep,
        pass_op: wgpu::StencilOperation::IncrementClamp,
    };
    wgpu::DepthStencilState {
        stencil: wgpu::StencilState {
            front: once,
            back: once,
            read_mask: 0xff,
            write_mask: 0xff,
        },
        ..depth(false, wgpu::CompareFunction::LessEqual)
    }
}

impl Builder<'_> {
    /// The pipeline `name`, running the shader's `vs_name` and `fs_name`.
    fn build(
        &self,
        name: &str,
        buffers: &[Option<wgpu::VertexBufferLayout>],
        topology: wgpu::PrimitiveTopology,
        depth_stencil: wgpu::DepthStencilState,
        blend: Option<wgpu::BlendState>,
    ) -> wgpu::RenderPipeline {
        let (vs, fs) = (format!("vs_{name}"), format!("fs_{name}"));
        self.device
            .create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(name),
                layout: Some(&self.layout),
                vertex: wgpu::VertexState {
                    module: &self.shader,
                    entry_point: Some(&vs),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology,
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: Some(depth_stencil),
                multisample: self.multisample,
                fragment: Some(wgpu::FragmentState {
                    module: &self.shader,
                    entry_point: Some(&fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.format,
                        blend,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
    }
}

impl Pipelines {
    /// The pipelines for targets of `format` with `sample_count` samples, reading the bind
    /// groups of `layouts` (globals, then the flag's texture).
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        sample_count: u32,
        layouts: [&wgpu::BindGroupLayout; 2],
    ) -> Pipelines {
        let b = Builder {
            device,
            shader: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("scene.wgsl"),
                source: wgpu::ShaderSource::Wgsl(SHADER.into()),
            }),
            layout: device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("scene"),
                bind_group_layouts: &[Some(layouts[0]), Some(layouts[1])],
                immediate_size: 0,
            }),
            format,
            multisample: wgpu::MultisampleState {
                count: sample_count,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
        };
        use wgpu::CompareFunction as C;
        use wgpu::PrimitiveTopology as T;
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let cloth = [Some(cloth_layout())];
        let solid = [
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
        let list = T::TriangleList;
        Pipelines {
            sky: b.build("sky", &[], list, depth(false, C::LessEqual), None),
            ground: b.build("ground", &[], list, depth(true, C::Less), None),
            cloth: b.build("cloth", &cloth, list, depth(true, C::Less), None),
            shadow: b.build("shadow", &cloth, list, shadow_depth(), blend),
            lines: b.build(
                "lines",
                &cloth,
                T::LineList,
                depth(false, C::LessEqual),
                blend,
            ),
            solid: b.build("solid", &solid, list, depth(true, C::Less), None),
            legend: b.build("legend", &[], list, depth(false, C::Always), None),
        }
    }
}
