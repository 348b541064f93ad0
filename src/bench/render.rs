//! `drape bench render`: the offscreen renderer's time per frame at 1280 x 720.
use super::*;

/// The render benchmark's setting, stated next to its numbers.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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
    let samples = h.renderer.sample_count();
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
            let t = Instant::now();
            h.draw(&SceneView::of(&sim), &options)?;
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
            samples,
            frames,
            warmup_frames: warmup,
        },
        rows,
    })
}
