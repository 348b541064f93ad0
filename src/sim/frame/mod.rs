//! One frame: the stage order of every sub-step and the frame's loop (`step.rs`), the stages
//! themselves (`stages.rs`), the context each stage takes, what a frame reports, and the
//! rollback of a frame gone non-finite.

pub(crate) mod context;
mod report;
mod stages;
pub(crate) mod step;
