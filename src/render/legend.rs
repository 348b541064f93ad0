//! The strain legend's labels on a headless picture, at the places [`LegendLayout`] gives
//! the window's overlay too.

use crate::model::view::{LabelAnchor, LegendLayout};

/// The bundled DejaVu Sans, for labels with τ, α and ².
pub static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Register the bundled font as plotters' "sans-serif"; false if it would not load.
pub fn register_bundled_font() -> bool {
    plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT).is_ok()
}

/// Write the strain legend's labels (0, τc, 2τc+) and its title over the colour bar the
/// shader drew in the left `scene_width` pixels.
pub fn label_legend(image: &mut image::RgbaImage, scene_width: u32, tau_c: f32) {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (full_w, h) = image.dimensions();
    let w = scene_width.min(full_w);
    if w < 120 || h < 60 || !register_bundled_font() {
        return;
    }
    let layout = LegendLayout::for_viewport(w as f32, h as f32);
    let mut rgb: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (full_w, h));
        let root = backend.into_drawing_area();
        let style = TextStyle::from(("sans-serif", 13.0).into_font()).color(&WHITE);
        for (x, anchor, text) in layout.ticks(tau_c) {
            let across = match anchor {
                LabelAnchor::Left => HPos::Left,
                LabelAnchor::Centre => HPos::Center,
                LabelAnchor::Right => HPos::Right,
            };
            let style = style.pos(Pos::new(across, VPos::Center));
            let _ = root.draw_text(&text, &style, (x as i32, layout.label_y as i32));
        }
        let title = style.pos(Pos::new(HPos::Left, VPos::Bottom));
        let at = (layout.x as i32, layout.title_bottom as i32);
        let _ = root.draw_text(LegendLayout::TITLE, &title, at);
        let _ = root.present();
    }
    for (p, c) in image.pixels_mut().zip(rgb.chunks(3)) {
        p.0 = [c[0], c[1], c[2], 255];
    }
}

/// Write `text` (lines split at `\n`) in white from the pixel `(x, y)` down: a flag's status
/// in a side-by-side picture.
pub fn write_lines(image: &mut image::RgbaImage, x: i32, y: i32, text: &str) {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, h) = image.dimensions();
    if !register_bundled_font() {
        return;
    }
    let mut rgb: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, h));
        let root = backend.into_drawing_area();
        let style = TextStyle::from(("sans-serif", 13.0).into_font())
            .color(&WHITE)
            .pos(Pos::new(HPos::Left, VPos::Top));
        for (i, line) in text.lines().enumerate() {
            let _ = root.draw_text(line, &style, (x, y + 16 * i as i32));
        }
        let _ = root.present();
    }
    for (p, c) in image.pixels_mut().zip(rgb.chunks(3)) {
        p.0 = [c[0], c[1], c[2], 255];
    }
}
