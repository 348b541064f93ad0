#![warn(missing_docs)]
//! drape: an interactive cloth viewer. A flag hangs on a pole; the solver is Jeong, Kim, Baek
//! and Ryu (2005): Kang's approximate implicit step, force distribution, Provot's deformation
//! constraints and angle smoothing.
//!
//! Layers, each importing only those below it: `app` (winit) → `ui` (egui) and `render`
//! (wgpu), side by side → `model` (the viewer's state, GPU-free) → `sim` (the solver).
//! `bench` (every benchmark, its report and its plot) measures and draws on top of `model`,
//! `render` and `sim`; `export` writes runs for other tools beside it.

pub mod app;
pub mod bench;
pub mod export;
pub mod model;
pub mod render;
pub mod sim;
pub mod ui;
