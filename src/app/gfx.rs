//! The window's GPU side: the surface and its targets, the scene's renderers (a second
//! one while comparing), egui's pass, and drawing a frame's scene.

use super::window::AppError;
use crate::model::viewer::Viewer;
use crate::render::{Gpu, RenderError, Renderer, DEPTH_FORMAT};
use crate::ui::{overlay, side_panel, PanelState};
use std::sync::Arc;
use winit::window::Window;

pub(super) struct Gfx {
    pub(super) window: Arc<Window>,
    pub(super) gpu: Gpu,
    pub(super) surface: wgpu::Surface<'static>,
    pub(super) config: wgpu::SurfaceConfiguration,
    pub(super) renderer: Renderer,
    /// The right flag's renderer while comparing (made on first use).
    pub(super) compare_renderer: Option<Renderer>,
    pub(super) msaa: Option<wgpu::TextureView>,
    pub(super) depth: wgpu::TextureView,
    pub(super) egui_state: egui_winit::State,
    pub(super) egui_renderer: egui_wgpu::Renderer,
}

/// The surface's configuration: an sRGB format where there is one, copies allowed for
/// screenshots where the surface allows them, and a non-sRGB view for egui, which blends
/// in gamma space.
pub(super) fn surface_config(
    surface: &wgpu::Surface<'static>,
    gpu: &Gpu,
    size: winit::dpi::PhysicalSize<u32>,
) -> Result<wgpu::SurfaceConfiguration, AppError> {
    let caps = surface.get_capabilities(&gpu.adapter);
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| f.is_srgb())
        .or(caps.formats.first().copied())
        .ok_or(RenderError::NoAdapter)?;
    let mut usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
    if caps.usages.contains(wgpu::TextureUsages::COPY_SRC) {
        usage |= wgpu::TextureUsages::COPY_SRC;
    }
    Ok(wgpu::SurfaceConfiguration {
        usage,
        format,
        color_space: wgpu::SurfaceColorSpace::Auto,
        width: size.width.max(1),
        height: size.height.max(1),
        desired_maximum_frame_latency: 2,
        present_mode: wgpu::PresentMode::AutoVsync,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: if gpu.supports_view_formats() {
            vec![format.remove_srgb_suffix()]
        } else {
            vec![]
        },
    })
}

pub(super) fn target_views(
    gpu: &Gpu,
    config: &wgpu::SurfaceConfiguration,
    samples: u32,
) -> (Option<wgpu::TextureView>, wgpu::TextureView) {
    let make = |format, samples, label| {
        gpu.device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: config.width,
                    height: config.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default())
    };
    let msaa = (samples > 1).then(|| make(config.format, samples, "window msaa"));
    (msaa, make(DEPTH_FORMAT, samples, "window depth"))
}

/// What the egui pass leaves for drawing: its triangles, the textures to free after the
/// frame, and where the panel is.
pub(super) struct UiFrame {
    pub(super) jobs: Vec<egui::ClippedPrimitive>,
    pub(super) pixels_per_point: f32,
    pub(super) free: Vec<egui::TextureId>,
    pub(super) panel_rect: Option<egui::Rect>,
}

/// Run the panel and the overlays, and upload the textures they changed.
pub(super) fn ui_pass(
    g: &mut Gfx,
    ctx: &egui::Context,
    viewer: &mut Viewer,
    panel: &mut PanelState,
    ppp: f32,
) -> UiFrame {
    let raw = g.egui_state.take_egui_input(&g.window);
    let mut panel_rect = None;
    let output = ctx.run_ui(raw, |ui| {
        panel_rect = side_panel(ui, viewer, panel);
        overlay::overlays(ui.ctx(), viewer, ppp);
    });
    g.egui_state
        .handle_platform_output(&g.window, output.platform_output);
    let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
    for (id, deltas) in &output.textures_delta.set {
        for delta in deltas {
            g.egui_renderer
                .update_texture(&g.gpu.device, &g.gpu.queue, *id, delta);
        }
    }
    UiFrame {
        jobs,
        pixels_per_point: output.pixels_per_point,
        free: output.textures_delta.free.iter().copied().collect(),
        panel_rect,
    }
}

/// Upload the flag (and the compared flag, whose renderer is made on first use) for this
/// frame; the width of one flag's viewport.
pub(super) fn prepare_scene(
    g: &mut Gfx,
    viewer: &mut Viewer,
    flag: &image::RgbaImage,
    h: u32,
) -> f32 {
    let options = viewer.frame_options();
    let flag_w = viewer.scene_viewport().x;
    g.renderer
        .prepare(&g.gpu, &viewer.display_scene(), &options, flag_w as u32, h);
    if let Some(scene) = viewer.display_compare_scene() {
        let right = g.compare_renderer.get_or_insert_with(|| {
            Renderer::new(&g.gpu, g.config.format, g.renderer.sample_count(), flag)
        });
        right.prepare(&g.gpu, &scene, &options, flag_w as u32, h);
    }
    flag_w
}

impl Gfx {
    /// A view of `texture` in the format egui draws in (linear where the surface allows).
    pub(super) fn ui_view(&self, texture: &wgpu::Texture) -> wgpu::TextureView {
        texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(
                self.config
                    .view_formats
                    .first()
                    .copied()
                    .unwrap_or(self.config.format),
            ),
            ..Default::default()
        })
    }

    /// Draw the flag into the scene's left `flag_w` pixels (all of it when alone) and,
    /// while comparing, the second flag into the rest, `[flag_w, scene_w, h]`.
    pub(super) fn draw_scene(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        view: &wgpu::TextureView,
        [flag_w, scene_w, h]: [f32; 3],
        comparing: bool,
    ) {
        let (color, resolve) = match &self.msaa {
            Some(m) => (m, Some(view)),
            None => (view, None),
        };
        self.renderer.render_viewport(
            encoder,
            color,
            resolve,
            &self.depth,
            Some([0.0, 0.0, flag_w, h]),
            true,
        );
        if let (Some(right), true) = (&self.compare_renderer, comparing) {
            right.render_viewport(
                encoder,
                color,
                resolve,
                &self.depth,
                Some([flag_w, 0.0, (scene_w - flag_w).max(1.0), h]),
                false,
            );
        }
    }
}
