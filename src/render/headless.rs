//! Rendering without a window: the scene into an offscreen texture, read back as an image.

use super::offscreen::{OffscreenTarget, OFFSCREEN_FORMAT};
use super::{FrameOptions, Gpu, RenderError, Renderer, ViewMode};
use crate::sim::{FrameInput, Params, Simulation};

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
            target,
        })
    }

    /// Image width and height.
    pub fn size(&self) -> (u32, u32) {
        (self.target.width, self.target.height)
    }

    /// Draw `sim` as `options` say and return the picture.
    pub fn render(
        &mut self,
        sim: &Simulation,
        options: &FrameOptions,
    ) -> Result<image::RgbaImage, RenderError> {
        let width = self.size().0;
        self.render_with(sim, options, width, |_, _, _, _| {})
    }

    /// Draw the scene into the left `scene_width` pixels, then let `overlay` record more into
    /// the same encoder on a view of the whole image (linear where the adapter allows; its
    /// format is passed along), for the UI panel, and read it back.
    pub fn render_with(
        &mut self,
        sim: &Simulation,
        options: &FrameOptions,
        scene_width: u32,
        overlay: impl FnOnce(&Gpu, &mut wgpu::CommandEncoder, &wgpu::TextureView, wgpu::TextureFormat),
    ) -> Result<image::RgbaImage, RenderError> {
        let (w, h) = self.size();
        let scene_width = scene_width.clamp(1, w);
        self.renderer
            .prepare(&self.gpu, sim, options, scene_width, h);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (color, resolve, depth) = self.target.views();
        let viewport = (scene_width < w).then_some([0.0, 0.0, scene_width as f32, h as f32]);
        self.renderer
            .render_viewport(&mut encoder, color, resolve, depth, viewport);
        let (ui_view, ui_format) = self.target.ui_view();
        overlay(&self.gpu, &mut encoder, &ui_view, ui_format);
        self.target.copy_out(&mut encoder);
        self.gpu.queue.submit([encoder.finish()]);
        let mut image = self.target.read(&self.gpu)?;
        if options.view == ViewMode::Strain {
            label_legend(&mut image, scene_width, sim.params().tau_c);
        }
        Ok(image)
    }
}

/// Write the strain legend's labels (0, τc, 2τc+) under the colour bar the shader drew in
/// the left `scene_width` pixels.
pub fn label_legend(image: &mut image::RgbaImage, scene_width: u32, tau_c: f32) {
    use plotters::prelude::*;
    let (full_w, h) = image.dimensions();
    let w = scene_width.min(full_w);
    if w < 120 || h < 60 {
        return;
    }
    let mut rgb: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    if crate::plot::register_bundled_font().is_err() {
        return;
    }
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (full_w, h));
        let root = backend.into_drawing_area();
        let size = (h as f64 / 24.0).clamp(11.0, 16.0);
        let style = TextStyle::from(("sans-serif", size).into_font()).color(&WHITE);
        let bar_w = w as f64 * 0.4;
        let x0 = w as f64 - 16.0 - bar_w;
        let y = h as i32 - 14;
        let labels = [
            (x0, "0".to_string()),
            (x0 + bar_w * 0.5 - 8.0, format!("τc {:.0}%", tau_c * 100.0)),
            (x0 + bar_w - 24.0, "2τc+".to_string()),
        ];
        for (x, text) in labels {
            let _ = root.draw_text(&text, &style, (x as i32, y));
        }
        let _ = root.draw_text("strain", &style, (x0 as i32, h as i32 - 46));
        let _ = root.present();
    }
    for (p, c) in image.pixels_mut().zip(rgb.chunks(3)) {
        p.0 = [c[0], c[1], c[2], 255];
    }
}

/// The render benchmark's setting, stated next to its numbers.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderBenchScenario {
    /// The adapter that rendered.
    pub adapter: String,
    /// Samples per pixel.
    pub samples: u32,
    /// Frames timed per row.
    pub frames: usize,
    /// Frames rendered before timing.
    pub warmup_frames: usize,
}

/// One mesh size's render timing.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderBenchRow {
    /// Grid points along the width.
    pub nx: usize,
    /// Grid points along the height.
    pub ny: usize,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Rendered frames per second: upload, draw and waiting for the GPU; no readback.
    pub frames_per_sec: f64,
}

/// The render benchmark's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RenderBenchReport {
    /// The setting.
    pub scenario: RenderBenchScenario,
    /// One row per mesh.
    pub rows: Vec<RenderBenchRow>,
}

/// Time offscreen frames of `width × height` at 50 × 50 and 256 × 256 cloth meshes.
pub fn bench_render(
    frames: usize,
    width: u32,
    height: u32,
) -> Result<RenderBenchReport, RenderError> {
    let mut h = Headless::new(width, height, &default_flag())?;
    let warmup = 5;
    let mut rows = Vec::new();
    for n in [50usize, 256] {
        let params = Params {
            nx: n,
            ny: n,
            ..Params::default()
        };
        let mut sim = Simulation::new(params).expect("benchmark parameters are valid");
        for _ in 0..20 {
            sim.step(&FrameInput::default());
        }
        let options = FrameOptions::default();
        let mut elapsed = 0.0;
        for f in 0..warmup + frames {
            sim.step(&FrameInput::default());
            let t = std::time::Instant::now();
            h.renderer.prepare(&h.gpu, &sim, &options, width, height);
            let mut encoder = h.gpu.device.create_command_encoder(&Default::default());
            let (color, resolve, depth) = h.target.views();
            h.renderer.render(&mut encoder, color, resolve, depth);
            h.gpu.queue.submit([encoder.finish()]);
            h.gpu
                .device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            if f >= warmup {
                elapsed += t.elapsed().as_secs_f64();
            }
        }
        rows.push(RenderBenchRow {
            nx: n,
            ny: n,
            width,
            height,
            frames_per_sec: frames as f64 / elapsed.max(1e-9),
        });
    }
    Ok(RenderBenchReport {
        scenario: RenderBenchScenario {
            adapter: h.gpu.describe(),
            samples: h.renderer.sample_count(),
            frames,
            warmup_frames: warmup,
        },
        rows,
    })
}
