//! The interactive viewer's window: the winit event loop (`window`), and the same layout
//! drawn offscreen for the screenshot tests (`offscreen`). The state it drives lives in
//! [`crate::model`], the panel in [`crate::ui`].

pub mod export_job;
pub mod files;
mod gfx;
pub mod offscreen;
pub mod window;

pub use window::{run, AppError, ViewerOptions};
