//! Perceptual image comparison for screenshot tests: the YIQ colour difference of
//! pixelmatch (Kotsarenko and Ramos 2009), with a per-pixel threshold.

/// The largest possible YIQ difference between two pixels.
pub const MAX_YIQ_DELTA: f32 = 35_215.0;

/// The result of comparing two images.
#[derive(Debug, Clone)]
pub struct Comparison {
    /// Pixels whose difference exceeds the threshold.
    pub differing: usize,
    /// All pixels compared.
    pub total: usize,
    /// Differing pixels in red over a faded copy of the expected image.
    pub diff: image::RgbaImage,
}

fn yiq_delta(a: [u8; 4], b: [u8; 4]) -> f32 {
    let f = |p: [u8; 4]| {
        let alpha = p[3] as f32 / 255.0;
        // Blend onto white, as pixelmatch does.
        let c = |v: u8| 255.0 + (v as f32 - 255.0) * alpha;
        (c(p[0]), c(p[1]), c(p[2]))
    };
    let ((r1, g1, b1), (r2, g2, b2)) = (f(a), f(b));
    let y = |r: f32, g: f32, b: f32| r * 0.298_895_3 + g * 0.586_622_5 + b * 0.114_482_2;
    let i = |r: f32, g: f32, b: f32| r * 0.595_977_9 - g * 0.274_176_3 - b * 0.321_801_6;
    let q = |r: f32, g: f32, b: f32| r * 0.211_470_2 - g * 0.522_617_4 + b * 0.311_147_2;
    let dy = y(r1, g1, b1) - y(r2, g2, b2);
    let di = i(r1, g1, b1) - i(r2, g2, b2);
    let dq = q(r1, g1, b1) - q(r2, g2, b2);
    0.5053 * dy * dy + 0.299 * di * di + 0.1957 * dq * dq
}

/// Compare `actual` with `expected`; a pixel differs when its YIQ difference is above
/// `threshold` (0..1, pixelmatch's default is 0.1) of the largest possible. Images of
/// different sizes differ everywhere.
pub fn compare(
    actual: &image::RgbaImage,
    expected: &image::RgbaImage,
    threshold: f32,
) -> Comparison {
    let (w, h) = expected.dimensions();
    if actual.dimensions() != (w, h) {
        return Comparison {
            differing: (w * h).max(actual.width() * actual.height()) as usize,
            total: (w * h) as usize,
            diff: expected.clone(),
        };
    }
    let limit = MAX_YIQ_DELTA * threshold * threshold;
    let mut diff = image::RgbaImage::new(w, h);
    let mut differing = 0;
    for (x, y, e) in expected.enumerate_pixels() {
        let a = actual.get_pixel(x, y);
        let out = if yiq_delta(a.0, e.0) > limit {
            differing += 1;
            [255, 0, 0, 255]
        } else {
            let grey = (e[0] as u16 + e[1] as u16 + e[2] as u16) / 3;
            let faded = (255 - (255 - grey) / 4) as u8;
            [faded, faded, faded, 255]
        };
        diff.put_pixel(x, y, image::Rgba(out));
    }
    Comparison {
        differing,
        total: (w * h) as usize,
        diff,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_do_not_differ_and_changed_pixels_are_counted() {
        let a = image::RgbaImage::from_fn(8, 8, |x, y| {
            image::Rgba([(x * 30) as u8, (y * 30) as u8, 100, 255])
        });
        assert_eq!(compare(&a, &a, 0.1).differing, 0);
        let mut b = a.clone();
        b.put_pixel(3, 3, image::Rgba([255, 255, 255, 255]));
        b.put_pixel(4, 4, image::Rgba([0, 0, 0, 255]));
        // A barely different pixel stays under the threshold.
        let p = a.get_pixel(1, 1).0;
        b.put_pixel(1, 1, image::Rgba([p[0] + 1, p[1], p[2], 255]));
        let c = compare(&b, &a, 0.1);
        assert_eq!(c.differing, 2);
        assert_eq!(c.diff.get_pixel(3, 3).0, [255, 0, 0, 255]);
        assert_eq!(compare(&image::RgbaImage::new(4, 4), &a, 0.1).differing, 64);
    }
}
