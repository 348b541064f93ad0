//! One frame: the stage order of every sub-step, the context each stage takes, the
//! rollback of a frame gone non-finite.

pub(crate) mod context;
pub(crate) mod step;
