//! The interactive viewer: the winit event loop (`window`), the input mapping and state it
//! drives (`viewer`, testable without a window), and persisted settings.

pub mod settings;
pub mod viewer;
pub mod window;

pub use viewer::Viewer;
pub use window::{run, AppError, ViewerOptions};
