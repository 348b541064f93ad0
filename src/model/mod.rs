//! The viewer's model, free of any GPU or window: its state and input mapping, the camera and
//! picking, scenarios, settings and what a frame shows. The panel (`ui`), the renderer and
//! the window (`app`) all read and drive it; it knows only the solver.

pub mod camera;
pub mod compare;
pub mod recorder;
pub mod scenario;
pub mod settings;
pub mod view;
pub mod viewer;

pub use camera::OrbitCamera;
pub use view::{FrameOptions, LegendLayout, SceneView, ViewMode};
pub use viewer::{ExportStatus, Viewer};
