//! What a frame shows, free of any GPU: the view mode, the options, the scene's state and
//! where the strain legend sits, shared by the renderer, the panel's overlay and the
//! headless path.

use super::camera::OrbitCamera;
use crate::sim::ClothGrid;
use crate::sim::PoleCapsule;
use crate::sim::Simulation;
use glam::Vec3;
use serde::{Deserialize, Serialize};

/// How the cloth is coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ViewMode {
    /// Textured and lit from both sides.
    #[default]
    Shaded,
    /// A heat-map of local spring strain, 0 … τc … 2τc, with a legend.
    Strain,
    /// The cloth white on black and nothing else (for coverage checks and tests).
    Mask,
}

/// What to draw this frame, besides the cloth itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameOptions {
    /// The camera.
    pub camera: OrbitCamera,
    /// Shaded, strain heat-map or mask.
    pub view: ViewMode,
    /// Draw the grid lines over the cloth.
    pub wireframe: bool,
    /// Mark the points of S.
    pub show_attachments: bool,
}

impl Default for FrameOptions {
    fn default() -> Self {
        FrameOptions {
            camera: OrbitCamera::default(),
            view: ViewMode::Shaded,
            wireframe: false,
            show_attachments: true,
        }
    }
}

/// What one drawn frame shows of the simulation: the cloth's points, its grid, the pole.
#[derive(Debug, Clone, Copy)]
pub struct SceneView<'a> {
    /// The grid's structure (triangles, UVs, S).
    pub grid: &'a ClothGrid,
    /// Every point's position, m.
    pub positions: &'a [Vec3],
    /// The pole's capsule.
    pub pole: PoleCapsule,
    /// τc, for the strain view's colours.
    pub tau_c: f32,
    /// The ground's height, m.
    pub ground_height: f32,
}

impl<'a> SceneView<'a> {
    /// The solver's current state.
    pub fn of(sim: &'a Simulation) -> SceneView<'a> {
        SceneView {
            grid: sim.grid(),
            positions: sim.positions(),
            pole: sim.pole_capsule(),
            tau_c: sim.params().tau_c,
            ground_height: sim.params().ground_height,
        }
    }
}

/// Each point's unit normal: the area-weighted sum of the normals of the triangles round it
/// (+z where they cancel), as the renderer shades the cloth and the exports write it.
pub fn vertex_normals(triangles: &[[u32; 3]], positions: &[Vec3], out: &mut Vec<Vec3>) {
    out.clear();
    out.resize(positions.len(), Vec3::ZERO);
    for t in triangles {
        let [a, b, c] = t.map(|v| v as usize);
        let face = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        out[a] += face;
        out[b] += face;
        out[c] += face;
    }
    for n in out.iter_mut() {
        *n = n.normalize_or(Vec3::Z);
    }
}

/// Where a label sits against its anchor point, left to right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelAnchor {
    /// The anchor is the label's left end.
    Left,
    /// The anchor is the label's centre.
    Centre,
    /// The anchor is the label's right end.
    Right,
}

/// The strain legend's layout in a viewport, pixels from the top-left: the colour bar the
/// shader draws and the labels the overlay (window) or the headless path writes over it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegendLayout {
    /// The bar's left edge.
    pub x: f32,
    /// The bar's top edge.
    pub y: f32,
    /// The bar's width.
    pub width: f32,
    /// The bar's height.
    pub height: f32,
    /// The tick labels' vertical centre.
    pub label_y: f32,
    /// The title's bottom.
    pub title_bottom: f32,
}

impl LegendLayout {
    /// Share of the viewport's width the bar spans.
    pub const WIDTH_SHARE: f32 = 0.4;
    /// Gap between the bar and the viewport's right edge.
    pub const RIGHT_MARGIN: f32 = 16.0;
    /// Gap between the bar's bottom and the viewport's bottom edge.
    pub const BOTTOM_MARGIN: f32 = 28.0;
    /// The bar's height.
    pub const HEIGHT: f32 = 12.0;

    /// The layout in a viewport `width × height` pixels.
    pub fn for_viewport(width: f32, height: f32) -> LegendLayout {
        let bar = width * Self::WIDTH_SHARE;
        let bottom = height - Self::BOTTOM_MARGIN;
        LegendLayout {
            x: width - Self::RIGHT_MARGIN - bar,
            y: bottom - Self::HEIGHT,
            width: bar,
            height: Self::HEIGHT,
            label_y: height - 14.0,
            title_bottom: bottom - Self::HEIGHT - 2.0,
        }
    }

    /// The tick labels at 0, τc and 2τc: where each is anchored on the label line, how, and
    /// its text.
    pub fn ticks(&self, tau_c: f32) -> [(f32, LabelAnchor, String); 3] {
        [
            (self.x, LabelAnchor::Left, "0".to_string()),
            (
                self.x + self.width * 0.5,
                LabelAnchor::Centre,
                format!("τc {:.0} %", tau_c * 100.0),
            ),
            (self.x + self.width, LabelAnchor::Right, "2τc+".to_string()),
        ]
    }

    /// The title above the bar, left-aligned with it.
    pub const TITLE: &'static str = "strain";
}
