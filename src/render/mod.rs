//! The renderer (wgpu only): draws the solver's cloth, the pole and the scene into any
//! target, so the window and the headless screenshots share one code path.

pub mod camera;
pub mod compare;
pub mod gpu;
pub mod headless;
pub mod mesh;
pub mod offscreen;
pub mod renderer;

pub use camera::OrbitCamera;
pub use gpu::{Gpu, RenderError};
pub use renderer::{FrameOptions, Renderer, SceneState};
use serde::{Deserialize, Serialize};

/// Depth and stencil format of every target (stencil keeps the shadow from double-darkening).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;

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

impl ViewMode {
    fn shader_code(self) -> f32 {
        match self {
            ViewMode::Shaded => 0.0,
            ViewMode::Strain => 1.0,
            ViewMode::Mask => 2.0,
        }
    }
}
