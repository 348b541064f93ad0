//! The renderer (wgpu only): draws the solver's cloth, the pole and the scene into any
//! target, so the window and the headless screenshots share one code path.

pub mod compare;
pub mod gpu;
pub mod headless;
pub mod layout;
pub mod legend;
pub mod mesh;
pub mod offscreen;
mod pipelines;
pub mod renderer;
pub mod side_by_side;
pub mod textures;

pub use gpu::{Gpu, RenderError};
pub use renderer::Renderer;

/// Depth and stencil format of every target (stencil keeps the shadow from double-darkening).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth24PlusStencil8;
