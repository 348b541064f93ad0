//! A run as an animated GIF, to share: rendered frames written to a file beside the target
//! and renamed when whole, so a clip that fails or is dropped half-way leaves nothing.

use super::{partial_path, write_error, ExportError};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The most frames a clip holds (a minute at 30 frames a second): past it a GIF is too big
/// to share.
pub const MAX_GIF_FRAMES: u32 = 1800;
/// The most pixels a clip's frame holds (1280 x 720 is 921,600).
pub const MAX_GIF_PIXELS: u32 = 1_000_000;
/// The frame rates a clip may have, frames a second.
pub const GIF_FPS: std::ops::RangeInclusive<u32> = 1..=30;
/// How hard the colour quantiser works, 1 (best, slowest) ..= 30: 10 is the `gif` crate's
/// advice for good quality at a fair speed.
const QUANTISER_SPEED: i32 = 10;

/// Which simulated frames a clip of `fps` frames a second takes from a run stepped every
/// `frame_time` seconds: every `every`-th, each shown for `delay` hundredths of a second.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ClipRate {
    /// Simulated frames per clip frame.
    pub every: u32,
    /// Each clip frame's time on screen, 1/100 s.
    pub delay: u16,
}

impl ClipRate {
    /// The nearest rate to `fps` a run with frames `frame_time` apart allows.
    pub fn new(fps: u32, frame_time: f32) -> ClipRate {
        let every = (1.0 / (frame_time * fps.max(1) as f32)).round().max(1.0) as u32;
        let delay = (100.0 * frame_time * every as f32)
            .round()
            .clamp(2.0, 6000.0) as u16;
        ClipRate { every, delay }
    }

    /// Whether simulated frame `frame` (1-based) goes into the clip.
    pub fn takes(&self, frame: u32) -> bool {
        frame % self.every == 0
    }

    /// How many of `frames` simulated frames go into the clip.
    pub fn frames_of(&self, frames: u32) -> u32 {
        frames / self.every
    }
}

/// An animated GIF being written.
pub struct GifClip {
    path: PathBuf,
    partial: PathBuf,
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    size: (u16, u16),
    frames: u32,
    delay: u16,
}

impl GifClip {
    /// Start a clip of `frames` frames, `width` x `height` pixels, at `rate`: an error,
    /// before anything is written, when the clip would pass [`MAX_GIF_FRAMES`] or
    /// [`MAX_GIF_PIXELS`] or the file cannot be written.
    pub fn create(
        path: &Path,
        (width, height): (u32, u32),
        frames: u32,
        rate: ClipRate,
    ) -> Result<GifClip, ExportError> {
        let pixels = width.saturating_mul(height);
        if pixels > MAX_GIF_PIXELS || width > u32::from(u16::MAX) || height > u32::from(u16::MAX) {
            return Err(ExportError::TooBig(format!(
                "a GIF frame of {width} x {height} = {pixels} pixels is too big; allowed 1 ..= {MAX_GIF_PIXELS} pixels (1280 x 720 fits)"
            )));
        }
        if frames == 0 || frames > MAX_GIF_FRAMES {
            return Err(ExportError::TooBig(format!(
                "a GIF of {frames} frames is out of range; allowed 1 ..= {MAX_GIF_FRAMES} (change --frames or --gif-fps)"
            )));
        }
        let partial = partial_path(path);
        let file = File::create(&partial).map_err(|e| write_error(path, e))?;
        let size = (width as u16, height as u16);
        let mut encoder = gif::Encoder::new(BufWriter::new(file), size.0, size.1, &[])
            .map_err(|e| write_error(path, e))?;
        let looped = encoder.set_repeat(gif::Repeat::Infinite);
        let clip = GifClip {
            path: path.to_path_buf(),
            partial,
            encoder: Some(encoder),
            size,
            frames: 0,
            delay: rate.delay,
        };
        looped.map_err(|e| write_error(&clip.path, e))?;
        Ok(clip)
    }

    /// Add one frame (RGBA, the clip's size).
    pub fn push(&mut self, image: &image::RgbaImage) -> Result<(), ExportError> {
        let (w, h) = self.size;
        if image.dimensions() != (u32::from(w), u32::from(h)) {
            return Err(ExportError::TooBig(format!(
                "a {} x {} frame in a {w} x {h} GIF",
                image.width(),
                image.height()
            )));
        }
        let mut pixels = image.as_raw().clone();
        let mut frame = gif::Frame::from_rgba_speed(w, h, &mut pixels, QUANTISER_SPEED);
        frame.delay = self.delay;
        let encoder = self.encoder.as_mut().expect("a clip writes until finished");
        encoder
            .write_frame(&frame)
            .map_err(|e| write_error(&self.path, e))?;
        self.frames += 1;
        Ok(())
    }

    /// Close the file and give it its name; returns the frames written.
    pub fn finish(mut self) -> Result<u32, ExportError> {
        let encoder = self.encoder.take().expect("a clip finishes once");
        let writer = encoder
            .into_inner()
            .map_err(|e| write_error(&self.path, e))?;
        writer
            .into_inner()
            .map_err(|e| write_error(&self.path, e.error()))?;
        std::fs::rename(&self.partial, &self.path).map_err(|e| write_error(&self.path, e))?;
        Ok(self.frames)
    }
}

impl Drop for GifClip {
    fn drop(&mut self) {
        // Not finished: the half-written file goes.
        if self.encoder.take().is_some() {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}
