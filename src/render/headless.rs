//! Rendering without a window: the scene into an offscreen texture, read back as an image.

use super::legend::label_legend;
use super::offscreen::{OffscreenTarget, OFFSCREEN_FORMAT};
use super::{Gpu, RenderError, Renderer};
use crate::model::{FrameOptions, SceneView, ViewMode};

/// drape's own flag texture.
pub static FLAG_PNG: &[u8] = include_bytes!("../../assets/flag.png");

/// Decode drape's bundled flag texture.
pub fn default_flag() -> image::RgbaImage {
    image::load_from_memory(FLAG_PNG)
        .expect("the bundled flag texture is a valid PNG")
        .to_rgba8()
}

/// Load a PNG or JPEG flag texture, with the path in the error.
pub fn load_texture(path: &std::path::Path) -> Result<image::RgbaImage, RenderError> {
    image::open(path)
        .map(|i| i.to_rgba8())
        .map_err(|e| RenderError::Image(format!("cannot load texture {}: {e}", path.display())))
}

/// A GPU, a renderer and an offscreen target of one size.
pub struct Headless {
    /// The GPU.
    pub gpu: Gpu,
    /// The renderer.
    pub renderer: Renderer,
    /// The second flag's renderer (Compare), made on first use.
    second: Option<Renderer>,
    /// The flag's texture, for the second renderer.
    flag: image::RgbaImage,
    target: OffscreenTarget,
}

impl Headless {
    /// Set up rendering into `width × height` images, textured with `flag`.
    pub fn new(width: u32, height: u32, flag: &image::RgbaImage) -> Result<Headless, RenderError> {
        let gpu = Gpu::headless()?;
        let samples = gpu.sample_count(OFFSCREEN_FORMAT);
        let renderer = Renderer::new(&gpu, OFFSCREEN_FORMAT, samples, flag);
        let target = OffscreenTarget::new(&gpu, width, height, samples);
        log::info!("rendering on {} with {samples}x MSAA", gpu.describe());
        Ok(Headless {
            gpu,
            renderer,
            second: None,
            flag: flag.clone(),
            target,
        })
    }

    /// Image width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.target.width, self.target.height)
    }

    /// Draw `scene` as `options` say and return the picture.
    pub fn render(
        &mut self,
        scene: &SceneView<'_>,
        options: &FrameOptions,
    ) -> Result<image::RgbaImage, RenderError> {
        let width = self.size().0;
        let mut image = self.render_with(scene, options, width, |_, _, _, _| {})?;
        if options.view == ViewMode::Strain {
            // With no UI over the picture, the legend's labels are written here.
            label_legend(&mut image, width, scene.tau_c);
        }
        Ok(image)
    }

    /// Draw `scene` and wait for the GPU, without reading the picture back (what the render
    /// benchmark times).
    pub fn draw(
        &mut self,
        scene: &SceneView<'_>,
        options: &FrameOptions,
    ) -> Result<(), RenderError> {
        let (w, h) = self.size();
        self.renderer.prepare(&self.gpu, scene, options, w, h);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (color, resolve, depth) = self.target.views();
        self.renderer.render(&mut encoder, color, resolve, depth);
        self.gpu.queue.submit([encoder.finish()]);
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| RenderError::Readback(e.to_string()))
    }

    /// Draw the scene into the left `scene_width` pixels, then let `overlay` record more into
    /// the same encoder on a view of the whole image (linear where the adapter allows; its
    /// format is passed along), for the UI panel and overlays (which label the strain legend
    /// themselves), and read it back.
    pub fn render_with(
        &mut self,
        scene: &SceneView<'_>,
        options: &FrameOptions,
        scene_width: u32,
        overlay: impl FnOnce(&Gpu, &mut wgpu::CommandEncoder, &wgpu::TextureView, wgpu::TextureFormat),
    ) -> Result<image::RgbaImage, RenderError> {
        self.render_flags_with(&[scene], options, scene_width, overlay)
    }

    /// As [`Headless::render_with`] for one flag or two side by side (Compare): each drawn
    /// into `flag_width` pixels, the second right of the first, with the same options.
    pub fn render_flags_with(
        &mut self,
        scenes: &[&SceneView<'_>],
        options: &FrameOptions,
        flag_width: u32,
        overlay: impl FnOnce(&Gpu, &mut wgpu::CommandEncoder, &wgpu::TextureView, wgpu::TextureFormat),
    ) -> Result<image::RgbaImage, RenderError> {
        let (w, h) = self.size();
        let flag_width = flag_width.clamp(1, w);
        self.renderer
            .prepare(&self.gpu, scenes[0], options, flag_width, h);
        if let Some(scene) = scenes.get(1) {
            let (gpu, flag, samples) = (&self.gpu, &self.flag, self.renderer.sample_count());
            let second = self
                .second
                .get_or_insert_with(|| Renderer::new(gpu, OFFSCREEN_FORMAT, samples, flag));
            second.prepare(gpu, scene, options, flag_width, h);
        }
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (color, resolve, depth) = self.target.views();
        let viewport = (flag_width < w).then_some([0.0, 0.0, flag_width as f32, h as f32]);
        self.renderer
            .render_viewport(&mut encoder, color, resolve, depth, viewport, true);
        if let (Some(second), true) = (&self.second, scenes.len() > 1) {
            let right = [
                flag_width as f32,
                0.0,
                (w - flag_width).min(flag_width).max(1) as f32,
                h as f32,
            ];
            second.render_viewport(&mut encoder, color, resolve, depth, Some(right), false);
        }
        let (ui_view, ui_format) = self.target.ui_view();
        overlay(&self.gpu, &mut encoder, &ui_view, ui_format);
        self.target.copy_out(&mut encoder);
        self.gpu.queue.submit([encoder.finish()]);
        self.target.read(&self.gpu)
    }
}
