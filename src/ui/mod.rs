//! The egui side panel and the on-screen overlays (controls help, force arrow, slow motion).

pub mod offscreen;
pub mod overlay;
pub mod panel;

pub use panel::{panel_contents, side_panel, PanelState};

/// egui's default fonts plus the bundled DejaVu Sans as a fallback, for τ, α, ² and °.
pub fn install_fonts(ctx: &egui::Context) {
    let mut fonts = egui::FontDefinitions::default();
    fonts.font_data.insert(
        "dejavu".into(),
        std::sync::Arc::new(egui::FontData::from_static(include_bytes!(
            "../../assets/fonts/DejaVuSans.ttf"
        ))),
    );
    for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
        fonts
            .families
            .entry(family)
            .or_default()
            .push("dejavu".into());
    }
    ctx.set_fonts(fonts);
}
