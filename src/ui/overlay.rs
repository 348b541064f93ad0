//! Drawn over the scene: the controls help (H or ?), the force arrow of force mode with its
//! value (the paper's Fig. 3), each flag's status line while comparing, and a slow-motion
//! badge when the solver cannot keep up.

use crate::model::compare::status_text;
use crate::model::view::{LabelAnchor, LegendLayout, ViewMode};
use crate::model::viewer::Viewer;
use crate::sim::Method;
use egui::{Align2, Color32, FontId, Id, LayerId, Order, Pos2, Stroke};

/// The controls, as listed in the overlay and the README.
pub const CONTROLS: &[(&str, &str)] = &[
    (
        "Left-drag the pole",
        "wave it (follow mode) or push it (force mode)",
    ),
    ("Left-drag the cloth", "pull the point under the cursor"),
    ("Right-drag", "orbit"),
    ("Middle-drag, Shift+drag", "pan"),
    ("Wheel", "zoom"),
    ("Double-click, F", "reset the view"),
    ("Space", "pause / resume"),
    ("N", "one step"),
    ("R", "reset the cloth"),
    ("L", "let the cloth go of the pole"),
    ("W", "wireframe"),
    ("V", "next view mode"),
    ("F5", "record a scenario / stop and save it"),
    ("F6", "export the frame as glTF"),
    ("F12", "screenshot"),
    ("H, ?", "this help"),
    ("Esc", "quit"),
];

/// Draw the overlays; `ppp` is pixels per point (the viewer works in pixels).
pub fn overlays(ctx: &egui::Context, viewer: &Viewer, ppp: f32) {
    let painter = ctx.layer_painter(LayerId::new(Order::Foreground, Id::unique("drape-overlay")));
    let to_pos = |v: glam::Vec2| Pos2::new(v.x / ppp, v.y / ppp);
    if let Some((from, to, force)) = viewer.force_arrow() {
        let (a, b) = (to_pos(from), to_pos(to));
        let colour = Color32::from_rgb(255, 140, 40);
        painter.arrow(a, b - a, Stroke::new(3.0, colour));
        painter.text(
            b + egui::vec2(10.0, -10.0),
            Align2::LEFT_BOTTOM,
            format!("F = {:.1} mN", force.length() * 1000.0),
            FontId::proportional(16.0),
            colour,
        );
    }
    let flag = viewer.scene_viewport();
    // Each flag's viewport: its left edge in pixels (two while comparing).
    let lefts: &[f32] = if viewer.compare.is_some() {
        &[0.0, flag.x]
    } else {
        &[0.0]
    };
    if viewer.view == ViewMode::Strain {
        legend_labels(&painter, viewer, lefts, ppp);
    }
    if viewer.compare.is_some() {
        compare_status(&painter, viewer, lefts, ppp);
    }
    if viewer.slow_motion {
        painter.text(
            Pos2::new(12.0, 12.0),
            Align2::LEFT_TOP,
            "slow motion: the solver cannot keep up",
            FontId::proportional(15.0),
            Color32::from_rgb(255, 200, 60),
        );
    }
    if viewer.paused {
        painter.text(
            Pos2::new(12.0, 32.0),
            Align2::LEFT_TOP,
            "paused",
            FontId::proportional(15.0),
            Color32::WHITE,
        );
    }
    if viewer.show_help {
        egui::Window::new("Controls")
            .collapsible(false)
            .resizable(false)
            .anchor(Align2::LEFT_BOTTOM, egui::vec2(12.0, -12.0))
            .show(ctx, |ui| {
                egui::Grid::new("controls").num_columns(2).show(ui, |ui| {
                    for (key, what) in CONTROLS {
                        ui.strong(*key);
                        ui.label(*what);
                        ui.end_row();
                    }
                });
            });
    } else {
        let rect = ctx.content_rect();
        painter.text(
            Pos2::new(12.0, rect.bottom() - 12.0),
            Align2::LEFT_BOTTOM,
            "H: controls",
            FontId::proportional(13.0),
            Color32::from_white_alpha(160),
        );
    }
}

/// Labels for the colour bar the shader draws in each flag's viewport.
fn legend_labels(painter: &egui::Painter, viewer: &Viewer, lefts: &[f32], ppp: f32) {
    let flag = viewer.scene_viewport();
    // Labels for the colour bar the shader draws, at the layout both share.
    let layout = LegendLayout::for_viewport(flag.x, flag.y);
    let font = FontId::proportional(13.0);
    let white = Color32::WHITE;
    for &left in lefts {
        let at = |x: f32, y: f32| Pos2::new((left + x) / ppp, y / ppp);
        painter.text(
            at(layout.x, layout.title_bottom),
            Align2::LEFT_BOTTOM,
            LegendLayout::TITLE,
            font.clone(),
            white,
        );
        for (x, anchor, text) in layout.ticks(viewer.sim.params().tau_c) {
            let align = match anchor {
                LabelAnchor::Left => Align2::LEFT_CENTER,
                LabelAnchor::Centre => Align2::CENTER_CENTER,
                LabelAnchor::Right => Align2::RIGHT_CENTER,
            };
            painter.text(at(x, layout.label_y), align, text, font.clone(), white);
        }
    }
}

/// Each flag's status at the top of its half, and the line between the halves.
fn compare_status(painter: &egui::Painter, viewer: &Viewer, lefts: &[f32], ppp: f32) {
    let Some(side) = &viewer.compare else {
        return;
    };
    let flag = viewer.scene_viewport();
    let method = viewer.sim.params().method().map_or("custom", Method::name);
    let s = &viewer.stats;
    let lines = [
        status_text(method, s.report.times.total() * 1e3, &s.metrics),
        status_text(&side.text, side.report.times.total() * 1e3, &side.metrics),
    ];
    for (&left, line) in lefts.iter().zip(lines) {
        painter.text(
            Pos2::new((left + 10.0) / ppp, 54.0 / ppp),
            Align2::LEFT_TOP,
            line,
            FontId::proportional(13.0),
            Color32::WHITE,
        );
    }
    painter.line_segment(
        [
            Pos2::new(flag.x / ppp, 0.0),
            Pos2::new(flag.x / ppp, flag.y / ppp),
        ],
        Stroke::new(2.0, Color32::from_gray(30)),
    );
}
