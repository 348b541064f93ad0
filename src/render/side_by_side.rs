//! Two flags side by side in one headless picture (`drape render --compare`): each drawn
//! in its half with the same camera, its status written over it, as the window's Compare
//! shows them.

use super::headless::Headless;
use super::legend::{label_legend, write_lines};
use super::RenderError;
use crate::model::{FrameOptions, SceneView, ViewMode};

/// A renderer of side-by-side pictures of one size.
pub struct SideBySide {
    half: Headless,
    width: u32,
    height: u32,
}

impl SideBySide {
    /// Pictures `width × height` pixels (each flag in half the width), textured with `flag`.
    pub fn new(
        width: u32,
        height: u32,
        flag: &image::RgbaImage,
    ) -> Result<SideBySide, RenderError> {
        Ok(SideBySide {
            half: Headless::new((width / 2).max(1), height, flag)?,
            width,
            height,
        })
    }

    /// Draw `left` and `right` as `options` say, with `status` written over each half.
    pub fn render(
        &mut self,
        [left, right]: [&SceneView<'_>; 2],
        options: &FrameOptions,
        status: [&str; 2],
    ) -> Result<image::RgbaImage, RenderError> {
        let half = self.half.size().0;
        let mut out = image::RgbaImage::new(self.width, self.height);
        for (i, (scene, text)) in [(left, status[0]), (right, status[1])]
            .into_iter()
            .enumerate()
        {
            let mut picture = self
                .half
                .render_with(scene, options, half, |_, _, _, _| {})?;
            if options.view == ViewMode::Strain {
                label_legend(&mut picture, half, left.tau_c);
            }
            write_lines(&mut picture, 10, 10, text);
            image::imageops::replace(&mut out, &picture, i64::from(half) * i as i64, 0);
        }
        // An odd width: the last column repeats the one before it.
        for x in 2 * half..self.width {
            for y in 0..self.height {
                let p = *out.get_pixel(x - 1, y);
                out.put_pixel(x, y, p);
            }
        }
        for x in [half - 1, half] {
            for y in 0..self.height {
                out.put_pixel(x, y, image::Rgba([30, 30, 30, 255]));
            }
        }
        Ok(out)
    }
}
