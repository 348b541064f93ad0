#![warn(missing_docs)]
//! drape: an interactive cloth viewer. A flag hangs on a pole; the solver is Jeong, Kim, Baek
//! and Ryu (2005): Kang's approximate implicit step, force distribution, Provot's deformation
//! constraints and angle smoothing.

pub mod app;
pub mod bench;
pub mod plot;
pub mod quality;
pub mod render;
pub mod scenario;
pub mod sim;
pub mod ui;
