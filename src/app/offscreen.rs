//! The whole window layout drawn offscreen (`drape render --ui`): the scene (one flag, or
//! two with Compare) left of the side panel, the panel and overlays drawn by egui-wgpu into
//! the same image.

use crate::model::{SceneView, Viewer};
use crate::render::headless::Headless;
use crate::render::RenderError;
use crate::ui::{draw_egui, install_fonts, overlay, side_panel, PanelState};

/// Render `viewer`'s scene with the panel over it, as the window would show it.
pub fn render_with_panel(
    headless: &mut Headless,
    viewer: &mut Viewer,
    panel: &mut PanelState,
) -> Result<image::RgbaImage, RenderError> {
    let (w, h) = headless.size();
    let ctx = egui::Context::default();
    install_fonts(&ctx);
    let input = || egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(w as f32, h as f32),
        )),
        ..Default::default()
    };
    // The first pass lays out (fonts, panel width); the second is the one drawn.
    let mut rect = None;
    let mut output = ctx.run_ui(input(), |ui| {
        rect = side_panel(ui, viewer, panel);
    });
    let mut textures = output.textures_delta;
    viewer.viewport = glam::Vec2::new(w as f32 - rect.map_or(0.0, |r| r.width()), h as f32);
    output = ctx.run_ui(input(), |ui| {
        side_panel(ui, viewer, panel);
        overlay::overlays(ui.ctx(), viewer, 1.0);
    });
    textures.append(output.textures_delta);
    let jobs = ctx.tessellate(output.shapes, output.pixels_per_point);
    let flag_width = viewer.scene_viewport().x.max(1.0) as u32;
    let options = viewer.frame_options();
    let tau_c = viewer.sim.params().tau_c;
    let left = SceneView::of(&viewer.sim);
    let right = viewer.compare.as_mut().map(|side| side.scene(1.0, tau_c));
    let scenes: Vec<&SceneView> = std::iter::once(&left).chain(right.as_ref()).collect();
    headless.render_flags_with(
        &scenes,
        &options,
        flag_width,
        |gpu, encoder, view, format| {
            let mut renderer = egui_wgpu::Renderer::new(
                &gpu.device,
                format,
                egui_wgpu::RendererOptions::default(),
            );
            for (id, deltas) in &textures.set {
                for delta in deltas {
                    renderer.update_texture(&gpu.device, &gpu.queue, *id, delta);
                }
            }
            let screen = egui_wgpu::ScreenDescriptor {
                size_in_pixels: [w, h],
                pixels_per_point: output.pixels_per_point,
            };
            let extra = renderer.update_buffers(&gpu.device, &gpu.queue, encoder, &jobs, &screen);
            gpu.queue.submit(extra);
            draw_egui(&renderer, encoder, view, &jobs, &screen);
        },
    )
}
